//! `brb validate`: one free-flight scene against one motion-capture trial. The same
//! [`FlightMetrics`] from both, side by side, and the flights overlaid in plots.

use super::error::Error;
use super::runner as cli;
use super::tunnel::{self, Clamped, Point, TunnelOptions, Wind};
use crate::analysis::flight::{
    FlightMetrics, LetGo, Trajectory, WindowLoads, CURVE_STEP_S, CURVE_WINDOW_S,
};
use crate::analysis::mocap::{self, Correction, Trial, TrialInfo};
use crate::analysis::{metrics, signal};
use crate::model::{Model, PitchHold};
use crate::output::plot::{self, Flight};
use crate::output::write_atomic;
use crate::rapier::prelude::Pose;
use crate::sim::{assemble, probe, Run, Sample};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Default)]
pub struct ValidateOptions {
    pub scene: PathBuf,
    pub mocap: PathBuf,
    pub out: PathBuf,
    pub correction: Correction,
    pub sets: Vec<String>,
    pub duration: Option<f64>,
    pub view: cli::View,
    /// Fly the scene from its own `flight.release_*` rather than from the trial's let-go state.
    pub scene_release: bool,
    /// Hold the flight to the trial's pitch ([`pitch_hold`]); needs the trial's release.
    pub hold_pitch: bool,
}

/// The pitch hold follows the trial's pitch below this, Hz: under half the trials' slowest
/// wing beat (5.7 Hz), whose rocking the zero-phase filter then keeps less than 4 % of, so the
/// body is held to the trial's attitude, not to its rocking; a swing at 1 Hz keeps 97 %.
pub const HOLD_BELOW_HZ: f64 = 2.5;
/// The hold's servo, Hz: eight times the held pitch's corner and three times the wing beat,
/// so it follows the attitude closely and leaves the beats half a degree of rocking
/// (`tests/flight.rs`); twice as stiff moves the flight by under 0.25 % of its distance.
pub const HOLD_FREQUENCY_HZ: f64 = 20.0;

/// `--hold-pitch` holds the trial's pitch from its let-go on, so it refuses the scene's own
/// release, whose clock is not the trial's.
pub fn check_hold(hold_pitch: bool, scene_release: bool) -> Result<(), Error> {
    if hold_pitch && scene_release {
        return Err(Error::Usage(
            "--hold-pitch holds the trial's pitch from its let-go on: it needs the trial's release, not --scene-release".into(),
        ));
    }
    Ok(())
}

/// The trial's flight that a simulation released at `release` is compared with (from the
/// let-go on, or from the start of the throw with the scene's own release), and with
/// `hold_pitch` the pitch that holds it ([`pitch_hold`]).
pub fn measured_from(
    whole: &Trajectory,
    release: &Release,
    hold_pitch: bool,
) -> (Trajectory, Option<PitchHold>) {
    match release {
        Release::Trial { let_go } => (
            whole.from(let_go.t_s),
            hold_pitch.then(|| pitch_hold(whole, let_go.t_s)),
        ),
        Release::Scene => (whole.clone(), None),
    }
}

/// The trial's pitch below [`HOLD_BELOW_HZ`] from `let_go` (s on the clock of `whole`, the
/// trial's whole flight) on, as the pitch a captive flight released then holds. The whole
/// flight is filtered so that the let-go lies inside the filtered record, away from its
/// edges.
pub fn pitch_hold(whole: &Trajectory, let_go: f64) -> PitchHold {
    let (t, rpy) = (&whole.t, &whole.rpy);
    let pitch: Vec<f64> = rpy.iter().map(|r| r[1]).collect();
    let slow = match signal::rate(t) {
        Some(fs) => signal::low_pass(&pitch, fs, HOLD_BELOW_HZ),
        None => pitch,
    };
    let from = t.partition_point(|&ti| ti < let_go);
    PitchHold {
        t: t[from..].iter().map(|ti| ti - let_go).collect(),
        pitch: slow[from..].to_vec(),
        frequency_hz: HOLD_FREQUENCY_HZ,
    }
}

/// What the pitch hold took, over windows of [`LOADS_WINDOW_S`] from release.
#[derive(Debug, Clone, Serialize)]
pub struct HoldReport {
    pub below_hz: f64,
    pub servo_hz: f64,
    /// The held pitch's miss: RMS of the flight's pitch less the held, deg, the rocking the
    /// servo leaves at the wing beats included.
    pub pitch_miss_rms_deg: f64,
    /// The whole flight's mean moment, nose-up positive, and the same as the shift of the
    /// centre of mass aft that would give it at a level attitude (moment / weight), mm.
    pub moment_nm: f64,
    pub com_aft_mm: f64,
    pub windows: Vec<HoldWindow>,
    /// The moment against the flight's state ([`missing_moment`]); none where the flight is
    /// too short for it.
    pub against_state: Option<MissingMoment>,
}

/// The held flight's slow moment as the flight's state explains it: M = q (c0 + c1 (alpha -
/// mean alpha)) + K_q pitch rate, q = rho U^2 / 2 the dynamic pressure of the flight's speed U
/// and alpha its angle of attack, fitted by least squares (`--hold-pitch`). What the loads
/// lack, as a pitch stiffness and a pitch damping.
#[derive(Debug, Clone, Serialize)]
pub struct MissingMoment {
    /// The flight's mean speed, m/s, at whose dynamic pressure the stiffness is given.
    pub speed_mps: f64,
    /// q c1 at that speed, N m/rad: negative where the hold restores the angle of attack,
    /// that is where the loads lack a restoring moment.
    pub stiffness_nm_per_rad: f64,
    /// K_q, N m s/rad, against the pitch rate (nose-down positive): positive where the hold
    /// damps the pitch's rate.
    pub damping_nm_s_per_rad: f64,
    /// The share of the slow moment's variance the three terms explain.
    pub r2: f64,
}

/// The held flight is read from this long after the release to as long before its end: past
/// the servo's catch of the release and the filters' edges.
pub const MISSING_MOMENT_EDGE_S: f64 = 0.25;

/// [`MissingMoment`] of a held flight's samples in air of density `rho`, every signal below
/// [`HOLD_BELOW_HZ`] (the beats' moment averaged out); none with too few samples or a
/// degenerate fit.
pub fn missing_moment(samples: &[Sample], rho: f64) -> Option<MissingMoment> {
    let n = samples.len();
    let end = samples.last()?.t;
    if n < 10 || end <= 2.0 * MISSING_MOMENT_EDGE_S {
        return None;
    }
    let fs = signal::rate(&samples.iter().map(|s| s.t).collect::<Vec<_>>())?;
    let slow = |f: &dyn Fn(&Sample) -> f64| {
        signal::low_pass(
            &samples.iter().map(f).collect::<Vec<_>>(),
            fs,
            HOLD_BELOW_HZ,
        )
    };
    let moment = slow(&|s| s.hold_pitch);
    let aoa = slow(&|s| -s.path_attitude[1]);
    let speed = slow(&|s| s.com_vel[0].hypot(s.com_vel[2]));
    let pitch = slow(&|s| s.rpy[1]);
    let inside: Vec<usize> = (1..n - 1)
        .filter(|&i| (MISSING_MOMENT_EDGE_S..=end - MISSING_MOMENT_EDGE_S).contains(&samples[i].t))
        .collect();
    if inside.len() < 10 {
        return None;
    }
    let mean = |v: &[f64]| inside.iter().map(|&i| v[i]).sum::<f64>() / inside.len() as f64;
    let (aoa_mean, speed_mean, moment_mean) = (mean(&aoa), mean(&speed), mean(&moment));
    let row = |i: usize| {
        let q = 0.5 * rho * speed[i] * speed[i];
        let rate = (pitch[i + 1] - pitch[i - 1]) / (samples[i + 1].t - samples[i - 1].t);
        [q, q * (aoa[i] - aoa_mean), rate]
    };
    let c = signal::least_squares3(inside.iter().map(|&i| (row(i), moment[i])))?;
    let (mut residual, mut total) = (0.0, 0.0);
    for &i in &inside {
        let r = row(i);
        residual += (moment[i] - (c[0] * r[0] + c[1] * r[1] + c[2] * r[2])).powi(2);
        total += (moment[i] - moment_mean).powi(2);
    }
    Some(MissingMoment {
        speed_mps: speed_mean,
        stiffness_nm_per_rad: c[1] * 0.5 * rho * speed_mean * speed_mean,
        damping_nm_s_per_rad: c[2],
        r2: 1.0 - residual / total,
    })
}

#[derive(Debug, Clone, Serialize)]
pub struct HoldWindow {
    pub from_s: f64,
    pub to_s: f64,
    pub pitch_deg: f64,
    pub moment_nm: f64,
    pub com_aft_mm: f64,
}

impl HoldReport {
    fn of(run: &Run, hold: &PitchHold, weight: f64, rho: f64) -> Self {
        let samples = &run.samples;
        let mean = |from: f64, to: f64, f: &dyn Fn(&Sample) -> f64| {
            let inside: Vec<f64> = samples
                .iter()
                .filter(|s| s.t >= from && s.t < to)
                .map(f)
                .collect();
            inside.iter().sum::<f64>() / inside.len() as f64
        };
        let end = samples.last().map_or(0.0, |s| s.t);
        let moment = mean(0.0, end + 1.0, &|s| s.hold_pitch);
        let windows = (0..)
            .map(|i| i as f64 * LOADS_WINDOW_S)
            .take_while(|from| from + LOADS_WINDOW_S <= end + 1e-9)
            .map(|from| {
                let to = from + LOADS_WINDOW_S;
                let m = mean(from, to, &|s| s.hold_pitch);
                HoldWindow {
                    from_s: from,
                    to_s: to,
                    pitch_deg: mean(from, to, &|s| s.rpy[1]).to_degrees(),
                    moment_nm: m,
                    com_aft_mm: 1e3 * m / weight,
                }
            })
            .collect();
        let miss = samples
            .iter()
            .map(|s| (s.rpy[1] - hold.at(s.t).0).powi(2))
            .sum::<f64>()
            / samples.len().max(1) as f64;
        HoldReport {
            below_hz: HOLD_BELOW_HZ,
            servo_hz: hold.frequency_hz,
            pitch_miss_rms_deg: miss.sqrt().to_degrees(),
            moment_nm: moment,
            com_aft_mm: 1e3 * moment / weight,
            windows,
            against_state: missing_moment(samples, rho),
        }
    }
}

/// Where the simulated flight starts.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "from", rename_all = "snake_case")]
pub enum Release {
    /// From the trial's let-go state, both flights compared from that instant on (the
    /// trial's clock and horizontal position start there).
    Trial { let_go: LetGo },
    /// From the scene's own release, the trial from the start of its throw.
    Scene,
}

/// The scene keys that release a flight in a let-go state, in [`release_values`]' order.
pub const RELEASE_KEYS: [&str; 5] = [
    "flight.release_height_m",
    "flight.release_speed_m_s",
    "flight.release_climb_m_s",
    "flight.release_pitch_deg",
    "flight.release_pitch_rate_deg_s",
];

/// The let-go state `l` as the values of [`RELEASE_KEYS`].
pub fn release_values(l: &LetGo) -> [f64; 5] {
    [
        l.height_m,
        l.forward_speed_mps,
        l.climb_mps,
        l.pitch_deg,
        l.pitch_rate_deg_s,
    ]
}

/// The scene keys that release a flight in the state `l`.
pub fn release_sets(l: &LetGo) -> Vec<String> {
    let values = RELEASE_KEYS.iter().zip(release_values(l));
    values.map(|(k, v)| format!("{k}={v}")).collect()
}

/// The keys of `key=value` overrides.
pub fn set_keys(sets: &[String]) -> impl Iterator<Item = &str> {
    sets.iter().map(|s| s.split('=').next().unwrap_or(s).trim())
}

/// Refuses a key that a let-go sets among `given` (the flag that gave it, the key): `why`
/// says how the flight is released instead.
pub fn refuse_release_keys<'a>(
    given: impl IntoIterator<Item = (&'a str, &'a str)>,
    why: &str,
) -> Result<(), Error> {
    match given.into_iter().find(|(_, k)| RELEASE_KEYS.contains(k)) {
        Some((flag, key)) => Err(Error::Usage(format!("{flag} {key}: {why}"))),
        None => Ok(()),
    }
}

/// The trial's air loads are measured over windows of this many seconds, from the hand's
/// let-go on ([`mocap::LET_GO_S`]) ...
pub const LOADS_WINDOW_S: f64 = 0.5;
/// ... and the clamped model's at each window's speed and angle of attack over runs this
/// long, averaged from half-way (the band then near fully wound, as early in a flight) ...
pub const LOADS_TUNNEL_S: f64 = 1.0;
/// ... with its wings beating at the trial's frequency in that window, to this share: how far
/// the trial's band has run down is not measured, but its beat is, and the flapping part of a
/// wing's air grows as its square. The band's torque is scaled until the clamped wings beat
/// so, in at most [`MATCH_PASSES`] runs a window.
pub const FREQUENCY_MATCH: f64 = 0.01;
/// The most clamped runs a window takes to match the trial's beat: one to three did, in every
/// window of the three trials with the flight scenes', the paper's and the single factor's
/// loads.
pub const MATCH_PASSES: usize = 5;
/// The first guess at the torque for a beat: the bench's flapping frequency goes as the band's
/// torque to this power (scenes/brb.toml, `band.torque_curve`); later guesses take the
/// window's own slope from its runs.
const FREQUENCY_TORQUE_EXPONENT: f64 = 0.74;

/// One window of the trial: its air loads from its motion, and the clamped model's in the
/// wind of the same speed at the same angle of attack, its wings beating as the trial's
/// (`brb tunnel`'s point).
#[derive(Debug, Clone, Serialize)]
pub struct LoadsRow {
    pub trial: WindowLoads,
    pub trial_flap_frequency_hz: f64,
    pub model: Point,
    /// The factor on the band's torque curve that makes the clamped wings beat at the trial's
    /// frequency (1 where the trial's beat is not found).
    pub torque_scale: f64,
    /// Model over trial.
    pub lift_ratio: f64,
}

/// One metric, simulated and measured.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub metric: String,
    pub sim: f64,
    pub trial: f64,
    /// sim - trial, and that as a percentage of |trial|.
    pub difference: f64,
    pub difference_pct: f64,
}

impl Row {
    fn new(metric: &str, sim: f64, trial: f64) -> Self {
        Row {
            metric: metric.to_string(),
            sim,
            trial,
            difference: sim - trial,
            difference_pct: 100.0 * (sim - trial) / trial.abs(),
        }
    }
}

/// One windowed quantity of both over the flight (the flapping frequency in Hz, the pitch
/// oscillation in deg), at common window centres.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// (window centre s since release, sim, trial)
    pub points: Vec<(f64, f64, f64)>,
    /// Largest and RMS deviation of sim from trial, percent of the trial's.
    pub max_deviation_pct: f64,
    pub rms_deviation_pct: f64,
}

impl Curve {
    /// Both flights' curves start at release and step alike, so window i is window i.
    fn of(
        sim: &Trajectory,
        trial: &Trajectory,
        curve: fn(&Trajectory, f64, f64) -> Vec<(f64, f64)>,
    ) -> Self {
        Curve::between(
            &curve(sim, CURVE_WINDOW_S, CURVE_STEP_S),
            &curve(trial, CURVE_WINDOW_S, CURVE_STEP_S),
        )
    }

    /// The simulation's curve `a` against the trial's `b`, window by window.
    fn between(a: &[(f64, f64)], b: &[(f64, f64)]) -> Self {
        let points: Vec<(f64, f64, f64)> = a.iter().zip(b).map(|(a, b)| (b.0, a.1, b.1)).collect();
        let dev: Vec<f64> = points
            .iter()
            .map(|p| 100.0 * (p.1 - p.2) / p.2)
            .filter(|d| d.is_finite())
            .collect();
        let (max, rms) = if dev.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            (
                dev.iter().fold(0.0, |m: f64, d| m.max(d.abs())),
                (dev.iter().map(|d| d * d).sum::<f64>() / dev.len() as f64).sqrt(),
            )
        };
        Curve {
            points,
            max_deviation_pct: max,
            rms_deviation_pct: rms,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Validation {
    pub scene: String,
    pub trial: TrialInfo,
    pub release: Release,
    /// How long the hand threw the simulated robot before the let-go, s (`flight.throw_s`;
    /// 0: released with its wings at rest).
    pub throw_s: f64,
    pub sim_end: Option<String>,
    pub rows: Vec<Row>,
    pub flap_frequency_curve: Curve,
    /// The RMS of the pitch band (4-20 Hz) window by window: the wing beats' oscillation,
    /// apart from a tumble.
    pub pitch_osc_curve: Curve,
    /// The air loads along the trial beside the model's (empty from [`compare`] alone).
    pub loads: Vec<LoadsRow>,
    /// With `--hold-pitch`: the moment the hold took.
    pub hold: Option<HoldReport>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// Reads the trial and the scene (bad input writes nothing), runs the scene, compares, writes
/// `DIR/validate-NAME.{csv,json,rrd}` (the recording holds the trial beside the simulation), the
/// plots and the scene's CSV.
pub fn run(opts: &ValidateOptions) -> Result<Validation, Error> {
    let trial = Trial::read(&opts.mocap, opts.correction)?;
    let whole = trial.trajectory();
    check_hold(opts.hold_pitch, opts.scene_release)?;
    let (release, sets) = release(&opts.mocap, &whole, &opts.sets, opts.scene_release)?;
    let mut model = cli::load_model(&opts.scene, &sets, opts.duration)?;
    cli::check_flies(&opts.scene, &model, "validate")?;
    let (measured, hold) = measured_from(&whole, &release, opts.hold_pitch);
    model.flight.pitch_hold = hold;
    let result = cli::run_recorded(
        &model,
        Some(&opts.out),
        &opts.view,
        &format!("validate-{}", model.name),
        |rec, output| match output.run.samples.first() {
            Some(first) => rec.log_trial(0, &measured, first.com, model.fuselage.rod_length),
            None => Ok(()),
        },
    )?;
    let sim = Trajectory::of_samples(&result.run.samples);
    let beats = held_beats(&model, &result.run);
    let sim_metrics = result
        .metrics
        .flight
        .as_ref()
        .expect("the run of a scene that flies has flight metrics");
    let mut report = compare(
        &model.name,
        &sim,
        sim_metrics,
        beats.as_deref(),
        &trial,
        &measured,
        result.metrics.flight_end.clone(),
    );
    report.release = release;
    report.throw_s = model.flight.throw_s;
    let mass = robot_mass(&model)?;
    report.loads = loads(opts, &model, &whole, mass)?;
    if let Some(hold) = &model.flight.pitch_hold {
        let weight = mass * model.sim.gravity;
        report.hold = Some(HoldReport::of(&result.run, hold, weight, model.aero.rho));
    }
    report.files.extend(
        [&result.csv, &result.rrd]
            .into_iter()
            .flatten()
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned()),
    );
    let colour = plot::colour_of(model.abdomen.config);
    write_outputs(&opts.out, report, &sim, beats.as_deref(), &measured, colour)
}

/// A held flight's flapping-frequency curve, counted on its strokes: its body barely rocks,
/// so its pitch band is the servo's residual. None for a free flight.
pub fn held_beats(model: &Model, run: &Run) -> Option<Vec<(f64, f64)>> {
    model
        .flight
        .pitch_hold
        .is_some()
        .then(|| metrics::stroke_frequency_curve(run, CURVE_WINDOW_S, CURVE_STEP_S))
}

/// The keys that each trial's own scene changes set (its let-go, and in `brb fit` its
/// configuration): those of each of `scene_sets` after the first `common`, which are the
/// options' own `--set`s that every scene shares.
pub fn keys_set_by_trials<'a>(
    common: usize,
    scene_sets: impl IntoIterator<Item = &'a Vec<String>>,
) -> Vec<String> {
    scene_sets
        .into_iter()
        .flat_map(|own| own[common..].iter())
        .filter_map(|s| s.split_once('=').map(|(k, _)| k.trim().to_string()))
        .collect()
}

/// The release asked for, and the scene overrides `sets` with what gives it: the let-go
/// state of the trial read from `file` (its flight `whole`), which no `--set` may also give,
/// or the scene's own.
pub fn release(
    file: &Path,
    whole: &Trajectory,
    sets: &[String],
    scene_release: bool,
) -> Result<(Release, Vec<String>), Error> {
    if scene_release {
        return Ok((Release::Scene, sets.to_vec()));
    }
    let let_go = let_go_of(file, whole, "; use --scene-release")?;
    refuse_release_keys(
        set_keys(sets).map(|k| ("--set", k)),
        "the flight is released as the trial let go; give --scene-release to release it from the scene",
    )?;
    let mut sets = sets.to_vec();
    sets.extend(release_sets(&let_go));
    Ok((Release::Trial { let_go }, sets))
}

/// The let-go state of the trial read from `file` (its flight `whole`); an error, ending in
/// `hint`, if the flight is too short to read it from.
pub fn let_go_of(file: &Path, whole: &Trajectory, hint: &str) -> Result<LetGo, Error> {
    mocap::let_go(whole).ok_or_else(|| {
        Error::Usage(format!(
            "{}: the flight is too short to read the let-go state from{hint}",
            file.display()
        ))
    })
}

/// The trial's air loads window by window ([`Trajectory::loads`], with the scene's robot's
/// `mass`), and the clamped model's at each window's speed and angle of attack, its band's
/// torque scaled so that its wings beat at the trial's frequency there ([`FREQUENCY_MATCH`]):
/// run in parallel, a pass over the windows not yet matched at a time.
pub fn loads(
    opts: &ValidateOptions,
    model: &Model,
    measured: &Trajectory,
    mass: f64,
) -> Result<Vec<LoadsRow>, Error> {
    let windows: Vec<WindowLoads> = (0..)
        .map(|i| mocap::LET_GO_S + i as f64 * LOADS_WINDOW_S)
        .map_while(|from| measured.loads(from, from + LOADS_WINDOW_S, mass, model.sim.gravity))
        .collect();
    let beats: Vec<f64> = windows
        .iter()
        .map(|w| measured.flap_frequency_between(w.from_s, w.to_s))
        .collect();
    let tunnel = TunnelOptions {
        scene: opts.scene.clone(),
        sets: opts.sets.clone(),
        duration: Some(LOADS_TUNNEL_S),
        settle: 0.5,
        ..Default::default()
    };
    // Each window's runs so far: (torque scale, the point it gave).
    let mut tried: Vec<Vec<(f64, Point)>> = vec![Vec::new(); windows.len()];
    for _ in 0..MATCH_PASSES {
        let next: Vec<(usize, f64)> = tried
            .iter()
            .enumerate()
            .filter_map(|(i, runs)| next_torque_scale(runs, beats[i]).map(|s| (i, s)))
            .collect();
        if next.is_empty() {
            break;
        }
        let winds: Vec<Wind> = next
            .iter()
            .map(|&(i, scale)| Wind {
                speed: windows[i].speed_mps,
                aoa_deg: windows[i].aoa_deg,
                // From the crank's dead centre whatever the flight's start: the means are
                // over settled beats, and a start mid-stroke whips the whole linkage from
                // rest at once, where the solver loses energy (the watch stopped one window
                // of six at starts of 120, 240 and 270 deg).
                sets: vec![
                    scaled_torque_curve(model, scale),
                    "crank.start_deg=0".into(),
                ],
            })
            .collect();
        let (_, points) = tunnel::clamped_points(&tunnel, &winds)?;
        for ((i, scale), Clamped { point, .. }) in next.into_iter().zip(points) {
            tried[i].push((scale, point));
        }
    }
    Ok(windows
        .into_iter()
        .zip(beats)
        .zip(tried)
        .map(|((w, beat), runs)| {
            let (torque_scale, p) = runs
                .into_iter()
                .min_by(|a, b| beat_miss(&a.1, beat).total_cmp(&beat_miss(&b.1, beat)))
                .expect("every window is run at least once");
            LoadsRow {
                trial_flap_frequency_hz: beat,
                lift_ratio: p.lift_n / w.lift_n,
                torque_scale,
                trial: w,
                model: p,
            }
        })
        .collect())
}

/// How far a clamped run's beat is from the trial's, as a share of it (0 where the trial has
/// no beat to match).
fn beat_miss(p: &Point, beat: f64) -> f64 {
    if beat.is_finite() && beat > 0.0 {
        (p.flap_frequency_hz / beat - 1.0).abs()
    } else {
        0.0
    }
}

/// The torque scale of a window's next run, from its runs so far; none once its beat is
/// within [`FREQUENCY_MATCH`] of the trial's `beat` (or there is no beat to match, or the
/// wings stop beating). Frequency goes as a power of the torque, so each guess is a secant in
/// logarithms: the power from the window's last two runs, the bench's before there are two.
fn next_torque_scale(runs: &[(f64, Point)], beat: f64) -> Option<f64> {
    let Some((scale, p)) = runs.last() else {
        return Some(1.0);
    };
    let f = p.flap_frequency_hz;
    if beat_miss(p, beat) <= FREQUENCY_MATCH || f.is_nan() || f <= 0.0 {
        return None;
    }
    let exponent = match runs {
        [.., (s0, p0), (s1, p1)] if p0.flap_frequency_hz > 0.0 && s0 != s1 => {
            let k = (p1.flap_frequency_hz / p0.flap_frequency_hz).ln() / (s1 / s0).ln();
            if k > 0.0 {
                k
            } else {
                FREQUENCY_TORQUE_EXPONENT
            }
        }
        _ => FREQUENCY_TORQUE_EXPONENT,
    };
    Some(scale * (beat / f).powf(1.0 / exponent))
}

/// `band.torque_curve` of the scene's model, every torque times `scale`, as a scene change.
fn scaled_torque_curve(model: &Model, scale: f64) -> String {
    let points: Vec<String> = model
        .band
        .curve
        .iter()
        .map(|(turns, torque)| format!("[{turns:e}, {:e}]", torque * scale))
        .collect();
    format!("band.torque_curve=[{}]", points.join(", "))
}

/// The whole robot's mass, as the simulation assembles it.
fn robot_mass(model: &Model) -> Result<f64, Error> {
    let world = assemble(model, Pose::IDENTITY).map_err(Error::sim(&model.name))?;
    Ok(probe::mass(&world))
}

/// The comparison of a simulated flight with a trial; `sim_beats`, the simulation's
/// flapping-frequency curve where its pitch band cannot give it (a held flight's strokes').
pub fn compare(
    scene: &str,
    sim: &Trajectory,
    sim_metrics: &FlightMetrics,
    sim_beats: Option<&[(f64, f64)]>,
    trial: &Trial,
    measured: &Trajectory,
    sim_end: Option<String>,
) -> Validation {
    let rows = sim_metrics
        .fields()
        .iter()
        .zip(measured.metrics().fields())
        .map(|((name, s), (_, t))| Row::new(name, *s, t))
        .collect();
    Validation {
        scene: scene.to_string(),
        trial: trial.info.clone(),
        release: Release::Scene,
        throw_s: 0.0,
        sim_end,
        rows,
        flap_frequency_curve: match sim_beats {
            Some(beats) => Curve::between(
                beats,
                &measured.flap_frequency_curve(CURVE_WINDOW_S, CURVE_STEP_S),
            ),
            None => Curve::of(sim, measured, Trajectory::flap_frequency_curve),
        },
        pitch_osc_curve: Curve::of(sim, measured, Trajectory::pitch_osc_curve),
        loads: Vec::new(),
        hold: None,
        files: Vec::new(),
    }
}

fn write_outputs(
    dir: &Path,
    mut v: Validation,
    sim: &Trajectory,
    sim_beats: Option<&[(f64, f64)]>,
    measured: &Trajectory,
    colour: usize,
) -> Result<Validation, Error> {
    let prefix = format!("validate-{}", v.scene);
    let flights = [
        Flight {
            name: "simulation",
            flight: sim,
            colour,
            dashed: false,
            beats: sim_beats,
        },
        Flight {
            name: "trial",
            flight: measured,
            colour,
            dashed: true,
            beats: None,
        },
    ];
    let mut files = plot::write_flight_plots(dir, &prefix, &flights)?;
    files.push(format!("{prefix}.csv"));
    files.push(format!("{prefix}.json"));
    v.files.extend(files);
    let mut csv = String::from("metric,sim,trial,difference,difference_pct\n");
    for r in &v.rows {
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            r.metric, r.sim, r.trial, r.difference, r.difference_pct
        ));
    }
    let json = serde_json::to_string_pretty(&v).expect("validation serializes");
    for (name, text) in [
        (format!("{prefix}.csv"), csv),
        (format!("{prefix}.json"), json),
    ] {
        let path = dir.join(name);
        write_atomic(&path, |f| f.write_all(text.as_bytes())).map_err(Error::file(&path))?;
    }
    Ok(v)
}

/// The side-by-side table, for the terminal.
pub fn table(v: &Validation) -> String {
    let t = &v.trial;
    let mut s = format!(
        "{} against {} (correction {:?}): trial released at {:.2} s, ended at {:.2} s ({:?}); {} frames moved back from bursts, {} missing and {} glitch frames, {} bridged in flight\n",
        v.scene,
        t.file,
        t.correction,
        t.release_s,
        t.end_s,
        t.end,
        t.frames_moved_back,
        t.missing_frames,
        t.glitch_frames,
        t.bridged_in_flight,
    );
    match &v.release {
        Release::Trial { let_go: l } => s.push_str(&format!(
            "released as the trial let go, {:.2} s into the throw: height {:.3} m, forward {:.3} m/s, climb {:+.3} m/s, pitch {:+.1} deg, pitch rate {:+.1} deg/s; both flights from then on\n",
            l.t_s, l.height_m, l.forward_speed_mps, l.climb_mps, l.pitch_deg, l.pitch_rate_deg_s
        )),
        Release::Scene => s.push_str(
            "released as the scene says (--scene-release); the trial from the start of its throw\n",
        ),
    }
    s.push_str(&if v.throw_s > 0.0 {
        format!("the simulated robot thrown from rest for {:.2} s before that (flight.throw_s), its band let go and its wings beating as the throw starts\n", v.throw_s)
    } else {
        "the simulated robot released with its wings at rest (flight.throw_s = 0)\n".to_string()
    });
    if let Some(e) = &v.sim_end {
        s.push_str(&format!("simulation: {e}\n"));
    }
    if let Some(h) = &v.hold {
        s.push_str(&format!(
            "pitch held to the trial's below {} Hz by a {} Hz servo on the fuselage (miss {:.2} deg RMS): the metrics are those of the loads at the trial's attitude; the held body barely rocks, so the pitch band's oscillation below is the servo's residual, and the flapping frequencies are the strokes'\n",
            h.below_hz, h.servo_hz, h.pitch_miss_rms_deg
        ));
    }
    s.push_str(&format!(
        "{:<26} {:>10} {:>10} {:>10} {:>9}\n",
        "metric", "sim", "trial", "diff", "diff %"
    ));
    for r in &v.rows {
        s.push_str(&format!(
            "{:<26} {:>10.3} {:>10.3} {:>+10.3} {:>+9.1}\n",
            r.metric, r.sim, r.trial, r.difference, r.difference_pct
        ));
    }
    for (name, c) in [
        ("flapping-frequency", &v.flap_frequency_curve),
        ("pitch-oscillation", &v.pitch_osc_curve),
    ] {
        s.push_str(&format!(
            "{name} curve: {} windows in common, deviation max {:.1} %, RMS {:.1} %\n",
            c.points.len(),
            c.max_deviation_pct,
            c.rms_deviation_pct
        ));
    }
    if let Some(h) = &v.hold {
        s.push_str(&format!(
            "the hold's moment, what the modelled loads lack to fly the trial's attitude: mean {:+.2} mN m nose-up, the centre of mass {:+.1} mm further aft at a level attitude\n  window_s pitch_deg moment_mnm com_aft_mm\n",
            1e3 * h.moment_nm, h.com_aft_mm
        ));
        for w in &h.windows {
            s.push_str(&format!(
                "{:4.1}-{:4.1} {:9.1} {:+10.2} {:+10.1}\n",
                w.from_s,
                w.to_s,
                w.pitch_deg,
                1e3 * w.moment_nm,
                w.com_aft_mm
            ));
        }
        if let Some(m) = &h.against_state {
            s.push_str(&format!(
                "against the flight's state (below {} Hz, {MISSING_MOMENT_EDGE_S} s in from either end; M = q (c0 + c1 (alpha - mean)) + K_q pitch rate): at its mean speed, {:.2} m/s, a stiffness of {:+.2} mN m/rad (negative: the loads lack a restoring moment) and a damping of {:+.3} mN m s/rad (positive: they lack damping), R^2 {:.2}\n",
                h.below_hz,
                m.speed_mps,
                1e3 * m.stiffness_nm_per_rad,
                1e3 * m.damping_nm_s_per_rad,
                m.r2
            ));
        }
    }
    if !v.loads.is_empty() {
        s.push_str(&format!(
            "air loads along the trial (m (a - g) over {LOADS_WINDOW_S} s windows) and the clamped model's at the same speed and angle of attack, its band's torque scaled until its wings beat at the trial's frequency:\n  window_s   U_m_s aoa_deg  flap_hz trial/model torque_x  lift_n trial   model  ratio  thrust_n trial   model   side_n\n"
        ));
        for r in &v.loads {
            let (w, p) = (&r.trial, &r.model);
            s.push_str(&format!(
                "{:4.1}-{:4.1} {:7.2} {:7.1} {:8.2} {:6.2} {:8.3} {:12.4} {:7.4} {:6.2} {:14.4} {:7.4} {:8.4}\n",
                w.from_s,
                w.to_s,
                w.speed_mps,
                w.aoa_deg,
                r.trial_flap_frequency_hz,
                p.flap_frequency_hz,
                r.torque_scale,
                w.lift_n,
                p.lift_n,
                r.lift_ratio,
                w.thrust_n,
                p.thrust_n,
                w.side_n
            ));
        }
        let n = v.loads.len() as f64;
        let mean = |f: &dyn Fn(&LoadsRow) -> f64| v.loads.iter().map(f).sum::<f64>() / n;
        let (lift_trial, lift_model) = (mean(&|r| r.trial.lift_n), mean(&|r| r.model.lift_n));
        let (thrust_trial, thrust_model) =
            (mean(&|r| r.trial.thrust_n), mean(&|r| r.model.thrust_n));
        s.push_str(&format!(
            "  the windows' mean: lift {lift_model:.4} N against the trial's {lift_trial:.4} (model / trial {:.2}); forward force {thrust_model:+.4} N against {thrust_trial:+.4} (model - trial {:+.4} N)\n",
            lift_model / lift_trial,
            thrust_model - thrust_trial
        ));
    }
    s
}
