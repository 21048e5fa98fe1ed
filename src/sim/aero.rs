//! The aerodynamics stage: forces of the air on the wings, injected before each rapier step.
//!
//! Two models (`aero.model`):
//! - `blade`: the paper's quasi-steady blade elements (Section III-B) applied in 3D. Each wing
//!   is cut into spanwise strips; each strip sees the air relative to its quarter-chord
//!   point, from the wing body's actual linear and angular velocity (flapping, feathering and
//!   body motion all count), minus the spanwise component. Drag (Eq. 13) lies along that
//!   air, lift (Eq. 14) perpendicular to it in the chord plane, with Lee et al.'s
//!   coefficients (Eqs. 19-20) at the running Reynolds number (Eq. 12). The force acts at
//!   the strip's centre of pressure: the paper's quarter chord, or aft of it at high angles
//!   of attack as measured on revolving wings (`aero.centre_of_pressure`).
//!
//!   Lee et al.'s coefficients were measured on *revolving* wings, whose leading-edge vortex
//!   the rotation holds; a wing carried forward by the free stream loses it and loads like a
//!   separated flat plate. With `aero.coefficients = "regime"` each strip's coefficients are
//!   Lee et al.'s where the wing's own flapping makes its air and the plate's where the free
//!   stream does, weighted by the strip's flapping share of its squared air speed
//!   ([`flapping_share`]); with no free stream (the bench) that share is exactly 1 and the
//!   loads are the paper's to the bit. With `wing.membrane_k_mnm_per_rad_m` each free strip's
//!   foam twists about its spar until its stiffness holds the air's moment ([`give`]), and
//!   the strip meets the air at the twisted angle. With `aero.rotational_loads` a strip
//!   turning about its span (feathering, the body's pitch) also sheds circulation and carries
//!   its apparent mass round ([`turning_loads`]); the part of those loads linear in a wing's
//!   feathering rate becomes that hinge's damping, which rapier integrates implicitly
//!   ([`turning_damping`]).
//! - `quadratic`: the lumped drag moment `-c theta_A'|theta_A'|` on each flapping hinge, for
//!   testing the mechanism on its own.
//!
//! The air acts on the wings and, through the hindwing's tie (`wing.hindwing_tie`: the root
//! strips inside the tied inner edge keep the wing's rest pose on the frame), on the
//! fuselage. With `aero.body_drag`, crossflow drag also acts on the body's slender parts
//! (the fuselage rod, the band, the abdomen's rod and rings), each piece where it is. With
//! `aero.added_mass_translation`, the membrane's added mass that the wings' inertia does not
//! hold acts explicitly ([`Stage::apply`], `apply_added_mass`).

use crate::model::{
    added_mass, AeroModel, AoaMode, Carrier, CentreOfPressure, CoefficientLaw, Model, Strip,
    WingModel,
};
use crate::rapier::prelude::*;
use crate::world::wing;
use crate::world::World;

/// Below this Re Lee et al.'s laws leave their range (A_L turns negative near Re = 5).
pub const RE_MIN: f64 = 100.0;

/// Lee et al.'s Reynolds-number laws for the translational coefficients (Section III-B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    pub a_d: f64,
    pub c_d0: f64,
    pub a_l: f64,
}

impl Coefficients {
    // Lee et al.'s fitted 3.14 is their coefficient, not pi.
    #[allow(clippy::approx_constant)]
    pub fn at(re: f64) -> Self {
        let re = re.max(RE_MIN);
        Coefficients {
            a_d: 1.873 - 3.14 * re.powf(-0.369),
            c_d0: 0.031 + 10.48 * re.powf(-0.764),
            a_l: 1.966 - 3.94 * re.powf(-0.429),
        }
    }
    /// The lift coefficient times `lift`, the drag coefficients times `drag`
    /// (`aero.lift_scale`, `aero.drag_scale`).
    pub fn scaled(self, lift: f64, drag: f64) -> Self {
        Coefficients {
            a_d: drag * self.a_d,
            c_d0: drag * self.c_d0,
            a_l: lift * self.a_l,
        }
    }
    /// A flat plate translating in separated flow, its resultant normal to the plate (the
    /// drag/lift ratio tan alpha that Ortiz, Rival & Wood (2015) measured on plates of aspect
    /// ratio 0.4-9 from 0 to 90 deg): C_N = C_N90 sin alpha, so C_L = C_N cos alpha =
    /// (C_N90 / 2) sin 2 alpha and C_D = C_D0 + C_N sin alpha = C_D0 + (C_N90 / 2)(1 - cos 2
    /// alpha): Eqs. (19)-(20)'s form with A_D = A_L = C_N90 / 2. The skin friction C_D0 is
    /// kept from the strip's Reynolds number.
    pub fn plate(cn90: f64, c_d0: f64) -> Self {
        Coefficients {
            a_d: 0.5 * cn90,
            c_d0,
            a_l: 0.5 * cn90,
        }
    }
    /// `beta` of these coefficients and `1 - beta` of `other`; exactly these at `beta = 1`.
    pub fn blend(self, other: Self, beta: f64) -> Self {
        let mix = |a: f64, b: f64| beta * a + (1.0 - beta) * b;
        Coefficients {
            a_d: mix(self.a_d, other.a_d),
            c_d0: mix(self.c_d0, other.c_d0),
            a_l: mix(self.a_l, other.a_l),
        }
    }
    /// Eq. (19): C_Dt = C_D0 + A_D (1 - cos 2 alpha).
    pub fn drag(&self, alpha: f64) -> f64 {
        self.c_d0 + self.a_d * (1.0 - (2.0 * alpha).cos())
    }
    /// Eq. (20): C_Lt = A_L sin 2 alpha.
    pub fn lift(&self, alpha: f64) -> f64 {
        self.a_l * (2.0 * alpha).sin()
    }
}

/// The air's force on one strip.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StripForce {
    /// Point of action, world frame: the centre of pressure (`aero.centre_of_pressure`).
    pub point: Vector,
    pub drag: Vector,
    pub lift: Vector,
    /// Angle between the chord and the incident air, in [0, pi/2] (the twisted chord's, with
    /// the membrane's give).
    pub alpha: f64,
    /// The membrane's twist about the spar under this load, rad (0 for a rigid membrane):
    /// positive turns the trailing edge away from the air ...
    pub twist: f64,
    /// ... that is along the membrane's normal (+1) or against it (-1): the face the air
    /// leaves by.
    pub downstream: f64,
    /// The loads of the strip's turning ([`turning_loads`], `aero.rotational_loads`; zero when
    /// off): a force at the quarter chord `quarter` and a couple.
    pub turning: Turning,
    pub quarter: Vector,
}

impl StripForce {
    /// The strip's whole force: the translational drag and lift and the turning's force.
    pub fn force(&self) -> Vector {
        self.drag + self.lift + self.turning.force
    }
    /// The strip's whole moment about `o`, each force at its own point.
    pub fn moment_about(&self, o: Vector) -> Vector {
        (self.point - o).cross(self.drag + self.lift)
            + (self.quarter - o).cross(self.turning.force)
            + self.turning.couple
    }
}

/// A strip's orientation in the world: unit span (root to tip), chord (leading to trailing
/// edge) and the membrane's normal.
#[derive(Debug, Clone, Copy)]
pub struct StripFrame {
    pub span: Vector,
    pub chord: Vector,
    pub normal: Vector,
}

impl StripFrame {
    /// The frame turned about the span by the membrane's twist `delta`, its trailing edge
    /// towards the face `side` (+1 along the normal, -1 against it: [`StripForce::downstream`]).
    pub fn turned(&self, delta: f64, side: f64) -> StripFrame {
        let (s, c) = delta.sin_cos();
        StripFrame {
            span: self.span,
            chord: self.chord * c + self.normal * (side * s),
            normal: self.normal * c - self.chord * (side * s),
        }
    }
}

/// Eqs. (13)-(14) on one strip of area `area` with air velocity `air` relative to it.
/// `fixed_alpha` is the paper's mode: coefficients at that angle, the strip taken to pitch
/// with its leading edge first, so lift points to the leading-edge side.
pub fn strip_force(
    air: Vector,
    f: &StripFrame,
    area: f64,
    rho: f64,
    coeffs: &Coefficients,
    fixed_alpha: Option<f64>,
) -> StripForce {
    // Spanwise flow does not load a quasi-steady strip.
    let u = air - f.span * air.dot(f.span);
    let speed2 = u.length_squared();
    if speed2 == 0.0 {
        return StripForce::default();
    }
    let w = u / speed2.sqrt();
    let (u_c, u_n) = (u.dot(f.chord), u.dot(f.normal));
    let alpha_geo = u_n.abs().atan2(u_c.abs());
    // The side the air comes from: the resultant pushes the membrane away from it.
    let n_s = if u_n >= 0.0 { f.normal } else { -f.normal };
    let away = n_s - w * n_s.dot(w);
    let lead = -f.chord - w * (-f.chord).dot(w);
    let lift_dir = match fixed_alpha {
        Some(_) if lead.length_squared() > 1e-12 => lead.normalize(),
        _ if away.length_squared() > 1e-12 => away.normalize(),
        _ => Vector::ZERO,
    };
    let alpha = fixed_alpha.unwrap_or(alpha_geo);
    let q = 0.5 * rho * speed2 * area;
    StripForce {
        point: Vector::ZERO,
        drag: w * (q * coeffs.drag(alpha)),
        lift: lift_dir * (q * coeffs.lift(alpha)),
        alpha: alpha_geo,
        twist: 0.0,
        downstream: 0.0,
        turning: Turning::default(),
        quarter: Vector::ZERO,
    }
}

/// The loads of a strip turning about its span, beyond those of its quarter chord's air
/// ([`strip_force`] already sees that point's velocity, turning included): a force at the
/// quarter chord and a couple.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Turning {
    pub force: Vector,
    pub couple: Vector,
}

/// A strip of chord `c` and width `dr` turning at `omega` (its body's angular velocity, world
/// frame), with air velocity `air` relative to its quarter chord (`aero.rotational_loads`).
/// Quasi-steady thin-aerofoil theory, in two parts:
/// - the rotational circulation, which the Kutta condition sheds at the trailing edge of a
///   turning plate: C_rot rho U omega c^2 dr normal to the chord, C_rot = pi (3/4 - x0) for a
///   plate whose air is taken x0 chords behind the edge the air meets first (Sane & Dickinson
///   2002, Eq. 5 and Fig. 4, which their measured coefficients followed; U the strip's air
///   speed). Here x0 = 1/4 when the air meets the spar first (the force is then the thin
///   aerofoil's for the three-quarter chord's air, Pistolesi's point) and 3/4 when it meets
///   the trailing edge first, where the quarter chord is already that point: none. It acts at
///   the quarter chord, as all of a thin aerofoil's circulation does;
/// - the apparent mass carried round: the air's normal velocity seen from a plate turning in
///   a stream changes at u . (omega x n), so the strip's added mass (pi/4) rho c^2 dr pushes
///   with that rate at mid-chord, and the turning meets the couple -(pi/16) rho |u_c| omega
///   c^3 dr (Theodorsen 1935's non-circulatory terms in U alpha-dot, u_c the air along the
///   chord). The added mass that `aero.added_mass` folds into the wings answers the plate's
///   acceleration, not this.
///
/// A trailing edge turning into the air raises the strip's load on that side; both parts
/// together resist the turning about the quarter chord, -(pi/8) rho U omega c^3 dr there in
/// an edge-on stream.
pub fn turning_loads(
    air: Vector,
    omega: Vector,
    f: &StripFrame,
    c: f64,
    dr: f64,
    rho: f64,
) -> Turning {
    use std::f64::consts::PI;
    let u = air - f.span * air.dot(f.span);
    let u_c = u.dot(f.chord);
    // The turning that moves points of the chord along the normal.
    let axis = f.chord.cross(f.normal);
    let rate = omega.dot(axis);
    let circulation = if u_c >= 0.0 {
        // The relative air's normal component at the three-quarter chord less the quarter's,
        // in the thin aerofoil's normal force pi rho U c dr u_n.
        let du_n = -0.5 * c * rate;
        f.normal * (PI * rho * u.length() * c * dr * du_n)
    } else {
        Vector::ZERO
    };
    let apparent = f.normal * (added_mass::strip_mass(rho, c, dr) * u.dot(omega.cross(f.normal)));
    let to_mid = f.chord * (0.25 * c);
    Turning {
        force: circulation + apparent,
        couple: to_mid.cross(apparent)
            - axis * (PI / 16.0 * rho * u_c.abs() * c.powi(3) * dr * rate),
    }
}

/// How strongly a strip's [`turning_loads`] resist its turning about its span through `spar`
/// (its leading edge, on the feathering hinge's axis): minus their moment about that axis per
/// unit rate of turning about it, N m s/rad, for air `air` at its quarter chord `quarter`.
/// The loads are linear in the rate, so their value at unit rate is it; edge-on,
/// (5 pi / 16) rho U c^3 dr.
pub fn turning_damping(
    air: Vector,
    f: &StripFrame,
    quarter: Vector,
    spar: Vector,
    c: f64,
    dr: f64,
    rho: f64,
) -> f64 {
    let unit = turning_loads(air, f.span, f, c, dr, rho);
    -((quarter - spar).cross(unit.force) + unit.couple).dot(f.span)
}

/// The share of a strip's squared air speed that the wing's own motion relative to the
/// fuselage (flapping and feathering) makes, in [0, 1]: `flap` is that part of the air, `free`
/// the rest (the wind and the body's motion), both across the span. 1 without a free stream,
/// 0 for a strip that moves with the frame.
pub fn flapping_share(flap: Vector, free: Vector, span: Vector) -> f64 {
    let across = |u: Vector| (u - span * u.dot(span)).length_squared();
    let (f, u) = (across(flap), across(free));
    if f + u == 0.0 {
        1.0
    } else {
        f / (f + u)
    }
}

/// The membrane's give (`wing.membrane_k_mnm_per_rad_m`): the foam between the spars bends
/// under its load, so each strip meets the air at a smaller angle than the rigid wing's. Each
/// strip is a plate hinged at its spar (the leading edge, at `spar`) on a torsion spring of
/// stiffness `k`, N m/rad, massless and in equilibrium at every step: the twist delta turns
/// its trailing edge away from the air until `k delta` equals the air's moment about the spar,
/// `load` giving the strip's force in a turned frame. The air keeps to its side of the
/// membrane until the chord lies along it, which bounds the twist: at the rigid angle of
/// attack alpha when the air meets the leading edge first (the moment then falls as the twist
/// grows: one root), at pi - alpha when it meets the trailing edge first (the give turns the
/// chord through the broadside and the moment first rises). The search starts from `guess`,
/// the strip's twist at the last step, walks towards the spring's balance in growing steps
/// until the excess moment changes sign (a stable root: the excess falls through it) and
/// closes that bracket by the Illinois method.
pub fn give(
    frame: &StripFrame,
    spar: Vector,
    k: f64,
    guess: f64,
    load: impl Fn(&StripFrame) -> StripForce,
) -> StripForce {
    use std::f64::consts::PI;
    let rigid = load(frame);
    let air = rigid.drag.normalize_or_zero();
    let across = air.dot(frame.normal);
    if across == 0.0 {
        return rigid;
    }
    let side = across.signum();
    let axis = frame.chord.cross(frame.normal * side);
    let max = if air.dot(frame.chord) >= 0.0 {
        rigid.alpha
    } else {
        PI - rigid.alpha
    };
    let moment = |f: &StripForce| f.moment_about(spar).dot(axis);
    let excess = |delta: f64| {
        if delta == 0.0 {
            return (0.0, moment(&rigid), rigid);
        }
        let mut f = load(&frame.turned(delta, side));
        f.twist = delta;
        f.downstream = side;
        (delta, moment(&f) - k * delta, f)
    };
    // With the chord along the air the strip is unloaded and the spring pulls back: the
    // excess is negative at `max`, so a walk up always meets its change of sign, and a walk
    // down stops at no twist at the latest.
    let start = excess(guess.clamp(0.0, max));
    let (mut lo, mut hi) = (start, start);
    let mut step = GIVE_STEP;
    if start.1 > 0.0 {
        loop {
            let next = excess((lo.0 + step).min(max));
            if next.1 <= 0.0 || next.0 >= max {
                hi = next;
                break;
            }
            lo = next;
            step *= 4.0;
        }
    } else {
        loop {
            if hi.0 == 0.0 {
                return hi.2;
            }
            let next = excess((hi.0 - step).max(0.0));
            if next.1 > 0.0 {
                lo = next;
                break;
            }
            hi = next;
            step *= 4.0;
        }
    }
    if hi.1 >= 0.0 {
        return hi.2;
    }
    let mut kept = 0i8;
    let mut last = f64::NAN;
    for _ in 0..GIVE_ITERATIONS {
        let d = (lo.0 * hi.1 - hi.0 * lo.1) / (hi.1 - lo.1);
        let mid = excess(d);
        if mid.1 == 0.0 || (d - last).abs() <= GIVE_TOLERANCE || hi.0 - lo.0 <= GIVE_TOLERANCE {
            return mid.2;
        }
        last = d;
        // Illinois: the end kept twice running has its excess halved, so that the bracket
        // closes from both sides.
        if mid.1 > 0.0 {
            lo = mid;
            if kept == 1 {
                hi.1 *= 0.5;
            }
            kept = 1;
        } else {
            hi = mid;
            if kept == -1 {
                lo.1 *= 0.5;
            }
            kept = -1;
        }
    }
    if kept > 0 {
        lo.2
    } else {
        hi.2
    }
}

/// The give's first step from its guess, rad; each further step is four times the last.
const GIVE_STEP: f64 = 0.01;
/// The twist is found when an Illinois step moves it less than this, rad (0.0001 deg), or
/// after this many of them.
const GIVE_TOLERANCE: f64 = 2e-6;
const GIVE_ITERATIONS: usize = 40;

/// Totals on one wing for probes and recordings, world frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct WingLoads {
    pub force: Vector,
    /// Moment of the forces about the world origin: sum p x F, so the moment about any point
    /// P is `moment_o - P x force`.
    pub moment_o: Vector,
    pub drag: Vector,
    pub lift: Vector,
    /// The paper's scalar sums (Eqs. 13-14 over the strips): magnitudes of drag and lift.
    pub drag_n: f64,
    pub lift_n: f64,
    /// Moment about the flapping hinge A's axis (the paper's M_Fdrag, Eq. 17, in 3D).
    pub flap_moment: f64,
    /// Geometric angle of attack at R2.
    pub aoa_r2: f64,
}

/// The stage's state: the running reference speed and the last forces, kept for probes.
#[derive(Debug, Clone)]
pub struct Stage {
    /// U_ref of Re: fixed, or f l of the last completed stroke cycle (Eq. 12).
    pub u_ref: f64,
    /// Distance travelled by the point at R2 since release, m.
    pub travelled: f64,
    /// When the current stroke cycle began (a maximum of theta_A), and `travelled` then.
    cycle_start: Option<(f64, f64)>,
    /// When the wings started from rest: 0, or the start of the hand's throw (negative), so
    /// that the mean speed before the first whole cycle is over the time they have moved.
    started: f64,
    pub loads: [WingLoads; 2],
    /// Strip forces of each wing, root to tip.
    pub strips: [Vec<StripForce>; 2],
    /// The wrench the last `apply` put on each body it loaded, for the air's work.
    pub wrenches: Wrenches,
    /// The body drag's total force, world frame (zero without `aero.body_drag`).
    pub body_force: Vector,
    /// The explicit added mass's total force, world frame (zero without
    /// `aero.added_mass_translation`).
    pub added_mass_force: Vector,
    /// Per wing, the part of its free strips' turning loads linear in its feathering rate,
    /// N m s/rad (zero without `aero.rotational_loads`): rapier integrates it implicitly as the
    /// feathering hinge's damping, and a torque pair at the step's starting rate takes it out
    /// of the explicit loads.
    pub feathering_damping: [f64; 2],
    /// The velocities of the left wing, the right wing and the fuselage at the last `apply`,
    /// and its time: the accelerations of the explicit added mass.
    previous: Option<(f64, [(Vector, Vector); 3])>,
}

/// Force and torque about the centre of mass that the air put on each of
/// [`loaded_bodies`].
pub type Wrenches = [(Vector, Vector); 4];

/// The bodies the air loads, in the order of [`Wrenches`]: the left wing, the right wing, the
/// fuselage (through the hindwing's tie, and its body drag) and the abdomen (its body drag;
/// the fuselage again, unloaded, where there is no abdomen).
pub fn loaded_bodies(world: &World) -> [RigidBodyHandle; 4] {
    let abdomen = world.abdomen.unwrap_or(world.fuselage);
    [
        world.sides[0].wing,
        world.sides[1].wing,
        world.fuselage,
        abdomen,
    ]
}

/// Pieces each body-drag element is cut into, so that a swinging abdomen's speed along it is
/// resolved (its drag grows with the square of the distance from the pivot).
const BODY_PIECES: usize = 10;

/// Crossflow drag on a cylinder piece of `diameter` and `length` along unit `axis`, with air
/// velocity `air` relative to it: 1/2 rho C_D d l |u_n| u_n, u_n the air across the axis (the
/// flow along a slender body loads it little; the independence principle of yawed cylinders).
pub fn crossflow_drag(
    air: Vector,
    axis: Vector,
    diameter: f64,
    length: f64,
    rho: f64,
    cd: f64,
) -> Vector {
    let across = air - axis * air.dot(axis);
    across * (0.5 * rho * cd * diameter * length * across.length())
}

impl Stage {
    /// The stage of a simulation whose clock starts at `started` (0, or the throw's start).
    pub fn new(m: &Model, started: f64) -> Self {
        let n = m.aero.strips.len();
        Stage {
            u_ref: m.aero.u_ref.unwrap_or(0.0),
            travelled: 0.0,
            cycle_start: None,
            started,
            loads: [WingLoads::default(); 2],
            strips: [
                vec![StripForce::default(); n],
                vec![StripForce::default(); n],
            ],
            wrenches: Wrenches::default(),
            body_force: Vector::ZERO,
            added_mass_force: Vector::ZERO,
            feathering_damping: [0.0; 2],
            previous: None,
        }
    }

    /// Re = cbar U_ref / nu (Eq. 12).
    pub fn reynolds(&self, m: &Model) -> f64 {
        m.wing.cbar * self.u_ref / m.aero.nu
    }

    /// A step in which theta_A changed by `dtheta`, ending at `t`: the distance travelled at
    /// R2 and, until a whole stroke cycle has been seen, U_ref as the mean speed since the
    /// wings started (a thrown flight's clock is negative until the let-go).
    pub fn travel(&mut self, m: &Model, t: f64, dtheta: f64) {
        self.travelled += m.wing.r2 * dtheta.abs();
        if m.aero.u_ref.is_none() && (self.cycle_start.is_none() || self.u_ref == 0.0) {
            self.u_ref = self.travelled / (t - self.started);
        }
    }

    /// A stroke cycle closed at `t` (a maximum of theta_A), when `travelled` was `at`: U_ref
    /// is the mean speed at R2 over the cycle that ended there.
    pub fn cycle_closed(&mut self, m: &Model, t: f64, at: f64) {
        if m.aero.u_ref.is_some() {
            return;
        }
        if let Some((t0, s0)) = self.cycle_start {
            self.u_ref = (at - s0) / (t - t0);
        }
        self.cycle_start = Some((t, at));
    }

    /// The air's whole force on the robot at the last [`Stage::apply`] (the wings, the tie,
    /// the body drag, the explicit added mass) and its moment about `c`.
    pub fn resultant(&self, world: &World, c: Vector) -> (Vector, Vector) {
        let bodies = &world.physics.bodies;
        loaded_bodies(world).iter().zip(&self.wrenches).fold(
            (Vector::ZERO, Vector::ZERO),
            |(f_sum, tau_sum), (h, (f, tau))| {
                let x = bodies[*h].center_of_mass();
                (f_sum + *f, tau_sum + *tau + (x - c).cross(*f))
            },
        )
    }

    /// Computes the air's forces on both wings at time `t` and adds them to the bodies that
    /// carry them ([`loaded_bodies`]).
    pub fn apply(&mut self, m: &Model, world: &mut World, t: f64) {
        self.loads = [WingLoads::default(); 2];
        self.wrenches = Wrenches::default();
        match m.aero.model {
            AeroModel::None => {}
            AeroModel::Quadratic => self.apply_quadratic(m, world),
            AeroModel::Blade => self.apply_blade(m, world),
        }
        if !m.aero.body.is_empty() {
            self.apply_body(m, world);
        }
        if m.aero.added_mass_translation && m.aero.model == AeroModel::Blade {
            self.apply_added_mass(m, world, t);
        }
    }

    /// The membrane's added mass beyond what the wings' inertia holds (model/added_mass.rs):
    /// each strip's air, m_a = (pi/4) rho c^2 dr at mid-chord, pushes back with
    /// -m_a (n . a) n against the acceleration a of its point normal to the plate. The fold
    /// gives the moment about the spar root of the part of a that the wing's rotation about
    /// its root makes (alpha x rho); left here are that part's net force, put at the root so
    /// that its moment stays the fold's, and the whole load of the root's own acceleration
    /// (the robot's heave and rocking, the thorax's motion), at each strip. The tied root
    /// strips move with the fuselage and are in no fold: their whole load. The accelerations
    /// are the last step's (velocity differences): explicit, which is stable because this air
    /// (3.4 g for both wings) is a fraction of the 12 g robot that its root's motion moves;
    /// the rotation's, four times the wing's own inertia, stays in the fold, implicit.
    fn apply_added_mass(&mut self, m: &Model, world: &mut World, t: f64) {
        let a = &m.aero;
        let loaded = loaded_bodies(world);
        let frame = world.frame();
        let bodies = &world.physics.bodies;
        let now: [(Vector, Vector); 3] = std::array::from_fn(|k| {
            let rb = &bodies[loaded[k]];
            (rb.linvel(), rb.angvel())
        });
        self.added_mass_force = Vector::ZERO;
        let Some((t0, before)) = self.previous.replace((t, now)) else {
            return;
        };
        let dt = t - t0;
        if dt <= 0.0 {
            return;
        }
        // Body k's angular acceleration, and the acceleration of its material point at p.
        let alpha = |k: usize| (now[k].1 - before[k].1) / dt;
        let point = |k: usize, p: Vector| {
            let r = p - bodies[loaded[k]].center_of_mass();
            let w = now[k].1;
            (now[k].0 - before[k].0) / dt + alpha(k).cross(r) + w.cross(w.cross(r))
        };
        let fus_rot = *bodies[world.fuselage].rotation();
        let mut forces: Vec<(usize, Vector, Vector)> = Vec::new();
        for (i, side) in world.sides.iter().enumerate() {
            let rb = &bodies[side.wing];
            let wing = wing_frame(&m.wing, side.sign, rb.rotation());
            let root = rb.translation();
            let (a_root, alpha_wing) = (point(i, root), alpha(i));
            let (tie, tie_root) = tie_frame(m, &frame, &fus_rot, side.sign);
            let mut net = Vector::ZERO;
            for s in &a.strips {
                let m_a = added_mass::strip_mass(a.rho, s.chord, s.dr);
                if s.tied {
                    let p = chord_point(tie_root, &tie, s, 0.5);
                    let acc = point(2, p);
                    forces.push((2, p, tie.normal * (-m_a * tie.normal.dot(acc))));
                } else {
                    let rho = chord_point(Vector::ZERO, &wing, s, 0.5);
                    let n = wing.normal;
                    forces.push((i, root + rho, n * (-m_a * n.dot(a_root))));
                    net -= n * (m_a * n.dot(alpha_wing.cross(rho)));
                }
            }
            forces.push((i, root, net));
        }
        for (slot, p, f) in forces {
            let body = &mut world.physics.bodies[loaded[slot]];
            let com = body.center_of_mass();
            body.add_force_at_point(f, p, true);
            self.wrenches[slot].0 += f;
            self.wrenches[slot].1 += (p - com).cross(f);
            self.added_mass_force += f;
        }
    }

    /// Crossflow drag on the body's slender parts, piece by piece, on the body that carries
    /// each; its wrench joins the carrier's.
    fn apply_body(&mut self, m: &Model, world: &mut World) {
        let a = &m.aero;
        let loaded = loaded_bodies(world);
        let frame = world.frame();
        // Every body's local frame is the robot frame at the reference pose; the abdomen's
        // origin is its pivot.
        let abdomen_pose = world.abdomen.map(|h| {
            *world.physics.bodies[h].position() * Pose::from_translation(-m.abdomen.pivot())
        });
        let mut total = Vector::ZERO;
        for e in &a.body {
            let (slot, pose) = match (e.on, abdomen_pose) {
                (Carrier::Abdomen, Some(p)) => (3, p),
                (Carrier::Abdomen, None) => continue,
                (Carrier::Fuselage, _) => (2, frame),
            };
            let body = &mut world.physics.bodies[loaded[slot]];
            let (from, to) = (pose.transform_point(e.from), pose.transform_point(e.to));
            let length = (to - from).length() / BODY_PIECES as f64;
            let axis = (to - from).normalize_or_zero();
            let com = body.center_of_mass();
            for k in 0..BODY_PIECES {
                let p = from + (to - from) * ((k as f64 + 0.5) / BODY_PIECES as f64);
                let air = a.wind - body.velocity_at_point(p);
                let f = crossflow_drag(air, axis, e.diameter, length, a.rho, a.body_cd);
                body.add_force_at_point(f, p, true);
                self.wrenches[slot].0 += f;
                self.wrenches[slot].1 += (p - com).cross(f);
                total += f;
            }
        }
        self.body_force = total;
    }

    fn apply_quadratic(&mut self, m: &Model, world: &mut World) {
        let fus_rot = *world.physics.bodies[world.fuselage].rotation();
        for (i, side) in world.sides.iter().enumerate() {
            let rate = world.relative_rate(side.wing_base, side.sign * Vector::X);
            let axis = fus_rot * (side.sign * Vector::X);
            let tau = -m.aero.quadratic_c * rate * rate.abs();
            world.physics.bodies[side.wing].add_torque(axis * tau, true);
            self.wrenches[i].1 = axis * tau;
            self.loads[i].moment_o = axis * tau;
            self.loads[i].flap_moment = tau;
        }
    }

    fn apply_blade(&mut self, m: &Model, world: &mut World) {
        let a = &m.aero;
        let lee = Coefficients::at(self.reynolds(m));
        let revolving = lee.scaled(a.lift_scale, a.drag_scale);
        let plate = (a.coefficients == CoefficientLaw::Regime)
            .then(|| Coefficients::plate(a.plate_cn90, lee.c_d0));
        let fixed_alpha = (a.aoa == AoaMode::Paper).then_some(a.paper_aoa);
        let frame = world.frame();
        let loaded = loaded_bodies(world);
        let split = a.rotational_loads && m.wing.feathering;
        let feathering = split.then(|| [0, 1].map(|i| world.feathering(m, i)));
        let bodies = &mut world.physics.bodies;
        let fus = &bodies[world.fuselage];
        // Per loaded body (left wing, right wing, fuselage): the force and its moment about
        // the world origin.
        let mut about_o = [(Vector::ZERO, Vector::ZERO); 3];
        for (i, side) in world.sides.iter().enumerate() {
            let rb = &bodies[side.wing];
            let wing = wing_frame(&m.wing, side.sign, rb.rotation());
            let origin = rb.translation();
            let (tie, tie_origin) = tie_frame(m, &frame, fus.rotation(), side.sign);
            let mut loads = WingLoads::default();
            // The strips' turning forces, which neither drag nor lift holds.
            let mut turning = Vector::ZERO;
            let mut damping = 0.0;
            for (strip, out) in a.strips.iter().zip(self.strips[i].iter_mut()) {
                let (body, f_frame, o) = if strip.tied {
                    (fus, &tie, tie_origin)
                } else {
                    (rb, &wing, origin)
                };
                let load = |f_frame: &StripFrame| {
                    let p = quarter_chord(o, f_frame, strip);
                    let air = a.wind - body.velocity_at_point(p);
                    let frame_air = a.wind - fus.velocity_at_point(p);
                    let beta = flapping_share(air - frame_air, frame_air, f_frame.span);
                    let coeffs = plate.map_or(revolving, |flat| revolving.blend(flat, beta));
                    let mut f = strip_force(
                        air,
                        f_frame,
                        strip.chord * strip.dr,
                        a.rho,
                        &coeffs,
                        fixed_alpha,
                    );
                    // The centre of pressure follows the angle the coefficients were taken at.
                    let alpha = fixed_alpha.unwrap_or(f.alpha);
                    let aft =
                        centre_of_pressure_aft_of_quarter_chord(a.centre_of_pressure, alpha, beta);
                    f.point = p + f_frame.chord * (aft * strip.chord);
                    if a.rotational_loads {
                        f.turning = turning_loads(
                            air,
                            body.angvel(),
                            f_frame,
                            strip.chord,
                            strip.dr,
                            a.rho,
                        );
                        f.quarter = p;
                    }
                    f
                };
                let f = match strip.give_k {
                    Some(k) => {
                        let spar = chord_point(o, f_frame, strip, 0.0);
                        give(f_frame, spar, k, out.twist, load)
                    }
                    None => load(f_frame),
                };
                if split && !strip.tied {
                    damping += turning_damping(
                        a.wind - body.velocity_at_point(f.quarter),
                        &f_frame.turned(f.twist, f.downstream),
                        f.quarter,
                        chord_point(o, f_frame, strip, 0.0),
                        strip.chord,
                        strip.dr,
                        a.rho,
                    );
                }
                let force = f.force();
                loads.drag += f.drag;
                loads.lift += f.lift;
                turning += f.turning.force;
                loads.drag_n += f.drag.length();
                loads.lift_n += f.lift.length();
                let moment = f.moment_about(Vector::ZERO);
                loads.moment_o += moment;
                let on = &mut about_o[if strip.tied { 2 } else { i }];
                on.0 += force;
                on.1 += moment;
                *out = f;
            }
            loads.aoa_r2 = match (m.wing.membrane_k, a.r2_strip) {
                // A strip of no width carries no load to give under: the twisted strip across
                // R2 says the angle the membrane meets the air at there.
                (Some(_), Some(k)) => self.strips[i][k].alpha,
                // The angle of attack at R2, for the probes (a strip of zero width there).
                _ => {
                    let r2 = Strip {
                        r: m.wing.r2,
                        chord: m.wing.chord(m.wing.r2),
                        dr: 0.0,
                        tied: false,
                        give_k: None,
                    };
                    let p = quarter_chord(origin, &wing, &r2);
                    let air = a.wind - rb.velocity_at_point(p);
                    strip_force(air, &wing, 0.0, a.rho, &revolving, None).alpha
                }
            };
            // A negative sum would make rapier's implicit damping a source; the explicit loads
            // then keep all of it.
            self.feathering_damping[i] = damping.max(0.0);
            loads.force = loads.drag + loads.lift + turning;
            // The flapping hinge A lies on the body x axis through the spar root; the tied
            // strips' load does not reach it.
            let axis = fus.rotation() * (side.sign * Vector::X);
            let (f, m) = about_o[i];
            loads.flap_moment = axis.dot(m - origin.cross(f));
            self.loads[i] = loads;
        }
        for ((w, (f, m)), h) in self.wrenches.iter_mut().zip(about_o).zip(loaded) {
            *w = (f, m - bodies[h].center_of_mass().cross(f));
        }
        for (i, side) in world.sides.iter().enumerate() {
            for (strip, f) in a.strips.iter().zip(&self.strips[i]) {
                let handle = if strip.tied {
                    world.fuselage
                } else {
                    side.wing
                };
                bodies[handle].add_force_at_point(f.drag + f.lift, f.point, true);
                if a.rotational_loads {
                    bodies[handle].add_force_at_point(f.turning.force, f.quarter, true);
                    bodies[handle].add_torque(f.turning.couple, true);
                }
            }
        }
        if let Some(feathering) = feathering {
            // As explicit loads the turning loads' damping of the feathering carried a large
            // step error (docs/accuracy.md): the part linear in the feathering rate becomes the
            // hinge's damping, which rapier integrates implicitly, and a torque pair at the
            // step's starting rate takes it out of the explicit loads, so that the two agree as
            // the step shrinks.
            for (i, side) in world.sides.iter().enumerate() {
                let (axis, rate) = feathering[i];
                let tau = axis * (self.feathering_damping[i] * rate);
                bodies[side.wing].add_torque(tau, true);
                bodies[side.wing_base].add_torque(-tau, true);
            }
            for i in 0..2 {
                world.set_feathering_damping(m, i, self.feathering_damping[i]);
            }
        }
    }
}

/// The wing's span, chord and normal in the world, from its body's rotation.
pub fn wing_frame(w: &WingModel, sign: f64, rot: &Rotation) -> StripFrame {
    StripFrame {
        span: *rot * wing::spar_dir(w, sign),
        chord: *rot * -Vector::X,
        normal: *rot * wing::normal_dir(w, sign),
    }
}

/// How far behind the quarter chord a strip's force acts, as a fraction of its chord, at
/// angle of attack `alpha` in [0, pi/2], for a strip whose flapping share of its air is `beta`
/// ([`flapping_share`]; only the regime law reads it).
pub fn centre_of_pressure_aft_of_quarter_chord(cp: CentreOfPressure, alpha: f64, beta: f64) -> f64 {
    use std::f64::consts::PI;
    match cp {
        CentreOfPressure::QuarterChord => 0.0,
        CentreOfPressure::Dickinson => 0.05 + 0.82 * alpha / PI - 0.25,
        CentreOfPressure::FlatPlate => 0.5 * alpha / PI,
        CentreOfPressure::Regime => {
            let revolving =
                centre_of_pressure_aft_of_quarter_chord(CentreOfPressure::Dickinson, alpha, 1.0);
            let plate =
                centre_of_pressure_aft_of_quarter_chord(CentreOfPressure::FlatPlate, alpha, 0.0);
            beta * revolving + (1.0 - beta) * plate
        }
    }
}

/// A strip's quarter-chord point: the spar is the leading edge.
fn quarter_chord(origin: Vector, f: &StripFrame, s: &Strip) -> Vector {
    chord_point(origin, f, s, 0.25)
}

/// The point of a strip `fraction` of its chord behind the spar (its leading edge).
pub fn chord_point(origin: Vector, f: &StripFrame, s: &Strip, fraction: f64) -> Vector {
    origin + f.span * s.r + f.chord * (fraction * s.chord)
}

/// The frame and origin of side `sign`'s tied root: the wing's rest pose on the fuselage
/// (flapped and feathered by nothing, so it sees the air as the fuselage moves through it),
/// its origin the spar root on the frame at `frame`, the fuselage turned by `fus_rot`.
fn tie_frame(m: &Model, frame: &Pose, fus_rot: &Rotation, sign: f64) -> (StripFrame, Vector) {
    (
        wing_frame(&m.wing, sign, fus_rot),
        frame.transform_point(wing::spar_root(m, sign)),
    )
}
