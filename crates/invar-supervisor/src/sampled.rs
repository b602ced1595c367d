//! Sampled mode's one-step prediction: the bound on y⁽ʳ⁾ with the row model held over the tick,
//! and for curved double-integrator rows the exact prediction of Φ(x⁺(u)), its cheap upper
//! bound and its linearisation with a proven remainder.

#[cfg(doc)]
use crate::Mode;
use crate::phi::phi;
use crate::{Discretization, MAX_INPUTS, Row};

/// The prediction's sampling constants: its step T (one tick, or the horizon of N ticks with u
/// held), its inverse, and κ, the weight of u in the position step δ = T v + κ T² u (½ for
/// zero-order hold; for semi-implicit Euler (N + 1)/(2N): 1 for one tick, towards ½ over many).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sampling {
    dt: f64,
    inv_dt: f64,
    kappa: f64,
    discretization: Discretization,
}

impl Sampling {
    /// The constants of a prediction over `horizon` ≥ 1 ticks of `dt` (0 counts as 1).
    #[inline]
    pub(crate) fn new(dt: f64, discretization: Discretization, horizon: u32) -> Sampling {
        let n = horizon.max(1) as f64;
        let kappa = match discretization {
            Discretization::ZeroOrderHold => 0.5,
            Discretization::SemiImplicitEuler => (n + 1.0) / (2.0 * n),
        };
        let t = dt * n;
        Sampling {
            dt: t,
            inv_dt: 1.0 / t,
            kappa,
            discretization,
        }
    }

    /// The largest y⁽ʳ⁾ = e with Φ(x⁺(e)) ≤ 0; see [`sampled_bound`].
    #[inline(always)]
    pub(crate) fn bound(&self, row: &Row) -> f64 {
        let [y, y1, _] = row.y;
        let (dt, kappa) = (self.dt, self.kappa);
        match row.degree {
            1 => -y * self.inv_dt,
            2 => {
                let g = -row.gamma;
                // Below e0 = −ẏ/dt the next velocity is ≤ 0 and Φ(x⁺) = y⁺ (linear in e); at e0,
                // y⁺ = y + (1 − κ) dt ẏ.
                let y_at_e0 = y + (1.0 - kappa) * dt * y1;
                if y_at_e0 >= 0.0 {
                    -(y + dt * y1) * self.inv_dt * self.inv_dt / kappa
                } else {
                    // y⁺ + (ẏ⁺)²/(2g) = 0 with w = ẏ⁺ ≥ 0: w² + 2gκ dt w + 2g y⁺(e0) = 0, whose
                    // positive root is √(A² + B) − A with A = gκ dt, B = −2g y⁺(e0) > 0. (When
                    // B ≪ A² this cancels to an absolute error of ε·A in w, ≈ 1e-18 m/s at
                    // 2 kHz: ε·A·dt in position, far below any tolerance here; the division of
                    // the cancellation-free B/(A + √(A² + B)) costs more than it buys.)
                    let (a, b) = (g * kappa * dt, -2.0 * g * y_at_e0);
                    let w = (a * a + b).sqrt() - a;
                    (w - y1) * self.inv_dt
                }
            }
            _ => self.bound3(row),
        }
    }

    /// [`Sampling::bound`] for r = 3, by bisection.
    #[inline(never)]
    fn bound3(&self, row: &Row) -> f64 {
        let f = |e: f64| {
            let s = predict(row, e, self.dt, self.discretization);
            phi(3, &s, row.gamma)
        };
        let scale = row.gamma.abs().max(1.0);
        let (mut lo, mut hi) = (-scale, scale);
        let mut n = 0;
        while f(hi) <= 0.0 && n < 200 {
            hi *= 2.0;
            n += 1;
        }
        n = 0;
        while f(lo) > 0.0 && n < 200 {
            lo *= 2.0;
            n += 1;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) <= 0.0 { lo = mid } else { hi = mid }
        }
        lo
    }
}

/// What [`next_phi_bound`] needs of a curved double-integrator row that does not depend on u,
/// computed once per step: ‖∇²h‖_F, |v|, ẏ = ∇hᵀv, 1/(2g), and the u-free parts of the bound.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RowNorms {
    pub(crate) hessian: f64,
    velocity: f64,
    rate: f64,
    half_inv_brake: f64,
    /// y + dt ẏ + ½ dt² ‖H‖|v|².
    y_base: f64,
    /// dt ‖H‖|v|².
    rate_slack: f64,
}

impl RowNorms {
    /// The norms of a relative-degree-2 double-integrator row with a non-zero Hessian (m
    /// inputs); `None` for any other row (its held model is exact or it is not predicted).
    #[inline(always)]
    pub(crate) fn of_curved(row: &Row, m: usize, s: &Sampling) -> Option<RowNorms> {
        let di = row.double_integrator.as_ref()?;
        // Most rows are planes: the zero test is cheaper than the norm.
        if di.hessian[..m].iter().all(|r| r[..m].iter().all(|&e| e == 0.0)) {
            return None;
        }
        RowNorms::of_row(row, m, s)
    }

    /// The norms of any relative-degree-2 double-integrator row (‖H‖ = 0 for a plane).
    #[inline(always)]
    fn of_row(row: &Row, m: usize, s: &Sampling) -> Option<RowNorms> {
        let di = row.double_integrator.as_ref()?;
        if row.degree != 2 {
            return None;
        }
        let h = &di.hessian;
        let (mut h2, mut v2, mut rate) = (0.0, 0.0, 0.0);
        for i in 0..m {
            rate += row.a[i] * di.velocity[i];
            v2 += di.velocity[i] * di.velocity[i];
            h2 += h[i][..m].iter().map(|e| e * e).sum::<f64>();
        }
        let hessian = h2.sqrt();
        // |vᵀHv| ≤ ‖H‖|v|².
        let vhv_max = hessian * v2;
        Some(RowNorms {
            hessian,
            velocity: v2.sqrt(),
            rate,
            half_inv_brake: 0.5 / -row.gamma,
            y_base: row.y[0] + s.dt * rate + 0.5 * s.dt * s.dt * vhv_max,
            rate_slack: s.dt * vhv_max,
        })
    }
}

/// Φ(x⁺(u)) ≤ 0 of a double-integrator row linearised at an input u₀, as the halfspace
/// gᵀu ≤ c, with what bounds the linearisation's error away from u₀.
///
/// x⁺ comes from the exact step of the position, δ = dt v + κ dt² u (κ = ½ for zero-order hold,
/// 1 for semi-implicit Euler), with y⁺ = y + ∇hᵀδ + ½δᵀHδ and ẏ⁺ = (∇h + Hδ)ᵀ(v + dt u).
/// The normal g is not quite the gradient of Φ(x⁺(u)): its y⁺ part takes ∇h at the middle of
/// the step (see [`Mode::Sampled`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Linearisation {
    /// The halfspace normal g (first m entries used).
    pub normal: [f64; MAX_INPUTS],
    /// The halfspace offset c = gᵀu₀ − Φ(x⁺(u₀)).
    pub offset: f64,
    /// Φ(x⁺(u₀)).
    pub value: f64,
    /// ‖H‖_F.
    hessian: f64,
    /// |δ(u₀)|₁.
    step: f64,
    /// |∂ẏ⁺/∂u|₁.
    rate_gain: f64,
    /// ẏ⁺(u₀).
    rate: f64,
    /// −γ.
    brake: f64,
    kappa: f64,
    dt: f64,
}

impl Linearisation {
    /// An upper bound on |Φ(x⁺(u)) − Φ(x⁺(u₀)) − gᵀ(u − u₀)| over all u with |u − u₀|₂ ≤
    /// `distance`. With Δ = u − u₀ and ‖H‖ ≥ its spectral norm: y⁺ differs from its part of the
    /// model by ½κ dt² (Hδ₀)ᵀΔ + ½κ² dt⁴ ΔᵀHΔ and ẏ⁺ from its tangent by E = κ dt³ ΔᵀHΔ; the
    /// braking term p(ẏ⁺) = max(0, ẏ⁺)²/(2g) is convex with p'' ≤ 1/g, so it differs from its
    /// tangent by at most (rise/g)|E| + s²/(2g), s = |∂ẏ⁺/∂u||Δ| + |E| (and by the first part
    /// alone when ẏ⁺ stays ≤ 0).
    #[inline]
    pub fn remainder_bound(&self, distance: f64) -> f64 {
        let (n, k, dt, h, g) = (distance, self.kappa, self.dt, self.hessian, self.brake);
        let dt2 = dt * dt;
        let y_part = 0.5 * k * dt2 * h * n * (self.step + k * dt2 * n);
        let rate_error = k * dt2 * dt * h * n * n;
        let s = self.rate_gain * n + rate_error;
        let rise = self.rate.max(0.0);
        let curve = if self.rate + s > 0.0 { s * s / (2.0 * g) } else { 0.0 };
        y_part + rise / g * rate_error + curve
    }
}

/// [`Linearisation`] of a relative-degree-2 double-integrator row whose Hessian has Frobenius
/// norm `hessian`, at `u0` (its length is the input count).
#[inline(always)]
pub(crate) fn linearise(row: &Row, hessian: f64, u0: &[f64], s: &Sampling) -> Option<Linearisation> {
    let di = row.double_integrator.as_ref()?;
    let m = u0.len();
    let (dt, kappa) = (s.dt, s.kappa);
    let v = &di.velocity;
    let h = &di.hessian;
    let mut delta = [0.0; MAX_INPUTS];
    let mut v_next = [0.0; MAX_INPUTS];
    for i in 0..m {
        delta[i] = dt * v[i] + kappa * dt * dt * u0[i];
        v_next[i] = v[i] + dt * u0[i];
    }
    // Hδ and Hv⁺, once each.
    let mut h_delta = [0.0; MAX_INPUTS];
    let mut h_vnext = [0.0; MAX_INPUTS];
    for i in 0..m {
        let (mut hd, mut hv) = (0.0, 0.0);
        for j in 0..m {
            hd += h[i][j] * delta[j];
            hv += h[i][j] * v_next[j];
        }
        h_delta[i] = hd;
        h_vnext[i] = hv;
    }
    // y⁺ = y + ∇hᵀδ + ½δᵀHδ; ẏ⁺ = (∇h + Hδ)ᵀv⁺ with ∇h + Hδ the gradient at the next position
    // (to first order).
    let (mut y_next, mut yd_next) = (row.y[0], 0.0);
    for i in 0..m {
        y_next += (row.a[i] + 0.5 * h_delta[i]) * delta[i];
        yd_next += (row.a[i] + h_delta[i]) * v_next[i];
    }
    let g = -row.gamma;
    // Φ = y⁺ + max(0, ẏ⁺)²/(2g) and its gradient in u.
    let rise = yd_next.max(0.0);
    let f = y_next + rise * rise / (2.0 * g);
    let mut out = Linearisation {
        value: f,
        hessian,
        rate: yd_next,
        brake: g,
        kappa,
        dt,
        ..Linearisation::default()
    };
    for i in 0..m {
        // The normal of the halfspace: ∇h at the middle of the step, so that the corrective
        // input is normal to the chord the state travels (no work by it to second order).
        let mid = row.a[i] + 0.5 * h_delta[i];
        let dy = kappa * dt * dt * mid;
        let dyd = kappa * dt * dt * h_vnext[i] + dt * (row.a[i] + h_delta[i]);
        out.normal[i] = dy + rise / g * dyd;
        out.step += delta[i].abs();
        out.rate_gain += dyd.abs();
    }
    out.offset = (0..m).map(|i| out.normal[i] * u0[i]).sum::<f64>() - f;
    Some(out)
}

/// For a double-integrator row: Φ(x⁺(u)) ≤ 0 linearised at `u0` (the halfspace sampled mode
/// imposes), or `None` for rows it does not predict (no Hessian, or r ≠ 2: their held model is
/// exact or not a double integrator's).
pub fn linearise_next_phi(row: &Row, u0: &[f64], dt: f64, d: Discretization) -> Option<Linearisation> {
    let s = Sampling::new(dt, d, 1);
    let norms = RowNorms::of_curved(row, u0.len(), &s)?;
    linearise(row, norms.hessian, u0, &s)
}

/// For a double-integrator row: Φ(x⁺(u)) under the exact one-step prediction (the value the
/// sampled mode linearises), or `None` for rows it does not predict (no Hessian, or r ≠ 2).
pub fn next_phi(row: &Row, u: &[f64], dt: f64, d: Discretization) -> Option<f64> {
    linearise_next_phi(row, u, dt, d).map(|l| l.value)
}

/// An upper bound on [`next_phi`], cheap (no Hessian products): against the linear prediction
/// y + dt ∇hᵀv + κ dt² ∇hᵀu, ∇hᵀv + dt ∇hᵀu (δ = dt v + κ dt² u), the exact y⁺ and ẏ⁺ differ by
/// ½ dt² vᵀHv + κ dt³ vᵀHu + ½κ² dt⁴ uᵀHu and dt vᵀHv + (1 + κ) dt² vᵀHu + κ dt³ uᵀHu, bounded
/// through ‖H‖_F, |v| and |u|; and max(0, a)² ≤ (max(0, b) + |a − b|)².
pub fn next_phi_bound(row: &Row, u: &[f64], dt: f64, d: Discretization) -> Option<f64> {
    let s = Sampling::new(dt, d, 1);
    let m = u.len();
    // A linear h gets the same bound with ‖H‖ = 0 (its linear prediction is exact).
    let norms = RowNorms::of_row(row, m, &s)?;
    let u_norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
    Some(bound_with(row, &norms, u, u_norm, &s))
}

/// [`next_phi_bound`] with the row's u-independent parts computed already and |u| given.
#[inline(always)]
pub(crate) fn bound_with(row: &Row, norms: &RowNorms, u: &[f64], u_norm: f64, s: &Sampling) -> f64 {
    let (dt, kappa) = (s.dt, s.kappa);
    let au: f64 = row.a.iter().zip(u).map(|(a, u)| a * u).sum();
    let (vn, un, hn) = (norms.velocity, u_norm, norms.hessian);
    let (dt2, dt3) = (dt * dt, dt * dt * dt);
    let y_held = norms.y_base + kappa * dt2 * au;
    let yd_held = norms.rate + dt * au;
    let dy = hn * un * (kappa * dt3 * vn + 0.5 * kappa * kappa * dt2 * dt2 * un);
    let dyd = norms.rate_slack + hn * un * ((1.0 + kappa) * dt2 * vn + kappa * dt3 * un);
    let rise = yd_held.max(0.0);
    y_held + dy + (rise * rise + (2.0 * rise + dyd) * dyd) * norms.half_inv_brake
}

/// The state of a row one tick ahead with y⁽ʳ⁾ = e held.
pub fn predict(row: &Row, e: f64, dt: f64, d: Discretization) -> [f64; 3] {
    let [y, y1, y2] = row.y;
    match (row.degree, d) {
        (1, _) => [y + dt * e, 0.0, 0.0],
        (2, Discretization::ZeroOrderHold) => [y + dt * y1 + 0.5 * dt * dt * e, y1 + dt * e, 0.0],
        (2, Discretization::SemiImplicitEuler) => {
            let v = y1 + dt * e;
            [y + dt * v, v, 0.0]
        }
        (_, Discretization::ZeroOrderHold) => [
            y + dt * y1 + dt * dt / 2.0 * y2 + dt * dt * dt / 6.0 * e,
            y1 + dt * y2 + dt * dt / 2.0 * e,
            y2 + dt * e,
        ],
        (_, Discretization::SemiImplicitEuler) => {
            let a = y2 + dt * e;
            let v = y1 + dt * a;
            [y + dt * v, v, a]
        }
    }
}

/// The largest y⁽ʳ⁾ = e with Φ(x⁺(e)) ≤ 0 (Φ(x⁺) is non-decreasing in e): closed form for r = 1
/// and 2, bisection for r = 3.
pub fn sampled_bound(row: &Row, dt: f64, d: Discretization) -> f64 {
    Sampling::new(dt, d, 1).bound(row)
}
