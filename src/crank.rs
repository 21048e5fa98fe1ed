//! The crank-slider: the crank `l5` turning about O (the band's shaft, along the body's x
//! axis) and the connecting rod `l4` from the crank pin E to the slider D, which moves on the
//! symmetry plane along z. O lies `d2` below D's rest point.

use crate::model::{box_inertia, CrankModel, Model};
use crate::rapier::prelude::*;
use crate::world::{Builder, Configuration};

/// Crank-slider triangle O-E-D (the paper's Eq. (2)-(3) in the other direction): slider rise
/// x above its rest point for crank angle phi from the slider's line.
pub fn slider_rise(c: &CrankModel, phi: f64) -> Option<f64> {
    let (s, co) = phi.sin_cos();
    let under = c.l4 * c.l4 - c.l5 * c.l5 * s * s;
    (under >= 0.0).then(|| c.l5 * co + under.sqrt() - c.d2)
}

/// The rod's angle from the slider's line (rotation about x), for crank angle phi.
pub fn rod_angle(c: &CrankModel, phi: f64) -> f64 {
    (-c.l5 * phi.sin() / c.l4).asin()
}

/// The crank centre O in the body frame.
pub fn centre(c: &CrankModel) -> Vector {
    Vector::new(0.0, 0.0, -c.d2)
}

/// The crank pin E in the body frame.
pub fn pin(c: &CrankModel, phi: f64) -> Vector {
    centre(c) + Vector::new(0.0, -c.l5 * phi.sin(), c.l5 * phi.cos())
}

/// The crank's moment of inertia about its axis at O: its arm (a plate from O to E) and the
/// band's share, without the rod; at a dead centre it is most of what the band accelerates.
pub fn axis_inertia(m: &Model) -> f64 {
    let (c, t) = (&m.crank, m.thorax.plate_thickness);
    c.crank_mass * ((t * t + c.l5 * c.l5) / 12.0 + 0.25 * c.l5 * c.l5) + c.band_inertia
}

/// Inserts crank and rod; returns their handles. The rod's far end D joins the slider
/// (`thorax::build_slider`).
pub fn build(
    m: &Model,
    cfg: &Configuration,
    base: Pose,
    fuselage: RigidBodyHandle,
    b: &mut Builder,
) -> (RigidBodyHandle, RigidBodyHandle) {
    let c = &m.crank;
    let t = m.thorax.plate_thickness;
    let w = m.thorax.plate_width;
    let x_axis = base.rotation * Vector::X;

    // Crank: a PLA arm from O to E (local +z at phi = 0), plus the band's share about x.
    let mut crank_inertia = box_inertia(c.crank_mass, Vector::new(w, t, c.l5), &Matrix::IDENTITY);
    crank_inertia.x_axis.x += c.band_inertia;
    let crank_mp = crate::model::mass_properties(
        Vector::new(0.0, 0.0, c.l5 / 2.0),
        c.crank_mass,
        crank_inertia,
    );
    let o = centre(c);
    let crank_pose = base * Pose::from_parts(o, Rotation::from_axis_angle(Vector::X, cfg.phi));
    let crank = b.body(crank_pose, crank_mp);
    b.hinge(
        "crank",
        fuselage,
        crank,
        base.transform_point(o),
        x_axis,
        0.0,
        0.0,
    );

    // Rod: from E, local +z towards D.
    let rod_inertia = box_inertia(c.rod_mass, Vector::new(w, t, c.l4), &Matrix::IDENTITY);
    let rod_mp =
        crate::model::mass_properties(Vector::new(0.0, 0.0, c.l4 / 2.0), c.rod_mass, rod_inertia);
    let e = pin(c, cfg.phi);
    let rod_pose = base * Pose::from_parts(e, Rotation::from_axis_angle(Vector::X, cfg.rod));
    let rod = b.body(rod_pose, rod_mp);
    b.hinge(
        "crank_pin",
        crank,
        rod,
        base.transform_point(e),
        x_axis,
        0.0,
        0.0,
    );
    (crank, rod)
}
