//! A faulted constraint set's last valid rows, carried along the supervised state.
//!
//! A set that fails leaves its rows of the tick before. Frozen, they describe that tick's
//! state and protect nothing once the arm moves on. Carried, each row follows its own local
//! model of h: the supervised system is a double integrator (u = ẍ of the supervised position
//! x), so a row of relative degree 2 has a = ∇h(x) and, if it declares one, H = ∇²h(x). From
//! the state (x₀, v₀) its values were valid at to the tick's (x, v), with d = x − x₀:
//!
//! - degree 2: y = y₀ + aᵀd + ½ dᵀHd, a ← a + Hd, ẏ = aᵀv, b = vᵀHv (b held without H);
//!   exact for a quadratic h (a plane, a sphere's square distance), and re-centring each tick
//!   on the carried values gives the same rows as one step from the fault;
//! - degree 1: ẏ = b + aᵀu, so y = y₀ + b·dt + aᵀ(v − v₀) (exact for h linear in v);
//! - degree 3: held as they are (no shipped set writes them for a double integrator).
//!
//! A row whose h depends on time (a moving obstacle) is carried as if it did not.

use invar_abi::{AbiRow, MAX_INPUTS};

/// The supervised state at which a set of rows holds: position and velocity.
pub(crate) type State = [[f64; MAX_INPUTS]; 2];

/// Carries `rows`, valid at `from`, to the state `to` one tick of `dt` later (`inputs` entries).
pub(crate) fn carry_rows(rows: &mut [AbiRow], from: &State, to: &State, dt: f64, inputs: usize) {
    let m = inputs.min(MAX_INPUTS);
    let mut d = [0.0; MAX_INPUTS];
    let mut dv = [0.0; MAX_INPUTS];
    for i in 0..m {
        d[i] = to[0][i] - from[0][i];
        dv[i] = to[1][i] - from[1][i];
    }
    let v = &to[1];
    for r in rows {
        match r.degree {
            1 => r.y[0] += r.b * dt + dot(&r.a, &dv, m),
            2 => carry_position_row(r, &d, v, m),
            _ => {}
        }
    }
}

/// [`carry_rows`] for one row of relative degree 2.
fn carry_position_row(r: &mut AbiRow, d: &[f64; MAX_INPUTS], v: &[f64; MAX_INPUTS], m: usize) {
    if r.has_hessian == 1 {
        let mut hd = [0.0; MAX_INPUTS];
        for (i, out) in hd.iter_mut().enumerate().take(m) {
            *out = dot(&r.hessian[i], d, m);
        }
        r.y[0] += dot(&r.a, d, m) + 0.5 * dot(&hd, d, m);
        for i in 0..m {
            r.a[i] += hd[i];
        }
        let mut hv = [0.0; MAX_INPUTS];
        for (i, out) in hv.iter_mut().enumerate().take(m) {
            *out = dot(&r.hessian[i], v, m);
        }
        r.b = dot(&hv, v, m);
    } else {
        r.y[0] += dot(&r.a, d, m);
    }
    r.y[1] = dot(&r.a, v, m);
}

#[inline]
fn dot(a: &[f64; MAX_INPUTS], b: &[f64; MAX_INPUTS], m: usize) -> f64 {
    a[..m].iter().zip(&b[..m]).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row h(x) = |x − c|² − ρ² at (x, v), computed directly: y, ẏ, ∇h, H and b = vᵀHv.
    fn ball_row(x: &[f64; MAX_INPUTS], v: &[f64; MAX_INPUTS], c: [f64; 3], rho: f64) -> AbiRow {
        let mut r = AbiRow {
            degree: 2,
            has_hessian: 1,
            gamma: -10.0,
            ..AbiRow::EMPTY
        };
        let mut yd = 0.0;
        r.y[0] = -rho * rho;
        for i in 0..3 {
            let e = x[i] - c[i];
            r.y[0] += e * e;
            r.a[i] = 2.0 * e;
            r.hessian[i][i] = 2.0;
            yd += r.a[i] * v[i];
        }
        r.y[1] = yd;
        r.b = 2.0 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        r
    }

    #[test]
    fn a_quadratic_row_carried_over_many_ticks_equals_the_row_computed_at_the_new_state() {
        let c = [0.3, -0.1, 0.5];
        let mut x = [0.0; MAX_INPUTS];
        let mut v = [0.0; MAX_INPUTS];
        x[..3].copy_from_slice(&[0.1, 0.2, 0.3]);
        v[..3].copy_from_slice(&[0.4, -0.2, 0.1]);
        let mut rows = [ball_row(&x, &v, c, 0.2)];
        let dt = 5e-4;
        for k in 0..400 {
            let from = [x, v];
            // An arbitrary, varying acceleration: the carry does not depend on how x moved.
            let u = [3.0 * (k as f64 * 0.01).sin(), -2.0, 1.0];
            for i in 0..3 {
                x[i] += dt * v[i] + 0.5 * dt * dt * u[i];
                v[i] += dt * u[i];
            }
            carry_rows(&mut rows, &from, &[x, v], dt, 3);
        }
        let direct = ball_row(&x, &v, c, 0.2);
        let r = &rows[0];
        assert!((r.y[0] - direct.y[0]).abs() < 1e-12, "{} vs {}", r.y[0], direct.y[0]);
        assert!((r.y[1] - direct.y[1]).abs() < 1e-12);
        assert!((r.b - direct.b).abs() < 1e-12);
        for i in 0..3 {
            assert!((r.a[i] - direct.a[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_velocity_row_follows_the_velocity_and_a_degree_three_row_is_held() {
        let mut vel = AbiRow {
            degree: 1,
            y: [0.5 - 1.0, 0.0, 0.0],
            ..AbiRow::EMPTY
        };
        vel.a[1] = 1.0;
        let mut third = AbiRow {
            degree: 3,
            y: [-0.1, 0.2, 0.3],
            ..AbiRow::EMPTY
        };
        third.a[0] = 1.0;
        let from = [[0.0; MAX_INPUTS]; 2];
        let mut to = from;
        to[1][1] = 0.25;
        to[0][0] = 1.0;
        let mut rows = [vel, third];
        carry_rows(&mut rows, &from, &to, 1e-3, 2);
        // y = v₁ − 1 at the new velocity 0.75.
        assert!((rows[0].y[0] - (0.75 - 1.0)).abs() < 1e-15, "{}", rows[0].y[0]);
        assert_eq!(rows[1].y, [-0.1, 0.2, 0.3]);
    }
}
