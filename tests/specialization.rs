//! The scene's counts compiled into the pipelines (specialization constants)
//! or read from the scene at run time: the same image, bit for bit.

mod common;

use caustics::{LightChoice, Scene, Settings};

#[test]
fn scene_counts_compiled_in_or_read_at_run_time_give_the_same_image() {
    // The pipelines' default path (counts and arrays read from the scene as
    // the shaders go) against the specialized one (constant loop bounds,
    // private copies), bit for bit, through both passes.
    for (name, scene) in [
        ("pool", Scene::pool(LightChoice::Point)),
        ("pool-rect", Scene::pool(LightChoice::Rect)),
        ("glass", common::scene_file("glass.toml")),
        ("mirror", common::scene_file("mirror.toml")),
    ] {
        let settings = |specialize_scene_counts| Settings {
            specialize_scene_counts,
            ..common::small_settings()
        };
        let compiled = common::render_validated(&scene, &settings(true));
        let read = common::render_validated(&scene, &settings(false));
        assert_eq!(compiled.radiance, read.radiance, "{name}");
        assert_eq!(
            compiled.stats.photons.stored, read.stats.photons.stored,
            "{name}"
        );
    }
}
