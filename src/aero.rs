//! The aerodynamics stage: forces of the air on the wings, injected before each rapier step.
//!
//! For now the lumped quadratic model of the mechanism issue: each flapping hinge feels the
//! paper's drag moment M_Fdrag (Eq. 16) for a flat wing held at a fixed angle of attack,
//! `-c theta_a'|theta_a'|` with `c = 1/2 rho C_D int c(r) r^3 dr` over the planform.

use crate::model::Model;
use crate::rapier::prelude::*;
use crate::scene::AeroModel;
use crate::world::World;

/// Applies the air's torques; returns each side's drag torque about its flapping axis.
pub fn apply(m: &Model, world: &mut World) -> [f64; 2] {
    let mut out = [0.0; 2];
    if m.aero.model == AeroModel::None {
        return out;
    }
    let bodies = &mut world.physics.bodies;
    let fus_rot = *bodies[world.fuselage].rotation();
    let fus_w = bodies[world.fuselage].angvel();
    for (i, side) in world.sides.iter().enumerate() {
        let axis = fus_rot * (side.sign * Vector::X);
        let rate = (bodies[side.wing_base].angvel() - fus_w).dot(axis);
        let tau = -m.aero.quadratic_c * rate * rate.abs();
        bodies[side.wing].add_torque(axis * tau, true);
        out[i] = tau;
    }
    out
}
