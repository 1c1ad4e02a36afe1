//! Progressive rendering: a one-pass render is the ordinary frame, the mean
//! over passes converges to the exact answer of `tests/data`, the same seed
//! gives the same bytes, and every mode stays validation-clean over passes.

mod common;

use caustics::bench::converge::ReferenceImage;
use caustics::{
    Budget, Emission, GatherMode, LightChoice, Output, Renderer, Scene, Settings, SortMode,
};
use common::{small_settings, validated};

fn bits(frame: &caustics::Frame) -> Vec<u32> {
    frame
        .radiance
        .iter()
        .flat_map(|p| p.map(f32::to_bits))
        .collect()
}

#[test]
fn one_pass_is_the_ordinary_frame_and_reset_starts_over() {
    let scene = Scene::pool(LightChoice::Rect);
    let settings = small_settings();
    let (single, passes, again) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        let single = renderer.render().unwrap();
        let passes = renderer.render_passes(Budget::passes(3), |_| true).unwrap();
        let again = renderer.render_passes(Budget::passes(1), |_| true).unwrap();
        (single, passes, again)
    });
    assert_eq!(
        bits(&single),
        bits(&again),
        "a reset renderer repeats pass 0"
    );
    assert_ne!(bits(&single), bits(&passes), "later passes add new samples");
    let p = &single.stats.progressive;
    assert_eq!(p.passes, 1);
    assert_eq!(p.final_gather_radius, single.stats.settings.gather_radius);
    let p = &passes.stats.progressive;
    assert_eq!(p.passes, 3);
    // r_2² = ε² (1 + α) / 2, r_3² = r_2² (2 + α) / 3.
    let eps = passes.stats.settings.gather_radius as f64;
    let alpha = p.alpha as f64;
    let expected = eps * ((1.0 + alpha) / 2.0 * (2.0 + alpha) / 3.0).sqrt();
    assert!((p.final_gather_radius as f64 - expected).abs() < 1e-6 * eps);
    assert_eq!(passes.stats.photons.emitted, 3 * settings.photon_count());
    let (t, total) = (&passes.stats.timings_ms, &passes.stats.timings_total_ms);
    assert!((t.photon_pass * 3.0 - total.photon_pass).abs() < 1e-9 * total.photon_pass.max(1.0));
}

#[test]
fn the_same_seed_and_pass_count_give_the_same_bytes() {
    let scene = Scene::pool(LightChoice::Point);
    let render = |seed: u32| {
        let settings = Settings {
            seed,
            ..small_settings()
        };
        validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            bits(&renderer.render_passes(Budget::passes(4), |_| true).unwrap())
        })
    };
    let a = render(3);
    assert_eq!(a, render(3));
    assert_ne!(a, render(4));
}

/// The shared reference scene at a quarter of the reference's size: the
/// error after 64 passes is under half of one pass's, and the mean stays
/// within 1 % of the exact answer at every pass count.
#[test]
fn the_error_against_the_exact_answer_falls_with_the_passes() {
    let (scene_path, reference_path) = common::exact_reference("pool-floor");
    let scene = caustics::scene::file::load(&scene_path).unwrap().scene;
    let settings = Settings {
        photon_map_side: 256,
        size: caustics::render::ImageSize {
            width: 128,
            height: 128,
        },
        trace_depth: 1,
        gather_radius_fraction: 0.008,
        output: Output::Irradiance,
        ..Settings::default()
    };
    let reference = ReferenceImage::load(&reference_path)
        .unwrap()
        .at_size(128, 128)
        .unwrap();
    let errors = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        renderer.reset();
        let mut errors = Vec::new();
        while renderer.passes() < 64 {
            renderer.add_pass().unwrap();
            if renderer.passes().is_power_of_two() {
                let frame = renderer.frame().unwrap();
                errors.push((renderer.passes(), reference.error_of(&frame.radiance)));
            }
        }
        errors
    });
    for (passes, e) in &errors {
        eprintln!(
            "{passes} passes: rel. L1 {:.2} %, mean / ref {:.4}",
            100.0 * e.relative_l1,
            e.mean_ratio
        );
        assert!((e.mean_ratio - 1.0).abs() < 0.01, "{passes} passes: {e:?}");
    }
    let (first, last) = (errors[0].1, errors[errors.len() - 1].1);
    assert!(
        last.relative_l1 < 0.5 * first.relative_l1,
        "64 passes: {last:?}, one: {first:?}"
    );
    for pair in errors.windows(2) {
        assert!(pair[1].1.relative_l1 < pair[0].1.relative_l1, "{errors:?}");
    }
}

/// Every gather, both sorts, both lights and both forms of pass 2 over
/// three passes (jittered camera samples, rect-light samples, shrinking
/// radii, the sums on the device) with no validation message.
#[test]
fn passes_are_validation_clean_in_every_mode() {
    let modes = [
        (GatherMode::Naive, SortMode::Cpu, Emission::Uniform),
        (GatherMode::Sorted, SortMode::Cpu, Emission::Uniform),
        (GatherMode::Sorted, SortMode::Gpu, Emission::Aimed),
        (GatherMode::Grid, SortMode::Cpu, Emission::Aimed),
        (GatherMode::Grid, SortMode::Gpu, Emission::Uniform),
    ];
    for light in [LightChoice::Point, LightChoice::Rect] {
        let scene = Scene::pool(light);
        for (gather, sort, emit) in modes {
            let settings = Settings {
                gather,
                sort,
                emit,
                ..small_settings()
            };
            let frame = validated(|ctx| {
                let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
                renderer.render_passes(Budget::passes(3), |_| true).unwrap()
            });
            assert_eq!(frame.stats.progressive.passes, 3);
            assert!(
                frame
                    .radiance
                    .iter()
                    .all(|p| p.iter().all(|c| c.is_finite())),
                "{light:?} {gather:?} {sort:?}"
            );
        }
    }
    // The staged pass 2 draws the same random numbers as the fused one.
    let scene = Scene::pool(LightChoice::Rect);
    let image = |pass2| {
        let settings = Settings {
            pass2,
            ..small_settings()
        };
        validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            bits(&renderer.render_passes(Budget::passes(2), |_| true).unwrap())
        })
    };
    assert_eq!(
        image(caustics::Pass2::Fused),
        image(caustics::Pass2::Staged)
    );
}

#[test]
fn a_budget_stops_at_whichever_comes_first() {
    let both = Budget {
        passes: Some(3),
        seconds: Some(10.0),
    };
    assert!(both.allows_another(0, 100.0, 50.0), "always one pass");
    assert!(both.allows_another(2, 1.0, 1.0));
    assert!(!both.allows_another(3, 1.0, 1.0), "the pass count");
    assert!(
        !both.allows_another(2, 9.5, 1.0),
        "a pass that would end late"
    );
    let seconds = Budget {
        passes: None,
        seconds: Some(2.0),
    };
    assert!(seconds.allows_another(1000, 1.0, 0.5));
    assert!(!seconds.allows_another(1, 1.9, 0.5));
    assert!(
        !Budget::default().allows_another(1, 0.0, 0.0),
        "no budget: one pass"
    );
}
