//! Films (issue 26, items 1, 2 and part of 7): `render --film` writes the
//! running sums; `render --resume` continues them, bit for bit as a render
//! that never stopped; a film of other settings, a truncated or a corrupt
//! one is refused in one line, with nothing written.

mod common;

use common::{assert_usage_error, caustics, caustics_command, names_in, scratch_dir};
use std::path::Path;
use std::time::{Duration, Instant};

const SMALL: [&str; 5] = ["--size", "48", "--photons", "96", "--quiet"];

fn render(dir: &Path, extra: &[&str]) {
    let mut args = vec!["render"];
    args.extend(SMALL);
    args.extend(extra);
    let out = caustics_command()
        .current_dir(dir)
        .args(&args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap()
}

/// The passes a film holds, from its header line.
fn film_passes(bytes: &[u8]) -> u64 {
    let header = bytes.split(|&b| b == b'\n').nth(1).unwrap();
    let json: serde_json::Value = serde_json::from_slice(header).unwrap();
    json["passes"].as_u64().unwrap()
}

#[test]
fn a_resumed_render_is_the_render_that_never_stopped() {
    for estimator in ["sppm", "pppm"] {
        let dir = scratch_dir(&format!("film-resume-{estimator}"));
        let e = ["--estimator", estimator];
        render(
            &dir,
            &[
                &e[..],
                &["--passes", "5", "--out", "full.exr", "--film", "full.film"],
            ]
            .concat(),
        );
        render(
            &dir,
            &[
                &e[..],
                &["--passes", "2", "--out", "part.exr", "--film", "part.film"],
            ]
            .concat(),
        );
        render(
            &dir,
            &[
                &e[..],
                &[
                    "--passes",
                    "3",
                    "--out",
                    "resumed.exr",
                    "--resume",
                    "part.film",
                ],
            ]
            .concat(),
        );
        assert_eq!(
            read(&dir, "full.exr"),
            read(&dir, "resumed.exr"),
            "{estimator}: the image"
        );
        assert_eq!(
            read(&dir, "full.film"),
            read(&dir, "part.film"),
            "{estimator}: the film"
        );
        assert_ne!(read(&dir, "full.exr"), read(&dir, "part.exr"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn a_render_stopped_by_a_signal_resumes_from_its_last_film() {
    // Enough passes, and snapshots often enough, that the signal lands
    // before the whole: on a quiet host a pass of these takes ~15 ms, and
    // with 12 passes and a snapshot every 0.2 s the first film already
    // held all 12.
    const PASSES: u64 = 64;
    let dir = scratch_dir("film-killed");
    render(
        &dir,
        &["--passes", &PASSES.to_string(), "--out", "full.exr"],
    );
    let mut child = caustics_command()
        .current_dir(&dir)
        .args(["render", "--passes", "1000000", "--snapshot-every", "0.05"])
        .args(["--out", "killed.exr", "--film", "killed.film"])
        .args(SMALL)
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !dir.join("killed.film").exists() || film_passes(&read(&dir, "killed.film")) < 2 {
        assert!(start.elapsed() < Duration::from_secs(60), "no film written");
        std::thread::sleep(Duration::from_millis(20));
    }
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    assert_eq!(child.wait().unwrap().code(), Some(143));
    let done = film_passes(&read(&dir, "killed.film"));
    eprintln!("stopped with {done} of {PASSES} passes in the film");
    assert!((2..PASSES).contains(&done), "{done} passes in the film");
    let rest = (PASSES - done).to_string();
    render(
        &dir,
        &[
            "--passes",
            &rest,
            "--out",
            "resumed.exr",
            "--resume",
            "killed.film",
        ],
    );
    assert_eq!(read(&dir, "full.exr"), read(&dir, "resumed.exr"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn films_that_cannot_be_resumed_are_refused_and_left_as_they_are() {
    let dir = scratch_dir("film-bad");
    render(
        &dir,
        &["--passes", "2", "--out", "a.exr", "--film", "good.film"],
    );
    let good = read(&dir, "good.film");
    let mut corrupt = good.clone();
    let last = corrupt.len() - 1;
    corrupt[last] ^= 1;
    std::fs::write(dir.join("corrupt.film"), &corrupt).unwrap();
    std::fs::write(dir.join("truncated.film"), &good[..good.len() - 7]).unwrap();
    std::fs::write(dir.join("image.film"), read(&dir, "a.exr")).unwrap();
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let out = path("b.exr");
    for (film, extra, mentions) in [
        ("corrupt.film", vec![], "is corrupt"),
        ("truncated.film", vec![], "is truncated"),
        ("image.film", vec![], "is not a caustics film"),
        (
            "good.film",
            vec!["--epsilon", "0.01"],
            "fingerprint differs",
        ),
        ("good.film", vec!["--size", "40"], "fingerprint differs"),
    ] {
        let film = path(film);
        let mut args = vec![
            "render",
            "--photons",
            "96",
            "--quiet",
            "--out",
            &out,
            "--resume",
            &film,
        ];
        if !extra.contains(&"--size") {
            args.extend(["--size", "48"]);
        }
        args.extend(extra.iter().copied());
        assert_usage_error(&args, mentions);
    }
    assert_eq!(read(&dir, "good.film"), good, "nothing overwritten");
    assert_eq!(
        names_in(&dir),
        [
            "a.exr",
            "corrupt.film",
            "good.film",
            "image.film",
            "truncated.film"
        ]
    );
    let args = [
        "animate",
        "--frames",
        "2",
        "--out",
        "f_%d.png",
        "--resume",
        "good.film",
    ];
    assert_eq!(caustics(&args).status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}
