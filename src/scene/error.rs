//! What can be wrong with a scene, located in its file.

use std::path::{Path, PathBuf};

/// A number as an error message shows it: plain where that is short, in exponent form where a
/// plain form would run to dozens of digits (`1e-300`, not three hundred zeros). For the
/// scene's values and the command line's alike.
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() || (1e-4..1e12).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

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
