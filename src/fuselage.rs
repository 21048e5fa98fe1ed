//! The fuselage: the square carbon rod with the thorax post, the abdomen post, the tail hook,
//! the motion-capture markers and the rubber band's mass. The multibody's root: fixed to the
//! world on the bench, a free body in flight.

use crate::model::{box_inertia, Model};
use crate::rapier::prelude::*;
use crate::world::Builder;

/// Cross-section of the square carbon rod (estimated: a 3 mm square tube).
pub const ROD_SIDE: f64 = 3e-3;

/// The fuselage's mass properties in the body frame: the rod's parts and the band, each a
/// uniform bar along x, about their common centre of mass `fuselage.com_behind_nose_mm`
/// behind the nose (fitted so the whole robot's centre of mass lies at Table III's d_c).
pub fn mass_properties(m: &Model) -> MassProperties {
    let f = &m.fuselage;
    let mass = f.mass + f.band_mass;
    let centre = Vector::new(f.nose_x - f.com_behind_nose, 0.0, -m.crank.d2);
    let bar = |mass: f64, length: f64| {
        box_inertia(
            mass,
            Vector::new(length, ROD_SIDE, ROD_SIDE),
            &Matrix::IDENTITY,
        )
    };
    let inertia = bar(f.mass, f.rod_length) + bar(f.band_mass, f.band_length);
    crate::model::mass_properties(centre, mass, inertia)
}

/// Inserts the fuselage at `base`.
pub fn build(m: &Model, base: Pose, b: &mut Builder) -> RigidBodyHandle {
    let body = if m.fuselage.clamped {
        RigidBodyBuilder::fixed()
    } else {
        RigidBodyBuilder::dynamic()
    }
    .pose(base)
    .additional_mass_properties(mass_properties(m))
    .can_sleep(false)
    .build();
    let h = b.physics.insert_body(body);
    b.bodies.push(h);
    h
}
