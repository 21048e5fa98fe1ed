//! `brb bench-study`: the paper's clamped-bench analyses (Section III, Figs. theta, amended
//! and moment) from the shipped bench scenes, run in parallel, reduced to tables and plots.
//!
//! Every run holds the band torque constant, as the paper's analyses do: `band.turns_wound =
//! 1000` and a flat `band.torque_curve` at the variant's torque (the band's fitted viscous loss
//! stays). The variants:
//! - `bench-fixed` at each torque of the sweep (Fig. theta a);
//! - `bench-fixed` at the reference torque without the thorax's flexure hinges: Eq. (8)'s
//!   stiffness term K (theta_A + theta_B + theta_C) is the three TPU hinges A, B and C, which
//!   share `thorax.k_mnm_per_rad`, so that is set to 0 (Fig. theta b). The abdomen's hinge is
//!   not in Eq. (8) and a fixed abdomen has none;
//! - `bench-undulating` at the reference torque, against `bench-fixed` (Fig. amended, moment);
//! - `bench-fixed` at the reference torque with `aero.aoa = "paper"` (the paper's model holds
//!   the angle of attack at 70 deg).
//!
//! The user's `--set` overrides apply to every run, before each variant's own, so they cannot
//! undo what a variant varies. Outputs, each written atomically: `bench-study.md` (also
//! printed), `bench-study.json`, PNG plots, and one CSV per run under `csv/`.

use super::error::{create_dir, Error};
use super::runner as cli;
use crate::analysis::metrics::Metrics;
use crate::analysis::signal;
use crate::model::Model;
use crate::output::plot::{self, Chart, Legend, Series};
use crate::output::write_atomic;
use crate::sim::{self, Sample};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The paper's torques of Fig. theta a, N m.
pub const PAPER_TORQUES: [f64; 5] = [0.02, 0.025, 0.03, 0.035, 0.04];
/// The torque of the comparisons (80 turns, Section III-B), N m.
pub const REFERENCE_TORQUE: f64 = 0.03;

/// What to run and where to write it.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    pub out: PathBuf,
    /// Folder holding `bench-fixed.toml` and `bench-undulating.toml`.
    pub scenes: PathBuf,
    /// Simulated time per run, s (default: the scenes' `sim.duration_s`).
    pub duration: Option<f64>,
    pub sets: Vec<String>,
    /// Parallel runs (default: one per core).
    pub jobs: Option<usize>,
    /// The torque sweep, N m; the reference torque is run whether listed or not.
    pub torques: Vec<f64>,
    pub reference_torque: f64,
    /// Show a progress bar on a terminal.
    pub progress: bool,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            out: PathBuf::from("out/bench-study"),
            scenes: PathBuf::from("scenes"),
            duration: None,
            sets: Vec::new(),
            jobs: None,
            torques: PAPER_TORQUES.to_vec(),
            reference_torque: REFERENCE_TORQUE,
            progress: true,
        }
    }
}

/// What a variant changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    Torque,
    NoHinges,
    Undulating,
    PaperAoa,
}

/// One run of the study.
#[derive(Debug, Clone, Serialize)]
pub struct Variant {
    /// File-name key, e.g. `fixed-tau0.0300`.
    pub key: String,
    pub label: String,
    pub kind: Kind,
    pub torque_nm: f64,
    pub scene: PathBuf,
    /// The overrides of this variant (after the user's).
    pub sets: Vec<String>,
}

/// The `--set` lines that hold the band torque at `torque` N m.
pub fn constant_torque_sets(torque: f64) -> Vec<String> {
    vec![
        "band.turns_wound=1000".into(),
        format!("band.torque_curve=[[0.0, 0.0], [0.001, {torque}], [1000.0, {torque}]]"),
    ]
}

/// The study's variants, in a fixed order.
pub fn variants(opts: &StudyOptions) -> Vec<Variant> {
    let fixed = opts.scenes.join("bench-fixed.toml");
    let undulating = opts.scenes.join("bench-undulating.toml");
    let mut torques = opts.torques.clone();
    if !torques
        .iter()
        .any(|t| (t - opts.reference_torque).abs() < 1e-12)
    {
        torques.push(opts.reference_torque);
    }
    torques.sort_by(f64::total_cmp);
    torques.dedup();
    let mut v: Vec<Variant> = torques
        .iter()
        .map(|&t| Variant {
            key: format!("fixed-tau{t:.4}"),
            label: format!("{t} N m"),
            kind: Kind::Torque,
            torque_nm: t,
            scene: fixed.clone(),
            sets: constant_torque_sets(t),
        })
        .collect();
    let t = opts.reference_torque;
    let with = |mut sets: Vec<String>, more: &[&str]| {
        sets.extend(more.iter().map(|s| s.to_string()));
        sets
    };
    v.push(Variant {
        key: format!("fixed-tau{t:.4}-no-hinges"),
        label: "without flexure hinges (K = 0)".into(),
        kind: Kind::NoHinges,
        torque_nm: t,
        scene: fixed.clone(),
        sets: with(constant_torque_sets(t), &["thorax.k_mnm_per_rad=0"]),
    });
    v.push(Variant {
        key: format!("undulating-tau{t:.4}"),
        label: "undulating abdomen".into(),
        kind: Kind::Undulating,
        torque_nm: t,
        scene: undulating,
        sets: constant_torque_sets(t),
    });
    v.push(Variant {
        key: format!("fixed-tau{t:.4}-aoa-paper"),
        label: "AoA held at 70 deg (aero.aoa = paper)".into(),
        kind: Kind::PaperAoa,
        torque_nm: t,
        scene: fixed,
        sets: with(constant_torque_sets(t), &["aero.aoa=paper"]),
    });
    v
}

/// A finished run.
pub struct VariantRun {
    pub variant: Variant,
    pub model: Model,
    pub run: sim::Run,
    pub metrics: Metrics,
}

/// Stroke and frequency numbers of one run, over its metrics window.
#[derive(Debug, Clone, Serialize)]
pub struct StrokeRow {
    pub key: String,
    pub torque_nm: f64,
    /// Whole wing beats (maximum to maximum of theta_A) over their duration, in the window.
    pub flap_frequency_hz: f64,
    /// `brb run`'s `flap_frequency_hz`: crank revolutions over the window. The window is not a
    /// whole number of beats and the crank whips through its dead centres, so this one is off
    /// by up to a few percent; the beats are not.
    pub crank_rate_hz: f64,
    pub stroke_up_deg: f64,
    pub stroke_down_deg: f64,
    pub downstroke_s: f64,
    pub upstroke_s: f64,
    pub mean_lift_n: f64,
    /// Slowest and fastest single cycle (maximum to maximum of theta_A) in the window: the
    /// cycles are not all alike, so differences smaller than this spread are not resolved.
    pub cycle_frequency_min_hz: f64,
    pub cycle_frequency_max_hz: f64,
}

impl StrokeRow {
    fn of(r: &VariantRun) -> Self {
        let m = &r.metrics;
        let window = r.model.metrics_window();
        let start = m.sim_time_s - window - 1e-12;
        let maxima: Vec<f64> = r
            .run
            .extrema
            .iter()
            .filter(|e| e.2 && e.0 >= start)
            .map(|e| e.0)
            .collect();
        let cycles: Vec<f64> = maxima.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let beats = signal::rate(&maxima).unwrap_or(m.flap_frequency_hz);
        let (lo, hi) = cycles
            .iter()
            .fold((f64::NAN, f64::NAN), |(lo, hi), &f| (f.min(lo), f.max(hi)));
        StrokeRow {
            cycle_frequency_min_hz: lo,
            cycle_frequency_max_hz: hi,
            key: r.variant.key.clone(),
            torque_nm: r.variant.torque_nm,
            flap_frequency_hz: beats,
            crank_rate_hz: m.flap_frequency_hz,
            stroke_up_deg: m.stroke_up_deg,
            stroke_down_deg: m.stroke_down_deg,
            downstroke_s: m.downstroke_s,
            upstroke_s: m.upstroke_s,
            mean_lift_n: m.mean_lift_n,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct HingeEffect {
    pub with_hinges_hz: f64,
    pub without_hinges_hz: f64,
    /// Frequency with the hinges over without, minus one (the paper's +16.85 %).
    pub frequency_change_pct: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct UndulationEffect {
    pub fixed: StrokeRow,
    pub undulating: StrokeRow,
    pub frequency_change_pct: f64,
    /// Mean lift undulating over fixed, minus one (the paper's +3.4 %).
    pub lift_change_pct: f64,
    pub downstroke_change_pct: f64,
    pub upstroke_change_pct: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct AbdomenPhase {
    /// Pearson correlation of theta_D with theta_A over the window: negative means the
    /// abdomen rises while the wings go down (the paper's observation).
    pub correlation_theta_d_theta_a: f64,
    /// Correlation of their rates (sign of the same statement for the motion).
    pub correlation_rates: f64,
    pub abdomen_up_on_downstroke: bool,
    pub theta_d_amplitude_deg: f64,
}

/// Half peak-to-peak, mean and RMS of a signal over the window.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Swing {
    pub amplitude: f64,
    pub mean: f64,
    pub rms: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct SliderForces {
    /// On the undulating bench, newtons.
    pub f1_n: ForceStats,
    pub f2_n: ForceStats,
    pub f3_n: ForceStats,
    /// F1 on the fixed bench, for comparison.
    pub f1_fixed_n: ForceStats,
}

/// A slider force over the window: overall, and its medians over the downstrokes and
/// upstrokes (medians, because the impulsive reversals at the crank's dead centres put single
/// samples of tens of newtons at the strokes' ends).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ForceStats {
    pub mean: f64,
    pub rms: f64,
    pub min: f64,
    pub max: f64,
    pub downstroke_median: f64,
    pub upstroke_median: f64,
}

fn force_stats(r: &VariantRun, window: f64, f: impl Fn(&Sample) -> f64) -> ForceStats {
    let t = tail(r, window);
    let all = swing(t.iter().map(|s| f(s)));
    let t0 = t.first().map(|s| s.t).unwrap_or(0.0);
    let down = downstrokes(r, t0);
    let in_down = |x: f64| down.iter().any(|&(a, b)| x >= a && x < b);
    let median = |mut v: Vec<f64>| {
        if v.is_empty() {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    // Samples between the first and last turning point of the window, split by stroke.
    let t1 = r
        .run
        .extrema
        .iter()
        .rev()
        .map(|e| e.0)
        .next()
        .unwrap_or(f64::INFINITY);
    let first_turn = r
        .run
        .extrema
        .iter()
        .map(|e| e.0)
        .find(|&x| x >= t0)
        .unwrap_or(f64::INFINITY);
    let inside: Vec<&&Sample> = t.iter().filter(|s| s.t >= first_turn && s.t < t1).collect();
    ForceStats {
        mean: all.mean,
        rms: all.rms,
        min: t.iter().map(|s| f(s)).fold(f64::INFINITY, f64::min),
        max: t.iter().map(|s| f(s)).fold(f64::NEG_INFINITY, f64::max),
        downstroke_median: median(
            inside
                .iter()
                .filter(|s| in_down(s.t))
                .map(|s| f(s))
                .collect(),
        ),
        upstroke_median: median(
            inside
                .iter()
                .filter(|s| !in_down(s.t))
                .map(|s| f(s))
                .collect(),
        ),
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Moments {
    /// Eq. (23) on the undulating bench, N m.
    pub m_abdomen_nm: Swing,
    pub m_drag_nm: Swing,
    pub m_total_nm: Swing,
}

/// One row of the summary: quantity | paper | brb.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    pub quantity: String,
    pub paper: String,
    pub brb: String,
}

/// Everything the study measured.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    pub duration_s: f64,
    /// The metrics window (the last second, or the whole run if shorter), s.
    pub window_s: f64,
    pub reference_torque_nm: f64,
    pub torque_sweep: Vec<StrokeRow>,
    pub frequency_rises_with_torque: bool,
    pub hinges: HingeEffect,
    pub undulation: UndulationEffect,
    pub abdomen_phase: AbdomenPhase,
    pub slider_forces: SliderForces,
    pub moments: Moments,
    pub no_hinges: StrokeRow,
    pub paper_aoa: StrokeRow,
    pub summary: Vec<SummaryRow>,
    pub runs: Vec<RunRecord>,
    pub files: Vec<String>,
    /// `bench-study.md`'s text, for the command line to print.
    #[serde(skip)]
    pub markdown: String,
}

/// One run as recorded in the JSON.
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    pub variant: Variant,
    pub metrics: Metrics,
}

/// Runs the study and writes its files; returns the report.
pub fn run(opts: &StudyOptions) -> Result<StudyReport, Error> {
    cli::check_jobs(opts.jobs)?;
    let variants = variants(opts);
    // Every scene is loaded before anything runs, so bad input writes nothing.
    let models = variants
        .iter()
        .map(|v| {
            let mut sets = opts.sets.clone();
            sets.extend(v.sets.iter().cloned());
            cli::load_model(&v.scene, &sets, opts.duration)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let csv_dir = opts.out.join("csv");
    create_dir(&csv_dir)?;

    let bar = cli::progress_bar(variants.len(), opts.progress);
    let pool = cli::thread_pool(opts.jobs)?;
    let results: Vec<Result<VariantRun, Error>> = pool.install(|| {
        variants
            .par_iter()
            .zip(models.into_par_iter())
            .map(|(v, model)| {
                let r = run_one(v, model, &csv_dir);
                bar.inc(1);
                bar.set_message(format!("({} done)", v.key));
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let runs = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let mut report = analyse(opts, &runs);
    write_outputs(opts, &runs, &mut report)?;
    Ok(report)
}

fn run_one(v: &Variant, model: Model, csv_dir: &Path) -> Result<VariantRun, Error> {
    let (output, failure) = cli::simulate_as(&model, &v.key, Some(csv_dir), None)?;
    let output = cli::conclude(&v.key, output, None, failure)?;
    Ok(VariantRun {
        variant: v.clone(),
        model,
        run: output.run,
        metrics: output.metrics,
    })
}

/// The samples in the metrics window (the last `window` seconds).
fn tail(r: &VariantRun, window: f64) -> Vec<&Sample> {
    let end = r.run.samples.last().map(|s| s.t).unwrap_or(0.0);
    r.run
        .samples
        .iter()
        .filter(|s| s.t >= end - window - 1e-12)
        .collect()
}

fn swing(values: impl Iterator<Item = f64> + Clone) -> Swing {
    let n = values.clone().count().max(1) as f64;
    let (lo, hi) = values
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    Swing {
        amplitude: if hi >= lo { 0.5 * (hi - lo) } else { 0.0 },
        mean: values.clone().sum::<f64>() / n,
        rms: (values.map(|v| v * v).sum::<f64>() / n).sqrt(),
    }
}

/// Pearson correlation of two equally long series (NaN if either is flat).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The wing-beat frequency of a run (see [`StrokeRow::flap_frequency_hz`]).
fn beat_hz(r: &VariantRun) -> f64 {
    StrokeRow::of(r).flap_frequency_hz
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}

fn find(runs: &[VariantRun], kind: Kind, torque: f64) -> &VariantRun {
    runs.iter()
        .find(|r| r.variant.kind == kind && (r.variant.torque_nm - torque).abs() < 1e-12)
        .expect("the study runs every kind at the reference torque")
}

/// Reduces the runs to the report (no files).
pub fn analyse(opts: &StudyOptions, runs: &[VariantRun]) -> StudyReport {
    let t_ref = opts.reference_torque;
    let sweep: Vec<StrokeRow> = runs
        .iter()
        .filter(|r| r.variant.kind == Kind::Torque)
        .map(StrokeRow::of)
        .collect();
    let rises = sweep
        .windows(2)
        .all(|w| w[1].flap_frequency_hz > w[0].flap_frequency_hz);
    let fixed = find(runs, Kind::Torque, t_ref);
    let no_hinges = find(runs, Kind::NoHinges, t_ref);
    let und = find(runs, Kind::Undulating, t_ref);
    let paper = find(runs, Kind::PaperAoa, t_ref);
    let duration = fixed.model.sim.duration;
    let window = fixed.model.metrics_window();

    let hinges = HingeEffect {
        with_hinges_hz: beat_hz(fixed),
        without_hinges_hz: beat_hz(no_hinges),
        frequency_change_pct: pct(beat_hz(fixed), beat_hz(no_hinges)),
    };
    let (f, u) = (StrokeRow::of(fixed), StrokeRow::of(und));
    let undulation = UndulationEffect {
        frequency_change_pct: pct(u.flap_frequency_hz, f.flap_frequency_hz),
        lift_change_pct: pct(u.mean_lift_n, f.mean_lift_n),
        downstroke_change_pct: pct(u.downstroke_s, f.downstroke_s),
        upstroke_change_pct: pct(u.upstroke_s, f.upstroke_s),
        fixed: f,
        undulating: u,
    };
    let ut = tail(und, window);
    let th_a: Vec<f64> = ut.iter().map(|s| s.mean_theta_a()).collect();
    let th_d: Vec<f64> = ut.iter().map(|s| s.theta_d).collect();
    let rate = |v: &[f64]| -> Vec<f64> { v.windows(2).map(|w| w[1] - w[0]).collect() };
    let c = correlation(&th_d, &th_a);
    let abdomen_phase = AbdomenPhase {
        correlation_theta_d_theta_a: c,
        correlation_rates: correlation(&rate(&th_d), &rate(&th_a)),
        abdomen_up_on_downstroke: c < 0.0,
        theta_d_amplitude_deg: und.metrics.abdomen_amplitude_deg,
    };
    let slider_forces = SliderForces {
        f1_n: force_stats(und, window, |s| s.slider_f1),
        f2_n: force_stats(und, window, |s| s.slider_f2),
        f3_n: force_stats(und, window, |s| s.slider_f3),
        f1_fixed_n: force_stats(fixed, window, |s| s.slider_f1),
    };
    let moments = Moments {
        m_abdomen_nm: swing(ut.iter().map(|s| s.m_abdomen)),
        m_drag_nm: swing(ut.iter().map(|s| s.m_drag)),
        m_total_nm: swing(ut.iter().map(|s| s.m_total)),
    };
    let mut report = StudyReport {
        duration_s: duration,
        window_s: window,
        reference_torque_nm: t_ref,
        frequency_rises_with_torque: rises,
        torque_sweep: sweep,
        hinges,
        undulation,
        abdomen_phase,
        slider_forces,
        moments,
        no_hinges: StrokeRow::of(no_hinges),
        paper_aoa: StrokeRow::of(paper),
        summary: Vec::new(),
        runs: runs
            .iter()
            .map(|r| RunRecord {
                variant: r.variant.clone(),
                metrics: r.metrics.clone(),
            })
            .collect(),
        files: Vec::new(),
        markdown: String::new(),
    };
    report.summary = summary_rows(&report);
    report
}

fn summary_rows(r: &StudyReport) -> Vec<SummaryRow> {
    let row = |q: String, p: &str, b: String| SummaryRow {
        quantity: q,
        paper: p.to_string(),
        brb: b,
    };
    let t_ref = r.reference_torque_nm;
    let mut rows = Vec::new();
    let reference = r
        .torque_sweep
        .iter()
        .find(|s| (s.torque_nm - t_ref).abs() < 1e-12);
    if let Some(s) = reference {
        rows.push(row(
            format!("flap frequency at {t_ref} N m (bench-fixed)"),
            "8 Hz (measured in flight, 80 turns)",
            format!("{:.2} Hz", s.flap_frequency_hz),
        ));
    }
    rows.push(row(
        format!("flap frequency at {t_ref} N m, AoA held at 70 deg (aero.aoa = paper)"),
        "8 Hz (the paper's model holds 70 deg)",
        format!("{:.2} Hz", r.paper_aoa.flap_frequency_hz),
    ));
    for s in &r.torque_sweep {
        if (s.torque_nm - t_ref).abs() < 1e-12 {
            continue;
        }
        let p = if s.torque_nm < t_ref {
            "lower than at 0.03 N m (Fig. theta a, no value given)"
        } else {
            "higher than at 0.03 N m (Fig. theta a, no value given)"
        };
        rows.push(row(
            format!("flap frequency at {} N m", s.torque_nm),
            p,
            format!("{:.2} Hz", s.flap_frequency_hz),
        ));
    }
    rows.push(row(
        "frequency rises with torque".into(),
        "yes",
        if r.frequency_rises_with_torque {
            "yes".into()
        } else {
            "no".into()
        },
    ));
    rows.push(row(
        "frequency change from the flexure hinges A, B, C (K = 1.57 mN m/rad vs 0)".into(),
        "+16.85 %",
        format!(
            "{:+.2} % ({:.2} Hz vs {:.2} Hz)",
            r.hinges.frequency_change_pct, r.hinges.with_hinges_hz, r.hinges.without_hinges_hz
        ),
    ));
    let u = &r.undulation;
    rows.push(row(
        "mean lift change from undulation".into(),
        "+3.4 %",
        format!(
            "{:+.2} % ({:.4} N vs {:.4} N)",
            u.lift_change_pct, u.undulating.mean_lift_n, u.fixed.mean_lift_n
        ),
    ));
    rows.push(row(
        "frequency change from undulation".into(),
        "little effect",
        format!(
            "{:+.2} % ({:.2} Hz vs {:.2} Hz)",
            u.frequency_change_pct, u.undulating.flap_frequency_hz, u.fixed.flap_frequency_hz
        ),
    ));
    let a = &r.abdomen_phase;
    rows.push(row(
        "theta_D phase: abdomen up on the downstroke".into(),
        "yes",
        format!(
            "{} (corr(theta_D, theta_A) = {:+.3}; rates {:+.3}; theta_D +/-{:.2} deg)",
            if a.abdomen_up_on_downstroke {
                "yes"
            } else {
                "no"
            },
            a.correlation_theta_d_theta_a,
            a.correlation_rates,
            a.theta_d_amplitude_deg
        ),
    ));
    rows.push(row(
        "downstroke, fixed -> undulating".into(),
        "shorter with undulation",
        format!(
            "{:.1} ms -> {:.1} ms ({:+.2} %)",
            u.fixed.downstroke_s * 1e3,
            u.undulating.downstroke_s * 1e3,
            u.downstroke_change_pct
        ),
    ));
    rows.push(row(
        "upstroke, fixed -> undulating".into(),
        "(not given)",
        format!(
            "{:.1} ms -> {:.1} ms ({:+.2} %)",
            u.fixed.upstroke_s * 1e3,
            u.undulating.upstroke_s * 1e3,
            u.upstroke_change_pct
        ),
    ));
    let f = &r.slider_forces;
    rows.push(row(
        "slider forces F1 / F2 / F3, median over the downstroke (undulating)".into(),
        "Fig. amended b (no values given)",
        format!(
            "{:+.3} / {:+.4} / {:+.3} N",
            f.f1_n.downstroke_median, f.f2_n.downstroke_median, f.f3_n.downstroke_median
        ),
    ));
    rows.push(row(
        "slider forces F1 / F2 / F3, median over the upstroke (undulating)".into(),
        "Fig. amended b (no values given)",
        format!(
            "{:+.3} / {:+.4} / {:+.3} N",
            f.f1_n.upstroke_median, f.f2_n.upstroke_median, f.f3_n.upstroke_median
        ),
    ));
    let m = &r.moments;
    rows.push(row(
        "M_abdomen / M_drag / M_total, half peak-to-peak (undulating)".into(),
        "Fig. moment (no values given)",
        format!(
            "{:.2} / {:.2} / {:.2} mN m",
            m.m_abdomen_nm.amplitude * 1e3,
            m.m_drag_nm.amplitude * 1e3,
            m.m_total_nm.amplitude * 1e3
        ),
    ));
    rows
}

/// The report as Markdown.
pub fn markdown(r: &StudyReport) -> String {
    let mut s = String::new();
    s.push_str("# brb bench-study\n\n");
    s.push_str(&format!(
        "Clamped bench, released from rest at maximum upstroke, constant band torque; {} s per run, metrics over the last {} s. Generated by `brb bench-study`; the paper column is the paper's (Lian et al., Section III), the brb column is measured.\n\n",
        r.duration_s, r.window_s
    ));
    s.push_str("| quantity | paper | brb |\n|---|---|---|\n");
    for row in &r.summary {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            row.quantity, row.paper, row.brb
        ));
    }
    s.push_str("\n## Torque sweep (bench-fixed, Fig. theta a)\n\n");
    s.push_str("| torque (N m) | beat frequency (Hz) | crank rev/s (Hz) | single beats (Hz) | stroke up (deg) | stroke down (deg) | downstroke (ms) | upstroke (ms) | mean lift (N) |\n|---|---|---|---|---|---|---|---|---|\n");
    let line = |label: &str, m: &StrokeRow| {
        format!(
            "| {label} | {:.3} | {:.3} | {:.3} .. {:.3} | {:+.2} | {:+.2} | {:.2} | {:.2} | {:.4} |\n",
            m.flap_frequency_hz,
            m.crank_rate_hz,
            m.cycle_frequency_min_hz,
            m.cycle_frequency_max_hz,
            m.stroke_up_deg,
            m.stroke_down_deg,
            m.downstroke_s * 1e3,
            m.upstroke_s * 1e3,
            m.mean_lift_n
        )
    };
    for row in &r.torque_sweep {
        s.push_str(&line(&row.torque_nm.to_string(), row));
    }
    s.push_str("\nBeat frequency: whole beats (maximum to maximum of theta_A) in the window over their duration. Crank rev/s: `brb run`'s `flap_frequency_hz`, crank revolutions over the window, which is not a whole number of beats while the crank whips through its dead centres: off by up to a few percent.\n");
    s.push_str(&format!(
        "\nFrequency rises with torque: {}.\n",
        if r.frequency_rises_with_torque {
            "yes"
        } else {
            "no"
        }
    ));
    s.push_str(&format!(
        "\n## Comparisons at {} N m\n\n| run | beat frequency (Hz) | crank rev/s (Hz) | single beats (Hz) | stroke up (deg) | stroke down (deg) | downstroke (ms) | upstroke (ms) | mean lift (N) |\n|---|---|---|---|---|---|---|---|---|\n",
        r.reference_torque_nm
    ));
    s.push_str(&line("fixed", &r.undulation.fixed));
    s.push_str(&line("undulating", &r.undulation.undulating));
    s.push_str(&line("fixed, no flexure hinges (K = 0)", &r.no_hinges));
    s.push_str(&line(
        "fixed, AoA held at 70 deg (aero.aoa = paper)",
        &r.paper_aoa,
    ));
    let f = &r.slider_forces;
    s.push_str("\n## Slider forces (N; Fig. amended b)\n\n| force | mean | RMS | min | max | downstroke median | upstroke median |\n|---|---|---|---|---|---|---|\n");
    for (name, x) in [
        ("F1 (rod), undulating", &f.f1_n),
        ("F2 (abdomen), undulating", &f.f2_n),
        ("F3 = F1 + F2, undulating", &f.f3_n),
        ("F1 (rod), fixed", &f.f1_fixed_n),
    ] {
        s.push_str(&format!(
            "| {name} | {:+.4} | {:.4} | {:+.3} | {:+.3} | {:+.4} | {:+.4} |\n",
            x.mean, x.rms, x.min, x.max, x.downstroke_median, x.upstroke_median
        ));
    }
    let m = &r.moments;
    s.push_str(&format!(
        "\nPitching moments, Eq. (23) (undulating; mean, half peak-to-peak): M_abdomen {:+.2} / {:.2} mN m, M_drag {:+.2} / {:.2} mN m, M_total {:+.2} / {:.2} mN m.\n",
        m.m_abdomen_nm.mean * 1e3, m.m_abdomen_nm.amplitude * 1e3,
        m.m_drag_nm.mean * 1e3, m.m_drag_nm.amplitude * 1e3,
        m.m_total_nm.mean * 1e3, m.m_total_nm.amplitude * 1e3,
    ));
    if !r.files.is_empty() {
        s.push_str("\n## Files\n\n");
        for f in &r.files {
            s.push_str(&format!("- `{f}`\n"));
        }
    }
    s
}

/// Samples from `t0` on, as (t, value) points.
fn series(name: impl Into<String>, r: &VariantRun, t0: f64, f: impl Fn(&Sample) -> f64) -> Series {
    Series::new(
        name,
        r.run
            .samples
            .iter()
            .filter(|s| s.t >= t0 - 1e-12)
            .map(|s| (s.t, f(s)))
            .collect(),
    )
}

/// The downstrokes (maximum to next minimum of theta_A) from `t0` on.
fn downstrokes(r: &VariantRun, t0: f64) -> Vec<(f64, f64)> {
    r.run
        .extrema
        .windows(2)
        .filter(|w| w[0].2 && !w[1].2 && w[1].0 >= t0)
        .map(|w| (w[0].0, w[1].0))
        .collect()
}

const SIZE: (u32, u32) = (1400, 700);

fn write_outputs(
    opts: &StudyOptions,
    runs: &[VariantRun],
    report: &mut StudyReport,
) -> Result<(), Error> {
    let dir = &opts.out;
    let t_ref = opts.reference_torque;
    let fixed = find(runs, Kind::Torque, t_ref);
    let no_hinges = find(runs, Kind::NoHinges, t_ref);
    let und = find(runs, Kind::Undulating, t_ref);
    let end = report.duration_s;
    // Release plots show the first half second; steady-state plots the last 0.35 s.
    let first = end.min(0.5);
    let last = (end - 0.35).max(0.0);
    let deg = |s: &Sample| s.mean_theta_a().to_degrees();

    let mut charts: Vec<(&str, Chart)> = Vec::new();
    let mut c = Chart::new(
        "theta_A(t) at constant band torques (bench-fixed; Fig. theta a)",
        "t (s)",
        "theta_A (deg)",
    )
    .legend(Legend::LowerRight)
    .x_range(0.0, first);
    for r in runs.iter().filter(|r| r.variant.kind == Kind::Torque) {
        c = c.with(series(
            format!("{} N m: {:.2} Hz", r.variant.torque_nm, beat_hz(r)),
            r,
            0.0,
            deg,
        ));
    }
    charts.push(("theta_a_torques.png", c));
    charts.push((
        "theta_a_hinges.png",
        Chart::new(
            format!("theta_A(t) with and without the flexure hinges A, B, C at {t_ref} N m (Fig. theta b)"),
            "t (s)",
            "theta_A (deg)",
        )
        .legend(Legend::LowerRight)
        .x_range(0.0, first)
        .with(series(
            format!("with hinges (K = 1.57 mN m/rad): {:.2} Hz", beat_hz(fixed)),
            fixed,
            0.0,
            deg,
        ))
        .with(
            series(
                format!("without (K = 0): {:.2} Hz", beat_hz(no_hinges)),
                no_hinges,
                0.0,
                deg,
            )
            .dashed(),
        ),
    ));
    let tail_und: Vec<(f64, f64)> = und
        .run
        .samples
        .iter()
        .filter(|s| s.t >= end - report.window_s - 1e-12)
        .map(|s| (s.mean_theta_a().to_degrees(), s.theta_d.to_degrees()))
        .collect();
    charts.push((
        "theta_d_vs_theta_a.png",
        Chart::new(
            format!(
                "theta_D against theta_A (bench-undulating, last {} s; Fig. amended a)",
                report.window_s
            ),
            "theta_A (deg)",
            "theta_D (deg)",
        )
        .with(Series::new(
            format!(
                "corr = {:+.3}",
                report.abdomen_phase.correlation_theta_d_theta_a
            ),
            tail_und,
        )),
    ));
    let forces = Chart::new(
        format!("Vertical forces on the slider D at {t_ref} N m (bench-undulating; Fig. amended b; shaded: downstrokes)"),
        "t (s)",
        "force (N)",
    )
    .shade(downstrokes(und, last))
    .with(series("F1: connecting rod", und, last, |s| s.slider_f1))
    .with(series("F2: abdomen front hinge", und, last, |s| s.slider_f2))
    .with(series("F3 = F1 + F2", und, last, |s| s.slider_f3).dashed());
    let (lo, hi) = forces.robust_y_range(0.03, 0.3);
    let zoom = Chart {
        title: "the same, zoomed past the dead-centre spikes".into(),
        ..forces.clone()
    }
    .y_range(lo, hi);
    charts.push((
        "theta_a_undulation.png",
        Chart::new(
            format!("theta_A(t) with and without undulation at {t_ref} N m (Fig. amended c; shaded: undulating downstrokes)"),
            "t (s)",
            "theta_A (deg)",
        )
        .shade(downstrokes(und, last))
        .with(series(
            format!("fixed abdomen (theta_A): {:.2} Hz", beat_hz(fixed)),
            fixed,
            last,
            deg,
        ))
        .with(
            series(
                format!("undulating (theta_A'): {:.2} Hz", beat_hz(und)),
                und,
                last,
                deg,
            )
            .dashed(),
        ),
    ));
    let lift = |s: &Sample| s.lift_n[0] + s.lift_n[1];
    charts.push((
        "lift_undulation.png",
        Chart::new(
            format!(
                "Lift of both wings with and without undulation at {t_ref} N m (Fig. amended d)"
            ),
            "t (s)",
            "lift (N)",
        )
        .with(series(
            format!(
                "fixed abdomen (F_lift): mean {:.4} N",
                fixed.metrics.mean_lift_n
            ),
            fixed,
            last,
            lift,
        ))
        .with(
            series(
                format!(
                    "undulating (F_lift'): mean {:.4} N",
                    und.metrics.mean_lift_n
                ),
                und,
                last,
                lift,
            )
            .dashed(),
        ),
    ));
    charts.push((
        "moments.png",
        Chart::new(
            format!("Pitching moments about the centre of mass, Eq. (23), at {t_ref} N m (bench-undulating; Fig. moment)"),
            "t (s)",
            "moment (mN m)",
        )
        .with(series("M_abdomen", und, last, |s| s.m_abdomen * 1e3))
        .with(series("M_drag", und, last, |s| s.m_drag * 1e3))
        .with(series("M_total", und, last, |s| s.m_total * 1e3).dashed()),
    ));

    let mut files: Vec<String> = Vec::new();
    let path = dir.join("slider_forces.png");
    plot::write_panels(&path, &[forces, zoom], 1, (SIZE.0, SIZE.1 * 3 / 2))?;
    files.extend(plot::figure_files("slider_forces.png"));
    for (name, chart) in &charts {
        chart.write_png(&dir.join(name), SIZE)?;
        files.extend(plot::figure_files(name));
    }
    for r in runs {
        files.push(format!("csv/{}.csv", r.variant.key));
    }
    files.push("bench-study.md".into());
    files.push("bench-study.json".into());
    report.files = files;

    let md = markdown(report);
    let json = serde_json::to_string_pretty(report).expect("report serializes");
    for (name, text) in [("bench-study.md", &md), ("bench-study.json", &json)] {
        let path = dir.join(name);
        write_atomic(&path, |f| f.write_all(text.as_bytes())).map_err(Error::file(&path))?;
    }
    report.markdown = md;
    Ok(())
}
