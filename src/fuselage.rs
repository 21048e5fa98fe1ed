//! The fuselage: the square carbon rod with the thorax post, the abdomen post, the tail hook,
//! the rubber band's anchor and the motion-capture markers. The multibody's root.

use crate::model::{box_inertia, Model};
use crate::rapier::prelude::*;
use crate::world::Builder;

/// Cross-section of the square carbon rod (estimated: a 3 mm square tube).
const ROD_SIDE: f64 = 3e-3;

/// Inserts the fuselage at `base`: fixed to the world on the bench, free in flight.
pub fn build(m: &Model, base: Pose, b: &mut Builder) -> RigidBodyHandle {
    let f = &m.fuselage;
    // The rod runs from the nose backwards; its mass stands for all the fuselage's parts.
    let centre = Vector::new(f.nose_x - f.rod_length / 2.0, 0.0, -m.crank.d2);
    let inertia = box_inertia(
        f.mass,
        Vector::new(f.rod_length, ROD_SIDE, ROD_SIDE),
        &Matrix::IDENTITY,
    );
    let mprops = MassProperties::with_inertia_matrix(centre, f.mass, inertia);
    let body = if f.clamped {
        RigidBodyBuilder::fixed()
    } else {
        RigidBodyBuilder::dynamic()
    }
    .pose(base)
    .additional_mass_properties(mprops)
    .can_sleep(false)
    .build();
    let h = b.physics.insert_body(body);
    b.bodies.push(h);
    h
}
