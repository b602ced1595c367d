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

/// The fast queries (hill-climbing hulls, direct GJK) against parry's own dispatcher, on the
/// Panda's link hulls against a ball, a box and a half-space, at many poses.
#[test]
fn the_fast_queries_agree_with_parry_s() {
    use invar_geometry::{Convex, World, closest_convex};
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/panda_obstacles.toml");
    let world = World::from_scene(&std::fs::read_to_string(&p).unwrap(), &p).unwrap();
    let mut checked = 0;
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for shapes in &world.bodies.bodies {
        for s in shapes {
            let a = s.convex.as_ref().expect("link shapes are convex");
            assert!(matches!(a, Convex::Hull(_) | Convex::Rounded { .. } | Convex::Other(_)));
            for o in &world.obstacles {
                let b = o.convex.as_ref().unwrap();
                for _ in 0..50 {
                    let at = pose(
                        0.5 * rnd(),
                        0.5 * rnd(),
                        0.3 + 0.4 * rnd(),
                        3.0 * rnd(),
                        3.0 * rnd(),
                        3.0 * rnd(),
                    );
                    let (op, _, _) = o.at(0.0);
                    let mut cold = invar_geometry::Warm::NONE;
                    let fast = closest_convex(a, &at, b, &op, 0.5, &mut cold);
                    let slow = closest(&*s.shape.0, &at, &*o.shape.0, &op, 0.5);
                    match (fast, slow) {
                        (Some(f), Some(w)) => {
                            assert!(
                                (f.distance - w.distance).abs() < 1e-6,
                                "{} against {}",
                                f.distance,
                                w.distance
                            );
                            if w.distance > 1e-3 {
                                assert!(
                                    (f.normal - w.normal).norm() < 1e-3,
                                    "{:?} against {:?}",
                                    f.normal,
                                    w.normal
                                );
                            }
                            checked += 1;
                        }
                        (None, None) => {}
                        (f, w) => {
                            // Only at the edge of the reach.
                            let d = f.or(w).unwrap().distance;
                            assert!((d - 0.5).abs() < 1e-6, "one query found {d}, the other nothing");
                        }
                    }
                }
            }
        }
    }
    assert!(checked > 500, "{checked}");
}
