//! The command line as a script meets it: a reader that stops early, and numbers out of range.

mod common;

use std::process::Stdio;

/// `brb run --json | head -1` and the like: a reader that has closed the pipe before `brb`
/// writes. The write fails with EPIPE; `brb` stops quietly with success, as ripgrep does, where
/// `println!` would panic with exit 101.
#[test]
fn a_closed_pipe_ends_brb_quietly() {
    for args in [
        vec!["check", "scenes/bench-fixed.toml"],
        vec![
            "run",
            "scenes/bench-fixed.toml",
            "--duration",
            "0.002",
            "--no-record",
            "--json",
        ],
        vec!["mocap", "assets/mocap/none.csv", "--json"],
    ] {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        // Closed before brb starts, so every write to stdout fails: no race with the child.
        drop(reader);
        let o = common::brb_command()
            .args(&args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .expect("brb runs");
        let stderr = common::stderr(&o);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(o.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}

/// A negative number reaches brb's own check, which names the flag and the range, instead of
/// clap's "unexpected argument '-1'".
#[test]
fn a_negative_number_is_refused_by_name() {
    for (args, expected) in [
        (
            vec!["run", "scenes/bench-fixed.toml", "--duration", "-1"],
            "--duration -1: must be a positive number of seconds",
        ),
        (
            vec!["tunnel", "scenes/flight-undulating.toml", "--speed", "-3"],
            "--speed -3: must be a speed of 0 m/s or more",
        ),
        // An extreme one as the scene's values show it, not as three hundred digits.
        (
            vec!["run", "scenes/bench-fixed.toml", "--duration=-1e-300"],
            "--duration -1e-300: must be a positive number of seconds",
        ),
        // The same with a space: clap's own test for a negative number refuses an exponent's
        // minus sign, and read it as the flag -1.
        (
            vec!["run", "scenes/bench-fixed.toml", "--duration", "-1e-300"],
            "--duration -1e-300: must be a positive number of seconds",
        ),
        // Past the scene's range: the error names the flag the value came from, and the
        // value as it was written.
        (
            vec!["run", "scenes/bench-fixed.toml", "--duration", "1e300"],
            "--duration: key `sim.duration_s`: must lie in (0, 3600] s, got 1e300",
        ),
        (
            vec![
                "tunnel",
                "scenes/flight-undulating.toml",
                "--speed",
                "3",
                "--settle",
                "-0.5",
            ],
            "--settle -0.5: must be a share of the duration in [0, 1)",
        ),
        (
            vec![
                "sweep",
                "scenes/bench-fixed.toml",
                "--vary",
                "abdomen.m2_g=1:2:2",
                "--duration",
                "-2",
            ],
            "--duration -2: must be a positive number of seconds",
        ),
    ] {
        let o = common::brb(&args);
        let stderr = common::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

/// `brb run` of two scenes with one name would write the second's files over the first's:
/// refused, as `brb compare` refuses it, before anything runs.
#[test]
fn two_scenes_of_one_name_are_refused() {
    let out = common::temp_dir("cli-same-name");
    let _ = std::fs::remove_dir_all(&out);
    let o = common::brb([
        "run",
        "scenes/bench-fixed.toml",
        "scenes/bench-fixed.toml",
        "--duration",
        "0.002",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("are both named `bench-fixed`"), "{stderr}");
    assert!(!out.exists(), "wrote {}", out.display());
}

/// `--connect` to a viewer that is not there is refused at once, before anything is written,
/// where the recording's gRPC sink would have held the run's end for a minute retrying.
#[test]
fn a_viewer_that_is_not_there_is_refused_at_once() {
    // A port nothing listens on: bound, then released.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let out = common::temp_dir("cli-connect");
    let _ = std::fs::remove_dir_all(&out);
    let addr = format!("127.0.0.1:{port}");
    let o = common::brb([
        "run",
        "scenes/bench-fixed.toml",
        "--duration",
        "0.002",
        "--connect",
        &addr,
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("no viewer at {addr}")), "{stderr}");
    assert!(!out.exists(), "wrote {}", out.display());
}

/// The real-time factor is the time simulated over the wall time, the hand's throw before the
/// let-go included: the flight's clock (`sim_time_s`) starts at the let-go, and leaving the
/// throw out understated a flight second's speed by a fifth.
#[test]
fn the_real_time_factor_counts_the_throw() {
    let out = common::temp_dir("cli-rtf");
    for (scene, before_let_go) in [
        ("scenes/flight-undulating.toml", 0.2),
        ("scenes/bench-fixed.toml", 0.0),
    ] {
        let m = common::run_json(scene, "0.05", &[], &out, false);
        let f = |k: &str| m[k].as_f64().unwrap();
        let simulated = f("real_time_factor") * f("wall_s");
        let want = f("sim_time_s") + before_let_go;
        assert!(
            (simulated - want).abs() <= 1e-9 * want,
            "{scene}: {simulated} s simulated by the factor, {want} s run"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
