//! `caustics merge`: the films of a render's parts (`render --part K/N
//! --film F`) into one image, and for pppm's complete parts one film.

use super::render::read_film;
use caustics::output::PendingOutput;
use caustics::render::film::Merger;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The parts' films.
    #[arg(required = true)]
    films: Vec<PathBuf>,
    /// The merged image: .png (tone-mapped) or .exr (linear).
    #[arg(long)]
    out: PathBuf,
    /// Also the merged film (pppm, every part there with as many passes:
    /// the whole render's, which `render --resume` continues).
    #[arg(long)]
    film: Option<PathBuf>,
    /// Exposure before tone mapping (PNG).
    #[arg(long, default_value_t = 1.0, value_parser = super::render::parse_exposure)]
    exposure: f32,
}

pub fn merge(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    // One film in memory at a time.
    let mut merger = Merger::new();
    for path in &args.films {
        merger.add(read_film(path)?, &path.display().to_string())?;
    }
    let merged = merger.finish()?;
    if args.film.is_some() && merged.film.is_none() {
        return Err(caustics::Error::InvalidSettings(
            "a merged film needs every part, each with as many passes, of a pppm render \
             (sppm's per-pixel statistics do not add up to one render's); leave out --film"
                .into(),
        )
        .into());
    }
    super::interrupt::install(false);
    let (mut image_out, format) = PendingOutput::image(&args.out)?;
    let mut film_out = args.film.as_deref().map(PendingOutput::new).transpose()?;
    let claimed: Vec<&PendingOutput> = std::iter::once(&image_out).chain(&film_out).collect();
    PendingOutput::check_distinct(&claimed)?;
    image_out.write_image(
        format,
        merged.width,
        merged.height,
        &merged.radiance,
        args.exposure,
    )?;
    if let (Some(out), Some(film)) = (film_out.as_mut(), &merged.film) {
        out.write(&film.to_bytes())?;
    }
    image_out.commit()?;
    if let Some(out) = film_out {
        out.commit()?;
    }
    if !merged.missing.is_empty() {
        let count = merged.part_count;
        let list: Vec<String> = merged
            .missing
            .iter()
            .take(8)
            .map(|k| format!("{}/{count}", k + 1))
            .collect();
        eprintln!(
            "missing: part{} {}{} (merged what exists)",
            if merged.missing.len() == 1 { "" } else { "s" },
            list.join(", "),
            if merged.missing.len() > 8 {
                ", …"
            } else {
                ""
            }
        );
    }
    eprintln!(
        "merged {} film(s), {} passes, into {}",
        args.films.len(),
        merged.passes,
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
