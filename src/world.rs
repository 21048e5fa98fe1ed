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

use crate::model::Model;
use crate::rapier::prelude::*;
use crate::{abdomen, crank, fuselage, thorax, wing};

/// One side of the thorax and its wing. `sign` is +1 left (y > 0), -1 right.
#[derive(Debug, Clone, Copy)]
pub struct Side {
    pub sign: f64,
    pub wing_base: RigidBodyHandle,
    pub wall: RigidBodyHandle,
    pub wing: RigidBodyHandle,
}

/// A flexure or spring-loaded hinge: a torsional spring `k` between two bodies about `axis`
/// (unit, in the parent's local frame), zero torque at zero deflection.
#[derive(Debug, Clone, Copy)]
pub struct Hinge {
    pub name: &'static str,
    pub parent: RigidBodyHandle,
    pub child: RigidBodyHandle,
    pub axis: Vector,
    pub k: f64,
    /// True where the hinge closes a loop (an impulse joint): its spring is applied as an
    /// explicit torque pair each step. Tree hinges use rapier's implicit multibody spring.
    pub explicit: bool,
}

impl Hinge {
    /// Signed deflection from the rest pose.
    pub fn deflection(&self, bodies: &RigidBodySet) -> f64 {
        let q = bodies[self.parent].rotation().inverse() * *bodies[self.child].rotation();
        signed_angle(q, self.axis)
    }

    /// For an explicit hinge, adds its spring torque `-k deflection` to the child and the
    /// reaction to the parent (rapier integrates the tree hinges' springs itself).
    pub fn apply_explicit(&self, bodies: &mut RigidBodySet) {
        if !self.explicit {
            return;
        }
        let d = self.deflection(bodies);
        let tau = (*bodies[self.parent].rotation() * self.axis) * (-self.k * d);
        bodies[self.child].add_torque(tau, true);
        bodies[self.parent].add_torque(-tau, true);
    }
}

/// The angle of rotation `q` about unit `axis` (q assumed to rotate about that axis).
pub fn signed_angle(q: Rotation, axis: Vector) -> f64 {
    let s = Vector::new(q.x, q.y, q.z).dot(axis);
    let a = 2.0 * s.atan2(q.w);
    // Keep in (-pi, pi]: q and -q are the same rotation.
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else if a <= -std::f64::consts::PI {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

/// A loop closure: the anchors that must coincide, and which of the closure frame's axes
/// are locked (for the drift probe).
#[derive(Debug, Clone, Copy)]
pub struct Closure {
    pub name: &'static str,
    pub body1: RigidBodyHandle,
    pub body2: RigidBodyHandle,
    pub frame1: Pose,
    pub anchor2: Vector,
    pub locked: [bool; 3],
    /// The rapier impulse joint that closes the loop.
    pub joint: ImpulseJointHandle,
}

impl Closure {
    /// Distance between the anchors along the locked directions, metres.
    pub fn drift(&self, bodies: &RigidBodySet) -> f64 {
        let f1 = *bodies[self.body1].position() * self.frame1;
        let p2 = bodies[self.body2].position().transform_point(self.anchor2);
        let d = f1.inverse_transform_point(p2);
        let mut sq = 0.0;
        for (i, locked) in self.locked.iter().enumerate() {
            if *locked {
                sq += d[i] * d[i];
            }
        }
        sq.sqrt()
    }

    /// The force the closure put on `body2` over the last step, world frame, newtons.
    ///
    /// rapier keeps in `ImpulseJoint::impulses` the impulse of the last substep only: a loop
    /// closure inside a multibody is a generic joint constraint, rebuilt with zero impulse at
    /// every substep and written back once after the last one (rapier 0.36,
    /// `solver/staged_island_solver/worker.rs`). The rows lie along frame 1's axes, and the
    /// impulse acts on body 1 with its sign and on body 2 against it. The force is therefore
    /// minus the impulse, rotated by frame 1, over the substep `dt / substeps`
    /// (`tests/study.rs` checks the scaling on the crank's and the abdomen's work balances).
    pub fn force_on_body2(&self, physics: &PhysicsWorld) -> Vector {
        let Some(joint) = physics.impulse_joints.get(self.joint) else {
            return Vector::ZERO;
        };
        let ip = &physics.integration_parameters;
        let substep = ip.dt / ip.num_solver_iterations.max(1) as f64;
        let i = joint.impulses;
        let frame1 = *physics.bodies[self.body1].position() * self.frame1;
        -(frame1.rotation * Vector::new(i[0], i[1], i[2])) / substep
    }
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

/// The mechanism's configuration for one crank angle, from the exact linkage kinematics.
#[derive(Debug, Clone, Copy)]
pub struct Configuration {
    pub phi: f64,
    /// Slider rise above its rest point.
    pub x: f64,
    pub theta_a: f64,
    /// The wall's rotation from its rest angle Theta.
    pub wall: f64,
    /// The connecting rod's angle from the slider's line.
    pub rod: f64,
    pub theta_d: f64,
}

impl Configuration {
    pub fn at_crank_angle(m: &Model, phi: f64) -> Option<Configuration> {
        let x = crank::slider_rise(&m.crank, phi)?;
        let t = &m.thorax;
        let theta_a = thorax::theta_a_of_x(x, t.l1, t.l2, t.l3, t.d1)?;
        let (_, wall) = thorax::hinge_deflections(theta_a, t.l1, t.l2, t.l3, t.d1)?;
        Some(Configuration {
            phi,
            x,
            theta_a,
            wall,
            rod: crank::rod_angle(&m.crank, phi),
            theta_d: m.abdomen.theta_d(x),
        })
    }
}

/// Helper that inserts bodies and joints into a [`PhysicsWorld`] with the conventions above.
pub struct Builder<'a> {
    pub physics: &'a mut PhysicsWorld,
    pub bodies: Vec<RigidBodyHandle>,
    pub hinges: Vec<Hinge>,
    pub closures: Vec<Closure>,
    /// Tree joints with a spring: (joint, spatial axis index, k, deflection at the start).
    springs: Vec<(MultibodyJointHandle, usize, f64, f64)>,
    last_joint: Option<MultibodyJointHandle>,
}

impl<'a> Builder<'a> {
    pub fn new(physics: &'a mut PhysicsWorld) -> Self {
        Builder {
            physics,
            bodies: Vec::new(),
            hinges: Vec::new(),
            closures: Vec::new(),
            springs: Vec::new(),
            last_joint: None,
        }
    }

    /// Sets the tree hinges' springs and clears rapier's default joint damping; returns the
    /// bodies, hinges, closures and a joint of the multibody.
    pub fn finish(
        self,
    ) -> (
        Vec<RigidBodyHandle>,
        Vec<Hinge>,
        Vec<Closure>,
        Option<MultibodyJointHandle>,
    ) {
        let physics = self.physics;
        for (h, axis, k, d0) in self.springs {
            if let Some((mb, link)) = physics.multibody_joints.get_mut(h) {
                // Coordinates start at 0 at the built pose: the spring's rest is -d0.
                mb.link_mut(link)
                    .expect("link exists")
                    .joint
                    .set_spring(axis, k, -d0);
            }
        }
        // Rapier gives every multibody DoF a default damping; the TPU hinges' losses are
        // modelled explicitly where they are modelled at all.
        if let Some((mb, _)) = self
            .last_joint
            .and_then(|h| physics.multibody_joints.get_mut(h))
        {
            mb.damping_mut().fill(0.0);
        }
        (self.bodies, self.hinges, self.closures, self.last_joint)
    }

    pub fn body(&mut self, pose: Pose, mprops: MassProperties) -> RigidBodyHandle {
        let rb = RigidBodyBuilder::dynamic()
            .pose(pose)
            .additional_mass_properties(mprops)
            .can_sleep(false)
            .build();
        let h = self.physics.insert_body(rb);
        self.bodies.push(h);
        h
    }

    /// Joint frames on both bodies for a joint at `anchor` (world) whose frame has rotation
    /// `basis` (world): at the current poses they coincide, so the joint's coordinate is 0.
    fn frames(
        &self,
        b1: RigidBodyHandle,
        b2: RigidBodyHandle,
        anchor: Vector,
        basis: Rotation,
    ) -> (Pose, Pose) {
        let world = Pose::from_parts(anchor, basis);
        let p1 = self.physics.bodies[b1].position().inverse() * world;
        let p2 = self.physics.bodies[b2].position().inverse() * world;
        (p1, p2)
    }

    /// A multibody revolute joint about `axis` (world) at `anchor`; with `k > 0` a TPU spring
    /// whose deflection at the current pose is `deflection0`.
    #[allow(clippy::too_many_arguments)]
    pub fn hinge(
        &mut self,
        name: &'static str,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        anchor: Vector,
        axis: Vector,
        k: f64,
        deflection0: f64,
    ) -> MultibodyJointHandle {
        let basis = Rotation::from_rotation_arc(Vector::X, axis);
        let h = self.tree_joint(
            parent,
            child,
            anchor,
            basis,
            JointAxesMask::LOCKED_REVOLUTE_AXES,
        );
        if k > 0.0 {
            self.springs.push((h, 3, k, deflection0));
        }
        self.push_hinge(name, parent, child, axis, k, false);
        h
    }

    /// A multibody prismatic joint along `axis` (world) at `anchor`.
    pub fn slide(
        &mut self,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        anchor: Vector,
        axis: Vector,
    ) {
        let basis = Rotation::from_rotation_arc(Vector::X, axis);
        self.tree_joint(
            parent,
            child,
            anchor,
            basis,
            JointAxesMask::LOCKED_PRISMATIC_AXES,
        );
    }

    /// A multibody fixed joint: `child` rigid with `parent` at their current poses.
    pub fn weld(&mut self, parent: RigidBodyHandle, child: RigidBodyHandle) {
        let anchor = self.physics.bodies[child].translation();
        self.tree_joint(
            parent,
            child,
            anchor,
            Rotation::IDENTITY,
            JointAxesMask::LOCKED_FIXED_AXES,
        );
    }

    /// A multibody joint with frames that coincide at the current poses, freeing what `locked`
    /// does not lock.
    fn tree_joint(
        &mut self,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        anchor: Vector,
        basis: Rotation,
        locked: JointAxesMask,
    ) -> MultibodyJointHandle {
        let (f1, f2) = self.frames(parent, child, anchor, basis);
        let joint = GenericJointBuilder::new(locked)
            .local_frame1(f1)
            .local_frame2(f2)
            .build();
        let h = self
            .physics
            .multibody_joints
            .insert(parent, child, joint, true)
            .expect("the mechanism is a tree");
        self.last_joint = Some(h);
        h
    }

    /// A loop-closing impulse joint locking the axes `mask` (of the frame with rotation
    /// `basis`) between `body1` and `body2` at `anchor`.
    pub fn close(
        &mut self,
        name: &'static str,
        body1: RigidBodyHandle,
        body2: RigidBodyHandle,
        anchor: Vector,
        basis: Rotation,
        mask: JointAxesMask,
    ) {
        let (f1, f2) = self.frames(body1, body2, anchor, basis);
        let locked = [
            JointAxesMask::LIN_X,
            JointAxesMask::LIN_Y,
            JointAxesMask::LIN_Z,
        ]
        .map(|axis| mask.contains(axis));
        let joint = GenericJointBuilder::new(mask)
            .local_frame1(f1)
            .local_frame2(f2)
            .build();
        let joint = self
            .physics
            .impulse_joints
            .insert(body1, body2, joint, true);
        self.closures.push(Closure {
            name,
            body1,
            body2,
            frame1: f1,
            anchor2: f2.translation,
            locked,
            joint,
        });
    }

    /// A spring across a closure, applied explicitly (see [`Hinge::explicit`]).
    pub fn closure_spring(
        &mut self,
        name: &'static str,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        axis: Vector,
        k: f64,
    ) {
        self.push_hinge(name, parent, child, axis, k, true);
    }

    /// Records a hinge for the probes, its world `axis` stored in the parent's frame.
    fn push_hinge(
        &mut self,
        name: &'static str,
        parent: RigidBodyHandle,
        child: RigidBodyHandle,
        axis: Vector,
        k: f64,
        explicit: bool,
    ) {
        let axis = self.physics.bodies[parent].rotation().inverse() * axis;
        self.hinges.push(Hinge {
            name,
            parent,
            child,
            axis,
            k,
            explicit,
        });
    }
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
        let link = *physics.multibody_joints.rigid_body_link(crank)?;
        let mb = physics.multibody_joints.get_multibody_mut(link.multibody)?;
        let dof = mb.link(link.id)?.assembly_id();
        mb.damping_mut()[dof] = model.band.damping;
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
}
