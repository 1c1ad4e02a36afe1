//! The simulated water on the device: three layers of the grid (previous,
//! current, next) stepped by glsl/water_step.comp, drops added by
//! glsl/water_drop.comp, and after the steps of a frame the bounds of the
//! current layer (glsl/water_bounds.comp) that keep the root finder exact.
//! The passes read the current layer as texels (glsl/water_grid.glsl).

use super::WORKGROUP_SIDE;
use crate::abi::{WaterDropParams, WaterStepParams, WATER_GRID_HEADER};
use crate::error::{Error, Result};
use crate::gpu::{
    Access, Barrier, Binding, Buffer, BufferUsage, ComputePipeline, Context, MemoryKind,
    TexelFormat,
};
use crate::scene::simulation::sampled_waves;
use crate::scene::{Simulation, Water};
use crate::shaders;
use std::sync::Arc;

const HEADER: usize = WATER_GRID_HEADER as usize;
/// The most steps a simulation takes from its start: minutes of device time
/// on lavapipe at 256², not a hang.
pub const MAX_STEPS: u64 = 1_000_000;

pub struct WaterSim {
    water: Water,
    sim: Simulation,
    step: ComputePipeline,
    drop: ComputePipeline,
    bounds: ComputePipeline,
    /// Three layers; `current` is the state at `time()`, `current + 2`
    /// (mod 3) the one a step before.
    layers: [Buffer; 3],
    current: usize,
    side: u32,
    dt: f32,
    start: f32,
    steps: u64,
    ctx: Arc<Context>,
}

impl WaterSim {
    /// The simulation started at time 0 (or `time`, if earlier) from the
    /// sines sampled then and a step before, so the waves start moving as
    /// the sines do, and stepped to `time`: a render at time t shows the
    /// drops that fell before t.
    pub fn new(ctx: &Arc<Context>, water: &Water, time: f32) -> Result<Self> {
        let sim = water.simulation.clone().expect("a simulated water");
        let side = sim.resolution;
        let bytes = (HEADER + (side * side) as usize) as u64 * 4;
        let layer = |name: &str| {
            Buffer::with_texel_view(
                ctx,
                name,
                bytes,
                BufferUsage::STORAGE | BufferUsage::TRANSFER_DST | BufferUsage::TRANSFER_SRC,
                TexelFormat::R32Uint,
            )
        };
        let pipeline = |name: &str, spirv: &[u8]| ComputePipeline::new(ctx, name, spirv, &[]);
        let dt = sim
            .stable_step(water)
            .map_err(|e| Error::InvalidSettings(format!("the water simulation's {e}")))?;
        let mut this = Self {
            step: pipeline("water_step", shaders::WATER_STEP)?,
            drop: pipeline("water_drop", shaders::WATER_DROP)?,
            bounds: pipeline("water_bounds", shaders::WATER_BOUNDS)?,
            layers: [
                layer("water grid 0")?,
                layer("water grid 1")?,
                layer("water grid 2")?,
            ],
            current: 1,
            side,
            dt,
            start: time.min(0.0),
            steps: 0,
            water: water.clone(),
            sim,
            ctx: ctx.clone(),
        };
        this.upload_initial()?;
        this.advance_to(time)?;
        Ok(this)
    }

    /// The simulation's time, s.
    pub fn time(&self) -> f32 {
        (self.start as f64 + self.steps as f64 * self.dt as f64) as f32
    }

    pub fn time_step(&self) -> f32 {
        self.dt
    }

    pub fn side(&self) -> u32 {
        self.side
    }

    /// The layer the passes read: the state at `time()`.
    pub fn current(&self) -> &Buffer {
        &self.layers[self.current]
    }

    /// Steps until the simulation's time is the last step at or before
    /// `time`, adding the drops that fall on the way, then updates the
    /// bounds. A time before the current one starts over from the sines.
    pub fn advance_to(&mut self, time: f32) -> Result<()> {
        if time < self.time() {
            self.start = self.start.min(time);
            self.steps = 0;
            self.upload_initial()?;
        }
        let work = self
            .sim
            .work_between(&self.water, self.start, time)
            .and_then(|w| w.check().map(|_| w))
            .map_err(Error::InvalidSettings)?;
        let target = ((time as f64 - self.start as f64) / self.dt as f64 + 1e-6).floor();
        debug_assert!(target <= work.steps + 1.0);
        if target > MAX_STEPS as f64 {
            return Err(Error::InvalidSettings(format!(
                "the water simulation would need {target:.3e} steps of {:.3e} s to reach \
                 t = {time} s (at most {MAX_STEPS}); use an earlier --time, or a coarser \
                 grid or a larger step",
                self.dt
            )));
        }
        self.steps_to(target as u64)
    }

    /// A drop at `centre` (m, on the water), falling in the next step: the
    /// rain's amplitude and radius, or 1 cm and two grid spacings without
    /// rain. Returns it.
    pub fn add_drop(&mut self, centre: glam::Vec2) -> crate::scene::Drop {
        let spacing = self.sim.spacing(&self.water);
        let (amplitude, radius) = self
            .sim
            .rain
            .map_or((0.01, 2.0 * spacing.0.max(spacing.1)), |r| {
                (r.amplitude, r.radius)
            });
        let drop = crate::scene::Drop {
            centre,
            time: self.time() + 0.5 * self.dt,
            amplitude,
            radius,
        };
        self.sim.drops.push(drop);
        drop
    }

    /// Runs `count` more steps.
    pub fn step_by(&mut self, count: u64) -> Result<()> {
        self.steps_to(self.steps + count)
    }

    /// Steps to `target` steps from the start, then (if it stepped) updates
    /// the bounds.
    fn steps_to(&mut self, target: u64) -> Result<()> {
        if self.steps >= target {
            return Ok(());
        }
        // Recorded in batches so that a long jump is not one huge command buffer.
        while self.steps < target {
            let batch = (target - self.steps).min(512);
            let from = self.time();
            let drops = self.sim.drops_between(
                &self.water,
                from,
                (self.start as f64 + (self.steps + batch) as f64 * self.dt as f64) as f32,
            );
            let (dx, dy) = self.sim.spacing(&self.water);
            let speed = self.sim.wave_speed(self.water.rest_height);
            let half_damping = 0.5 * self.sim.damping * self.dt;
            let step_params = WaterStepParams {
                side: self.side,
                cx: (speed * self.dt / dx).powi(2),
                cy: (speed * self.dt / dy).powi(2),
                keep: ((1.0 - half_damping as f64) / (1.0 + half_damping as f64)) as f32,
                scale: (1.0 / (1.0 + half_damping as f64)) as f32,
                ..Default::default()
            };
            let groups = self.side.div_ceil(WORKGROUP_SIDE);
            let mut current = self.current;
            let mut drop_at = 0;
            let first_step = self.steps;
            let (start, dt) = (self.start as f64, self.dt as f64);
            let layers = &self.layers;
            let (step, drop) = (&self.step, &self.drop);
            let side = self.side;
            let water = &self.water;
            self.ctx.submit_and_wait(|rec| {
                rec.barrier(&[Barrier::memory(
                    Access::ComputeShaderRead,
                    Access::ComputeShaderWrite,
                )]);
                for k in 0..batch {
                    let step_end = start + (first_step + k + 1) as f64 * dt;
                    while drop_at < drops.len() && (drops[drop_at].time as f64) < step_end {
                        let d = drops[drop_at];
                        let centre = (d.centre - water.min) / glam::Vec2::new(dx, dy);
                        let sigma = glam::Vec2::new(d.radius / dx, d.radius / dy);
                        let params = WaterDropParams {
                            side,
                            amplitude: d.amplitude,
                            centre: centre.into(),
                            falloff: (0.5 / (sigma * sigma)).into(),
                            ..Default::default()
                        };
                        rec.bind(
                            drop,
                            &[
                                ("Current", Binding::Buffer(&layers[current])),
                                ("Previous", Binding::Buffer(&layers[(current + 2) % 3])),
                            ],
                            bytemuck::bytes_of(&params),
                        );
                        rec.dispatch(groups, groups, 1);
                        rec.barrier(&[Barrier::memory(
                            Access::ComputeShaderWrite,
                            Access::ComputeShaderWrite,
                        )]);
                        drop_at += 1;
                    }
                    let next = (current + 1) % 3;
                    rec.bind(
                        step,
                        &[
                            ("Previous", Binding::Buffer(&layers[(current + 2) % 3])),
                            ("Current", Binding::Buffer(&layers[current])),
                            ("Next", Binding::Buffer(&layers[next])),
                        ],
                        bytemuck::bytes_of(&step_params),
                    );
                    rec.dispatch(groups, groups, 1);
                    rec.barrier(&[Barrier::memory(
                        Access::ComputeShaderWrite,
                        Access::ComputeShaderWrite,
                    )]);
                    current = next;
                }
                Ok(())
            })?;
            self.current = current;
            self.steps += batch;
        }
        self.update_bounds()
    }

    /// The sines at the start and a step before, as control points, and the
    /// bounds of the start.
    fn upload_initial(&mut self) -> Result<()> {
        let n = self.side;
        let now = sampled_waves(&self.water, n, self.start);
        let mut before = sampled_waves(&self.water, n, self.start - self.dt);
        // The grid's sines need not average to zero over its nodes; a step
        // that changed the mean would be a mean vertical velocity, which the
        // walls keep for ever: the volume would drift.
        let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
        let drift = (mean(&before) - mean(&now)) as f32;
        for v in &mut before {
            *v -= drift;
        }
        let layer_bytes = self.layers[0].size();
        let mut staging = Buffer::new(
            &self.ctx,
            "water grid upload",
            2 * layer_bytes,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )?;
        let mut words = vec![0.0f32; 2 * (HEADER + (n * n) as usize)];
        let half = words.len() / 2;
        words[HEADER..half].copy_from_slice(&now);
        words[half + HEADER..].copy_from_slice(&before);
        staging.write(&words)?;
        self.current = 1;
        let (cur, prev) = (&self.layers[1], &self.layers[0]);
        self.ctx.submit_and_wait(|rec| {
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderRead,
                Access::TransferWrite,
            )]);
            rec.copy_buffer_region(&staging, 0, cur, 0, layer_bytes);
            rec.copy_buffer_region(&staging, layer_bytes, prev, 0, layer_bytes);
            rec.barrier(&[Barrier::memory(
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            )]);
            Ok(())
        })?;
        self.update_bounds()
    }

    fn update_bounds(&self) -> Result<()> {
        let grid = self.current();
        let groups = self.side.div_ceil(WORKGROUP_SIDE);
        self.ctx.submit_and_wait(|rec| {
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::TransferWrite,
            )]);
            rec.update_buffer(grid, &[0; HEADER]);
            rec.barrier(&[Barrier::memory(
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            )]);
            rec.bind(
                &self.bounds,
                &[("Grid", Binding::Buffer(grid))],
                bytemuck::bytes_of(&self.side),
            );
            rec.dispatch(groups, groups, 1);
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            )]);
            Ok(())
        })?;
        Ok(())
    }
}
