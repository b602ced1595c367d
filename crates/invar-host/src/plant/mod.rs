//! The plant a run drives, behind the one interface the tick uses: the scene's arm simulated
//! in rapier in the host's process ([`invar_plant::Plant`]), or a plant in another process or
//! a real arm reached over the external-plant protocol ([`External`], `external.rs`). The tick
//! reads the state (q, q̇, time, the tool's force, every body's pose), sets the torques and
//! steps; everything else a run does (sensing models, plugins, measurement) is the host's and
//! the same for both.

mod external;

pub use external::External;
pub(crate) use external::{Connect, Exchange};

use invar_plant_link::CommandMode;
use nalgebra::{Isometry3, Vector3};

/// The plant a run drives.
// One per simulation, built once and never moved in the tick: the rapier plant (8.5 KB, the
// common case) stays inline, where the tick reads it without an indirection; the external one
// is boxed.
#[allow(clippy::large_enum_variant)]
pub enum Plant {
    /// The scene's arm in rapier, in this process.
    Rapier(invar_plant::Plant),
    /// A plant elsewhere, over the external-plant protocol (`docs/external-plant.md`).
    External(Box<External>),
}

impl Plant {
    /// The rapier plant, when the run simulates one in this process.
    pub fn rapier(&self) -> Option<&invar_plant::Plant> {
        match self {
            Plant::Rapier(p) => Some(p),
            Plant::External(_) => None,
        }
    }

    /// The external plant's session, when the run drives one.
    pub fn external(&self) -> Option<&External> {
        match self {
            Plant::Rapier(_) => None,
            Plant::External(e) => Some(e),
        }
    }

    /// Movable joints.
    pub fn dof(&self) -> usize {
        match self {
            Plant::Rapier(p) => p.dof(),
            Plant::External(e) => e.dof(),
        }
    }

    /// The plant's time (s): rapier's, or the last state's.
    pub fn time(&self) -> f64 {
        match self {
            Plant::Rapier(p) => p.time(),
            Plant::External(e) => e.time(),
        }
    }

    /// Joint positions (rad or m).
    pub fn q(&self) -> &[f64] {
        match self {
            Plant::Rapier(p) => p.q(),
            Plant::External(e) => e.q(),
        }
    }

    /// Joint velocities.
    pub fn qd(&self) -> &[f64] {
        match self {
            Plant::Rapier(p) => p.qd(),
            Plant::External(e) => e.qd(),
        }
    }

    /// The force on the tool (N, world frame): the one applied to rapier's plant, or the one
    /// an external plant reports (zero if its states carry none).
    pub fn tool_force(&self) -> Vector3<f64> {
        match self {
            Plant::Rapier(p) => p.tool_force(),
            Plant::External(e) => e.tool_force(),
        }
    }

    /// World pose of chain body `b` (0 = base, k + 1 = moved by joint k).
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        match self {
            Plant::Rapier(p) => p.body_pose(b),
            Plant::External(e) => e.body_pose(b),
        }
    }

    /// World pose of link `l` (index into the robot's links).
    pub fn link_pose(&self, l: usize) -> Isometry3<f64> {
        match self {
            Plant::Rapier(p) => p.link_pose(l),
            Plant::External(e) => e.link_pose(l),
        }
    }

    /// World pose of the tool frame.
    pub fn tool_pose(&self) -> Isometry3<f64> {
        match self {
            Plant::Rapier(p) => p.tool_pose(),
            Plant::External(e) => e.tool_pose(),
        }
    }

    /// World position of the tool point.
    pub fn tool_position(&self) -> Vector3<f64> {
        match self {
            Plant::Rapier(p) => p.tool_position(),
            Plant::External(e) => e.tool_pose().translation.vector,
        }
    }

    /// The deepest link–obstacle contact of the last step (rapier's; an external plant
    /// reports none).
    pub fn penetration(&self) -> Option<f64> {
        match self {
            Plant::Rapier(p) => p.penetration(),
            Plant::External(_) => None,
        }
    }

    /// The torques to apply over the next step.
    pub(crate) fn set_torques(&mut self, tau: &[f64]) {
        match self {
            Plant::Rapier(p) => p.set_torques(tau),
            Plant::External(e) => e.set_torques(tau),
        }
    }

    /// What the plant takes: torques (rapier, and an external plant by default), or joint
    /// positions or velocities ([`Plant::set_motion`]).
    pub(crate) fn command_mode(&self) -> CommandMode {
        match self {
            Plant::Rapier(_) => CommandMode::Torque,
            Plant::External(e) => e.mode(),
        }
    }

    /// An external plant's next position or velocity command, from the sensed state and the
    /// acceleration the tick's torques give through the model.
    pub(crate) fn set_motion(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], dt: f64) {
        if let Plant::External(e) = self {
            e.set_motion(q, qd, qdd, dt);
        }
    }

    /// The force on the tool over the next step: rapier's, or carried by the next command
    /// to an external plant (a session opened for the scene's operators).
    pub(crate) fn set_tool_force(&mut self, force: Vector3<f64>) {
        match self {
            Plant::Rapier(p) => p.set_tool_force(force),
            Plant::External(e) => e.set_tool_force(force.into()),
        }
    }

    /// One step under the torques set: rapier's, or the exchange of a command for the external
    /// plant's next state.
    pub(crate) fn step(&mut self) -> Exchange {
        match self {
            Plant::Rapier(p) => {
                p.step();
                Exchange::ON_TIME
            }
            Plant::External(e) => e.exchange(),
        }
    }

    /// Puts the plant at (q, q̇): rapier's; an external plant's state is its own.
    pub(crate) fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), String> {
        match self {
            Plant::Rapier(p) => p.set_state(q, qd).map_err(|e| e.to_string()),
            Plant::External(e) => Err(format!(
                "the plant at {} owns its state: the host cannot set it",
                e.address()
            )),
        }
    }

    /// The plant's whole state, for a snapshot: rapier's; an external plant's cannot be saved.
    pub(crate) fn save(&self) -> Result<invar_plant::PlantState, String> {
        match self {
            Plant::Rapier(p) => Ok(p.state()),
            Plant::External(e) => Err(format!(
                "the plant at {} owns its state: a run against it cannot be saved or restored",
                e.address()
            )),
        }
    }

    /// Puts back a state [`Plant::save`] gave.
    pub(crate) fn restore(&mut self, state: &invar_plant::PlantState) -> Result<(), String> {
        match self {
            Plant::Rapier(p) => p.restore(state).map_err(|e| e.to_string()),
            Plant::External(_) => Err("an external plant's state cannot be restored".into()),
        }
    }

    /// Ends the session with an external plant (its Bye); nothing for rapier.
    pub(crate) fn finish(&mut self) {
        if let Plant::External(e) = self {
            e.finish();
        }
    }
}
