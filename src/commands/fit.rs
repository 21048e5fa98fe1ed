//! `brb fit`: a scene's unknown parameters identified from motion-capture trials.
//!
//! Each `--param KEY=LOW:HIGH` is a dotted scene key, bounded. A candidate is flown once per
//! trial, each flight from its own trial's let-go state (as `brb validate` flies it) with the
//! abdomen configuration the trial's file names, and scored by [`Objective`]: the squared
//! errors of the flight metrics and of the trajectory curves, each measured in the tolerance
//! the validation asks of it, summed over the trials. By default argmin's particle swarm
//! (seeded) finds the basin on two fifths of the budget and argmin's Nelder-Mead polishes
//! its best point on the rest ([`Method`]); every evaluation runs on a rayon pool and is
//! logged in the order the optimiser asked for it, so a seed gives the same evaluations
//! whatever the job count. At the best point the objective's curvature gives each
//! parameter's uncertainty; held-out trials and leave-one-out folds are scored on the same
//! terms. `--average KEY=START:STOP:N` flies each candidate at every point of that grid of a
//! key nobody measured (the beat's phase at the let-go, `crank.start_deg`) and scores the
//! mean of the points' objectives, so that the fit does not tune to one lucky value of it.

use super::error::{create_dir, Error};
use super::runner as cli;
use super::sweep::{check_overrides, points, toml_value, Axis};
use super::validate;
use crate::analysis::flight::{FlightMetrics, Trajectory};
use crate::analysis::metrics;
use crate::analysis::mocap::{self, Correction, Trial};
use crate::model::{AbdomenConfig, PitchHold};
use crate::output::plot::{self, Chart, Flight, Series};
use crate::output::write_atomic;
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand_chacha::rand_core::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Which terms the objective sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// The flight metrics of `brb validate` ([`METRIC_TOLERANCES`]).
    Metrics,
    /// The trajectory curves: forward position, height and pitch against time since release.
    Curves,
    /// Both.
    #[default]
    All,
}

/// The optimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// argmin's particle swarm: global, and each generation's flights run in parallel.
    Swarm,
    /// argmin's Nelder-Mead from the scene's own values, each candidate clamped into the box:
    /// local, one or two flights at a time.
    NelderMead,
    /// The swarm on two fifths of the budget, then Nelder-Mead from its best point on the
    /// rest: the swarm finds the basin, the simplex its bottom.
    #[default]
    SwarmNm,
}

#[derive(Debug, Clone)]
pub struct FitOptions {
    pub scene: PathBuf,
    /// The trials the objective is made of.
    pub mocap: Vec<PathBuf>,
    /// Trials scored at the best point, never in the objective.
    pub holdout: Vec<PathBuf>,
    /// `KEY=LOW:HIGH`.
    pub params: Vec<String>,
    pub sets: Vec<String>,
    pub duration: Option<f64>,
    pub objective: Objective,
    pub method: Method,
    /// Fit on all trials but one, for each in turn, and score the one left out.
    pub leave_one_out: bool,
    pub out: PathBuf,
    pub jobs: Option<usize>,
    pub max_evals: usize,
    pub seed: u64,
    pub correction: Correction,
    /// Fly the scene's own release, compared with each trial from the start of its throw.
    pub scene_release: bool,
    /// Hold each flight to its trial's pitch (`brb validate --hold-pitch`): the objective
    /// then leaves out the pitch's terms and takes the flapping frequencies from the strokes.
    pub hold_pitch: bool,
    /// `KEY=START:STOP:N`: the grids each candidate's objective is averaged over.
    pub average: Vec<String>,
    pub progress: bool,
}

/// The terms a held flight cannot be scored on: its pitch is the trial's by construction.
const HELD_PITCH_TERMS: [&str; 3] = ["pitch_mean_deg", "pitch_osc_rms_deg", "curve_pitch_deg"];

/// How far off a metric may be before its term reaches 1: the tolerances the forward-flight
/// validation asks (`issues`: airborne time, distance, speed and sink rate within 25 % of the
/// trial, mean pitch within 5 deg, pitch oscillation within 30 %, flapping within 10 %).
pub const METRIC_TOLERANCES: [(&str, Tolerance); 8] = [
    ("airborne_s", Tolerance::Relative(0.25)),
    ("forward_distance_m", Tolerance::Relative(0.25)),
    ("mean_forward_speed_mps", Tolerance::Relative(0.25)),
    ("sink_rate_mps", Tolerance::Relative(0.25)),
    ("pitch_mean_deg", Tolerance::Absolute(5.0)),
    ("pitch_osc_rms_deg", Tolerance::Relative(0.30)),
    ("flap_frequency_early_hz", Tolerance::Relative(0.10)),
    ("flap_frequency_late_hz", Tolerance::Relative(0.10)),
];

/// The curves' tolerances: forward position and height against a quarter of the trial's
/// forward distance and height lost, the path pitch against 5 deg, each term the RMS over
/// the trial's frames until either flight ends.
pub const CURVE_RELATIVE: f64 = 0.25;
pub const CURVE_PITCH_DEG: f64 = 5.0;

/// A term the simulated flight cannot give (too short for the late flapping frequency, say)
/// counts as this many tolerances off, so that the optimiser is pushed back to flights that
/// have it.
pub const MISSING_TERM: f64 = 3.0;
/// And a candidate whose flight fails (diverges) scores every term at this.
pub const FAILED_TERM: f64 = 10.0;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tolerance {
    /// A share of the trial's value.
    Relative(f64),
    /// In the metric's unit.
    Absolute(f64),
}

impl Tolerance {
    fn of(self, trial: f64) -> f64 {
        match self {
            Tolerance::Relative(f) => f * trial.abs(),
            Tolerance::Absolute(a) => a,
        }
    }
}

/// One `--param KEY=LOW:HIGH`.
#[derive(Debug, Clone, Serialize)]
pub struct Param {
    pub key: String,
    pub low: f64,
    pub high: f64,
}

impl Param {
    pub fn parse(spec: &str) -> Result<Param, Error> {
        let axis = Axis::parse_flag("--param", spec)?;
        let bad = |why: &str| Error::Usage(format!("--param {spec}: {why}"));
        if axis.n.is_some() {
            return Err(bad(
                "expected KEY=LOW:HIGH, a range without a number of points",
            ));
        }
        if axis.start.partial_cmp(&axis.stop) != Some(std::cmp::Ordering::Less) {
            return Err(bad(
                "the range is empty or inverted: LOW must be below HIGH",
            ));
        }
        Ok(Param {
            key: axis.key,
            low: axis.start,
            high: axis.stop,
        })
    }

    fn axis(&self) -> Axis {
        Axis {
            key: self.key.clone(),
            start: self.low,
            stop: self.high,
            n: None,
        }
    }
}

/// One trial as the objective sees it.
#[derive(Clone)]
struct Target {
    name: String,
    /// The scene overrides that fly it: its configuration and its release.
    sets: Vec<String>,
    measured: Trajectory,
    metrics: FlightMetrics,
    pitch_deg: Vec<f64>,
    /// Its plots' colour: its configuration's where its name gives one.
    colour: usize,
    /// With `--hold-pitch`: its trial's pitch, which its flights are held to.
    hold: Option<PitchHold>,
}

/// A candidate's flight for one trial: its track and its metrics (with the pitch held, the
/// strokes' flapping frequencies: [`metrics::flight_metrics`], and their curve).
struct Flown {
    flight: Trajectory,
    metrics: FlightMetrics,
    beats: Option<Vec<(f64, f64)>>,
}

impl Target {
    fn read(file: &Path, opts: &FitOptions) -> Result<Target, Error> {
        let trial = Trial::read(file, opts.correction)?;
        let whole = trial.trajectory();
        let name = mocap::trial_name(file);
        // A trial named after a configuration flies it, unless the user fixed it.
        let mut sets = opts.sets.clone();
        let fixed = opts
            .sets
            .iter()
            .any(|s| s.trim_start().starts_with("abdomen.config"));
        let config = [
            AbdomenConfig::None,
            AbdomenConfig::Fixed,
            AbdomenConfig::Undulating,
        ]
        .into_iter()
        .find(|c| c.name() == name);
        let config = config.filter(|_| !fixed);
        if let Some(c) = config {
            sets.push(format!("abdomen.config=\"{}\"", c.name()));
        }
        let (release, sets) = validate::release(file, &whole, &sets, opts.scene_release)?;
        let (measured, hold) = validate::measured_from(&whole, &release, opts.hold_pitch);
        Ok(Target {
            name,
            sets,
            metrics: measured.metrics(),
            pitch_deg: path_pitch_deg(&measured),
            hold,
            measured,
            colour: config.map_or(0, plot::colour_of),
        })
    }
}

fn path_pitch_deg(t: &Trajectory) -> Vec<f64> {
    t.attitude().iter().map(|a| a[1].to_degrees()).collect()
}

/// One term of the objective: its trial, its name and its residual (the error in tolerances).
#[derive(Debug, Clone, Serialize)]
pub struct Term {
    pub trial: String,
    pub term: String,
    pub residual: f64,
}

/// One candidate's flights, scored.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// In the order the optimiser asked, then the curvature's.
    pub index: usize,
    /// Who asked for it: `swarm`, `nelder-mead` or `curvature`.
    pub phase: &'static str,
    pub params: Vec<f64>,
    pub objective: f64,
    pub terms: Vec<Term>,
    /// Why a flight failed, if one did.
    pub error: Option<String>,
}

/// The scene, the parameters and the trials: everything a candidate's score needs.
#[derive(Clone)]
struct Scorer<'a> {
    opts: &'a FitOptions,
    params: &'a [Param],
    /// The scene changes of each point of `--average`'s grid (one empty list without it).
    points: Vec<Vec<String>>,
}

impl Scorer<'_> {
    fn sets(&self, target: &Target, point: &[String], x: &[f64]) -> Vec<String> {
        let mut sets = target.sets.clone();
        sets.extend(point.iter().cloned());
        sets.extend(self.assignments(x));
        sets
    }

    /// The candidate `x` as `key=value` overrides, one per `--param`.
    fn assignments(&self, x: &[f64]) -> Vec<String> {
        let params = self.params.iter().zip(x);
        params
            .map(|(p, v)| format!("{}={}", p.key, toml_value(*v)))
            .collect()
    }

    /// The candidate `x` flown for each target at each point: its terms, and the first
    /// failure. Over several points each term is the root mean square of the points' residuals
    /// with the sign of their mean, so the objective is the mean of the points' objectives.
    fn score(&self, x: &[f64], targets: &[Target]) -> (Vec<Term>, Option<String>) {
        let mut terms = Vec::new();
        let mut error = None;
        for t in targets {
            let at_points: Vec<(Vec<Term>, Option<String>)> = self
                .points
                .par_iter()
                .map(|point| match self.fly(t, point, x) {
                    Ok(flown) => (self.terms(t, Some(&flown)), None),
                    Err(e) => (self.terms(t, None), Some(format!("{}: {e}", t.name))),
                })
                .collect();
            error = error.or_else(|| at_points.iter().find_map(|(_, e)| e.clone()));
            match at_points.as_slice() {
                [(only, _)] => terms.extend(only.iter().cloned()),
                all => terms.extend((0..all[0].0.len()).map(|k| {
                    let rs: Vec<f64> = all.iter().map(|(ts, _)| ts[k].residual).collect();
                    let n = rs.len() as f64;
                    let mean = rs.iter().sum::<f64>() / n;
                    let rms = (rs.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
                    Term {
                        residual: if mean < 0.0 { -rms } else { rms },
                        ..all[0].0[k].clone()
                    }
                })),
            }
        }
        (terms, error)
    }

    fn fly(&self, t: &Target, point: &[String], x: &[f64]) -> Result<Flown, Error> {
        let sets = self.sets(t, point, x);
        let mut model = cli::load_model(&self.opts.scene, &sets, self.opts.duration)?;
        model.flight.pitch_hold = t.hold.clone();
        let run = crate::sim::run(&model).map_err(|(_, e)| Error::sim(&model.name)(e))?;
        Ok(Flown {
            flight: Trajectory::of_samples(&run.samples),
            metrics: metrics::flight_metrics(&model, &run),
            beats: validate::held_beats(&model, &run),
        })
    }

    /// The residuals of one trial; `None`: its flight failed.
    fn terms(&self, t: &Target, sim: Option<&Flown>) -> Vec<Term> {
        let term = |name: &str, r: f64| Term {
            trial: t.name.clone(),
            term: name.to_string(),
            residual: r,
        };
        let scored = |name: &str| t.hold.is_none() || !HELD_PITCH_TERMS.contains(&name);
        let mut out = Vec::new();
        let objective = self.opts.objective;
        if objective != Objective::Curves {
            let sim_fields = sim.map(|s| s.metrics.fields());
            let trial_fields = t.metrics.fields();
            for (name, tol) in METRIC_TOLERANCES {
                let trial = value(&trial_fields, name);
                // A metric the trial does not give (a flight too short for its late flapping
                // frequency) is no term at all: the same for every candidate.
                if !trial.is_finite() || !scored(name) {
                    continue;
                }
                let r = match &sim_fields {
                    None => FAILED_TERM,
                    Some(fields) => {
                        let r = (value(fields, name) - trial) / tol.of(trial);
                        if r.is_finite() {
                            r
                        } else {
                            MISSING_TERM
                        }
                    }
                };
                out.push(term(name, r));
            }
        }
        if objective != Objective::Metrics {
            let m = &t.measured;
            let n = m.t.len();
            let distance = (m.pos[n - 1][0] - m.pos[0][0]).abs();
            let drop = (m.pos[0][2] - m.pos[n - 1][2]).abs();
            let curves = [
                ("curve_forward_m", CURVE_RELATIVE * distance),
                ("curve_height_m", CURVE_RELATIVE * drop),
                ("curve_pitch_deg", CURVE_PITCH_DEG),
            ];
            let rms = sim.map(|s| curve_rms(&s.flight, t));
            for (k, (name, tol)) in curves.into_iter().enumerate() {
                if !scored(name) {
                    continue;
                }
                let r = match rms {
                    None => FAILED_TERM,
                    Some(e) if e[k].is_finite() && tol > 0.0 => e[k] / tol,
                    Some(_) => MISSING_TERM,
                };
                out.push(term(name, r));
            }
        }
        out
    }
}

fn value(fields: &[(&'static str, f64)], name: &str) -> f64 {
    fields
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(f64::NAN, |(_, v)| *v)
}

/// RMS differences of forward position (from the start), height and path pitch (deg) between
/// the simulation and the trial, at the trial's frames until either flight ends.
fn curve_rms(sim: &Trajectory, t: &Target) -> [f64; 3] {
    let sim_pitch = path_pitch_deg(sim);
    let (Some(&sim_end), Some(&x0), Some(&s0)) =
        (sim.t.last(), t.measured.pos.first(), sim.pos.first())
    else {
        return [f64::NAN; 3];
    };
    let mut sums = [0.0; 3];
    let mut n = 0usize;
    for (i, &ti) in t.measured.t.iter().enumerate() {
        if ti > sim_end {
            break;
        }
        let Some((j, u)) = sim.bracket(ti) else {
            break;
        };
        let lerp = |p: f64, q: f64| p + u * (q - p);
        let fwd = lerp(sim.pos[j - 1][0], sim.pos[j][0]) - s0[0];
        let height = lerp(sim.pos[j - 1][2], sim.pos[j][2]);
        let pitch = lerp(sim_pitch[j - 1], sim_pitch[j]);
        let m = t.measured.pos[i];
        let d = [fwd - (m[0] - x0[0]), height - m[2], pitch - t.pitch_deg[i]];
        for k in 0..3 {
            sums[k] += d[k] * d[k];
        }
        n += 1;
    }
    if n == 0 {
        return [f64::NAN; 3];
    }
    sums.map(|s| (s / n as f64).sqrt())
}

fn objective(terms: &[Term]) -> f64 {
    terms.iter().map(|t| t.residual * t.residual).sum()
}

/// argmin's view of the fit: a cost on the box, evaluated in parallel on brb's pool and
/// logged in the order asked, until the log holds `budget` evaluations.
struct Problem<'a> {
    scorer: &'a Scorer<'a>,
    targets: &'a [Target],
    pool: &'a rayon::ThreadPool,
    log: &'a Mutex<Vec<Evaluation>>,
    phase: &'static str,
    budget: usize,
    bar: &'a indicatif::ProgressBar,
}

/// What a cost returns once the search's budget is spent: argmin then stops, and the log
/// already holds everything.
#[derive(Debug, thiserror::Error)]
#[error("the evaluation budget is spent")]
struct BudgetSpent;

impl Problem<'_> {
    fn clamp(&self, x: &[f64]) -> Vec<f64> {
        self.scorer
            .params
            .iter()
            .zip(x)
            .map(|(p, v)| v.clamp(p.low, p.high))
            .collect()
    }

    fn evaluate_all(&self, xs: Vec<Vec<f64>>) -> Result<Vec<f64>, BudgetSpent> {
        if self.log.lock().expect("the log is not poisoned").len() >= self.budget {
            return Err(BudgetSpent);
        }
        let scored: Vec<(Vec<f64>, Vec<Term>, Option<String>)> = self.pool.install(|| {
            xs.into_par_iter()
                .map(|x| {
                    let x = self.clamp(&x);
                    let (terms, error) = self.scorer.score(&x, self.targets);
                    (x, terms, error)
                })
                .collect()
        });
        let mut log = self.log.lock().expect("the log is not poisoned");
        let mut costs = Vec::with_capacity(scored.len());
        for (params, terms, error) in scored {
            let value = objective(&terms);
            costs.push(value);
            let index = log.len();
            log.push(Evaluation {
                index,
                phase: self.phase,
                params,
                objective: value,
                terms,
                error,
            });
        }
        let best = log
            .iter()
            .map(|e| e.objective)
            .fold(f64::INFINITY, f64::min);
        self.bar.set_position(log.len() as u64);
        self.bar.set_message(format!("best objective {best:.4}"));
        Ok(costs)
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.evaluate_all(vec![x.clone()])?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
    {
        Ok(self.evaluate_all(params.iter().map(|p| p.borrow().clone()).collect())?)
    }
}

/// An optimiser's run: stopped because it converged, its iterations ran out or the budget
/// was spent, or failed.
fn finished<T>(run: Result<T, argmin::core::Error>) -> Result<(), Error> {
    match run {
        Ok(_) => Ok(()),
        Err(e) if e.is::<BudgetSpent>() => Ok(()),
        Err(e) => Err(Error::Failed(format!("the optimiser stopped: {e}"))),
    }
}

/// A parameter's best value and its uncertainty.
#[derive(Debug, Clone, Serialize)]
pub struct Estimate {
    pub key: String,
    pub low: f64,
    pub high: f64,
    pub value: f64,
    /// One standard deviation from the objective's curvature at the best point (NaN where the
    /// curvature is not that of a minimum).
    pub sigma: f64,
}

/// A fit on some trials, scored on others.
#[derive(Debug, Clone, Serialize)]
pub struct Fold {
    pub fitted_on: Vec<String>,
    pub estimates: Vec<Estimate>,
    pub objective: f64,
    pub terms: Vec<Term>,
    /// The same terms at the best point on the trials not fitted.
    pub held_out: Vec<Term>,
    pub held_out_objective: f64,
    pub evaluations: usize,
    /// How the uncertainty was found.
    pub uncertainty: &'static str,
}

#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    pub scene: String,
    pub command: String,
    pub method: Method,
    pub objective: Objective,
    pub seed: u64,
    pub params: Vec<Param>,
    /// `--average`'s grids, as given: each objective is the mean over their points.
    pub average: Vec<String>,
    pub fit: Fold,
    /// With `--average`: the best point's objectives at each point of the grid, how much the
    /// unmeasured key moves the fit.
    pub at_points: Vec<PointScore>,
    /// With `--leave-one-out`: one fold per trial, fitted on the others.
    pub leave_one_out: Vec<Fold>,
    pub files: Vec<String>,
}

/// The fitted values scored at one point of `--average`'s grid alone.
#[derive(Debug, Clone, Serialize)]
pub struct PointScore {
    pub sets: Vec<String>,
    pub objective: f64,
    pub held_out_objective: f64,
}

/// The phases of a fit's evaluations, as `fit.csv` names them.
const SWARM: &str = "swarm";
const NELDER_MEAD: &str = "nelder-mead";
const CURVATURE: &str = "curvature";

/// The step of the curvature's central differences, as a share of each parameter's range.
const CURVATURE_STEP: f64 = 0.02;

/// Checks everything, fits, writes `DIR/fit.{toml,csv,json}` and the plots.
pub fn run(opts: &FitOptions, command: &str) -> Result<FitReport, Error> {
    if opts.mocap.is_empty() {
        return Err(Error::Usage(
            "give at least one trial: --mocap TRIAL.csv".into(),
        ));
    }
    if !(2..=super::sweep::MAX_RUNS).contains(&opts.max_evals) {
        return Err(Error::Usage(format!(
            "--max-evals {}: at least 2 and at most {}",
            opts.max_evals,
            super::sweep::MAX_RUNS
        )));
    }
    validate::check_hold(opts.hold_pitch, opts.scene_release)?;
    if opts.leave_one_out && opts.mocap.len() < 2 {
        return Err(Error::Usage(
            "--leave-one-out needs two trials or more".into(),
        ));
    }
    let params = opts
        .params
        .iter()
        .map(|p| Param::parse(p))
        .collect::<Result<Vec<_>, _>>()?;
    if params.is_empty() {
        return Err(Error::Usage(
            "nothing to fit: give --param KEY=LOW:HIGH".into(),
        ));
    }
    for (i, p) in params.iter().enumerate() {
        if params[..i].iter().any(|q| q.key == p.key) {
            return Err(Error::Usage(format!(
                "--param {}: the key is given twice",
                p.key
            )));
        }
    }
    let axes: Vec<Axis> = params.iter().map(Param::axis).collect();
    check_overrides(&axes, &opts.sets, opts.duration, "--param")?;
    cli::check_jobs(opts.jobs)?;
    let targets = opts
        .mocap
        .iter()
        .map(|f| Target::read(f, opts))
        .collect::<Result<Vec<_>, _>>()?;
    let holdout = opts
        .holdout
        .iter()
        .map(|f| Target::read(f, opts))
        .collect::<Result<Vec<_>, _>>()?;
    let scorer = Scorer {
        opts,
        params: &params,
        points: average_points(opts, &axes, targets.iter().chain(&holdout))?,
    };
    // Every trial's scene at both corners of the box and at every point averaged over: a bad
    // key or value exits before a run.
    for t in targets.iter().chain(&holdout) {
        for corner in [
            params.iter().map(|p| p.low).collect::<Vec<_>>(),
            params.iter().map(|p| p.high).collect(),
        ] {
            for point in &scorer.points {
                let sets = scorer.sets(t, point, &corner);
                // The generated values reach the scene as `--set`s: the error says which
                // corner of the --param box (and which averaged point) they came from.
                let model = cli::load_model(&opts.scene, &sets, opts.duration).map_err(|e| {
                    let mut at = point.clone();
                    at.extend(scorer.assignments(&corner));
                    Error::Usage(format!("fit at the box's corner ({}): {e}", at.join(", ")))
                })?;
                cli::check_flies(&opts.scene, &model, "fit")?;
            }
        }
    }
    let pool = cli::thread_pool(opts.jobs)?;
    let start = start_point(opts, &targets[0], &params)?;
    create_dir(&opts.out)?;
    let (fit, log) = fold(&scorer, &targets, &holdout, &start, &pool, opts)?;
    let best: Vec<f64> = fit.estimates.iter().map(|e| e.value).collect();
    let at_points = match scorer.points.len() {
        1 => Vec::new(),
        _ => scorer
            .points
            .iter()
            .map(|point| {
                let alone = Scorer {
                    points: vec![point.clone()],
                    ..scorer.clone()
                };
                let score = |trials: &[Target]| match trials {
                    [] => 0.0,
                    _ => objective(&pool.install(|| alone.score(&best, trials)).0),
                };
                PointScore {
                    sets: point.clone(),
                    objective: score(&targets),
                    held_out_objective: score(&holdout),
                }
            })
            .collect(),
    };
    // Each fold: fitted on all trials but one, scored on that one; its evaluations go to
    // fit-without-TRIAL.csv.
    let mut leave_one_out = Vec::new();
    let mut fold_logs = Vec::new();
    if opts.leave_one_out {
        for (i, t) in targets.iter().enumerate() {
            let kept: Vec<Target> = targets
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, k)| k.clone())
                .collect();
            let (f, l) = fold(&scorer, &kept, std::slice::from_ref(t), &start, &pool, opts)?;
            leave_one_out.push(f);
            fold_logs.push((t.name.clone(), l));
        }
    }
    let mut report = FitReport {
        scene: opts.scene.display().to_string(),
        command: command.to_string(),
        method: opts.method,
        objective: opts.objective,
        seed: opts.seed,
        params: params.clone(),
        average: opts.average.clone(),
        fit,
        at_points,
        leave_one_out,
        files: Vec::new(),
    };
    report.files = write_outputs(opts, &scorer, &targets, &holdout, &report, &log, &fold_logs)?;
    Ok(report)
}

/// `--average`'s grid as scene changes, one list per point (one empty list without it). Its
/// keys may be neither fitted (`params`), nor fixed by `--set` or `--duration`, nor set by a
/// trial's let-go or configuration.
fn average_points<'a>(
    opts: &FitOptions,
    params: &[Axis],
    targets: impl Iterator<Item = &'a Target>,
) -> Result<Vec<Vec<String>>, Error> {
    if opts.average.is_empty() {
        return Ok(vec![Vec::new()]);
    }
    let axes = opts
        .average
        .iter()
        .map(|a| Axis::parse_flag("--average", a))
        .collect::<Result<Vec<_>, _>>()?;
    check_overrides(&axes, &opts.sets, opts.duration, "--average")?;
    let from_trials = validate::keys_set_by_trials(opts.sets.len(), targets.map(|t| &t.sets));
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.key == a.key) {
            return Err(Error::Usage(format!(
                "--average {}: the key is given twice",
                a.key
            )));
        }
        if a.n.is_none() {
            return Err(Error::Usage(format!(
                "--average {}={}:{}: give the number of points, START:STOP:N",
                a.key, a.start, a.stop
            )));
        }
        if params.iter().any(|p| p.key == a.key) {
            return Err(Error::Usage(format!(
                "--average {}: the key is also fitted by --param",
                a.key
            )));
        }
        if from_trials.contains(&a.key) {
            return Err(Error::Usage(format!(
                "--average {}: each trial's let-go or configuration sets it; average another key (crank.start_deg, the beat's phase at the let-go), or give --scene-release to average over the release",
                a.key
            )));
        }
    }
    Ok(points(&axes, None, None)?
        .into_iter()
        .map(|values| {
            axes.iter()
                .zip(values)
                .map(|(a, v)| format!("{}={}", a.key, toml_value(v)))
                .collect()
        })
        .collect())
}

/// The scene's own values of the parameters, clamped into the box: Nelder-Mead's start.
fn start_point(opts: &FitOptions, target: &Target, params: &[Param]) -> Result<Vec<f64>, Error> {
    let loaded = crate::scene::load(&opts.scene, &target.sets)?;
    params
        .iter()
        .map(|p| {
            loaded
                .number(&p.key)
                .map(|v| v.clamp(p.low, p.high))
                .ok_or_else(|| {
                    Error::Usage(format!("--param {}: not a number in the scene", p.key))
                })
        })
        .collect()
}

/// One fit: the search, the curvature at its best point and the held-out scores.
fn fold(
    scorer: &Scorer,
    targets: &[Target],
    holdout: &[Target],
    start: &[f64],
    pool: &rayon::ThreadPool,
    opts: &FitOptions,
) -> Result<(Fold, Vec<Evaluation>), Error> {
    let params = scorer.params;
    let p = params.len();
    let log = Mutex::new(Vec::new());
    let bar = cli::progress_bar(opts.max_evals + 2 * p * p, opts.progress);
    let problem = |phase, budget| Problem {
        scorer,
        targets,
        pool,
        log: &log,
        phase,
        budget,
        bar: &bar,
    };
    let best = || {
        log.lock()
            .expect("the log is not poisoned")
            .iter()
            .min_by(|a, b| a.objective.total_cmp(&b.objective))
            .expect("the optimiser evaluated something")
            .clone()
    };
    match opts.method {
        Method::Swarm => swarm(problem(SWARM, opts.max_evals), opts)?,
        Method::NelderMead => nelder_mead(problem(NELDER_MEAD, opts.max_evals), start, 0.1)?,
        Method::SwarmNm => {
            swarm(problem(SWARM, opts.max_evals * 2 / 5), opts)?;
            let from = best().params;
            nelder_mead(problem(NELDER_MEAD, opts.max_evals), &from, 0.05)?;
        }
    }
    let best = best();
    // The curvature: central differences in the box's units, 2 % of each range a step.
    let h: Vec<f64> = params
        .iter()
        .map(|q| CURVATURE_STEP * (q.high - q.low))
        .collect();
    let mut points = Vec::new();
    let at = |d: &[(usize, f64)]| {
        let mut x = best.params.clone();
        for &(i, s) in d {
            x[i] += s * h[i];
        }
        x
    };
    for i in 0..p {
        points.push(at(&[(i, 1.0)]));
        points.push(at(&[(i, -1.0)]));
        for j in i + 1..p {
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                points.push(at(&[(i, si), (j, sj)]));
            }
        }
    }
    let inside = points.iter().all(|x| {
        x.iter()
            .zip(params)
            .all(|(v, q)| *v >= q.low && *v <= q.high)
    });
    let costs = problem(CURVATURE, usize::MAX)
        .evaluate_all(points)
        .expect("no budget on the curvature");
    let f0 = best.objective;
    let n_terms = best.terms.len();
    let (sigma, uncertainty) = if inside {
        let mut hess = vec![vec![0.0; p]; p];
        let mut k = 0;
        for i in 0..p {
            let (fp, fm) = (costs[k], costs[k + 1]);
            k += 2;
            hess[i][i] = (fp - 2.0 * f0 + fm) / (h[i] * h[i]);
            for j in i + 1..p {
                let (pp, pm, mp, mm) = (costs[k], costs[k + 1], costs[k + 2], costs[k + 3]);
                k += 4;
                hess[i][j] = (pp - pm - mp + mm) / (4.0 * h[i] * h[j]);
                hess[j][i] = hess[i][j];
            }
        }
        (
            curvature_sigma(&hess, f0, n_terms),
            "the objective's curvature at the best point (central differences, 2 % of each range): sigma_i = sqrt(2 s^2 (H^-1)_ii), s^2 = objective / (terms - parameters)",
        )
    } else {
        (
            vec![f64::NAN; p],
            "none: the best point lies within 2 % of a bound, where the curvature cannot be taken",
        )
    };
    let (held_out, _) = if holdout.is_empty() {
        (Vec::new(), None)
    } else {
        pool.install(|| scorer.score(&best.params, holdout))
    };
    bar.finish_and_clear();
    let log = log.into_inner().expect("the log is not poisoned");
    let fold = Fold {
        fitted_on: targets.iter().map(|t| t.name.clone()).collect(),
        estimates: params
            .iter()
            .zip(&best.params)
            .zip(&sigma)
            .map(|((q, v), s)| Estimate {
                key: q.key.clone(),
                low: q.low,
                high: q.high,
                value: *v,
                sigma: *s,
            })
            .collect(),
        objective: f0,
        terms: best.terms.clone(),
        held_out_objective: objective(&held_out),
        held_out,
        evaluations: log.len(),
        uncertainty,
    };
    Ok((fold, log))
}

/// argmin's particle swarm over the box, seeded: 4 p + 6 particles, as many generations as
/// the budget holds (each generation's flights in parallel).
fn swarm(problem: Problem, opts: &FitOptions) -> Result<(), Error> {
    let params = problem.scorer.params;
    let budget = problem.budget - problem.log.lock().expect("the log is not poisoned").len();
    let particles = (4 * params.len() + 6).min(budget);
    let bounds = (
        params.iter().map(|q| q.low).collect::<Vec<_>>(),
        params.iter().map(|q| q.high).collect::<Vec<_>>(),
    );
    let rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let solver = ParticleSwarm::new(bounds, particles).with_rng_generator(rng);
    let generations = (budget / particles).saturating_sub(1) as u64;
    finished(
        Executor::new(problem, solver)
            .configure(|s| s.max_iters(generations))
            .run(),
    )
}

/// argmin's Nelder-Mead from `start`, its first simplex `step` of each range up each axis
/// (down where that leaves the box), each candidate clamped into the box, at least the
/// first simplex's p + 1 flights whatever the budget left.
fn nelder_mead(mut problem: Problem, start: &[f64], step: f64) -> Result<(), Error> {
    // argmin's Nelder-Mead cannot stop inside its first simplex: it always gets those p + 1.
    let spent = problem.log.lock().expect("the log is not poisoned").len();
    problem.budget = problem.budget.max(spent + start.len() + 1);
    let mut simplex = vec![start.to_vec()];
    for (i, q) in problem.scorer.params.iter().enumerate() {
        let mut v = start.to_vec();
        let h = step * (q.high - q.low);
        v[i] = if v[i] + h <= q.high {
            v[i] + h
        } else {
            v[i] - h
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-6)
        .map_err(|e| Error::Failed(format!("the optimiser stopped: {e}")))?;
    finished(Executor::new(problem, solver).run())
}

/// For a sum of n squared residuals, Cov ~ s^2 (J^T J)^-1 with H ~ 2 J^T J and s^2 = f / (n -
/// p): sigma_i = sqrt(2 s^2 (H^-1)_ii). NaN for a Hessian that is not positive definite.
fn curvature_sigma(hess: &[Vec<f64>], f: f64, n: usize) -> Vec<f64> {
    let p = hess.len();
    let h = nalgebra::DMatrix::from_fn(p, p, |i, j| hess[i][j]);
    let dof = n.saturating_sub(p).max(1) as f64;
    match h.clone().cholesky() {
        Some(c) => {
            let inv = c.inverse();
            (0..p)
                .map(|i| (2.0 * f / dof * inv[(i, i)]).sqrt())
                .collect()
        }
        None => vec![f64::NAN; p],
    }
}

fn write_outputs(
    opts: &FitOptions,
    scorer: &Scorer,
    targets: &[Target],
    holdout: &[Target],
    report: &FitReport,
    log: &[Evaluation],
    fold_logs: &[(String, Vec<Evaluation>)],
) -> Result<Vec<String>, Error> {
    let dir = &opts.out;
    let mut files = Vec::new();
    let mut put = |name: &str, text: String| -> Result<(), Error> {
        let path = dir.join(name);
        write_atomic(&path, |f| f.write_all(text.as_bytes())).map_err(Error::file(&path))?;
        files.push(name.to_string());
        Ok(())
    };
    put("fit.toml", layer(report))?;
    put("fit.csv", evaluations_csv(&report.params, log))?;
    for (left, l) in fold_logs {
        put(
            &format!("fit-without-{left}.csv"),
            evaluations_csv(&report.params, l),
        )?;
    }
    put(
        "fit.json",
        serde_json::to_string_pretty(report).expect("the report serializes"),
    )?;
    // The objective's history (the search's evaluations, Nelder-Mead's shaded), and each
    // trial beside its fitted flight.
    let search: Vec<&Evaluation> = log.iter().filter(|e| e.phase != CURVATURE).collect();
    let log10 = |v: f64| v.max(1e-12).log10();
    let history = Series::new(
        "evaluation",
        search
            .iter()
            .map(|e| (e.index as f64, log10(e.objective)))
            .collect(),
    );
    let mut best = f64::INFINITY;
    let running = Series::new(
        "best so far",
        search
            .iter()
            .map(|e| {
                best = best.min(e.objective);
                (e.index as f64, log10(best))
            })
            .collect(),
    );
    let polish: Vec<f64> = search
        .iter()
        .filter(|e| e.phase == NELDER_MEAD)
        .map(|e| e.index as f64)
        .collect();
    let title = if !polish.is_empty() && polish.len() < search.len() {
        "objective: the swarm, then Nelder-Mead (shaded)"
    } else {
        "objective"
    };
    let mut chart = Chart::new(title, "evaluation", "log10 objective")
        .with(history)
        .with(running);
    if let (Some(&a), Some(&b)) = (polish.first(), polish.last()) {
        chart = chart.shade(vec![(a, b)]);
    }
    plot::write_panels(&dir.join("fit-history.png"), &[chart], 1, (1000, 600))?;
    files.extend(plot::figure_files("fit-history.png"));
    let best_x: Vec<f64> = report.fit.estimates.iter().map(|e| e.value).collect();
    for t in targets.iter().chain(holdout) {
        // One fitted flight per point averaged over, each named by its point.
        let flown: Vec<(String, Flown)> = scorer
            .points
            .iter()
            .filter_map(|point| {
                let f = scorer.fly(t, point, &best_x).ok()?;
                let name = if point.is_empty() {
                    "fitted simulation".to_string()
                } else {
                    format!("fitted, {}", point.join(", "))
                };
                Some((name, f))
            })
            .collect();
        if flown.is_empty() {
            continue;
        }
        // The first point in the trial's colour, the others in the palette's after the
        // three configurations'.
        let mut flights: Vec<Flight> = flown
            .iter()
            .enumerate()
            .map(|(i, (name, sim))| Flight {
                name,
                flight: &sim.flight,
                colour: if i == 0 {
                    t.colour
                } else {
                    (2 + i) % plot::PALETTE.len()
                },
                dashed: false,
                beats: sim.beats.as_deref(),
            })
            .collect();
        flights.push(Flight {
            name: "trial",
            flight: &t.measured,
            colour: t.colour,
            dashed: true,
            beats: None,
        });
        files.extend(plot::write_flight_plots(
            dir,
            &format!("fit-{}", t.name),
            &flights,
        )?);
    }
    Ok(files)
}

/// `fit.toml`: the fitted values as a scene layer that a flight scene can include, each
/// marked with what it was fitted to and the command that fitted it.
fn layer(report: &FitReport) -> String {
    let mut text = format!(
        "# Fitted by brb fit: {}\n# objective {} (--objective {}, --method {}, --seed {}); fit.json holds the terms and the uncertainties.\n",
        report.command,
        report.fit.objective,
        cli_name(report.objective),
        cli_name(report.method),
        report.seed
    );
    let mut sections: Vec<(String, Vec<&Estimate>)> = Vec::new();
    for e in &report.fit.estimates {
        let (section, _) = e.key.rsplit_once('.').unwrap_or(("", &e.key));
        match sections.iter_mut().find(|(s, _)| s == section) {
            Some((_, v)) => v.push(e),
            None => sections.push((section.to_string(), vec![e])),
        }
    }
    for (section, estimates) in sections {
        if !section.is_empty() {
            text.push_str(&format!("\n[{section}]\n"));
        }
        for e in estimates {
            let (_, key) = e.key.rsplit_once('.').unwrap_or(("", &e.key));
            text.push_str(&format!(
                "# fitted: {}, objective {:.6}, sigma {:.4} in [{}, {}], `{}`\n{key} = {}\n",
                report.fit.fitted_on.join(", "),
                report.fit.objective,
                e.sigma,
                e.low,
                e.high,
                report.command,
                toml_value(e.value)
            ));
        }
    }
    text
}

fn cli_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map_or_else(String::new, |p| p.get_name().to_string())
}

/// `fit.csv`: every evaluation, its parameters, objective and terms.
fn evaluations_csv(params: &[Param], log: &[Evaluation]) -> String {
    let names: Vec<String> = log
        .first()
        .map(|e| {
            e.terms
                .iter()
                .map(|t| format!("{}:{}", t.trial, t.term))
                .collect()
        })
        .unwrap_or_default();
    let mut text = String::from("evaluation,phase");
    for p in params {
        text.push_str(&format!(",{}", p.key));
    }
    text.push_str(",objective");
    for n in &names {
        text.push_str(&format!(",{n}"));
    }
    text.push_str(",error\n");
    for e in log {
        text.push_str(&format!("{},{}", e.index, e.phase));
        for v in &e.params {
            text.push_str(&format!(",{v:?}"));
        }
        text.push_str(&format!(",{:?}", e.objective));
        for t in &e.terms {
            text.push_str(&format!(",{:?}", t.residual));
        }
        let error = e.error.as_deref().unwrap_or("").replace(['"', '\n'], " ");
        text.push_str(&format!(",\"{error}\"\n"));
    }
    text
}

/// The fit as a table, for the terminal.
pub fn table(r: &FitReport) -> String {
    let mut text = format!(
        "fitted on {} ({} evaluations), objective {:.4}\n{:<34} {:>12} {:>12}   range\n",
        r.fit.fitted_on.join(", "),
        r.fit.evaluations,
        r.fit.objective,
        "parameter",
        "value",
        "sigma"
    );
    if !r.average.is_empty() {
        text.insert_str(
            0,
            &format!(
                "each objective the mean over --average {}\n",
                r.average.join(" --average ")
            ),
        );
    }
    for e in &r.fit.estimates {
        text.push_str(&format!(
            "{:<34} {:>12.6} {:>12.6}   [{}, {}]\n",
            e.key, e.value, e.sigma, e.low, e.high
        ));
    }
    let terms = |title: &str, terms: &[Term], total: f64, text: &mut String| {
        if terms.is_empty() {
            return;
        }
        text.push_str(&format!(
            "{title} (residual = error / tolerance), sum of squares {total:.4}:\n"
        ));
        for t in terms {
            text.push_str(&format!(
                "  {:<14} {:<26} {:+9.3}\n",
                t.trial, t.term, t.residual
            ));
        }
    };
    terms("fitted trials", &r.fit.terms, r.fit.objective, &mut text);
    if !r.at_points.is_empty() {
        text.push_str("the fitted values at each point alone: objective (held out)\n");
        for p in &r.at_points {
            text.push_str(&format!(
                "  {:<40} {:>10.4} ({:.4})\n",
                p.sets.join(", "),
                p.objective,
                p.held_out_objective
            ));
        }
    }
    terms(
        "held-out trials",
        &r.fit.held_out,
        r.fit.held_out_objective,
        &mut text,
    );
    for f in &r.leave_one_out {
        terms(
            &format!("left out of the fit on {}", f.fitted_on.join(", ")),
            &f.held_out,
            f.held_out_objective,
            &mut text,
        );
    }
    text
}
