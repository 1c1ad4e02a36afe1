//! The cell grid of the grid gather: a uniform grid of boxes over the box
//! photons can be stored in (`Scene::photon_bounds`), in linear order (x
//! fastest): rows of cells (y, z), short along x. Each stored photon is
//! filed once, in its own cell; entries are sorted by cell and a cell →
//! [start, end) table is built after the sort. A query reads, in each row
//! that comes within its reach, the cells its ball spans there: one
//! contiguous range of the sorted entries a row (`rows_near`,
//! `row_ranges`). Each pass makes its own grid, for its radius.

use super::{Photon, PhotonFate};
use crate::abi::{GATHER_REACH_MARGIN, GATHER_REACH_SCALE};
use glam::{IVec2, IVec3, UVec3, Vec2, Vec3};

/// At most this many cells (a 16 MiB table): beyond it the cells grow.
pub const MAX_CELLS: u64 = 1 << 22;

/// Cells a photon slot of the map may have, and the fewest a map gets
/// (`max_cells_for`).
const CELLS_PER_SLOT: u64 = 4;
const MIN_CELLS: u64 = 1 << 16;

/// The most cells a map of `slots` photon slots is given: the host's
/// counting sort and the table's upload go with the cells, and a query
/// reads a range in every row within its reach, so fine cells over a
/// sparse map cost more than the photons they separate (the paper's 256²
/// uniform map over the built-in pool stores ~9 k photons, against 4 M
/// cells of side ε/10 × ε × ε).
pub fn max_cells_for(slots: u64) -> u64 {
    (slots * CELLS_PER_SLOT).clamp(MIN_CELLS, MAX_CELLS)
}

/// Cell side along the rows (x) over the gather radius: short, so that the
/// range of a row the ball spans overshoots it by little.
pub const ALONG_PER_RADIUS: f32 = 0.1;

/// Cell side across the rows (y, z) over the gather radius. A query
/// visits, in each row within its reach, the chord its ball spans there;
/// narrower rows hug the ball closer (a floor query visits about
/// πr² + 2r·(row width) for the πr² within r) but cost a range each (2r
/// over the row width, plus one, a side), and on a SIMD device each range
/// costs the vector its busiest lane's photons.
pub const ACROSS_PER_RADIUS: f32 = 1.0;

/// The reach the grid gather looks with for a radius: a little over it,
/// so that rounding in the rows' arithmetic cannot lose a photon at the
/// edge (photons are within the radius by the gather's own test).
/// `gather_reach` in glsl/photon_gather.glsl.
pub fn gather_reach(radius: f32) -> f32 {
    radius * GATHER_REACH_SCALE + GATHER_REACH_MARGIN
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub min: Vec3,
    /// Per axis (see `ALONG_PER_RADIUS`, `ACROSS_PER_RADIUS`).
    pub cell_size: Vec3,
    pub inv_cell_size: Vec3,
    pub dims: UVec3,
    /// The reach of the largest query the cells were made for.
    pub reach: f32,
}

impl Grid {
    /// The grid for a gather radius.
    pub fn for_radius(lo: Vec3, hi: Vec3, radius: f32) -> Self {
        Self::for_radius_within(lo, hi, radius, MAX_CELLS)
    }

    /// The grid for a gather radius, of at most `max_cells` cells.
    pub fn for_radius_within(lo: Vec3, hi: Vec3, radius: f32, max_cells: u64) -> Self {
        let across = radius * ACROSS_PER_RADIUS;
        Self::within(
            lo,
            hi,
            Vec3::new(radius * ALONG_PER_RADIUS, across, across),
            gather_reach(radius),
            max_cells,
        )
    }

    /// Cells of `cell_size` over `[lo, hi]`, scaled up if that would exceed
    /// [`MAX_CELLS`], for queries of at most `reach`.
    pub fn new(lo: Vec3, hi: Vec3, cell_size: Vec3, reach: f32) -> Self {
        Self::within(lo, hi, cell_size, reach, MAX_CELLS)
    }

    /// `new` with at most `max_cells` cells.
    fn within(lo: Vec3, hi: Vec3, cell_size: Vec3, reach: f32, max_cells: u64) -> Self {
        let extent = (hi - lo).max(cell_size * 1e-3);
        let mut cell = cell_size;
        loop {
            let dims = (extent / cell).ceil().max(Vec3::ONE).as_uvec3();
            let count = dims.x as u64 * dims.y as u64 * dims.z as u64;
            if count <= max_cells {
                return Self {
                    min: lo,
                    cell_size: cell,
                    inv_cell_size: 1.0 / cell,
                    dims,
                    reach,
                };
            }
            // Grow the cells; where a step would not change them (sizes
            // near f32's limits), one cell spans the extent.
            let grown = cell * 1.25;
            cell = if grown == cell || !grown.is_finite() {
                extent.max(Vec3::splat(f32::MIN_POSITIVE))
            } else {
                grown
            };
        }
    }

    pub fn cell_count(&self) -> u32 {
        self.dims.x * self.dims.y * self.dims.z
    }

    /// `grid_cell_coords` in glsl/grid.glsl, with the same arithmetic. Its
    /// floor is a truncation here: the two differ only below 0, which the
    /// clamp takes to cell 0 either way, and x86-64's baseline has no
    /// instruction for floor (a libm call a coordinate, in the sort's loops).
    pub fn cell_coords(&self, p: Vec3) -> IVec3 {
        ((p - self.min) * self.inv_cell_size)
            .as_ivec3()
            .clamp(IVec3::ZERO, self.dims.as_ivec3() - 1)
    }

    /// `grid_cell_index` in glsl/grid.glsl.
    pub fn cell_index(&self, c: IVec3) -> u32 {
        let c = c.as_uvec3();
        (c.z * self.dims.y + c.y) * self.dims.x + c.x
    }

    /// The cell holding `p` (points outside the grid: the nearest boundary
    /// cell).
    pub fn cell_of(&self, p: Vec3) -> u32 {
        self.cell_index(self.cell_coords(p))
    }

    /// The cell a photon is filed in, its sort key: none for a sentinel.
    pub fn cell_of_photon(&self, photon: &Photon) -> Option<u32> {
        photon
            .is_stored()
            .then(|| self.cell_of(Vec3::from(photon.position)))
    }

    /// The rows (y, z) within `reach` of `p`, `lo ..= hi` per axis:
    /// `grid_rows_near` in glsl/grid.glsl. Floored with `floor` (not
    /// truncated): the query's side may be below the grid.
    pub fn rows_near(&self, p: Vec3, reach: f32) -> (IVec2, IVec2) {
        let last = IVec2::new(self.dims.y as i32, self.dims.z as i32) - 1;
        let (yz, min, inv) = (
            Vec2::new(p.y, p.z),
            Vec2::new(self.min.y, self.min.z),
            Vec2::new(self.inv_cell_size.y, self.inv_cell_size.z),
        );
        let row = |q: Vec2| {
            ((q - min) * inv)
                .floor()
                .as_ivec2()
                .clamp(IVec2::ZERO, last)
        };
        (row(yz - reach), row(yz + reach))
    }

    /// The cells a query of `reach` at `p` reads, as `[first, end)` cell
    /// ranges, one a row that comes within reach (`next_row_range` in
    /// glsl/photon_gather.glsl, the same arithmetic): in each, the cells
    /// the ball's chord spans in x, the chord's half-width from the row's
    /// gaps to `p` in y and z.
    pub fn row_ranges(&self, p: Vec3, reach: f32) -> Vec<(u32, u32)> {
        let (lo, hi) = self.rows_near(p, reach);
        let last = self.dims.as_ivec3() - 1;
        let gap = |q: f32, k: i32, last: i32, min: f32, size: f32| {
            let below = if k == 0 {
                0.0
            } else {
                min + k as f32 * size - q
            };
            let above = if k == last {
                0.0
            } else {
                q - (min + (k + 1) as f32 * size)
            };
            below.max(above).max(0.0)
        };
        let x =
            |q: f32| (((q - self.min.x) * self.inv_cell_size.x).floor() as i32).clamp(0, last.x);
        let mut ranges = Vec::new();
        for z in lo.y..=hi.y {
            let gz = gap(p.z, z, last.z, self.min.z, self.cell_size.z);
            for y in lo.x..=hi.x {
                let gy = gap(p.y, y, last.y, self.min.y, self.cell_size.y);
                let h2 = reach * reach - gy * gy - gz * gz;
                if h2 < 0.0 {
                    continue;
                }
                let h = h2.sqrt();
                let row = self.cell_index(IVec3::new(0, y, z));
                ranges.push((row + x(p.x - h) as u32, row + x(p.x + h) as u32 + 1));
            }
        }
        ranges
    }

    /// The CPU path's sort: a counting sort of the stored photons' entries
    /// by cell (stable, O(entries + cells)). Returns the entries in cell
    /// order and the table: cell c holds `[starts[c], starts[c + 1])`.
    pub fn sort_into_cells(&self, map: &[Photon]) -> (Vec<Photon>, Vec<u32>) {
        let mut sorted = Vec::new();
        let mut starts = Vec::new();
        self.sort_into_cells_on(map, &mut sorted, &mut starts, 1);
        (sorted, starts)
    }

    /// `sort_into_cells` on `threads` threads, into vectors kept between
    /// calls (no allocation once they have grown). Each thread counts and
    /// then files one contiguous share of the map; a cell takes the first
    /// share's entries first, so the result is the one-thread sort's, entry
    /// for entry.
    pub fn sort_into_cells_on(
        &self,
        map: &[Photon],
        sorted: &mut Vec<Photon>,
        starts: &mut Vec<u32>,
        threads: usize,
    ) {
        let cells = self.cell_count() as usize;
        let threads = threads.clamp(1, map.len().div_ceil(1 << 14).max(1));
        let shares: Vec<&[Photon]> = map.chunks(map.len().div_ceil(threads).max(1)).collect();
        // Per share, its entries in each cell, then where its first goes.
        // The cells are worked out twice, counting and filing, as on the
        // GPU: cheaper than collecting the entries.
        let count = |share: &[Photon]| {
            let mut counts = vec![0u32; cells];
            for k in share.iter().filter_map(|p| self.cell_of_photon(p)) {
                counts[k as usize] += 1;
            }
            counts
        };
        let mut next: Vec<Vec<u32>> = std::thread::scope(|scope| {
            let counting: Vec<_> = shares.iter().map(|s| scope.spawn(|| count(s))).collect();
            counting
                .into_iter()
                .map(|h| h.join().expect("count"))
                .collect()
        });
        starts.clear();
        starts.resize(cells + 1, 0);
        let mut total = 0u32;
        for c in 0..cells {
            starts[c] = total;
            for share in next.iter_mut() {
                let n = share[c];
                share[c] = total;
                total += n;
            }
        }
        starts[cells] = total;
        sorted.clear();
        sorted.reserve(total as usize);
        let out = SharedSlots(sorted.as_mut_ptr());
        let file = |share: &[Photon], next: &mut [u32]| {
            for photon in share {
                if let Some(k) = self.cell_of_photon(photon) {
                    let slot = next[k as usize] as usize;
                    next[k as usize] += 1;
                    // SAFETY: the offsets give every entry of every share
                    // its own slot below `total`, within the reserved
                    // capacity, so no two writes (of any thread) meet.
                    unsafe { out.write(slot, *photon) };
                }
            }
        };
        std::thread::scope(|scope| {
            for (share, next) in shares.iter().zip(next.iter_mut()) {
                scope.spawn(|| file(share, next));
            }
        });
        // SAFETY: the shares' entries, `total` of them, were written each to
        // its own slot below `total`, within the capacity reserved above.
        unsafe { sorted.set_len(total as usize) };
        debug_assert!(sorted.iter().all(|p| p.flags == PhotonFate::Stored as u32));
    }
}

/// The sorted entries, written by several threads at disjoint slots.
#[derive(Clone, Copy)]
struct SharedSlots(*mut Photon);

// SAFETY: the threads that share it write disjoint slots (see its use).
unsafe impl Send for SharedSlots {}
// SAFETY: as above; nothing reads through it.
unsafe impl Sync for SharedSlots {}

impl SharedSlots {
    /// # Safety
    /// `slot` is within the vector's capacity, and no other write goes to it.
    unsafe fn write(self, slot: usize, photon: Photon) {
        self.0.add(slot).write(photon);
    }
}

/// A float's bits as a uint in the same order (`ordered_bits` in
/// glsl/grid.glsl): the sorted gather's key on the GPU.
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
    fn the_threaded_cell_sort_is_the_one_thread_sort() {
        let grid = Grid::for_radius(Vec3::splat(-1.0), Vec3::splat(1.0), 0.02);
        let mut state = 12345u32;
        let mut next = || {
            state = state.wrapping_mul(747796405).wrapping_add(2891336453);
            (state >> 8) as f32 / (1 << 24) as f32 * 2.0 - 1.0
        };
        let map: Vec<Photon> = (0..100_000)
            .map(|i| Photon {
                position: [next(), next(), next()],
                flags: if i % 7 == 0 {
                    PhotonFate::Escaped
                } else {
                    PhotonFate::Stored
                } as u32,
                power: [i as f32, 0.0, 0.0],
                direction: i,
            })
            .collect();
        let (one, one_starts) = grid.sort_into_cells(&map);
        let (mut many, mut many_starts) = (Vec::new(), Vec::new());
        for threads in [2, 3, 8] {
            grid.sort_into_cells_on(&map, &mut many, &mut many_starts, threads);
            assert_eq!(many_starts, one_starts, "{threads} threads");
            assert!(
                bytemuck::cast_slice::<Photon, u8>(&many)
                    == bytemuck::cast_slice::<Photon, u8>(&one),
                "{threads} threads"
            );
        }
    }

    #[test]
    fn ordered_bits_keep_the_order_of_floats() {
        let values = [-1e30f32, -2.5, -1e-20, -0.0, 0.0, 1e-20, 0.5, 3.0, 1e30];
        for w in values.windows(2) {
            assert!(ordered_bits(w[0]) <= ordered_bits(w[1]), "{w:?}");
        }
    }

    #[test]
    fn a_query_reads_every_photon_within_its_radius_and_few_others() {
        let radius = 0.05;
        let grid = Grid::for_radius(Vec3::splat(-1.0), Vec3::splat(1.0), radius);
        let mut rng = crate::sampling::Rng::new(9, 1);
        let mut unit = move || Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let (mut ranges_read, mut queries) = (0usize, 0usize);
        for _ in 0..20_000 {
            let p = unit() * 2.4 - 1.2; // some outside the grid
            let cell = grid.cell_of(p);
            // Queries near the photon, of radii up to the grid's, some
            // within the radius of it.
            for k in 0..8 {
                let r = radius * (k as f32 + 1.0) / 8.0;
                let q = p + (unit() - 0.5) * (r * 2.2);
                let ranges = grid.row_ranges(q, gather_reach(r));
                ranges_read += ranges.len();
                queries += 1;
                if (q - p).length() < r {
                    assert!(
                        ranges.iter().any(|&(a, b)| (a..b).contains(&cell)),
                        "photon {p} in cell {cell}, query {q} of radius {r} reads {ranges:?}"
                    );
                }
            }
        }
        // A row a side within reach of the largest ball, and the one it is
        // in: at most 2 ACROSS_PER_RADIUS⁻¹ + 1 rows an axis.
        let mean = ranges_read as f64 / queries as f64;
        assert!(mean > 1.0 && mean < 25.0, "{mean} ranges a query");
    }

    #[test]
    fn counting_sort_groups_by_cell_in_input_order() {
        let grid = Grid::new(Vec3::ZERO, Vec3::ONE, Vec3::splat(0.25), 0.01);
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
