//! `brb sweep`: one scene run over a grid (or random trials) of values of its keys, in
//! parallel, one row of metrics per run; `brb merge`: the shards of a sweep joined into one.
//!
//! The runs are numbered from 0. A grid is the Cartesian product of the `--vary` axes, the
//! first axis varying slowest; each axis is `N` values spaced evenly from `START` to `STOP`,
//! both included (`N = 1` is `START`). `--trials N --seed S` draws N points instead, each
//! value uniform in `[START, STOP)`, from ChaCha8 seeded with S, trial after trial and axis
//! after axis in run order, so a run's values do not depend on the shard or the jobs.
//!
//! `--shard K/N` runs the runs whose index is K-1 modulo N (round-robin, so that a region of
//! the grid that runs slowly is split among the shards). Every point of the whole sweep is
//! compiled and validated by every shard before any runs: a bad value is exit 2 everywhere.
//!
//! `sweep.csv` holds no wall-clock numbers, so it is the same bytes for any `--jobs` and for
//! its merged shards; the times go to `sweep.timing.csv`. A run that fails (diverges, or
//! cannot be assembled) gets its status and error, and empty metrics, without stopping the
//! others.

use super::error::{create_dir, Error};
use super::runner as cli;
use crate::analysis::metrics::{self, Metrics};
use crate::model::Model;
use crate::output::write_atomic;
use crate::sim;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The columns before the varied values: the run's index and the sweep's size (so that
/// `brb merge` can tell a missing shard).
const INDEX_COLUMNS: [&str; 2] = ["run", "runs_total"];
/// Metrics fields that are not in `sweep.csv`: the wall clock would make it differ from run to
/// run, and the baseline's lift needs a second run per point.
const LEFT_OUT: [&str; 3] = ["wall_s", "real_time_factor", "lift_gain_pct"];

/// One `--vary KEY=START:STOP[:N]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// A dotted scene path, as `--set` takes it.
    pub key: String,
    pub start: f64,
    pub stop: f64,
    /// Grid points along the axis (`None` with `--trials`).
    pub n: Option<usize>,
}

impl Axis {
    pub fn parse(spec: &str) -> Result<Axis, Error> {
        Axis::parse_flag("--vary", spec)
    }

    /// [`Axis::parse`] for the option `flag` (named in its errors).
    pub fn parse_flag(flag: &str, spec: &str) -> Result<Axis, Error> {
        let bad = |why: &str| Error::Usage(format!("{flag} {spec}: {why}"));
        let (key, range) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=START:STOP:N"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("no key before `=`"));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(bad("expected START:STOP:N (or START:STOP with --trials)"));
        }
        let number = |what: &str, s: &str| match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(&format!("{what} `{s}` is not a finite number"))),
        };
        let n = match parts.get(2) {
            None => None,
            Some(s) => match s.parse::<usize>() {
                Ok(n) if n >= 1 => Some(n),
                _ => {
                    return Err(bad(&format!(
                        "N `{s}` is not a whole number of points >= 1"
                    )))
                }
            },
        };
        Ok(Axis {
            key: key.to_string(),
            start: number("START", parts[0])?,
            stop: number("STOP", parts[1])?,
            n,
        })
    }

    /// The `i`-th of the grid's evenly spaced values.
    fn grid_value(&self, i: usize, n: usize) -> f64 {
        if n == 1 {
            self.start
        } else if i + 1 == n {
            self.stop
        } else {
            self.start + (self.stop - self.start) * i as f64 / (n - 1) as f64
        }
    }
}

/// `--shard K/N`: the K-th (from 1) of N parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    pub fn parse(spec: &str) -> Result<Shard, Error> {
        let bad = |why: &str| Error::Usage(format!("--shard {spec}: {why}"));
        let (k, n) = spec
            .split_once('/')
            .ok_or_else(|| bad("expected K/N, e.g. 2/8"))?;
        let (Ok(k), Ok(n)) = (k.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
            return Err(bad("K and N must be whole numbers"));
        };
        if n == 0 || k == 0 || k > n {
            return Err(bad("K must be in 1..=N"));
        }
        Ok(Shard { k, n })
    }

    /// Round-robin: run `i` belongs to shard `i mod N + 1`.
    pub fn owns(&self, run: usize) -> bool {
        run % self.n == self.k - 1
    }
}

/// What to sweep and where to write it.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub scene: PathBuf,
    pub axes: Vec<Axis>,
    /// Random trials instead of the grid.
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    pub jobs: Option<usize>,
    pub shard: Option<Shard>,
    pub out: PathBuf,
    pub duration: Option<f64>,
    /// `--set` overrides of every run (the varied keys come after).
    pub sets: Vec<String>,
    /// Show a progress bar (drawn only on a terminal).
    pub progress: bool,
    /// Run only the runs that the folder's journal of this sweep lacks.
    pub resume: bool,
}

/// The most runs one sweep (or ensemble, or fit's average) plans: a million flights are weeks
/// of a core; past it the plan's own memory is the first thing to fail.
pub const MAX_RUNS: usize = 1_000_000;

/// The points of the sweep, in run order: one value per axis.
pub fn points(
    axes: &[Axis],
    trials: Option<usize>,
    seed: Option<u64>,
) -> Result<Vec<Vec<f64>>, Error> {
    if axes.is_empty() {
        return Err(Error::Usage(
            "nothing to vary: give at least one --vary KEY=START:STOP:N".into(),
        ));
    }
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.key == a.key) {
            return Err(Error::Usage(format!(
                "--vary {}: the key is varied twice",
                a.key
            )));
        }
    }
    let Some(trials) = trials else {
        if seed.is_some() {
            return Err(Error::Usage("--seed is for --trials".into()));
        }
        let sizes = axes
            .iter()
            .map(|a| {
                a.n.ok_or_else(|| {
                    Error::Usage(format!(
                        "--vary {}={}:{}: the grid needs a number of points, START:STOP:N",
                        a.key, a.start, a.stop
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let total = sizes
            .iter()
            .try_fold(1usize, |acc, n| acc.checked_mul(*n))
            .filter(|&t| t <= MAX_RUNS);
        let total = total.ok_or_else(|| {
            let shape: Vec<String> = sizes.iter().map(usize::to_string).collect();
            Error::Usage(format!(
                "the grid of {} points is more than the {MAX_RUNS} runs a sweep plans: use fewer points, or --trials",
                shape.join(" x ")
            ))
        })?;
        return Ok((0..total)
            .map(|mut run| {
                // Mixed-radix digits of the run index, the last axis fastest.
                let mut values = vec![0.0; axes.len()];
                for (j, a) in axes.iter().enumerate().rev() {
                    values[j] = a.grid_value(run % sizes[j], sizes[j]);
                    run /= sizes[j];
                }
                values
            })
            .collect());
    };
    if trials == 0 {
        return Err(Error::Usage("--trials 0: at least one trial".into()));
    }
    if trials > MAX_RUNS {
        return Err(Error::Usage(format!(
            "--trials {trials}: more than the {MAX_RUNS} runs a sweep plans"
        )));
    }
    if let Some(a) = axes.iter().find(|a| a.n.is_some()) {
        return Err(Error::Usage(format!(
            "--vary {}: with --trials the values are drawn, not counted: write {}=START:STOP",
            a.key, a.key
        )));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed.unwrap_or(0));
    Ok((0..trials)
        .map(|_| {
            axes.iter()
                .map(|a| {
                    // The top 53 bits: a uniform double in [0, 1).
                    let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    a.start + u * (a.stop - a.start)
                })
                .collect()
        })
        .collect())
}

/// A value as a TOML literal for `--set`: whole numbers as integers (so that integer keys take
/// them; float keys take integers too), others as the shortest text that reads back exactly.
pub fn toml_value(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

/// The files a sweep wrote.
#[derive(Debug, Clone)]
pub struct SweepReport {
    pub csv: PathBuf,
    pub timing: PathBuf,
    /// Runs in this shard (all of them without `--shard`) and how many failed.
    pub runs: usize,
    pub failed: usize,
    /// Of them, how many a resumed sweep took from its journal instead of running.
    pub resumed: usize,
}

/// One finished run: its metrics or why it failed, and its wall-clock cost.
pub(crate) struct Outcome {
    run: usize,
    pub(crate) metrics: Result<Metrics, String>,
    steps: usize,
    sim_time_s: f64,
    /// [`sim::Run::simulated_s`]: the throw before the let-go too.
    simulated_s: f64,
    wall_s: f64,
}

/// Runs the sweep and writes `DIR/sweep.csv` (`DIR/sweep.K-of-N.csv` for a shard) and its
/// timing file.
pub fn run(opts: &SweepOptions) -> Result<SweepReport, Error> {
    let points = points(&opts.axes, opts.trials, opts.seed)?;
    check_overrides(&opts.axes, &opts.sets, opts.duration, "--vary")?;
    cli::check_jobs(opts.jobs)?;
    let pool = cli::thread_pool(opts.jobs)?;
    let total = points.len();
    let load = |i: usize| {
        let mut sets = opts.sets.clone();
        sets.extend(assignments(&opts.axes, &points[i]));
        cli::load_model(&opts.scene, &sets, opts.duration).map_err(|e| {
            Error::Usage(format!(
                "sweep run {i} ({}): {e}",
                assignments(&opts.axes, &points[i]).join(", ")
            ))
        })
    };
    // Every point is compiled before anything runs, so a bad value writes nothing; the
    // first bad one in run order is reported whatever the threads do. The models are compiled
    // again to run (a millisecond against seconds), so that a large sweep does not hold them
    // all at once.
    let checked: Vec<Result<bool, Error>> = pool.install(|| {
        (0..total)
            .into_par_iter()
            .map(|i| load(i).map(|m| !m.fuselage.clamped))
            .collect()
    });
    let flies = checked.into_iter().collect::<Result<Vec<_>, _>>()?;
    // Whether the scene flies decides the columns; --vary cannot set it (it is not a number).
    let free = flies[0];
    let mine: Vec<usize> = (0..total)
        .filter(|&i| opts.shard.is_none_or(|s| s.owns(i)))
        .collect();

    create_dir(&opts.out)?;
    let stem = match opts.shard {
        Some(s) => format!("sweep.{}-of-{}", s.k, s.n),
        None => "sweep".into(),
    };
    let csv = opts.out.join(format!("{stem}.csv"));
    let timing = opts.out.join(format!("{stem}.timing.csv"));
    let columns = metric_columns(free);
    let mut header: Vec<String> = INDEX_COLUMNS.iter().map(|s| s.to_string()).collect();
    header.extend(opts.axes.iter().map(|a| a.key.clone()));
    header.extend(["status".to_string(), "error".to_string()]);
    header.extend(columns.iter().cloned());
    let row = |o: &Outcome| {
        let mut row = vec![o.run.to_string(), total.to_string()];
        row.extend(points[o.run].iter().map(|v| v.to_string()));
        match &o.metrics {
            Ok(m) => {
                row.extend(["ok".to_string(), String::new()]);
                row.extend(metric_cells(m, &columns));
            }
            Err(e) => {
                row.extend(["failed".to_string(), e.clone()]);
                row.extend(columns.iter().map(|_| String::new()));
            }
        }
        Finished {
            run: o.run,
            failed: o.metrics.is_err(),
            row,
            timing: vec![
                o.run.to_string(),
                o.steps.to_string(),
                o.sim_time_s.to_string(),
                o.wall_s.to_string(),
                (o.simulated_s / o.wall_s.max(1e-12)).to_string(),
            ],
        }
    };

    // Each finished run's row goes to the journal as it completes; a resumed sweep runs only
    // what the journal lacks.
    // The scene's content as well as its path: a scene or an include edited between the kill
    // and the resume would mix two models' rows in one table. Its compiled first point stands
    // for it (the varied values are in the identity themselves).
    let scene = {
        use sha2::Digest;
        let digest = sha2::Sha256::digest(format!("{:?}", load(0)?).as_bytes());
        digest
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    let identity = format!(
        "{:?}",
        (
            &opts.scene,
            scene,
            &opts.axes,
            opts.trials,
            opts.seed,
            &opts.sets,
            opts.duration,
            opts.shard,
            &header
        )
    );
    let journal = Journal::open(
        &opts.out.join(format!("{stem}.journal")),
        &identity,
        opts.resume,
    )?;
    let resumed = journal.done.len();
    let todo: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| !journal.done.contains_key(i))
        .collect();
    let bar = cli::progress_bar(todo.len(), opts.progress);
    let ran: Vec<Finished> = pool.install(|| {
        todo.par_iter()
            .map(|&i| {
                let o = load(i).map_or_else(|e| failed(i, e), |m| run_one(i, &m));
                let f = row(&o);
                journal.record(&f)?;
                bar.inc(1);
                Ok(f)
            })
            .collect::<Result<Vec<_>, Error>>()
    })?;
    bar.finish_and_clear();
    let mut finished: BTreeMap<usize, Finished> = journal.done;
    finished.extend(ran.into_iter().map(|f| (f.run, f)));

    write_table(&csv, &header, finished.values().map(|f| f.row.clone()))?;
    let timing_header =
        ["run", "steps", "sim_time_s", "wall_s", "real_time_factor"].map(String::from);
    write_table(
        &timing,
        &timing_header,
        finished.values().map(|f| f.timing.clone()),
    )?;
    // The tables hold everything the journal did.
    let _ = std::fs::remove_file(&journal.path);
    Ok(SweepReport {
        csv,
        timing,
        runs: finished.len(),
        failed: finished.values().filter(|f| f.failed).count(),
        resumed,
    })
}

/// One finished run as the tables hold it: its `sweep.csv` row and its timing row.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Finished {
    run: usize,
    failed: bool,
    row: Vec<String>,
    timing: Vec<String>,
}

/// The journal beside a sweep's CSV: a first line naming the sweep, then one line of JSON per
/// finished run, each written whole and flushed as the run completes, so that a sweep killed
/// at any instant (a cluster's time limit, a pre-empted node, Ctrl-C) keeps every run that
/// finished. A torn last line (a kill in mid-write) is dropped on resume.
struct Journal {
    path: PathBuf,
    file: std::sync::Mutex<std::fs::File>,
    done: BTreeMap<usize, Finished>,
}

impl Journal {
    /// A fresh journal for the sweep `identity`; with `resume`, the runs an earlier journal
    /// of the same sweep holds, refused if it belongs to another sweep.
    fn open(path: &Path, identity: &str, resume: bool) -> Result<Journal, Error> {
        let mut done = BTreeMap::new();
        let mut kept = String::new();
        if resume {
            if let Ok(text) = std::fs::read_to_string(path) {
                let mut lines = text.split_inclusive('\n');
                let head = lines.next().unwrap_or("");
                let named: Option<String> = serde_json::from_str(head.trim_end()).ok();
                if named.as_deref() != Some(identity) {
                    return Err(Error::Usage(format!(
                        "{}: the journal belongs to another sweep (other scene or scene content, values, overrides or shard): resume that sweep, or drop --resume to start this one afresh",
                        path.display()
                    )));
                }
                kept.push_str(head);
                for line in lines.filter(|l| l.ends_with('\n')) {
                    match serde_json::from_str::<Finished>(line.trim_end()) {
                        Ok(f) => {
                            kept.push_str(line);
                            done.insert(f.run, f);
                        }
                        Err(_) => break,
                    }
                }
            }
        }
        if kept.is_empty() {
            kept = serde_json::to_string(identity).expect("a string serializes") + "\n";
        }
        // Rewritten whole: what an earlier kill tore is gone before anything is added.
        write_atomic(path, |f| f.write_all(kept.as_bytes())).map_err(Error::file(path))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(Error::file(path))?;
        Ok(Journal {
            path: path.to_path_buf(),
            file: std::sync::Mutex::new(file),
            done,
        })
    }

    /// Appends a finished run in one write.
    fn record(&self, f: &Finished) -> Result<(), Error> {
        use std::io::Write;
        let line = serde_json::to_string(f).expect("a run serializes") + "\n";
        let mut file = self.file.lock().expect("no writer panicked");
        file.write_all(line.as_bytes())
            .and_then(|()| file.flush())
            .map_err(Error::file(&self.path))
    }
}

/// `KEY=VALUE` overrides of one point.
pub(crate) fn assignments(axes: &[Axis], values: &[f64]) -> Vec<String> {
    axes.iter()
        .zip(values)
        .map(|(a, v)| format!("{}={}", a.key, toml_value(*v)))
        .collect()
}

/// A varied key must not also be fixed by `--set` or `--duration`: one of the two would be
/// silently ignored.
pub(crate) fn check_overrides(
    axes: &[Axis],
    sets: &[String],
    duration: Option<f64>,
    flag: &str,
) -> Result<(), Error> {
    let mut fixed: Vec<(&str, &str)> = sets
        .iter()
        .filter_map(|s| s.split_once('=').map(|(k, _)| (k.trim(), "--set")))
        .collect();
    if duration.is_some() {
        fixed.push(("sim.duration_s", "--duration"));
    }
    for a in axes {
        if let Some((_, by)) = fixed.iter().find(|(k, _)| *k == a.key) {
            return Err(Error::Usage(format!(
                "{flag} {}: the key is also given by {by}",
                a.key
            )));
        }
    }
    Ok(())
}

/// A run whose scene no longer loads (it did when checked: a file changed meanwhile).
fn failed(run: usize, e: Error) -> Outcome {
    Outcome {
        run,
        metrics: Err(e.to_string()),
        steps: 0,
        sim_time_s: 0.0,
        simulated_s: 0.0,
        wall_s: 0.0,
    }
}

pub(crate) fn run_one(run: usize, model: &Model) -> Outcome {
    let t0 = Instant::now();
    let result = sim::run(model);
    let wall_s = t0.elapsed().as_secs_f64();
    let (steps, sim_time_s, simulated_s) = match &result {
        Ok(r) | Err((r, _)) => (
            r.steps,
            r.samples.last().map_or(0.0, |s| s.t),
            r.simulated_s(),
        ),
    };
    Outcome {
        run,
        metrics: result
            .map(|r| metrics::bench(model, &r, model.metrics_window(), wall_s))
            .map_err(|(_, e)| e.to_string()),
        steps,
        sim_time_s,
        simulated_s,
        wall_s,
    }
}

/// The metrics columns, in `Metrics`'s order: its fields, the flight's for a free flight.
fn metric_columns(free: bool) -> Vec<String> {
    let template = Metrics {
        flight: free.then(Default::default),
        flight_end: free.then(String::new),
        ..Default::default()
    };
    match serde_json::to_value(&template).expect("metrics serialize") {
        serde_json::Value::Object(map) => map
            .keys()
            .filter(|k| !LEFT_OUT.contains(&k.as_str()))
            .cloned()
            .collect(),
        _ => unreachable!("Metrics is a struct"),
    }
}

/// One run's metrics as CSV cells; what is absent or not finite is left empty.
fn metric_cells(m: &Metrics, columns: &[String]) -> Vec<String> {
    let value = serde_json::to_value(m).expect("metrics serialize");
    columns
        .iter()
        .map(|c| match value.get(c) {
            Some(serde_json::Value::Number(n)) => match n.as_u64() {
                Some(u) => u.to_string(),
                None => n.as_f64().map(|v| v.to_string()).unwrap_or_default(),
            },
            Some(serde_json::Value::String(s)) => s.clone(),
            Some(serde_json::Value::Bool(b)) => b.to_string(),
            _ => String::new(),
        })
        .collect()
}

/// Writes a CSV atomically.
pub(crate) fn write_table(
    path: &Path,
    header: &[String],
    rows: impl Iterator<Item = Vec<String>>,
) -> Result<(), Error> {
    write_atomic(path, |f| {
        let mut w = csv::Writer::from_writer(f);
        w.write_record(header)?;
        for row in rows {
            w.write_record(&row)?;
        }
        w.flush()
    })
    .map_err(Error::file(path))
}

/// Joins shards of a sweep into `out`, ordered by run index: the same columns in every input,
/// every run of the sweep exactly once. Returns the number of runs.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<usize, Error> {
    let usage = Error::Usage;
    // The merge is written whole once all shards are read, so an output that is a shard
    // would replace that shard: a slip of the command line, refused.
    let same = |a: &Path, b: &Path| {
        a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(a), Ok(b)) if a == b)
    };
    if let Some(p) = inputs.iter().find(|p| same(p, out)) {
        return Err(usage(format!(
            "--out {}: is one of the shards being merged",
            p.display()
        )));
    }
    let mut header: Option<(PathBuf, csv::StringRecord)> = None;
    let mut rows: BTreeMap<usize, (PathBuf, csv::StringRecord)> = BTreeMap::new();
    let mut total: Option<usize> = None;
    for path in inputs {
        let name = path.display();
        let mut reader =
            csv::Reader::from_path(path).map_err(|e| usage(format!("{name}: cannot read: {e}")))?;
        let head = reader
            .headers()
            .map_err(|e| usage(format!("{name}: {e}")))?
            .clone();
        if head.len() < 2 || head.iter().take(2).ne(INDEX_COLUMNS) {
            return Err(usage(format!(
                "{name}: not a sweep CSV: its first columns are not `run,runs_total`"
            )));
        }
        match &header {
            None => header = Some((path.clone(), head)),
            Some((first, h)) if *h != head => {
                let at = h.iter().zip(head.iter()).position(|(a, b)| a != b);
                let why = match at {
                    Some(i) => format!("column {} is `{}`, not `{}`", i + 1, &head[i], &h[i]),
                    None => format!("{} columns, not {}", head.len(), h.len()),
                };
                return Err(usage(format!(
                    "{name}: its columns differ from {}'s: {why}",
                    first.display()
                )));
            }
            Some(_) => {}
        }
        for record in reader.records() {
            let record = record.map_err(|e| usage(format!("{name}: {e}")))?;
            let line = record.position().map_or(0, |p| p.line());
            let index = |col: usize| {
                record[col].parse::<usize>().map_err(|_| {
                    usage(format!(
                        "{name}:{line}: `{}` is not a run index",
                        &record[col]
                    ))
                })
            };
            let (run, of) = (index(0)?, index(1)?);
            if run >= of {
                return Err(usage(format!(
                    "{name}:{line}: run {run} of a sweep of {of} runs"
                )));
            }
            if *total.get_or_insert(of) != of {
                return Err(usage(format!(
                    "{name}:{line}: from a sweep of {of} runs, the others are of {}",
                    total.unwrap_or(0)
                )));
            }
            if let Some((other, _)) = rows.get(&run) {
                return Err(usage(format!(
                    "{name}:{line}: run {run} is also in {}",
                    other.display()
                )));
            }
            rows.insert(run, (path.clone(), record));
        }
    }
    let Some((_, header)) = header else {
        return Err(usage("merge: no input files".into()));
    };
    let total = total.unwrap_or(0);
    let missing: Vec<String> = (0..total)
        .filter(|i| !rows.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() || rows.len() != total {
        let shown = missing
            .iter()
            .take(10)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        let more = if missing.len() > 10 { ", ..." } else { "" };
        return Err(usage(format!(
            "merge: {} of the sweep's {total} runs are missing (runs {shown}{more}): is a shard left out?",
            missing.len()
        )));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        create_dir(dir)?;
    }
    write_atomic(out, |f| {
        let mut w = csv::Writer::from_writer(f);
        w.write_record(&header)?;
        for (_, record) in rows.values() {
            w.write_record(record)?;
        }
        w.flush()
    })
    .map_err(Error::file(out))?;
    Ok(total)
}
