//! `caustics bench --converge`: how a progressive render approaches an
//! exact answer. The render's irradiance output is compared with a
//! reference image of the same scene (e.g. `tests/data/pool-floor_E_512.exr`)
//! after 1, 2, 4, 8, … passes and at the end: per-pixel relative L1
//! (mean |E − E_ref| / mean E_ref), relative RMSE and the ratio of means,
//! against the wall time since the start (setup included, the error's own
//! computation and its readbacks excluded) and the photons traced.

use super::Machine;
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::render::ModeName;
use crate::render::{Budget, Renderer, Settings};
use crate::scene::Scene;
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// An irradiance image to compare with, one value a pixel (the mean of the
/// colour channels), row-major, top row first.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    pub values: Vec<f64>,
}

impl ReferenceImage {
    /// Reads a floating-point EXR and checks that it can be an exact
    /// answer: float channels (an 8- or 16-bit image is tone-mapped or
    /// quantised, not a measurement), every value finite and not negative,
    /// and a mean above zero (the errors are relative to it).
    pub fn load(path: &Path) -> Result<Self> {
        let refuse = |why: String| {
            Error::InvalidSettings(format!(
                "the reference {} {why}; give a linear float EXR of the quantity rendered \
                 (e.g. `caustics render --aov irradiance --out ref.exr`)",
                path.display()
            ))
        };
        crate::files::check_input(path).map_err(refuse)?;
        let decoded = image::open(path).map_err(|e| refuse(format!("cannot be read ({e})")))?;
        if !matches!(
            decoded.color(),
            image::ColorType::Rgb32F | image::ColorType::Rgba32F
        ) {
            return Err(refuse(format!(
                "holds {:?} pixels, not float ones",
                decoded.color()
            )));
        }
        let image = decoded.into_rgb32f();
        let bad = image
            .pixels()
            .filter(|p| !p.0.iter().all(|c| c.is_finite() && *c >= 0.0))
            .count();
        if bad > 0 {
            return Err(refuse(format!(
                "has {bad} pixel(s) that are negative or not finite numbers"
            )));
        }
        if !image.pixels().any(|p| p.0.iter().any(|c| *c > 0.0)) {
            return Err(refuse("is black everywhere (its mean is 0)".into()));
        }
        let values = image
            .pixels()
            .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
            .collect();
        Ok(Self {
            width: image.width(),
            height: image.height(),
            values,
        })
    }

    /// The reference at `width` × `height`: itself, or box-averaged by an
    /// integer factor (each of its pixels is already a box average, so the
    /// smaller image is exact too).
    pub fn at_size(&self, width: u32, height: u32) -> Result<Self> {
        if (width, height) == (self.width, self.height) {
            return Ok(self.clone());
        }
        let fits = width > 0
            && height > 0
            && self.width.is_multiple_of(width)
            && self.height.is_multiple_of(height)
            && self.width / width == self.height / height;
        if !fits {
            return Err(Error::InvalidSettings(format!(
                "the reference is {}x{} and the render {width}x{height}; render at the \
                 reference's size or at an integer fraction of it",
                self.width, self.height
            )));
        }
        let f = (self.width / width) as usize;
        let mut values = vec![0.0; width as usize * height as usize];
        for (i, v) in self.values.iter().enumerate() {
            let (x, y) = (i % self.width as usize, i / self.width as usize);
            values[(y / f) * width as usize + x / f] += v / (f * f) as f64;
        }
        Ok(Self {
            width,
            height,
            values,
        })
    }

    /// The error of `image` (rgba, one texel a pixel) against this.
    pub fn error_of(&self, image: &[[f32; 4]]) -> ImageError {
        let n = self.values.len().max(1) as f64;
        let mean_ref = self.values.iter().sum::<f64>() / n;
        let (mut sum, mut abs, mut sq) = (0.0, 0.0, 0.0);
        for (p, &r) in image.iter().zip(&self.values) {
            let e = (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0;
            sum += e;
            abs += (e - r).abs();
            sq += (e - r) * (e - r);
        }
        ImageError {
            relative_l1: abs / n / mean_ref,
            relative_rmse: (sq / n).sqrt() / mean_ref,
            mean_ratio: sum / n / mean_ref,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ImageError {
    /// mean |E − E_ref| / mean E_ref.
    pub relative_l1: f64,
    /// sqrt(mean (E − E_ref)²) / mean E_ref.
    pub relative_rmse: f64,
    /// mean E / mean E_ref.
    pub mean_ratio: f64,
}

/// One point of the curve.
#[derive(Clone, Debug, Serialize)]
pub struct ConvergePoint {
    pub passes: u32,
    pub photons: u64,
    pub wall_s: f64,
    pub gather_radius: f32,
    #[serde(flatten)]
    pub error: ImageError,
}

#[derive(Clone, Debug, Serialize)]
pub struct ConvergeReport {
    pub machine: Machine,
    pub scene: String,
    pub reference: String,
    pub photon_map_side: u32,
    pub width: u32,
    pub height: u32,
    pub gather: String,
    pub sort: String,
    pub emit: String,
    pub estimator: String,
    pub epsilon: f32,
    pub alpha: f32,
    pub points: Vec<ConvergePoint>,
}

/// Renders `scene` progressively (its irradiance) within `budget`,
/// measuring the error after every power-of-two pass count and at the end.
pub fn run_converge(
    ctx: &Arc<Context>,
    scene: &Scene,
    settings: &Settings,
    reference: &ReferenceImage,
    budget: Budget,
    names: (&str, &str),
    mut progress: impl FnMut(&ConvergePoint),
) -> Result<ConvergeReport> {
    let start = Instant::now();
    let settings = settings.clone();
    let reference = reference.at_size(settings.size.width, settings.size.height)?;
    let mut renderer = Renderer::new(ctx, scene, &settings)?;
    // The error's own cost (readbacks, sums) is kept out of the wall time.
    let mut excluded_s = 0.0;
    let mut points = Vec::new();
    let mut measure = |renderer: &Renderer, excluded_s: &mut f64| -> Result<()> {
        let wall_s = start.elapsed().as_secs_f64() - *excluded_s;
        let clock = Instant::now();
        let frame = renderer.frame()?;
        let point = ConvergePoint {
            passes: renderer.passes(),
            photons: frame.stats.photons.emitted,
            wall_s,
            gather_radius: frame.stats.progressive.final_gather_radius,
            error: reference.error_of(&frame.radiance),
        };
        progress(&point);
        points.push(point);
        *excluded_s += clock.elapsed().as_secs_f64();
        Ok(())
    };
    renderer.reset();
    let mut last_measured = 0;
    loop {
        let elapsed_s = start.elapsed().as_secs_f64() - excluded_s;
        if !budget.allows_another(renderer.passes(), elapsed_s, renderer.next_pass_seconds()) {
            break;
        }
        renderer.add_pass()?;
        let n = renderer.passes();
        if n.is_power_of_two() {
            measure(&renderer, &mut excluded_s)?;
            last_measured = n;
        }
    }
    if renderer.passes() != last_measured {
        measure(&renderer, &mut excluded_s)?;
    }
    Ok(ConvergeReport {
        machine: Machine::of(ctx),
        scene: names.0.into(),
        reference: names.1.into(),
        photon_map_side: settings.photon_map_side,
        width: settings.size.width,
        height: settings.size.height,
        gather: settings.gather.name(),
        // As the renderer resolved it (`auto` → cpu or gpu).
        sort: renderer.settings().sort.name(),
        emit: settings.emit.name(),
        estimator: settings.estimator.name(),
        epsilon: settings.gather_radius_fraction,
        alpha: settings.alpha,
        points,
    })
}

impl ConvergeReport {
    pub fn markdown(&self) -> String {
        let m = &self.machine;
        let mut out = format!(
            "Convergence of {} against {} on {} ({}; CPU {}, {} cores)\n\n\
             {}x{}, {}² photons a pass, {} gather, {} sort, {} emission, {}, ε {}, α {:.3}\n\n\
             | passes | photons | wall s | radius | rel. L1 | rel. RMSE | mean / ref |\n\
             |---:|---:|---:|---:|---:|---:|---:|\n",
            self.scene,
            self.reference,
            m.device,
            m.driver,
            m.cpu,
            m.cpu_cores,
            self.width,
            self.height,
            self.photon_map_side,
            self.gather,
            self.sort,
            self.emit,
            self.estimator,
            self.epsilon,
            self.alpha
        );
        for p in &self.points {
            let _ = writeln!(
                out,
                "| {} | {:.3e} | {:.2} | {:.5} | {:.2} % | {:.2} % | {:.4} |",
                p.passes,
                p.photons as f64,
                p.wall_s,
                p.gather_radius,
                100.0 * p.error.relative_l1,
                100.0 * p.error.relative_rmse,
                p.error.mean_ratio
            );
        }
        out
    }

    /// One row a point, the header first; the machine in columns.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "passes,photons,wall_s,gather_radius,relative_l1,relative_rmse,mean_ratio,\
             photon_map_side,width,height,gather,sort,emit,estimator,epsilon,alpha,device,driver,cpu\n",
        );
        let m = &self.machine;
        let quote = |s: &str| format!("\"{}\"", s.replace('"', "'"));
        for p in &self.points {
            let _ = writeln!(
                out,
                "{},{},{:.4},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{},{},{:.4},{},{},{}",
                p.passes,
                p.photons,
                p.wall_s,
                p.gather_radius,
                p.error.relative_l1,
                p.error.relative_rmse,
                p.error.mean_ratio,
                self.photon_map_side,
                self.width,
                self.height,
                self.gather,
                self.sort,
                self.emit,
                self.estimator,
                self.epsilon,
                self.alpha,
                quote(&m.device),
                quote(&m.driver),
                quote(&m.cpu)
            );
        }
        out
    }
}
