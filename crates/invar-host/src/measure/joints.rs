//! The URDF's joint limits, measured by the host on the plant's true q and q̇ after every
//! plant step: no plugin is involved, so these figures hold whatever the constraint sets
//! declare (a set may not supervise the joints at all).

use crate::report::JointLimitReport;
use invar_abi::MAX_DOF;
use invar_robot::{Joint, JointKind};

/// The chain's limits, read once at build.
#[derive(Clone, Debug)]
pub(crate) struct JointLimitMeter {
    n: usize,
    lower: [f64; MAX_DOF],
    upper: [f64; MAX_DOF],
    /// Speed limits; infinite where the URDF gives none (0).
    speed: [f64; MAX_DOF],
    prismatic: [bool; MAX_DOF],
}

/// The worst excess of one joint so far.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Worst {
    /// Position beyond [lower, upper] (rad or m; negative: the smallest margin).
    pub(crate) position: f64,
    pub(crate) position_at_s: f64,
    /// |q̇| ÷ the speed limit.
    pub(crate) speed_fraction: f64,
    pub(crate) speed_at_s: f64,
}

/// The measurements of a run (part of the run state, saved with snapshots).
pub(crate) type JointLimitStats = [Worst; MAX_DOF];

/// Before the first plant step.
pub(crate) const EMPTY: JointLimitStats = [Worst {
    position: f64::NEG_INFINITY,
    position_at_s: 0.0,
    speed_fraction: 0.0,
    speed_at_s: 0.0,
}; MAX_DOF];

impl JointLimitMeter {
    /// The limits of the chain's `joints` (at most [`MAX_DOF`]).
    pub(crate) fn new(joints: &[Joint]) -> JointLimitMeter {
        let mut m = JointLimitMeter {
            n: joints.len().min(MAX_DOF),
            lower: [f64::NEG_INFINITY; MAX_DOF],
            upper: [f64::INFINITY; MAX_DOF],
            speed: [f64::INFINITY; MAX_DOF],
            prismatic: [false; MAX_DOF],
        };
        for (i, j) in joints.iter().take(MAX_DOF).enumerate() {
            if j.kind != JointKind::Continuous {
                m.lower[i] = j.limits.lower;
                m.upper[i] = j.limits.upper;
            }
            if j.limits.velocity > 0.0 {
                m.speed[i] = j.limits.velocity;
            }
            m.prismatic[i] = j.kind == JointKind::Prismatic;
        }
        m
    }

    /// One plant step's true `q`, `qd` at time `t` into `stats`. Allocation-free.
    pub(crate) fn measure(&self, q: &[f64], qd: &[f64], t: f64, stats: &mut JointLimitStats) {
        for i in 0..self.n {
            let w = &mut stats[i];
            // An infinite limit gives −∞ here: never the worst, never a stand-in value.
            let beyond = (q[i] - self.upper[i]).max(self.lower[i] - q[i]);
            if beyond > w.position {
                w.position = beyond;
                w.position_at_s = t;
            }
            let fraction = qd[i].abs() / self.speed[i];
            if fraction > w.speed_fraction {
                w.speed_fraction = fraction;
                w.speed_at_s = t;
            }
        }
    }

    /// Per joint, named by `names`.
    pub(crate) fn report(&self, names: &[String], stats: &JointLimitStats) -> Vec<JointLimitReport> {
        (0..self.n)
            .map(|i| JointLimitReport {
                joint: names.get(i).cloned().unwrap_or_default(),
                unit: if self.prismatic[i] { "m" } else { "rad" }.into(),
                max_position_excess: stats[i].position.is_finite().then_some(stats[i].position),
                position_at_s: stats[i].position_at_s,
                max_speed_fraction: stats[i].speed_fraction,
                speed_at_s: stats[i].speed_at_s,
            })
            .collect()
    }

    /// The largest position excess (≥ 0) over revolute (`prismatic` false) or prismatic joints.
    pub(crate) fn worst_excess(&self, stats: &JointLimitStats, prismatic: bool) -> f64 {
        (0..self.n)
            .filter(|&i| self.prismatic[i] == prismatic)
            .map(|i| stats[i].position)
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use invar_robot::JointLimits;

    fn joint(kind: JointKind, lower: f64, upper: f64, velocity: f64) -> Joint {
        Joint {
            name: "j".into(),
            kind,
            parent: 0,
            child: 1,
            origin: Default::default(),
            axis: nalgebra::Vector3::x_axis(),
            limits: JointLimits {
                lower,
                upper,
                effort: 1.0,
                velocity,
            },
            damping: 0.0,
            friction: 0.0,
            mimic: None,
            line: None,
        }
    }

    #[test]
    fn excesses_are_measured_per_joint_and_continuous_joints_have_no_position_limit() {
        let m = JointLimitMeter::new(&[
            joint(JointKind::Revolute, -1.0, 1.0, 2.0),
            joint(JointKind::Continuous, f64::NEG_INFINITY, f64::INFINITY, 4.0),
            joint(JointKind::Prismatic, 0.0, 0.1, 0.0),
        ]);
        let mut s = EMPTY;
        m.measure(&[0.5, 100.0, 0.05], &[1.0, 1.0, 5.0], 0.1, &mut s);
        m.measure(&[1.25, -300.0, 0.12], &[-3.0, 2.0, 9.0], 0.2, &mut s);
        let r = m.report(&["a".into(), "b".into(), "c".into()], &s);
        assert_eq!(r[0].max_position_excess, Some(0.25));
        assert_eq!(
            (r[0].position_at_s, r[0].max_speed_fraction, r[0].speed_at_s),
            (0.2, 1.5, 0.2)
        );
        assert_eq!(r[1].max_position_excess, None, "continuous: no position limit");
        assert_eq!(r[1].max_speed_fraction, 0.5);
        assert!((r[2].max_position_excess.unwrap() - 0.02).abs() < 1e-15);
        assert_eq!(r[2].unit, "m");
        assert_eq!(r[2].max_speed_fraction, 0.0, "no speed limit given (0): none counted");
        assert_eq!(m.worst_excess(&s, false), 0.25);
        assert!((m.worst_excess(&s, true) - 0.02).abs() < 1e-15);
    }
}
