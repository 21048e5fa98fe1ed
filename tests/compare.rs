//! `brb compare`: the same bytes whatever the number of jobs, and bad input refused before
//! anything runs.

mod common;

use common::brb_command;
use std::path::{Path, PathBuf};

const SCENES: [&str; 3] = [
    "scenes/flight-none.toml",
    "scenes/flight-fixed.toml",
    "scenes/flight-undulating.toml",
];

fn compare(out: &Path, extra: &[&str]) -> std::process::Output {
    brb_command()
        .arg("compare")
        .args(SCENES)
        .args(["--duration", "0.05", "--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    common::temp_dir(&format!("compare-{name}"))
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
    // With a release ensemble, whose runs finish in any order.
    let ensemble = ["--vary", "flight.release_speed_m_s=1.6:2.0:3"];
    let one = compare(&a, &[&["--jobs", "1"][..], &ensemble].concat());
    let two = compare(&b, &[&["--jobs", "2"][..], &ensemble].concat());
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
        "comparison-flap-frequency.png",
        "comparison-pitch-oscillation.png",
        "flight-none.csv",
        "flight-fixed.csv",
        "flight-undulating.csv",
        "comparison.rrd",
        "ensemble.csv",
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
    let time = common::row(&json, "sim_time_s");
    for v in time["values"].as_array().unwrap() {
        assert!((v.as_f64().unwrap() - 0.05).abs() < 1e-3, "{v}");
    }
}

#[test]
fn a_bad_scene_writes_nothing() {
    let out = tmp("bad");
    let cases: [(&[&str], &str); 4] = [
        (
            &[SCENES[0], "scenes/no-such-scene.toml", "--duration", "0.05"],
            "no-such-scene.toml",
        ),
        (&[SCENES[0], "--jobs", "0"], "--jobs 0"),
        // The same scene twice would overwrite its own outputs.
        (&[SCENES[0], SCENES[0], "--duration", "0.05"], "both named"),
        // A clamped bench has no trial's let-go to fly from.
        (
            &["scenes/bench-fixed.toml", "--mocap", "assets/mocap"],
            "a clamped bench scene does not fly",
        ),
    ];
    for (args, says) in cases {
        let r = brb_command()
            .arg("compare")
            .args(args)
            .args(["--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: `{says}` not in {stderr}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

/// The release ensemble: every scene flown from every release, the statistics those runs'
/// values give (recomputed here from `ensemble.csv`), each run the same as a `brb run` with
/// the release's values, and a bad axis refused before anything is written.
#[test]
fn the_release_ensemble_pairs_each_release() {
    let out = tmp("ensemble");
    let vary = [
        "--vary",
        "flight.release_speed_m_s=1.5:2.0:2",
        "--vary",
        "flight.release_pitch_rate_deg_s=-100:0:2",
    ];
    let r = brb_command()
        .arg("compare")
        .args(SCENES)
        .args(["--duration", "0.3", "--no-record", "--json"])
        .args(["--out", out.to_str().unwrap()])
        .args(vary)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let json: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let e = &json["ensemble"];
    assert_eq!(e["points"], 4);
    let scenes = common::strings(&json["scenes"]);

    let mut reader = csv::Reader::from_path(out.join("ensemble.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 3 * 4);
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let value = |scene: &str, run: usize, metric: &str| -> f64 {
        let row = rows
            .iter()
            .find(|r| &r[0] == scene && r[1] == *run.to_string())
            .unwrap();
        assert_eq!(&row[column("status")], "ok");
        let cell = &row[column(metric)];
        if cell.is_empty() {
            f64::NAN
        } else {
            cell.parse().unwrap()
        }
    };
    for spread in e["spreads"].as_array().unwrap() {
        let metric = spread["metric"].as_str().unwrap();
        for (s, scene) in scenes.iter().enumerate() {
            let v: Vec<f64> = (0..4)
                .map(|i| value(scene, i, metric))
                .filter(|v| v.is_finite())
                .collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let sd = if v.len() > 1 {
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                f64::NAN
            };
            // NaN (too few values) is null in the JSON.
            let close = |a: &serde_json::Value, b: f64| match a.as_f64() {
                Some(a) => (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                None => !b.is_finite(),
            };
            assert!(close(&spread["mean"][s], mean), "{metric} {scene}");
            assert!(close(&spread["sd"][s], sd), "{metric} {scene}");
        }
    }
    let pairs = e["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 3 * e["spreads"].as_array().unwrap().len());
    for p in pairs {
        let (metric, hi, lo) = (
            p["metric"].as_str().unwrap(),
            p["scene"].as_str().unwrap(),
            p["against"].as_str().unwrap(),
        );
        let wins = (0..4)
            .filter(|&i| value(hi, i, metric) > value(lo, i, metric))
            .count();
        let losses = (0..4)
            .filter(|&i| value(hi, i, metric) < value(lo, i, metric))
            .count();
        assert_eq!(
            (p["wins"].as_u64(), p["losses"].as_u64()),
            (Some(wins as u64), Some(losses as u64))
        );
        let both = (0..4)
            .filter(|&i| value(hi, i, metric).is_finite() && value(lo, i, metric).is_finite())
            .count();
        assert_eq!(p["ties"].as_u64(), Some((both - wins - losses) as u64));
    }

    // Run 3 is the last point of both axes: 2.0 m/s, 0 deg/s.
    let single = brb_command()
        .args([
            "run",
            SCENES[2],
            "--duration",
            "0.3",
            "--no-record",
            "--json",
        ])
        .args([
            "--set",
            "flight.release_speed_m_s=2",
            "--set",
            "flight.release_pitch_rate_deg_s=0",
        ])
        .args(["--out", out.join("single").to_str().unwrap()])
        .output()
        .unwrap();
    let single: serde_json::Value = serde_json::from_slice(&single.stdout).unwrap();
    let name = single["scene"].as_str().unwrap();
    for metric in ["forward_distance_m", "pitch_mean_deg", "turns_used"] {
        let run = single
            .get(metric)
            .or_else(|| single["flight"].get(metric))
            .and_then(|v| v.as_f64())
            .unwrap();
        assert_eq!(run, value(name, 3, metric), "{metric}");
    }

    // A key no scene has: refused, nothing written.
    let bad = tmp("ensemble-bad");
    let r = compare(&bad, &["--vary", "flight.no_such_key=1:2:2"]);
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(String::from_utf8_lossy(&r.stderr).contains("no_such_key"));
    assert!(!bad.exists());
}

/// `brb compare --mocap DIR`: each scene flown from its trial's let-go, the trial's column
/// after the scene's with the trial's own metrics from then on, in the table and the JSON;
/// with `--hold-pitch` each held to its trial's pitch; with `--vary` over a key the let-go does
/// not set, each flown again from its let-go; a missing trial, `--vary` over a key the let-go
/// sets or `--hold-pitch` without trials is refused before anything runs.
#[test]
fn compare_sets_each_trial_beside_its_scene() {
    // The scenes beside their trials into `out`, with `extra`: the comparison's JSON.
    let with_trials = |out: &Path, extra: &[&str]| -> serde_json::Value {
        let args = [
            &["--mocap", "assets/mocap", "--json", "--no-record"][..],
            extra,
        ]
        .concat();
        let o = compare(out, &args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let out = tmp("trials");
    let json = with_trials(&out, &[]);
    assert_eq!(common::strings(&json["scenes"]), common::FLIGHTS_AND_TRIALS);
    let row = |metric: &str| {
        common::row(&json, metric)["values"]
            .as_array()
            .unwrap()
            .clone()
    };
    let airborne = row("airborne_s");
    for (k, config) in ["none", "fixed", "undulating"].iter().enumerate() {
        let trial = brb::analysis::mocap::Trial::read(
            Path::new(&format!("assets/mocap/{config}.csv")),
            brb::analysis::mocap::Correction::Left,
        )
        .unwrap();
        let whole = trial.trajectory();
        let let_go = brb::analysis::mocap::let_go(&whole).unwrap();
        let expect = whole.from(let_go.t_s).metrics().airborne_s;
        let got = airborne[2 * k + 1].as_f64().unwrap();
        assert!((got - expect).abs() < 1e-12, "{config}: {got} vs {expect}");
        assert_eq!(json["trials"][k]["release"]["from"], "trial");
        assert_eq!(json["trials"][k]["pitch_held"], false);
        // A trial has no step count.
        assert!(row("steps")[2 * k + 1].is_null());
        assert!(row("steps")[2 * k].as_f64().unwrap() > 0.0);
    }
    assert!(out.join("comparison-position.png").exists());
    // `--hold-pitch`: every scene held to its own trial's pitch, which the JSON says.
    let json = with_trials(&tmp("trials-held"), &["--hold-pitch"]);
    for k in 0..3 {
        assert_eq!(json["trials"][k]["pitch_held"], true);
    }
    // `--vary` beside them, over a key the let-go does not set: each scene flown again from
    // its trial's let-go at each value, so the run at the scene's own value is its flight.
    let varied = tmp("trials-varied");
    let json = with_trials(&varied, &["--vary", "crank.start_deg=0:90:2"]);
    let flown: Vec<&str> = json["ensemble"]["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(flown, ["flight-none", "flight-fixed", "flight-undulating"]);
    let distance = &common::row(&json, "forward_distance_m")["values"];
    let mut csv = csv::Reader::from_path(varied.join("ensemble.csv")).unwrap();
    let header = csv.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (scene, start, dist) = (
        column("scene"),
        column("crank.start_deg"),
        column("forward_distance_m"),
    );
    let mut checked = 0;
    for row in csv.records() {
        let row = row.unwrap();
        if row[start].parse::<f64>().unwrap() != 0.0 {
            continue;
        }
        let k = flown.iter().position(|f| *f == &row[scene]).unwrap();
        let (got, want) = (
            row[dist].parse::<f64>().unwrap(),
            distance[2 * k].as_f64().unwrap(),
        );
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "{}: {got} vs {want}",
            &row[scene]
        );
        checked += 1;
    }
    assert_eq!(checked, 3);

    let bad = tmp("trials-bad");
    // A pitch to hold needs its trial.
    let o = compare(&bad, &["--hold-pitch"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("--mocap"),
        "{}",
        common::stderr(&o)
    );
    let o = compare(&bad, &["--mocap", "tests"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("none.csv"),
        "{}",
        common::stderr(&o)
    );
    let o = compare(
        &bad,
        &[
            "--mocap",
            "assets/mocap",
            "--vary",
            "flight.release_speed_m_s=1:2:2",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("--vary"),
        "{}",
        common::stderr(&o)
    );
    assert!(common::nothing_written(&bad));
}

/// `brb compare --releases DIR`: every scene flown from every trial's let-go, whatever robot
/// flew the trial. The run of a scene from its own configuration's trial is the flight
/// `--mocap` gives it, number for number; the CSV names each run's trial and holds the let-go
/// state `brb mocap` reads; with `--vary` the releases go by each point. A `--set` or a
/// `--vary` of a key the let-go sets, `--mocap` beside it, or a folder without trials is
/// refused before anything runs.
#[test]
fn measured_releases_fly_every_scene_from_every_let_go() {
    let out = tmp("releases");
    let trials = ["assets/mocap/fixed.csv", "assets/mocap/undulating.csv"];
    let o = compare(
        &out,
        &[
            "--releases",
            trials[0],
            "--releases",
            trials[1],
            "--json",
            "--no-record",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let e = &json["ensemble"];
    assert_eq!(e["points"], 2);
    assert_eq!(common::strings(&e["releases"]), ["fixed", "undulating"]);
    let mut reader = csv::Reader::from_path(out.join("ensemble.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 3 * 2);
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let cell = |scene: &str, release: &str, key: &str| -> f64 {
        let row = rows
            .iter()
            .find(|r| &r[0] == scene && &r[column("release")] == release)
            .unwrap();
        assert_eq!(&row[column("status")], "ok", "{row:?}");
        row[column(key)].parse().unwrap()
    };
    // The let-go state is the trial's, as the reader gives it.
    for (file, name) in trials.iter().zip(["fixed", "undulating"]) {
        let trial = brb::analysis::mocap::Trial::read(
            Path::new(file),
            brb::analysis::mocap::Correction::Left,
        )
        .unwrap();
        let l = brb::analysis::mocap::let_go(&trial.trajectory()).unwrap();
        let got = cell("flight-none", name, "flight.release_pitch_rate_deg_s");
        assert!((got - l.pitch_rate_deg_s).abs() < 1e-9, "{name}: {got}");
        let got = cell("flight-none", name, "flight.release_speed_m_s");
        assert!((got - l.forward_speed_mps).abs() < 1e-12, "{name}: {got}");
    }
    // Each abdomen scene from its own trial's let-go flies as `--mocap` flies it.
    let mocap = tmp("releases-mocap");
    let o = compare(
        &mocap,
        &["--mocap", "assets/mocap", "--json", "--no-record"],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let by_trial: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, scene, release) in [
        (1, "flight-fixed", "fixed"),
        (2, "flight-undulating", "undulating"),
    ] {
        for metric in ["forward_distance_m", "pitch_mean_deg", "turns_used"] {
            let want = common::row(&by_trial, metric)["values"][2 * k]
                .as_f64()
                .unwrap();
            let got = cell(scene, release, metric);
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{scene} {metric}: {got} vs {want}"
            );
        }
    }
    // With a grid: each release at each point.
    let o = compare(
        &tmp("releases-grid"),
        &[
            "--releases",
            trials[1],
            "--vary",
            "crank.start_deg=0:90:2",
            "--json",
            "--no-record",
        ],
    );
    assert!(o.status.success(), "{}", common::stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["ensemble"]["points"], 2);

    let bad = tmp("releases-bad");
    for (extra, culprit) in [
        (
            &[
                "--releases",
                "assets/mocap",
                "--set",
                "flight.release_speed_m_s=2",
            ][..],
            "--set flight.release_speed_m_s",
        ),
        (
            &[
                "--releases",
                "assets/mocap",
                "--vary",
                "flight.release_pitch_deg=-10:0:2",
            ][..],
            "--vary flight.release_pitch_deg",
        ),
        (
            &["--releases", "assets/mocap", "--mocap", "assets/mocap"][..],
            "--mocap",
        ),
        (&["--releases", "tests"][..], "no trial files"),
    ] {
        let o = compare(&bad, extra);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{extra:?}: {}",
            common::stderr(&o)
        );
        assert!(
            common::stderr(&o).contains(culprit),
            "{extra:?}: {}",
            common::stderr(&o)
        );
    }
    assert!(common::nothing_written(&bad));
}

/// The terminal table prints a count as an integer.
#[test]
fn the_table_prints_counts_as_integers() {
    let out = tmp("integers");
    let o = compare(&out, &["--no-record"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = common::stdout(&o);
    let steps = text.lines().find(|l| l.starts_with("steps")).unwrap();
    assert!(!steps.contains('.'), "{steps}");
    let airborne = text.lines().find(|l| l.starts_with("airborne_s")).unwrap();
    assert!(airborne.contains('.'), "{airborne}");
}
