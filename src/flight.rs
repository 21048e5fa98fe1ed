//! Free flight: release, the end of a flight (first contact with the floor, or leaving the
//! tracked volume), and the flight metrics, computed the same way from a simulation and from a
//! motion-capture trial so that the two compare one to one.

use crate::model::Model;
use crate::rapier::parry::query::PointQuery;
use crate::rapier::parry::shape::HalfSpace;
use crate::rapier::prelude::*;
use crate::world::World;
use serde::Serialize;

/// Why a flight ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum FlightEnd {
    /// First contact with the floor: the time and the part that touched.
    Ground { t: f64, part: String },
    /// The centre of mass left the arena.
    Arena { t: f64 },
}

impl FlightEnd {
    pub fn t(&self) -> f64 {
        match self {
            FlightEnd::Ground { t, .. } | FlightEnd::Arena { t } => *t,
        }
    }
}

/// The floor as a parry half-space, and the robot's extremities that can touch it.
pub struct Ground {
    plane: HalfSpace,
    pose: Pose,
}

impl Ground {
    pub fn new(m: &Model) -> Self {
        Ground {
            // The inside of the half-space is below the floor.
            plane: HalfSpace::new(Vector::Z),
            pose: Pose::from_translation(Vector::new(0.0, 0.0, m.flight.ground_z)),
        }
    }

    /// The first extremity below the floor, if any.
    pub fn contact(&self, m: &Model, world: &World) -> Option<&'static str> {
        extremities(m, world)
            .into_iter()
            .find(|(_, p)| self.plane.contains_point(&self.pose, *p))
            .map(|(name, _)| name)
    }
}

/// Points of the robot that reach furthest: the fuselage's nose and tail, the wing tips and
/// trailing-edge corners, the abdomen's end.
pub fn extremities(m: &Model, world: &World) -> Vec<(&'static str, Vector)> {
    let b = world.bodies();
    let fus = world.frame();
    let f = &m.fuselage;
    let z = -m.crank.d2;
    let mut out = vec![
        ("nose", fus.transform_point(Vector::new(f.nose_x, 0.0, z))),
        (
            "tail",
            fus.transform_point(Vector::new(f.nose_x - f.rod_length, 0.0, z)),
        ),
    ];
    let w = &m.wing;
    let a = w.l7 * w.phi.sin();
    for (side, name) in world.sides.iter().zip([
        ["left wing tip", "left wing trailing edge", "left wing root"],
        [
            "right wing tip",
            "right wing trailing edge",
            "right wing root",
        ],
    ]) {
        let p = b[side.wing].position();
        let span = crate::wing::spar_dir(w, side.sign);
        out.push((name[0], p.transform_point(span * w.l6)));
        out.push((
            name[1],
            p.transform_point(span * a - Vector::X * w.chord(a)),
        ));
        out.push((name[2], p.transform_point(-Vector::X * w.cr)));
    }
    if let Some(h) = world.abdomen {
        let ab = &m.abdomen;
        let end = ab.pivot() - Vector::X * (ab.d5 + 0.5 * ab.ring_length);
        out.push(("abdomen", b[h].position().transform_point(end)));
    }
    out
}

/// Whether the flight is over at time `t`.
pub fn end(m: &Model, world: &World, ground: &Ground, com: Vector, t: f64) -> Option<FlightEnd> {
    if let Some(part) = ground.contact(m, world) {
        return Some(FlightEnd::Ground {
            t,
            part: part.to_string(),
        });
    }
    let (lo, hi) = (m.flight.arena_min, m.flight.arena_max);
    let inside = (0..3).all(|i| com[i] >= lo[i] && com[i] <= hi[i]);
    (!inside).then_some(FlightEnd::Arena { t })
}

/// Roll, pitch and yaw (Z-Y-X) of a body-to-world rotation, as the motion-capture README
/// defines them: pitch = -asin(world z of the body's x axis), so negative pitch is nose up.
pub fn rpy(q: Rotation) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.x, q.y, q.z);
    [
        (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y)),
        (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin(),
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)),
    ]
}

/// A flight as the metrics see it: times, centre-of-mass positions, pitch and the crank's
/// turned angle (NaN where unknown, as in a motion-capture trial).
pub struct Track<'a> {
    pub t: &'a [f64],
    pub pos: &'a [[f64; 3]],
    pub pitch: &'a [f64],
    pub crank: &'a [f64],
}

/// Flight metrics: the same for a simulation and a motion-capture trial.
#[derive(Debug, Clone, Default, Serialize)]
pub struct FlightMetrics {
    pub airborne_s: f64,
    pub forward_distance_m: f64,
    pub mean_forward_speed_mps: f64,
    pub sink_rate_mps: f64,
    pub pitch_mean_deg: f64,
    /// RMS of pitch in the 4-20 Hz band (a 2nd-order Butterworth band-pass run forwards and
    /// backwards, so without phase lag).
    pub pitch_osc_rms_deg: f64,
    /// Largest nose-down excursion from the release pitch within 0.5 s of release.
    pub nose_down_swing_deg: f64,
    /// Wing beats per second over the first and the last third of the flight.
    pub flap_frequency_early_hz: f64,
    pub flap_frequency_late_hz: f64,
}

impl FlightMetrics {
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
        let fs = (n - 1) as f64 / airborne;
        let band = crate::signal::band_pass(&pitch_deg, fs, 4.0, 20.0);
        let rms = (band.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let swing = track
            .t
            .iter()
            .zip(&pitch_deg)
            .take_while(|(t, _)| **t - t0 <= 0.5)
            .map(|(_, p)| p - pitch_deg[0])
            .fold(0.0, f64::max);
        // Wing beats from the crank where it is known, else from the pitch oscillation that
        // each beat drives (a motion-capture trial).
        let third = |from: f64, to: f64| {
            let a = track.t.partition_point(|t| *t < from).min(n - 1);
            let b = track.t.partition_point(|t| *t < to).min(n - 1);
            if track.crank[a].is_finite() && track.crank[b].is_finite() {
                (track.crank[b] - track.crank[a])
                    / std::f64::consts::TAU
                    / (track.t[b] - track.t[a])
            } else {
                crate::signal::zero_crossing_frequency(&track.t[a..=b], &band[a..=b])
            }
        };
        FlightMetrics {
            airborne_s: airborne,
            forward_distance_m: dx,
            mean_forward_speed_mps: dx / airborne,
            sink_rate_mps: -dz / airborne,
            pitch_mean_deg: pitch_deg.iter().sum::<f64>() / n as f64,
            pitch_osc_rms_deg: rms,
            nose_down_swing_deg: swing,
            flap_frequency_early_hz: third(t0, t0 + airborne / 3.0),
            flap_frequency_late_hz: third(t1 - airborne / 3.0, t1),
        }
    }
}
