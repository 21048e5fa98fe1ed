//! The slider-force probes against work balances, and `brb bench-study` on a short run.

mod common;

use brb::rapier::prelude::*;
use brb::sim::Simulation;
use brb::world::World;
use common::model;

/// Kinetic plus gravitational energy of some bodies.
fn energy(world: &World, bodies: &[RigidBodyHandle], g: f64) -> f64 {
    bodies
        .iter()
        .map(|h| {
            let rb = &world.bodies()[*h];
            let mp = &rb.mass_properties().local_mprops;
            let w_local = rb.rotation().inverse() * rb.angvel();
            let iw = mp.reconstruct_inertia_matrix() * w_local;
            0.5 * rb.mass() * rb.linvel().length_squared()
                + 0.5 * w_local.dot(iw)
                + rb.mass() * g * rb.center_of_mass().z
        })
        .sum()
}

/// The abdomen hinge's spring energy.
fn abdomen_spring(world: &World) -> f64 {
    world
        .hinges
        .iter()
        .filter(|h| h.name == "abdomen")
        .map(|h| {
            let d = h.deflection(world.bodies());
            0.5 * h.k * d * d
        })
        .sum()
}

/// F1 and F2 are the constraint forces of the loop closures at D, read from rapier's impulses.
/// Their scaling (impulse of the last substep over the substep) is checked on two work
/// balances along the run from release, at two substep counts:
/// - crank + rod: band work + loss work - (work of the rod on the slider, sum F1 dz) =
///   change of the crank's and rod's kinetic and gravitational energy (the slider moves only
///   along z, so only F1 works at D);
/// - abdomen: -(work of the abdomen on the slider, sum F2 dz) = change of the abdomen's
///   kinetic, gravitational and hinge-spring energy (the slot's force is normal to the rod,
///   the slip along it, so the force does the same work on both sides).
#[test]
fn slider_forces_balance_the_work_of_the_crank_and_the_abdomen() {
    for (substeps, duration) in [(4, 0.08), (2, 0.04)] {
        let m = model(
            "scenes/bench-undulating.toml",
            &[
                "band.turns_wound=1000",
                "band.torque_curve=[[0,0],[0.001,0.03],[1000,0.03]]",
                &format!("sim.substeps={substeps}"),
            ],
        );
        let g = m.sim.gravity;
        let mut sim = Simulation::new(&m).unwrap();
        // rapier fills the bodies' world mass properties (centre of mass) at the first step:
        // the balances start after it.
        sim.step().unwrap();
        let crank_rod = [sim.world.crank, sim.world.rod];
        let abdomen = [sim.world.abdomen.unwrap()];
        let e_crank0 = energy(&sim.world, &crank_rod, g);
        let e_abd0 = energy(&sim.world, &abdomen, g) + abdomen_spring(&sim.world);
        let mut prev = sim.sample();
        let input0 = prev.band_work + prev.loss_work;
        let (mut w1, mut w2) = (0.0, 0.0);
        let (mut err1, mut scale1, mut err2, mut scale2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut f1_max = 0.0f64;
        while sim.t < duration {
            sim.step().unwrap();
            let s = sim.sample();
            let dz = s.slider - prev.slider;
            w1 += s.slider_f1 * dz;
            w2 += s.slider_f2 * dz;
            assert!((s.slider_f3 - s.slider_f1 - s.slider_f2).abs() < 1e-12);
            f1_max = f1_max.max(s.slider_f1.abs());
            let input = s.band_work + s.loss_work - input0;
            let d_crank = energy(&sim.world, &crank_rod, g) - e_crank0;
            err1 = err1.max((input - w1 - d_crank).abs());
            scale1 = scale1.max(w1.abs());
            let d_abd = energy(&sim.world, &abdomen, g) + abdomen_spring(&sim.world) - e_abd0;
            err2 = err2.max((-w2 - d_abd).abs());
            scale2 = scale2.max(d_abd.abs());
            prev = s;
        }
        eprintln!(
            "substeps {substeps}: F1 up to {f1_max:.3} N; rod work {scale1:.4e} J, balance error {err1:.3e} J; abdomen energy swing {scale2:.4e} J, balance error {err2:.3e} J"
        );
        // A wrong substep factor would miss by 2x or 4x; a sign error by twice the work.
        assert!(
            err1 < 0.005 * scale1,
            "crank balance off by {err1:e} J of {scale1:e} J at {substeps} substeps"
        );
        assert!(
            err2 < 0.03 * scale2,
            "abdomen balance off by {err2:e} J of {scale2:e} J at {substeps} substeps"
        );
        // The rod pushes at about the band torque over the crank length (Eq. 4: F = tau/l5).
        assert!(f1_max > 0.5 * 0.03 / m.crank.l5, "F1 at most {f1_max} N");
    }
}

/// The study end to end on a short run with a reduced sweep: every file, the summary's rows,
/// numbers from the runs.
#[test]
fn bench_study_writes_its_tables_and_plots() {
    let out = common::temp_dir("study");
    let _ = std::fs::remove_dir_all(&out);
    let opts = brb::commands::study::StudyOptions {
        out: out.clone(),
        duration: Some(0.2),
        torques: vec![0.02, 0.04],
        jobs: Some(2),
        progress: false,
        ..Default::default()
    };
    let variants = brb::commands::study::variants(&opts);
    // The sweep, the reference torque added, and the three comparisons.
    assert_eq!(variants.len(), 6, "{variants:#?}");
    let report = brb::commands::study::run(&opts).unwrap_or_else(|e| panic!("{e}"));
    for f in &report.files {
        let p = out.join(f);
        let len = std::fs::metadata(&p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .len();
        assert!(len > 100, "{} has {len} bytes", p.display());
        if f.ends_with(".png") {
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{f}");
        }
    }
    for name in [
        "theta_a_torques.png",
        "theta_a_hinges.png",
        "theta_d_vs_theta_a.png",
        "slider_forces.png",
        "theta_a_undulation.png",
        "lift_undulation.png",
        "moments.png",
        "bench-study.md",
        "bench-study.json",
    ] {
        assert!(report.files.iter().any(|f| f == name), "{name} missing");
    }
    // No temporary file left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.contains(".tmp"), "left {name}");
    }
    let sweep = &report.torque_sweep;
    assert_eq!(
        sweep.iter().map(|s| s.torque_nm).collect::<Vec<_>>(),
        [0.02, 0.03, 0.04]
    );
    assert!(sweep[0].flap_frequency_hz < sweep[2].flap_frequency_hz);
    assert!(report.hinges.frequency_change_pct.is_finite());
    assert!(report.undulation.lift_change_pct.is_finite());
    assert!(report.abdomen_phase.correlation_theta_d_theta_a.is_finite());
    assert!(report.slider_forces.f2_n.rms > 0.0);
    assert!(report.slider_forces.f1_n.downstroke_median < 0.0);
    // The JSON holds the same numbers; the Markdown has the summary table.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench-study.json")).unwrap())
            .unwrap();
    assert_eq!(
        json["hinges"]["frequency_change_pct"].as_f64().unwrap(),
        report.hinges.frequency_change_pct
    );
    assert_eq!(json["torque_sweep"].as_array().unwrap().len(), 3);
    let md = std::fs::read_to_string(out.join("bench-study.md")).unwrap();
    assert!(md.contains("| quantity | paper | brb |"));
    for row in &report.summary {
        assert!(md.contains(&row.brb), "{} not in the table", row.brb);
    }
    assert!(md.contains("+16.85 %") && md.contains("+3.4 %"));
    let _ = std::fs::remove_dir_all(&out);
}
