//! One error type for every command, each variant keeping its source; the exit status
//! follows from the variant: 2 for bad input (nothing was run or written), 1 for a run or a
//! write that failed.

use crate::analysis::mocap::MocapError;
use crate::output::recording::RecordError;
use crate::scene::SceneError;
use crate::sim::SimError;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene that cannot be loaded, validated or compiled.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A motion-capture trial (or its reference attitude) that cannot be read.
    #[error(transparent)]
    Trial(#[from] MocapError),
    /// A command line that asks for something impossible.
    #[error("{0}")]
    Usage(String),
    /// A simulation that could not start or diverged; `kept` are the files that hold what it
    /// did up to then.
    #[error("{name}: {source}{}", kept_(.kept))]
    Sim {
        name: String,
        #[source]
        source: SimError,
        kept: Vec<PathBuf>,
    },
    /// A folder that could not be created.
    #[error("{}: cannot create: {source}", .path.display())]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file that could not be read or written.
    #[error("{}: {source}", .path.display())]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A recording that could not be streamed or written.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// A figure that could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] crate::output::plot::PlotError),
    /// A command whose runs finished but cannot give what it was asked for.
    #[error("{0}")]
    Failed(String),
    /// The command's own output could not be written to stdout. A reader that closed the pipe
    /// early (`brb run --json | head -1`) has all it asked for: `brb` then stops quietly.
    #[error("stdout: {0}")]
    Stdout(#[source] std::io::Error),
    /// Runs that ran to the end with their files written, but whose crank stalled: exit 3.
    #[error("the crank stalled in {}: no strokes to report (see the summary)", .0.join(", "))]
    Stalled(Vec<String>),
}

fn kept_(kept: &[PathBuf]) -> String {
    if kept.is_empty() {
        return String::new();
    }
    let kept: Vec<String> = kept.iter().map(|p| p.display().to_string()).collect();
    format!("; samples up to then kept in {}", kept.join(" and "))
}

impl Error {
    /// The process's exit status for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Scene(_)
            | Error::Trial(_)
            | Error::Usage(_)
            | Error::Record(RecordError::Viewer(_)) => 2,
            Error::Sim { .. }
            | Error::CreateDir { .. }
            | Error::File { .. }
            | Error::Record(RecordError::Write(_))
            | Error::Plot(_)
            | Error::Failed(_)
            | Error::Stdout(_) => 1,
            Error::Stalled(_) => 3,
        }
    }

    /// A failed simulation of the model `name`, with nothing kept.
    pub fn sim(name: &str) -> impl FnOnce(SimError) -> Error + '_ {
        move |source| Error::Sim {
            name: name.to_string(),
            source,
            kept: Vec::new(),
        }
    }

    /// A failed read or write of `path`.
    pub fn file(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |source| Error::File {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Creates `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::CreateDir {
        path: dir.to_path_buf(),
        source,
    })
}
