//! Scene files: the robot and the experiment as plain data, in the units the file writes.
//!
//! A scene is TOML. An experiment file names the robot file it builds on with
//! `include = "brb.toml"` and overrides only what it changes; `--set key.path=value`
//! overrides on the command line use the same dotted paths; `include = ["a.toml", "b.toml"]`
//! stacks several layers. Loading merges the layers (the included files in order, each with
//! its own includes, then the file itself, then `--set`), deserializes the result into
//! [`Scene`] (every key required, unknown keys refused) and validates the physics
//! (positive lengths and masses, a linkage that can be assembled, a monotonic band
//! curve, ...). Every error names the file, the line and column where the key was
//! written, the key path and the reason.
//!
//! Units: keys whose value is not SI say their unit in their name (`_mm`, `_deg`, `_g`,
//! `_mnm_per_rad`); [`super::compile()`] converts everything to SI once.

use super::error::SceneError;
use super::format::Scene;
use super::loaded::{LoadedScene, Origin};
use super::validate::validate;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Loads `path` with its includes, applies `sets` (`key.path=value`) and validates.
pub fn load(path: &Path, sets: &[String]) -> Result<LoadedScene, SceneError> {
    load_with(path, sets, &[])
}

/// [`load`], then a command line flag's own overrides on top of `sets`: each `(flag,
/// key.path=value)` is applied as a `--set` is, and an error in it names the flag
/// (`--duration: key sim.duration_s: ...`).
pub fn load_with(
    path: &Path,
    sets: &[String],
    flags: &[(&str, String)],
) -> Result<LoadedScene, SceneError> {
    let mut origins = BTreeMap::new();
    let mut table = load_layers(path, &mut Vec::new(), &mut origins)?;
    let set_file = PathBuf::from("--set");
    for set in sets {
        apply_set(&mut table, set, &set_file, &mut origins)?;
    }
    for (flag, set) in flags {
        apply_set(&mut table, set, Path::new(flag), &mut origins)?;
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
    // One file or a list of them, merged in order: a later layer overrides an earlier one (a
    // flight scene over its robot file, then a `brb fit` layer of fitted values over both).
    let includes: Vec<String> = match own.remove("include") {
        None => Vec::new(),
        Some(Value::String(inc)) => vec![inc],
        Some(Value::Array(list)) if list.iter().all(Value::is_str) && !list.is_empty() => list
            .into_iter()
            .filter_map(|v| v.as_str().map(str::to_string))
            .collect(),
        Some(other) => {
            return Err(key_error(
                path,
                &own_origins,
                "include",
                format!(
                    "expected a file name or a non-empty list of file names, found {}",
                    describe(&other)
                ),
            ))
        }
    };
    let mut base = Table::new();
    for inc in includes {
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
        chain.push(canonical.clone());
        let layer = load_layers(&inc_path, chain, origins)?;
        chain.pop();
        merge(&mut base, layer);
    }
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
    // A bare word that is not TOML (`config=fixed`) is taken as a string; an integer too long
    // for TOML's 64 bits is still a number, so that its key's range check reports it.
    let value = toml::from_str::<Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| match raw.trim().parse::<f64>() {
            Ok(x) => Value::Float(x),
            Err(_) => Value::String(raw.trim().to_string()),
        });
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

fn describe(v: &Value) -> String {
    match v {
        Value::Array(a) if a.is_empty() => "an empty list".to_string(),
        Value::Array(_) => "a list with a non-string in it".to_string(),
        other => other.type_str().to_string(),
    }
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
