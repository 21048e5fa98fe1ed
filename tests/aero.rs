//! The aerodynamics stage on its own (analytic strips, directions, coefficients) and in the
//! bench runs (left-right symmetry, convergence in the number of strips).

mod common;

use brb::rapier::prelude::*;
use brb::sim::aero::{strip_force, Coefficients, StripFrame};
use common::{model, run};

const BENCH: &str = "scenes/bench-undulating.toml";
const RHO: f64 = 1.225;

/// A horizontal strip along +y (the left wing at rest), chord towards -x, normal up.
fn flat() -> StripFrame {
    StripFrame {
        span: Vector::Y,
        chord: -Vector::X,
        normal: Vector::Z,
    }
}

/// The strip pitched by `beta` about the span: the trailing edge rises for beta > 0.
fn pitched(beta: f64) -> StripFrame {
    let q = Rotation::from_axis_angle(Vector::Y, beta);
    StripFrame {
        span: Vector::Y,
        chord: q * -Vector::X,
        normal: q * Vector::Z,
    }
}

/// Lee et al.'s laws, evaluated independently (Python, double precision) at three Re.
#[test]
fn coefficients_follow_the_papers_laws() {
    for (re, a_d, c_d0, a_l) in [
        (1e3, 1.627_568_869, 0.084_500_924, 1.762_531_951),
        (1e4, 1.768_062_757, 0.040_212_156, 1.890_230_186),
        (1e5, 1.828_132_730, 0.032_586_212, 1.937_783_950),
    ] {
        let c = Coefficients::at(re);
        assert!((c.a_d - a_d).abs() < 1e-8, "A_D({re}) = {}", c.a_d);
        assert!((c.c_d0 - c_d0).abs() < 1e-8, "C_D0({re}) = {}", c.c_d0);
        assert!((c.a_l - a_l).abs() < 1e-8, "A_L({re}) = {}", c.a_l);
        // Eqs. (19)-(20) at 70 deg.
        let a = 70f64.to_radians();
        assert!((c.drag(a) - (c.c_d0 + c.a_d * (1.0 - (2.0 * a).cos()))).abs() < 1e-12);
        assert!((c.lift(a) - c.a_l * (2.0 * a).sin()).abs() < 1e-12);
    }
}

/// A rigid flat wing turning at constant rate about the flapping axis, the angle of attack
/// held (the paper's mode): each strip's drag is 1/2 rho C_D c (r w)^2 dr (Eq. 13), and with 80
/// strips the sums reach the planform integrals 1/2 rho C_D w^2 int c r^2 dr (force) and
/// int c r^3 dr (moment, Eq. 17) within 0.1 %.
#[test]
fn rotating_flat_wing_matches_the_analytic_integral() {
    let coeffs = Coefficients::at(1e4);
    let alpha = 70f64.to_radians();
    let omega = 40.0;
    let q = 0.5 * RHO * coeffs.drag(alpha) * omega * omega;
    for n in [20, 80] {
        let m = model(BENCH, &[&format!("aero.strips={n}")]);
        let w = &m.wing;
        let (mut force, mut moment) = (0.0, 0.0);
        for s in &m.aero.strips {
            // The point at r on the span moves down at r w: the air comes up at it.
            let air = Vector::Z * (s.r * omega);
            let sf = strip_force(air, &flat(), s.chord * s.dr, RHO, &coeffs, Some(alpha));
            let analytic = q * s.chord * s.r * s.r * s.dr;
            assert!((sf.drag.length() / analytic - 1.0).abs() < 1e-12);
            assert!(sf.drag.z > 0.0, "drag must push up on a wing moving down");
            force += sf.drag.length();
            moment += sf.drag.length() * s.r;
        }
        let fine = 200_000;
        let dr = w.l6 / fine as f64;
        let (mut i2, mut i3) = (0.0, 0.0);
        for k in 0..fine {
            let r = (k as f64 + 0.5) * dr;
            i2 += w.chord(r) * r * r * dr;
            i3 += w.chord(r) * r * r * r * dr;
        }
        let (df, dm) = (force / (q * i2) - 1.0, moment / (q * i3) - 1.0);
        println!(
            "{n} strips: drag {:+.4} %, moment {:+.4} % from the integrals",
            100.0 * df,
            100.0 * dm
        );
        if n == 80 {
            assert!(df.abs() < 1e-3 && dm.abs() < 1e-3);
        }
    }
}

/// Air along the chord: no lift and no normal force; only the zero-lift drag C_D0 along it.
#[test]
fn air_along_the_chord_gives_no_lift() {
    let c = Coefficients::at(1e4);
    let f = strip_force(Vector::X * -3.0, &flat(), 1e-3, RHO, &c, None);
    assert!(f.alpha.abs() < 1e-12);
    assert!(f.lift.length() < 1e-15, "lift {:?}", f.lift);
    assert!(f.drag.z.abs() < 1e-15 && f.drag.y.abs() < 1e-15);
    let expect = 0.5 * RHO * 9.0 * 1e-3 * c.c_d0;
    assert!((f.drag.length() - expect).abs() < 1e-12 * expect.max(1.0));
    assert!(f.drag.x < 0.0, "drag goes with the air");
}

/// Spanwise air does not load a strip.
#[test]
fn spanwise_air_is_removed() {
    let c = Coefficients::at(1e4);
    let f = strip_force(Vector::Y * 5.0, &flat(), 1e-3, RHO, &c, None);
    assert_eq!(f.drag.length() + f.lift.length(), 0.0);
    let g = strip_force(Vector::new(0.0, 5.0, 2.0), &flat(), 1e-3, RHO, &c, None);
    let h = strip_force(Vector::new(0.0, 0.0, 2.0), &flat(), 1e-3, RHO, &c, None);
    assert!((g.drag - h.drag).length() < 1e-15);
}

/// Downstroke and upstroke on a wing whose trailing edge lags by 20 deg: the angle of attack
/// is 70 deg, drag opposes the motion, lift points forward (to the leading edge), and the
/// resultant pushes the membrane away from the side the air comes from.
#[test]
fn directions_on_up_and_downstroke_and_a_pitched_chord() {
    let c = Coefficients::at(1e4);
    let beta = 20f64.to_radians();
    // Downstroke: the wing moves down, the air comes from below, the trailing edge lags up.
    let down = strip_force(Vector::Z * 4.0, &pitched(beta), 1e-3, RHO, &c, None);
    // Upstroke: the wing moves up, the trailing edge lags down.
    let up = strip_force(Vector::Z * -4.0, &pitched(-beta), 1e-3, RHO, &c, None);
    for (f, sign, frame) in [(down, 1.0, pitched(beta)), (up, -1.0, pitched(-beta))] {
        assert!(
            (f.alpha.to_degrees() - 70.0).abs() < 1e-9,
            "alpha {}",
            f.alpha.to_degrees()
        );
        assert!(f.drag.z * sign > 0.0, "drag along the air");
        assert!(f.drag.x.abs() < 1e-15);
        assert!(
            f.lift.x > 0.0,
            "lift to the leading edge (forward): {:?}",
            f.lift
        );
        assert!(
            f.lift.dot(f.drag).abs() < 1e-15,
            "lift perpendicular to drag"
        );
        let total = f.drag + f.lift;
        assert!(
            total.dot(frame.normal) * sign > 0.0,
            "pushes away from the air's side"
        );
        // Magnitudes: Eqs. (13)-(14) at 70 deg.
        let q = 0.5 * RHO * 16.0 * 1e-3;
        let a = 70f64.to_radians();
        assert!((f.drag.length() - q * c.drag(a)).abs() < 1e-12);
        assert!((f.lift.length() - q * c.lift(a)).abs() < 1e-12);
    }
    // The paper's mode holds the coefficients at 70 deg whatever the pitch.
    let flat_down = strip_force(
        Vector::Z * 4.0,
        &flat(),
        1e-3,
        RHO,
        &c,
        Some(70f64.to_radians()),
    );
    assert!((flat_down.drag.length() - down.drag.length()).abs() < 1e-12);
    assert!(
        flat_down.alpha.to_degrees() > 89.999,
        "the geometry still reports 90 deg"
    );
}

/// Mirror-symmetric robot: left and right wings lift the same within 0.1 %.
#[test]
fn left_and_right_lift_agree() {
    let m = model(BENCH, &["sim.duration_s=0.5"]);
    let r = run(&m);
    let metrics = brb::analysis::metrics::bench(&m, &r, 0.4, 0.0);
    println!(
        "lift {:.5} N, left/right - 1 = {:+.2e} %",
        metrics.mean_lift_n, metrics.lift_asymmetry_pct
    );
    assert!(metrics.mean_lift_n > 0.0);
    assert!(metrics.lift_asymmetry_pct.abs() < 0.1);
}

/// 20 strips against 80: mean lift within 1 %, frequency within 0.5 %.
#[test]
fn twenty_strips_are_converged() {
    let lift = |n: usize| {
        let m = model(BENCH, &["sim.duration_s=0.6", &format!("aero.strips={n}")]);
        let r = run(&m);
        brb::analysis::metrics::bench(&m, &r, 0.4, 0.0)
    };
    let (a, b) = (lift(20), lift(80));
    let dl = a.mean_lift_n / b.mean_lift_n - 1.0;
    let df = a.flap_frequency_hz / b.flap_frequency_hz - 1.0;
    println!(
        "20 strips: {:.5} N, {:.4} Hz; 80 strips: {:.5} N, {:.4} Hz ({:+.3} %, {:+.3} %)",
        a.mean_lift_n,
        a.flap_frequency_hz,
        b.mean_lift_n,
        b.flap_frequency_hz,
        100.0 * dl,
        100.0 * df
    );
    assert!(dl.abs() < 0.01);
    assert!(df.abs() < 0.005);
}

/// The wing loads the probes report are the forces the stage applied: each wing's moment is
/// the sum of its strips' forces at their centres of pressure (aft of the quarter chord in
/// the robot file), and the wrench kept for the air's work is that same load about the
/// loaded body's centre of mass. Checked mid-stroke on the feathering wing with the tie on,
/// in a head wind so that the tied strips on the clamped fuselage are loaded too.
#[test]
fn reported_wing_loads_are_the_applied_strip_forces() {
    let m = model(
        BENCH,
        &["wing.hindwing_tie=true", "aero.wind_m_s=[-2.5, 0, 0.9]"],
    );
    assert!(m.aero.strips.iter().any(|s| s.tied) && m.aero.strips.iter().any(|s| !s.tied));
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    while sim.t < 0.03 {
        sim.step().unwrap();
    }
    // Once more on the state at hand, so that the bodies' centres of mass are the stage's.
    sim.aero.apply(&m, &mut sim.world, sim.t);
    let bodies = sim.world.bodies();
    let mut on_fuselage = (Vector::ZERO, Vector::ZERO);
    let fus_com = bodies[sim.world.fuselage].center_of_mass();
    for (i, side) in sim.world.sides.iter().enumerate() {
        let loads = &sim.aero.loads[i];
        let (mut force, mut moment) = (Vector::ZERO, Vector::ZERO);
        let (mut wing_f, mut wing_tau) = (Vector::ZERO, Vector::ZERO);
        let wing_com = bodies[side.wing].center_of_mass();
        for (strip, f) in m.aero.strips.iter().zip(&sim.aero.strips[i]) {
            let load = f.drag + f.lift;
            force += load;
            moment += f.point.cross(load);
            if strip.tied {
                on_fuselage.0 += load;
                on_fuselage.1 += (f.point - fus_com).cross(load);
            } else {
                wing_f += load;
                wing_tau += (f.point - wing_com).cross(load);
            }
        }
        assert!(force.length() > 1e-3, "no load mid-stroke: {force:?}");
        let close = close_enough;
        assert!(close(loads.force, force), "{:?} vs {force:?}", loads.force);
        assert!(
            close(loads.moment_o, moment),
            "{:?} vs {moment:?}",
            loads.moment_o
        );
        let (f, tau) = sim.aero.wrenches[i];
        assert!(close(f, wing_f) && close(tau, wing_tau), "wing wrench {i}");
    }
    let (f, tau) = sim.aero.wrenches[2];
    assert!(on_fuselage.0.length() > 0.0);
    assert!(close_enough(f, on_fuselage.0) && close_enough(tau, on_fuselage.1));
}

fn close_enough(a: Vector, b: Vector) -> bool {
    (a - b).length() <= 1e-9 * (1.0 + b.length())
}

/// The centre-of-pressure laws, as fractions of the chord behind the leading edge: the
/// quarter chord; Dickinson et al.'s 0.05 + 0.82 alpha / pi (0.05 c edge-on, 0.46 c
/// broadside); the flat plate's quarter chord edge-on to mid-chord broadside.
#[test]
fn centre_of_pressure_laws_hold_their_limits() {
    use brb::model::CentreOfPressure::*;
    use brb::sim::aero::centre_of_pressure_aft_of_quarter_chord as aft;
    let x_cp = |law, deg: f64| 0.25 + aft(law, deg.to_radians(), 1.0);
    for deg in [0.0, 30.0, 70.0, 90.0] {
        assert_eq!(x_cp(QuarterChord, deg), 0.25);
    }
    assert!((x_cp(Dickinson, 0.0) - 0.05).abs() < 1e-12);
    assert!((x_cp(Dickinson, 90.0) - 0.46).abs() < 1e-12);
    assert!((x_cp(FlatPlate, 0.0) - 0.25).abs() < 1e-12);
    assert!((x_cp(FlatPlate, 90.0) - 0.5).abs() < 1e-12);
    assert!((x_cp(FlatPlate, 70.0) - (0.25 + 0.25 * 70.0 / 90.0)).abs() < 1e-12);
}

/// Crossflow drag on a cylinder piece: the hand value broadside, nothing along the axis, and
/// only the crossflow part of a yawed flow.
#[test]
fn crossflow_drag_on_a_rod_is_the_hand_value() {
    use brb::sim::aero::crossflow_drag;
    let (d, l, cd) = (3e-3, 0.25, 1.2);
    let f = crossflow_drag(Vector::new(0.0, 0.0, -3.0), Vector::X, d, l, RHO, cd);
    let hand = 0.5 * RHO * cd * d * l * 9.0;
    assert!(
        (f - Vector::new(0.0, 0.0, -hand)).length() < 1e-15,
        "{f:?} vs {hand}"
    );
    assert_eq!(
        crossflow_drag(Vector::new(4.0, 0.0, 0.0), Vector::X, d, l, RHO, cd),
        Vector::ZERO
    );
    // Yawed 30 deg off the axis: the crossflow is U sin 30 deg, normal to the axis.
    let u = 2.0;
    let yawed = Vector::new(
        u * 30f64.to_radians().cos(),
        0.0,
        u * 30f64.to_radians().sin(),
    );
    let f = crossflow_drag(yawed, Vector::X, d, l, RHO, cd);
    let un = u * 0.5;
    assert!((f - Vector::new(0.0, 0.0, 0.5 * RHO * cd * d * l * un * un)).length() < 1e-15);
}

/// The body's parts in a steady vertical wind on the clamped bench (no wing loads): the
/// stage's total is the sum of the hand values of the fuselage rod, the band and the fixed
/// abdomen's rod and rings, and the fuselage's moment about its centre of mass is that of
/// each part's load at its middle (a uniform load acts where the part is).
#[test]
fn body_drag_on_the_clamped_robot_is_the_hand_sum() {
    let w = 3.0;
    let m = model(
        "scenes/bench-fixed.toml",
        &[
            "aero.model=none",
            "aero.body_drag=true",
            "aero.wind_m_s=[0, 0, -3]",
        ],
    );
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    sim.step().unwrap();
    let cd = m.aero.body_cd;
    assert_eq!(m.aero.body.len(), 4, "rod, band, abdomen rod, rings");
    let mut hand = Vector::ZERO;
    let mut moment = Vector::ZERO;
    let frame = sim.world.frame();
    let com = sim.world.physics.bodies[sim.world.fuselage].center_of_mass();
    for e in &m.aero.body {
        // The wind across the part's axis, by hand: (0, 0, -w) less its share along it.
        let axis = (e.to - e.from).normalize();
        let across = Vector::new(w * axis.z * axis.x, 0.0, -w * (1.0 - axis.z * axis.z));
        let f = across * (0.5 * RHO * cd * e.diameter * (e.to - e.from).length() * across.length());
        hand += f;
        if e.on == brb::model::Carrier::Fuselage {
            let mid = frame.transform_point(0.5 * (e.from + e.to));
            moment += (mid - com).cross(f);
        }
    }
    let total = sim.aero.body_force;
    assert!(
        (total - hand).length() < 1e-12 * hand.length(),
        "{total:?} vs {hand:?}"
    );
    // The rod and the band are horizontal: their loads are vertical, acting at their middles.
    let fus = sim.aero.wrenches[2];
    assert!(
        (fus.1 - moment).length() < 1e-12 * moment.length(),
        "{:?} vs {moment:?}",
        fus.1
    );
    // Off, the same scene has no body drag at all.
    let off = model("scenes/bench-fixed.toml", &["aero.model=none"]);
    assert!(off.aero.body.is_empty());
}
