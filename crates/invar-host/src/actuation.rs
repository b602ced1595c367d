//! Actuation: the supervisor's corrected input u_cor becomes joint torques. One interface, one
//! implementation per supervised system (`[control] supervised`):
//!
//! - **tool** (Fig. 1): ẍ_c = u_cor, resolved acceleration control (`rac::resolve`).
//! - **reference** (Fig. 6): x_d, ẋ_d step exactly (zero-order hold) with u_cor; the inner
//!   position loop (22) ẍ_c = k_p (x_d − x) + k_d (ẋ_d − ẋ) + u_cor, then resolved acceleration
//!   control (23).
//! - **joints**: q̈_c = u_cor, computed torque τ = M(q) q̈_c + n(q, q̇) (`rac::computed_torque`).
//!
//! Every variant saturates the torques at the scene's limits and may add −Jᵀf̂ (eq. 23).

use crate::scene::Supervised;
use invar_model::rac::{RacOptions, RacOutput, computed_torque, resolve};
use invar_model::{Dynamics, Model};
use nalgebra::Vector3;

/// The supervised reference's state and the figures of the reference's inner loop (Fig. 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ReferenceState {
    /// x_d.
    pub x_d: Vector3<f64>,
    /// ẋ_d.
    pub v_d: Vector3<f64>,
    /// Σ |x_d − x|² over the ticks (inner-loop error).
    pub inner_sq: f64,
    /// Corrective work m (u_cor − u_nom) · Δx_d, net and its positive part (J).
    pub work_net: f64,
    /// Positive part of the corrective work.
    pub work_positive: f64,
}

/// How u_cor drives the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Actuation {
    /// Fig. 1: resolved acceleration control of the tool point.
    Tool,
    /// Fig. 6: the host integrates the reference; the inner loop tracks it.
    Reference {
        /// k_p (1/s²).
        kp: f64,
        /// k_d (1/s).
        kd: f64,
        /// Mass of the reference for the corrective work (kg).
        mass: f64,
    },
    /// Computed torque on the joints.
    Joints,
}

/// What one actuation step reads.
pub(crate) struct Command<'a> {
    /// u_cor (the supervised system's input count used).
    pub u: &'a [f64],
    /// u_nom (for the corrective work).
    pub u_nominal: &'a [f64],
    /// The sensed joint velocity.
    pub qd: &'a [f64],
    /// The measured tool force to compensate, if the scene compensates it.
    pub force: Option<&'a Vector3<f64>>,
    /// Tick length (s).
    pub dt: f64,
}

impl Actuation {
    /// The actuation for a scene's `[control]` choice.
    pub fn new(supervised: Supervised, kp: f64, kd: f64, mass: f64) -> Actuation {
        match supervised {
            Supervised::Tool => Actuation::Tool,
            Supervised::Reference => Actuation::Reference { kp, kd, mass },
            Supervised::Joints => Actuation::Joints,
        }
    }

    /// Torques into `out` for the command at the state evaluated in `dynamics`; advances the
    /// reference in Fig. 6 scenes.
    pub fn actuate(
        &self,
        model: &Model,
        dynamics: &Dynamics,
        cmd: &Command,
        options: &RacOptions,
        reference: &mut ReferenceState,
        out: &mut RacOutput,
    ) {
        match *self {
            Actuation::Tool => {
                let xdd = Vector3::new(cmd.u[0], cmd.u[1], cmd.u[2]);
                resolve(model, dynamics, cmd.qd, &xdd, cmd.force, options, out);
            }
            Actuation::Reference { kp, kd, mass } => {
                let u = Vector3::new(cmd.u[0], cmd.u[1], cmd.u[2]);
                let u_nom = Vector3::new(cmd.u_nominal[0], cmd.u_nominal[1], cmd.u_nominal[2]);
                let (x, v) = (dynamics.position, dynamics.velocity);
                let r = reference;
                let xdd = (r.x_d - x) * kp + (r.v_d - v) * kd + u;
                r.inner_sq += (r.x_d - x).norm_squared();
                // The reference integrates exactly as the sampled supervisor predicts (ZOH).
                let step = r.v_d * cmd.dt + u * (0.5 * cmd.dt * cmd.dt);
                let work = crate::paper::corrective_work(mass, &u, &u_nom, &step);
                r.work_net += work;
                r.work_positive += work.max(0.0);
                r.x_d += step;
                r.v_d += u * cmd.dt;
                resolve(model, dynamics, cmd.qd, &xdd, cmd.force, options, out);
            }
            Actuation::Joints => computed_torque(model, dynamics, cmd.qd, cmd.u, cmd.force, options, out),
        }
    }
}
