//! `brb fit` through the binary: a trial that brb itself flew with known parameters is fitted
//! back to them, a seed gives the same evaluations whatever the job count, held-out and
//! left-out trials are scored, and bad input exits 2 with nothing written. The flights are
//! short (a fraction of a second) so that a fit of a few dozen flights stays cheap: what is
//! tested is the identification, not the robot's flight. One test is the exception: the flight
//! scenes' fitted layer is fitted again, whole, to check that it is still what its command
//! returns.

mod common;

use brb::analysis::flight::Trajectory;
use brb::analysis::mocap;
use common::{brb, nothing_written, stderr};
use std::path::{Path, PathBuf};

const SCENE: &str = "scenes/flight-undulating.toml";

/// The two unknowns, their boxes, and the values the synthetic trials are flown with (away
/// from the scene's own 8 mm and 0.43 and from the boxes' centres).
const KEYS: [(&str, f64, f64, f64); 2] = [
    ("fuselage.nose_x_mm", 4.0, 20.0, 13.3),
    ("aero.lift_scale", 0.3, 0.8, 0.62),
];

/// A trial of `SCENE` flown for `duration` s with `sets` over `KEYS`' true values, written in
/// the motion-capture format as `dir/name.csv` beside an identity `quat_avg.csv`.
fn synthetic_trial(dir: &Path, name: &str, duration: f64, sets: &[String]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let mut all: Vec<String> = KEYS.iter().map(|(k, _, _, v)| format!("{k}={v}")).collect();
    all.push(format!("sim.duration_s={duration}"));
    all.extend(sets.iter().cloned());
    let all: Vec<&str> = all.iter().map(String::as_str).collect();
    let run = common::run(&common::model(SCENE, &all));
    let frames = mocap::synthetic(&Trajectory::of_samples(&run.samples), 100.0);
    let file = dir.join(format!("{name}.csv"));
    std::fs::write(&file, mocap::to_csv(&frames)).unwrap();
    std::fs::write(dir.join("quat_avg.csv"), "w,x,y,z\n1,0,0,0\n").unwrap();
    file
}

fn params() -> Vec<String> {
    KEYS.iter()
        .flat_map(|(k, lo, hi, _)| ["--param".to_string(), format!("{k}={lo}:{hi}")])
        .collect()
}

/// `brb fit SCENE` on `trials` (and `holdout`), over `KEYS`' boxes, each flight released as
/// the scene does (the synthetic trials' release), with `extra`, into `out`; panics unless it
/// succeeds.
fn fit(trials: &[&Path], holdout: &[&Path], extra: &[&str], out: &Path) {
    let mut args: Vec<String> = vec!["fit".into(), SCENE.into()];
    for (flag, files) in [("--mocap", trials), ("--holdout", holdout)] {
        for f in files {
            args.extend([flag.to_string(), f.display().to_string()]);
        }
    }
    args.extend(params());
    args.push("--scene-release".into());
    args.extend(extra.iter().map(|a| a.to_string()));
    args.extend(["--out".to_string(), out.display().to_string()]);
    let o = brb(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

/// `brb` with `args` and `--out out` exits 2, names `culprit` and writes nothing.
fn refused<'a>(mut args: Vec<&'a str>, culprit: &str, out: &'a Path) {
    args.extend(["--out", out.to_str().unwrap()]);
    let o = brb(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(culprit), "{args:?}: `{culprit}` not in {err}");
    assert!(
        nothing_written(out),
        "{args:?} wrote into {}",
        out.display()
    );
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_synthetic_trial_is_fitted_back_to_its_parameters() {
    let dir = common::temp_dir("fit-identify");
    let duration = 0.8;
    let trial = synthetic_trial(&dir.join("trials"), "undulating", duration, &[]);
    let out = dir.join("fit");
    let d = duration.to_string();
    let extra = ["--duration", &d, "--max-evals", "140", "--seed", "3"];
    fit(&[&trial], &[], &extra, &out);
    let report = json(&out.join("fit.json"));
    let objective = report["fit"]["objective"].as_f64().unwrap();
    for (e, (key, lo, hi, truth)) in report["fit"]["estimates"]
        .as_array()
        .unwrap()
        .iter()
        .zip(KEYS)
    {
        assert_eq!(e["key"], key);
        let value = e["value"].as_f64().unwrap();
        let off = (value - truth).abs() / (hi - lo);
        assert!(
            off < 0.02,
            "{key}: fitted {value}, flown with {truth}: {:.1} % of the range off (objective {objective})",
            100.0 * off
        );
    }
    // The same terms brb validate reads: near zero, not exactly (the trial's attitudes and
    // velocities come through the capture's grid and filters).
    assert!(objective < 0.05, "objective {objective}");
    // The layer holds the fitted values, each marked, and loads over the scene.
    let layer = std::fs::read_to_string(out.join("fit.toml")).unwrap();
    assert_eq!(layer.matches("# fitted: undulating").count(), 2, "{layer}");
    let stacked = dir.join("stacked.toml");
    std::fs::write(
        &stacked,
        format!(
            "include = [{:?}, {:?}]\n",
            std::fs::canonicalize(SCENE).unwrap(),
            out.join("fit.toml")
        ),
    )
    .unwrap();
    let loaded = brb::scene::load(&stacked, &[]).unwrap_or_else(|e| panic!("{e}"));
    for e in report["fit"]["estimates"].as_array().unwrap() {
        let key = e["key"].as_str().unwrap();
        assert_eq!(loaded.number(key), e["value"].as_f64(), "{key}");
    }
    for plot in ["fit-history.png", "fit-undulating-trajectory.png"] {
        assert!(out.join(plot).is_file(), "{plot} missing");
    }
}

/// One fit of two trials, one of them held out, and a leave-one-out over two: the bytes of
/// every evaluation do not depend on the job count.
#[test]
fn a_seed_gives_the_same_evaluations_for_any_job_count() {
    let dir = common::temp_dir("fit-jobs");
    let duration = 0.25;
    let trials = dir.join("trials");
    let a = synthetic_trial(&trials, "undulating", duration, &[]);
    let b = synthetic_trial(
        &trials,
        "slow",
        duration,
        &["flight.release_speed_m_s=1.2".into()],
    );
    let c = synthetic_trial(
        &trials,
        "steep",
        duration,
        &["flight.release_pitch_deg=10".into()],
    );
    let run = |jobs: &str| {
        let out = dir.join(format!("jobs{jobs}"));
        let d = duration.to_string();
        let extra = [
            "--leave-one-out",
            "--duration",
            &d,
            "--max-evals",
            "24",
            "--jobs",
            jobs,
        ];
        fit(&[&a, &b], &[&c], &extra, &out);
        out
    };
    let (one, two) = (run("1"), run("2"));
    let csv = |d: &Path| std::fs::read_to_string(d.join("fit.csv")).unwrap();
    assert_eq!(
        csv(&one),
        csv(&two),
        "fit.csv differs between --jobs 1 and 2"
    );
    let report = json(&two.join("fit.json"));
    let held: Vec<&str> = report["fit"]["held_out"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["trial"].as_str().unwrap())
        .collect();
    assert!(
        !held.is_empty() && held.iter().all(|t| *t == "steep"),
        "{held:?}"
    );
    let folds = report["leave_one_out"].as_array().unwrap();
    assert_eq!(folds.len(), 2);
    for (fold, left) in folds.iter().zip(["undulating", "slow"]) {
        let fitted: Vec<&str> = fold["fitted_on"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_str().unwrap())
            .collect();
        assert!(!fitted.contains(&left), "{fitted:?} fitted on {left}");
        assert!(
            fold["held_out"]
                .as_array()
                .unwrap()
                .iter()
                .all(|t| t["trial"] == left),
            "{fold}"
        );
    }
    for left in ["undulating", "slow"] {
        let name = format!("fit-without-{left}.csv");
        assert_eq!(
            std::fs::read_to_string(one.join(&name)).unwrap(),
            std::fs::read_to_string(two.join(&name)).unwrap(),
            "{name} differs between --jobs 1 and 2"
        );
    }
    // The search's evaluations are the first rows, then the curvature's 2 p^2 = 8.
    let rows = csv(&two);
    assert_eq!(
        rows.lines().filter(|l| l.contains(",curvature,")).count(),
        8
    );
    let (swarm, simplex) = (
        rows.lines().filter(|l| l.contains(",swarm,")).count(),
        rows.lines().filter(|l| l.contains(",nelder-mead,")).count(),
    );
    assert!(
        swarm > 0 && simplex > 0 && swarm + simplex <= 24,
        "{swarm} + {simplex}"
    );
}

#[test]
fn bad_input_exits_2_names_the_culprit_and_writes_nothing() {
    let dir = common::temp_dir("fit-bad");
    let trial = synthetic_trial(&dir.join("trials"), "undulating", 0.1, &[]);
    let trial = trial.display().to_string();
    let out = dir.join("out");
    let cases: [(&[&str], &str); 10] = [
        (&["--param", "wing.no_such_key=1:2"], "no_such_key"),
        (&["--param", "aero.lift_scale=0.5:0.5"], "empty or inverted"),
        (&["--param", "aero.lift_scale=0.8:0.3"], "empty or inverted"),
        (
            &["--param", "aero.lift_scale=0.3"],
            "--param aero.lift_scale=0.3",
        ),
        (
            &[
                "--param",
                "aero.lift_scale=0.3:0.8",
                "--set",
                "aero.lift_scale=0.5",
            ],
            "aero.lift_scale",
        ),
        (
            &[
                "--param",
                "aero.lift_scale=0.3:0.8",
                "--mocap",
                "tests/none-such.csv",
            ],
            "none-such.csv",
        ),
        // A bound outside what the scene accepts, found at the box's corner before a run.
        // The error names the --param corner, not the `--set` it reaches the scene as.
        (
            &["--param", "aero.lift_scale=-1:0.8"],
            "fit at the box's corner (aero.lift_scale=-1)",
        ),
        (&["--param", "abdomen.config=1:2"], "abdomen.config"),
        (
            &["--param", "aero.lift_scale=0.3:0.8", "--max-evals", "1"],
            "--max-evals 1",
        ),
        (
            &[
                "--param",
                "aero.lift_scale=0.3:0.8",
                "--max-evals",
                "18446744073709551615",
            ],
            "at most 1000000",
        ),
    ];
    for (extra, culprit) in cases {
        let mut args = vec!["fit", SCENE, "--mocap", &trial, "--scene-release"];
        args.extend(extra);
        refused(args, culprit, &out);
    }
    // A clamped bench does not fly.
    let o = brb([
        "fit",
        "scenes/bench-fixed.toml",
        "--mocap",
        &trial,
        "--scene-release",
        "--param",
        "aero.lift_scale=0.3:0.8",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("clamped"), "{}", stderr(&o));
    assert!(nothing_written(&out));
}

/// Nelder-Mead always gets its first simplex, whatever `--max-evals` leaves it (argmin's
/// cannot stop inside it), and then stops at the budget.
#[test]
fn nelder_mead_on_a_tiny_budget_evaluates_its_first_simplex_and_stops() {
    let dir = common::temp_dir("fit-tiny");
    let trial = synthetic_trial(&dir.join("trials"), "undulating", 0.1, &[]);
    let out = dir.join("out");
    fit(
        &[&trial],
        &[],
        &["--method", "nelder-mead", "--max-evals", "2"],
        &out,
    );
    let rows = std::fs::read_to_string(out.join("fit.csv")).unwrap();
    assert_eq!(
        rows.lines().filter(|l| l.contains(",nelder-mead,")).count(),
        3,
        "{rows}"
    );
}

/// `--average KEY=START:STOP:N` scores each candidate by the mean of its objectives over the
/// grid's points: the start point's objective averaged over two start angles of the crank is
/// the mean of the two objectives each angle gives alone.
#[test]
fn an_averaged_objective_is_the_mean_of_the_points_objectives() {
    let dir = common::temp_dir("fit-average");
    let trial = synthetic_trial(&dir.join("trials"), "undulating", 0.3, &[]);
    let start_objective = |extra: &[&str], name: &str| {
        let out = dir.join(name);
        let mut args = vec!["--method", "nelder-mead", "--max-evals", "2"];
        args.extend(extra);
        fit(&[&trial], &[], &args, &out);
        let rows = std::fs::read_to_string(out.join("fit.csv")).unwrap();
        let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
        let column = header.iter().position(|h| *h == "objective").unwrap();
        let first: Vec<&str> = rows.lines().nth(1).unwrap().split(',').collect();
        (
            first[column].parse::<f64>().unwrap(),
            json(&out.join("fit.json")),
        )
    };
    let (at_0, _) = start_objective(&["--set", "crank.start_deg=0"], "at-0");
    let (at_180, _) = start_objective(&["--set", "crank.start_deg=180"], "at-180");
    let (mean, report) = start_objective(&["--average", "crank.start_deg=0:180:2"], "mean");
    assert!(
        (at_0 - at_180).abs() > 1e-6 * at_0,
        "the two phases score alike ({at_0}, {at_180}): the test would not see an average"
    );
    let expected = 0.5 * (at_0 + at_180);
    assert!(
        (mean - expected).abs() <= 1e-9 * expected,
        "averaged {mean}, mean of the two {expected} ({at_0}, {at_180})"
    );
    assert_eq!(report["average"][0], "crank.start_deg=0:180:2");
    // At the best point, each point alone: their mean is the fit's objective.
    let at_points: Vec<f64> = report["at_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["objective"].as_f64().unwrap())
        .collect();
    let best = report["fit"]["objective"].as_f64().unwrap();
    assert_eq!(at_points.len(), 2);
    let mean_at_points = 0.5 * (at_points[0] + at_points[1]);
    assert!(
        (mean_at_points - best).abs() <= 1e-9 * best,
        "{at_points:?} against the fit's {best}"
    );
    let plots: Vec<String> = std::fs::read_dir(dir.join("mean"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        plots.iter().any(|f| f.starts_with("fit-undulating")),
        "{plots:?}"
    );
}

/// `--average` refuses a grid without its number of points, a fitted key, a key `--set`
/// fixes, and a key each trial's let-go sets; nothing is written.
#[test]
fn a_bad_average_exits_2_and_writes_nothing() {
    let dir = common::temp_dir("fit-average-bad");
    let trial = synthetic_trial(&dir.join("trials"), "undulating", 0.1, &[]);
    let trial = trial.display().to_string();
    let out = dir.join("out");
    let cases: [(&[&str], &str); 4] = [
        (
            &["--average", "crank.start_deg=0:270", "--scene-release"],
            "START:STOP:N",
        ),
        (
            &["--average", "aero.lift_scale=0.3:0.8:2", "--scene-release"],
            "also fitted",
        ),
        (
            &[
                "--average",
                "crank.start_deg=0:270:4",
                "--set",
                "crank.start_deg=90",
                "--scene-release",
            ],
            "--set",
        ),
        (&["--average", "flight.release_speed_m_s=1:2:2"], "let-go"),
    ];
    for (extra, culprit) in cases {
        let mut args = vec![
            "fit",
            SCENE,
            "--mocap",
            &trial,
            "--param",
            "aero.lift_scale=0.3:0.8",
        ];
        args.extend(extra);
        refused(args, culprit, &out);
    }
}

/// The flight scenes' fitted layer is what its own recorded command returns today, value for
/// value: a change to the physics that moves the fit leaves the layer stale, and the README's
/// "is reproduced by" false, until the layer is fitted again. (The named alternatives'
/// layers are kept as they were fitted, so that their tables stand, and say so.)
#[test]
fn the_flight_scenes_layer_is_what_its_recorded_fit_returns() {
    const LAYER: &str = "scenes/fits/regime-flight.toml";
    let text = std::fs::read_to_string(LAYER).unwrap();
    let command = text
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("# Fitted by brb fit: brb "))
        .expect("the layer's first line records its command");
    let out = common::temp_dir("layer");
    let mut args: Vec<String> = command.split_whitespace().map(String::from).collect();
    let at = args.iter().position(|a| a == "--out").expect("an --out");
    args[at + 1] = out.display().to_string();
    let o = brb(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let fitted = std::fs::read_to_string(out.join("fit.toml")).unwrap();
    let values = |t: &str| -> Vec<(String, f64)> {
        let v: toml::Table = t.parse().unwrap();
        v.iter()
            .flat_map(|(table, keys)| {
                keys.as_table()
                    .unwrap()
                    .iter()
                    .map(move |(k, x)| {
                        let x = x.as_float().or(x.as_integer().map(|i| i as f64));
                        (format!("{table}.{k}"), x.expect("a number"))
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (want, got) = (values(&text), values(&fitted));
    assert_eq!(
        want.iter().map(|(k, _)| k).collect::<Vec<_>>(),
        got.iter().map(|(k, _)| k).collect::<Vec<_>>(),
        "the keys"
    );
    for ((key, a), (_, b)) in want.iter().zip(&got) {
        assert!(
            (a - b).abs() <= 1e-9 * a.abs().max(1.0),
            "{key}: the layer holds {a}, the fit returns {b}: fit it again ({LAYER}, README)"
        );
    }
    // The objective it records, as well.
    let objective = |t: &str| -> f64 {
        let line = t.lines().nth(1).unwrap();
        line.strip_prefix("# objective ")
            .and_then(|r| r.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no objective in `{line}`"))
    };
    let (a, b) = (objective(&text), objective(&fitted));
    assert!(
        (a - b).abs() <= 1e-9 * a,
        "objective: {a} recorded, {b} now"
    );
    let _ = std::fs::remove_dir_all(&out);
}
