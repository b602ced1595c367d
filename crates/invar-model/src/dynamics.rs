//! Kinematics and rigid-body dynamics of the serial chain: FK, J, J̇q̇ (velocity pass), n(q, q̇)
//! (recursive Newton–Euler), M(q) (composite rigid bodies), g(q) (composite centres of mass).
//!
//! Everything is computed in the world frame with 3-vectors; arrays are fixed-capacity.

use crate::MAX_DOF;
use crate::model::Model;
use nalgebra::{Isometry3, Matrix3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};

/// World-frame kinematic state of every body for one (q, q̇).
#[derive(Debug, Clone, Copy)]
struct Kinematics {
    /// Rotation of body frame b (0 = base).
    rot: [Matrix3<f64>; MAX_DOF + 1],
    /// Origin of body frame b.
    pos: [Vector3<f64>; MAX_DOF + 1],
    /// World axis of joint k.
    z: [Vector3<f64>; MAX_DOF],
    /// World origin of joint k's frame.
    origin: [Vector3<f64>; MAX_DOF],
    /// World centre of mass of body k + 1.
    com: [Vector3<f64>; MAX_DOF],
    /// World inertia about the centre of mass of body k + 1.
    inertia: [Matrix3<f64>; MAX_DOF],
}

impl Default for Kinematics {
    fn default() -> Self {
        Kinematics {
            rot: [Matrix3::identity(); MAX_DOF + 1],
            pos: [Vector3::zeros(); MAX_DOF + 1],
            z: [Vector3::zeros(); MAX_DOF],
            origin: [Vector3::zeros(); MAX_DOF],
            com: [Vector3::zeros(); MAX_DOF],
            inertia: [Matrix3::zeros(); MAX_DOF],
        }
    }
}

/// Everything [`Model::evaluate`] computes for one state. Entries beyond `dof` are zero.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// Number of joints the entries refer to.
    pub dof: usize,
    /// Tool point in the world frame (m).
    pub position: Vector3<f64>,
    /// Tool point velocity J q̇ (m/s).
    pub velocity: Vector3<f64>,
    /// Linear Jacobian of the tool point, world frame (3 × dof used).
    pub jacobian: SMatrix<f64, 3, MAX_DOF>,
    /// J̇(q, q̇) q̇ (m/s²).
    pub jdot_qdot: Vector3<f64>,
    /// Orientation of the tool (the last body's frame), world frame.
    pub rotation: Matrix3<f64>,
    /// Angular velocity of the tool ω = J_ω q̇ (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Angular Jacobian J_ω, world frame (3 × dof used).
    pub angular_jacobian: SMatrix<f64, 3, MAX_DOF>,
    /// J̇_ω q̇ (rad/s²).
    pub angular_jdot_qdot: Vector3<f64>,
    /// Joint-space inertia M(q), armature included (dof × dof used).
    pub mass_matrix: SMatrix<f64, MAX_DOF, MAX_DOF>,
    /// n(q, q̇): Coriolis, centrifugal and gravity torques (τ = M q̈ + n).
    pub bias: SVector<f64, MAX_DOF>,
    /// g(q): gravity torques alone.
    pub gravity: SVector<f64, MAX_DOF>,
    kin: Kinematics,
}

impl Default for Dynamics {
    fn default() -> Self {
        Dynamics {
            dof: 0,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            jacobian: SMatrix::zeros(),
            jdot_qdot: Vector3::zeros(),
            rotation: Matrix3::identity(),
            angular_velocity: Vector3::zeros(),
            angular_jacobian: SMatrix::zeros(),
            angular_jdot_qdot: Vector3::zeros(),
            mass_matrix: SMatrix::zeros(),
            bias: SVector::zeros(),
            gravity: SVector::zeros(),
            kin: Kinematics::default(),
        }
    }
}

impl Dynamics {
    /// World pose of body frame `b` at the evaluated q (0 = base, k + 1 = moved by joint k).
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        let r = nalgebra::Rotation3::from_matrix_unchecked(self.kin.rot[b]);
        Isometry3::from_parts(
            Translation3::from(self.kin.pos[b]),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// World axis of joint `k` at the evaluated q.
    pub fn joint_axis(&self, k: usize) -> Vector3<f64> {
        self.kin.z[k]
    }

    /// World origin of joint `k`'s frame at the evaluated q (on a revolute joint's axis).
    pub fn joint_origin(&self, k: usize) -> Vector3<f64> {
        self.kin.origin[k]
    }

    /// World origin of body frame `b` (0 = base, k + 1 = moved by joint k).
    pub fn body_position(&self, b: usize) -> Vector3<f64> {
        self.kin.pos[b]
    }

    /// World orientation of body frame `b`.
    pub fn body_rotation(&self, b: usize) -> Matrix3<f64> {
        self.kin.rot[b]
    }
}

/// The tool's motion from a Newton–Euler forward pass.
struct ToolMotion {
    velocity: Vector3<f64>,
    acceleration: Vector3<f64>,
    angular_velocity: Vector3<f64>,
    angular_acceleration: Vector3<f64>,
}

/// Rotation by `angle` about the unit `axis` (Rodrigues).
fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = axis.cross_matrix();
    Matrix3::identity() * c + k * s + axis * axis.transpose() * (1.0 - c)
}

impl Model {
    fn check(&self, v: &[f64], what: &str) {
        assert!(
            v.len() >= self.n,
            "{what} has {} entries, the model has {} joints",
            v.len(),
            self.n
        );
    }

    fn kinematics(&self, q: &[f64], kin: &mut Kinematics) {
        for k in 0..self.n {
            let o = &self.origin[k];
            let rj = kin.rot[k] * o.rotation.to_rotation_matrix().matrix();
            let oj = kin.pos[k] + kin.rot[k] * o.translation.vector;
            let z = rj * self.axis[k];
            kin.z[k] = z;
            kin.origin[k] = oj;
            if self.prismatic[k] {
                kin.rot[k + 1] = rj;
                kin.pos[k + 1] = oj + z * q[k];
            } else {
                kin.rot[k + 1] = rj * axis_rotation(&self.axis[k], q[k]);
                kin.pos[k + 1] = oj;
            }
            let b = &self.body[k];
            let r = kin.rot[k + 1];
            kin.com[k] = kin.pos[k + 1] + r * b.com;
            kin.inertia[k] = r * b.inertia * r.transpose();
        }
    }

    /// Newton–Euler passes with base acceleration `a0` (−g for gravity); writes τ without
    /// armature and returns the tool's motion.
    fn newton_euler(
        &self,
        kin: &Kinematics,
        qd: &[f64],
        qdd: Option<&[f64]>,
        a0: Vector3<f64>,
        tau: &mut [f64],
    ) -> ToolMotion {
        let n = self.n;
        let mut w = [Vector3::zeros(); MAX_DOF + 1];
        let mut dw = [Vector3::zeros(); MAX_DOF + 1];
        let mut v = [Vector3::zeros(); MAX_DOF + 1];
        let mut a = [Vector3::zeros(); MAX_DOF + 1];
        a[0] = a0;
        for k in 0..n {
            let (z, qdk, qddk) = (kin.z[k], qd[k], qdd.map_or(0.0, |x| x[k]));
            let d = kin.pos[k + 1] - kin.pos[k];
            let (wp, dwp) = (w[k], dw[k]);
            v[k + 1] = v[k] + wp.cross(&d);
            a[k + 1] = a[k] + dwp.cross(&d) + wp.cross(&wp.cross(&d));
            if self.prismatic[k] {
                w[k + 1] = wp;
                dw[k + 1] = dwp;
                v[k + 1] += z * qdk;
                a[k + 1] += z * qddk + wp.cross(&z) * (2.0 * qdk);
            } else {
                w[k + 1] = wp + z * qdk;
                dw[k + 1] = dwp + z * qddk + wp.cross(&z) * qdk;
            }
        }
        let rt = kin.rot[n] * self.tool;
        let (wn, dwn) = (w[n], dw[n]);
        let tool_v = v[n] + wn.cross(&rt);
        let tool_a = a[n] + dwn.cross(&rt) + wn.cross(&wn.cross(&rt));

        // Backward pass: force f and moment m (about the body frame origin) transmitted by joint k.
        let mut f_next = Vector3::zeros();
        let mut m_next = Vector3::zeros();
        for k in (0..n).rev() {
            let b = &self.body[k];
            let (wb, dwb) = (w[k + 1], dw[k + 1]);
            let r = kin.com[k] - kin.pos[k + 1];
            let ac = a[k + 1] + dwb.cross(&r) + wb.cross(&wb.cross(&r));
            let force = ac * b.mass;
            let i = &kin.inertia[k];
            let moment = i * dwb + wb.cross(&(i * wb));
            let lever = if k + 1 < n {
                kin.pos[k + 2] - kin.pos[k + 1]
            } else {
                Vector3::zeros()
            };
            let f = force + f_next;
            let m = moment + r.cross(&force) + m_next + lever.cross(&f_next);
            tau[k] = if self.prismatic[k] {
                kin.z[k].dot(&f)
            } else {
                kin.z[k].dot(&m)
            };
            f_next = f;
            m_next = m;
        }
        ToolMotion {
            velocity: tool_v,
            acceleration: tool_a,
            angular_velocity: wn,
            angular_acceleration: dwn,
        }
    }

    /// Evaluates FK, J, J̇q̇, M, n and g at (q, q̇). Panics if a slice is shorter than [`Model::dof`].
    pub fn evaluate(&self, q: &[f64], qd: &[f64], out: &mut Dynamics) {
        self.check(q, "q");
        self.check(qd, "qd");
        let n = self.n;
        if out.dof != n {
            // Every entry of the used blocks is written below; the rest stays zero (cleared
            // here once, not every tick: filling the whole capacity would cost by it).
            out.jacobian.fill(0.0);
            out.angular_jacobian.fill(0.0);
            out.mass_matrix.fill(0.0);
            out.bias.fill(0.0);
            out.gravity.fill(0.0);
            out.dof = n;
        }
        self.kinematics(q, &mut out.kin);
        let kin = &out.kin;

        // n(q, q̇) and J̇q̇ from one Newton–Euler pass at q̈ = 0 with the gravity trick.
        let mut tau = [0.0; MAX_DOF];
        let tool = self.newton_euler(kin, qd, None, -self.gravity, &mut tau);
        out.bias.as_mut_slice()[..n].copy_from_slice(&tau[..n]);
        out.velocity = tool.velocity;
        out.jdot_qdot = tool.acceleration + self.gravity;
        out.position = kin.pos[n] + kin.rot[n] * self.tool;
        out.rotation = kin.rot[n];
        out.angular_velocity = tool.angular_velocity;
        // Gravity enters the linear acceleration only.
        out.angular_jdot_qdot = tool.angular_acceleration;
        for k in 0..n {
            let w = if self.prismatic[k] { Vector3::zeros() } else { kin.z[k] };
            out.angular_jacobian.set_column(k, &w);
        }

        // Jacobian of the tool point.
        for k in 0..n {
            let z = kin.z[k];
            let col = if self.prismatic[k] {
                z
            } else {
                z.cross(&(out.position - kin.pos[k + 1]))
            };
            out.jacobian.set_column(k, &col);
        }

        // Composite rigid bodies, from the tip: mass, first moment h = Σ m c, and inertia about
        // the world origin. Column i of M is the momentum rate needed for unit q̈_i.
        let mut mass = 0.0;
        let mut h = Vector3::zeros();
        let mut inertia_o = Matrix3::zeros();
        for i in (0..n).rev() {
            let b = &self.body[i];
            let c = kin.com[i];
            mass += b.mass;
            h += c * b.mass;
            inertia_o += kin.inertia[i] + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * b.mass;
            let zi = kin.z[i];
            let oi = kin.pos[i + 1];
            // Linear momentum p and angular momentum l (about the world origin) for unit q̇_i.
            let (p, l) = if self.prismatic[i] {
                (zi * mass, h.cross(&zi))
            } else {
                let p = zi.cross(&(h - oi * mass));
                (p, inertia_o * zi - h.cross(&zi.cross(&oi)))
            };
            for j in 0..=i {
                let zj = kin.z[j];
                let mji = if self.prismatic[j] {
                    zj.dot(&p)
                } else {
                    zj.dot(&(l - kin.pos[j + 1].cross(&p)))
                };
                out.mass_matrix[(j, i)] = mji;
                out.mass_matrix[(i, j)] = mji;
            }
            out.mass_matrix[(i, i)] += self.armature[i];
            out.gravity[i] = if self.prismatic[i] {
                -zi.dot(&(self.gravity * mass))
            } else {
                -zi.dot(&(h - oi * mass).cross(&self.gravity))
            };
        }
    }

    /// Inverse dynamics by recursive Newton–Euler: τ = M(q) q̈ + n(q, q̇), armature included.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        self.check(q, "q");
        self.check(qd, "qd");
        self.check(qdd, "qdd");
        self.check(tau, "tau");
        let mut kin = Kinematics::default();
        self.kinematics(q, &mut kin);
        self.newton_euler(&kin, qd, Some(qdd), -self.gravity, tau);
        for k in 0..self.n {
            tau[k] += self.armature[k] * qdd[k];
        }
    }

    /// Tool point position at q.
    pub fn tool_position(&self, q: &[f64]) -> Vector3<f64> {
        self.check(q, "q");
        let mut kin = Kinematics::default();
        self.kinematics(q, &mut kin);
        kin.pos[self.n] + kin.rot[self.n] * self.tool
    }
}
