//! The scene file's keys: the robot and the experiment as plain data, in the units the file
//! writes (`_mm`, `_deg`, `_g`, `_mnm_per_rad` say theirs; the rest are SI). Every key is
//! required unless it has a default here; unknown keys are refused.

use crate::model::{
    AbdomenConfig, AeroModel, AoaMode, CentreOfPressure, CoefficientLaw, SliderLayout, StepRule,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thorax {
    /// Wing-base linkage, A to B (Table I).
    pub l1_mm: f64,
    /// Thoracic-wall linkage, B to C.
    pub l2_mm: f64,
    /// Thorax-base linkage, D to C.
    pub l3_mm: f64,
    /// Tergum half-length: symmetry plane to A.
    pub d1_mm: f64,
    /// Stiffness of the TPU flexures A, B, C (paper: 1.57 mN m/rad, K = E I / H).
    pub k_mnm_per_rad: f64,
    /// Fore-aft width of the PLA plates (for their inertia and drawing).
    pub plate_width_mm: f64,
    pub plate_thickness_mm: f64,
    pub wing_base_mass_g: f64,
    pub wall_mass_g: f64,
    /// The thoracic base plate, rigid with the slider, both sides together.
    pub base_mass_g: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crank {
    /// Connecting rod, crank pin E to slider D.
    pub l4_mm: f64,
    /// Crank radius, O to E.
    pub l5_mm: f64,
    /// Distance from the crank centre O to the slider's rest position D.
    pub d2_mm: f64,
    pub crank_mass_g: f64,
    pub rod_mass_g: f64,
    /// Crank angle at the start, from the slider's line (0 = slider at the top = wings at
    /// maximum upstroke), positive in the band's sense of rotation.
    pub start_deg: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    /// Turns wound before release.
    pub turns_wound: f64,
    /// Torque against turns left: `[[turns_left, torque_nm], ...]`, rising, starting at 0 turns.
    pub torque_curve: Vec<[f64; 2]>,
    /// Rubber mass: its share of the crank's inertia.
    pub mass_g: f64,
    /// Radius of the twisted bundle.
    pub bundle_radius_mm: f64,
    /// Viscous loss on the crank's rate relative to the fuselage: the rubber's hysteresis
    /// and the crank-slider's friction, lumped.
    pub damping_mnm_s_per_rad: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wing {
    /// Span of one wing, along the leading-edge spar from the flapping axis (Table II).
    pub l6_mm: f64,
    /// Inner edge of the hindwing.
    pub l7_mm: f64,
    /// Root chord.
    pub cr_mm: f64,
    /// Angle between the hindwing's inner edge and the flapping axis.
    pub phi_deg: f64,
    /// Mass of one wing (spar + membrane).
    pub m1_g: f64,
    /// Spanwise position of one wing's centre of mass.
    pub rc_mm: f64,
    /// One wing's moment of inertia about the flapping axis.
    pub i_wing_kg_m2: f64,
    /// Spar angle above the wing-base plate.
    pub dihedral_deg: f64,
    /// Body-x of the leading-edge spar (origin at the slider's rest point).
    pub spar_x_mm: f64,
    /// Feathering hinge along the spar: `false` makes the wing rigid with its wing base.
    pub feathering: bool,
    /// Torsional stiffness of the feathering hinge (stands in for the hindwing rod tie).
    pub feather_k_mnm_per_rad: f64,
    /// The hindwing's inner edge tied to the frame rod (Section II-C): the planform inside
    /// the tie (r < l7 sin Phi) moves with the fuselage, and its air load acts on it.
    pub hindwing_tie: bool,
    /// The membrane's give: the torsional stiffness of the foam about the leading-edge spar,
    /// per metre of span (mN m/rad per m), each spanwise strip twisting under its own air
    /// load (src/sim/aero.rs, `give`; blade elements only). Absent: a rigid membrane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub membrane_k_mnm_per_rad_m: Option<f64>,
    /// How the give's stiffness falls towards the tip: k(r) = k' ((l6 - r) / (l6 - R2))^n,
    /// k' the stiffness above at R2 (0: the same along the span). The foam is held along the
    /// tie's edge near the root and free along its trailing edge outboard.
    #[serde(default)]
    pub membrane_taper: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Abdomen {
    pub config: AbdomenConfig,
    /// Pivot behind the slider's rest position (Table III).
    pub d3_mm: f64,
    /// Pivot above the slider's rest position.
    pub d4_mm: f64,
    /// Abdomen centre of mass behind the pivot.
    pub d5_mm: f64,
    /// Abdomen mass (rings and rod).
    pub m2_g: f64,
    /// Length over which the rings are spread (their inertia about their centre).
    pub ring_length_mm: f64,
    /// Stiffness of the TPU hinge joining the rod to the thorax base.
    pub hinge_k_mnm_per_rad: f64,
    /// Diameter of the carbon rod, front hinge to rings (for its drag in the flow).
    #[serde(default = "abdomen_rod_diameter_mm")]
    pub rod_diameter_mm: f64,
    /// Outer diameter of the PLA rings (for their drag in the flow).
    #[serde(default = "ring_diameter_mm")]
    pub ring_diameter_mm: f64,
}

/// Section II: a 0.8 mm carbon rod.
fn abdomen_rod_diameter_mm() -> f64 {
    0.8
}

/// Estimated: rings of 0.4 g of PLA, about 6 mm across.
fn ring_diameter_mm() -> f64 {
    6.0
}

/// Estimated: a 3 mm square carbon tube.
fn rod_side_mm() -> f64 {
    3.0
}

/// A cylinder's drag coefficient in crossflow at Re of order 10^3 (Hoerner, Fluid-Dynamic
/// Drag, 1965: about 1.0-1.2 for a circular cylinder below the drag crisis).
fn body_cd() -> f64 {
    1.2
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fuselage {
    /// Clamped to the world (bench) or free (flight).
    pub clamped: bool,
    /// Mass of the rod, posts, hooks and markers.
    pub mass_g: f64,
    /// Body-x of the nose (foremost point), origin at the slider's rest point.
    pub nose_x_mm: f64,
    /// Length of the square carbon rod.
    pub rod_length_mm: f64,
    /// Centre of mass behind the foremost point (Table III's d_c): the lever of the paper's
    /// pitching moment, Eq. (23), and the target of `com_behind_nose_mm`.
    pub dc_mm: f64,
    /// Centre of mass of the fuselage body (rod, posts, hooks, markers and the band's mass)
    /// behind the nose.
    pub com_behind_nose_mm: f64,
    /// Height of the fuselage body's centre of mass above the slider's rest point D (body z).
    pub com_height_mm: f64,
    /// Length of the band between its hooks (its mass is spread along it, for the inertia).
    pub band_length_mm: f64,
    /// Side of the square carbon rod (its inertia, its drawing and its drag).
    #[serde(default = "rod_side_mm")]
    pub rod_side_mm: f64,
}

/// Free flight: release and the end of the flight.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flight {
    /// Height of the robot's slider point D at release, world z.
    pub release_height_m: f64,
    /// Forward (world x) and vertical speed at release.
    pub release_speed_m_s: f64,
    pub release_climb_m_s: f64,
    /// Pitch rate at release, the motion-capture sign (negative = nose going up).
    pub release_pitch_rate_deg_s: f64,
    /// Pitch at release, the motion-capture sign (negative = nose up); 0 is level.
    pub release_pitch_deg: f64,
    /// How long the hand throws the robot before the release, s: from rest, the band let go
    /// as the throw starts, along a uniformly accelerated path to the release state above.
    /// 0 (the default): released as it is, the wings at rest.
    #[serde(default)]
    pub throw_s: f64,
    /// The floor: the flight ends at first contact.
    pub ground_z_m: f64,
    /// The tracked volume: leaving it also ends the flight.
    pub arena_min_m: [f64; 3],
    pub arena_max_m: [f64; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aero {
    pub model: AeroModel,
    pub rho_kg_m3: f64,
    pub nu_m2_s: f64,
    /// Normal-force coefficient of the flat wing in the quadratic model.
    pub drag_cd: f64,
    /// Blade elements: spanwise strips per wing.
    pub strips: usize,
    /// Blade elements: angle of attack from the geometry or held at the paper's value.
    pub aoa: AoaMode,
    pub paper_aoa_deg: f64,
    /// Blade elements: chordwise point of action of each strip's force.
    #[serde(default)]
    pub centre_of_pressure: CentreOfPressure,
    /// Blade elements: the coefficients' source, "revolving" (Lee et al.'s everywhere, the
    /// paper's) or "regime" (by each strip's flow: revolving where the wing's flapping makes
    /// its air, a translating flat plate's where the free stream does).
    #[serde(default)]
    pub coefficients: CoefficientLaw,
    /// Blade elements: the membrane's added mass folded into the wings' inertia.
    #[serde(default)]
    pub added_mass: bool,
    /// Blade elements, with `added_mass`: the rest of the membrane's added mass, explicit: its
    /// resistance to the wings' translation with the body, and the net force of their rotation.
    #[serde(default)]
    pub added_mass_translation: bool,
    /// Blade elements: the loads of a strip turning about its span (the body's pitch, the
    /// wing's feathering) beyond its translational load: the circulation it sheds (Sane &
    /// Dickinson 2002) and the apparent mass it carries round in the stream (Theodorsen
    /// 1935); `sim/aero.rs`, `turning_loads`. Without the blade elements (`model`), none.
    #[serde(default)]
    pub rotational_loads: bool,
    /// Reference speed of Re = cbar U_ref / nu. Absent: U_ref = f l from the running stroke
    /// (Eq. 12), the distance the point at R2 travels per cycle times the frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_ref_m_s: Option<f64>,
    /// Uniform wind in the world frame.
    #[serde(default)]
    pub wind_m_s: [f64; 3],
    /// Blade elements: factors on Lee et al.'s lift coefficient (A_L) and drag coefficients
    /// (A_D, C_D0), 1 as measured on revolving wings (the paper's): for fits of the air loads.
    #[serde(default = "one")]
    pub lift_scale: f64,
    #[serde(default = "one")]
    pub drag_scale: f64,
    /// Crossflow drag on the body's slender parts: the fuselage rod and the band along it, the
    /// abdomen's rod and rings, each where it is (`body_cd` on its frontal area).
    #[serde(default)]
    pub body_drag: bool,
    #[serde(default = "body_cd")]
    pub body_cd: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sim {
    /// Physics step.
    pub dt_s: f64,
    /// Rapier substeps per step (`num_solver_iterations`).
    pub substeps: usize,
    /// PGS iterations per substep.
    pub pgs_iterations: usize,
    pub duration_s: f64,
    pub gravity_m_s2: f64,
    /// Rate of the CSV rows and the recording's plots (decimated from the step).
    pub sample_hz: f64,
    /// Rate of the recording's 3D frames: poses and strip forces (decimated from the step).
    pub record_hz: f64,
    /// Loop-closure drift above which the run is stopped as diverged.
    pub max_loop_drift_mm: f64,
    /// Largest crank rotation in one step: near the crank's dead centres the light crank
    /// whips round, and the step shrinks so that it turns at most this much. No step is
    /// shorter than `dt_s / 1000`, however fast the crank turns (a snapping linkage, or a
    /// limit finer than the crank's rate times that): there the limit is not met, so a
    /// convergence study lowers `dt_s` with it.
    pub max_crank_step_deg: f64,
    /// What else sizes a step: `crank_turn` (the turn limit alone) or `crank_error` (and the
    /// crank angle's local error).
    pub step_rule: StepRule,
    /// With `step_rule = "crank_error"`: the largest local error of the crank's angle in one
    /// step, half its acceleration times the step squared.
    pub max_crank_error_deg: f64,
    /// Where the tree is cut to close the crank-slider loop.
    pub slider_layout: SliderLayout,
    /// In free flight, restore after every step the momentum and angular momentum that the
    /// external forces (gravity, the air) leave: rapier's multibody conserves them only to
    /// first order in the step.
    pub conserve_momentum: bool,
}

/// A whole scene, every value present, units as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// The scene this one's lift is compared with (`lift_gain_pct`), relative to the file
    /// that names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<String>,
    pub thorax: Thorax,
    pub crank: Crank,
    pub band: Band,
    pub wing: Wing,
    pub abdomen: Abdomen,
    pub fuselage: Fuselage,
    pub aero: Aero,
    pub flight: Flight,
    pub sim: Sim,
}
