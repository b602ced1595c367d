//! A plugin's error: the message the host logs and reports as the plugin's fault (or, from
//! `create`, as the scene's refusal), and for an error about the config the key it concerns,
//! as data.

/// What went wrong in a plugin call. Build one from a message (`"no rows".into()`,
/// [`error!`](crate::error!) for a formatted one) or for a config key ([`Error::at_key`]);
/// `?` converts a `String` error. Shown as the host shows it: a config error as
/// ``key `KEY`: MESSAGE``, the ABI's convention, which the host reads back into its key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// Anything but a config key's error.
    #[error("{0}")]
    Message(String),
    /// An error about the config's `key` (a path: `kp`, `gains.kd`, `waypoints[2]`): the host
    /// locates it in the scene at that key.
    #[error("key `{key}`: {message}")]
    Config {
        /// The key path.
        key: String,
        /// What is wrong with it.
        message: String,
    },
}

impl Error {
    /// An error with `message`.
    pub fn new(message: impl Into<String>) -> Error {
        Error::Message(message.into())
    }

    /// An error about the config's `key`.
    pub fn at_key(key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Config {
            key: key.into(),
            message: message.into(),
        }
    }

    /// The message, without the key.
    pub fn message(&self) -> &str {
        match self {
            Error::Message(m) | Error::Config { message: m, .. } => m,
        }
    }

    /// From the ABI's text of an error (a `CreateResult`'s): ``key `KEY`: MESSAGE`` is a
    /// config error at `KEY`.
    pub(crate) fn from_abi_text(text: String) -> Error {
        match text.strip_prefix("key `").and_then(|rest| rest.split_once("`: ")) {
            Some((key, message)) => Error::at_key(key, message),
            None => Error::Message(text),
        }
    }

    /// The config key it concerns, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            Error::Message(_) => None,
            Error::Config { key, .. } => Some(key),
        }
    }
}

impl From<String> for Error {
    fn from(message: String) -> Error {
        Error::new(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Error {
        Error::new(message)
    }
}

/// An [`Error`] from a format string, as `format!` takes it:
/// `return Err(invar_sdk::error!("kp = {kp} must be positive"))`.
#[macro_export]
macro_rules! error {
    ($($arg:tt)*) => {
        $crate::Error::new(::std::format!($($arg)*))
    };
}
