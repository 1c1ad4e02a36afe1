//! The CPU side of the bus round trip: sort the downloaded map by one
//! coordinate so the gather can binary-search an ε-slab.

use super::Photon;

/// Sorts `photons` in place by `position[axis]`, sentinels last, and returns
/// the number of stored photons: the sorted range is `[0, count)`.
///
/// Sentinels are partitioned to the back first (O(n)) and only the stored
/// prefix is sorted — in the pool most slots are sentinels, and sorting them
/// among themselves would change nothing the gather sees.
pub fn sort_photon_map(photons: &mut [Photon], axis: usize) -> usize {
    assert!(axis < 3, "sort axis {axis}");
    let mut stored = 0;
    for i in 0..photons.len() {
        if photons[i].is_stored() {
            photons.swap(i, stored);
            stored += 1;
        }
    }
    photons[..stored].sort_unstable_by(|a, b| a.position[axis].total_cmp(&b.position[axis]));
    stored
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
