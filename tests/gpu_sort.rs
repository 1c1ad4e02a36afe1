//! The GPU-resident radix sort gives exactly the order of a stable CPU sort
//! of the same keys, for random and adversarial keys and for sizes around
//! its block and group boundaries; and in a frame, the GPU-sorted map and
//! cell table equal the CPU path's.

mod common;

use caustics::photon::radix::GpuSort;
use caustics::reference::Rng;
use caustics::{DirectLight, GatherMode, LightChoice, Renderer, Scene, Settings, SortMode};
use common::{closed_pool, small_settings, validated};

/// The stable CPU sort: (key, original index) pairs in key order.
fn stable(keys: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut pairs: Vec<(u32, u32)> = keys.iter().copied().zip(0..).collect();
    pairs.sort_by_key(|p| p.0);
    pairs.into_iter().unzip()
}

#[test]
fn radix_sort_matches_a_stable_cpu_sort() {
    let mut rng = Rng::new(3, 4);
    let mut random = |n: usize, modulus: u64| -> Vec<u32> {
        (0..n)
            .map(|_| {
                let hi = (rng.next_f32() * 65536.0) as u64;
                let lo = (rng.next_f32() * 65536.0) as u64;
                ((hi << 16 | lo) % modulus) as u32
            })
            .collect()
    };
    let mut cases: Vec<(&str, Vec<u32>)> = vec![
        ("empty", vec![]),
        ("one", vec![42]),
        ("random 1000", random(1000, 1 << 32)),
        ("random 65", random(65, 1 << 32)),
        ("few distinct keys 5000", random(5000, 7)),
        ("all equal", vec![0xDEAD_BEEF; 4097]),
        ("sorted", (0..3000).collect()),
        ("reversed", (0..3000).rev().collect()),
        ("all sentinels", vec![u32::MAX; 777]),
        ("large random", random(262_144 + 17, 1 << 32)),
    ];
    let mut sentinels = random(10_000, 1000);
    for (i, k) in sentinels.iter_mut().enumerate() {
        if i % 10 != 0 {
            *k = u32::MAX;
        }
    }
    cases.push(("mostly sentinels", sentinels));
    // The largest map the CPU path supports on this device.
    let largest = {
        let ctx = caustics::gpu::Context::new(&Default::default()).unwrap();
        let side = caustics::render::max_photon_map_side(&ctx) as usize;
        side * side
    };
    cases.push(("the largest photon map", random(largest, 1 << 32)));
    let capacity = cases.iter().map(|c| c.1.len()).max().unwrap() as u32;
    validated(|ctx| {
        let sorter = GpuSort::new(ctx, capacity).unwrap();
        for (name, keys) in &cases {
            let (gpu_keys, gpu_values) = sorter.sort_keys(keys).unwrap();
            let (cpu_keys, cpu_values) = stable(keys);
            assert_eq!(gpu_keys, cpu_keys, "{name}: keys");
            assert_eq!(gpu_values, cpu_values, "{name}: order of equal keys");
        }
    });
}

#[test]
fn gpu_sorted_frame_matches_the_cpu_sorted_frame() {
    let pool = Scene::pool(LightChoice::Point);
    // A lid on the pool, with direct hits stored: every photon is stored, so
    // the map has no sentinels and the cell table's tail is the last
    // photon's to write.
    let closed = closed_pool(0.7); // the light above the water
    let cases = [
        (&pool, GatherMode::Sorted, DirectLight::ShadowRays),
        (&pool, GatherMode::Grid, DirectLight::ShadowRays),
        (&closed, GatherMode::Grid, DirectLight::Photons),
    ];
    for (scene, gather, direct) in cases {
        let run = |sort| {
            let settings = Settings {
                photon_map_side: 100, // not a multiple of the sort's blocks
                gather,
                sort,
                direct,
                ..small_settings()
            };
            validated(|ctx| {
                let mut renderer = Renderer::new(ctx, scene, &settings).unwrap();
                let frame = renderer.render().unwrap();
                let table = if gather == GatherMode::Grid {
                    renderer.cell_starts().unwrap()
                } else {
                    Vec::new()
                };
                // The stored photons' entries: one a photon, or (grid) the
                // table's end.
                let entries = table
                    .last()
                    .map_or(frame.stats.photons.stored as usize, |&end| end as usize);
                let map = renderer.sorted_map().unwrap()[..entries].to_vec();
                (frame, map, table)
            })
        };
        let (cpu_frame, cpu_map, cpu_table) = run(SortMode::Cpu);
        let (gpu_frame, gpu_map, gpu_table) = run(SortMode::Gpu);
        assert!(!cpu_map.is_empty());
        if direct == DirectLight::Photons {
            let p = &cpu_frame.stats.photons;
            assert_eq!(p.stored, p.emitted, "no sentinels");
        }
        assert_eq!(
            gpu_map, cpu_map,
            "{gather:?}: same photons in the same order"
        );
        assert_eq!(gpu_table, cpu_table, "{gather:?}: same cell table");
        assert_eq!(
            gpu_frame.radiance, cpu_frame.radiance,
            "{gather:?}: same image"
        );
        assert_eq!(gpu_frame.stats.transfer.download_bytes, 0, "no download");
        assert_eq!(gpu_frame.stats.transfer.upload_bytes, 0, "no upload");
        assert!(cpu_frame.stats.transfer.download_bytes > 0);
    }
}
