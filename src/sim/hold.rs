//! The pitch hold stage (`flight.pitch_hold`, set by `--hold-pitch` of `brb validate`, `fit`
//! and `compare`): a servo on the fuselage that makes the free body fly a prescribed pitch,
//! its translation free. Its moment is what the modelled loads lack to fly that attitude;
//! divided by the weight, it is the shift of the centre of mass along the body that would
//! supply it.

use super::probe;
use crate::model::{frames, PitchHold};
use crate::rapier::prelude::*;
use crate::world::World;
use std::f64::consts::TAU;

/// The servo, critically damped, its gains from the whole robot's pitch inertia about its
/// centre of mass at release.
#[derive(Debug, Clone, Copy)]
pub struct Servo {
    stiffness: f64,
    damping: f64,
    /// The last step's moment, nose-up positive (N m), and the torque it put on the fuselage.
    pub moment: f64,
    pub torque: Vector,
}

impl Servo {
    pub fn new(hold: &PitchHold, world: &World) -> Self {
        let c = probe::centre_of_mass(world);
        let inertia = Vector::Y.dot(probe::inertia_about(world, c) * Vector::Y);
        let omega = TAU * hold.frequency_hz;
        Servo {
            stiffness: inertia * omega * omega,
            damping: 2.0 * inertia * omega,
            moment: 0.0,
            torque: Vector::ZERO,
        }
    }

    /// The servo's torque at `t` on the fuselage, about the Z-Y-X pitch axis (the world's y
    /// turned by the yaw), from the fuselage's pitch and its rate about that axis.
    pub fn apply(&mut self, hold: &PitchHold, world: &mut World, t: f64) {
        let (want, want_rate) = hold.at(t);
        let fus = &mut world.physics.bodies[world.fuselage];
        let [_, pitch, yaw] = frames::rpy(*fus.rotation());
        let axis = Rotation::from_axis_angle(Vector::Z, yaw) * Vector::Y;
        let rate = fus.angvel().dot(axis);
        let about_axis = self.stiffness * (want - pitch) + self.damping * (want_rate - rate);
        self.torque = axis * about_axis;
        // A positive rotation about the pitch axis takes the nose down.
        self.moment = -about_axis;
        fus.add_torque(self.torque, true);
    }
}
