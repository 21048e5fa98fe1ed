//! The mutable state: the rapier world of one robot and the handles of its parts.
//!
//! [`World::build`] assembles the mechanism from a [`Model`] at the configuration that the
//! crank's start angle dictates. The tree is one rapier multibody rooted at the fuselage:
//!
//! ```text
//! fuselage ─┬─ slider              (prismatic, body z)
//!           ├─ wing_base[s] ─┬─ wall[s]   (A, B: revolute about x, TPU springs)
//!           │                └─ wing[s]   (feathering hinge along the spar)
//!           ├─ crank ── rod     (O, E: revolute about x)
//!           └─ abdomen          (pivot: revolute about y)
//! ```
//! and impulse joints close the loops: wall-slider at C, rod-slider at D, abdomen-slider
//! (a pin in a slot: the TPU front hinge slides along the rod). Each closure locks only the
//! in-plane rows it needs; the tree already keeps every part in its plane.
//!
//! Every body's local frame is the body frame at the mechanism's reference pose (identity
//! rotation), so a hinge's deflection is the signed angle of the child relative to the
//! parent about the hinge axis.

use super::builder::{Builder, Closure, Hinge};
use super::{abdomen, crank, fuselage, thorax, wing};
use crate::model::{Configuration, Model};
use crate::rapier::prelude::*;

/// The sides' names in the order of [`World::sides`].
pub const SIDES: [&str; 2] = ["left", "right"];

/// One side of the thorax and its wing. `sign` is +1 left (y > 0), -1 right.
#[derive(Debug, Clone, Copy)]
pub struct Side {
    pub sign: f64,
    pub wing_base: RigidBodyHandle,
    pub wall: RigidBodyHandle,
    pub wing: RigidBodyHandle,
}

/// The robot in a rapier world.
pub struct World {
    pub physics: PhysicsWorld,
    pub fuselage: RigidBodyHandle,
    pub slider: RigidBodyHandle,
    pub crank: RigidBodyHandle,
    pub rod: RigidBodyHandle,
    pub sides: [Side; 2],
    /// Present when the abdomen is `fixed` or `undulating`.
    pub abdomen: Option<RigidBodyHandle>,
    pub hinges: Vec<Hinge>,
    pub closures: Vec<Closure>,
    /// Every body, for energy sums.
    pub bodies: Vec<RigidBodyHandle>,
    /// A joint of the multibody, to reach its generalized velocities.
    pub root_joint: Option<MultibodyJointHandle>,
    /// Where the fuselage body's origin (its centre of mass) sits in the robot frame.
    fuselage_centre: Vector,
}

impl World {
    /// Builds the robot at crank angle `model.crank.start_angle`, with the fuselage at `base`.
    pub fn build(model: &Model, base: Pose) -> Option<World> {
        let cfg = Configuration::at_crank_angle(model, model.crank.start_angle)?;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -model.sim.gravity);
        let ip = &mut physics.integration_parameters;
        ip.dt = model.sim.dt;
        ip.num_solver_iterations = model.sim.substeps;
        ip.num_internal_pgs_iterations = model.sim.pgs_iterations;
        ip.warmstart_joints = true;

        let mut b = Builder::new(&mut physics);
        let fuselage = fuselage::build(model, base, &mut b);
        let (crank, rod) = crank::build(model, &cfg, base, fuselage, &mut b);
        let slider = thorax::build_slider(model, &cfg, base, fuselage, rod, &mut b);
        let sides = [1.0, -1.0].map(|sign| {
            let (wing_base, wall) =
                thorax::build_side(model, &cfg, base, sign, fuselage, slider, &mut b);
            let wing = wing::build(model, &cfg, base, sign, wing_base, &mut b);
            Side {
                sign,
                wing_base,
                wall,
                wing,
            }
        });
        let abdomen = abdomen::build(model, &cfg, base, fuselage, slider, &mut b);

        let (bodies, hinges, closures, root_joint) = b.finish();
        // The band's viscous loss acts on the crank's joint as its damping, which rapier
        // integrates implicitly: at a dead centre only the crank, the band's share and the rod
        // move (1.4e-8 kg m^2), against the loss a 64 us time constant, about one step; as an
        // explicit torque it would need steps well below that.
        set_joint_damping(&mut physics, crank, model.band.damping)?;
        // Rapier folds the additional mass properties in at the first step; the probes and
        // the release need them from the start.
        for h in &bodies {
            let colliders = &physics.colliders;
            physics.bodies[*h].recompute_mass_properties_from_colliders(colliders);
        }
        Some(World {
            physics,
            fuselage,
            slider,
            crank,
            rod,
            sides,
            abdomen,
            hinges,
            closures,
            bodies,
            root_joint,
            fuselage_centre: fuselage::centre(model),
        })
    }

    /// Adds to the whole robot a rigid motion of the free fuselage: velocity `v` of the
    /// point `at` and angular velocity `w`, world frame (no-op when clamped). The joints'
    /// own rates are kept.
    pub fn add_rigid_velocity(&mut self, v: Vector, w: Vector, at: Vector) {
        if !self.physics.bodies[self.fuselage].is_dynamic() {
            return;
        }
        let Some((mb, _)) = self
            .root_joint
            .and_then(|h| self.physics.multibody_joints.get_mut(h))
        else {
            return;
        };
        // A free root's six coordinates come first: the velocity of the root body's centre of
        // mass, then its angular velocity, world axes; the links' velocities follow from them.
        let root = &self.physics.bodies[self.fuselage];
        let v_root = v + w.cross(root.center_of_mass() - at);
        let mut q = mb.generalized_velocity_mut();
        for i in 0..3 {
            q[i] += v_root[i];
            q[3 + i] += w[i];
        }
        for h in &self.bodies {
            let rb = &mut self.physics.bodies[*h];
            let lin = rb.linvel() + v + w.cross(rb.center_of_mass() - at);
            let ang = rb.angvel() + w;
            rb.set_linvel(lin, true);
            rb.set_angvel(ang, true);
        }
    }

    /// The robot frame in the world: x forward, y left, z up, origin at the slider's rest
    /// point D; it moves with the fuselage.
    pub fn frame(&self) -> Pose {
        *self.physics.bodies[self.fuselage].position()
            * Pose::from_translation(-self.fuselage_centre)
    }

    /// The angular rate of `body` relative to the fuselage about `axis` (fuselage frame), rad/s.
    pub fn relative_rate(&self, body: RigidBodyHandle, axis: Vector) -> f64 {
        let b = &self.physics.bodies;
        let axis = *b[self.fuselage].rotation() * axis;
        (b[body].angvel() - b[self.fuselage].angvel()).dot(axis)
    }

    /// The crank's rate about the fuselage's x axis relative to the fuselage, rad/s.
    pub fn crank_rate(&self) -> f64 {
        self.relative_rate(self.crank, Vector::X)
    }

    /// Side `i`'s feathering hinge: its axis (the spar, world frame) and the wing's rate about
    /// it relative to the wing base, rad/s.
    pub fn feathering(&self, model: &Model, i: usize) -> (Vector, f64) {
        let (b, side) = (&self.physics.bodies, &self.sides[i]);
        let axis = *b[side.wing].rotation() * wing::spar_dir(&model.wing, side.sign);
        let rate = (b[side.wing].angvel() - b[side.wing_base].angvel()).dot(axis);
        (axis, rate)
    }

    /// Sets the damping of side `i`'s feathering hinge, N m s/rad (no-op for a welded wing),
    /// which rapier integrates implicitly.
    pub fn set_feathering_damping(&mut self, model: &Model, i: usize, c: f64) {
        if model.wing.feathering {
            set_joint_damping(&mut self.physics, self.sides[i].wing, c);
        }
    }

    pub fn bodies(&self) -> &RigidBodySet {
        &self.physics.bodies
    }

    /// Deflection of the hinge `name` that carries `child` (0 where there is none, e.g. the
    /// feathering hinge of a welded wing).
    pub fn hinge_deflection(&self, name: &str, child: RigidBodyHandle) -> f64 {
        self.hinges
            .iter()
            .find(|h| h.name == name && h.child == child)
            .map(|h| h.deflection(&self.physics.bodies))
            .unwrap_or(0.0)
    }
    /// A body's name and side, for messages.
    pub fn body_name(&self, h: RigidBodyHandle) -> String {
        let named = [
            ("fuselage", Some(self.fuselage)),
            ("slider", Some(self.slider)),
            ("crank", Some(self.crank)),
            ("rod", Some(self.rod)),
            ("abdomen", self.abdomen),
        ];
        if let Some((name, _)) = named.iter().find(|(_, b)| *b == Some(h)) {
            return (*name).into();
        }
        for (s, side) in self.sides.iter().zip(SIDES) {
            for (name, b) in [
                ("wing_base", s.wing_base),
                ("wall", s.wall),
                ("wing", s.wing),
            ] {
                if b == h {
                    return format!("{side} {name}");
                }
            }
        }
        "body".into()
    }

    /// A hinge's name and side, for messages.
    pub fn hinge_name(&self, h: &Hinge) -> String {
        for (s, side) in self.sides.iter().zip(SIDES) {
            if [s.wing_base, s.wall, s.wing].contains(&h.child) {
                return format!("hinge {} ({side})", h.name);
            }
        }
        format!("hinge {}", h.name)
    }
}

/// Sets the damping of the one degree of freedom of the tree joint that carries `body`,
/// N m s/rad, which rapier's multibody integrates implicitly.
fn set_joint_damping(physics: &mut PhysicsWorld, body: RigidBodyHandle, c: f64) -> Option<()> {
    let link = *physics.multibody_joints.rigid_body_link(body)?;
    let mb = physics.multibody_joints.get_multibody_mut(link.multibody)?;
    let dof = mb.link(link.id)?.assembly_id();
    mb.damping_mut()[dof] = c;
    Some(())
}
