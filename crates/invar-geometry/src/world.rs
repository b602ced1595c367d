//! The world a scene describes, rebuilt from its text: the robot's chain with its collision
//! shapes, the obstacles and the arm's own pairs to check. What a plugin gets in
//! `Context::scene_text` is enough.

use crate::{BodyShapes, GeometryError, Obstacle, ObstacleSpec, SelfCollisionSpec, SelfPair};
use invar_robot::{ChainTable, Robot, SerialChain};
use std::path::Path;

/// The parts of a scene's TOML the geometry needs; every other key is ignored.
#[derive(Debug, Clone, serde::Deserialize)]
pub struct WorldTables {
    /// The URDF, relative to the scene.
    pub robot: String,
    /// The older spelling of `[chain] tool`.
    pub tool_frame: Option<String>,
    /// `[chain]`.
    #[serde(default)]
    pub chain: ChainTable,
    /// `[[obstacles]]`.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// `[self_collision]`.
    pub self_collision: Option<SelfCollisionSpec>,
}

/// The robot, its chain, every body's collision shapes and the obstacles.
pub struct World {
    /// The robot description.
    pub robot: Robot,
    /// Its simulated chain.
    pub chain: SerialChain,
    /// The chain bodies' collision shapes.
    pub bodies: BodyShapes,
    /// The obstacles, in scene order.
    pub obstacles: Vec<Obstacle>,
    /// With `[self_collision]`: the arm's pairs of links to check.
    pub self_pairs: Option<Vec<SelfPair>>,
}

impl World {
    /// The world of the scene `text`, whose file is `path`.
    pub fn from_scene(text: &str, path: &Path) -> Result<World, crate::WorldError> {
        let tables: WorldTables = toml::from_str(text).map_err(|e| crate::WorldError::Scene {
            path: path.to_path_buf(),
            message: e.message().to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let robot = |e| crate::WorldError::Robot(Box::new(e));
        let robot = Robot::from_urdf_file(dir.join(&tables.robot)).map_err(robot)?;
        let chain = robot
            .chain(&tables.chain.spec(tables.tool_frame.as_deref()))
            .map_err(|e| crate::WorldError::Robot(Box::new(e)))?;
        let bodies = BodyShapes::new(&robot, &chain).map_err(|e| crate::WorldError::Shape(Box::new(e)))?;
        let obstacles =
            Self::obstacles(&tables.obstacles, dir).map_err(|e| crate::WorldError::Obstacle(Box::new(e)))?;
        let self_pairs = tables
            .self_collision
            .as_ref()
            .map(|spec| crate::self_pairs(&bodies, spec))
            .transpose()
            .map_err(|e| crate::WorldError::SelfCollision(Box::new(e)))?;
        Ok(World {
            robot,
            chain,
            bodies,
            obstacles,
            self_pairs,
        })
    }

    /// The obstacles of `specs`; names must be unique.
    pub fn obstacles(specs: &[ObstacleSpec], scene_dir: &Path) -> Result<Vec<Obstacle>, GeometryError> {
        let mut out: Vec<Obstacle> = Vec::with_capacity(specs.len());
        for (i, spec) in specs.iter().enumerate() {
            if out.iter().any(|o| o.name == spec.name) {
                return Err(GeometryError::obstacle(
                    i,
                    "name",
                    format!("a second obstacle named `{}`", spec.name),
                ));
            }
            out.push(Obstacle::new(spec, i, scene_dir)?);
        }
        Ok(out)
    }
}
