//! Stochastic progressive photon mapping's per-pixel statistics: the device
//! against the host twin (`render::sppm`), the update's rules over passes,
//! fused and staged pass 2 alike, where the radius shrinks, and the energy
//! of the estimate against the exact floor irradiance.

mod common;

use caustics::abi::{PixelStatistics, MATERIAL_DIFFUSE};
use caustics::bench::converge::ReferenceImage;
use caustics::reference::HitMaterial;
use caustics::reference::{camera_ray, SceneTracer};
use caustics::render::{sppm, ImageSize};
use caustics::{Estimator, Output, Pass2, Renderer, Scene, Settings};
use common::{exact_scene, irradiance_settings, validated};
use glam::Vec3;
use std::path::Path;

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-12)
}

#[test]
fn sppm_is_the_default_and_the_papers_settings_keep_one_radius() {
    assert_eq!(Settings::default().estimator, Estimator::Sppm);
    assert_eq!(Settings::paper().estimator, Estimator::Pppm);
}

#[test]
fn the_first_pass_matches_its_cpu_twin() {
    // pool-floor seen from above the floor: each pixel centre's floor point
    // (pass 0 samples the centres), its first radius from one half of the
    // pass's photons, each half gathered within the radius the other picks
    // (`sppm::first_gather`), then the update.
    let scene = exact_scene("pool-floor");
    let settings = irradiance_settings(48, 128);
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        renderer.add_pass().unwrap();
        let device = renderer.pixel_statistics().unwrap();
        let photons: Vec<_> = renderer
            .photon_map()
            .unwrap()
            .into_iter()
            .filter(|p| p.is_stored())
            .collect();
        let gpu = *renderer.gpu_scene();
        let tracer = SceneTracer::new(&gpu);
        let eps = renderer.gather_radius();
        let side = settings.size.width;
        let (mut compared, mut differ) = (0, 0);
        for i in 0..side * side {
            let (origin, dir) = camera_ray(&gpu, i % side, i / side, side, side);
            let Some(hit) = tracer.intersect(origin, dir, 1e30) else {
                continue;
            };
            let HitMaterial::Index(m) = hit.material else {
                continue;
            };
            if gpu.materials[m as usize].kind != MATERIAL_DIFFUSE {
                continue;
            }
            let n = if hit.normal.dot(dir) > 0.0 {
                -hit.normal
            } else {
                hit.normal
            };
            let near = |half: u32, r: f32| {
                photons.iter().filter(move |p| {
                    let d = Vec3::from(p.position) - hit.position;
                    p.half() == half && d.dot(d) < r * r && p.arrives_against(n)
                })
            };
            let half = |h: u32| -> Vec<(f32, [f32; 3])> {
                near(h, eps)
                    .map(|p| {
                        (
                            (Vec3::from(p.position) - hit.position).length_squared(),
                            p.power,
                        )
                    })
                    .collect()
            };
            let (r, flux, found) = sppm::first_gather(&half(0), &half(1), eps);
            let want = sppm::update(PixelStatistics::default(), r, flux, found, settings.alpha);
            let got = device[i as usize];
            compared += 1;
            let same = close(got.radius, want.radius, 1e-5)
                && got.photons == want.photons
                && (0..3).all(|c| close(got.flux[c], want.flux[c], 1e-4));
            if !same {
                differ += 1;
                println!("pixel {i}: device {got:?}, twin {want:?}");
            }
        }
        println!("{compared} pixels compared, {differ} differ");
        assert!(
            compared as u32 > side * side * 9 / 10,
            "{compared} floor pixels"
        );
        // A photon at the very edge of a ball may fall either way of it by
        // the last bit of the visible point's position.
        assert!(differ * 200 <= compared, "{differ} of {compared} differ");
    });
}

#[test]
fn later_passes_follow_the_update_and_a_pixel_without_photons_keeps_its_radius() {
    // A sparse map (64² photons over 48² pixels): some pixels find none.
    let scene = exact_scene("pool-floor");
    let settings = irradiance_settings(48, 64);
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        renderer.add_pass().unwrap();
        let (mut empty, mut updated) = (0, 0);
        for _ in 1..4 {
            let before = renderer.pixel_statistics().unwrap();
            renderer.add_pass().unwrap();
            let after = renderer.pixel_statistics().unwrap();
            let counts = renderer.pass_gather_counts().unwrap();
            for ((b, a), n) in before.iter().zip(&after).zip(&counts) {
                if b.radius == 0.0 {
                    continue;
                }
                // One hit a pixel (irradiance at depth 1): its photons
                // within the radius are the pixel's M.
                let found = n[2] as f32;
                if found == 0.0 {
                    empty += 1;
                    assert_eq!(
                        a.radius, b.radius,
                        "a pixel without photons keeps its radius"
                    );
                    assert_eq!(a.photons, b.photons);
                    continue;
                }
                updated += 1;
                let want = sppm::update(*b, b.radius, [0.0; 3], found, settings.alpha);
                assert!(close(a.photons, want.photons, 1e-6), "{a:?} {want:?}");
                assert!(close(a.radius, want.radius, 1e-6), "{a:?} {want:?}");
                assert!(a.radius < b.radius);
            }
        }
        println!("{updated} updates, {empty} passes without photons");
        assert!(empty > 0 && updated > 0, "{empty} empty, {updated} updated");
    });
}

#[test]
fn fused_and_staged_pass_2_keep_the_same_statistics() {
    // The built-in pool, radiance at depth 2: pixels with several hits.
    let scene = Scene::pool(caustics::LightChoice::Point);
    let render = |pass2| {
        let settings = Settings {
            size: ImageSize::square(40),
            photon_map_side: 96,
            pass2,
            ..Settings::default()
        };
        validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            let frame = renderer
                .render_passes(caustics::Budget::passes(3), |_| true)
                .unwrap();
            (
                frame.radiance,
                renderer.pixel_statistics().unwrap(),
                frame.stats.gather.visited,
            )
        })
    };
    let (fused_image, fused_stats, fused_visited) = render(Pass2::Fused);
    let (staged_image, staged_stats, staged_visited) = render(Pass2::Staged);
    assert!(fused_stats.iter().any(|s| s.photons > 0.0));
    assert_eq!(fused_stats, staged_stats);
    assert_eq!(fused_image, staged_image);
    assert_eq!(fused_visited, staged_visited);
}

/// After the first pass each pass's grid is made for the largest radius
/// the last one left, not ε: its rows follow the radii down, and no pixel
/// loses a photon for it (the grid gather's statistics are the binary
/// search's, which has no grid, pass after pass).
#[test]
fn the_grid_follows_the_largest_radius_and_loses_no_photon() {
    // pool-floor's lit floor: every pixel finds photons, so every radius
    // shrinks (where one finds none, it keeps ε, and so does the grid).
    let scene = exact_scene("pool-floor");
    let render = |gather| {
        let settings = Settings {
            gather,
            ..irradiance_settings(40, 256)
        };
        validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            let eps = renderer.gather_radius();
            let mut stats = Vec::new();
            for pass in 0..5 {
                let before = renderer.pixel_statistics().unwrap();
                renderer.add_pass().unwrap();
                let largest = before.iter().map(|s| s.radius).fold(0.0, f32::max);
                let radius = renderer.pass_gather_radius();
                if pass == 0 {
                    assert_eq!(radius, eps);
                } else {
                    assert!(largest > 0.0 && largest <= eps, "{largest} against {eps}");
                    assert_eq!(radius, largest);
                }
                if pass == 4 {
                    assert!(radius < 0.9 * eps, "{radius} against {eps}");
                }
                if gather == caustics::GatherMode::Grid {
                    assert_eq!(
                        renderer.grid().reach,
                        caustics::photon::gather_reach(radius)
                    );
                }
                stats.push(renderer.pixel_statistics().unwrap());
            }
            (stats, renderer.frame().unwrap().stats.gather.visited)
        })
    };
    let (grid, grid_visited) = render(caustics::GatherMode::Grid);
    let (sorted, _) = render(caustics::GatherMode::Sorted);
    for (pass, (g, s)) in grid.iter().zip(&sorted).enumerate() {
        for (i, (g, s)) in g.iter().zip(s).enumerate() {
            assert_eq!(g.photons, s.photons, "pass {pass}, pixel {i}");
            assert!(close(g.radius, s.radius, 1e-6), "pass {pass}, pixel {i}");
            assert!(
                (0..3).all(|c| close(g.flux[c], s.flux[c], 1e-4)),
                "pass {pass}, pixel {i}: {g:?} {s:?}"
            );
        }
    }
    assert!(grid_visited > 0);
}

/// The grid spans where photons can be stored: pool-floor's floor alone
/// (one layer of rows, not the water's height above it), and the built-in
/// pool's diffuse floor and walls within its bounds.
#[test]
fn the_grid_spans_the_diffuse_surfaces() {
    let floor = exact_scene("pool-floor");
    let (lo, hi) = floor.photon_bounds();
    let (scene_lo, scene_hi) = floor.bounds();
    assert_eq!((lo.z, hi.z), (0.0, 0.0), "{lo} {hi}");
    assert!(scene_hi.z > 0.4, "the water is above the floor: {scene_hi}");
    assert_eq!(
        (lo.x, lo.y, hi.x, hi.y),
        (scene_lo.x, scene_lo.y, scene_hi.x, scene_hi.y)
    );
    let pool = Scene::pool(caustics::LightChoice::Point);
    let (lo, hi) = pool.photon_bounds();
    let (scene_lo, scene_hi) = pool.bounds();
    assert!(lo.cmpge(scene_lo).all() && hi.cmple(scene_hi).all() && lo.cmplt(hi).all());
}

#[test]
fn the_radius_shrinks_most_where_the_light_is_densest() {
    // pool-sharp's caustic network: after a few passes the brightest pixels
    // (its lines and cusps) gather within smaller radii than the dimmest.
    let scene = exact_scene("pool-sharp");
    let settings = irradiance_settings(128, 512);
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        let frame = renderer
            .render_passes(caustics::Budget::passes(4), |_| true)
            .unwrap();
        let stats = renderer.pixel_statistics().unwrap();
        let mut pixels: Vec<(f32, f32)> = frame
            .radiance
            .iter()
            .zip(&stats)
            .filter(|(_, s)| s.radius > 0.0)
            .map(|(e, s)| (e[0] + e[1] + e[2], s.radius))
            .collect();
        pixels.sort_by(|a, b| a.0.total_cmp(&b.0));
        let tenth = pixels.len() / 10;
        let mean = |p: &[(f32, f32)]| p.iter().map(|x| x.1).sum::<f32>() / p.len() as f32;
        let (dim, bright) = (
            mean(&pixels[..tenth]),
            mean(&pixels[pixels.len() - tenth..]),
        );
        let eps = renderer.gather_radius();
        println!(
            "mean radius / ε: dimmest tenth {:.3}, brightest tenth {:.3}",
            dim / eps,
            bright / eps
        );
        assert!(bright < dim, "bright {bright}, dim {dim}");
    });
}

/// Issue 24's aim: the mean over the floor within 0.5 % of the exact
/// answer's from the first pass, at the defaults, on both references; here
/// over the interior, ε from the floor's edges, where no gather disc hangs
/// over the edge (at the edge a disc finds no photons past it, and every
/// estimator with a radius loses there: 0.45 % of the whole view's mean on
/// both references, pppm and sppm alike). The gather alone misses it on
/// pool-sharp (a pixel's radius differs from its neighbours', and a balloon
/// estimator's mean then drifts); combined with light tracing, which is
/// the default, it holds (figures: docs/convergence/README.md).
#[test]
fn the_mean_over_the_floor_keeps_the_exact_energy_at_every_pass() {
    for name in ["pool-floor", "pool-sharp"] {
        let scene = exact_scene(name);
        let reference = ReferenceImage::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/{name}_E_512.exr")),
        )
        .unwrap();
        let settings = Settings {
            output: Output::Irradiance,
            trace_depth: 1,
            ..Settings::default()
        };
        validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            let side = settings.size.width as usize;
            let pixel = scene.size() / side as f32;
            let margin = (renderer.gather_radius() / pixel).ceil() as usize;
            let interior_mean = |v: &[f64]| {
                let rows = margin..side - margin;
                let n = rows.len() * rows.len();
                let sum: f64 = rows
                    .clone()
                    .flat_map(|y| rows.clone().map(move |x| v[y * side + x]))
                    .sum();
                sum / n as f64
            };
            let exact = interior_mean(&reference.values);
            for pass in 1..=6 {
                renderer.add_pass().unwrap();
                let frame = renderer.frame().unwrap();
                let values: Vec<f64> = frame
                    .radiance
                    .iter()
                    .map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0)
                    .collect();
                let ratio = interior_mean(&values) / exact;
                println!("{name} pass {pass}: interior mean / exact {ratio:.4}");
                assert!((ratio - 1.0).abs() < 0.005, "{name} pass {pass}: {ratio}");
            }
        });
    }
}
