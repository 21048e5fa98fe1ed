//! The mutable physics state: the rapier world of one robot and the handles of its parts,
//! built from a [`Model`](crate::model::Model) by one builder per physical part.
//!
//! `robot` assembles the tree and its loop closures ([`World::build`]); `builder` holds
//! the conventions every part follows; `fuselage`, `thorax`, `crank`, `wing` and
//! `abdomen` each insert their bodies and joints. Uses only the `model` layer.

pub(crate) mod abdomen;
pub(crate) mod builder;
pub(crate) mod crank;
pub(crate) mod fuselage;
pub(crate) mod robot;
pub(crate) mod thorax;
pub(crate) mod wing;

pub use builder::{signed_angle, Builder, Closure, Hinge};
pub use robot::{Side, World};
