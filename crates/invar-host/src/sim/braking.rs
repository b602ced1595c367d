//! The braking each row of a scene can count on from the arm's torque limits (`invar gamma`):
//! at configurations sampled around the initial pose, at rest, inside every row, the largest
//! deceleration c a row of relative degree 2 gets from the supervisor's own correction
//! (u = −c a/‖a‖², the least-distance step along the row's gain, ÿ = aᵀu = −c) with every
//! joint torque, gravity included, within a fraction of its limit; per row, the smallest over
//! the tenth of those samples nearest its boundary (its largest y), where braking is needed (a
//! row whose gain vanishes deep inside, as a cone's does on its axis, needs none there). The torques come from the
//! scene's own actuation (τ = G u + c₀ at the state, as the actuators' bounds do). A row's
//! |γ| above its figure asks for braking the arm may not have; below it, the rest is what the
//! velocity terms and the nominal motion use. Reference scenes brake the host's double
//! integrator, not the arm: no figure.

use crate::scene::{Kind, Supervised};
use crate::sim::Simulation;
use crate::sim::actuation::Command;
use invar_abi::{MAX_DOF, MAX_INPUTS};
use serde::Serialize;

/// One row's braking over the samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RowBraking {
    /// `set/row`.
    pub row: String,
    /// The row's |γ| at the initial pose (its unit per s²).
    pub gamma: f64,
    /// The smallest, over the tenth of the inside samples nearest the row's boundary, of the
    /// largest deceleration within the torque limits.
    pub reachable: f64,
}

/// What [`Simulation::braking`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Braking {
    /// Configurations drawn.
    pub drawn: usize,
    /// Those inside every row (the figures are over these).
    pub inside: usize,
    /// The fraction of each torque limit used.
    pub fraction: f64,
    /// The rows of relative degree 2, in frame order.
    pub rows: Vec<RowBraking>,
}

impl Simulation {
    /// Draws `samples` configurations uniformly within ±`spread` (rad or m) of the current joint
    /// positions (before a run, `initial_q`; clamped to the URDF limits) and measures, at each
    /// one inside every row, every degree-2 row's braking within `fraction` of the torque
    /// limits. `None` for a supervised reference. Puts the plant back at the q, q̇ it found. Not
    /// for the control phase: it evaluates every set thousands of times.
    pub fn braking(&mut self, samples: usize, spread: f64, fraction: f64) -> Option<Braking> {
        if self.supervised == Supervised::Reference {
            return None;
        }
        let n = self.model.dof();
        let q0 = self.plant.q().to_vec();
        let qd0 = self.plant.qd().to_vec();
        let limits: Vec<(f64, f64)> = self
            .joint_names
            .iter()
            .map(|name| {
                let j = self
                    .robot
                    .joints
                    .iter()
                    .find(|j| &j.name == name)
                    .expect("a chain joint");
                (j.limits.lower, j.limits.upper)
            })
            .collect();
        let mut rows: Vec<RowBraking> = Vec::new();
        // Per row, (y, braking) at every inside sample.
        let mut seen: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut inside = 0;
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut uniform = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..samples {
            let q: Vec<f64> = (0..n)
                .map(|k| (q0[k] + spread * (2.0 * uniform() - 1.0)).clamp(limits[k].0, limits[k].1))
                .collect();
            let Some(here) = self.braking_at(&q, fraction) else {
                continue;
            };
            inside += 1;
            if rows.is_empty() {
                rows = here
                    .iter()
                    .map(|&(i, gamma, _)| RowBraking {
                        row: self.row_names[i].clone(),
                        gamma,
                        reachable: f64::INFINITY,
                    })
                    .collect();
                seen = vec![Vec::new(); here.len()];
            }
            for (s, &(i, _, c)) in seen.iter_mut().zip(&here) {
                s.push((self.scratch.rows[i].y[0], c));
            }
        }
        for (r, s) in rows.iter_mut().zip(&mut seen) {
            s.sort_by(|a, b| b.0.total_cmp(&a.0));
            let near = s.len().div_ceil(10);
            r.reachable = s[..near].iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        }
        let _ = self.plant.set_state(&q0, &qd0);
        Some(Braking {
            drawn: samples,
            inside,
            fraction,
            rows,
        })
    }

    /// At joint positions `q`, at rest: per row of relative degree 2, its index, |γ| and the
    /// largest deceleration within `fraction` of the torque limits; `None` if `q` lies outside
    /// some row, or a set cannot be evaluated there.
    pub fn braking_at(&mut self, q: &[f64], fraction: f64) -> Option<Vec<(usize, f64, f64)>> {
        let n = self.model.dof();
        let rest = [0.0; MAX_DOF];
        self.plant.set_state(q, &rest[..n]).ok()?;
        self.truth_frame();
        let sc = &mut *self.scratch;
        match self.supervised {
            Supervised::Tool => {
                sc.state_position[..3].copy_from_slice(&sc.tool_position);
                sc.state_velocity[..3].copy_from_slice(&sc.tool_velocity);
            }
            _ => {
                sc.state_position[..n].copy_from_slice(q);
                sc.state_velocity[..n].fill(0.0);
            }
        }
        let limits = self.limits.output();
        for slot in self.slots.iter_mut().filter(|s| s.kind == Kind::Constraint) {
            slot.instance.evaluate(&mut self.scratch)?.ok()?;
            // Rows the host would fault (absurd values, an ill-formed degree or γ) give no figure.
            if invar_abi::check::output_fault(&self.scratch, Kind::Constraint, slot.instance.slot, &limits).is_some() {
                return None;
            }
        }
        let count = self.frame.row_count as usize;
        // Outside, or not a number: not a state the set holds.
        if !self.scratch.rows[..count].iter().all(|r| r.y[0] <= 0.0) {
            return None;
        }
        let m = self.scratch.inputs as usize;
        let zeros = [0.0; MAX_INPUTS];
        let cmd = Command {
            u: &zeros[..m],
            u_nominal: &zeros[..m],
            qd: &rest[..n],
            force: None,
            dt: self.dt,
        };
        let map = self
            .actuation
            .torque_map(&self.model, &self.truth, &cmd, &self.rac, &self.run.reference);
        let mut out = Vec::new();
        for (i, r) in self.scratch.rows[..count].iter().enumerate() {
            if r.degree != 2 {
                continue;
            }
            let a = &r.a[..m];
            let norm2: f64 = a.iter().map(|v| v * v).sum();
            // A gain of zero (a set's row out of its activation range, a cone on its axis) puts
            // no demand on the torques here: no figure from this state (non-finite gains are
            // refused above).
            let mut c = f64::INFINITY;
            if norm2 > 0.0 {
                for k in 0..n {
                    // u = −c a/‖a‖²: τₖ = c₀ₖ − c gₖ with gₖ = (G a)ₖ/‖a‖².
                    let g: f64 = (0..m).map(|j| map.g[k][j] * a[j]).sum::<f64>() / norm2;
                    let (c0, limit) = (map.c[k], fraction * self.rac.torque_limits[k]);
                    let bound = if g > 1e-12 {
                        (c0 + limit) / g
                    } else if g < -1e-12 {
                        (limit - c0) / -g
                    } else {
                        f64::INFINITY
                    };
                    c = c.min(bound.max(0.0));
                }
            }
            out.push((i, r.gamma.abs(), c));
        }
        Some(out)
    }
}
