//! The robot file's step against finer ones: halving it moves the flap frequency by less than
//! 0.5 % and the strokes by less than 0.3 deg; against a fine solver it holds the accuracy
//! rows of docs/accuracy.md (frequency within 0.1 %, strokes within 0.05 deg, loop drift
//! under 20 um); and its crank-error rule follows a snap that the turn limit alone cannot.

mod common;

use brb::analysis::metrics::{self, Metrics};
use common::{model, run};

const SCENE: &str = "scenes/bench-undulating.toml";

/// One second of the undulating bench from rest with `sets`, its metrics over the last half.
fn bench(sets: &[&str]) -> (Metrics, usize) {
    let mut all = vec!["sim.duration_s=1.0"];
    all.extend_from_slice(sets);
    let m = model(SCENE, &all);
    let r = run(&m);
    (metrics::bench(&m, &r, 0.5, 0.0), r.steps)
}

#[test]
fn halving_the_step_changes_frequency_below_half_a_percent() {
    let default = model(SCENE, &[]).sim;
    let (dt, crank_deg) = (default.dt, default.max_crank_step.to_degrees());
    // The crank angle's local error, acc dt^2 / 2, falls as the square of the step.
    let error_deg = default.max_crank_error.to_degrees();
    let at = |dt: f64, crank_deg: f64, error_deg: f64| {
        bench(&[
            &format!("sim.dt_s={dt:e}"),
            &format!("sim.max_crank_step_deg={crank_deg}"),
            &format!("sim.max_crank_error_deg={error_deg}"),
        ])
        .0
    };
    let coarse = at(dt, crank_deg, error_deg);
    let fine = at(dt / 2.0, crank_deg / 2.0, error_deg / 4.0);
    let df = (coarse.flap_frequency_hz - fine.flap_frequency_hz) / fine.flap_frequency_hz;
    println!(
        "f = {:.4} Hz (dt {dt:e} s, {crank_deg} deg, {error_deg} deg) vs {:.4} Hz (halved): {:+.3} %; strokes {:+.2}/{:+.2} vs {:+.2}/{:+.2} deg",
        coarse.flap_frequency_hz,
        fine.flap_frequency_hz,
        100.0 * df,
        coarse.stroke_up_deg,
        coarse.stroke_down_deg,
        fine.stroke_up_deg,
        fine.stroke_down_deg
    );
    assert!(df.abs() < 0.005, "frequency moved {:.3} %", 100.0 * df);
    assert!((coarse.stroke_up_deg - fine.stroke_up_deg).abs() < 0.3);
    assert!((coarse.stroke_down_deg - fine.stroke_down_deg).abs() < 0.3);
}

/// The speed issue's accuracy rows, against four substeps of four iterations at 1e-5 s and
/// 0.2 deg by the turn limit alone (within 0.001 % and 0.001 deg of the finest setting,
/// 2.5e-6 s, docs/accuracy.md).
#[test]
fn the_robot_files_step_holds_the_accuracy_rows() {
    let (fine, fine_steps) = bench(&[
        "sim.dt_s=1e-5",
        "sim.max_crank_step_deg=0.2",
        "sim.step_rule=crank_turn",
        "sim.substeps=4",
        "sim.pgs_iterations=4",
    ]);
    let (step, steps) = bench(&[]);
    let df = (step.flap_frequency_hz - fine.flap_frequency_hz) / fine.flap_frequency_hz;
    let (dup, ddown) = (
        step.stroke_up_deg - fine.stroke_up_deg,
        step.stroke_down_deg - fine.stroke_down_deg,
    );
    println!(
        "robot file: {:.4} Hz, strokes {:+.3}/{:+.3} deg, drift {:.2} um, {steps} steps; fine: {:.4} Hz, {:+.3}/{:+.3} deg, {fine_steps} steps",
        step.flap_frequency_hz,
        step.stroke_up_deg,
        step.stroke_down_deg,
        step.loop_drift_max_m * 1e6,
        fine.flap_frequency_hz,
        fine.stroke_up_deg,
        fine.stroke_down_deg,
    );
    assert!(df.abs() < 1e-3, "frequency off by {:.3} %", 100.0 * df);
    assert!(
        dup.abs() < 0.05 && ddown.abs() < 0.05,
        "strokes off by {dup:+.3} / {ddown:+.3} deg"
    );
    assert!(
        step.loop_drift_max_m < 20e-6,
        "drift {} m",
        step.loop_drift_max_m
    );
    assert!(
        steps * 20 < fine_steps,
        "{steps} steps against the fine solver's {fine_steps}"
    );
}

/// A thorax a million times too stiff (1e3 N m/rad) snaps the linkage within a millisecond of
/// release (tests/divergence.rs: the turn limit alone cannot follow it, and the energy watch
/// stops that run). The crank-error rule shortens the step through the snap: the run ends,
/// and the crank has turned as far as in a run at 1e-6 s.
#[test]
fn the_crank_error_rule_follows_a_snapping_thorax() {
    let turned = |sets: &[&str]| {
        let mut all = vec!["thorax.k_mnm_per_rad=1e6", "sim.duration_s=0.05"];
        all.extend_from_slice(sets);
        let m = model(SCENE, &all);
        let r = run(&m);
        (metrics::bench(&m, &r, 0.5, 0.0).turns_used, r.steps)
    };
    let (adaptive, steps) = turned(&[]);
    let (fine, fine_steps) = turned(&[
        "sim.dt_s=1e-6",
        "sim.step_rule=crank_turn",
        "sim.max_crank_step_deg=0.05",
    ]);
    println!("turns {adaptive:.6} in {steps} steps; at 1e-6 s {fine:.6} in {fine_steps}");
    assert!(
        ((adaptive - fine) / fine).abs() < 1e-3,
        "{adaptive} against {fine}"
    );
}

/// Released into a 3.1 m/s wind at a dead centre (the undulating trial's second load window),
/// the crank's acceleration changes sign while it still whips; sized by the acceleration of
/// that one step, the next step jumps and the energy watch stops the run within a millisecond.
/// Held at 80 % a step (`ACCELERATION_HOLD`), the step follows the whip through.
#[test]
fn the_held_acceleration_carries_the_step_through_a_windy_dead_centre() {
    let out = common::temp_dir("windy-dead-centre");
    let o = common::brb([
        "tunnel",
        "scenes/flight-undulating.toml",
        "--speed",
        "3.131",
        "--aoa",
        "28:32:2",
        "--duration",
        "0.01",
        "--jobs",
        "1",
        "--out",
        &out.display().to_string(),
        "--set",
        "sim.step_rule=crank_error",
        "--set",
        "sim.max_crank_step_deg=0.7",
        "--set",
        "sim.max_crank_error_deg=0.005",
    ]);
    let _ = std::fs::remove_dir_all(&out);
    assert!(o.status.success(), "{}", common::stderr(&o));
}

/// The turning loads' flight (`scenes/turning-loads/`) at the flight scenes' step (2.5e-4 s,
/// the crank's 0.5 deg) against a tenth of it, from the scene's own release: the airborne time
/// within 1 % and the strokes' late beat within 0.5 %. The part of the turning loads linear in
/// the feathering rate is the feathering hinge's damping, which rapier integrates implicitly;
/// as explicit loads the airborne time was 2.2 % off (docs/accuracy.md).
#[test]
fn the_turning_loads_flight_converges_at_the_flight_scenes_step() {
    use brb::analysis::metrics::{flight_metrics, stroke_frequencies};
    let at = |dt: &str| {
        let m = model(
            "scenes/turning-loads/flight-undulating.toml",
            &[
                &format!("sim.dt_s={dt}"),
                "sim.step_rule=crank_turn",
                "sim.max_crank_step_deg=0.5",
            ],
        );
        let r = run(&m);
        (flight_metrics(&m, &r).airborne_s, stroke_frequencies(&r)[1])
    };
    let (coarse, fine) = (at("2.5e-4"), at("2.5e-5"));
    let rel = |a: f64, b: f64| (a - b) / b;
    println!("airborne {coarse:?} against {fine:?}");
    assert!(
        rel(coarse.0, fine.0).abs() < 0.01,
        "airborne {coarse:?} vs {fine:?}"
    );
    assert!(
        rel(coarse.1, fine.1).abs() < 0.005,
        "late beat {coarse:?} vs {fine:?}"
    );
}
