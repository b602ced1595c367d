//! How far a shape may have moved ([`moved`], and a body's shapes by [`body_moved`] and
//! [`reach_from_origin`]) against the largest displacement of its extreme points computed
//! directly: never below it, and not far above it.

use invar_geometry::{Bound, body_moved, moved, reach_from_origin};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// Poses from a fixed sequence: large turns, small turns (down to 1e-7 rad) and none.
fn poses() -> Vec<(Isometry3<f64>, Isometry3<f64>)> {
    let mut seed = 99u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut out = Vec::new();
    for k in 0..300 {
        let turn = [1.0, 1e-3, 1e-7, 0.0][k % 4];
        let from = Isometry3::from_parts(
            Translation3::new(rnd(), rnd(), rnd()),
            UnitQuaternion::from_euler_angles(3.0 * rnd(), 3.0 * rnd(), 3.0 * rnd()),
        );
        let step = Isometry3::from_parts(
            Translation3::new(0.01 * rnd(), 0.01 * rnd(), 0.01 * rnd()),
            UnitQuaternion::from_scaled_axis(Vector3::new(rnd(), rnd(), rnd()).normalize() * turn * rnd().abs()),
        );
        out.push((from, from * step));
    }
    out
}

#[test]
fn a_box_s_corners_never_move_farther_than_the_bound_says() {
    let h = Vector3::new(0.1, 0.05, 0.2);
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            let s = |bit: usize, v: f64| if i & bit == 0 { -v } else { v };
            Point3::new(s(1, h.x), s(2, h.y), s(4, h.z))
        })
        .collect();
    // Off-centre spheres too: a sphere about (0.3, 0, 0) that holds the box moved there.
    let off = Vector3::new(0.3, 0.0, 0.0);
    let shifted: Vec<Point3<f64>> = corners.iter().map(|c| c + off).collect();
    let mut loosest: f64 = 1.0;
    for (from, to) in poses() {
        for (bound, points) in [(Bound::Cuboid(h), &corners), (Bound::Sphere(off, h.norm()), &shifted)] {
            // The displacement is convex in the point: over a box its largest is at a corner.
            let most = points.iter().map(|p| (to * p - from * p).norm()).fold(0.0, f64::max);
            let bound_says = moved(&bound, &from, &to);
            assert!(
                bound_says >= most * (1.0 - 1e-12),
                "{bound_says} below the corners' {most}"
            );
            if most > 1e-9 {
                loosest = loosest.max(bound_says / most);
            }
        }
    }
    // A sphere's radius over the corners' own distance to the centre: at most about 2× here.
    assert!(loosest < 3.0, "the bound is {loosest}× the corners' motion");
}

#[test]
fn a_translation_moves_every_point_by_itself_and_a_turned_half_space_is_unbounded() {
    let from = Isometry3::from_parts(
        Translation3::new(0.1, 0.2, 0.3),
        UnitQuaternion::from_euler_angles(0.3, 0.2, 0.1),
    );
    let to = Isometry3::from_parts(Translation3::new(0.4, 0.6, 0.3), from.rotation);
    let ball = Bound::Sphere(Vector3::new(0.0, 0.1, 0.0), 0.2);
    assert!((moved(&ball, &from, &to) - 0.5).abs() < 1e-12);
    let plane = Bound::HalfSpace(Vector3::z());
    assert!((moved(&plane, &from, &to) - 0.5).abs() < 1e-12);
    let turned = Isometry3::from_parts(to.translation, UnitQuaternion::from_euler_angles(0.3, 0.2, 0.2));
    assert_eq!(moved(&plane, &from, &turned), f64::INFINITY);
    assert_eq!(moved(&ball, &from, &from), 0.0);
}

/// A placement as a frame gives it: origin, rotation matrix row by row.
fn placement(p: &Isometry3<f64>) -> ([f64; 3], [[f64; 3]; 3]) {
    let m = p.rotation.to_rotation_matrix().into_inner();
    (
        p.translation.vector.into(),
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
    )
}

#[test]
fn a_body_s_box_never_moves_farther_than_its_placements_say() {
    // A box held off the body's origin, turned in the body's frame.
    let h = Vector3::new(0.1, 0.05, 0.2);
    let local = Isometry3::from_parts(
        Translation3::new(0.3, -0.1, 0.05),
        UnitQuaternion::from_euler_angles(0.4, -0.2, 1.1),
    );
    let reach = reach_from_origin(&Bound::Cuboid(h), &local);
    assert!((reach - ((local.translation.vector.norm()) + h.norm())).abs() < 1e-15);
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|i| {
            let s = |bit: usize, v: f64| if i & bit == 0 { -v } else { v };
            local * Point3::new(s(1, h.x), s(2, h.y), s(4, h.z))
        })
        .collect();
    let mut loosest: f64 = 1.0;
    for (from, to) in poses() {
        let ((o0, r0), (o1, r1)) = (placement(&from), placement(&to));
        let (translation, turn) = body_moved(&o0, &r0, &o1, &r1);
        let bound_says = translation + reach * turn;
        let most = corners.iter().map(|p| (to * p - from * p).norm()).fold(0.0, f64::max);
        assert!(bound_says >= most, "{bound_says} below the corners' {most}");
        if most > 1e-6 {
            loosest = loosest.max(bound_says / most);
        }
    }
    // The triangle inequality and the reach's sphere: 2.1× the corners' motion at most here.
    assert!(loosest < 4.0, "the bound is {loosest}× the corners' motion");
}

#[test]
fn a_half_space_reaches_without_bound() {
    let plane = Bound::HalfSpace(Vector3::z());
    assert_eq!(reach_from_origin(&plane, &Isometry3::identity()), f64::INFINITY);
}
