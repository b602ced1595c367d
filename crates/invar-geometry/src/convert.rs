//! Conversions between nalgebra (Invar's math) and glam (parry's math).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Rotation, Vector};

/// nalgebra → parry.
pub fn vec_to_parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// parry → nalgebra.
pub fn vec_from_parry(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra → parry.
pub fn pose_to_parry(p: &Isometry3<f64>) -> Pose {
    let r = &p.rotation;
    Pose::from_parts(
        vec_to_parry(&p.translation.vector),
        Rotation::from_xyzw(r.i, r.j, r.k, r.w),
    )
}

/// parry → nalgebra.
pub fn pose_from_parry(p: &Pose) -> Isometry3<f64> {
    let r = p.rotation;
    Isometry3::from_parts(
        Translation3::from(vec_from_parry(p.translation)),
        UnitQuaternion::new_unchecked(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}
