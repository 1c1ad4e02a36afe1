//! The CPU sort between the passes: ours (partition sentinels, sort the
//! stored prefix) against C qsort over the whole map (the paper's choice),
//! on maps shaped like the pool's (about 14 % stored photons).

use caustics::photon::{
    encode_direction, qsort_photon_map, sort_photon_map, Photon, SENTINEL_COORD,
};
use caustics::reference::Rng;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};

fn pool_like_map(side: u32) -> Vec<Photon> {
    let mut rng = Rng::new(7, side);
    (0..side * side)
        .map(|_| {
            let stored = rng.next_f32() < 0.14;
            let x = rng.next_f32() * 2.0 - 1.0;
            let y = rng.next_f32() * 2.0 - 1.0;
            Photon {
                position: if stored {
                    [x, y, 0.0]
                } else {
                    [SENTINEL_COORD; 3]
                },
                flags: if stored { 0 } else { 1 },
                power: [1e-3; 3],
                direction: encode_direction(-glam::Vec3::Z),
            }
        })
        .collect()
}

fn sorts(c: &mut Criterion) {
    let mut group = c.benchmark_group("sort");
    for side in [64u32, 128, 256, 512] {
        let map = pool_like_map(side);
        group.bench_with_input(
            BenchmarkId::new("ours", format!("{side}²")),
            &map,
            |b, map| {
                b.iter_batched_ref(
                    || map.clone(),
                    |m| sort_photon_map(m, 0),
                    BatchSize::LargeInput,
                )
            },
        );
        group.bench_with_input(
            BenchmarkId::new("qsort", format!("{side}²")),
            &map,
            |b, map| {
                b.iter_batched_ref(
                    || map.clone(),
                    |m| qsort_photon_map(m, 0),
                    BatchSize::LargeInput,
                )
            },
        );
    }
    group.finish();
}

criterion_group!(benches, sorts);
criterion_main!(benches);
