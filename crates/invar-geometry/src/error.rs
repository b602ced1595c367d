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

/// A collision shape that cannot be built from a URDF geometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// Its mesh's URI did not resolve.
    #[error(transparent)]
    Unresolved(Box<invar_robot::UnresolvedMesh>),
    /// Its mesh file cannot be read.
    #[error(transparent)]
    Mesh(Box<invar_robot::MeshError>),
    /// Its mesh's vertices span no volume.
    #[error("the mesh {} has no convex hull ({vertices} vertices, all on a plane or fewer than four)", path.display())]
    NoHull {
        /// The mesh file.
        path: std::path::PathBuf,
        /// Its vertex count.
        vertices: usize,
    },
}

/// A link of the chain whose collision shape cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("link `{link}`: {source}")]
pub struct LinkShapeError {
    /// The link.
    pub link: String,
    /// Why.
    pub source: ShapeError,
}

/// A scene's world that cannot be built ([`crate::World::from_scene`]).
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The scene's tables do not parse.
    #[error("{}: {message}", path.display())]
    Scene {
        /// The scene file.
        path: std::path::PathBuf,
        /// The parser's message.
        message: String,
    },
    /// Its robot or chain.
    #[error(transparent)]
    Robot(Box<invar_robot::RobotError>),
    /// A link's collision shape.
    #[error(transparent)]
    Shape(Box<LinkShapeError>),
    /// An obstacle.
    #[error(transparent)]
    Obstacle(Box<GeometryError>),
    /// `[self_collision]`.
    #[error(transparent)]
    SelfCollision(Box<GeometryError>),
}
