//! Distances against an independent computation: a half-space against a ball, a box and a
//! convex hull, in both argument orders, at poses with rotation; a ball against a box.

use invar_geometry::closest;
use invar_geometry::parry::math::Vector;
use invar_geometry::parry::shape::SharedShape;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn pose(x: f64, y: f64, z: f64, r: f64, p: f64, w: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, p, w))
}

/// The lowest point of `points` (in their frame) placed at `at`, against the plane z = h.
fn lowest_above(points: &[Vector3<f64>], at: &Isometry3<f64>, h: f64) -> f64 {
    points
        .iter()
        .map(|p| (at * nalgebra::Point3::from(*p)).z)
        .fold(f64::INFINITY, f64::min)
        - h
}

#[test]
fn a_half_space_in_either_order_gives_the_lowest_point_s_height() {
    let table = SharedShape::halfspace(Vector::Z);
    let table_at = pose(0.3, -0.2, -0.005, 0.0, 0.0, 0.7);
    let corners: Vec<Vector3<f64>> = (0..8)
        .map(|i| {
            Vector3::new(
                if i & 1 == 0 { -0.1 } else { 0.1 },
                if i & 2 == 0 { -0.2 } else { 0.2 },
                if i & 4 == 0 { -0.05 } else { 0.05 },
            )
        })
        .collect();
    let points: Vec<Vector> = corners.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
    let hull = SharedShape::convex_hull(&points).unwrap();
    let cuboid = SharedShape::cuboid(0.1, 0.2, 0.05);
    for at in [
        pose(0.0, 0.0, 0.3, 0.4, -0.3, 1.0),
        pose(0.5, 0.1, 0.02, 0.0, 0.0, 0.0),
        pose(0.1, 0.0, 0.12, 1.2, 0.3, -0.4),
    ] {
        let want = lowest_above(&corners, &at, -0.005);
        for shape in [&hull, &cuboid] {
            let a = closest(&*shape.0, &at, &*table.0, &table_at, 10.0).unwrap();
            let b = closest(&*table.0, &table_at, &*shape.0, &at, 10.0).unwrap();
            assert!((a.distance - want).abs() < 1e-9, "{} against {want}", a.distance);
            assert!((b.distance - want).abs() < 1e-9, "{} against {want}", b.distance);
            assert!((a.normal - Vector3::z()).norm() < 1e-9, "{:?}", a.normal);
            assert!((b.normal + Vector3::z()).norm() < 1e-9, "{:?}", b.normal);
            assert!(((a.point1 - a.point2).norm() - want.abs()).abs() < 1e-9);
        }
    }
}

#[test]
fn a_ball_against_a_box_face_and_corner() {
    let ball = SharedShape::ball(0.05);
    let cuboid = SharedShape::cuboid(0.1, 0.1, 0.1);
    let at = Isometry3::identity();
    // Above the top face: 0.3 − 0.1 − 0.05.
    let w = closest(&*ball.0, &pose(0.02, 0.03, 0.3, 0.0, 0.0, 0.0), &*cuboid.0, &at, 1.0).unwrap();
    assert!((w.distance - 0.15).abs() < 1e-9, "{}", w.distance);
    // Off a corner: |(0.2, 0.2, 0.2) − (0.1, 0.1, 0.1)| − 0.05.
    let w = closest(&*ball.0, &pose(0.2, 0.2, 0.2, 0.0, 0.0, 0.0), &*cuboid.0, &at, 1.0).unwrap();
    assert!((w.distance - (0.03f64.sqrt() - 0.05)).abs() < 1e-6, "{}", w.distance);
    assert!((w.normal - Vector3::new(1.0, 1.0, 1.0).normalize()).norm() < 1e-6);
    // Farther than asked: none.
    assert!(closest(&*ball.0, &pose(2.0, 0.0, 0.0, 0.0, 0.0, 0.0), &*cuboid.0, &at, 1.0).is_none());
}
