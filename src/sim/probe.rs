//! Probes: what one [`Sample`] holds and how it is read from the world.

use super::aero;
use crate::model::{frames, inertia, AbdomenConfig, Model};
use crate::rapier::prelude::*;
use crate::world::{signed_angle, Hinge, World};

/// The robot's state at one instant, in SI units (angles in radians).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Sample {
    pub t: f64,
    /// Crank angle turned since release (unwrapped).
    pub crank: f64,
    pub turns_left: f64,
    pub band_torque: f64,
    /// Slider rise above its rest point.
    pub slider: f64,
    /// Wing-base angles theta_A, left and right.
    pub theta_a: [f64; 2],
    pub theta_b: [f64; 2],
    pub theta_c: [f64; 2],
    /// Feathering deflection of each wing about its spar.
    pub feather: [f64; 2],
    /// Abdomen angle above the horizontal (NaN without an abdomen rod).
    pub theta_d: f64,
    /// Its rate relative to the fuselage, and (filled after the run) its acceleration.
    pub theta_d_rate: f64,
    pub theta_d_acc: f64,
    pub kinetic: f64,
    pub gravity_potential: f64,
    pub spring_potential: f64,
    pub band_work: f64,
    /// Work done by the air on the wings since release (negative: the air takes energy).
    pub aero_work: f64,
    /// Work done by the band's viscous loss (negative).
    pub loss_work: f64,
    /// Largest loop-closure drift over the closures.
    pub loop_drift: f64,
    /// Vertical forces on the slider D over the last step (Fig. amended b), body z up:
    /// F1 from the connecting rod, F2 from the abdomen's front hinge (0 without an undulating
    /// abdomen), F3 = F1 + F2.
    pub slider_f1: f64,
    pub slider_f2: f64,
    pub slider_f3: f64,
    /// The air's moment about each flapping hinge A (the paper's M_Fdrag, Eq. 17).
    pub aero_moment: [f64; 2],
    /// The paper's scalar sums per wing (Eqs. 13-14): drag and lift magnitudes.
    pub drag_n: [f64; 2],
    pub lift_n: [f64; 2],
    /// The air's whole force on the robot (both wings, the tie, the body drag, the explicit
    /// added mass), fuselage frame (x forward, y left, z up).
    pub aero_force: [f64; 3],
    /// Both wings' drag, fuselage frame.
    pub drag_body: [f64; 3],
    /// The air's whole pitching moment about the robot's centre of mass, nose-up positive.
    pub aero_pitch: f64,
    /// The pitch hold's moment on the fuselage (`flight.pitch_hold`), nose-up positive: what
    /// the modelled loads lack to fly the held attitude.
    pub hold_pitch: f64,
    /// Geometric angle of attack at R2, per wing (with the membrane's give, the twisted strip's
    /// across R2).
    pub aoa_r2: [f64; 2],
    pub reynolds: f64,
    /// The paper's pitching moments (Eq. 23), filled after the run: M_drag, M_abdomen, M_total.
    pub m_drag: f64,
    pub m_abdomen: f64,
    pub m_total: f64,
    /// The robot's centre of mass and its velocity, world frame.
    pub com: [f64; 3],
    pub com_vel: [f64; 3],
    /// The fuselage's roll, pitch and yaw as the motion-capture README defines them
    /// (Z-Y-X; negative pitch = nose up).
    pub rpy: [f64; 3],
    /// Roll, pitch and yaw against the flight path, unwrapped ([`frames::path_attitude`]),
    /// filled after the run.
    pub path_attitude: [f64; 3],
}

impl Sample {
    pub fn mean_theta_a(&self) -> f64 {
        0.5 * (self.theta_a[0] + self.theta_a[1])
    }
    /// Kinetic + gravitational + spring energy.
    pub fn mechanical_energy(&self) -> f64 {
        self.kinetic + self.gravity_potential + self.spring_potential
    }
}

/// The crank's angle relative to the fuselage, wrapped to (-pi, pi].
pub fn crank_angle_wrapped(world: &World) -> f64 {
    let b = world.bodies();
    let q = b[world.fuselage].rotation().inverse() * *b[world.crank].rotation();
    signed_angle(q, Vector::X)
}

/// Kinetic energy of every moving body: translation of the centre of mass plus rotation.
pub fn kinetic_energy(world: &World) -> f64 {
    let bodies = world.bodies();
    world
        .bodies
        .iter()
        .map(|h| body_kinetic_energy(&bodies[*h]))
        .sum()
}

/// One body's kinetic energy (zero for a fixed body).
pub fn body_kinetic_energy(rb: &RigidBody) -> f64 {
    if !rb.is_dynamic() {
        return 0.0;
    }
    let (w_local, iw) = spin(rb);
    0.5 * rb.mass() * rb.linvel().length_squared() + 0.5 * w_local.dot(iw)
}

/// A body's angular velocity and its angular momentum about its centre of mass, both in the
/// body's frame.
fn spin(rb: &RigidBody) -> (Vector, Vector) {
    let w_local = rb.rotation().inverse() * rb.angvel();
    let inertia = rb
        .mass_properties()
        .local_mprops
        .reconstruct_inertia_matrix();
    (w_local, inertia * w_local)
}

/// Energy stored in a hinge's spring.
pub fn spring_energy(h: &Hinge, bodies: &RigidBodySet) -> f64 {
    let d = h.deflection(bodies);
    0.5 * h.k * d * d
}

/// Kinetic, gravitational and spring energy: the mechanical energy of the balance.
pub fn mechanical_energy(world: &World, g: f64) -> [f64; 3] {
    [
        kinetic_energy(world),
        gravity_potential(world, g),
        world
            .hinges
            .iter()
            .map(|h| spring_energy(h, world.bodies()))
            .sum(),
    ]
}

/// Gravitational potential energy, zero at the world origin's height.
pub fn gravity_potential(world: &World, g: f64) -> f64 {
    let bodies = world.bodies();
    world
        .bodies
        .iter()
        .filter(|h| bodies[**h].is_dynamic())
        .map(|h| bodies[*h].mass() * g * bodies[*h].center_of_mass().z)
        .sum()
}

/// Reads the probe quantities that come straight from the world. The integrals (band and
/// drag work) and the crank's unwrapped angle are kept by the simulation.
pub fn read(m: &Model, world: &World, sample: &mut Sample) {
    let bodies = world.bodies();
    let fus = world.frame();
    sample.slider = fus
        .inverse_transform_point(bodies[world.slider].translation())
        .z;
    sample.spring_potential = world.hinges.iter().map(|h| spring_energy(h, bodies)).sum();
    for (i, side) in world.sides.iter().enumerate() {
        let find = |name, child| world.hinge_deflection(name, child);
        sample.theta_a[i] = find("A", side.wing_base);
        sample.theta_b[i] = find("B", side.wall);
        sample.theta_c[i] = find("C", side.wall);
        sample.feather[i] = find("feather", side.wing);
    }
    sample.theta_d = match world.abdomen {
        Some(h) if m.abdomen.config == AbdomenConfig::Undulating => {
            let q = fus.rotation.inverse() * *bodies[h].rotation();
            m.abdomen.theta_d0 + signed_angle(q, Vector::Y)
        }
        Some(_) => m.abdomen.theta_d0,
        None => f64::NAN,
    };
    sample.theta_d_rate = match world.abdomen {
        Some(h) if m.abdomen.config == AbdomenConfig::Undulating => {
            world.relative_rate(h, Vector::Y)
        }
        _ => 0.0,
    };
    let (com, vel) = centre_of_mass_and_velocity(world);
    sample.com = com.to_array();
    sample.com_vel = vel.to_array();
    sample.rpy = frames::rpy(fus.rotation);
    sample.kinetic = kinetic_energy(world);
    sample.gravity_potential = gravity_potential(world, m.sim.gravity);
    sample.loop_drift = world
        .closures
        .iter()
        .map(|c| c.drift(bodies))
        .fold(0.0, f64::max);
    let [f1, f2] = slider_forces(world);
    sample.slider_f1 = f1;
    sample.slider_f2 = f2;
    sample.slider_f3 = f1 + f2;
}

/// The vertical (body z) forces on the slider over the last step: [F1 from the connecting rod
/// (closure `rod_slider`), F2 from the abdomen's front hinge (closure `abdomen_slot`, 0 where
/// there is none)].
pub fn slider_forces(world: &World) -> [f64; 2] {
    let up = *world.bodies()[world.fuselage].rotation() * Vector::Z;
    ["rod_slider", "abdomen_slot"].map(|name| {
        world
            .closures
            .iter()
            .find(|c| c.name == name && c.body2 == world.slider)
            .map(|c| c.force_on_body2(&world.physics).dot(up))
            .unwrap_or(0.0)
    })
}

/// The robot's centre of mass, world frame.
pub fn centre_of_mass(world: &World) -> Vector {
    centre_of_mass_and_velocity(world).0
}

/// The robot's mass: every body's.
pub fn mass(world: &World) -> f64 {
    let bodies = world.bodies();
    world.bodies.iter().map(|h| bodies[*h].mass()).sum()
}

/// The robot's centre of mass and its velocity, world frame.
pub fn centre_of_mass_and_velocity(world: &World) -> (Vector, Vector) {
    let bodies = world.bodies();
    let (m, mx, mv) =
        world
            .bodies
            .iter()
            .fold((0.0, Vector::ZERO, Vector::ZERO), |(m, mx, mv), h| {
                let rb = &bodies[*h];
                let k = rb.mass();
                (m + k, mx + rb.center_of_mass() * k, mv + rb.linvel() * k)
            });
    (mx / m, mv / m)
}

/// The robot's angular momentum about its centre of mass, world frame: each body's spin
/// plus its mass's moment of momentum relative to the centre of mass.
pub fn angular_momentum(world: &World) -> Vector {
    let (c, v) = centre_of_mass_and_velocity(world);
    let bodies = world.bodies();
    world.bodies.iter().fold(Vector::ZERO, |l, h| {
        let rb = &bodies[*h];
        let own = *rb.rotation() * spin(rb).1;
        l + own + (rb.center_of_mass() - c).cross(rb.linvel() - v) * rb.mass()
    })
}

/// The robot's inertia tensor about its centre of mass `c`, world axes.
pub fn inertia_about(world: &World, c: Vector) -> Matrix {
    let bodies = world.bodies();
    world.bodies.iter().fold(Matrix::ZERO, |i, h| {
        let rb = &bodies[*h];
        let r = Matrix::from_quat(*rb.rotation());
        let own = r
            * rb.mass_properties()
                .local_mprops
                .reconstruct_inertia_matrix()
            * r.transpose();
        i + own + inertia::offset_inertia(rb.center_of_mass() - c) * rb.mass()
    })
}

/// A moment's pitch component, nose-up positive, for a body at rotation `rot`: a positive
/// rotation about the body's +y takes the nose down.
pub fn nose_up(rot: Rotation, moment: Vector) -> f64 {
    -moment.dot(rot * Vector::Y)
}

/// Reads the aerodynamics stage's last loads into the sample.
pub fn read_aero(m: &Model, world: &World, stage: &aero::Stage, sample: &mut Sample) {
    let fus = world.bodies()[world.fuselage].position();
    let to_body = |v: Vector| (fus.rotation.inverse() * v).to_array();
    let [l, r] = &stage.loads;
    sample.aero_moment = [l.flap_moment, r.flap_moment];
    sample.drag_n = [l.drag_n, r.drag_n];
    sample.lift_n = [l.lift_n, r.lift_n];
    let (force, about_com) = stage.resultant(world, centre_of_mass(world));
    sample.aero_force = to_body(force);
    sample.drag_body = to_body(l.drag + r.drag);
    sample.aero_pitch = nose_up(fus.rotation, about_com);
    sample.aoa_r2 = [l.aoa_r2, r.aoa_r2];
    sample.reynolds = stage.reynolds(m);
}

/// Fills what needs neighbouring samples: theta_D'' by central differences, then the paper's
/// pitching moments (Eq. 23), written as the paper writes them:
/// M_total = F_drag (d_c - cbar/4) + m2 (g cos theta_D + d5 theta_D'') d5, with F_drag
/// positive when the wing moves up (the sign of Eq. 8: positive with F1 upward), so
/// F_drag = -(the drag's body-z component).
pub fn finish(m: &Model, samples: &mut [Sample]) {
    let rot: Vec<Rotation> = samples
        .iter()
        .map(|s| frames::rotation_of_rpy(s.rpy))
        .collect();
    let vel: Vec<[f64; 3]> = samples.iter().map(|s| s.com_vel).collect();
    for (s, a) in samples.iter_mut().zip(frames::path_attitude(&rot, &vel)) {
        s.path_attitude = a;
    }
    let n = samples.len();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let dt = samples[b].t - samples[a].t;
        samples[i].theta_d_acc = if dt > 0.0 {
            (samples[b].theta_d_rate - samples[a].theta_d_rate) / dt
        } else {
            0.0
        };
    }
    let (ab, g) = (&m.abdomen, m.sim.gravity);
    for s in samples.iter_mut() {
        s.m_drag = -s.drag_body[2] * (m.fuselage.dc - m.wing.cbar / 4.0);
        s.m_abdomen = if s.theta_d.is_finite() {
            ab.m2 * (g * s.theta_d.cos() + ab.d5 * s.theta_d_acc) * ab.d5
        } else {
            0.0
        };
        s.m_total = s.m_drag + s.m_abdomen;
    }
}
