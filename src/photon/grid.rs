//! The cell grid of the grid gather: a uniform grid of boxes over the scene
//! bounds, in linear order (x fastest), so that the cells of one row (y, z)
//! that an ε-ball reaches are one contiguous range of the sorted map; the
//! boxes are long across the rows and short along them (see
//! `CELL_PER_RADIUS`). Photons are sorted by cell and a cell → [start, end)
//! table is built after the sort.

use super::{Photon, PhotonFate};
use glam::{UVec3, Vec3};

/// At most this many cells (a 16 MiB table): beyond it the cells grow.
pub const MAX_CELLS: u64 = 1 << 22;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub min: Vec3,
    /// Per axis (see `CELL_PER_RADIUS`).
    pub cell_size: Vec3,
    pub inv_cell_size: Vec3,
    pub dims: UVec3,
}

/// Cell sides over the gather radius, per axis. A query sets up one range of
/// the map per row of cells its ball reaches, and on a SIMD device each row
/// costs as much as its busiest lane's photons in it: so the sides across
/// the rows (y, z) are long, 2ε, which gives 1–4 rows a query (2 on a floor)
/// as a rule, and the side along them short, ε/5, so that each row's range overshoots
/// the ball by little. On the pool this visits 2.8 photons per photon within
/// ε and measured ~20 % faster than cubes of side ε (2.7), which beat cubes of
/// 0.7ε (2.1) by ~20 %; ε/3 … ε/5 × ε × ε visited fewer (2.1) at the speed of
/// ε cubes.
pub const CELL_PER_RADIUS: Vec3 = Vec3::new(0.2, 2.0, 2.0);

impl Grid {
    /// The grid for a gather radius: cells of `CELL_PER_RADIUS` · radius.
    pub fn for_radius(lo: Vec3, hi: Vec3, radius: f32) -> Self {
        Self::new(lo, hi, radius * CELL_PER_RADIUS)
    }

    /// Cells of `cell_size` over `[lo, hi]`, scaled up if that would exceed
    /// [`MAX_CELLS`].
    pub fn new(lo: Vec3, hi: Vec3, cell_size: Vec3) -> Self {
        let extent = (hi - lo).max(cell_size * 1e-3);
        let mut cell = cell_size;
        loop {
            let dims = (extent / cell).ceil().max(Vec3::ONE).as_uvec3();
            let count = dims.x as u64 * dims.y as u64 * dims.z as u64;
            if count <= MAX_CELLS {
                return Self {
                    min: lo,
                    cell_size: cell,
                    inv_cell_size: 1.0 / cell,
                    dims,
                };
            }
            cell *= 1.25;
        }
    }

    pub fn cell_count(&self) -> u32 {
        self.dims.x * self.dims.y * self.dims.z
    }

    /// `grid_cell_of` in glsl/common.glsl, with the same arithmetic.
    pub fn cell_of(&self, p: Vec3) -> u32 {
        let c = ((p - self.min) * self.inv_cell_size)
            .floor()
            .as_ivec3()
            .clamp(glam::IVec3::ZERO, self.dims.as_ivec3() - 1)
            .as_uvec3();
        (c.z * self.dims.y + c.y) * self.dims.x + c.x
    }

    /// The key the sort gives `photon`: its cell, or `cell_count` (past
    /// every cell) for a sentinel.
    pub fn key_of(&self, photon: &Photon) -> u32 {
        if photon.is_stored() {
            self.cell_of(Vec3::from(photon.position))
        } else {
            self.cell_count()
        }
    }

    /// The CPU path's sort: a counting sort of the stored photons by cell
    /// (stable, O(n + cells)). Returns the photons in cell order and the
    /// table: cell c holds `[starts[c], starts[c + 1])`.
    pub fn sort_into_cells(&self, map: &[Photon]) -> (Vec<Photon>, Vec<u32>) {
        let cells = self.cell_count() as usize;
        let mut starts = vec![0u32; cells + 1];
        let keys: Vec<u32> = map.iter().map(|p| self.key_of(p)).collect();
        for &k in &keys {
            if (k as usize) < cells {
                starts[k as usize + 1] += 1;
            }
        }
        for c in 0..cells {
            starts[c + 1] += starts[c];
        }
        let stored = starts[cells] as usize;
        let mut next = starts.clone();
        let mut sorted = vec![Photon::default(); stored];
        for (photon, &k) in map.iter().zip(&keys) {
            if (k as usize) < cells {
                sorted[next[k as usize] as usize] = *photon;
                next[k as usize] += 1;
            }
        }
        debug_assert!(sorted.iter().all(|p| p.flags == PhotonFate::Stored as u32));
        (sorted, starts)
    }
}

/// A float's bits as a uint in the same order (`ordered_bits` in
/// glsl/common.glsl): the sorted gather's key on the GPU.
pub fn ordered_bits(f: f32) -> u32 {
    let bits = f.to_bits();
    if bits & 0x8000_0000 != 0 {
        !bits
    } else {
        bits | 0x8000_0000
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_bits_keep_the_order_of_floats() {
        let values = [-1e30f32, -2.5, -1e-20, -0.0, 0.0, 1e-20, 0.5, 3.0, 1e30];
        for w in values.windows(2) {
            assert!(ordered_bits(w[0]) <= ordered_bits(w[1]), "{w:?}");
        }
    }

    #[test]
    fn counting_sort_groups_by_cell_in_input_order() {
        let grid = Grid::new(Vec3::ZERO, Vec3::ONE, Vec3::splat(0.25));
        assert_eq!(grid.dims, UVec3::splat(4));
        let photon = |x: f32, tag: u32, stored: bool| Photon {
            position: [x, 0.1, 0.1],
            flags: if stored { 0 } else { 1 },
            power: [tag as f32; 3],
            direction: 0,
        };
        let map = [
            photon(0.9, 0, true),
            photon(0.1, 1, true),
            photon(0.5, 2, false),
            photon(0.95, 3, true),
            photon(0.2, 4, true),
        ];
        let (sorted, starts) = grid.sort_into_cells(&map);
        let tags: Vec<f32> = sorted.iter().map(|p| p.power[0]).collect();
        assert_eq!(tags, [1.0, 4.0, 0.0, 3.0]);
        assert_eq!(starts.len(), 65);
        assert_eq!((starts[0], starts[1]), (0, 2));
        assert_eq!((starts[3], starts[4]), (2, 4));
        assert_eq!(starts[64], 4);
    }
}
