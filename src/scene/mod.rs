//! Scene files: the robot and the experiment as plain data, in the units the file writes,
//! and their compilation into the [`Model`](crate::model::Model).
//!
//! A scene is TOML. An experiment file names the robot file it builds on with
//! `include = "brb.toml"` and overrides only what it changes; `--set key.path=value`
//! overrides on the command line use the same dotted paths ([`load()`]). The merged layers
//! deserialize into [`Scene`] ([`format`]: every key required, unknown keys refused), are
//! checked physically (`validate`) and compiled to SI ([`compile()`]). Every error names the
//! file, the line and column where the key was written, the key path and the reason.
//!
//! Uses only the `model` layer.

pub mod compile;
pub(crate) mod error;
pub(crate) mod format;
pub mod load;
pub(crate) mod loaded;
pub(crate) mod validate;

pub use compile::compile;
pub use error::{Num, SceneError};
pub use format::Scene;
pub use load::{from_str, load, load_with};
pub use loaded::LoadedScene;
pub use validate::{MAX_DURATION_S, MAX_FRAMES, MAX_SAMPLES};
