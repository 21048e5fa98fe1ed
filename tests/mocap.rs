//! Motion-capture trials: the reader's time-stamp repair, release and end detection and
//! metric extraction on synthetic trials with known answers, the attitude correction, the
//! three real trials, and refusal of bad files.

mod common;

use brb::analysis::mocap::{slots, Correction, Trial, TrialEnd, QUAT_AVG, SLOT_S};
use brb::rapier::prelude::{Rotation, Vector};
use brb::{analysis::flight::Trajectory, model::frames::rpy};
use common::brb;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

const TRIALS: &str = "assets/mocap";

/// One synthetic frame: capture time, position, pitch (rad, negative = nose up).
struct True {
    pos: [f64; 3],
    pitch: f64,
}

/// A still hold of 1 s at 1.903 m, then from release (t = 1 s) a straight flight at 2.5 m/s
/// forward sinking 0.5 m/s with pitch `pitch(t since release)`, until the floor, then 0.3 s
/// on the floor.
fn synthetic(pitch: impl Fn(f64) -> f64) -> Vec<True> {
    let (release, v, sink, z0) = (1.0, 2.5, 0.5, 1.903);
    let land = release + (z0 + 0.05) / sink;
    (0..((land + 0.3) / SLOT_S) as usize)
        .map(|i| {
            let t = i as f64 * SLOT_S;
            let s = (t - release).max(0.0);
            let pos = [-4.0 + v * s, 0.1, (z0 - sink * s).max(-0.05)];
            True {
                pos,
                pitch: pitch(s),
            }
        })
        .collect()
}

/// The raw attitude that reads `pitch` after the left correction: quat_avg then the pitch.
fn raw(pitch: f64) -> Rotation {
    let [w, x, y, z] = QUAT_AVG;
    Rotation::from_xyzw(x, y, z, w) * Rotation::from_axis_angle(Vector::Y, pitch)
}

/// Receive-side stamps: a fixed offset, +-1.5 ms of jitter, and every 53 frames a burst:
/// two frames held back and delivered with the third, as the README describes.
fn stamps(n: usize) -> Vec<f64> {
    let mut s: Vec<f64> = (0..n)
        .map(|i| 1.74e9 + i as f64 * SLOT_S + 1.5e-3 * (i as f64 * 2.3).sin())
        .collect();
    for b in (20..n.saturating_sub(3)).step_by(53) {
        s[b] = s[b + 2] - 1.2e-3;
        s[b + 1] = s[b + 2] - 0.6e-3;
    }
    s
}

/// Writes frames in the motion-capture CSV format (roll, pitch, yaw columns as the file
/// has them, uncorrected).
fn write_csv(name: &str, frames: &[(f64, [f64; 3], Rotation)]) -> PathBuf {
    let dir = common::temp_dir("mocap-test");
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = String::from("time,x,y,z,qx,qy,qz,qw,roll,pitch,yaw\n");
    for (t, p, q) in frames {
        let a = rpy(*q);
        text.push_str(&format!(
            "{t},{},{},{},{},{},{},{},{},{},{}\n",
            p[0], p[1], p[2], q.x, q.y, q.z, q.w, a[0], a[1], a[2]
        ));
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn read_synthetic(name: &str, truth: &[True], drop: &[usize]) -> Trial {
    let st = stamps(truth.len());
    let frames: Vec<(f64, [f64; 3], Rotation)> = truth
        .iter()
        .enumerate()
        .filter(|(i, _)| !drop.contains(i))
        .map(|(i, f)| (st[i], f.pos, raw(f.pitch)))
        .collect();
    Trial::read(&write_csv(name, &frames), Correction::Left).unwrap()
}

#[test]
fn burst_stamps_go_back_on_the_grid_and_dropouts_stay_gaps() {
    let n = 400;
    let st = stamps(n);
    assert!(
        st.windows(2).any(|w| w[1] - w[0] < 2e-3),
        "the stamps have bursts"
    );
    let k = slots(&st);
    assert_eq!(k, (0..n as i64).collect::<Vec<_>>());
    // Three frames lost before slot 100, with no burst after them: a real dropout.
    let kept: Vec<f64> = st
        .iter()
        .enumerate()
        .filter(|(i, _)| !(97..100).contains(i))
        .map(|(_, t)| *t)
        .collect();
    let k = slots(&kept);
    let expect: Vec<i64> = (0..n as i64).filter(|i| !(97..100).contains(i)).collect();
    assert_eq!(k, expect);
}

/// Known forward speed, sink rate, pitch mean, oscillation amplitude and frequency.
#[test]
fn metrics_of_a_synthetic_trial() {
    let (mean, amp, f) = (-20f64.to_radians(), 4f64.to_radians(), 7.0);
    let truth = synthetic(|s| mean + amp * (TAU * f * s).sin());
    // Two frames dropped in flight (bridged), at 2.0 s.
    let trial = read_synthetic("glide.csv", &truth, &[200, 201]);
    let i = &trial.info;
    println!("{i:?}");
    assert!((i.release_s - 1.0).abs() < 1e-9, "release {}", i.release_s);
    assert_eq!(i.end, TrialEnd::Floor);
    // The last frame above the contact height: z = 1.903 - 0.5 s >= 0.05.
    let last_above = (1.853 / 0.5 / SLOT_S).floor() * SLOT_S + 1.0;
    assert!((i.end_s - last_above).abs() < 1e-9, "end {}", i.end_s);
    assert_eq!((i.missing_frames, i.bridged_in_flight), (2, 2));
    assert!(i.frames_moved_back >= 2 * (truth.len() / 53 - 1));
    let m = trial.metrics();
    println!("{m:?}");
    let airborne = last_above - 1.0;
    assert!((m.airborne_s - airborne).abs() < 1e-9);
    assert!((m.forward_distance_m - 2.5 * airborne).abs() < 1e-9);
    assert!((m.mean_forward_speed_mps - 2.5).abs() < 1e-9);
    assert!((m.sink_rate_mps - 0.5).abs() < 1e-9);
    assert!(
        (m.pitch_mean_deg + 20.0).abs() < 0.05,
        "{}",
        m.pitch_mean_deg
    );
    // The band-pass's gain at 7 Hz (2nd-order sections, each run twice) on a 4 deg sine.
    let gain = (1.0 / (1.0 + (4.0f64 / f).powi(4))) * (1.0 / (1.0 + (f / 20.0).powi(4)));
    let rms = gain * 4.0 / 2f64.sqrt();
    assert!(
        (m.pitch_osc_rms_deg / rms - 1.0).abs() < 0.05,
        "{}",
        m.pitch_osc_rms_deg
    );
    for got in [m.flap_frequency_early_hz, m.flap_frequency_late_hz] {
        assert!((got - f).abs() < 0.1, "{got} Hz");
    }
    // The velocity (filtered finite differences) in mid-flight.
    let traj = trial.trajectory();
    let mid = traj.t.len() / 2;
    assert!((traj.vel[mid][0] - 2.5).abs() < 0.02 && (traj.vel[mid][2] + 0.5).abs() < 0.02);
}

/// A nose-down swing of 12 deg (a half sine over 0.3 s) from a nose-up release; a roll
/// glitch of 180 deg in one frame is dropped and does not touch pitch.
#[test]
fn nose_down_swing_and_a_glitch() {
    let (p0, swing) = (-15f64.to_radians(), 12f64.to_radians());
    let truth = synthetic(|s| {
        p0 + if s < 0.3 {
            swing * (PI * s / 0.3).sin()
        } else {
            0.0
        }
    });
    let st = stamps(truth.len());
    let frames: Vec<(f64, [f64; 3], Rotation)> = truth
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let q = raw(f.pitch);
            let q = if i == 250 {
                q * Rotation::from_axis_angle(Vector::X, PI)
            } else {
                q
            };
            (st[i], f.pos, q)
        })
        .collect();
    let trial = Trial::read(&write_csv("swing.csv", &frames), Correction::Left).unwrap();
    assert_eq!(trial.info.glitch_frames, 1);
    let m = trial.metrics();
    assert!(
        (m.nose_down_swing_deg - 12.0).abs() < 0.05,
        "{}",
        m.nose_down_swing_deg
    );
    let traj = trial.trajectory();
    let worst = traj
        .rpy
        .iter()
        .zip(traj.t.iter())
        .map(|(r, _)| r[0].abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "roll {worst} rad survives the glitch");
}

/// A chirp from 8 to 6 Hz over the flight: the sliding-window curve follows it.
#[test]
fn flap_frequency_curve_follows_a_chirp() {
    let (f0, f1, span) = (8.0, 6.0, 3.0);
    let phase = |s: f64| TAU * (f0 * s + 0.5 * (f1 - f0) / span * s * s);
    let t: Vec<f64> = (0..=300).map(|i| i as f64 * SLOT_S).collect();
    let traj = Trajectory {
        t: t.clone(),
        pos: t.iter().map(|t| [2.5 * t, 0.0, 1.9 - 0.5 * t]).collect(),
        vel: vec![[0.0; 3]; t.len()],
        rpy: t
            .iter()
            .map(|&s| [0.0, (-20.0 + 3.0 * phase(s).sin()).to_radians(), 0.0])
            .collect(),
    };
    let curve = traj.flap_frequency_curve(0.5, 0.1);
    assert_eq!(curve.len(), 26);
    for (tc, f) in &curve {
        let expect = f0 + (f1 - f0) * tc / span;
        assert!(
            (f / expect - 1.0).abs() < 0.04,
            "{f} Hz at {tc} s, expected {expect}"
        );
    }
}

#[test]
fn left_correction_zeroes_the_reference_attitude() {
    let [w, x, y, z] = QUAT_AVG;
    let reference = Rotation::from_xyzw(x, y, z, w);
    let raw = rpy(reference);
    assert!(
        raw[0].to_degrees() < -8.0,
        "the reference is rolled: {raw:?}"
    );
    for c in [Correction::Left, Correction::Right] {
        let a = rpy(c.apply(QUAT_AVG, reference));
        assert!(a.iter().all(|v| v.abs() < 1e-12), "{c:?}: {a:?}");
    }
    assert_eq!(rpy(Correction::None.apply(QUAT_AVG, reference)), raw);
    // The two conventions part when the BRB turns: the reference attitude yawed by 90 deg.
    // Right removes a body-side offset and reads a pure 90 deg yaw; left does not.
    let turned = Rotation::from_axis_angle(Vector::Z, PI / 2.0) * reference;
    let right = rpy(Correction::Right.apply(QUAT_AVG, turned));
    assert!(right[0].abs() < 1e-12 && right[1].abs() < 1e-12);
    assert!((right[2] - PI / 2.0).abs() < 1e-12);
    let left = rpy(Correction::Left.apply(QUAT_AVG, turned));
    assert!(
        left[0].abs().max(left[1].abs()).to_degrees() > 5.0,
        "{left:?}"
    );
}

fn trial(name: &str, c: Correction) -> Trial {
    Trial::read(&Path::new(TRIALS).join(name), c).unwrap_or_else(|e| panic!("{e}"))
}

/// Release and end against the README's times (3.56/7.22, 2.64/5.36, 3.78/5.44 s), within
/// 0.05 s; the grid against its table of slots and missing frames.
#[test]
fn real_trials_release_and_end_where_the_readme_says() {
    for (name, release, end, how, slots, missing) in [
        ("undulating.csv", 3.56, 7.22, TrialEnd::Floor, 1031, 40),
        ("fixed.csv", 2.64, 5.36, TrialEnd::Floor, 691, 0),
        ("none.csv", 3.78, 5.44, TrialEnd::TrackingLost, 545, 0),
    ] {
        let i = trial(name, Correction::Left).info;
        println!("{name}: {i:?}");
        assert!(
            (i.release_s - release).abs() <= 0.05,
            "{name}: release {}",
            i.release_s
        );
        assert!((i.end_s - end).abs() <= 0.05, "{name}: end {}", i.end_s);
        assert_eq!(i.end, how, "{name}");
        assert_eq!((i.slots, i.missing_frames), (slots, missing), "{name}");
    }
}

/// Section IV: distances about 10, 8, 5 m and airborne about 4, 3, 1 s; the no-abdomen BRB
/// noses down. What the data say (left correction): forward (x) distances 9.39, 7.72,
/// 4.32 m, within 15 % of the paper's; airborne 3.64, 2.71 s, within 0.5 s of 4 and 3 s,
/// but 1.64 s without the abdomen, which leaves the tracked volume still 0.22 m up: the
/// paper's "about 1 s" is short of it. The flapping frequency falls over the flight.
#[test]
fn real_trials_fly_as_the_paper_reports() {
    let m: Vec<_> = ["undulating.csv", "fixed.csv", "none.csv"]
        .iter()
        .map(|n| trial(n, Correction::Left).metrics())
        .collect();
    for (m, (dist, time)) in m.iter().zip([(10.0, 4.0), (8.0, 3.0), (5.0, 1.0)]) {
        println!("{m:?}");
        assert!((m.forward_distance_m / dist - 1.0).abs() < 0.15, "{m:?}");
        if time > 1.0 {
            assert!((m.airborne_s - time).abs() < 0.5, "{m:?}");
        } else {
            assert!(m.airborne_s > 1.0 && m.airborne_s < 2.0, "{m:?}");
        }
    }
    assert!(m[0].forward_distance_m > m[1].forward_distance_m);
    assert!(m[1].forward_distance_m > m[2].forward_distance_m);
    assert!(m[0].airborne_s > m[1].airborne_s && m[1].airborne_s > m[2].airborne_s);
    // Nose up in flight with an abdomen (-15 to -25 deg); without it the mean is near level
    // and the release swing nose-down is the largest.
    assert!(m[0].pitch_mean_deg < -15.0 && m[1].pitch_mean_deg < -15.0);
    assert!(m[2].pitch_mean_deg > -10.0);
    assert!(m[2].nose_down_swing_deg > m[0].nose_down_swing_deg + 15.0);
    assert!(m[2].nose_down_swing_deg > m[1].nose_down_swing_deg);
    for m in &m[..2] {
        assert!((6.5..8.5).contains(&m.flap_frequency_early_hz), "{m:?}");
        assert!(
            m.flap_frequency_late_hz < m.flap_frequency_early_hz - 0.5,
            "{m:?}"
        );
    }
    // none.csv's peak nose-down attitude after release: about +20 deg (README), at 0.55 s.
    let none = trial("none.csv", Correction::Left).trajectory();
    let peak = none
        .rpy
        .iter()
        .zip(&none.t)
        .filter(|(_, t)| **t < 1.0)
        .map(|(r, _)| r[1].to_degrees())
        .fold(f64::MIN, f64::max);
    assert!((15.0..30.0).contains(&peak), "peak {peak} deg");
}

/// The session's fourteen other recordings (`assets/mocap/session/`, configurations not
/// labelled in the source; docs/validation.md, "The session's other flights"): each reads,
/// releases, and ends on the floor or where tracking was lost as the table there says; every
/// one holds a nose-up attitude, as the two labelled abdomen trials do, sinks slower than
/// 0.7 m/s and beats at 6.9-8.1 Hz early in its flight. Those are the bounds docs/validation.md
/// sets the flight scenes against.
#[test]
fn the_sessions_other_flights_fly_nose_up_and_sink_slowly() {
    let files = brb::analysis::mocap::trial_files(&[Path::new(TRIALS).join("session")]).unwrap();
    assert_eq!(files.len(), 14);
    let landed = ["18-26-05", "18-39-57", "18-52-29"];
    for f in &files {
        let t = Trial::read(f, Correction::Left).unwrap_or_else(|e| panic!("{e}"));
        let (name, m) = (f.display(), t.metrics());
        println!("{name}: {m:?}");
        let floor = landed.iter().any(|l| name.to_string().contains(l));
        let how = if floor {
            TrialEnd::Floor
        } else {
            TrialEnd::TrackingLost
        };
        assert_eq!(t.info.end, how, "{name}");
        assert!(m.airborne_s > 1.5, "{name}: {m:?}");
        assert!(m.pitch_mean_deg < -12.0, "{name}: {m:?}");
        assert!(
            m.sink_rate_mps > 0.1 && m.sink_rate_mps < 0.7,
            "{name}: {m:?}"
        );
        assert!(
            (6.9..8.15).contains(&m.flap_frequency_early_hz),
            "{name}: {m:?}"
        );
    }
}

/// One recording of the session (18:19:34) has its rigid body fitted upside down for the
/// whole flight (roll near 180 deg). A fit turned half a turn about the body's x axis leaves
/// that axis, so the pitch and every metric, as they were: the undulating trial so turned
/// reads the same metrics.
#[test]
fn a_fit_upside_down_about_the_body_axis_reads_the_same_flight() {
    let text = std::fs::read_to_string(Path::new(TRIALS).join("undulating.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let col = |name: &str| header.split(',').position(|c| c == name).unwrap();
    let q = [col("qx"), col("qy"), col("qz"), col("qw")];
    let mut turned = format!("{header}\n");
    for line in lines {
        let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
        let v = q.map(|i| f[i].parse::<f64>().unwrap());
        let r =
            Rotation::from_xyzw(v[0], v[1], v[2], v[3]) * Rotation::from_axis_angle(Vector::X, PI);
        for (i, c) in q.iter().zip([r.x, r.y, r.z, r.w]) {
            f[*i] = c.to_string();
        }
        turned.push_str(&f.join(","));
        turned.push('\n');
    }
    let dir = common::temp_dir("mocap-upside-down");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        Path::new(TRIALS).join("quat_avg.csv"),
        dir.join("quat_avg.csv"),
    )
    .unwrap();
    std::fs::write(dir.join("turned.csv"), turned).unwrap();
    let turned = Trial::read(&dir.join("turned.csv"), Correction::Left).unwrap();
    let upright = trial("undulating.csv", Correction::Left);
    assert_eq!(turned.info.glitch_frames, upright.info.glitch_frames);
    for ((name, a), (_, b)) in turned
        .metrics()
        .fields()
        .iter()
        .zip(upright.metrics().fields())
    {
        assert!((a - b).abs() < 1e-9, "{name}: {a} upside down, {b} upright");
    }
}

/// The correction changes attitude only, and pitch by about the reference's 2 deg.
#[test]
fn corrections_move_pitch_only() {
    let left = trial("undulating.csv", Correction::Left).metrics();
    let right = trial("undulating.csv", Correction::Right).metrics();
    let none = trial("undulating.csv", Correction::None).metrics();
    assert_eq!(left.forward_distance_m, right.forward_distance_m);
    assert_eq!(left.airborne_s, none.airborne_s);
    let d = left.pitch_mean_deg - none.pitch_mean_deg;
    assert!((d + 1.4).abs() < 1.0, "left - none = {d} deg");
    assert!((left.pitch_mean_deg - right.pitch_mean_deg).abs() > 1.0);
}

#[test]
fn bad_trial_files_are_refused_with_exit_2() {
    let good = std::fs::read_to_string(Path::new(TRIALS).join("fixed.csv")).unwrap();
    let mut lines: Vec<String> = good.lines().take(50).map(String::from).collect();
    let header = lines[0].clone();
    let dir = common::temp_dir("mocap-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let mut cases = vec![
        (write("empty.csv", String::new()), "empty file".to_string()),
        (
            write("header-only.csv", format!("{header}\n")),
            "no data rows".into(),
        ),
        (
            write(
                "no-qw.csv",
                lines
                    .iter()
                    .map(|l| l.rsplitn(5, ',').nth(4).unwrap().to_string() + "\n")
                    .collect(),
            ),
            "no column `qw`".into(),
        ),
    ];
    let bad_cell = |name: &str, value: &str, reason: &str| {
        let mut l = lines.clone();
        let mut cells: Vec<&str> = l[7].split(',').collect();
        cells[3] = value;
        l[7] = cells.join(",");
        (write(name, l.join("\n")), format!(":8: {reason}"))
    };
    cases.push(bad_cell(
        "text.csv",
        "high",
        "`z` = \"high\" is not a number",
    ));
    cases.push(bad_cell("nan.csv", "NaN", "`z` is not finite"));
    cases.push(bad_cell("inf.csv", "inf", "`z` is not finite"));
    lines[20].push_str(",1");
    cases.push((
        write("extra.csv", lines.join("\n")),
        ":21: 12 fields".into(),
    ));
    for (path, reason) in cases {
        let out = brb(["mocap", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        println!("{err}");
        assert_eq!(out.status.code(), Some(2), "{}: {err}", path.display());
        assert!(
            err.contains(path.to_str().unwrap()) && err.contains(&reason),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    // validate reads the trial before it runs anything: nothing is written.
    let out_dir = dir.join("out");
    let out = brb([
        "validate",
        "scenes/flight-none.toml",
        "--mocap",
        dir.join("nan.csv").to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!out_dir.exists());
    // A still BRB has no release.
    let still: String = good.lines().take(40).collect::<Vec<_>>().join("\n");
    let out = brb(["mocap", write("still.csv", still).to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no release"));
}

/// `brb validate scenes/flight-none.toml --mocap assets/mocap/none.csv ARGS` into a fresh
/// folder named after `tag`: the folder and the output.
fn validate_none(tag: &str, args: &[&str]) -> (PathBuf, std::process::Output) {
    let dir = common::temp_dir(tag);
    let _ = std::fs::remove_dir_all(&dir);
    let mut all = vec![
        "validate",
        "scenes/flight-none.toml",
        "--mocap",
        "assets/mocap/none.csv",
        "--out",
        dir.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let out = brb(all);
    (dir, out)
}

/// `brb validate` end to end on a short run: the files, and the trial's column is the
/// trial's metrics.
#[test]
fn validate_writes_the_table_and_the_plots() {
    let (dir, out) = validate_none("validate", &["--correction", "right", "--duration", "0.05"]);
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success());
    assert!(text.contains("pitch_mean_deg") && text.contains("diff %"));
    for suffix in [
        ".csv",
        ".json",
        "-position.png",
        "-velocity.png",
        "-attitude.png",
        "-trajectory.png",
        "-flap-frequency.png",
        "-pitch-oscillation.png",
        ".rrd",
    ] {
        assert!(
            dir.join(format!("validate-flight-none{suffix}")).exists(),
            "{suffix}"
        );
    }
    assert!(dir.join("flight-none.csv").exists());
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("validate-flight-none.json")).unwrap(),
    )
    .unwrap();
    // Released as the trial let go: the trial's column is its flight from then on.
    let flight = trial("none.csv", Correction::Right).trajectory();
    let let_go = brb::analysis::mocap::let_go(&flight).unwrap();
    assert_eq!(json["release"]["from"], "trial");
    let expect = flight.from(let_go.t_s).metrics();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), expect.fields().len());
    for (row, (name, value)) in rows.iter().zip(expect.fields()) {
        assert_eq!(row["metric"], name);
        // Exact: serde_json reads back the double written (`float_roundtrip`,
        // tests/determinism.rs).
        let got = row["trial"].as_f64().unwrap();
        assert_eq!(got, value, "{name}");
    }
    assert_eq!(json["trial"]["correction"], "right");
    // The air loads along the trial: the trial's own, window by window from let-go, and the
    // clamped model's at each window's speed and angle of attack. A glider's lift is near
    // its weight (the scene's); the model's runs are the tunnel's points.
    let loads = json["loads"].as_array().unwrap();
    assert_eq!(loads.len(), 2, "{loads:?}");
    let m =
        brb::commands::runner::load_model(Path::new("scenes/flight-none.toml"), &[], None).unwrap();
    let weight =
        brb::sim::probe::mass(&brb::sim::Simulation::new(&m).unwrap().world) * m.sim.gravity;
    for (k, row) in loads.iter().enumerate() {
        let (trial, model) = (&row["trial"], &row["model"]);
        let from = trial["from_s"].as_f64().unwrap();
        assert!((from - (0.2 + 0.5 * k as f64)).abs() < 1e-9, "{from}");
        let lift = trial["lift_n"].as_f64().unwrap();
        assert!(lift > 0.5 * weight && lift < 1.5 * weight, "{lift} N");
        assert_eq!(model["aoa_deg"], trial["aoa_deg"]);
        assert!(model["cycles"].as_u64().unwrap() >= 2);
        let ratio = model["lift_n"].as_f64().unwrap() / lift;
        assert!((row["lift_ratio"].as_f64().unwrap() - ratio).abs() < 1e-12);
        // Its wings beat at the trial's frequency there, their band's torque scaled to it:
        // at the robot file's 80 turns the clamped wings beat at 6.7 Hz, the trial's at 6.3.
        let beat = row["trial_flap_frequency_hz"].as_f64().unwrap();
        let flap = model["flap_frequency_hz"].as_f64().unwrap();
        assert!(
            (flap / beat - 1.0).abs() <= brb::commands::validate::FREQUENCY_MATCH,
            "window {k}: the model beats at {flap} Hz, the trial at {beat} Hz"
        );
        let scale = row["torque_scale"].as_f64().unwrap();
        assert!(scale > 0.5 && scale < 1.0, "window {k}: torque x {scale}");
    }
}

/// The let-go state of a flight of known motion: its height and pitch at the instant, its
/// speeds and pitch rate over the window, exactly.
#[test]
fn let_go_of_a_known_motion() {
    let t: Vec<f64> = (0..=200).map(|i| i as f64 * 0.005).collect();
    let flight = Trajectory {
        pos: t.iter().map(|t| [1.5 * t, 0.1, 2.0 + 0.3 * t]).collect(),
        vel: t.iter().map(|_| [1.5, 0.0, 0.3]).collect(),
        rpy: t.iter().map(|t| [0.0, -0.2 + 0.5 * t, 0.0]).collect(),
        t: t.clone(),
    };
    let l = flight.let_go(0.2, 0.1).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    assert!(close(l.height_m, 2.06), "{l:?}");
    assert!(
        close(l.forward_speed_mps, 1.5) && close(l.climb_mps, 0.3),
        "{l:?}"
    );
    assert!(close(l.pitch_deg, (-0.1f64).to_degrees()), "{l:?}");
    assert!(close(l.pitch_rate_deg_s, 0.5f64.to_degrees()), "{l:?}");
    // The window must lie inside the flight.
    assert!(flight.let_go(0.98, 0.1).is_none());
    // From the let-go on: the clock and the horizontal position start there.
    let after = flight.from(0.2);
    assert!(close(after.t[0], 0.0) && close(after.pos[0][0], 0.0) && close(after.pos[0][1], 0.0));
    assert!(close(after.pos[0][2], 2.06));
    assert_eq!(after.t.len(), t.len() - 40);
}

/// What `--hold-pitch` holds: the trial's attitude, not its wing beats. A pitch of a slow
/// swing (0.5 Hz, 10 deg) and a beat (7 Hz, 3 deg) gives the swing back to within a tenth of
/// a degree from the let-go on to half a second before the end, with its rate; and `--hold-pitch` refuses the scene's
/// release, whose clock is not the trial's, before anything is written.
#[test]
fn pitch_hold_holds_the_attitude_not_the_beats() {
    let t: Vec<f64> = (0..=600).map(|i| i as f64 / 200.0).collect();
    let slow = |t: f64| (-20.0 + 10.0 * (TAU * 0.5 * t).sin()).to_radians();
    let flight = Trajectory {
        pos: t.iter().map(|t| [3.0 * t, 0.0, 2.0 - 0.5 * t]).collect(),
        vel: t.iter().map(|_| [3.0, 0.0, -0.5]).collect(),
        rpy: t
            .iter()
            .map(|&t| {
                [
                    0.0,
                    slow(t) + 3f64.to_radians() * (TAU * 7.0 * t).sin(),
                    0.0,
                ]
            })
            .collect(),
        t: t.clone(),
    };
    // Let go at 0.5 s: the hold's clock starts there.
    let hold = brb::commands::validate::pitch_hold(&flight, 0.5);
    assert_eq!(hold.t[0], 0.0);
    let (mut worst, mut worst_rate) = (0.0f64, 0.0f64);
    for &ti in t.iter().filter(|&&ti| (0.5..=2.5).contains(&ti)) {
        let (p, rate) = hold.at(ti + 0.0025 - 0.5);
        worst = worst.max((p - slow(ti + 0.0025)).abs());
        let want_rate = (10f64.to_radians()) * TAU * 0.5 * (TAU * 0.5 * (ti + 0.0025)).cos();
        worst_rate = worst_rate.max((rate - want_rate).abs());
    }
    println!(
        "held pitch off the swing by {:.3} deg at most, its rate by {:.2} deg/s",
        worst.to_degrees(),
        worst_rate.to_degrees()
    );
    assert!(worst.to_degrees() < 0.1);
    assert!(worst_rate.to_degrees() < 5.0);
    let (dir, out) = validate_none("hold-refused", &["--hold-pitch", "--scene-release"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(common::stderr(&out).contains("--scene-release"));
    assert!(!dir.exists());
}

/// The held flight's moment against its state: a moment made of known parts, the dynamic
/// pressure times (c0 + c1 (alpha less its mean)) plus K_q times the pitch rate, over a slow
/// flight (every signal under 0.5 Hz, which the 2.5 Hz filter keeps), gives back its
/// stiffness at the mean speed and its damping to 2 % (the filter's edges, a quarter second
/// in, still bend the pitch rate a little).
#[test]
fn missing_moment_recovers_a_known_stiffness_and_damping() {
    let (rho, c0, c1, k_q) = (1.2, 2e-5, -3e-4, 8e-4);
    let samples: Vec<brb::sim::Sample> = (0..=600)
        .map(|i| {
            let t = i as f64 / 200.0;
            let aoa = 0.5 + 0.1 * (TAU * 0.4 * t).sin();
            let speed = 3.0 + 0.3 * (TAU * 0.25 * t + 1.0).sin();
            let pitch = -0.3 + 0.15 * (TAU * 0.3 * t + 0.5).sin();
            let rate = 0.15 * TAU * 0.3 * (TAU * 0.3 * t + 0.5).cos();
            let q = 0.5 * rho * speed * speed;
            let mut s = brb::sim::Sample {
                t,
                hold_pitch: q * (c0 + c1 * (aoa - 0.5)) + k_q * rate,
                com_vel: [speed * 0.95, 0.0, -speed * 0.1f64.sin()],
                ..Default::default()
            };
            let v = s.com_vel;
            // The speed the fit reads is that of the velocity in the vertical plane.
            let scale = speed / v[0].hypot(v[2]);
            s.com_vel = [v[0] * scale, 0.0, v[2] * scale];
            s.path_attitude[1] = -aoa;
            s.rpy[1] = pitch;
            s
        })
        .collect();
    let m = brb::commands::validate::missing_moment(&samples, rho).unwrap();
    let inside: Vec<&brb::sim::Sample> = samples
        .iter()
        .filter(|s| (0.25..=2.75).contains(&s.t))
        .collect();
    let speed = inside
        .iter()
        .map(|s| s.com_vel[0].hypot(s.com_vel[2]))
        .sum::<f64>()
        / inside.len() as f64;
    let stiffness = c1 * 0.5 * rho * speed * speed;
    println!("{m:?}; expected stiffness {stiffness:.4e} at {speed:.3} m/s, damping {k_q:.1e}");
    assert!((m.speed_mps - speed).abs() < 1e-3 * speed);
    assert!((m.stiffness_nm_per_rad - stiffness).abs() < 0.02 * stiffness.abs());
    assert!((m.damping_nm_s_per_rad - k_q).abs() < 0.02 * k_q);
    assert!(m.r2 > 0.999);
}

/// `brb validate` flies the scene from its trial's let-go state: the compiled release is that
/// state, the robot starts in it, the JSON says so, and a `--set` of a release key is refused
/// unless the scene's own release is asked for.
#[test]
fn validate_releases_the_flight_as_the_trial_let_go() {
    let flight = trial("fixed.csv", Correction::Left).trajectory();
    let l = brb::analysis::mocap::let_go(&flight).unwrap();
    let mut sets = brb::commands::validate::release_sets(&l);
    // Released as it is, without the throw that hands it over (tests/flight.rs checks that
    // hand-over), so that it starts exactly in the let-go state.
    sets.push("flight.throw_s=0".into());
    let m = brb::commands::runner::load_model(Path::new("scenes/flight-fixed.toml"), &sets, None)
        .unwrap();
    let f = &m.flight;
    assert_eq!(f.release_height, l.height_m);
    assert_eq!(
        f.release_velocity,
        Vector::new(l.forward_speed_mps, 0.0, l.climb_mps)
    );
    assert!((f.release_pitch - l.pitch_deg.to_radians()).abs() < 1e-15);
    assert!((f.release_pitch_rate - l.pitch_rate_deg_s.to_radians()).abs() < 1e-15);
    // The robot as released: its attitude, its pitch rate and the velocity of the point D.
    let sim = brb::sim::Simulation::new(&m).unwrap();
    let s = sim.sample();
    assert!(
        (s.rpy[1].to_degrees() - l.pitch_deg).abs() < 1e-9,
        "{:?}",
        s.rpy
    );
    let fus = &sim.world.physics.bodies[sim.world.fuselage];
    assert!((fus.angvel().y - l.pitch_rate_deg_s.to_radians()).abs() < 1e-9);
    let d = sim.world.frame().translation;
    assert!((d.z - l.height_m).abs() < 1e-12);
    let v_d = fus.velocity_at_point(d);
    assert!((v_d - Vector::new(l.forward_speed_mps, 0.0, l.climb_mps)).length() < 1e-9);

    let dir = common::temp_dir("validate-release");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "validate",
            "scenes/flight-fixed.toml",
            "--mocap",
            "assets/mocap/fixed.csv",
            "--duration",
            "0.02",
            "--no-record",
            "--out",
            dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        brb(&args)
    };
    let out = run(&["--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &json["release"];
    assert_eq!(r["from"], "trial");
    assert_eq!(
        r["let_go"]["forward_speed_mps"].as_f64(),
        Some(l.forward_speed_mps)
    );
    assert_eq!(
        r["let_go"]["pitch_rate_deg_s"].as_f64(),
        Some(l.pitch_rate_deg_s)
    );
    let out = run(&["--json", "--scene-release"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["release"]["from"], "scene");
    let _ = std::fs::remove_dir_all(&dir);
    let out = run(&["--set", "flight.release_speed_m_s=2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        common::stderr(&out).contains("flight.release_speed_m_s"),
        "{}",
        common::stderr(&out)
    );
    assert!(common::nothing_written(&dir));
    assert!(
        run(&["--set", "flight.release_speed_m_s=2", "--scene-release"])
            .status
            .success()
    );
}

/// `brb mocap` on a folder, or on the glob a user types first: the trials in name order, the
/// reference attitude beside them read from its file and not taken for a trial.
#[test]
fn trials_by_folder_take_their_reference_beside_them() {
    let glob: Vec<String> = ["fixed", "none", "quat_avg", "undulating"]
        .iter()
        .map(|n| format!("{TRIALS}/{n}.csv"))
        .collect();
    let mut args = vec!["mocap".to_string(), "--json".to_string()];
    args.extend(glob);
    let by_glob = brb(&args);
    assert!(by_glob.status.success(), "{}", common::stderr(&by_glob));
    let by_folder = brb(["mocap", TRIALS, "--json"]);
    assert!(by_folder.status.success(), "{}", common::stderr(&by_folder));
    assert_eq!(by_glob.stdout, by_folder.stdout);
    let json: serde_json::Value = serde_json::from_slice(&by_folder.stdout).unwrap();
    assert_eq!(
        json["scenes"],
        serde_json::json!(["fixed", "none", "undulating"])
    );

    // A folder whose reference is the identity: the trial's attitude is the raw one.
    let dir = common::temp_dir("mocap-reference");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(format!("{TRIALS}/fixed.csv"), dir.join("fixed.csv")).unwrap();
    std::fs::write(dir.join("quat_avg.csv"), "w,x,y,z\n1,0,0,0\n").unwrap();
    let own = Trial::read(&dir.join("fixed.csv"), Correction::Left).unwrap();
    let raw = trial("fixed.csv", Correction::None);
    assert_eq!(own.info.reference, [1.0, 0.0, 0.0, 0.0]);
    assert!(own.info.reference_file.is_some());
    for (a, b) in own.rot.iter().zip(&raw.rot) {
        assert!((*a * b.conjugate()).w.abs() > 1.0 - 1e-12);
    }
    // The shipped folder's reference is the paper's.
    assert_eq!(
        trial("fixed.csv", Correction::Left).info.reference,
        QUAT_AVG
    );
    // A reference that is no unit quaternion is refused, naming its file.
    std::fs::write(dir.join("quat_avg.csv"), "w,x,y,z\n2,0,0,0\n").unwrap();
    let out = brb(["mocap", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        common::stderr(&out).contains("quat_avg.csv"),
        "{}",
        common::stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
