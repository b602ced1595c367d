//! Sensor models: encoder quantization, joint velocity estimated from encoder readings (a
//! filtered difference, or an observer that uses the expected acceleration: `observer`), and a
//! force/torque sensor with bias and Gaussian noise.
//!
//! All are deterministic (the noise comes from a seeded generator), allocation-free, and
//! optional: a scene that configures none reads the plant's exact state.

mod observer;

pub use observer::VelocityObserver;

use invar_robot::MAX_DOF;
use nalgebra::Vector3;

/// An incremental encoder: positions are reported in whole counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Counts per joint revolution (ViSHaRD3: 2000 motor counts × gear 100 = 200 000).
    pub counts_per_rev: f64,
}

impl Encoder {
    /// The ViSHaRD3's encoders: 2000 counts per motor turn behind a 1:100 harmonic drive.
    pub const VISHARD3: Encoder = Encoder {
        counts_per_rev: 200_000.0,
    };

    /// Joint angle resolution (rad per count).
    pub fn resolution(&self) -> f64 {
        std::f64::consts::TAU / self.counts_per_rev
    }

    /// The angle the encoder reports for the true angle `q` (rounded to the nearest count).
    pub fn quantize(&self, q: f64) -> f64 {
        let r = self.resolution();
        (q / r).round() * r
    }
}

/// Joint velocity estimated from sampled (quantised) joint positions: the backward difference
/// dₖ = (qₖ − qₖ₋₁)/dt, optionally through a first-order low-pass
/// vₖ = vₖ₋₁ + α (dₖ − vₖ₋₁) with α = 1 − exp(−2π f_c dt) (the exact discretisation of a
/// first-order lag of cut-off f_c). The difference lags the true velocity by about dt/2, the
/// low-pass by a further 1/(2π f_c); one encoder count changes the difference by
/// resolution/dt (ViSHaRD3 at 2 kHz: 0.063 rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityEstimator {
    dt: f64,
    alpha: f64,
    n: usize,
    last: [f64; MAX_DOF],
    estimate: [f64; MAX_DOF],
}

impl VelocityEstimator {
    /// An estimator for `n ≤ MAX_DOF` joints at sample time `dt`, starting from the readings
    /// `q0` and the velocity `qd0` (the scene's initial state, known to the controller).
    /// `cutoff_hz = None` is the plain difference.
    pub fn new(dt: f64, cutoff_hz: Option<f64>, q0: &[f64], qd0: &[f64]) -> VelocityEstimator {
        let n = q0.len().min(MAX_DOF);
        let mut last = [0.0; MAX_DOF];
        let mut estimate = [0.0; MAX_DOF];
        last[..n].copy_from_slice(&q0[..n]);
        estimate[..n].copy_from_slice(&qd0[..n.min(qd0.len())]);
        let alpha = cutoff_hz.map_or(1.0, |f| 1.0 - (-std::f64::consts::TAU * f * dt).exp());
        VelocityEstimator {
            dt,
            alpha,
            n,
            last,
            estimate,
        }
    }

    /// The low-pass gain α (1 for the plain difference).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Takes the readings `q` of this sample and returns the velocity estimate.
    pub fn update(&mut self, q: &[f64]) -> &[f64] {
        for k in 0..self.n {
            let d = (q[k] - self.last[k]) / self.dt;
            self.estimate[k] += self.alpha * (d - self.estimate[k]);
        }
        self.last[..self.n].copy_from_slice(&q[..self.n]);
        &self.estimate[..self.n]
    }
}

/// The controller's joint-velocity estimate from encoder readings: a (filtered) difference or
/// the observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointVelocity {
    /// [`VelocityEstimator`].
    Difference(VelocityEstimator),
    /// [`VelocityObserver`].
    Observer(VelocityObserver),
}

impl JointVelocity {
    /// Takes the readings `q` of this sample and returns the velocity estimate.
    pub fn update(&mut self, q: &[f64]) -> &[f64] {
        match self {
            JointVelocity::Difference(e) => e.update(q),
            JointVelocity::Observer(o) => o.update(q),
        }
    }

    /// The observer, which wants the acceleration expected over each tick
    /// ([`VelocityObserver::expect`]); `None` for a difference.
    pub fn observer(&mut self) -> Option<&mut VelocityObserver> {
        match self {
            JointVelocity::Observer(o) => Some(o),
            JointVelocity::Difference(_) => None,
        }
    }
}

/// A 64-bit generator (SplitMix64 seeding xoshiro256++) with Gaussian samples: small,
/// deterministic across platforms, no allocation.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    s: [u64; 4],
    spare: Option<f64>,
}

impl NoiseSource {
    /// A generator from a seed; equal seeds give equal sequences.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        NoiseSource {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal sample (Box–Muller).
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// A force sensor between the tool and its handle, read once per tick: the force the handle
/// passes on is the operator's force minus the handle's inertial force (a handle of
/// `handle_mass` beyond the sensor, accelerating with the tool), seen through a first-order
/// low-pass of `cutoff_hz` (the sensor's bandwidth; none: unlimited), plus bias and
/// N(0, σ²) noise per axis.
#[derive(Debug, Clone)]
pub struct ForceSensor {
    /// Constant offset per axis (N).
    pub bias: Vector3<f64>,
    /// Standard deviation of the noise per axis (N).
    pub noise_std: f64,
    /// Mass between the sensor and the operator's hand (kg).
    pub handle_mass: f64,
    /// Bandwidth of the first-order low-pass (Hz); `None`: unlimited.
    pub cutoff_hz: Option<f64>,
    noise: NoiseSource,
    /// The low-pass's state (N).
    filtered: Option<Vector3<f64>>,
    /// The tool's true position at the last two readings (for its acceleration).
    positions: [Option<Vector3<f64>>; 2],
}

impl ForceSensor {
    /// A sensor with the given bias, noise level and seed (no handle mass, unlimited
    /// bandwidth: [`ForceSensor::with_dynamics`] adds them).
    pub fn new(bias: Vector3<f64>, noise_std: f64, seed: u64) -> Self {
        ForceSensor {
            bias,
            noise_std,
            handle_mass: 0.0,
            cutoff_hz: None,
            noise: NoiseSource::new(seed),
            filtered: None,
            positions: [None, None],
        }
    }

    /// The same sensor with a handle of `handle_mass` (kg) beyond it and a bandwidth of
    /// `cutoff_hz`.
    pub fn with_dynamics(mut self, handle_mass: f64, cutoff_hz: Option<f64>) -> Self {
        self.handle_mass = handle_mass;
        self.cutoff_hz = cutoff_hz;
        self
    }

    /// The reading for the operator's true force `f` on the handle, with the tool's true
    /// position `p` now, one reading every `dt` seconds. The handle's acceleration is the
    /// second difference of the last three positions (zero until there are three).
    pub fn read(&mut self, f: &Vector3<f64>, p: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        let accel = match self.positions {
            [Some(p1), Some(p2)] => (p - 2.0 * p1 + p2) / (dt * dt),
            _ => Vector3::zeros(),
        };
        self.positions = [Some(*p), self.positions[0]];
        let passed = f - self.handle_mass * accel;
        let seen = match (self.cutoff_hz, self.filtered) {
            (Some(fc), Some(y)) => {
                let alpha = dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * fc));
                y + alpha * (passed - y)
            }
            _ => passed,
        };
        self.filtered = Some(seen);
        self.measure(&seen)
    }

    /// Bias and noise on `f` (no dynamics).
    pub fn measure(&mut self, f: &Vector3<f64>) -> Vector3<f64> {
        let mut out = f + self.bias;
        if self.noise_std > 0.0 {
            for k in 0..3 {
                out[k] += self.noise_std * self.noise.gaussian();
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_force_sensor_lags_and_sees_the_handles_inertia() {
        // A constant 10 N through a 100 Hz sensor at 2 kHz: the first-order step response.
        let dt = 0.0005;
        let mut s = ForceSensor::new(Vector3::zeros(), 0.0, 1).with_dynamics(0.0, Some(100.0));
        let f = Vector3::new(10.0, 0.0, 0.0);
        let p = Vector3::zeros();
        let mut first = None;
        let zero = Vector3::zeros();
        for k in 0..200 {
            let r = s.read(if k == 0 { &zero } else { &f }, &p, dt);
            if k == 1 {
                first = Some(r.x);
            }
        }
        let alpha = dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * 100.0));
        assert!((first.unwrap() - 10.0 * alpha).abs() < 1e-12, "{first:?}");
        // 200 samples = 0.1 s = 63 time constants: settled.
        assert!((s.read(&f, &p, dt).x - 10.0).abs() < 1e-9);
        // A 0.2 kg handle accelerating at 3 m/s² along z (p = 1.5 t²): the sensor sees
        // f − m a from the third reading on.
        let mut s = ForceSensor::new(Vector3::zeros(), 0.0, 1).with_dynamics(0.2, None);
        let mut r = Vector3::zeros();
        for k in 0..5 {
            let t = k as f64 * dt;
            r = s.read(&f, &Vector3::new(0.0, 0.0, 1.5 * t * t), dt);
        }
        assert!((r.z + 0.2 * 3.0).abs() < 1e-9 && (r.x - 10.0).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn encoder_rounds_to_counts() {
        let e = Encoder::VISHARD3;
        let r = e.resolution();
        assert!((r - 3.14159e-5).abs() < 1e-9);
        for q in [0.0, 0.123456789, -2.5, 1e-6] {
            let m = e.quantize(q);
            assert!((m - q).abs() <= r / 2.0 + 1e-15);
            assert!(((m / r) - (m / r).round()).abs() < 1e-6);
        }
    }

    #[test]
    fn velocity_estimates_follow_a_ramp_with_their_lag() {
        // q = w t, read through the ViSHaRD3's encoders at 2 kHz.
        let (dt, w) = (0.0005, 0.3);
        let e = Encoder::VISHARD3;
        let mut diff = VelocityEstimator::new(dt, None, &[0.0], &[w]);
        let mut lp = VelocityEstimator::new(dt, Some(200.0), &[0.0], &[w]);
        let (mut worst_diff, mut worst_lp) = (0.0f64, 0.0f64);
        for k in 1..4000 {
            let q = e.quantize(w * k as f64 * dt);
            worst_diff = worst_diff.max((diff.update(&[q])[0] - w).abs());
            worst_lp = worst_lp.max((lp.update(&[q])[0] - w).abs());
        }
        // The difference errs by at most one count per sample; the low-pass by less.
        let count = e.resolution() / dt;
        assert!(worst_diff <= count * 1.000001, "difference off by {worst_diff}");
        assert!(worst_diff > 0.5 * count, "the quantisation must show: {worst_diff}");
        assert!(
            worst_lp < 0.7 * worst_diff,
            "low-pass {worst_lp} vs difference {worst_diff}"
        );
        // α of a 200 Hz lag at 2 kHz.
        assert!((lp.alpha() - (1.0 - (-std::f64::consts::TAU * 0.1f64).exp())).abs() < 1e-15);
    }

    #[test]
    fn force_noise_has_the_configured_statistics() {
        let mut s = ForceSensor::new(Vector3::new(0.5, -0.2, 0.0), 0.3, 7);
        let n = 200_000;
        let (mut sum, mut sq) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..n {
            let m = s.measure(&Vector3::new(1.0, 2.0, 3.0));
            sum += m;
            sq += m.component_mul(&m);
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean.component_mul(&mean);
        assert!((mean - Vector3::new(1.5, 1.8, 3.0)).amax() < 0.005, "mean {mean:?}");
        for k in 0..3 {
            assert!((var[k].sqrt() - 0.3).abs() < 0.003, "std {}", var[k].sqrt());
        }
        // Deterministic: the same seed gives the same readings.
        let (mut a, mut b) = (
            ForceSensor::new(Vector3::zeros(), 1.0, 3),
            ForceSensor::new(Vector3::zeros(), 1.0, 3),
        );
        for _ in 0..10 {
            assert_eq!(a.measure(&Vector3::zeros()), b.measure(&Vector3::zeros()));
        }
    }
}
