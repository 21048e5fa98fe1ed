//! Free flight: the free body's mechanics (mass and centre of mass, momentum, free fall,
//! mirror symmetry) and the flight metrics on synthetic tracks.

mod common;

use brb::analysis::flight::{FlightMetrics, Track};
use brb::rapier::prelude::Vector;
use common::{model, run};

const FLIGHT: &str = "scenes/flight-undulating.toml";

/// Table III and Section IV: 12 g in all, centre of mass d_c = 60 mm behind the nose with the
/// abdomen (fixed or undulating); without the rings it moves forward. The robot file's
/// values, as the paper-loads flights fly them: the flight scenes' fitted foremost point
/// (`scenes/fits/flight.toml`) moves the point d_c is measured from.
#[test]
fn mass_and_centre_of_mass_match_the_paper() {
    for (scene, expect_dc) in [
        ("scenes/paper-loads/flight-undulating.toml", Some(60.0)),
        ("scenes/paper-loads/flight-fixed.toml", Some(60.0)),
        ("scenes/paper-loads/flight-none.toml", None),
    ] {
        let m = model(scene, &[]);
        let sim = brb::sim::Simulation::new(&m).unwrap();
        let mass = brb::sim::probe::mass(&sim.world);
        let com = brb::sim::probe::centre_of_mass(&sim.world);
        let dc = (m.fuselage.nose_x - com.x) * 1e3;
        println!("{scene}: {:.3} g, d_c {dc:.2} mm", mass * 1e3);
        match expect_dc {
            Some(d) => {
                assert!((mass * 1e3 - 12.0).abs() < 0.12, "mass {} g", mass * 1e3);
                assert!((dc - d).abs() < 0.5, "d_c {dc} mm");
            }
            None => assert!(dc < 50.0 && (mass * 1e3 - 10.2).abs() < 0.12),
        }
    }
}

/// The fine solver: 1e-5 s, 0.2 deg, 4 substeps of 4 iterations.
const FINE: [&str; 4] = [
    "sim.dt_s=1e-5",
    "sim.max_crank_step_deg=0.2",
    "sim.substeps=4",
    "sim.pgs_iterations=4",
];
/// rapier's own integration, without the momentum stage.
const RAW: &str = "sim.conserve_momentum=false";

/// Largest change over 0.2 s, gravity and air off, of the centre of mass's velocity (m/s)
/// and of the angular momentum about it (kg m^2/s), and the release angular momentum.
fn momentum_drift(sets: &[&str]) -> (f64, f64, Vector) {
    // Released rigid, without the throw's beats: the angular momentum is the pitch rate's.
    let mut all = vec![
        "aero.model=none",
        "aero.body_drag=false",
        "sim.gravity_m_s2=0",
        "sim.duration_s=0.2",
        "flight.throw_s=0",
    ];
    all.extend_from_slice(sets);
    let m = model(FLIGHT, &all);
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    let v0 = brb::sim::probe::centre_of_mass_and_velocity(&sim.world).1;
    let l0 = brb::sim::probe::angular_momentum(&sim.world);
    let (mut dv, mut dl): (f64, f64) = (0.0, 0.0);
    while sim.t < m.sim.duration - 1e-12 {
        sim.step().unwrap();
        let v = brb::sim::probe::centre_of_mass_and_velocity(&sim.world).1;
        dv = dv.max((v - v0).abs().max_element());
        dl = dl.max((brb::sim::probe::angular_momentum(&sim.world) - l0).length());
    }
    println!("{sets:?}: release {v0:?} m/s, {l0:?} kg m^2/s; largest change {dv:.3e} m/s, {dl:.3e} kg m^2/s");
    (dv, dl, l0)
}

/// With gravity and the air off, only internal forces act (band, springs, joints): the
/// centre of mass keeps its release velocity and the angular momentum about it its release
/// value (-1.05e-4 kg m^2/s about y, the release pitch rate's). rapier's multibody conserves
/// both only to first order in its step (the dead-centre passages dominate); measured over
/// 0.2 s: 32 mm/s and 2.3e-5 kg m^2/s at the flight scenes' step (a fifth of the release
/// value, 15 deg/s of whole-body pitch rate, nose-up), 2.0 mm/s and 1.5e-6 with the fine
/// solver. The momentum stage (`sim.conserve_momentum`, on in the robot file) restores them
/// after every step: 1e-15 m/s and 4e-19 kg m^2/s.
#[test]
fn free_body_conserves_momentum() {
    let (dv, dl, l0) = momentum_drift(&[]);
    assert!(
        l0.y < 0.0 && l0.x.abs() < 1e-12 && l0.z.abs() < 1e-12,
        "{l0:?}"
    );
    assert!(dv < 1e-12, "velocity changed by {dv} m/s");
    assert!(dl < 1e-15, "angular momentum changed by {dl:e}");
    // rapier alone, to first order in the step.
    let (raw_dv, raw_dl, _) = momentum_drift(&[RAW]);
    let mut fine_raw = FINE.to_vec();
    fine_raw.push(RAW);
    let (fine_dv, fine_dl, _) = momentum_drift(&fine_raw);
    assert!(raw_dv < 0.04 && raw_dl < 3e-5, "{raw_dv} m/s, {raw_dl:e}");
    assert!(
        fine_dv < 0.005 && fine_dl < 2.5e-6,
        "{fine_dv} m/s, {fine_dl:e}"
    );
    assert!(
        fine_dv < 0.5 * raw_dv && fine_dl < 0.5 * raw_dl,
        "no convergence"
    );
}

/// In flight (gravity and air on) the momentum stage removes most of the flight scenes'
/// error: after 0.5 s the centre of mass is 7.6 mm from where the fine solver puts it, against
/// 18.4 mm without the stage; with the paper's air loads, which flap the wings harder, 6.6
/// against 40 mm (the fine solver itself moves 0.1 mm with it).
#[test]
fn momentum_stage_brings_the_flight_step_near_the_fine_solver() {
    for (scene, gain) in [
        (FLIGHT, 2.0),
        ("scenes/paper-loads/flight-undulating.toml", 3.0),
    ] {
        let end = |sets: &[&str]| {
            let mut all = vec!["sim.duration_s=0.5"];
            all.extend_from_slice(sets);
            let r = run(&model(scene, &all));
            Vector::from_array(r.samples.last().unwrap().com)
        };
        let fine = end(&FINE);
        let (on, raw) = (end(&[]), end(&[RAW]));
        let (e_on, e_raw) = ((on - fine).length(), (raw - fine).length());
        println!(
            "{scene} after 0.5 s: {:.1} mm with the momentum stage, {:.1} mm without",
            e_on * 1e3,
            e_raw * 1e3
        );
        assert!(e_on < 0.012, "{e_on} m");
        assert!(e_raw > gain * e_on, "{e_raw} m against {e_on} m");
    }
}

/// Unwound band, rigid wings, no air: the robot falls at g from its release until the first
/// part reaches the floor, and the flight ends there.
#[test]
fn passive_robot_falls_at_g_until_it_touches_the_floor() {
    let m = model(
        FLIGHT,
        &[
            "aero.model=none",
            "aero.body_drag=false",
            "band.turns_wound=0",
            "wing.feathering=false",
            "sim.dt_s=5e-5",
        ],
    );
    let r = run(&m);
    let g = m.sim.gravity;
    let s0 = r.samples[0];
    // The wings' springs snap them down from the upstroke: internal motion, which moves
    // the parts but not the centre of mass (up to the closures' small momentum error).
    for s in &r.samples {
        let z = s0.com[2] + s0.com_vel[2] * s.t - 0.5 * g * s.t * s.t;
        let vz = s0.com_vel[2] - g * s.t;
        assert!(
            (s.com[2] - z).abs() < 2e-3,
            "z {} vs {z} at {}",
            s.com[2],
            s.t
        );
        assert!(
            (s.com_vel[2] - vz).abs() < 0.02,
            "vz {} vs {vz} at {}",
            s.com_vel[2],
            s.t
        );
    }
    let end = r.end.clone().expect("the flight ends on the floor");
    let last = r.samples.last().unwrap();
    println!("{end:?}; centre of mass at {:.4} m", last.com[2]);
    assert!(matches!(end, brb::sim::ground::FlightEnd::Ground { .. }));
    // Released pitching nose-up, it lands on its tail or abdomen: the centre of mass is then
    // above the floor by less than the robot's reach from it (the tail, 0.2 m behind).
    assert!(last.com[2] > 0.0 && last.com[2] < 0.2);
}

/// 0.2 s of flight in still air, released without a pitch rate.
fn still_air_release() -> brb::sim::Run {
    let m = model(
        FLIGHT,
        &["sim.duration_s=0.2", "flight.release_pitch_rate_deg_s=0"],
    );
    run(&m)
}

/// A mirror-symmetric robot in still air: the wings stay mirror images. It does roll,
/// slowly, against the crank: the crank and the band's twist turn about
/// the body's x axis, and their angular momentum is given back by the rest of the robot (a
/// rubber-powered model's torque roll), so roll is bounded here, not zero.
#[test]
fn symmetric_robot_keeps_its_wings_mirrored() {
    let r = still_air_release();
    let max = |f: &dyn Fn(&brb::sim::probe::Sample) -> f64| {
        r.samples.iter().map(f).fold(0.0, f64::max).to_degrees()
    };
    let yaw = max(&|s| s.rpy[2].abs());
    let roll = max(&|s| s.rpy[0].abs());
    let wings = max(&|s| (s.theta_a[0] - s.theta_a[1]).abs());
    println!("over 0.2 s: |yaw| {yaw:.2e} deg, |roll| {roll:.3} deg, wings differ {wings:.2e} deg");
    assert!(wings < 0.05, "wings differ by {wings} deg");
    assert!(roll < 2.0, "roll {roll} deg");
}

/// The largest |roll| and |yaw| (deg) over 0.2 s of flight in still air, with `sets`.
fn roll_and_yaw(sets: &[&str]) -> (f64, f64) {
    let mut all = vec!["sim.duration_s=0.2", "flight.release_pitch_rate_deg_s=0"];
    all.extend_from_slice(sets);
    let r = run(&model(FLIGHT, &all));
    let max = |k: usize| {
        r.samples
            .iter()
            .map(|s| s.rpy[k].abs())
            .fold(0.0, f64::max)
            .to_degrees()
    };
    (max(0), max(2))
}

/// Mirror symmetry keeps roll and yaw at zero in still air. The robot as built is not
/// mirror-symmetric: its crank turns about x and its rod swings sideways, so it rolls
/// against them (the torque roll above) and yaws a little. With those parts made massless
/// (0.001 g each, and the band's twisted bundle 0.05 mm thin, so it carries no spin) the
/// robot is a mirror image of itself, and roll and yaw must stay within 0.1 deg; with their
/// masses back, it must roll by more than that, so the bound can see the crank.
#[test]
fn a_mirror_symmetric_robot_neither_rolls_nor_yaws() {
    let (roll, yaw) = roll_and_yaw(&[
        "crank.crank_mass_g=0.001",
        "crank.rod_mass_g=0.001",
        "band.bundle_radius_mm=0.05",
    ]);
    let (roll_built, yaw_built) = roll_and_yaw(&[]);
    println!(
        "over 0.2 s: mirror-symmetric |roll| {roll:.2e} / |yaw| {yaw:.2e} deg; as built {roll_built:.3} / {yaw_built:.3} deg"
    );
    assert!(roll < 0.1 && yaw < 0.1, "roll {roll} deg, yaw {yaw} deg");
    assert!(roll_built > 0.1, "as built, roll {roll_built} deg");
}

/// The metrics of known tracks: a straight glide with a pitch oscillation.
#[test]
fn flight_metrics_of_a_synthetic_glide() {
    let fs = 500.0;
    let n = 1501;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let tau = std::f64::consts::TAU;
    // 2.5 m/s forward, sinking 0.4 m/s; pitch -20 deg mean, 5 deg amplitude at 8 Hz, plus a
    // slow 1 Hz drift that the 4-20 Hz band must ignore; 8 wing beats per second.
    let pos: Vec<[f64; 3]> = t.iter().map(|t| [2.5 * t, 0.0, 1.9 - 0.4 * t]).collect();
    let pitch: Vec<f64> = t
        .iter()
        .map(|t| (-20.0 + 5.0 * (tau * 8.0 * t).sin() + 3.0 * (tau * 1.0 * t).sin()).to_radians())
        .collect();
    let m = FlightMetrics::of(&Track {
        t: &t,
        pos: &pos,
        pitch: &pitch,
    });
    assert!((m.airborne_s - 3.0).abs() < 1e-12);
    assert!((m.forward_distance_m - 7.5).abs() < 1e-9);
    assert!((m.mean_forward_speed_mps - 2.5).abs() < 1e-9);
    assert!((m.sink_rate_mps - 0.4).abs() < 1e-9);
    assert!(
        (m.pitch_mean_deg + 20.0).abs() < 0.1,
        "{}",
        m.pitch_mean_deg
    );
    // The band-pass's own gain at 8 Hz: 2nd-order Butterworth sections run twice each.
    let gain = (1.0 / (1.0 + (4.0f64 / 8.0).powi(4))) * (1.0 / (1.0 + (8.0f64 / 20.0).powi(4)));
    let rms = gain * 5.0 / 2f64.sqrt();
    assert!(
        (m.pitch_osc_rms_deg / rms - 1.0).abs() < 0.05,
        "{}",
        m.pitch_osc_rms_deg
    );
    // The beats come from the pitch oscillation, as in a motion-capture trial.
    for f in [m.flap_frequency_early_hz, m.flap_frequency_late_hz] {
        assert!((f - 8.0).abs() < 0.1, "{f}");
    }
}

/// The air load read off a flight's motion: on a path of constant acceleration a, the force
/// is m (a - g) everywhere, resolved against the path at the window's centre.
#[test]
fn loads_from_the_motion_of_a_known_path() {
    let (mass, g) = (0.012, 9.81);
    let (v0, acc) = (Vector::new(2.0, 0.5, -0.3), Vector::new(0.8, -0.2, -1.5));
    let t: Vec<f64> = (0..=300).map(|i| i as f64 * 0.01).collect();
    let pitch = -0.35;
    let trajectory = brb::analysis::flight::Trajectory {
        t: t.clone(),
        pos: t
            .iter()
            .map(|&t| (Vector::new(0.0, 0.0, 2.0) + v0 * t + 0.5 * acc * t * t).to_array())
            .collect(),
        vel: Vec::new(),
        rpy: t.iter().map(|_| [0.0, pitch, 0.0]).collect(),
    };
    let w = trajectory.loads(1.0, 1.5, mass, g).unwrap();
    let v = v0 + acc * 1.25;
    let force = mass * (acc + g * Vector::Z);
    let along = v.normalize();
    let up = (Vector::Z - along * along.z).normalize();
    let path = (-v.z).atan2(v.x.hypot(v.y));
    for (got, want) in [
        (w.speed_mps, v.length()),
        (w.lift_n, force.dot(up)),
        (w.thrust_n, force.dot(along)),
        (w.side_n, force.dot(along.cross(up))),
        (w.aoa_deg, (path - pitch).to_degrees()),
        (w.pitch_deg, pitch.to_degrees()),
    ] {
        assert!(
            (got - want).abs() < 1e-9 * want.abs().max(1.0),
            "{got} vs {want}"
        );
    }
    // Lift, thrust and side force are the whole force.
    let total = (w.lift_n.powi(2) + w.thrust_n.powi(2) + w.side_n.powi(2)).sqrt();
    assert!((total - force.length()).abs() < 1e-12);
    assert!(
        trajectory.loads(2.8, 3.3, mass, g).is_none(),
        "past the end"
    );
}

/// The windowed curves of a track whose wing-beat oscillation doubles halfway, from 8 Hz to
/// 6 Hz: each window sees its own half, the whole-flight RMS mixes them.
#[test]
fn pitch_oscillation_and_frequency_curves_follow_the_track() {
    let fs = 500.0;
    let n = 2001;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let tau = std::f64::consts::TAU;
    let pos: Vec<[f64; 3]> = t.iter().map(|t| [2.5 * t, 0.0, 1.9 - 0.4 * t]).collect();
    // The phase is continuous at 2 s, where amplitude and frequency change.
    let pitch: Vec<f64> = t
        .iter()
        .map(|&t| {
            let (amp, phase) = if t < 2.0 {
                (2.0, tau * 8.0 * t)
            } else {
                (4.0, tau * (16.0 + 6.0 * (t - 2.0)))
            };
            (-20.0 + amp * phase.sin()).to_radians()
        })
        .collect();
    let track = Track {
        t: &t,
        pos: &pos,
        pitch: &pitch,
    };
    let gain = |f: f64| (1.0 / (1.0 + (4.0 / f).powi(4))) * (1.0 / (1.0 + (f / 20.0).powi(4)));
    let osc = brb::analysis::flight::pitch_osc_curve(&track, 0.5, 0.1);
    let freq = brb::analysis::flight::flap_frequency_curve(&track, 0.5, 0.1);
    assert_eq!(osc.len(), 36);
    assert_eq!(freq.len(), osc.len());
    let mut checked = 0;
    for ((c, rms), (c2, f)) in osc.iter().zip(&freq) {
        assert_eq!(c, c2);
        // Windows clear of the change and of the filter's start-up at the ends.
        let (want_rms, want_f) = match *c {
            c if (0.5..=1.7).contains(&c) => (gain(8.0) * 2.0 / 2f64.sqrt(), 8.0),
            c if (2.3..=3.5).contains(&c) => (gain(6.0) * 4.0 / 2f64.sqrt(), 6.0),
            _ => continue,
        };
        assert!(
            (rms / want_rms - 1.0).abs() < 0.08,
            "{c} s: {rms} vs {want_rms}"
        );
        assert!((f - want_f).abs() < 0.5, "{c} s: {f} Hz vs {want_f}");
        checked += 1;
    }
    assert!(checked >= 24, "{checked} windows checked");
    let whole = FlightMetrics::of(&track).pitch_osc_rms_deg;
    let (lo, hi) = (osc[3].1, osc[30].1);
    assert!(whole > lo && whole < hi, "{lo} < {whole} < {hi}");
}

/// `flight.release_pitch_deg` releases the robot at that pitch (the motion-capture sign,
/// negative = nose up), its point D at the release height and its mechanism as at a level
/// release.
#[test]
fn release_pitch_sets_the_first_attitude() {
    let release = |sets: &[&str]| {
        let mut all = vec!["sim.duration_s=0.001", "flight.throw_s=0"];
        all.extend_from_slice(sets);
        let m = model(FLIGHT, &all);
        let sim = brb::sim::Simulation::new(&m).unwrap();
        (
            sim.sample(),
            sim.world.frame().translation,
            m.flight.release_height,
        )
    };
    let (a, d_a, h) = release(&[]);
    let (b, d_b, _) = release(&["flight.release_pitch_deg=-28"]);
    assert!(a.rpy[1].abs() < 1e-12, "level: {:?}", a.rpy);
    let pitch = b.rpy[1].to_degrees();
    assert!((pitch + 28.0).abs() < 1e-9, "pitched: {pitch} deg");
    assert!(
        b.rpy[0].abs() < 1e-12 && b.rpy[2].abs() < 1e-12,
        "{:?}",
        b.rpy
    );
    assert!((d_a.z - h).abs() < 1e-12 && (d_b - d_a).length() < 1e-12);
    for i in 0..2 {
        assert!((a.theta_a[i] - b.theta_a[i]).abs() < 1e-9);
    }
}

/// The robot without an abdomen, on the paper's loads, tumbles: its attitude against the path
/// is one continuous curve through the turns (no step above 15 deg between samples 2 ms
/// apart), where the Z-Y-X pitch folds back at the vertical and roll and yaw jump by 180 deg.
#[test]
fn a_tumble_is_continuous_in_the_path_attitude() {
    let m = model("scenes/paper-loads/flight-none.toml", &[]);
    let samples = run(&m).samples;
    let path_pitch: Vec<f64> = samples
        .iter()
        .map(|s| s.path_attitude[1].to_degrees())
        .collect();
    let turned = path_pitch.last().unwrap() - path_pitch[0];
    assert!(turned > 180.0, "it tumbles: {turned} deg");
    for (k, s) in samples.windows(2).enumerate() {
        for c in 0..3 {
            let step = (s[1].path_attitude[c] - s[0].path_attitude[c])
                .to_degrees()
                .abs();
            assert!(step < 15.0, "sample {k}, angle {c}: {step} deg");
        }
    }
    assert!(samples
        .iter()
        .all(|s| s.rpy[1].abs() <= std::f64::consts::FRAC_PI_2 + 1e-12));
    // It tumbles about its own y axis: roll and yaw against the path stay small.
    for s in &samples {
        assert!(
            s.path_attitude[0].to_degrees().abs() < 20.0,
            "{:?}",
            s.path_attitude
        );
        assert!(
            s.path_attitude[2].to_degrees().abs() < 20.0,
            "{:?}",
            s.path_attitude
        );
    }
}

/// The abdomen's extremity, which can end a flight on the floor, is the rings' aft edge on
/// the rod: `rod_end` from the pivot along the rod, where the rings' centre of mass lies at d5.
#[test]
fn the_abdomen_extremity_is_the_end_of_its_rod() {
    let m = model("scenes/flight-fixed.toml", &[]);
    let sim = brb::sim::Simulation::new(&m).unwrap();
    let w = &sim.world;
    let ab = &m.abdomen;
    let (_, end) = brb::sim::ground::extremities(&m, w)
        .into_iter()
        .find(|(name, _)| *name == "abdomen")
        .expect("an abdomen extremity");
    // The fixed abdomen sits at its rest angle in the robot frame.
    let want = w
        .frame()
        .transform_point(ab.pivot() + ab.rod_dir() * ab.rod_end());
    assert!((end - want).length() < 1e-12, "{end:?} vs {want:?}");
    let body = &w.physics.bodies[w.abdomen.unwrap()];
    let pivot = w.frame().transform_point(ab.pivot());
    assert!(((end - pivot).length() - ab.rod_end()).abs() < 1e-12);
    // The rings' centre of mass on the same line, d5 from the pivot.
    let com = body.center_of_mass();
    assert!(((com - pivot).length() - ab.d5).abs() < 1e-9);
    assert!((com - pivot).normalize().dot((end - pivot).normalize()) > 1.0 - 1e-12);
}

/// The pitch hold of a captive flight (`brb validate --hold-pitch`): the free body follows a
/// prescribed pitch, a ramp of 10 deg, within the wing beats' residual; the moments the
/// samples report act as reported (gravity acts at the centre of mass and everything else is
/// internal, so the air's and the servo's moments integrate to the change of the robot's
/// angular momentum: the wings' beat carries it to and fro by about 3e-4 N m s); the energy
/// balance counts the servo's work (the watch stays quiet); and the flight does not depend
/// on the servo's stiffness.
#[test]
fn pitch_hold_follows_its_pitch_and_takes_the_airs_moment() {
    let held = |servo_hz: f64| {
        let mut m = model(
            FLIGHT,
            &[
                "sim.duration_s=0.6",
                "flight.release_pitch_deg=-20",
                "flight.release_pitch_rate_deg_s=0",
            ],
        );
        m.flight.pitch_hold = Some(brb::model::PitchHold {
            t: vec![0.0, 0.2, 0.45],
            pitch: [-20.0f64, -20.0, -30.0].map(f64::to_radians).to_vec(),
            frequency_hz: servo_hz,
        });
        m
    };
    let m = held(20.0);
    let hold = m.flight.pitch_hold.clone().unwrap();
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    let pitch_momentum =
        |sim: &brb::sim::Simulation| -brb::sim::probe::angular_momentum(&sim.world).dot(Vector::Y);
    let (mut h0, mut moments, mut servo_size) = (0.0, 0.0, 0.0);
    let (mut miss_max, mut miss_sq, mut n) = (0.0f64, 0.0, 0usize);
    while sim.t < 0.6 - 1e-9 {
        let t0 = sim.t;
        sim.step().unwrap();
        let s = sim.sample();
        if t0 < 0.1 {
            h0 = pitch_momentum(&sim);
            continue;
        }
        let dt = sim.t - t0;
        moments += dt * (s.aero_pitch + s.hold_pitch);
        servo_size += dt * s.hold_pitch.abs();
        let miss = (s.rpy[1] - hold.at(s.t).0).abs().to_degrees();
        miss_max = miss_max.max(miss);
        miss_sq += miss * miss;
        n += 1;
    }
    let change = pitch_momentum(&sim) - h0;
    let miss_rms = (miss_sq / n as f64).sqrt();
    println!(
        "miss {miss_rms:.3} deg RMS, {miss_max:.3} deg at most; from 0.1 s the air's and the servo's moments give {moments:.4e} N m s, the angular momentum changed by {change:.4e} (the servo's {servo_size:.4e} in all)"
    );
    // A 20 Hz servo leaves the 8 Hz beats a rocking of about half a degree.
    assert!(
        miss_rms < 0.75 && miss_max < 1.5,
        "the hold misses its pitch"
    );
    assert!(
        (moments - change).abs() < 0.02 * servo_size,
        "the reported moments give {moments:.4e} N m s, the robot turned by {change:.4e}"
    );
    let r = run(&m);
    let (start, a, b) = (
        r.samples[0].com,
        r.samples.last().unwrap().com,
        run(&held(40.0)).samples.last().unwrap().com,
    );
    let apart = ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let flown = ((a[0] - start[0]).powi(2) + (a[2] - start[2]).powi(2)).sqrt();
    println!(
        "20 and 40 Hz servos end {:.3} mm apart after {flown:.3} m",
        1e3 * apart
    );
    assert!(
        apart < 2.5e-3 * flown,
        "the held flight depends on the servo: {apart:.4} m apart"
    );
}

/// `flight.throw_s`: the hand carries the robot from rest along a uniformly accelerated path
/// to the release state while the band, let go as the throw starts, drives the wings. At the
/// let-go, the clock's zero, the robot frame is where a release without a throw puts it, at
/// its pitch, moving at its velocity and pitch rate, within what the wing beats shake a 50 Hz
/// grip by (over throws of 0.17-0.23 s: 0.2 mm, 0.2 deg, 16 mm/s, and 17 deg/s, the beats'
/// second harmonic rocking the fuselage); the crank is turning, the band has unwound what the
/// throw's beats took, and the air's reference speed is the wings' since the throw began.
#[test]
fn a_throw_hands_over_the_release_state_with_the_wings_beating() {
    use brb::sim::hand::Throw;
    let throw_s = 0.2;
    let sets = [
        "flight.release_pitch_deg=-28",
        "flight.release_pitch_rate_deg_s=-40",
        "sim.duration_s=0.001",
    ];
    let mut plain_sets = sets.to_vec();
    plain_sets.push("flight.throw_s=0");
    let plain = model(FLIGHT, &plain_sets);
    let throw = format!("flight.throw_s={throw_s}");
    let mut thrown_sets = sets.to_vec();
    thrown_sets.push(&throw);
    let thrown = model(FLIGHT, &thrown_sets);

    // The path: at rest where it starts, half the release velocity half-way through, and the
    // release state at the let-go; the distance covered is the mean speed's.
    let release = Vector::new(0.0, 0.0, plain.flight.release_height);
    let path = Throw::new(&thrown.flight, release).unwrap();
    let v = thrown.flight.release_velocity;
    let q = thrown.flight.release_pitch_rate;
    let (start, v0, w0) = path.at(-throw_s);
    assert!(v0.length() == 0.0 && w0.length() == 0.0);
    assert!((start.translation - (release - v * (0.5 * throw_s))).length() < 1e-12);
    let (_, v_half, w_half) = path.at(-0.5 * throw_s);
    assert!((v_half - v * 0.5).length() < 1e-12 && (w_half.y - 0.5 * q).abs() < 1e-12);
    let (end, v1, w1) = path.at(0.0);
    assert!((end.translation - release).length() < 1e-12 && (v1 - v).length() < 1e-12);
    assert!((w1.y - q).abs() < 1e-12);

    let a = brb::sim::Simulation::new(&plain).unwrap();
    let b = brb::sim::Simulation::new(&thrown).unwrap();
    assert_eq!(b.t, 0.0);
    assert!(
        b.extrema.is_empty(),
        "the throw's strokes are not the flight's"
    );
    let (sa, sb) = (a.sample(), b.sample());
    let (fa, fb) = (a.world.frame(), b.world.frame());
    let moved = (fb.translation - fa.translation).length();
    let pitch = (sb.rpy[1] - sa.rpy[1]).to_degrees();
    let fus = &b.world.bodies()[b.world.fuselage];
    let dv = (fus.velocity_at_point(fb.translation) - v).length();
    let dq = (fus.angvel().y - q).to_degrees();
    println!(
        "let-go: frame {:.3} mm off, pitch {pitch:+.3} deg, velocity {:.1} mm/s, pitch rate {dq:+.2} deg/s; crank {:.1} rad/s, {:.3} turns left",
        moved * 1e3,
        dv * 1e3,
        b.world.crank_rate(),
        sb.turns_left
    );
    // The air's reference speed at the let-go is a mean speed of the wings at R2 since they
    // started beating at the throw's start (over the throw's cycles): positive, that of beats
    // at 7-8 Hz, and the Reynolds number inside Lee et al.'s laws.
    assert!(
        b.aero.u_ref > 1.0 && b.aero.u_ref < 10.0,
        "U_ref {} m/s",
        b.aero.u_ref
    );
    assert!(sb.reynolds > brb::sim::aero::RE_MIN, "Re {}", sb.reynolds);
    assert!(moved < 1e-3, "{moved} m");
    assert!(pitch.abs() < 0.5, "{pitch} deg");
    assert!(dv < 0.02, "{dv} m/s");
    assert!(dq.abs() < 20.0, "{dq} deg/s");
    // 0.2 s of beats at 7-8 Hz: the crank at speed, 1.2-1.8 turns gone.
    assert_eq!(a.world.crank_rate(), 0.0);
    assert!(b.world.crank_rate().abs() > std::f64::consts::TAU * 4.0);
    let gone = thrown.band.turns_wound - sb.turns_left;
    assert!(gone > 1.2 && gone < 1.8, "{gone} turns");
    // The energy balance over the throw, the hand's work in it: the band's work less the
    // air's and the loss's is the energy the mechanism keeps, the hand's the throw's speed.
    let e = b.thrown.expect("the throw's account");
    let w = e.work;
    let made = w.band + w.aero + w.loss + w.hand;
    let turned_over = w.band.abs() + w.aero.abs() + w.loss.abs() + w.hand.abs();
    println!("{e:?}");
    assert!(
        (e.energy_change - made).abs() < 0.01 * turned_over,
        "energy {:.5} J against the work {made:.5} J",
        e.energy_change
    );
    assert!(
        w.hand > 0.02 * turned_over,
        "the hand's work {:.5} J",
        w.hand
    );
    assert!(a.thrown.is_none());
}

/// The wing-beat frequency that `brb validate` and `brb fit` compare with a trial's is read
/// off the pitch band, as it must be off a trial's; on a simulated flight it must be the
/// crank's own: its revolutions a second, over those it completes in the window. The flights'
/// pitch carries a second harmonic about a third of the beat's size, which counting the band's
/// zero crossings (brb's way until session 19) read as a beat 10 % fast: 7.24 Hz over the
/// undulating flight's first third, where the crank turned 6.5-6.6 times a second.
#[test]
fn the_beat_read_off_the_pitch_is_the_cranks() {
    use brb::analysis::flight::Trajectory;
    for scene in [FLIGHT, "scenes/flight-fixed.toml"] {
        let r = run(&model(scene, &["sim.duration_s=1.2"]));
        let flown: Vec<_> = r.samples.iter().filter(|s| s.t >= 0.0).cloned().collect();
        let flight = Trajectory::of_samples(&flown);
        // The beats the crank makes: the times it completes each revolution, by linear
        // interpolation between samples, over the revolutions completed in the window.
        let tau = std::f64::consts::TAU;
        let turns: Vec<f64> = flown
            .windows(2)
            .filter(|w| (w[0].crank / tau).floor() != (w[1].crank / tau).floor())
            .map(|w| {
                let k = (w[1].crank / tau).floor().max((w[0].crank / tau).floor()) * tau;
                w[0].t + (w[1].t - w[0].t) * (k - w[0].crank) / (w[1].crank - w[0].crank)
            })
            .collect();
        let crank = |from: f64, to: f64| {
            let inside: Vec<f64> = turns
                .iter()
                .copied()
                .filter(|t| (from..=to).contains(t))
                .collect();
            (inside.len() - 1) as f64 / (inside[inside.len() - 1] - inside[0])
        };
        for (from, to) in [
            (0.0, 0.4),
            (0.1, 0.6),
            (0.2, 0.7),
            (0.4, 0.9),
            (0.6, 1.1),
            (0.7, 1.2),
            (0.0, 1.2),
        ] {
            let (read, turned) = (flight.flap_frequency_between(from, to), crank(from, to));
            println!("{scene} {from}-{to} s: pitch band {read:.3} Hz, crank {turned:.3} rev/s");
            assert!(
                (read / turned - 1.0).abs() < 0.03,
                "{scene} {from}-{to} s: {read} Hz read, the crank {turned} rev/s"
            );
        }
    }
}

/// A throw that lets go with the wings at the top of their stroke, the crank at a dead
/// centre and the loops' drift at its 20 um peak (the fixed robot from the undulating trial's
/// let-go, the throw started at crank 270 deg). The throw used to end on a sliver of a step
/// (2.3 us), after which the steps grew from it, and in those few-microsecond steps rapier
/// closed the drift at drift / dt: the kinetic energy went from 0.018 J to 0.054 J within
/// 33 us (+82 % in the first step) and the energy watch stopped the flight. The last two
/// steps of a throw are now equal: over the first 50 ms no step changes the kinetic energy
/// by more than 1 %, and the energy balance holds (the watch passes).
#[test]
fn a_let_go_at_a_dead_centre_throws_no_energy_into_the_mechanism() {
    let sets = [
        "flight.release_height_m=1.932",
        "flight.release_speed_m_s=1.697",
        "flight.release_climb_m_s=0.167",
        "flight.release_pitch_deg=-29.087",
        "flight.release_pitch_rate_deg_s=-40.08",
        "crank.start_deg=270",
    ];
    let m = model("scenes/flight-fixed.toml", &sets);
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    let start = sim.sample();
    // The state this test is about: the wings within 0.1 deg of their top stroke.
    assert!(
        (start.theta_a[0].to_degrees() - 49.9).abs() < 0.1,
        "{:?}",
        start.theta_a
    );
    let (mut most, mut before) = (0.0f64, start.kinetic);
    while sim.t < 0.05 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
        let now = sim.sample().kinetic;
        most = most.max((now / before - 1.0).abs());
        before = now;
    }
    println!(
        "largest change of kinetic energy in a step: {:.3} %",
        100.0 * most
    );
    assert!(
        most < 0.01,
        "a step changed the kinetic energy by {:.1} %",
        100.0 * most
    );
}
