//! Rapier's multibody against the independent one-degree-of-freedom oracle (tests/oracle):
//! same scene, same lumped drag, feathering locked (the oracle has no feathering DoF).
//! Over 2 s from rest at 0.03 N m: flap frequency within 1 %, strokes within 0.5 deg.

mod common;
mod oracle;

use common::{model, run};
use std::path::Path;

#[test]
fn rapier_agrees_with_the_oracle() {
    let sets = [
        "aero.model=quadratic",
        "band.damping_mnm_s_per_rad=0",
        "wing.feathering=false",
        "sim.duration_s=2.0",
        // With no loss anywhere the crank's whip off the dead centre at release is handed to
        // the wings within a fraction of a millisecond: the hardest start, which asks for the
        // fine step (at the robot file's 5e-4 s and 0.5 deg the watch stops it at 0.7 ms).
        "sim.dt_s=5e-5",
        "sim.max_crank_step_deg=0.2",
    ];
    let m = model("scenes/bench-undulating.toml", &sets);
    let r = run(&m);
    let ours = brb::analysis::metrics::bench(&m, &r, 1.0, 0.0);

    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = brb::scene::load(Path::new("scenes/bench-undulating.toml"), &sets)
        .unwrap()
        .scene;
    let o = oracle::Oracle::new(&scene);
    let samples = o.run(2.0, 1e-6, 1e-5);
    let theirs = oracle::metrics(&samples, 1.0);

    let df = (ours.flap_frequency_hz - theirs.flap_frequency_hz) / theirs.flap_frequency_hz;
    let up = ours.stroke_up_deg - theirs.stroke_up.to_degrees();
    let down = ours.stroke_down_deg - theirs.stroke_down.to_degrees();
    println!(
        "brb {:.4} Hz {:+.2}/{:+.2} deg | oracle {:.4} Hz {:+.2}/{:+.2} deg | df {:+.3} %",
        ours.flap_frequency_hz,
        ours.stroke_up_deg,
        ours.stroke_down_deg,
        theirs.flap_frequency_hz,
        theirs.stroke_up.to_degrees(),
        theirs.stroke_down.to_degrees(),
        100.0 * df
    );
    assert!(df.abs() < 0.01, "frequency differs by {:.3} %", 100.0 * df);
    assert!(up.abs() < 0.5, "upstroke differs by {up:.3} deg");
    assert!(down.abs() < 0.5, "downstroke differs by {down:.3} deg");
    assert!(
        ours.wing_asymmetry_max_deg < 0.05,
        "asymmetry {}",
        ours.wing_asymmetry_max_deg
    );
    assert!(
        ours.loop_drift_max_m < 20e-6,
        "drift {} m",
        ours.loop_drift_max_m
    );
}
