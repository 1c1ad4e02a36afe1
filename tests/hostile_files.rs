//! Hostile paths (issue 25): outputs that are not regular files are refused,
//! never replaced; inputs that are not regular files are refused, never read
//! (a FIFO would block forever); every output of animate lands on a file of
//! its own, links and `..` resolved, before any work.

mod common;

use common::{assert_usage_error, caustics_command, exact_reference, names_in, scratch_dir};
use std::os::unix::fs::{symlink, FileTypeExt};
use std::path::Path;
use std::time::{Duration, Instant};

fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap();
    assert!(status.success());
}

/// Runs the binary with a deadline: a read of a FIFO must not hang it.
fn run_within(args: &[&str], limit: Duration) -> std::process::Output {
    let mut child = caustics_command()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("{args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn assert_refused_within(args: &[&str], mentions: &str) {
    let out = run_within(args, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let first = err.lines().next().unwrap_or_default();
    assert!(
        first.starts_with("error:") && first.contains(mentions),
        "{args:?}: {err}"
    );
}

#[test]
fn fifos_as_outputs_are_refused_and_left_as_they_are() {
    let dir = scratch_dir("hostile-output-kinds");
    let fifo = dir.join("fifo.png");
    mkfifo(&fifo);
    let fifo_json = dir.join("fifo.json");
    mkfifo(&fifo_json);
    let out = dir.join("a.png");
    let (f, fj, o) = (
        fifo.to_str().unwrap(),
        fifo_json.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    // Also through a chain of links to the FIFO.
    symlink("fifo.png", dir.join("link1.png")).unwrap();
    symlink("link1.png", dir.join("link2.png")).unwrap();
    let chained = dir.join("link2.png");
    let chained = chained.to_str().unwrap();
    for args in [
        vec!["render", "--size", "8", "--photons", "16", "--out", f],
        vec!["render", "--size", "8", "--photons", "16", "--out", chained],
        vec![
            "render",
            "--size",
            "8",
            "--photons",
            "16",
            "--out",
            o,
            "--stats",
            fj,
        ],
    ] {
        assert_usage_error(&args, "a FIFO");
    }
    for path in [&fifo, &fifo_json] {
        let kind = std::fs::symlink_metadata(path).unwrap().file_type();
        assert!(kind.is_fifo(), "{path:?} was replaced");
    }
    assert_eq!(
        names_in(&dir),
        ["fifo.json", "fifo.png", "link1.png", "link2.png"],
        "no output, no temporary"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fifos_as_inputs_are_refused_without_reading_them() {
    let dir = scratch_dir("hostile-input-kinds");
    let scene = dir.join("scene.toml");
    mkfifo(&scene);
    let reference = dir.join("ref.exr");
    mkfifo(&reference);
    let out = dir.join("a.png");
    let (s, r, o) = (
        scene.to_str().unwrap(),
        reference.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    assert_refused_within(&["render", "--scene", s, "--out", o], "a FIFO");
    let folder = dir.to_str().unwrap();
    assert_refused_within(&["render", "--scene", folder, "--out", o], "a folder");
    let (floor, _) = exact_reference("pool-floor");
    let floor = floor.to_str().unwrap();
    assert_refused_within(
        &[
            "bench",
            "--converge",
            "--scene",
            floor,
            "--reference",
            r,
            "--passes",
            "1",
        ],
        "a FIFO",
    );
    assert_eq!(names_in(&dir), ["ref.exr", "scene.toml"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn animate_outputs_that_land_on_one_file_are_refused_before_any_frame() {
    let dir = scratch_dir("hostile-animate-outputs");
    for sub in ["same/0", "same/1"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    std::fs::write(dir.join("f_0.png"), b"old frame").unwrap();
    symlink("f_0.png", dir.join("to-frame-0.gif")).unwrap();
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let frames = path("f_%d.png");
    let cases: Vec<Vec<String>> = vec![
        // Every frame into one file.
        vec![path("same/%d/../x.png")],
        // The GIF through a link to frame 0.
        vec![frames.clone(), "--gif".into(), path("to-frame-0.gif")],
        // The GIF and the video on one file.
        vec![
            frames.clone(),
            "--gif".into(),
            path("a.gif"),
            "--video".into(),
            path("a.gif"),
        ],
        // The video on frame 1.
        vec![frames.clone(), "--video".into(), path("f_1.png")],
    ];
    for case in cases {
        let mut args = vec![
            "animate",
            "--frames",
            "2",
            "--size",
            "8",
            "--photons",
            "16",
            "--out",
        ];
        args.extend(case.iter().map(String::as_str));
        assert_usage_error(&args, "are the same file");
    }
    assert_eq!(std::fs::read(dir.join("f_0.png")).unwrap(), b"old frame");
    assert_eq!(names_in(&dir), ["f_0.png", "same", "to-frame-0.gif"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
