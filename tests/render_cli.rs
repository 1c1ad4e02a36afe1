//! `caustics render` over passes: `--passes 1` is the plain render, a first
//! Ctrl-C keeps the passes done, a second leaves no file, `--snapshot-every`
//! rewrites the output while the render goes on.

mod common;

use common::{caustics_command, names_in, scratch_dir};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

const SMALL: [&str; 4] = ["--size", "32", "--photons", "32"];

fn render(out: &Path, extra: &[&str]) -> std::process::Output {
    caustics_command()
        .args(["render", "--out", out.to_str().unwrap()])
        .args(SMALL)
        .args(extra)
        .output()
        .expect("run caustics")
}

fn spawn_render(out: &Path, extra: &[&str]) -> Child {
    caustics_command()
        .args(["render", "--out", out.to_str().unwrap()])
        .args(SMALL)
        .args(extra)
        .stderr(Stdio::piped())
        .spawn()
        .expect("run caustics")
}

fn signal(child: &Child, signal: libc::c_int) {
    unsafe { libc::kill(child.id() as libc::pid_t, signal) };
}

/// Waits until `done` holds, for at most a minute.
fn wait_for(mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < Duration::from_secs(60), "timed out");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn one_pass_is_the_plain_render() {
    let dir = scratch_dir("one-pass");
    let (plain, one) = (dir.join("plain.exr"), dir.join("one.exr"));
    assert!(render(&plain, &[]).status.success());
    assert!(render(&one, &["--passes", "1"]).status.success());
    assert_eq!(std::fs::read(&plain).unwrap(), std::fs::read(&one).unwrap());
    let more = dir.join("more.exr");
    let out = render(&more, &["--passes", "3", "--quiet", "--validate"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("validation: 0 message(s)"), "{err}");
    assert_ne!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&more).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The first SIGINT ends the render after the pass in progress and writes
/// the mean of the passes done; its stats say how many.
#[test]
fn a_first_interrupt_keeps_the_passes_done() {
    let dir = scratch_dir("interrupt-once");
    let out = dir.join("pool.png");
    let stats = dir.join("stats.json");
    let child = spawn_render(
        &out,
        &["--passes", "1000000", "--stats", stats.to_str().unwrap()],
    );
    // Once the temporary output exists the handler is installed.
    wait_for(|| names_in(&dir).iter().any(|n| n.ends_with(".tmp")));
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, libc::SIGINT);
    let result = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted: wrote"), "{err}");
    assert_eq!(names_in(&dir), ["pool.png", "stats.json"]);
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let passes = json["progressive"]["passes"].as_u64().unwrap();
    assert!((1..1_000_000).contains(&passes), "{passes}");
    assert!(err.contains(&format!("({passes} pass")), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A second SIGINT (or a SIGTERM) exits at once and leaves nothing behind.
#[test]
fn a_second_interrupt_or_a_terminate_leaves_no_file() {
    for signals in [
        &[libc::SIGINT, libc::SIGINT][..],
        &[libc::SIGTERM],
        &[libc::SIGHUP],
    ] {
        let dir = scratch_dir("interrupt-twice");
        let out = dir.join("pool.exr");
        let child = spawn_render(&out, &["--passes", "1000000"]);
        wait_for(|| names_in(&dir).iter().any(|n| n.ends_with(".tmp")));
        for &s in signals {
            signal(&child, s);
            std::thread::sleep(Duration::from_millis(50));
        }
        let result = child.wait_with_output().unwrap();
        assert_eq!(
            result.status.code(),
            Some(128 + signals[signals.len() - 1]),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        assert!(names_in(&dir).is_empty(), "{:?}", names_in(&dir));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn snapshots_rewrite_the_output_while_passes_go_on() {
    let dir = scratch_dir("snapshot");
    let out = dir.join("pool.png");
    let mut child = spawn_render(&out, &["--passes", "1000000", "--snapshot-every", "0.05"]);
    // A snapshot lands while the render is still running.
    wait_for(|| out.exists());
    assert!(child.try_wait().unwrap().is_none());
    image::open(&out).expect("a whole PNG");
    signal(&child, libc::SIGINT);
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(130));
    image::open(&out).expect("a whole PNG");
    assert_eq!(names_in(&dir), ["pool.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A SIGTERM or SIGHUP while snapshots follow each other as fast as they
/// can (each claims a new temporary as the last is renamed into place)
/// leaves no temporary: the handler knows each temporary's path before the
/// file exists. Twenty signals at spread times (one in twenty hit the gap
/// before the fix).
#[test]
fn a_terminate_between_snapshots_leaves_no_temporary() {
    for round in 0..20u64 {
        let dir = scratch_dir("interrupt-snapshot");
        let out = dir.join("pool.png");
        let child = spawn_render(&out, &["--passes", "1000000", "--snapshot-every", "1e-9"]);
        wait_for(|| out.exists());
        std::thread::sleep(Duration::from_millis(7 * round));
        let s = if round % 2 == 0 {
            libc::SIGTERM
        } else {
            libc::SIGHUP
        };
        signal(&child, s);
        let result = child.wait_with_output().unwrap();
        assert_eq!(result.status.code(), Some(128 + s), "round {round}");
        assert_eq!(names_in(&dir), ["pool.png"], "round {round}");
        image::open(&out).expect("the last snapshot, whole");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
