//! The least-distance problem of invariance control (paper eq. 13):
//!
//! min ‖u − u₀‖²  subject to  aᵢᵀu ≤ cᵢ,  i = 1…k
//!
//! solved exactly by the dual active-set method of Goldfarb and Idnani: start from the
//! unconstrained minimiser u₀ (or a warm-start working set), repeatedly add the most violated
//! constraint and move u in the null space of the working set, dropping working rows whose
//! multiplier would turn negative. The working set stays linearly independent (at most m rows),
//! so rank-deficient and duplicate rows are handled; a row dependent on the working set that
//! cannot be met by dropping rows proves infeasibility. Infeasible problems get the elastic
//! least-violation solution from [`elastic`](self::least_violation).
//!
//! Everything is fixed-capacity: no allocation.

use crate::MAX_INPUTS;

/// Capacity of the QP in rows: constraint rows, two bounds per input and two halfspaces per
/// [`crate::InputLimit`].
pub const QP_ROWS: usize = crate::MAX_ROWS + 2 * MAX_INPUTS + 2 * crate::MAX_LIMITS;
// Row sets are `u128` bit sets.
const _: () = assert!(QP_ROWS <= 128);

/// A problem instance: k halfspaces aᵢᵀu ≤ cᵢ in m dimensions.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Dimension m of u.
    pub m: usize,
    /// Number of rows k.
    pub k: usize,
    /// Row normals aᵢ (first m entries used).
    pub a: [[f64; MAX_INPUTS]; QP_ROWS],
    /// Bounds cᵢ.
    pub c: [f64; QP_ROWS],
    /// Rows that take precedence in [`least_violation`] (bit i = row i), e.g. what the
    /// actuators can deliver: their violations cost [`HARD_WEIGHT`] times more than others'.
    pub hard: u128,
}

impl Default for Problem {
    fn default() -> Self {
        Problem {
            m: 0,
            k: 0,
            a: [[0.0; MAX_INPUTS]; QP_ROWS],
            c: [0.0; QP_ROWS],
            hard: 0,
        }
    }
}

impl Problem {
    /// Empties the problem and sets its dimension.
    pub fn clear(&mut self, m: usize) {
        self.m = m;
        self.k = 0;
        self.hard = 0;
    }

    /// Appends the row aᵀu ≤ c; returns false (and does nothing) when full.
    pub fn push(&mut self, a: &[f64], c: f64) -> bool {
        if self.k == QP_ROWS {
            return false;
        }
        self.a[self.k] = prefix(a, self.m);
        self.c[self.k] = c;
        self.k += 1;
        true
    }

    /// aᵢᵀu − cᵢ: positive when row i is violated.
    pub fn residual(&self, i: usize, u: &[f64]) -> f64 {
        dot(&self.a[i][..self.m], &u[..self.m]) - self.c[i]
    }
}

/// The solution and what the solver learned.
#[derive(Debug, Clone, Copy)]
pub struct Solution {
    /// The minimiser (first m entries).
    pub u: [f64; MAX_INPUTS],
    /// Multiplier of each of the problem's k rows (0 for rows not in the final working set);
    /// entries from k on are left as they were.
    pub lambda: [f64; QP_ROWS],
    /// Rows in the final working set, as a bit set over row indices (`u128`).
    pub active: u128,
    /// Whether every row is met (to the solver tolerance); false = least-violation solution.
    pub feasible: bool,
    /// Add/drop iterations used.
    pub iterations: u32,
    /// Scratch: the working set's factorisation, kept so that no solve zeroes a new one.
    basis: Basis,
}

impl Default for Solution {
    fn default() -> Self {
        Solution {
            u: [0.0; MAX_INPUTS],
            lambda: [0.0; QP_ROWS],
            active: 0,
            feasible: true,
            iterations: 0,
            basis: Basis::empty(),
        }
    }
}

/// The first `m` entries of `src` (it has at least that many), zero-padded to the capacity:
/// a zeroed array and an unrolled copy of the prefix ([`crate::prefix::copy_prefix`]), which
/// compiles to a few moves where a copy of `m` entries would be a call to `memcpy`.
pub(crate) fn prefix(src: &[f64], m: usize) -> [f64; MAX_INPUTS] {
    let mut out = [0.0; MAX_INPUTS];
    crate::prefix::copy_prefix(&mut out, src, m);
    out
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Orthonormal basis Q of the working rows and R with A_Wᵀ = Q R (modified Gram–Schmidt,
/// re-orthogonalised when the DGKS test asks), rebuilt whenever the working set changes: at most
/// m ≤ 8 rows. Entries of Q beyond the problem's m are never read, so a kept basis needs no
/// clearing between problems.
#[derive(Debug, Clone, Copy)]
struct Basis {
    q: [[f64; MAX_INPUTS]; MAX_INPUTS],
    r: [[f64; MAX_INPUTS]; MAX_INPUTS],
    /// 1/R_kk: the substitutions multiply instead of dividing.
    inv_diag: [f64; MAX_INPUTS],
    rows: [usize; MAX_INPUTS],
    n: usize,
}

/// Relative size below which a projected normal counts as zero (the row is dependent).
const DEPENDENT: f64 = 1e-10;

impl Basis {
    fn empty() -> Basis {
        Basis {
            q: [[0.0; MAX_INPUTS]; MAX_INPUTS],
            r: [[0.0; MAX_INPUTS]; MAX_INPUTS],
            inv_diag: [0.0; MAX_INPUTS],
            rows: [0; MAX_INPUTS],
            n: 0,
        }
    }

    /// Component of `a` orthogonal to the basis, and the coefficients Qᵀa. A second
    /// Gram–Schmidt pass runs when the first removed more than half of |a|² (the DGKS
    /// criterion: then rounding may have left z less than orthogonal; "twice is enough").
    #[inline(always)]
    fn project(&self, m: usize, a: &[f64]) -> ([f64; MAX_INPUTS], [f64; MAX_INPUTS]) {
        let mut z = prefix(a, m);
        let mut coef = [0.0; MAX_INPUTS];
        if self.n == 0 {
            return (z, coef);
        }
        let norm2_a = dot(&z[..m], &z[..m]);
        for pass in 0..2 {
            if pass == 1 && dot(&z[..m], &z[..m]) >= 0.5 * norm2_a {
                break;
            }
            for i in 0..self.n {
                let d = dot(&self.q[i][..m], &z[..m]);
                coef[i] += d;
                for j in 0..m {
                    z[j] -= d * self.q[i][j];
                }
            }
        }
        (z, coef)
    }

    /// Appends row `row` with normal `a`; false if it is (numerically) dependent.
    #[inline(always)]
    fn push(&mut self, m: usize, row: usize, a: &[f64]) -> bool {
        if self.n == m {
            return false;
        }
        let norm2_a = dot(&a[..m], &a[..m]);
        let (z, coef) = self.project(m, a);
        let norm2_z = dot(&z[..m], &z[..m]);
        if norm2_a == 0.0 || norm2_z <= DEPENDENT * DEPENDENT * norm2_a {
            return false;
        }
        let nz = norm2_z.sqrt();
        let inv = 1.0 / nz;
        let k = self.n;
        for j in 0..m {
            self.q[k][j] = z[j] * inv;
        }
        for i in 0..k {
            self.r[i][k] = coef[i];
        }
        self.r[k][k] = nz;
        self.inv_diag[k] = inv;
        // Below the diagonal within the dimension (nothing reads R there; kept clean for
        // inspection), not over the capacity.
        for i in k + 1..m {
            self.r[i][k] = 0.0;
        }
        self.rows[k] = row;
        self.n += 1;
        true
    }

    /// Solves R x = c (back substitution) for the first n entries.
    fn solve_r(&self, c: &[f64; MAX_INPUTS]) -> [f64; MAX_INPUTS] {
        let mut x = [0.0; MAX_INPUTS];
        for i in (0..self.n).rev() {
            let mut s = c[i];
            for j in i + 1..self.n {
                s -= self.r[i][j] * x[j];
            }
            x[i] = s * self.inv_diag[i];
        }
        x
    }

    /// Solves Rᵀ x = c (forward substitution).
    fn solve_rt(&self, c: &[f64; MAX_INPUTS]) -> [f64; MAX_INPUTS] {
        let mut x = [0.0; MAX_INPUTS];
        for i in 0..self.n {
            let mut s = c[i];
            for j in 0..i {
                s -= self.r[j][i] * x[j];
            }
            x[i] = s * self.inv_diag[i];
        }
        x
    }

    #[inline(always)]
    fn rebuild(&mut self, p: &Problem, m: usize, rows: &[usize]) {
        self.n = 0;
        for &i in rows {
            let pushed = self.push(m, i, &p.a[i]);
            debug_assert!(pushed, "working rows stay independent");
        }
    }
}

/// Relative violation tolerance: a row counts as met when aᵀu − c ≤ TOL·(1 + |c| + ‖a‖‖u‖).
const TOL: f64 = 1e-12;

#[inline(always)]
fn violation_scale(p: &Problem, m: usize, i: usize, u: &[f64]) -> f64 {
    let na = dot(&p.a[i][..m], &p.a[i][..m]).sqrt();
    let nu = dot(&u[..m], &u[..m]).sqrt();
    1.0 + p.c[i].abs() + na * nu
}

/// Solves the least-distance problem `p` from `u0`, warm-started from the rows in `warm`
/// (a bit set, typically the previous tick's `active`). Writes the result into `out`.
///
/// A problem whose dimension exceeds [`MAX_INPUTS`] has no solution here: `out` is `u0`'s
/// prefix, flagged infeasible.
pub fn solve(p: &Problem, u0: &[f64], warm: u128, out: &mut Solution) {
    // One instance per dimension, so that every loop over the inputs has a constant length.
    match p.m {
        0 => solve_in::<0>(p, u0, warm, out),
        1 => solve_in::<1>(p, u0, warm, out),
        2 => solve_in::<2>(p, u0, warm, out),
        3 => solve_in::<3>(p, u0, warm, out),
        4 => solve_in::<4>(p, u0, warm, out),
        5 => solve_in::<5>(p, u0, warm, out),
        6 => solve_in::<6>(p, u0, warm, out),
        7 => solve_in::<7>(p, u0, warm, out),
        8 => solve_in::<8>(p, u0, warm, out),
        9 => solve_in::<9>(p, u0, warm, out),
        10 => solve_in::<10>(p, u0, warm, out),
        11 => solve_in::<11>(p, u0, warm, out),
        12 => solve_in::<12>(p, u0, warm, out),
        13 => solve_in::<13>(p, u0, warm, out),
        14 => solve_in::<14>(p, u0, warm, out),
        15 => solve_in::<15>(p, u0, warm, out),
        16 => solve_in::<16>(p, u0, warm, out),
        _ => {
            out.u = prefix(u0, MAX_INPUTS);
            out.lambda[..p.k.min(QP_ROWS)].fill(0.0);
            out.active = 0;
            out.feasible = false;
            out.iterations = 0;
        }
    }
}

/// [`solve`] in dimension `M` (= `p.m`).
fn solve_in<const M: usize>(p: &Problem, u0: &[f64], warm: u128, out: &mut Solution) {
    let m = M;
    // Only the first k multipliers are touched: no clearing of the whole capacity per solve.
    out.u = prefix(u0, m);
    out.lambda[..p.k].fill(0.0);
    out.active = 0;
    out.feasible = true;
    out.iterations = 0;
    let basis = &mut out.basis;
    basis.n = 0;
    let lambda = &mut out.lambda;

    // Warm start: the equality-constrained solution on the previous working rows, dropping rows
    // until every multiplier is non-negative (a dual-feasible start for the method).
    if warm != 0 {
        let mut rows = [0usize; MAX_INPUTS];
        let mut n = 0;
        for i in 0..p.k {
            if warm & (1u128 << i) != 0 && n < m && basis.push(m, i, &p.a[i]) {
                rows[n] = i;
                n += 1;
            }
        }
        loop {
            if basis.n == 0 {
                break;
            }
            // (A_W A_Wᵀ) λ = A_W u0 − c_W with A_W A_Wᵀ = RᵀR.
            let mut rhs = [0.0; MAX_INPUTS];
            for (j, &i) in basis.rows[..basis.n].iter().enumerate() {
                rhs[j] = dot(&p.a[i][..m], &u0[..m]) - p.c[i];
            }
            let lw = basis.solve_r(&basis.solve_rt(&rhs));
            let (worst, value) = (0..basis.n)
                .map(|j| (j, lw[j]))
                .fold((0, 0.0), |acc, x| if x.1 < acc.1 { x } else { acc });
            if value < 0.0 {
                let keep: [usize; MAX_INPUTS] = {
                    let mut k = [0; MAX_INPUTS];
                    let mut c = 0;
                    for j in 0..basis.n {
                        if j != worst {
                            k[c] = basis.rows[j];
                            c += 1;
                        }
                    }
                    k
                };
                let count = basis.n - 1;
                basis.rebuild(p, m, &keep[..count]);
                continue;
            }
            for (j, &i) in basis.rows[..basis.n].iter().enumerate() {
                lambda[i] = lw[j];
                for d in 0..m {
                    out.u[d] -= lw[j] * p.a[i][d];
                }
            }
            break;
        }
    }

    let max_iterations = 4 * (p.k + m) as u32 + 16;
    'outer: loop {
        // Most violated row, by violation relative to the row's norm.
        let mut best = None;
        let mut best_v = 0.0;
        for i in 0..p.k {
            let s = dot(&p.a[i][..m], &out.u[..m]) - p.c[i];
            // Met rows (the common case) need neither the tolerance nor the membership test.
            if s <= 0.0 || basis.rows[..basis.n].contains(&i) || s <= TOL * violation_scale(p, m, i, &out.u) {
                continue;
            }
            // Squared violation relative to the norm: the same order, no square root.
            let na2 = dot(&p.a[i][..m], &p.a[i][..m]);
            let v = if na2 > 0.0 { s * s / na2 } else { f64::INFINITY };
            if v > best_v {
                best_v = v;
                best = Some(i);
            }
        }
        let Some(ip) = best else { break };
        // Add row ip, moving u along −z (z: the row's normal projected off the working set).
        loop {
            out.iterations += 1;
            if out.iterations > max_iterations {
                // Cycling through degenerate steps: give the current point, flagged.
                out.feasible = false;
                break 'outer;
            }
            let ap = &p.a[ip];
            let (z, coef) = basis.project(m, ap);
            let r = basis.solve_r(&coef);
            let zz = dot(&z[..m], &ap[..m]);
            let na2 = dot(&ap[..m], &ap[..m]);
            let s = dot(&p.a[ip][..m], &out.u[..m]) - p.c[ip];
            let t_full = if na2 > 0.0 && zz > DEPENDENT * DEPENDENT * na2 {
                s / zz
            } else {
                f64::INFINITY
            };
            let mut t_part = f64::INFINITY;
            let mut block = usize::MAX;
            for j in 0..basis.n {
                if r[j] > 0.0 {
                    let t = lambda[basis.rows[j]] / r[j];
                    if t < t_part {
                        t_part = t;
                        block = j;
                    }
                }
            }
            if !t_full.is_finite() && !t_part.is_finite() {
                out.feasible = false;
                break 'outer;
            }
            let t = t_full.min(t_part);
            for d in 0..m {
                out.u[d] -= t * z[d];
            }
            for j in 0..basis.n {
                lambda[basis.rows[j]] -= t * r[j];
            }
            lambda[ip] += t;
            if t_full <= t_part {
                let pushed = basis.push(m, ip, ap);
                if !pushed {
                    // Numerically dependent after all: the row is met to rounding.
                    lambda[ip] = 0.0;
                }
                break;
            }
            // Drop the blocking row and try again with the same row.
            let dropped = basis.rows[block];
            lambda[dropped] = 0.0;
            let mut keep = [0usize; MAX_INPUTS];
            let mut c = 0;
            for j in 0..basis.n {
                if j != block {
                    keep[c] = basis.rows[j];
                    c += 1;
                }
            }
            basis.rebuild(p, m, &keep[..c]);
        }
    }
    if out.feasible {
        // Rows outside the working set have λ = 0 already (never added, or zeroed on a drop).
        for &i in &basis.rows[..basis.n] {
            out.active |= 1u128 << i;
            out.lambda[i] = out.lambda[i].max(0.0);
        }
    } else {
        least_violation(p, u0, out);
    }
}

/// Elastic weight ρ of [`least_violation`]: violations cost ρ times more than distance.
pub const ELASTIC_WEIGHT: f64 = 1e6;

/// How much more a [`Problem::hard`] row's violation costs in [`least_violation`] than another
/// row's (its regularisation 1/(ρ·this) stays above rounding for normalised rows).
pub const HARD_WEIGHT: f64 = 1e6;

/// Rows whose gain ‖a‖ is below this are taken not to depend on u by [`least_violation`] and
/// [`closed_form`] (no physical row is that weak; dividing by it overflows).
pub const NEGLIGIBLE_GAIN: f64 = 1e-100;

/// ‖a‖ without underflow or overflow of the squares.
fn norm(a: &[f64]) -> f64 {
    let big = a.iter().fold(0.0f64, |acc, x| acc.max(x.abs()));
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * a.iter().map(|x| (x / big) * (x / big)).sum::<f64>().sqrt()
}

/// For an infeasible problem: the minimiser of ½‖u − u₀‖² + ½ρ Σ max(0, (aᵢᵀu − cᵢ)/‖aᵢ‖)², i.e.
/// the least squared violation (each row's as a distance to its halfspace, a [`Problem::hard`]
/// row's weighted [`HARD_WEIGHT`] times more) with ties broken by distance to u₀. Solved exactly through its dual,
/// min_{λ ≥ 0} ½λᵀ(AAᵀ + I/ρ)λ − λᵀ(Au₀ − c), by a primal active-set method on the (strictly
/// convex) dual; u = u₀ − Aᵀλ. Sets `feasible = false` and the multipliers.
pub fn least_violation(p: &Problem, u0: &[f64], out: &mut Solution) {
    let (m, k) = (p.m, p.k);
    // Every row normalised to ‖aᵢ‖ = 1 (violations measured as distances to the halfspaces):
    // with raw rows, AAᵀ of gains near 1e8 is 1e16 and more, where the regularisation 1/ρ is
    // below rounding and the dual's Cholesky factor breaks down into NaN. A row with a = 0 does
    // not depend on u and drops out.
    let norm_of = |a: &[f64]| {
        let n = norm(a);
        if n < NEGLIGIBLE_GAIN { 0.0 } else { n }
    };
    let mut norm = [0.0; QP_ROWS];
    let mut a = [[0.0; MAX_INPUTS]; QP_ROWS];
    for i in 0..k {
        norm[i] = norm_of(&p.a[i][..m]);
        if norm[i] > 0.0 {
            for d in 0..m {
                a[i][d] = p.a[i][d] / norm[i];
            }
        }
    }
    let mut h = [[0.0; QP_ROWS]; QP_ROWS];
    let mut g = [0.0; QP_ROWS];
    for i in 0..k {
        if norm[i] == 0.0 {
            h[i][i] = 1.0;
            g[i] = -1.0;
            continue;
        }
        for j in 0..=i {
            let v = dot(&a[i][..m], &a[j][..m]);
            h[i][j] = v;
            h[j][i] = v;
        }
        let weight = if p.hard & (1u128 << i) != 0 {
            ELASTIC_WEIGHT * HARD_WEIGHT
        } else {
            ELASTIC_WEIGHT
        };
        h[i][i] += 1.0 / weight;
        g[i] = dot(&a[i][..m], &u0[..m]) - p.c[i] / norm[i];
    }
    let mut free = [false; QP_ROWS];
    let mut lambda = [0.0; QP_ROWS];
    let mut iterations = 0;
    loop {
        iterations += 1;
        if iterations > 8 * k + 16 {
            break;
        }
        // Solve H_FF x_F = g_F for the free set.
        let idx: ([usize; QP_ROWS], usize) = {
            let mut v = [0; QP_ROWS];
            let mut n = 0;
            for i in 0..k {
                if free[i] {
                    v[n] = i;
                    n += 1;
                }
            }
            (v, n)
        };
        let (ids, nf) = idx;
        let x: [f64; QP_ROWS] = cholesky_solve(|i, j| h[ids[i]][ids[j]], |i| g[ids[i]], nf);
        // Infeasible free values: step from λ towards x until the first hits zero.
        let mut alpha: f64 = 1.0;
        let mut hit = usize::MAX;
        for (j, &i) in ids[..nf].iter().enumerate() {
            if x[j] < 0.0 {
                let a = lambda[i] / (lambda[i] - x[j]);
                if a < alpha {
                    alpha = a;
                    hit = i;
                }
            }
        }
        for (j, &i) in ids[..nf].iter().enumerate() {
            lambda[i] += alpha * (x[j] - lambda[i]);
        }
        if hit != usize::MAX {
            lambda[hit] = 0.0;
            free[hit] = false;
            continue;
        }
        // Optimal for this free set: check the bound multipliers ∂/∂λᵢ = (Hλ − g)ᵢ ≥ 0.
        let mut worst = usize::MAX;
        let mut worst_g = -1e-14;
        for i in 0..k {
            if free[i] {
                continue;
            }
            let gi: f64 = (0..k).map(|j| h[i][j] * lambda[j]).sum::<f64>() - g[i];
            if gi < worst_g {
                worst_g = gi;
                worst = i;
            }
        }
        if worst == usize::MAX {
            break;
        }
        free[worst] = true;
    }
    out.u = prefix(u0, m);
    out.active = 0;
    out.lambda = [0.0; QP_ROWS];
    for i in 0..k {
        if lambda[i] > 0.0 && norm[i] > 0.0 {
            out.active |= 1u128 << i;
            // The multiplier of the row as given: u = u₀ − Σ (λ̂ᵢ/‖aᵢ‖) aᵢ.
            out.lambda[i] = lambda[i] / norm[i];
            for d in 0..m {
                out.u[d] -= lambda[i] * a[i][d];
            }
        }
    }
    out.feasible = false;
}

/// Solves the symmetric positive definite n × n system H x = g (Cholesky), n ≤ N, with H and g
/// given by accessors so callers need not copy into an N × N buffer first.
fn cholesky_solve<const N: usize>(h: impl Fn(usize, usize) -> f64, g: impl Fn(usize) -> f64, n: usize) -> [f64; N] {
    let mut l = [[0.0; N]; N];
    for i in 0..n {
        for j in 0..=i {
            let mut s = h(i, j);
            for t in 0..j {
                s -= l[i][t] * l[j][t];
            }
            if i == j {
                l[i][i] = s.max(1e-300).sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; N];
    for i in 0..n {
        let mut s = g(i);
        for t in 0..i {
            s -= l[i][t] * y[t];
        }
        y[i] = s / l[i][i];
    }
    let mut x = [0.0; N];
    for i in (0..n).rev() {
        let mut s = y[i];
        for t in i + 1..n {
            s -= l[t][i] * x[t];
        }
        x[i] = s / l[i][i];
    }
    x
}

/// The paper's closed form (14) on the rows in `rows`: u = u₀ + Aᵀ(AAᵀ)⁻¹(c − Au₀), treating
/// every listed row as an equality. Exact for (13) only when `rows` is the optimal active set.
/// Rank-deficient AAᵀ is regularised (1e-12 of its largest diagonal) rather than refused.
pub fn closed_form(p: &Problem, rows: &[usize], u0: &[f64], u: &mut [f64]) {
    let m = p.m;
    u[..m].copy_from_slice(&u0[..m]);
    // Rows that do not (measurably) depend on u cannot be met by any u: left out.
    let mut kept = [0usize; QP_ROWS];
    let mut n = 0;
    for &i in rows {
        if norm(&p.a[i][..m]) >= NEGLIGIBLE_GAIN {
            kept[n] = i;
            n += 1;
        }
    }
    let rows = &kept[..n];
    if n == 0 {
        return;
    }
    // Regularised relative to the rows' own scale, so tiny rows are not distorted.
    let scale = rows
        .iter()
        .map(|&i| dot(&p.a[i][..m], &p.a[i][..m]))
        .fold(0.0f64, f64::max);
    let gram = |j: usize, t: usize| {
        let v = dot(&p.a[rows[j]][..m], &p.a[rows[t]][..m]);
        if j == t { v + 1e-12 * scale + 1e-300 } else { v }
    };

    let rhs = |j: usize| p.c[rows[j]] - dot(&p.a[rows[j]][..m], &u0[..m]);
    let mut apply = |x: &[f64]| {
        for (j, &i) in rows.iter().enumerate() {
            for d in 0..m {
                u[d] += x[j] * p.a[i][d];
            }
        }
    };
    if n <= MAX_INPUTS {
        let x: [f64; MAX_INPUTS] = cholesky_solve(gram, rhs, n);
        apply(&x);
    } else {
        let x: [f64; QP_ROWS] = cholesky_solve(gram, rhs, n);
        apply(&x);
    }
}
