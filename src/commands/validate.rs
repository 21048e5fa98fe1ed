//! `brb validate`: one free-flight scene against one motion-capture trial. The same
//! [`FlightMetrics`] from both, side by side, and the flights overlaid in plots.

use super::error::Error;
use super::runner as cli;
use super::tunnel::{self, Clamped, Point, TunnelOptions};
use crate::analysis::flight::{
    FlightMetrics, LetGo, Trajectory, WindowLoads, CURVE_STEP_S, CURVE_WINDOW_S,
};
use crate::analysis::mocap::{self, Correction, Trial, TrialInfo};
use crate::model::Model;
use crate::output::plot::{self, Flight};
use crate::output::write_atomic;
use crate::sim::{probe, Simulation};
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

/// The scene keys that release a flight in the state `l`.
pub fn release_sets(l: &LetGo) -> Vec<String> {
    vec![
        format!("flight.release_height_m={}", l.height_m),
        format!("flight.release_speed_m_s={}", l.forward_speed_mps),
        format!("flight.release_climb_m_s={}", l.climb_mps),
        format!("flight.release_pitch_deg={}", l.pitch_deg),
        format!("flight.release_pitch_rate_deg_s={}", l.pitch_rate_deg_s),
    ]
}

/// The trial's air loads are measured over windows of this many seconds, from the hand's
/// let-go on ([`mocap::LET_GO_S`]) ...
pub const LOADS_WINDOW_S: f64 = 0.5;
/// ... and the clamped model's at each window's speed and angle of attack over runs this
/// long, averaged from half-way (the band then near fully wound, as early in a flight).
pub const LOADS_TUNNEL_S: f64 = 1.0;

/// One window of the trial: its air loads from its motion, and the clamped model's in the
/// wind of the same speed at the same angle of attack (`brb tunnel`'s point).
#[derive(Debug, Clone, Serialize)]
pub struct LoadsRow {
    pub trial: WindowLoads,
    pub trial_flap_frequency_hz: f64,
    pub model: Point,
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
        let (a, b) = (
            curve(sim, CURVE_WINDOW_S, CURVE_STEP_S),
            curve(trial, CURVE_WINDOW_S, CURVE_STEP_S),
        );
        let points: Vec<(f64, f64, f64)> = a.iter().zip(&b).map(|(a, b)| (b.0, a.1, b.1)).collect();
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
    pub sim_end: Option<String>,
    pub rows: Vec<Row>,
    pub flap_frequency_curve: Curve,
    /// The RMS of the pitch band (4-20 Hz) window by window: the wing beats' oscillation,
    /// apart from a tumble.
    pub pitch_osc_curve: Curve,
    /// The air loads along the trial beside the model's (empty from [`compare`] alone).
    pub loads: Vec<LoadsRow>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// Reads the trial and the scene (bad input writes nothing), runs the scene, compares, writes
/// `DIR/validate-NAME.{csv,json,rrd}` (the recording holds the trial beside the simulation), the
/// plots and the scene's CSV.
pub fn run(opts: &ValidateOptions) -> Result<Validation, Error> {
    let trial = Trial::read(&opts.mocap, opts.correction)?;
    let whole = trial.trajectory();
    let (release, sets) = release(&opts.mocap, &whole, &opts.sets, opts.scene_release)?;
    let model = cli::load_model(&opts.scene, &sets, opts.duration)?;
    if model.fuselage.clamped {
        return Err(Error::Usage(format!(
            "{}: a clamped bench scene does not fly; validate needs `fuselage.clamped = false`",
            opts.scene.display()
        )));
    }
    let measured = match &release {
        Release::Trial { let_go } => whole.from(let_go.t_s),
        Release::Scene => whole.clone(),
    };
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
    let mut report = compare(
        &model.name,
        &sim,
        &sim.metrics(),
        &trial,
        &measured,
        result.metrics.flight_end.clone(),
    );
    report.release = release;
    report.loads = loads(opts, &model, &whole)?;
    report.files.extend(
        [&result.csv, &result.rrd]
            .into_iter()
            .flatten()
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned()),
    );
    let colour = plot::colour_of(model.abdomen.config);
    write_outputs(&opts.out, report, &sim, &measured, colour)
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
    let let_go = mocap::let_go(whole).ok_or_else(|| {
        Error::Usage(format!(
            "{}: the flight is too short to read the let-go state from; use --scene-release",
            file.display()
        ))
    })?;
    let from_trial = release_sets(&let_go);
    for set in sets {
        let key = set.split('=').next().unwrap_or(set).trim();
        if from_trial.iter().any(|t| t.starts_with(&format!("{key}="))) {
            return Err(Error::Usage(format!(
                "--set {key}: the flight is released as the trial let go; give --scene-release to release it from the scene"
            )));
        }
    }
    let mut sets = sets.to_vec();
    sets.extend(from_trial);
    Ok((Release::Trial { let_go }, sets))
}

/// The trial's air loads window by window ([`Trajectory::loads`], with the scene's mass), and
/// the clamped model's at each window's speed and angle of attack, run in parallel.
pub fn loads(
    opts: &ValidateOptions,
    model: &Model,
    measured: &Trajectory,
) -> Result<Vec<LoadsRow>, Error> {
    let sim = Simulation::new(model).map_err(Error::sim(&model.name))?;
    let mass = probe::mass(&sim.world);
    let windows: Vec<WindowLoads> = (0..)
        .map(|i| mocap::LET_GO_S + i as f64 * LOADS_WINDOW_S)
        .map_while(|from| measured.loads(from, from + LOADS_WINDOW_S, mass, model.sim.gravity))
        .collect();
    if windows.is_empty() {
        return Ok(Vec::new());
    }
    let states: Vec<(f64, f64)> = windows.iter().map(|w| (w.speed_mps, w.aoa_deg)).collect();
    let tunnel = TunnelOptions {
        scene: opts.scene.clone(),
        sets: opts.sets.clone(),
        duration: Some(LOADS_TUNNEL_S),
        settle: 0.5,
        ..Default::default()
    };
    let (_, points) = tunnel::clamped_points(&tunnel, &states)?;
    Ok(windows
        .into_iter()
        .zip(points)
        .map(|(w, Clamped { point: p, .. })| LoadsRow {
            trial_flap_frequency_hz: measured.flap_frequency_between(w.from_s, w.to_s),
            lift_ratio: p.lift_n / w.lift_n,
            trial: w,
            model: p,
        })
        .collect())
}

/// The comparison of a simulated flight with a trial.
pub fn compare(
    scene: &str,
    sim: &Trajectory,
    sim_metrics: &FlightMetrics,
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
        sim_end,
        rows,
        flap_frequency_curve: Curve::of(sim, measured, Trajectory::flap_frequency_curve),
        pitch_osc_curve: Curve::of(sim, measured, Trajectory::pitch_osc_curve),
        loads: Vec::new(),
        files: Vec::new(),
    }
}

fn write_outputs(
    dir: &Path,
    mut v: Validation,
    sim: &Trajectory,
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
        },
        Flight {
            name: "trial",
            flight: measured,
            colour,
            dashed: true,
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
    if let Some(e) = &v.sim_end {
        s.push_str(&format!("simulation: {e}\n"));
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
    if !v.loads.is_empty() {
        s.push_str(&format!(
            "air loads along the trial (m (a - g) over {LOADS_WINDOW_S} s windows) and the clamped model's at the same speed and angle of attack:\n  window_s   U_m_s aoa_deg  flap_hz trial/model  lift_n trial   model  ratio  thrust_n trial   model   side_n\n"
        ));
        for r in &v.loads {
            let (w, p) = (&r.trial, &r.model);
            s.push_str(&format!(
                "{:4.1}-{:4.1} {:7.2} {:7.1} {:8.2} {:6.2} {:12.4} {:7.4} {:6.2} {:14.4} {:7.4} {:8.4}\n",
                w.from_s,
                w.to_s,
                w.speed_mps,
                w.aoa_deg,
                r.trial_flap_frequency_hz,
                p.flap_frequency_hz,
                w.lift_n,
                p.lift_n,
                r.lift_ratio,
                w.thrust_n,
                p.thrust_n,
                w.side_n
            ));
        }
    }
    s
}
