//! Analysis: the numbers a run or a trial is summarised by.
//!
//! [`metrics`] reduces a run's samples to its bench metrics; [`flight`] computes the flight
//! metrics the same way for a simulation and a motion-capture trial; [`mocap`] reads the
//! trials; `signal` holds the filters and fits they share. Uses the `model` and `sim`
//! layers (a run's samples), never a command or an output.

pub mod flight;
pub mod metrics;
pub mod mocap;
pub(crate) mod signal;

pub use flight::{FlightMetrics, Trajectory};
pub use metrics::Metrics;
