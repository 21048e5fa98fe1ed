//! The simulation: the loop over a [`World`](crate::world::World) and its stages, one module
//! each.
//!
//! `simulation` is the loop ([`Simulation::step`] lists the stages in order); `band` the
//! rubber-band motor; [`aero`] the blade-element aerodynamics; [`hand`] the hand's throw
//! before the let-go; `hold` the pitch hold of a captive flight; `momentum` free flight's
//! momentum stage; `turning` the strokes' turning points; `watch` the divergence watch and
//! the energy balance; [`ground`] the end of a flight; [`probe`] what one [`Sample`] holds and
//! how it is read. Uses the `model` and `world` layers.

pub mod aero;
pub(crate) mod band;
pub(crate) mod error;
pub mod ground;
pub mod hand;
pub(crate) mod hold;
pub(crate) mod momentum;
pub mod probe;
pub(crate) mod simulation;
pub(crate) mod turning;
pub(crate) mod watch;

pub use error::SimError;
pub use probe::Sample;
pub use simulation::{assemble, run, run_observed, Run, Simulation};
pub use watch::Work;
