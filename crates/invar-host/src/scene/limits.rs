//! The scene's `[limits]`: the bounds of a plugin's output (checked by
//! [`invar_abi::check::output_fault`], the same check the SDK's harness runs) and the budgets
//! of its calls.

use invar_abi::check::OutputLimits;
use serde::Deserialize;

/// `[limits]`: bounds on what plugins may output, per entry. Beyond them an output is a fault
/// of its writer, not a command to follow (a finite 1e300 makes the supervisor's QP meaningless).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// |u_nominal|, |u_corrected| and the reference's acceleration (m/s² or rad/s², the
    /// supervised system's unit).
    pub acceleration: f64,
    /// |reference velocity| (m/s or rad/s).
    pub velocity: f64,
    /// |reference position| (m or rad).
    pub position: f64,
    /// |operator force| per axis (N).
    pub force: f64,
    /// |y⁽ʲ⁾|, |aᵢ|, |b|, |γ| and |Hᵢⱼ| of every row (the row's own unit). Keeps the sampled
    /// bound's arithmetic far from overflow.
    pub row: f64,
    /// The longest a plugin's tick may take (ms) before it is a fault of that plugin. In
    /// process the host judges a call once it returns; one that never returns is caught by
    /// a [`crate::Watchdog`] (`invar run`, `invar check`), which ends the run: to go on
    /// without the plugin, isolate it in a process. Generous by default, so that a loaded machine's scheduling stalls are
    /// not blamed on a plugin; set it near `dt` for real-time work.
    pub call_budget_ms: f64,
    /// The longest a process-isolated plugin's `create` may take (ms) before its worker is
    /// killed and the scene refused; in process, the [`crate::Watchdog`] ends the process.
    pub create_budget_ms: f64,
}

impl Default for Limits {
    fn default() -> Limits {
        let o = OutputLimits::DEFAULT;
        Limits {
            acceleration: o.acceleration,
            velocity: o.velocity,
            position: o.position,
            force: o.force,
            row: o.row,
            call_budget_ms: 1000.0,
            create_budget_ms: 10_000.0,
        }
    }
}

impl Limits {
    /// The bounds of a plugin's output.
    pub fn output(&self) -> OutputLimits {
        OutputLimits {
            acceleration: self.acceleration,
            velocity: self.velocity,
            position: self.position,
            force: self.force,
            row: self.row,
        }
    }

    /// The limits by key, for validation messages.
    pub fn entries(&self) -> [(&'static str, f64); 7] {
        [
            ("acceleration", self.acceleration),
            ("velocity", self.velocity),
            ("position", self.position),
            ("force", self.force),
            ("row", self.row),
            ("call_budget_ms", self.call_budget_ms),
            ("create_budget_ms", self.create_budget_ms),
        ]
    }
}
