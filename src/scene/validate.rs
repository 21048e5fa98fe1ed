//! Physical validation: everything a well-formed scene file can still get wrong.

use super::error::{Num, SceneError};
use super::loaded::LoadedScene;
use crate::model::{linkage, AeroModel, AoaMode};
use std::collections::HashSet;

/// Longest simulated time a scene may ask for (the band of the bench unwinds in about 8 s).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Most samples a run may record (176 bytes each in memory).
pub const MAX_SAMPLES: f64 = 2e6;
/// Most 3D frames a recording may hold (about 1.3 kB each in memory with 20 strips a wing).
pub const MAX_FRAMES: f64 = 2e5;

/// A scene name is used for file names under `--out`: no separators, no leading dot.
fn name_ok(name: &str) -> bool {
    (1..=100).contains(&name.len())
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// The longest throw before a release, s.
const MAX_THROW_S: f64 = 2.0;

/// Physical validation: everything a well-formed file can still get wrong.
///
/// Ranges beyond "positive" and "finite" (degrees unless said):
///
/// | key | range | why |
/// |---|---|---|
/// | `wing.phi_deg` | (0, 90] | Phi = 0 folds the hindwing's edge onto the flapping axis |
/// | `wing.dihedral_deg` | [-45, 45] | |
/// | `crank.start_deg` | [-360, 360] | one turn either way |
/// | `sim.dt_s` | [1e-7, 1e-3] s | |
/// | `sim.substeps` | 1 to 64 | |
/// | `sim.pgs_iterations` | 1 to 256 | |
/// | `sim.max_crank_step_deg` | (0, 10] | larger steps skip the dead-centre passages |
/// | `sim.max_crank_error_deg` | (0, 10] | |
/// | `sim.max_loop_drift_mm` | (0, 10] mm | |
/// | `aero.lift_scale`, `aero.drag_scale` | (0, 10] | |
/// | `wing.membrane_taper` | [0, 4] | beyond, the give has no stiffness outboard of R2 |
/// | `fuselage.com_height_mm` | [-200, 200] mm | no farther from D than about a wing's span |
/// | `flight.throw_s` | [0, 2] s | a hand's throw, not a flight |
/// | `sim.duration_s` | one step to [`MAX_DURATION_S`] | |
/// | `sim.duration_s * sim.sample_hz` | at most [`MAX_SAMPLES`] | |
/// | `sim.duration_s * sim.record_hz` | at most [`MAX_FRAMES`] | |
/// | `wing.l7_mm` | l7 sin(Phi) < l6 | the planform closes inside the span |
/// | `wing.i_wing_kg_m2` | m1 R_C^2 < I < m1 l6^2 | the upper bound here, the lower in `Model::compile` |
///
/// plus the linkage (Eq. 1), the crank-slider (l4 > l5, the slider's whole travel inside
/// what the thorax can follow with the wing bases below vertical, |theta_A| < 90 deg), the
/// band curve (from [0, 0], turns rising, torque non-negative and non-decreasing) and the
/// scene name (letters, digits, `-`, `_`, `.`: it names the output files).
pub(super) fn validate(s: &LoadedScene) -> Result<(), SceneError> {
    values(s)?;
    name(s)?;
    solver(s)?;
    wing(s)?;
    linkage(s)?;
    band_curve(s)?;
    aero(s)
}

/// Every number finite; lengths, masses and rates positive; the bounded ones in range.
fn values(s: &LoadedScene) -> Result<(), SceneError> {
    let sc = &s.scene;
    let positive: [(&str, f64); 38] = [
        ("thorax.l1_mm", sc.thorax.l1_mm),
        ("thorax.l2_mm", sc.thorax.l2_mm),
        ("thorax.l3_mm", sc.thorax.l3_mm),
        ("thorax.d1_mm", sc.thorax.d1_mm),
        ("thorax.plate_width_mm", sc.thorax.plate_width_mm),
        ("thorax.plate_thickness_mm", sc.thorax.plate_thickness_mm),
        ("thorax.wing_base_mass_g", sc.thorax.wing_base_mass_g),
        ("thorax.wall_mass_g", sc.thorax.wall_mass_g),
        ("thorax.base_mass_g", sc.thorax.base_mass_g),
        ("crank.l4_mm", sc.crank.l4_mm),
        ("crank.l5_mm", sc.crank.l5_mm),
        ("crank.d2_mm", sc.crank.d2_mm),
        ("crank.crank_mass_g", sc.crank.crank_mass_g),
        ("crank.rod_mass_g", sc.crank.rod_mass_g),
        ("band.mass_g", sc.band.mass_g),
        ("band.bundle_radius_mm", sc.band.bundle_radius_mm),
        ("wing.l6_mm", sc.wing.l6_mm),
        ("wing.l7_mm", sc.wing.l7_mm),
        ("wing.cr_mm", sc.wing.cr_mm),
        ("wing.m1_g", sc.wing.m1_g),
        ("wing.rc_mm", sc.wing.rc_mm),
        ("wing.i_wing_kg_m2", sc.wing.i_wing_kg_m2),
        ("abdomen.d3_mm", sc.abdomen.d3_mm),
        ("abdomen.d5_mm", sc.abdomen.d5_mm),
        ("abdomen.m2_g", sc.abdomen.m2_g),
        ("abdomen.ring_length_mm", sc.abdomen.ring_length_mm),
        ("fuselage.mass_g", sc.fuselage.mass_g),
        ("fuselage.rod_length_mm", sc.fuselage.rod_length_mm),
        ("aero.rho_kg_m3", sc.aero.rho_kg_m3),
        ("aero.nu_m2_s", sc.aero.nu_m2_s),
        ("aero.body_cd", sc.aero.body_cd),
        ("fuselage.rod_side_mm", sc.fuselage.rod_side_mm),
        ("abdomen.rod_diameter_mm", sc.abdomen.rod_diameter_mm),
        ("abdomen.ring_diameter_mm", sc.abdomen.ring_diameter_mm),
        ("sim.dt_s", sc.sim.dt_s),
        ("sim.max_crank_step_deg", sc.sim.max_crank_step_deg),
        ("sim.max_crank_error_deg", sc.sim.max_crank_error_deg),
        ("sim.record_hz", sc.sim.record_hz),
    ];
    for (key, v) in positive {
        finite(s, key, v)?;
        if v <= 0.0 {
            return Err(s.error(key, format!("must be positive, got {}", Num(v))));
        }
    }
    let non_negative: [(&str, f64); 10] = [
        ("thorax.k_mnm_per_rad", sc.thorax.k_mnm_per_rad),
        ("wing.feather_k_mnm_per_rad", sc.wing.feather_k_mnm_per_rad),
        (
            "abdomen.hinge_k_mnm_per_rad",
            sc.abdomen.hinge_k_mnm_per_rad,
        ),
        ("band.turns_wound", sc.band.turns_wound),
        ("aero.drag_cd", sc.aero.drag_cd),
        ("sim.duration_s", sc.sim.duration_s),
        ("sim.gravity_m_s2", sc.sim.gravity_m_s2),
        ("sim.sample_hz", sc.sim.sample_hz),
        ("sim.max_loop_drift_mm", sc.sim.max_loop_drift_mm),
        ("abdomen.d4_mm", sc.abdomen.d4_mm.abs()),
    ];
    for (key, v) in non_negative {
        finite(s, key, v)?;
        if v < 0.0 {
            return Err(s.error(key, format!("must not be negative, got {}", Num(v))));
        }
    }
    for (key, v) in [
        ("crank.start_deg", sc.crank.start_deg),
        ("wing.spar_x_mm", sc.wing.spar_x_mm),
        ("fuselage.nose_x_mm", sc.fuselage.nose_x_mm),
    ] {
        finite(s, key, v)?;
    }
    // Angles, in degrees, and the other bounded values: (key, value, low, high, low open).
    for (key, v, lo, hi, open, unit) in [
        // Phi = 0 folds the hindwing's edge onto the flapping axis: no planform.
        ("wing.phi_deg", sc.wing.phi_deg, 0.0, 90.0, true, "deg"),
        (
            "wing.dihedral_deg",
            sc.wing.dihedral_deg,
            -45.0,
            45.0,
            false,
            "deg",
        ),
        // One turn either way from the slider's line.
        (
            "crank.start_deg",
            sc.crank.start_deg,
            -360.0,
            360.0,
            false,
            "deg",
        ),
        // More than a few degrees per step skips the dead-centre passages it exists for.
        (
            "sim.max_crank_step_deg",
            sc.sim.max_crank_step_deg,
            0.0,
            10.0,
            true,
            "deg",
        ),
        (
            "sim.max_crank_error_deg",
            sc.sim.max_crank_error_deg,
            0.0,
            10.0,
            true,
            "deg",
        ),
        ("aero.lift_scale", sc.aero.lift_scale, 0.0, 10.0, true, ""),
        // Beyond a few the give's stiffness is gone outboard of R2.
        (
            "wing.membrane_taper",
            sc.wing.membrane_taper,
            0.0,
            4.0,
            false,
            "",
        ),
        ("aero.drag_scale", sc.aero.drag_scale, 0.0, 10.0, true, ""),
        // Farther than the wing's span from D is no centre of mass of this robot.
        (
            "fuselage.com_height_mm",
            sc.fuselage.com_height_mm,
            -200.0,
            200.0,
            false,
            "mm",
        ),
        (
            "sim.max_loop_drift_mm",
            sc.sim.max_loop_drift_mm,
            0.0,
            10.0,
            true,
            "mm",
        ),
        (
            "sim.duration_s",
            sc.sim.duration_s,
            0.0,
            MAX_DURATION_S,
            true,
            "s",
        ),
    ] {
        finite(s, key, v)?;
        let below = if open { v <= lo } else { v < lo };
        if below || v > hi {
            let l = if open { "(" } else { "[" };
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            return Err(s.error(
                key,
                format!("must lie in {l}{lo}, {hi}]{unit}, got {}", Num(v)),
            ));
        }
    }
    Ok(())
}

/// The scene's name, which names its output files.
fn name(s: &LoadedScene) -> Result<(), SceneError> {
    let sc = &s.scene;
    if !name_ok(&sc.name) {
        return Err(s.error(
            "name",
            format!(
                "`{}` cannot name the output files: use 1 to 100 letters, digits, `-`, `_` or `.`, not starting with `.`",
                sc.name
            ),
        ));
    }
    Ok(())
}

/// The step, the solver's iterations and what a run may record.
fn solver(s: &LoadedScene) -> Result<(), SceneError> {
    let sc = &s.scene;
    let dt = sc.sim.dt_s;
    if !(1e-7..=1e-3).contains(&dt) {
        return Err(s.error(
            "sim.dt_s",
            format!("{} s is not a usable step for this mechanism: use 1e-7 to 1e-3 s (the TPU hinges and the 8 Hz stroke need at least ~1e3 steps per cycle)", Num(dt)),
        ));
    }
    if sc.sim.substeps == 0 || sc.sim.substeps > 64 {
        return Err(s.error("sim.substeps", "must be 1 to 64"));
    }
    if sc.sim.pgs_iterations == 0 || sc.sim.pgs_iterations > 256 {
        return Err(s.error("sim.pgs_iterations", "must be 1 to 256"));
    }
    if sc.sim.duration_s < dt {
        return Err(s.error_among(&["sim.duration_s", "sim.dt_s"], "shorter than one step"));
    }
    let rows = sc.sim.duration_s * sc.sim.sample_hz;
    if rows > MAX_SAMPLES {
        return Err(s.error_among(
            &["sim.sample_hz", "sim.duration_s"],
            format!("{} Hz over {} s records {rows:.0} samples, more than {MAX_SAMPLES:.0}: lower sim.sample_hz or sim.duration_s", sc.sim.sample_hz, sc.sim.duration_s),
        ));
    }
    let frames = sc.sim.duration_s * sc.sim.record_hz;
    if frames > MAX_FRAMES {
        return Err(s.error_among(
            &["sim.record_hz", "sim.duration_s"],
            format!("{} Hz over {} s records {frames:.0} 3D frames, more than {MAX_FRAMES:.0}: lower sim.record_hz or sim.duration_s", sc.sim.record_hz, sc.sim.duration_s),
        ));
    }
    Ok(())
}

/// The wing: a planform that closes inside the span, an inertia a mass within it can have.
fn wing(s: &LoadedScene) -> Result<(), SceneError> {
    let sc = &s.scene;
    // The wing: a planform that closes inside the span, an inertia a mass within it can have.
    let w = &sc.wing;
    let reach = w.l7_mm * w.phi_deg.to_radians().sin();
    if reach >= w.l6_mm {
        return Err(s.error_among(
            &["wing.l7_mm", "wing.phi_deg", "wing.l6_mm"],
            format!("the hindwing's inner edge reaches {reach:.1} mm along the span (l7 sin Phi), beyond the span l6 = {} mm", Num(w.l6_mm)),
        ));
    }
    let i_max = w.m1_g * 1e-3 * (w.l6_mm * 1e-3).powi(2);
    if w.i_wing_kg_m2 >= i_max {
        return Err(s.error_among(
            &["wing.i_wing_kg_m2", "wing.m1_g", "wing.l6_mm"],
            format!("{:e} kg m^2 is at or above m1 l6^2 = {i_max:e}: the wing's mass would have to lie beyond its tip", w.i_wing_kg_m2),
        ));
    }
    Ok(())
}

/// The thorax (Eq. 1) and the crank-slider, over the slider's whole travel.
fn linkage(s: &LoadedScene) -> Result<(), SceneError> {
    let sc = &s.scene;
    // Eq. (1): the wall must reach from C to B with the wing base horizontal.
    let t = &sc.thorax;
    let horiz = t.l1_mm + t.d1_mm - t.l3_mm;
    if horiz.abs() >= t.l2_mm {
        return Err(s.error_among(
            &["thorax.l2_mm", "thorax.l1_mm", "thorax.l3_mm", "thorax.d1_mm"],
            format!(
                "the thorax cannot be assembled: |l1 + d1 - l3| = {:.3} mm must be less than l2 = {} mm (Eq. 1, Theta = arccos((l1 + d1 - l3)/l2))",
                horiz.abs(),
                t.l2_mm
            ),
        ));
    }
    // The crank-slider: the rod must reach the slider at every crank angle.
    let c = &sc.crank;
    if c.l4_mm <= c.l5_mm {
        return Err(s.error_among(
            &["crank.l4_mm", "crank.l5_mm"],
            format!("the rod (l4 = {} mm) must be longer than the crank (l5 = {} mm), or the slider cannot be driven through a full turn", c.l4_mm, c.l5_mm),
        ));
    }
    let travel_lo = c.l4_mm - c.l5_mm - c.d2_mm;
    let travel_hi = c.l4_mm + c.l5_mm - c.d2_mm;
    // The slider's travel must stay inside what the thorax linkage can follow.
    let travel_keys = [
        "crank.d2_mm",
        "crank.l4_mm",
        "crank.l5_mm",
        "thorax.l1_mm",
        "thorax.l2_mm",
        "thorax.l3_mm",
        "thorax.d1_mm",
    ];
    // Along the whole travel: the linkage can pass a toggle position inside it.
    const N: usize = 64;
    for i in 0..=N {
        let x = travel_lo + (travel_hi - travel_lo) * i as f64 / N as f64;
        let theta = linkage::theta_a_of_x(
            x * 1e-3,
            t.l1_mm * 1e-3,
            t.l2_mm * 1e-3,
            t.l3_mm * 1e-3,
            t.d1_mm * 1e-3,
        );
        match theta {
            None => {
                return Err(s.error_among(
                    &travel_keys,
                    format!("the slider travels to {x:.3} mm, where the thorax linkage cannot close (B cannot reach the wall); shorten the crank or move O"),
                ))
            }
            // Past vertical the two wing bases would cross over the tergum.
            Some(a) if a.abs() >= std::f64::consts::FRAC_PI_2 => {
                return Err(s.error_among(
                    &travel_keys,
                    format!("the slider travels to {x:.3} mm, where the wing base stands at theta_A = {:.1} deg: it must stay within +/-90 deg over the travel (l4 - l5 - d2 to l4 + l5 - d2); shorten the crank or move O", a.to_degrees()),
                ))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// The aerodynamics stage's values, the band's loss and the baseline.
fn aero(s: &LoadedScene) -> Result<(), SceneError> {
    if let Some(b) = s.baseline() {
        if !b.is_file() {
            return Err(s.error(
                "baseline",
                format!("baseline scene `{}` does not exist", b.display()),
            ));
        }
    }
    let c = s.scene.band.damping_mnm_s_per_rad;
    finite(s, "band.damping_mnm_s_per_rad", c)?;
    if c < 0.0 {
        return Err(s.error(
            "band.damping_mnm_s_per_rad",
            format!("must not be negative, got {}", Num(c)),
        ));
    }
    let a = &s.scene.aero;
    if !(1..=1000).contains(&a.strips) {
        return Err(s.error(
            "aero.strips",
            format!("must be 1 to 1000, got {}", a.strips),
        ));
    }
    finite(s, "aero.paper_aoa_deg", a.paper_aoa_deg)?;
    if !(0.0..=90.0).contains(&a.paper_aoa_deg) {
        return Err(s.error(
            "aero.paper_aoa_deg",
            format!("must lie in [0, 90] deg, got {}", Num(a.paper_aoa_deg)),
        ));
    }
    if let Some(u) = a.u_ref_m_s {
        finite(s, "aero.u_ref_m_s", u)?;
        if u <= 0.0 {
            return Err(s.error(
                "aero.u_ref_m_s",
                format!("must be positive, got {}", Num(u)),
            ));
        }
    }
    for v in a.wind_m_s {
        finite(s, "aero.wind_m_s", v)?;
    }
    if let Some(k) = s.scene.wing.membrane_k_mnm_per_rad_m {
        let key = "wing.membrane_k_mnm_per_rad_m";
        finite(s, key, k)?;
        if k <= 0.0 {
            return Err(s.error(
                key,
                format!(
                    "must be positive (omit it for a rigid membrane), got {}",
                    Num(k)
                ),
            ));
        }
        // The give turns each strip's chord to meet its own air; the paper's fixed angle has
        // no chord to turn. (Without blade elements there are no strips to give.)
        if a.model == AeroModel::Blade && a.aoa == AoaMode::Paper {
            return Err(s.error(
                key,
                "needs aero.aoa = \"geometric\": the give turns each strip to its own air, and the paper's fixed angle has none".to_string(),
            ));
        }
    }
    if s.scene.wing.membrane_taper != 0.0 && s.scene.wing.membrane_k_mnm_per_rad_m.is_none() {
        return Err(s.error(
            "wing.membrane_taper",
            "needs wing.membrane_k_mnm_per_rad_m: a rigid membrane has no give to taper"
                .to_string(),
        ));
    }
    // Its force at the root stands for the folded rotation's: alone it would be half a load.
    if a.added_mass_translation && !a.added_mass {
        return Err(s.error(
            "aero.added_mass_translation",
            "needs aero.added_mass = true: it completes the added mass folded into the wings"
                .to_string(),
        ));
    }
    finite(s, "fuselage.dc_mm", s.scene.fuselage.dc_mm)?;
    finite(
        s,
        "fuselage.com_behind_nose_mm",
        s.scene.fuselage.com_behind_nose_mm,
    )?;
    let band_length = s.scene.fuselage.band_length_mm;
    finite(s, "fuselage.band_length_mm", band_length)?;
    if band_length <= 0.0 {
        return Err(s.error(
            "fuselage.band_length_mm",
            format!("must be positive, got {}", Num(band_length)),
        ));
    }
    let f = &s.scene.flight;
    for (key, v) in [
        ("flight.release_height_m", f.release_height_m),
        ("flight.release_speed_m_s", f.release_speed_m_s),
        ("flight.release_climb_m_s", f.release_climb_m_s),
        (
            "flight.release_pitch_rate_deg_s",
            f.release_pitch_rate_deg_s,
        ),
        ("flight.release_pitch_deg", f.release_pitch_deg),
        ("flight.ground_z_m", f.ground_z_m),
    ] {
        finite(s, key, v)?;
    }
    for i in 0..3 {
        finite(s, "flight.arena_min_m", f.arena_min_m[i])?;
        finite(s, "flight.arena_max_m", f.arena_max_m[i])?;
        if f.arena_min_m[i] >= f.arena_max_m[i] {
            return Err(s.error(
                "flight.arena_max_m",
                "must exceed arena_min_m on every axis",
            ));
        }
    }
    finite(s, "flight.throw_s", f.throw_s)?;
    if !(0.0..=MAX_THROW_S).contains(&f.throw_s) {
        return Err(s.error(
            "flight.throw_s",
            format!(
                "must lie in [0, {MAX_THROW_S}] s (a hand's throw before the release), got {}",
                Num(f.throw_s)
            ),
        ));
    }
    if f.release_height_m <= f.ground_z_m {
        return Err(s.error("flight.release_height_m", "must be above flight.ground_z_m"));
    }
    Ok(())
}

fn finite(s: &LoadedScene, key: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(s.error(key, format!("must be a finite number, got {v}")))
    }
}

fn band_curve(s: &LoadedScene) -> Result<(), SceneError> {
    let key = "band.torque_curve";
    let curve = &s.scene.band.torque_curve;
    if curve.len() < 2 {
        return Err(s.error(key, "needs at least two [turns_left, torque_nm] points"));
    }
    if curve[0][0] != 0.0 || curve[0][1] != 0.0 {
        return Err(s.error(key, "must start at [0, 0]: an unwound band gives no torque"));
    }
    let mut seen = HashSet::new();
    for (i, w) in curve.windows(2).enumerate() {
        let ([n0, t0], [n1, t1]) = (w[0], w[1]);
        for v in [n0, t0, n1, t1] {
            if !v.is_finite() {
                return Err(s.error(key, format!("point {} is not finite", i + 1)));
            }
        }
        if n1 <= n0 || !seen.insert(n1.to_bits()) {
            return Err(s.error(
                key,
                format!("turns must increase: point {} ({n1}) after {n0}", i + 1),
            ));
        }
        if t1 < 0.0 {
            return Err(s.error(
                key,
                format!(
                    "torque must not be negative: {t1} N m at {n1} turns (point {})",
                    i + 1
                ),
            ));
        }
        if t1 < t0 {
            return Err(s.error(
                key,
                format!("torque must not fall as turns are added: {t1} N m at {n1} turns after {t0} N m at {n0}"),
            ));
        }
    }
    let last = curve[curve.len() - 1][0];
    if s.scene.band.turns_wound > last {
        return Err(s.error_among(
            &["band.turns_wound", "band.torque_curve"],
            format!(
                "{} turns wound but the torque curve stops at {last}",
                s.scene.band.turns_wound
            ),
        ));
    }
    Ok(())
}
