//! `brb compare`: the same bytes whatever the number of jobs, and bad input refused before
//! anything runs.

use std::path::{Path, PathBuf};
use std::process::Command;

const SCENES: [&str; 3] = [
    "scenes/flight-none.toml",
    "scenes/flight-fixed.toml",
    "scenes/flight-undulating.toml",
];

fn compare(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_brb"))
        .arg("compare")
        .args(SCENES)
        .args(["--duration", "0.05", "--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brb-compare-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn one_job_and_two_jobs_write_the_same_bytes() {
    let (a, b) = (tmp("j1"), tmp("j2"));
    let one = compare(&a, &["--jobs", "1"]);
    let two = compare(&b, &["--jobs", "2"]);
    let text = String::from_utf8_lossy(&one.stdout).replace(a.to_str().unwrap(), "OUT");
    println!("{text}{}", String::from_utf8_lossy(&one.stderr));
    assert!(one.status.success() && two.status.success());
    assert_eq!(
        text,
        String::from_utf8_lossy(&two.stdout).replace(b.to_str().unwrap(), "OUT")
    );
    // Rows are metrics, columns the scenes in the order given.
    let header = text.lines().next().unwrap();
    let cols: Vec<&str> = header.split_whitespace().collect();
    assert_eq!(
        cols,
        ["metric", "flight-none", "flight-fixed", "flight-undulating"]
    );
    assert!(text.lines().any(|l| l.starts_with("airborne_s")));
    let (fa, fb) = (files(&a), files(&b));
    let names: Vec<&str> = fa.iter().map(|f| f.0.as_str()).collect();
    for want in [
        "comparison.csv",
        "comparison.json",
        "comparison-position.png",
        "comparison-velocity.png",
        "comparison-attitude.png",
        "comparison-trajectory.png",
        "flight-none.csv",
        "flight-fixed.csv",
        "flight-undulating.csv",
        "comparison.rrd",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    assert_eq!(fa.len(), fb.len());
    for (x, y) in fa.iter().zip(&fb) {
        assert_eq!(x.0, y.0);
        // rerun gives every recording, chunk and row a fresh id: its data are compared in
        // tests/recording.rs, not its bytes.
        if !x.0.ends_with(".rrd") {
            assert!(x.1 == y.1, "{} differs between --jobs 1 and --jobs 2", x.0);
        }
    }
    // The JSON's columns follow the input and hold the runs' metrics (0.05 s each).
    let json: serde_json::Value =
        serde_json::from_slice(&fa.iter().find(|f| f.0 == "comparison.json").unwrap().1).unwrap();
    assert_eq!(json["scenes"][2], "flight-undulating");
    let time = json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["metric"] == "sim_time_s")
        .unwrap();
    for v in time["values"].as_array().unwrap() {
        assert!((v.as_f64().unwrap() - 0.05).abs() < 1e-3, "{v}");
    }
}

#[test]
fn a_bad_scene_writes_nothing() {
    let out = tmp("bad");
    let r = Command::new(env!("CARGO_BIN_EXE_brb"))
        .args([
            "compare",
            SCENES[0],
            "scenes/no-such-scene.toml",
            "--duration",
            "0.05",
        ])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(!out.exists());
    let r = compare(&out, &["--jobs", "0"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(!out.exists());
    // The same scene twice would overwrite its own outputs.
    let r = Command::new(env!("CARGO_BIN_EXE_brb"))
        .args(["compare", SCENES[0], SCENES[0], "--duration", "0.05"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("both named"));
    assert!(!out.exists());
}
