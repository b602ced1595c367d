//! Actuation: the supervisor's corrected input u_cor becomes joint torques. One interface, one
//! implementation per supervised system (`[control] supervised`):
//!
//! - **tool** (Fig. 1): ẍ_c = u_cor, resolved acceleration control (`rac::resolve`).
//! - **reference** (Fig. 6): x_d, ẋ_d step exactly (zero-order hold) with u_cor; the inner
//!   position loop (22) ẍ_c = k_p (x_d − x) + k_d (ẋ_d − ẋ) + u_cor, then resolved acceleration
//!   control (23).
//! - **joints**: q̈_c = u_cor, computed torque τ = M(q) q̈_c + n(q, q̇) (`rac::computed_torque`).
//!
//! Every variant saturates the torques at the scene's limits and may add −Jᵀf̂ (eq. 23). At a
//! given state each is affine in u_cor ([`Actuation::torque_map`]); [`limits`] turns the
//! torque and torque-rate limits into bounds on u_cor through that map.

mod limits;

pub(crate) use limits::{ActuatorLimits, TorqueMap};

use crate::scene::Supervised;
use invar_abi::{MAX_DOF, MAX_INPUTS};
use invar_model::rac::{RacOptions, RacOutput, computed_torque, resolve, torque_from};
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
#[derive(Clone, Copy)]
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

    /// The map τ = G u + c from the supervised input to the unsaturated torques at the state
    /// evaluated in `dynamics` (with the reference as it stands, before this tick's step), for
    /// `m` inputs: the torques at u = 0 and at each unit input, which is exact since each
    /// variant is affine in u at a given state.
    pub fn torque_map(
        &self,
        model: &Model,
        dynamics: &Dynamics,
        cmd: &Command,
        options: &RacOptions,
        reference: &ReferenceState,
    ) -> TorqueMap {
        let m = cmd.u.len().min(MAX_INPUTS);
        let mut out = RacOutput::default();
        let mut torques = |u: &[f64]| {
            let probe = Command { u, ..*cmd };
            let mut r = *reference;
            self.actuate(model, dynamics, &probe, options, &mut r, &mut out);
            out.tau_unsaturated
        };
        let c = torques(&[0.0; MAX_INPUTS][..m]);
        let mut map = TorqueMap {
            g: [[0.0; MAX_INPUTS]; MAX_DOF],
            c,
        };
        if let Actuation::Joints = self {
            // Computed torque: the torque at a unit input eⱼ is joint k's torque with
            // (M eⱼ)ₖ = Mₖⱼ (the product sums Mₖⱼ with zeros), through the same operations
            // (`torque_from`), without a product and a saturation per input. Beyond the joints
            // both probes' torques are zero, and so is the map.
            let n = model.dof().min(m);
            for j in 0..n {
                for k in 0..n {
                    let mq = dynamics.mass_matrix[(k, j)];
                    let t = torque_from(model, dynamics, cmd.qd, k, mq, cmd.force, options);
                    map.g[k][j] = t - c[k];
                }
            }
            return map;
        }
        for j in 0..m {
            let mut e = [0.0; MAX_INPUTS];
            e[j] = 1.0;
            let t = torques(&e[..m]);
            for k in 0..MAX_DOF {
                map.g[k][j] = t[k] - c[k];
            }
        }
        map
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
                let work = crate::measure::paper::corrective_work(mass, &u, &u_nom, &step);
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

#[cfg(test)]
mod tests {
    use super::*;
    use invar_robot::Robot;
    use nalgebra::{Matrix3, SMatrix};

    /// The ViSHaRD3 model evaluated at a moving state.
    fn vishard3() -> (Model, Dynamics, [f64; 3]) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/vishard3/vishard3.urdf");
        let robot = Robot::from_urdf_file(path).unwrap();
        let model = Model::new(&robot, None, &invar_model::ModelOptions::default()).unwrap();
        let (q, qd) = ([0.7, 0.8, -1.8], [0.3, -0.2, 0.5]);
        let mut d = Dynamics::default();
        model.evaluate(&q, &qd, &mut d);
        (model, d, qd)
    }

    fn command<'a>(u: &'a [f64], qd: &'a [f64]) -> Command<'a> {
        Command {
            u,
            u_nominal: u,
            qd,
            force: None,
            dt: 5e-4,
        }
    }

    #[test]
    fn the_joints_map_is_the_mass_matrix_and_the_tools_is_m_times_the_inverse_jacobian() {
        let (model, d, qd) = vishard3();
        let options = RacOptions::default();
        let reference = ReferenceState {
            x_d: d.position,
            v_d: d.velocity,
            inner_sq: 0.0,
            work_net: 0.0,
            work_positive: 0.0,
        };
        let u = [0.0; 3];
        let joints = Actuation::Joints.torque_map(&model, &d, &command(&u, &qd), &options, &reference);
        // The joints' map is the torques at each unit input less those at zero, as `actuate`
        // computes them (through the product M q̈), to the bit, also with a force compensated
        // and damping: the map takes no product.
        let f = Vector3::new(2.0, -1.5, 0.7);
        let compensating = RacOptions {
            compensate_damping: true,
            ..RacOptions::default()
        };
        for (force, options) in [(None, &options), (Some(&f), &compensating)] {
            let cmd = Command {
                force,
                ..command(&u, &qd)
            };
            let map = Actuation::Joints.torque_map(&model, &d, &cmd, options, &reference);
            let at = |e: &[f64]| {
                let (mut r, mut out) = (reference, RacOutput::default());
                Actuation::Joints.actuate(&model, &d, &Command { u: e, ..cmd }, options, &mut r, &mut out);
                out.tau_unsaturated
            };
            let c = at(&[0.0; 3]);
            for j in 0..3 {
                let mut e = [0.0; 3];
                e[j] = 1.0;
                let t = at(&e);
                for k in 0..3 {
                    assert_eq!(map.g[k][j], t[k] - c[k], "G[{k}][{j}] with force {force:?}");
                }
            }
            assert_eq!(map.c, c);
        }
        // Tool: τ = M J⁻¹ (u − J̇q̇) + …, so G = M J⁻¹, computed here by inverting J directly.
        let tool = Actuation::Tool.torque_map(&model, &d, &command(&u, &qd), &options, &reference);
        let j = Matrix3::from_fn(|r, c| d.jacobian[(r, c)]);
        let m = SMatrix::<f64, 3, 3>::from_fn(|r, c| d.mass_matrix[(r, c)]);
        let expected = m * j.try_inverse().unwrap();
        for r in 0..3 {
            for c in 0..3 {
                assert!((joints.g[r][c] - m[(r, c)]).abs() < 1e-12, "joints G[{r}][{c}]");
                let e = expected[(r, c)];
                assert!(
                    (tool.g[r][c] - e).abs() < 1e-9 * (1.0 + e.abs()),
                    "tool G[{r}][{c}]: {} vs {e}",
                    tool.g[r][c]
                );
            }
        }
    }
}
