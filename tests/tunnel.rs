//! `brb tunnel`: the clamped robot in a steady wind. The loads it reports are checked against
//! the blade-element equations summed by hand on wings that do not move, and its trim and
//! neutral point against polars with known answers.

mod common;

use brb::commands::tunnel::{self, Point, TunnelOptions};
use brb::rapier::prelude::*;
use brb::sim::aero::Coefficients;
use common::model;
use std::path::PathBuf;

const BENCH: &str = "scenes/bench-fixed.toml";
const SPEED: f64 = 2.6;
/// The band unwound, no weight, rigid wings, a fixed U_ref: the wings stay at the crank's
/// top dead centre (maximum upstroke) and the air's load is steady. The dead centre is an
/// unstable rest under the load: the crank creeps off it (0.007 deg by 0.04 s, 5 deg by
/// 0.2 s), so the run is short.
const STILL: [&str; 7] = [
    "band.turns_wound=0.001",
    "sim.gravity_m_s2=0",
    "wing.feathering=false",
    "aero.u_ref_m_s=2.6",
    "sim.duration_s=0.06",
    // The wings give a little under the wind's first push; the fine step lets them settle
    // to within the 0.1 % asked (at 5e-4 s: 0.16 % at -10 deg).
    "sim.dt_s=5e-5",
    "sim.max_crank_step_deg=0.2",
];

/// Eqs. (13)-(14), (19)-(20) on each strip of a flat wing held still in the wind U(-cos a, 0,
/// sin a), each strip's force at its centre of pressure (the Dickinson law of the robot file),
/// summed by hand: the z force and the pitching moment about the centre of mass.
fn by_hand(m: &brb::model::Model, theta_a: f64, com: Vector, aoa: f64) -> (f64, f64) {
    let w = &m.wing;
    let wind = SPEED * Vector::new(-aoa.cos(), 0.0, aoa.sin());
    let lee = Coefficients::at(w.cbar * SPEED / m.aero.nu);
    // `aero.lift_scale` and `aero.drag_scale` multiply Lee et al.'s lift and drag laws.
    let c = Coefficients {
        a_l: m.aero.lift_scale * lee.a_l,
        a_d: m.aero.drag_scale * lee.a_d,
        c_d0: m.aero.drag_scale * lee.c_d0,
    };
    let (mut fz, mut pitch) = (0.0, 0.0);
    for sign in [1.0, -1.0] {
        for s in &m.aero.strips {
            // The tied root stays at the rest pose; the rest of the wing is flapped up by theta_A.
            let flap = if s.tied { 0.0 } else { theta_a };
            let rot = Rotation::from_axis_angle(sign * Vector::X, flap);
            let (d, th) = (w.dihedral, sign);
            let span = rot * Vector::new(0.0, th * d.cos(), d.sin());
            let normal = rot * Vector::new(0.0, -th * d.sin(), d.cos());
            let chord = -Vector::X;
            let root = Vector::new(w.spar_x, sign * m.thorax.d1, m.thorax.h);
            let u = wind - span * wind.dot(span);
            let alpha = u.dot(normal).abs().atan2(u.dot(chord).abs());
            let q = 0.5 * m.aero.rho * u.length_squared() * s.chord * s.dr;
            let drag = u.normalize() * q * c.drag(alpha);
            let n_s = if u.dot(normal) >= 0.0 {
                normal
            } else {
                -normal
            };
            let lift_dir = (n_s - u.normalize() * n_s.dot(u.normalize())).normalize();
            let lift = lift_dir * q * c.lift(alpha);
            let x_cp = 0.05 + 0.82 * alpha / std::f64::consts::PI;
            let point = root + span * s.r + chord * (x_cp * s.chord);
            let f = drag + lift;
            fz += f.z;
            pitch -= (point - com).cross(f).y;
        }
    }
    (fz, pitch)
}

/// With the paper's coefficients, and with the lift and the drag scaled apart (as
/// `scenes/fitted-loads.toml` scales both).
#[test]
fn still_wings_carry_the_blade_element_loads_summed_by_hand() {
    for scales in [[1.0, 1.0], [0.43, 0.7]] {
        still_wings_by_hand(&[
            format!("aero.lift_scale={}", scales[0]),
            format!("aero.drag_scale={}", scales[1]),
        ]);
    }
}

fn still_wings_by_hand(scales: &[String]) {
    let mut sets: Vec<String> = STILL.iter().map(|s| s.to_string()).collect();
    sets.extend_from_slice(scales);
    let opts = TunnelOptions {
        scene: PathBuf::from(BENCH),
        sets: sets.clone(),
        speed: SPEED,
        aoa_deg: (-10.0, 30.0, 3),
        settle: 0.5,
        ..Default::default()
    };
    let t = tunnel::run(&opts).unwrap();
    let m = model(BENCH, &sets.iter().map(String::as_str).collect::<Vec<_>>());
    let sim = brb::sim::Simulation::new(&m).unwrap();
    let com = brb::sim::probe::centre_of_mass(&sim.world);
    let theta_a = sim
        .world
        .hinge_deflection("A", sim.world.sides[0].wing_base);
    assert!(
        theta_a.to_degrees() > 45.0,
        "theta_A {}",
        theta_a.to_degrees()
    );
    assert!(m.aero.strips.iter().any(|s| s.tied));
    for p in &t.points {
        assert_eq!(p.cycles, 0, "the wings flapped at {} deg", p.aoa_deg);
        let (fz, pitch) = by_hand(&m, theta_a, com, p.aoa_deg.to_radians());
        println!(
            "{:+.0} deg: F_z {:.5} N (by hand {fz:.5}), pitch {:+.4} mN m (by hand {:+.4})",
            p.aoa_deg,
            p.normal_force_n,
            p.pitch_nm * 1e3,
            pitch * 1e3
        );
        assert!((p.normal_force_n - fz).abs() < 1e-3 * fz.abs().max(0.01));
        assert!((p.pitch_nm - pitch).abs() < 1e-3 * pitch.abs().max(1e-3));
    }
}

fn polar(aoa_deg: f64, pitch_nm: f64, normal_force_n: f64) -> Point {
    Point {
        aoa_deg,
        lift_n: normal_force_n,
        thrust_n: 0.0,
        normal_force_n,
        forward_force_n: 0.0,
        pitch_nm,
        trim_shift_mm: pitch_nm / normal_force_n * 1e3,
        flap_frequency_hz: 8.0,
        cycles: 4,
    }
}

/// Linear polars with a known trim and a known point of the incremental force: a moment
/// M = k (a - a0) from a normal force F = F0 + s a acting d behind the centre of mass has
/// k = -d s, so the neutral point is d behind it.
#[test]
fn trim_and_neutral_point_of_linear_polars() {
    let m = model(BENCH, &[]);
    for (a0, d) in [(12.0, 0.015), (25.0, -0.02)] {
        let s = 0.005; // N per degree
        let points: Vec<Point> = (0..6)
            .map(|i| {
                let a = -10.0 + 10.0 * i as f64;
                polar(a, -d * s * (a - a0), 0.01 + s * a)
            })
            .collect();
        let com_x = -0.05;
        let t = tunnel::reduce(&m, SPEED, com_x, 0.012, points);
        let trim = t.trim_aoa_deg.unwrap();
        assert!((trim - a0).abs() < 1e-9, "trim {trim} vs {a0}");
        assert!(
            (t.static_margin_mm - d * 1e3).abs() < 1e-9,
            "{}",
            t.static_margin_mm
        );
        assert_eq!(t.pitch_stiffness_nm_per_rad < 0.0, d > 0.0);
        let np = (m.fuselage.nose_x - com_x + d) * 1e3;
        assert!((t.neutral_point_mm - np).abs() < 1e-9);
        assert!((t.static_margin_cbar - d / m.wing.cbar).abs() < 1e-12);
    }
}

/// A moment curve with a hump, M = c - k (a - a1)^2, crosses zero twice: first on its rising
/// side (unstable), then on its falling side (stable), at a1 -/+ sqrt(c / k).
#[test]
fn a_humped_moment_curve_has_an_unstable_and_a_stable_trim() {
    let m = model(BENCH, &[]);
    let (c, k, a1) = (2e-3, 2e-6, 35.0);
    let points: Vec<Point> = (0..71)
        .map(|i| {
            let a = i as f64;
            polar(a, c - k * (a - a1).powi(2), 0.01 + 0.005 * a)
        })
        .collect();
    let t = tunnel::reduce(&m, SPEED, -0.05, 0.012, points);
    let half = (c / k).sqrt();
    assert_eq!(t.trims.len(), 2, "{:?}", t.trims);
    for (trim, (at, stable)) in t.trims.iter().zip([(a1 - half, false), (a1 + half, true)]) {
        // Linear interpolation on a 1-degree grid of a parabola.
        assert!((trim.aoa_deg - at).abs() < 0.01, "{} vs {at}", trim.aoa_deg);
        assert_eq!(trim.stable, stable);
        // dM/da = -2 k (a - a1) per degree, over the bracketing degree.
        let slope = -2.0 * k * (trim.aoa_deg - a1) / 1f64.to_radians();
        assert!(
            (trim.pitch_stiffness_nm_per_rad - slope).abs() < 0.02 * slope.abs(),
            "{} vs {slope}",
            trim.pitch_stiffness_nm_per_rad
        );
    }
    assert_eq!(t.trim_aoa_deg, Some(t.trims[0].aoa_deg));
}

/// `--trim-at`: the robot's centre of mass moved up and forward by what the tunnel reports
/// for a height (through the fuselage body's own centre of mass) trims it at that angle, with
/// the stiffness it reported; the air's loads do not change.
#[test]
fn the_centre_of_mass_reported_for_a_trim_trims_there() {
    let scene = "scenes/flight-fixed.toml";
    let opts = |sets: Vec<String>, trim_at: Option<f64>| TunnelOptions {
        scene: PathBuf::from(scene),
        sets,
        speed: SPEED,
        aoa_deg: (20.0, 40.0, 3),
        duration: Some(0.7),
        settle: 0.5,
        trim_at,
        heights_mm: (-20.0, 20.0, 2),
        ..Default::default()
    };
    let before = tunnel::run(&opts(vec![], Some(30.0))).unwrap();
    let rows = &before.centre_of_mass_for_trim;
    assert_eq!(rows.len(), 2);
    let m = model(scene, &[]);
    // The robot as built, level at the origin: a flight scene's simulation would first
    // throw it.
    let built = |m: &brb::model::Model| {
        brb::world::World::build(m, brb::rapier::prelude::Pose::IDENTITY).unwrap()
    };
    let com = |m: &brb::model::Model| brb::sim::probe::centre_of_mass(&built(m));
    let robot = brb::sim::probe::mass(&built(&m));
    let share = robot / (m.fuselage.mass + m.fuselage.band_mass);
    for row in rows {
        let sets = vec![
            format!(
                "fuselage.com_behind_nose_mm={}",
                m.fuselage.com_behind_nose * 1e3 - row.forward_mm * share
            ),
            format!(
                "fuselage.com_height_mm={}",
                m.fuselage.com_height * 1e3 + row.up_mm * share
            ),
        ];
        let moved = model(scene, &sets.iter().map(String::as_str).collect::<Vec<_>>());
        let shift = (com(&moved) - com(&m)) * 1e3;
        assert!(
            (shift.x - row.forward_mm).abs() < 1e-6,
            "{shift:?} vs {row:?}"
        );
        assert!((shift.z - row.up_mm).abs() < 1e-6, "{shift:?} vs {row:?}");
        let after = tunnel::run(&opts(sets, None)).unwrap();
        // The robot's bodies sit elsewhere, so the same motion is computed in other
        // coordinates, and 0.7 s of flapping grows that roundoff: to 4e-10 of the normal
        // force with the loads of a turning strip (`scenes/turning-loads/`), under 1e-12 N
        // with the flight scenes' own. Any physical change is orders above either.
        let (p, q) = (&before.points, &after.points);
        for (p, q) in p.iter().zip(q) {
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-3);
            assert!(
                same(q.normal_force_n, p.normal_force_n),
                "the air changed: {} N against {} N",
                q.normal_force_n,
                p.normal_force_n
            );
            assert!(
                same(q.forward_force_n, p.forward_force_n),
                "the air changed: {} N against {} N",
                q.forward_force_n,
                p.forward_force_n
            );
        }
        println!(
            "up {:+.0} mm, forward {:+.2} mm: 30 deg {:+.3} -> {:+.6} mN m; stiffness {:+.3} mN m/rad reported, {:+.3} flown",
            row.up_mm,
            row.forward_mm,
            p[1].pitch_nm * 1e3,
            q[1].pitch_nm * 1e3,
            row.pitch_stiffness_nm_per_rad * 1e3,
            (q[2].pitch_nm - q[0].pitch_nm) / 20f64.to_radians() * 1e3
        );
        assert!(
            q[1].pitch_nm.abs() < 1e-3 * p[1].pitch_nm.abs(),
            "{} N m",
            q[1].pitch_nm
        );
        let flown = (q[2].pitch_nm - q[0].pitch_nm) / 20f64.to_radians();
        assert!(
            (flown - row.pitch_stiffness_nm_per_rad).abs() < 1e-9,
            "{flown} vs {}",
            row.pitch_stiffness_nm_per_rad
        );
    }
    // The two heights need different forward moves: the wings' forward force acts above.
    assert!((rows[1].forward_mm - rows[0].forward_mm).abs() > 1.0);
}

#[test]
fn bad_ranges_are_refused() {
    // The last: more angles than memory holds (an abort before it was refused).
    for spec in [
        "10:0:5",
        "0:10",
        "0:10:1",
        "a:10:5",
        "0:nan:5",
        "0:10:100000000000",
    ] {
        let parsed = tunnel::parse_spaced("--aoa", spec);
        let refused = match parsed {
            Err(_) => true,
            Ok(aoa_deg) => tunnel::run(&TunnelOptions {
                scene: PathBuf::from(BENCH),
                speed: SPEED,
                aoa_deg,
                settle: 0.5,
                ..Default::default()
            })
            .is_err(),
        };
        assert!(refused, "{spec} was accepted");
    }
    // --trim-at needs points either side of it, and heights as the angles are given.
    for (trim_at, heights_mm) in [
        (0.0, (-20.0, 20.0, 3)),
        (10.0, (-20.0, 20.0, 3)),
        (f64::NAN, (-20.0, 20.0, 3)),
        (5.0, (20.0, -20.0, 3)),
        (5.0, (0.0, 10.0, 1)),
        (5.0, (0.0, 10.0, 100_000_000_000)),
    ] {
        let refused = tunnel::run(&TunnelOptions {
            scene: PathBuf::from(BENCH),
            speed: SPEED,
            aoa_deg: (0.0, 10.0, 3),
            settle: 0.5,
            trim_at: Some(trim_at),
            heights_mm,
            ..Default::default()
        });
        assert!(
            matches!(refused, Err(brb::commands::Error::Usage(_))),
            "--trim-at {trim_at} with {heights_mm:?} was accepted"
        );
    }
}

/// The moment is taken about the robot's centre of mass: moved forward by the shift the
/// tunnel reports for an angle (through the fuselage body's own centre of mass, which
/// carries the rod, the posts and the band), the clamped robot trims at that angle.
#[test]
fn moving_the_centre_of_mass_by_the_trim_shift_trims_there() {
    let scene = "scenes/flight-fixed.toml";
    let opts = |sets: Vec<String>| TunnelOptions {
        scene: PathBuf::from(scene),
        sets,
        speed: SPEED,
        aoa_deg: (20.0, 30.0, 2),
        duration: Some(0.7),
        settle: 0.5,
        ..Default::default()
    };
    let before = tunnel::run(&opts(vec![])).unwrap();
    let p = &before.points[1];
    assert!(
        p.pitch_nm.abs() > 1e-4,
        "already trimmed at 30 deg: {}",
        p.pitch_nm
    );
    let m = model(scene, &[]);
    let built = brb::world::World::build(&m, brb::rapier::prelude::Pose::IDENTITY).unwrap();
    let robot = brb::sim::probe::mass(&built);
    let fuselage_body = m.fuselage.mass + m.fuselage.band_mass;
    let moved = m.fuselage.com_behind_nose * 1e3 - p.trim_shift_mm * robot / fuselage_body;
    let after = tunnel::run(&opts(vec![format!("fuselage.com_behind_nose_mm={moved}")])).unwrap();
    let q = &after.points[1];
    println!(
        "30 deg: {:+.3} mN m with d_c {:.2} mm; shift {:.2} mm; {:+.5} mN m with d_c {:.2} mm",
        p.pitch_nm * 1e3,
        before.dc_mm,
        p.trim_shift_mm,
        q.pitch_nm * 1e3,
        after.dc_mm
    );
    assert!((before.dc_mm - after.dc_mm - p.trim_shift_mm).abs() < 1e-6);
    assert!(
        (q.normal_force_n - p.normal_force_n).abs() < 1e-12,
        "the air changed"
    );
    assert!(
        q.pitch_nm.abs() < 1e-3 * p.pitch_nm.abs(),
        "{} N m",
        q.pitch_nm
    );
}

/// `--strips`: each strip's share (both wings, the tied root strips included) is taken over
/// the point's own samples and about the same centre of mass, so the shares of the normal
/// force, the forward force and the moment, with the body's (the flight scene's body drag),
/// add up to the point's.
#[test]
fn strip_shares_add_up_to_the_point() {
    let t = tunnel::run(&TunnelOptions {
        scene: PathBuf::from("scenes/flight-undulating.toml"),
        speed: SPEED,
        aoa_deg: (0.0, 30.0, 2),
        duration: Some(0.7),
        settle: 0.5,
        strips: true,
        ..Default::default()
    })
    .unwrap();
    let n = model("scenes/flight-undulating.toml", &[])
        .aero
        .strips
        .len();
    assert_eq!(t.strips.len(), 2 * (n + 1));
    for p in &t.points {
        let shares: Vec<_> = t.strips.iter().filter(|s| s.aoa_deg == p.aoa_deg).collect();
        assert_eq!(shares.len(), n + 1);
        let body = shares.iter().find(|s| s.body).expect("the body's share");
        // The body drag on the rod, the band and the abdomen: crossflow drag, so across the
        // body, pushed up once the wind crosses it from below; a few per cent of the load.
        assert!(
            body.normal_force_n.abs() < 0.1 * p.normal_force_n.abs(),
            "{} N",
            body.normal_force_n
        );
        assert!(
            p.aoa_deg < 10.0 || body.normal_force_n > 0.0,
            "{} N",
            body.normal_force_n
        );
        let sum = |f: &dyn Fn(&&tunnel::StripShare) -> f64| shares.iter().map(f).sum::<f64>();
        let (sa, ca) = p.aoa_deg.to_radians().sin_cos();
        let fx = p.lift_n * sa + p.thrust_n * ca;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-3);
        assert!(
            close(sum(&|s| s.normal_force_n), p.normal_force_n),
            "{}",
            p.aoa_deg
        );
        assert!(close(sum(&|s| s.forward_force_n), fx), "{}", p.aoa_deg);
        assert!(close(sum(&|s| s.pitch_nm), p.pitch_nm), "{}", p.aoa_deg);
        assert_eq!(shares.iter().filter(|s| s.tied).count(), 2);
    }
}
