//! The recording stage: runs as rerun recordings, to an `.rrd` file, a live viewer, or both.
//!
//! Entities mirror the robot (`/brb/fuselage`, `/brb/thorax/{left,right}/{wing_base,wall,base}`,
//! `/brb/crank`, `/brb/rod`, `/brb/slider`, `/brb/wing/{left,right}`, `/brb/abdomen`), with the
//! floor at `/world/ground`. Their geometry, from the model's dimensions, is logged once as
//! static data in each body's frame; the bodies' poses, the strips' air forces and the centre
//! of mass follow on the `sim_time` timeline (seconds) at `sim.record_hz`, captured after the
//! rapier step and sent in columns of [`BATCH`] frames. The plots are the CSV's own columns
//! (`csv::COLUMNS`, unit in the name) under `/plots/GROUP/PANEL/COLUMN`, sent in one column
//! per series when the run ends (the pitching moments need the whole run). A blueprint lays
//! out, for each configuration, a 3D view in its robot's body frame (its origin the fuselage:
//! the view follows the robot and the mechanism fills it), one world view with the paths, and
//! the plot panels.
//!
//! Several runs can share one recording ([`Recording::recorder`] per run, from parallel
//! threads): each robot then sits under `/NAME`, offset along y by [`SPACING_M`] (in the
//! recording only: the runs fly where their scenes say), its series under
//! `/plots/GROUP/PANEL/COLUMN/NAME`, drawn in the same colour as its robot, the colour its
//! curves have in the PNG figures ([`PALETTE`]).

use super::csv;
use super::plot::{self, COLOUR_NAMES, PALETTE};
use crate::analysis::Trajectory;
use crate::model::{frames, AbdomenConfig, Model};
use crate::rapier::prelude::*;
use crate::sim::{self, aero, probe, Run, Sample, SimError, Simulation};
use crate::world::{fuselage, wing, World};
use rerun::blueprint as bp;
use rerun::external::re_log_types::LogMsg;
use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, LineGrid3D, PlotLegend};
use rerun::{
    Arrows3D, AsComponents, Boxes3D, Capsules3D, LineStrips3D, Mesh3D, Points3D, RecordingStream,
    Scalars, SerializedComponentBatch, SeriesLines, TimeColumn, Transform3D,
};
use std::path::{Path, PathBuf};

/// Frames sent together: large enough that a chunk's overhead is small, small enough that a
/// live viewer follows the run.
pub const BATCH: usize = 250;
/// Lateral spacing of the robots in a recording of several runs, m: more than a wingspan
/// (0.39 m tip to tip), so that robots flying side by side never overlap in the world view.
/// Only the recording shifts them; the simulations and their CSVs are the scenes' own.
pub const SPACING_M: f64 = 0.6;
/// The floor shown in free flight around the release point (x, y), m.
pub const FLOOR_M: [[f64; 2]; 2] = [[-1.0, -1.0], [3.0, 1.0]];
/// Length of a strip's force arrow per newton: 1 cm per mN.
pub const ARROW_M_PER_N: f64 = 10.0;
/// Where the strip forces go, under the robot's prefix; the scale is in the name.
const ARROWS: &str = "brb/aero_1cm_per_mN";
/// Where the membrane's give puts each wing's trailing edge, frame by frame (world frame): the
/// static membrane mesh is the rigid wing's.
const EDGES: &str = "brb/membrane_trailing_edge";
const TIMELINE: &str = "sim_time";

/// A plot panel: its name, its title with the unit, and the CSV columns it shows: one
/// quantity, or a left and right pair (the right in a darker shade, [`RIGHT_SHADE`]). The
/// viewer's legends would cover the curves, so there are none: the title names the
/// quantity, the configuration is the colour (named in its robot view's title), and a
/// trial is that colour's tint.
pub type Panel = (&'static str, &'static str, &'static [&'static str]);

/// The shade of a pair's second (right) series.
pub const RIGHT_SHADE: f32 = 0.6;

/// The plots: groups of panels (one tab each, the panels in a grid of [`GRID_COLUMNS`]).
pub const PLOTS: &[(&str, &[Panel])] = &[
    (
        "flapping",
        &[
            (
                "theta_a",
                "theta_A, left; right darker (deg)",
                &["theta_a_left_deg", "theta_a_right_deg"],
            ),
            ("theta_b", "theta_B (deg)", &["theta_b_deg"]),
            ("theta_c", "theta_C (deg)", &["theta_c_deg"]),
            ("crank", "crank angle (deg)", &["crank_deg"]),
            ("band_turns", "band turns left", &["turns_left"]),
            ("band_torque", "band torque (N m)", &["band_torque_nm"]),
        ],
    ),
    (
        "abdomen",
        &[
            ("theta_d", "theta_D (deg)", &["theta_d_deg"]),
            ("slider", "slider rise (mm)", &["slider_mm"]),
            ("slider_f1", "slider force F1 (N)", &["slider_f1_n"]),
            ("slider_f2", "slider force F2 (N)", &["slider_f2_n"]),
            ("slider_f3", "slider force F3 (N)", &["slider_f3_n"]),
        ],
    ),
    (
        "forces_and_moments",
        &[
            (
                "lift",
                "lift, left; right darker (N)",
                &["lift_left_n", "lift_right_n"],
            ),
            (
                "drag",
                "drag, left; right darker (N)",
                &["drag_left_n", "drag_right_n"],
            ),
            (
                "aoa",
                "angle of attack at R2, left; right darker (deg)",
                &["aoa_r2_left_deg", "aoa_r2_right_deg"],
            ),
            ("m_drag", "pitching moment M_Fdrag (N m)", &["m_drag_nm"]),
            (
                "m_abdomen",
                "pitching moment M_abd (N m)",
                &["m_abdomen_nm"],
            ),
            ("m_total", "pitching moment, total (N m)", &["m_total_nm"]),
        ],
    ),
    (
        "flight",
        &[
            ("x", "forward position x (m); trial light", &["com_x_m"]),
            ("y", "lateral position y (m); trial light", &["com_y_m"]),
            ("z", "height z (m); trial light", &["com_z_m"]),
            (
                "vel_x",
                "forward velocity (m/s); trial light",
                &["vel_x_m_s"],
            ),
            (
                "vel_y",
                "lateral velocity (m/s); trial light",
                &["vel_y_m_s"],
            ),
            (
                "vel_z",
                "vertical velocity (m/s); trial light",
                &["vel_z_m_s"],
            ),
            (
                "roll",
                "roll against the path, unwrapped (deg); trial light",
                &["path_roll_deg"],
            ),
            (
                "pitch",
                "pitch, nose down +, against the path, unwrapped (deg); trial light",
                &["path_pitch_deg"],
            ),
            (
                "yaw",
                "yaw against the path, unwrapped (deg); trial light",
                &["path_yaw_deg"],
            ),
        ],
    ),
];

/// Columns of each tab's grid of panels.
pub const GRID_COLUMNS: u32 = 3;

/// The group and panel of PLOTS that show the CSV column `name`.
fn panel_of(name: &str) -> Option<(&'static str, &'static str)> {
    PLOTS.iter().find_map(|(group, panels)| {
        panels
            .iter()
            .find(|(_, _, columns)| columns.contains(&name))
            .map(|(panel, _, _)| (*group, *panel))
    })
}

/// Where a recording goes.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The `.rrd` to write: through a temporary file beside it, renamed by [`Recording::finish`].
    pub file: Option<PathBuf>,
    /// A viewer to stream to: `rerun+http://HOST:PORT/proxy`, or `HOST:PORT`.
    pub connect: Option<String>,
    /// Start a viewer (`rerun` on PATH) and stream to it.
    pub spawn: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The viewer cannot be reached or started: bad input.
    #[error("{0}")]
    Viewer(String),
    #[error("{0}")]
    Write(String),
}

fn write_err(e: impl std::fmt::Display) -> RecordError {
    RecordError::Write(format!("recording: {e}"))
}

/// One recording: its stream, and the file it is written to.
pub struct Recording {
    stream: RecordingStream,
    /// (temporary, final) paths.
    file: Option<(PathBuf, PathBuf)>,
    labels: Vec<String>,
    /// Each run's colour's index in [`PALETTE`] (`plot::colours`).
    colours: Vec<usize>,
}

impl Recording {
    /// Opens a recording named `name` of the runs of `models` (one configuration each, in
    /// this order), and sends the blueprint and the floor.
    pub fn create(name: &str, models: &[&Model], opts: &Options) -> Result<Recording, RecordError> {
        let mut sinks: Vec<Box<dyn rerun::sink::LogSink>> = Vec::new();
        if opts.spawn {
            let info = rerun::spawn(&rerun::SpawnOptions::default()).map_err(|e| match e {
                rerun::SpawnError::ExecutableNotFoundInPath { .. } => RecordError::Viewer(format!(
                    "--spawn: no `rerun` viewer on PATH; install one with `pip install rerun-sdk=={VERSION}` or `cargo install rerun-cli --version {VERSION} --locked`"
                )),
                e => RecordError::Viewer(format!("--spawn: {e}")),
            })?;
            sinks.push(grpc_sink(&format!("127.0.0.1:{}", info.port))?);
        }
        if let Some(addr) = &opts.connect {
            sinks.push(grpc_sink(addr)?);
        }
        // The file last: nothing is created before the viewer checks have passed.
        let file = opts
            .file
            .as_ref()
            .map(|p| (super::files::temp_name(p), p.clone()));
        if let Some((tmp, _)) = &file {
            if let Some(dir) = tmp.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| {
                    RecordError::Write(format!("{}: cannot create: {e}", dir.display()))
                })?;
            }
            let sink = rerun::sink::FileSink::new(tmp)
                .map_err(|e| RecordError::Write(format!("{}: {e}", tmp.display())))?;
            sinks.push(Box::new(sink));
        }
        let stream = rerun::RecordingStreamBuilder::new("brb")
            .recording_name(name)
            .set_sinks(sinks)
            .map_err(write_err)?;
        let mut labels: Vec<String> = Vec::new();
        for m in models {
            let mut label = m.name.clone();
            if labels.contains(&label) {
                label = format!("{label}-{}", labels.len());
            }
            labels.push(label);
        }
        let configs: Vec<AbdomenConfig> = models.iter().map(|m| m.abdomen.config).collect();
        let rec = Recording {
            stream,
            file,
            labels,
            colours: plot::colours(&configs),
        };
        rec.log_world(models)?;
        blueprint(&rec.labels, &rec.colours, models).send(&rec.stream)?;
        Ok(rec)
    }

    /// The recorder of the `slot`-th configuration given to [`Recording::create`]; logs its
    /// geometry.
    pub fn recorder(&self, slot: usize, model: &Model) -> Result<Recorder, RecordError> {
        let several = self.labels.len() > 1;
        let label = &self.labels[slot];
        let parts = parts(model);
        let tips = tips(model, &parts);
        let r = Recorder {
            stream: self.stream.clone(),
            prefix: prefix(&self.labels, slot),
            label: several.then(|| label.clone()),
            colour: colour(self.colours[slot]),
            every: model.sim.record_every as f64 * model.sim.dt,
            next: 0.0,
            parts,
            strokes: vec![Vec::new(); tips.len()],
            tips,
            frames: Frames::default(),
            sent: 0,
            error: None,
        };
        if several {
            // The first configuration on the left (+y) as the world view's eye, behind the
            // robots, sees them: in the order of the robot views above it.
            let y = (0.5 * (self.labels.len() - 1) as f64 - slot as f64) * SPACING_M;
            let shift = Transform3D::from_translation([0.0, y as f32, 0.0]);
            self.stream
                .log_static(label.as_str(), &shift)
                .map_err(write_err)?;
        }
        r.log_geometry(model)?;
        Ok(r)
    }

    /// Flushes everything and, for a file, renames it to `path` (its final name, or the
    /// partial one of a failed run); `None` keeps the name given in [`Options::file`].
    pub fn finish(self, path: Option<&Path>) -> Result<Option<PathBuf>, RecordError> {
        self.stream
            .flush_with_timeout(std::time::Duration::from_secs(60))
            .map_err(write_err)?;
        // Dropping the file sink writes the file's footer and closes it.
        self.stream.disconnect();
        drop(self.stream);
        let Some((tmp, name)) = self.file else {
            return Ok(None);
        };
        let path = path.map(Path::to_path_buf).unwrap_or(name);
        std::fs::rename(&tmp, &path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            RecordError::Write(format!("{}: {e}", path.display()))
        })?;
        Ok(Some(path))
    }

    /// A measured flight beside the simulated one (`brb validate`): under `/mocap`, its path
    /// and a body frame that follows its position and attitude frame by frame (both in a
    /// light tint of its configuration's colour, the simulated path being a dark one), and its
    /// position, velocity and attitude as `trial` series in the flight panels. It is shifted
    /// horizontally so that it is released where the simulation is, `release` (the
    /// simulation's centre of mass at t = 0), as the PNG plots do; its height is as measured.
    /// `length` is the body frame's drawn length, m (the fuselage's).
    /// With several runs (`brb compare --mocap`), `slot`'s trial sits under that run's
    /// `/NAME` beside its robot, and its series carry its name.
    pub fn log_trial(
        &self,
        slot: usize,
        trial: &Trajectory,
        release: [f64; 3],
        length: f64,
    ) -> Result<(), RecordError> {
        let s = &self.stream;
        // The entity paths' prefix, and the series names' (`NAME trial ...`).
        let (root, tag, named) = match self.labels.get(slot).filter(|_| self.labels.len() > 1) {
            Some(label) => (
                format!("{label}/mocap"),
                format!("{label}_"),
                format!("{label} "),
            ),
            None => ("mocap".to_string(), String::new(), String::new()),
        };
        let Some(p0) = trial.pos.first() else {
            return Ok(());
        };
        let shift = [release[0] - p0[0], release[1] - p0[1], 0.0];
        let pos: Vec<[f64; 3]> = trial
            .pos
            .iter()
            .map(|p| std::array::from_fn(|c| p[c] + shift[c]))
            .collect();
        let light = tint(colour(self.colours[slot]));
        let path = LineStrips3D::new([pos.iter().map(|p| f32s(*p)).collect::<Vec<_>>()])
            .with_colors([light])
            .with_radii([rerun::Radius::new_ui_points(1.5)]);
        s.log_static(format!("{root}/trajectory"), &path)
            .map_err(write_err)?;
        // The tracked rigid body: its origin and its x axis (the fuselage) drawn behind it.
        let body = Boxes3D::from_centers_and_half_sizes(
            [[-0.5 * length as f32, 0.0, 0.0]],
            [[0.5 * length as f32, 0.004, 0.004]],
        )
        .with_colors([light])
        .with_fill_mode(rerun::FillMode::Solid);
        s.log_static(format!("{root}/body"), &body)
            .map_err(write_err)?;
        let times = || TimeColumn::new_duration_secs(TIMELINE, trial.t.iter().copied());
        let rotations = trial
            .rpy
            .iter()
            .map(|r| rerun::Quaternion::from_xyzw(f32s(frames::rotation_of_rpy(*r).to_array())));
        let pose = Transform3D::update_fields()
            .with_many_translation(pos.iter().map(|p| f32s(*p)))
            .with_many_quaternion(rotations)
            .columns_of_unit_batches()
            .map_err(write_err)?;
        s.send_columns(format!("{root}/body"), [times()], pose)
            .map_err(write_err)?;
        // Each measured quantity in the panel of the simulated column it is compared with.
        let attitude: Vec<[f64; 3]> = trial
            .attitude()
            .iter()
            .map(|r| r.map(f64::to_degrees))
            .collect();
        let measured: [([&str; 3], &[[f64; 3]]); 3] = [
            (["com_x_m", "com_y_m", "com_z_m"], &pos),
            (["vel_x_m_s", "vel_y_m_s", "vel_z_m_s"], &trial.vel),
            (
                ["path_roll_deg", "path_pitch_deg", "path_yaw_deg"],
                &attitude,
            ),
        ];
        for (names, values) in measured {
            for (k, name) in names.iter().enumerate() {
                let Some((group, panel)) = panel_of(name) else {
                    continue;
                };
                let entity = format!("plots/{group}/{panel}/{tag}trial_{name}");
                let style = SeriesLines::new()
                    .with_names([format!("{named}trial {name}")])
                    .with_colors([light]);
                s.log_static(entity.as_str(), &style).map_err(write_err)?;
                let column = Scalars::new(values.iter().map(|v| v[k]))
                    .columns_of_unit_batches()
                    .map_err(write_err)?;
                s.send_columns(entity.as_str(), [times()], column)
                    .map_err(write_err)?;
            }
        }
        Ok(())
    }

    /// The view's orientation (z up) and the floor: in free flight the arena's floor, but
    /// only [`FLOOR_M`] around the release (the arena is 16 m long: the robot would vanish
    /// in it), a plate under the robot on the bench; wide enough for every configuration's
    /// offset.
    fn log_world(&self, models: &[&Model]) -> Result<(), RecordError> {
        let s = &self.stream;
        s.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(write_err)?;
        let Some(m) = models.first() else {
            return Ok(());
        };
        let widen = SPACING_M * (models.len() - 1) as f64;
        let (lo, hi, z) = if m.fuselage.clamped {
            (
                Vector::new(-0.2, -0.2, 0.0),
                Vector::new(0.2, 0.2, 0.0),
                -0.1,
            )
        } else {
            let [lo, hi] = FLOOR_M.map(|[x, y]| Vector::new(x, y, 0.0));
            (
                lo.max(m.flight.arena_min),
                hi.min(m.flight.arena_max),
                m.flight.ground_z,
            )
        };
        let (lo, hi) = (lo - Vector::Y * widen / 2.0, hi + Vector::Y * widen / 2.0);
        let centre = [0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), z - 5e-4];
        let size = [hi.x - lo.x, hi.y - lo.y, 1e-3];
        let ground = Boxes3D::from_centers_and_sizes([f32s(centre)], [f32s(size)])
            .with_colors([rerun::Color::from_rgb(150, 150, 150)])
            .with_fill_mode(rerun::FillMode::Solid);
        s.log_static("world/ground", &ground).map_err(write_err)
    }
}

/// The rerun SDK version this build records with.
pub const VERSION: &str = "0.36.3";

fn grpc_sink(addr: &str) -> Result<Box<dyn rerun::sink::LogSink>, RecordError> {
    let url = if addr.contains("://") {
        addr.to_string()
    } else {
        format!("rerun+http://{addr}/proxy")
    };
    let uri: rerun::external::re_uri::ProxyUri = url
        .parse()
        .map_err(|e| RecordError::Viewer(format!("--connect {addr}: {e}")))?;
    // The gRPC sink connects in the background and would hold the run's end for a minute
    // trying: a viewer that is not there is bad input, said before anything runs.
    let origin = &uri.origin;
    let host = format!("{}:{}", origin.format_host(), origin.port);
    reachable(&host).map_err(|why| {
        RecordError::Viewer(format!(
            "--connect {addr}: no viewer at {host} ({why}): start one with `rerun`, or use --spawn"
        ))
    })?;
    Ok(Box::new(rerun::sink::GrpcSink::new(uri)))
}

/// Whether something accepts a TCP connection at `host` (HOST:PORT) within two seconds.
fn reachable(host: &str) -> Result<(), String> {
    use std::net::{TcpStream, ToSocketAddrs};
    let addrs: Vec<_> = host.to_socket_addrs().map_err(|e| e.to_string())?.collect();
    let mut last = String::from("the name resolves to no address");
    for a in addrs {
        match TcpStream::connect_timeout(&a, std::time::Duration::from_secs(2)) {
            Ok(_) => return Ok(()),
            Err(e) => last = e.to_string(),
        }
    }
    Err(last)
}

/// The entity prefix of the `slot`-th of the configurations `labels`: `NAME/` when several
/// share the recording, none for one.
fn prefix(labels: &[String], slot: usize) -> String {
    if labels.len() > 1 {
        format!("{}/", labels[slot])
    } else {
        String::new()
    }
}

/// [`PALETTE`]'s `i`-th colour, cycled: a run's colour in the PNG figures and here.
fn colour(i: usize) -> [u8; 3] {
    PALETTE[i % PALETTE.len()]
}

/// `c` halfway to white: the membranes and a trial's path, apart from the frame and the
/// simulated path drawn in the colour itself or darker.
fn tint(c: [u8; 3]) -> rerun::Color {
    let [r, g, b] = c.map(|c| c / 2 + 128);
    rerun::Color::from_rgb(r, g, b)
}

/// A blueprint, with what the SDK's Rust blueprint builder cannot say: its views' properties
/// (the robot views' eyes and grids), each an archetype at `view/ID/NAME` in the blueprint's
/// store, as the Python SDK's `eye_controls=` writes them.
pub struct Layout {
    pub blueprint: bp::Blueprint,
    /// (entity path in the blueprint store, the property's components).
    pub properties: Vec<(String, Vec<SerializedComponentBatch>)>,
}

impl Layout {
    /// Sends the blueprint and its properties to `stream` as one blueprint, activated once
    /// all of it is there. The builder's messages are caught in memory, the properties logged
    /// into the same blueprint store (its id read off the builder's activation command), and
    /// the whole sent through `stream`.
    fn send(&self, stream: &RecordingStream) -> Result<(), RecordError> {
        let app = "brb";
        let (catch, caught) = rerun::RecordingStreamBuilder::new(app)
            .memory()
            .map_err(write_err)?;
        self.blueprint
            .send(&catch, bp::BlueprintActivation::default())
            .map_err(write_err)?;
        let msgs = caught.take();
        let Some(activation) = msgs.iter().find_map(|m| match m {
            LogMsg::BlueprintActivationCommand(c) => Some(c.clone()),
            _ => None,
        }) else {
            return Err(write_err("the blueprint builder sent no activation"));
        };
        let id = activation.blueprint_id.clone();
        // The builder's own memory stream has a store of its own: only the blueprint's.
        let mut blueprint: Vec<LogMsg> = msgs
            .into_iter()
            .filter(|m| m.store_id() == &id && !matches!(m, LogMsg::BlueprintActivationCommand(_)))
            .collect();
        let (more, logged) = rerun::RecordingStreamBuilder::new(id.application_id().clone())
            .recording_id(id.recording_id().clone())
            .blueprint()
            .memory()
            .map_err(write_err)?;
        // The viewer reads a blueprint on this timeline, as the builder writes it.
        more.set_time_sequence("blueprint", 0);
        for (path, batches) in &self.properties {
            more.log_serialized_batches(path.as_str(), false, batches.iter().cloned())
                .map_err(write_err)?;
        }
        blueprint.extend(
            logged
                .take()
                .into_iter()
                .filter(|m| matches!(m, LogMsg::ArrowMsg(..)) && m.store_id() == &id),
        );
        stream.send_blueprint(blueprint, activation);
        Ok(())
    }
}

/// The world view's name: what it shows, and the offset the recording gives the robots.
pub fn world_view_name(configurations: usize) -> String {
    if configurations > 1 {
        format!("world: the paths; robots {SPACING_M} m apart in y in this recording only")
    } else {
        "world: the paths".to_string()
    }
}

/// The name of the robot view of configuration `label`, drawn in `PALETTE[colour]`: the
/// colour named, as it is the plots' only key.
pub fn robot_view_name(label: &str, colour: usize) -> String {
    let name = COLOUR_NAMES[colour % COLOUR_NAMES.len()];
    format!("{label} ({name}): in its body frame")
}

/// The layout of a recording of the configurations `labels` (the runs of `models`): on top,
/// one 3D view per configuration in its robot's body frame (its origin the fuselage, so that
/// the view follows the robot however it flies, with the eye of `robot_eye`); below, the
/// world view with the floor, the paths and the trials beside the plot groups, one tab per
/// group (the flight's first in free flight), each a grid of panels with every
/// configuration's series overlaid, without legends (see [`Panel`]). `colours` are the
/// runs' palette indices, named in their robot views' titles.
pub fn blueprint(labels: &[String], colours: &[usize], models: &[&Model]) -> Layout {
    let mut properties = Vec::new();
    let mut robots: Vec<bp::ContainerLike> = labels
        .iter()
        .zip(colours)
        .zip(models)
        .enumerate()
        .map(|(slot, ((label, colour), m))| {
            let root = format!("/{}brb", prefix(labels, slot));
            let view: bp::ContainerLike = bp::Spatial3DView::new(robot_view_name(label, *colour))
                .with_origin(format!("{root}/fuselage"))
                // The centre of mass's path is in world coordinates: in the body frame it would
                // sweep across the robot. The world view has it.
                .with_contents([format!("+ {root}/**"), format!("- {root}/com_trajectory")])
                .into();
            property(&mut properties, &view, "EyeControls3D", &robot_eye(m));
            // A grid in the body's x-y plane would cut through the mechanism.
            let no_grid = LineGrid3D::new().with_visible(false);
            property(&mut properties, &view, "LineGrid3D", &no_grid);
            view
        })
        .collect();
    let world: bp::ContainerLike = bp::Spatial3DView::new(world_view_name(labels.len()))
        .with_origin("/")
        .with_contents(["+ /**", "- /plots/**"])
        .into();
    if let Some(eye) = models.first().and_then(|m| world_eye(m)) {
        property(&mut properties, &world, "EyeControls3D", &eye);
    }
    // A tab shows first: in free flight the flight's, where the trials are.
    let flying = models.iter().any(|m| !m.fuselage.clamped);
    let mut order: Vec<&(&str, &[Panel])> = PLOTS.iter().collect();
    if flying {
        order.sort_by_key(|(group, _)| *group != "flight");
    }
    let mut groups = Vec::new();
    for (group, panels) in order {
        let mut views = Vec::new();
        for (panel, title, _) in *panels {
            let view: bp::ContainerLike = bp::TimeSeriesView::new(*title)
                .with_origin(format!("/plots/{group}/{panel}"))
                .into();
            let no_legend = PlotLegend::new().with_visible(false);
            property(&mut properties, &view, "PlotLegend", &no_legend);
            views.push(view);
        }
        let grid = bp::Grid::new(views)
            .with_grid_columns(GRID_COLUMNS)
            .with_name(group.replace('_', " "));
        groups.push(bp::ContainerLike::from(grid));
    }
    let plots: bp::ContainerLike = bp::Tabs::new(groups).with_name("plots").into();
    // Several robots take the top row, the world view goes beside the plots; one robot
    // shares the top row with the world view, so that neither view is a thin strip.
    let (top, below) = if robots.len() > 1 {
        let below = bp::Horizontal::new([world, plots]).with_column_shares([2.0, 3.0]);
        (robots, below.into())
    } else {
        robots.push(world);
        (robots, plots)
    };
    let top = bp::Horizontal::new(top).with_name("robots");
    let root = bp::Vertical::new([top.into(), below]).with_row_shares([1.0, 1.0]);
    let collapsed = bp::components::PanelState::Collapsed;
    let blueprint = bp::Blueprint::new(root)
        .with_blueprint_panel(bp::BlueprintPanel::from_state(collapsed))
        .with_selection_panel(bp::SelectionPanel::from_state(collapsed))
        // A wing beat (about 50 ms) then lasts half a second on screen.
        .with_time_panel(
            bp::TimePanel::new()
                .with_state(collapsed)
                .with_timeline(TIMELINE)
                .with_playback_speed(0.1),
        );
    Layout {
        blueprint,
        properties,
    }
}

/// Adds `archetype` to `properties` as the property `name` of `view` (at `view/ID/NAME` in
/// the blueprint's store, [`Layout`]).
fn property(
    properties: &mut Vec<(String, Vec<SerializedComponentBatch>)>,
    view: &bp::ContainerLike,
    name: &str,
    archetype: &dyn AsComponents,
) {
    if let bp::ContainerLike::View(v) = view {
        properties.push((
            format!("{}/{name}", v.blueprint_path()),
            archetype.as_serialized_batches(),
        ));
    }
}

/// The eye of a robot's own view, in its fuselage's frame (the view's origin): on the
/// robot's middle at rest, from ahead, to the left and above, as far back as
/// [`EYE_DISTANCE`] times the robot's half-size, so that the wingspan fills most of the view.
fn robot_eye(m: &Model) -> EyeControls3D {
    // The robot's extremes at rest in the model's frame (origin at the slider's rest point):
    // nose and tail of the rod, the wing tips and the root chords' trailing ends, the end of
    // the abdomen.
    let f = &m.fuselage;
    let rod_z = -m.crank.d2;
    let mut points = vec![
        Vector::new(f.nose_x, 0.0, rod_z),
        Vector::new(f.nose_x - f.rod_length, 0.0, rod_z),
    ];
    for sign in [1.0, -1.0] {
        let root = wing::spar_root(m, sign);
        points.push(root + wing::spar_dir(&m.wing, sign) * m.wing.l6);
        points.push(root - Vector::X * m.wing.cr);
    }
    let a = &m.abdomen;
    if a.config != AbdomenConfig::None {
        points.push(a.pivot() + a.rod_dir() * a.rod_end());
    }
    let lo = points
        .iter()
        .fold(Vector::splat(f64::INFINITY), |l, p| l.min(*p));
    let hi = points
        .iter()
        .fold(Vector::splat(-f64::INFINITY), |h, p| h.max(*p));
    let target = 0.5 * (lo + hi) - fuselage::centre(m);
    let eye = target + EYE_DIRECTION.normalize() * (0.5 * (hi - lo).length() * EYE_DISTANCE);
    EyeControls3D::new()
        .with_position(f32s(eye.to_array()))
        .with_look_target(f32s(target.to_array()))
        .with_eye_up([0.0, 0.0, 1.0])
}

/// The world view's eye in free flight: from behind the release, a little to the left and above, on
/// the middle of the floor shown ([`FLOOR_M`]) at half the release height, so that the
/// robots, side by side across the view, fly away from it and down. On the bench the
/// viewer's own framing of the plate is kept (`None`).
fn world_eye(m: &Model) -> Option<EyeControls3D> {
    if m.fuselage.clamped {
        return None;
    }
    let [[x0, _], [x1, _]] = FLOOR_M;
    let fl = &m.flight;
    let target = Vector::new(0.5 * (x0 + x1), 0.0, fl.ground_z + 0.5 * fl.release_height);
    let eye = target + Vector::new(-1.0, 0.15, 0.55).normalize() * 3.5;
    Some(
        EyeControls3D::new()
            .with_position(f32s(eye.to_array()))
            .with_look_target(f32s(target.to_array()))
            .with_eye_up([0.0, 0.0, 1.0]),
    )
}

/// Where a robot view's eye looks from, in the body frame: ahead (x), to the left (y) and
/// above (z), so that both wings spread apart, the crank train shows under the thorax and
/// the abdomen rises behind it (seen from behind, the abdomen hides the thorax; from the
/// side, one wing hides the other).
const EYE_DIRECTION: Vector = Vector::new(0.9, 0.6, 0.45);
/// A robot view's eye distance in the robot's half-sizes (its box's half-diagonal at rest):
/// at the viewer's 55 deg field of view the span then takes about 45 deg, most of the view,
/// with the wing tips' stroke still inside it.
const EYE_DISTANCE: f64 = 2.0;

/// A body the recording follows: its entity path under `brb/`, and how it is found in the
/// world.
#[derive(Debug, Clone, Copy)]
enum Part {
    Fuselage,
    Crank,
    Rod,
    Slider,
    /// Each side's half of the thorax base, rigid with the slider (thorax.rs).
    Base(usize),
    WingBase(usize),
    Wall(usize),
    Wing(usize),
    Abdomen,
}

const SIDES: [&str; 2] = ["left", "right"];

impl Part {
    /// The part's shade of its configuration's colour (1 = the colour itself): the frame
    /// dark, the thorax plates and the abdomen in the full colour, the crank train between.
    fn shade(self) -> f32 {
        match self {
            Part::Fuselage => 0.45,
            Part::Crank | Part::Rod => 0.65,
            Part::Slider => 0.8,
            Part::Base(_) | Part::WingBase(_) | Part::Wall(_) | Part::Abdomen => 1.0,
            // The spar; the membrane is the colour's tint.
            Part::Wing(_) => 0.5,
        }
    }

    fn path(self) -> String {
        match self {
            Part::Fuselage => "brb/fuselage".into(),
            Part::Crank => "brb/crank".into(),
            Part::Rod => "brb/rod".into(),
            Part::Slider => "brb/slider".into(),
            Part::Base(i) => format!("brb/thorax/{}/base", SIDES[i]),
            Part::WingBase(i) => format!("brb/thorax/{}/wing_base", SIDES[i]),
            Part::Wall(i) => format!("brb/thorax/{}/wall", SIDES[i]),
            Part::Wing(i) => format!("brb/wing/{}", SIDES[i]),
            Part::Abdomen => "brb/abdomen".into(),
        }
    }

    fn body(self, w: &World) -> Option<RigidBodyHandle> {
        Some(match self {
            Part::Fuselage => w.fuselage,
            Part::Crank => w.crank,
            Part::Rod => w.rod,
            Part::Slider | Part::Base(_) => w.slider,
            Part::WingBase(i) => w.sides[i].wing_base,
            Part::Wall(i) => w.sides[i].wall,
            Part::Wing(i) => w.sides[i].wing,
            Part::Abdomen => return w.abdomen,
        })
    }
}

/// The parts `World::build` makes for `m`, sides in the order of `World::sides`.
fn parts(m: &Model) -> Vec<Part> {
    let mut p = vec![Part::Fuselage, Part::Crank, Part::Rod, Part::Slider];
    for i in 0..2 {
        p.extend([
            Part::Base(i),
            Part::WingBase(i),
            Part::Wall(i),
            Part::Wing(i),
        ]);
    }
    if m.abdomen.config != AbdomenConfig::None {
        p.push(Part::Abdomen);
    }
    p
}

/// The wing tips (on the spar, `l6` from the flapping axis) and the abdomen's end (the rings'
/// aft edge), each in its part's frame: their paths relative to the fuselage draw the wings'
/// stroke and the abdomen's swing, which a single frame of the viewer cannot show.
fn tips(m: &Model, parts: &[Part]) -> Vec<(Part, Vector)> {
    parts
        .iter()
        .filter_map(|p| match *p {
            Part::Wing(i) => Some((*p, wing::spar_dir(&m.wing, [1.0, -1.0][i]) * m.wing.l6)),
            Part::Abdomen => Some((*p, m.abdomen.rod_dir() * m.abdomen.rod_end())),
            _ => None,
        })
        .collect()
}

/// What has been captured and not yet sent, column by column.
#[derive(Debug, Default)]
struct Frames {
    t: Vec<f64>,
    /// Per part: translation and rotation (x, y, z, w) of each frame.
    translations: Vec<Vec<[f32; 3]>>,
    rotations: Vec<Vec<[f32; 4]>>,
    /// Per side: every frame's strips, root to tip (origins, arrows).
    origins: [Vec<[f32; 3]>; 2],
    arrows: [Vec<[f32; 3]>; 2],
    /// Per side, with the membrane's give: every frame's free strips' trailing edges.
    edges: [Vec<[f32; 3]>; 2],
    com: Vec<[f32; 3]>,
}

/// One run's recording stage: captures frames at the recording rate, sends them in batches,
/// and the plots at the end.
pub struct Recorder {
    stream: RecordingStream,
    /// Entity prefix of this configuration (`NAME/` when several share the recording).
    prefix: String,
    /// The configuration's name in the series' names (when several share the recording).
    label: Option<String>,
    colour: [u8; 3],
    /// Recording interval, s, and the time of the next frame.
    every: f64,
    next: f64,
    parts: Vec<Part>,
    /// The points whose paths in the body frame show the strokes (the wing tips, the
    /// abdomen's end), each on its part, in that part's frame ([`tips`]).
    tips: Vec<(Part, Vector)>,
    /// Those paths, one point per frame, in the fuselage's frame: sent when the run ends.
    strokes: Vec<Vec<[f32; 3]>>,
    frames: Frames,
    /// Frames sent so far.
    sent: usize,
    /// The first failure to send; reported by [`Recorder::finish`].
    error: Option<RecordError>,
}

/// Runs `model` with `recorder` as the loop's last stage (after the probes).
// A failed run hands back its samples beside the error, once per run: its size is no cost.
#[allow(clippy::result_large_err)]
pub fn run(model: &Model, recorder: &mut Recorder) -> Result<Run, (Run, SimError)> {
    sim::run_observed(model, |s| recorder.observe(s))
}

impl Recorder {
    /// The recording stage after a step: a frame whenever the recording interval has passed,
    /// and at the end of a flight.
    pub fn observe(&mut self, sim: &Simulation) {
        if sim.t < self.next - 1e-12 && sim.end.is_none() {
            return;
        }
        self.next += self.every;
        let f = &mut self.frames;
        let bodies = sim.world.bodies();
        f.translations.resize(self.parts.len(), Vec::new());
        f.rotations.resize(self.parts.len(), Vec::new());
        for (i, part) in self.parts.iter().enumerate() {
            let Some(h) = part.body(&sim.world) else {
                continue;
            };
            let p = bodies[h].position();
            f.translations[i].push(f32s(p.translation.to_array()));
            f.rotations[i].push(f32s(p.rotation.to_array()));
        }
        let body = bodies[sim.world.fuselage].position();
        let to_body = body.rotation.inverse();
        for ((part, local), path) in self.tips.iter().zip(&mut self.strokes) {
            if let Some(h) = part.body(&sim.world) {
                let p = bodies[h].position();
                let world = p.rotation * *local + p.translation;
                path.push(f32s((to_body * (world - body.translation)).to_array()));
            }
        }
        for (side, strips) in sim.aero.strips.iter().enumerate() {
            for s in strips {
                f.origins[side].push(f32s(s.point.to_array()));
                f.arrows[side].push(f32s((s.force() * ARROW_M_PER_N).to_array()));
            }
        }
        if sim.model.wing.membrane_k.is_some() {
            for (i, side) in sim.world.sides.iter().enumerate() {
                let rb = &bodies[side.wing];
                let frame = aero::wing_frame(&sim.model.wing, side.sign, rb.rotation());
                let free = sim.model.aero.strips.iter().zip(&sim.aero.strips[i]);
                for (strip, force) in free.filter(|(s, _)| !s.tied) {
                    // The chord turned by the last step's twist, in the wing's pose now.
                    let turned = frame.turned(force.twist, force.downstream);
                    let edge = aero::chord_point(rb.translation(), &turned, strip, 1.0);
                    f.edges[i].push(f32s(edge.to_array()));
                }
            }
        }
        f.com
            .push(f32s(probe::centre_of_mass(&sim.world).to_array()));
        f.t.push(sim.t);
        if f.t.len() >= BATCH {
            if let Err(e) = self.send_frames() {
                self.error.get_or_insert(e);
            }
        }
    }

    /// Frames captured so far (sent or not).
    pub fn frames(&self) -> usize {
        self.sent + self.frames.t.len()
    }

    /// Sends the frames left, the centre of mass's trajectory and the run's plots.
    pub fn finish(mut self, run: &Run) -> Result<(), RecordError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.send_frames()?;
        let path = |p: &str| format!("{}{p}", self.prefix);
        let s = &self.stream;
        let com: Vec<[f32; 3]> = run.samples.iter().map(|x| f32s(x.com)).collect();
        let trajectory = LineStrips3D::new([com])
            .with_colors([self.shade(0.6)])
            .with_radii([rerun::Radius::new_ui_points(1.5)]);
        s.log_static(path("brb/com_trajectory"), &trajectory)
            .map_err(write_err)?;
        // Under the fuselage, so in its frame: the robot views show them still about the body.
        let strokes = LineStrips3D::new(self.strokes.iter().map(|p| p.iter().copied()))
            .with_colors([self.shade(0.8)])
            .with_radii([rerun::Radius::new_ui_points(0.75)]);
        s.log_static(path("brb/fuselage/strokes"), &strokes)
            .map_err(write_err)?;
        let times = || TimeColumn::new_duration_secs(TIMELINE, run.samples.iter().map(|x| x.t));
        for (group, panels) in PLOTS {
            for (panel, _, columns) in *panels {
                for (k, name) in columns.iter().enumerate() {
                    let get = column(name);
                    let values: Vec<f64> = run.samples.iter().map(get).collect();
                    // A quantity the run does not have (theta_D without an abdomen).
                    if !values.iter().any(|v| v.is_finite()) {
                        continue;
                    }
                    let mut entity = format!("plots/{group}/{panel}/{name}");
                    let mut series = (*name).to_string();
                    if let Some(label) = &self.label {
                        entity = format!("{entity}/{label}");
                        series = format!("{series} {label}");
                    }
                    // The robot's hue; a pair's right side darker.
                    let shade = if k == 0 { 1.0 } else { RIGHT_SHADE };
                    let style = SeriesLines::new()
                        .with_names([series])
                        .with_colors([self.shade(shade)]);
                    s.log_static(entity.as_str(), &style).map_err(write_err)?;
                    let column = Scalars::new(values)
                        .columns_of_unit_batches()
                        .map_err(write_err)?;
                    s.send_columns(entity.as_str(), [times()], column)
                        .map_err(write_err)?;
                }
            }
        }
        Ok(())
    }

    /// The configuration's colour darkened by `k` (1 = itself).
    fn shade(&self, k: f32) -> rerun::Color {
        let [r, g, b] = self.colour.map(|c| (c as f32 * k).round() as u8);
        rerun::Color::from_rgb(r, g, b)
    }

    fn send_frames(&mut self) -> Result<(), RecordError> {
        let f = std::mem::take(&mut self.frames);
        let n = f.t.len();
        if n == 0 {
            return Ok(());
        }
        self.sent += n;
        let s = &self.stream;
        let path = |p: &str| format!("{}{p}", self.prefix);
        let times = || TimeColumn::new_duration_secs(TIMELINE, f.t.iter().copied());
        for ((part, tr), rot) in self.parts.iter().zip(f.translations).zip(f.rotations) {
            if tr.is_empty() {
                continue;
            }
            let pose = Transform3D::update_fields()
                .with_many_translation(tr)
                .with_many_quaternion(rot.into_iter().map(rerun::Quaternion::from_xyzw))
                .columns_of_unit_batches()
                .map_err(write_err)?;
            s.send_columns(path(&part.path()), [times()], pose)
                .map_err(write_err)?;
        }
        for (side, name) in SIDES.iter().enumerate() {
            let strips = f.arrows[side].len() / n;
            if strips == 0 {
                continue;
            }
            let arrows = Arrows3D::from_vectors(f.arrows[side].iter().copied())
                .with_origins(f.origins[side].iter().copied())
                .columns(std::iter::repeat_n(strips, n))
                .map_err(write_err)?;
            s.send_columns(path(&format!("{ARROWS}/{name}")), [times()], arrows)
                .map_err(write_err)?;
        }
        for (side, name) in SIDES.iter().enumerate() {
            let points = f.edges[side].len() / n;
            if points == 0 {
                continue;
            }
            let edges = LineStrips3D::new(f.edges[side].chunks(points).map(|c| c.to_vec()))
                .columns_of_unit_batches()
                .map_err(write_err)?;
            s.send_columns(path(&format!("{EDGES}/{name}")), [times()], edges)
                .map_err(write_err)?;
        }
        let com = Points3D::new(f.com)
            .columns_of_unit_batches()
            .map_err(write_err)?;
        s.send_columns(path("brb/com"), [times()], com)
            .map_err(write_err)
    }

    /// Each part's shape in its body's frame, from the model's dimensions; the arrows' and
    /// the centre of mass's style. Every part is drawn in the configuration's colour, each
    /// kind of part in its own shade of it ([`Part::shade`]): the robots apart by hue, the
    /// parts of one robot apart by lightness.
    fn log_geometry(&self, m: &Model) -> Result<(), RecordError> {
        let s = &self.stream;
        let path = |p: &str| format!("{}{p}", self.prefix);
        let t = &m.thorax;
        let c = &m.crank;
        let (w, th) = (t.plate_width, t.plate_thickness);
        // A box of `size` centred at `centre`, turned by `rot`, in the shade of `part`.
        let plate = |part: Part, centre: Vector, size: Vector, rot: Rotation| {
            Boxes3D::from_centers_and_sizes([f32s(centre.to_array())], [f32s(size.to_array())])
                .with_quaternions([rerun::Quaternion::from_xyzw(f32s(rot.to_array()))])
                .with_colors([self.shade(part.shade())])
                .with_fill_mode(rerun::FillMode::Solid)
        };
        let none = Rotation::IDENTITY;
        // A plate of `length` out along y from its body's origin, on side `i`.
        let beam = |part: Part, i: usize, length: f64| {
            let sign = [1.0, -1.0][i];
            plate(
                part,
                Vector::Y * (sign * length / 2.0),
                Vector::new(w, length, th),
                none,
            )
        };
        for part in &self.parts {
            let shape = match *part {
                Part::Fuselage => {
                    let f = &m.fuselage;
                    // The fuselage body's origin is its centre of mass (fuselage::centre).
                    plate(
                        *part,
                        Vector::new(f.nose_x - f.rod_length / 2.0, 0.0, -c.d2)
                            - fuselage::centre(m),
                        Vector::new(f.rod_length, f.rod_side, f.rod_side),
                        none,
                    )
                }
                // The crank and the rod run along their local +z (crank.rs).
                Part::Crank => plate(
                    *part,
                    Vector::Z * c.l5 / 2.0,
                    Vector::new(w, th, c.l5),
                    none,
                ),
                Part::Rod => plate(
                    *part,
                    Vector::Z * c.l4 / 2.0,
                    Vector::new(w, th, c.l4),
                    none,
                ),
                // The slider block at D, and the base plate out to C on each side.
                Part::Slider => plate(*part, Vector::ZERO, Vector::new(w, 2.0 * th, 2.0 * w), none),
                Part::Base(i) => beam(*part, i, t.l3),
                // The wing base runs out along y from A; the wall from C at Theta (thorax.rs).
                Part::WingBase(i) => beam(*part, i, t.l1),
                Part::Wall(i) => {
                    let sign = [1.0, -1.0][i];
                    let rot = Rotation::from_axis_angle(sign * Vector::X, t.big_theta);
                    plate(
                        *part,
                        rot * Vector::Y * (sign * t.l2 / 2.0),
                        Vector::new(w, t.l2, th),
                        rot,
                    )
                }
                Part::Wing(i) => {
                    let sign = [1.0, -1.0][i];
                    s.log_static(path(&part.path()), &membrane(m, sign, tint(self.colour)))
                        .map_err(write_err)?;
                    // The carbon spar along the leading edge, drawn a few pixels wide
                    // whatever the zoom: the wing's line is still seen edge-on and in the
                    // world view, where the robot is a few centimetres on screen.
                    let spar = wing::spar_dir(&m.wing, sign) * m.wing.l6;
                    let spar = LineStrips3D::new([[[0.0f32; 3], f32s(spar.to_array())]])
                        .with_colors([self.shade(part.shade())])
                        .with_radii([rerun::Radius::new_ui_points(2.0)]);
                    s.log_static(path(&format!("{}/spar", part.path())), &spar)
                        .map_err(write_err)?;
                    continue;
                }
                Part::Abdomen => {
                    let a = &m.abdomen;
                    // The rod from its front hinge at the slider's rest point, through the
                    // pivot (the frame's origin), to the rings at d5 (abdomen.rs).
                    let dir = a.rod_dir();
                    let front = -dir * a.d3.hypot(a.d4);
                    let rod = Capsules3D::from_endpoints_and_radii(
                        [f32s(front.to_array())],
                        [f32s((dir * a.d5).to_array())],
                        [4e-4f32],
                    )
                    .with_colors([self.shade(part.shade())]);
                    s.log_static(path(&part.path()), &rod).map_err(write_err)?;
                    // The 0.8 mm rod is under a pixel at the robot views' scale: its line
                    // beside it, a few pixels wide whatever the zoom.
                    let line = LineStrips3D::new([[
                        f32s(front.to_array()),
                        f32s((dir * a.d5).to_array()),
                    ]])
                    .with_colors([self.shade(part.shade())])
                    .with_radii([rerun::Radius::new_ui_points(2.0)]);
                    s.log_static(path("brb/abdomen/rod"), &line)
                        .map_err(write_err)?;
                    let size = Vector::new(a.ring_length, a.ring_length / 4.0, a.ring_length / 4.0);
                    let rings = plate(
                        *part,
                        dir * a.d5,
                        size,
                        Rotation::from_rotation_arc(Vector::X, dir),
                    );
                    s.log_static(path("brb/abdomen/rings"), &rings)
                        .map_err(write_err)?;
                    continue;
                }
            };
            s.log_static(path(&part.path()), &shape)
                .map_err(write_err)?;
        }
        let arrow_colour = self.shade(0.6);
        for side in SIDES {
            let style = Arrows3D::update_fields()
                .with_colors([arrow_colour])
                .with_radii([rerun::Radius::new_ui_points(1.0)]);
            s.log_static(path(&format!("{ARROWS}/{side}")), &style)
                .map_err(write_err)?;
            if m.wing.membrane_k.is_some() {
                let edge = LineStrips3D::update_fields()
                    .with_colors([self.shade(0.8)])
                    .with_radii([rerun::Radius::new_ui_points(1.0)]);
                s.log_static(path(&format!("{EDGES}/{side}")), &edge)
                    .map_err(write_err)?;
            }
        }
        let com_style = Points3D::update_fields()
            .with_colors([self.shade(0.6)])
            .with_radii([rerun::Radius::new_ui_points(5.0)]);
        s.log_static(path("brb/com"), &com_style).map_err(write_err)
    }
}

/// The wing's membrane in its body frame: the planform (`WingModel::chord`) between the spar
/// (r, the leading edge) and the trailing edge (s, the body's -x), cut at its corners.
fn membrane(m: &Model, sign: f64, colour: rerun::Color) -> Mesh3D {
    let w = &m.wing;
    let spar = wing::spar_dir(w, sign);
    let corner = w.l7 * w.phi.sin();
    let mut vertices = Vec::new();
    for r in [0.0, corner, w.l6] {
        vertices.push(f32s((spar * r).to_array()));
        vertices.push(f32s((spar * r - Vector::X * w.chord(r)).to_array()));
    }
    // Leading edge 2k, trailing edge 2k + 1.
    let triangles = [[0u32, 2, 3], [0, 3, 1], [2, 4, 5], [2, 5, 3]];
    Mesh3D::new(vertices)
        .with_triangle_indices(triangles)
        .with_albedo_factor(colour.0)
}

/// The getter of a CSV column.
fn column(name: &str) -> fn(&Sample) -> f64 {
    csv::COLUMNS
        .iter()
        .find(|c| c.0 == name)
        .unwrap_or_else(|| panic!("no CSV column `{name}`"))
        .1
}

fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|x| x as f32)
}
