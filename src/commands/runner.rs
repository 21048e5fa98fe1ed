//! The runner every command shares: loading a scene with its overrides, running it with its
//! recording and CSV, and naming what a failed run leaves.

use super::error::{create_dir, Error};
use crate::analysis::metrics::{self, Metrics};
use crate::model::Model;
use crate::output::{csv, recording};
use crate::{scene, sim};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `--jobs 0` is refused before anything runs.
pub fn check_jobs(jobs: Option<usize>) -> Result<(), Error> {
    if jobs == Some(0) {
        return Err(Error::Usage("--jobs 0: at least one run at a time".into()));
    }
    Ok(())
}

/// The rayon pool of `--jobs` threads (default: one per core).
pub fn thread_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| Error::Failed(e.to_string()))
}

/// Loads and compiles a scene with `--set` overrides and an optional duration.
pub fn load_model(path: &Path, sets: &[String], duration: Option<f64>) -> Result<Model, Error> {
    let mut flags = Vec::new();
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::Usage(format!(
                "--duration {}: must be a positive number of seconds",
                scene::Num(d)
            )));
        }
        // Debug writes every f64 as a TOML float (1e300, not three hundred digits).
        flags.push(("--duration", format!("sim.duration_s={d:?}")));
    }
    let loaded = scene::load_with(path, sets, &flags)?;
    Ok(scene::compile(&loaded)?)
}

/// A command that flies its scene from a trial (`what`: validate, fit, compare --mocap)
/// refuses a clamped bench, which does not fly.
pub fn check_flies(path: &Path, model: &Model, what: &str) -> Result<(), Error> {
    if model.fuselage.clamped {
        return Err(Error::Usage(format!(
            "{}: a clamped bench scene does not fly; {what} needs `fuselage.clamped = false`",
            path.display()
        )));
    }
    Ok(())
}

/// Scenes that share a name would write the same files: refused before anything runs.
pub fn check_names_differ(paths: &[PathBuf], models: &[Model]) -> Result<(), Error> {
    for (i, m) in models.iter().enumerate() {
        if let Some(j) = models[..i].iter().position(|o| o.name == m.name) {
            return Err(Error::Usage(format!(
                "{} and {} are both named `{}`: their outputs would overwrite each other",
                paths[j].display(),
                paths[i].display(),
                m.name
            )));
        }
    }
    Ok(())
}

/// Output of one run.
pub struct RunOutput {
    pub metrics: Metrics,
    pub csv: Option<PathBuf>,
    /// The samples, for plots and further metrics.
    pub run: sim::Run,
    pub rrd: Option<PathBuf>,
}

/// Where a run's recording goes besides the CSV.
#[derive(Debug, Clone, Default)]
pub struct View {
    /// Write `DIR/NAME.rrd` (with an output folder).
    pub file: bool,
    /// Stream to the viewer at this address.
    pub connect: Option<String>,
    /// Start a viewer and stream to it.
    pub spawn: bool,
}

/// `DIR/NAME.EXT`, or `DIR/NAME.partial.EXT` for a run that failed; removes the other, which
/// an earlier run may have left and which would pass for this run's.
fn result_path(dir: &Path, name: &str, ext: &str, failed: bool) -> PathBuf {
    let (done, partial) = (
        dir.join(format!("{name}.{ext}")),
        dir.join(format!("{name}.partial.{ext}")),
    );
    let (path, other) = if failed {
        (partial, done)
    } else {
        (done, partial)
    };
    let _ = std::fs::remove_file(other);
    path
}

/// Runs a model, writes `DIR/NAME.csv` and `DIR/NAME.rrd` if `out` is given, and streams
/// the recording as `view` says.
pub fn run(model: &Model, out: Option<&Path>, view: &View) -> Result<RunOutput, Error> {
    run_recorded(model, out, view, &model.name, |_, _| Ok(()))
}

/// [`run`] into the recording `DIR/NAME.rrd`, where `more` logs what else belongs with the run
/// once it has run (`brb validate`: the trial).
pub fn run_recorded(
    model: &Model,
    out: Option<&Path>,
    view: &View,
    name: &str,
    more: impl FnOnce(&recording::Recording, &RunOutput) -> Result<(), recording::RecordError>,
) -> Result<RunOutput, Error> {
    let file = out.map(|dir| dir.join(format!("{name}.rrd")));
    let recording = open_recording(name, &[model], file, view)?;
    let recorder = recording
        .as_ref()
        .map(|r| r.recorder(0, model))
        .transpose()?;
    let (output, failure) = simulate(model, out, recorder)?;
    if let Some(r) = &recording {
        more(r, &output)?;
    }
    let rrd = finish_recording(recording, out, name, failure.is_some())?;
    conclude(&model.name, output, rrd, failure)
}

/// Opens the recording `name` of the runs of `models` as `view` says (`file` is where the
/// `.rrd` goes when files are on), or none if nothing is to be recorded.
pub fn open_recording(
    name: &str,
    models: &[&Model],
    file: Option<PathBuf>,
    view: &View,
) -> Result<Option<recording::Recording>, Error> {
    let opts = recording::Options {
        file: file.filter(|_| view.file),
        connect: view.connect.clone(),
        spawn: view.spawn,
    };
    Ok(
        (opts.file.is_some() || opts.connect.is_some() || opts.spawn)
            .then(|| recording::Recording::create(name, models, &opts))
            .transpose()?,
    )
}

/// Flushes a recording and gives its file its final name, `DIR/NAME.rrd`, or
/// `DIR/NAME.partial.rrd` if a run `failed`.
pub fn finish_recording(
    recording: Option<recording::Recording>,
    out: Option<&Path>,
    name: &str,
    failed: bool,
) -> Result<Option<PathBuf>, Error> {
    let Some(recording) = recording else {
        return Ok(None);
    };
    let path = out.map(|dir| result_path(dir, name, "rrd", failed));
    Ok(recording.finish(path.as_deref())?)
}

/// Runs a model with `recorder` as the loop's last stage, writes `DIR/NAME.csv` (or
/// `NAME.partial.csv` for a run that failed) and hands the recorder the run. The recording
/// it belongs to is the caller's to finish; a failure comes back beside the output.
pub fn simulate(
    model: &Model,
    out: Option<&Path>,
    recorder: Option<recording::Recorder>,
) -> Result<(RunOutput, Option<sim::SimError>), Error> {
    simulate_as(model, &model.name, out, recorder)
}

/// [`simulate`], its CSV named `DIR/NAME.csv` after `name` rather than the model.
pub fn simulate_as(
    model: &Model,
    name: &str,
    out: Option<&Path>,
    recorder: Option<recording::Recorder>,
) -> Result<(RunOutput, Option<sim::SimError>), Error> {
    if let Some(dir) = out {
        create_dir(dir)?;
    }
    let mut recorder = recorder;
    let t0 = Instant::now();
    let result = match &mut recorder {
        Some(r) => recording::run(model, r),
        None => sim::run(model),
    };
    let wall = t0.elapsed().as_secs_f64();
    let (run, failure) = match result {
        Ok(r) => (r, None),
        Err((r, e)) => (r, Some(e)),
    };
    let mut csv = None;
    if let Some(dir) = out {
        let path = result_path(dir, name, "csv", failure.is_some());
        csv::write_csv(&path, &run.samples).map_err(Error::file(&path))?;
        csv = Some(path);
    }
    if let Some(recorder) = recorder {
        recorder.finish(&run)?;
    }
    let output = RunOutput {
        metrics: metrics::bench(model, &run, model.metrics_window(), wall),
        csv,
        run,
        rrd: None,
    };
    Ok((output, failure))
}

/// The result of the run `name`: its output with the recording that holds it, or the failure
/// with the files that keep what it did.
pub fn conclude(
    name: &str,
    output: RunOutput,
    rrd: Option<PathBuf>,
    failure: Option<sim::SimError>,
) -> Result<RunOutput, Error> {
    if let Some(source) = failure {
        return Err(Error::Sim {
            name: name.to_string(),
            source,
            kept: output.csv.iter().chain(&rrd).cloned().collect(),
        });
    }
    Ok(RunOutput { rrd, ..output })
}

/// Fills `lift_gain_pct` of every result whose scene names a baseline: from the baseline's
/// own result when it was run too, else by running it (same overrides, no files written).
pub fn fill_lift_gains(
    models: &[Model],
    results: &mut [RunOutput],
    sets: &[String],
    duration: Option<f64>,
) -> Result<(), Error> {
    let key = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    for i in 0..models.len() {
        let Some(base) = &models[i].baseline else {
            continue;
        };
        let found = models.iter().position(|m| key(&m.file) == key(base));
        let base_lift = match found {
            Some(j) => results[j].metrics.mean_lift_n,
            None => {
                run(&load_model(base, sets, duration)?, None, &View::default())?
                    .metrics
                    .mean_lift_n
            }
        };
        // A gain on no lift is no number: it stays absent, and says why.
        let m = &mut results[i].metrics;
        if base_lift.is_finite() && base_lift > 0.0 {
            m.lift_gain_pct = Some(100.0 * (m.mean_lift_n / base_lift - 1.0));
        } else {
            m.lift_gain_unavailable = Some(format!(
                "the baseline {} has a mean lift of {base_lift} N",
                base.display()
            ));
        }
    }
    Ok(())
}

/// A short human summary of the metrics. A stalled crank's strokes are not reported: it says
/// that it stalled, when, where and why.
pub fn summary(m: &Metrics) -> String {
    let strokes = match &m.stall {
        Some(s) => format!(
            "STALLED from t = {:.3} s at crank {:.1} deg ({})",
            s.t_s, s.crank_deg, s.reason
        ),
        None if [
            m.stroke_up_deg,
            m.stroke_down_deg,
            m.downstroke_s,
            m.upstroke_s,
        ]
        .iter()
        .all(|v| v.is_finite()) =>
        {
            format!(
                "{:.3} Hz, stroke {:+.1} / {:+.1} deg, downstroke {:.1} ms, upstroke {:.1} ms",
                m.flap_frequency_hz,
                m.stroke_up_deg,
                m.stroke_down_deg,
                m.downstroke_s * 1e3,
                m.upstroke_s * 1e3,
            )
        }
        None => format!(
            "{:.3} Hz, strokes n/a (no down- and upstroke complete in the window)",
            m.flap_frequency_hz
        ),
    };
    let gain = match (m.lift_gain_pct, &m.lift_gain_unavailable) {
        (Some(g), _) => format!(" ({g:+.2} % on baseline)"),
        (None, Some(why)) => format!(" (gain on baseline n/a: {why})"),
        (None, None) => String::new(),
    };
    let aoa = if m.angle_of_attack_mid_deg.is_finite() {
        format!("{:.1} deg", m.angle_of_attack_mid_deg)
    } else {
        "n/a".into()
    };
    format!(
        "{}: {strokes}, abdomen +/-{:.2} deg, lift {:.4} N{gain}, drag {:.4} N, AoA mid-stroke {aoa}, pitch moment +/-{:.2} mN m, {:.1} turns used, loop drift {:.2} um, {} steps in {:.1} s ({:.2}x real time)",
        m.scene,
        m.abdomen_amplitude_deg,
        m.mean_lift_n,
        m.mean_drag_n,
        m.pitch_moment_amplitude_nm * 1e3,
        m.turns_used,
        m.loop_drift_max_m * 1e6,
        m.steps,
        m.wall_s,
        m.real_time_factor,
    )
}

/// A progress bar over `runs` runs with the estimated time left, on stderr (indicatif draws
/// nothing when stderr is not a terminal); hidden unless `show`.
pub fn progress_bar(runs: usize, show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(runs as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} runs, about {eta} left {msg}",
        )
        .expect("template"),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    bar
}
