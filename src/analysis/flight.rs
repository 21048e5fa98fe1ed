//! The flight metrics, computed the same way from a simulation and from a motion-capture
//! trial so that the two compare one to one.

use super::signal;
use crate::model::frames;
use crate::rapier::prelude::Vector;
use crate::sim::Sample;
use serde::Serialize;

/// A flight as the metrics see it: times, centre-of-mass positions and pitch, the signals
/// that a simulation and a motion-capture trial both have.
pub struct Track<'a> {
    pub t: &'a [f64],
    pub pos: &'a [[f64; 3]],
    pub pitch: &'a [f64],
}

/// A flight's time series, owned: time from release, position, velocity (world frame) and
/// roll, pitch, yaw (the motion-capture convention), for a simulation or a trial alike.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub pos: Vec<[f64; 3]>,
    pub vel: Vec<[f64; 3]>,
    pub rpy: Vec<[f64; 3]>,
}

impl Trajectory {
    /// A simulated flight: its samples (released at t = 0).
    pub fn of_samples(samples: &[Sample]) -> Self {
        Trajectory {
            t: samples.iter().map(|s| s.t).collect(),
            pos: samples.iter().map(|s| s.com).collect(),
            vel: samples.iter().map(|s| s.com_vel).collect(),
            rpy: samples.iter().map(|s| s.rpy).collect(),
        }
    }

    fn pitch(&self) -> Vec<f64> {
        self.rpy.iter().map(|r| r[1]).collect()
    }

    /// The metrics see these signals.
    pub fn track<'a>(&'a self, pitch: &'a [f64]) -> Track<'a> {
        Track {
            t: &self.t,
            pos: &self.pos,
            pitch,
        }
    }

    pub fn metrics(&self) -> FlightMetrics {
        FlightMetrics::of(&self.track(&self.pitch()))
    }

    /// Forward speed (m/s, along x), climb rate (m/s) and pitch rate (rad/s, nose-up
    /// negative) over the window `[t - w/2, t + w/2]`, from the positions and the pitch at its
    /// ends: over one wing beat, the motion that the flapping does not undo. None where the
    /// window leaves the flight.
    pub fn mean_motion(&self, t: f64, w: f64) -> Option<[f64; 3]> {
        let (a, b) = (t - 0.5 * w, t + 0.5 * w);
        let n = self.t.len();
        if n < 2 || a < self.t[0] || b > self.t[n - 1] {
            return None;
        }
        let (i, j) = (self.nearest(a), self.nearest(b));
        let dt = self.t[j] - self.t[i];
        (dt > 0.0).then(|| {
            [
                (self.pos[j][0] - self.pos[i][0]) / dt,
                (self.pos[j][2] - self.pos[i][2]) / dt,
                (self.rpy[j][1] - self.rpy[i][1]) / dt,
            ]
        })
    }

    /// Roll, pitch and yaw against the flight path, unwrapped ([`frames::path_attitude`]),
    /// from the attitude and the velocity: continuous through a tumble.
    pub fn attitude(&self) -> Vec<[f64; 3]> {
        let rot: Vec<_> = self
            .rpy
            .iter()
            .map(|r| frames::rotation_of_rpy(*r))
            .collect();
        frames::path_attitude(&rot, &self.vel)
    }

    /// The sample nearest to time `x` (the flight has at least one).
    fn nearest(&self, x: f64) -> usize {
        let n = self.t.len();
        let i = self.t.partition_point(|t| *t < x).min(n - 1);
        if i > 0 && x - self.t[i - 1] < self.t[i] - x {
            i - 1
        } else {
            i
        }
    }

    /// The state at `t`: height and pitch there, and the motion over the window `w` about it
    /// ([`Trajectory::mean_motion`]); a thrown robot's as the hand lets it go. None where the
    /// window leaves the flight.
    pub fn let_go(&self, t: f64, w: f64) -> Option<LetGo> {
        let [forward, climb, pitch_rate] = self.mean_motion(t, w)?;
        let i = self.nearest(t);
        Some(LetGo {
            t_s: t,
            height_m: self.pos[i][2],
            forward_speed_mps: forward,
            climb_mps: climb,
            pitch_deg: self.rpy[i][1].to_degrees(),
            pitch_rate_deg_s: pitch_rate.to_degrees(),
        })
    }

    /// The two samples around time `t`, to interpolate between: the index `j` of the later
    /// one (at least 1) and how far `t` lies from sample `j - 1` towards `j`, in [0, 1] (times
    /// outside the flight are held at its ends). `None` with fewer than two samples.
    pub fn bracket(&self, t: f64) -> Option<(usize, f64)> {
        signal::bracket(&self.t, t)
    }

    /// The flight from time `t` on, its clock and its horizontal position starting there at
    /// zero (its height kept): a trial from the hand's let-go, to set beside a simulation
    /// released in that state.
    pub fn from(&self, t: f64) -> Trajectory {
        let i = self.t.partition_point(|s| *s < t);
        let Some(&t0) = self.t.get(i) else {
            return Trajectory::default();
        };
        let [x0, y0, _] = self.pos[i];
        Trajectory {
            t: self.t[i..].iter().map(|s| s - t0).collect(),
            pos: self.pos[i..]
                .iter()
                .map(|p| [p[0] - x0, p[1] - y0, p[2]])
                .collect(),
            vel: self.vel[i..].to_vec(),
            rpy: self.rpy[i..].to_vec(),
        }
    }

    /// The flapping frequency over the flight (see [`flap_frequency_curve`]).
    pub fn flap_frequency_curve(&self, window: f64, step: f64) -> Vec<(f64, f64)> {
        flap_frequency_curve(&self.track(&self.pitch()), window, step)
    }

    /// The mean air load between `from` and `to` (s), from the motion alone: with `mass`
    /// (kg) and `gravity` (m/s^2), F = m (a - g), a the second derivative of the least-squares
    /// parabola through each coordinate of the position. It is resolved against the path
    /// at the window's centre. For a trial the position is the tracked body's origin, not the
    /// centre of mass: the difference, the body's angular acceleration times the offset, is
    /// about 1 mN over a window of a few wing beats (pitch changing 8 deg in 0.5 s, 5 cm).
    /// None where the window leaves the flight, holds fewer than 10 samples or has no path.
    pub fn loads(&self, from: f64, to: f64, mass: f64, gravity: f64) -> Option<WindowLoads> {
        let n = self.t.len();
        if n < 2 || from < self.t[0] || to > self.t[n - 1] || to <= from {
            return None;
        }
        let (a, b) = (
            self.t.partition_point(|t| *t < from),
            self.t.partition_point(|t| *t <= to),
        );
        if b - a < 10 {
            return None;
        }
        let tc = 0.5 * (from + to);
        let t = &self.t[a..b];
        let mut vel = Vector::ZERO;
        let mut acc = Vector::ZERO;
        for c in 0..3 {
            let x: Vec<f64> = self.pos[a..b].iter().map(|p| p[c]).collect();
            let [_, rate, half_acc] = signal::parabola(t, &x, tc)?;
            vel[c] = rate;
            acc[c] = 2.0 * half_acc;
        }
        let force = mass * (acc + gravity * Vector::Z);
        let speed = vel.length();
        if speed < 1e-9 {
            return None;
        }
        let horizontal = vel.x.hypot(vel.y);
        // Along the path; up, normal to it in the vertical plane through it; and to the side.
        let along = vel / speed;
        let up = (Vector::Z - along * along.z).normalize();
        let side = along.cross(up);
        let pitch = self.rpy[a..b].iter().map(|r| r[1]).sum::<f64>() / (b - a) as f64;
        let path = (-vel.z).atan2(horizontal);
        Some(WindowLoads {
            from_s: from,
            to_s: to,
            speed_mps: speed,
            path_deg: path.to_degrees(),
            pitch_deg: pitch.to_degrees(),
            // The body's x axis stands -pitch above the horizontal, the path -path.
            aoa_deg: (path - pitch).to_degrees(),
            lift_n: force.dot(up),
            thrust_n: force.dot(along),
            side_n: force.dot(side),
        })
    }

    /// Wing beats per second between `from` and `to` (s), from the pitch band.
    pub fn flap_frequency_between(&self, from: f64, to: f64) -> f64 {
        let pitch = self.pitch();
        let track = self.track(&pitch);
        beats(&track, &pitch_band(&track), from, to)
    }

    /// The pitch oscillation over the flight (see [`pitch_osc_curve`]).
    pub fn pitch_osc_curve(&self, window: f64, step: f64) -> Vec<(f64, f64)> {
        pitch_osc_curve(&self.track(&self.pitch()), window, step)
    }
}

/// The band of pitch that the wing beats drive, Hz: the trials beat at 5.5-7.5 Hz.
pub const PITCH_BAND_HZ: (f64, f64) = (4.0, 20.0);

/// The pitch (degrees) in [`PITCH_BAND_HZ`], a 2nd-order Butterworth band-pass run forwards
/// and backwards, so without phase lag.
fn pitch_band(track: &Track) -> Vec<f64> {
    let Some(fs) = signal::rate(track.t) else {
        // A single sample, or none, holds no beat.
        return vec![0.0; track.t.len()];
    };
    let pitch_deg: Vec<f64> = track.pitch.iter().map(|p| p.to_degrees()).collect();
    let (lo, hi) = PITCH_BAND_HZ;
    signal::band_pass(&pitch_deg, fs, lo, hi)
}

/// Wing beats per second between times `from` and `to`: the fundamental of the pitch band
/// within the band. The crank is not used although a simulation knows it: a trial does not,
/// and the two must be measured alike (`tests/flight.rs` checks the estimate against a
/// simulated flight's crank).
fn beats(track: &Track, band: &[f64], from: f64, to: f64) -> f64 {
    let n = track.t.len();
    let a = track.t.partition_point(|t| *t < from).min(n - 1);
    let b = track.t.partition_point(|t| *t < to).min(n - 1);
    let (lo, hi) = PITCH_BAND_HZ;
    signal::fundamental_frequency(&track.t[a..=b], &band[a..=b], lo, hi)
}

/// The curves over the flight (`brb validate`, and the plots of `compare` and `validate`):
/// windows of this many seconds ...
pub const CURVE_WINDOW_S: f64 = 0.5;
/// ... every this many.
pub const CURVE_STEP_S: f64 = 0.1;

/// The root mean square of `values`.
fn rms(values: &[f64]) -> f64 {
    (values.iter().map(|v| v * v).sum::<f64>() / values.len().max(1) as f64).sqrt()
}

/// Sliding windows of `window` seconds every `step` seconds over the flight, each measured on
/// the pitch band by `measure(band, from, to)`: (window centre, value). Windows lie wholly
/// inside the flight; the band is filtered over the whole flight, as for the metrics.
fn windowed(
    track: &Track,
    window: f64,
    step: f64,
    measure: impl Fn(&[f64], f64, f64) -> f64,
) -> Vec<(f64, f64)> {
    let n = track.t.len();
    if n < 2 {
        return Vec::new();
    }
    let band = pitch_band(track);
    curve_windows(track.t[0], track.t[n - 1], window, step)
        .map(|from| (from + 0.5 * window, measure(&band, from, from + window)))
        .collect()
}

/// The starts of the sliding windows of `window` seconds every `step` seconds that lie wholly
/// inside `[t0, t1]`: the grid of every curve a flight is compared by.
pub fn curve_windows(t0: f64, t1: f64, window: f64, step: f64) -> impl Iterator<Item = f64> {
    let count = if t1 - t0 < window {
        0
    } else {
        ((t1 - t0 - window) / step + 1e-9).floor() as usize + 1
    };
    (0..count).map(move |i| t0 + i as f64 * step)
}

/// The flapping frequency in sliding windows: (window centre, Hz).
pub fn flap_frequency_curve(track: &Track, window: f64, step: f64) -> Vec<(f64, f64)> {
    windowed(track, window, step, |band, from, to| {
        beats(track, band, from, to)
    })
}

/// The RMS of the pitch band in sliding windows: (window centre, deg). The whole flight's
/// `pitch_osc_rms_deg` mixes the wing beats' oscillation with any tumble; window by window
/// the two are apart.
pub fn pitch_osc_curve(track: &Track, window: f64, step: f64) -> Vec<(f64, f64)> {
    windowed(track, window, step, |band, from, to| {
        let a = track.t.partition_point(|t| *t < from);
        let b = track.t.partition_point(|t| *t < to);
        rms(&band[a..b])
    })
}

/// The mean air load over a stretch of flight, measured from the motion
/// ([`Trajectory::loads`]), in the terms of `brb tunnel`: lift normal to the path, thrust
/// along it, at the angle of attack between the body's x axis and the path.
#[derive(Debug, Clone, Serialize)]
pub struct WindowLoads {
    pub from_s: f64,
    pub to_s: f64,
    pub speed_mps: f64,
    /// The path's descent below the horizontal, deg.
    pub path_deg: f64,
    /// Mean pitch, nose-up negative (the motion-capture convention).
    pub pitch_deg: f64,
    pub aoa_deg: f64,
    /// Normal to the path, in the vertical plane through it, up.
    pub lift_n: f64,
    /// Along the path, forward: thrust less drag.
    pub thrust_n: f64,
    /// Normal to both: what turns the path.
    pub side_n: f64,
}

/// A flight's state at one instant, in the scene's release terms (`flight.release_*`): height
/// of the tracked body, forward (world x) and vertical speed, pitch and pitch rate with the
/// motion-capture sign (negative = nose up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LetGo {
    pub t_s: f64,
    pub height_m: f64,
    pub forward_speed_mps: f64,
    pub climb_mps: f64,
    pub pitch_deg: f64,
    pub pitch_rate_deg_s: f64,
}

/// Flight metrics: the same for a simulation and a motion-capture trial.
#[derive(Debug, Clone, Default, Serialize)]
pub struct FlightMetrics {
    pub airborne_s: f64,
    pub forward_distance_m: f64,
    pub mean_forward_speed_mps: f64,
    pub sink_rate_mps: f64,
    pub pitch_mean_deg: f64,
    /// RMS of pitch in the 4-20 Hz band (see `pitch_band`).
    pub pitch_osc_rms_deg: f64,
    /// Largest nose-down excursion from the release pitch within 0.5 s of release.
    pub nose_down_swing_deg: f64,
    /// Wing beats per second over the first and the last third of the flight, from the pitch
    /// oscillation that each beat drives.
    pub flap_frequency_early_hz: f64,
    pub flap_frequency_late_hz: f64,
}

impl FlightMetrics {
    /// The metrics as (name, value), in the order of the struct (the JSON keys).
    pub fn fields(&self) -> [(&'static str, f64); 9] {
        [
            ("airborne_s", self.airborne_s),
            ("forward_distance_m", self.forward_distance_m),
            ("mean_forward_speed_mps", self.mean_forward_speed_mps),
            ("sink_rate_mps", self.sink_rate_mps),
            ("pitch_mean_deg", self.pitch_mean_deg),
            ("pitch_osc_rms_deg", self.pitch_osc_rms_deg),
            ("nose_down_swing_deg", self.nose_down_swing_deg),
            ("flap_frequency_early_hz", self.flap_frequency_early_hz),
            ("flap_frequency_late_hz", self.flap_frequency_late_hz),
        ]
    }

    pub fn of(track: &Track) -> Self {
        let n = track.t.len();
        if n < 2 {
            return FlightMetrics::default();
        }
        let (t0, t1) = (track.t[0], track.t[n - 1]);
        let airborne = t1 - t0;
        let dx = track.pos[n - 1][0] - track.pos[0][0];
        let dz = track.pos[n - 1][2] - track.pos[0][2];
        let pitch_deg: Vec<f64> = track.pitch.iter().map(|p| p.to_degrees()).collect();
        let band = pitch_band(track);
        let swing = track
            .t
            .iter()
            .zip(&pitch_deg)
            .take_while(|(t, _)| **t - t0 <= 0.5)
            .map(|(_, p)| p - pitch_deg[0])
            .fold(0.0, f64::max);
        FlightMetrics {
            airborne_s: airborne,
            forward_distance_m: dx,
            mean_forward_speed_mps: dx / airborne,
            sink_rate_mps: -dz / airborne,
            pitch_mean_deg: pitch_deg.iter().sum::<f64>() / n as f64,
            pitch_osc_rms_deg: rms(&band),
            nose_down_swing_deg: swing,
            flap_frequency_early_hz: beats(track, &band, t0, t0 + airborne / 3.0),
            flap_frequency_late_hz: beats(track, &band, t1 - airborne / 3.0, t1),
        }
    }
}
