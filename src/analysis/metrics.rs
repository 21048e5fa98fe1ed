//! Metrics: the numbers a run is summarised by, reduced from its samples.

use super::flight::{curve_windows, FlightMetrics, Trajectory};
use super::signal;
use crate::model::Model;
use crate::sim::ground::FlightEnd;
use crate::sim::probe::Sample;
use crate::sim::Run;
use serde::Serialize;

/// Summary of a bench run. Angles in degrees and times in seconds, as the names say.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Metrics {
    pub scene: String,
    /// Crank revolutions (= wing beats) per second over the last second.
    pub flap_frequency_hz: f64,
    /// Mean of the wing-base angle's maxima over the last second.
    pub stroke_up_deg: f64,
    /// Mean of its minima over the last second.
    pub stroke_down_deg: f64,
    /// Mean time from a maximum to the next minimum over the last second.
    pub downstroke_s: f64,
    pub upstroke_s: f64,
    /// Half the peak-to-peak swing of theta_D over the last second (0 without undulation).
    pub abdomen_amplitude_deg: f64,
    pub turns_used: f64,
    pub loop_drift_max_m: f64,
    /// Largest left-right difference of theta_A over the run.
    pub wing_asymmetry_max_deg: f64,
    /// The paper's lift and drag (Eqs. 13-14 summed over strips and both wings), time means.
    pub mean_lift_n: f64,
    pub mean_drag_n: f64,
    /// Mean of the air's total force on both wings along the body's z (up) and x (forward).
    pub mean_vertical_force_n: f64,
    pub mean_thrust_n: f64,
    /// Mean lift of the left wing over the right's, minus one.
    pub lift_asymmetry_pct: f64,
    /// Mean lift against the scene's baseline (`baseline = "..."`), percent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_gain_pct: Option<f64>,
    /// Why there is no `lift_gain_pct` although the scene names a baseline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_gain_unavailable: Option<String>,
    /// Half the peak-to-peak of the paper's Eq. (23) moments: total, drag and abdomen parts.
    pub pitch_moment_amplitude_nm: f64,
    pub pitch_moment_drag_amplitude_nm: f64,
    pub pitch_moment_abdomen_amplitude_nm: f64,
    /// Half the peak-to-peak of the air's own pitching moment about the centre of mass.
    pub aero_pitch_amplitude_nm: f64,
    /// Geometric angle of attack at R2 as theta_A passes mid-stroke, both ways, both wings.
    pub angle_of_attack_mid_deg: f64,
    pub reynolds: f64,
    /// Free flight only: the flight's metrics and how it ended.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub flight: Option<FlightMetrics>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flight_end: Option<String>,
    /// The crank stalled or barely turned in the window: the stroke metrics (frequency, stroke
    /// angles and times, angle of attack) are NaN rather than read from its jitter, and
    /// `stall` says when, where and why.
    pub stalled: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall: Option<Stall>,
    pub steps: usize,
    pub sim_time_s: f64,
    pub wall_s: f64,
    /// Simulated seconds per wall-clock second, the hand's throw before the let-go included.
    pub real_time_factor: f64,
}

/// When and where the crank stalled, and by which test.
#[derive(Debug, Clone, Serialize)]
pub struct Stall {
    /// From when the crank turned less than [`STOPPED_TURNS`] until the window's end (or the
    /// stop's start), s.
    pub t_s: f64,
    pub crank_deg: f64,
    pub reason: String,
}

/// Fewer whole crank turns (strokes) than this over the metrics window, and there is no stroke
/// to measure.
pub const MIN_STROKES: f64 = 2.0;
/// A crank that turns less than this (in turns) over a stretch has stopped there.
pub const STOPPED_TURNS: f64 = 0.125;
/// The shortest window the stroke count is judged on: a mechanism that works makes two
/// strokes in it (the BRB flaps at 5-14 Hz), a flight that ends sooner is merely short.
pub const MIN_STALL_WINDOW_S: f64 = 0.5;

/// Whether the crank stalled in the window `tail`: fewer than [`MIN_STROKES`] turns over a
/// window of at least [`MIN_STALL_WINDOW_S`], or a stop (less than [`STOPPED_TURNS`]) longer
/// than the window's mean stroke period.
pub fn stall(tail: &[&Sample]) -> Option<Stall> {
    let (first, last) = (tail.first()?, tail.last()?);
    let span = last.t - first.t;
    let turns = (last.crank - first.crank) / std::f64::consts::TAU;
    let stop = std::f64::consts::TAU * STOPPED_TURNS;
    if span >= MIN_STALL_WINDOW_S && turns.abs() < MIN_STROKES {
        let onset = tail
            .iter()
            .find(|s| (last.crank - s.crank).abs() < stop)
            .unwrap_or(last);
        return Some(Stall {
            t_s: onset.t,
            crank_deg: onset.crank.to_degrees(),
            reason: format!(
                "the crank turned {turns:.2} times in {span:.2} s, fewer than {MIN_STROKES} strokes"
            ),
        });
    }
    if turns.abs() < MIN_STROKES {
        return None;
    }
    // The longest stretch over which the crank turned less than a stop.
    let period = span / turns.abs();
    let mut j = 0;
    let mut longest = (0.0, 0usize);
    for i in 0..tail.len() {
        j = j.max(i);
        while j + 1 < tail.len() && (tail[j + 1].crank - tail[i].crank).abs() < stop {
            j += 1;
        }
        let d = tail[j].t - tail[i].t;
        if d > longest.0 {
            longest = (d, i);
        }
    }
    let (d, i) = longest;
    (d > period).then(|| Stall {
        t_s: tail[i].t,
        crank_deg: tail[i].crank.to_degrees(),
        reason: format!(
            "the crank stopped for {d:.3} s, longer than a stroke period ({period:.3} s)"
        ),
    })
}

/// Stroke statistics from turning points (t, theta, is_max).
pub fn stroke_stats(ex: &[(f64, f64, bool)]) -> (f64, f64, f64, f64) {
    let mean = |v: Vec<f64>| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let maxima: Vec<f64> = ex.iter().filter(|e| e.2).map(|e| e.1).collect();
    let minima: Vec<f64> = ex.iter().filter(|e| !e.2).map(|e| e.1).collect();
    let mut down = Vec::new();
    let mut up = Vec::new();
    for w in ex.windows(2) {
        match (w[0].2, w[1].2) {
            (true, false) => down.push(w[1].0 - w[0].0),
            (false, true) => up.push(w[1].0 - w[0].0),
            _ => {}
        }
    }
    (mean(maxima), mean(minima), mean(down), mean(up))
}

/// Bench metrics over the last `window` seconds of a run.
pub fn bench(model: &Model, run: &Run, window: f64, wall_s: f64) -> Metrics {
    let samples = &run.samples;
    let steps = run.steps;
    let last = samples.last().copied().unwrap_or_default();
    let start = last.t - window;
    let tail: Vec<&Sample> = samples.iter().filter(|s| s.t >= start - 1e-12).collect();
    let first = tail.first().copied().copied().unwrap_or_default();
    let span = (last.t - first.t).max(f64::MIN_POSITIVE);
    let turning: Vec<(f64, f64, bool)> = run
        .extrema
        .iter()
        .copied()
        .filter(|e| e.0 >= first.t)
        .collect();
    let (up, down, downstroke, upstroke) = stroke_stats(&turning);
    let (dmin, dmax) = tail
        .iter()
        .map(|s| s.theta_d)
        .filter(|d| d.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        });
    let mean = |f: &dyn Fn(&Sample) -> f64| {
        tail.iter().map(|s| f(s)).sum::<f64>() / tail.len().max(1) as f64
    };
    let half_swing = |f: &dyn Fn(&Sample) -> f64| {
        let (lo, hi) = tail
            .iter()
            .map(|s| f(s))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if hi >= lo {
            0.5 * (hi - lo)
        } else {
            0.0
        }
    };
    let lift_left = mean(&|s| s.lift_n[0]);
    let lift_right = mean(&|s| s.lift_n[1]);
    let mut m = Metrics {
        scene: model.name.clone(),
        mean_lift_n: lift_left + lift_right,
        mean_drag_n: mean(&|s| s.drag_n[0] + s.drag_n[1]),
        mean_vertical_force_n: mean(&|s| s.aero_force[2]),
        mean_thrust_n: mean(&|s| s.aero_force[0]),
        // No lift on the right, no ratio: NaN (empty in a CSV, null in JSON).
        lift_asymmetry_pct: if lift_right > 0.0 {
            100.0 * (lift_left / lift_right - 1.0)
        } else {
            f64::NAN
        },
        lift_gain_pct: None,
        lift_gain_unavailable: None,
        pitch_moment_amplitude_nm: half_swing(&|s| s.m_total),
        pitch_moment_drag_amplitude_nm: half_swing(&|s| s.m_drag),
        pitch_moment_abdomen_amplitude_nm: half_swing(&|s| s.m_abdomen),
        aero_pitch_amplitude_nm: half_swing(&|s| s.aero_pitch),
        angle_of_attack_mid_deg: aoa_mid(&tail, 0.5 * (up + down)).to_degrees(),
        reynolds: last.reynolds,
        flight: (!model.fuselage.clamped).then(|| flight_metrics(model, run)),
        stalled: false,
        stall: None,
        flight_end: run.end.as_ref().map(|e| match e {
            FlightEnd::Ground { t, part } => {
                format!("{part} touched the floor at {t:.3} s")
            }
            FlightEnd::Arena { t } => format!("left the arena at {t:.3} s"),
        }),
        flap_frequency_hz: (last.crank - first.crank) / std::f64::consts::TAU / span,
        stroke_up_deg: up.to_degrees(),
        stroke_down_deg: down.to_degrees(),
        downstroke_s: downstroke,
        upstroke_s: upstroke,
        abdomen_amplitude_deg: if dmax >= dmin {
            0.5 * (dmax - dmin).to_degrees()
        } else {
            0.0
        },
        turns_used: model.band.turns_wound - last.turns_left,
        loop_drift_max_m: samples.iter().map(|s| s.loop_drift).fold(0.0, f64::max),
        wing_asymmetry_max_deg: samples
            .iter()
            .map(|s| (s.theta_a[0] - s.theta_a[1]).abs())
            .fold(0.0, f64::max)
            .to_degrees(),
        steps,
        sim_time_s: last.t,
        wall_s,
        real_time_factor: run.simulated_s() / wall_s.max(1e-12),
    };
    if let Some(stall) = stall(&tail) {
        for v in [
            &mut m.flap_frequency_hz,
            &mut m.stroke_up_deg,
            &mut m.stroke_down_deg,
            &mut m.downstroke_s,
            &mut m.upstroke_s,
            &mut m.angle_of_attack_mid_deg,
        ] {
            *v = f64::NAN;
        }
        m.stalled = true;
        m.stall = Some(stall);
    }
    m
}

/// A simulated flight's metrics ([`Trajectory::metrics`]). Held to a trial's pitch (`brb validate
/// --hold-pitch`) the body barely rocks and the pitch band's beats are the servo's residual,
/// so a held flight's flapping frequencies are its strokes' ([`stroke_frequencies`]).
pub fn flight_metrics(model: &Model, run: &Run) -> FlightMetrics {
    let mut m = Trajectory::of_samples(&run.samples).metrics();
    if model.flight.pitch_hold.is_some() {
        [m.flap_frequency_early_hz, m.flap_frequency_late_hz] = stroke_frequencies(run);
    }
    m
}

/// The flapping frequency from the strokes' maxima over the first and the last third of a
/// run (the thirds the metrics' early and late frequencies take).
pub fn stroke_frequencies(run: &Run) -> [f64; 2] {
    let end = run.samples.last().map_or(0.0, |s| s.t);
    [
        stroke_rate(run, 0.0, end / 3.0),
        stroke_rate(run, end - end / 3.0, end),
    ]
}

/// The strokes' flapping frequency in the windows of the flapping-frequency curve
/// ([`Trajectory::flap_frequency_curve`]) over a run from its release: (window centre, Hz).
/// What a held flight's curve is, its pitch band being the servo's residual.
pub fn stroke_frequency_curve(run: &Run, window: f64, step: f64) -> Vec<(f64, f64)> {
    let end = run.samples.last().map_or(0.0, |s| s.t);
    curve_windows(0.0, end, window, step)
        .map(|from| (from + 0.5 * window, stroke_rate(run, from, from + window)))
        .collect()
}

/// Stroke maxima a second between `from` and `to`; NaN with fewer than two.
fn stroke_rate(run: &Run, from: f64, to: f64) -> f64 {
    let maxima: Vec<f64> = run
        .extrema
        .iter()
        .filter(|(t, _, is_max)| *is_max && *t >= from && *t <= to)
        .map(|e| e.0)
        .collect();
    signal::rate(&maxima).unwrap_or(f64::NAN)
}

/// Mean angle of attack at R2 where the mean theta_A crosses `mid`, interpolated between
/// samples; NaN if it never does.
fn aoa_mid(tail: &[&Sample], mid: f64) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for w in tail.windows(2) {
        let (a0, a1) = (w[0].mean_theta_a() - mid, w[1].mean_theta_a() - mid);
        if a0 == a1 || a0.signum() == a1.signum() {
            continue;
        }
        let f = a0 / (a0 - a1);
        for side in 0..2 {
            sum += w[0].aoa_r2[side] + f * (w[1].aoa_r2[side] - w[0].aoa_r2[side]);
            n += 1;
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::turning::{TurningPoints, TURNING_BAND};

    #[test]
    fn strokes_of_a_known_wave() {
        // theta = sin(2 pi 5 t): maxima 1, minima -1, strokes 0.1 s each.
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * 5.0 * t).sin())
            .collect();
        let turning: Vec<(f64, f64, bool)> = TurningPoints::of(&t, &y, TURNING_BAND)
            .iter()
            .map(|p| (p.t, p.theta, p.is_max))
            .collect();
        let (up, down, ds, us) = stroke_stats(&turning);
        assert!((up - 1.0).abs() < 1e-4 && (down + 1.0).abs() < 1e-4);
        assert!(
            (ds - 0.1).abs() < 1e-5 && (us - 0.1).abs() < 1e-5,
            "{ds} {us}"
        );
    }

    #[test]
    fn a_wobble_inside_the_band_is_no_turning_point() {
        // Down from the start, a 1-degree wobble on the way, a minimum, up to a maximum.
        let deg = TURNING_BAND.to_degrees();
        let y = [
            50.0,
            30.0,
            10.0,
            10.0 + 0.5 * deg,
            -20.0,
            -36.0,
            -30.0,
            0.0,
            49.0,
            40.0,
        ]
        .map(f64::to_radians);
        let t: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
        let found = TurningPoints::of(&t, &y, TURNING_BAND);
        let want = [(5.0, -36.0, false), (8.0, 49.0, true)];
        assert_eq!(found.len(), want.len(), "{found:?}");
        for (f, (t, theta, is_max)) in found.iter().zip(want) {
            assert_eq!((f.t, f.is_max), (t, is_max));
            assert!((f.theta - f64::to_radians(theta)).abs() < 1e-12);
        }
    }
}
