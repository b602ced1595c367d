//! How fast the command changes from tick to tick: the corrected input's rate (a jerk, for the
//! acceleration inputs every supervised system has) and the applied torques' rate, the figures
//! a real arm's interface limits (libfranka refuses a joint jerk above 5000 rad/s³ and a torque
//! rate above 1000 N·m/s).

use invar_abi::{MAX_DOF, MAX_INPUTS};

/// The largest rates so far and the last command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct CommandStats {
    last_u: [f64; MAX_INPUTS],
    last_tau: [f64; MAX_DOF],
    known: bool,
    /// max over ticks and entries of |Δu_corrected| / dt.
    pub input_rate: f64,
    /// max over ticks and joints of |Δτ| / dt, τ the torque the plant receives.
    pub torque_rate: f64,
}

impl CommandStats {
    /// Takes this tick's corrected input `u` and the torques `tau` the plant receives.
    #[inline]
    pub fn record(&mut self, u: &[f64], tau: &[f64], dt: f64) {
        let (m, n) = (u.len().min(MAX_INPUTS), tau.len().min(MAX_DOF));
        if self.known {
            let du = (0..m).fold(0.0f64, |a, i| a.max((u[i] - self.last_u[i]).abs()));
            let dtau = (0..n).fold(0.0f64, |a, i| a.max((tau[i] - self.last_tau[i]).abs()));
            self.input_rate = self.input_rate.max(du / dt);
            self.torque_rate = self.torque_rate.max(dtau / dt);
        }
        self.last_u[..m].copy_from_slice(&u[..m]);
        self.last_tau[..n].copy_from_slice(&tau[..n]);
        self.known = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_the_largest_change_per_second_after_the_first_tick() {
        let mut c = CommandStats::default();
        c.record(&[100.0, 0.0], &[50.0], 0.001);
        assert_eq!((c.input_rate, c.torque_rate), (0.0, 0.0));
        c.record(&[101.0, -3.0], &[50.5], 0.001);
        c.record(&[101.5, -3.0], &[49.0], 0.001);
        assert!(
            (c.input_rate - 3000.0).abs() < 1e-9 && (c.torque_rate - 1500.0).abs() < 1e-9,
            "{c:?}"
        );
    }
}
