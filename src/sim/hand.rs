//! The hand's throw (`flight.throw_s`): before it lets go, the hand carries the robot from
//! rest along a uniformly accelerated path to the release state, while the band, let go as
//! the throw starts, drives the wings. A robot released from rest wings starts its first
//! stroke at the let-go; the trials' robots had beaten for about 0.2 s by then (their pitch
//! shows no beat before the throw starts: docs/validation.md, "The hand's throw, and the
//! beat's phase at the let-go").
//!
//! The hand is a stiff, critically damped servo on the fuselage, its gains from the whole
//! robot's mass and inertia: what holds the robot against its own wing beats is what a
//! hand's grip does, and none of it acts after the let-go.

use super::probe;
use super::watch::Work;
use crate::model::FlightModel;
use crate::rapier::prelude::*;
use crate::world::World;
use std::f64::consts::TAU;

/// The hand's natural frequency with the whole robot's mass and inertia, Hz: far above the
/// wing beat (7-8 Hz), so that the beats rock the held fuselage by about 0.1 deg (by 0.5 deg
/// at 25 Hz), and low enough that the explicit servo is stable at the scenes' steps
/// (2 pi f dt = 0.16 at 5e-4 s).
pub const HAND_HZ: f64 = 50.0;

/// The throw's path, a time `t` before the let-go (t in [-throw_s, 0]): from rest at
/// -throw_s to the release state at 0, at a uniform acceleration of the robot frame's
/// position and of its pitch.
#[derive(Debug, Clone, Copy)]
pub struct Throw {
    duration: f64,
    /// At the let-go: the robot frame's origin, velocity, pitch (about +y, nose down
    /// positive) and pitch rate.
    origin: Vector,
    velocity: Vector,
    pitch: f64,
    pitch_rate: f64,
    /// The last step's force at the frame's origin and torque on the fuselage, for the
    /// hand's work.
    pub force: Vector,
    pub torque: Vector,
}

impl Throw {
    /// The throw of `flight` ending at the let-go with the robot frame at `origin`; none for a
    /// release without one.
    pub fn new(flight: &FlightModel, origin: Vector) -> Option<Self> {
        (flight.throw_s > 0.0).then_some(Throw {
            duration: flight.throw_s,
            origin,
            velocity: flight.release_velocity,
            pitch: flight.release_pitch,
            pitch_rate: flight.release_pitch_rate,
            force: Vector::ZERO,
            torque: Vector::ZERO,
        })
    }

    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The robot frame's pose at `t` (s before the let-go, negative), its velocity and its
    /// angular velocity.
    pub fn at(&self, t: f64) -> (Pose, Vector, Vector) {
        let big_t = self.duration;
        let since = (t + big_t).clamp(0.0, big_t);
        // Covered from rest to the let-go at a uniform acceleration: the share of the final
        // rate reached, and of the final rate times the throw left to cover.
        let rate_share = since / big_t;
        let left = (since * since - big_t * big_t) / (2.0 * big_t);
        let pitch = self.pitch + self.pitch_rate * left;
        let pose = Pose::from_parts(
            self.origin + self.velocity * left,
            Rotation::from_axis_angle(Vector::Y, pitch),
        );
        (
            pose,
            self.velocity * rate_share,
            Vector::Y * (self.pitch_rate * rate_share),
        )
    }

    /// The hand's grip at `t`: a force at the robot frame's origin and a torque on the
    /// fuselage towards the throw's pose and velocity there.
    pub fn apply(&mut self, world: &mut World, t: f64) {
        let (want, want_v, want_w) = self.at(t);
        let frame = world.frame();
        let c = probe::centre_of_mass(world);
        let mass = probe::mass(world);
        let inertia = probe::inertia_about(world, c);
        let omega = TAU * HAND_HZ;
        let fus = &mut world.physics.bodies[world.fuselage];
        let at = frame.translation;
        let v = fus.velocity_at_point(at);
        let w = fus.angvel();
        let turn = (want.rotation * frame.rotation.inverse()).to_scaled_axis();
        self.force = ((want.translation - at) * omega * omega + (want_v - v) * 2.0 * omega) * mass;
        self.torque = inertia * (turn * omega * omega + (want_w - w) * 2.0 * omega);
        fus.add_force_at_point(self.force, at, true);
        fus.add_torque(self.torque, true);
    }

    /// The hand's work over a step of `dt` from the frame origin's velocity `v0` and the
    /// fuselage's angular velocity `w0` before it, the force and torque held over the step.
    pub fn work(&self, world: &World, (v0, w0): (Vector, Vector), dt: f64) -> f64 {
        let fus = &world.physics.bodies[world.fuselage];
        let (v1, w1) = (
            fus.velocity_at_point(world.frame().translation),
            fus.angvel(),
        );
        0.5 * dt * (self.force.dot(v0 + v1) + self.torque.dot(w0 + w1))
    }
}

/// The energy account of a throw, taken at the let-go, J: the change of the robot's
/// mechanical energy over it and the work that made it; and how long it lasted, s.
#[derive(Debug, Clone, Copy)]
pub struct Thrown {
    pub energy_change: f64,
    pub work: Work,
    pub duration: f64,
}
