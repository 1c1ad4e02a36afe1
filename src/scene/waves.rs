//! Directional water waves with the dispersion relation of gravity waves on
//! water of finite depth.

use glam::Vec2;

/// m/s².
pub const GRAVITY: f32 = 9.81;

/// One directional wave: A·sin(k·(x, y) + phase − ω(|k|)·t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wave {
    /// m
    pub amplitude: f32,
    /// Wave vector, rad/m.
    pub k: Vec2,
    /// rad
    pub phase: f32,
}

/// ω² = g·k·tanh(k·depth) (rad/s).
pub fn angular_frequency(k: f32, depth: f32) -> f32 {
    (GRAVITY * k * (k * depth).tanh()).sqrt()
}

impl Wave {
    /// The phase at the origin at time `t` (s) for water `depth` (m).
    pub fn phase_at(&self, time: f32, depth: f32) -> f32 {
        let omega = angular_frequency(self.k.length(), depth);
        // Reduced mod 2π in f64 so large times keep full f32 precision.
        (self.phase as f64 - omega as f64 * time as f64).rem_euclid(std::f64::consts::TAU) as f32
    }

    pub fn height(&self, p: Vec2, time: f32, depth: f32) -> f32 {
        self.amplitude * (self.k.dot(p) + self.phase_at(time, depth)).sin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deep_and_shallow_water_limits() {
        // Deep water: ω² → g·k. Shallow: ω → k·sqrt(g·depth).
        let k = 20.0;
        assert!((angular_frequency(k, 10.0) - (GRAVITY * k).sqrt()).abs() < 1e-4);
        let k = 0.01;
        let shallow = k * (GRAVITY * 0.5f32).sqrt();
        assert!((angular_frequency(k, 0.5) - shallow).abs() / shallow < 1e-3);
    }

    #[test]
    fn phase_advances_with_time() {
        let w = Wave {
            amplitude: 0.01,
            k: Vec2::new(10.0, 0.0),
            phase: 1.0,
        };
        let omega = angular_frequency(10.0, 0.5);
        let dt = 0.01;
        let expected = (1.0 - omega * dt).rem_euclid(std::f32::consts::TAU);
        assert!((w.phase_at(dt, 0.5) - expected).abs() < 1e-5);
    }
}
