//! The command line's work: `brb check` and `brb run`. `main.rs` only parses and maps
//! errors to exit codes.

use crate::metrics::{self, Metrics};
use crate::model::Model;
use crate::scene::{self, SceneError};
use crate::{output, sim};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What can go wrong in a command, split by exit status.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: exit 2.
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("{0}")]
    Usage(String),
    /// A run that failed: exit 1.
    #[error("{0}")]
    Run(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Scene(_) | CliError::Usage(_) => 2,
            CliError::Run(_) => 1,
        }
    }
}

/// Loads and compiles a scene with `--set` overrides and an optional duration.
pub fn load_model(path: &Path, sets: &[String], duration: Option<f64>) -> Result<Model, CliError> {
    let mut sets = sets.to_vec();
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(CliError::Usage(format!(
                "--duration {d}: must be a positive number of seconds"
            )));
        }
        sets.push(format!("sim.duration_s={d}"));
    }
    let loaded = scene::load(path, &sets)?;
    Ok(Model::compile(&loaded)?)
}

/// Output of one run.
pub struct RunOutput {
    pub metrics: Metrics,
    pub csv: Option<PathBuf>,
    /// The samples, for plots and further metrics.
    pub run: sim::Run,
}

/// Runs a model and writes `DIR/NAME.csv` if `out` is given.
pub fn run(model: &Model, out: Option<&Path>) -> Result<RunOutput, CliError> {
    let t0 = Instant::now();
    let result = sim::run(model);
    let wall = t0.elapsed().as_secs_f64();
    let (run, failure) = match result {
        Ok(r) => (r, None),
        Err((r, e)) => (r, Some(e)),
    };
    let samples = &run.samples;
    let mut csv = None;
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Run(format!("{}: cannot create: {e}", dir.display())))?;
        // A run that failed keeps what it has, under a name that says it is partial.
        let (name, other) = (
            format!("{}.partial.csv", model.name),
            format!("{}.csv", model.name),
        );
        let (name, other) = if failure.is_some() {
            (name, other)
        } else {
            (other, name)
        };
        // An earlier run's file under the other name would pass for this run's.
        let _ = std::fs::remove_file(dir.join(other));
        let path = dir.join(name);
        output::write_csv(&path, samples)
            .map_err(|e| CliError::Run(format!("{}: {e}", path.display())))?;
        csv = Some(path);
    }
    if let Some(e) = failure {
        let kept = csv
            .map(|p| format!("; samples up to then kept in {}", p.display()))
            .unwrap_or_default();
        return Err(CliError::Run(format!("{}: {e}{kept}", model.name)));
    }
    let window = 1.0f64.min(model.sim.duration);
    Ok(RunOutput {
        metrics: metrics::bench(model, &run, window, wall),
        csv,
        run,
    })
}

/// Fills `lift_gain_pct` of every result whose scene names a baseline: from the baseline's
/// own result when it was run too, else by running it (same overrides, no files written).
pub fn fill_lift_gains(
    models: &[Model],
    results: &mut [RunOutput],
    sets: &[String],
    duration: Option<f64>,
) -> Result<(), CliError> {
    let key = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    for i in 0..models.len() {
        let Some(base) = &models[i].baseline else {
            continue;
        };
        let found = models.iter().position(|m| key(&m.file) == key(base));
        let base_lift = match found {
            Some(j) => results[j].metrics.mean_lift_n,
            None => {
                run(&load_model(base, sets, duration)?, None)?
                    .metrics
                    .mean_lift_n
            }
        };
        results[i].metrics.lift_gain_pct =
            Some(100.0 * (results[i].metrics.mean_lift_n / base_lift - 1.0));
    }
    Ok(())
}

/// A short human summary of the metrics.
pub fn summary(m: &Metrics) -> String {
    format!(
        "{}: {:.3} Hz, stroke {:+.1} / {:+.1} deg, downstroke {:.1} ms, upstroke {:.1} ms, abdomen +/-{:.2} deg, lift {:.4} N{}, drag {:.4} N, AoA mid-stroke {:.1} deg, pitch moment +/-{:.2} mN m, {:.1} turns used, loop drift {:.2} um, {} steps in {:.1} s ({:.2}x real time)",
        m.scene,
        m.flap_frequency_hz,
        m.stroke_up_deg,
        m.stroke_down_deg,
        m.downstroke_s * 1e3,
        m.upstroke_s * 1e3,
        m.abdomen_amplitude_deg,
        m.mean_lift_n,
        m.lift_gain_pct
            .map(|g| format!(" ({g:+.2} % on baseline)"))
            .unwrap_or_default(),
        m.mean_drag_n,
        m.angle_of_attack_mid_deg,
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
