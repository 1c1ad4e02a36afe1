//! The CPU side of the bus round trip: sort the downloaded map by one
//! coordinate so the gather can binary-search an ε-slab.

use super::Photon;

/// Sorts `photons` in place by `position[axis]`, sentinels last, and returns
/// the number of stored photons: the sorted range is `[0, count)`.
///
/// The stored photons are taken out first (O(n)) and only they are sorted —
/// in the pool most slots are sentinels, and sorting them among themselves
/// would change nothing the gather sees. Both steps are stable, so equal
/// coordinates keep their slot order: the order the GPU radix sort gives.
pub fn sort_photon_map(photons: &mut [Photon], axis: usize) -> usize {
    assert!(axis < 3, "sort axis {axis}");
    let (mut stored, sentinels): (Vec<Photon>, Vec<Photon>) =
        photons.iter().partition(|p| p.is_stored());
    stored.sort_by(|a, b| a.position[axis].total_cmp(&b.position[axis]));
    let count = stored.len();
    photons[..count].copy_from_slice(&stored);
    photons[count..].copy_from_slice(&sentinels);
    count
}

/// The paper's CPU sort: C `qsort` (through libc) over the whole map by
/// `position[axis]`. Sentinels sort last because their coordinate is 1e30.
/// Kept beside [`sort_photon_map`] so that `caustics bench` compares the two
/// on the same data.
pub fn qsort_photon_map(photons: &mut [Photon], axis: usize) -> usize {
    // qsort's comparator takes no context, so one function per axis.
    extern "C" fn by<const AXIS: usize>(a: *const libc::c_void, b: *const libc::c_void) -> i32 {
        // SAFETY: qsort passes pointers to two elements of the slice below.
        let (a, b) = unsafe { (&*(a as *const Photon), &*(b as *const Photon)) };
        a.position[AXIS].total_cmp(&b.position[AXIS]) as i32
    }
    let compare = match axis {
        0 => by::<0>,
        1 => by::<1>,
        2 => by::<2>,
        _ => panic!("sort axis {axis}"),
    };
    // SAFETY: the pointer and length describe a valid, exclusively borrowed
    // slice of Pod elements of the given size, and `compare` reads only them.
    unsafe {
        libc::qsort(
            photons.as_mut_ptr().cast(),
            photons.len(),
            std::mem::size_of::<Photon>(),
            Some(compare),
        );
    }
    photons.partition_point(|p| p.is_stored())
}

/// The range `[begin, end)` of a sorted map whose `position[axis]` lies in
/// `[key − radius, key + radius]` — the same bounds the gather shader finds.
pub fn sorted_range(
    sorted: &[Photon],
    axis: usize,
    key: f32,
    radius: f32,
) -> std::ops::Range<usize> {
    let begin = sorted.partition_point(|p| p.position[axis] < key - radius);
    let end = sorted.partition_point(|p| p.position[axis] <= key + radius);
    begin..end.max(begin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::photon::{PhotonFate, SENTINEL_COORD};

    fn photon(x: f32, fate: PhotonFate) -> Photon {
        let coord = if fate == PhotonFate::Stored {
            x
        } else {
            SENTINEL_COORD
        };
        Photon {
            position: [coord, -x, 0.5 * x],
            flags: fate as u32,
            power: [1.0; 3],
            direction: crate::photon::encode_direction(-glam::Vec3::Z),
        }
    }

    #[test]
    fn qsort_orders_like_our_sort() {
        let mut ours: Vec<Photon> = (0..500)
            .map(|i| {
                let fate = if i % 5 == 0 {
                    PhotonFate::Stored
                } else {
                    PhotonFate::Escaped
                };
                photon(((i * 7919) % 501) as f32 * 0.01 - 2.0, fate)
            })
            .collect();
        let mut theirs = ours.clone();
        let stored = sort_photon_map(&mut ours, 0);
        assert_eq!(qsort_photon_map(&mut theirs, 0), stored);
        let keys = |m: &[Photon]| {
            m[..stored]
                .iter()
                .map(|p| p.position[0])
                .collect::<Vec<_>>()
        };
        assert_eq!(keys(&ours), keys(&theirs));
    }

    #[test]
    fn sentinels_last_stored_sorted() {
        let mut map: Vec<Photon> = (0..1000)
            .map(|i| {
                let x = ((i * 7919) % 1000) as f32 / 1000.0;
                let fate = PhotonFate::ALL[(i * 31 % 7 % 4) as usize];
                photon(x, fate)
            })
            .collect();
        let expected_stored = map.iter().filter(|p| p.is_stored()).count();
        let stored = sort_photon_map(&mut map, 0);
        assert_eq!(stored, expected_stored);
        assert!(map[..stored].iter().all(|p| p.is_stored()));
        assert!(map[stored..].iter().all(|p| !p.is_stored()));
        assert!(map[..stored]
            .windows(2)
            .all(|w| w[0].position[0] <= w[1].position[0]));
    }

    #[test]
    fn range_holds_exactly_the_slab() {
        let mut map: Vec<Photon> = (0..500)
            .map(|i| photon(i as f32 * 0.01, PhotonFate::Stored))
            .collect();
        let stored = sort_photon_map(&mut map, 0);
        let sorted = &map[..stored];
        let (key, radius) = (2.0, 0.1);
        let range = sorted_range(sorted, 0, key, radius);
        for (i, p) in sorted.iter().enumerate() {
            let x = p.position[0];
            let inside = x >= key - radius && x <= key + radius;
            assert_eq!(
                range.contains(&i),
                inside,
                "photon {i} at {}",
                p.position[0]
            );
        }
    }
}
