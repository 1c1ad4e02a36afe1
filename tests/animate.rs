//! `caustics animate` and what it rests on: `Renderer::set_time` moves the
//! water exactly as a render at that time would place it; frames of a still
//! scene are identical with one seed and differ with fresh ones; Ctrl-C
//! keeps the frames written.

mod common;

use caustics::{LightChoice, Renderer, Scene, Settings};
use common::{caustics_command, names_in, scratch_dir, small_settings, validated};
use std::time::{Duration, Instant};

#[test]
fn set_time_places_the_waves_as_a_render_at_that_time() {
    let scene = Scene::pool(LightChoice::Point);
    let at = |time: f32| Settings {
        time,
        ..small_settings()
    };
    let (moved, direct) = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &at(0.0)).unwrap();
        renderer.render().unwrap();
        renderer.set_time(0.37).unwrap();
        let moved = renderer.render().unwrap().radiance;
        let direct = Renderer::new(ctx, &scene, &at(0.37))
            .unwrap()
            .render()
            .unwrap()
            .radiance;
        (moved, direct)
    });
    assert_eq!(moved, direct);
    let refused = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &at(0.0)).unwrap();
        renderer.set_time(f32::NAN).is_err() && renderer.set_time(2.0e6).is_err()
    });
    assert!(refused);
}

fn animate(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    caustics_command()
        .args(["animate", "--size", "32", "--photons", "64", "--quiet"])
        .args(extra)
        .current_dir(dir)
        .output()
        .expect("run caustics")
}

#[test]
fn still_frames_are_identical_with_one_seed_and_differ_with_fresh_ones() {
    let dir = scratch_dir("animate-still");
    let glass = common::scene_path("glass.toml");
    let glass = glass.to_str().unwrap();
    for (pattern, extra) in [
        ("same_%02d.exr", &[][..]),
        ("fresh_%02d.exr", &["--fresh-seeds"][..]),
    ] {
        let mut args = vec![
            "--scene",
            glass,
            "--frames",
            "3",
            "--out",
            pattern,
            "--validate",
        ];
        args.extend_from_slice(extra);
        let out = animate(&dir, &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert!(err.contains("validation: 0 message(s)"), "{err}");
    }
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert_eq!(read("same_00.exr"), read("same_01.exr"));
    assert_eq!(read("same_01.exr"), read("same_02.exr"));
    assert_eq!(read("same_00.exr"), read("fresh_00.exr"));
    assert_ne!(read("fresh_00.exr"), read("fresh_01.exr"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn frames_and_a_gif_follow_the_pattern_and_bad_patterns_are_refused() {
    let dir = scratch_dir("animate-files");
    let out = animate(
        &dir,
        &[
            "--frames",
            "3",
            "--fps",
            "10",
            "--out",
            "f_%03d.png",
            "--gif",
            "a.gif",
            "--validate",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("validation: 0 message(s)"), "{err}");
    assert_eq!(
        names_in(&dir),
        ["a.gif", "f_000.png", "f_001.png", "f_002.png"]
    );
    let gif = std::fs::read(dir.join("a.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    // The pool moves: its frames differ.
    assert_ne!(
        std::fs::read(dir.join("f_000.png")).unwrap(),
        std::fs::read(dir.join("f_001.png")).unwrap()
    );
    for bad in ["plain.png", "two_%d_%d.png", "f_%04x.png", "f_%04d.jpg"] {
        let out = animate(&dir, &["--frames", "2", "--out", bad]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert_eq!(err.lines().count(), 1, "{bad}: {err}");
    }
    let out = animate(
        &dir,
        &["--frames", "2", "--out", "g_%d.png", "--gif", "a.png"],
    );
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(names_in(&dir).len(), 4, "{:?}", names_in(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_interrupt_keeps_the_frames_written() {
    let dir = scratch_dir("animate-interrupt");
    let child = caustics_command()
        .args([
            "animate",
            "--size",
            "32",
            "--photons",
            "32",
            "--frames",
            "100000",
        ])
        .args(["--out", "f_%06d.png"])
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !names_in(&dir).iter().any(|n| n == "f_000001.png") {
        assert!(start.elapsed() < Duration::from_secs(60), "no frames");
        std::thread::sleep(Duration::from_millis(20));
    }
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let result = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted: wrote"), "{err}");
    let names = names_in(&dir);
    assert!(names.len() >= 2, "{names:?}");
    assert!(
        names
            .iter()
            .all(|n| n.starts_with("f_") && n.ends_with(".png")),
        "{names:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_video_needs_ffmpeg_and_lands_only_when_it_succeeds() {
    let dir = scratch_dir("animate-video");
    let run = |path: &str, video: &str| {
        caustics_command()
            .args([
                "animate",
                "--size",
                "16",
                "--photons",
                "16",
                "--quiet",
                "--frames",
                "2",
            ])
            .args(["--out", "f_%d.png", "--video", video])
            .env("PATH", path)
            .env(
                "FAKE_FFMPEG_FAILS",
                if video.starts_with("bad") { "1" } else { "" },
            )
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = run("/nonexistent", "a.mp4");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("ffmpeg"));
    assert!(names_in(&dir).is_empty(), "{:?}", names_in(&dir));
    // A stand-in ffmpeg that writes its last argument, or fails.
    let bin = dir.join("bin");
    std::fs::create_dir(&bin).unwrap();
    let script = bin.join("ffmpeg");
    std::fs::write(
        &script,
        "#!/bin/sh\n[ \"$1\" = -version ] && exit 0\n[ -n \"$FAKE_FFMPEG_FAILS\" ] && { echo 'no such codec' >&2; exit 1; }\nfor last; do :; done\necho video > \"$last\"\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:/usr/bin:/bin", bin.display());
    let out = run(&path, "a.mp4");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("a.mp4")).unwrap(),
        "video\n"
    );
    let out = run(&path, "bad.mp4");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such codec"));
    let mut names = names_in(&dir);
    names.sort();
    assert_eq!(names, ["a.mp4", "bin", "f_0.png", "f_1.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--only A..B` renders a share of an animation (issue 26 item 5): each
/// of its frames is byte for byte the full run's, with simulated water
/// (stepped from the start to the share's first frame) and with sines.
#[test]
fn a_range_of_frames_is_the_full_runs_frames() {
    for scene in ["pool-rain.toml", "pool.toml"] {
        let dir = common::scratch_dir("animate-only");
        std::fs::create_dir_all(dir.join("all")).unwrap();
        std::fs::create_dir_all(dir.join("share")).unwrap();
        let scene_path = common::scene_path(scene);
        let scene_path = scene_path.to_str().unwrap();
        let run = |out: &str, extra: &[&str]| {
            let mut args = vec![
                "animate",
                "--scene",
                scene_path,
                "--frames",
                "6",
                "--fps",
                "12",
                "--size",
                "24",
                "--photons",
                "32",
                "--quiet",
                "--out",
            ];
            args.push(out);
            args.extend(extra);
            let result = common::caustics_command()
                .current_dir(&dir)
                .args(&args)
                .output()
                .unwrap();
            assert!(
                result.status.success(),
                "{}",
                String::from_utf8_lossy(&result.stderr)
            );
        };
        run("all/f_%d.png", &[]);
        run("share/f_%d.png", &["--only", "2..4"]);
        assert_eq!(
            common::names_in(&dir.join("share")),
            ["f_2.png", "f_3.png", "f_4.png"]
        );
        for k in 2..=4 {
            let name = format!("f_{k}.png");
            assert_eq!(
                std::fs::read(dir.join("all").join(&name)).unwrap(),
                std::fs::read(dir.join("share").join(&name)).unwrap(),
                "{scene} frame {k}"
            );
        }
        for (range, mentions) in [("4..2", "is not a frame range"), ("3..6", "past the last")] {
            let args = [
                "animate", "--frames", "6", "--out", "x_%d.png", "--only", range,
            ];
            common::assert_usage_error(&args, mentions);
        }
        let args = [
            "animate", "--frames", "6", "--out", "x_%d.png", "--only", "1..2", "--gif", "a.gif",
        ];
        common::assert_usage_error(&args, "need every frame");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
