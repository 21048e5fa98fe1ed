//! The immutable model: a [`Scene`] compiled to SI with every derived quantity computed once.
//!
//! Like MuJoCo's `mjModel`, a `Model` never changes while a simulation runs; the mutable
//! state lives in [`crate::world::World`]. Everything here is in metres, kilograms, seconds
//! and radians; the scene's `_mm`, `_g`, `_deg`, `_mnm_per_rad` keys are converted here and
//! nowhere else.

use crate::rapier::prelude::{MassProperties, Matrix, Vector};
use crate::scene::{
    AbdomenConfig, AeroModel, AoaMode, CentreOfPressure, LoadedScene, Scene, SceneError,
    SliderLayout,
};
use crate::thorax;

const MM: f64 = 1e-3;
const G: f64 = 1e-3;
const MNM: f64 = 1e-3;

/// Thorax linkage (Table I), per side, in the body's y-z plane.
#[derive(Debug, Clone)]
pub struct ThoraxModel {
    pub l1: f64,
    pub l2: f64,
    pub l3: f64,
    pub d1: f64,
    /// Stiffness of each of the flexures A, B, C.
    pub k: f64,
    /// Eq. (1): the wall's rest angle to the horizontal.
    pub big_theta: f64,
    /// Height of A (and B at rest) above D's rest point: l2 sin(Theta).
    pub h: f64,
    pub plate_width: f64,
    pub plate_thickness: f64,
    pub wing_base_mass: f64,
    pub wall_mass: f64,
    pub base_mass: f64,
}

#[derive(Debug, Clone)]
pub struct CrankModel {
    pub l4: f64,
    pub l5: f64,
    pub d2: f64,
    pub crank_mass: f64,
    pub rod_mass: f64,
    /// The twisted band's share of the crank's inertia about its axis: a bundle whose twist
    /// rate grows linearly from the tail hook to the crank carries a third of its inertia.
    pub band_inertia: f64,
    pub start_angle: f64,
}

#[derive(Debug, Clone)]
pub struct BandModel {
    pub turns_wound: f64,
    /// (turns left, torque N m), rising from (0, 0).
    pub curve: Vec<(f64, f64)>,
    /// Viscous loss on the crank, N m s/rad.
    pub damping: f64,
}

/// Planform and mass distribution of one wing (Table II, Fig. 3b).
#[derive(Debug, Clone)]
pub struct WingModel {
    pub l6: f64,
    pub l7: f64,
    pub cr: f64,
    pub phi: f64,
    /// Eq. (10): the mean chord.
    pub cbar: f64,
    /// Planform area of one wing.
    pub area: f64,
    /// Eq. (11): radius of the second moment of area.
    pub r2: f64,
    pub m1: f64,
    pub rc: f64,
    pub i_wing: f64,
    pub dihedral: f64,
    pub spar_x: f64,
    pub feathering: bool,
    pub feather_k: f64,
    /// The hindwing's inner edge is tied to the frame: the root strips up to `tie_span`
    /// move with the fuselage, not with the wing.
    pub hindwing_tie: bool,
    /// Span of the tied inner edge, l7 sin Phi.
    pub tie_span: f64,
    /// Chordwise centre of mass behind the spar.
    pub com_chord: f64,
    /// Second moments in the wing's own (r spanwise, s chordwise) coordinates, kg m^2:
    /// sum m s^2 and sum m r s.
    pub i_ss: f64,
    pub i_rs: f64,
}

impl WingModel {
    /// Chord at spanwise position r of the quadrilateral planform.
    pub fn chord(&self, r: f64) -> f64 {
        chord(self.l6, self.l7, self.cr, self.phi, r)
    }
}

fn chord(l6: f64, l7: f64, cr: f64, phi: f64, r: f64) -> f64 {
    // Vertices (r, s): (0,0) (l6,0) (a,b) (0,cr): the hindwing's inner edge runs from the root
    // trailing edge at Phi to the flapping axis.
    let a = l7 * phi.sin();
    let b = cr + l7 * phi.cos();
    if r < 0.0 || r > l6 {
        0.0
    } else if r <= a {
        cr + (b - cr) * r / a
    } else {
        b * (l6 - r) / (l6 - a)
    }
}

/// The inertia of a unit point mass at offset `d` (the parallel-axis term): |d|^2 1 - d d^T.
pub fn offset_inertia(d: Vector) -> Matrix {
    Matrix::from_diagonal(Vector::splat(d.length_squared()))
        - Matrix::from_cols(d * d.x, d * d.y, d * d.z)
}

/// Mass properties from a centre of mass, a mass and an inertia tensor (body frame).
///
/// parry's eigen-decomposition (glamx 0.3) decides degeneracy with an absolute threshold, so
/// a tensor as small as this robot's parts (1e-10 to 1e-5 kg m^2) comes back with its
/// principal moments but an identity frame: the tensor is decomposed at order one here and
/// scaled back. Found by the independent oracle (tests/oracle_aero.rs).
pub fn mass_properties(com: Vector, mass: f64, inertia: Matrix) -> MassProperties {
    let scale = inertia
        .to_cols_array()
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    if scale == 0.0 {
        return MassProperties::with_inertia_matrix(com, mass, inertia);
    }
    let mut mp = MassProperties::with_inertia_matrix(com, mass, inertia * (1.0 / scale));
    mp.inv_principal_inertia /= scale;
    mp
}

/// N strips over the span, each with the chord at its middle: equal, or with the hindwing
/// tie, a share of them (at least one each side) over the tied span and the rest outboard,
/// so that a strip boundary falls on the planform's corner at r = l7 sin Phi.
fn strips(w: &WingModel, n: usize) -> Vec<Strip> {
    let even = |from: f64, to: f64, k: usize, tied: bool| {
        let dr = (to - from) / k as f64;
        (0..k).map(move |i| {
            let r = from + (i as f64 + 0.5) * dr;
            Strip {
                r,
                chord: w.chord(r),
                dr,
                tied,
            }
        })
    };
    if !w.hindwing_tie || n < 2 {
        return even(0.0, w.l6, n, false).collect();
    }
    let k = ((n as f64 * w.tie_span / w.l6).round() as usize).clamp(1, n - 1);
    even(0.0, w.tie_span, k, true)
        .chain(even(w.tie_span, w.l6, n - k, false))
        .collect()
}

/// Integral over the planform of f(r, chord(r)) dr by composite Simpson on a fine grid.
fn planform_integral(l6: f64, l7: f64, cr: f64, phi: f64, f: impl Fn(f64, f64) -> f64) -> f64 {
    let a = l7 * phi.sin();
    let mut total = 0.0;
    // Integrate the two straight pieces separately so Simpson is exact on polynomials.
    for (lo, hi) in [(0.0, a.min(l6)), (a.min(l6), l6)] {
        let n = 200;
        let h = (hi - lo) / n as f64;
        if h <= 0.0 {
            continue;
        }
        let mut s = 0.0;
        for i in 0..=n {
            let r = lo + i as f64 * h;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            s += w * f(r, chord(l6, l7, cr, phi, r.clamp(lo, hi)));
        }
        total += s * h / 3.0;
    }
    total
}

#[derive(Debug, Clone)]
pub struct AbdomenModel {
    pub config: AbdomenConfig,
    pub d3: f64,
    pub d4: f64,
    pub d5: f64,
    pub m2: f64,
    pub ring_length: f64,
    pub hinge_k: f64,
    /// theta_D at rest, from Eq. (theta_D) with x = 0.
    pub theta_d0: f64,
}

impl AbdomenModel {
    /// The pivot in the body frame.
    pub fn pivot(&self) -> Vector {
        Vector::new(-self.d3, 0.0, self.d4)
    }
    /// Eq. (theta_D): the rod's angle above the horizontal (tail up positive) for slider rise x.
    pub fn theta_d(&self, x: f64) -> f64 {
        -((x - self.d4) / self.d3).atan()
    }
}

#[derive(Debug, Clone)]
pub struct FuselageModel {
    pub clamped: bool,
    pub mass: f64,
    pub nose_x: f64,
    pub rod_length: f64,
    /// Table III's d_c: centre of mass behind the nose.
    pub dc: f64,
    /// The fuselage body's own centre of mass behind the nose and above D, and its mass with
    /// the band's.
    pub com_behind_nose: f64,
    pub com_height: f64,
    pub band_mass: f64,
    pub band_length: f64,
}

/// Free flight's release and end.
#[derive(Debug, Clone)]
pub struct FlightModel {
    pub release_height: f64,
    pub release_velocity: Vector,
    /// Pitch rate as an angular velocity about the body's +y (positive = nose down).
    pub release_pitch_rate: f64,
    /// Pitch about the body's +y at release (positive = nose down), rad.
    pub release_pitch: f64,
    pub ground_z: f64,
    pub arena_min: Vector,
    pub arena_max: Vector,
}

/// One spanwise blade element: its mid-span radius along the spar, chord and width.
#[derive(Debug, Clone, Copy)]
pub struct Strip {
    pub r: f64,
    pub chord: f64,
    pub dr: f64,
    /// Inside the hindwing's tie: the strip moves with the frame (the wing at rest).
    pub tied: bool,
}

#[derive(Debug, Clone)]
pub struct AeroParams {
    pub model: AeroModel,
    pub rho: f64,
    pub nu: f64,
    pub drag_cd: f64,
    /// Blade elements of one wing, root to tip.
    pub strips: Vec<Strip>,
    pub aoa: AoaMode,
    pub paper_aoa: f64,
    pub centre_of_pressure: CentreOfPressure,
    /// Fixed U_ref of Re, or `None` for the running f l.
    pub u_ref: Option<f64>,
    /// Uniform wind, world frame.
    pub wind: Vector,
    /// The factors on Lee et al.'s lift and drag coefficients.
    pub lift_scale: f64,
    pub drag_scale: f64,
    /// Quadratic model: flapping-hinge drag torque = -c theta'|theta'|, c = 1/2 rho C_D int c r^3 dr
    /// (the paper's M_Fdrag, Eq. (17), with u = r theta').
    pub quadratic_c: f64,
}

#[derive(Debug, Clone)]
pub struct SimParams {
    pub dt: f64,
    pub substeps: usize,
    pub pgs_iterations: usize,
    pub duration: f64,
    pub gravity: f64,
    /// Steps between samples.
    pub sample_every: usize,
    /// Largest steps between the recording's 3D frames.
    pub record_every: usize,
    pub max_loop_drift: f64,
    pub max_crank_step: f64,
    pub slider_layout: SliderLayout,
    pub conserve_momentum: bool,
}

/// The compiled model.
#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    /// The scene file it was compiled from, and the scene its lift is compared with.
    pub file: std::path::PathBuf,
    pub baseline: Option<std::path::PathBuf>,
    pub thorax: ThoraxModel,
    pub crank: CrankModel,
    pub band: BandModel,
    pub wing: WingModel,
    pub abdomen: AbdomenModel,
    pub fuselage: FuselageModel,
    pub aero: AeroParams,
    pub flight: FlightModel,
    pub sim: SimParams,
}

impl Model {
    /// Compiles a loaded scene. Fails only on values that pass the file's checks but make no
    /// physical sense together (e.g. an inertia smaller than the point-mass bound).
    pub fn compile(loaded: &LoadedScene) -> Result<Model, SceneError> {
        let s: &Scene = &loaded.scene;
        let t = &s.thorax;
        let (l1, l2, l3, d1) = (t.l1_mm * MM, t.l2_mm * MM, t.l3_mm * MM, t.d1_mm * MM);
        let thorax = ThoraxModel {
            l1,
            l2,
            l3,
            d1,
            k: t.k_mnm_per_rad * MNM,
            big_theta: thorax::theta_rest(l1, l2, l3, d1),
            h: thorax::tergum_height(l1, l2, l3, d1),
            plate_width: t.plate_width_mm * MM,
            plate_thickness: t.plate_thickness_mm * MM,
            wing_base_mass: t.wing_base_mass_g * G,
            wall_mass: t.wall_mass_g * G,
            base_mass: t.base_mass_g * G,
        };
        let b = &s.band;
        let band_mass = b.mass_g * G;
        let rb = b.bundle_radius_mm * MM;
        let crank = CrankModel {
            l4: s.crank.l4_mm * MM,
            l5: s.crank.l5_mm * MM,
            d2: s.crank.d2_mm * MM,
            crank_mass: s.crank.crank_mass_g * G,
            rod_mass: s.crank.rod_mass_g * G,
            band_inertia: 0.5 * band_mass * rb * rb / 3.0,
            start_angle: s.crank.start_deg.to_radians(),
        };
        let band = BandModel {
            turns_wound: b.turns_wound,
            curve: b.torque_curve.iter().map(|p| (p[0], p[1])).collect(),
            damping: b.damping_mnm_s_per_rad * MNM,
        };
        let wing = compile_wing(loaded)?;
        let a = &s.abdomen;
        let abdomen = AbdomenModel {
            config: a.config,
            d3: a.d3_mm * MM,
            d4: a.d4_mm * MM,
            d5: a.d5_mm * MM,
            m2: a.m2_g * G,
            ring_length: a.ring_length_mm * MM,
            hinge_k: a.hinge_k_mnm_per_rad * MNM,
            theta_d0: (a.d4_mm / a.d3_mm).atan(),
        };
        let fuselage = FuselageModel {
            clamped: s.fuselage.clamped,
            mass: s.fuselage.mass_g * G,
            nose_x: s.fuselage.nose_x_mm * MM,
            rod_length: s.fuselage.rod_length_mm * MM,
            dc: s.fuselage.dc_mm * MM,
            com_behind_nose: s.fuselage.com_behind_nose_mm * MM,
            com_height: s.fuselage.com_height_mm * MM,
            band_mass,
            band_length: s.fuselage.band_length_mm * MM,
        };
        let fl = &s.flight;
        let flight = FlightModel {
            release_height: fl.release_height_m,
            release_velocity: Vector::new(fl.release_speed_m_s, 0.0, fl.release_climb_m_s),
            release_pitch_rate: fl.release_pitch_rate_deg_s.to_radians(),
            release_pitch: fl.release_pitch_deg.to_radians(),
            ground_z: fl.ground_z_m,
            arena_min: Vector::from_array(fl.arena_min_m),
            arena_max: Vector::from_array(fl.arena_max_m),
        };
        let int_cr3 = planform_integral(wing.l6, wing.l7, wing.cr, wing.phi, |r, c| c * r.powi(3));
        let aero = AeroParams {
            model: s.aero.model,
            rho: s.aero.rho_kg_m3,
            nu: s.aero.nu_m2_s,
            drag_cd: s.aero.drag_cd,
            quadratic_c: 0.5 * s.aero.rho_kg_m3 * s.aero.drag_cd * int_cr3,
            strips: strips(&wing, s.aero.strips),
            aoa: s.aero.aoa,
            paper_aoa: s.aero.paper_aoa_deg.to_radians(),
            centre_of_pressure: s.aero.centre_of_pressure,
            u_ref: s.aero.u_ref_m_s,
            wind: Vector::from_array(s.aero.wind_m_s),
            lift_scale: s.aero.lift_scale,
            drag_scale: s.aero.drag_scale,
        };
        let sim_s = &s.sim;
        let every = |hz: f64| {
            if hz > 0.0 {
                ((1.0 / hz) / sim_s.dt_s).round().max(1.0) as usize
            } else {
                usize::MAX
            }
        };
        let sim = SimParams {
            dt: sim_s.dt_s,
            substeps: sim_s.substeps,
            pgs_iterations: sim_s.pgs_iterations,
            duration: sim_s.duration_s,
            gravity: sim_s.gravity_m_s2,
            sample_every: every(sim_s.sample_hz),
            record_every: every(sim_s.record_hz),
            max_loop_drift: sim_s.max_loop_drift_mm * MM,
            max_crank_step: sim_s.max_crank_step_deg.to_radians(),
            slider_layout: sim_s.slider_layout,
            conserve_momentum: sim_s.conserve_momentum,
        };
        Ok(Model {
            name: s.name.clone(),
            file: loaded.file.clone(),
            baseline: loaded.baseline(),
            thorax,
            crank,
            band,
            wing,
            abdomen,
            fuselage,
            aero,
            flight,
            sim,
        })
    }

    /// Number of steps of the largest step size for the scene's duration.
    pub fn steps(&self) -> usize {
        (self.sim.duration / self.sim.dt).round() as usize
    }
}

/// The wing as a spar (uniform line mass along r) plus a membrane of uniform areal density
/// over the planform. The split is fitted so that the mass and centre of mass equal Table II's
/// m1 and R_C; the table's I_wing is then used as given (the split reproduces it to 0.05 %).
fn compile_wing(loaded: &LoadedScene) -> Result<WingModel, SceneError> {
    let w = &loaded.scene.wing;
    let (l6, l7, cr, phi) = (
        w.l6_mm * MM,
        w.l7_mm * MM,
        w.cr_mm * MM,
        w.phi_deg.to_radians(),
    );
    let area = planform_integral(l6, l7, cr, phi, |_, c| c);
    let r_mem = planform_integral(l6, l7, cr, phi, |r, c| r * c) / area;
    let r2 = (planform_integral(l6, l7, cr, phi, |r, c| r * r * c) / area).sqrt();
    let s_mem = planform_integral(l6, l7, cr, phi, |_, c| c * c / 2.0) / area;
    let ss_mem = planform_integral(l6, l7, cr, phi, |_, c| c * c * c / 3.0) / area;
    let rs_mem = planform_integral(l6, l7, cr, phi, |r, c| r * c * c / 2.0) / area;
    let m1 = w.m1_g * G;
    let rc = w.rc_mm * MM;
    // m_spar l6/2 + m_mem r_mem = m1 rc, m_spar + m_mem = m1.
    let m_mem = m1 * (rc - l6 / 2.0) / (r_mem - l6 / 2.0);
    if !(0.0..=m1).contains(&m_mem) {
        return Err(loaded.error(
            "wing.rc_mm",
            format!(
                "no spar-and-membrane split of the wing puts its centre of mass at {:.1} mm: it must lie between the membrane's centroid ({:.1} mm) and the spar's middle ({:.1} mm)",
                w.rc_mm,
                r_mem / MM,
                l6 / 2.0 / MM
            ),
        ));
    }
    let i_wing = w.i_wing_kg_m2;
    if i_wing <= m1 * rc * rc {
        return Err(loaded.error(
            "wing.i_wing_kg_m2",
            format!(
                "{i_wing:e} kg m^2 is below m1 R_C^2 = {:e}: no mass distribution has it",
                m1 * rc * rc
            ),
        ));
    }
    let cbar = cr * l7 * phi.sin() / (2.0 * l6) + cr / 2.0 + l7 * phi.cos() / 2.0;
    Ok(WingModel {
        l6,
        l7,
        cr,
        phi,
        cbar,
        area,
        r2,
        m1,
        rc,
        i_wing,
        dihedral: w.dihedral_deg.to_radians(),
        spar_x: w.spar_x_mm * MM,
        feathering: w.feathering,
        feather_k: w.feather_k_mnm_per_rad * MNM,
        hindwing_tie: w.hindwing_tie,
        tie_span: l7 * phi.sin(),
        com_chord: m_mem * s_mem / m1,
        i_ss: m_mem * ss_mem,
        i_rs: m_mem * rs_mem,
    })
}

/// Inertia tensor (about the centre of mass, axes of the body frame) of a uniform box of
/// `size` whose edges are rotated by `rot` from the body axes.
pub fn box_inertia(mass: f64, size: Vector, rot: &Matrix) -> Matrix {
    let (a, b, c) = (size.x * size.x, size.y * size.y, size.z * size.z);
    let local = Matrix::from_diagonal(Vector::new(b + c, a + c, a + b)) * (mass / 12.0);
    *rot * local * rot.transpose()
}

/// Inertia about the centre of mass of a thin uniform rod of `length` along unit `dir`.
pub fn rod_inertia(mass: f64, length: f64, dir: &Vector) -> Matrix {
    let outer = Matrix::from_cols(*dir * dir.x, *dir * dir.y, *dir * dir.z);
    (Matrix::IDENTITY - outer) * (mass * length * length / 12.0)
}

#[cfg(test)]
mod mass_tests {
    use super::*;

    /// A small tensor with distinct principal axes survives the decomposition.
    #[test]
    fn small_inertia_tensors_keep_their_axes() {
        let i = Matrix::from_diagonal(Vector::new(3e-6, 2e-6, 1e-9));
        let mp = mass_properties(Vector::ZERO, 1e-3, i);
        let back = mp.reconstruct_inertia_matrix();
        for (a, b) in back.to_cols_array().iter().zip(i.to_cols_array()) {
            assert!((a - b).abs() < 1e-15, "{back:?} vs {i:?}");
        }
    }
}
