//! Recordings, read back with rerun's own decoder: the robot's entities and the plots are
//! there, as many poses and scalars as the run has, the scalars equal to the CSV's; a run that
//! fails leaves nothing under the final name; several runs share one recording.

mod common;

use brb::output::recording::{self, Recording};
use brb::output::PALETTE;
use brb::rapier::prelude::{Rotation, Vector};
use common::brb_command;
use re_chunk::Chunk;
use re_log_types::{LogMsg, StoreKind};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What the recording holds for one entity.
#[derive(Debug, Default)]
struct Entity {
    /// Static chunks, by component name (`Boxes3D:half_sizes`...).
    statics: Vec<Chunk>,
    /// Rows on `sim_time`, and the chunks holding them.
    rows: usize,
    chunks: Vec<Chunk>,
}

impl Entity {
    /// Every value of a component over the time-ful chunks, in time order, and their times (s).
    fn series<T>(&self, component: re_chunk::ComponentIdentifier) -> Vec<(f64, Vec<T>)>
    where
        T: Copy,
        for<'a> T: re_chunk::ChunkComponentSlicer<Item<'a> = &'a [T]>,
    {
        let mut out = Vec::new();
        for c in &self.chunks {
            let times = c.timelines()[&"sim_time".into()].times_raw().to_vec();
            for (t, v) in times.iter().zip(c.iter_slices::<T>(component)) {
                out.push((*t as f64 * 1e-9, v.to_vec()));
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    fn has_static(&self, component: re_chunk::ComponentIdentifier) -> bool {
        self.statics
            .iter()
            .any(|c| c.components().contains_component(component))
    }

    fn static_values<T>(&self, component: re_chunk::ComponentIdentifier) -> Vec<T>
    where
        T: Copy,
        for<'a> T: re_chunk::ChunkComponentSlicer<Item<'a> = &'a [T]>,
    {
        values(&self.statics, component)
    }
}

/// Every value of `component` in `chunks`, in order.
fn values<T>(chunks: &[Chunk], component: re_chunk::ComponentIdentifier) -> Vec<T>
where
    T: Copy,
    for<'a> T: re_chunk::ChunkComponentSlicer<Item<'a> = &'a [T]>,
{
    chunks
        .iter()
        .flat_map(|c| {
            c.iter_slices::<T>(component)
                .flatten()
                .copied()
                .collect::<Vec<_>>()
        })
        .collect()
}

struct Decoded {
    entities: BTreeMap<String, Entity>,
    /// Chunks in the blueprint store.
    blueprint_chunks: usize,
    /// The blueprint store's chunks by entity (`/view/ID`, `/view/ID/EyeControls3D`...).
    blueprint: BTreeMap<String, Vec<Chunk>>,
}

/// Decodes an `.rrd` with rerun's decoder.
fn read(path: &Path) -> Decoded {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut entities: BTreeMap<String, Entity> = BTreeMap::new();
    let mut blueprint_chunks = 0;
    let mut blueprint: BTreeMap<String, Vec<Chunk>> = BTreeMap::new();
    for msg in re_log_encoding::DecoderApp::decode_lazy(file) {
        let LogMsg::ArrowMsg(store, arrow) = msg.expect("a valid rrd") else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
        if store.kind() == StoreKind::Blueprint {
            blueprint_chunks += 1;
            blueprint
                .entry(chunk.entity_path().to_string())
                .or_default()
                .push(chunk);
            continue;
        }
        let e = entities.entry(chunk.entity_path().to_string()).or_default();
        if chunk.is_static() {
            e.statics.push(chunk);
        } else {
            e.rows += chunk.num_rows();
            e.chunks.push(chunk);
        }
    }
    Decoded {
        entities,
        blueprint_chunks,
        blueprint,
    }
}

/// Every string of `component` in `chunks`.
fn strings(chunks: &[Chunk], component: re_chunk::ComponentIdentifier) -> Vec<String> {
    chunks
        .iter()
        .flat_map(|c| {
            c.iter_slices::<String>(component)
                .flatten()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// One view of a recording's blueprint, as the viewer reads it.
#[derive(Debug)]
struct View {
    /// `3D`, `TimeSeries`...
    class: String,
    name: String,
    origin: String,
    /// Its contents' query expressions (`+ /a/**`, `- /b/**`).
    contents: Vec<String>,
    /// Its `EyeControls3D`: position, look target (in the origin's frame), tracked entity.
    eye: Option<([f32; 3], [f32; 3])>,
    tracking: Vec<String>,
    /// Its `PlotLegend`'s visibility, where it sets one.
    legend: Option<bool>,
}

/// The views of `rec`'s blueprint.
fn views(rec: &Decoded) -> Vec<View> {
    use rerun::external::re_sdk_types::blueprint::archetypes::{
        EyeControls3D, PlotLegend, ViewBlueprint, ViewContents,
    };
    let empty = Vec::new();
    let at = |path: String| rec.blueprint.get(&path).unwrap_or(&empty);
    let one = |chunks: &[Chunk], c: re_chunk::ComponentIdentifier| {
        strings(chunks, c).pop().unwrap_or_default()
    };
    rec.blueprint
        .iter()
        .filter(|(path, _)| path.starts_with("/view/") && path.matches('/').count() == 2)
        .map(|(path, chunks)| {
            let eye = at(format!("{path}/EyeControls3D"));
            let position = values::<[f32; 3]>(eye, EyeControls3D::descriptor_position().component);
            let target = values::<[f32; 3]>(eye, EyeControls3D::descriptor_look_target().component);
            View {
                class: one(
                    chunks,
                    ViewBlueprint::descriptor_class_identifier().component,
                ),
                name: one(chunks, ViewBlueprint::descriptor_display_name().component),
                origin: one(chunks, ViewBlueprint::descriptor_space_origin().component),
                contents: strings(
                    at(format!("{path}/ViewContents")),
                    ViewContents::descriptor_query().component,
                ),
                eye: position.first().zip(target.first()).map(|(p, t)| (*p, *t)),
                tracking: strings(eye, EyeControls3D::descriptor_tracking_entity().component),
                legend: at(format!("{path}/PlotLegend"))
                    .iter()
                    .flat_map(|c| {
                        c.iter_slices::<bool>(PlotLegend::descriptor_visible().component)
                            .flat_map(|b| b.iter().collect::<Vec<_>>())
                            .collect::<Vec<_>>()
                    })
                    .next_back(),
            }
        })
        .collect()
}

/// The colour of the robot under `root` (its thorax wall's, drawn in the full colour).
fn robot_colour(rec: &Decoded, root: &str) -> u32 {
    let colour = rerun::Boxes3D::descriptor_colors().component;
    rec.entities[&format!("{root}/thorax/left/wall")].static_values::<u32>(colour)[0]
}

/// An opaque colour as rerun packs it.
fn rgba([r, g, b]: [u8; 3]) -> u32 {
    u32::from_be_bytes([r, g, b, 255])
}

/// The names a series entity's static `SeriesLines` give it.
fn series_names(e: &Entity) -> Vec<String> {
    strings(&e.statics, rerun::SeriesLines::descriptor_names().component)
}

fn out_dir(tag: &str) -> PathBuf {
    let dir = common::temp_dir(&format!("recording-{tag}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// `brb run SCENE --duration S ARGS... --out DIR` into a fresh folder for `tag`, which an
/// earlier run may be told to hold already by `prepare`.
fn run_into(
    tag: &str,
    scene: &str,
    duration: &str,
    args: &[&str],
    prepare: impl FnOnce(&Path),
) -> (PathBuf, std::process::Output) {
    let dir = out_dir(tag);
    std::fs::create_dir_all(&dir).unwrap();
    prepare(&dir);
    let d = dir.display().to_string();
    let mut all = vec!["run", scene, "--duration", duration];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", &d]);
    let o = brb_command().args(&all).output().unwrap();
    (dir, o)
}

/// The CSV as columns by header name.
fn csv(path: &Path) -> BTreeMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: BTreeMap<String, Vec<f64>> = header.iter().map(|h| (h.clone(), vec![])).collect();
    for line in lines {
        for (h, cell) in header.iter().zip(line.split(',')) {
            cols.get_mut(h)
                .unwrap()
                .push(cell.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

const BODIES: [&str; 13] = [
    "/brb/fuselage",
    "/brb/thorax/left/wing_base",
    "/brb/thorax/left/wall",
    "/brb/thorax/left/base",
    "/brb/thorax/right/wing_base",
    "/brb/thorax/right/wall",
    "/brb/thorax/right/base",
    "/brb/crank",
    "/brb/rod",
    "/brb/slider",
    "/brb/wing/left",
    "/brb/wing/right",
    "/brb/abdomen",
];

fn translation() -> re_chunk::ComponentIdentifier {
    rerun::Transform3D::descriptor_translation().component
}

fn scalars() -> re_chunk::ComponentIdentifier {
    rerun::Scalars::descriptor_scalars().component
}

/// `brb run` on the undulating bench: the entity tree with its geometry, a pose per CSV row
/// for every body, the scalars equal to the CSV's at the CSV's times, and a blueprint.
#[test]
fn a_bench_run_is_recorded_beside_its_csv() {
    let (dir, o) = run_into("bench", "scenes/bench-undulating.toml", "0.04", &[], |_| {});
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        names_in(&dir),
        ["bench-undulating.csv", "bench-undulating.rrd"]
    );
    let cols = csv(&dir.join("bench-undulating.csv"));
    let rows = cols["t_s"].len();
    assert!(rows > 30, "{rows} CSV rows");
    let rec = read(&dir.join("bench-undulating.rrd"));
    assert!(rec.blueprint_chunks > 0, "no blueprint");
    assert!(rec.entities.contains_key("/world/ground"));
    for body in BODIES {
        let e = rec
            .entities
            .get(body)
            .unwrap_or_else(|| panic!("no {body}"));
        // sim.record_hz = sim.sample_hz: one frame per CSV row, the same decimation.
        let poses = e.series::<[f32; 3]>(translation());
        assert_eq!(poses.len(), rows, "{body}: poses");
        for ((t, _), t_csv) in poses.iter().zip(&cols["t_s"]) {
            assert!(
                (t - t_csv).abs() < 1e-9,
                "{body}: frame at {t} s, CSV row at {t_csv} s"
            );
        }
    }
    // Geometry, static, in each body's frame.
    let boxes = rerun::Boxes3D::descriptor_half_sizes().component;
    for body in [
        "/brb/fuselage",
        "/brb/crank",
        "/brb/thorax/left/wall",
        "/brb/abdomen/rings",
    ] {
        assert!(rec.entities[body].has_static(boxes), "{body}: no box");
    }
    let mesh = rerun::Mesh3D::descriptor_vertex_positions().component;
    assert!(rec.entities["/brb/wing/left"].has_static(mesh));
    let capsule = rerun::Capsules3D::descriptor_lengths().component;
    assert!(rec.entities["/brb/abdomen"].has_static(capsule));
    // The wing moves: its rotation differs between the first and the last frame.
    let quat = rerun::Transform3D::descriptor_quaternion().component;
    let q = rec.entities["/brb/wing/left"].series::<[f32; 4]>(quat);
    assert!(
        q.first().unwrap().1 != q.last().unwrap().1,
        "the wing never turned"
    );
    // Strip forces: 20 arrows a frame on each wing.
    let arrows = rerun::Arrows3D::descriptor_vectors().component;
    let a = rec.entities["/brb/aero_1cm_per_mN/left"].series::<[f32; 3]>(arrows);
    assert_eq!(a.len(), rows);
    assert!(a.iter().all(|(_, v)| v.len() == 20));
    // Every plotted series has a value per CSV row, equal to the CSV's.
    let mut plotted = 0;
    for (group, panels) in recording::PLOTS {
        for (panel, _, columns) in *panels {
            for name in *columns {
                let path = format!("/plots/{group}/{panel}/{name}");
                let e = rec
                    .entities
                    .get(&path)
                    .unwrap_or_else(|| panic!("no {path}"));
                assert_eq!(e.rows, rows, "{path}");
                let values = e.series::<f64>(scalars());
                for ((t, v), (t_csv, v_csv)) in
                    values.iter().zip(cols["t_s"].iter().zip(&cols[*name]))
                {
                    assert!((t - t_csv).abs() < 1e-9, "{path}: {t} s vs {t_csv} s");
                    assert_eq!(v[0], *v_csv, "{path} at {t} s");
                }
                plotted += 1;
            }
        }
    }
    assert!(plotted >= 25, "{plotted} series");
    let _ = std::fs::remove_dir_all(&dir);
}

/// At half the sample rate the poses are decimated, the plots are not.
#[test]
fn the_recording_rate_decimates_the_frames() {
    let (dir, o) = run_into(
        "rate",
        "scenes/bench-none.toml",
        "0.04",
        &["--set", "sim.record_hz=500"],
        |_| {},
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = csv(&dir.join("bench-none.csv"))["t_s"].len();
    let rec = read(&dir.join("bench-none.rrd"));
    let poses = rec.entities["/brb/crank"].rows;
    assert_eq!(poses, (rows - 1) / 2 + 1, "{rows} CSV rows");
    assert_eq!(rec.entities["/plots/flapping/crank/crank_deg"].rows, rows);
    // Without an abdomen there is no abdomen body, and no theta_D series.
    assert!(!rec.entities.contains_key("/brb/abdomen"));
    assert!(!rec
        .entities
        .contains_key("/plots/abdomen/theta_d/theta_d_deg"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run that diverges keeps what it recorded as NAME.partial.rrd, readable, and leaves no
/// NAME.rrd (an earlier one is removed) and no temporary file.
#[test]
fn a_failed_run_leaves_no_rrd_under_its_final_name() {
    let (dir, o) = run_into(
        "failed",
        "scenes/bench-undulating.toml",
        "0.05",
        &["--set", "thorax.k_mnm_per_rad=1e9"],
        |dir| std::fs::write(dir.join("bench-undulating.rrd"), b"an earlier run").unwrap(),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("bench-undulating.partial.rrd"), "{stderr}");
    assert_eq!(
        names_in(&dir),
        [
            "bench-undulating.partial.csv",
            "bench-undulating.partial.rrd"
        ]
    );
    let rows = csv(&dir.join("bench-undulating.partial.csv"))["t_s"].len();
    let rec = read(&dir.join("bench-undulating.partial.rrd"));
    assert_eq!(
        rec.entities["/plots/flapping/theta_a/theta_a_left_deg"].rows,
        rows
    );
    assert!(rec.entities["/brb/fuselage"].rows >= 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--no-record` writes the CSV only.
#[test]
fn no_record_writes_no_rrd() {
    let (dir, o) = run_into(
        "off",
        "scenes/bench-none.toml",
        "0.002",
        &["--no-record"],
        |_| {},
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(names_in(&dir), ["bench-none.csv"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two bench configurations recorded from two threads into one recording: each robot under
/// its name, offset along y to either side (the first on the left), its series beside the other's in every panel and
/// in its robot's colour.
#[test]
fn two_configurations_share_one_recording() {
    let dir = out_dir("two");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("two.rrd");
    let load = |s: &str| brb::commands::runner::load_model(Path::new(s), &[], Some(0.02)).unwrap();
    let models = [
        load("scenes/bench-none.toml"),
        load("scenes/bench-undulating.toml"),
    ];
    let opts = recording::Options {
        file: Some(path.clone()),
        ..Default::default()
    };
    let rec = Recording::create("two", &[&models[0], &models[1]], &opts).unwrap();
    let rows: Vec<usize> = std::thread::scope(|scope| {
        let handles: Vec<_> = models
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let mut r = rec.recorder(i, m).unwrap();
                scope.spawn(move || {
                    let run = recording::run(m, &mut r).unwrap();
                    r.finish(&run).unwrap();
                    run.samples.len()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(rec.finish(None).unwrap(), Some(path.clone()));
    assert_eq!(names_in(&dir), ["two.rrd"]);
    let d = read(&path);
    let y =
        |name: &str| d.entities[&format!("/{name}")].static_values::<[f32; 3]>(translation())[0][1];
    // The first on the left (+y), as the robot views are ordered.
    assert!(y("bench-none") > 0.0 && y("bench-undulating") < 0.0);
    assert!(!d.entities.contains_key("/bench-none/brb/abdomen"));
    let colour = rerun::Boxes3D::descriptor_colors().component;
    let line = rerun::SeriesLines::descriptor_colors().component;
    for (name, rows) in ["bench-none", "bench-undulating"].iter().zip(rows) {
        assert_eq!(
            d.entities[&format!("/{name}/brb/crank")].rows,
            rows,
            "{name}"
        );
        let series = &d.entities[&format!("/plots/flapping/crank/crank_deg/{name}")];
        assert_eq!(series.rows, rows, "{name}");
        let robot =
            d.entities[&format!("/{name}/brb/thorax/left/wall")].static_values::<u32>(colour);
        assert_eq!(series.static_values::<u32>(line), robot, "{name}: colours");
        let label = series_names(series);
        assert!(label[0].contains(name), "{label:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A free flight records too: the fuselage moves, and the recorded centre of mass is the
/// CSV's at every frame (to f32); with the membrane's give, each wing's trailing edge where
/// the give turns it.
#[test]
fn a_free_flight_is_recorded() {
    let (dir, o) = run_into(
        "flight",
        "scenes/flight-undulating.toml",
        "0.03",
        &[],
        |_| {},
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cols = csv(&dir.join("flight-undulating.csv"));
    let rows = cols["t_s"].len();
    let rec = read(&dir.join("flight-undulating.rrd"));
    let poses = rec.entities["/brb/fuselage"].series::<[f32; 3]>(translation());
    assert_eq!(poses.len(), rows);
    assert!(poses[0].1 != poses[rows - 1].1, "the fuselage never moved");
    let positions = rerun::Points3D::descriptor_positions().component;
    let com = rec.entities["/brb/com"].series::<[f32; 3]>(positions);
    assert_eq!(com.len(), rows);
    for (i, (t, p)) in com.iter().enumerate() {
        for (k, axis) in ["com_x_m", "com_y_m", "com_z_m"].iter().enumerate() {
            let v = cols[*axis][i];
            assert!(
                (p[0][k] as f64 - v).abs() <= 1e-6 * v.abs().max(1.0),
                "{axis} at {t} s: {} recorded, {v} in the CSV",
                p[0][k]
            );
        }
    }
    assert!(
        rec.entities["/world/ground"].has_static(rerun::Boxes3D::descriptor_centers().component)
    );
    let z = rec.entities["/plots/flight/z/com_z_m"].series::<f64>(scalars());
    assert_eq!(z.len(), rows);
    // The membrane's give, frame by frame: each wing's free strips' trailing edges, each on its
    // turned chord, which stays square to the span: sqrt(r^2 + c^2) from the spar's root.
    let m = common::model("scenes/flight-undulating.toml", &[]);
    let free: Vec<_> = m.aero.strips.iter().filter(|s| !s.tied).collect();
    let strips = rerun::LineStrips3D::descriptor_strips().component;
    for side in ["left", "right"] {
        let edges: Vec<Vec<[f32; 3]>> = rec.entities
            [&format!("/brb/membrane_trailing_edge/{side}")]
            .chunks
            .iter()
            .flat_map(|c| {
                c.iter_component::<rerun::components::LineStrip3D>(strips)
                    .map(|row| row[0].0.iter().map(|p| p.0).collect())
                    .collect::<Vec<_>>()
            })
            .collect();
        let wing = &rec.entities[&format!("/brb/wing/{side}")];
        let roots = wing.series::<[f32; 3]>(translation());
        let quats = wing.series::<[f32; 4]>(rerun::Transform3D::descriptor_quaternion().component);
        assert_eq!(edges.len(), rows);
        let mut most = 0.0f64;
        for ((edge, (_, root)), (_, q)) in edges.iter().zip(&roots).zip(&quats) {
            assert_eq!(edge.len(), free.len());
            // The rigid membrane's chord, the body's -x: the twist is the turned chord's angle
            // from it.
            let [x, y, z, w] = q[0].map(f64::from);
            let rigid = Rotation::from_xyzw(x, y, z, w) * -Vector::X;
            for (p, s) in edge.iter().zip(&free) {
                let d = Vector::from_array(p.map(f64::from))
                    - Vector::from_array(root[0].map(f64::from));
                let want = s.r.hypot(s.chord);
                assert!(
                    (d.length() - want).abs() < 1e-6,
                    "{} against {want} m",
                    d.length()
                );
                let twist = (d.dot(rigid) / s.chord).clamp(-1.0, 1.0).acos();
                most = most.max(twist);
            }
        }
        // The give turns the membrane well off the rigid wing's plane in flight.
        println!("{side}: largest twist drawn {:.1} deg", most.to_degrees());
        assert!(most.to_degrees() > 5.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `brb validate` records the trial beside the simulation: its body frame at every trial
/// frame, released where the simulation is, with the trial's attitude; its path; and its
/// series in the flight panels equal to the trial's.
#[test]
fn validate_records_the_trial_beside_the_simulation() {
    let dir = out_dir("validate");
    let o = brb_command()
        .args([
            "validate",
            "scenes/flight-undulating.toml",
            "--mocap",
            "assets/mocap/undulating.csv",
            "--duration",
            "0.03",
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The trial from its let-go on, where the simulation starts.
    let whole = brb::analysis::mocap::Trial::read(
        Path::new("assets/mocap/undulating.csv"),
        brb::analysis::mocap::Correction::Left,
    )
    .unwrap()
    .trajectory();
    let trial = whole.from(brb::analysis::mocap::let_go(&whole).unwrap().t_s);
    let cols = csv(&dir.join("flight-undulating.csv"));
    let rec = read(&dir.join("validate-flight-undulating.rrd"));
    // It opens on the robot, beside the world view where the trial is.
    check_layout(&views(&rec), &["flight-undulating"], &["/brb".to_string()]);
    // Alone, the undulating robot keeps the colour it has in a comparison of the three.
    assert_eq!(robot_colour(&rec, "/brb"), rgba(PALETTE[2]));
    let sim = rec.entities["/brb/fuselage"].series::<[f32; 3]>(translation());
    assert_eq!(sim.len(), cols["t_s"].len());
    let body = &rec.entities["/mocap/body"];
    let at = body.series::<[f32; 3]>(translation());
    assert_eq!(at.len(), trial.t.len());
    let close = |a: f32, b: f64| (a as f64 - b).abs() <= 1e-5 * b.abs().max(1.0);
    // Released where the simulation is, horizontally; at its own height.
    let (x0, y0) = (cols["com_x_m"][0], cols["com_y_m"][0]);
    for (i, (t, p)) in at.iter().enumerate() {
        assert!(close(*t as f32, trial.t[i]), "frame {i}: {t} s");
        let want = [
            trial.pos[i][0] - trial.pos[0][0] + x0,
            trial.pos[i][1] - trial.pos[0][1] + y0,
            trial.pos[i][2],
        ];
        for k in 0..3 {
            assert!(close(p[0][k], want[k]), "frame {i}: {:?} vs {want:?}", p[0]);
        }
    }
    let quaternion = rerun::Transform3D::descriptor_quaternion().component;
    let q = body.series::<[f32; 4]>(quaternion);
    assert_eq!(q.len(), trial.t.len());
    for (i, (_, q)) in q.iter().enumerate().step_by(20) {
        let [x, y, z, w] = q[0].map(f64::from);
        let rpy = brb::model::frames::rpy(brb::rapier::prelude::Rotation::from_xyzw(x, y, z, w));
        for k in 0..3 {
            assert!(
                (rpy[k] - trial.rpy[i][k]).abs() < 1e-5,
                "frame {i}: {rpy:?} vs {:?}",
                trial.rpy[i]
            );
        }
    }
    assert!(rec.entities["/mocap/trajectory"]
        .has_static(rerun::LineStrips3D::descriptor_strips().component));
    // Its attitude series is against the path, unwrapped, as the simulation's.
    let pitch = rec.entities["/plots/flight/pitch/trial_path_pitch_deg"].series::<f64>(scalars());
    assert_eq!(pitch.len(), trial.t.len());
    let attitude = trial.attitude();
    for (i, (_, v)) in pitch.iter().enumerate() {
        assert!((v[0] - attitude[i][1].to_degrees()).abs() < 1e-9);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `brb compare --mocap`: each trial is recorded beside its robot, under that robot's
/// `/NAME` (and so at its offset), with its path, its body and its series.
#[test]
fn compare_records_each_trial_beside_its_robot() {
    let dir = out_dir("compare-trials");
    let o = brb_command()
        .args([
            "compare",
            "scenes/flight-fixed.toml",
            "scenes/flight-undulating.toml",
            "--mocap",
            "assets/mocap",
            "--duration",
            "0.03",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::stderr(&o));
    let d = read(&dir.join("comparison.rrd"));
    for name in ["flight-fixed", "flight-undulating"] {
        for part in ["trajectory", "body"] {
            let path = format!("/{name}/mocap/{part}");
            assert!(d.entities.contains_key(&path), "{path} missing");
        }
        assert!(d.entities[&format!("/{name}/mocap/body")].rows > 100);
        let series = format!("/plots/flight/z/{name}_trial_com_z_m");
        assert!(d.entities.contains_key(&series), "{series} missing");
        // Named after its scene as written (a scene name may hold `_`).
        let label = series_names(&d.entities[&series]);
        assert_eq!(label, [format!("{name} trial com_z_m")]);
        // Its robot in its configuration's colour, the trial in that colour's tint.
        let want = if name == "flight-fixed" { 1 } else { 2 };
        let [r, g, b] = PALETTE[want];
        assert_eq!(robot_colour(&d, &format!("/{name}/brb")), rgba([r, g, b]));
        let line = rerun::SeriesLines::descriptor_colors().component;
        let tint = [r, g, b].map(|c| c / 2 + 128);
        assert_eq!(d.entities[&series].static_values::<u32>(line), [rgba(tint)]);
    }
    assert!(!d.entities.contains_key("/mocap/body"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A trial's series in a shared recording carry its scene's name as written, `_` and all.
#[test]
fn a_trial_series_is_named_after_its_scene() {
    let dir = out_dir("trial-names");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("names.rrd");
    let load = |s: &str, name: &str| {
        brb::commands::runner::load_model(Path::new(s), &[format!("name={name}")], Some(0.01))
            .unwrap()
    };
    let models = [
        load("scenes/flight-fixed.toml", "my_fixed"),
        load("scenes/flight-none.toml", "none"),
    ];
    let opts = recording::Options {
        file: Some(path.clone()),
        ..Default::default()
    };
    let rec = Recording::create("names", &[&models[0], &models[1]], &opts).unwrap();
    let trial = brb::analysis::mocap::Trial::read(
        Path::new("assets/mocap/fixed.csv"),
        brb::analysis::mocap::Correction::Left,
    )
    .unwrap()
    .trajectory();
    rec.log_trial(0, &trial, [0.0; 3], 0.25).unwrap();
    rec.finish(None).unwrap();
    let d = read(&path);
    let series = &d.entities["/plots/flight/z/my_fixed_trial_com_z_m"];
    let label = series_names(series);
    assert_eq!(label, ["my_fixed trial com_z_m"]);
    assert!(d.entities.contains_key("/my_fixed/mocap/body"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The robot views of `views` and the one world view, checked against what a recording of the
/// configurations `names` (entity roots `roots`) must open on: one 3D view per configuration
/// in its robot's body frame (its origin its fuselage), holding that robot and no other, with
/// an eye near enough that the wingspan fills most of the view; one world view over
/// everything but the plots; every plot panel.
fn check_layout(views: &[View], names: &[&str], roots: &[String]) {
    let spatial: Vec<&View> = views.iter().filter(|v| v.class == "3D").collect();
    assert_eq!(spatial.len(), names.len() + 1, "{spatial:#?}");
    for (name, root) in names.iter().zip(roots) {
        let fuselage = format!("{root}/fuselage");
        let own: Vec<&&View> = spatial
            .iter()
            .filter(|v| v.origin == fuselage || v.tracking.contains(&fuselage))
            .collect();
        assert_eq!(
            own.len(),
            1,
            "{name}: views following {fuselage}: {spatial:#?}"
        );
        let v = own[0];
        assert!(v.name.contains(name), "{name}: {v:?}");
        assert!(v.contents.contains(&format!("+ {root}/**")), "{v:?}");
        // No other robot in it.
        for other in roots.iter().filter(|r| *r != root) {
            assert!(
                v.contents.iter().all(|c| !c.contains(other.as_str())),
                "{v:?}"
            );
        }
        // From its eye the span (0.39 m) takes between half and all of the 55 deg view.
        let (p, t) = v.eye.unwrap_or_else(|| panic!("{name}: no eye: {v:?}"));
        let d = (0..3).map(|k| (p[k] - t[k]).powi(2)).sum::<f32>().sqrt();
        let span_deg = 2.0 * (0.195 / d).atan().to_degrees();
        assert!(
            (27.5..55.0).contains(&span_deg),
            "{name}: the span takes {span_deg} deg from {d} m"
        );
    }
    let world: Vec<&&View> = spatial.iter().filter(|v| v.origin == "/").collect();
    assert_eq!(world.len(), 1, "{spatial:#?}");
    assert!(world[0].contents.contains(&"+ /**".to_string()));
    assert!(world[0].contents.contains(&"- /plots/**".to_string()));
    let plots: Vec<&View> = views.iter().filter(|v| v.class == "TimeSeries").collect();
    // No legend to cover the curves.
    for v in &plots {
        assert_eq!(v.legend, Some(false), "{}: its legend", v.origin);
    }
    let panels: usize = recording::PLOTS.iter().map(|(_, p)| p.len()).sum();
    assert_eq!(plots.len(), panels);
    for (group, panels) in recording::PLOTS {
        for (panel, title, columns) in *panels {
            let origin = format!("/plots/{group}/{panel}");
            assert!(
                plots.iter().any(|v| v.origin == origin && v.name == *title),
                "no plot view on {origin}"
            );
            assert!(
                columns.len() <= 2,
                "{origin}: a pair at most, named in its title"
            );
        }
    }
}

/// `brb compare` of the three flights with their trials opens on the robots: one view per
/// configuration following its fuselage, the world view (its name saying how far apart the
/// recording puts the robots), every plot panel; the robots side by side, more than a
/// wingspan apart; each robot's stroke paths in its body frame; the trials' entities there.
#[test]
fn a_comparison_recording_opens_on_each_robot() {
    let dir = out_dir("compare-layout");
    let names = ["flight-none", "flight-fixed", "flight-undulating"];
    let scenes: Vec<String> = names.iter().map(|n| format!("scenes/{n}.toml")).collect();
    let o = brb_command()
        .arg("compare")
        .args(&scenes)
        .args(["--mocap", "assets/mocap", "--duration", "0.03", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::stderr(&o));
    let d = read(&dir.join("comparison.rrd"));
    let roots: Vec<String> = names.iter().map(|n| format!("/{n}/brb")).collect();
    let v = views(&d);
    check_layout(&v, &names, &roots);
    let world = v.iter().find(|v| v.origin == "/").unwrap();
    let spacing = format!("{} m apart", recording::SPACING_M);
    assert!(world.name.contains(&spacing), "{world:?}");
    // Side by side, a wingspan and more apart, the first on the left (+y).
    let y: Vec<f32> = names
        .iter()
        .map(|n| d.entities[&format!("/{n}")].static_values::<[f32; 3]>(translation())[0][1])
        .collect();
    for pair in y.windows(2) {
        assert!(pair[0] - pair[1] > 0.39, "robots at y = {y:?}");
    }
    let strips = rerun::LineStrips3D::descriptor_strips().component;
    for (name, root) in names.iter().zip(&roots) {
        // The wing tips' paths, and the abdomen's where there is one.
        let strokes = &d.entities[&format!("{root}/fuselage/strokes")];
        let n = strokes.statics.iter().map(|c| c.num_rows()).sum::<usize>();
        assert_eq!(n, 1, "{name}");
        let paths: usize = strokes
            .statics
            .iter()
            .flat_map(|c| {
                c.iter_component::<rerun::components::LineStrip3D>(strips)
                    .map(|row| row.len())
                    .collect::<Vec<_>>()
            })
            .sum();
        assert_eq!(paths, if *name == "flight-none" { 2 } else { 3 }, "{name}");
        assert!(d.entities.contains_key(&format!("{root}/wing/left/spar")));
        for part in ["trajectory", "body"] {
            let path = format!("/{name}/mocap/{part}");
            assert!(d.entities.contains_key(&path), "{path} missing");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
