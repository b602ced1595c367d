//! Warm-started queries ([`closest_convex`] with a [`Warm`] kept from step to step) along
//! continuous paths that go from far apart through penetration and out again: they agree with
//! parry's own queries and, for balls and capsules, with the distance computed by hand.

use invar_geometry::parry::math::Vector;
use invar_geometry::parry::shape::SharedShape;
use invar_geometry::{Convex, Warm, closest, closest_convex};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A box's corners rotated in its frame, as a convex hull.
fn hull() -> SharedShape {
    let turn = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5);
    let points: Vec<Vector> = (0..8)
        .map(|i| {
            let c = Vector3::new(
                if i & 1 == 0 { -0.08 } else { 0.08 },
                if i & 2 == 0 { -0.05 } else { 0.05 },
                if i & 4 == 0 { -0.12 } else { 0.12 },
            );
            let p = turn * c;
            Vector::new(p.x, p.y, p.z)
        })
        .collect();
    SharedShape::convex_hull(&points).unwrap()
}

/// Step `k` of `steps` along a path that passes through the origin: the moving shape comes in
/// from 0.35 m along a slanted line, overlaps the fixed one, and leaves on the other side,
/// turning as it goes.
fn along(k: usize, steps: usize) -> Isometry3<f64> {
    let s = 2.0 * k as f64 / steps as f64 - 1.0;
    let dir = Vector3::new(0.8, 0.3, 0.52).normalize();
    let at = dir * 0.35 * s + Vector3::new(0.0, 0.01, -0.005);
    Isometry3::from_parts(
        Translation3::from(at),
        UnitQuaternion::from_euler_angles(0.7 * s, 1.1 * s, -0.4 * s),
    )
}

/// A distance computed by hand at a pose of the moving shape.
type ByHand<'a> = &'a dyn Fn(&Isometry3<f64>) -> f64;

/// Walks `moving` along the path past `fixed` with one warm start kept throughout; at every
/// step the fast answer agrees with parry's and, where given, with `exact`. Returns the
/// smallest distance met.
fn walk(moving: &SharedShape, fixed: &SharedShape, exact: Option<ByHand>) -> f64 {
    const STEPS: usize = 400;
    let (a, b) = (Convex::of(moving).unwrap(), Convex::of(fixed).unwrap());
    let fixed_at = Isometry3::translation(0.0, 0.0, 0.0);
    let mut warm = Warm::NONE;
    let mut least = f64::INFINITY;
    for k in 0..=STEPS {
        let at = along(k, STEPS);
        let fast = closest_convex(&a, &at, &b, &fixed_at, 0.5, &mut warm);
        let slow = closest(&*moving.0, &at, &*fixed.0, &fixed_at, 0.5);
        let (f, w) = match (fast, slow) {
            (Some(f), Some(w)) => (f, w),
            (None, None) => continue,
            (f, w) => panic!("step {k}: fast {f:?}, parry {w:?}"),
        };
        assert!(warm.is_set(), "step {k}: the query kept no start");
        assert!(
            (f.distance - w.distance).abs() < 1e-6,
            "step {k}: {} against parry's {}",
            f.distance,
            w.distance
        );
        if w.distance.abs() > 1e-3 {
            assert!(
                (f.normal - w.normal).norm() < 1e-3,
                "step {k}: {:?} against {:?}",
                f.normal,
                w.normal
            );
            // The witnesses are `distance` apart along the normal.
            let gap = (f.point1 - f.point2).dot(&f.normal);
            assert!(
                (gap - f.distance).abs() < 1e-6,
                "step {k}: witnesses {gap} apart, distance {}",
                f.distance
            );
        }
        if let Some(exact) = exact {
            let want = exact(&at);
            assert!(
                (f.distance - want).abs() < 1e-6,
                "step {k}: {} against {want} by hand",
                f.distance
            );
        }
        least = least.min(f.distance);
    }
    least
}

/// The distance from `p` to the segment `a`–`b`.
fn to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

#[test]
fn a_hull_through_a_hull() {
    let least = walk(&hull(), &SharedShape::cuboid(0.1, 0.06, 0.04), None);
    assert!(least < -0.05, "the path should go deep: {least}");
}

#[test]
fn a_ball_through_a_hull_with_its_centre_inside() {
    // The ball's centre passes through the hull: the query moves from the core to the whole
    // ball and back.
    let least = walk(&SharedShape::ball(0.04), &hull(), None);
    assert!(least < -0.08, "the centre should pass inside: {least}");
}

#[test]
fn a_capsule_through_a_box() {
    let least = walk(
        &SharedShape::capsule_z(0.1, 0.03),
        &SharedShape::cuboid(0.1, 0.06, 0.04),
        None,
    );
    assert!(least < -0.05, "the path should go deep: {least}");
}

#[test]
fn a_ball_past_a_ball_and_a_capsule_as_by_hand() {
    let (r1, r2, half) = (0.05, 0.03, 0.1);
    let ball = |at: &Isometry3<f64>| at.translation.vector.norm() - r1 - r2;
    let least = walk(&SharedShape::ball(r1), &SharedShape::ball(r2), Some(&ball));
    assert!(least < -0.05, "{least}");
    let capsule = |at: &Isometry3<f64>| {
        let (a, b) = (Vector3::new(0.0, 0.0, -half), Vector3::new(0.0, 0.0, half));
        to_segment(&at.translation.vector, &a, &b) - r1 - r2
    };
    let least = walk(
        &SharedShape::ball(r1),
        &SharedShape::capsule_z(half, r2),
        Some(&capsule),
    );
    assert!(least < -0.05, "{least}");
    // A capsule moving past a ball: the ball's centre against the moving segment.
    let moving = |at: &Isometry3<f64>| {
        let (a, b) = (at * Point3::new(0.0, 0.0, -half), at * Point3::new(0.0, 0.0, half));
        to_segment(&Vector3::zeros(), &a.coords, &b.coords) - r1 - r2
    };
    let least = walk(&SharedShape::capsule_z(half, r2), &SharedShape::ball(r1), Some(&moving));
    assert!(least < -0.05, "{least}");
}

#[test]
fn a_start_survives_its_numbers_and_bad_numbers_are_refused() {
    let (a, b) = (
        Convex::of(&hull()).unwrap(),
        Convex::of(&SharedShape::ball(0.05)).unwrap(),
    );
    let mut warm = Warm::NONE;
    closest_convex(&a, &along(100, 400), &b, &Isometry3::identity(), 0.5, &mut warm).unwrap();
    assert!(warm.is_set());
    assert_eq!(Warm::from_values(&warm.values()), Some(warm));
    let mut bad = warm.values();
    bad[27] = 5.0;
    assert_eq!(Warm::from_values(&bad), None, "five simplex points");
    let mut bad = warm.values();
    bad[28] = 0.5;
    assert_eq!(Warm::from_values(&bad), None, "a flag neither 0 nor 1");
    let mut bad = warm.values();
    bad[4] = f64::NAN;
    assert_eq!(Warm::from_values(&bad), None, "a number not finite");
    let mut bad = warm.values();
    bad[29] = 2.5;
    assert_eq!(Warm::from_values(&bad), None, "a vertex not a whole number");
    // A vertex the hull does not have is a start from the extremes, not an error.
    let mut far = warm.values();
    far[29] = 1e6;
    let mut far = Warm::from_values(&far).unwrap();
    let at = along(101, 400);
    let want = closest_convex(&a, &at, &b, &Isometry3::identity(), 0.5, &mut warm).unwrap();
    let got = closest_convex(&a, &at, &b, &Isometry3::identity(), 0.5, &mut far).unwrap();
    assert!(
        (want.distance - got.distance).abs() < 1e-9,
        "{} against {}",
        got.distance,
        want.distance
    );
}
