//! Rapier's blade-element aerodynamics (src/aero.rs) against the independent oracle
//! (tests/oracle): scenes/bench-undulating.toml, feathering locked (the oracle has no
//! feathering DoF), `aero.model = "blade"`, `aero.aoa = "paper"` (70 deg), the band's viscous
//! loss of the scene, from rest.
//!
//! - 2 s, once with U_ref fixed (both sides at the same Re) and once with the running
//!   U_ref = f l of Eq. (12): over the last second, flap frequency within 1 %, mean lift (the
//!   paper's sum of |dF_L| over strips and both wings) within 2 %, strokes within 0.5 deg, as
//!   `brb::analysis::metrics::bench` reports them; and frequency and mean lift over the same stroke
//!   cycles on both sides, which do not depend on the phase at the window's ends.
//! - The running Re in the first stroke cycle, before any cycle has closed.
//! - The first 10 ms after release from top dead centre (the crank, band and rod's inertia).

mod oracle;

use std::path::Path;
use std::time::Instant;

const SCENE: &str = "scenes/bench-undulating.toml";
const SETS: [&str; 5] = [
    "aero.model=blade",
    "aero.aoa=paper",
    "wing.feathering=false",
    // The oracle's wing carries all of its strips: no root tied to the frame.
    "wing.hindwing_tie=false",
    "sim.duration_s=2.0",
];
/// The oracle's step: converged (checked below against half of it).
const ORACLE_DT: f64 = 1e-5;

/// The scene with SETS, and `aero.u_ref_m_s` set on the loaded scene: the key is optional
/// and absent from the scene files, so `--set` cannot reach it.
fn loaded(u_ref: Option<f64>) -> brb::scene::LoadedScene {
    let sets: Vec<String> = SETS.iter().map(|s| s.to_string()).collect();
    let mut l = brb::scene::load(Path::new(SCENE), &sets).unwrap_or_else(|e| panic!("{e}"));
    l.scene.aero.u_ref_m_s = u_ref;
    l
}

/// Frequency and mean lift over the same stroke cycles on both sides, cycle n closing at
/// the n-th maximum of theta_A after release (the crank at 2 pi n): from the oracle's first
/// maximum in the last `window` s to the last maximum both sides have. Returns brb's and the
/// oracle's (frequency, lift) and the first and last cycle compared (numbered from 1). The
/// crank's rate varies strongly within a cycle and the band's torque falls cycle by cycle,
/// so the window means depend on the phase at the window's ends and on which cycles it
/// holds; matched cycles depend on neither (a timing offset from early on drops out).
/// brb's maxima are its turning points (its probe at t = 0, the release, is not one); its
/// lift is integrated by trapezoids over the samples.
fn matched_cycles(
    r: &brb::sim::Run,
    s: &[oracle::OracleSample],
    window: f64,
) -> ((f64, f64), (f64, f64), (usize, usize)) {
    let t_end = s.last().unwrap().t;
    let ours: Vec<f64> = r
        .extrema
        .iter()
        .filter(|e| e.2 && e.0 > 0.0)
        .map(|e| e.0)
        .collect();
    let theirs = oracle::maxima_times(s);
    let n0 = theirs.iter().position(|t| *t >= t_end - window).unwrap();
    let n1 = (theirs.len() - 1).min(ours.len() - 1);
    assert!(n1 > n0 + 3, "too few matched cycles");
    // The cycles match: brb's crank at its maxima n0 and n1 is 2 pi (n + 1) from release.
    for n in [n0, n1] {
        let b = r
            .samples
            .iter()
            .min_by(|a, b| (a.t - ours[n]).abs().total_cmp(&(b.t - ours[n]).abs()))
            .unwrap();
        let want = std::f64::consts::TAU * (n + 1) as f64;
        assert!(
            (b.crank - want).abs() < 0.5,
            "brb maximum {n}: crank {} rad, expected {want}",
            b.crank
        );
    }
    let lift = |i: usize| r.samples[i].lift_n[0] + r.samples[i].lift_n[1];
    let (t0, t1) = (ours[n0], ours[n1]);
    let mut integral = 0.0;
    for i in 1..r.samples.len() {
        let (ta, tb) = (r.samples[i - 1].t, r.samples[i].t);
        let (lo, hi) = (ta.max(t0), tb.min(t1));
        if hi <= lo {
            continue;
        }
        let at = |t: f64| lift(i - 1) + (lift(i) - lift(i - 1)) * (t - ta) / (tb - ta);
        integral += 0.5 * (at(lo) + at(hi)) * (hi - lo);
    }
    let cycles = (n1 - n0) as f64;
    (
        (cycles / (t1 - t0), integral / (t1 - t0)),
        (
            cycles / (theirs[n1] - theirs[n0]),
            oracle::mean_lift_between(s, theirs[n0], theirs[n1]),
        ),
        (n0 + 2, n1 + 1),
    )
}

fn compare(u_ref: Option<f64>) {
    let l = loaded(u_ref);
    let m = brb::scene::compile(&l).unwrap_or_else(|e| panic!("{e}"));
    let wall = Instant::now();
    let r = brb::sim::run(&m).unwrap_or_else(|(_, e)| panic!("{e}"));
    let wall_brb = wall.elapsed().as_secs_f64();
    let ours = brb::analysis::metrics::bench(&m, &r, 1.0, wall_brb);

    let o = oracle::Oracle::new(&l.scene);
    assert!(o.damping > 0.0, "the scene's band loss is exercised");
    let wall = Instant::now();
    let samples = o.run(2.0, ORACLE_DT, 1e-5);
    let theirs = oracle::metrics(&samples, 1.0);
    let wall_oracle = wall.elapsed().as_secs_f64();
    // Convergence of the oracle's step.
    let half = oracle::metrics(&o.run(2.0, 0.5 * ORACLE_DT, 1e-5), 1.0);
    let conv = [
        (theirs.flap_frequency_hz / half.flap_frequency_hz - 1.0).abs(),
        (theirs.mean_lift_n / half.mean_lift_n - 1.0).abs(),
        (theirs.stroke_up - half.stroke_up).abs(),
        (theirs.stroke_down - half.stroke_down).abs(),
    ];

    let df = ours.flap_frequency_hz / theirs.flap_frequency_hz - 1.0;
    let dl = ours.mean_lift_n / theirs.mean_lift_n - 1.0;
    let dd = ours.mean_drag_n / theirs.mean_drag_n - 1.0;
    let ((cycle_f, cycle_lift), (o_cycle_f, o_cycle_lift), (c0, c1)) =
        matched_cycles(&r, &samples, 1.0);
    let dcf = cycle_f / o_cycle_f - 1.0;
    let dcl = cycle_lift / o_cycle_lift - 1.0;
    let up = ours.stroke_up_deg - theirs.stroke_up.to_degrees();
    let down = ours.stroke_down_deg - theirs.stroke_down.to_degrees();
    let label = match u_ref {
        Some(u) => format!("U_ref fixed at {u} m/s"),
        None => "running U_ref".to_string(),
    };
    println!("{label}:");
    println!(
        "  brb    {:.4} Hz, lift {:.5} N, drag {:.5} N, strokes {:+.3}/{:+.3} deg, Re {:.0} ({wall_brb:.1} s)",
        ours.flap_frequency_hz,
        ours.mean_lift_n,
        ours.mean_drag_n,
        ours.stroke_up_deg,
        ours.stroke_down_deg,
        ours.reynolds
    );
    println!(
        "  oracle {:.4} Hz, lift {:.5} N (sampled mean {:.5} N), drag {:.5} N, strokes {:+.3}/{:+.3} deg, Re {:.0} ({wall_oracle:.1} s)",
        theirs.flap_frequency_hz,
        theirs.mean_lift_n,
        theirs.sampled_mean_lift_n,
        theirs.mean_drag_n,
        theirs.stroke_up.to_degrees(),
        theirs.stroke_down.to_degrees(),
        theirs.reynolds
    );
    println!(
        "  brb - oracle: frequency {:+.3} %, lift {:+.3} %, drag {:+.3} %, strokes {up:+.3}/{down:+.3} deg",
        100.0 * df,
        100.0 * dl,
        100.0 * dd
    );
    println!(
        "  stroke cycles {c0} to {c1} on both sides: brb {cycle_f:.4} Hz, lift {cycle_lift:.5} N | oracle {o_cycle_f:.4} Hz, lift {o_cycle_lift:.5} N | frequency {:+.3} %, lift {:+.3} %",
        100.0 * dcf,
        100.0 * dcl
    );
    println!(
        "  oracle dt {ORACLE_DT:e} vs {:e}: frequency {:.1e}, lift {:.1e}, strokes {:.1e}/{:.1e} rad",
        0.5 * ORACLE_DT,
        conv[0],
        conv[1],
        conv[2],
        conv[3]
    );

    assert!(
        conv[0] < 1e-6 && conv[1] < 1e-6 && conv[2] < 1e-6 && conv[3] < 1e-6,
        "oracle not converged at dt = {ORACLE_DT}: {conv:?}"
    );
    assert!(theirs.mean_lift_n > 0.0);
    let mut failures = Vec::new();
    if df.is_nan() || df.abs() >= 0.01 {
        failures.push(format!("frequency differs by {:.3} %", 100.0 * df));
    }
    if dl.is_nan() || dl.abs() >= 0.02 {
        failures.push(format!("mean lift differs by {:.3} %", 100.0 * dl));
    }
    if dcf.is_nan() || dcf.abs() >= 0.01 {
        failures.push(format!(
            "whole-cycle frequency differs by {:.3} %",
            100.0 * dcf
        ));
    }
    if dcl.is_nan() || dcl.abs() >= 0.02 {
        failures.push(format!(
            "whole-cycle mean lift differs by {:.3} %",
            100.0 * dcl
        ));
    }
    if up.is_nan() || up.abs() >= 0.5 {
        failures.push(format!("upstroke differs by {up:.3} deg"));
    }
    if down.is_nan() || down.abs() >= 0.5 {
        failures.push(format!("downstroke differs by {down:.3} deg"));
    }
    assert!(failures.is_empty(), "{label}: {failures:?}");
}

#[test]
fn blade_aero_agrees_with_the_oracle_at_fixed_re() {
    compare(Some(1.8));
}

#[test]
fn blade_aero_agrees_with_the_oracle_at_running_re() {
    compare(None);
}

/// Before the first stroke cycle closes, U_ref is the mean speed of the point at R2 since
/// release, R2 (total |dtheta_A|) / t (Eq. 12's f l, "before the first cycle closes"): brb's
/// Re in the first cycle against the oracle's, within 2 %, over 0.1 s (the first cycle ends
/// near 0.118 s).
#[test]
fn running_re_in_the_first_cycle_agrees_with_the_oracle() {
    let mut l = loaded(None);
    l.scene.sim.duration_s = 0.1;
    let m = brb::scene::compile(&l).unwrap_or_else(|e| panic!("{e}"));
    let r = brb::sim::run(&m).unwrap_or_else(|(_, e)| panic!("{e}"));
    let o = oracle::Oracle::new(&l.scene);
    let s = o.run(0.1, ORACLE_DT, 1e-3);
    let mut failures = Vec::new();
    for t in [0.01, 0.02, 0.05, 0.08, 0.1] {
        let b = r
            .samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .unwrap();
        let q = s
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .unwrap();
        let d = b.reynolds / q.reynolds - 1.0;
        println!(
            "t = {:.3} s: brb Re {:.1}, oracle Re {:.1} ({:+.2} %)",
            b.t,
            b.reynolds,
            q.reynolds,
            100.0 * d
        );
        if d.is_nan() || d.abs() >= 0.02 {
            failures.push(format!(
                "t = {t}: brb Re {:.1}, oracle {:.1}",
                b.reynolds, q.reynolds
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The first 10 ms after release from top dead centre, U_ref fixed: the crank angle within
/// 0.5 % of the oracle's at 2, 5 and 10 ms. At the dead centre the slider, thorax and wings
/// stand still to first order, so the generalized inertia is that of the crank, the band's
/// share and the rod alone (M(0) = 1.41e-8 kg m^2), and its ratio to the band loss sets a
/// 70 us time constant: the start probes those bodies' inertia about x, which the later
/// cycles, dominated by the wings and the air, barely feel.
#[test]
fn release_from_top_dead_centre_agrees_with_the_oracle() {
    let mut l = loaded(Some(1.8));
    l.scene.sim.duration_s = 0.01;
    // The start's whip, resolved finely (at the robot file's 5e-4 s and 0.5 deg the crank is
    // 0.57 % ahead at 5 ms).
    l.scene.sim.dt_s = 5e-5;
    l.scene.sim.max_crank_step_deg = 0.2;
    let m = brb::scene::compile(&l).unwrap_or_else(|e| panic!("{e}"));
    let r = brb::sim::run(&m).unwrap_or_else(|(_, e)| panic!("{e}"));
    let o = oracle::Oracle::new(&l.scene);
    println!("oracle M(0) = {:.4e} kg m^2", o.terms(o.phi0).m);
    let s = o.run(0.01, 1e-6, 1e-5);
    let mut failures = Vec::new();
    for t in [0.002, 0.005, 0.01] {
        let b = r
            .samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .unwrap();
        // The oracle at brb's sample time (brb's steps need not land on it).
        let q = s
            .iter()
            .min_by(|a, c| (a.t - b.t).abs().total_cmp(&(c.t - b.t).abs()))
            .unwrap();
        let phi = q.phi + q.phi_dot * (b.t - q.t);
        let d = b.crank / phi - 1.0;
        println!(
            "t = {:.6} s: brb crank {:.5} rad, oracle {phi:.5} rad ({:+.2} %)",
            b.t,
            b.crank,
            100.0 * d
        );
        if d.is_nan() || d.abs() >= 0.005 {
            failures.push(format!(
                "t = {t}: brb crank {:.5} rad, oracle {phi:.5} rad ({:+.2} %)",
                b.crank,
                100.0 * d
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
