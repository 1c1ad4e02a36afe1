//! lavapipe ends a shader's loops after 65535 iterations and leaves its
//! results silently wrong: a pass cut short this way is an error that says
//! what to lower, never a wrong image; a full scan past the limit is split
//! into chunks that stay under it.

mod common;

use caustics::{GatherMode, LightChoice, Pass2, Scene, Settings};
use common::{closed_pool, render_validated, validated};

#[test]
fn naive_scans_a_map_past_the_devices_loop_limit() {
    // 256² slots: one query alone loops past llvmpipe's 65535 iterations
    // unless the scan is chunked; the frame must still be the sorted one.
    let scene = Scene::pool(LightChoice::Point);
    let settings = |gather| Settings {
        gather,
        photon_map_side: 256,
        size: caustics::render::ImageSize {
            width: 16,
            height: 16,
        },
        trace_depth: 2,
        ..Settings::paper()
    };
    let naive = render_validated(&scene, &settings(GatherMode::Naive));
    let sorted = render_validated(&scene, &settings(GatherMode::Sorted));
    assert_eq!(naive.stats.gather.visited_per_query_mean, 65536.0);
    assert_eq!(naive.stats.gather.queries, sorted.stats.gather.queries);
    assert_eq!(naive.radiance, sorted.radiance);
}

/// A frame that llvmpipe's loop limit must refuse: `Error::LoopLimit`, its
/// message naming `mentions`. A device without the limit renders it.
fn assert_refused_by_the_loop_limit(scene: &Scene, settings: &Settings, mentions: &str) {
    validated(|ctx| {
        let mut renderer = caustics::Renderer::new(ctx, scene, settings).unwrap();
        match renderer.render() {
            Err(e @ caustics::Error::LoopLimit { .. }) => {
                assert!(e.is_usage_error());
                assert!(e.to_string().contains(mentions), "{e}");
            }
            Ok(_) => assert!(
                !ctx.info().name.contains("llvmpipe"),
                "llvmpipe cannot have run every loop"
            ),
            Err(e) => panic!("{e}"),
        }
    });
}

#[test]
fn a_gather_cut_short_by_the_loop_limit_is_an_error() {
    // 1024² slots at every query: past what llvmpipe lets an invocation loop,
    // even in chunks.
    let settings = Settings {
        gather: GatherMode::Naive,
        photon_map_side: 1024,
        size: caustics::render::ImageSize {
            width: 8,
            height: 8,
        },
        trace_depth: 1,
        ..Settings::paper()
    };
    for pass2 in [Pass2::Fused, Pass2::Staged] {
        assert_refused_by_the_loop_limit(
            &Scene::pool(LightChoice::Point),
            &Settings {
                pass2,
                ..settings.clone()
            },
            "--gather sorted/grid",
        );
    }
}

#[test]
fn a_photon_trace_cut_short_by_the_loop_limit_is_an_error() {
    // A closed box of mirrors around the light: photons bounce until they
    // run out of bounces, and 100 000 bounces are past what llvmpipe lets
    // one invocation loop.
    let mut scene = closed_pool(0.4);
    scene.water = None;
    for m in &mut scene.materials {
        *m = caustics::scene::Material::Mirror {
            reflectance: glam::Vec3::ONE,
        };
    }
    let settings = Settings {
        photon_map_side: 8,
        size: caustics::render::ImageSize {
            width: 8,
            height: 8,
        },
        max_bounces: 100_000,
        ..Settings::paper()
    };
    assert_refused_by_the_loop_limit(&scene, &settings, "photon pass");
}
