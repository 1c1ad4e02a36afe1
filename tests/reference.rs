//! The GPU photon pass against the CPU reference (src/reference): same scene
//! data, same random numbers, so the same photons in the same slots.

mod common;

use caustics::reference::trace_photon_map;
use caustics::{Emission, Kernel, LightChoice, Output, Renderer, Scene, Settings};
use common::{scene_file, small_settings, validated};

/// The pool under both lights (wavy water), and the glass and mirror scenes
/// (spheres, a box, mirrors, several materials).
fn scenes() -> Vec<(&'static str, Scene)> {
    vec![
        ("pool", Scene::pool(LightChoice::Point)),
        ("pool-rect", Scene::pool(LightChoice::Rect)),
        ("glass", scene_file("glass.toml")),
        ("mirror", scene_file("mirror.toml")),
        // Dispersive: photons and camera paths pick wavelengths.
        ("glass, dispersive", scene_file("glass-dispersive.toml")),
    ]
}

#[test]
fn gpu_photon_map_matches_the_cpu_reference() {
    // (name, scene, emission, share of photons that must agree within 1e-4).
    let mut cases: Vec<(String, Scene, Emission, f64)> = scenes()
        .into_iter()
        .map(|(name, scene)| (name.to_string(), scene, Emission::Uniform, 0.999))
        .collect();
    cases.push((
        "pool, aimed".into(),
        Scene::pool(LightChoice::Point),
        Emission::Aimed,
        0.999,
    ));
    // Through the slit, only aimed photons reach the prism in numbers.
    cases.push((
        "prism, aimed".into(),
        scene_file("prism.toml"),
        Emission::Aimed,
        0.999,
    ));
    cases.push((
        "pool-rect, aimed".into(),
        Scene::pool(LightChoice::Rect),
        Emission::Aimed,
        0.999,
    ));
    // Aimed at the glass, most photons cross several curved interfaces, and
    // each crossing amplifies the GPU's transcendental rounding: 1.5 % of
    // the paths end elsewhere (their fates still balance out, below).
    cases.push((
        "glass, aimed".into(),
        scene_file("glass.toml"),
        Emission::Aimed,
        0.98,
    ));
    for (light, scene, emit, agree) in cases {
        let settings = Settings {
            photon_map_side: 128,
            time: 0.37,
            seed: 5,
            emit,
            ..small_settings()
        };
        let (gpu, gpu_scene, params, cells) = common::gpu_photon_pass(&scene, &settings);
        assert_eq!(cells.is_empty(), emit == Emission::Uniform, "{light}");
        let cpu = trace_photon_map(&gpu_scene, &params, &cells);
        assert_eq!(cpu.len(), gpu.len());

        let total = gpu.len();
        let same_fate = gpu
            .iter()
            .zip(&cpu)
            .filter(|(g, c)| g.flags == c.flags)
            .count();
        let close = common::agreeing_photons(&gpu, &cpu);
        let stored_cpu = cpu.iter().filter(|p| p.is_stored()).count();
        eprintln!("{light}: {close} of {total} agree within 1e-4, {same_fate} share their fate, {stored_cpu} stored");
        // Enough stored photons for their positions to be a comparison (the
        // mirror scene stores under 1 %).
        assert!(
            stored_cpu >= 100,
            "{light}: too few stored photons to compare ({stored_cpu})"
        );
        assert!(
            close as f64 >= agree * total as f64,
            "{light}: {close} of {total} photons agree within 1e-4 ({same_fate} share their fate)"
        );
        // Counts of fates agree to the same 0.1 %, beside the paths that
        // diverged: each of those ends in either fate as by a coin toss, so
        // their imbalance is a random walk of that many steps (3 sigma).
        let fate_count = |map: &[caustics::photon::Photon], flags: u32| {
            map.iter().filter(|p| p.flags == flags).count()
        };
        let diverged = (total - same_fate) as f64;
        for flags in 0..4 {
            let (g, c) = (fate_count(&gpu, flags), fate_count(&cpu, flags));
            assert!(
                g.abs_diff(c) as f64 <= 0.001 * total as f64 + 3.0 * diverged.sqrt(),
                "{light}: fate {flags}: GPU {g}, CPU {c} ({diverged} paths diverged)"
            );
        }
    }
}

/// The built-in pool lit by a constant sky light besides its point light.
fn pool_under_sky() -> Scene {
    let mut scene = Scene::pool(LightChoice::Point);
    scene.lights.push(caustics::scene::Light::Sky {
        radiance: 0.4,
        color: glam::Vec3::new(0.8, 0.9, 1.0),
        map: None,
        rotation: 0.0,
        ball_centre: glam::Vec3::ZERO,
        ball_radius: 1.0,
    });
    scene.fit_sun_discs();
    scene
}

/// The built-in pool under a sky map (a bright patch, ground below the
/// horizon) besides its point light.
fn pool_under_sky_map() -> Scene {
    let mut scene = Scene::pool(LightChoice::Point);
    scene.lights.push(caustics::scene::Light::Sky {
        radiance: 0.05,
        color: glam::Vec3::ONE,
        map: Some(std::sync::Arc::new(common::test_sky_map(0.2))),
        rotation: 2.0,
        ball_centre: glam::Vec3::ZERO,
        ball_radius: 1.0,
    });
    scene.fit_sun_discs();
    scene
}

#[test]
fn gpu_image_matches_the_cpu_reference_gather() {
    use caustics::reference::{render_image_through, SceneTracer};
    let orthographic_pool = {
        let mut scene = Scene::pool(LightChoice::Point);
        scene.camera = caustics::scene::Camera::Orthographic {
            origin: glam::Vec3::new(0.1, 0.0, 2.0),
            direction: glam::Vec3::new(0.1, 0.2, -1.0),
            up: glam::Vec3::Y,
            width: 2.2,
            height: 1.8,
        };
        scene
    };
    let cases = [
        (
            "pool",
            Scene::pool(LightChoice::Point),
            2,
            Kernel::Box,
            Output::Radiance,
        ),
        (
            "pool-rect",
            Scene::pool(LightChoice::Rect),
            3,
            Kernel::Cone,
            Output::Radiance,
        ),
        (
            "pool-ortho",
            orthographic_pool,
            2,
            Kernel::Cone,
            Output::Irradiance,
        ),
        (
            "glass",
            scene_file("glass.toml"),
            4,
            Kernel::Box,
            Output::Radiance,
        ),
        (
            "mirror",
            scene_file("mirror.toml"),
            3,
            Kernel::Cone,
            Output::Irradiance,
        ),
        // The sun's shadow rays, and its glints off the water.
        (
            "pool-sun",
            scene_file("pool-sun.toml"),
            2,
            Kernel::Box,
            Output::Radiance,
        ),
        // A sky light's shadow rays, and the sky seen in the water.
        (
            "pool-sky",
            pool_under_sky(),
            2,
            Kernel::Cone,
            Output::Radiance,
        ),
        // A sky map's: drawn from the map and cosine-weighted.
        (
            "pool-sky-map",
            pool_under_sky_map(),
            2,
            Kernel::Box,
            Output::Radiance,
        ),
    ];
    for (light, scene, depth, kernel, output) in cases {
        let settings = Settings {
            photon_map_side: 64,
            size: caustics::render::ImageSize {
                width: 32,
                height: 24,
            },
            trace_depth: depth,
            kernel,
            output,
            ..small_settings()
        };
        let (frame, map, gpu_scene, params, modes) = validated(|ctx| {
            // The reference scans the unsorted map in full, as naive does.
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            let frame = renderer.render().unwrap();
            let map = renderer.photon_map().unwrap();
            let params = renderer.gather_params(map.len() as u32);
            let modes = renderer.gather_constants();
            (frame, map, *renderer.gpu_scene(), params, modes)
        });
        let assets = caustics::scene::assets::pack(&scene);
        let tracer = SceneTracer::new(&gpu_scene).with_assets(&assets);
        let cpu = render_image_through(tracer, &params, &modes, &map);
        let mut worst = 0.0f32;
        let mut within = 0;
        for (g, c) in frame.radiance.iter().zip(&cpu) {
            let err = (0..3)
                .map(|i| (g[i] - c[i]).abs() / c[i].abs().max(1e-3))
                .fold(0.0f32, f32::max);
            worst = worst.max(err);
            within += usize::from(err <= 1e-4);
        }
        eprintln!(
            "{light}: {within} of {} pixels within 1e-4, worst {worst:e}",
            cpu.len()
        );
        // A photon exactly at distance ε, or a march that ends a rounding
        // apart, can flip one pixel; everything else agrees to 1e-4.
        assert!(
            within as f64 >= 0.99 * cpu.len() as f64,
            "{light}: {within} of {} pixels, worst {worst}",
            cpu.len()
        );
    }
}
