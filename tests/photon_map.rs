//! Pass 1: the photon SSBO read back holds the counted stored photons, all on
//! a diffuse surface, and sentinels everywhere else.

mod common;

use caustics::photon::{PhotonFate, SENTINEL_COORD};
use caustics::{LightChoice, Renderer, Scene, Settings};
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

        let s = scene.pool.half_size;
        let tolerance = 1e-3;
        for photon in &map {
            let [x, y, z] = photon.position;
            if photon.is_stored() {
                let on_floor =
                    z.abs() < tolerance && x.abs() <= s + tolerance && y.abs() <= s + tolerance;
                let on_wall = (x.abs() - s).abs() < tolerance || (y.abs() - s).abs() < tolerance;
                let below_top = (-tolerance..=scene.pool.wall_height + tolerance).contains(&z);
                assert!(
                    on_floor || (on_wall && below_top),
                    "stored photon off the diffuse surfaces: {photon:?}"
                );
                assert!((photon.power - p.photon_power).abs() <= 1e-6 * p.photon_power);
                let d = photon.direction;
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                assert!(
                    (len - 1.0).abs() < 1e-4,
                    "incident direction is unit: {photon:?}"
                );
            } else {
                assert_eq!(photon.position, [SENTINEL_COORD; 3], "sentinel: {photon:?}");
                assert_eq!(photon.power, 0.0);
            }
        }
    }
}
