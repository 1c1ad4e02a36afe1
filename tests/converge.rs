//! `caustics bench --converge`: the error against an exact answer of the
//! same quantity. A reference that cannot be one (not float, non-finite or
//! negative values, black, another size) is refused in one line, exit 2;
//! the shipped exact-answer scene converges toward its reference, under the
//! validation layer with no message.

mod common;

use std::path::Path;

/// A pixel's value from its index.
type PixelValue = Box<dyn Fn(u32) -> f32>;

fn write_exr(path: &Path, side: u32, value: impl Fn(u32) -> f32) {
    let pixels: Vec<f32> = (0..side * side).flat_map(|i| [value(i); 3]).collect();
    image::Rgb32FImage::from_raw(side, side, pixels)
        .unwrap()
        .save(path)
        .unwrap();
}

/// `bench --converge` of `scene` against `reference` is refused, mentioning
/// `mentions`.
fn refused(scene: &str, reference: &Path, mentions: &str) {
    let args = [
        "bench",
        "--converge",
        "--scene",
        scene,
        "--reference",
        reference.to_str().unwrap(),
        "--size",
        "64",
        "--photons",
        "16",
        "--passes",
        "1",
    ];
    common::assert_usage_error(&args, mentions);
}

#[test]
fn references_that_cannot_be_the_answer_are_refused() {
    let dir = common::scratch_dir("converge-refs");
    let (scene, _) = common::exact_reference("pool-floor");
    let scene = scene.to_str().unwrap();
    let cases: [(&str, PixelValue, &str); 4] = [
        (
            "nan.exr",
            Box::new(|i| if i == 5 { f32::NAN } else { 1.0 }),
            "not finite",
        ),
        (
            "negative.exr",
            Box::new(|i| if i == 5 { -1.0 } else { 1.0 }),
            "negative",
        ),
        ("black.exr", Box::new(|_| 0.0), "black"),
        ("odd.exr", Box::new(|_| 1.0), "integer fraction"),
    ];
    for (name, value, mentions) in cases {
        let path = dir.join(name);
        let side = if name == "odd.exr" { 100 } else { 64 };
        write_exr(&path, side, value);
        refused(scene, &path, mentions);
    }
    let png = dir.join("tone-mapped.png");
    image::RgbImage::from_pixel(64, 64, image::Rgb([128, 128, 128]))
        .save(&png)
        .unwrap();
    refused(scene, &png, "not float");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_exact_answer_scene_converges_toward_its_reference() {
    let dir = common::scratch_dir("converge-run");
    let (scene, reference) = common::exact_reference("pool-floor");
    let json = dir.join("converge.json");
    let out = common::caustics(&[
        "bench",
        "--converge",
        "--scene",
        scene.to_str().unwrap(),
        "--reference",
        reference.to_str().unwrap(),
        "--size",
        "128",
        "--photons",
        "256",
        "--passes",
        "2",
        "--json",
        json.to_str().unwrap(),
        "--validate",
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // The sort it names is the one the renderer used, never `auto`.
    let sort = report["sort"].as_str().unwrap();
    assert!(sort == "cpu" || sort == "gpu", "{sort}");
    let points = report["points"].as_array().unwrap();
    let last = points.last().unwrap();
    let ratio = last["mean_ratio"].as_f64().unwrap();
    // Irradiance against irradiance: the means agree (2 passes of 256²).
    assert!((ratio - 1.0).abs() < 0.05, "mean / reference {ratio}");
    std::fs::remove_dir_all(&dir).unwrap();
}
