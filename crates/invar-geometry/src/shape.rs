//! URDF geometry as parry shapes: primitives as they are, meshes as their convex hull.

use invar_robot::Geometry;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use parry3d_f64::shape::SharedShape;

/// The convex shape of `g` and its pose in the geometry's own frame (a URDF cylinder is along
/// z, parry's along y: the pose turns it). Meshes become their convex hull.
pub fn shape_for(g: &Geometry) -> Result<(SharedShape, Isometry3<f64>), crate::ShapeError> {
    let none = Isometry3::identity();
    Ok(match g {
        Geometry::Box { size } => (SharedShape::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0), none),
        Geometry::Sphere { radius } => (SharedShape::ball(*radius), none),
        Geometry::Capsule { radius, length } => (SharedShape::capsule_z(length / 2.0, *radius), none),
        Geometry::Cylinder { radius, length } => {
            let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            (
                SharedShape::cylinder(length / 2.0, *radius),
                Isometry3::from_parts(Default::default(), turn),
            )
        }
        Geometry::Mesh { path, scale, .. } => {
            let path = path
                .as_ref()
                .map_err(|e| crate::ShapeError::Unresolved(Box::new(e.clone())))?;
            let points: Vec<_> = invar_robot::mesh_vertices(path, scale)
                .map_err(|e| crate::ShapeError::Mesh(Box::new(e)))?
                .iter()
                .map(|p| crate::vec_to_parry(&p.coords))
                .collect();
            let hull = SharedShape::convex_hull(&points).ok_or_else(|| crate::ShapeError::NoHull {
                path: path.clone(),
                vertices: points.len(),
            })?;
            (hull, none)
        }
    })
}
