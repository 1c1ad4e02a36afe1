//! `caustics bench`: the sweep behind the paper's tables 1a and 1b, or with
//! `--transfer` the bus round trip in isolation. Markdown to stdout; JSON,
//! CSV and a plot on request; a progress bar on stderr.

use super::render::load_scene;
use caustics::bench::animate::{run_animate, AnimateConfig};
use caustics::bench::converge::{run_converge, ReferenceImage};
use caustics::bench::transfer::{run_transfer, TransferConfig};
use caustics::bench::{run_sweep, write_converge_plot, write_plot, SweepConfig};
use caustics::gpu::{Context, ContextOptions};
use caustics::output::PendingOutput;
use caustics::render::RenderOverrides;
use caustics::scene::Scene;
use caustics::{Budget, Emission, GatherMode, LightChoice, Settings, SortMode};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Photon-map sides N to sweep (N×N photons), comma-separated
    /// [default: 64,128,256,512; with --transfer 64,128,256,512,1024].
    #[arg(long, value_parser = parse_sizes, conflicts_with = "converge")]
    sizes: Option<List<u32>>,
    /// Trace depths to sweep, comma-separated.
    #[arg(long, default_value = "1,2,3,4", value_parser = parse_depths, conflicts_with = "converge")]
    depths: List<u32>,
    /// Gathers to sweep, comma-separated: naive, sorted, grid.
    #[arg(long, default_value = "naive,sorted", value_parser = parse_gathers, conflicts_with = "converge")]
    gathers: List<GatherMode>,
    /// Sorts to sweep, comma-separated: cpu (the paper's round trip), gpu.
    #[arg(long, default_value = "cpu", value_parser = parse_sorts, conflicts_with = "converge")]
    sorts: List<SortMode>,
    /// Emissions to sweep, comma-separated: uniform (the paper's), aimed.
    #[arg(long, default_value = "uniform", value_parser = parse_emits, conflicts_with = "converge")]
    emits: List<Emission>,
    /// Scene file (TOML); without it, the built-in pool.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// The built-in pool's light (not with --scene).
    #[arg(long, value_enum, conflicts_with = "scene")]
    light: Option<LightChoice>,
    /// The settings every cell, pass or frame starts from, over the scene
    /// file's `[render]` section, as for `render`; the sweep's axes
    /// (--sizes, --depths, --gathers, --sorts, --emits) replace their own.
    #[command(flatten)]
    settings: RenderOverrides,
    /// Timed frames per cell, after the warm-up frames.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "converge")]
    frames: u32,
    /// Warm-up frames per cell (the first one compiles the shaders).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "converge")]
    warmup: u32,
    /// A cell whose first frame takes longer than this is not repeated, and
    /// larger maps of its gather and depth are skipped ("—").
    #[arg(long = "budget-s", default_value_t = 20.0, value_parser = parse_budget, conflicts_with = "converge")]
    budget_s: f64,
    /// Repeats of each standalone sort, and of each transfer (--transfer).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "converge")]
    repeats: u32,
    /// The bus round trip in isolation instead of the sweep.
    #[arg(long, conflicts_with = "converge")]
    transfer: bool,
    /// What a frame of an animation costs with simulated water (the
    /// simulation's steps and the frame), per depth of --depths, at
    /// --photons (default 256) and --size, for --frames frames at 24 fps.
    #[arg(long, conflicts_with_all = ["converge", "transfer"])]
    animate: bool,
    /// A progressive render's error against --reference as it converges
    /// (instead of the sweep), with the settings `caustics render` uses for
    /// the scene and its irradiance output.
    #[arg(long, requires = "reference")]
    converge: bool,
    /// --converge: the exact irradiance of the scene (EXR), at the render's
    /// size or an integer multiple of it.
    #[arg(long, requires = "converge")]
    reference: Option<PathBuf>,
    /// --converge: stop before a pass would end after this many seconds
    /// [default: 60].
    #[arg(long, requires = "converge", value_parser = super::render::parse_seconds)]
    seconds: Option<f64>,
    /// --converge: stop after this many passes.
    #[arg(long, requires = "converge", value_parser = clap::value_parser!(u32).range(1..))]
    passes: Option<u32>,
    /// Write every figure as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write one row per cell (or per point of --converge) as CSV.
    #[arg(long, conflicts_with_all = ["transfer", "animate"])]
    csv: Option<PathBuf>,
    /// Plot fps against photon-map size (or --converge: the error against
    /// time), log scales, to a PNG.
    #[arg(long, conflicts_with_all = ["transfer", "animate"])]
    plot: Option<PathBuf>,
    /// Run under the validation layer (slower; for checking, not timing).
    #[arg(long)]
    validate: bool,
}

/// A comma-separated list (a newtype, so clap takes it as one value).
#[derive(Clone, Debug)]
pub struct List<T>(Vec<T>);

fn parse_list<T>(
    s: &str,
    what: &str,
    example: &str,
    item: impl Fn(&str) -> Option<T>,
) -> Result<List<T>, String> {
    let parts: Vec<&str> = s
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .collect();
    if parts.is_empty() {
        return Err(format!("the {what} list is empty; give e.g. {example}"));
    }
    parts
        .iter()
        .map(|p| item(p).ok_or_else(|| format!("{p:?} is not a valid {what}; give e.g. {example}")))
        .collect::<Result<Vec<T>, String>>()
        .map(List)
}

fn parse_sizes(s: &str) -> Result<List<u32>, String> {
    parse_list(s, "size", "64,128,256", |p| {
        p.parse::<u32>().ok().filter(|&n| n > 0)
    })
}

fn parse_depths(s: &str) -> Result<List<u32>, String> {
    use caustics::limits::{Limit, TraceDepth};
    let what = format!("depth ({})", TraceDepth::HINT);
    parse_list(s, &what, "1,2", |p| {
        p.parse::<u32>().ok().filter(|d| TraceDepth::contains(*d))
    })
}

/// A list of a mode, by the names its `ValueEnum` gives it.
fn parse_modes<T: clap::ValueEnum>(s: &str, what: &str, example: &str) -> Result<List<T>, String> {
    parse_list(s, what, example, |p| T::from_str(p, true).ok())
}

fn parse_gathers(s: &str) -> Result<List<GatherMode>, String> {
    parse_modes(s, "gather", "naive,sorted,grid")
}

fn parse_sorts(s: &str) -> Result<List<SortMode>, String> {
    parse_modes(s, "sort", "cpu,gpu")
}

fn parse_emits(s: &str) -> Result<List<Emission>, String> {
    parse_modes(s, "emission", "uniform,aimed")
}

fn parse_budget(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(b) if b.is_finite() && b > 0.0 => Ok(b),
        _ => Err(format!(
            "{s:?} is not a time budget; use a positive number of seconds"
        )),
    }
}

fn progress_bar(total: usize) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar
}

/// The outputs asked for, claimed before any work so that an unwritable path
/// fails before minutes of it; written to their temporaries as reports come
/// and renamed together at the end.
struct Outputs {
    json: Option<PendingOutput>,
    csv: Option<PendingOutput>,
    plot: Option<PendingOutput>,
}

impl Outputs {
    fn claim(args: &BenchArgs) -> anyhow::Result<Self> {
        let outputs = Self {
            json: args.json.as_deref().map(PendingOutput::new).transpose()?,
            csv: args.csv.as_deref().map(PendingOutput::new).transpose()?,
            plot: args.plot.as_deref().map(PendingOutput::png).transpose()?,
        };
        let claimed = outputs.claimed();
        PendingOutput::check_distinct(&claimed)?;
        Ok(outputs)
    }

    fn claimed(&self) -> Vec<&PendingOutput> {
        [&self.json, &self.csv, &self.plot]
            .into_iter()
            .flatten()
            .collect()
    }

    /// A report with JSON only (its mode refuses --csv and --plot).
    fn write_json(&mut self, json: &[u8]) -> anyhow::Result<()> {
        if let Some(out) = &mut self.json {
            out.write(json)?;
        }
        Ok(())
    }

    /// A report into each output asked for.
    fn write_report(
        &mut self,
        json: &[u8],
        csv: &str,
        plot: impl FnOnce(u32, u32) -> caustics::Result<Vec<u8>>,
    ) -> anyhow::Result<()> {
        self.write_json(json)?;
        if let Some(out) = &mut self.csv {
            out.write(csv.as_bytes())?;
        }
        if let Some(out) = &mut self.plot {
            let (w, h) = (900, 600);
            out.write_png(w, h, &plot(w, h)?)?;
        }
        Ok(())
    }

    /// Every output only once all of them are written.
    fn commit(self) -> anyhow::Result<()> {
        for out in [self.json, self.csv, self.plot].into_iter().flatten() {
            out.commit()?;
        }
        Ok(())
    }
}

type Progress<'a> = dyn FnMut(usize, usize, &str) + 'a;

pub fn bench(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    let (scene, file) = load_scene(args.scene.as_deref(), args.light)?;
    let overrides = args.settings.over(&file);
    let base = Settings::with(&overrides);
    base.validate().map_err(caustics::Error::from)?;
    // Installed first: each output's temporary is registered before it exists.
    super::interrupt::install(false);
    let mut outputs = Outputs::claim(args)?;

    let ctx = Context::new(&ContextOptions {
        validation: args.validate,
        ..Default::default()
    })?;
    let log = ctx.validation_log();
    let mut bar: Option<ProgressBar> = None;
    let mut progress = |done: usize, total: usize, label: &str| {
        let b = bar.get_or_insert_with(|| progress_bar(total));
        b.set_position(done as u64);
        b.set_message(label.to_string());
    };
    let markdown = if args.converge {
        let aov = overrides.aov;
        converge(args, &ctx, &scene, &base, aov, &mut progress, &mut outputs)?
    } else if args.animate {
        animate(args, &ctx, &scene, &overrides, &mut progress, &mut outputs)?
    } else if args.transfer {
        transfer(args, &ctx, &scene, &base, &mut progress, &mut outputs)?
    } else {
        sweep(args, &ctx, &scene, base, &mut progress, &mut outputs)?
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    print!("{markdown}");
    drop(ctx);
    outputs.commit()?;
    Ok(super::validation_verdict(args.validate, &log))
}

/// `--converge`: the error against a reference image as passes add up.
fn converge(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    base: &Settings,
    aov: Option<caustics::Output>,
    progress: &mut Progress<'_>,
    outputs: &mut Outputs,
) -> anyhow::Result<String> {
    let reference_path = args.reference.as_deref().expect("clap requires it");
    let reference = ReferenceImage::load(reference_path)?;
    // The quantity the reference holds: the merged flags' and scene file's
    // output if either gives one, else the exact-answer scenes' irradiance.
    let settings = &Settings {
        output: aov.unwrap_or(caustics::Output::Irradiance),
        ..base.clone()
    };
    let budget = Budget {
        passes: args.passes,
        seconds: Some(args.seconds.unwrap_or(60.0)),
    };
    let file_name = |p: &std::path::Path| {
        p.file_name()
            .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
    };
    let scene_name = args
        .scene
        .as_deref()
        .map_or("the built-in pool".to_string(), file_name);
    let names = (scene_name.as_str(), file_name(reference_path));
    let names = (names.0, names.1.as_str());
    let report = run_converge(ctx, scene, settings, &reference, budget, names, |p| {
        progress(
            0,
            1,
            &format!(
                "{} passes, {:.1} s, rel. L1 {:.2} %",
                p.passes,
                p.wall_s,
                100.0 * p.error.relative_l1
            ),
        );
    })?;
    outputs.write_report(
        &serde_json::to_vec_pretty(&report)?,
        &report.csv(),
        |w, h| write_converge_plot(&report, w, h),
    )?;
    Ok(report.markdown())
}

/// `--animate`: the simulation and the frames of an animation.
fn animate(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    overrides: &RenderOverrides,
    progress: &mut Progress<'_>,
    outputs: &mut Outputs,
) -> anyhow::Result<String> {
    // An animation's frame is a pass of an interactive size: 256² photons
    // unless the flag says otherwise (a scene file's photons are for renders).
    let settings = Settings {
        photon_map_side: args
            .settings
            .photons
            .map_or(AnimateConfig::DEFAULT_PHOTON_MAP_SIDE, |p| p.0),
        ..Settings::with(overrides)
    };
    let config = AnimateConfig {
        depths: args.depths.0.clone(),
        frames: args.frames,
        fps: 24.0,
    };
    let report = run_animate(ctx, scene, &settings, &config, progress)?;
    outputs.write_json(&serde_json::to_vec_pretty(&report)?)?;
    Ok(report.markdown())
}

/// `--transfer`: the bus round trip in isolation.
fn transfer(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    base: &Settings,
    progress: &mut Progress<'_>,
    outputs: &mut Outputs,
) -> anyhow::Result<String> {
    let config = TransferConfig {
        sizes: args
            .sizes
            .clone()
            .map_or(TransferConfig::default().sizes, |l| l.0),
        repeats: args.repeats,
        width: base.size.width,
        height: base.size.height,
        depth: base.trace_depth,
        ..TransferConfig::default()
    };
    let report = run_transfer(ctx, scene, &config, base, progress)?;
    outputs.write_json(&serde_json::to_vec_pretty(&report)?)?;
    Ok(report.markdown())
}

/// The sweep behind the paper's tables.
fn sweep(
    args: &BenchArgs,
    ctx: &Arc<Context>,
    scene: &Scene,
    base: Settings,
    progress: &mut Progress<'_>,
    outputs: &mut Outputs,
) -> anyhow::Result<String> {
    let config = SweepConfig {
        sizes: args
            .sizes
            .clone()
            .map_or_else(|| vec![64, 128, 256, 512], |l| l.0),
        depths: args.depths.0.clone(),
        gathers: args.gathers.0.clone(),
        sorts: args.sorts.0.clone(),
        emits: args.emits.0.clone(),
        pass2: base.pass2,
        width: base.size.width,
        height: base.size.height,
        base,
        frames: args.frames,
        warmup: args.warmup,
        budget_s: args.budget_s,
        sort_repeats: args.repeats,
    };
    let report = run_sweep(ctx, scene, &config, progress)?;
    outputs.write_report(
        &serde_json::to_vec_pretty(&report)?,
        &report.csv(),
        |w, h| write_plot(&report, w, h),
    )?;
    Ok(report.markdown())
}
