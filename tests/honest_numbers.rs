//! Output that states no number it did not measure: a stalled crank is reported as stalled
//! (not as a frequency read from its jitter) and exits 3; a gain on a baseline without lift
//! is absent, with the reason.

mod common;

use std::path::Path;
use std::process::Output;

/// `brb run SCENE --duration S --no-record --out DIR`, and `--json` if asked, with `sets`.
fn run(scene: &str, duration: &str, out: &Path, json: bool, sets: &[&str]) -> Output {
    let mut args = vec![scene, "--duration", duration, "--no-record"];
    if json {
        args.push("--json");
    }
    for s in sets {
        args.extend(["--set", s]);
    }
    common::brb_command()
        .arg("run")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The bench with its abdomen hinge a million times too stiff: the crank turns a fifth of a
/// turn in half a second. A hinge that stiff needs the fine step (at the robot file's 5e-4 s
/// the energy watch stops the run at 0.4 ms, the spring's energy running away).
#[test]
fn a_jammed_bench_is_reported_as_stalled() {
    let dir = common::temp_dir("stalled");
    let jammed = [
        "abdomen.hinge_k_mnm_per_rad=1e6",
        "sim.dt_s=5e-5",
        "sim.max_crank_step_deg=0.2",
    ];
    let o = run("scenes/bench-undulating.toml", "0.5", &dir, true, &jammed);
    assert_eq!(o.status.code(), Some(3), "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("stalled"),
        "{}",
        common::stderr(&o)
    );
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(m["stalled"], true);
    let stall = &m["stall"];
    let t = stall["t_s"].as_f64().unwrap();
    assert!((0.0..=0.5).contains(&t), "{stall}");
    assert!(stall["crank_deg"].as_f64().unwrap().is_finite(), "{stall}");
    assert!(stall["reason"]
        .as_str()
        .unwrap()
        .contains("fewer than 2 strokes"));
    // No frequency and no stroke read from the jitter.
    for key in [
        "flap_frequency_hz",
        "stroke_up_deg",
        "downstroke_s",
        "upstroke_s",
    ] {
        assert!(m[key].is_null(), "{key}: {}", m[key]);
    }
    // Its samples are still written.
    assert!(dir.join("bench-undulating.csv").exists());
    // The summary says so in words.
    let text = run("scenes/bench-undulating.toml", "0.5", &dir, false, &jammed);
    assert_eq!(text.status.code(), Some(3));
    let line = common::stdout(&text);
    assert!(line.contains("STALLED") && !line.contains(" Hz,"), "{line}");

    // The same bench, free to turn, is no stall.
    let ok = run("scenes/bench-undulating.toml", "0.5", &dir, true, &[]);
    assert!(ok.status.success(), "{}", common::stderr(&ok));
    let m: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    assert_eq!(m["stalled"], false);
    assert!(m["flap_frequency_hz"].as_f64().unwrap() > 5.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene whose baseline carries no lift: no gain, and the reason instead of `NaN %`.
#[test]
fn a_gain_on_no_lift_is_not_a_number() {
    let dir = common::temp_dir("zero-baseline");
    std::fs::create_dir_all(&dir).unwrap();
    let scenes = std::fs::canonicalize("scenes").unwrap();
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    write(
        "still.toml",
        format!(
            "include = \"{}\"\nname = \"still\"\n[aero]\nmodel = \"none\"\n",
            scenes.join("bench-none.toml").display()
        ),
    );
    let main = write(
        "main.toml",
        format!(
            "include = \"{}\"\nname = \"main\"\nbaseline = \"still.toml\"\n",
            scenes.join("bench-undulating.toml").display()
        ),
    );
    let out = dir.join("out");
    let main = main.to_str().unwrap();
    let o = run(main, "0.05", &out, false, &[]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = common::stdout(&o);
    assert!(
        text.contains("gain on baseline n/a") && !text.contains("NaN"),
        "{text}"
    );
    let o = run(main, "0.05", &out, true, &[]);
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(m.get("lift_gain_pct").is_none(), "{m}");
    assert!(m["lift_gain_unavailable"]
        .as_str()
        .unwrap()
        .contains("still.toml"));
    let _ = std::fs::remove_dir_all(&dir);
}
