//! `brb check` and `brb run`: scenes checked, or run headless with their CSV and recording.

use super::error::Error;
use super::runner::{self, RunOutput, View};
use std::path::{Path, PathBuf};

/// `brb check`: the scene loaded, validated and compiled; what it would run.
pub fn check(scene: &Path, sets: &[String]) -> Result<String, Error> {
    let model = runner::load_model(scene, sets, None)?;
    Ok(format!(
        "{}: ok ({} steps of {} s)",
        scene.display(),
        model.steps(),
        model.sim.dt
    ))
}

/// What `brb run` runs.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub scenes: Vec<PathBuf>,
    pub out: PathBuf,
    pub duration: Option<f64>,
    pub sets: Vec<String>,
    pub view: View,
}

/// `brb run`: every scene checked before any runs, so that bad input writes nothing; then
/// each run in turn, with the lift gains against their baselines.
pub fn run(opts: &RunOptions) -> Result<Vec<RunOutput>, Error> {
    let models = opts
        .scenes
        .iter()
        .map(|s| runner::load_model(s, &opts.sets, opts.duration))
        .collect::<Result<Vec<_>, _>>()?;
    runner::check_names_differ(&opts.scenes, &models)?;
    let mut results = models
        .iter()
        .map(|m| runner::run(m, Some(&opts.out), &opts.view))
        .collect::<Result<Vec<_>, _>>()?;
    runner::fill_lift_gains(&models, &mut results, &opts.sets, opts.duration)?;
    Ok(results)
}
