//! The release ensemble of `brb compare --vary`: every scene flown again from each point of one
//! grid (or random draw, as `brb sweep` makes them) of release conditions, so that a design
//! comparison does not rest on one release. A flight that pitches up and tumbles turns a small
//! change of release into a large change of airborne time; the paper flew each robot three
//! times and the trials' let-go states differ (docs/validation.md, "Comparing scenes").
//!
//! Reported per metric: each scene's mean and standard deviation over its runs, and for each
//! pair of scenes, paired on the same release, how often the later scene's value is higher
//! than the earlier's, with the two-sided sign test's p-value (ties left out): the chance of a
//! split at least that uneven if neither scene tended higher.

use super::error::Error;
use super::runner as cli;
use super::sweep::{self, Axis};
use super::validate::{release_sets, release_values, RELEASE_KEYS};
use crate::analysis::flight::LetGo;
use crate::analysis::Metrics;
use crate::model::Model;
use crate::output::table::{self, Row};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Rows of the comparison that say nothing about a design: the run's length (the airborne
/// time again, in flight) and its step count.
const LEFT_OUT: [&str; 2] = ["sim_time_s", "steps"];

/// `--vary` axes (and `--trials`, `--seed`) of the ensemble, and the measured releases of
/// `--releases`.
#[derive(Debug, Clone, Default)]
pub struct EnsembleOptions {
    pub axes: Vec<Axis>,
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    /// Every scene flies from each of these let-go states, at each point of the grid if there
    /// is one.
    pub releases: Vec<MeasuredRelease>,
    /// Show a progress bar (drawn only on a terminal).
    pub progress: bool,
}

/// A motion-capture trial's let-go state, as a release to fly a scene from.
#[derive(Debug, Clone)]
pub struct MeasuredRelease {
    /// The trial's file stem.
    pub name: String,
    pub let_go: LetGo,
}

/// One release of the ensemble: a measured let-go (by index), and the grid's values.
#[derive(Debug, Clone)]
struct Point {
    release: Option<usize>,
    values: Vec<f64>,
}

/// One metric's spread over the ensemble, per scene.
#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    pub metric: String,
    pub mean: Vec<f64>,
    /// Sample standard deviation (n - 1).
    pub sd: Vec<f64>,
}

/// One metric of two scenes, paired on each release where both have a value.
#[derive(Debug, Clone, Serialize)]
pub struct Paired {
    pub metric: String,
    pub scene: String,
    pub against: String,
    /// Releases where `scene`'s value exceeds `against`'s, the other way, and equal.
    pub wins: usize,
    pub losses: usize,
    pub ties: usize,
    /// Two-sided sign test over wins + losses.
    pub sign_test_p: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Ensemble {
    /// The scenes flown, in the order of every per-scene list below.
    pub scenes: Vec<String>,
    /// `KEY=START:STOP[:N]` of each axis.
    pub axes: Vec<String>,
    /// The trials whose let-go states the scenes were released from (`--releases`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub releases: Vec<String>,
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    pub points: usize,
    /// Per scene, runs that failed (diverged): they count in no statistic.
    pub failed: Vec<usize>,
    pub spreads: Vec<Spread>,
    pub pairs: Vec<Paired>,
}

/// The runs, one per scene and point, all checked before anything runs.
pub struct Plan {
    opts: EnsembleOptions,
    points: Vec<Point>,
    scenes: Vec<PathBuf>,
    /// Each scene's changes, before the point's.
    sets: Vec<Vec<String>>,
    duration: Option<f64>,
}

impl Plan {
    /// Compiles every scene at every point; a bad value is an error before anything runs.
    /// The models are compiled again to run (a millisecond against seconds), so that a large
    /// ensemble does not hold them all at once, as `brb sweep` does.
    pub fn new(
        opts: &EnsembleOptions,
        scenes: &[PathBuf],
        sets: &[Vec<String>],
        duration: Option<f64>,
    ) -> Result<Plan, Error> {
        let grid = if opts.axes.is_empty() && opts.trials.is_none() && !opts.releases.is_empty() {
            vec![Vec::new()]
        } else {
            sweep::points(&opts.axes, opts.trials, opts.seed)?
        };
        let releases: Vec<Option<usize>> = match opts.releases.len() {
            0 => vec![None],
            n => (0..n).map(Some).collect(),
        };
        if releases.len().saturating_mul(grid.len()) > sweep::MAX_RUNS {
            return Err(Error::Usage(format!(
                "{} releases at each of {} points are more than the {} runs a sweep plans",
                releases.len(),
                grid.len(),
                sweep::MAX_RUNS
            )));
        }
        let points = releases
            .iter()
            .flat_map(|r| grid.iter().map(|v| (*r, v.clone())))
            .map(|(release, values)| Point { release, values })
            .collect();
        for own in sets {
            sweep::check_overrides(&opts.axes, own, duration, "--vary")?;
        }
        let plan = Plan {
            opts: opts.clone(),
            points,
            scenes: scenes.to_vec(),
            sets: sets.to_vec(),
            duration,
        };
        for s in 0..scenes.len() {
            for i in 0..plan.points.len() {
                plan.model(s, i)?;
            }
        }
        Ok(plan)
    }

    /// Point `i`'s scene changes: the measured release's, then the grid's.
    fn assignments(&self, i: usize) -> Vec<String> {
        let p = &self.points[i];
        let mut sets = p
            .release
            .map_or_else(Vec::new, |r| release_sets(&self.opts.releases[r].let_go));
        sets.extend(sweep::assignments(&self.opts.axes, &p.values));
        sets
    }

    /// Scene `s` at point `i`.
    fn model(&self, s: usize, i: usize) -> Result<Model, Error> {
        let mut all = self.sets[s].clone();
        all.extend(self.assignments(i));
        cli::load_model(&self.scenes[s], &all, self.duration).map_err(|e| {
            let release = self.points[i].release.map(|r| &self.opts.releases[r].name);
            let from = release.map_or_else(String::new, |r| format!("the let-go of {r}: "));
            Error::Usage(format!(
                "ensemble run {i} ({from}{}): {e}",
                self.assignments(i).join(", ")
            ))
        })
    }

    /// Runs every model in `pool`, writes `DIR/ensemble.csv` (one row per scene and run) and
    /// reduces the runs.
    pub fn run(
        &self,
        pool: &rayon::ThreadPool,
        scenes: &[String],
        out: &Path,
    ) -> Result<Ensemble, Error> {
        let all: Vec<(usize, usize)> = (0..self.scenes.len())
            .flat_map(|s| (0..self.points.len()).map(move |i| (s, i)))
            .collect();
        let bar = cli::progress_bar(all.len(), self.opts.progress);
        let outcomes: Vec<Result<Metrics, String>> = pool.install(|| {
            all.par_iter()
                .map(|&(s, i)| {
                    let m = self
                        .model(s, i)
                        .map_err(|e| e.to_string())
                        .and_then(|m| sweep::run_one(i, &m).metrics);
                    bar.inc(1);
                    m
                })
                .collect()
        });
        bar.finish_and_clear();
        // outcomes[s * points + i]: scene s at point i.
        let n = self.points.len();
        let per_point: Vec<Vec<Row>> = (0..n)
            .map(|i| {
                let metrics: Vec<Option<&Metrics>> = (0..scenes.len())
                    .map(|s| outcomes[s * n + i].as_ref().ok())
                    .collect();
                let mut rows = table::rows_of(&metrics);
                rows.retain(|r| !LEFT_OUT.contains(&r.metric.as_str()));
                rows
            })
            .collect();
        self.write_csv(out, scenes, &outcomes, &per_point)?;
        Ok(reduce(&self.opts, scenes, &outcomes, &per_point))
    }

    fn write_csv(
        &self,
        out: &Path,
        scenes: &[String],
        outcomes: &[Result<Metrics, String>],
        per_point: &[Vec<Row>],
    ) -> Result<(), Error> {
        let n = self.points.len();
        let mut header = vec!["scene".to_string(), "run".to_string()];
        if !self.opts.releases.is_empty() {
            header.push("release".into());
            header.extend(RELEASE_KEYS.map(String::from));
        }
        header.extend(self.opts.axes.iter().map(|a| a.key.clone()));
        header.extend(["status".to_string(), "error".to_string()]);
        header.extend(per_point[0].iter().map(|r| r.metric.clone()));
        let rows = scenes.iter().enumerate().flat_map(|(s, scene)| {
            self.points.iter().enumerate().map(move |(i, p)| {
                let mut row = vec![scene.clone(), i.to_string()];
                if let Some(r) = p.release.map(|r| &self.opts.releases[r]) {
                    row.push(r.name.clone());
                    row.extend(release_values(&r.let_go).map(|v| v.to_string()));
                }
                row.extend(p.values.iter().map(|v| v.to_string()));
                match &outcomes[s * n + i] {
                    Ok(_) => row.extend(["ok".to_string(), String::new()]),
                    Err(e) => row.extend(["failed".to_string(), e.clone()]),
                }
                row.extend(per_point[i].iter().map(|r| table::cell(r.values[s])));
                row
            })
        });
        sweep::write_table(&out.join("ensemble.csv"), &header, rows)
    }
}

fn reduce(
    opts: &EnsembleOptions,
    scenes: &[String],
    outcomes: &[Result<Metrics, String>],
    per_point: &[Vec<Row>],
) -> Ensemble {
    let n = per_point.len();
    let values = |k: usize, s: usize| per_point.iter().map(move |p| p[k].values[s]);
    let spreads = per_point[0]
        .iter()
        .enumerate()
        .map(|(k, row)| {
            let (mean, sd) = (0..scenes.len())
                .map(|s| mean_sd(values(k, s).filter(|v| v.is_finite())))
                .unzip();
            Spread {
                metric: row.metric.clone(),
                mean,
                sd,
            }
        })
        .collect();
    let mut pairs = Vec::new();
    for (k, row) in per_point[0].iter().enumerate() {
        for lo in 0..scenes.len() {
            for hi in lo + 1..scenes.len() {
                let (mut wins, mut losses, mut ties) = (0, 0, 0);
                for (a, b) in values(k, hi).zip(values(k, lo)) {
                    if !(a.is_finite() && b.is_finite()) {
                        continue;
                    }
                    match a.partial_cmp(&b) {
                        Some(std::cmp::Ordering::Greater) => wins += 1,
                        Some(std::cmp::Ordering::Less) => losses += 1,
                        _ => ties += 1,
                    }
                }
                pairs.push(Paired {
                    metric: row.metric.clone(),
                    scene: scenes[hi].clone(),
                    against: scenes[lo].clone(),
                    wins,
                    losses,
                    ties,
                    sign_test_p: sign_test(wins, losses),
                });
            }
        }
    }
    Ensemble {
        scenes: scenes.to_vec(),
        axes: opts
            .axes
            .iter()
            .map(|a| match a.n {
                Some(n) => format!("{}={}:{}:{n}", a.key, a.start, a.stop),
                None => format!("{}={}:{}", a.key, a.start, a.stop),
            })
            .collect(),
        releases: opts.releases.iter().map(|r| r.name.clone()).collect(),
        trials: opts.trials,
        seed: opts.seed,
        points: n,
        failed: (0..scenes.len())
            .map(|s| {
                outcomes[s * n..(s + 1) * n]
                    .iter()
                    .filter(|o| o.is_err())
                    .count()
            })
            .collect(),
        spreads,
        pairs,
    }
}

/// Mean and sample standard deviation; NaN where there are too few values.
fn mean_sd(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, if v.len() > 1 { var.sqrt() } else { f64::NAN })
}

/// Two-sided sign test: the probability, under Binomial(wins + losses, 1/2), of a split at
/// least as uneven as this one. 1 with no pairs.
pub fn sign_test(wins: usize, losses: usize) -> f64 {
    let n = wins + losses;
    let k = wins.min(losses);
    // P(X <= k), the terms C(n, j) / 2^n summed in log space (no underflow for large n).
    let mut ln_term = -(n as f64) * std::f64::consts::LN_2;
    let mut tail = 0.0;
    for j in 0..=k {
        if j > 0 {
            ln_term += ((n - j + 1) as f64).ln() - (j as f64).ln();
        }
        tail += ln_term.exp();
    }
    (2.0 * tail).min(1.0)
}

/// The ensemble's tables for the terminal.
pub fn table(e: &Ensemble) -> String {
    let scenes = &e.scenes;
    let mut from = Vec::new();
    if !e.releases.is_empty() {
        from.push(format!("the let-go states of {} trials", e.releases.len()));
    }
    from.extend(e.axes.iter().cloned());
    let mut s = format!(
        "release ensemble: {} releases ({}), each scene flown from each\n",
        e.points,
        from.join(" x ")
    );
    for (name, failed) in scenes.iter().zip(&e.failed) {
        if *failed > 0 {
            s.push_str(&format!("{name}: {failed} runs failed, left out\n"));
        }
    }
    let spreads = e.spreads.iter().map(|r| {
        let cells = r.mean.iter().zip(&r.sd).map(|(m, sd)| {
            if m.is_finite() {
                format!("{m:.3} +/- {sd:.3}")
            } else {
                "-".into()
            }
        });
        (r.metric.clone(), cells.collect())
    });
    s.push_str(&table::text_table("mean +/- sd", scenes, spreads));
    // The pairs come metric by metric, the same pairs of scenes in the same order for each.
    let per_metric = e
        .pairs
        .iter()
        .take_while(|p| p.metric == e.pairs[0].metric)
        .count()
        .max(1);
    let columns: Vec<String> = e.pairs[..per_metric.min(e.pairs.len())]
        .iter()
        .map(|p| format!("{} > {}", p.scene, p.against))
        .collect();
    let pairs = e.pairs.chunks(per_metric).map(|chunk| {
        let cells = chunk
            .iter()
            .map(|p| format!("{}/{} (p {:.3})", p.wins, p.wins + p.losses, p.sign_test_p));
        (chunk[0].metric.clone(), cells.collect())
    });
    s.push_str("paired on the same release: releases where the first is higher, of those that differ (sign test p)\n");
    s.push_str(&table::text_table("metric", &columns, pairs));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_test_matches_the_binomial() {
        // 2 P(X <= 5), X ~ Binomial(20, 1/2) = 2 * 21700 / 2^20.
        assert!((sign_test(15, 5) - 2.0 * 21700.0 / 1048576.0).abs() < 1e-15);
        assert_eq!(sign_test(5, 15), sign_test(15, 5));
        assert_eq!(sign_test(10, 10), 1.0);
        assert_eq!(sign_test(0, 0), 1.0);
        // 2 / 2^10: all ten one way.
        assert!((sign_test(10, 0) - 2.0 / 1024.0).abs() < 1e-15);
        // No underflow: 600 against 400.
        let p = sign_test(600, 400);
        assert!(p > 0.0 && p < 1e-9, "{p}");
    }

    #[test]
    fn mean_and_sample_sd() {
        let (m, sd) = mean_sd([1.0, 2.0, 3.0, 4.0].into_iter());
        assert_eq!(m, 2.5);
        assert!((sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(mean_sd([7.0].into_iter()).1.is_nan());
    }
}
