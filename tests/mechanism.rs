//! The mechanism as rapier builds it: kinematics, hinge springs, energy, symmetry, drift.

mod common;

use brb::rapier::prelude::*;
use brb::sim::Simulation;
use brb::world::Builder;
use common::{model, run};
use std::path::Path;

mod oracle;

const BENCH: &str = "scenes/bench-undulating.toml";

/// The paper's design statement (Section III-A): +/-10 mm of slider travel gives a static
/// stroke of +50 / -37 deg. Checked on the exact kinematics and on the assembled rapier world.
#[test]
fn slider_travel_gives_the_papers_stroke() {
    let m = model(BENCH, &[]);
    let t = &m.thorax;
    let up = brb::model::linkage::theta_a_of_x(0.010, t.l1, t.l2, t.l3, t.d1)
        .unwrap()
        .to_degrees();
    let down = brb::model::linkage::theta_a_of_x(-0.010, t.l1, t.l2, t.l3, t.d1)
        .unwrap()
        .to_degrees();
    assert!((up - 49.9).abs() < 0.2, "theta_A(+10 mm) = {up}");
    assert!((down + 36.6).abs() < 0.2, "theta_A(-10 mm) = {down}");
    // Eq. (6) forward and the inverse agree.
    let x = brb::model::linkage::x_of_theta_a(up.to_radians(), t.l1, t.l2, t.l3, t.d1).unwrap();
    assert!((x - 0.010).abs() < 1e-9, "x(theta_A) = {x}");

    // The rapier world assembled at the crank's top and bottom dead centres.
    for (deg, slider_mm, theta) in [(0.0, 10.0, 49.9), (180.0, -10.0, -36.6)] {
        let m = model(BENCH, &[&format!("crank.start_deg={deg}")]);
        let sim = Simulation::new(&m).unwrap();
        let s = sim.sample();
        assert!(
            (s.slider * 1e3 - slider_mm).abs() < 1e-6,
            "slider {} mm at {deg} deg",
            s.slider * 1e3
        );
        for side in 0..2 {
            let a = s.theta_a[side].to_degrees();
            assert!(
                (a - theta).abs() < 0.2,
                "theta_A[{side}] = {a} at crank {deg} deg"
            );
        }
        assert!(s.loop_drift < 1e-9, "assembled with drift {}", s.loop_drift);
    }
}

/// A hinge loaded by a known static torque settles at deflection torque/K: both kinds of
/// hinge, the multibody spring (A, B, feathering, abdomen) and the explicit pair across a
/// loop closure (C).
#[test]
fn static_deflection_is_torque_over_k() {
    let k = 1.57e-3;
    let tau = 2.0e-4;
    for explicit in [false, true] {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        physics.integration_parameters.dt = 1e-4;
        let mut b = Builder::new(&mut physics);
        let base = b.physics.insert_body(RigidBodyBuilder::fixed().build());
        let mp = MassProperties::new(Vector::new(0.0, 0.01, 0.0), 1e-3, Vector::splat(1e-7));
        let plate = b.body(Pose::IDENTITY, mp);
        if explicit {
            b.hinge("free", base, plate, Vector::ZERO, Vector::X, 0.0, 0.0);
            b.closure_spring("C", base, plate, Vector::X, k);
        } else {
            b.hinge("A", base, plate, Vector::ZERO, Vector::X, k, 0.0);
        }
        let (_, hinges, _, _) = b.finish();
        // Damping only to let it settle; it does no work at rest.
        let (mb, _) = physics
            .multibody_joints
            .get_mut(MultibodyJointHandle(plate.0))
            .unwrap();
        mb.damping_mut().fill(2e-5);
        for _ in 0..20000 {
            let rb = &mut physics.bodies[plate];
            rb.reset_torques(false);
            rb.add_torque(Vector::X * tau, true);
            for h in &hinges {
                h.apply_explicit(&mut physics.bodies);
            }
            physics.step();
        }
        let hinge = hinges.iter().find(|h| h.k > 0.0).unwrap();
        let d = hinge.deflection(&physics.bodies);
        let expected = tau / k;
        assert!(
            ((d - expected) / expected).abs() < 0.005,
            "explicit={explicit}: deflection {d} rad, torque/K = {expected} rad"
        );
    }
}

/// The band's work goes into kinetic, gravitational and spring energy, the air and the
/// band's own loss: the balance closes within 1 % of the band's work over 1 s, with the lumped
/// drag on a rigid wing, with the blade elements on the feathering wing, and with no air at all
/// (the band's loss the only sink; without it too the mechanism runs away, docs/accuracy.md).
#[test]
fn band_work_balances_energy_and_dissipation() {
    for sets in [
        &["aero.model=quadratic", "wing.feathering=false"][..],
        &["aero.model=blade"][..],
        &["aero.model=none", "wing.feathering=false"][..],
    ] {
        let mut sets = sets.to_vec();
        sets.push("sim.duration_s=1.0");
        let m = model(BENCH, &sets);
        let r = run(&m);
        let (a, b) = (r.samples[0], *r.samples.last().unwrap());
        let stored = b.mechanical_energy() - a.mechanical_energy();
        let error = stored - b.band_work - b.aero_work - b.loss_work;
        println!(
            "{sets:?}: band work {:.5} J, air {:.5} J, band loss {:.5} J, stored {:.5} J: imbalance {:.3} %",
            b.band_work,
            b.aero_work,
            b.loss_work,
            stored,
            100.0 * error / b.band_work
        );
        assert!(b.band_work > 0.1, "band work {}", b.band_work);
        assert!(b.loss_work < 0.0);
        if sets.contains(&"aero.model=none") {
            assert_eq!(b.aero_work, 0.0);
        } else {
            assert!(b.aero_work < 0.0);
        }
        assert!(
            error.abs() < 0.01 * b.band_work,
            "{sets:?}: imbalance {:.3} %",
            100.0 * error / b.band_work
        );
    }
}

/// With every loss off (no air, no band loss) the band's work goes into kinetic,
/// gravitational and spring energy alone. The band is wound one turn at 2 mN m, so that its
/// 6.3 mJ leave the mechanism coasting at about 14 Hz, a flapping rate the robot knows
/// (wound 80 turns at 0.03 N m and nothing to take the energy out, it runs away to hundreds
/// of beats a second: docs/accuracy.md). Rapier's velocity-level loop
/// closures lose energy at first order in the step, mostly where the crank whips through
/// its dead centres: the imbalance must halve with the crank step and fall below 1 % of the
/// band's work over 1 s at 0.01 deg; the frequency there must agree with the oracle's, which
/// has no closures, within 0.2 %.
#[test]
fn loss_free_energy_balance_converges_with_the_step() {
    let sets = [
        "aero.model=none",
        "wing.feathering=false",
        "band.damping_mnm_s_per_rad=0",
        "band.turns_wound=1",
        "band.torque_curve=[[0.0, 0.0], [1.0, 0.002]]",
        "sim.duration_s=1.0",
        // The crank's step is what halves; the longest step stays short enough not to bind.
        "sim.dt_s=5e-5",
    ];
    let curve_work = 0.5 * 0.002 * std::f64::consts::TAU;
    let steps = [0.04, 0.02, 0.01];
    let runs: Vec<(f64, f64)> = std::thread::scope(|scope| {
        let handles: Vec<_> = steps
            .iter()
            .map(|deg| {
                scope.spawn(move || {
                    let step = format!("sim.max_crank_step_deg={deg}");
                    let mut sets = sets.to_vec();
                    sets.push(&step);
                    let m = model("scenes/bench-fixed.toml", &sets);
                    let r = run(&m);
                    let (a, b) = (r.samples[0], *r.samples.last().unwrap());
                    assert!(
                        (b.band_work - curve_work).abs() < 1e-3 * curve_work,
                        "band work {} J, the curve's {curve_work} J",
                        b.band_work
                    );
                    assert_eq!((b.aero_work, b.loss_work), (0.0, 0.0));
                    let error = b.mechanical_energy() - a.mechanical_energy() - b.band_work;
                    let f = brb::analysis::metrics::bench(&m, &r, 1.0, 0.0).flap_frequency_hz;
                    (error / b.band_work, f)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (deg, (e, f)) in steps.iter().zip(&runs) {
        println!(
            "{deg} deg: imbalance {:+.3} % of the band's work, {f:.4} Hz",
            100.0 * e
        );
    }
    for pair in runs.windows(2) {
        let (coarse, fine) = (pair[0].0, pair[1].0);
        assert!(
            coarse < 0.0 && fine < 0.0 && coarse / fine > 1.6,
            "halving the crank step took the imbalance from {coarse:.3e} to {fine:.3e}"
        );
    }
    let (finest, f) = runs[2];
    assert!(finest.abs() < 0.01, "imbalance {:.3} %", 100.0 * finest);

    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = brb::scene::load(Path::new("scenes/bench-fixed.toml"), &sets)
        .unwrap()
        .scene;
    let o = oracle::Oracle::new(&scene);
    let f_oracle = oracle::metrics(&o.run(1.0, 1e-6, 1e-5), 1.0).flap_frequency_hz;
    println!("oracle {f_oracle:.4} Hz");
    assert!(
        ((f - f_oracle) / f_oracle).abs() < 0.002,
        "brb {f} Hz, oracle {f_oracle} Hz"
    );
}

/// Mirror-symmetric robot, symmetric motion; the closures stay closed.
#[test]
fn wings_move_symmetrically_and_loops_stay_closed() {
    let m = model(BENCH, &["sim.duration_s=1.0"]);
    let r = run(&m);
    let worst = r
        .samples
        .iter()
        .map(|s| (s.theta_a[0] - s.theta_a[1]).abs())
        .fold(0.0, f64::max)
        .to_degrees();
    assert!(
        worst < 0.05,
        "left-right theta_A differs by up to {worst} deg"
    );
    let drift = r.samples.iter().map(|s| s.loop_drift).fold(0.0, f64::max);
    assert!(drift < 20e-6, "loop drift up to {} um", drift * 1e6);
}
