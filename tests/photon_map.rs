//! Pass 1: the photon SSBO read back holds the counted stored photons, all on
//! a diffuse surface, and sentinels everywhere else.

mod common;

use caustics::photon::{PhotonFate, SENTINEL_COORD};
use caustics::{GatherMode, LightChoice, Renderer, Scene, Settings};
use common::{small_settings, validated};

#[test]
fn stored_photons_lie_on_diffuse_surfaces_and_the_rest_are_sentinels() {
    for light in [LightChoice::Point, LightChoice::Rect] {
        let scene = Scene::pool(light);
        let settings = Settings {
            photon_map_side: 64,
            ..small_settings()
        };
        let (frame, map) = validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            let frame = renderer.render().unwrap();
            (frame, renderer.photon_map().unwrap())
        });
        assert_eq!(map.len(), 64 * 64);
        let count = |fate: PhotonFate| map.iter().filter(|p| p.fate() == Some(fate)).count() as u64;
        let p = &frame.stats.photons;
        assert_eq!(count(PhotonFate::Stored), p.stored, "{light:?}");
        assert_eq!(count(PhotonFate::Escaped), p.escaped);
        assert_eq!(count(PhotonFate::Direct), p.direct);
        assert_eq!(count(PhotonFate::Exhausted), p.exhausted);
        assert_eq!(p.stored + p.escaped + p.direct + p.exhausted, p.emitted);
        assert!(p.stored > 0 && p.escaped > 0, "{p:?}");

        // The pool: floor [-1, 1]² at z = 0, walls 0.8 m tall.
        let (s, wall_height) = (1.0f32, 0.8f32);
        let photon_power = renderer_photon_power(&scene, &settings);
        let tolerance = 1e-3;
        for photon in &map {
            let [x, y, z] = photon.position;
            if photon.is_stored() {
                let on_floor =
                    z.abs() < tolerance && x.abs() <= s + tolerance && y.abs() <= s + tolerance;
                let on_x_wall = (x.abs() - s).abs() < tolerance;
                let on_y_wall = (y.abs() - s).abs() < tolerance;
                let on_wall = on_x_wall || on_y_wall;
                let below_top = (-tolerance..=wall_height + tolerance).contains(&z);
                assert!(
                    on_floor || (on_wall && below_top),
                    "stored photon off the diffuse surfaces: {photon:?}"
                );
                // No mirrors: every photon keeps its light's Φ / N.
                assert_eq!(photon.power, photon_power);
                // Travelling into the surface it landed on: down into the
                // floor, out along a wall's normal (either, in a corner).
                let d = photon.direction();
                let outward =
                    |on: bool, c: f32, dc: f32| if on { dc * c.signum() } else { f32::MIN };
                let into = if on_floor {
                    d.z
                } else {
                    outward(on_x_wall, x, d.x).max(outward(on_y_wall, y, d.y))
                };
                assert!(
                    on_floor && into < 0.0 || !on_floor && into > 0.0,
                    "{photon:?}"
                );
            } else {
                assert_eq!(photon.position, [SENTINEL_COORD; 3], "sentinel: {photon:?}");
                assert_eq!(photon.power, [0.0; 3]);
            }
        }
    }
}

/// Φ / N of the pool's one light, as the scene upload computes it.
fn renderer_photon_power(scene: &Scene, settings: &Settings) -> [f32; 3] {
    let gpu =
        caustics::scene::GpuScene::new(scene, settings.time, 1.0, settings.photon_count() as u32)
            .unwrap();
    let expected = scene.lights[0].power() / settings.photon_count() as f32;
    let actual = gpu.lights()[0].photon_power;
    assert!(
        (glam::Vec3::from(actual) - expected).abs().max_element() < 1e-6 * expected.max_element()
    );
    actual
}

#[test]
fn every_gather_takes_the_largest_map_the_device_holds() {
    // The grid gather files each photon once, in its own cell, so its
    // sorted map is as large as the map.
    validated(|ctx| {
        let side = caustics::render::max_photon_map_side(ctx);
        for gather in [GatherMode::Naive, GatherMode::Sorted, GatherMode::Grid] {
            let settings = |photon_map_side| Settings {
                gather,
                photon_map_side,
                ..small_settings()
            };
            assert!(settings(side).validate_for(ctx).is_ok(), "{gather:?}");
            let err = settings(side + 1).validate_for(ctx).unwrap_err();
            assert!(
                matches!(err, caustics::Error::PhotonMapTooLarge { .. }),
                "{gather:?}: {err}"
            );
        }
    });
}
