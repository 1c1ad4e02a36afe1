//! The staging round trip on the device: device-local → readback staging →
//! host, and host → upload staging → device-local, for photon maps of
//! 64² to 512² photons (32 bytes each). Wall clock, submit to data in place.

use caustics::bench::transfer::RoundTrip;
use caustics::gpu::{Context, ContextOptions};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn round_trip(c: &mut Criterion) {
    let ctx = match Context::new(&ContextOptions::default()) {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("no Vulkan device, skipping the staging benchmark: {e}");
            return;
        }
    };
    let mut group = c.benchmark_group("staging");
    for side in [64u64, 128, 256, 512] {
        let bytes = side * side * 32;
        let mut trip = RoundTrip::new(&ctx, bytes).expect("buffers");
        group.throughput(Throughput::Bytes(bytes));
        group.bench_function(BenchmarkId::new("download", format!("{side}²")), |b| {
            b.iter(|| trip.download(false, 1).expect("download"))
        });
        group.bench_function(BenchmarkId::new("upload", format!("{side}²")), |b| {
            b.iter(|| trip.upload(false, 1).expect("upload"))
        });
    }
    group.finish();
}

criterion_group!(benches, round_trip);
criterion_main!(benches);
