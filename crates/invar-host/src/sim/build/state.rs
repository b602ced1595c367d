//! The arm's initial state and its actuators' limits, checked against the chain.

use crate::error::HostError;
use crate::error::Location;
use crate::scene::Scene;
use crate::sim::actuation::ActuatorLimits;
use invar_robot::Joint;

/// The initial joint positions and velocities.
pub(super) struct Start {
    pub(super) q: Vec<f64>,
    pub(super) qd: Vec<f64>,
    /// Where the scene gives `initial_q`.
    pub(super) at: Location,
}

/// `initial_q` (one value per joint, inside the joint's limits) and `initial_qd` (default 0).
pub(super) fn initial(scene: &Scene, joints: &[Joint]) -> Result<Start, HostError> {
    let f = &scene.file;
    let n = joints.len();
    let q = f.initial_q.get_ref().clone();
    let at = scene.location(f.initial_q.span().start);
    if q.len() != n {
        return Err(HostError::Scene {
            at,
            message: format!("initial_q has {} values; the robot has {n} joints", q.len()),
        });
    }
    for (k, j) in joints.iter().enumerate() {
        if q[k] < j.limits.lower || q[k] > j.limits.upper {
            return Err(HostError::Scene {
                at,
                message: format!(
                    "initial_q[{k}] = {} is outside joint `{}`'s limits [{}, {}]",
                    q[k], j.name, j.limits.lower, j.limits.upper
                ),
            });
        }
    }
    let qd = f.initial_qd.clone().unwrap_or_else(|| vec![0.0; n]);
    if qd.len() != n {
        return Err(HostError::Scene {
            at: scene.locate(&["initial_qd"]),
            message: format!("initial_qd has {} values; the robot has {n} joints", qd.len()),
        });
    }
    Ok(Start { q, qd, at })
}

/// The torque limits (`torque_limits`, else the URDF's efforts) and the actuators' limits with
/// `torque_rate_limits`.
pub(super) fn actuators(scene: &Scene, joints: &[Joint]) -> Result<(Vec<f64>, ActuatorLimits), HostError> {
    let f = &scene.file;
    let n = joints.len();
    let torque_limits: Vec<f64> = match &f.torque_limits {
        Some(t) => {
            if t.get_ref().len() != n || t.get_ref().iter().any(|v| v.is_nan() || *v <= 0.0) {
                return Err(HostError::Scene {
                    at: scene.location(t.span().start),
                    message: format!("torque_limits needs {n} positive values"),
                });
            }
            t.get_ref().clone()
        }
        None => joints.iter().map(|j| j.limits.effort).collect(),
    };
    if let Some(t) = &f.torque_rate_limits
        && t.get_ref().len() != n
    {
        return Err(HostError::Scene {
            at: scene.location(t.span().start),
            message: format!("torque_rate_limits needs {n} positive values (N·m/s)"),
        });
    }
    let limits = ActuatorLimits::new(
        &torque_limits,
        f.torque_rate_limits.as_ref().map(|t| t.get_ref().as_slice()),
        f.dt,
        n,
    );
    Ok((torque_limits, limits))
}
