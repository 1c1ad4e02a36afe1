//! Hostile input: every case issue 18 found, kept as a regression test, and
//! property tests over scene files and flags that hold the promises for any
//! input: no panic, no hang, exit code 2 for bad input with one line naming
//! it, no output file (nor temporary) left by a failure, finite values in
//! every image written.

mod common;

use common::{caustics as run, names_in, scene_path, scratch_dir, stderr, validated};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::Path;

/// Exit code 2, a first line starting "error:" that mentions `mentions`, no
/// panic, and nothing left in `dir` but `keep`.
fn assert_refused(dir: &Path, args: &[&str], mentions: &str, keep: &[&str]) {
    common::assert_usage_error(args, mentions);
    assert_eq!(names_in(dir), keep, "{args:?}");
}

#[test]
fn extreme_gather_radii_are_refused_up_front() {
    let dir = scratch_dir("hostile-epsilon");
    let out = dir.join("a.exr");
    let out = out.to_str().unwrap();
    for epsilon in ["1e38", "1e-45", "1e-20", "0", "-1", "nan", "inf", "2"] {
        let args = ["render", "--epsilon", epsilon, "--out", out, "--size", "8"];
        assert_refused(&dir, &args, "gather radius", &[]);
    }
    let huge = "1".repeat(400);
    let args = ["render", "--epsilon", &huge, "--out", out];
    let err = stderr(&run(&args));
    assert!(err.len() < 600, "the value is echoed whole: {err}");
    for (scene_epsilon, bench) in [("1e-45", false), ("1e38", false), ("1e-45", true)] {
        let text = std::fs::read_to_string(scene_path("pool.toml"))
            .unwrap()
            .replace("epsilon = 0.008", &format!("epsilon = {scene_epsilon}"));
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, text).unwrap();
        let scene = scene.to_str().unwrap();
        let args: Vec<&str> = if bench {
            vec!["bench", "--scene", scene, "--sizes", "8", "--depths", "1"]
        } else {
            vec!["render", "--scene", scene, "--out", out]
        };
        assert_refused(&dir, &args, "render.epsilon", &["scene.toml"]);
        std::fs::remove_file(dir.join("scene.toml")).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn outputs_never_collide_or_land_half_written() {
    let dir = scratch_dir("hostile-outputs");
    let image = dir.join("x.png");
    std::fs::write(&image, b"precious").unwrap();
    let x = image.to_str().unwrap();
    let small = ["--size", "8", "--photons", "8"];
    let with = |extra: &[&'static str]| {
        let mut v = vec!["render", "--out", x];
        v.extend_from_slice(&small);
        v.extend_from_slice(extra);
        v
    };
    let same = with(&[])
        .into_iter()
        .chain(["--stats", x])
        .collect::<Vec<_>>();
    assert_refused(&dir, &same, "same file", &["x.png"]);
    let through_dot = format!("{}/./x.png", dir.display());
    let same = with(&[])
        .into_iter()
        .chain(["--stats", &through_dot])
        .collect::<Vec<_>>();
    assert_refused(&dir, &same, "same file", &["x.png"]);
    let folder = dir.to_str().unwrap();
    let to_folder = with(&[])
        .into_iter()
        .chain(["--stats", folder])
        .collect::<Vec<_>>();
    assert_refused(&dir, &to_folder, "is a folder", &["x.png"]);
    let missing = format!("{}/no/such/folder.json", dir.display());
    let to_missing = with(&[])
        .into_iter()
        .chain(["--stats", &missing])
        .collect::<Vec<_>>();
    assert_refused(&dir, &to_missing, "does not exist", &["x.png"]);
    assert_eq!(std::fs::read(&image).unwrap(), b"precious");
    let b = dir.join("b.json");
    let b = b.to_str().unwrap();
    let bench = [
        "bench", "--sizes", "8", "--depths", "1", "--json", b, "--csv", b,
    ];
    assert_refused(&dir, &bench, "same file", &["x.png"]);
    let plot = dir.join("p.exr");
    let plot = ["bench", "--plot", plot.to_str().unwrap()];
    assert_refused(&dir, &plot, "must end in .png", &["x.png"]);

    // A name at the 255-byte limit, and an output through a symbolic link
    // (the link stays, the file it names is written).
    let long = dir.join(format!("{}.png", "a".repeat(251)));
    let out = run(&[&["render", "--out", long.to_str().unwrap()][..], &small].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    std::os::unix::fs::symlink("real.png", dir.join("link.png")).unwrap();
    let link = dir.join("link.png");
    let out = run(&[&["render", "--out", link.to_str().unwrap()][..], &small].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    image::open(dir.join("real.png")).expect("the link's file, a PNG");
    assert_eq!(names_in(&dir).len(), 4, "{:?}", names_in(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn requests_the_device_cannot_hold_exit_2_with_the_limit() {
    let dir = scratch_dir("hostile-limits");
    let args = ["bench", "--transfer", "--sizes", "10000"];
    assert_refused(&dir, &args, "use --sizes up to", &[]);
    let out = dir.join("a.png");
    let args = [
        "render",
        "--photons",
        "60000",
        "--out",
        out.to_str().unwrap(),
    ];
    assert_refused(&dir, &args, "use --photons", &[]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accepted_but_wrong_inputs_are_refused() {
    let dir = scratch_dir("hostile-values");
    let out = dir.join("a.png");
    let out = out.to_str().unwrap();
    for exposure in ["nan", "-1", "0", "inf"] {
        let args = ["render", "--exposure", exposure, "--out", out];
        assert_refused(&dir, &args, "exposure", &[]);
    }
    let pool = std::fs::read_to_string(scene_path("pool.toml")).unwrap();
    let glass = "[materials.glass]\nkind = \"dielectric\"\nior = 1.5\n\n[materials.wall]";
    let cases: [(&str, String, &str); 6] = [
        (
            "glass floor",
            pool.replace("material = \"tiles\"", "material = \"glass\"")
                .replace("[materials.wall]", glass),
            "floor.material",
        ),
        (
            "depth",
            pool.replace("depth = 2", "depth = 0"),
            "render.depth",
        ),
        (
            "photons",
            pool.replace("photons = 1024", "photons = 100000"),
            "render.photons",
        ),
        (
            "size",
            pool.replace("size = 512", "size = [100000, 100000]"),
            "render.size",
        ),
        (
            "huge floor",
            pool.replace("min = [-1.0, -1.0]", "min = [-3e38, -3e38]"),
            "floor.min",
        ),
        (
            "huge light",
            pool.replace("intensity = 13.0", "intensity = 1e38"),
            "light[0].intensity",
        ),
    ];
    for (name, text, field) in cases {
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, text).unwrap();
        let args = ["render", "--scene", scene.to_str().unwrap(), "--out", out];
        let err = stderr(&run(&args));
        assert!(err.contains(":"), "{name}: {err}");
        assert_refused(&dir, &args, field, &["scene.toml"]);
        assert!(err.contains("scene.toml:"), "{name}: no file:line in {err}");
        std::fs::remove_file(&scene).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn messages_say_it_once_and_keep_clap_suggestions() {
    let dir = scratch_dir("hostile-messages");
    let pool = std::fs::read_to_string(scene_path("pool.toml")).unwrap();
    let extra: String = (0..10)
        .map(|i| format!("    {{ amplitude = 0.001, k = [{}.0, 3.0] }},\n", 10 + i))
        .collect();
    let scene = dir.join("waves.toml");
    std::fs::write(
        &scene,
        pool.replace("waves = [\n", &format!("waves = [\n{extra}")),
    )
    .unwrap();
    let out = dir.join("a.png");
    let args = [
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let err = stderr(&run(&args));
    assert_eq!(err.matches("at most 16").count(), 1, "{err}");
    let err = stderr(&run(&["render", "--gather", "gird", "--out", "a.png"]));
    assert!(
        err.contains("possible values: naive, sorted, grid"),
        "{err}"
    );
    let err = stderr(&run(&["render"]));
    assert!(err.contains("--out"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A runner of `cases` cases whose random numbers are fixed: the same
/// cases every run (as every random number of the project is seeded).
fn seeded_runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

/// A value picked to break something: extremes of f32, its edges, signs,
/// zero, and ordinary ones.
fn hostile_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e-45".to_string()),
        Just("1e-20".to_string()),
        Just("1e-6".to_string()),
        Just("1e38".to_string()),
        Just("-3e38".to_string()),
        Just("1e300".to_string()),
        Just("99999".to_string()),
        Just("-1".to_string()),
        Just("4294967296".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        (-10.0f64..10.0).prop_map(|v| format!("{v}")),
    ]
}

/// Scene files with one to three numbers replaced by hostile ones: parsing
/// never panics, and a scene that is accepted renders finite values (or is
/// refused as bad input) under validation.
#[test]
fn bad_indices_and_shapes_are_refused_in_one_line() {
    let base = std::fs::read_to_string(scene_path("glass.toml")).unwrap();
    let glass = "kind = \"dielectric\"\nior = 1.5";
    let sphere =
        "kind = \"sphere\"\nmaterial = \"glass\"\ncentre = [-0.35, 0.0, 0.45]\nradius = 0.3";
    let cases: [(&str, &str, &str, &str); 10] = [
        ("unknown name", glass, "kind = \"dielectric\"\nior = \"glas\"", "no material named \"glas\""),
        ("abbe alone", glass, "kind = \"dielectric\"\nabbe = 40", "`abbe` needs `ior`"),
        ("abbe range", glass, "kind = \"dielectric\"\nior = 1.5\nabbe = 2", "Abbe number from 5"),
        ("ior and sellmeier", glass, "kind = \"dielectric\"\nior = 1.5\nsellmeier = { b = [1.0], c = [0.01] }", "not both"),
        ("abbe and name", glass, "kind = \"dielectric\"\nior = \"bk7\"\nabbe = 40", "numeric `ior`"),
        ("resonance", glass, "kind = \"dielectric\"\nsellmeier = { b = [1.0], c = [0.3] }", "resonance"),
        ("terms", glass, "kind = \"dielectric\"\nsellmeier = { b = [1.0, 0.2], c = [0.01] }", "same length"),
        ("open convex", sphere, "kind = \"convex\"\nmaterial = \"glass\"\nplanes = [[0, 0, 1, 1], [0, 0, -1, 0], [1, 0, 0, 1], [-1, 0, 0, 1]]", "no closed volume"),
        ("empty convex", sphere, "kind = \"convex\"\nmaterial = \"glass\"\nplanes = [[0, 0, 1, -1], [0, 0, -1, -1], [1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1]]", "no closed volume"),
        ("flat prism", sphere, "kind = \"prism\"\nmaterial = \"glass\"\nvertices = [[0, 0, 0], [1, 0, 0], [2, 0, 0]]\naxis = [0, 1, 0]", "degenerate"),
    ];
    for (name, from, to, mentions) in cases {
        let text = base.replacen(from, to, 1);
        assert_ne!(text, base, "{name}: nothing replaced");
        let message = caustics::scene::file::parse(&text, Path::new("bad.toml"))
            .err()
            .unwrap_or_else(|| panic!("{name}: accepted"))
            .to_string();
        assert!(!message.contains('\n'), "{name}: {message}");
        assert!(message.starts_with("bad.toml:"), "{name}: {message}");
        assert!(message.contains(mentions), "{name}: {message}");
    }
}

#[test]
fn bad_simulations_are_refused_in_one_line() {
    let base = std::fs::read_to_string(scene_path("pool-rain.toml")).unwrap();
    let cases = [
        ("resolution = 256", "resolution = 4", "from 8 to 1024"),
        ("damping = 0.3", "damping = 0.3\nstep = 0.01", "unstable"),
        (
            "centre = [0.3, -0.2]",
            "centre = [3.0, -0.2]",
            "outside the water",
        ),
        ("damping = 0.3", "damping = -1", "from 0 to 100000"),
        ("rate = 6.0", "rate = 0", "positive"),
        ("rate = 6.0", "rate = 5000", "more than 1000"),
        ("damping = 0.3", "damping = 0.3\nwind = 2", "unknown field"),
    ];
    for (from, to, mentions) in cases {
        let text = base.replacen(from, to, 1);
        assert_ne!(text, base, "{to}: nothing replaced");
        assert!(text.contains(to));
        let message = caustics::scene::file::parse(&text, Path::new("bad.toml"))
            .err()
            .unwrap_or_else(|| panic!("{to}: accepted"))
            .to_string();
        assert!(!message.contains('\n'), "{to}: {message}");
        assert!(message.starts_with("bad.toml:"), "{to}: {message}");
        assert!(message.contains(mentions), "{to}: {message}");
    }
}

#[test]
fn fuzzed_scene_files_parse_or_refuse_and_render_finite() {
    let texts: Vec<String> = [
        "pool.toml",
        "glass.toml",
        "mirror.toml",
        "pool-rect.toml",
        "prism.toml",
        "pool-rain.toml",
    ]
    .iter()
    .map(|f| std::fs::read_to_string(scene_path(f)).unwrap())
    .collect();
    let number = regex_lite_numbers();
    let strategy = (
        0..texts.len(),
        proptest::collection::vec((any::<prop::sample::Index>(), hostile_number()), 1..4),
    );
    let rendered = std::cell::Cell::new(0);
    validated(|ctx| {
        let mut runner = seeded_runner(160);
        runner
            .run(&strategy, |(file, edits)| {
                let mut text = texts[file].clone();
                for (at, value) in &edits {
                    let spans = number(&text);
                    let (start, end) = spans[at.index(spans.len())];
                    text.replace_range(start..end, value);
                }
                let parsed = caustics::scene::file::parse(&text, Path::new("fuzz.toml"));
                let Ok(loaded) = parsed else {
                    let message = parsed.unwrap_err().to_string();
                    prop_assert!(!message.contains('\n'), "{message}");
                    return Ok(());
                };
                // Rendering every accepted case would take minutes: a few.
                if rendered.get() >= 24 {
                    return Ok(());
                }
                rendered.set(rendered.get() + 1);
                let settings = caustics::Settings {
                    photon_map_side: 16,
                    size: caustics::render::ImageSize {
                        width: 12,
                        height: 10,
                    },
                    ..caustics::Settings::default()
                };
                match caustics::Renderer::new(ctx, &loaded.scene, &settings)
                    .and_then(|mut r| r.render_passes(caustics::Budget::passes(2), |_| true))
                {
                    Ok(frame) => prop_assert!(
                        frame
                            .radiance
                            .iter()
                            .all(|p| p.iter().all(|c| c.is_finite())),
                        "non-finite image from {edits:?}"
                    ),
                    Err(e) => prop_assert!(e.is_usage_error(), "{e}"),
                }
                Ok(())
            })
            .unwrap();
    });
}

/// The byte ranges of the numbers in a TOML text (outside comments).
fn regex_lite_numbers() -> impl Fn(&str) -> Vec<(usize, usize)> {
    |text: &str| {
        let mut spans = Vec::new();
        let mut offset = 0;
        for line in text.split_inclusive('\n') {
            let code = line.split('#').next().unwrap_or("");
            let bytes = code.as_bytes();
            let mut i = 0;
            while i < bytes.len() {
                let starts = bytes[i].is_ascii_digit()
                    || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit));
                let inside_word =
                    i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
                if starts && !inside_word {
                    let mut j = i + 1;
                    while j < bytes.len()
                        && (bytes[j].is_ascii_digit() || b".eE-+".contains(&bytes[j]))
                    {
                        j += 1;
                    }
                    spans.push((offset + i, offset + j));
                    i = j;
                } else {
                    i += 1;
                }
            }
            offset += line.len();
        }
        spans
    }
}

/// Flags with hostile values through the binary: exit 0 with a finite
/// image, or 2 with one line; never a panic, and no temporary left.
#[test]
fn fuzzed_flags_exit_0_or_2_and_leave_no_temporary() {
    let dir = scratch_dir("hostile-flags");
    let flags = [
        "--epsilon",
        "--exposure",
        "--time",
        "--alpha",
        "--seed",
        "--photons",
        "--depth",
        "--passes",
        "--size",
    ];
    let strategy = (0..flags.len(), hostile_number(), any::<bool>());
    let mut runner = seeded_runner(24);
    runner
        .run(&strategy, |(flag, value, exr)| {
            let out = dir.join(if exr { "a.exr" } else { "a.png" });
            // A time budget too: a hostile pass count must not make a long run.
            let mut args = vec!["render", "--out", out.to_str().unwrap(), "--seconds", "5"];
            for (f, v) in [("--size", "8"), ("--photons", "8"), ("--passes", "2")] {
                if f != flags[flag] {
                    args.extend([f, v]);
                }
            }
            args.extend([flags[flag], value.as_str()]);
            let result = run(&args);
            let err = stderr(&result);
            prop_assert!(!err.contains("panicked"), "{args:?}: {err}");
            match result.status.code() {
                Some(0) => {
                    if exr {
                        let image = image::open(&out).unwrap().into_rgb32f();
                        prop_assert!(image.as_raw().iter().all(|v| v.is_finite()), "{args:?}");
                    }
                    std::fs::remove_file(&out).unwrap();
                }
                Some(2) => prop_assert!(err.starts_with("error:"), "{args:?}: {err}"),
                code => prop_assert!(false, "{args:?}: exit {code:?}: {err}"),
            }
            prop_assert!(names_in(&dir).is_empty(), "{args:?}: {:?}", names_in(&dir));
            Ok(())
        })
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Messages that named the wrong thing or no value (issue 25): each now
/// says what is wrong with the value given and how to fix it, and clips a
/// long name from the file.
#[test]
fn messages_name_the_value_and_the_fix() {
    let dir = scratch_dir("hostile-messages");
    let prism = std::fs::read_to_string(scene_path("prism.toml")).unwrap();
    let out = dir.join("a.png");
    let out = out.to_str().unwrap();
    let cases = [
        // The axis in the triangle's plane (the triangle is in y = -0.3).
        (
            prism.replace("axis = [0.0, 0.6, 0.0]", "axis = [0.3, 0.0, 0.0]"),
            "the axis lies in the triangle's plane",
        ),
        // An Abbe number with ior 1.
        (
            prism.replace("ior = \"sf11\"", "ior = 1.0\nabbe = 20.0"),
            "an Abbe number needs an ior above 1",
        ),
        // A convex plane whose normal is nearly zero: its value, and the fix.
        (
            prism.replace(
                "kind = \"prism\"\nmaterial = \"flint\"\nvertices = [[-0.15, -0.3, 0.6], [0.15, -0.3, 0.6], [0.0, -0.3, 0.8598]]\naxis = [0.0, 0.6, 0.0]",
                "kind = \"convex\"\nmaterial = \"flint\"\nplanes = [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1e-25, 1], [0, 0, -1, 1]]",
            ),
            "[0, 0, 1.000e-25] is too short to have a direction",
        ),
        // A 10⁵-character material name is echoed clipped.
        (
            prism.replace("material = \"flint\"", &format!("material = \"{}\"", "g".repeat(100_000))),
            "no material named `gggggggggggggggggggggggg…`",
        ),
    ];
    for (text, mentions) in cases {
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, text).unwrap();
        let args = [
            "render",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out,
            "--size",
            "8",
        ];
        let err = common::assert_usage_error(&args, mentions);
        assert!(
            err.len() < 1000,
            "{} bytes: {}",
            err.len(),
            &err[..200.min(err.len())]
        );
    }
    assert_eq!(names_in(&dir), ["scene.toml"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Work is bounded by its cost, refused before it starts with its figures
/// (issue 25): the water simulation's node updates (steps × nodes, drops),
/// and the photons --passes asks for.
#[test]
fn work_past_the_budget_is_refused_before_it_starts() {
    let dir = scratch_dir("hostile-work");
    let rain = scene_path("pool-rain.toml");
    let rain = rain.to_str().unwrap();
    let out = dir.join("a.png");
    let out = out.to_str().unwrap();
    let frames = dir.join("f_%d.png");
    let frames = frames.to_str().unwrap();
    let heavy_rain = std::fs::read_to_string(rain)
        .unwrap()
        .replace("rain = { rate = 6.0,", "rain = { rate = 1000.0,")
        .replace("resolution = 256", "resolution = 32");
    let heavy = dir.join("heavy.toml");
    std::fs::write(&heavy, heavy_rain).unwrap();
    let heavy = heavy.to_str().unwrap();
    let start = std::time::Instant::now();
    for (args, mentions) in [
        (
            vec!["render", "--scene", rain, "--time", "1000", "--out", out],
            "node updates",
        ),
        (
            vec![
                "animate", "--scene", rain, "--fps", "0.001", "--frames", "2", "--out", frames,
            ],
            "node updates",
        ),
        (
            vec!["render", "--scene", heavy, "--time", "400", "--out", out],
            "over 333333 drops",
        ),
        (
            vec!["render", "--passes", "4000000", "--out", out],
            "4.19e12 photons",
        ),
        (
            vec![
                "animate", "--passes", "100000", "--frames", "20", "--out", frames,
            ],
            "for 20 frames",
        ),
    ] {
        assert_refused(&dir, &args, mentions, &["heavy.toml"]);
    }
    assert!(
        start.elapsed().as_secs() < 30,
        "refused up front, not after the work"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The byte ranges of the innermost arrays of numbers (`[1, 2.5, -3]`) in
/// a TOML text, outside comments.
fn number_arrays(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let mut open = None;
        for (i, c) in code.char_indices() {
            match c {
                '[' => open = Some(i),
                ']' => {
                    if let Some(start) = open.take() {
                        let inner = &code[start + 1..i];
                        let numeric = !inner.trim().is_empty()
                            && inner
                                .chars()
                                .all(|c| c.is_ascii_digit() || " ,.-+eE".contains(c));
                        if numeric {
                            spans.push((offset + start, offset + i + 1));
                        }
                    }
                }
                _ if !(c.is_ascii_digit() || " ,.-+eE".contains(c)) => open = None,
                _ => {}
            }
        }
        offset += line.len();
    }
    spans
}

/// Arrays of every length in every shipped scene file's sections (issue
/// 25): one element fewer, one more, or none; the parser accepts what its
/// field allows and refuses the rest in one line, never panics.
#[test]
fn fuzzed_array_lengths_parse_or_refuse_in_one_line() {
    let files: Vec<std::path::PathBuf> = std::fs::read_dir(scene_path(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .chain(["pool-floor.toml", "pool-sharp.toml"].map(|f| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data")
                .join(f)
        }))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    let texts: Vec<String> = files
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let strategy = (0..texts.len(), any::<prop::sample::Index>(), 0..3u8);
    let mut runner = seeded_runner(400);
    let (refused, accepted) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&strategy, |(file, at, change)| {
            let mut text = texts[file].clone();
            let spans = number_arrays(&text);
            prop_assume!(!spans.is_empty());
            let (start, end) = spans[at.index(spans.len())];
            let inner = text[start + 1..end - 1].to_string();
            let items: Vec<&str> = inner.split(',').map(str::trim).collect();
            let changed = match change {
                0 => items[..items.len() - 1].join(", "),
                1 => format!("{}, {}", items.join(", "), items[0]),
                _ => String::new(),
            };
            text.replace_range(start..end, &format!("[{changed}]"));
            match caustics::scene::file::parse(&text, Path::new("fuzz.toml")) {
                Ok(_) => accepted.set(accepted.get() + 1),
                Err(e) => {
                    let message = e.to_string();
                    prop_assert!(!message.contains('\n'), "{message}");
                    prop_assert!(message.len() < 400, "{message}");
                    refused.set(refused.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    let (refused, accepted) = (refused.get(), accepted.get());
    println!("{refused} refused, {accepted} accepted");
    assert!(refused > 100, "{refused} refused, {accepted} accepted");
}

/// Flags that would do nothing are refused (issue 25): the sweep's flags
/// with --converge, which renders with the render's own settings.
#[test]
fn flags_that_do_nothing_are_refused() {
    let (scene, reference) = common::exact_reference("pool-floor");
    let (scene, reference) = (scene.to_str().unwrap(), reference.to_str().unwrap());
    for flag in [
        ["--gathers", "naive"],
        ["--sizes", "64"],
        ["--depths", "1"],
        ["--sorts", "gpu"],
        ["--emits", "aimed"],
        ["--frames", "3"],
        ["--warmup", "2"],
        ["--repeats", "3"],
        ["--budget-s", "5"],
    ] {
        let mut args = vec![
            "bench",
            "--converge",
            "--scene",
            scene,
            "--reference",
            reference,
        ];
        args.extend(flag);
        common::assert_usage_error(&args, "cannot be used with");
    }
}

/// The issue's own examples: a 1024² simulated grid asked for t = 300 s
/// (~8 hours), and, where this process may make one, a character device
/// as --stats, which must stay a device.
#[test]
fn the_issues_examples_of_work_and_devices_are_refused() {
    let dir = scratch_dir("hostile-examples");
    let fine = std::fs::read_to_string(scene_path("pool-rain.toml"))
        .unwrap()
        .replace("resolution = 256", "resolution = 1024");
    let scene = dir.join("fine.toml");
    std::fs::write(&scene, fine).unwrap();
    let out = dir.join("a.png");
    let (scene, out) = (scene.to_str().unwrap(), out.to_str().unwrap());
    assert_refused(
        &dir,
        &["render", "--scene", scene, "--time", "300", "--out", out],
        "node updates",
        &["fine.toml"],
    );
    let device = dir.join("fakenull");
    let made = std::process::Command::new("mknod")
        .arg(&device)
        .args(["c", "1", "3"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let device = device.to_str().unwrap();
        let args = [
            "render",
            "--size",
            "8",
            "--photons",
            "16",
            "--out",
            out,
            "--stats",
            device,
        ];
        common::assert_usage_error(&args, "a character device");
        use std::os::unix::fs::FileTypeExt;
        let kind = std::fs::symlink_metadata(device).unwrap().file_type();
        assert!(kind.is_char_device(), "the device node was replaced");
    } else {
        println!("mknod not permitted here: the device case is the unit test's");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
