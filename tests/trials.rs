//! The model against the motion-capture trials, where it claims to agree with them.
//!
//! Held to each trial's attitude (`brb compare --mocap --hold-pitch`, a captive-trajectory
//! rig), with the band losing in flight what it loses on the bench, the loads fly the two
//! abdomen trials' paths: the claim of docs/status.md and docs/validation.md ("At the
//! trials' attitude"). Their free flights do not, nor do the held ones at the trials' own
//! beat, and no test pretends otherwise.

mod common;

/// `brb ARGS --json --no-record` into a fresh folder (removed after): its JSON.
fn brb_json(tag: &str, args: &[&str]) -> serde_json::Value {
    let out = common::temp_dir(tag);
    let o = common::brb(args.iter().copied().chain([
        "--json",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(o.status.success(), "{}", common::stderr(&o));
    let _ = std::fs::remove_dir_all(&out);
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The three flight scenes, each held to its own trial's pitch, at the bench pair's band
/// loss of `scenes/regime-loads.toml` (the loss the flight scenes' free-flight fit replaces):
/// each metric row of the comparison's JSON by name, its values in the order
/// none, trial none, fixed, trial fixed, undulating, trial undulating.
fn held_flights() -> impl Fn(&str) -> Vec<f64> {
    let loss = common::model("scenes/regime-loads.toml", &[]).band.damping;
    let set = format!("band.damping_mnm_s_per_rad={}", loss * 1e3);
    let json = brb_json(
        "trials-held",
        &[
            "compare",
            "scenes/flight-none.toml",
            "scenes/flight-fixed.toml",
            "scenes/flight-undulating.toml",
            "--mocap",
            "assets/mocap",
            "--hold-pitch",
            "--set",
            &set,
        ],
    );
    assert_eq!(common::strings(&json["scenes"]), common::FLIGHTS_AND_TRIALS);
    move |metric: &str| {
        common::row(&json, metric)["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap_or(f64::NAN))
            .collect()
    }
}

/// At the trials' attitudes the loads carry the fixed and undulating robots along their
/// trials: airborne time, forward distance and mean forward speed within the forward-flight
/// issue's 25 %, the sink rate within 30 % (it is 16-27 % fast). Nothing here is fitted to
/// these flights, but they are not the trials' in every part: at the bench's loss the
/// strokes beat 11-18 % faster than the trials' (docs/validation.md), and that makes up for
/// loads whose lift at the trials' own beat is 0.85-0.91 of the trials' and whose thrust is
/// about 10 mN less (`brb validate`'s load windows; tests/forward_flight.rs holds their lift
/// to 20 %). At the flight scenes' own loss, fitted to the free flight's beat, the held
/// flights land in half the trials' time. The undulating robot stays up longer and flies
/// farther than the fixed one, as in the trials; that is the loads' share of their
/// difference at those attitudes and releases, not the abdomen's effect alone. The
/// no-abdomen trial leaves the tracked volume airborne after 1.43 s, so its airborne time
/// bounds it from below only.
#[test]
fn held_to_the_trials_attitude_the_loads_fly_the_abdomen_trials() {
    let row = held_flights();
    for (sim, trial, name) in [(2, 3, "fixed"), (4, 5, "undulating")] {
        for (metric, tolerance) in [
            ("airborne_s", 0.25),
            ("forward_distance_m", 0.25),
            ("mean_forward_speed_mps", 0.25),
            ("sink_rate_mps", 0.30),
        ] {
            let v = row(metric);
            let miss = v[sim] / v[trial] - 1.0;
            assert!(
                miss.abs() <= tolerance,
                "{name}: {metric} {:.3} against the trial's {:.3} ({:+.1} %, allowed {:.0} %)",
                v[sim],
                v[trial],
                100.0 * miss,
                100.0 * tolerance
            );
        }
        // A held body barely rocks, so its beats are counted on the strokes, not read off
        // the servo's residual in the pitch: the band runs down, and the last third's beat is
        // the crank's over the last second.
        let (early, late) = (
            row("flap_frequency_early_hz"),
            row("flap_frequency_late_hz"),
        );
        let last_second = row("flap_frequency_last_second_hz");
        assert!(
            early[sim] > late[sim] && (late[sim] / last_second[sim] - 1.0).abs() < 0.05,
            "{name}: beats {:.2} and {:.2} Hz, the crank's last second {:.2}",
            early[sim],
            late[sim],
            last_second[sim]
        );
        // The hold holds: the mean pitch is the trial's.
        let pitch = row("pitch_mean_deg");
        assert!(
            (pitch[sim] - pitch[trial]).abs() < 1.0,
            "{name}: mean pitch {:.2} against {:.2} deg",
            pitch[sim],
            pitch[trial]
        );
    }
    for metric in ["airborne_s", "forward_distance_m"] {
        let v = row(metric);
        assert!(
            v[4] > v[2] && v[5] > v[3],
            "{metric}: undulating {:.3} against fixed {:.3} (trials {:.3}, {:.3})",
            v[4],
            v[2],
            v[5],
            v[3]
        );
    }
    let airborne = row("airborne_s");
    assert!(
        airborne[0] > 0.75 * airborne[1],
        "none: airborne {:.3} s, the trial tracked for {:.3} s",
        airborne[0],
        airborne[1]
    );
}

/// A held flight's flapping-frequency curve, like its table's beats, is counted on its
/// strokes: the body barely rocks, and the fixed flight's pitch band read 4.08 Hz early where
/// its strokes beat at 8.19 Hz. Every window lies within the first and last thirds' beats
/// (5 % either side: a 0.5 s window holds three or four strokes), and the band runs down.
#[test]
fn a_held_flights_beat_curve_is_its_strokes() {
    let json = brb_json(
        "trials-held-curve",
        &[
            "validate",
            "scenes/flight-fixed.toml",
            "--mocap",
            "assets/mocap/fixed.csv",
            "--hold-pitch",
        ],
    );
    let sim = |metric: &str| common::row(&json, metric)["sim"].as_f64().unwrap();
    let (early, late) = (
        sim("flap_frequency_early_hz"),
        sim("flap_frequency_late_hz"),
    );
    let curve: Vec<f64> = json["flap_frequency_curve"]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .collect();
    assert!(curve.len() >= 5, "{curve:?}");
    for f in &curve {
        assert!(
            *f > 0.95 * late && *f < 1.05 * early,
            "{f:.2} Hz outside the thirds' {late:.2}-{early:.2} Hz: {curve:?}"
        );
    }
    assert!(curve[0] > curve[curve.len() - 1], "{curve:?}");
}
