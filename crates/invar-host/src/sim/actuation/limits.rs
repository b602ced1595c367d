//! What the actuators deliver: each joint's torque within ±its limit (`torque_limits`, default
//! the URDF efforts) and, from the second tick on, within its last commanded torque ± its
//! rate limit · dt (`torque_rate_limits`, as libfranka's 1000 N·m/s). Two moments: at sensing,
//! the window becomes bounds on the supervised input through the actuation's affine map
//! τ = G u + c ([`ActuatorLimits::sensed`], the frame's `input_limits`), so that a supervisor
//! that reads them asks only for what is delivered; at actuation, the commanded torques are
//! held to the rate window ([`ActuatorLimits::commanded`]), as the arm's interface would.

use invar_abi::{Frame, InputLimit, MAX_DOF, MAX_INPUTS};

/// The actuation's affine map from the supervised input to joint torques at one state:
/// τ = G u + c, before saturation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TorqueMap {
    /// G: row k is joint k's torque per unit of each input.
    pub g: [[f64; MAX_INPUTS]; MAX_DOF],
    /// c: the torques at u = 0.
    pub c: [f64; MAX_DOF],
}

/// Per-joint torque and torque-rate limits.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ActuatorLimits {
    /// |τₖ| ≤ this (N·m; ∞ for none).
    torque: [f64; MAX_DOF],
    /// |τₖ − τₖ,last| ≤ this · dt (N·m/s; ∞ for none).
    rate: [f64; MAX_DOF],
    dt: f64,
    dof: usize,
}

impl ActuatorLimits {
    /// Limits for `dof` joints at tick `dt`; `rate` none: no rate limit.
    pub fn new(torque: &[f64], rate: Option<&[f64]>, dt: f64, dof: usize) -> ActuatorLimits {
        let mut out = ActuatorLimits {
            torque: [f64::INFINITY; MAX_DOF],
            rate: [f64::INFINITY; MAX_DOF],
            dt,
            dof,
        };
        out.torque[..dof].copy_from_slice(&torque[..dof]);
        if let Some(r) = rate {
            out.rate[..dof].copy_from_slice(&r[..dof]);
        }
        out
    }

    /// Whether a rate limit is set on some joint.
    pub fn limits_rate(&self) -> bool {
        self.rate[..self.dof].iter().any(|r| r.is_finite())
    }

    /// Joint `k`'s torque window this tick, given the last commanded torques (none on the
    /// first tick). Never empty: the last torque is within ±the limit.
    fn window(&self, k: usize, last: Option<&[f64; MAX_DOF]>) -> (f64, f64) {
        let lim = self.torque[k];
        match last {
            Some(t) if self.rate[k].is_finite() => {
                let step = self.rate[k] * self.dt;
                ((t[k] - step).max(-lim), (t[k] + step).min(lim))
            }
            _ => (-lim, lim),
        }
    }

    /// At sensing: the window of every bounded joint as a bound on the `m` inputs through
    /// `map`, into the frame's `input_limits` (joints without limits write none).
    pub fn sensed(&self, map: &TorqueMap, last: Option<&[f64; MAX_DOF]>, m: usize, frame: &mut Frame) {
        let mut count = 0;
        for k in 0..self.dof {
            let (lo, hi) = self.window(k, last);
            if !(lo.is_finite() || hi.is_finite()) {
                continue;
            }
            let out = &mut frame.input_limits[count];
            for (j, g) in out.g.iter_mut().enumerate() {
                *g = if j < m { map.g[k][j] } else { 0.0 };
            }
            out.lower = lo - map.c[k];
            out.upper = hi - map.c[k];
            out.step = self.rate[k] * self.dt;
            count += 1;
        }
        // The rest of the joints' entries cleared (beyond them the capacity is nobody's).
        for unused in &mut frame.input_limits[count..self.dof.max(count)] {
            *unused = InputLimit::NONE;
        }
        frame.input_limit_count = count as u32;
    }

    /// At actuation: holds the commanded torques `tau` (already saturated) to the rate window
    /// around the last ones; returns whether some joint was held.
    pub fn commanded(&self, tau: &mut [f64; MAX_DOF], last: Option<&[f64; MAX_DOF]>) -> bool {
        if last.is_none() || !self.limits_rate() {
            return false;
        }
        let mut held = false;
        for (k, t) in tau.iter_mut().enumerate().take(self.dof) {
            let (lo, hi) = self.window(k, last);
            let c = t.clamp(lo, hi);
            // Held to rounding (a supervisor at the window's edge) is not held.
            held |= (c - *t).abs() > invar_model::rac::SATURATION_TOLERANCE * (1.0 + c.abs());
            *t = c;
        }
        held
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_window_narrows_the_torque_window_and_stays_within_it() {
        let l = ActuatorLimits::new(&[10.0, 10.0], Some(&[1000.0, f64::INFINITY]), 1e-3, 2);
        let mut last = [0.0; MAX_DOF];
        last[0] = 9.5;
        assert_eq!(l.window(0, None), (-10.0, 10.0));
        assert_eq!(l.window(0, Some(&last)), (8.5, 10.0));
        assert_eq!(l.window(1, Some(&last)), (-10.0, 10.0));
        let mut tau = [0.0; MAX_DOF];
        tau[0] = -3.0;
        tau[1] = 7.0;
        assert!(l.commanded(&mut tau, Some(&last)));
        assert_eq!((tau[0], tau[1]), (8.5, 7.0));
    }

    #[test]
    fn every_input_within_the_bounds_gives_torques_within_the_window() {
        // τ = G u + c for two joints and two inputs.
        let mut map = TorqueMap {
            g: [[0.0; MAX_INPUTS]; MAX_DOF],
            c: [0.0; MAX_DOF],
        };
        map.g[0][..2].copy_from_slice(&[2.0, 0.5]);
        map.g[1][..2].copy_from_slice(&[-0.3, 1.5]);
        map.c[..2].copy_from_slice(&[4.0, -1.0]);
        let l = ActuatorLimits::new(&[10.0, 5.0], Some(&[100.0, 100.0]), 0.01, 2);
        let mut last = [0.0; MAX_DOF];
        last[..2].copy_from_slice(&[9.8, -4.9]);
        let mut frame = Frame::new(2, 2, invar_abi::Supervised::Joints, 0.01);
        l.sensed(&map, Some(&last), 2, &mut frame);
        assert_eq!(frame.input_limit_count, 2);
        // Sample inputs; those within every bound give torques within the windows.
        let mut inside = 0;
        for i in -20..=20 {
            for j in -20..=20 {
                let u = [i as f64 * 0.5, j as f64 * 0.5];
                let within = frame.input_limits[..2].iter().all(|b| {
                    let v = b.g[0] * u[0] + b.g[1] * u[1];
                    b.lower <= v && v <= b.upper
                });
                if within {
                    inside += 1;
                    for k in 0..2 {
                        let tau = map.g[k][0] * u[0] + map.g[k][1] * u[1] + map.c[k];
                        let (lo, hi) = l.window(k, Some(&last));
                        assert!(
                            lo - 1e-12 <= tau && tau <= hi + 1e-12,
                            "joint {k}: {tau} outside [{lo}, {hi}]"
                        );
                    }
                }
            }
        }
        assert!(inside > 0);
    }
}
