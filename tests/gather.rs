//! Pass 2: the sorted-range gather gives the image of the full scan, and a
//! seed fixes every number.

mod common;

use caustics::{GatherMode, Kernel, LightChoice, Scene, Settings};
use common::{render_validated, scene_file, small_settings};

fn settings(gather: GatherMode, depth: u32) -> Settings {
    Settings {
        gather,
        trace_depth: depth,
        ..small_settings()
    }
}

#[test]
fn naive_and_sorted_give_the_same_image() {
    for light in [LightChoice::Point, LightChoice::Rect] {
        let scene = Scene::pool(light);
        let naive = render_validated(&scene, &settings(GatherMode::Naive, 2));
        let sorted = render_validated(&scene, &settings(GatherMode::Sorted, 2));
        // One light, no mirrors: every photon carries the same power, and a
        // sum of equal terms is the same in any order, so the two gathers
        // agree bit for bit, not just up to summation order.
        assert_eq!(naive.radiance, sorted.radiance, "{light:?}");
        assert_eq!(naive.stats.gather.queries, sorted.stats.gather.queries);
        assert!(
            naive.stats.photons.stored > 0,
            "the test must see caustic photons"
        );
        // The point of sorting: far fewer photons tested per query.
        let n = naive.stats.gather.visited_per_query_mean;
        let s = sorted.stats.gather.visited_per_query_mean;
        assert_eq!(n, (48 * 48) as f64, "naive scans every slot");
        assert!(s < n / 4.0, "sorted visits {s}, naive {n}");
    }
}

#[test]
fn naive_and_sorted_agree_up_to_summation_order() {
    // Cone weights, and the mirror scene's tinted photons, make the sum
    // depend on its order; the two gathers still agree to float rounding.
    let cases = [
        (Scene::pool(LightChoice::Point), Kernel::Cone, 2),
        (scene_file("mirror.toml"), Kernel::Box, 3),
        (scene_file("glass.toml"), Kernel::Cone, 4),
    ];
    for (scene, kernel, depth) in cases {
        let with = |gather| Settings {
            kernel,
            photon_map_side: 96,
            ..settings(gather, depth)
        };
        let naive = render_validated(&scene, &with(GatherMode::Naive));
        let sorted = render_validated(&scene, &with(GatherMode::Sorted));
        assert!(naive.stats.photons.stored > 0);
        for (n, s) in naive.radiance.iter().zip(&sorted.radiance) {
            for c in 0..3 {
                assert!(
                    (n[c] - s[c]).abs() <= 1e-5 * n[c].abs().max(1e-3),
                    "{kernel:?}: naive {n:?}, sorted {s:?}"
                );
            }
        }
    }
}

#[test]
fn caustic_photons_brighten_the_floor() {
    // With the gather on, some pixels must be brighter than with no photons
    // at all: the caustics are in the image, not only in the map.
    let scene = Scene::pool(LightChoice::Point);
    let lit = render_validated(&scene, &settings(GatherMode::Sorted, 1));
    let mut dark_scene = scene.clone();
    if let caustics::scene::Light::Point { intensity, .. } = &mut dark_scene.lights[0] {
        *intensity = 0.0;
    }
    let dark = render_validated(&dark_scene, &settings(GatherMode::Sorted, 1));
    let brighter = lit
        .radiance
        .iter()
        .zip(&dark.radiance)
        .filter(|(a, b)| a[0] > b[0] + 1e-3)
        .count();
    assert!(
        brighter > lit.radiance.len() / 10,
        "only {brighter} pixels lit"
    );
}

#[test]
fn same_seed_same_bytes_other_seed_other_photons() {
    let scene = Scene::pool(LightChoice::Point);
    let a = render_validated(&scene, &settings(GatherMode::Sorted, 3));
    let b = render_validated(&scene, &settings(GatherMode::Sorted, 3));
    let bytes = |f: &caustics::Frame| bytemuck::cast_slice::<[f32; 4], u8>(&f.radiance).to_vec();
    assert_eq!(bytes(&a), bytes(&b), "same seed, same image bit for bit");
    let other = Settings {
        seed: 99,
        ..settings(GatherMode::Sorted, 3)
    };
    let c = render_validated(&scene, &other);
    assert_ne!(bytes(&a), bytes(&c), "another seed moves the photons");
}

#[test]
fn every_depth_renders() {
    let scene = Scene::pool(LightChoice::Point);
    let mut previous_queries = 0;
    for depth in 1..=4 {
        let frame = render_validated(&scene, &settings(GatherMode::Sorted, depth));
        assert!(frame
            .radiance
            .iter()
            .all(|t| t.iter().all(|v| v.is_finite() && *v >= 0.0)));
        // Deeper paths reach more diffuse points.
        assert!(
            frame.stats.gather.queries >= previous_queries,
            "depth {depth}"
        );
        previous_queries = frame.stats.gather.queries;
    }
}

#[test]
fn consecutive_frames_are_identical_and_hazard_free() {
    // Two frames on one renderer reuse every buffer: the second must not race
    // the first (checked across submissions too, see .cargo/config.toml) and
    // must reproduce it exactly.
    let scene = Scene::pool(LightChoice::Point);
    for gather in [GatherMode::Naive, GatherMode::Sorted] {
        let (first, second) = common::validated(|ctx| {
            let mut renderer = caustics::Renderer::new(ctx, &scene, &settings(gather, 2)).unwrap();
            (renderer.render().unwrap(), renderer.render().unwrap())
        });
        assert_eq!(first.radiance, second.radiance, "{gather:?}");
        assert_eq!(first.stats.photons.stored, second.stats.photons.stored);
    }
}
