//! The immutable model: the robot and the experiment in SI, every derived quantity computed
//! once. Like MuJoCo's `mjModel`, a [`Model`] never changes while a simulation runs; the
//! mutable state lives in the `world` layer.
//!
//! The lowest layer: it imports nothing of brb. It owns the compiled parts (`parts`), the
//! runtime choices a scene makes ([`kinds`]), the exact linkage kinematics ([`linkage`]), the
//! planform (`planform`), mass properties (`inertia`), the air's added mass on the
//! membrane ([`added_mass`]), the flat plate of the translating regime ([`plate`]) and the
//! frames ([`frames`]). The `scene` layer compiles a scene
//! file into it.

pub mod added_mass;
pub mod frames;
pub(crate) mod inertia;
pub mod kinds;
pub mod linkage;
pub(crate) mod parts;
pub(crate) mod planform;
pub mod plate;

pub use kinds::{
    AbdomenConfig, AeroModel, AoaMode, CentreOfPressure, CoefficientLaw, SliderLayout, StepRule,
};
pub use linkage::Configuration;
pub use parts::{
    AbdomenModel, AeroParams, BandModel, BodyElement, Carrier, CrankModel, FlightModel,
    FuselageModel, Model, PitchHold, SimParams, Strip, ThoraxModel, WingModel,
};
