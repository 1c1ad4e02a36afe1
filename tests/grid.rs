//! The grid gather and aimed emission: the grid gives the image of the full
//! scan while visiting close to only the photons within ε; aimed emission
//! keeps the floor's irradiance and stores many times more photons.

mod common;

use caustics::{GatherMode, LightChoice, Scene, Settings, SortMode};
use common::{render_validated, small_settings};

#[test]
fn grid_gives_the_image_of_the_full_scan() {
    for light in [LightChoice::Point, LightChoice::Rect] {
        let scene = Scene::pool(light);
        let with = |gather, sort| Settings {
            gather,
            sort,
            trace_depth: 3,
            ..small_settings()
        };
        let naive = render_validated(&scene, &with(GatherMode::Naive, SortMode::Cpu));
        for sort in [SortMode::Cpu, SortMode::Gpu] {
            let grid = render_validated(&scene, &with(GatherMode::Grid, sort));
            // Equal photon powers: the sum is the same in any order.
            assert_eq!(grid.radiance, naive.radiance, "{light:?}, {sort:?}");
            let (g, n) = (&grid.stats.gather, &naive.stats.gather);
            assert_eq!(g.contributing, n.contributing, "the same photons within ε");
            assert!(g.visited < n.visited / 20, "{} vs {}", g.visited, n.visited);
        }
    }
}

#[test]
fn photons_outside_the_grid_are_still_gathered() {
    // An infinite ground plane around the pool is left out of the scene's
    // bounds: the photons that land on it are clamped into the grid's
    // boundary cells and rows, where the queries near the walls look for
    // them by the same clamped arithmetic.
    use caustics::scene::{Shape, Surface};
    let mut scene = Scene::pool(LightChoice::Point);
    scene.surfaces.push(Surface {
        shape: Shape::Plane {
            point: glam::Vec3::new(0.0, 0.0, -0.1),
            normal: glam::Vec3::Z,
        },
        material: scene.surfaces[0].material,
    });
    // From high above, to see the ground outside the walls too.
    scene.camera = caustics::scene::Camera::Pinhole {
        origin: glam::Vec3::new(0.0, -0.5, 6.0),
        target: glam::Vec3::ZERO,
        up: glam::Vec3::Y,
        fov_y_degrees: 60.0,
    };
    // Direct light as photons, so that the ground's are stored too.
    let with = |gather| Settings {
        gather,
        direct: caustics::DirectLight::Photons,
        size: caustics::render::ImageSize {
            width: 96,
            height: 72,
        },
        ..small_settings()
    };
    let naive = render_validated(&scene, &with(GatherMode::Naive));
    let grid = render_validated(&scene, &with(GatherMode::Grid));
    let differ = grid
        .radiance
        .iter()
        .zip(&naive.radiance)
        .filter(|(g, n)| g != n)
        .count();
    assert_eq!(differ, 0, "pixels that differ from the full scan's");
    assert_eq!(
        grid.stats.gather.contributing,
        naive.stats.gather.contributing
    );
    assert!(naive.stats.gather.contributing > 0);
}

#[test]
fn grid_visits_close_to_the_geometric_limit_at_default_settings() {
    // The default photon map and ε (the ratio does not depend on the image).
    let scene = Scene::pool(LightChoice::Point);
    let settings = |gather| Settings {
        gather,
        size: caustics::render::ImageSize {
            width: 96,
            height: 96,
        },
        ..Settings::paper()
    };
    let grid = render_validated(&scene, &settings(GatherMode::Grid));
    let sorted = render_validated(&scene, &settings(GatherMode::Sorted));
    let ratio = |f: &caustics::Frame| {
        f.stats.gather.visited_per_query_mean / f.stats.gather.contributing_per_query_mean
    };
    println!(
        "visited / contributing: grid {:.2}, sorted {:.1}",
        ratio(&grid),
        ratio(&sorted)
    );
    // Rows of ε with each row's range cut to the ball's chord: 1.8 on this
    // scene's floor and walls in cells of ε/10 × ε × ε, 2.7 in the coarser
    // cells a 256² map is held to (`photon::max_cells_for`); 2.9 when
    // photons were filed in every row within ε, for one range a query.
    assert!(ratio(&grid) <= 3.0, "grid: {}", ratio(&grid));
    assert!(ratio(&sorted) > 30.0, "sorted: {}", ratio(&sorted));
    assert_eq!(grid.radiance, sorted.radiance);
}
