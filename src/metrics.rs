//! Metrics: the numbers a run is summarised by, reduced from its samples.

use crate::model::Model;
use crate::probe::Sample;
use crate::sim::Run;
use serde::Serialize;

/// Summary of a bench run. Angles in degrees and times in seconds, as the names say.
#[derive(Debug, Clone, Serialize)]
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
    pub steps: usize,
    pub sim_time_s: f64,
    pub wall_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
}

/// Whether the middle of three successive values is a turning point: `Some(true)` for a
/// maximum, `Some(false)` for a minimum.
pub fn turning_point(before: f64, at: f64, after: f64) -> Option<bool> {
    if at >= before && at > after {
        Some(true)
    } else if at <= before && at < after {
        Some(false)
    } else {
        None
    }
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
    Metrics {
        scene: model.name.clone(),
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
        real_time_factor: last.t / wall_s.max(1e-12),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strokes_of_a_known_wave() {
        // theta = sin(2 pi 5 t): maxima 1, minima -1, strokes 0.1 s each.
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * 5.0 * t).sin())
            .collect();
        let turning: Vec<(f64, f64, bool)> = (1..y.len() - 1)
            .filter_map(|i| turning_point(y[i - 1], y[i], y[i + 1]).map(|m| (t[i], y[i], m)))
            .collect();
        let (up, down, ds, us) = stroke_stats(&turning);
        assert!((up - 1.0).abs() < 1e-4 && (down + 1.0).abs() < 1e-4);
        assert!(
            (ds - 0.1).abs() < 1e-5 && (us - 0.1).abs() < 1e-5,
            "{ds} {us}"
        );
    }
}
