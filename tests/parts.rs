//! Parts of one render (issue 26 items 3, 4 and part of 7): `render --part
//! K/N --film F` renders the K-th of N interleaved subsets of the passes;
//! `caustics merge` adds the films. With pppm, four parts run as four
//! processes at once merge into the image of one process running all the
//! passes; bad parts and films are refused in one line.

mod common;

use caustics::bench::converge::ReferenceImage;
use common::{assert_usage_error, caustics_command, exact_reference, names_in, scratch_dir};
use std::path::Path;

fn exr(path: &Path) -> Vec<f32> {
    image::open(path).unwrap().into_rgb32f().into_raw()
}

fn run(dir: &Path, args: &[&str]) -> std::process::Child {
    caustics_command()
        .current_dir(dir)
        .args(args)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_ok(child: std::process::Child) -> String {
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

/// Four parts, four processes at once, against one process's passes.
fn parts_and_whole(dir: &Path, scene: &[&str], estimator: &str, passes_each: u32) {
    let each = passes_each.to_string();
    let all = (4 * passes_each).to_string();
    let common_args = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = ["render", "--quiet", "--estimator", estimator]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend(scene.iter().map(|s| s.to_string()));
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let parts: Vec<_> = (1..=4)
        .map(|k| {
            let part = format!("{k}/4");
            let film = format!("p{k}.film");
            let out = format!("p{k}.exr");
            let args = common_args(&[
                "--passes", &each, "--part", &part, "--film", &film, "--out", &out,
            ]);
            run(dir, &args.iter().map(String::as_str).collect::<Vec<_>>())
        })
        .collect();
    let whole_args = common_args(&["--passes", &all, "--out", "whole.exr"]);
    let whole = run(
        dir,
        &whole_args.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    for p in parts {
        wait_ok(p);
    }
    wait_ok(whole);
    let merge = run(
        dir,
        &[
            "merge",
            "p1.film",
            "p2.film",
            "p3.film",
            "p4.film",
            "--out",
            "merged.exr",
        ],
    );
    let said = wait_ok(merge);
    assert!(said.contains(&format!("{all} passes")), "{said}");
}

#[test]
fn four_pppm_parts_merge_into_one_render_of_all_their_passes() {
    let dir = scratch_dir("parts-pppm");
    parts_and_whole(&dir, &["--size", "40", "--photons", "96"], "pppm", 2);
    let (merged, whole) = (exr(&dir.join("merged.exr")), exr(&dir.join("whole.exr")));
    let worst = merged
        .iter()
        .zip(&whole)
        .map(|(m, w)| (m - w).abs() / w.abs().max(1e-6))
        .fold(0.0f32, f32::max);
    println!("largest relative difference: {worst:e}");
    assert!(worst <= 1e-6, "{worst}");
    assert_ne!(exr(&dir.join("p1.exr")), whole);
    // The four parts' merged film is the whole render's first 8 passes: it
    // resumes into the 10-pass render.
    let small = [
        "--size",
        "40",
        "--photons",
        "96",
        "--quiet",
        "--estimator",
        "pppm",
    ];
    let merge = [
        "merge", "p1.film", "p2.film", "p3.film", "p4.film", "--out", "m.exr", "--film", "m.film",
    ];
    wait_ok(run(&dir, &merge));
    let mut resume = vec![
        "render",
        "--passes",
        "2",
        "--resume",
        "m.film",
        "--out",
        "resumed.exr",
    ];
    resume.extend(small);
    wait_ok(run(&dir, &resume));
    let mut ten = vec!["render", "--passes", "10", "--out", "ten.exr"];
    ten.extend(small);
    wait_ok(run(&dir, &ten));
    let (resumed, ten) = (exr(&dir.join("resumed.exr")), exr(&dir.join("ten.exr")));
    let worst = resumed
        .iter()
        .zip(&ten)
        .map(|(m, w)| (m - w).abs() / w.abs().max(1e-6))
        .fold(0.0f32, f32::max);
    assert!(worst <= 1e-6, "resumed merged film: {worst}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// sppm's parts are independent chains of per-pixel statistics: merged,
/// they are the mean of four renders, not one render four times as long.
/// Measured against pool-floor's exact answer (and printed).
#[test]
fn sppm_parts_merge_into_the_mean_of_independent_renders() {
    let dir = scratch_dir("parts-sppm");
    let (scene, reference) = exact_reference("pool-floor");
    let scene = scene.to_str().unwrap();
    parts_and_whole(
        &dir,
        &[
            "--scene",
            scene,
            "--size",
            "128",
            "--photons",
            "512",
            "--aov",
            "irradiance",
        ],
        "sppm",
        3,
    );
    let reference = ReferenceImage::load(&reference)
        .unwrap()
        .at_size(128, 128)
        .unwrap();
    let error = |name: &str| {
        let v = exr(&dir.join(name));
        let rgba: Vec<[f32; 4]> = v.chunks(3).map(|c| [c[0], c[1], c[2], 1.0]).collect();
        reference.error_of(&rgba)
    };
    let (merged, whole, part) = (error("merged.exr"), error("whole.exr"), error("p1.exr"));
    println!(
        "rel. L1: one part (3 passes) {:.4}, four parts merged {:.4}, one render of 12 passes {:.4}",
        part.relative_l1, merged.relative_l1, whole.relative_l1
    );
    assert!(merged.relative_l1 < part.relative_l1, "merging must help");
    assert!(
        (merged.mean_ratio - 1.0).abs() < 0.02,
        "{}",
        merged.mean_ratio
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_parts_and_films_are_refused_and_nothing_is_written() {
    let dir = scratch_dir("parts-bad");
    let small = ["--size", "24", "--photons", "32", "--quiet"];
    for (k, extra) in [
        ("1/2", &[][..]),
        ("2/2", &[][..]),
        ("1/3", &[][..]),
        ("2/2", &["--epsilon", "0.01"][..]),
    ] {
        let film = format!("{}-{}.film", k.replace('/', "of"), extra.len());
        let mut args = vec!["render", "--part", k, "--film", &film, "--out", "x.png"];
        args.extend(small);
        args.extend(extra);
        wait_ok(run(&dir, &args));
    }
    std::fs::remove_file(dir.join("x.png")).unwrap();
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let out = path("m.exr");
    for part in ["5/4", "0/0", "0/4", "1/0", "x", "3/", "1/2000000"] {
        let args = ["render", "--part", part, "--out", &out];
        assert_usage_error(&args, "is not a part");
    }
    let (a, b, c, d) = (
        path("1of2-0.film"),
        path("2of2-0.film"),
        path("1of3-0.film"),
        path("2of2-2.film"),
    );
    for (films, mentions) in [
        (vec![a.as_str(), a.as_str()], "their passes overlap"),
        (vec![a.as_str(), c.as_str()], "number of parts"),
        (vec![a.as_str(), d.as_str()], "fingerprint"),
    ] {
        let mut args = vec!["merge"];
        args.extend(films);
        args.extend(["--out", &out]);
        assert_usage_error(&args, mentions);
    }
    let film = path("f.film");
    let args = ["merge", &b, "--out", &out, "--film", &film];
    assert_usage_error(&args, "a merged film needs every part");
    assert!(!names_in(&dir)
        .iter()
        .any(|n| n.starts_with('m') || n == "f.film"));
    // A missing part: merged, and said.
    let said = wait_ok(run(&dir, &["merge", &a, "--out", &out]));
    assert!(said.contains("missing: part 2/2"), "{said}");
    std::fs::remove_dir_all(&dir).unwrap();
}
