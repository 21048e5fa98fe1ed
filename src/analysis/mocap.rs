//! Motion-capture trials (`assets/mocap/`, format in its README): reading the CSV strictly,
//! putting the receive-side time stamps back on the 10 ms capture grid, the reference-attitude
//! correction, finding release and the end of the flight, and the flight as a
//! [`Trajectory`] so that [`FlightMetrics`] measures it exactly as it measures
//! a simulation.

use super::flight::{FlightMetrics, LetGo, Trajectory};
use super::signal;
use crate::model::frames;
use crate::rapier::prelude::Rotation;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The capture period: nominal 100 Hz.
pub const SLOT_S: f64 = 0.01;
/// Height of the rigid-body origin at which the flight counts as over: the origin rests at
/// z = -0.08 to -0.02 m on the floor, and the wings (9.5 cm half-span) and the tail reach the
/// floor before it does.
pub const CONTACT_Z_M: f64 = 0.05;
/// A gap longer than this (unmeasured slots) is loss of tracking, not a dropout to bridge.
pub const MAX_GAP_S: f64 = 0.1;
/// Thrown: the speed stays above this for [`THROWN_SLOTS`] slots.
pub const THROWN_SPEED_M_S: f64 = 1.0;
pub const THROWN_SLOTS: usize = 5;
/// Held: slower than this (the hand's drift is 0.05-0.15 m/s). Release is the start of the
/// motion that leads into the throw.
pub const HELD_SPEED_M_S: f64 = 0.25;
/// An attitude this far (deg) from both neighbouring frames, 10 ms away, is a rigid-body
/// fit glitch: the frame is dropped and bridged like a missing one.
pub const GLITCH_DEG: f64 = 60.0;
/// The authors' velocity low-pass (`read_data.py`: Butterworth at 8 Hz, `filtfilt`).
pub const VELOCITY_LOW_PASS_HZ: f64 = 8.0;
/// The hand lets go about this long after the throw starts (the detected release), having
/// taken the BRB from near rest to about 2 m/s (docs/validation.md, "The three trials").
pub const LET_GO_S: f64 = 0.2;

/// The state the hand leaves a trial's robot in: [`LET_GO_S`] after the throw starts, its
/// motion averaged over one early wing beat (the flapping the mean does not undo). None for a
/// flight too short to hold that window.
pub fn let_go(flight: &Trajectory) -> Option<LetGo> {
    let beat = 1.0 / flight.metrics().flap_frequency_early_hz;
    flight.let_go(LET_GO_S, beat)
}

/// `quat_avg` as [w, x, y, z] (`assets/mocap/quat_avg.csv`): the mean raw attitude of the
/// static recording.
pub const QUAT_AVG: [f64; 4] = [
    0.9959931677117227,
    -0.07597832984713909,
    -0.02077692805324977,
    0.042346458244788616,
];

/// The columns a trial must have (others are ignored).
pub const COLUMNS: [&str; 8] = ["time", "x", "y", "z", "qx", "qy", "qz", "qw"];

/// How the reference attitude `quat_avg` is taken out of each measured attitude q.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Correction {
    /// q' = conj(quat_avg) q, the authors' (`read_data.py`): a world frame rotated by quat_avg.
    #[default]
    Left,
    /// q' = q conj(quat_avg): a fixed marker-to-airframe offset removed on the body side.
    Right,
    /// The raw attitude.
    None,
}

impl Correction {
    /// `q` with the reference attitude `[w, x, y, z]` taken out as this correction says.
    pub fn apply(self, reference: [f64; 4], q: Rotation) -> Rotation {
        let [w, x, y, z] = reference;
        let inv = Rotation::from_xyzw(x, y, z, w).conjugate();
        match self {
            Correction::Left => inv * q,
            Correction::Right => q * inv,
            Correction::None => q,
        }
    }
}

/// A bad trial file: the file, the line (0: the file as a whole) and why.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {reason}", file.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct MocapError {
    pub file: PathBuf,
    pub line: usize,
    pub reason: String,
}

/// One row of a trial: receive time stamp, position and raw attitude.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    pub t: f64,
    pub pos: [f64; 3],
    pub q: Rotation,
}

/// Parses a trial's text; `file` names it in errors.
pub fn parse(file: &Path, text: &str) -> Result<Vec<Frame>, MocapError> {
    let fail = |line: usize, reason: String| MocapError {
        file: file.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let Some((_, header)) = lines.next().filter(|(_, l)| !l.trim().is_empty()) else {
        return Err(fail(0, "empty file: no header line".into()));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let index = COLUMNS
        .iter()
        .map(|c| {
            names
                .iter()
                .position(|n| n == c)
                .ok_or_else(|| fail(1, format!("no column `{c}` (needs {})", COLUMNS.join(", "))))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut rows: Vec<(usize, &str)> = lines.collect();
    // A trailing newline leaves empty lines at the end; empty lines elsewhere are errors.
    while rows.last().is_some_and(|(_, l)| l.trim().is_empty()) {
        rows.pop();
    }
    if rows.is_empty() {
        return Err(fail(0, "no data rows after the header".into()));
    }
    let mut frames = Vec::with_capacity(rows.len());
    for (line, row) in rows {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(fail(
                line,
                format!("{} fields, the header has {}", cells.len(), names.len()),
            ));
        }
        let mut v = [0.0; 8];
        for (k, &i) in index.iter().enumerate() {
            v[k] = match cells[i].parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                Ok(_) => return Err(fail(line, format!("`{}` is not finite", COLUMNS[k]))),
                Err(_) => {
                    return Err(fail(
                        line,
                        format!("`{}` = {:?} is not a number", COLUMNS[k], cells[i]),
                    ))
                }
            };
        }
        let [t, x, y, z, qx, qy, qz, qw] = v;
        let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(fail(
                line,
                format!("the quaternion's norm is {norm}, not 1"),
            ));
        }
        if let Some(prev) = frames.last().map(|f: &Frame| f.t) {
            if t < prev {
                return Err(fail(
                    line,
                    format!("time {t} s is before the previous row's {prev} s"),
                ));
            }
        }
        frames.push(Frame {
            t,
            pos: [x, y, z],
            q: Rotation::from_xyzw(qx / norm, qy / norm, qz / norm, qw / norm),
        });
    }
    Ok(frames)
}

/// The frames a motion-capture system would have recorded of a simulated `flight` (its
/// samples' centre of mass and attitude): held still at its release point for half a second,
/// then the flight on the 10 ms capture grid (positions interpolated, attitudes slerped), then
/// one frame on the floor. Read back with the identity as the reference attitude, its release
/// is the flight's start and its end the flight's last frame: a trial of known parameters,
/// to fit a scene back to (`brb fit`'s identifiability test).
pub fn synthetic(flight: &Trajectory, epoch: f64) -> Vec<Frame> {
    const HELD_SLOTS: usize = 50;
    let (Some(&first), Some(&end)) = (flight.pos.first(), flight.t.last()) else {
        return Vec::new();
    };
    let rot = |i: usize| frames::rotation_of_rpy(flight.rpy[i]);
    let mut out: Vec<Frame> = (0..HELD_SLOTS)
        .map(|k| Frame {
            t: epoch + k as f64 * SLOT_S,
            pos: first,
            q: rot(0),
        })
        .collect();
    let mut k = 0;
    loop {
        let t = k as f64 * SLOT_S;
        if t > end {
            break;
        }
        let Some((j, u)) = flight.bracket(t) else {
            break;
        };
        let (a, b) = (flight.pos[j - 1], flight.pos[j]);
        out.push(Frame {
            t: epoch + (HELD_SLOTS + k) as f64 * SLOT_S,
            pos: std::array::from_fn(|c| a[c] + u * (b[c] - a[c])),
            q: rot(j - 1).slerp(rot(j), u),
        });
        k += 1;
    }
    let last = out[out.len() - 1];
    out.push(Frame {
        t: last.t + SLOT_S,
        pos: [last.pos[0], last.pos[1], CONTACT_Z_M - 0.1],
        q: last.q,
    });
    out
}

/// Frames as a trial file (the format of `assets/mocap/README.md`, with the Z-Y-X angles of
/// each attitude in the last three columns).
pub fn to_csv(rows: &[Frame]) -> String {
    let mut text = String::from("time,x,y,z,qx,qy,qz,qw,roll,pitch,yaw\n");
    for f in rows {
        let [roll, pitch, yaw] = frames::rpy(f.q);
        let q = f.q;
        text.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            f.t, f.pos[0], f.pos[1], f.pos[2], q.x, q.y, q.z, q.w, roll, pitch, yaw
        ));
    }
    text
}

/// The capture slot of each frame, from its time stamp: (t - t0) / 10 ms rounded, then each
/// frame of a burst pushed back into the empty slots before it (burst frames are stamped one
/// or two slots late, and positions advance uniformly across a burst). Slots increase
/// strictly; a slot left empty is a missing frame.
pub fn slots(t: &[f64]) -> Vec<i64> {
    let Some(&t0) = t.first() else {
        return Vec::new();
    };
    let mut k: Vec<i64> = t
        .iter()
        .map(|t| ((t - t0) / SLOT_S).round() as i64)
        .collect();
    for i in (0..k.len().saturating_sub(1)).rev() {
        k[i] = k[i].min(k[i + 1] - 1);
    }
    k
}

/// How a trial's flight ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialEnd {
    /// The rigid-body origin came down to [`CONTACT_Z_M`].
    Floor,
    /// The BRB left the tracked volume while airborne: the file ends, or a gap longer than
    /// [`MAX_GAP_S`].
    TrackingLost,
}

/// A trial on its uniform 10 ms grid, time from the first frame; unmeasured slots (dropouts,
/// glitches) bridged by linear interpolation of position and slerp of attitude.
#[derive(Debug, Clone)]
pub struct Trial {
    pub file: PathBuf,
    pub correction: Correction,
    pub t: Vec<f64>,
    pub pos: Vec<[f64; 3]>,
    /// Attitude after the correction.
    pub rot: Vec<Rotation>,
    pub measured: Vec<bool>,
    pub info: TrialInfo,
}

/// What reading a trial found.
#[derive(Debug, Clone, Serialize)]
pub struct TrialInfo {
    pub file: String,
    pub correction: Correction,
    /// The reference attitude taken out ([w, x, y, z]), and the file it came from (none: the
    /// paper's, shipped with brb).
    pub reference: [f64; 4],
    pub reference_file: Option<String>,
    pub rows: usize,
    pub slots: usize,
    /// Frames whose stamp was more than half a slot late (burst members moved back).
    pub frames_moved_back: usize,
    pub missing_frames: usize,
    pub glitch_frames: usize,
    pub largest_gap_s: f64,
    /// Release and end of the flight, s from the first frame.
    pub release_s: f64,
    pub end_s: f64,
    pub end: TrialEnd,
    /// Unmeasured slots bridged between release and end.
    pub bridged_in_flight: usize,
    #[serde(skip)]
    pub release: usize,
    #[serde(skip)]
    pub end_index: usize,
}

/// The file of the reference attitude that sits beside the trials.
pub const REFERENCE_FILE: &str = "quat_avg.csv";

/// Reads a reference attitude file: a `w,x,y,z` header and one row, a unit quaternion.
pub fn read_reference(path: &Path) -> Result<[f64; 4], MocapError> {
    let fail = |line: usize, reason: String| MocapError {
        file: path.to_path_buf(),
        line,
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(0, format!("cannot read: {e}")))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    if header != ["w", "x", "y", "z"] {
        return Err(fail(1, "the header must be `w,x,y,z`".into()));
    }
    let row: Vec<f64> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| fail(2, format!("not a number: {e}")))?;
    let q: [f64; 4] = row
        .try_into()
        .map_err(|_| fail(2, "needs the four numbers w, x, y, z".into()))?;
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm.is_nan() || (norm - 1.0).abs() >= 1e-6 {
        return Err(fail(2, format!("not a unit quaternion (norm {norm})")));
    }
    Ok(q)
}

/// A trial's name in tables and recordings: its file's stem (`undulating` for
/// `assets/mocap/undulating.csv`), or the path itself if it has none.
pub fn trial_name(file: &Path) -> String {
    file.file_stem().map_or_else(
        || file.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// The trials among `inputs`: each file as given, each folder's `*.csv` in name order; a
/// reference attitude file ([`REFERENCE_FILE`]) is no trial and is left out.
pub fn trial_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, MocapError> {
    let is_reference = |p: &Path| p.file_name().is_some_and(|n| n == REFERENCE_FILE);
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let entries = std::fs::read_dir(input).map_err(|e| MocapError {
                file: input.clone(),
                line: 0,
                reason: format!("cannot read the folder: {e}"),
            })?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| Some(e.ok()?.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "csv") && !is_reference(p))
                .collect();
            found.sort();
            files.extend(found);
        } else if !is_reference(input) {
            files.push(input.clone());
        }
    }
    if files.is_empty() {
        return Err(MocapError {
            file: inputs.first().cloned().unwrap_or_default(),
            line: 0,
            reason: "no trial files".into(),
        });
    }
    Ok(files)
}

impl Trial {
    /// Reads a trial file (see [`parse`]), its reference attitude from the [`REFERENCE_FILE`]
    /// beside it, else the paper's ([`QUAT_AVG`]).
    pub fn read(path: &Path, correction: Correction) -> Result<Trial, MocapError> {
        let text = std::fs::read_to_string(path).map_err(|e| MocapError {
            file: path.to_path_buf(),
            line: 0,
            reason: format!("cannot read: {e}"),
        })?;
        let beside = path.with_file_name(REFERENCE_FILE);
        let (reference, reference_file) = if beside.is_file() {
            (read_reference(&beside)?, Some(beside.display().to_string()))
        } else {
            (QUAT_AVG, None)
        };
        let mut trial = Trial::from_frames(path, &parse(path, &text)?, correction, reference)?;
        trial.info.reference_file = reference_file;
        Ok(trial)
    }

    /// A trial of these frames, its attitudes corrected by `reference` ([w, x, y, z]).
    pub fn from_frames(
        file: &Path,
        frames: &[Frame],
        correction: Correction,
        reference: [f64; 4],
    ) -> Result<Trial, MocapError> {
        let fail = |reason: String| MocapError {
            file: file.to_path_buf(),
            line: 0,
            reason,
        };
        if frames.is_empty() {
            return Err(fail("no frames".into()));
        }
        let stamps: Vec<f64> = frames.iter().map(|f| f.t).collect();
        let k = slots(&stamps);
        let (k0, k1) = (k[0], k[k.len() - 1]);
        let n = (k1 - k0 + 1) as usize;
        let mut measured = vec![false; n];
        let mut pos = vec![[0.0; 3]; n];
        let mut rot = vec![Rotation::IDENTITY; n];
        for (f, &k) in frames.iter().zip(&k) {
            let i = (k - k0) as usize;
            measured[i] = true;
            pos[i] = f.pos;
            rot[i] = correction.apply(reference, f.q);
        }
        let frames_moved_back = frames
            .iter()
            .zip(&k)
            .filter(|(f, k)| (f.t - frames[0].t) / SLOT_S - (**k - k0) as f64 > 0.5)
            .count();
        // A glitch is far from both neighbours; the correction is a fixed rotation, so the
        // angles between frames do not depend on it.
        let glitch: Vec<usize> = (1..n.saturating_sub(1))
            .filter(|&i| measured[i - 1] && measured[i] && measured[i + 1])
            .filter(|&i| {
                let far = |j: usize| rot[i].angle_between(rot[j]).to_degrees() > GLITCH_DEG;
                far(i - 1) && far(i + 1)
            })
            .collect();
        for &i in &glitch {
            measured[i] = false;
        }
        let missing = measured.iter().filter(|m| !**m).count() - glitch.len();
        let mut largest_gap = 0usize;
        let mut last = 0usize;
        for i in 1..n {
            if measured[i] {
                largest_gap = largest_gap.max(i - last);
                if i - last > 1 {
                    for j in last + 1..i {
                        let s = (j - last) as f64 / (i - last) as f64;
                        pos[j] =
                            std::array::from_fn(|c| pos[last][c] + s * (pos[i][c] - pos[last][c]));
                        rot[j] = rot[last].slerp(rot[i], s);
                    }
                }
                last = i;
            }
        }
        let t: Vec<f64> = (0..n).map(|i| i as f64 * SLOT_S).collect();
        let speed: Vec<f64> = velocities(&pos)
            .iter()
            .map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt())
            .collect();
        let thrown = (0..n.saturating_sub(THROWN_SLOTS))
            .find(|&i| {
                speed[i..i + THROWN_SLOTS]
                    .iter()
                    .all(|s| *s > THROWN_SPEED_M_S)
            })
            .ok_or_else(|| {
                fail(format!(
                    "no release: the speed never stays above {THROWN_SPEED_M_S} m/s for {} ms",
                    THROWN_SLOTS as f64 * SLOT_S * 1e3
                ))
            })?;
        let mut release = thrown;
        while release > 0 && speed[release - 1] >= HELD_SPEED_M_S {
            release -= 1;
        }
        let max_gap = (MAX_GAP_S / SLOT_S).round() as usize;
        let mut end = (release, TrialEnd::TrackingLost);
        let mut last = release;
        for i in release + 1..n {
            if !measured[i] {
                continue;
            }
            if i - last > max_gap {
                break;
            }
            if pos[i][2] < CONTACT_Z_M {
                end.1 = TrialEnd::Floor;
                break;
            }
            end.0 = i;
            last = i;
        }
        let (end_index, end_kind) = end;
        if end_index <= release {
            return Err(fail(format!(
                "the flight released at {:.2} s has no tracked frame above the floor after it",
                t[release]
            )));
        }
        let info = TrialInfo {
            file: file.display().to_string(),
            correction,
            reference,
            reference_file: None,
            rows: frames.len(),
            slots: n,
            frames_moved_back,
            missing_frames: missing,
            glitch_frames: glitch.len(),
            largest_gap_s: largest_gap as f64 * SLOT_S,
            release_s: t[release],
            end_s: t[end_index],
            end: end_kind,
            bridged_in_flight: measured[release..=end_index]
                .iter()
                .filter(|m| !**m)
                .count(),
            release,
            end_index,
        };
        Ok(Trial {
            file: file.to_path_buf(),
            correction,
            t,
            pos,
            rot,
            measured,
            info,
        })
    }

    /// The flight, release to end, time from release. Velocity by central differences on the
    /// grid, low-passed as the authors do (the filter runs over the whole trial, so its edges
    /// fall outside the flight).
    pub fn trajectory(&self) -> Trajectory {
        let diff = velocities(&self.pos);
        let smooth: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                let v: Vec<f64> = diff.iter().map(|d| d[c]).collect();
                signal::low_pass(&v, 1.0 / SLOT_S, VELOCITY_LOW_PASS_HZ)
            })
            .collect();
        let range = self.info.release..=self.info.end_index;
        let t0 = self.t[self.info.release];
        Trajectory {
            t: self.t[range.clone()].iter().map(|t| t - t0).collect(),
            pos: self.pos[range.clone()].to_vec(),
            vel: range
                .clone()
                .map(|i| [smooth[0][i], smooth[1][i], smooth[2][i]])
                .collect(),
            rpy: self.rot[range].iter().map(|q| frames::rpy(*q)).collect(),
        }
    }

    pub fn metrics(&self) -> FlightMetrics {
        self.trajectory().metrics()
    }
}

/// Velocity at each slot by central differences (one-sided at the ends).
fn velocities(pos: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let n = pos.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = (b - a).max(1) as f64 * SLOT_S;
            std::array::from_fn(|c| (pos[b][c] - pos[a][c]) / dt)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quat_avg_is_the_shipped_file() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mocap/quat_avg.csv");
        assert_eq!(read_reference(&path).unwrap(), QUAT_AVG);
    }
}
