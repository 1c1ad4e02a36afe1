//! A simulated water surface: an N×N height field over the water's extent,
//! stepped by the damped wave equation h_tt = c²∇²h − γ·h_t with reflecting
//! walls, started from the sines sampled onto the grid and disturbed by
//! drops (given, or rain from a seed). The device steps it
//! (`render::water_sim`); the surface the rays meet is the bicubic B-spline
//! over the grid (glsl/water_grid.glsl), whose control points these are.

use super::{Water, GRAVITY};
use crate::sampling::Rng;
use glam::Vec2;

/// The grid side's range.
pub const MIN_GRID_SIDE: u32 = 8;
pub const MAX_GRID_SIDE: u32 = 1024;

#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// Nodes per side (N × N over the water's extent, at the cells' centres).
    pub resolution: u32,
    /// γ, 1/s: 0 keeps the energy.
    pub damping: f32,
    /// c, m/s; `None`: the shallow-water speed √(g·depth).
    pub speed: Option<f32>,
    /// The time step, s; `None`: half the largest stable one.
    pub step: Option<f32>,
    pub drops: Vec<Drop>,
    pub rain: Option<Rain>,
}

/// A Gaussian bump h += A·exp(−r²/(2σ²)) added at `time`, at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drop {
    pub centre: Vec2,
    pub time: f32,
    pub amplitude: f32,
    /// σ, m.
    pub radius: f32,
}

/// Drops at random times (a Poisson process of `rate` a second) and places
/// (uniform over the water), each of `amplitude` and `radius`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rain {
    pub rate: f32,
    pub amplitude: f32,
    pub radius: f32,
    pub seed: u32,
}

impl Simulation {
    /// The wave speed over water of depth `depth`.
    pub fn wave_speed(&self, depth: f32) -> f32 {
        self.speed
            .unwrap_or_else(|| (GRAVITY * depth.max(1e-4)).sqrt())
    }

    /// The largest stable time step (CFL: c·dt·√(1/dx² + 1/dy²) ≤ 1).
    pub fn max_step(&self, water: &Water) -> f32 {
        let (dx, dy) = self.spacing(water);
        1.0 / (self.wave_speed(water.rest_height) * (1.0 / (dx * dx) + 1.0 / (dy * dy)).sqrt())
    }

    /// The step used: the one given, or half the largest stable one.
    pub fn time_step(&self, water: &Water) -> f32 {
        self.step.unwrap_or(0.5 * self.max_step(water))
    }

    /// The step used, refused (with the reason) beyond the CFL limit.
    pub fn stable_step(&self, water: &Water) -> Result<f32, String> {
        let (step, limit) = (self.time_step(water), self.max_step(water));
        if step > 0.0 && step <= limit {
            return Ok(step);
        }
        Err(format!(
            "step {step} s is unstable on this grid (CFL limit {limit:.3e} s for speed \
             {:.3} m/s); give a step below it, or leave it out",
            self.wave_speed(water.rest_height)
        ))
    }

    /// The grid spacing in x and y, m.
    pub fn spacing(&self, water: &Water) -> (f32, f32) {
        let n = self.resolution as f32;
        (
            (water.max.x - water.min.x) / n,
            (water.max.y - water.min.y) / n,
        )
    }

    /// What simulating `water` from `from` to `to` asks of the device
    /// (`SimulationWork`), counted without doing it; drops are counted up
    /// to one past what the budget allows.
    pub fn work_between(
        &self,
        water: &Water,
        from: f32,
        to: f32,
    ) -> Result<SimulationWork, String> {
        let dt = self.stable_step(water)?;
        let steps = ((to as f64 - from as f64) / dt as f64).max(0.0).floor();
        let nodes = self.resolution as u64 * self.resolution as u64;
        let most_drops = (MAX_SIMULATION_WORK / DROP_WORK) as usize + 1;
        let mut drops = self
            .drops
            .iter()
            .filter(|d| d.time >= from && d.time < to)
            .count();
        if let Some(rain) = &self.rain {
            drops += rain
                .drops(water, to)
                .filter(|d| d.time >= from)
                .take(most_drops)
                .count();
        }
        Ok(SimulationWork {
            from,
            to,
            steps,
            nodes,
            drops,
        })
    }

    /// Every drop that falls in [from, to), given and rain, in time order.
    pub fn drops_between(&self, water: &Water, from: f32, to: f32) -> Vec<Drop> {
        let mut drops: Vec<Drop> = self
            .drops
            .iter()
            .filter(|d| d.time >= from && d.time < to)
            .copied()
            .collect();
        if let Some(rain) = &self.rain {
            drops.extend(rain.drops(water, to).filter(|d| d.time >= from));
        }
        drops.sort_by(|a, b| a.time.total_cmp(&b.time));
        drops
    }
}

/// The most a render or an animation may ask of the water simulation, in
/// node updates (steps × nodes, each drop counted as DROP_WORK): about ten
/// minutes on lavapipe (the rates it rests on: docs/limits.md). Past it the
/// work is refused before it starts, with its figures and the fix.
pub const MAX_SIMULATION_WORK: f64 = 2.0e10;
/// A drop's setup, in the node updates that take as long.
pub const DROP_WORK: f64 = 6.0e4;

/// What a span of simulated time costs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationWork {
    pub from: f32,
    pub to: f32,
    pub steps: f64,
    pub nodes: u64,
    pub drops: usize,
}

impl SimulationWork {
    /// Node updates in all.
    pub fn total(&self) -> f64 {
        self.steps * self.nodes as f64 + self.drops as f64 * DROP_WORK
    }

    /// Fails, with the figures and the fix, past MAX_SIMULATION_WORK.
    pub fn check(&self) -> Result<(), String> {
        if self.total() <= MAX_SIMULATION_WORK {
            return Ok(());
        }
        Err(format!(
            "simulating the water from t = {} s to {} s is {:.3e} steps of {} nodes and {} drops, \
             {:.2e} node updates: more than the {MAX_SIMULATION_WORK:.0e} allowed (about ten \
             minutes on lavapipe); use an earlier --time (or fewer frames, a higher --fps), a \
             smaller simulation resolution, or fewer drops",
            self.from,
            self.to,
            self.steps,
            self.nodes,
            if self.drops > (MAX_SIMULATION_WORK / DROP_WORK) as usize {
                format!("over {}", (MAX_SIMULATION_WORK / DROP_WORK) as usize)
            } else {
                self.drops.to_string()
            },
            self.total()
        ))
    }
}

impl Rain {
    /// The rain's drops before `until`, from time 0, the same for a seed.
    fn drops(&self, water: &Water, until: f32) -> impl Iterator<Item = Drop> + '_ {
        let mut rng = Rng::new(self.seed, 0x5241_494E);
        let (min, size) = (water.min, water.max - water.min);
        let mut time = 0.0f32;
        let rate = self.rate;
        std::iter::from_fn(move || {
            time += -(1.0 - rng.next_f32()).ln() / rate;
            (time < until).then(|| Drop {
                centre: min + size * Vec2::new(rng.next_f32(), rng.next_f32()),
                time,
                amplitude: self.amplitude,
                radius: self.radius,
            })
        })
    }
}

/// The sines of `water` at `time` sampled at the grid's nodes (deviation
/// from rest, row-major), then made B-spline control points that
/// interpolate those samples (`interpolating_control_points`).
pub fn sampled_waves(water: &Water, resolution: u32, time: f32) -> Vec<f32> {
    let n = resolution as usize;
    let size = water.max - water.min;
    let mut h = vec![0.0f32; n * n];
    for j in 0..n {
        for i in 0..n {
            let p = water.min
                + size * Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            h[j * n + i] = water.height(p, time) - water.rest_height;
        }
    }
    interpolating_control_points(&mut h, n);
    h
}

/// Turns samples into the control points of the uniform cubic B-spline
/// that passes through them (Unser's recursive prefilter, pole √3 − 2, per
/// row and column, with the grid's mirrored edges), in place.
pub fn interpolating_control_points(values: &mut [f32], n: usize) {
    let pole = 3f64.sqrt() - 2.0;
    let filter = |line: &mut [f64]| {
        let len = line.len();
        if len < 2 {
            return;
        }
        for v in line.iter_mut() {
            *v *= 6.0;
        }
        // Causal: c⁺[0] over the line mirrored about its edge (x[−1 − k] =
        // x[k], as the grid's edges are), x[0] + z·Σ z^k x[k], summed until
        // the pole's powers vanish.
        let mut sum = 0.0;
        let mut z = 1.0;
        for &x in line.iter().take(64) {
            sum += z * x;
            z *= pole;
        }
        line[0] += pole * sum;
        for k in 1..len {
            line[k] += pole * line[k - 1];
        }
        line[len - 1] *= pole / (pole - 1.0);
        for k in (0..len - 1).rev() {
            line[k] = pole * (line[k + 1] - line[k]);
        }
    };
    let mut line = vec![0.0f64; n];
    for j in 0..n {
        for i in 0..n {
            line[i] = values[j * n + i] as f64;
        }
        filter(&mut line);
        for i in 0..n {
            values[j * n + i] = line[i] as f32;
        }
    }
    for i in 0..n {
        for j in 0..n {
            line[j] = values[j * n + i] as f64;
        }
        filter(&mut line);
        for j in 0..n {
            values[j * n + i] = line[j] as f32;
        }
    }
}

/// The uniform cubic B-spline's weights at t in [0, 1) for nodes −1..=2,
/// and their derivatives (as glsl/water_grid.glsl).
pub fn bspline_weights(t: f32) -> ([f32; 4], [f32; 4]) {
    let s = 1.0 - t;
    let (t2, t3) = (t * t, t * t * t);
    (
        [
            s * s * s / 6.0,
            (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
            (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
            t3 / 6.0,
        ],
        [
            -0.5 * s * s,
            0.5 * (3.0 * t2 - 4.0 * t),
            0.5 * (-3.0 * t2 + 2.0 * t + 1.0),
            0.5 * t2,
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn water(rain: Rain) -> Water {
        Water {
            min: Vec2::splat(-1.0),
            max: Vec2::splat(1.0),
            rest_height: 0.5,
            ior: 1.33.into(),
            waves: Vec::new(),
            simulation: Some(Simulation {
                resolution: 64,
                damping: 0.0,
                speed: None,
                step: None,
                drops: Vec::new(),
                rain: Some(rain),
            }),
        }
    }

    #[test]
    fn rain_falls_at_its_rate_on_the_water_and_a_seed_repeats_it() {
        let rain = Rain {
            rate: 50.0,
            amplitude: 0.01,
            radius: 0.02,
            seed: 9,
        };
        let w = water(rain);
        let sim = w.simulation.as_ref().unwrap();
        let drops = sim.drops_between(&w, 0.0, 20.0);
        // A Poisson count of mean 1000: within 4 sigma.
        assert!(
            (drops.len() as f64 - 1000.0).abs() < 4.0 * 1000f64.sqrt(),
            "{}",
            drops.len()
        );
        assert!(drops.windows(2).all(|p| p[0].time <= p[1].time));
        assert!(drops
            .iter()
            .all(|d| d.centre.cmpge(w.min).all() && d.centre.cmple(w.max).all()));
        // Windows add up to the whole, and the same seed gives the same rain.
        let halves = [
            sim.drops_between(&w, 0.0, 7.5),
            sim.drops_between(&w, 7.5, 20.0),
        ]
        .concat();
        assert_eq!(halves, drops);
        let other = water(Rain { seed: 10, ..rain });
        let other_drops = other
            .simulation
            .as_ref()
            .unwrap()
            .drops_between(&other, 0.0, 20.0);
        assert_ne!(other_drops, drops);
    }

    #[test]
    fn the_prefilter_makes_the_spline_pass_through_the_samples() {
        let n = 32;
        let samples: Vec<f32> = (0..n * n)
            .map(|k| ((k % n) as f32 * 0.37).sin() * ((k / n) as f32 * 0.23).cos())
            .collect();
        let mut c = samples.clone();
        interpolating_control_points(&mut c, n);
        let m = |i: i64| if i < 0 { -i - 1 } else if i >= n as i64 { 2 * n as i64 - 1 - i } else { i } as usize;
        let (w, _) = bspline_weights(0.0);
        for j in 0..n as i64 {
            for i in 0..n as i64 {
                let mut v = 0.0;
                for b in 0..3 {
                    for a in 0..3 {
                        v += w[a] * w[b] * c[m(j - 1 + b as i64) * n + m(i - 1 + a as i64)];
                    }
                }
                let s = samples[j as usize * n + i as usize];
                assert!((v - s).abs() < 1e-5, "({i}, {j}): {v} vs {s}");
            }
        }
    }
}
