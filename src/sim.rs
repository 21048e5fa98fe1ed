//! The simulation loop, one named stage after another:
//! band torque -> aerodynamics -> hinge springs -> rapier step -> probes -> watch.

use crate::model::Model;
use crate::probe::{self, Sample};
use crate::rapier::prelude::*;
use crate::world::World;
use crate::{aero, band, flight, metrics};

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
    pub aero: aero::Stage,
    theta_a: [f64; 2],
    /// Mean theta_A at the last two steps, to find its turning points at full step resolution.
    stroke_history: [(f64, f64); 2],
    /// Turning points of the mean theta_A: (t, theta_A, is_maximum).
    pub extrema: Vec<(f64, f64, bool)>,
    /// In free flight: the floor, and why the flight ended once it has.
    ground: Option<flight::Ground>,
    pub end: Option<flight::FlightEnd>,
}

impl<'m> Simulation<'m> {
    pub fn new(model: &'m Model) -> Result<Self, SimError> {
        let free = !model.fuselage.clamped;
        let base = if free {
            Pose::from_translation(Vector::new(0.0, 0.0, model.flight.release_height))
        } else {
            Pose::IDENTITY
        };
        let mut world = World::build(model, base)
            .ok_or(SimError::Assembly(model.crank.start_angle.to_degrees()))?;
        world.set_rigid_velocity(
            model.flight.release_velocity,
            Vector::Y * model.flight.release_pitch_rate,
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
            aero: aero::Stage::new(model),
            theta_a: [0.0; 2],
            stroke_history: [(0.0, 0.0); 2],
            extrema: Vec::new(),
            ground: free.then(|| flight::Ground::new(model)),
            end: None,
        };
        let s = sim.sample();
        sim.theta_a = s.theta_a;
        sim.stroke_history = [(0.0, s.mean_theta_a()); 2];
        Ok(sim)
    }

    /// Advances one step of `model.sim.dt`.
    pub fn step(&mut self) -> Result<(), SimError> {
        let m = self.model;
        let w = &mut self.world;
        for h in &w.bodies {
            w.physics.bodies[*h].reset_forces(false);
            w.physics.bodies[*h].reset_torques(false);
        }
        // Band: the torque for the turns left, less its viscous loss, on the crank and back on
        // the tail hook.
        let turns_left = band::turns_left(&m.band, self.crank_turned);
        self.band_torque = band::torque(&m.band, turns_left);
        let axis = *w.physics.bodies[w.fuselage].rotation() * Vector::X;
        let crank_rate =
            (w.physics.bodies[w.crank].angvel() - w.physics.bodies[w.fuselage].angvel()).dot(axis);
        let loss_torque = -m.band.damping * crank_rate;
        let tau = axis * (self.band_torque + loss_torque);
        w.physics.bodies[w.crank].add_torque(tau, true);
        w.physics.bodies[w.fuselage].add_torque(-tau, true);
        // Aerodynamics; the wrench it put on each wing, for its work over the step.
        self.aero.apply(m, w);
        let before = w.sides.map(|s| {
            let rb = &w.physics.bodies[s.wing];
            (rb.user_force(), rb.user_torque(), rb.linvel(), rb.angvel())
        });
        // Loop-closing hinges: their springs as explicit torque pairs.
        for h in &w.hinges {
            h.apply_explicit(&mut w.physics.bodies);
        }
        // Rapier, with the step shortened while the crank whips through a dead centre.
        let dt =
            (m.sim.max_crank_step / crank_rate.abs().max(1e-12)).clamp(m.sim.dt * 1e-3, m.sim.dt);
        w.physics.integration_parameters.dt = dt;
        w.physics.step();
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
        self.loss_work += loss_torque * dphi;
        for (side, (f, tau, v0, w0)) in w.sides.iter().zip(before) {
            // The wrench is constant over the step: its work uses the mean velocity.
            let rb = &w.physics.bodies[side.wing];
            self.aero_work += 0.5 * dt * (f.dot(v0 + rb.linvel()) + tau.dot(w0 + rb.angvel()));
        }
        let mean_before = 0.5 * (self.theta_a[0] + self.theta_a[1]);
        for (i, side) in w.sides.iter().enumerate() {
            self.theta_a[i] = w.hinge_deflection("A", side.wing_base);
        }
        // The strokes' turning points are sharp where the crank whips through a dead centre,
        // so they are found here, at every step, rather than in the decimated samples.
        let now = (self.t, 0.5 * (self.theta_a[0] + self.theta_a[1]));
        let [(_, a0), (t1, a1)] = self.stroke_history;
        let turning = metrics::turning_point(a0, a1, now.1);
        if let Some(is_max) = turning {
            self.extrema.push((t1, a1, is_max));
        }
        self.stroke_history = [(t1, a1), now];
        self.aero
            .track(m, self.t, now.1 - mean_before, turning == Some(true));
        self.watch()?;
        if let Some(ground) = &self.ground {
            let com = probe::centre_of_mass(&self.world);
            self.end = flight::end(m, &self.world, ground, com, self.t);
        }
        Ok(())
    }

    /// Divergence watch: cheap checks on every step.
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
        // Drift is checked every 16 steps: it grows smoothly when it grows at all.
        if self.steps % 16 == 0 {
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
                        hint: "too large a step or too few substeps for the linkage; lower sim.dt_s or raise sim.substeps".into(),
                    });
                }
            }
        }
        Ok(())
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
    let mut sim = Simulation::new(model).map_err(|e| (Run::default(), e))?;
    let end = model.sim.duration;
    let every = model.sim.sample_every as f64 * model.sim.dt;
    let mut samples = Vec::with_capacity((end / every) as usize + 2);
    samples.push(sim.sample());
    let mut next = every;
    // Stop within half the largest step of the end.
    while sim.t < end - 0.5 * model.sim.dt && sim.end.is_none() {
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
