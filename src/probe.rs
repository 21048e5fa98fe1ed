//! Probes: what one [`Sample`] holds and how it is read from the world.

use crate::model::Model;
use crate::rapier::prelude::*;
use crate::world::{signed_angle, World};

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
    pub drag_torque: [f64; 2],
    pub kinetic: f64,
    pub gravity_potential: f64,
    pub spring_potential: f64,
    pub band_work: f64,
    pub drag_work: f64,
    /// Largest loop-closure drift over the closures.
    pub loop_drift: f64,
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
        .map(|h| {
            let rb = &bodies[*h];
            if !rb.is_dynamic() {
                return 0.0;
            }
            let mp = &rb.mass_properties().local_mprops;
            let w_local = rb.rotation().inverse() * rb.angvel();
            let iw = mp.reconstruct_inertia_matrix() * w_local;
            0.5 * rb.mass() * rb.linvel().length_squared() + 0.5 * w_local.dot(iw)
        })
        .sum()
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
    let fus = bodies[world.fuselage].position();
    sample.slider = fus
        .inverse_transform_point(bodies[world.slider].translation())
        .z;
    let mut spring = 0.0;
    for h in &world.hinges {
        let d = h.deflection(bodies);
        spring += 0.5 * h.k * d * d;
    }
    sample.spring_potential = spring;
    for (i, side) in world.sides.iter().enumerate() {
        let find = |name, child| world.hinge_deflection(name, child);
        sample.theta_a[i] = find("A", side.wing_base);
        sample.theta_b[i] = find("B", side.wall);
        sample.theta_c[i] = find("C", side.wall);
        sample.feather[i] = find("feather", side.wing);
    }
    sample.theta_d = match world.abdomen {
        Some(h) if m.abdomen.config == crate::scene::AbdomenConfig::Undulating => {
            let q = fus.rotation.inverse() * *bodies[h].rotation();
            m.abdomen.theta_d0 + signed_angle(q, Vector::Y)
        }
        Some(_) => m.abdomen.theta_d0,
        None => f64::NAN,
    };
    sample.kinetic = kinetic_energy(world);
    sample.gravity_potential = gravity_potential(world, m.sim.gravity);
    sample.loop_drift = world
        .closures
        .iter()
        .map(|c| c.drift(bodies))
        .fold(0.0, f64::max);
}
