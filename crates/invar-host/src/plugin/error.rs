//! Why a plugin library could not be loaded, an instance not created, or a call failed: values
//! with their data, shown as the host reports them.

use invar_abi::ABI_VERSION;
use std::path::PathBuf;

/// A library that is not a usable plugin.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LoadError {
    /// The file cannot be opened.
    #[error("cannot open {}: {reason}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        reason: String,
    },
    /// The dynamic loader refused it.
    #[error("cannot load {}: {reason}", path.display())]
    Load {
        /// The library.
        path: PathBuf,
        /// The loader's reason.
        reason: String,
    },
    /// It exports no declaration.
    #[error("{} is not an Invar plugin: it does not export `invar_plugin_declaration`", path.display())]
    NoDeclaration {
        /// The library.
        path: PathBuf,
    },
    /// Its declaration function returned null.
    #[error("the plugin returned a null declaration")]
    NullDeclaration,
    /// Built for another ABI version.
    #[error(
        "ABI version {found}, but this host speaks version {ABI_VERSION}: rebuild the plugin against this invar-abi"
    )]
    Version {
        /// The plugin's version.
        found: u32,
    },
    /// Its declaration has another size than this ABI's.
    #[error(
        "declaration size {found} bytes, but ABI version {ABI_VERSION} declarations are {expected} bytes: the plugin was built against a different invar-abi"
    )]
    DeclarationSize {
        /// The plugin's size.
        found: u32,
        /// This host's.
        expected: u32,
    },
    /// It was built for a frame of another size.
    #[error("frame size {found} bytes, host frame is {expected} bytes")]
    FrameSize {
        /// The plugin's frame size.
        found: u32,
        /// This host's.
        expected: usize,
    },
    /// Its kind is none of [`invar_abi::PluginKind`].
    #[error("unknown plugin kind {0}")]
    Kind(u32),
    /// Its name is missing, not UTF-8 or not terminated.
    #[error("{0}")]
    Name(String),
    /// Entry points every plugin needs are null.
    #[error("the declaration's {} entry point is null (every plugin needs create, tick and destroy)", .0.join(", "))]
    EntryPoints(Vec<&'static str>),
}

/// A `create` that failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CreateError {
    /// The plugin's error about one key of its config (on the ABI: ``key `KEY`: MESSAGE``),
    /// which the host locates in the scene.
    #[error("key '{key}': {message}")]
    Config {
        /// The key path as the plugin gave it (`kp`, `gains.kd`, `waypoints[2]`).
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// Any other failure: the plugin's own message, or the host's (a worker that did not
    /// start or answer, an ill-formed result).
    #[error("{0}")]
    Failed(String),
}

impl CreateError {
    /// The ABI's text of it (a `CreateResult`'s error, a worker's reply): ``key `KEY`: MESSAGE``
    /// for a config error, else the message.
    pub(crate) fn to_wire(&self) -> String {
        match self {
            CreateError::Config { key, message } => format!("key `{key}`: {message}"),
            CreateError::Failed(message) => message.clone(),
        }
    }

    /// [`CreateError::Config`] if `text` is the ABI's ``key `KEY`: MESSAGE``, else `None`.
    pub(crate) fn config_from_wire(text: &str) -> Option<CreateError> {
        let (key, message) = text.strip_prefix("key `")?.split_once("`: ")?;
        Some(CreateError::Config {
            key: key.to_string(),
            message: message.to_string(),
        })
    }

    /// The config key path as scene path components (`gains.kd` → `gains`, `kd`;
    /// `waypoints[2]` → `waypoints`, `2`), for a config error with a well-formed key.
    pub fn key_path(&self) -> Option<Vec<String>> {
        let CreateError::Config { key, .. } = self else {
            return None;
        };
        let mut out = Vec::new();
        for part in key.split('.') {
            let mut pieces = part.split('[');
            out.push(pieces.next()?.to_string());
            for index in pieces {
                out.push(index.strip_suffix(']')?.to_string());
            }
        }
        Some(out)
    }
}

/// A call of a created instance (`tick`, `evaluate`, a snapshot's save or load) that failed:
/// the plugin's last logged error, or what the host saw (a status, a worker that died).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CallError(pub String);

impl From<String> for CallError {
    fn from(message: String) -> CallError {
        CallError(message)
    }
}

impl From<&str> for CallError {
    fn from(message: &str) -> CallError {
        CallError(message.to_string())
    }
}
