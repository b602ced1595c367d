//! `invariance`: the invariance-control supervisor (paper section II) on the frame's rows.
//!
//! ```toml
//! [plugins.config]
//! mode = "sampled"          # "exact" | "sampled" | "paper"
//! discretization = "zoh"    # sampled mode: "zoh" (exact double integrator) | "semi_implicit_euler"
//! horizon_ticks = 1         # sampled mode: u held over this many ticks in the prediction (1: one step)
//! input_bounds = [-50.0, 50.0]   # optional, the same for every input (m/s² on the tool or a reference, rad/s² on the joints)
//! jerk_limit = 5000.0       # optional: |Δu|/dt per input (m/s³ or rad/s³; libfranka: 5000 rad/s³ on the joints)
//! position_uncertainty = 7.7e-4   # optional: rad per joint the sensed angles may be off (half an encoder count)
//! velocity_uncertainty = 0.05     # optional: rad/s per joint the sensed joint velocity may be off
//! actuator_limits = true    # keep u within what the actuators deliver (torque_limits, torque_rate_limits); default true on the tool and the joints, false on a reference
//! ```
//!
//! With `actuator_limits` the host writes, each tick, every bounded joint's torque window as a
//! bound on u through the actuation's map τ = G u + c (computed torque on the joints, resolved
//! acceleration on the tool or a reference); the supervisor takes them as hard constraints, so
//! that u_corrected is delivered unsaturated. Where the rows cannot all hold within them, the
//! answer is the least-violation input within them, reported infeasible (not a fault). A
//! supervised reference (Fig. 6) is the host's own double integrator, which no torque limit binds:
//! there the default is off (the inner loop's torques saturate on their own).
//!
//! With the uncertainties every row of relative degree 2 is tightened by the margin
//! m = (δq + dt δq̇) Σⱼ |gⱼ|, g the row's gradient in joint space (aᵀJ on the tool, a on the
//! joints): while the sensed state is inside, the true row stays ≤ 0 at the next sample to
//! first order (`docs/robustness.md`). The margin is the workspace given up.

use invar_sdk::{Context, Frame, Supervised, Supervisor as SupervisorKind, SupervisorPlugin, fields};
use invar_supervisor::{
    Discretization, InputLimit, MAX_INPUTS, MAX_LIMITS, MAX_ROWS, Mode, Row, Supervisor, SupervisorConfig,
};

/// The supervisor, its row and input-limit buffers and the sensing margin.
pub struct Invariance {
    supervisor: Supervisor,
    rows: Box<[Row; MAX_ROWS]>,
    margin: Option<Margin>,
    /// The actuators' bounds on u, read from the frame when `actuator_limits` is on.
    limits: Option<[InputLimit; MAX_LIMITS]>,
}

/// The largest `velocity_uncertainty` accepted (rad/s).
const MAX_VELOCITY_UNCERTAINTY: f64 = 1e4;

/// What the rows are tightened by: joint-angle and joint-velocity uncertainty, the tick, and
/// whether the supervised system is the joints (else the tool, through the Jacobian).
#[derive(Clone, Copy)]
struct Margin {
    position: f64,
    velocity: f64,
    dt: f64,
    on_joints: bool,
}

impl Margin {
    /// Tightens the rows of relative degree 2 by (δq + dt δq̇) Σⱼ |gⱼ|.
    fn tighten(&self, f: &Frame, rows: &mut [Row], m: usize) {
        let n = (f.dof as usize).min(invar_sdk::MAX_DOF);
        let per_gradient = self.position + self.dt * self.velocity;
        for r in rows.iter_mut().filter(|r| r.degree == 2) {
            let sum: f64 = if self.on_joints {
                r.a[..m.min(n)].iter().map(|g| g.abs()).sum()
            } else {
                (0..n)
                    .map(|j| (0..m.min(3)).map(|k| r.a[k] * f.jacobian[k][j]).sum::<f64>().abs())
                    .sum()
            };
            r.y[0] += per_gradient * sum;
        }
    }
}

/// Which rule the supervisor applies.
#[derive(serde::Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
pub enum ModeName {
    /// Continuous-time rule, exact QP.
    Exact,
    /// One-step-ahead invariance, exact QP (default).
    Sampled,
    /// The paper's (10), (11) and (14).
    Paper,
}

/// How sampled mode predicts one tick.
#[derive(serde::Deserialize, Clone, Copy, Default)]
#[serde(rename_all = "snake_case")]
pub enum DiscretizationName {
    /// Zero-order hold of the double integrator.
    #[default]
    Zoh,
    /// Semi-implicit Euler (rapier's multibody integration with one substep).
    SemiImplicitEuler,
}

/// The plugin's TOML table.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The rule (default sampled).
    pub mode: Option<ModeName>,
    /// Sampled-mode prediction.
    #[serde(default)]
    pub discretization: DiscretizationName,
    /// Sampled mode: the ticks over which the prediction holds u (default 1, one-step
    /// invariance). More ticks lower the correction's gain on sensing noise (coarse encoders).
    pub horizon_ticks: Option<u32>,
    /// Bounds [lower, upper] on every input of u (m/s² on the tool or a reference, rad/s² on
    /// the joints), optional.
    pub input_bounds: Option<[f64; 2]>,
    /// The largest change of every input per second (m/s³ or rad/s³), optional: the output
    /// then moves by at most `jerk_limit · dt` per tick, before the rows (an infeasible tick
    /// is reported, not a fault).
    pub jerk_limit: Option<f64>,
    /// The largest error of each sensed joint angle (rad, at most π), e.g. half an encoder
    /// count: rows are tightened by it through their gradient. Optional (none: no margin).
    pub position_uncertainty: Option<f64>,
    /// The largest error of each sensed joint velocity (rad/s, at most 1e4), used with
    /// `position_uncertainty` (default 0).
    pub velocity_uncertainty: Option<f64>,
    /// Keep u within what the actuators deliver, the frame's `input_limits` (default true,
    /// except on a supervised reference).
    pub actuator_limits: Option<bool>,
}

/// Builds the supervisor for a plugin from its mode and options (shared with tests).
pub fn build(config: &Config, dt: f64, inputs: usize) -> Result<Supervisor, invar_sdk::Error> {
    let discretization = match config.discretization {
        DiscretizationName::Zoh => Discretization::ZeroOrderHold,
        DiscretizationName::SemiImplicitEuler => Discretization::SemiImplicitEuler,
    };
    let mode = match config.mode.unwrap_or(ModeName::Sampled) {
        ModeName::Exact => Mode::Exact,
        ModeName::Sampled => Mode::Sampled {
            dt,
            discretization,
            horizon: config.horizon_ticks.unwrap_or(1),
        },
        ModeName::Paper => Mode::Paper,
    };
    let input_bounds = config.input_bounds.map(|[lo, hi]| ([lo; MAX_INPUTS], [hi; MAX_INPUTS]));
    Supervisor::new(SupervisorConfig {
        inputs,
        mode,
        input_bounds,
        input_step: config.jerk_limit.map(|j| [j * dt; MAX_INPUTS]),
    })
    .map_err(|e| invar_sdk::error!("input_bounds, jerk_limit, mode or horizon_ticks: {e}"))
}

impl SupervisorKind for Invariance {
    type Config = Config;
    const NAME: &'static core::ffi::CStr = c"invariance";
    const READS: u64 =
        fields::TIME | fields::ROBOT | fields::STATE | fields::ACTUATION | fields::U_NOMINAL | fields::ROWS;

    fn create(config: Config, ctx: &Context) -> Result<Self, invar_sdk::Error> {
        let margin = match (config.position_uncertainty, config.velocity_uncertainty) {
            (None, None) => None,
            (position, velocity) => {
                let (p, v) = (position.unwrap_or(0.0), velocity.unwrap_or(0.0));
                // Beyond half a turn an angle error means nothing, and the margin would swamp
                // every row's bound.
                if !((0.0..=std::f64::consts::PI).contains(&p) && (0.0..=MAX_VELOCITY_UNCERTAINTY).contains(&v)) {
                    return Err(invar_sdk::error!(
                        "position_uncertainty must be in [0, π] rad and velocity_uncertainty in [0, {MAX_VELOCITY_UNCERTAINTY}] rad/s, got {p} and {v}"
                    ));
                }
                if ctx.supervised() == Supervised::Reference {
                    return Err(
                        "position_uncertainty and velocity_uncertainty apply to a sensed state; a supervised \
                         reference is the host's own, exact"
                            .into(),
                    );
                }
                Some(Margin {
                    position: p,
                    velocity: v,
                    dt: ctx.info().dt,
                    on_joints: ctx.supervised() == Supervised::Joints,
                })
            }
        };
        Ok(Invariance {
            supervisor: build(&config, ctx.info().dt, ctx.inputs())?,
            rows: invar_sdk::array_on_heap(Row::new1(0.0, &[0.0], 0.0)),
            margin,
            limits: config
                .actuator_limits
                .unwrap_or(ctx.supervised() != Supervised::Reference)
                .then_some([InputLimit::NONE; MAX_LIMITS]),
        })
    }

    fn reads(&self) -> u64 {
        // The Jacobian only for a margin on the tool; the actuators' bounds when asked for.
        let robot = match self.margin {
            Some(m) if !m.on_joints => fields::ROBOT,
            _ => 0,
        };
        let actuation = if self.limits.is_some() { fields::ACTUATION } else { 0 };
        (Self::READS & !fields::ROBOT) | robot | actuation
    }

    fn supervise(&mut self, f: &Frame, u: &mut [f64]) -> Result<invar_sdk::abi::SupervisorStatus, invar_sdk::Error> {
        let n = invar_supervisor::abi::rows_from_frame(f, &mut self.rows);
        let m = u.len();
        if let Some(margin) = &self.margin {
            margin.tighten(f, &mut self.rows[..n], m);
        }
        let l = match &mut self.limits {
            Some(buffer) => invar_supervisor::abi::input_limits_from_frame(f, buffer),
            None => 0,
        };
        let limits = self.limits.as_ref().map_or(&[][..], |b| &b[..l]);
        let report = self
            .supervisor
            .step_within(&f.u_nominal[..m], &self.rows[..n], limits, u)
            .map_err(|e| e.to_string())?;
        Ok(invar_supervisor::abi::status(&report))
    }

    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), Option<String>> {
        out.extend_from_slice(&self.supervisor.save_state());
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
        self.supervisor.load_state(bytes).map_err(|e| Some(e.to_string()))
    }
}

invar_sdk::export_plugin!(SupervisorPlugin<Invariance>);
