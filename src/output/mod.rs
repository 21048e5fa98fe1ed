//! Output: what a run leaves for a researcher to read.
//!
//! `files` writes every file atomically; `csv` the samples; `plot` the PNG figures;
//! [`recording`] the rerun recording, the simulation loop's last stage; `table` the tables
//! of metrics across scenes. Uses the layers below (`model`, `world`, `sim`, `analysis`),
//! never a command.

pub(crate) mod csv;
pub(crate) mod files;
pub(crate) mod plot;
pub mod recording;
pub(crate) mod table;

pub use files::write_atomic;
pub use plot::{colours, PALETTE};
