//! `brb tunnel`: the robot clamped in a steady wind, as in a wind tunnel, at a range of
//! angles of attack. At each angle the air's force and its pitching moment about the robot's
//! centre of mass are averaged over whole stroke cycles once the flapping has settled; from
//! them come the trim angle (zero mean moment) and the static margin: how far behind the
//! centre of mass the neutral point lies, the point about which the mean moment does not
//! change with the angle of attack. A negative margin is a statically unstable robot: a
//! nose-up disturbance raises the lift ahead of the centre of mass and pitches it further up.
//!
//! The wind stands for flight along the body's x axis at `speed`, on a path that descends at
//! the angle of attack below it (the fuselage level): air velocity U (-cos a, 0, sin a).

use super::error::{create_dir, Error};
use super::runner as cli;
use crate::model::{Model, Strip};
use crate::output::write_atomic;
use crate::rapier::prelude::*;
use crate::scene::Num;
use crate::sim::{aero, probe, Run, Sample, Simulation};
use crate::world::World;
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Default)]
pub struct TunnelOptions {
    pub scene: PathBuf,
    pub sets: Vec<String>,
    /// Air speed, m/s.
    pub speed: f64,
    /// Angles of attack, deg: first, last, how many.
    pub aoa_deg: (f64, f64, usize),
    /// Simulated time per angle, s (default: the scene's).
    pub duration: Option<f64>,
    /// Averages start at the first stroke maximum after this share of the duration.
    pub settle: f64,
    pub jobs: Option<usize>,
    /// Writes `DIR/tunnel.csv` and `DIR/tunnel.json` (and `DIR/tunnel-strips.csv`).
    pub out: Option<PathBuf>,
    /// Also break the loads down by spanwise strip.
    pub strips: bool,
    /// Where the centre of mass would have to be to trim at this angle of attack, deg, for
    /// each of `heights_mm` (first, last, how many) it is moved up by.
    pub trim_at: Option<f64>,
    pub heights_mm: (f64, f64, usize),
}

/// The cycle means at one angle of attack (world frame = body frame: the robot is clamped
/// level).
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub aoa_deg: f64,
    /// Normal to the path, up.
    pub lift_n: f64,
    /// Along the path, forward: the wings' thrust less their drag.
    pub thrust_n: f64,
    /// Along the body's z and x axes.
    pub normal_force_n: f64,
    pub forward_force_n: f64,
    /// About the robot's centre of mass, nose-up positive.
    pub pitch_nm: f64,
    /// How far forward along the body axis the centre of mass would have to move for this
    /// angle to be the trim (negative: aft), mm: the moment about a point d ahead is
    /// M - d F_z.
    pub trim_shift_mm: f64,
    pub flap_frequency_hz: f64,
    pub cycles: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Tunnel {
    pub scene: String,
    pub speed_m_s: f64,
    /// The centre of mass behind the foremost point (d_c), mm.
    pub dc_mm: f64,
    pub weight_n: f64,
    pub points: Vec<Point>,
    /// Where the mean moment crosses zero, by linear interpolation; none if it does not in
    /// the range.
    pub trim_aoa_deg: Option<f64>,
    /// The two angles the stiffness and the margin are taken between: those either side of
    /// the trim, or the first and the last without one.
    pub slope_aoa_deg: [f64; 2],
    /// d(pitch moment)/d(angle of attack) at the trim (or over the whole range without one),
    /// N m/rad: negative is statically stable.
    pub pitch_stiffness_nm_per_rad: f64,
    /// The neutral point behind the centre of mass, mm (and in mean chords): positive is
    /// statically stable.
    pub static_margin_mm: f64,
    pub static_margin_cbar: f64,
    /// The neutral point behind the foremost point, mm.
    pub neutral_point_mm: f64,
    /// Every angle where the mean moment crosses zero, from the lowest.
    pub trims: Vec<Trim>,
    /// With `--trim-at`: where the centre of mass would have to be to trim at that angle.
    pub centre_of_mass_for_trim: Vec<CentreForTrim>,
    /// With `--strips`: each strip's share (both wings) of each point's loads, angle by angle.
    pub strips: Vec<StripShare>,
    /// Files written, relative to the output folder (none without `--out`).
    pub files: Vec<String>,
}

/// An angle of attack where the mean moment crosses zero (linear interpolation).
#[derive(Debug, Clone, Serialize)]
pub struct Trim {
    pub aoa_deg: f64,
    /// d(pitch moment)/d(angle of attack) between the points either side, N m/rad.
    pub pitch_stiffness_nm_per_rad: f64,
    /// A nose-up disturbance brings a nose-down moment: the stiffness is negative.
    pub stable: bool,
    /// The lift there, N: with the weight, whether the robot could glide at this speed.
    pub lift_n: f64,
}

/// One row of `--trim-at`: the robot's centre of mass moved up by `up_mm` and forward by
/// `forward_mm` (both in the body frame) trims it at `aoa_deg`, with that stiffness.
#[derive(Debug, Clone, Serialize)]
pub struct CentreForTrim {
    pub aoa_deg: f64,
    pub up_mm: f64,
    pub forward_mm: f64,
    pub pitch_stiffness_nm_per_rad: f64,
}

/// One spanwise strip's share, both wings summed, of the cycle means at one angle of attack:
/// the same samples and means as the [`Point`], so the shares add up to it.
#[derive(Debug, Clone, Serialize)]
pub struct StripShare {
    pub aoa_deg: f64,
    pub strip: usize,
    pub r_mm: f64,
    pub chord_mm: f64,
    /// Held on the frame by the hindwing's tie.
    pub tied: bool,
    /// Not a strip: the air's load that no strip carries (the body drag, the explicit added
    /// mass), numbered after the last strip, of no radius or chord.
    pub body: bool,
    /// Along the body's z and x axes.
    pub normal_force_n: f64,
    pub forward_force_n: f64,
    /// About the robot's centre of mass, nose-up positive.
    pub pitch_nm: f64,
}

/// `FIRST:LAST:N` given to the option `flag` (`--aoa` in degrees, `--heights-mm`).
pub fn parse_spaced(flag: &str, spec: &str) -> Result<(f64, f64, usize), Error> {
    let bad = || Error::Usage(format!("{flag} {spec}: expected FIRST:LAST:N"));
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let [lo, hi, n] = parts[..] else {
        return Err(bad());
    };
    let angle = |s: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(bad)
    };
    Ok((angle(lo)?, angle(hi)?, n.parse().map_err(|_| bad())?))
}

/// `n` values evenly spaced from `lo` to `hi`, for the option named `flag`.
fn spaced(flag: &str, (lo, hi, n): (f64, f64, usize)) -> Result<Vec<f64>, Error> {
    if n < 2 || !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Err(Error::Usage(format!(
            "{flag} {lo}:{hi}:{n}: needs a first value below the last and at least 2 points"
        )));
    }
    if n > super::sweep::MAX_RUNS {
        return Err(Error::Usage(format!(
            "{flag} {lo}:{hi}:{n}: more than the {} points a command plans",
            super::sweep::MAX_RUNS
        )));
    }
    Ok((0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect())
}

/// Runs the scene clamped at each angle of attack (in parallel) and reduces the runs.
pub fn run(opts: &TunnelOptions) -> Result<Tunnel, Error> {
    let angles = spaced("--aoa", opts.aoa_deg)?;
    let heights = match opts.trim_at {
        None => Vec::new(),
        Some(a) => {
            let (lo, hi, _) = opts.aoa_deg;
            // Points either side of it give the stiffness.
            if !(a > lo && a < hi) {
                return Err(Error::Usage(format!(
                    "--trim-at {a}: must lie inside the angles of --aoa, between {lo} and {hi} deg"
                )));
            }
            spaced("--heights-mm", opts.heights_mm)?
        }
    };
    if !(opts.speed.is_finite() && opts.speed >= 0.0) {
        return Err(Error::Usage(format!(
            "--speed {}: must be a speed of 0 m/s or more",
            Num(opts.speed)
        )));
    }
    if !(0.0..1.0).contains(&opts.settle) {
        return Err(Error::Usage(format!(
            "--settle {}: must be a share of the duration in [0, 1)",
            Num(opts.settle)
        )));
    }
    cli::check_jobs(opts.jobs)?;
    let winds: Vec<Wind> = angles.iter().map(|a| Wind::new(opts.speed, *a)).collect();
    let (m, runs) = clamped_points(opts, &winds)?;
    let (runs, shares): (Vec<Point>, Vec<Vec<StripShare>>) =
        runs.into_iter().map(|c| (c.point, c.strips)).unzip();
    let first = Simulation::new(&m).map_err(Error::sim(&m.name))?;
    let com = probe::centre_of_mass(&first.world);
    let mass = probe::mass(&first.world);
    let mut tunnel = reduce(&m, opts.speed, com.x, mass, runs);
    if let Some(a) = opts.trim_at {
        tunnel.centre_of_mass_for_trim = centre_for_trim(&tunnel.points, a, &heights)?;
    }
    tunnel.strips = shares.concat();
    if let Some(dir) = &opts.out {
        create_dir(dir)?;
        // Named before the JSON is made, so that it lists them too.
        let mut names = vec!["tunnel.csv", "tunnel.json"];
        if opts.strips {
            names.push("tunnel-strips.csv");
        }
        tunnel.files = names.iter().map(|n| n.to_string()).collect();
        let json = serde_json::to_string_pretty(&tunnel).expect("tunnel serializes");
        let mut texts = vec![csv(&tunnel), json];
        if opts.strips {
            texts.push(strips_csv(&tunnel));
        }
        for (name, text) in tunnel.files.iter().zip(texts) {
            let path = dir.join(name);
            write_atomic(&path, |f| f.write_all(text.as_bytes())).map_err(Error::file(&path))?;
        }
    }
    Ok(tunnel)
}

/// One clamped run's cycle means and, with `--strips`, its strips' shares.
#[derive(Debug, Clone)]
pub struct Clamped {
    pub point: Point,
    pub strips: Vec<StripShare>,
}

/// One clamped run's wind: its air speed (m/s) and angle of attack (deg), and the scene
/// changes of this run alone, after the options' own.
#[derive(Debug, Clone, Default)]
pub struct Wind {
    pub speed: f64,
    pub aoa_deg: f64,
    pub sets: Vec<String>,
}

impl Wind {
    pub fn new(speed: f64, aoa_deg: f64) -> Self {
        Wind {
            speed,
            aoa_deg,
            sets: Vec::new(),
        }
    }
}

/// The scene clamped in each of `winds`, in parallel: each run's cycle means and, with
/// `opts.strips`, its strips' shares; and the first wind's model. `opts.speed` is not used.
/// Every model is compiled before any runs, so bad input writes nothing.
pub fn clamped_points(
    opts: &TunnelOptions,
    winds: &[Wind],
) -> Result<(Model, Vec<Clamped>), Error> {
    let models = winds
        .iter()
        .map(|w| {
            let (s, c) = w.aoa_deg.to_radians().sin_cos();
            let mut sets = opts.sets.clone();
            sets.extend(w.sets.iter().cloned());
            sets.push("fuselage.clamped=true".into());
            sets.push(format!(
                "aero.wind_m_s=[{:e}, 0.0, {:e}]",
                -w.speed * c,
                w.speed * s
            ));
            cli::load_model(&opts.scene, &sets, opts.duration)
        })
        .collect::<Result<Vec<Model>, _>>()?;
    let pool = cli::thread_pool(opts.jobs)?;
    let runs = pool.install(|| {
        models
            .par_iter()
            .zip(winds)
            .map(|(m, w)| {
                let a = w.aoa_deg;
                let mut loads = Vec::new();
                let run = crate::sim::run_observed(m, |sim| {
                    if opts.strips {
                        loads.push((sim.t, strip_loads(&sim.world, &sim.aero)));
                    }
                })
                .map_err(|(_, source)| Error::Sim {
                    name: format!(
                        "{} in a {} m/s wind at {a} deg angle of attack",
                        m.name, w.speed
                    ),
                    source,
                    kept: Vec::new(),
                })?;
                let window = cycle_window(m, &run, a, opts.settle)?;
                let strips = if opts.strips {
                    strip_shares(m, &run, &loads, a, window)
                } else {
                    Vec::new()
                };
                Ok(Clamped {
                    point: point(&run, a, window),
                    strips,
                })
            })
            .collect::<Result<Vec<_>, Error>>()
    })?;
    let first = models
        .into_iter()
        .next()
        .ok_or_else(|| Error::Usage("no wind to run the clamped robot in".into()))?;
    Ok((first, runs))
}

/// The averaging window of one run: from the first stroke maximum after `settle` of the run
/// to the last, and the whole cycles between; with wings that do not flap (no turning point
/// after `settle`), from there to the end.
pub fn cycle_window(
    m: &Model,
    run: &Run,
    aoa_deg: f64,
    settle: f64,
) -> Result<(f64, f64, usize), Error> {
    let start = settle * m.sim.duration;
    let after: Vec<_> = run.extrema.iter().filter(|e| e.0 >= start).collect();
    let maxima: Vec<f64> = after.iter().filter(|e| e.2).map(|e| e.0).collect();
    match maxima.len() {
        _ if after.is_empty() => Ok((start, f64::INFINITY, 0)),
        0 | 1 => Err(Error::Failed(format!(
            "{} at {aoa_deg} deg: no whole stroke cycle after {start:.3} s: run longer",
            m.name
        ))),
        k => Ok((maxima[0], maxima[k - 1], k - 1)),
    }
}

/// The samples the means are taken over.
fn within(run: &Run, (t0, t1, _): (f64, f64, usize)) -> impl Iterator<Item = &Sample> {
    run.samples.iter().filter(move |s| s.t >= t0 && s.t < t1)
}

/// The cycle means of one run over its window ([`cycle_window`]).
pub fn point(run: &Run, aoa_deg: f64, window: (f64, f64, usize)) -> Point {
    let (t0, t1, cycles) = window;
    let within: Vec<_> = within(run, window).collect();
    let mean = |f: &dyn Fn(&Sample) -> f64| {
        within.iter().map(|s| f(s)).sum::<f64>() / within.len().max(1) as f64
    };
    let (fx, fz) = (mean(&|s| s.aero_force[0]), mean(&|s| s.aero_force[2]));
    let pitch_nm = mean(&|s| s.aero_pitch);
    let (sa, ca) = aoa_deg.to_radians().sin_cos();
    Point {
        aoa_deg,
        lift_n: fx * sa + fz * ca,
        thrust_n: fx * ca - fz * sa,
        normal_force_n: fz,
        forward_force_n: fx,
        pitch_nm,
        trim_shift_mm: pitch_nm / fz * 1e3,
        flap_frequency_hz: if cycles > 0 {
            cycles as f64 / (t1 - t0)
        } else {
            0.0
        },
        cycles,
    }
}

/// Each strip's (normal force, forward force, nose-up moment about the centre of mass), both
/// wings summed, from the aerodynamics stage's last forces; then the same of the air's load
/// that no strip carries (the body drag, the explicit added mass): the rest of the stage's
/// resultant.
fn strip_loads(world: &World, stage: &aero::Stage) -> Vec<[f64; 3]> {
    let rot = *world.bodies()[world.fuselage].rotation();
    let com = probe::centre_of_mass(world);
    let (x, z) = (rot * Vector::X, rot * Vector::Z);
    let share =
        |force: Vector, moment: Vector| [force.dot(z), force.dot(x), probe::nose_up(rot, moment)];
    let (mut rest_force, mut rest_moment) = stage.resultant(world, com);
    let mut loads: Vec<[f64; 3]> = (0..stage.strips[0].len())
        .map(|k| {
            let (force, moment) =
                stage
                    .strips
                    .iter()
                    .fold((Vector::ZERO, Vector::ZERO), |(f_sum, m_sum), wing| {
                        let f = &wing[k];
                        (f_sum + f.force(), m_sum + f.moment_about(com))
                    });
            rest_force -= force;
            rest_moment -= moment;
            share(force, moment)
        })
        .collect();
    loads.push(share(rest_force, rest_moment));
    loads
}

/// The strips' shares over the point's samples: the loads seen after the step that each
/// sample was taken at.
fn strip_shares(
    m: &Model,
    run: &Run,
    loads: &[(f64, Vec<[f64; 3]>)],
    aoa_deg: f64,
    window: (f64, f64, usize),
) -> Vec<StripShare> {
    let n = m.aero.strips.len();
    let mut sum = vec![[0.0; 3]; n + 1];
    let mut count = 0usize;
    for s in within(run, window) {
        let i = loads.partition_point(|(t, _)| *t < s.t);
        let (t, l) = &loads[i.min(loads.len() - 1)];
        debug_assert_eq!(*t, s.t, "a sample without its step's loads");
        for (acc, v) in sum.iter_mut().zip(l) {
            for c in 0..3 {
                acc[c] += v[c];
            }
        }
        count += 1;
    }
    let body = Strip {
        r: 0.0,
        chord: 0.0,
        dr: 0.0,
        tied: false,
        give_k: None,
    };
    m.aero
        .strips
        .iter()
        .chain(std::iter::once(&body))
        .zip(sum)
        .enumerate()
        .map(|(k, (strip, v))| {
            let mean = |c: usize| v[c] / count.max(1) as f64;
            StripShare {
                aoa_deg,
                strip: k,
                r_mm: strip.r * 1e3,
                chord_mm: strip.chord * 1e3,
                tied: strip.tied,
                body: k == n,
                normal_force_n: mean(0),
                forward_force_n: mean(1),
                pitch_nm: mean(2),
            }
        })
        .collect()
}

/// The nose-up moment about a point `up` above and `forward` ahead of the centre of mass
/// (body frame): M + up F_x - forward F_z. `trim_shift_mm` is its root with `up` = 0.
fn moment_about(p: &Point, up: f64, forward: f64) -> f64 {
    p.pitch_nm + up * p.forward_force_n - forward * p.normal_force_n
}

/// The moment, forward force and normal force at `aoa` (deg), linearly interpolated between
/// the points either side.
fn interpolated(points: &[Point], aoa: f64) -> [f64; 3] {
    let j = points
        .iter()
        .position(|p| p.aoa_deg >= aoa)
        .expect("the angle lies inside the points")
        .max(1);
    let (a, b) = (&points[j - 1], &points[j]);
    let t = (aoa - a.aoa_deg) / (b.aoa_deg - a.aoa_deg);
    let lerp = |f: fn(&Point) -> f64| f(a) + t * (f(b) - f(a));
    [
        lerp(|p| p.pitch_nm),
        lerp(|p| p.forward_force_n),
        lerp(|p| p.normal_force_n),
    ]
}

/// Where the centre of mass would have to be to trim at `aoa`: for each height it is moved
/// up by, the forward move that zeroes the moment there, and the stiffness that trim has,
/// from the points either side of `aoa` (its neighbours if it is one of them). The air does
/// not change: the robot is clamped, so its mass distribution does not move the wings.
fn centre_for_trim(
    points: &[Point],
    aoa: f64,
    heights_mm: &[f64],
) -> Result<Vec<CentreForTrim>, Error> {
    let [pitch, fx, fz] = interpolated(points, aoa);
    if fz.abs() < 1e-9 {
        return Err(Error::Failed(format!(
            "--trim-at {aoa}: the normal force there is zero, so no move along the body trims it"
        )));
    }
    let below = points.iter().rfind(|p| p.aoa_deg < aoa).expect("inside");
    let above = points.iter().find(|p| p.aoa_deg > aoa).expect("inside");
    let span = (above.aoa_deg - below.aoa_deg).to_radians();
    Ok(heights_mm
        .iter()
        .map(|&up_mm| {
            let up = up_mm * 1e-3;
            // Where M + up F_x - forward F_z, `moment_about` at `aoa`, is zero.
            let forward = (pitch + up * fx) / fz;
            CentreForTrim {
                aoa_deg: aoa,
                up_mm,
                forward_mm: forward * 1e3,
                pitch_stiffness_nm_per_rad: (moment_about(above, up, forward)
                    - moment_about(below, up, forward))
                    / span,
            }
        })
        .collect())
}

/// Trim and static margin from the points (ordered by angle). The neutral point lies where
/// the moment, transferred along the body's x axis, stops changing with the angle:
/// M_P = M - d F_z for a point d ahead of the centre of mass, so d = dM/dF_z.
pub fn reduce(m: &Model, speed: f64, com_x: f64, mass: f64, points: Vec<Point>) -> Tunnel {
    let stiffness =
        |a: &Point, b: &Point| (b.pitch_nm - a.pitch_nm) / (b.aoa_deg - a.aoa_deg).to_radians();
    let crossings: Vec<usize> = (0..points.len() - 1)
        .filter(|&k| (points[k].pitch_nm <= 0.0) != (points[k + 1].pitch_nm <= 0.0))
        .collect();
    let trims: Vec<Trim> = crossings
        .iter()
        .map(|&k| {
            let (a, b) = (&points[k], &points[k + 1]);
            let t = a.pitch_nm / (a.pitch_nm - b.pitch_nm);
            let k = stiffness(a, b);
            Trim {
                aoa_deg: a.aoa_deg + t * (b.aoa_deg - a.aoa_deg),
                pitch_stiffness_nm_per_rad: k,
                stable: k < 0.0,
                lift_n: a.lift_n + t * (b.lift_n - a.lift_n),
            }
        })
        .collect();
    // The margin at the first trim, or over the whole range without one.
    let (i, j) = match crossings.first() {
        Some(&k) => (k, k + 1),
        None => (0, points.len() - 1),
    };
    let (a, b) = (&points[i], &points[j]);
    let ahead = (b.pitch_nm - a.pitch_nm) / (b.normal_force_n - a.normal_force_n);
    let margin = -ahead;
    let nose = m.fuselage.nose_x;
    Tunnel {
        scene: m.name.clone(),
        speed_m_s: speed,
        dc_mm: (nose - com_x) * 1e3,
        weight_n: mass * m.sim.gravity,
        trim_aoa_deg: trims.first().map(|t| t.aoa_deg),
        slope_aoa_deg: [a.aoa_deg, b.aoa_deg],
        pitch_stiffness_nm_per_rad: stiffness(a, b),
        static_margin_mm: margin * 1e3,
        static_margin_cbar: margin / m.wing.cbar,
        neutral_point_mm: (nose - (com_x - margin)) * 1e3,
        points,
        trims,
        centre_of_mass_for_trim: Vec::new(),
        strips: Vec::new(),
        files: Vec::new(),
    }
}

/// `tunnel.csv`: one row per angle, the columns the [`Point`]'s fields.
pub fn csv(t: &Tunnel) -> String {
    records(&t.points)
}

/// `tunnel-strips.csv`: one row per angle and strip, the columns the [`StripShare`]'s fields.
pub fn strips_csv(t: &Tunnel) -> String {
    records(&t.strips)
}

/// Rows of records as CSV, headed by their field names.
fn records<T: Serialize>(rows: &[T]) -> String {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).expect("a record serializes");
    }
    String::from_utf8(w.into_inner().expect("written to memory")).expect("CSV is UTF-8")
}

pub fn table(t: &Tunnel) -> String {
    let mut s = format!(
        "{} in a {:.2} m/s wind, clamped level; cycle means; centre of mass {:.1} mm behind the foremost point, weight {:.4} N\n",
        t.scene, t.speed_m_s, t.dc_mm, t.weight_n
    );
    s += " aoa_deg   lift_n thrust_n  pitch_mnm  trim_shift_mm  flap_hz  cycles   (pitch: nose-up +; shift: centre of mass forward)\n";
    for p in &t.points {
        s += &format!(
            "{:8.2} {:8.4} {:8.4} {:10.3} {:14.1} {:8.2} {:7}\n",
            p.aoa_deg,
            p.lift_n,
            p.thrust_n,
            p.pitch_nm * 1e3,
            p.trim_shift_mm,
            p.flap_frequency_hz,
            p.cycles
        );
    }
    s += &match t.trim_aoa_deg {
        Some(a) => format!("trim at {a:.1} deg; "),
        None => "no trim in the range; ".into(),
    };
    s += &format!(
        "pitch stiffness {:+.2} mN m/rad ({}); neutral point {:.1} mm behind the foremost point, static margin {:+.1} mm ({:+.3} mean chords)\n",
        t.pitch_stiffness_nm_per_rad * 1e3,
        if t.pitch_stiffness_nm_per_rad < 0.0 {
            "statically stable"
        } else {
            "statically unstable"
        },
        t.neutral_point_mm,
        t.static_margin_mm,
        t.static_margin_cbar
    );
    if t.trims.len() > 1 {
        s += "every trim in the range:";
        for trim in &t.trims {
            s += &format!(
                " {:.1} deg ({}, {:+.2} mN m/rad, lift {:.4} N);",
                trim.aoa_deg,
                if trim.stable { "stable" } else { "unstable" },
                trim.pitch_stiffness_nm_per_rad * 1e3,
                trim.lift_n
            );
        }
        s.pop();
        s += "\n";
    }
    if let Some(first) = t.centre_of_mass_for_trim.first() {
        s += &format!(
            "where the centre of mass trims the robot at {:.1} deg (moved up, and forward; the stiffness of that trim)\n   up_mm  forward_mm  stiffness_mnm_per_rad\n",
            first.aoa_deg
        );
        for c in &t.centre_of_mass_for_trim {
            s += &format!(
                "{:8.1} {:11.1} {:22.2}\n",
                c.up_mm,
                c.forward_mm,
                c.pitch_stiffness_nm_per_rad * 1e3
            );
        }
    }
    if !t.strips.is_empty() {
        s += &strips_table(t);
    }
    s
}

/// Where along the span the moment's change comes from: each strip's change of normal force
/// and of moment between the two angles the margin is taken between, and the point its
/// change of normal force acts at, ahead of the centre of mass (dM / dF_z).
fn strips_table(t: &Tunnel) -> String {
    let [lo, hi] = t.slope_aoa_deg;
    let at = |a: f64| t.strips.iter().filter(move |p| p.aoa_deg == a);
    let total: f64 = at(hi)
        .zip(at(lo))
        .map(|(b, a)| b.normal_force_n - a.normal_force_n)
        .sum();
    let mut s = format!(
        "by strip, {lo} to {hi} deg (both wings): dF_z, its share, dM (nose-up +), and where dF_z acts, ahead of the centre of mass\n strip   r_mm chord_mm tied   dFz_mn  share  dM_mnm  ahead_mm\n"
    );
    for (b, a) in at(hi).zip(at(lo)) {
        let (dfz, dm) = (b.normal_force_n - a.normal_force_n, b.pitch_nm - a.pitch_nm);
        s += &format!(
            "{:>6} {:6.1} {:8.1} {:>4} {:8.2} {:5.1}% {:7.3} {:9.1}\n",
            if b.body {
                "body".to_string()
            } else {
                b.strip.to_string()
            },
            b.r_mm,
            b.chord_mm,
            if b.tied { "yes" } else { "" },
            dfz * 1e3,
            100.0 * dfz / total,
            dm * 1e3,
            dm / dfz * 1e3
        );
    }
    s
}
