//! `brb mocap`: the motion-capture trials alone, measured as a simulated flight is.

use super::compare::Comparison;
use super::error::Error;
use super::validate::release_values;
use crate::analysis::flight::LetGo;
use crate::analysis::mocap::{self, Correction, Trial};
use crate::analysis::{FlightMetrics, Trajectory};
use crate::output::table::{flight_rows, Row};
use std::path::PathBuf;

/// The metrics of trials alone (`brb mocap`), as a table with one column per trial.
pub fn trials(inputs: &[PathBuf], correction: Correction) -> Result<Comparison, Error> {
    let paths = mocap::trial_files(inputs)?;
    let trials = paths
        .iter()
        .map(|p| Trial::read(p, correction))
        .collect::<Result<Vec<_>, _>>()?;
    let flights: Vec<Trajectory> = trials.iter().map(Trial::trajectory).collect();
    let metrics: Vec<FlightMetrics> = flights.iter().map(Trajectory::metrics).collect();
    let mut rows = flight_rows(&metrics.iter().map(Some).collect::<Vec<_>>());
    // The state the hand leaves the BRB in: the releases a scene (`brb validate` by default,
    // or `brb compare --vary`) takes from the trials.
    let let_go: Vec<Option<LetGo>> = flights.iter().map(mocap::let_go).collect();
    // In the order of validate::release_values, the let-go as the keys a release sets.
    let names = [
        "let_go_height_m",
        "let_go_forward_speed_mps",
        "let_go_climb_mps",
        "let_go_pitch_deg",
        "let_go_pitch_rate_deg_s",
    ];
    let values: Vec<Option<[f64; 5]>> = let_go
        .iter()
        .map(|l| l.as_ref().map(release_values))
        .collect();
    rows.extend(names.iter().enumerate().map(|(k, name)| {
        Row::new(
            name,
            values
                .iter()
                .map(|v| v.map_or(f64::NAN, |v| v[k]))
                .collect(),
        )
    }));
    Ok(Comparison {
        scenes: paths
            .iter()
            .map(|p| mocap::trial_name(p))
            .collect(),
        rows,
        ends: trials
            .iter()
            .map(|t| {
                let i = &t.info;
                Some(format!(
                    "released at {:.2} s, {:?} at {:.2} s; {} frames moved back, {} missing, {} glitches, {} bridged in flight (correction {:?})",
                    i.release_s, i.end, i.end_s, i.frames_moved_back, i.missing_frames, i.glitch_frames, i.bridged_in_flight, i.correction
                ))
            })
            .collect(),
        ensemble: None,
        files: Vec::new(),
        trials: Vec::new(),
    })
}
