//! Aimed emission: photons sent only toward the specular objects, each
//! carrying the share of the emission it stands for, give the floor the
//! irradiance uniform emission gives it, from more stored photons.

mod common;

use caustics::{Emission, LightChoice, Scene, Settings};

#[test]
fn aimed_emission_keeps_the_floor_irradiance_and_stores_more() {
    let scene = Scene::pool(LightChoice::Point);
    let run = |emit| {
        let settings = Settings {
            photon_map_side: 512,
            size: caustics::render::ImageSize {
                width: 16,
                height: 16,
            },
            emit,
            ..Settings::paper()
        };
        common::validated(|ctx| {
            let mut renderer = caustics::Renderer::new(ctx, &scene, &settings).unwrap();
            let frame = renderer.render().unwrap();
            let map = renderer.photon_map().unwrap();
            // Power landing on the floor (z = 0) over its area: the mean
            // floor irradiance from caustic photons, W/m².
            let floor_power: f64 = map
                .iter()
                .filter(|p| p.is_stored() && p.position[2].abs() < 1e-3)
                .map(|p| p.power.iter().map(|&c| c as f64).sum::<f64>() / 3.0)
                .sum();
            (frame.stats.photons.clone(), floor_power / 4.0)
        })
    };
    let (uniform, e_uniform) = run(Emission::Uniform);
    let (aimed, e_aimed) = run(Emission::Aimed);
    let difference = (e_aimed - e_uniform).abs() / e_uniform;
    println!(
        "mean floor irradiance: uniform {e_uniform:.4} W/m² ({} stored), aimed {e_aimed:.4} W/m² ({} stored), {:.2} % apart",
        uniform.stored, aimed.stored, difference * 100.0
    );
    assert!(difference < 0.02, "{e_uniform} vs {e_aimed}");
    assert!(
        aimed.stored >= 5 * uniform.stored,
        "{} vs {}",
        aimed.stored,
        uniform.stored
    );
    assert!(aimed.stored_fraction > 5.0 * uniform.stored_fraction);
}
