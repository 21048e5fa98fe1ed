#![allow(dead_code)]
//! Helpers shared by the integration tests: models and runs through the library, and the
//! `brb` binary launched as a user launches it.

use brb::model::Model;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The columns of `brb compare scenes/flight-*.toml --mocap assets/mocap`: each flight scene,
/// then its trial.
pub const FLIGHTS_AND_TRIALS: [&str; 6] = [
    "flight-none",
    "trial none",
    "flight-fixed",
    "trial fixed",
    "flight-undulating",
    "trial undulating",
];

/// Loads and compiles a scene with overrides; panics with the scene error (a test bug).
pub fn model(scene: &str, sets: &[&str]) -> Model {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = brb::scene::load(Path::new(scene), &sets).unwrap_or_else(|e| panic!("{e}"));
    brb::scene::compile(&loaded).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs to the end; panics on divergence.
pub fn run(m: &Model) -> brb::sim::Run {
    brb::sim::run(m).unwrap_or_else(|(_, e)| panic!("{e}"))
}

/// The `brb` binary cargo built for these tests, as a command to add arguments to.
pub fn brb_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brb"))
}

/// Runs `brb` with `args` (from the package root, as cargo runs tests) and waits for it.
pub fn brb<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    brb_command().args(args).output().expect("brb runs")
}

/// A run's standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A run's standard output, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A temporary folder for one test, named after the test file's `tag` and this process so
/// that parallel tests and earlier runs never share one; absent on return.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("brb-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Empty or absent: what bad input must leave.
pub fn nothing_written(dir: &Path) -> bool {
    match std::fs::read_dir(dir) {
        Ok(mut entries) => entries.next().is_none(),
        Err(_) => true,
    }
}

/// `brb run SCENE --duration D --json --out OUT` (and `--no-record` unless `record`) with
/// `sets`, into a fresh `out`: asserts it succeeded and returns its metrics, the first line.
pub fn run_json(
    scene: &str,
    duration: &str,
    sets: &[&str],
    out: &Path,
    record: bool,
) -> serde_json::Value {
    serde_json::from_str(&run_json_line(scene, duration, sets, out, record)).unwrap()
}

/// [`run_json`]'s first line as brb printed it, unparsed.
pub fn run_json_line(
    scene: &str,
    duration: &str,
    sets: &[&str],
    out: &Path,
    record: bool,
) -> String {
    let _ = std::fs::remove_dir_all(out);
    let mut args = vec![
        "run".to_string(),
        scene.to_string(),
        "--duration".into(),
        duration.into(),
        "--json".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    if !record {
        args.push("--no-record".into());
    }
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let o = brb(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let stdout = String::from_utf8(o.stdout).unwrap();
    stdout.lines().next().expect("one JSON line").to_owned()
}

/// The row named `metric` of a comparison's or a validation's JSON.
pub fn row<'a>(json: &'a serde_json::Value, metric: &str) -> &'a serde_json::Value {
    json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["metric"] == metric)
        .unwrap_or_else(|| panic!("no row {metric}"))
}

/// `brb run --json`'s metrics without the fields that time the run on the machine
/// (`wall_s`, `real_time_factor`), which must be there.
pub fn without_wall_clock(mut v: serde_json::Value) -> serde_json::Value {
    let m = v.as_object_mut().expect("a JSON object");
    for k in ["wall_s", "real_time_factor"] {
        assert!(m.remove(k).is_some(), "metrics lost `{k}`");
    }
    v
}

/// A JSON array of strings, as strings.
pub fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|s| s.as_str().expect("a string").to_owned())
        .collect()
}
