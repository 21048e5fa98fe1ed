//! `brb sweep` and `brb merge` through the binary: shards merged are the whole sweep byte for
//! byte, the bytes do not depend on `--jobs`, random trials follow their seed, a failed run is
//! a row, and bad input is exit 2 with nothing written. Runs are a few milliseconds of
//! simulated time: what is tested is the sweep, not the physics.

mod common;

use common::brb;
use std::path::{Path, PathBuf};

fn fresh(tag: &str) -> PathBuf {
    common::temp_dir(&format!("sweep-{tag}"))
}

/// Runs `brb sweep` with `args` into `out`; panics unless it succeeds.
fn sweep(out: &Path, args: &[&str]) -> String {
    let mut all = vec!["sweep", "--out", out.to_str().unwrap()];
    all.extend(args);
    let o = brb(&all);
    assert!(
        o.status.success(),
        "{all:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CSV's header and rows.
fn table(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

const BENCH: &str = "scenes/bench-fixed.toml";
/// A 3 x 2 grid of 5 ms runs.
const GRID: [&str; 6] = [
    "--vary",
    "abdomen.m2_g=0.5:3:3",
    "--vary",
    "thorax.k_mnm_per_rad=1:3:2",
    "--duration",
    "0.005",
];

#[test]
fn shards_merged_are_the_whole_sweep_and_jobs_do_not_change_a_byte() {
    let dir = fresh("shards");
    let (one, two) = (dir.join("jobs1"), dir.join("jobs2"));
    let mut args = vec![BENCH, "--jobs", "1"];
    args.extend(GRID);
    sweep(&one, &args);
    args[2] = "2";
    sweep(&two, &args);
    let whole = read(&one.join("sweep.csv"));
    assert_eq!(whole, read(&two.join("sweep.csv")), "--jobs 1 and 2 differ");

    // Four shards of six runs: two of two, two of one, each in its own folder.
    let mut shards = Vec::new();
    for k in 1..=4 {
        let out = dir.join(format!("shard{k}"));
        let spec = format!("{k}/4");
        let mut args = vec![BENCH, "--jobs", "1", "--shard", &spec];
        args.extend(GRID);
        sweep(&out, &args);
        let file = out.join(format!("sweep.{k}-of-4.csv"));
        let (_, rows) = table(&read(&file));
        let expected: Vec<usize> = (0..6).filter(|i| i % 4 == k - 1).collect();
        let got: Vec<usize> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
        assert_eq!(got, expected, "shard {k}/4 is round-robin");
        shards.push(file);
    }
    // Merged in any order of the inputs.
    shards.reverse();
    let merged = dir.join("merged.csv");
    let mut args = vec!["merge".to_string()];
    args.extend(shards.iter().map(|p| p.display().to_string()));
    args.extend(["--out".into(), merged.display().to_string()]);
    let o = brb(args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        read(&merged),
        whole,
        "merged shards differ from the whole sweep"
    );

    // The grid: the first axis slowest, both ends included; each run is its own point.
    let (header, rows) = table(&whole);
    assert_eq!(rows.len(), 6);
    let (m, k) = (
        column(&header, "abdomen.m2_g"),
        column(&header, "thorax.k_mnm_per_rad"),
    );
    let points: Vec<(&str, &str)> = rows.iter().map(|r| (&*r[m], &*r[k])).collect();
    assert_eq!(
        points,
        [
            ("0.5", "1"),
            ("0.5", "3"),
            ("1.75", "1"),
            ("1.75", "3"),
            ("3", "1"),
            ("3", "3")
        ]
    );
    assert!(!header
        .iter()
        .any(|h| h == "wall_s" || h == "real_time_factor"));
    // The varied values reach the model: a run of the binary with the same overrides gives the
    // same metrics as the sweep's row.
    let o = brb([
        "run",
        BENCH,
        "--duration",
        "0.005",
        "--set",
        "abdomen.m2_g=1.75",
        "--set",
        "thorax.k_mnm_per_rad=3",
        "--json",
        "--out",
        dir.join("single").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json = String::from_utf8(o.stdout).unwrap();
    for name in [
        "flap_frequency_hz",
        "mean_lift_n",
        "turns_used",
        "loop_drift_max_m",
    ] {
        let cell: f64 = rows[3][column(&header, name)].parse().unwrap();
        // The number's text, read by Rust's exact parser (serde_json's may be an ulp off).
        let at = json.find(&format!("\"{name}\":")).unwrap() + name.len() + 3;
        let end = at + json[at..].find([',', '}']).unwrap();
        assert_eq!(cell, json[at..end].parse::<f64>().unwrap(), "{name}");
        // And it is not the same in every row, or the check above would prove nothing.
        let other: f64 = rows[0][column(&header, name)].parse().unwrap();
        assert_ne!(cell, other, "{name} does not change over the grid");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn random_trials_follow_their_seed() {
    let dir = fresh("trials");
    let run = |name: &str, seed: &str| {
        let out = dir.join(name);
        sweep(
            &out,
            &[
                BENCH,
                "--vary",
                "abdomen.m2_g=0.5:3",
                "--vary",
                "band.turns_wound=40:80",
                "--trials",
                "4",
                "--seed",
                seed,
                "--duration",
                "0.002",
            ],
        );
        read(&out.join("sweep.csv"))
    };
    let (a, b, c) = (run("a", "7"), run("b", "7"), run("c", "8"));
    assert_eq!(a, b, "same seed, different sweeps");
    let values = |text: &str| -> Vec<(f64, f64)> {
        let (h, rows) = table(text);
        let (m, t) = (column(&h, "abdomen.m2_g"), column(&h, "band.turns_wound"));
        rows.iter()
            .map(|r| (r[m].parse().unwrap(), r[t].parse().unwrap()))
            .collect()
    };
    let (va, vc) = (values(&a), values(&c));
    assert_eq!(va.len(), 4);
    assert_ne!(va, vc, "seeds 7 and 8 drew the same points");
    for (m, t) in va.iter().chain(&vc) {
        assert!(
            (0.5..3.0).contains(m) && (40.0..80.0).contains(t),
            "{m} {t}"
        );
    }
    assert!(va.windows(2).all(|w| w[0] != w[1]), "{va:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_diverging_run_is_a_row_and_the_others_still_run() {
    let dir = fresh("diverge");
    let stdout = sweep(
        &dir,
        &[
            BENCH,
            "--vary",
            "thorax.k_mnm_per_rad=1:1e9:2",
            "--duration",
            "0.002",
        ],
    );
    assert!(stdout.contains("2 runs"), "{stdout}");
    let (h, rows) = table(&read(&dir.join("sweep.csv")));
    let (status, error, lift) = (
        column(&h, "status"),
        column(&h, "error"),
        column(&h, "mean_lift_n"),
    );
    assert_eq!(rows[0][status], "ok");
    assert!(rows[0][error].is_empty() && !rows[0][lift].is_empty());
    assert_eq!(rows[1][status], "failed");
    assert!(rows[1][error].contains("diverged at t ="), "{:?}", rows[1]);
    assert!(rows[1][lift].is_empty(), "a failed run has no metrics");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The issue's command, at a very short duration: six rows, with the flight's columns.
#[test]
fn the_issues_flight_sweep_has_six_rows() {
    let dir = fresh("flight");
    sweep(
        &dir,
        &[
            "scenes/flight-undulating.toml",
            "--vary",
            "abdomen.m2_g=0.5:3:6",
            "--duration",
            "0.002",
        ],
    );
    let (h, rows) = table(&read(&dir.join("sweep.csv")));
    let m = column(&h, "abdomen.m2_g");
    let values: Vec<&str> = rows.iter().map(|r| &*r[m]).collect();
    assert_eq!(values, ["0.5", "1", "1.5", "2", "2.5", "3"]);
    let status = column(&h, "status");
    assert!(rows.iter().all(|r| r[status] == "ok"), "{rows:?}");
    let airborne = column(&h, "airborne_s");
    assert!(rows
        .iter()
        .all(|r| r[airborne].parse::<f64>().unwrap() > 0.0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_sweeps_exit_2_naming_the_problem_and_write_nothing() {
    let cases: &[(&[&str], &str)] = &[
        (&["--vary", "abdomen.m2_g"], "expected KEY=START:STOP:N"),
        (&["--vary", "=1:2:3"], "no key"),
        (&["--vary", "abdomen.m2_g=1:2:3:4"], "expected START:STOP:N"),
        (&["--vary", "abdomen.m2_g=0.5:3"], "number of points"),
        (&["--vary", "abdomen.m2_g=0.5:3:0"], "N `0`"),
        (&["--vary", "abdomen.m2_g=0.5:3:2.5"], "N `2.5`"),
        (&["--vary", "abdomen.m2_g=heavy:3:2"], "START `heavy`"),
        (&["--vary", "abdomen.m2_g=0.5:inf:2"], "STOP `inf`"),
        (&["--vary", "abdomen.m2x_g=0.5:3:2"], "abdomen.m2x_g"),
        (&["--vary", "abdomen.config=1:2:2"], "abdomen.config"),
        // Only the last point is bad: it is found before anything runs.
        (&["--vary", "abdomen.m2_g=3:-1:3"], "must be positive"),
        (
            &[
                "--vary",
                "abdomen.m2_g=1:2:2",
                "--vary",
                "abdomen.m2_g=1:3:2",
            ],
            "varied twice",
        ),
        (
            &["--vary", "abdomen.m2_g=1:2:2", "--set", "abdomen.m2_g=1"],
            "also given by --set",
        ),
        (
            &[
                "--vary",
                "sim.duration_s=0.001:0.002:2",
                "--duration",
                "0.002",
            ],
            "also given by --duration",
        ),
        (
            &["--vary", "abdomen.m2_g=1:2:2", "--shard", "0/2"],
            "--shard 0/2",
        ),
        (&["--vary", "abdomen.m2_g=1:2:2", "--shard", "3/2"], "1..=N"),
        (&["--vary", "abdomen.m2_g=1:2:2", "--shard", "1/0"], "1..=N"),
        (
            &["--vary", "abdomen.m2_g=1:2:2", "--shard", "1-2"],
            "expected K/N",
        ),
        (
            &["--vary", "abdomen.m2_g=1:2:2", "--shard", "a/2"],
            "whole numbers",
        ),
        (&["--vary", "abdomen.m2_g=1:2:2", "--trials", "3"], "drawn"),
        (
            &["--vary", "abdomen.m2_g=1:2", "--trials", "0"],
            "--trials 0",
        ),
        // A plan that would exhaust memory before the first run, or overflow its count.
        (
            &["--vary", "abdomen.m2_g=1:2:100000000000"],
            "100000000000 points",
        ),
        (
            &[
                "--vary",
                "abdomen.m2_g=1:2:4294967296",
                "--vary",
                "abdomen.d3_mm=50:60:4294967296",
            ],
            "4294967296 x 4294967296",
        ),
        (
            &["--vary", "abdomen.m2_g=1:2", "--trials", "2000000"],
            "--trials 2000000",
        ),
        (&["--vary", "abdomen.m2_g=1:2:2", "--seed", "3"], "--seed"),
        (&["--vary", "abdomen.m2_g=1:2:2", "--jobs", "0"], "--jobs 0"),
    ];
    let dir = fresh("bad");
    for (args, expected) in cases {
        let out = dir.join("out");
        let mut all = vec!["sweep", BENCH, "--duration", "0.001", "--out"];
        all.push(out.to_str().unwrap());
        if args.contains(&"--duration") {
            all.drain(2..4);
        }
        all.extend(*args);
        let o = brb(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(expected),
            "{args:?}: `{expected}` not in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_merges_exit_2_naming_the_problem_and_write_nothing() {
    let dir = fresh("merge");
    let shard = |k: usize, vary: &str| {
        let out = dir.join(format!("s{k}-{}", vary.len()));
        let spec = format!("{k}/2");
        sweep(
            &out,
            &[
                BENCH,
                "--vary",
                vary,
                "--shard",
                &spec,
                "--duration",
                "0.001",
            ],
        );
        out.join(format!("sweep.{k}-of-2.csv"))
    };
    let (a1, a2) = (
        shard(1, "abdomen.m2_g=1:2:3"),
        shard(2, "abdomen.m2_g=1:2:3"),
    );
    let other = shard(2, "band.turns_wound=60:80:3");
    let not_sweep = dir.join("plain.csv");
    std::fs::write(&not_sweep, "t_s,x\n0,1\n").unwrap();
    let p = |p: &PathBuf| p.display().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![p(&a1)], "runs are missing (runs 1)"),
        (vec![p(&a1), p(&a1), p(&a2)], "is also in"),
        (vec![p(&a1), p(&other)], "columns differ"),
        (vec![p(&not_sweep)], "not a sweep CSV"),
        (vec![p(&dir.join("nothing.csv"))], "cannot read"),
    ];
    let out = dir.join("merged.csv");
    for (inputs, expected) in cases {
        let mut args = vec!["merge".to_string()];
        args.extend(inputs.iter().cloned());
        args.extend(["--out".into(), p(&out)]);
        let o = brb(args.iter().map(String::as_str).collect::<Vec<_>>());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{inputs:?}: {stderr}");
        assert!(
            stderr.contains(expected),
            "{inputs:?}: `{expected}` not in {stderr}"
        );
        assert!(!out.exists(), "{inputs:?} wrote {}", out.display());
    }
    // An output that is one of the shards, spelt another way, is refused and the shard kept.
    let before = std::fs::read(&a2).unwrap();
    let onto = a2.parent().unwrap().join(".").join(a2.file_name().unwrap());
    let o = brb(["merge", &p(&a1), &p(&a2), "--out", &p(&onto)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is one of the shards"), "{stderr}");
    assert_eq!(std::fs::read(&a2).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep killed with SIGKILL part-way, then `--resume`d, writes the same `sweep.csv` bytes
/// as the sweep run through, running only what its journal lacked; the same for a shard. A
/// journal of another sweep is refused.
/// Sixteen runs of 40 ms each, one at a time: long enough to be killed in the middle.
const KILLABLE: [&str; 6] = [
    "--vary",
    "abdomen.m2_g=0.5:3:16",
    "--duration",
    "0.04",
    "--jobs",
    "1",
];

/// Starts `brb sweep --out OUT ARGS`, kills it with SIGKILL once its journal holds `runs`
/// runs, and checks that it had not finished.
fn kill_after_runs(out: &Path, args: &[&str], journal: &Path, runs: usize) {
    let mut child = common::brb_command()
        .args(["sweep", "--out", out.to_str().unwrap()])
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    // A header line, then one line a run.
    loop {
        let lines = std::fs::read_to_string(journal).map_or(0, |t| t.lines().count());
        if lines > runs || t0.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(
        !status.success(),
        "{args:?}: the sweep ended before it was killed"
    );
}

/// A scene edited between the kill and the resume (here its include, the robot file) is
/// another sweep: resumed, its table would hold rows of two different robots.
#[test]
fn a_resume_after_the_scene_changed_is_refused() {
    let dir = fresh("edited");
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    for f in ["brb.toml", "bench-fixed.toml"] {
        std::fs::copy(Path::new("scenes").join(f), scenes.join(f)).unwrap();
    }
    let scene = scenes.join("bench-fixed.toml");
    let mut args = vec![scene.to_str().unwrap()];
    args.extend(KILLABLE);
    let out = dir.join("out");
    let journal = out.join("sweep.journal");
    kill_after_runs(&out, &args, &journal, 1);
    let robot = scenes.join("brb.toml");
    let text = read(&robot);
    assert!(text.contains("d5_mm = 80.0"));
    std::fs::write(&robot, text.replace("d5_mm = 80.0", "d5_mm = 81.0")).unwrap();
    let mut resume = vec!["sweep", "--out", out.to_str().unwrap()];
    resume.extend(&args);
    resume.push("--resume");
    let o = brb(&resume);
    let stderr = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("belongs to another sweep"), "{stderr}");
    assert!(!out.join("sweep.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_sweep_resumes_to_the_same_bytes() {
    let args = KILLABLE;
    for shard in [None, Some("2/3")] {
        let tag = shard.map_or("whole".to_string(), |s| s.replace('/', "of"));
        let mut args = args.to_vec();
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let stem = shard.map_or("sweep".to_string(), |s| {
            let (k, n) = s.split_once('/').unwrap();
            format!("sweep.{k}-of-{n}")
        });
        let through = fresh(&format!("through-{tag}"));
        let mut all = vec![BENCH];
        all.extend(&args);
        sweep(&through, &all);

        let killed = fresh(&format!("killed-{tag}"));
        let journal = killed.join(format!("{stem}.journal"));
        let mut sweep_args = vec![BENCH];
        sweep_args.extend(&args);
        kill_after_runs(&killed, &sweep_args, &journal, 3);
        assert!(!killed.join(format!("{stem}.csv")).exists(), "{tag}");
        let kept = read(&journal).lines().count() - 1;
        assert!(kept >= 3, "{tag}: {kept} runs journaled");

        all.push("--resume");
        let said = sweep(&killed, &all);
        assert!(
            said.contains(&format!("resumed {kept} of")),
            "{tag}: {said}"
        );
        assert_eq!(
            read(&killed.join(format!("{stem}.csv"))),
            read(&through.join(format!("{stem}.csv"))),
            "{tag}"
        );
        assert!(!journal.exists(), "{tag}: the journal outlives the CSV");

        // A journal of another sweep is not resumed.
        std::fs::write(&journal, "\"another sweep\"\n").unwrap();
        let mut other = vec!["sweep", "--out", killed.to_str().unwrap()];
        other.extend(&all);
        let o = brb(&other);
        assert_eq!(o.status.code(), Some(2), "{tag}");
        assert!(
            common::stderr(&o).contains("another sweep"),
            "{}",
            common::stderr(&o)
        );
    }
}
