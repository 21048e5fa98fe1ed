//! The momentum stage of free flight (`sim.conserve_momentum`): rapier's multibody conserves
//! momentum and angular momentum only to first order in the step (tests/flight.rs), so after
//! each step the whole robot gets the rigid motion that restores what the external forces,
//! gravity and the air, should have left it.

use super::aero;
use super::probe;
use crate::rapier::prelude::*;
use crate::world::World;

/// The free robot's mass, and the momentum and angular momentum about its centre of mass
/// that the external forces have left it since release.
#[derive(Debug, Clone, Copy)]
pub struct Momentum {
    mass: f64,
    linear: Vector,
    angular: Vector,
}

/// The external impulse rate on the whole robot: force, and moment about its centre of mass.
pub type ExternalRate = (Vector, Vector);

impl Momentum {
    /// The robot's momenta as released.
    pub fn of(world: &World) -> Self {
        let mass = probe::mass(world);
        let (_, v) = probe::centre_of_mass_and_velocity(world);
        Momentum {
            mass,
            linear: v * mass,
            angular: probe::angular_momentum(world),
        }
    }

    /// Gravity and the air's loads, the latter's moment taken about the centre of mass, at
    /// the start of a step.
    pub fn external_rate(&self, world: &World, air: &aero::Stage) -> ExternalRate {
        let c = probe::centre_of_mass(world);
        let (f, tau) = air.resultant(world, c);
        (f + world.physics.gravity * self.mass, tau)
    }

    /// After a step of `dt` under `external`: what the step should have left, restored by a
    /// rigid motion of the whole robot.
    pub fn restore(&mut self, world: &mut World, (f, tau): ExternalRate, dt: f64) {
        self.linear += f * dt;
        self.angular += tau * dt;
        let (c, v) = probe::centre_of_mass_and_velocity(world);
        let dv = self.linear / self.mass - v;
        let dl = self.angular - probe::angular_momentum(world);
        world.add_rigid_velocity(dv, probe::inertia_about(world, c).inverse() * dl, c);
    }
}
