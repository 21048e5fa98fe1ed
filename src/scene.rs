//! Scene files: the robot and the experiment as plain data, in the units the file writes.
//!
//! A scene is TOML. An experiment file names the robot file it builds on with
//! `include = "brb.toml"` and overrides only what it changes; `--set key.path=value`
//! overrides on the command line use the same dotted paths. Loading merges the layers
//! (included file, then the file itself, then `--set`), deserializes the result into
//! [`Scene`] (every key required, unknown keys refused) and validates the physics
//! (positive lengths and masses, a linkage that can be assembled, a monotonic band
//! curve, ...). Every error names the file, the line and column where the key was
//! written, the key path and the reason.
//!
//! Units: keys whose value is not SI say their unit in their name (`_mm`, `_deg`, `_g`,
//! `_mnm_per_rad`); [`crate::model::Model::compile`] converts everything to SI once.

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Everything that can be wrong with a scene. Each variant says where and why.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{col}: TOML syntax error: {reason}")]
    Syntax {
        file: PathBuf,
        line: usize,
        col: usize,
        reason: String,
    },
    #[error("{}: key `{key}`: {reason}{}", where_(.file, .pos), hint_(.hint))]
    Key {
        file: PathBuf,
        pos: Option<(usize, usize)>,
        key: String,
        reason: String,
        hint: Option<String>,
    },
    #[error("{file}: include cycle: {chain}")]
    IncludeCycle { file: PathBuf, chain: String },
}

fn where_(file: &Path, pos: &Option<(usize, usize)>) -> String {
    match pos {
        Some((l, c)) => format!("{}:{l}:{c}", file.display()),
        None => file.display().to_string(),
    }
}

fn hint_(hint: &Option<String>) -> String {
    hint.as_ref().map(|h| format!(" ({h})")).unwrap_or_default()
}

impl SceneError {
    /// The dotted key path the error is about, where there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            SceneError::Key { key, .. } => Some(key),
            _ => None,
        }
    }
}

/// The abdomen configurations the paper compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AbdomenConfig {
    /// No rings: the abdomen rod and its mass are absent.
    None,
    /// Rings on a rigid rod at the undulating rest pose: same centre of mass, no swing.
    Fixed,
    /// The rod pivots on the fuselage and is driven by the thorax base through a hinge.
    Undulating,
}

/// How the air acts on the wings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AeroModel {
    /// No air at all: the mechanism alone.
    None,
    /// A lumped quadratic drag torque on each flapping hinge, `-c θ'|θ'|`, with `c` from the
    /// planform: the mechanism's test model.
    Quadratic,
    /// Quasi-steady blade elements (Section III-B): drag and lift on every spanwise strip,
    /// from its own motion.
    Blade,
}

/// Where the multibody tree is cut to close the crank-slider loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SliderLayout {
    /// The slider on a prismatic tree joint, the rod closed on it by an impulse joint at D.
    Guide,
    /// The slider hangs from the rod (a tree hinge at D) and an impulse joint keeps it on its
    /// guide: the crank's dead centres then lie inside the tree, where reduced coordinates
    /// handle them exactly, and the closure's rows stay well conditioned.
    Rod,
}

/// Where the blade-element coefficients take their angle of attack from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AoaMode {
    /// The angle between each strip's actual chord and its incident air.
    Geometric,
    /// The paper's constant angle (`aero.paper_aoa_deg`, 70 deg from the flight video).
    Paper,
}

/// Where along each strip's chord the blade-element force acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentreOfPressure {
    /// A quarter chord behind the leading edge, as the paper takes it (Eq. 23, after Sun).
    #[default]
    QuarterChord,
    /// Moving aft with the angle of attack, x_cp / c = 0.05 + 0.82 alpha / pi, as measured on
    /// revolving wings by Dickinson et al. (1999) and used for passive pitching by Whitney
    /// and Wood (2010): a quarter chord at 47 deg, 0.37 c at 70 deg.
    Dickinson,
    /// A flat plate's two exact limits joined linearly, x_cp / c = 0.25 + 0.5 alpha / pi: the
    /// quarter chord of thin-aerofoil theory in attached flow, the mid-chord of symmetric
    /// separation at 90 deg; 0.44 c at 70 deg.
    FlatPlate,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thorax {
    /// Wing-base linkage, A to B (Table I).
    pub l1_mm: f64,
    /// Thoracic-wall linkage, B to C.
    pub l2_mm: f64,
    /// Thorax-base linkage, D to C.
    pub l3_mm: f64,
    /// Tergum half-length: symmetry plane to A.
    pub d1_mm: f64,
    /// Stiffness of the TPU flexures A, B, C (paper: 1.57 mN m/rad, K = E I / H).
    pub k_mnm_per_rad: f64,
    /// Fore-aft width of the PLA plates (for their inertia and drawing).
    pub plate_width_mm: f64,
    pub plate_thickness_mm: f64,
    pub wing_base_mass_g: f64,
    pub wall_mass_g: f64,
    /// The thoracic base plate, rigid with the slider, both sides together.
    pub base_mass_g: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crank {
    /// Connecting rod, crank pin E to slider D.
    pub l4_mm: f64,
    /// Crank radius, O to E.
    pub l5_mm: f64,
    /// Distance from the crank centre O to the slider's rest position D.
    pub d2_mm: f64,
    pub crank_mass_g: f64,
    pub rod_mass_g: f64,
    /// Crank angle at the start, from the slider's line (0 = slider at the top = wings at
    /// maximum upstroke), positive in the band's sense of rotation.
    pub start_deg: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    /// Turns wound before release.
    pub turns_wound: f64,
    /// Torque against turns left: `[[turns_left, torque_nm], ...]`, rising, starting at 0 turns.
    pub torque_curve: Vec<[f64; 2]>,
    /// Rubber mass: its share of the crank's inertia.
    pub mass_g: f64,
    /// Radius of the twisted bundle.
    pub bundle_radius_mm: f64,
    /// Viscous loss on the crank's rate relative to the fuselage: the rubber's hysteresis
    /// and the crank-slider's friction, lumped.
    pub damping_mnm_s_per_rad: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wing {
    /// Span of one wing, along the leading-edge spar from the flapping axis (Table II).
    pub l6_mm: f64,
    /// Inner edge of the hindwing.
    pub l7_mm: f64,
    /// Root chord.
    pub cr_mm: f64,
    /// Angle between the hindwing's inner edge and the flapping axis.
    pub phi_deg: f64,
    /// Mass of one wing (spar + membrane).
    pub m1_g: f64,
    /// Spanwise position of one wing's centre of mass.
    pub rc_mm: f64,
    /// One wing's moment of inertia about the flapping axis.
    pub i_wing_kg_m2: f64,
    /// Spar angle above the wing-base plate.
    pub dihedral_deg: f64,
    /// Body-x of the leading-edge spar (origin at the slider's rest point).
    pub spar_x_mm: f64,
    /// Feathering hinge along the spar: `false` makes the wing rigid with its wing base.
    pub feathering: bool,
    /// Torsional stiffness of the feathering hinge (stands in for the hindwing rod tie).
    pub feather_k_mnm_per_rad: f64,
    /// The hindwing's inner edge tied to the frame rod (Section II-C): the planform inside
    /// the tie (r < l7 sin Phi) moves with the fuselage, and its air load acts on it.
    pub hindwing_tie: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Abdomen {
    pub config: AbdomenConfig,
    /// Pivot behind the slider's rest position (Table III).
    pub d3_mm: f64,
    /// Pivot above the slider's rest position.
    pub d4_mm: f64,
    /// Abdomen centre of mass behind the pivot.
    pub d5_mm: f64,
    /// Abdomen mass (rings and rod).
    pub m2_g: f64,
    /// Length over which the rings are spread (their inertia about their centre).
    pub ring_length_mm: f64,
    /// Stiffness of the TPU hinge joining the rod to the thorax base.
    pub hinge_k_mnm_per_rad: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fuselage {
    /// Clamped to the world (bench) or free (flight).
    pub clamped: bool,
    /// Mass of the rod, posts, hooks and markers.
    pub mass_g: f64,
    /// Body-x of the nose (foremost point), origin at the slider's rest point.
    pub nose_x_mm: f64,
    /// Length of the square carbon rod.
    pub rod_length_mm: f64,
    /// Centre of mass behind the foremost point (Table III's d_c): the lever of the paper's
    /// pitching moment, Eq. (23), and the target of `com_behind_nose_mm`.
    pub dc_mm: f64,
    /// Centre of mass of the fuselage body (rod, posts, hooks, markers and the band's mass)
    /// behind the nose.
    pub com_behind_nose_mm: f64,
    /// Height of the fuselage body's centre of mass above the slider's rest point D (body z).
    pub com_height_mm: f64,
    /// Length of the band between its hooks (its mass is spread along it, for the inertia).
    pub band_length_mm: f64,
}

/// Free flight: release and the end of the flight.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flight {
    /// Height of the robot's slider point D at release, world z.
    pub release_height_m: f64,
    /// Forward (world x) and vertical speed at release.
    pub release_speed_m_s: f64,
    pub release_climb_m_s: f64,
    /// Pitch rate at release, the motion-capture sign (negative = nose going up).
    pub release_pitch_rate_deg_s: f64,
    /// Pitch at release, the motion-capture sign (negative = nose up); 0 is level.
    pub release_pitch_deg: f64,
    /// The floor: the flight ends at first contact.
    pub ground_z_m: f64,
    /// The tracked volume: leaving it also ends the flight.
    pub arena_min_m: [f64; 3],
    pub arena_max_m: [f64; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aero {
    pub model: AeroModel,
    pub rho_kg_m3: f64,
    pub nu_m2_s: f64,
    /// Normal-force coefficient of the flat wing in the quadratic model.
    pub drag_cd: f64,
    /// Blade elements: spanwise strips per wing.
    pub strips: usize,
    /// Blade elements: angle of attack from the geometry or held at the paper's value.
    pub aoa: AoaMode,
    pub paper_aoa_deg: f64,
    /// Blade elements: chordwise point of action of each strip's force.
    #[serde(default)]
    pub centre_of_pressure: CentreOfPressure,
    /// Reference speed of Re = cbar U_ref / nu. Absent: U_ref = f l from the running stroke
    /// (Eq. 12), the distance the point at R2 travels per cycle times the frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_ref_m_s: Option<f64>,
    /// Uniform wind in the world frame.
    #[serde(default)]
    pub wind_m_s: [f64; 3],
    /// Blade elements: factors on Lee et al.'s lift coefficient (A_L) and drag coefficients
    /// (A_D, C_D0), 1 as measured on revolving wings (the paper's): for fits of the air loads.
    #[serde(default = "one")]
    pub lift_scale: f64,
    #[serde(default = "one")]
    pub drag_scale: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sim {
    /// Physics step.
    pub dt_s: f64,
    /// Rapier substeps per step (`num_solver_iterations`).
    pub substeps: usize,
    /// PGS iterations per substep.
    pub pgs_iterations: usize,
    pub duration_s: f64,
    pub gravity_m_s2: f64,
    /// Rate of the CSV rows and the recording's plots (decimated from the step).
    pub sample_hz: f64,
    /// Rate of the recording's 3D frames: poses and strip forces (decimated from the step).
    pub record_hz: f64,
    /// Loop-closure drift above which the run is stopped as diverged.
    pub max_loop_drift_mm: f64,
    /// Largest crank rotation in one step: near the crank's dead centres the light crank
    /// whips round, and the step shrinks so that it turns at most this much.
    pub max_crank_step_deg: f64,
    /// Where the tree is cut to close the crank-slider loop.
    pub slider_layout: SliderLayout,
    /// In free flight, restore after every step the momentum and angular momentum that the
    /// external forces (gravity, the air) leave: rapier's multibody conserves them only to
    /// first order in the step.
    pub conserve_momentum: bool,
}

/// A whole scene, every value present, units as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// The scene this one's lift is compared with (`lift_gain_pct`), relative to the file
    /// that names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<String>,
    pub thorax: Thorax,
    pub crank: Crank,
    pub band: Band,
    pub wing: Wing,
    pub abdomen: Abdomen,
    pub fuselage: Fuselage,
    pub aero: Aero,
    pub flight: Flight,
    pub sim: Sim,
}

/// A loaded scene with where each value came from, for error messages.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    pub scene: Scene,
    pub file: PathBuf,
    origins: BTreeMap<String, Origin>,
}

#[derive(Debug, Clone)]
struct Origin {
    file: PathBuf,
    pos: Option<(usize, usize)>,
}

impl LoadedScene {
    /// An error about `key`, located where the value was written.
    /// The file a key's value came from.
    pub fn origin_file(&self, key: &str) -> &Path {
        self.origins
            .get(key)
            .map(|o| o.file.as_path())
            .unwrap_or(&self.file)
    }

    /// The baseline scene's path, resolved against the file that names it.
    pub fn baseline(&self) -> Option<PathBuf> {
        let b = self.scene.baseline.as_ref()?;
        let dir = self
            .origin_file("baseline")
            .parent()
            .unwrap_or(Path::new(""));
        Some(dir.join(b))
    }

    pub fn error(&self, key: &str, reason: impl Into<String>) -> SceneError {
        let origin = self.origins.get(key);
        SceneError::Key {
            file: origin
                .map(|o| o.file.clone())
                .unwrap_or_else(|| self.file.clone()),
            pos: origin.and_then(|o| o.pos),
            key: key.to_string(),
            reason: reason.into(),
            hint: None,
        }
    }
}

/// Loads `path` with its includes, applies `sets` (`key.path=value`) and validates.
pub fn load(path: &Path, sets: &[String]) -> Result<LoadedScene, SceneError> {
    let mut origins = BTreeMap::new();
    let mut table = load_layers(path, &mut Vec::new(), &mut origins)?;
    let set_file = PathBuf::from("--set");
    for set in sets {
        apply_set(&mut table, set, &set_file, &mut origins)?;
    }
    let scene = deserialize(table, path, &origins)?;
    let loaded = LoadedScene {
        scene,
        file: path.to_path_buf(),
        origins,
    };
    validate(&loaded)?;
    Ok(loaded)
}

/// Parses scene text (no includes), for tests and tools that build scenes in memory.
pub fn from_str(text: &str, name: &Path) -> Result<LoadedScene, SceneError> {
    let mut origins = BTreeMap::new();
    let table = parse_layer(text, name, &mut origins)?;
    if table.contains_key("include") {
        return Err(key_error(
            name,
            &origins,
            "include",
            "includes need a file on disk",
        ));
    }
    let scene = deserialize(table, name, &origins)?;
    let loaded = LoadedScene {
        scene,
        file: name.to_path_buf(),
        origins,
    };
    validate(&loaded)?;
    Ok(loaded)
}

fn load_layers(
    path: &Path,
    chain: &mut Vec<PathBuf>,
    origins: &mut BTreeMap<String, Origin>,
) -> Result<Table, SceneError> {
    let canonical = path.canonicalize().map_err(|source| SceneError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    if chain.contains(&canonical) {
        let mut names: Vec<String> = chain.iter().map(|p| p.display().to_string()).collect();
        names.push(canonical.display().to_string());
        return Err(SceneError::IncludeCycle {
            file: path.to_path_buf(),
            chain: names.join(" -> "),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    let mut own_origins = BTreeMap::new();
    let mut own = parse_layer(&text, path, &mut own_origins)?;
    let base = match own.remove("include") {
        None => Table::new(),
        Some(Value::String(inc)) => {
            let inc_path = path.parent().unwrap_or(Path::new(".")).join(&inc);
            if !inc_path.is_file() {
                let what = if inc_path.exists() {
                    "is not a file"
                } else {
                    "does not exist"
                };
                return Err(key_error(
                    path,
                    &own_origins,
                    "include",
                    format!("included file `{}` {what}", inc_path.display()),
                ));
            }
            chain.push(canonical);
            let base = load_layers(&inc_path, chain, origins)?;
            chain.pop();
            base
        }
        Some(other) => {
            return Err(key_error(
                path,
                &own_origins,
                "include",
                format!("expected a file name (string), found {}", other.type_str()),
            ))
        }
    };
    own_origins.remove("include");
    origins.extend(own_origins);
    let mut merged = base;
    merge(&mut merged, own);
    Ok(merged)
}

fn parse_layer(
    text: &str,
    file: &Path,
    origins: &mut BTreeMap<String, Origin>,
) -> Result<Table, SceneError> {
    let spanned = toml::de::DeTable::parse(text).map_err(|e| {
        let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
        let here = text.lines().nth(line - 1).unwrap_or("").trim();
        SceneError::Syntax {
            file: file.to_path_buf(),
            line,
            col,
            reason: format!("{} in `{here}`", e.message().trim()),
        }
    })?;
    collect_origins(spanned.get_ref(), "", text, file, origins);
    text.parse::<Table>().map_err(|e| SceneError::Syntax {
        file: file.to_path_buf(),
        line: 1,
        col: 1,
        reason: e.message().trim().to_string(),
    })
}

fn collect_origins(
    table: &toml::de::DeTable<'_>,
    prefix: &str,
    text: &str,
    file: &Path,
    origins: &mut BTreeMap<String, Origin>,
) {
    for (k, v) in table.iter() {
        let path = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        origins.insert(
            path.clone(),
            Origin {
                file: file.to_path_buf(),
                pos: Some(line_col(text, k.span().start)),
            },
        );
        if let toml::de::DeValue::Table(t) = v.get_ref() {
            collect_origins(t, &path, text, file, origins);
        }
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    (line, col)
}

/// Deep merge: tables merge key by key, anything else in `over` replaces `base`.
fn merge(base: &mut Table, over: Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

fn apply_set(
    table: &mut Table,
    set: &str,
    file: &Path,
    origins: &mut BTreeMap<String, Origin>,
) -> Result<(), SceneError> {
    let Some((key, raw)) = set.split_once('=') else {
        return Err(SceneError::Key {
            file: file.to_path_buf(),
            pos: None,
            key: set.to_string(),
            reason: "expected KEY=VALUE".into(),
            hint: None,
        });
    };
    let key = key.trim();
    // A bare word that is not TOML (`config=fixed`) is taken as a string.
    let value = toml::from_str::<Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.trim().to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    let mut cursor = &mut *table;
    for (i, part) in parts.iter().enumerate() {
        let here = parts[..=i].join(".");
        if i + 1 == parts.len() {
            if !cursor.contains_key(*part) {
                // A key the files leave at its default is still a key of the scene: the
                // scene's own fields (serde's list of them) decide.
                let mut trial = cursor.clone();
                trial.insert(part.to_string(), value.clone());
                if let Some(known) = unknown_field(&parts[..i], trial, part) {
                    return Err(SceneError::Key {
                        file: file.to_path_buf(),
                        pos: None,
                        key: here,
                        reason: "no such key in the scene".into(),
                        hint: did_you_mean(part, known.iter().map(String::as_str)),
                    });
                }
            }
            cursor.insert(part.to_string(), value);
            origins.insert(
                here,
                Origin {
                    file: file.to_path_buf(),
                    pos: None,
                },
            );
            return Ok(());
        }
        let known: Vec<String> = cursor.keys().cloned().collect();
        match cursor.get_mut(*part) {
            Some(Value::Table(t)) => cursor = t,
            _ => {
                return Err(SceneError::Key {
                    file: file.to_path_buf(),
                    pos: None,
                    key: here,
                    reason: "no such table in the scene".into(),
                    hint: did_you_mean(part, known.iter().map(String::as_str)),
                })
            }
        }
    }
    Ok(())
}

/// Whether `field` is unknown in the table at `path` (holding `table`, the field inserted):
/// the fields serde expects there, if it is. The table is read as its part of the scene.
fn unknown_field(path: &[&str], table: Table, field: &str) -> Option<Vec<String>> {
    let mut value = Value::Table(table);
    for part in path.iter().rev() {
        let mut t = Table::new();
        t.insert(part.to_string(), value);
        value = Value::Table(t);
    }
    let Err(e) = serde_path_to_error::deserialize::<_, Scene>(value) else {
        return None;
    };
    let (unknown, expected) = unknown_field_in(e.inner().message())?;
    (unknown == field).then(|| expected.into_iter().map(String::from).collect())
}

/// serde's "unknown field `x`, expected one of `a`, `b`": the field, and the ones expected.
fn unknown_field_in(message: &str) -> Option<(&str, Vec<&str>)> {
    let field = between(message, "unknown field `", "`")?;
    Some((field, message.split('`').skip(3).step_by(2).collect()))
}

fn deserialize(
    table: Table,
    file: &Path,
    origins: &BTreeMap<String, Origin>,
) -> Result<Scene, SceneError> {
    serde_path_to_error::deserialize(Value::Table(table)).map_err(|e| {
        let mut path = e.path().to_string();
        let message = e.inner().message().trim().to_string();
        let mut hint = None;
        if let Some((field, expected)) = unknown_field_in(&message) {
            if !path.ends_with(field) {
                path = if path == "." || path.is_empty() {
                    field.to_string()
                } else {
                    format!("{path}.{field}")
                };
            }
            hint = did_you_mean(field, expected.into_iter());
        }
        if let Some(field) = between(&message, "missing field `", "`") {
            path = if path == "." || path.is_empty() {
                field.to_string()
            } else {
                format!("{path}.{field}")
            };
        }
        key_error_with_hint(file, origins, &path, message, hint)
    })
}

fn between<'a>(s: &'a str, start: &str, end: &str) -> Option<&'a str> {
    let i = s.find(start)? + start.len();
    let j = s[i..].find(end)? + i;
    Some(&s[i..j])
}

fn did_you_mean<'a>(word: &str, candidates: impl Iterator<Item = &'a str>) -> Option<String> {
    candidates
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|(score, _)| *score > 0.75)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| format!("did you mean `{c}`?"))
}

fn key_error(
    file: &Path,
    origins: &BTreeMap<String, Origin>,
    key: &str,
    reason: impl Into<String>,
) -> SceneError {
    key_error_with_hint(file, origins, key, reason.into(), None)
}

fn key_error_with_hint(
    file: &Path,
    origins: &BTreeMap<String, Origin>,
    key: &str,
    reason: String,
    hint: Option<String>,
) -> SceneError {
    // The key's own origin, or the nearest table that has one.
    // `band.torque_curve[1]` was written at `band.torque_curve`.
    let mut probe = key.split('[').next().unwrap_or(key).to_string();
    let origin = loop {
        if let Some(o) = origins.get(&probe) {
            break Some(o);
        }
        match probe.rfind('.') {
            Some(i) => probe.truncate(i),
            None => break None,
        }
    };
    SceneError::Key {
        file: origin
            .map(|o| o.file.clone())
            .unwrap_or_else(|| file.to_path_buf()),
        pos: origin.and_then(|o| o.pos),
        key: key.to_string(),
        reason,
        hint,
    }
}

impl LoadedScene {
    /// An error about a relation between `keys`, located at the one written last: a
    /// `--set`, else a value in the scene file itself, else the first key.
    fn error_among(&self, keys: &[&str], reason: impl Into<String>) -> SceneError {
        let rank = |k: &str| match self.origins.get(k) {
            Some(o) if o.pos.is_none() => 0,
            Some(o) if o.file == self.file => 1,
            _ => 2,
        };
        let key = keys
            .iter()
            .copied()
            .min_by_key(|k| rank(k))
            .unwrap_or("scene");
        self.error(key, reason)
    }
}

/// Longest simulated time a scene may ask for (the band of the bench unwinds in about 8 s).
pub const MAX_DURATION_S: f64 = 3600.0;
/// Most samples a run may record (176 bytes each in memory).
pub const MAX_SAMPLES: f64 = 2e6;
/// Most 3D frames a recording may hold (about 1.3 kB each in memory with 20 strips a wing).
pub const MAX_FRAMES: f64 = 2e5;

/// A scene name is used for file names under `--out`: no separators, no leading dot.
fn name_ok(name: &str) -> bool {
    (1..=100).contains(&name.len())
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// Physical validation: everything a well-formed file can still get wrong.
///
/// Ranges beyond "positive" and "finite" (degrees unless said):
///
/// | key | range | why |
/// |---|---|---|
/// | `wing.phi_deg` | (0, 90] | Phi = 0 folds the hindwing's edge onto the flapping axis |
/// | `wing.dihedral_deg` | [-45, 45] | |
/// | `crank.start_deg` | [-360, 360] | one turn either way |
/// | `sim.dt_s` | [1e-7, 1e-3] s | |
/// | `sim.substeps` | 1 to 64 | |
/// | `sim.pgs_iterations` | 1 to 256 | |
/// | `sim.max_crank_step_deg` | (0, 10] | larger steps skip the dead-centre passages |
/// | `sim.max_loop_drift_mm` | (0, 10] mm | |
/// | `aero.lift_scale`, `aero.drag_scale` | (0, 10] | |
/// | `fuselage.com_height_mm` | [-200, 200] mm | no farther from D than about a wing's span |
/// | `sim.duration_s` | one step to [`MAX_DURATION_S`] | |
/// | `sim.duration_s * sim.sample_hz` | at most [`MAX_SAMPLES`] | |
/// | `sim.duration_s * sim.record_hz` | at most [`MAX_FRAMES`] | |
/// | `wing.l7_mm` | l7 sin(Phi) < l6 | the planform closes inside the span |
/// | `wing.i_wing_kg_m2` | m1 R_C^2 < I < m1 l6^2 | the upper bound here, the lower in `Model::compile` |
///
/// plus the linkage (Eq. 1), the crank-slider (l4 > l5, the slider's whole travel inside
/// what the thorax can follow with the wing bases below vertical, |theta_A| < 90 deg), the
/// band curve (from [0, 0], turns rising, torque non-negative and non-decreasing) and the
/// scene name (letters, digits, `-`, `_`, `.`: it names the output files).
fn validate(s: &LoadedScene) -> Result<(), SceneError> {
    let sc = &s.scene;
    let positive: [(&str, f64); 33] = [
        ("thorax.l1_mm", sc.thorax.l1_mm),
        ("thorax.l2_mm", sc.thorax.l2_mm),
        ("thorax.l3_mm", sc.thorax.l3_mm),
        ("thorax.d1_mm", sc.thorax.d1_mm),
        ("thorax.plate_width_mm", sc.thorax.plate_width_mm),
        ("thorax.plate_thickness_mm", sc.thorax.plate_thickness_mm),
        ("thorax.wing_base_mass_g", sc.thorax.wing_base_mass_g),
        ("thorax.wall_mass_g", sc.thorax.wall_mass_g),
        ("thorax.base_mass_g", sc.thorax.base_mass_g),
        ("crank.l4_mm", sc.crank.l4_mm),
        ("crank.l5_mm", sc.crank.l5_mm),
        ("crank.d2_mm", sc.crank.d2_mm),
        ("crank.crank_mass_g", sc.crank.crank_mass_g),
        ("crank.rod_mass_g", sc.crank.rod_mass_g),
        ("band.mass_g", sc.band.mass_g),
        ("band.bundle_radius_mm", sc.band.bundle_radius_mm),
        ("wing.l6_mm", sc.wing.l6_mm),
        ("wing.l7_mm", sc.wing.l7_mm),
        ("wing.cr_mm", sc.wing.cr_mm),
        ("wing.m1_g", sc.wing.m1_g),
        ("wing.rc_mm", sc.wing.rc_mm),
        ("wing.i_wing_kg_m2", sc.wing.i_wing_kg_m2),
        ("abdomen.d3_mm", sc.abdomen.d3_mm),
        ("abdomen.d5_mm", sc.abdomen.d5_mm),
        ("abdomen.m2_g", sc.abdomen.m2_g),
        ("abdomen.ring_length_mm", sc.abdomen.ring_length_mm),
        ("fuselage.mass_g", sc.fuselage.mass_g),
        ("fuselage.rod_length_mm", sc.fuselage.rod_length_mm),
        ("aero.rho_kg_m3", sc.aero.rho_kg_m3),
        ("aero.nu_m2_s", sc.aero.nu_m2_s),
        ("sim.dt_s", sc.sim.dt_s),
        ("sim.max_crank_step_deg", sc.sim.max_crank_step_deg),
        ("sim.record_hz", sc.sim.record_hz),
    ];
    for (key, v) in positive {
        finite(s, key, v)?;
        if v <= 0.0 {
            return Err(s.error(key, format!("must be positive, got {v}")));
        }
    }
    let non_negative: [(&str, f64); 10] = [
        ("thorax.k_mnm_per_rad", sc.thorax.k_mnm_per_rad),
        ("wing.feather_k_mnm_per_rad", sc.wing.feather_k_mnm_per_rad),
        (
            "abdomen.hinge_k_mnm_per_rad",
            sc.abdomen.hinge_k_mnm_per_rad,
        ),
        ("band.turns_wound", sc.band.turns_wound),
        ("aero.drag_cd", sc.aero.drag_cd),
        ("sim.duration_s", sc.sim.duration_s),
        ("sim.gravity_m_s2", sc.sim.gravity_m_s2),
        ("sim.sample_hz", sc.sim.sample_hz),
        ("sim.max_loop_drift_mm", sc.sim.max_loop_drift_mm),
        ("abdomen.d4_mm", sc.abdomen.d4_mm.abs()),
    ];
    for (key, v) in non_negative {
        finite(s, key, v)?;
        if v < 0.0 {
            return Err(s.error(key, format!("must not be negative, got {v}")));
        }
    }
    for (key, v) in [
        ("crank.start_deg", sc.crank.start_deg),
        ("wing.spar_x_mm", sc.wing.spar_x_mm),
        ("fuselage.nose_x_mm", sc.fuselage.nose_x_mm),
    ] {
        finite(s, key, v)?;
    }
    // Angles, in degrees, and the other bounded values: (key, value, low, high, low open).
    for (key, v, lo, hi, open, unit) in [
        // Phi = 0 folds the hindwing's edge onto the flapping axis: no planform.
        ("wing.phi_deg", sc.wing.phi_deg, 0.0, 90.0, true, "deg"),
        (
            "wing.dihedral_deg",
            sc.wing.dihedral_deg,
            -45.0,
            45.0,
            false,
            "deg",
        ),
        // One turn either way from the slider's line.
        (
            "crank.start_deg",
            sc.crank.start_deg,
            -360.0,
            360.0,
            false,
            "deg",
        ),
        // More than a few degrees per step skips the dead-centre passages it exists for.
        (
            "sim.max_crank_step_deg",
            sc.sim.max_crank_step_deg,
            0.0,
            10.0,
            true,
            "deg",
        ),
        ("aero.lift_scale", sc.aero.lift_scale, 0.0, 10.0, true, ""),
        ("aero.drag_scale", sc.aero.drag_scale, 0.0, 10.0, true, ""),
        // Farther than the wing's span from D is no centre of mass of this robot.
        (
            "fuselage.com_height_mm",
            sc.fuselage.com_height_mm,
            -200.0,
            200.0,
            false,
            "mm",
        ),
        (
            "sim.max_loop_drift_mm",
            sc.sim.max_loop_drift_mm,
            0.0,
            10.0,
            true,
            "mm",
        ),
        (
            "sim.duration_s",
            sc.sim.duration_s,
            0.0,
            MAX_DURATION_S,
            true,
            "s",
        ),
    ] {
        finite(s, key, v)?;
        let below = if open { v <= lo } else { v < lo };
        if below || v > hi {
            let l = if open { "(" } else { "[" };
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            return Err(s.error(key, format!("must lie in {l}{lo}, {hi}]{unit}, got {v}")));
        }
    }
    if !name_ok(&sc.name) {
        return Err(s.error(
            "name",
            format!(
                "`{}` cannot name the output files: use 1 to 100 letters, digits, `-`, `_` or `.`, not starting with `.`",
                sc.name
            ),
        ));
    }
    let dt = sc.sim.dt_s;
    if !(1e-7..=1e-3).contains(&dt) {
        return Err(s.error(
            "sim.dt_s",
            format!("{dt} s is not a usable step for this mechanism: use 1e-7 to 1e-3 s (the TPU hinges and the 8 Hz stroke need at least ~1e3 steps per cycle)"),
        ));
    }
    if sc.sim.substeps == 0 || sc.sim.substeps > 64 {
        return Err(s.error("sim.substeps", "must be 1 to 64"));
    }
    if sc.sim.pgs_iterations == 0 || sc.sim.pgs_iterations > 256 {
        return Err(s.error("sim.pgs_iterations", "must be 1 to 256"));
    }
    if sc.sim.duration_s < dt {
        return Err(s.error_among(&["sim.duration_s", "sim.dt_s"], "shorter than one step"));
    }
    let rows = sc.sim.duration_s * sc.sim.sample_hz;
    if rows > MAX_SAMPLES {
        return Err(s.error_among(
            &["sim.sample_hz", "sim.duration_s"],
            format!("{} Hz over {} s records {rows:.0} samples, more than {MAX_SAMPLES:.0}: lower sim.sample_hz or sim.duration_s", sc.sim.sample_hz, sc.sim.duration_s),
        ));
    }
    let frames = sc.sim.duration_s * sc.sim.record_hz;
    if frames > MAX_FRAMES {
        return Err(s.error_among(
            &["sim.record_hz", "sim.duration_s"],
            format!("{} Hz over {} s records {frames:.0} 3D frames, more than {MAX_FRAMES:.0}: lower sim.record_hz or sim.duration_s", sc.sim.record_hz, sc.sim.duration_s),
        ));
    }
    // The wing: a planform that closes inside the span, an inertia a mass within it can have.
    let w = &sc.wing;
    let reach = w.l7_mm * w.phi_deg.to_radians().sin();
    if reach >= w.l6_mm {
        return Err(s.error_among(
            &["wing.l7_mm", "wing.phi_deg", "wing.l6_mm"],
            format!("the hindwing's inner edge reaches {reach:.1} mm along the span (l7 sin Phi), beyond the span l6 = {} mm", w.l6_mm),
        ));
    }
    let i_max = w.m1_g * 1e-3 * (w.l6_mm * 1e-3).powi(2);
    if w.i_wing_kg_m2 >= i_max {
        return Err(s.error_among(
            &["wing.i_wing_kg_m2", "wing.m1_g", "wing.l6_mm"],
            format!("{:e} kg m^2 is at or above m1 l6^2 = {i_max:e}: the wing's mass would have to lie beyond its tip", w.i_wing_kg_m2),
        ));
    }

    // Eq. (1): the wall must reach from C to B with the wing base horizontal.
    let t = &sc.thorax;
    let horiz = t.l1_mm + t.d1_mm - t.l3_mm;
    if horiz.abs() >= t.l2_mm {
        return Err(s.error_among(
            &["thorax.l2_mm", "thorax.l1_mm", "thorax.l3_mm", "thorax.d1_mm"],
            format!(
                "the thorax cannot be assembled: |l1 + d1 - l3| = {:.3} mm must be less than l2 = {} mm (Eq. 1, Theta = arccos((l1 + d1 - l3)/l2))",
                horiz.abs(),
                t.l2_mm
            ),
        ));
    }
    // The crank-slider: the rod must reach the slider at every crank angle.
    let c = &sc.crank;
    if c.l4_mm <= c.l5_mm {
        return Err(s.error_among(
            &["crank.l4_mm", "crank.l5_mm"],
            format!("the rod (l4 = {} mm) must be longer than the crank (l5 = {} mm), or the slider cannot be driven through a full turn", c.l4_mm, c.l5_mm),
        ));
    }
    let travel_lo = c.l4_mm - c.l5_mm - c.d2_mm;
    let travel_hi = c.l4_mm + c.l5_mm - c.d2_mm;
    // The slider's travel must stay inside what the thorax linkage can follow.
    let travel_keys = [
        "crank.d2_mm",
        "crank.l4_mm",
        "crank.l5_mm",
        "thorax.l1_mm",
        "thorax.l2_mm",
        "thorax.l3_mm",
        "thorax.d1_mm",
    ];
    // Along the whole travel: the linkage can pass a toggle position inside it.
    const N: usize = 64;
    for i in 0..=N {
        let x = travel_lo + (travel_hi - travel_lo) * i as f64 / N as f64;
        let theta = crate::thorax::theta_a_of_x(
            x * 1e-3,
            t.l1_mm * 1e-3,
            t.l2_mm * 1e-3,
            t.l3_mm * 1e-3,
            t.d1_mm * 1e-3,
        );
        match theta {
            None => {
                return Err(s.error_among(
                    &travel_keys,
                    format!("the slider travels to {x:.3} mm, where the thorax linkage cannot close (B cannot reach the wall); shorten the crank or move O"),
                ))
            }
            // Past vertical the two wing bases would cross over the tergum.
            Some(a) if a.abs() >= std::f64::consts::FRAC_PI_2 => {
                return Err(s.error_among(
                    &travel_keys,
                    format!("the slider travels to {x:.3} mm, where the wing base stands at theta_A = {:.1} deg: it must stay within +/-90 deg over the travel (l4 - l5 - d2 to l4 + l5 - d2); shorten the crank or move O", a.to_degrees()),
                ))
            }
            Some(_) => {}
        }
    }
    band_curve(s)?;
    aero(s)?;
    Ok(())
}

/// The aerodynamics stage's values, the band's loss and the baseline.
fn aero(s: &LoadedScene) -> Result<(), SceneError> {
    if let Some(b) = s.baseline() {
        if !b.is_file() {
            return Err(s.error(
                "baseline",
                format!("baseline scene `{}` does not exist", b.display()),
            ));
        }
    }
    let c = s.scene.band.damping_mnm_s_per_rad;
    finite(s, "band.damping_mnm_s_per_rad", c)?;
    if c < 0.0 {
        return Err(s.error(
            "band.damping_mnm_s_per_rad",
            format!("must not be negative, got {c}"),
        ));
    }
    let a = &s.scene.aero;
    if !(1..=1000).contains(&a.strips) {
        return Err(s.error(
            "aero.strips",
            format!("must be 1 to 1000, got {}", a.strips),
        ));
    }
    finite(s, "aero.paper_aoa_deg", a.paper_aoa_deg)?;
    if !(0.0..=90.0).contains(&a.paper_aoa_deg) {
        return Err(s.error(
            "aero.paper_aoa_deg",
            format!("must lie in [0, 90] deg, got {}", a.paper_aoa_deg),
        ));
    }
    if let Some(u) = a.u_ref_m_s {
        finite(s, "aero.u_ref_m_s", u)?;
        if u <= 0.0 {
            return Err(s.error("aero.u_ref_m_s", format!("must be positive, got {u}")));
        }
    }
    for v in a.wind_m_s {
        finite(s, "aero.wind_m_s", v)?;
    }
    finite(s, "fuselage.dc_mm", s.scene.fuselage.dc_mm)?;
    finite(
        s,
        "fuselage.com_behind_nose_mm",
        s.scene.fuselage.com_behind_nose_mm,
    )?;
    let band_length = s.scene.fuselage.band_length_mm;
    finite(s, "fuselage.band_length_mm", band_length)?;
    if band_length <= 0.0 {
        return Err(s.error(
            "fuselage.band_length_mm",
            format!("must be positive, got {band_length}"),
        ));
    }
    let f = &s.scene.flight;
    for (key, v) in [
        ("flight.release_height_m", f.release_height_m),
        ("flight.release_speed_m_s", f.release_speed_m_s),
        ("flight.release_climb_m_s", f.release_climb_m_s),
        (
            "flight.release_pitch_rate_deg_s",
            f.release_pitch_rate_deg_s,
        ),
        ("flight.release_pitch_deg", f.release_pitch_deg),
        ("flight.ground_z_m", f.ground_z_m),
    ] {
        finite(s, key, v)?;
    }
    for i in 0..3 {
        finite(s, "flight.arena_min_m", f.arena_min_m[i])?;
        finite(s, "flight.arena_max_m", f.arena_max_m[i])?;
        if f.arena_min_m[i] >= f.arena_max_m[i] {
            return Err(s.error(
                "flight.arena_max_m",
                "must exceed arena_min_m on every axis",
            ));
        }
    }
    if f.release_height_m <= f.ground_z_m {
        return Err(s.error("flight.release_height_m", "must be above flight.ground_z_m"));
    }
    Ok(())
}

fn finite(s: &LoadedScene, key: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(s.error(key, format!("must be a finite number, got {v}")))
    }
}

fn band_curve(s: &LoadedScene) -> Result<(), SceneError> {
    let key = "band.torque_curve";
    let curve = &s.scene.band.torque_curve;
    if curve.len() < 2 {
        return Err(s.error(key, "needs at least two [turns_left, torque_nm] points"));
    }
    if curve[0][0] != 0.0 || curve[0][1] != 0.0 {
        return Err(s.error(key, "must start at [0, 0]: an unwound band gives no torque"));
    }
    let mut seen = HashSet::new();
    for (i, w) in curve.windows(2).enumerate() {
        let ([n0, t0], [n1, t1]) = (w[0], w[1]);
        for v in [n0, t0, n1, t1] {
            if !v.is_finite() {
                return Err(s.error(key, format!("point {} is not finite", i + 1)));
            }
        }
        if n1 <= n0 || !seen.insert(n1.to_bits()) {
            return Err(s.error(
                key,
                format!("turns must increase: point {} ({n1}) after {n0}", i + 1),
            ));
        }
        if t1 < 0.0 {
            return Err(s.error(
                key,
                format!(
                    "torque must not be negative: {t1} N m at {n1} turns (point {})",
                    i + 1
                ),
            ));
        }
        if t1 < t0 {
            return Err(s.error(
                key,
                format!("torque must not fall as turns are added: {t1} N m at {n1} turns after {t0} N m at {n0}"),
            ));
        }
    }
    let last = curve[curve.len() - 1][0];
    if s.scene.band.turns_wound > last {
        return Err(s.error_among(
            &["band.turns_wound", "band.torque_curve"],
            format!(
                "{} turns wound but the torque curve stops at {last}",
                s.scene.band.turns_wound
            ),
        ));
    }
    Ok(())
}
