//! The `caustics` binary: bad input gets one clear line and exit code 2 (and
//! no output file); `--validate` renders every mode with zero messages.

mod common;

use common::{caustics, stderr};
use std::path::{Path, PathBuf};

fn scratch_dir(name: &str) -> PathBuf {
    common::scratch_dir(&format!("cli-{name}"))
}

fn assert_rejected(args: &[&str], mentions: &str) {
    common::assert_usage_error(args, mentions);
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect()
}

#[test]
fn bad_input_is_rejected_with_exit_code_2() {
    let dir = scratch_dir("bad");
    let out = dir.join("x.png");
    let out = out.to_str().unwrap();
    let small = ["--size", "8", "--photons", "8"];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        let mut v = vec!["render", "--out", out];
        v.extend_from_slice(&small);
        v.extend_from_slice(extra);
        v
    };
    assert_rejected(&with(&["--depth", "0"]), "--depth");
    assert_rejected(&with(&["--depth", "5"]), "--depth");
    assert_rejected(&with(&["--epsilon", "0"]), "gather radius");
    assert_rejected(&with(&["--epsilon", "-0.1"]), "gather radius");
    assert_rejected(&with(&["--epsilon", "abc"]), "gather radius");
    assert_rejected(&with(&["--epsilon", "NaN"]), "gather radius");
    assert_rejected(&with(&["--photons", "0"]), "--photons");
    assert_rejected(&with(&["--size", "0x4"]), "size");
    assert_rejected(&with(&["--gather", "fast"]), "fast");
    assert_rejected(&with(&["--kernel", "gauss"]), "gauss");
    assert_rejected(
        &with(&["--gather", "naive", "--sort", "gpu"]),
        "does not sort",
    );
    assert_rejected(&with(&["--emit", "aimed", "--direct", "photons"]), "aimed");
    assert_rejected(&with(&["--aov", "depth"]), "depth");
    // More photons than any device's storage buffer holds (65535² × 32 bytes).
    assert_rejected(
        &["render", "--out", out, "--size", "8", "--photons", "65535"],
        "photon map",
    );
    // More pixels than light tracing's per-pixel sums fit in one storage
    // buffer (2048² × 64 bytes: twice lavapipe's 128 MiB; the counts alone
    // fit), refused before anything is allocated.
    assert_rejected(
        &["render", "--out", out, "--size", "2048", "--photons", "8"],
        "--splat off",
    );
    // Unwritable and unsupported outputs fail before rendering.
    assert_rejected(
        &["render", "--out", "/nonexistent-dir/x.png", "--size", "8"],
        "/nonexistent-dir/x.png",
    );
    let txt = dir.join("x.txt");
    assert_rejected(
        &["render", "--out", txt.to_str().unwrap(), "--size", "8"],
        ".exr",
    );
    assert!(
        files_in(&dir).is_empty(),
        "no output, not even a temporary: {:?}",
        files_in(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Renders 24×16 with 24² photons and `extra` flags under `--validate`,
/// asserting success and zero messages; returns the image and stats paths.
fn render_small_validated(dir: &Path, name: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let out = dir.join(format!("{name}.png"));
    let stats = dir.join(format!("{name}.json"));
    let mut args = vec![
        "render",
        "--out",
        out.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
        "--size",
        "24x16",
        "--photons",
        "24",
        "--validate",
    ];
    args.extend_from_slice(extra);
    let run = caustics(&args);
    let err = stderr(&run);
    assert_eq!(run.status.code(), Some(0), "{args:?}: {err}");
    assert!(err.contains("validation: 0 message(s)"), "{args:?}: {err}");
    (out, stats)
}

#[test]
fn validate_reports_zero_messages_for_every_mode() {
    let dir = scratch_dir("validate");
    for gather in ["naive", "sorted"] {
        for light in ["point", "rect"] {
            for depth in ["1", "2", "3", "4"] {
                let name = format!("{gather}-{light}-{depth}");
                let (out, stats) = render_small_validated(
                    &dir,
                    &name,
                    &[
                        "--gather", gather, "--sort", "cpu", "--light", light, "--depth", depth,
                    ],
                );
                let png = image::open(&out).expect("a PNG");
                assert_eq!((png.width(), png.height()), (24, 16));
                check_stats(&stats, gather);
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scene_file_to_linear_exr_with_the_irradiance_aov() {
    let dir = scratch_dir("exr");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/glass.toml");
    let exr = dir.join("e.exr");
    let png = dir.join("e.png");
    let run = |out: &Path, aov: &str| {
        caustics(&[
            "render",
            "--scene",
            scene,
            "--out",
            out.to_str().unwrap(),
            "--size",
            "20x12",
            "--photons",
            "32",
            "--epsilon",
            "0.05",
            "--kernel",
            "cone",
            "--aov",
            aov,
            "--validate",
        ])
    };
    let out = run(&exr, "irradiance");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(stderr(&out).contains("validation: 0 message(s)"));
    let image = image::open(&exr).expect("an EXR").into_rgb32f();
    assert_eq!(image.dimensions(), (20, 12));
    // Linear W/m², not tone-mapped: the floor under a 6 W/sr light at 1.8 m
    // gets more than 1 W/m² somewhere, and nothing is negative.
    assert!(image.as_raw().iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(image.as_raw().iter().any(|v| *v > 1.0));
    let out = run(&png, "radiance");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // --light belongs to the built-in scene.
    let clash = caustics(&[
        "render",
        "--scene",
        scene,
        "--light",
        "rect",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(clash.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn validate_is_clean_for_the_grid_gpu_sort_and_aimed_modes() {
    let dir = scratch_dir("modes");
    for (gather, sort) in [("grid", "cpu"), ("grid", "gpu"), ("sorted", "gpu")] {
        for (light, emit) in [("point", "aimed"), ("rect", "uniform"), ("rect", "aimed")] {
            let name = format!("{gather}-{sort}-{light}-{emit}");
            let extra = [
                "--gather", gather, "--sort", sort, "--light", light, "--emit", emit,
            ];
            let (_, stats) = render_small_validated(&dir, &name, &extra);
            let json: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
            assert_eq!(json["settings"]["gather"], gather);
            assert_eq!(json["settings"]["sort"], sort);
            assert_eq!(json["settings"]["emit"], emit);
            assert!(json["photons"]["stored_fraction"].as_f64().unwrap() > 0.0);
            assert!(
                json["gather"]["contributing_per_query_mean"]
                    .as_f64()
                    .unwrap()
                    > 0.0
            );
            if sort == "gpu" {
                assert_eq!(json["transfer"]["download_bytes"], 0);
                assert!(json["timings_ms"]["gpu_sort"].as_f64().unwrap() > 0.0);
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn check_stats(path: &Path, gather: &str) {
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    for key in ["emitted", "stored", "escaped"] {
        assert!(json["photons"][key].is_u64(), "photons.{key} in {json}");
    }
    assert_eq!(json["photons"]["emitted"], 24 * 24);
    assert!(json["gather"]["visited_per_query_mean"].as_f64().unwrap() > 0.0);
    for key in [
        "photon_pass",
        "download",
        "sort",
        "upload",
        "gather",
        "readback",
        "total",
    ] {
        let ms = json["timings_ms"][key].as_f64().unwrap_or(-1.0);
        assert!(ms >= 0.0, "timings_ms.{key} in {json}");
    }
    if gather == "sorted" {
        assert!(json["transfer"]["download_bytes"].as_u64().unwrap() == 24 * 24 * 32);
    }
}

#[test]
fn devices_lists_lavapipe_or_another_device() {
    let out = caustics(&["devices"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("max storage buffer range"), "{text}");
}

#[test]
fn no_vulkan_driver_is_a_clear_error() {
    let out = common::caustics_command()
        .arg("devices")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("mesa-vulkan-drivers"),
        "{}",
        stderr(&out)
    );
}

/// Help shows each setting's default from the one definition (`Settings`),
/// for render, animate and bench alike.
#[test]
fn help_shows_the_defaults_of_the_one_definition() {
    let d = caustics::Settings::default();
    let expected = [
        format!("[default: {}]", d.photon_map_side),
        format!("[default: {}]", d.size),
        format!("[default: {}]", d.trace_depth),
        format!("[default: {}]", d.gather_radius_fraction),
        format!("[default: {}]", d.alpha),
        format!("[default: {}]", caustics::render::ModeName::name(&d.gather)),
    ];
    for command in ["render", "animate", "bench"] {
        let help = String::from_utf8(caustics(&[command, "--help"]).stdout).unwrap();
        for flag in [
            "--photons",
            "--size",
            "--depth",
            "--epsilon",
            "--alpha",
            "--gather",
        ] {
            let line = help
                .lines()
                .skip_while(|l| !l.trim_start().starts_with(&format!("{flag} <")))
                .nth(1)
                .unwrap_or_else(|| panic!("{command} --help lacks {flag}:\n{help}"));
            assert!(
                expected.iter().any(|e| line.contains(e.as_str())),
                "{command} {flag}: {line}"
            );
        }
    }
}
