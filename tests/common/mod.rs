#![allow(dead_code)]
//! Helpers shared by the integration tests.

use brb::model::Model;
use std::path::Path;

/// Loads and compiles a scene with overrides; panics with the scene error (a test bug).
pub fn model(scene: &str, sets: &[&str]) -> Model {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = brb::scene::load(Path::new(scene), &sets).unwrap_or_else(|e| panic!("{e}"));
    Model::compile(&loaded).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs to the end; panics on divergence.
pub fn run(m: &Model) -> brb::sim::Run {
    brb::sim::run(m).unwrap_or_else(|(_, e)| panic!("{e}"))
}
