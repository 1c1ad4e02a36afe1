//! Pass 2's two forms: the four stages over the hit queue give the fused
//! kernel's image bit for bit, in any number of bands, with every stage
//! timed.

mod common;

use caustics::{
    DirectLight, GatherMode, Kernel, LightChoice, Output, Pass2, Renderer, Scene, Settings,
};
use common::{render_validated, scene_file, small_settings, validated};

fn both_forms(scene: &Scene, settings: &Settings) -> (caustics::Frame, caustics::Frame) {
    let form = |pass2| {
        render_validated(
            scene,
            &Settings {
                pass2,
                ..settings.clone()
            },
        )
    };
    (form(Pass2::Fused), form(Pass2::Staged))
}

fn assert_same_frame(fused: &caustics::Frame, staged: &caustics::Frame, what: &str) {
    assert_eq!(fused.radiance, staged.radiance, "{what}: image");
    let (f, s) = (&fused.stats.gather, &staged.stats.gather);
    assert_eq!(
        (f.queries, f.visited, f.contributing),
        (s.queries, s.visited, s.contributing),
        "{what}: gather counts"
    );
    assert!(f.queries > 0, "{what}: the test must gather");
}

#[test]
fn staged_and_fused_give_the_same_image() {
    let cases: Vec<(&str, Scene, Settings)> = vec![
        (
            "pool, sorted",
            Scene::pool(LightChoice::Point),
            small_settings(),
        ),
        (
            "pool, rect light, grid, cone kernel, depth 4",
            Scene::pool(LightChoice::Rect),
            Settings {
                gather: GatherMode::Grid,
                kernel: Kernel::Cone,
                trace_depth: 4,
                ..small_settings()
            },
        ),
        (
            "pool, naive, direct light in the map, depth 1",
            Scene::pool(LightChoice::Point),
            Settings {
                gather: GatherMode::Naive,
                direct: DirectLight::Photons,
                trace_depth: 1,
                ..small_settings()
            },
        ),
        (
            "pool, irradiance output",
            Scene::pool(LightChoice::Point),
            Settings {
                output: Output::Irradiance,
                gather: GatherMode::Grid,
                ..small_settings()
            },
        ),
        (
            "mirror scene, depth 3",
            scene_file("mirror.toml"),
            Settings {
                trace_depth: 3,
                ..small_settings()
            },
        ),
        ("glass scene", scene_file("glass.toml"), small_settings()),
    ];
    for (what, scene, settings) in &cases {
        let (fused, staged) = both_forms(scene, settings);
        assert_same_frame(&fused, &staged, what);
    }
}

#[test]
fn the_staged_pass_takes_a_wide_image_in_bands() {
    // At depth 4 a row of 2048 pixels may queue 2048 × 16 hits: the queue's
    // budget holds 40 such rows, so 48 rows take two bands.
    let scene = Scene::pool(LightChoice::Point);
    let settings = Settings {
        size: caustics::render::ImageSize {
            width: 2048,
            height: 48,
        },
        trace_depth: 4,
        gather: GatherMode::Grid,
        pass2: Pass2::Staged,
        ..small_settings()
    };
    let (bands, first, second) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        // Two frames on one renderer: the second reuses the queue and must
        // neither race the first nor differ from it.
        let first = renderer.render().unwrap();
        (
            renderer.pass2_band_count(),
            first,
            renderer.render().unwrap(),
        )
    });
    assert!(bands > 1, "{bands} band(s)");
    assert_eq!(first.radiance, second.radiance);
    let fused = render_validated(
        &scene,
        &Settings {
            pass2: Pass2::Fused,
            ..settings
        },
    );
    assert_same_frame(&fused, &first, "two bands");
}

#[test]
fn only_the_staged_pass_times_its_stages() {
    let scene = Scene::pool(LightChoice::Point);
    let (fused, staged) = both_forms(&scene, &small_settings());
    let t = &fused.stats.timings_ms;
    assert_eq!(
        (
            t.gather_walk,
            t.gather_direct,
            t.gather_photons,
            t.gather_resolve
        ),
        (0.0, 0.0, 0.0, 0.0)
    );
    let t = &staged.stats.timings_ms;
    for (stage, ms) in [
        ("walk", t.gather_walk),
        ("shadow rays", t.gather_direct),
        ("photon gather", t.gather_photons),
        ("resolve", t.gather_resolve),
    ] {
        assert!(ms > 0.0 && ms <= t.gather, "{stage}: {ms} of {}", t.gather);
    }
    assert_eq!(
        staged.stats.settings.settings.pass2,
        caustics::Pass2::Staged
    );
}
