//! A mesh's bounding volume hierarchy: built on the host by the binned
//! surface area heuristic (Wald 2007; pbrt-v4's `BVHAggregate` builds the
//! same), flattened depth first, and threaded: each node holds where a ray
//! goes next when it misses the node's box or is done with its leaf
//! (`GpuBvhNode`, `BVH_INTERIOR`). A traversal then needs no stack, which
//! on a SIMD CPU device (lavapipe) is a private array indexed differently
//! in every lane, the traversal's largest cost.

use crate::abi::{GpuBvhNode, BVH_END, BVH_INTERIOR, BVH_LEAF_SHIFT, BVH_NEXT_MASK};
use glam::Vec3;

/// Below this depth the surface area heuristic splits; deeper (a
/// pathological mesh), the median does, which bounds the build's recursion.
const SAH_DEPTH: u32 = 40;

/// Buckets along the split axis.
const BINS: usize = 16;
/// A leaf holds at most this many triangles unless the depth runs out.
pub const MAX_LEAF: usize = 8;
/// The cost of visiting a node, in triangle tests.
const TRAVERSAL_COST: f32 = 1.0;
/// Below this many triangles a subtree is built on the calling thread.
const PARALLEL_MIN: usize = 1 << 14;

/// The nodes, and the triangles' order: leaf triangle `i` is `order[i]`.
pub struct Built {
    pub nodes: Vec<GpuBvhNode>,
    pub order: Vec<u32>,
}

struct Primitives {
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
    centre: Vec<Vec3>,
}

#[derive(Clone, Copy)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: Vec3::splat(f32::INFINITY),
        hi: Vec3::splat(f32::NEG_INFINITY),
    };

    fn grow(&mut self, lo: Vec3, hi: Vec3) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }

    fn area(&self) -> f32 {
        let e = (self.hi - self.lo).max(Vec3::ZERO);
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }
}

pub fn build(triangles: &[[Vec3; 3]]) -> Built {
    let prims = Primitives {
        lo: triangles.iter().map(|t| t[0].min(t[1]).min(t[2])).collect(),
        hi: triangles.iter().map(|t| t[0].max(t[1]).max(t[2])).collect(),
        centre: triangles
            .iter()
            .map(|t| (t[0] + t[1] + t[2]) / 3.0)
            .collect(),
    };
    let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let parallel_depth = usize::BITS - threads.leading_zeros() - 1;
    let mut nodes = Vec::with_capacity(triangles.len() + 1);
    build_range(&prims, &mut order, 0, 0, parallel_depth, &mut nodes);
    thread(&mut nodes);
    Built { nodes, order }
}

/// From right-child indices (interior `first`) to next-node links.
fn thread(nodes: &mut [GpuBvhNode]) {
    let mut todo = vec![(0u32, BVH_END)];
    while let Some((i, next)) = todo.pop() {
        let node = &mut nodes[i as usize];
        if node.count & BVH_INTERIOR != 0 {
            let right = node.first;
            node.first = next;
            todo.push((right, next));
            todo.push((i + 1, right));
        } else {
            debug_assert!(next <= BVH_NEXT_MASK && node.count < 1 << (32 - BVH_LEAF_SHIFT - 1));
            node.count = node.count << BVH_LEAF_SHIFT | next;
        }
    }
}

/// Appends the subtree over `order` (whose first triangle is leaf slot
/// `start`) to `nodes`.
fn build_range(
    prims: &Primitives,
    order: &mut [u32],
    start: usize,
    depth: u32,
    parallel_depth: u32,
    nodes: &mut Vec<GpuBvhNode>,
) {
    let mut bounds = Aabb::EMPTY;
    let mut centres = Aabb::EMPTY;
    for &i in order.iter() {
        let i = i as usize;
        bounds.grow(prims.lo[i], prims.hi[i]);
        centres.grow(prims.centre[i], prims.centre[i]);
    }
    let me = nodes.len();
    let n = order.len();
    nodes.push(GpuBvhNode {
        lo: bounds.lo.into(),
        first: start as u32,
        hi: bounds.hi.into(),
        count: n as u32,
    });
    if n == 1 {
        return;
    }
    let extent = centres.hi - centres.lo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = if depth >= SAH_DEPTH {
        median_split(prims, order, axis)
    } else if extent[axis] > 0.0 {
        match best_split(prims, order, &bounds, &centres, axis) {
            Some(mid) => mid,
            None => return, // a leaf is cheapest
        }
    } else if n <= MAX_LEAF {
        return;
    } else {
        n / 2 // all centres at one point: any halves
    };
    let (left, right) = order.split_at_mut(mid);
    let right_index = if depth < parallel_depth && n >= PARALLEL_MIN {
        let mut right_nodes = Vec::new();
        std::thread::scope(|s| {
            s.spawn(|| {
                build_range(
                    prims,
                    right,
                    start + mid,
                    depth + 1,
                    parallel_depth,
                    &mut right_nodes,
                )
            });
            build_range(prims, left, start, depth + 1, parallel_depth, nodes);
        });
        let shift = nodes.len() as u32;
        nodes.extend(right_nodes.into_iter().map(|mut node| {
            if node.count & BVH_INTERIOR != 0 {
                node.first += shift;
            }
            node
        }));
        shift
    } else {
        build_range(prims, left, start, depth + 1, parallel_depth, nodes);
        let right_index = nodes.len() as u32;
        build_range(prims, right, start + mid, depth + 1, parallel_depth, nodes);
        right_index
    };
    nodes[me].first = right_index;
    nodes[me].count = BVH_INTERIOR | axis as u32;
}

/// The cheapest split of `order` into bins along `axis`, partitioned in
/// place: the left part's length; `None` where a leaf costs less.
fn best_split(
    prims: &Primitives,
    order: &mut [u32],
    bounds: &Aabb,
    centres: &Aabb,
    axis: usize,
) -> Option<usize> {
    let n = order.len();
    let (c_lo, scale) = (
        centres.lo[axis],
        BINS as f32 / (centres.hi[axis] - centres.lo[axis]),
    );
    let bin_of =
        |i: u32| (((prims.centre[i as usize][axis] - c_lo) * scale) as usize).min(BINS - 1);
    let mut counts = [0usize; BINS];
    let mut boxes = [Aabb::EMPTY; BINS];
    for &i in order.iter() {
        let b = bin_of(i);
        counts[b] += 1;
        boxes[b].grow(prims.lo[i as usize], prims.hi[i as usize]);
    }
    // Sweep from the right for the right parts' areas, then from the left.
    let mut right_area = [0.0f32; BINS];
    let mut acc = Aabb::EMPTY;
    for b in (1..BINS).rev() {
        acc.grow(boxes[b].lo, boxes[b].hi);
        right_area[b] = acc.area();
    }
    let (mut best, mut best_cost) = (0, f32::INFINITY);
    let mut acc = Aabb::EMPTY;
    let mut left_count = 0;
    for b in 0..BINS - 1 {
        acc.grow(boxes[b].lo, boxes[b].hi);
        left_count += counts[b];
        let right_count = n - left_count;
        if left_count == 0 || right_count == 0 {
            continue;
        }
        let cost = TRAVERSAL_COST
            + (acc.area() * left_count as f32 + right_area[b + 1] * right_count as f32)
                / bounds.area().max(f32::MIN_POSITIVE);
        if cost < best_cost {
            best = b;
            best_cost = cost;
        }
    }
    if n <= MAX_LEAF && best_cost >= n as f32 {
        return None;
    }
    let mut mid = 0;
    for k in 0..n {
        if bin_of(order[k]) <= best {
            order.swap(k, mid);
            mid += 1;
        }
    }
    if mid == 0 || mid == n {
        // One bin holds everything (a cluster among outliers).
        return Some(median_split(prims, order, axis));
    }
    Some(mid)
}

/// Halves `order` by the centres' median along `axis`.
fn median_split(prims: &Primitives, order: &mut [u32], axis: usize) -> usize {
    let m = order.len() / 2;
    order.select_nth_unstable_by(m, |&a, &b| {
        prims.centre[a as usize][axis].total_cmp(&prims.centre[b as usize][axis])
    });
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_triangles(n: usize) -> Vec<[Vec3; 3]> {
        let mut s = 12345u32;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32
        };
        (0..n)
            .map(|_| {
                let c = Vec3::new(next(), next(), next()) * 10.0;
                [0, 1, 2].map(|_| c + Vec3::new(next(), next(), next()) * 0.3)
            })
            .collect()
    }

    /// Every triangle is in one leaf, inside every box above it; leaves are
    /// small; following the links from the root visits every node once,
    /// in order, each interior node before its subtree.
    #[test]
    fn every_triangle_sits_in_one_leaf_inside_its_boxes() {
        let tris = random_triangles(50_000);
        let built = build(&tris);
        let mut seen = vec![0u32; tris.len()];
        // (node, the boxes above it), walking every box as if hit.
        let mut above: Vec<(u32, u32)> = Vec::new(); // (interior node, its next)
        let mut node = 0u32;
        let mut visited = 0;
        while node != BVH_END {
            assert_eq!(node, visited, "the links skip or repeat a node");
            visited += 1;
            while above.last().is_some_and(|&(_, next)| next == node) {
                above.pop();
            }
            let n = built.nodes[node as usize];
            if n.count & BVH_INTERIOR != 0 {
                above.push((node, n.first));
                node += 1;
                continue;
            }
            let count = n.count >> BVH_LEAF_SHIFT;
            assert!(count as usize <= MAX_LEAF, "a leaf of {count}");
            for slot in n.first..n.first + count {
                let t = built.order[slot as usize] as usize;
                seen[t] += 1;
                for &(a, _) in above.iter().chain(std::iter::once(&(node, 0))) {
                    let b = built.nodes[a as usize];
                    for v in tris[t] {
                        assert!(v.cmpge(Vec3::from(b.lo)).all() && v.cmple(Vec3::from(b.hi)).all());
                    }
                }
            }
            node = n.count & BVH_NEXT_MASK;
        }
        assert_eq!(visited as usize, built.nodes.len());
        assert!(seen.iter().all(|&s| s == 1));
    }

    /// The threads change nothing: the same triangles, the same tree.
    #[test]
    fn the_tree_does_not_depend_on_the_threads() {
        let tris = random_triangles(40_000);
        let a = build(&tris);
        let prims = Primitives {
            lo: tris.iter().map(|t| t[0].min(t[1]).min(t[2])).collect(),
            hi: tris.iter().map(|t| t[0].max(t[1]).max(t[2])).collect(),
            centre: tris.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect(),
        };
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = Vec::new();
        build_range(&prims, &mut order, 0, 0, 0, &mut nodes);
        thread(&mut nodes);
        assert_eq!(a.nodes, nodes);
        assert_eq!(a.order, order);
    }
}
