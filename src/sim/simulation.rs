//! The simulation loop. [`Simulation::step`] reads as the physics, one named stage after
//! another: band torque -> aerodynamics -> pitch hold (free flight, where asked) -> (in free
//! flight) the external loads they make -> hinge springs -> step size -> rapier step ->
//! momentum (free flight) -> work integrals -> stroke tracking -> watch -> ground. The probes
//! sample the state between steps ([`Simulation::sample`]) and a recording, when there is
//! one, observes it last ([`run_observed`]).

use super::aero;
use super::band;
use super::error::SimError;
use super::ground::{self, FlightEnd, Ground};
use super::hand::{Throw, Thrown};
use super::hold::Servo;
use super::momentum::{ExternalRate, Momentum};
use super::probe::{self, Sample};
use super::turning::{TurningPoints, TURNING_BAND};
use super::watch::{Watch, Watched, Work};
use crate::model::{Model, StepRule};
use crate::rapier::prelude::*;
use crate::world::{crank, World};

/// How much longer than the last a step may be. Released at rest at a dead centre, the crank's
/// predicted step can jump from a sliver to `sim.dt_s` in one go just before the whip reaches
/// the wings, and the loop closures lose energy over that long step (docs/accuracy.md); a
/// step no more than twice the last follows the crank up instead.
pub const MAX_STEP_GROWTH: f64 = 2.0;

/// With `sim.step_rule = "crank_error"`, how fast the crank's acceleration that sizes the
/// step may fall, per step. Through a dead centre the acceleration changes sign, and a step
/// sized by its value at the crossing alone would jump while the crank still whips; held,
/// the step the error sets grows by at most 1/sqrt(0.8), 12 %, a step. Without the hold,
/// the flight scenes and their load windows, released at a dead centre (the windows into the
/// trials' winds), were stopped by the energy watch in 20 of 24 settings of the rule; with
/// it, in none (docs/accuracy.md).
pub const ACCELERATION_HOLD: f64 = 0.8;

/// A running simulation: the immutable model, the world, and the integrals the stages keep.
pub struct Simulation<'m> {
    pub model: &'m Model,
    pub world: World,
    pub t: f64,
    pub steps: usize,
    /// The crank's angle turned since release (unwrapped), and its last wrapped reading.
    crank_turned: f64,
    crank_wrapped: f64,
    work: Work,
    band_torque: f64,
    /// The magnitude of the crank's angular acceleration over the last step, rad/s^2, for the
    /// next step's size; with `crank_error`, held by [`ACCELERATION_HOLD`].
    crank_acceleration: f64,
    /// The last step's length, for [`MAX_STEP_GROWTH`].
    last_dt: f64,
    pub aero: aero::Stage,
    theta_a: [f64; 2],
    /// The turning points of the mean theta_A, found at full step resolution.
    turning: TurningPoints,
    /// Turning points of the mean theta_A: (t, theta_A, is_maximum).
    pub extrema: Vec<(f64, f64, bool)>,
    /// In free flight: the floor, and why the flight ended once it has.
    ground: Option<Ground>,
    pub end: Option<FlightEnd>,
    /// What the divergence watch compares against, fixed at the start.
    watch: Watch,
    /// In free flight with `sim.conserve_momentum`: what the external forces leave the robot.
    momentum: Option<Momentum>,
    /// In free flight with `flight.pitch_hold`: the servo that holds the pitch.
    hold: Option<Servo>,
    /// In free flight with `flight.throw_s`, until the let-go: the hand that throws the robot.
    throw: Option<Throw>,
    /// After a throw: its energy account.
    pub thrown: Option<Thrown>,
}

/// What a step's stages before rapier's hand to those after it.
struct Before {
    /// The crank's rate relative to the fuselage.
    crank_rate: f64,
    /// The bodies the air loaded, and their velocities, for the air's work over the step.
    loaded: [RigidBodyHandle; 4],
    velocities: [(Vector, Vector); 4],
    /// The fuselage's angular velocity, for the pitch hold's and the hand's work.
    fuselage_angvel: Vector,
    /// During the throw: the velocity of the point the hand holds, for the hand's work.
    held: Option<Vector>,
}

impl<'m> Simulation<'m> {
    /// The simulation at release: in free flight with `flight.throw_s`, after the hand's
    /// throw, the clock at zero at the let-go.
    pub fn new(model: &'m Model) -> Result<Self, SimError> {
        let free = !model.fuselage.clamped;
        let release = if free {
            Pose::from_parts(
                Vector::new(0.0, 0.0, model.flight.release_height),
                Rotation::from_axis_angle(Vector::Y, model.flight.release_pitch),
            )
        } else {
            Pose::IDENTITY
        };
        let throw = free
            .then(|| Throw::new(&model.flight, release.translation))
            .flatten();
        // Thrown, the robot starts at rest where the throw starts.
        let (base, t0) = match &throw {
            Some(th) => (th.at(-th.duration()).0, -th.duration()),
            None => (release, 0.0),
        };
        let mut world = assemble(model, base)?;
        if throw.is_none() {
            let origin = world.frame().translation;
            world.add_rigid_velocity(
                model.flight.release_velocity,
                Vector::Y * model.flight.release_pitch_rate,
                origin,
            );
        }
        let crank_wrapped = probe::crank_angle_wrapped(&world);
        let mut sim = Simulation {
            model,
            world,
            t: t0,
            steps: 0,
            crank_turned: 0.0,
            crank_wrapped,
            work: Work::default(),
            band_torque: 0.0,
            crank_acceleration: 0.0,
            last_dt: 0.0,
            aero: aero::Stage::new(model, t0),
            theta_a: [0.0; 2],
            turning: TurningPoints::new(TURNING_BAND, 0.0),
            extrema: Vec::new(),
            ground: free.then(|| Ground::new(model)),
            end: None,
            watch: Watch::default(),
            momentum: None,
            hold: None,
            throw,
            thrown: None,
        };
        let s = sim.sample();
        sim.theta_a = s.theta_a;
        sim.turning = TurningPoints::new(TURNING_BAND, s.mean_theta_a());
        sim.rebase_watch();
        let energy0 = s.mechanical_energy();
        while sim.throw.is_some() && sim.t < 0.0 {
            sim.step()?;
        }
        if sim.throw.is_some() {
            sim.thrown = Some(Thrown {
                energy_change: sim.sample().mechanical_energy() - energy0,
                work: sim.work,
                duration: -t0,
            });
        }
        sim.let_go();
        Ok(sim)
    }

    /// The release: the hand, if it threw, lets go, and the stages of free flight start. The
    /// energy balance and the strokes are counted from here.
    fn let_go(&mut self) {
        let (m, free) = (self.model, !self.model.fuselage.clamped);
        if self.throw.take().is_some() {
            self.t = 0.0;
            self.work = Work::default();
            self.extrema.clear();
            self.rebase_watch();
        }
        if let (true, Some(hold)) = (free, &m.flight.pitch_hold) {
            self.hold = Some(Servo::new(hold, &self.world));
        }
        if free && m.sim.conserve_momentum {
            self.momentum = Some(Momentum::of(&self.world));
        }
    }

    /// The divergence watch, its energy balance starting from the present state.
    fn rebase_watch(&mut self) {
        let energy = probe::mechanical_energy(&self.world, self.model.sim.gravity);
        self.watch = Watch::new(self.model, energy.iter().sum());
    }

    /// Advances one step: `model.sim.dt`, shorter while the crank whips through a dead centre
    /// and to end on `model.sim.duration` (during a throw, on the let-go).
    pub fn step(&mut self) -> Result<(), SimError> {
        self.clear_loads();
        self.band_torque();
        let before = self.aerodynamics();
        self.hand();
        self.pitch_hold();
        let external = self.external_loads();
        self.hinge_springs();
        let dt = self.step_size(before.crank_rate);
        self.rapier_step(dt);
        self.momentum(external, dt);
        self.work_integrals(&before, dt);
        self.stroke_tracking();
        self.watch()?;
        self.ground();
        Ok(())
    }

    /// Every body's accumulated force and torque back to zero: each stage adds its own.
    fn clear_loads(&mut self) {
        let w = &mut self.world;
        for h in &w.bodies {
            w.physics.bodies[*h].reset_forces(false);
            w.physics.bodies[*h].reset_torques(false);
        }
    }

    /// The band's torque for the turns left, on the crank and back on the tail hook. Its
    /// viscous loss is the crank joint's damping (`World::build`), which rapier makes implicit.
    fn band_torque(&mut self) {
        let (m, w) = (self.model, &mut self.world);
        let turns_left = band::turns_left(&m.band, self.crank_turned);
        self.band_torque = band::torque(&m.band, turns_left);
        let axis = *w.physics.bodies[w.fuselage].rotation() * Vector::X;
        let tau = axis * self.band_torque;
        w.physics.bodies[w.crank].add_torque(tau, true);
        w.physics.bodies[w.fuselage].add_torque(-tau, true);
    }

    /// The air's forces on the strips; what the later stages need of the state before the
    /// step.
    fn aerodynamics(&mut self) -> Before {
        let (m, w) = (self.model, &mut self.world);
        let crank_rate = w.crank_rate();
        self.aero.apply(m, w, self.t);
        let loaded = aero::loaded_bodies(w);
        let velocities = loaded.map(|h| {
            let rb = &w.physics.bodies[h];
            (rb.linvel(), rb.angvel())
        });
        let fus = &w.physics.bodies[w.fuselage];
        let held = self
            .throw
            .is_some()
            .then(|| fus.velocity_at_point(w.frame().translation));
        Before {
            crank_rate,
            loaded,
            velocities,
            fuselage_angvel: fus.angvel(),
            held,
        }
    }

    /// Free flight with `flight.throw_s`, until the let-go: the hand's grip on the fuselage.
    fn hand(&mut self) {
        if let Some(throw) = &mut self.throw {
            throw.apply(&mut self.world, self.t);
        }
    }

    /// Free flight with `flight.pitch_hold`: the servo's torque on the fuselage.
    fn pitch_hold(&mut self) {
        if let (Some(servo), Some(hold)) = (&mut self.hold, &self.model.flight.pitch_hold) {
            servo.apply(hold, &mut self.world, self.t);
        }
    }

    /// Free flight: the impulse rate that gravity, the air and the pitch hold put on the
    /// whole robot over the step, for the momentum stage (none where momentum is not
    /// conserved).
    fn external_loads(&self) -> Option<ExternalRate> {
        let held = self.hold.map_or(Vector::ZERO, |s| s.torque);
        self.momentum.map(|mom| {
            let (f, tau) = mom.external_rate(&self.world, &self.aero);
            (f, tau + held)
        })
    }

    /// Loop-closing hinges: their springs as explicit torque pairs (the tree's are rapier's).
    fn hinge_springs(&mut self) {
        let w = &mut self.world;
        for h in &w.hinges {
            h.apply_explicit(&mut w.physics.bodies);
        }
    }

    /// The step, shortened while the crank whips through a dead centre: at most
    /// `max_crank_step` of crank turn, predicted from its rate and its acceleration over the
    /// last step (at the first, the band's torque on the crank alone); with
    /// [`StepRule::CrankError`], also at most `max_crank_error` of the crank angle's local
    /// error; and at most [`MAX_STEP_GROWTH`] times the last step. The run and the throw end on
    /// time, their last two steps equal where one more whole step would overshoot.
    fn step_size(&self, crank_rate: f64) -> f64 {
        let m = self.model;
        let shortest = m.sim.dt * 1e-3;
        let acc = if self.steps == 0 {
            self.band_torque / crank::axis_inertia(m)
        } else {
            self.crank_acceleration
        };
        let (rate, acc, turn) = (crank_rate.abs(), acc.abs(), m.sim.max_crank_step);
        // The root of rate dt + acc dt^2 / 2 = turn.
        let dt = if acc > 1e-12 {
            2.0 * turn / (rate + (rate * rate + 2.0 * acc * turn).sqrt())
        } else {
            turn / rate.max(1e-12)
        };
        // A step that takes the crank's rate as constant over it misses acc dt^2 / 2 of its
        // angle: the local error of a first-order step.
        let dt = match m.sim.step_rule {
            StepRule::CrankError if acc > 1e-12 => {
                dt.min((2.0 * m.sim.max_crank_error / acc).sqrt())
            }
            _ => dt,
        };
        let mut dt = dt.clamp(shortest, m.sim.dt);
        if self.steps > 0 {
            dt = dt.min(MAX_STEP_GROWTH * self.last_dt);
        }
        // The throw ends on the let-go, the run on its duration. Within two steps of either,
        // the time left is split into two equal steps: a sliver of a step would make rapier
        // close the loops' drift within it, at drift / dt, which at a few microseconds
        // throws energy into the mechanism (a let-go at a dead centre did).
        let until = if self.throw.is_some() {
            0.0
        } else {
            m.sim.duration
        };
        let remaining = until - self.t;
        if remaining <= dt {
            // Stepped past the end by a caller of its own: on at the shortest step.
            remaining.max(shortest)
        } else if remaining < 2.0 * dt {
            0.5 * remaining
        } else {
            dt
        }
    }

    /// rapier's step: the multibody, its springs and damping, and the loop closures.
    fn rapier_step(&mut self, dt: f64) {
        let physics = &mut self.world.physics;
        physics.integration_parameters.dt = dt;
        physics.step();
        self.last_dt = dt;
        self.t += dt;
        self.steps += 1;
    }

    /// Free flight: the momenta the step should have left, restored by a rigid motion of the
    /// whole robot (rapier's multibody drifts at first order in the step: tests/flight.rs).
    fn momentum(&mut self, external: Option<ExternalRate>, dt: f64) {
        if let (Some(mom), Some(rate)) = (&mut self.momentum, external) {
            mom.restore(&mut self.world, rate, dt);
        }
    }

    /// What integrates over the step: the crank's angle, the band's, its loss's, the air's,
    /// the pitch hold's and the hand's work, and the crank's acceleration for the next step's
    /// size.
    fn work_integrals(&mut self, before: &Before, dt: f64) {
        let (m, w) = (self.model, &self.world);
        let wrapped = probe::crank_angle_wrapped(w);
        let mut dphi = wrapped - self.crank_wrapped;
        if dphi > std::f64::consts::PI {
            dphi -= std::f64::consts::TAU;
        } else if dphi < -std::f64::consts::PI {
            dphi += std::f64::consts::TAU;
        }
        self.crank_wrapped = wrapped;
        self.crank_turned += dphi;
        self.work.band += self.band_torque * dphi;
        // The implicit loss torque is -c times the crank's rate at the end of the step.
        let rate_after = w.crank_rate();
        self.work.loss -= m.band.damping * rate_after * dphi;
        let hold = match m.sim.step_rule {
            StepRule::CrankTurn => 0.0,
            StepRule::CrankError => ACCELERATION_HOLD,
        };
        let acc = ((rate_after - before.crank_rate) / dt).abs();
        self.crank_acceleration = acc.max(hold * self.crank_acceleration);
        let air = before.loaded.iter().zip(&self.aero.wrenches);
        for ((h, (f, tau)), (v0, w0)) in air.zip(&before.velocities) {
            // The wrench is constant over the step: its work uses the mean velocity.
            let rb = &w.physics.bodies[*h];
            self.work.aero += 0.5 * dt * (f.dot(*v0 + rb.linvel()) + tau.dot(*w0 + rb.angvel()));
        }
        if let Some(servo) = &self.hold {
            let w1 = w.physics.bodies[w.fuselage].angvel();
            self.work.hold += 0.5 * dt * servo.torque.dot(before.fuselage_angvel + w1);
        }
        if let (Some(throw), Some(held)) = (&self.throw, before.held) {
            self.work.hand += throw.work(w, (held, before.fuselage_angvel), dt);
        }
    }

    /// The strokes' turning points, found here at every step rather than in the decimated
    /// samples because they are sharp where the crank whips through a dead centre; a cycle
    /// closes at each maximum, which sets the air's U_ref.
    fn stroke_tracking(&mut self) {
        let (m, w) = (self.model, &self.world);
        let mean_before = 0.5 * (self.theta_a[0] + self.theta_a[1]);
        for (i, side) in w.sides.iter().enumerate() {
            self.theta_a[i] = w.hinge_deflection("A", side.wing_base);
        }
        let mean = 0.5 * (self.theta_a[0] + self.theta_a[1]);
        self.aero.travel(m, self.t, mean - mean_before);
        if let Some(p) = self.turning.update(self.t, mean, self.aero.travelled) {
            self.extrema.push((p.t, p.theta, p.is_max));
            if p.is_max {
                self.aero.cycle_closed(m, p.t, p.at);
            }
        }
    }

    /// The divergence watch (`watch.rs`).
    fn watch(&self) -> Result<(), SimError> {
        self.watch.check(&Watched {
            model: self.model,
            world: &self.world,
            t: self.t,
            steps: self.steps,
            theta_a: self.theta_a,
            work: self.work,
        })
    }

    /// Free flight after the let-go: whether it is over (the floor touched or the arena left).
    fn ground(&mut self) {
        if self.throw.is_some() {
            return;
        }
        if let Some(g) = &self.ground {
            let com = probe::centre_of_mass(&self.world);
            self.end = ground::end(self.model, &self.world, g, com, self.t);
        }
    }

    /// The current sample.
    pub fn sample(&self) -> Sample {
        let mut s = Sample {
            t: self.t,
            crank: self.crank_turned,
            turns_left: band::turns_left(&self.model.band, self.crank_turned),
            band_torque: self.band_torque,
            band_work: self.work.band,
            aero_work: self.work.aero,
            loss_work: self.work.loss,
            ..Default::default()
        };
        probe::read(self.model, &self.world, &mut s);
        probe::read_aero(self.model, &self.world, &self.aero, &mut s);
        s.hold_pitch = self.hold.map_or(0.0, |h| h.moment);
        s
    }
}

/// The robot of `model` built with its frame at `base`, at rest; an error where its linkage
/// cannot close at the crank's start angle.
pub fn assemble(model: &Model, base: Pose) -> Result<World, SimError> {
    World::build(model, base).ok_or(SimError::Assembly(model.crank.start_angle.to_degrees()))
}

/// The samples of a run and the number of steps it took.
#[derive(Debug, Clone, Default)]
pub struct Run {
    pub samples: Vec<Sample>,
    /// Turning points of the mean theta_A at full step resolution: (t, theta_A, is_maximum).
    pub extrema: Vec<(f64, f64, bool)>,
    pub steps: usize,
    /// How a free flight ended (none on the bench, or if the duration ran out first).
    pub end: Option<FlightEnd>,
    /// The time simulated before the let-go (the hand's throw, its `steps` included), s: the
    /// samples' clock starts at the let-go and leaves it out.
    pub thrown_s: f64,
}

/// Runs a model for its whole duration, sampling at `model.sim.sample_every` largest steps.
/// On divergence returns the samples so far with the error.
// A failed run hands back its samples beside the error, once per run: its size is no cost.
#[allow(clippy::result_large_err)]
pub fn run(model: &Model) -> Result<Run, (Run, SimError)> {
    run_observed(model, |_| {})
}

/// [`run`], showing the simulation to `observe` at the start and after every step that did
/// not diverge: the recording's hook into the loop.
// A failed run hands back its samples beside the error, once per run: its size is no cost.
#[allow(clippy::result_large_err)]
pub fn run_observed(
    model: &Model,
    mut observe: impl FnMut(&Simulation),
) -> Result<Run, (Run, SimError)> {
    let mut sim = Simulation::new(model).map_err(|e| (Run::default(), e))?;
    observe(&sim);
    let end = model.sim.duration;
    let every = model.sim.sample_every as f64 * model.sim.dt;
    let mut samples = Vec::with_capacity((end / every) as usize + 2);
    samples.push(sim.sample());
    let mut next = every;
    while sim.t < end - 1e-3 * model.sim.dt && sim.end.is_none() {
        if let Err(e) = sim.step() {
            samples.push(sim.sample());
            probe::finish(model, &mut samples);
            return Err((sim.into_run(samples), e));
        }
        observe(&sim);
        if sim.t >= next - 1e-12 || sim.end.is_some() {
            samples.push(sim.sample());
            next += every;
        }
    }
    probe::finish(model, &mut samples);
    Ok(sim.into_run(samples))
}

impl Run {
    /// The time simulated, s: from the let-go to the last sample, and the throw before it.
    pub fn simulated_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t) + self.thrown_s
    }
}

impl Simulation<'_> {
    fn into_run(self, samples: Vec<Sample>) -> Run {
        Run {
            samples,
            extrema: self.extrema,
            steps: self.steps,
            end: self.end,
            thrown_s: self.thrown.map_or(0.0, |t| t.duration),
        }
    }
}
