//! `caustics bench --animate`: what a frame of an animation with simulated
//! water costs: the simulation's steps between frames (each step and the
//! bounds after them) and the frame's pass and readback, per trace depth.

use super::Machine;
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::render::{Renderer, Settings};
use crate::scene::Scene;
use serde::Serialize;
use std::fmt::Write;
use std::sync::Arc;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct AnimateConfig {
    pub depths: Vec<u32>,
    pub frames: u32,
    pub fps: f64,
}

impl AnimateConfig {
    /// The photon-map side of a frame unless given: a frame of an animation
    /// is one pass at an interactive size.
    pub const DEFAULT_PHOTON_MAP_SIDE: u32 = 256;
}

#[derive(Clone, Debug, Serialize)]
pub struct AnimateRow {
    pub depth: u32,
    pub grid_side: u32,
    pub steps_per_frame: f64,
    /// Medians over the frames, ms.
    pub step_ms: f64,
    pub simulate_ms: f64,
    pub pass_ms: f64,
    pub frame_ms: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct AnimateReport {
    pub machine: Machine,
    pub config: AnimateConfig,
    pub width: u32,
    pub height: u32,
    pub photon_map_side: u32,
    pub rows: Vec<AnimateRow>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Frames at `config.fps` after one untimed frame; the scene must have a
/// simulated water.
pub fn run_animate(
    ctx: &Arc<Context>,
    scene: &Scene,
    base: &Settings,
    config: &AnimateConfig,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<AnimateReport> {
    if scene.water.as_ref().is_none_or(|w| w.simulation.is_none()) {
        return Err(Error::InvalidSettings(
            "bench --animate needs a scene with a [water.simulation], e.g. --scene \
             scenes/pool-rain.toml"
                .into(),
        ));
    }
    let mut rows = Vec::new();
    for (k, &depth) in config.depths.iter().enumerate() {
        progress(k, config.depths.len(), &format!("animate, depth {depth}"));
        let settings = Settings {
            trace_depth: depth,
            ..base.clone()
        };
        let mut renderer = Renderer::new(ctx, scene, &settings)?;
        let (mut simulate, mut pass, mut steps) = (Vec::new(), Vec::new(), Vec::new());
        for frame in 0..=config.frames {
            let time = settings.time as f64 + (frame + 1) as f64 / config.fps;
            let before = renderer.water_sim().map_or(0.0, |s| s.time());
            let start = Instant::now();
            renderer.set_time(time as f32)?;
            let simulated = start.elapsed().as_secs_f64() * 1e3;
            let sim = renderer.water_sim().expect("checked above");
            let stepped = ((sim.time() - before) / sim.time_step()).round() as f64;
            let start = Instant::now();
            renderer.reset();
            renderer.add_pass()?;
            renderer.frame()?;
            let passed = start.elapsed().as_secs_f64() * 1e3;
            if frame > 0 {
                simulate.push(simulated);
                pass.push(passed);
                steps.push(stepped);
            }
        }
        let simulate_ms = median(simulate.clone());
        let steps_per_frame = steps.iter().sum::<f64>() / steps.len() as f64;
        rows.push(AnimateRow {
            depth,
            grid_side: renderer.water_sim().expect("checked above").side(),
            steps_per_frame,
            step_ms: simulate_ms / steps_per_frame.max(1.0),
            simulate_ms,
            pass_ms: median(pass.clone()),
            frame_ms: median(simulate.iter().zip(&pass).map(|(a, b)| a + b).collect()),
        });
    }
    Ok(AnimateReport {
        machine: Machine::of(ctx),
        config: config.clone(),
        width: base.size.width,
        height: base.size.height,
        photon_map_side: base.photon_map_side,
        rows,
    })
}

impl AnimateReport {
    pub fn markdown(&self) -> String {
        let mut out = format!(
            "{}; {}×{}, {}² photons, {} fps, medians of {} frames\n\n",
            self.machine,
            self.width,
            self.height,
            self.photon_map_side,
            self.config.fps,
            self.config.frames
        );
        let _ = writeln!(
            out,
            "| depth | grid | steps a frame | ms a step | simulation ms | pass + readback ms | frame ms |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        for r in &self.rows {
            let _ = writeln!(
                out,
                "| {} | {1}×{1} | {2:.1} | {3:.3} | {4:.2} | {5:.1} | {6:.1} |",
                r.depth,
                r.grid_side,
                r.steps_per_frame,
                r.step_ms,
                r.simulate_ms,
                r.pass_ms,
                r.frame_ms
            );
        }
        out
    }
}
