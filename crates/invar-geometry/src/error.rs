//! Errors: each names the scene key it is about, so that the host can locate it.

/// A geometry that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct GeometryError {
    /// The key path within the scene (`["obstacles", "2", "radius"]`), empty if none.
    pub key: Vec<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl GeometryError {
    /// An error at obstacle `index`'s `key`.
    pub fn obstacle(index: usize, key: &str, message: impl Into<String>) -> GeometryError {
        GeometryError {
            key: vec!["obstacles".into(), index.to_string(), key.into()],
            message: message.into(),
        }
    }
}
