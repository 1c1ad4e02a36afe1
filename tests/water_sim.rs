//! The simulated water against physics: the volume is kept without damping,
//! a drop's ring spreads at √(g·d), a grid sampled from the sines gives the
//! sines' floor irradiance, the device's march bound never lets the root
//! finder miss a crossing, and the GPU photon pass through the grid is the
//! CPU reference's. Every render runs under validation.

mod common;

use caustics::reference::{trace_photon_map_through, HitMaterial, SceneTracer};
use caustics::scene::{Camera, Drop, Scene, Simulation, GRAVITY};
use caustics::{LightChoice, Output, Renderer, Settings};
use common::{small_settings, validated};
use glam::{Vec2, Vec3};

const HEADER: usize = caustics::abi::WATER_GRID_HEADER as usize;

fn simulation(resolution: u32, damping: f32, drops: Vec<Drop>) -> Simulation {
    Simulation {
        resolution,
        damping,
        speed: None,
        step: None,
        drops,
        rain: None,
    }
}

/// The built-in pool with its water simulated.
fn simulated_pool(sim: Simulation) -> Scene {
    let mut scene = Scene::pool(LightChoice::Point);
    scene.water.as_mut().unwrap().simulation = Some(sim);
    scene
}

fn mean_height(grid: &[f32]) -> f64 {
    let points = &grid[HEADER..];
    points.iter().map(|&v| v as f64).sum::<f64>() / points.len() as f64
}

#[test]
fn the_volume_is_kept_without_damping() {
    let scene = simulated_pool(simulation(128, 0.0, Vec::new()));
    let (before, after, amplitude) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &small_settings()).unwrap();
        let before = renderer.water_grid().unwrap().unwrap();
        renderer.water_sim_mut().unwrap().step_by(1000).unwrap();
        let after = renderer.water_grid().unwrap().unwrap();
        renderer.render().unwrap();
        (mean_height(&before), mean_height(&after), after[0])
    });
    println!("mean height {before:.3e} m -> {after:.3e} m after 1000 steps (amplitude bound {amplitude:.4} m)");
    assert!(amplitude > 0.005, "the waves died: {amplitude}");
    assert!((after - before).abs() < 1e-5, "{before} -> {after}");
}

/// With light damping the level surface (the grid's mean height) is
/// neutral: a step that rounds the level mode's factor off 1 lets the
/// scheme amplify it by 1 / (damping dt), and the whole surface drifts.
#[test]
fn a_level_surface_stays_level_under_light_damping() {
    let scene = simulated_pool(simulation(64, 0.05, Vec::new()));
    let (before, after, amplitude) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &small_settings()).unwrap();
        let before = renderer.water_grid().unwrap().unwrap();
        renderer.water_sim_mut().unwrap().step_by(40_000).unwrap();
        let after = renderer.water_grid().unwrap().unwrap();
        (mean_height(&before), mean_height(&after), after[0])
    });
    println!(
        "mean height {before:.3e} m -> {after:.3e} m after 40000 steps (max |c| {amplitude:.4} m)"
    );
    // Kept to rounding; the drifting form moved it past itself (08d9731).
    assert!(
        (after - before).abs() < 0.25 * before.abs(),
        "{before} -> {after}"
    );
    assert!(amplitude < 0.05, "the surface grew: max |c| {amplitude}");
}

/// Flat water 0.5 m deep over [-1, 1]², a drop at the centre at t = 0.
fn drop_scene(resolution: u32) -> Scene {
    let mut scene = simulated_pool(simulation(
        resolution,
        0.0,
        vec![Drop {
            centre: Vec2::ZERO,
            time: 0.0,
            amplitude: 0.01,
            radius: 0.02,
        }],
    ));
    scene.water.as_mut().unwrap().waves.clear();
    scene
}

/// The radius of the ring's crest along +x through the centre.
fn crest_radius(grid: &[f32], side: usize) -> f64 {
    let row = side / 2;
    let dx = 2.0 / side as f64;
    let (mut best, mut at) = (f64::MIN, 0.0);
    for i in side / 2..side {
        let v = grid[HEADER + row * side + i] as f64;
        let x = -1.0 + (i as f64 + 0.5) * dx;
        if x > 0.08 && v > best {
            best = v;
            at = x;
        }
    }
    at
}

#[test]
fn a_drop_s_ring_spreads_at_the_shallow_water_speed() {
    let side = 512;
    let scene = drop_scene(side as u32);
    let (r1, r2, t1, t2) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &small_settings()).unwrap();
        renderer.set_time(0.12).unwrap();
        let t1 = renderer.water_sim().unwrap().time();
        let r1 = crest_radius(&renderer.water_grid().unwrap().unwrap(), side);
        renderer.set_time(0.30).unwrap();
        let t2 = renderer.water_sim().unwrap().time();
        let r2 = crest_radius(&renderer.water_grid().unwrap().unwrap(), side);
        (r1, r2, t1 as f64, t2 as f64)
    });
    let speed = (r2 - r1) / (t2 - t1);
    let expected = (GRAVITY as f64 * 0.5).sqrt();
    let error = (speed - expected).abs() / expected;
    println!("crest at {r1:.4} m ({t1:.4} s) and {r2:.4} m ({t2:.4} s): {speed:.4} m/s, √(g·d) = {expected:.4} m/s ({:.2} %)", 100.0 * error);
    assert!(error < 0.05, "{speed} m/s against {expected} m/s");
}

/// The pool's floor under its waves, seen from above as irradiance.
fn top_view(mut scene: Scene) -> Scene {
    scene.camera = Camera::Orthographic {
        origin: Vec3::new(0.0, 0.0, 2.0),
        direction: -Vec3::Z,
        up: Vec3::Y,
        width: 1.6,
        height: 1.6,
    };
    scene
}

#[test]
fn a_grid_sampled_from_the_sines_gives_their_floor_irradiance() {
    let sines = top_view(Scene::pool(LightChoice::Point));
    let grid = top_view(simulated_pool(simulation(512, 0.0, Vec::new())));
    let settings = Settings {
        photon_map_side: 1024,
        size: caustics::render::ImageSize {
            width: 64,
            height: 64,
        },
        trace_depth: 1,
        gather_radius_fraction: 0.006,
        output: Output::Irradiance,
        ..Settings::paper()
    };
    let (a, b) = validated(|ctx| {
        let render = |scene: &Scene| {
            let mut r = Renderer::new(ctx, scene, &settings).unwrap();
            r.reset();
            for _ in 0..4 {
                r.add_pass().unwrap();
            }
            r.frame().unwrap().radiance
        };
        (render(&sines), render(&grid))
    });
    // Blocks of 8×8 pixels (0.2 m): the caustic network's cells, averaged.
    let block = |img: &[[f32; 4]], bx: usize, by: usize| {
        let mut sum = 0.0f64;
        for y in by * 8..(by + 1) * 8 {
            for x in bx * 8..(bx + 1) * 8 {
                sum += img[y * 64 + x][1] as f64;
            }
        }
        sum / 64.0
    };
    let mut worst = 0.0f64;
    let (mut total_a, mut total_b) = (0.0, 0.0);
    for by in 0..8 {
        for bx in 0..8 {
            let (ea, eb) = (block(&a, bx, by), block(&b, bx, by));
            worst = worst.max((ea - eb).abs() / ea);
            total_a += ea;
            total_b += eb;
        }
    }
    let overall = (total_a - total_b).abs() / total_a;
    println!(
        "blocks: worst {:.2} % apart; overall {:.3} %",
        100.0 * worst,
        100.0 * overall
    );
    assert!(worst < 0.05, "a block is {:.2} % off", 100.0 * worst);
    assert!(overall < 0.01, "{:.3} % off overall", 100.0 * overall);
}

#[test]
fn the_march_bound_never_misses_a_crossing() {
    let drops = vec![
        Drop {
            centre: Vec2::new(0.2, -0.1),
            time: 0.0,
            amplitude: 0.02,
            radius: 0.02,
        },
        Drop {
            centre: Vec2::new(-0.4, 0.3),
            time: 0.02,
            amplitude: -0.015,
            radius: 0.015,
        },
    ];
    let scene = simulated_pool(simulation(256, 0.0, drops));
    let (gpu, grid) = validated(|ctx| {
        let settings = Settings {
            time: 0.08,
            ..small_settings()
        };
        let r = Renderer::new(ctx, &scene, &settings).unwrap();
        (*r.gpu_scene(), r.water_grid().unwrap().unwrap())
    });
    let tracer = SceneTracer::with_water_grid(&gpu, &grid);
    // The device's bound holds: the steepest slope met on a dense sample.
    let mut steepest = 0.0f32;
    for j in 0..800 {
        for i in 0..800 {
            let p = Vec2::new(
                -1.0 + (i as f32 + 0.5) / 400.0,
                -1.0 + (j as f32 + 0.5) / 400.0,
            );
            let n = tracer.water_normal(p);
            steepest = steepest.max((n.x * n.x + n.y * n.y).sqrt() / n.z);
        }
    }
    println!(
        "steepest slope {steepest:.4}, bound {:.4}",
        tracer.water_slope()
    );
    assert!(
        steepest <= tracer.water_slope(),
        "{steepest} > {}",
        tracer.water_slope()
    );
    // Random rays: the first crossing the finder returns is the first one a
    // dense march finds.
    let mut rng = caustics::reference::Rng::new(3, 0);
    let mut checked = 0;
    for _ in 0..2000 {
        let from_above = rng.next_f32() < 0.5;
        let o = Vec3::new(
            rng.next_f32() * 1.6 - 0.8,
            rng.next_f32() * 1.6 - 0.8,
            if from_above { 0.6 } else { 0.42 },
        );
        let a = rng.next_f32() * std::f32::consts::TAU;
        let slant = rng.next_f32() * 3.0;
        let dz = if from_above { -1.0 } else { 1.0 };
        let d = Vec3::new(slant * a.cos(), slant * a.sin(), dz).normalize();
        let phi = |t: f32| {
            let p = o + t * d;
            p.z - tracer.water_height(Vec2::new(p.x, p.y))
        };
        // Dense: steps of 0.1 mm along the ray while within the slab.
        let (mut dense, mut t, mut f0) = (None, 0.0f32, phi(0.0));
        while t < 1.5 {
            let f1 = phi(t + 1e-4);
            if (f0 > 0.0) != (f1 > 0.0) {
                dense = Some(t);
                break;
            }
            f0 = f1;
            t += 1e-4;
        }
        let found = tracer
            .intersect(o, d, 1.0e30)
            .filter(|h| h.material == HitMaterial::Water)
            .map(|h| h.t);
        match (dense, found) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 3e-4, "{o} {d}: dense {a}, finder {b}"),
            (Some(a), None) => {
                // Another surface (the floor, a wall) in front is fine.
                let hit = tracer.intersect(o, d, 1.0e30);
                assert!(
                    hit.is_some_and(|h| h.t < a),
                    "{o} {d}: missed the crossing at {a}"
                );
            }
            (None, Some(b)) => panic!("{o} {d}: a crossing at {b} the dense march did not see"),
            (None, None) => {}
        }
        checked += 1;
    }
    assert_eq!(checked, 2000);
}

#[test]
fn the_photon_pass_through_the_grid_is_the_cpu_reference() {
    let scene = simulated_pool(simulation(
        128,
        0.2,
        vec![Drop {
            centre: Vec2::new(0.1, 0.1),
            time: 0.0,
            amplitude: 0.01,
            radius: 0.03,
        }],
    ));
    let settings = Settings {
        time: 0.05,
        ..small_settings()
    };
    let (map, gpu, params, cells, grid) = validated(|ctx| {
        let mut r = Renderer::new(ctx, &scene, &settings).unwrap();
        r.render().unwrap();
        (
            r.photon_map().unwrap(),
            *r.gpu_scene(),
            r.photon_pass_params(),
            r.emit_cells().to_vec(),
            r.water_grid().unwrap().unwrap(),
        )
    });
    let tracer = SceneTracer::with_water_grid(&gpu, &grid);
    let cpu = trace_photon_map_through(&tracer, &gpu, &params, &cells);
    let close = map
        .iter()
        .zip(&cpu)
        .filter(|(g, c)| {
            g.flags == c.flags
                && (!g.is_stored() || (0..3).all(|i| (g.position[i] - c.position[i]).abs() < 1e-4))
        })
        .count();
    let stored = cpu.iter().filter(|p| p.is_stored()).count();
    println!("{close} of {} photons agree, {stored} stored", map.len());
    assert!(stored > 100);
    assert!(
        close as f64 >= 0.999 * map.len() as f64,
        "{close} of {}",
        map.len()
    );
}
