//! A joint-velocity observer that uses what the controller knows: per joint a steady-state
//! Kalman filter of (q, q̇) whose prediction carries the acceleration the controller expects
//! over the tick (the applied torques through its model), corrected by the encoder reading.
//!
//! Per tick, with a the expected acceleration and r the innovation:
//!
//! ```text
//! q⁻ = q̂ + dt v̂ + ½ dt² a,   v⁻ = v̂ + dt a,   r = q_read − q⁻,
//! q̂ = q⁻ + α r,              v̂ = v⁻ + (β/dt) r.
//! ```
//!
//! α and β are the steady-state gains of the discrete white-noise-acceleration model
//! (Kalata 1984) for the tracking index λ = σ_a dt² / σ_q: σ_q = resolution/√12 the encoder's
//! quantisation as noise, σ_a the acceleration the model does not know (its error, friction).
//! A plain difference of readings jumps by resolution/dt per count; here a count moves v̂ by
//! β·resolution/dt, with β ≪ 1 when the model is good.

use invar_robot::MAX_DOF;

/// The observer's state and gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityObserver {
    dt: f64,
    alpha: f64,
    beta: f64,
    n: usize,
    q: [f64; MAX_DOF],
    v: [f64; MAX_DOF],
    accel: [f64; MAX_DOF],
}

impl VelocityObserver {
    /// An observer for `n ≤ MAX_DOF` joints at sample time `dt`, for readings of `resolution`
    /// (rad per count) and a model whose acceleration is off by about `accel_error` (rad/s²,
    /// standard deviation), starting from the readings `q0` and the velocity `qd0` (the
    /// scene's initial state, known to the controller).
    pub fn new(dt: f64, resolution: f64, accel_error: f64, q0: &[f64], qd0: &[f64]) -> VelocityObserver {
        let n = q0.len().min(MAX_DOF);
        let sigma_q = resolution / 12f64.sqrt();
        let (alpha, beta) = gains(accel_error * dt * dt / sigma_q);
        let mut q = [0.0; MAX_DOF];
        let mut v = [0.0; MAX_DOF];
        q[..n].copy_from_slice(&q0[..n]);
        v[..n].copy_from_slice(&qd0[..n.min(qd0.len())]);
        VelocityObserver {
            dt,
            alpha,
            beta,
            n,
            q,
            v,
            accel: [0.0; MAX_DOF],
        }
    }

    /// The gains (α, β).
    pub fn gains(&self) -> (f64, f64) {
        (self.alpha, self.beta)
    }

    /// The acceleration the controller expects over the coming tick (its applied torques
    /// through its model); zero until told.
    pub fn expect(&mut self, accel: &[f64]) {
        let n = self.n.min(accel.len());
        self.accel[..n].copy_from_slice(&accel[..n]);
    }

    /// Takes the readings `q` of this sample and returns the velocity estimate.
    pub fn update(&mut self, q: &[f64]) -> &[f64] {
        let dt = self.dt;
        for k in 0..self.n {
            let a = self.accel[k];
            let q_pred = self.q[k] + dt * self.v[k] + 0.5 * dt * dt * a;
            let v_pred = self.v[k] + dt * a;
            let r = q[k] - q_pred;
            self.q[k] = q_pred + self.alpha * r;
            self.v[k] = v_pred + self.beta / dt * r;
        }
        &self.v[..self.n]
    }
}

/// Kalata's steady-state α-β gains for tracking index `lambda` > 0.
fn gains(lambda: f64) -> (f64, f64) {
    let l = lambda.max(1e-12);
    let root = (l * l + 8.0 * l).sqrt();
    let alpha = -(l * l + 8.0 * l - (l + 4.0) * root) / 8.0;
    let beta = (l * l + 4.0 * l - l * root) / 4.0;
    (alpha, beta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::{Encoder, VelocityEstimator};

    #[test]
    fn the_gains_are_kalatas_and_grow_with_the_tracking_index() {
        // λ → ∞: the filter trusts the readings (α → 1, β → 2); small λ: small gains.
        let (a, b) = gains(1e6);
        assert!((a - 1.0).abs() < 1e-3 && (b - 2.0).abs() < 1e-2, "{a} {b}");
        let (a1, b1) = gains(5.7e-3);
        let (a2, b2) = gains(5.7e-2);
        assert!(a1 < a2 && b1 < b2 && b1 < 0.01, "{a1} {b1} {a2} {b2}");
        // Kalata's relation between the steady-state gains: λ² = β² / (1 − α).
        for l in [1e-3, 0.1, 3.0] {
            let (a, b) = gains(l);
            assert!((l * l - b * b / (1.0 - a)).abs() < 1e-9 * (1.0 + l * l), "λ = {l}");
        }
    }

    /// A joint swinging q = A sin(ωt), read through a 12-bit encoder at 2 kHz, its
    /// acceleration known to the observer with a 10 % error: the largest velocity error
    /// after the first 0.5 s, for the observer and for the filtered difference.
    fn errors(accel_scale: f64) -> (f64, f64) {
        let (dt, amp, w) = (5e-4, 0.8, 3.0);
        let enc = Encoder { counts_per_rev: 4096.0 };
        let q0 = [enc.quantize(0.0)];
        let qd0 = [amp * w];
        let mut obs = VelocityObserver::new(dt, enc.resolution(), 10.0, &q0, &qd0);
        let mut filt = VelocityEstimator::new(dt, Some(200.0), &q0, &qd0);
        let (mut e_obs, mut e_filt) = (0.0f64, 0.0f64);
        for k in 0..20_000 {
            let t = k as f64 * dt;
            // Over the tick to come: the model's expectation, 10 % off.
            obs.expect(&[-amp * w * w * (w * (t + 0.5 * dt)).sin() * accel_scale]);
            let t1 = t + dt;
            let q = [enc.quantize(amp * (w * t1).sin())];
            let v_true = amp * w * (w * t1).cos();
            let (vo, vf) = (obs.update(&q)[0], filt.update(&q)[0]);
            if t1 > 0.5 {
                e_obs = e_obs.max((vo - v_true).abs());
                e_filt = e_filt.max((vf - v_true).abs());
            }
        }
        (e_obs, e_filt)
    }

    #[test]
    fn on_a_12_bit_encoder_the_observer_errs_far_less_than_the_filtered_difference() {
        let (obs, filt) = errors(0.9);
        eprintln!("velocity error: observer {obs:.3e} rad/s, filtered difference {filt:.3e} rad/s");
        // Measured 6.6e-2 against 1.41 rad/s (a count is 3.1 rad/s in one tick's difference).
        assert!(obs <= 0.2, "observer error {obs} rad/s");
        assert!(filt >= 10.0 * obs, "filtered {filt} against observer {obs}");
    }
}
