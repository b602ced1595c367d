//! Conversions between nalgebra (Invar's math) and glam (rapier's math).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};

pub(crate) fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

pub(crate) fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub(crate) fn rot_to_rapier(r: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(r.i, r.j, r.k, r.w)
}

pub(crate) fn pose_to_rapier(p: &Isometry3<f64>) -> Pose {
    Pose::from_parts(vec_to_rapier(&p.translation.vector), rot_to_rapier(&p.rotation))
}

pub(crate) fn pose_from_rapier(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::from(vec_from_rapier(p.translation)),
        UnitQuaternion::new_unchecked(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

/// A rotation taking the x axis onto the unit vector `a` (rapier's revolute and prismatic joints
/// move about / along their local x axis).
pub(crate) fn x_to(a: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), a)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI))
}
