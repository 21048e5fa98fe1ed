//! The simulation loop, one named stage after another:
//! band torque -> aerodynamics -> hinge springs -> rapier step -> momentum -> probes -> watch.

use crate::model::Model;
use crate::probe::{self, Sample};
use crate::rapier::prelude::*;
use crate::world::World;
use crate::{aero, band, flight, metrics};

/// The free robot's mass, and the momentum and angular momentum about its centre of mass
/// that the external forces have left it since release.
#[derive(Debug, Clone, Copy)]
struct Momentum {
    mass: f64,
    linear: Vector,
    angular: Vector,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("the mechanism cannot be assembled at crank angle {0:.2} deg: the rod or the thorax linkage cannot close")]
    Assembly(f64),
    #[error("diverged at t = {t:.6} s: {what} ({hint})")]
    Diverged { t: f64, what: String, hint: String },
}

/// A running simulation: the immutable model, the world, and the integrals the stages keep.
pub struct Simulation<'m> {
    pub model: &'m Model,
    pub world: World,
    pub t: f64,
    pub steps: usize,
    crank_turned: f64,
    crank_wrapped: f64,
    band_work: f64,
    loss_work: f64,
    aero_work: f64,
    band_torque: f64,
    /// The crank's angular acceleration over the last step, rad/s^2, for the next step's size.
    crank_acceleration: f64,
    pub aero: aero::Stage,
    theta_a: [f64; 2],
    /// The turning points of the mean theta_A, found at full step resolution.
    turning: metrics::TurningPoints,
    /// Turning points of the mean theta_A: (t, theta_A, is_maximum).
    pub extrema: Vec<(f64, f64, bool)>,
    /// In free flight: the floor, and why the flight ended once it has.
    ground: Option<flight::Ground>,
    pub end: Option<flight::FlightEnd>,
    /// What the divergence watch compares against, fixed at the start.
    watch: Watch,
    /// In free flight with `sim.conserve_momentum`: what the external forces leave the robot.
    momentum: Option<Momentum>,
}

impl<'m> Simulation<'m> {
    pub fn new(model: &'m Model) -> Result<Self, SimError> {
        let free = !model.fuselage.clamped;
        let base = if free {
            Pose::from_parts(
                Vector::new(0.0, 0.0, model.flight.release_height),
                Rotation::from_axis_angle(Vector::Y, model.flight.release_pitch),
            )
        } else {
            Pose::IDENTITY
        };
        let mut world = World::build(model, base)
            .ok_or(SimError::Assembly(model.crank.start_angle.to_degrees()))?;
        let origin = world.frame().translation;
        world.add_rigid_velocity(
            model.flight.release_velocity,
            Vector::Y * model.flight.release_pitch_rate,
            origin,
        );
        let crank_wrapped = probe::crank_angle_wrapped(&world);
        let mut sim = Simulation {
            model,
            world,
            t: 0.0,
            steps: 0,
            crank_turned: 0.0,
            crank_wrapped,
            band_work: 0.0,
            loss_work: 0.0,
            aero_work: 0.0,
            band_torque: 0.0,
            crank_acceleration: 0.0,
            aero: aero::Stage::new(model),
            theta_a: [0.0; 2],
            turning: metrics::TurningPoints::new(metrics::TURNING_BAND, 0.0),
            extrema: Vec::new(),
            ground: free.then(|| flight::Ground::new(model)),
            end: None,
            watch: Watch::default(),
            momentum: None,
        };
        if free && model.sim.conserve_momentum {
            let mass = probe::mass(&sim.world);
            let (_, v) = probe::centre_of_mass_and_velocity(&sim.world);
            sim.momentum = Some(Momentum {
                mass,
                linear: v * mass,
                angular: probe::angular_momentum(&sim.world),
            });
        }
        let s = sim.sample();
        sim.theta_a = s.theta_a;
        sim.turning = metrics::TurningPoints::new(metrics::TURNING_BAND, s.mean_theta_a());
        sim.watch = Watch::new(model, sim.energy().iter().sum());
        Ok(sim)
    }

    /// Advances one step: `model.sim.dt`, shorter while the crank whips through a dead centre
    /// and to end on `model.sim.duration`.
    pub fn step(&mut self) -> Result<(), SimError> {
        let m = self.model;
        let w = &mut self.world;
        for h in &w.bodies {
            w.physics.bodies[*h].reset_forces(false);
            w.physics.bodies[*h].reset_torques(false);
        }
        // Band: the torque for the turns left, on the crank and back on the tail hook. Its
        // viscous loss is the crank joint's damping (World::build), which rapier makes implicit.
        let turns_left = band::turns_left(&m.band, self.crank_turned);
        self.band_torque = band::torque(&m.band, turns_left);
        let crank_rate = w.crank_rate();
        let axis = *w.physics.bodies[w.fuselage].rotation() * Vector::X;
        let tau = axis * self.band_torque;
        w.physics.bodies[w.crank].add_torque(tau, true);
        w.physics.bodies[w.fuselage].add_torque(-tau, true);
        // Aerodynamics; the velocities of the bodies it loaded, for its work over the step.
        self.aero.apply(m, w);
        let loaded = aero::loaded_bodies(w);
        let before = loaded.map(|h| {
            let rb = &w.physics.bodies[h];
            (rb.linvel(), rb.angvel())
        });
        // The external impulse rate on the whole robot: gravity and the air's wrenches, the
        // latter's moment taken about the centre of mass.
        let external = self.momentum.map(|mom| {
            let bodies = &w.physics.bodies;
            let c = probe::centre_of_mass(w);
            let weight = w.physics.gravity * mom.mass;
            loaded.iter().zip(self.aero.wrenches).fold(
                (weight, Vector::ZERO),
                |(f_sum, tau_sum), (h, (f, tau))| {
                    let x = bodies[*h].center_of_mass();
                    (f_sum + f, tau_sum + tau + (x - c).cross(f))
                },
            )
        });
        // Loop-closing hinges: their springs as explicit torque pairs.
        for h in &w.hinges {
            h.apply_explicit(&mut w.physics.bodies);
        }
        // Rapier, with the step shortened while the crank whips through a dead centre: at most
        // `max_crank_step` of crank turn, predicted from its rate and its acceleration over
        // the last step (at the first, the band's torque on the crank alone).
        // The last step ends the run on time, taking in a sliver shorter than the shortest step.
        let shortest = m.sim.dt * 1e-3;
        let acc = if self.steps == 0 {
            self.band_torque / crate::crank::axis_inertia(m)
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
        let dt = dt.clamp(shortest, m.sim.dt);
        let remaining = m.sim.duration - self.t;
        let dt = if remaining - dt < shortest {
            remaining.max(shortest)
        } else {
            dt
        };
        w.physics.integration_parameters.dt = dt;
        w.physics.step();
        // Momentum: what the step should have left, restored by a rigid motion of the whole
        // robot (rapier's multibody drifts at first order in the step: tests/flight.rs).
        if let (Some(mom), Some((f, tau))) = (&mut self.momentum, external) {
            mom.linear += f * dt;
            mom.angular += tau * dt;
            let (c, v) = probe::centre_of_mass_and_velocity(w);
            let dv = mom.linear / mom.mass - v;
            let dl = mom.angular - probe::angular_momentum(w);
            w.add_rigid_velocity(dv, probe::inertia_about(w, c).inverse() * dl, c);
        }
        self.t += dt;
        self.steps += 1;
        // Probes that integrate over the step: crank angle, band and air work.
        let wrapped = probe::crank_angle_wrapped(w);
        let mut dphi = wrapped - self.crank_wrapped;
        if dphi > std::f64::consts::PI {
            dphi -= std::f64::consts::TAU;
        } else if dphi < -std::f64::consts::PI {
            dphi += std::f64::consts::TAU;
        }
        self.crank_wrapped = wrapped;
        self.crank_turned += dphi;
        self.band_work += self.band_torque * dphi;
        // The implicit loss torque is -c times the crank's rate at the end of the step.
        let rate_after = w.crank_rate();
        self.loss_work -= m.band.damping * rate_after * dphi;
        self.crank_acceleration = (rate_after - crank_rate) / dt;
        for ((h, (f, tau)), (v0, w0)) in loaded.iter().zip(self.aero.wrenches).zip(before) {
            // The wrench is constant over the step: its work uses the mean velocity.
            let rb = &w.physics.bodies[*h];
            self.aero_work += 0.5 * dt * (f.dot(v0 + rb.linvel()) + tau.dot(w0 + rb.angvel()));
        }
        let mean_before = 0.5 * (self.theta_a[0] + self.theta_a[1]);
        for (i, side) in w.sides.iter().enumerate() {
            self.theta_a[i] = w.hinge_deflection("A", side.wing_base);
        }
        // The strokes' turning points are sharp where the crank whips through a dead centre,
        // so they are found here, at every step, rather than in the decimated samples; a
        // cycle closes at each maximum, which sets U_ref.
        let mean = 0.5 * (self.theta_a[0] + self.theta_a[1]);
        self.aero.travel(m, self.t, mean - mean_before);
        if let Some(p) = self.turning.update(self.t, mean, self.aero.travelled) {
            self.extrema.push((p.t, p.theta, p.is_max));
            if p.is_max {
                self.aero.cycle_closed(m, p.t, p.at);
            }
        }
        self.watch()?;
        if let Some(ground) = &self.ground {
            let com = probe::centre_of_mass(&self.world);
            self.end = flight::end(m, &self.world, ground, com, self.t);
        }
        Ok(())
    }

    /// Divergence watch, after every step. Non-finite state and the wing-base angles (already
    /// at hand) are checked every step; loop drift, the other joints and the energy balance
    /// every [`WATCH_EVERY`] steps, where together they cost about as much as one probe sample
    /// (well under 1 % of a step). Each error names the time, the quantity and the body or
    /// joint, and suggests a cause.
    fn watch(&self) -> Result<(), SimError> {
        let bodies = &self.world.physics.bodies;
        for h in &self.world.bodies {
            let rb = &bodies[*h];
            if !rb.position().is_finite() || !rb.linvel().is_finite() || !rb.angvel().is_finite() {
                return Err(SimError::Diverged {
                    t: self.t,
                    what: format!("a body's state became non-finite ({})", self.body_name(*h)),
                    hint:
                        "the time step is likely too large for the hinge stiffness; halve sim.dt_s"
                            .into(),
                });
            }
        }
        let w = &self.watch;
        for (i, side) in SIDES.iter().enumerate() {
            self.watch_range(
                || format!("theta_A of the {side} wing base (hinge A)"),
                self.theta_a[i],
                w.theta_a,
                ANGLE_SLACK,
            )?;
        }
        if self.steps % WATCH_EVERY != 0 {
            return Ok(());
        }
        // Drift grows smoothly when it grows at all.
        for c in &self.world.closures {
            let d = c.drift(bodies);
            if d > self.model.sim.max_loop_drift {
                return Err(SimError::Diverged {
                    t: self.t,
                    what: format!(
                        "loop closure `{}` drifted {:.3} mm, above sim.max_loop_drift_mm = {:.3}",
                        c.name,
                        d * 1e3,
                        self.model.sim.max_loop_drift * 1e3
                    ),
                    hint: "too large a step or too few substeps for the linkage; lower sim.dt_s or raise sim.substeps or sim.pgs_iterations".into(),
                });
            }
        }
        // The other joints of the linkage, against their range over a crank turn.
        let world = &self.world;
        for (i, side) in world.sides.iter().enumerate() {
            let name = SIDES[i];
            self.watch_range(
                || format!("theta_B of the {name} thoracic wall (hinge B)"),
                world.hinge_deflection("B", side.wall),
                w.theta_b,
                ANGLE_SLACK,
            )?;
            self.watch_range(
                || format!("theta_C of the {name} thoracic wall (hinge C)"),
                world.hinge_deflection("C", side.wall),
                w.theta_c,
                ANGLE_SLACK,
            )?;
        }
        let fus = world.frame();
        let rise = fus
            .inverse_transform_point(bodies[world.slider].translation())
            .z;
        let travel = w.slider.1 - w.slider.0;
        if !(rise >= w.slider.0 - SLIDER_SLACK * travel
            && rise <= w.slider.1 + SLIDER_SLACK * travel)
        {
            return Err(SimError::Diverged {
                t: self.t,
                what: format!(
                    "the slider (prismatic joint D) is at {:.3} mm, outside its travel {:.3} to {:.3} mm",
                    rise * 1e3,
                    w.slider.0 * 1e3,
                    w.slider.1 * 1e3
                ),
                hint: LINKAGE_HINT.into(),
            });
        }
        if let (Some(h), crate::scene::AbdomenConfig::Undulating) =
            (world.abdomen, self.model.abdomen.config)
        {
            let q = fus.rotation.inverse() * *bodies[h].rotation();
            let theta_d = self.model.abdomen.theta_d0 + crate::world::signed_angle(q, Vector::Y);
            let what = || "theta_D of the abdomen (abdomen hinge)".to_string();
            self.watch_range(what, theta_d, w.theta_d, ANGLE_SLACK)?;
            self.watch_range(
                what,
                theta_d,
                (-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
                0.0,
            )?;
        }
        self.watch_energy()
    }

    /// An angle `value` against its `range` widened by `slack`, radians; `what` names it.
    fn watch_range(
        &self,
        what: impl Fn() -> String,
        value: f64,
        range: (f64, f64),
        slack: f64,
    ) -> Result<(), SimError> {
        if value >= range.0 - slack && value <= range.1 + slack {
            return Ok(());
        }
        Err(SimError::Diverged {
            t: self.t,
            what: format!(
                "{} = {:.2} deg, outside what the linkage allows ({:.2} to {:.2} deg{})",
                what(),
                value.to_degrees(),
                range.0.to_degrees(),
                range.1.to_degrees(),
                if slack > 0.0 {
                    format!(", +/-{:.0} deg of slack", slack.to_degrees())
                } else {
                    String::new()
                }
            ),
            hint: LINKAGE_HINT.into(),
        })
    }

    /// Energy made or lost by the solver: the mechanical energy (kinetic + gravitational +
    /// spring, as the probes count it) may not differ from the energy at the start plus the
    /// band's work plus the air's and the band loss's work (`aero_work`, `loss_work`: negative
    /// while they dissipate) by more than [`ENERGY_REL_TOL`] of the energy turned over plus
    /// [`ENERGY_ABS_TOL`], either way.
    fn watch_energy(&self) -> Result<(), SimError> {
        let world = &self.world;
        let bodies = world.bodies();
        let [kinetic, gravity, spring] = self.energy();
        let energy = kinetic + gravity + spring;
        let e0 = self.watch.energy0;
        let budget = e0 + self.band_work + self.aero_work + self.loss_work;
        let turned_over =
            e0.abs() + self.band_work.abs() + self.aero_work.abs() + self.loss_work.abs();
        let tolerance = ENERGY_REL_TOL * turned_over + ENERGY_ABS_TOL;
        if budget - energy > tolerance {
            return Err(SimError::Diverged {
                t: self.t,
                what: format!(
                    "mechanical energy fell without a sink: {energy:.6} J (kinetic {kinetic:.6}, gravity {gravity:.6}, spring {spring:.6}) is below the start's {e0:.6} J plus the band's work {:.6} J, the air's {:.6} J and the band loss's {:.6} J by {:.6} J (tolerance {tolerance:.6} J)",
                    self.band_work,
                    self.aero_work,
                    self.loss_work,
                    budget - energy,
                ),
                hint: "the solver is destroying energy: its velocity-level loop closures lose it where a step is too coarse for the motion (a dead centre passed too fast, a hinge too stiff for the step); lower sim.dt_s or sim.max_crank_step_deg, raise sim.pgs_iterations, or lower the stiffness".into(),
            });
        }
        if energy - budget <= tolerance {
            return Ok(());
        }
        // Name where the energy sits: the body with the most kinetic energy or the hinge
        // with the most spring energy.
        let mut culprit = (f64::NEG_INFINITY, String::new());
        for h in &world.bodies {
            let rb = &bodies[*h];
            if rb.is_dynamic() {
                let e = probe::body_kinetic_energy(rb);
                if e > culprit.0 {
                    culprit = (e, format!("kinetic energy of the {}", self.body_name(*h)));
                }
            }
        }
        for h in &world.hinges {
            let e = probe::spring_energy(h, bodies);
            if e > culprit.0 {
                culprit = (e, format!("spring energy of {}", self.hinge_name(h)));
            }
        }
        Err(SimError::Diverged {
            t: self.t,
            what: format!(
                "mechanical energy grew without a source: {energy:.6} J (kinetic {kinetic:.6}, gravity {gravity:.6}, spring {spring:.6}) exceeds the start's {e0:.6} J plus the band's work {:.6} J, the air's {:.6} J and the band loss's {:.6} J by {:.6} J (tolerance {tolerance:.6} J); most of it is the {} ({:.6} J)",
                self.band_work,
                self.aero_work,
                self.loss_work,
                energy - budget,
                culprit.1,
                culprit.0
            ),
            hint: "the integrator is creating energy: the time step is likely too large for the stiffest hinge, or the solver too loose for a heavy part on a loop closure (a long or heavy abdomen); lower sim.dt_s or sim.max_crank_step_deg, raise sim.pgs_iterations or sim.substeps, or lower the stiffness".into(),
        })
    }

    /// Kinetic, gravitational and spring energy, as the probes count them.
    fn energy(&self) -> [f64; 3] {
        let w = &self.world;
        [
            probe::kinetic_energy(w),
            probe::gravity_potential(w, self.model.sim.gravity),
            w.hinges
                .iter()
                .map(|h| probe::spring_energy(h, w.bodies()))
                .sum(),
        ]
    }

    /// A hinge's name and side for messages.
    fn hinge_name(&self, h: &crate::world::Hinge) -> String {
        for (i, s) in self.world.sides.iter().enumerate() {
            if [s.wing_base, s.wall, s.wing].contains(&h.child) {
                return format!("hinge {} ({})", h.name, SIDES[i]);
            }
        }
        format!("hinge {}", h.name)
    }

    fn body_name(&self, h: RigidBodyHandle) -> String {
        let w = &self.world;
        if h == w.fuselage {
            return "fuselage".into();
        }
        if h == w.slider {
            return "slider".into();
        }
        if h == w.crank {
            return "crank".into();
        }
        if h == w.rod {
            return "rod".into();
        }
        if Some(h) == w.abdomen {
            return "abdomen".into();
        }
        for s in &w.sides {
            let side = if s.sign > 0.0 { "left" } else { "right" };
            for (name, hh) in [
                ("wing_base", s.wing_base),
                ("wall", s.wall),
                ("wing", s.wing),
            ] {
                if hh == h {
                    return format!("{side} {name}");
                }
            }
        }
        "body".into()
    }

    /// The current sample.
    pub fn sample(&self) -> Sample {
        let mut s = Sample {
            t: self.t,
            crank: self.crank_turned,
            turns_left: band::turns_left(&self.model.band, self.crank_turned),
            band_torque: self.band_torque,
            band_work: self.band_work,
            aero_work: self.aero_work,
            loss_work: self.loss_work,
            ..Default::default()
        };
        probe::read(self.model, &self.world, &mut s);
        probe::read_aero(self.model, &self.world, &self.aero, &mut s);
        s
    }
}

/// Sides in the order of `World::sides`.
const SIDES: [&str; 2] = ["left", "right"];
/// Steps between the watch's costlier checks (drift, joints, energy).
const WATCH_EVERY: usize = 16;
/// How far a linkage angle may stray beyond its range over a crank turn before the run is
/// called diverged: compliance and loop drift move them by about 1e-4 rad.
const ANGLE_SLACK: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// The same for the slider, as a fraction of its travel.
const SLIDER_SLACK: f64 = 0.2;
/// Energy gained without a source or lost without a sink tolerated, relative to the energy
/// turned over (the default bench loses about 0.2 % of the band's work to the solver).
const ENERGY_REL_TOL: f64 = 0.05;
/// And absolute, for the first steps when little energy has been turned over.
const ENERGY_ABS_TOL: f64 = 1e-4;
const LINKAGE_HINT: &str = "the linkage is coming apart: the time step is likely too large for the hinge stiffness or the band torque; lower sim.dt_s or sim.max_crank_step_deg, or raise sim.substeps or sim.pgs_iterations";

/// What the divergence watch compares against: each joint's range over one crank turn of the
/// exact linkage kinematics, and the mechanical energy at the start.
#[derive(Debug, Clone, Default)]
struct Watch {
    theta_a: (f64, f64),
    theta_b: (f64, f64),
    theta_c: (f64, f64),
    /// Slider rise, metres.
    slider: (f64, f64),
    theta_d: (f64, f64),
    energy0: f64,
}

impl Watch {
    fn new(model: &Model, energy0: f64) -> Watch {
        let empty = (f64::INFINITY, f64::NEG_INFINITY);
        let mut w = Watch {
            theta_a: empty,
            theta_b: empty,
            theta_c: empty,
            slider: empty,
            theta_d: empty,
            energy0,
        };
        let grow = |r: &mut (f64, f64), v: f64| *r = (r.0.min(v), r.1.max(v));
        const N: usize = 720;
        for i in 0..N {
            let phi = i as f64 * std::f64::consts::TAU / N as f64;
            if let Some(c) = crate::world::Configuration::at_crank_angle(model, phi) {
                grow(&mut w.theta_a, c.theta_a);
                grow(&mut w.theta_b, c.wall - c.theta_a);
                grow(&mut w.theta_c, c.wall);
                grow(&mut w.slider, c.x);
                grow(&mut w.theta_d, c.theta_d);
            }
        }
        // Validation makes every crank angle reachable; should one not be, watch nothing
        // rather than everything.
        for r in [
            &mut w.theta_a,
            &mut w.theta_b,
            &mut w.theta_c,
            &mut w.theta_d,
        ] {
            if r.0 > r.1 {
                *r = (-std::f64::consts::PI, std::f64::consts::PI);
            }
        }
        if w.slider.0 > w.slider.1 {
            w.slider = (f64::NEG_INFINITY, f64::INFINITY);
        }
        w
    }
}

/// The samples of a run and the number of steps it took.
#[derive(Debug, Clone, Default)]
pub struct Run {
    pub samples: Vec<Sample>,
    /// Turning points of the mean theta_A at full step resolution: (t, theta_A, is_maximum).
    pub extrema: Vec<(f64, f64, bool)>,
    pub steps: usize,
    /// How a free flight ended (none on the bench, or if the duration ran out first).
    pub end: Option<flight::FlightEnd>,
}

/// Runs a model for its whole duration, sampling at `model.sim.sample_every` largest steps.
/// On divergence returns the samples so far with the error.
pub fn run(model: &Model) -> Result<Run, (Run, SimError)> {
    run_observed(model, |_| {})
}

/// [`run`], showing the simulation to `observe` at the start and after every step that did
/// not diverge: the recording's hook into the loop.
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
            return Err((
                Run {
                    samples,
                    extrema: sim.extrema,
                    steps: sim.steps,
                    end: sim.end,
                },
                e,
            ));
        }
        observe(&sim);
        if sim.t >= next - 1e-12 || sim.end.is_some() {
            samples.push(sim.sample());
            next += every;
        }
    }
    probe::finish(model, &mut samples);
    Ok(Run {
        samples,
        extrema: sim.extrema,
        steps: sim.steps,
        end: sim.end,
    })
}
