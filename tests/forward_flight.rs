//! Forward-flight aerodynamics: the regime law's two limits, the flat plate it tends to, the
//! bench unchanged under it, the membrane's added mass and its give.

mod common;

use brb::model::added_mass;
use brb::model::plate::plate_normal_cd;
use brb::rapier::prelude::*;
use brb::sim::aero::{flapping_share, give, strip_force, Coefficients, StripForce, StripFrame};
use common::{model, run};

const RHO: f64 = 1.225;

/// A flapping wing in still air: the share is exactly 1 and the blend is exactly Lee et al.'s
/// coefficients, whatever the plate's; a strip carried by the free stream alone: exactly 0
/// and exactly the plate's.
#[test]
fn regime_law_gives_each_measurement_in_its_own_limit() {
    let span = Vector::Y;
    let lee = Coefficients::at(1e4);
    let plate = Coefficients::plate(plate_normal_cd(4.5), lee.c_d0);
    let flap = Vector::new(0.3, 0.0, -4.0);
    let beta = flapping_share(flap, Vector::ZERO, span);
    assert_eq!(beta, 1.0);
    assert_eq!(lee.blend(plate, beta), lee);
    let beta = flapping_share(Vector::ZERO, Vector::new(-3.0, 0.5, 0.2), span);
    assert_eq!(beta, 0.0);
    assert_eq!(lee.blend(plate, beta), plate);
    // Spanwise air counts for neither; equal speeds across the span share half and half.
    let half = flapping_share(
        Vector::new(0.0, 7.0, 2.0),
        Vector::new(-2.0, -1.0, 0.0),
        span,
    );
    assert!((half - 0.5).abs() < 1e-15, "{half}");
}

/// The translating law is a separated flat plate: its resultant (without skin friction) lies
/// along the plate's normal, so drag / lift = tan alpha as Ortiz, Rival & Wood (2015)
/// measured, with C_N = C_N90 sin alpha; and C_N90 is White's Table 7.3 at its rows.
#[test]
fn translating_coefficients_are_a_flat_plates() {
    for (ar, cd) in [(1.0, 1.18), (5.0, 1.2), (10.0, 1.3), (20.0, 1.5)] {
        assert!((plate_normal_cd(ar) - cd).abs() < 1e-12, "AR {ar}");
    }
    assert!((plate_normal_cd(1e9) - 2.0).abs() < 1e-6);
    assert!(plate_normal_cd(3.0) > 1.18 && plate_normal_cd(3.0) < 1.2);
    let cn90 = 1.2;
    let p = Coefficients::plate(cn90, 0.0);
    for deg in [5.0f64, 20.0, 31.0, 45.0, 70.0, 89.0] {
        let a = deg.to_radians();
        let cn = cn90 * a.sin();
        assert!((p.lift(a) - cn * a.cos()).abs() < 1e-12, "{deg} deg");
        assert!((p.drag(a) - cn * a.sin()).abs() < 1e-12, "{deg} deg");
        assert!((p.drag(a) / p.lift(a) - a.tan()).abs() < 1e-9 * a.tan());
    }
}

/// The bench has no free stream: with the regime law selected its run is the paper's, every
/// sample to 1e-9 relative (in fact to the bit: the flapping share is exactly 1).
#[test]
fn bench_is_unchanged_under_the_regime_law() {
    let sets = ["sim.duration_s=0.3"];
    let paper = run(&model("scenes/bench-undulating.toml", &sets));
    let regime = run(&model(
        "scenes/bench-undulating.toml",
        &[
            sets[0],
            "aero.coefficients=\"regime\"",
            "aero.centre_of_pressure=\"regime\"",
        ],
    ));
    assert_eq!(paper.samples.len(), regime.samples.len());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12);
    let mut loaded = 0;
    for (p, r) in paper.samples.iter().zip(&regime.samples) {
        for (a, b) in [
            (p.crank, r.crank),
            (p.theta_a[0], r.theta_a[0]),
            (p.feather[1], r.feather[1]),
            (p.theta_d, r.theta_d),
            (p.lift_n[0], r.lift_n[0]),
            (p.drag_n[1], r.drag_n[1]),
            (p.aero_pitch, r.aero_pitch),
        ] {
            assert!(close(a, b), "t = {}: {a} vs {b}", p.t);
        }
        loaded += (p.lift_n[0] > 1e-3) as usize;
    }
    assert!(loaded > paper.samples.len() / 2, "the wings were loaded");
}

/// The wing frame of side `sign` at the reference pose, by hand: the spar at the dihedral,
/// the chord towards -x, the membrane's normal.
fn frame(w: &brb::model::WingModel, sign: f64) -> (Vector, Vector, Vector) {
    let (s, c) = w.dihedral.sin_cos();
    (
        Vector::new(0.0, sign * c, s),
        -Vector::X,
        Vector::new(0.0, -sign * s, c),
    )
}

/// The fold's tensor about the root, read along the flapping axis, is the strips' added mass
/// times the square of their lever, sum (pi/4) rho c^2 dr r^2 by the strips themselves; and
/// along the membrane's normal (a rotation in its own plane) it is zero.
#[test]
fn added_inertia_is_the_strips_added_mass_on_their_levers() {
    let m = model("scenes/bench-fixed.toml", &[]);
    let w = &m.wing;
    let (e_r, e_s, e_n) = frame(w, 1.0);
    let j = added_mass::wing_inertia(w, RHO, 0.0, e_r, e_s, e_n);
    let n = 4000;
    let dr = w.l6 / n as f64;
    let (mut mass, mut flap) = (0.0, 0.0);
    for i in 0..n {
        let r = (i as f64 + 0.5) * dr;
        let dm = added_mass::strip_mass(RHO, w.chord(r), dr);
        mass += dm;
        // Turning about x moves every chordwise point of the strip along the normal at r.
        flap += dm * r * r;
    }
    let jx = Vector::X.dot(j * Vector::X);
    assert!((jx - flap).abs() < 1e-3 * flap, "{jx} vs {flap}");
    assert!(e_n.dot(j * e_n).abs() < 1e-12 * jx);
    assert!((added_mass::wing_mass(w, RHO, 0.0) - mass).abs() < 1e-3 * mass);
    // The robot file's membrane: about 1.7 g of air per wing, about 1.8 I_wing about the axis.
    assert!((1.5e-3..2.0e-3).contains(&mass), "{mass} kg");
    assert!(
        (1.5..2.1).contains(&(jx / w.i_wing)),
        "{} I_wing",
        jx / w.i_wing
    );
}

/// The fold reaches rapier: the wing body's inertia about its flapping axis through the spar
/// root, as rapier holds it, grows by the hand value of the air's, and its mass (its weight)
/// does not change. The robot is built at maximum upstroke, so the axis is the body's x.
#[test]
fn added_mass_is_in_the_wing_bodys_inertia() {
    let about_axis = |added: bool| {
        let m = model(
            "scenes/bench-fixed.toml",
            &[&format!("aero.added_mass={added}")],
        );
        let sim = brb::sim::Simulation::new(&m).unwrap();
        let side = sim.world.sides[0];
        let rb = &sim.world.bodies()[side.wing];
        let props = rb.mass_properties().local_mprops;
        let i_com = props.reconstruct_inertia_matrix();
        // The flapping axis through the joint's anchor: the wing base's hinge A on x.
        let root = rb
            .position()
            .inverse_transform_point(sim.world.frame().transform_point(Vector::new(
                m.wing.spar_x,
                side.sign * m.thorax.d1,
                m.thorax.h,
            )));
        let d = props.local_com - root;
        let x = rb.position().rotation.inverse() * Vector::X;
        let parallel = props.mass() * (d.length_squared() - d.dot(x).powi(2));
        (x.dot(i_com * x) + parallel, props.mass())
    };
    let ((plain, m0), (heavy, m1)) = (about_axis(false), about_axis(true));
    let m = model("scenes/bench-fixed.toml", &[]);
    let w = &m.wing;
    let (e_r, e_s, e_n) = frame(w, 1.0);
    let from = if w.hindwing_tie { w.tie_span } else { 0.0 };
    let added = Vector::X.dot(added_mass::wing_inertia(w, RHO, from, e_r, e_s, e_n) * Vector::X);
    assert!(
        (plain - w.i_wing).abs() < 1e-3 * w.i_wing,
        "{plain} vs I_wing {}",
        w.i_wing
    );
    assert!(
        ((heavy - plain) - added).abs() < 1e-6 * added,
        "{} vs {added}",
        heavy - plain
    );
    assert_eq!(m0, m1);
}

/// The point of the regime law: with no factor on either measured law, the clamped robot's
/// lift at the undulating trial's speeds and angles of attack (`brb validate`'s six windows)
/// is the trial's m (a - g) within 20 % on the mean, where Lee et al.'s revolving-wing
/// coefficients alone give about twice it.
#[test]
fn regime_loads_carry_the_trials_lift() {
    let dir = common::temp_dir("regime-loads");
    let mean_ratio = |scene: &str| {
        let out = common::brb([
            "validate",
            scene,
            "--mocap",
            "assets/mocap/undulating.csv",
            "--no-record",
            "--json",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", common::stderr(&out));
        let j: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
        let windows = j["loads"].as_array().unwrap();
        assert!(windows.len() >= 5);
        let ratios: Vec<f64> = windows
            .iter()
            .map(|w| {
                w["model"]["lift_n"].as_f64().unwrap() / w["trial"]["lift_n"].as_f64().unwrap()
            })
            .collect();
        ratios.iter().sum::<f64>() / ratios.len() as f64
    };
    let regime = mean_ratio("scenes/flight-undulating.toml");
    assert!(
        (0.8..1.2).contains(&regime),
        "model / trial lift {regime:.3}"
    );
    let revolving = mean_ratio("scenes/paper-loads/flight-undulating.toml");
    assert!(revolving > 1.5, "the paper's coefficients: {revolving:.3}");
}

/// The explicit added mass (`aero.added_mass_translation`) against its hand value. The whole
/// robot accelerated at a known rate (every body's velocity stepped between two calls of the
/// stage) meets -sum m_a (n . a) n over every strip, tied or free, with m_a = (pi/4) rho c^2
/// dr and n the strip's normal (its wing's, or for the tied root the frame's). A wing turned
/// about its spar root at a known angular acceleration meets -sum m_a n (n . (alpha x rho))
/// over its free strips, rho from the root to the strip's mid-chord, with no moment about the
/// root: that moment is the fold's, in the wing's inertia.
#[test]
fn explicit_added_mass_is_the_strips_air_times_their_acceleration() {
    use brb::sim::aero::wing_frame;
    let m = model(
        "scenes/flight-undulating.toml",
        &["aero.added_mass_translation=true"],
    );
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    let dt = 1e-6;
    let set = |sim: &mut brb::sim::Simulation, v: &dyn Fn(RigidBodyHandle) -> (Vector, Vector)| {
        for h in sim.world.bodies.clone() {
            let (lin, ang) = v(h);
            let rb = &mut sim.world.physics.bodies[h];
            rb.set_linvel(lin, false);
            rb.set_angvel(ang, false);
        }
    };
    let at_rest = |_| (Vector::ZERO, Vector::ZERO);
    let strips = |sim: &brb::sim::Simulation, i: usize| {
        let side = sim.world.sides[i];
        let bodies = sim.world.bodies();
        let wing = wing_frame(&m.wing, side.sign, bodies[side.wing].rotation());
        let tie = wing_frame(&m.wing, side.sign, bodies[sim.world.fuselage].rotation());
        m.aero.strips.iter().map(move |s| {
            let n = if s.tied { tie.normal } else { wing.normal };
            let rho = wing.span * s.r + wing.chord * (0.5 * s.chord);
            (added_mass::strip_mass(RHO, s.chord, s.dr), n, rho, s.tied)
        })
    };

    // Heave, surge and sideslip at once.
    let a = Vector::new(-3.0, 1.0, 20.0);
    set(&mut sim, &at_rest);
    sim.aero.apply(&m, &mut sim.world, 0.0);
    set(&mut sim, &|_| (a * dt, Vector::ZERO));
    sim.aero.apply(&m, &mut sim.world, dt);
    let want: Vector = (0..2)
        .flat_map(|i| strips(&sim, i).collect::<Vec<_>>())
        .map(|(m_a, n, _, _)| n * (-m_a * n.dot(a)))
        .sum();
    let got = sim.aero.added_mass_force;
    assert!(
        (got - want).length() < 1e-6 * want.length(),
        "{got} vs {want}"
    );
    // It resists the acceleration, and at most with all 3.4 g of the air (the wings are
    // built at full upstroke, 50 deg from level, so much less of it here).
    let air = 2.0 * added_mass::wing_mass(&m.wing, RHO, 0.0);
    assert!(want.dot(a) < 0.0, "{want}");
    assert!(want.length() < air * a.length(), "{want}, {air} kg");

    // The left wing alone, turning about its spar root, its root held still.
    let mut sim = brb::sim::Simulation::new(&m).unwrap();
    let alpha = Vector::new(150.0, -20.0, 40.0);
    let side = sim.world.sides[0];
    let root = sim.world.bodies()[side.wing].translation();
    let lever = root - sim.world.bodies()[side.wing].center_of_mass();
    set(&mut sim, &at_rest);
    sim.aero.apply(&m, &mut sim.world, 0.0);
    let omega = alpha * dt;
    set(&mut sim, &|h| {
        if h == side.wing {
            (-omega.cross(lever), omega)
        } else {
            (Vector::ZERO, Vector::ZERO)
        }
    });
    sim.aero.apply(&m, &mut sim.world, dt);
    let want: Vector = strips(&sim, 0)
        .filter(|s| !s.3)
        .map(|(m_a, n, rho, _)| n * (-m_a * n.dot(alpha.cross(rho))))
        .sum();
    let got = sim.aero.added_mass_force;
    assert!(
        (got - want).length() < 1e-6 * want.length(),
        "{got} vs {want}"
    );
    // Its moment about the root: the air's on the still-wing blade elements, nothing else.
    let (f, about_com) = sim.aero.wrenches[0];
    let about_root = about_com - lever.cross(f);
    assert!(
        about_root.length() < 1e-9 * want.length() * m.wing.l6,
        "{about_root}"
    );
}

/// The explicit added mass needs the fold: alone it would be half of one load.
#[test]
fn explicit_added_mass_without_the_fold_is_refused() {
    let out = common::brb([
        "check",
        "scenes/flight-undulating.toml",
        "--set",
        "aero.added_mass=false",
        "--set",
        "aero.added_mass_translation=true",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", common::stderr(&out));
    assert!(common::stderr(&out).contains("aero.added_mass_translation"));
}

/// The membrane's give on one strip against its hand value. A separated flat plate with its
/// force at the quarter chord has the moment (c/4) q A (C_N90 + C_D0) sin(alpha - delta) about
/// its spar when it twists by delta (the normal part of Eqs. (19)-(20)'s plate form), so the
/// twist solves k delta = that moment: found here by bisection, independently of the stage's
/// Illinois search, for air meeting the chord at 20, 45 and 70 deg from either side. Stiffer
/// membranes twist less, a very stiff one not at all, and the twisted strip's angle of attack
/// is the rigid one less the twist.
#[test]
fn membrane_twist_balances_the_strips_moment() {
    let (chord, area) = (0.06, 0.06 * 0.005);
    let c = Coefficients::plate(1.2, 0.02);
    let f = StripFrame {
        span: Vector::Y,
        chord: -Vector::X,
        normal: Vector::Z,
    };
    let spar = Vector::new(0.01, 0.05, 0.0);
    let load = |air: Vector| {
        move |fr: &StripFrame| {
            let mut out = strip_force(air, fr, area, RHO, &c, None);
            out.point = spar + fr.chord * (0.25 * chord);
            out
        }
    };
    for (deg, side) in [(20.0f64, 1.0), (45.0, -1.0), (70.0, 1.0)] {
        let a = deg.to_radians();
        // Air at 3 m/s meeting the leading edge first (along the chord, -x), from `side` of
        // the membrane.
        let air = (-Vector::X * a.cos() + Vector::Z * (side * a.sin())) * 3.0;
        let q = 0.5 * RHO * 9.0 * area;
        let moment = |d: f64| 0.25 * chord * q * (1.2 + 0.02) * (a - d).sin();
        let mut last = 0.0;
        for k in [2e-4, 1e-3, 5e-3] {
            let (mut lo, mut hi) = (0.0, a);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if moment(mid) > k * mid {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let rigid = load(air)(&f);
            let twisted: StripForce = give(&f, spar, k, 0.0, load(air));
            // From a guess far off, the same root: it is the only one.
            let far = give(&f, spar, k, 1.2, load(air));
            assert!(
                (far.twist - twisted.twist).abs() < 1e-5,
                "{} against {}",
                far.twist,
                twisted.twist
            );
            assert!(
                (twisted.twist - lo).abs() < 1e-5,
                "{deg} deg, k {k}: twist {} against {lo}",
                twisted.twist
            );
            assert!((twisted.alpha - (rigid.alpha - twisted.twist)).abs() < 1e-9);
            assert!((rigid.alpha - a).abs() < 1e-12);
            assert!(last == 0.0 || twisted.twist < last, "stiffer twists less");
            last = twisted.twist;
            let force = (twisted.drag + twisted.lift).length();
            assert!(
                force < (rigid.drag + rigid.lift).length(),
                "the give unloads the strip"
            );
        }
        let stiff = give(&f, spar, 1e6, 0.0, load(air));
        assert!(stiff.twist < 1e-6, "{}", stiff.twist);
    }
    // Air meeting the trailing edge first at 30 deg: the give turns the chord through the
    // broadside, and where it stops the spring holds the air's moment.
    let a = 30f64.to_radians();
    let air = (Vector::X * a.cos() + Vector::Z * a.sin()) * 3.0;
    let k = 1e-3;
    let twisted = give(&f, spar, k, 0.0, load(air));
    let moment = (twisted.point - spar)
        .cross(twisted.drag + twisted.lift)
        .dot(f.chord.cross(f.normal));
    assert!(twisted.twist > 0.0 && twisted.twist < std::f64::consts::PI - a);
    assert!(
        (moment - k * twisted.twist).abs() < 1e-3 * moment.abs(),
        "{moment} against {}",
        k * twisted.twist
    );
}

/// The largest of `f` over a run's samples, from 0.
fn largest(r: &brb::sim::Run, f: impl Fn(&brb::sim::probe::Sample) -> f64) -> f64 {
    r.samples.iter().map(f).fold(0.0, f64::max)
}

/// A bench with the membrane's give keeps its energy balance (the watch runs every step),
/// its wings the mirror of each other, and meets the air at a smaller angle than the rigid
/// wing: the give is a load, not a source of energy.
#[test]
fn bench_with_give_balances_and_stays_symmetric() {
    let fine = [
        "sim.duration_s=0.4",
        "sim.dt_s=5e-5",
        "sim.max_crank_step_deg=0.2",
    ];
    let rigid = run(&model("scenes/bench-fixed.toml", &fine));
    let mut sets = fine.to_vec();
    sets.push("wing.membrane_k_mnm_per_rad_m=100");
    let given = run(&model("scenes/bench-fixed.toml", &sets));
    let mid_aoa = |r: &brb::sim::Run| {
        let s: Vec<f64> = r
            .samples
            .iter()
            .filter(|s| s.t > 0.2 && s.lift_n[0] > 0.02)
            .map(|s| s.aoa_r2[0])
            .collect();
        s.iter().sum::<f64>() / s.len() as f64
    };
    assert!(
        mid_aoa(&given) < mid_aoa(&rigid) - 5f64.to_radians(),
        "{} against {}",
        mid_aoa(&given).to_degrees(),
        mid_aoa(&rigid).to_degrees()
    );
    // Mirror images to the solver's own asymmetry: the give adds none of its own.
    let asymmetry = |r: &brb::sim::Run| {
        let peak = largest(r, |s| s.lift_n[0]);
        (
            largest(r, |s| (s.theta_a[0] - s.theta_a[1]).abs()),
            largest(r, |s| (s.lift_n[0] - s.lift_n[1]).abs()) / peak,
        )
    };
    let (stroke, lift) = asymmetry(&given);
    let (stroke_rigid, lift_rigid) = asymmetry(&rigid);
    println!("asymmetry: stroke {stroke:.2e} rad (rigid {stroke_rigid:.2e}), lift {lift:.2e} of the peak (rigid {lift_rigid:.2e})");
    assert!(
        stroke < 1e-4 && stroke < 3.0 * stroke_rigid.max(1e-6),
        "{stroke}"
    );
    assert!(lift < 1e-2 && lift < 3.0 * lift_rigid.max(1e-4), "{lift}");
}

/// The give's taper (`wing.membrane_taper`) only sets each strip's spring: every free strip of
/// a tapered membrane twists exactly as it would on an untapered one whose stiffness is that
/// strip's, k' ((l6 - r) / (l6 - R2))^n; at R2 the taper changes nothing, outboard the strips
/// twist more and inboard less, and the tied root strips do not twist at all.
#[test]
fn a_tapered_give_twists_each_strip_as_its_own_stiffness_says() {
    let base = [
        "flight.throw_s=0",
        "aero.wind_m_s=[3.0, 0.0, -1.0]",
        "wing.membrane_k_mnm_per_rad_m=85",
    ];
    let twists = |sets: &[&str]| {
        let mut all = base.to_vec();
        all.extend(sets);
        let m = model("scenes/flight-undulating.toml", &all);
        let mut sim = brb::sim::Simulation::new(&m).unwrap();
        sim.aero.apply(&m, &mut sim.world, 0.0);
        let twists: Vec<f64> = sim.aero.strips[0].iter().map(|f| f.twist).collect();
        drop(sim);
        (m, twists)
    };
    let (m, tapered) = twists(&["wing.membrane_taper=1.25"]);
    let (_, uniform) = twists(&["wing.membrane_taper=0"]);
    let w = &m.wing;
    let mut outboard_more = 0;
    for (k, s) in m.aero.strips.iter().enumerate() {
        if s.tied {
            assert_eq!(tapered[k], 0.0, "tied strip {k}");
            continue;
        }
        let taper = ((w.l6 - s.r) / (w.l6 - w.r2)).powf(1.25);
        let own = format!("wing.membrane_k_mnm_per_rad_m={}", 85.0 * taper);
        let (_, alone) = twists(&["wing.membrane_taper=0", &own]);
        assert!(
            (tapered[k] - alone[k]).abs() <= 1e-12,
            "strip {k} at {:.1} mm: {} against {}",
            s.r * 1e3,
            tapered[k],
            alone[k]
        );
        if s.r > w.r2 && tapered[k] > uniform[k] {
            outboard_more += 1;
        }
        if s.r < w.r2 {
            assert!(tapered[k] <= uniform[k], "strip {k} inboard of R2");
        }
    }
    let outboard = m.aero.strips.iter().filter(|s| s.r > w.r2).count();
    assert!(
        outboard > 3 && outboard_more == outboard,
        "{outboard_more} of {outboard}"
    );
    // At R2 itself the stiffness is k' whatever the taper.
    assert!((w.membrane_k_at(w.r2).unwrap() - 85.0e-3).abs() < 1e-15);
}

/// The loads of a turning strip against quasi-steady thin-aerofoil theory. A plate of chord c
/// meeting the air U edge-on, its air taken at the quarter chord, turning at omega about its
/// span: the rotational circulation (pi/2) rho U omega c^2 dr (Sane & Dickinson's C_rot =
/// pi (3/4 - x0) at x0 = 1/4) and the apparent mass's (pi/4) rho U omega c^2 dr, both normal
/// to the chord towards the face the trailing edge turns away from, and about the quarter
/// chord Theodorsen's -(pi/8) rho U omega c^3 dr against the turning. Linear in the turning
/// rate; in air met obliquely the circulation goes with the speed and the apparent mass with
/// the air along the chord; with the air meeting the trailing edge first no circulation and
/// the apparent mass's force reversed, the turning still resisted about the mid-chord; a
/// turning about the chord or the normal, or spanwise air, loads nothing.
#[test]
fn turning_loads_are_thin_aerofoil_theorys() {
    use brb::sim::aero::turning_loads;
    use std::f64::consts::PI;
    let f = StripFrame {
        span: Vector::Y,
        chord: Vector::X,
        normal: Vector::Z,
    };
    let (c, dr, u, w) = (0.08, 0.01, 3.0, 40.0);
    let close = |a: Vector, b: Vector, what: &str| {
        assert!(
            (a - b).length() <= 1e-12 * b.length().max(1e-9),
            "{what}: {a} vs {b}"
        );
    };
    // Turning about +y takes the trailing edge down (-z): it meets the air from below.
    let spin = Vector::Y * w;
    let got = turning_loads(Vector::X * u, spin, &f, c, dr, RHO);
    let scale = RHO * u * w * c * c * dr;
    close(got.force, Vector::Z * (0.75 * PI * scale), "edge-on force");
    close(
        got.couple,
        -Vector::Y * (PI / 8.0 * scale * c),
        "edge-on couple",
    );
    let back = turning_loads(Vector::X * u, -spin, &f, c, dr, RHO);
    close(back.force, -got.force, "reversed turning");
    // Spanwise air counts for nothing; air across the chord only for the circulation.
    let oblique = turning_loads(Vector::new(0.6 * u, 5.0, 0.8 * u), spin, &f, c, dr, RHO);
    close(
        oblique.force,
        Vector::Z * ((0.5 + 0.25 * 0.6) * PI * scale),
        "oblique force",
    );
    close(
        oblique.couple,
        -Vector::Y * (PI / 8.0 * 0.6 * scale * c),
        "oblique couple",
    );
    // The trailing edge first: only the apparent mass, whose couple about the mid-chord is
    // -(pi/16) rho U omega c^3 dr.
    let trailing = turning_loads(-Vector::X * u, spin, &f, c, dr, RHO);
    close(
        trailing.force,
        -Vector::Z * (0.25 * PI * scale),
        "trailing-edge force",
    );
    let about_mid = trailing.couple + (-Vector::X * (0.25 * c)).cross(trailing.force);
    close(
        about_mid,
        -Vector::Y * (PI / 16.0 * scale * c),
        "trailing-edge couple",
    );
    for still in [Vector::X, Vector::Z] {
        let none = turning_loads(Vector::new(u, 0.0, 1.0), still * w, &f, c, dr, RHO);
        assert!(
            none.force.length() + none.couple.length() < 1e-15,
            "{still}: {none:?}"
        );
    }
}

/// `scene` in a wind, the turning loads on or off, with `sets`.
fn turning_scene(scene: &str, on: bool, sets: &[&str]) -> brb::model::Model {
    let on = format!("aero.rotational_loads={on}");
    let mut all = vec![on.as_str(), "aero.wind_m_s=[-3.0, 0.4, -0.5]"];
    all.extend_from_slice(sets);
    model(scene, &all)
}

/// The robot of `m` at its start, every body's loads cleared, the whole robot turning and each
/// wing feathering at its own rate on top, and the air stage applied once.
fn turned(m: &brb::model::Model) -> brb::sim::Simulation<'_> {
    let (omega, x0) = (Vector::new(2.0, -30.0, 5.0), Vector::new(0.01, 0.0, 0.02));
    let mut sim = brb::sim::Simulation::new(m).unwrap();
    let feathering: Vec<_> = sim.world.sides.iter().map(|s| s.wing).collect();
    for h in sim.world.bodies.clone() {
        let rb = &mut sim.world.physics.bodies[h];
        rb.reset_forces(false);
        rb.reset_torques(false);
        let v = omega.cross(rb.center_of_mass() - x0);
        let own = match feathering.iter().position(|w| *w == h) {
            Some(i) => *rb.rotation() * Vector::new(0.0, 25.0 - 10.0 * i as f64, 0.0),
            None => Vector::ZERO,
        };
        rb.set_linvel(v, false);
        rb.set_angvel(omega + own, false);
    }
    sim.aero.apply(m, &mut sim.world, 0.0);
    sim
}

/// The stage puts each strip's turning loads on the body that carries it, the force at its
/// quarter chord. The paper's free flight (a rigid membrane) in a wind, the whole robot
/// turning and each wing feathering at its own rate on top: every strip, free or tied,
/// carries `turning_loads` of its carrier's turning, its quarter chord's air and its frame;
/// and the stage's wrenches with the key on less those with it off are those forces, their
/// moments about each body's centre of mass and the couples.
#[test]
fn the_stage_carries_each_strips_turning_loads() {
    use brb::sim::aero::{turning_loads, wing_frame};
    let scene = |on| turning_scene("scenes/free-flight.toml", on, &[]);
    let (m, m_off) = (scene(true), scene(false));
    let (on, off) = (turned(&m), turned(&m_off));
    let bodies = on.world.bodies();
    let mut checked = 0;
    for (i, side) in on.world.sides.iter().enumerate() {
        let wing = wing_frame(&m.wing, side.sign, bodies[side.wing].rotation());
        let tie = wing_frame(&m.wing, side.sign, bodies[on.world.fuselage].rotation());
        for (s, f) in m.aero.strips.iter().zip(&on.aero.strips[i]) {
            let (frame, body) = if s.tied {
                (&tie, &bodies[on.world.fuselage])
            } else {
                (&wing, &bodies[side.wing])
            };
            let air = m.aero.wind - body.velocity_at_point(f.quarter);
            let want = turning_loads(air, body.angvel(), frame, s.chord, s.dr, m.aero.rho);
            assert!(want.force.length() > 0.0 && want.couple.length() > 0.0);
            let (got, size) = (f.turning, want.force.length());
            assert!(
                (got.force - want.force).length() < 1e-12 * size,
                "{got:?} vs {want:?}"
            );
            assert!(
                (got.couple - want.couple).length() < 1e-12 * size * s.chord,
                "{got:?}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 2 * m.aero.strips.len());
    let loaded = brb::sim::aero::loaded_bodies(&on.world);
    for slot in 0..3 {
        let com = bodies[loaded[slot]].center_of_mass();
        let (mut force, mut moment) = (Vector::ZERO, Vector::ZERO);
        for (i, strips) in on.aero.strips.iter().enumerate() {
            if slot < 2 && i != slot {
                continue;
            }
            for (s, f) in m.aero.strips.iter().zip(strips) {
                if (slot == 2) == s.tied {
                    force += f.turning.force;
                    moment += (f.quarter - com).cross(f.turning.force) + f.turning.couple;
                }
            }
        }
        let (f_on, t_on) = on.aero.wrenches[slot];
        let (f_off, t_off) = off.aero.wrenches[slot];
        let scale = force.length().max(1e-9);
        assert!(
            ((f_on - f_off) - force).length() < 1e-9 * scale,
            "slot {slot}: force"
        );
        assert!(
            ((t_on - t_off) - moment).length() < 1e-9 * scale * m.wing.l6,
            "slot {slot}: moment"
        );
    }
}

/// On the bench the turning loads resist the wing's feathering at the reversals, so at the
/// same pair the wing meets the air at a smaller mid-stroke angle; the run keeps its energy
/// balance (the watch runs every step and counts their work among the air's) and its wings
/// the mirror of each other. With them the alternative's own pair (`scenes/turning-loads/`)
/// holds the robot file's 8 Hz and 70 deg within the fit's tolerance.
#[test]
fn turning_loads_on_the_bench_resist_the_feathering_and_balance() {
    let pair = [
        "sim.duration_s=1",
        "sim.dt_s=5e-5",
        "sim.max_crank_step_deg=0.2",
        "aero.added_mass=true",
    ];
    // The metrics `brb run` prints: over the scene's metrics window.
    let at = |extra: &[&str]| {
        let mut sets = pair.to_vec();
        sets.extend_from_slice(extra);
        let m = model("scenes/bench-fixed.toml", &sets);
        let r = run(&m);
        let metrics = brb::analysis::metrics::bench(&m, &r, m.metrics_window(), 0.0);
        (r, metrics)
    };
    let regime = [
        "wing.membrane_k_mnm_per_rad_m=85",
        "band.damping_mnm_s_per_rad=0.1757",
        "wing.feather_k_mnm_per_rad=65.97",
    ];
    let without = at(&regime);
    let with = at(&[&regime[..], &["aero.rotational_loads=true"]].concat());
    let (a0, a1) = (
        without.1.angle_of_attack_mid_deg,
        with.1.angle_of_attack_mid_deg,
    );
    assert!(
        a1 < a0 - 5.0,
        "{a1} deg with the turning loads, {a0} without"
    );
    // The alternative's fitted membrane and bench pair, as its loads layer holds them (SI
    // inside; its flights' fit layer then sets the loss in flight).
    let alt = model("scenes/turning-loads/loads.toml", &[]);
    let fitted = [
        format!(
            "wing.membrane_k_mnm_per_rad_m={}",
            alt.wing.membrane_k.unwrap() * 1e3
        ),
        format!("band.damping_mnm_s_per_rad={}", alt.band.damping * 1e3),
        format!("wing.feather_k_mnm_per_rad={}", alt.wing.feather_k * 1e3),
    ];
    let mut sets: Vec<&str> = fitted.iter().map(String::as_str).collect();
    sets.push("aero.rotational_loads=true");
    let own = at(&sets);
    let (f, a) = (own.1.flap_frequency_hz, own.1.angle_of_attack_mid_deg);
    assert!(
        (f - 8.0).abs() < 0.03 && (a - 70.0).abs() < 0.15,
        "{f} Hz, {a} deg"
    );
    let stroke = largest(&own.0, |s| (s.theta_a[0] - s.theta_a[1]).abs());
    assert!(stroke < 1e-4, "the wings part by {stroke} rad");
}

/// The turning loads' damping about the spar (the strip's leading edge) is their moment about
/// it per unit rate of turning about the span. Edge-on, the circulation's (pi/2) rho U c^2 dr
/// at the quarter chord, the apparent mass's (pi/4) rho U c^2 dr at mid-chord and the couple
/// make (5 pi / 16) rho U c^3 dr; in any air and at any rate the loads' moment about the spar
/// is minus that damping times the rate.
#[test]
fn turning_damping_is_the_turning_loads_moment_per_unit_rate() {
    use brb::sim::aero::{turning_damping, turning_loads};
    use std::f64::consts::PI;
    let f = StripFrame {
        span: Vector::Y,
        chord: Vector::X,
        normal: Vector::Z,
    };
    let (c, dr, u) = (0.08, 0.01, 3.0);
    let spar = Vector::new(0.3, 0.1, -0.2);
    let quarter = spar + f.chord * (0.25 * c);
    let edge_on = turning_damping(Vector::X * u, &f, quarter, spar, c, dr, RHO);
    let hand = 5.0 * PI / 16.0 * RHO * u * c.powi(3) * dr;
    assert!(
        (edge_on - hand).abs() <= 1e-12 * hand,
        "{edge_on} vs {hand}"
    );
    for air in [
        Vector::new(0.6 * u, 5.0, 0.8 * u),
        Vector::new(-u, 0.3, 1.0),
        Vector::new(2.0, -1.0, -2.5),
    ] {
        let d = turning_damping(air, &f, quarter, spar, c, dr, RHO);
        assert!(d != 0.0, "{air}");
        for rate in [-40.0, 7.5] {
            let t = turning_loads(air, f.span * rate, &f, c, dr, RHO);
            let moment = ((quarter - spar).cross(t.force) + t.couple).dot(f.span);
            assert!(
                (moment + d * rate).abs() <= 1e-12 * (d * rate).abs(),
                "{air}, {rate} rad/s: {moment} vs {}",
                -d * rate
            );
        }
    }
}

/// The stage hands the part of each wing's turning loads linear in its feathering rate to
/// rapier as the feathering hinge's damping, which rapier integrates implicitly, and takes it
/// out of the explicit loads: the damping is the sum of the wing's free strips'
/// `turning_damping`, the hinge's damping in the multibody is that value (zero without the
/// turning loads), and the wing base, which the air does not load, carries the torque
/// -c (feathering rate) about the spar (the wing carries it back on top of its strips' loads,
/// which `the_stage_carries_each_strips_turning_loads` checks). The alternative's flight, with
/// the membrane's give, in a wind, the whole robot turning and each wing feathering.
#[test]
fn the_stage_damps_each_wings_feathering_implicitly() {
    use brb::sim::aero::{chord_point, turning_damping, wing_frame};
    let scene = |on| {
        turning_scene(
            "scenes/turning-loads/flight-undulating.toml",
            on,
            &["flight.throw_s=0"],
        )
    };
    let (m, m_off) = (scene(true), scene(false));
    let (mut on, mut off) = (turned(&m), turned(&m_off));
    assert_eq!(off.aero.feathering_damping, [0.0; 2]);
    for i in 0..2 {
        let side = on.world.sides[i];
        let bodies = on.world.bodies();
        let wing = &bodies[side.wing];
        let frame = wing_frame(&m.wing, side.sign, wing.rotation());
        let mut want = 0.0;
        for (s, f) in m.aero.strips.iter().zip(&on.aero.strips[i]) {
            if s.tied {
                continue;
            }
            want += turning_damping(
                m.aero.wind - wing.velocity_at_point(f.quarter),
                &frame.turned(f.twist, f.downstream),
                f.quarter,
                chord_point(wing.translation(), &frame, s, 0.0),
                s.chord,
                s.dr,
                m.aero.rho,
            );
        }
        let got = on.aero.feathering_damping[i];
        assert!(
            want > 0.0 && (got - want).abs() <= 1e-12 * want,
            "{got} vs {want}"
        );
        let (axis, rate) = on.world.feathering(&m, i);
        assert!(rate.abs() > 1.0, "the wing feathers at {rate} rad/s");
        let pair = axis * (-got * rate);
        let extra = bodies[side.wing_base].user_torque();
        assert!(
            (extra - pair).length() <= 1e-12 * pair.length(),
            "{extra} vs {pair}"
        );
        let damping_of = |w: &mut brb::world::World| {
            let link = *w
                .physics
                .multibody_joints
                .rigid_body_link(side.wing)
                .unwrap();
            let mb = w
                .physics
                .multibody_joints
                .get_multibody_mut(link.multibody)
                .unwrap();
            let dof = mb.link(link.id).unwrap().assembly_id();
            mb.damping()[dof]
        };
        assert_eq!(damping_of(&mut on.world), got);
        assert_eq!(damping_of(&mut off.world), 0.0);
    }
}
