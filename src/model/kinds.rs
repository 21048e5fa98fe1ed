//! The runtime choices a scene makes: which abdomen, which air model, where the tree is cut.
//! Plain enums that the file format parses and every layer above reads.

use serde::{Deserialize, Serialize};

/// The abdomen configurations the paper compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AbdomenConfig {
    /// No rings: the abdomen rod and its mass are absent.
    None,
    /// Rings on a rigid rod at the undulating rest pose: same centre of mass, no swing.
    Fixed,
    /// The rod pivots on the fuselage and is driven by the thorax base through a hinge.
    Undulating,
}

impl AbdomenConfig {
    /// The name a scene writes (`abdomen.config`), which also names its trial's file.
    pub fn name(self) -> &'static str {
        match self {
            AbdomenConfig::None => "none",
            AbdomenConfig::Fixed => "fixed",
            AbdomenConfig::Undulating => "undulating",
        }
    }
}

/// How the air acts on the wings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AeroModel {
    /// No air at all: the mechanism alone.
    None,
    /// A lumped quadratic drag torque on each flapping hinge, `-c θ'|θ'|`, with `c` from the
    /// planform: the mechanism's test model.
    Quadratic,
    /// Quasi-steady blade elements (Section III-B): drag and lift on every spanwise strip,
    /// from its own motion.
    Blade,
}

/// Where the multibody tree is cut to close the crank-slider loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SliderLayout {
    /// The slider on a prismatic tree joint, the rod closed on it by an impulse joint at D.
    Guide,
    /// The slider hangs from the rod (a tree hinge at D) and an impulse joint keeps it on its
    /// guide: the crank's dead centres then lie inside the tree, where reduced coordinates
    /// handle them exactly, and the closure's rows stay well conditioned.
    Rod,
}

/// What sizes a step, below `sim.dt_s` (src/sim/simulation.rs, `Simulation::step_size`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepRule {
    /// The crank turns at most `sim.max_crank_step_deg` per step: short steps wherever it
    /// turns fast.
    CrankTurn,
    /// As `crank_turn`, and the crank angle's local error, half its acceleration times the
    /// step squared, stays below `sim.max_crank_error_deg`: short steps where the crank whips
    /// through a dead centre, longer ones between, where the turn limit alone is left to bound
    /// the loop closures' drift.
    CrankError,
}

/// Where the blade-element coefficients take their angle of attack from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AoaMode {
    /// The angle between each strip's actual chord and its incident air.
    Geometric,
    /// The paper's constant angle (`aero.paper_aoa_deg`, 70 deg from the flight video).
    Paper,
}

/// Where along each strip's chord the blade-element force acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentreOfPressure {
    /// A quarter chord behind the leading edge, as the paper takes it (Eq. 23, after Sun).
    #[default]
    QuarterChord,
    /// Moving aft with the angle of attack, x_cp / c = 0.05 + 0.82 alpha / pi, as measured on
    /// revolving wings by Dickinson et al. (1999) and used for passive pitching by Whitney
    /// and Wood (2010): a quarter chord at 47 deg, 0.37 c at 70 deg.
    Dickinson,
    /// A flat plate's two exact limits joined linearly, x_cp / c = 0.25 + 0.5 alpha / pi: the
    /// quarter chord of thin-aerofoil theory in attached flow, the mid-chord of symmetric
    /// separation at 90 deg; 0.44 c at 70 deg.
    FlatPlate,
    /// Each strip's law follows its flow, as its coefficients do under
    /// [`CoefficientLaw::Regime`]: Dickinson's where the wing's own flapping makes the strip's
    /// air, the flat plate's where the free stream does, weighted by the same flapping share.
    Regime,
}

/// Which measurements the blade elements' force coefficients come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoefficientLaw {
    /// Lee et al.'s revolving-wing laws (Eqs. 19-20) on every strip, as the paper takes them.
    #[default]
    Revolving,
    /// By flow regime: Lee et al.'s laws where the wing's own flapping makes a strip's air, a
    /// separated flat plate's normal force where the free stream does, weighted by the strip's
    /// flapping share of its squared air speed (src/sim/aero.rs, `Law`).
    Regime,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names are the file format's.
    #[test]
    fn abdomen_names_are_the_scene_words() {
        for c in [
            AbdomenConfig::None,
            AbdomenConfig::Fixed,
            AbdomenConfig::Undulating,
        ] {
            let written = serde_json::to_value(c).unwrap();
            assert_eq!(written.as_str(), Some(c.name()));
        }
    }
}
