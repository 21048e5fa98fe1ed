//! Self-tests of the reference model in `tests/oracle/`: each checks one property that a
//! mistake in the oracle would break (kinematics against the paper's static strokes, exact
//! derivatives, energy balance, the integrator's order, a physical flapping rate).

mod oracle;

use brb::scene::{load, Scene};
use oracle::{metrics, Oracle};
use std::path::Path;

fn scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load(Path::new("scenes/brb.toml"), &sets)
        .expect("scenes/brb.toml loads")
        .scene
}

/// Section III-A: Table I gives a static stroke of +50 / -37 deg for +-10 mm of slider
/// travel (49.9 and -36.6 deg exactly).
#[test]
fn kinematics_match_table_i_strokes() {
    let o = Oracle::new(&scene(&[]));
    let up = o.theta_a_of_x(0.010).to_degrees();
    let down = o.theta_a_of_x(-0.010).to_degrees();
    println!("theta_a(+10 mm) = {up:.3} deg, theta_a(-10 mm) = {down:.3} deg");
    assert!(
        (up - 49.9).abs() < 0.2,
        "theta_a(+10 mm) = {up} deg, paper 49.9"
    );
    assert!(
        (down + 36.6).abs() < 0.2,
        "theta_a(-10 mm) = {down} deg, paper -36.6"
    );
    // The crank-slider spans exactly +-l5 about D0 with d2 = l4 (Table I).
    let top = o.x_of_phi(0.0);
    let bottom = o.x_of_phi(std::f64::consts::PI);
    assert!((top - (o.l4 + o.l5 - o.d2)).abs() < 1e-12, "x(0) = {top}");
    assert!(
        (bottom - (o.l4 - o.l5 - o.d2)).abs() < 1e-12,
        "x(pi) = {bottom}"
    );
    // Loop closure: |B - C| = l2 along the travel, unloaded hinges at rest.
    for i in 0..=20 {
        let x = -0.010 + 0.001 * i as f64;
        let ta = o.theta_a_of_x(x);
        let (by, bz) = (o.d1 + o.l1 * ta.cos(), o.h + o.l1 * ta.sin());
        let wall = (by - o.l3).hypot(bz - x);
        assert!(
            (wall - o.l2).abs() < 1e-12,
            "x = {x}: |BC| = {wall}, l2 = {}",
            o.l2
        );
    }
    let (a, b, c) = o.hinge_deflections(0.0);
    assert!(
        a.abs() < 1e-12 && b.abs() < 1e-12 && c.abs() < 1e-12,
        "rest deflections {a} {b} {c}"
    );
}

/// The planform's area over the span is the paper's mean chord, Eq. (10): 84.7 mm.
#[test]
fn planform_mean_chord_matches_eq_10() {
    let o = Oracle::new(&scene(&[]));
    let eq10 =
        o.cr * o.l7 * o.big_phi.sin() / (2.0 * o.l6) + o.cr / 2.0 + o.l7 * o.big_phi.cos() / 2.0;
    let mean = o.wing_area() / o.l6;
    println!(
        "mean chord {:.3} mm (Eq. 10: {:.3} mm), c_drag = {:.4e} N m s^2",
        mean * 1e3,
        eq10 * 1e3,
        o.c_drag
    );
    assert!(
        (mean - eq10).abs() < 1e-12,
        "S/l6 = {mean}, Eq. 10 = {eq10}"
    );
    assert!(
        (mean * 1e3 - 84.7).abs() < 0.05,
        "mean chord {} mm",
        mean * 1e3
    );
    // The closed-form moment against a midpoint sum of the chord.
    let n = 200_000;
    let dr = o.l6 / n as f64;
    let sum: f64 = (0..n)
        .map(|i| {
            let r = (i as f64 + 0.5) * dr;
            o.chord(r) * r.powi(3) * dr
        })
        .sum();
    let exact = o.chord_moment(3);
    assert!(
        ((sum - exact) / exact).abs() < 1e-6,
        "int c r^3: sum {sum}, closed form {exact}"
    );
}

/// The jets' derivatives agree with 4th-order central differences of their values.
#[test]
fn exact_derivatives_match_finite_differences() {
    for config in ["undulating", "fixed", "none"] {
        let o = Oracle::new(&scene(&[&format!("abdomen.config={config}")]));
        let h = 1e-4;
        let fd = |f: &dyn Fn(f64) -> f64, p: f64| {
            (-f(p + 2.0 * h) + 8.0 * f(p + h) - 8.0 * f(p - h) + f(p - 2.0 * h)) / (12.0 * h)
        };
        for i in 0..16 {
            let phi = 0.1 + i as f64 * 0.41;
            let t = o.terms(phi);
            let dm = fd(&|p| o.terms(p).m, phi);
            let dv = fd(&|p| o.terms(p).v, phi);
            let dta = fd(&|p| o.theta_a_of_x(o.x_of_phi(p)), phi);
            assert!(
                (t.dm - dm).abs() < 1e-6 * t.m,
                "{config} phi {phi}: M' {} vs fd {dm}",
                t.dm
            );
            assert!(
                (t.dv - dv).abs() < 1e-8 + 1e-6 * dv.abs(),
                "{config} phi {phi}: V' {} vs fd {dv}",
                t.dv
            );
            assert!(
                (t.dtheta_a - dta).abs() < 1e-8,
                "{config} phi {phi}: theta_a' {} vs fd {dta}",
                t.dtheta_a
            );
            assert!(t.m > 0.0);
        }
    }
}

/// Without air the band's work goes into kinetic + potential energy: balance to 1e-6.
#[test]
fn energy_balance_without_aero() {
    let o = Oracle::new(&scene(&["aero.model=none", "wing.feathering=false"]));
    let s = o.run(1.0, 1e-6, 1e-3);
    let e0 = s[0].kinetic + s[0].potential;
    let w_end = s.last().unwrap().band_work;
    assert!(w_end > 0.0);
    let mut worst: f64 = 0.0;
    for q in &s {
        assert_eq!(q.drag_work, 0.0);
        let err = (q.kinetic + q.potential - e0 - q.band_work).abs() / w_end;
        worst = worst.max(err);
    }
    let last = s.last().unwrap();
    println!(
        "band work {:.6e} J over 1 s ({:.2} turns), worst relative energy error {worst:.3e}",
        w_end,
        (last.phi - s[0].phi) / std::f64::consts::TAU
    );
    assert!(
        worst < 1e-6,
        "energy balance off by {worst} of the band work"
    );
}

/// With drag, band work = delta(kinetic + potential) - drag work, drag work <= 0.
#[test]
fn energy_balance_with_aero() {
    let o = Oracle::new(&scene(&["wing.feathering=false"]));
    assert!(o.c_drag > 0.0);
    let s = o.run(0.5, 2e-6, 1e-3);
    let e0 = s[0].kinetic + s[0].potential;
    let last = s.last().unwrap();
    assert!(
        last.drag_work < 0.0,
        "drag must dissipate: {}",
        last.drag_work
    );
    let mut prev = 0.0;
    for q in &s {
        assert!(q.drag_work <= prev + 1e-18, "drag work must not increase");
        prev = q.drag_work;
        let err = (q.kinetic + q.potential - e0 - q.band_work - q.drag_work).abs() / last.band_work;
        assert!(err < 1e-6, "t = {}: energy balance off by {err}", q.t);
    }
    println!(
        "0.5 s: band work {:.4e} J, drag work {:.4e} J",
        last.band_work, last.drag_work
    );
}

/// Classic RK4 is 4th order: halving the step must shrink the change of phi(0.5 s) at least
/// ~16 times (a 2nd-order slip would give 4). Both cases show ~32 (the error is dominated
/// by the short dead-centre passages). With quadratic drag the ladder stops at 2 us: below
/// that the change (~1e-8 rad) is set by the drag torque's |theta_a'|^3 kink at each dead
/// centre, which is not smooth enough for a clean ratio.
#[test]
fn rk4_converges_at_fourth_order() {
    let mut failures = Vec::new();
    // (overrides, coarsest step, bound on the last change as a fraction of phi)
    for (sets, dt, tol) in [(vec![], 8e-6, 1e-7), (vec!["aero.model=none"], 4e-6, 1e-6)] {
        let o = Oracle::new(&scene(&sets));
        let phi = |dt: f64| o.run(0.5, dt, 0.5).last().unwrap().phi;
        let (p1, p2, p3) = (phi(dt), phi(dt / 2.0), phi(dt / 4.0));
        let (e1, e2) = ((p1 - p2).abs(), (p2 - p3).abs());
        println!(
            "{sets:?}: phi(0.5 s) = {p3:.10} rad; dt {dt:e} -> {:e}: {e1:.3e} rad, {:e} -> {:e}: {e2:.3e} rad, ratio {:.2}",
            dt / 2.0,
            dt / 2.0,
            dt / 4.0,
            e1 / e2
        );
        if !(e2 < tol * p3.abs()) {
            failures.push(format!(
                "{sets:?}: halving dt from {} changes phi(0.5 s) by {e2} rad",
                dt / 2.0
            ));
        }
        if !(e1 / e2 > 12.0) {
            failures.push(format!(
                "{sets:?}: ratio {} is below 4th order (16)",
                e1 / e2
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The default robot (0.03 N m, quadratic drag) flaps; its rate is only sanity-bounded.
#[test]
fn default_robot_flaps() {
    let o = Oracle::new(&scene(&[]));
    let s = o.run(2.0, 1e-6, 1e-4);
    let m = metrics(&s, 1.0);
    println!(
        "quadratic aero, 2 s, last 1 s: {:.3} Hz, stroke {:.2} / {:.2} deg, downstroke {:.2} ms, upstroke {:.2} ms",
        m.flap_frequency_hz,
        m.stroke_up.to_degrees(),
        m.stroke_down.to_degrees(),
        m.downstroke_s * 1e3,
        m.upstroke_s * 1e3
    );
    assert!(
        m.flap_frequency_hz > 2.0 && m.flap_frequency_hz < 30.0,
        "{} Hz",
        m.flap_frequency_hz
    );
    // The strokes reach the kinematic limits (feathering locked, crank turning).
    assert!(
        (m.stroke_up.to_degrees() - 49.9).abs() < 0.3,
        "stroke up {}",
        m.stroke_up.to_degrees()
    );
    assert!(
        (m.stroke_down.to_degrees() + 36.6).abs() < 0.3,
        "stroke down {}",
        m.stroke_down.to_degrees()
    );
    let period = 1.0 / m.flap_frequency_hz;
    assert!(
        ((m.downstroke_s + m.upstroke_s) - period).abs() < 0.05 * period,
        "strokes do not add to a period"
    );

    let none = Oracle::new(&scene(&["aero.model=none"]));
    let mn = metrics(&none.run(2.0, 1e-6, 1e-5), 1.0);
    println!(
        "no aero, 2 s, last 1 s: {:.3} Hz, stroke {:.2} / {:.2} deg, downstroke {:.2} ms, upstroke {:.2} ms",
        mn.flap_frequency_hz,
        mn.stroke_up.to_degrees(),
        mn.stroke_down.to_degrees(),
        mn.downstroke_s * 1e3,
        mn.upstroke_s * 1e3
    );
    assert!(
        mn.flap_frequency_hz > m.flap_frequency_hz,
        "drag must slow the flapping"
    );
}
