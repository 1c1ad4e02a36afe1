//! `caustics bench`: well-formed JSON / CSV / plot with every field and
//! positive timings (small sizes; the figures themselves are benchmarks, not
//! asserted), the transfer study, and clear errors for bad arguments.

mod common;

use common::caustics;

fn scratch(name: &str) -> std::path::PathBuf {
    common::scratch_dir(&format!("bench-{name}"))
}

#[test]
fn sweep_writes_json_csv_and_plot_with_every_field() {
    let dir = scratch("sweep");
    let (json, csv, plot) = (dir.join("b.json"), dir.join("b.csv"), dir.join("b.png"));
    let out = caustics(&[
        "bench",
        "--sizes",
        "8,16",
        "--depths",
        "1,2",
        "--size",
        "24x16",
        "--frames",
        "2",
        "--repeats",
        "3",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
        "--validate",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    for heading in ["Table 1a", "Table 1b", "Every cell", "qsort", "device:"] {
        assert!(stdout.contains(heading), "{heading} in {stdout}");
    }

    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for key in ["device", "driver", "cpu", "cpu_cores"] {
        assert!(!report["machine"][key].is_null(), "machine.{key}");
    }
    let cells = report["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 2 * 2 * 2, "sizes × depths × gathers");
    for cell in cells {
        assert_eq!(cell["status"], "measured", "{cell}");
        assert_eq!(cell["frames"], 2);
        for key in [
            "photon_pass_ms",
            "gather_ms",
            "readback_ms",
            "frame_ms",
            "fps",
            "visited_per_query",
        ] {
            let v = cell[key].as_f64().unwrap_or(-1.0);
            assert!(v > 0.0, "{key} = {v} in {cell}");
        }
        for key in ["download_ms", "sort_ms", "qsort_ms", "upload_ms"] {
            assert!(cell[key].as_f64().unwrap_or(-1.0) >= 0.0, "{key} in {cell}");
        }
        if cell["gather"] == "sorted" {
            for key in ["download_ms", "upload_ms", "qsort_ms"] {
                assert!(cell[key].as_f64().unwrap() > 0.0, "{key} in {cell}");
            }
            let side = cell["size"].as_u64().unwrap();
            assert_eq!(cell["download_bytes"].as_u64().unwrap(), side * side * 32);
        }
    }
    let table = report["transfer"].as_array().unwrap();
    assert_eq!(table.len(), 2);
    for row in table {
        for key in ["download_ms", "upload_ms", "gb_per_s", "qsort_ms"] {
            assert!(row[key].as_f64().unwrap() > 0.0, "{key} in {row}");
        }
    }

    let csv = std::fs::read_to_string(&csv).unwrap();
    assert!(csv.starts_with("size,"), "the header comes first: {csv}");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in [
        "size",
        "depth",
        "gather",
        "photon_pass_ms",
        "download_ms",
        "sort_ms",
        "qsort_ms",
        "upload_ms",
        "gather_ms",
        "readback_ms",
        "frame_ms",
        "fps",
        "visited_per_query",
        "device",
    ] {
        assert!(header.contains(&column), "{column} in {header:?}");
    }
    assert_eq!(lines.count(), 8, "one row per cell");

    let png = image::open(&plot).unwrap();
    assert_eq!((png.width(), png.height()), (900, 600));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs a validated `caustics bench` sweep with `args`; its stdout and its
/// JSON report.
fn sweep_report(name: &str, args: &[&str]) -> (String, serde_json::Value) {
    let dir = scratch(name);
    let json = dir.join("report.json");
    let mut all = vec!["bench"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--json", json.to_str().unwrap(), "--validate"]);
    let out = caustics(&all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let report = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    (String::from_utf8_lossy(&out.stdout).into_owned(), report)
}

/// The status of every cell of `gather`, in the report's order.
fn statuses<'a>(report: &'a serde_json::Value, gather: &str) -> Vec<&'a str> {
    report["cells"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["gather"] == gather)
        .map(|c| c["status"].as_str().unwrap())
        .collect()
}

#[test]
fn budget_skips_larger_maps() {
    // A budget no frame can meet: the first size is measured once and marked,
    // the larger ones are skipped.
    let (stdout, report) = sweep_report(
        "budget",
        &[
            "--sizes",
            "8,16,32",
            "--depths",
            "1",
            "--gathers",
            "naive",
            "--size",
            "8",
            "--budget-s",
            "1e-9",
        ],
    );
    assert_eq!(
        statuses(&report, "naive"),
        ["over_budget", "skipped", "skipped"]
    );
    assert!(stdout.contains('—'));
}

#[test]
fn a_staged_sweep_times_the_photon_gather_alone() {
    // Table 2 pairs each sorted cell with the grid cell of its size and
    // depth; the fused kernel (the default) times pass 2 only as a whole.
    let args = |pass2| {
        [
            "--sizes",
            "8,16",
            "--depths",
            "1",
            "--gathers",
            "sorted,grid",
            "--size",
            "16x8",
            "--frames",
            "1",
            "--pass2",
            pass2,
        ]
    };
    let (stdout, report) = sweep_report("staged", &args("staged"));
    assert!(stdout.contains("Table 2"), "{stdout}");
    assert!(stdout.contains("pass 2 staged"), "{stdout}");
    assert_eq!(report["config"]["pass2"], "staged");
    for cell in report["cells"].as_array().unwrap() {
        for key in ["walk_ms", "direct_ms", "photon_gather_ms", "resolve_ms"] {
            let v = cell[key].as_f64().unwrap();
            assert!(
                v > 0.0 && v <= cell["gather_ms"].as_f64().unwrap(),
                "{key} in {cell}"
            );
        }
    }
    let (stdout, report) = sweep_report("fused", &args("fused"));
    assert!(!stdout.contains("Table 2"), "{stdout}");
    for cell in report["cells"].as_array().unwrap() {
        assert_eq!(cell["photon_gather_ms"].as_f64(), Some(0.0), "{cell}");
    }
}

#[test]
fn a_cell_past_the_loop_limit_is_marked_and_the_sweep_goes_on() {
    // A naive gather of 1024² slots is more than llvmpipe lets one
    // invocation loop: that cell is marked "×", the larger one skipped, and
    // the sweep goes on to the sorted gather (one frame each: no budget).
    let (stdout, report) = sweep_report(
        "loop_limit",
        &[
            "--sizes",
            "1024,1025",
            "--depths",
            "1",
            "--gathers",
            "naive,sorted",
            "--size",
            "8",
            "--budget-s",
            "1e-9",
        ],
    );
    if report["device"].as_str().unwrap_or("").contains("llvmpipe") {
        assert_eq!(statuses(&report, "naive"), ["loop_limit", "skipped"]);
        assert!(stdout.contains('×'));
    }
    assert_eq!(statuses(&report, "sorted"), ["over_budget", "skipped"]);
}

#[test]
fn transfer_study_reports_every_variant() {
    let dir = scratch("transfer");
    let json = dir.join("t.json");
    let out = caustics(&[
        "bench",
        "--transfer",
        "--sizes",
        "8,32",
        "--size",
        "16",
        "--repeats",
        "3",
        "--json",
        json.to_str().unwrap(),
        "--validate",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for row in rows {
        let variants = row["variants"].as_array().unwrap();
        assert_eq!(variants.len(), 8, "{row}");
        for v in variants {
            assert!(v["wall_ms"].as_f64().unwrap() > 0.0, "{v}");
            assert!(v["gb_per_s"].as_f64().unwrap() > 0.0, "{v}");
        }
        assert!(row["memcpy_gb_per_s"].as_f64().unwrap() > 0.0);
        assert!(row["frame_ms"].as_f64().unwrap() > 0.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_arguments_are_rejected_with_exit_code_2() {
    for (args, mentions) in [
        (&["bench", "--sizes", ""][..], "size list is empty"),
        (&["bench", "--sizes", ","][..], "size list is empty"),
        (&["bench", "--sizes", "64,0"][..], "not a valid size"),
        (&["bench", "--depths", "0"][..], "not a valid depth"),
        (&["bench", "--depths", "1,5"][..], "not a valid depth"),
        (&["bench", "--gathers", "fast"][..], "not a valid gather"),
        (&["bench", "--budget-s", "0"][..], "budget"),
        (
            &["bench", "--gathers", "naive", "--sorts", "gpu"][..],
            "nothing to run",
        ),
        (&["bench", "--frames", "0"][..], "--frames"),
        (
            &["bench", "--plot", "/tmp/x.jpg", "--sizes", "8"][..],
            ".png",
        ),
    ] {
        let out = caustics(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        let first = stderr.lines().next().unwrap_or_default();
        assert!(
            first.contains(mentions),
            "{args:?}: expected {mentions:?} in {first:?}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// `--animate`: the simulation's steps and the frame, per depth, timed; a
/// scene without a simulation is refused.
#[test]
fn animate_times_the_simulation_and_the_frame() {
    let scene = common::scene_path("pool-rain.toml");
    let (markdown, report) = sweep_report(
        "animate",
        &[
            "--animate",
            "--scene",
            scene.to_str().unwrap(),
            "--depths",
            "1,2",
            "--frames",
            "2",
            "--size",
            "32",
            "--photons",
            "16",
        ],
    );
    assert!(
        markdown.contains("| depth | grid | steps a frame"),
        "{markdown}"
    );
    let rows = report["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for row in rows {
        assert_eq!(row["grid_side"], 256);
        assert!(row["steps_per_frame"].as_f64().unwrap() > 10.0, "{row}");
        for field in ["step_ms", "simulate_ms", "pass_ms", "frame_ms"] {
            assert!(row[field].as_f64().unwrap() > 0.0, "{field}: {row}");
        }
    }
    // Its report is JSON and markdown only.
    for output in ["--csv", "--plot"] {
        let out = caustics(&["bench", "--animate", output, "x.png"]);
        assert_eq!(out.status.code(), Some(2), "{output}");
    }
    let out = caustics(&["bench", "--animate", "--frames", "1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[water.simulation]"));
}
