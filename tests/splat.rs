//! Light tracing beside SPPM's gather (`--splat direct`): the device's
//! binning against its host twin (`render::splat::bin`), the splat alone
//! unbiased against the exact floor irradiance, pixels the camera sees
//! through water left to the gather, and the combination sharper than the
//! gather alone on sharp caustics (figures: docs/convergence/README.md).

mod common;

use caustics::abi::{SplatSum, SPLAT_HALF_WORDS, SPLAT_WORDS};
use caustics::bench::converge::ReferenceImage;
use caustics::render::{splat, ImageSize};
use caustics::{LightChoice, Renderer, Scene, Settings, Splat};
use common::{exact_scene, irradiance_settings, validated};

fn reference(name: &str) -> ReferenceImage {
    let (_, exr) = common::exact_reference(name);
    ReferenceImage::load(&exr).unwrap()
}

#[test]
fn the_splat_is_the_default_with_sppm_and_off_otherwise() {
    assert_eq!(Settings::default().splat, Splat::Direct);
    assert_eq!(Settings::paper().splat, Splat::Off);
}

#[test]
fn the_binning_matches_its_cpu_twin() {
    let scene = exact_scene("pool-sharp");
    let settings = irradiance_settings(64, 256);
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        renderer.add_pass().unwrap();
        let photons = renderer.photon_map().unwrap();
        let targets = renderer.splat_targets().unwrap();
        let words = renderer.pass_splat_words().unwrap();
        let host = splat::bin(
            &photons,
            &targets,
            &renderer.gpu_scene().camera,
            (64, 64),
            renderer.splat_quanta_per_watt(),
        );
        assert!(
            targets.iter().all(|t| t.direct == 1),
            "the floor is seen directly"
        );
        let (mut same, mut binned) = (0, 0);
        for (i, halves) in host.iter().enumerate() {
            let device = |half: usize| {
                let w = &words[i * SPLAT_WORDS as usize + half * SPLAT_HALF_WORDS as usize..];
                let sum = [0, 1, 2].map(|c| w[c] as u64 | (w[4 + c] as u64) << 32);
                (sum, w[3])
            };
            same += usize::from(halves[0] == device(0) && halves[1] == device(1));
            binned += (halves[0].1 + halves[1].1) as usize;
        }
        let stored = photons.iter().filter(|p| p.is_stored()).count();
        // A photon on a pixel's edge may fall either side where the
        // device's arithmetic rounds otherwise (fused multiply-adds).
        assert!(
            same * 100 >= host.len() * 99,
            "{same} of {} pixels",
            host.len()
        );
        assert!(binned * 100 >= stored * 99, "{binned} of {stored} binned");
    });
}

#[test]
fn the_splat_alone_keeps_the_exact_energy() {
    // Unbiased with no radius: the mean over the whole floor, edges
    // included, is the exact one to within its noise (~0.1 % here).
    for name in ["pool-floor", "pool-sharp"] {
        let scene = exact_scene(name);
        let settings = irradiance_settings(512, 1024);
        let splats: Vec<SplatSum> = validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            renderer.reset();
            renderer.add_pass().unwrap();
            renderer.add_pass().unwrap();
            renderer.frame_and_film(&scene).unwrap().1.splat_sums
        });
        let image: Vec<[f32; 4]> = splats
            .iter()
            .map(|s| {
                assert_eq!(s.direct_passes, 2);
                let c = |c: usize| (s.value[c] + s.other_value[c]) / 2.0;
                [c(0), c(1), c(2), 1.0]
            })
            .collect();
        let ratio = reference(name).error_of(&image).mean_ratio;
        assert!((ratio - 1.0).abs() < 0.003, "{name}: mean / exact {ratio}");
    }
}

#[test]
fn pixels_seen_through_water_keep_the_gather() {
    // The built-in pool from above: the floor is seen through the water, so
    // only pixels whose rays meet a wall or the deck first are combined;
    // every other pixel is the gather's alone, bit for bit.
    let scene = Scene::pool(LightChoice::default());
    let render = |splat: Splat| {
        let settings = Settings {
            size: ImageSize::square(48),
            photon_map_side: 128,
            splat,
            ..Settings::default()
        };
        validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            renderer.reset();
            renderer.add_pass().unwrap();
            renderer.add_pass().unwrap();
            renderer.frame_and_film(&scene).unwrap()
        })
    };
    let (with, film) = render(Splat::Direct);
    let (without, _) = render(Splat::Off);
    let through_water = film
        .splat_sums
        .iter()
        .filter(|s| s.direct_passes == 0)
        .count();
    assert!(through_water > 48 * 48 / 4, "{through_water} pixels");
    for (i, s) in film.splat_sums.iter().enumerate() {
        if s.direct_passes == 0 {
            assert_eq!(with.radiance[i], without.radiance[i], "pixel {i}");
        }
    }
}

#[test]
fn the_combination_sharpens_caustic_lines_and_keeps_the_energy() {
    // Four default passes: on pool-sharp the gather's radius blurs every
    // line and the combination takes the splat there; on pool-floor's
    // gentle light it keeps the gather (within 3 %). Both keep the mean.
    for (name, at_most) in [("pool-sharp", 0.7), ("pool-floor", 1.03)] {
        let scene = exact_scene(name);
        let reference = reference(name);
        let l1 = |splat: Splat| {
            let settings = Settings {
                splat,
                ..irradiance_settings(512, 1024)
            };
            let frame = validated(|ctx| {
                let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
                renderer
                    .render_passes(caustics::Budget::passes(4), |_| true)
                    .unwrap()
            });
            let error = reference.error_of(&frame.radiance);
            (error.relative_l1, error.mean_ratio)
        };
        let (combined, ratio) = l1(Splat::Direct);
        let (gather, _) = l1(Splat::Off);
        println!("{name}: rel. L1 {combined:.4} combined, {gather:.4} gathered; mean {ratio:.4}");
        assert!(
            combined < at_most * gather,
            "{name}: {combined} vs {gather}"
        );
        assert!((ratio - 1.0).abs() < 0.005, "{name}: mean / exact {ratio}");
    }
}

#[test]
fn a_film_holds_the_splat_and_a_resumed_render_goes_on_bit_for_bit() {
    let scene = exact_scene("pool-sharp");
    let settings = irradiance_settings(48, 128);
    let (whole, resumed) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        let whole = renderer
            .render_passes(caustics::Budget::passes(3), |_| true)
            .unwrap();
        let mut first = Renderer::new(ctx, &scene, &settings).unwrap();
        first
            .render_passes(caustics::Budget::passes(2), |_| true)
            .unwrap();
        let (_, film) = first.frame_and_film(&scene).unwrap();
        let film = caustics::render::film::Film::from_bytes(&film.to_bytes(), "film").unwrap();
        assert_eq!(film.splat_sums.len(), 48 * 48);
        let mut second = Renderer::new(ctx, &scene, &settings).unwrap();
        second.resume(&scene, &film).unwrap();
        second.add_pass().unwrap();
        (whole, second.frame().unwrap())
    });
    assert_eq!(whole.radiance, resumed.radiance);
}
