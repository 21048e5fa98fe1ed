//! The divergence watch, after every step: non-finite state, the linkage's joints against
//! their range over a crank turn of the exact kinematics, loop drift, and the energy balance
//! (band work = kinetic + gravitational + spring energy change - the air's and the loss's
//! work). Each error names the time, the quantity and the body or joint, and suggests a cause.

use super::error::SimError;
use super::probe;
use crate::model::{AbdomenConfig, Configuration, Model};
use crate::rapier::prelude::*;
use crate::world::robot::SIDES;
use crate::world::{signed_angle, World};

/// Steps between the watch's costlier checks (drift, joints, energy): together they cost
/// about as much as one probe sample, well under 1 % of a step.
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

/// The work done on the robot since release, integrated step by step: the sources and sinks
/// of the energy balance.
#[derive(Debug, Clone, Copy, Default)]
pub struct Work {
    /// By the band on the crank.
    pub band: f64,
    /// By the band's viscous loss (negative).
    pub loss: f64,
    /// By the air (negative while it takes energy).
    pub aero: f64,
    /// By the pitch hold's servo (`flight.pitch_hold`; zero without it).
    pub hold: f64,
    /// By the hand, during its throw (`flight.throw_s`; zero after the let-go).
    pub hand: f64,
}

/// The servos' work in the energy balance's account, where the pitch hold or the hand holds
/// the robot.
fn held(work: &Work) -> String {
    let mut s = String::new();
    if work.hold != 0.0 {
        s += &format!(" (with the pitch hold's {:.6} J)", work.hold);
    }
    if work.hand != 0.0 {
        s += &format!(" (with the hand's {:.6} J)", work.hand);
    }
    s
}

/// What the divergence watch compares against: each joint's range over one crank turn of the
/// exact linkage kinematics, and the mechanical energy at the start.
#[derive(Debug, Clone, Default)]
pub struct Watch {
    theta_a: (f64, f64),
    theta_b: (f64, f64),
    theta_c: (f64, f64),
    /// Slider rise, metres.
    slider: (f64, f64),
    theta_d: (f64, f64),
    energy0: f64,
}

/// The state the watch checks after a step.
pub struct Watched<'a> {
    pub model: &'a Model,
    pub world: &'a World,
    pub t: f64,
    pub steps: usize,
    /// The wing-base angles, already at hand.
    pub theta_a: [f64; 2],
    pub work: Work,
}

impl Watch {
    pub fn new(model: &Model, energy0: f64) -> Watch {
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
            if let Some(c) = Configuration::at_crank_angle(model, phi) {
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

    /// Non-finite state and the wing-base angles every step; loop drift, the other joints and
    /// the energy balance every [`WATCH_EVERY`] steps.
    pub fn check(&self, s: &Watched) -> Result<(), SimError> {
        let bodies = &s.world.physics.bodies;
        for h in &s.world.bodies {
            let rb = &bodies[*h];
            if !rb.position().is_finite() || !rb.linvel().is_finite() || !rb.angvel().is_finite() {
                return Err(SimError::Diverged {
                    t: s.t,
                    what: format!(
                        "a body's state became non-finite ({})",
                        s.world.body_name(*h)
                    ),
                    hint:
                        "the time step is likely too large for the hinge stiffness; halve sim.dt_s"
                            .into(),
                });
            }
        }
        for (i, side) in SIDES.iter().enumerate() {
            range(
                s.t,
                || format!("theta_A of the {side} wing base (hinge A)"),
                s.theta_a[i],
                self.theta_a,
                ANGLE_SLACK,
            )?;
        }
        if !s.steps.is_multiple_of(WATCH_EVERY) {
            return Ok(());
        }
        self.linkage(s)?;
        self.energy(s)
    }

    /// Loop drift, which grows smoothly when it grows at all, and the linkage's other joints
    /// against their range over a crank turn.
    fn linkage(&self, s: &Watched) -> Result<(), SimError> {
        let (world, model, t) = (s.world, s.model, s.t);
        let bodies = &world.physics.bodies;
        for c in &world.closures {
            let d = c.drift(bodies);
            if d > model.sim.max_loop_drift {
                return Err(SimError::Diverged {
                    t,
                    what: format!(
                        "loop closure `{}` drifted {:.3} mm, above sim.max_loop_drift_mm = {:.3}",
                        c.name,
                        d * 1e3,
                        model.sim.max_loop_drift * 1e3
                    ),
                    hint: "too large a step or too few substeps for the linkage; lower sim.dt_s or raise sim.substeps or sim.pgs_iterations".into(),
                });
            }
        }
        for (i, side) in world.sides.iter().enumerate() {
            let name = SIDES[i];
            range(
                t,
                || format!("theta_B of the {name} thoracic wall (hinge B)"),
                world.hinge_deflection("B", side.wall),
                self.theta_b,
                ANGLE_SLACK,
            )?;
            range(
                t,
                || format!("theta_C of the {name} thoracic wall (hinge C)"),
                world.hinge_deflection("C", side.wall),
                self.theta_c,
                ANGLE_SLACK,
            )?;
        }
        let fus = world.frame();
        let rise = fus
            .inverse_transform_point(bodies[world.slider].translation())
            .z;
        let travel = self.slider.1 - self.slider.0;
        if !(rise >= self.slider.0 - SLIDER_SLACK * travel
            && rise <= self.slider.1 + SLIDER_SLACK * travel)
        {
            return Err(SimError::Diverged {
                t,
                what: format!(
                    "the slider (prismatic joint D) is at {:.3} mm, outside its travel {:.3} to {:.3} mm",
                    rise * 1e3,
                    self.slider.0 * 1e3,
                    self.slider.1 * 1e3
                ),
                hint: LINKAGE_HINT.into(),
            });
        }
        if let (Some(h), AbdomenConfig::Undulating) = (world.abdomen, model.abdomen.config) {
            let q = fus.rotation.inverse() * *bodies[h].rotation();
            let theta_d = model.abdomen.theta_d0 + signed_angle(q, Vector::Y);
            let what = || "theta_D of the abdomen (abdomen hinge)".to_string();
            range(t, what, theta_d, self.theta_d, ANGLE_SLACK)?;
            range(
                t,
                what,
                theta_d,
                (-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
                0.0,
            )?;
        }
        Ok(())
    }

    /// Energy made or lost by the solver: the mechanical energy (kinetic + gravitational +
    /// spring, as the probes count it) may not differ from the energy at the start plus the
    /// band's work plus the air's and the band loss's work (negative while they dissipate) by
    /// more than [`ENERGY_REL_TOL`] of the energy turned over plus [`ENERGY_ABS_TOL`], either
    /// way.
    fn energy(&self, s: &Watched) -> Result<(), SimError> {
        let world = s.world;
        let bodies = world.bodies();
        let [kinetic, gravity, spring] = probe::mechanical_energy(world, s.model.sim.gravity);
        let energy = kinetic + gravity + spring;
        let (e0, work) = (self.energy0, s.work);
        let budget = e0 + work.band + work.aero + work.loss + work.hold + work.hand;
        let turned_over = e0.abs()
            + work.band.abs()
            + work.aero.abs()
            + work.loss.abs()
            + work.hold.abs()
            + work.hand.abs();
        let tolerance = ENERGY_REL_TOL * turned_over + ENERGY_ABS_TOL;
        if budget - energy > tolerance {
            return Err(SimError::Diverged {
                t: s.t,
                what: format!(
                    "mechanical energy fell without a sink: {energy:.6} J (kinetic {kinetic:.6}, gravity {gravity:.6}, spring {spring:.6}) is below the start's {e0:.6} J plus the band's work {:.6} J, the air's {:.6} J and the band loss's {:.6} J{} by {:.6} J (tolerance {tolerance:.6} J)",
                    work.band,
                    work.aero,
                    work.loss,
                    held(&work),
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
                    culprit = (e, format!("kinetic energy of the {}", world.body_name(*h)));
                }
            }
        }
        for h in &world.hinges {
            let e = probe::spring_energy(h, bodies);
            if e > culprit.0 {
                culprit = (e, format!("spring energy of {}", world.hinge_name(h)));
            }
        }
        Err(SimError::Diverged {
            t: s.t,
            what: format!(
                "mechanical energy grew without a source: {energy:.6} J (kinetic {kinetic:.6}, gravity {gravity:.6}, spring {spring:.6}) exceeds the start's {e0:.6} J plus the band's work {:.6} J, the air's {:.6} J and the band loss's {:.6} J{} by {:.6} J (tolerance {tolerance:.6} J); most of it is the {} ({:.6} J)",
                work.band,
                work.aero,
                work.loss,
                held(&work),
                energy - budget,
                culprit.1,
                culprit.0
            ),
            hint: "the integrator is creating energy: the time step is likely too large for the stiffest hinge, or the solver too loose for a heavy part on a loop closure (a long or heavy abdomen); lower sim.dt_s or sim.max_crank_step_deg, raise sim.pgs_iterations or sim.substeps, or lower the stiffness".into(),
        })
    }
}

/// An angle `value` at time `t` against its `range` widened by `slack`, radians; `what`
/// names it.
fn range(
    t: f64,
    what: impl Fn() -> String,
    value: f64,
    range: (f64, f64),
    slack: f64,
) -> Result<(), SimError> {
    if value >= range.0 - slack && value <= range.1 + slack {
        return Ok(());
    }
    Err(SimError::Diverged {
        t,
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
