//! The two bodies built from the robot: the plant (rapier with the scene's obstacles, or the
//! session with an external plant; and the clearance the host measures to the obstacles and
//! between the arm's own links) and the controller's model.

use super::robot::Arm;
use super::state::Start;
use crate::error::{HostError, Location};
use crate::measure::clearance::{Clearance, ClearanceStats};
use crate::plant::{Connect, External};
use crate::scene::{PlantCommand, PlantKind, Scene};
use invar_model::{Model, ModelError, ModelOptions};
use invar_plant::{PlantError, PlantOptions};
use invar_plant_link::CommandMode;
use std::time::Duration;

/// The plant, at the initial state, and what measures it.
pub(super) struct Bodies {
    /// The rapier plant; `None` for an external one, connected last ([`connect`]).
    pub(super) rapier: Option<invar_plant::Plant>,
    /// Plant steps per tick (`[plant] substeps`).
    pub(super) substeps: u32,
    pub(super) clearance: Option<Clearance>,
    pub(super) clearance_stats: ClearanceStats,
    pub(super) model: Model,
}

/// Builds the plant of `kind` (rapier from `[plant]` and `[[obstacles]]` at `start`, or the
/// session with the external plant at `[plant] address`, at its own first state), the
/// clearance measured on it, and the model (`[model]`; its armature defaults to the plant's).
pub(super) fn build(scene: &Scene, arm: &Arm, start: &Start, kind: PlantKind) -> Result<Bodies, HostError> {
    let f = &scene.file;
    let substeps = f.plant.substeps.unwrap_or(1);
    let plant_options = PlantOptions {
        dt: f.dt / f64::from(substeps),
        damping: f.plant.damping.clone(),
        friction: f.plant.friction.clone(),
        armature: f.plant.armature.clone().unwrap_or_default(),
        solver_iterations: f.plant.solver_iterations.unwrap_or(1),
        joint_limits: f.plant.joint_limits.unwrap_or(true),
        ..PlantOptions::default()
    };
    let obstacles = invar_geometry::World::obstacles(&f.obstacles, &scene.dir()).map_err(|e| {
        let key: Vec<&str> = e.key.iter().map(String::as_str).collect();
        HostError::Scene {
            at: scene.locate(&key),
            message: format!("obstacle: {}", e.message),
        }
    })?;
    let body_shapes = if obstacles.is_empty() && f.self_collision.is_none() {
        invar_geometry::BodyShapes::default()
    } else {
        invar_geometry::BodyShapes::new(&arm.robot, &arm.chain).map_err(|e| HostError::Robot {
            at: arm.at.clone(),
            message: e.to_string(),
        })?
    };
    let plant = match kind {
        PlantKind::Rapier => Some(rapier(scene, arm, start, &plant_options, &body_shapes, &obstacles)?),
        PlantKind::External => None,
    };
    let self_pairs = match &f.self_collision {
        Some(spec) => invar_geometry::self_pairs(&body_shapes, spec).map_err(|e| {
            let key: Vec<&str> = e.key.iter().map(String::as_str).collect();
            HostError::Scene {
                at: scene.locate(&key),
                message: format!("[self_collision]: {}", e.message),
            }
        })?,
        None => Vec::new(),
    };
    let (clearance, clearance_stats) = match Clearance::new(body_shapes, obstacles, self_pairs) {
        Some((c, s)) => (Some(c), s),
        None => (None, Default::default()),
    };
    let model_options = ModelOptions {
        armature: f
            .model
            .armature
            .clone()
            .unwrap_or_else(|| plant_options.armature.clone()),
        mass_scale: f.model.mass_scale.unwrap_or(1.0),
        inertia_scale: f.model.inertia_scale.unwrap_or(1.0),
        damping_scale: f.model.damping_scale.unwrap_or(1.0),
        ..ModelOptions::default()
    };
    let model = Model::from_chain(&arm.robot, &arm.chain, &model_options).map_err(|e| HostError::Scene {
        at: match &e {
            ModelError::Option { option, .. } => scene.locate(&["model", option]),
            _ => Location::file(&scene.path),
        },
        message: format!("[model]: {e}"),
    })?;
    Ok(Bodies {
        rapier: plant,
        substeps,
        clearance,
        clearance_stats,
        model,
    })
}

/// The session with the scene's external plant (`[plant] address`, `deadline_ms`, `max_missed`,
/// `timeout_s`; checked at load).
pub(super) fn connect(scene: &Scene, arm: &Arm) -> Result<External, HostError> {
    let f = &scene.file;
    let p = &f.plant;
    let address = p.address.as_deref().unwrap_or_default();
    External::connect(&Connect {
        address,
        robot: &arm.robot,
        chain: &arm.chain,
        dt: f.dt,
        deadline: Duration::from_secs_f64(p.deadline_ms.map_or(10.0 * f.dt, |ms| ms * 1e-3)),
        timeout: Duration::from_secs_f64(p.timeout_s.unwrap_or(1.0)),
        max_missed: p.max_missed.unwrap_or(3).into(),
        tool_force: f
            .plugins
            .iter()
            .any(|p| p.kind.get_ref().0 == crate::scene::Kind::Operator),
        mode: match p.command.unwrap_or(PlantCommand::Torque) {
            PlantCommand::Torque => CommandMode::Torque,
            PlantCommand::Position => CommandMode::Position,
            PlantCommand::Velocity => CommandMode::Velocity,
        },
    })
}

/// The scene's arm in rapier (`[plant]`), with its obstacles, at `start`.
fn rapier(
    scene: &Scene,
    arm: &Arm,
    start: &Start,
    options: &PlantOptions,
    body_shapes: &invar_geometry::BodyShapes,
    obstacles: &[invar_geometry::Obstacle],
) -> Result<invar_plant::Plant, HostError> {
    let mut plant = invar_plant::Plant::from_chain(&arm.robot, &arm.chain, options).map_err(|e| HostError::Scene {
        at: match &e {
            PlantError::Option { option, .. } => scene.locate(&["plant", option]),
            _ => Location::file(&scene.path),
        },
        message: format!("[plant]: {e}"),
    })?;
    plant.add_obstacles(body_shapes, obstacles);
    plant.set_state(&start.q, &start.qd).map_err(|e| HostError::Scene {
        at: start.at.clone(),
        message: e.to_string(),
    })?;
    Ok(plant)
}
