//! `brb compare`: several scenes run in parallel, one table of their metrics (rows: metrics,
//! columns: scenes), CSV and JSON of it, and their flights overlaid in plots.

use super::ensemble::{self, Ensemble, EnsembleOptions, MeasuredRelease, Plan};
use super::error::Error;
use super::runner::{self as cli, RunOutput};
use super::validate::{self, Release};
use crate::analysis::mocap::{self, Correction, Trial};
use crate::analysis::{FlightMetrics, Metrics, Trajectory};
use crate::model::{Model, PitchHold};
use crate::output::plot::{self, Flight};
use crate::output::table::{cell, rows_of_columns, text_table, Row};
use crate::output::write_atomic;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The name of the comparison's recording, `DIR/comparison.rrd`.
const RECORDING: &str = "comparison";

#[derive(Debug, Clone, Default)]
pub struct CompareOptions {
    pub scenes: Vec<PathBuf>,
    pub out: PathBuf,
    pub sets: Vec<String>,
    pub duration: Option<f64>,
    /// Runs at a time (None: one per core).
    pub jobs: Option<usize>,
    /// The recording of all runs, `DIR/comparison.rrd`.
    pub view: cli::View,
    /// Fly every scene again from each release of this ensemble (`--vary`).
    pub ensemble: Option<EnsembleOptions>,
    /// A folder of motion-capture trials, `NAME.csv` per abdomen configuration (`none`,
    /// `fixed`, `undulating`): each scene flies from its trial's let-go state, and the trial
    /// stands beside it in the table, the plots and the recording.
    pub trials: Option<PathBuf>,
    pub correction: Correction,
    /// With `trials`: fly the scenes from their own release instead.
    pub scene_release: bool,
    /// With `trials`: hold each flight to its trial's pitch (`brb validate --hold-pitch`).
    pub hold_pitch: bool,
    /// Folders (or files) of motion-capture trials whose let-go states make the ensemble's
    /// releases (`--releases`): every scene flies from each, at each point of `ensemble`'s
    /// grid if it has one. The trials' configurations do not matter: only how they were let go.
    pub releases: Vec<PathBuf>,
}

/// A scene's trial: where it was read from, how the scene was released against it, and its
/// flight from that instant on (from the throw with the scene's own release).
#[derive(Debug, Clone, Serialize)]
pub struct TrialColumn {
    /// The column's name: `trial` and the file's stem.
    pub name: String,
    pub scene: String,
    pub file: String,
    pub release: Release,
    pub end: String,
    /// With `--hold-pitch`: the trial's pitch, which the scene's flight is held to; the JSON
    /// says only whether there is one.
    #[serde(rename = "pitch_held", serialize_with = "is_held")]
    pub hold: Option<PitchHold>,
    #[serde(skip)]
    pub flight: Trajectory,
}

fn is_held<S: serde::Serializer>(hold: &Option<PitchHold>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_bool(hold.is_some())
}

/// The comparison. Holds nothing that depends on the machine or the schedule (no wall
/// time), so the same scenes give the same bytes however many jobs ran them.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub scenes: Vec<String>,
    pub rows: Vec<Row>,
    /// How each flight ended (none on the bench, or if the duration ran out first).
    pub ends: Vec<Option<String>>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
    /// The release ensemble's statistics, with `--vary`.
    pub ensemble: Option<Ensemble>,
    /// With `--mocap`: each scene's trial, whose column follows the scene's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trials: Vec<TrialColumn>,
}

/// Checks every scene, runs them all, writes the outputs.
pub fn run(opts: &CompareOptions) -> Result<(Comparison, Vec<RunOutput>), Error> {
    cli::check_jobs(opts.jobs)?;
    if opts.hold_pitch && opts.trials.is_none() {
        return Err(Error::Usage(
            "--hold-pitch holds each scene to its trial's pitch: give the trials, --mocap DIR"
                .into(),
        ));
    }
    validate::check_hold(opts.hold_pitch, opts.scene_release)?;
    let ensemble = ensemble_options(opts)?;
    // Every scene is checked before any runs, so bad input writes nothing.
    let mut models = opts
        .scenes
        .iter()
        .map(|s| cli::load_model(s, &opts.sets, opts.duration))
        .collect::<Result<Vec<_>, _>>()?;
    // Each scene's changes: the options' own, and with trials the release of its trial.
    let mut scene_sets = vec![opts.sets.clone(); models.len()];
    let trials = match &opts.trials {
        Some(dir) => {
            for (scene, m) in opts.scenes.iter().zip(&models) {
                cli::check_flies(scene, m, "compare --mocap")?;
            }
            let trials = read_trials(opts, dir, &models)?;
            for (((m, scene), (trial, sets)), own) in models
                .iter_mut()
                .zip(&opts.scenes)
                .zip(&trials)
                .zip(&mut scene_sets)
            {
                *m = cli::load_model(scene, sets, opts.duration)?;
                m.flight.pitch_hold = trial.hold.clone();
                *own = sets.clone();
            }
            if let Some(e) = &ensemble {
                check_axes_keep_the_release(e, &opts.sets, &scene_sets)?;
            }
            trials.into_iter().map(|(t, _)| t).collect()
        }
        None => Vec::new(),
    };
    cli::check_names_differ(&opts.scenes, &models)?;
    let plan = ensemble
        .as_ref()
        .map(|e| Plan::new(e, &opts.scenes, &scene_sets, opts.duration))
        .transpose()?;
    let pool = cli::thread_pool(opts.jobs)?;
    // One recording holds all runs, side by side in space and overlaid in the plots.
    let refs: Vec<&Model> = models.iter().collect();
    let file = Some(opts.out.join(format!("{RECORDING}.rrd")));
    let recording = cli::open_recording(RECORDING, &refs, file, &opts.view)?;
    let recorders = (0..models.len())
        .map(|i| {
            recording
                .as_ref()
                .map(|r| r.recorder(i, &models[i]))
                .transpose()
        })
        .collect::<Result<Vec<_>, _>>()?;
    // Collected in input order, whatever order the runs finish in.
    let outcomes = pool.install(|| {
        models
            .par_iter()
            .zip(recorders)
            .map(|(m, r)| cli::simulate(m, Some(&opts.out), r))
            .collect::<Result<Vec<_>, _>>()
    })?;
    if let Some(r) = &recording {
        for (i, (t, (output, _))) in trials.iter().zip(&outcomes).enumerate() {
            if let Some(first) = output.run.samples.first() {
                r.log_trial(i, &t.flight, first.com, models[i].fuselage.rod_length)?;
            }
        }
    }
    let failed = outcomes.iter().any(|(_, f)| f.is_some());
    let rrd = cli::finish_recording(recording, Some(&opts.out), RECORDING, failed)?;
    let results = models
        .iter()
        .zip(outcomes)
        .map(|(m, (output, failure))| cli::conclude(&m.name, output, rrd.clone(), failure))
        .collect::<Result<Vec<_>, _>>()?;

    let flights: Vec<Trajectory> = results
        .iter()
        .map(|r| Trajectory::of_samples(&r.run.samples))
        .collect();
    let beats: Vec<Option<Vec<(f64, f64)>>> = results
        .iter()
        .zip(&models)
        .map(|(r, m)| validate::held_beats(m, &r.run))
        .collect();
    let names: Vec<String> = results.iter().map(|r| r.metrics.scene.clone()).collect();
    let configs: Vec<_> = models.iter().map(|m| m.abdomen.config).collect();
    let colours = plot::colours(&configs);
    let mut drawn: Vec<Flight> = Vec::new();
    for (i, (name, f)) in names.iter().zip(&flights).enumerate() {
        drawn.push(Flight {
            name,
            flight: f,
            colour: colours[i],
            dashed: false,
            beats: beats[i].as_deref(),
        });
        if let Some(t) = trials.get(i) {
            drawn.push(Flight {
                name: &t.name,
                flight: &t.flight,
                colour: colours[i],
                dashed: true,
                beats: None,
            });
        }
    }
    let mut files = plot::write_flight_plots(&opts.out, "comparison", &drawn)?;
    let mut comparison = table_of(&results, trials);
    files.extend(
        results
            .iter()
            .filter_map(|r| r.csv.as_ref()?.file_name())
            .map(|n| n.to_string_lossy().into_owned()),
    );
    files.extend(
        rrd.iter()
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned()),
    );
    if let Some(plan) = &plan {
        // The simulated scenes only: the trials' columns fly no ensemble.
        comparison.ensemble = Some(plan.run(&pool, &names, &opts.out)?);
        files.push("ensemble.csv".to_string());
    }
    files.extend(["comparison.csv".to_string(), "comparison.json".to_string()]);
    comparison.files = files;
    let json = serde_json::to_string_pretty(&comparison).expect("comparison serializes");
    for (name, text) in [
        ("comparison.csv", csv(&comparison)),
        ("comparison.json", json),
    ] {
        let path = opts.out.join(name);
        write_atomic(&path, |f| f.write_all(text.as_bytes())).map_err(Error::file(&path))?;
    }
    Ok((comparison, results))
}

/// The comparison's columns: each run, followed by its trial's where there is one (the
/// flight metrics only; the run's own rows are empty for a trial).
fn table_of(results: &[RunOutput], trials: Vec<TrialColumn>) -> Comparison {
    let trial_flights: Vec<FlightMetrics> = trials.iter().map(|t| t.flight.metrics()).collect();
    let mut scenes = Vec::new();
    let mut ends = Vec::new();
    let mut flight: Vec<Option<&FlightMetrics>> = Vec::new();
    let mut runs: Vec<Option<&Metrics>> = Vec::new();
    for (i, r) in results.iter().enumerate() {
        scenes.push(r.metrics.scene.clone());
        ends.push(r.metrics.flight_end.clone());
        flight.push(r.metrics.flight.as_ref());
        runs.push(Some(&r.metrics));
        if let (Some(t), Some(f)) = (trials.get(i), trial_flights.get(i)) {
            scenes.push(t.name.clone());
            ends.push(Some(t.end.clone()));
            flight.push(Some(f));
            runs.push(None);
        }
    }
    let rows = rows_of_columns(&flight, &runs);
    Comparison {
        scenes,
        rows,
        ends,
        files: Vec::new(),
        ensemble: None,
        trials,
    }
}

/// The ensemble asked for: `--vary`'s grid, and with `--releases` the let-go state of every
/// trial there, each read before anything runs; neither `--set` nor `--vary` may then give a
/// key the let-go sets.
fn ensemble_options(opts: &CompareOptions) -> Result<Option<EnsembleOptions>, Error> {
    if opts.releases.is_empty() {
        return Ok(opts.ensemble.clone());
    }
    if opts.trials.is_some() {
        return Err(Error::Usage(
            "--releases flies every scene from every trial's let-go; --mocap flies each from its own: give one".into(),
        ));
    }
    let mut e = opts.ensemble.clone().unwrap_or_default();
    let given = validate::set_keys(&opts.sets).map(|k| ("--set", k));
    let varied = e.axes.iter().map(|a| ("--vary", a.key.as_str()));
    validate::refuse_release_keys(
        given.chain(varied),
        "with --releases each flight is released as a trial let go; vary another key (crank.start_deg, the beat's phase at the let-go)",
    )?;
    for file in mocap::trial_files(&opts.releases)? {
        let whole = Trial::read(&file, opts.correction)?.trajectory();
        let let_go = validate::let_go_of(&file, &whole, "")?;
        let name = mocap::trial_name(&file);
        e.releases.push(MeasuredRelease { name, let_go });
    }
    Ok(Some(e))
}

/// With `--mocap` and `--vary`: no axis may vary what a trial's let-go sets, the keys its
/// scene's changes `scene_sets` hold beyond the options' own `sets`.
fn check_axes_keep_the_release(
    e: &EnsembleOptions,
    sets: &[String],
    scene_sets: &[Vec<String>],
) -> Result<(), Error> {
    let from_trials = validate::keys_set_by_trials(sets.len(), scene_sets);
    for a in &e.axes {
        if from_trials.contains(&a.key) {
            return Err(Error::Usage(format!(
                "--vary {}: with --mocap each scene is released as its trial let go; vary another key (crank.start_deg, the beat's phase at the let-go), or give --scene-release to vary the release",
                a.key
            )));
        }
    }
    Ok(())
}

/// Each scene's trial in `dir`, named after its abdomen configuration, read and its release
/// worked out; the scene overrides that release each scene as asked. Every file is read
/// before anything runs.
fn read_trials(
    opts: &CompareOptions,
    dir: &Path,
    models: &[Model],
) -> Result<Vec<(TrialColumn, Vec<String>)>, Error> {
    models
        .iter()
        .map(|m| {
            let config = m.abdomen.config.name();
            let file = dir.join(format!("{config}.csv"));
            if !file.is_file() {
                return Err(Error::Usage(format!(
                    "{}: no trial for `{}` (abdomen.config = \"{config}\") in {}",
                    file.display(),
                    m.name,
                    dir.display()
                )));
            }
            let trial = Trial::read(&file, opts.correction)?;
            let whole = trial.trajectory();
            let (release, sets) = validate::release(&file, &whole, &opts.sets, opts.scene_release)?;
            let (flight, hold) = validate::measured_from(&whole, &release, opts.hold_pitch);
            let since = match &release {
                Release::Trial { .. } => "after the let-go",
                Release::Scene => "after the throw began",
            };
            let end = format!(
                "{:?} at {:.3} s {since}",
                trial.info.end,
                flight.t.last().copied().unwrap_or(0.0)
            );
            let column = TrialColumn {
                name: format!("trial {}", mocap::trial_name(&file)),
                scene: m.name.clone(),
                file: file.display().to_string(),
                release,
                end,
                hold,
                flight,
            };
            Ok((column, sets))
        })
        .collect()
}

fn csv(c: &Comparison) -> String {
    let mut s = format!("metric,{}\n", c.scenes.join(","));
    for r in &c.rows {
        let cells: Vec<String> = r.values.iter().map(|v| cell(*v)).collect();
        s.push_str(&format!("{},{}\n", r.metric, cells.join(",")));
    }
    s
}

/// The table for the terminal.
pub fn table(c: &Comparison) -> String {
    let rows = c.rows.iter().map(|r| {
        let cells = r.values.iter().map(|v| r.text(*v));
        (r.metric.clone(), cells.collect())
    });
    let mut s = text_table("metric", &c.scenes, rows);
    if c.trials.iter().any(|t| t.hold.is_some()) {
        s.push_str("each flight held to its trial's pitch (--hold-pitch): the loads at the trials' attitudes; the pitch rows are the trials' by construction, the pitch oscillation is the servo's residual, and the simulated flights' flapping frequencies are their strokes'\n");
    }
    for (name, end) in c.scenes.iter().zip(&c.ends) {
        if let Some(e) = end {
            s.push_str(&format!("{name}: {e}\n"));
        }
    }
    if let Some(e) = &c.ensemble {
        s.push('\n');
        s.push_str(&ensemble::table(e));
    }
    s
}
