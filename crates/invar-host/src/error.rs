//! Host errors: every one says where (file:line:column, plugin) and what was expected.

use std::fmt;
use std::path::{Path, PathBuf};

/// A place in a scene file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, 0 when unknown.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub column: usize,
    /// The `--set` the value there came from, if it did (`--set plant.substeps=0`).
    pub via: Option<String>,
}

impl Location {
    /// The line and column of byte `offset` in `text`.
    pub fn at(path: &Path, text: &str, offset: usize) -> Location {
        let before = &text[..offset.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Location {
            path: path.to_path_buf(),
            line,
            column,
            via: None,
        }
    }

    /// The file as a whole.
    pub fn file(path: &Path) -> Location {
        Location {
            path: path.to_path_buf(),
            line: 0,
            column: 0,
            via: None,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.path.display())?;
        } else {
            write!(f, "{}:{}:{}", self.path.display(), self.line, self.column)?;
        }
        match &self.via {
            Some(via) => write!(f, " ({via})"),
            None => Ok(()),
        }
    }
}

/// Why a scene could not be loaded, wired or run.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        message: String,
    },
    /// The scene file is malformed or has a bad value.
    #[error("{at}: {message}")]
    Scene {
        /// Where.
        at: Location,
        /// What was expected.
        message: String,
    },
    /// A plugin could not be loaded, checked or created.
    #[error("{at}: plugin '{plugin}': {message}")]
    Plugin {
        /// The scene entry.
        at: Location,
        /// The entry's name.
        plugin: String,
        /// What went wrong.
        message: String,
    },
    /// The robot, model or plant could not be built.
    #[error("{at}: {message}")]
    Robot {
        /// The `robot` key.
        at: Location,
        /// The underlying error.
        message: String,
    },
    /// The external-plant link failed or the other side broke the protocol.
    #[error("plant link {address}: {message}")]
    Link {
        /// The endpoint (`unix:…`, `udp:…`).
        address: String,
        /// What went wrong.
        message: String,
    },
    /// A snapshot could not be taken or restored.
    #[error("snapshot: {}{message}", if plugin.is_empty() { String::new() } else { format!("plugin '{plugin}': ") })]
    Snapshot {
        /// The plugin at fault (empty when it is not a plugin's).
        plugin: String,
        /// What went wrong.
        message: String,
    },
}
