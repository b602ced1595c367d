//! Obstacles from their scene entries: motions (constant velocity, spline) against their
//! closed forms, a mesh obstacle as its convex hull, and refusals that name their key.

use invar_geometry::parry::shape::SharedShape;
use invar_geometry::{Obstacle, ObstacleSpec, closest};
use nalgebra::{Isometry3, Vector3};
use std::path::Path;

fn spec(toml_text: &str) -> ObstacleSpec {
    toml::from_str(toml_text).unwrap()
}

fn build(toml_text: &str) -> Result<Obstacle, invar_geometry::GeometryError> {
    let dir =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/example-robot-data/robots/panda_description/urdf");
    Obstacle::new(&spec(toml_text), 0, &dir)
}

#[test]
fn a_constant_velocity_and_a_spline_move_as_they_say() {
    let o = build(
        "name = \"b\"\nshape = \"sphere\"\nradius = 0.1\nposition = [1.0, 2.0, 3.0]\nvelocity = [0.5, 0.0, -0.25]",
    )
    .unwrap();
    let (pose, v, a) = o.at(2.0);
    assert!((pose.translation.vector - Vector3::new(2.0, 2.0, 2.5)).norm() < 1e-12);
    assert_eq!((v, a), (Vector3::new(0.5, 0.0, -0.25), Vector3::zeros()));

    let o = build("name = \"s\"\nshape = \"box\"\nsize = [0.1, 0.1, 0.1]\nwaypoints = [[0.0, 0.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0]]").unwrap();
    // A clamped cubic from rest to rest over 2 s: x(t) = 3(t/2)² − 2(t/2)³.
    for t in [0.25, 1.0, 1.6] {
        let s = t / 2.0;
        let (pose, v, a) = o.at(t);
        assert!(
            (pose.translation.x - (3.0 * s * s - 2.0 * s * s * s)).abs() < 1e-12,
            "x at {t}"
        );
        assert!((v.x - (6.0 * s - 6.0 * s * s) / 2.0).abs() < 1e-12, "v at {t}");
        assert!((a.x - (6.0 - 12.0 * s) / 4.0).abs() < 1e-12, "a at {t}");
    }
    // At rest at its ends.
    assert_eq!(o.at(5.0).1, Vector3::zeros());
    assert!((o.at(5.0).0.translation.x - 1.0).abs() < 1e-12);
}

#[test]
fn a_mesh_obstacle_is_its_convex_hull() {
    let o = build("name = \"m\"\nshape = \"mesh\"\nfile = \"../meshes/collision/link0.stl\"").unwrap();
    let hull = o.shape.as_convex_polyhedron().expect("a convex hull");
    assert!(hull.points().len() > 10);
    // A ball 1 m above the hull's highest point: no closer than 1 m less its radius, and not
    // much farther (the top is about under it).
    let top = hull.points().iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let ball = SharedShape::ball(0.01);
    let above = Isometry3::translation(0.0, 0.0, top + 1.0);
    let w = closest(&*ball.0, &above, &*o.shape.0, &o.pose, 10.0).unwrap();
    assert!(w.distance >= 0.99 - 1e-9 && w.distance < 0.99 + 1e-2, "{}", w.distance);
}

#[test]
fn refusals_name_their_key() {
    let e = build("name = \"b\"\nshape = \"sphere\"").err().unwrap();
    assert_eq!(e.key, ["obstacles", "0", "shape"]);
    assert!(e.message.contains("needs `radius`"));
    let e = build("name = \"b\"\nshape = \"box\"\nsize = [0.1, 0.0, 0.1]")
        .err()
        .unwrap();
    assert_eq!(e.key.last().map(String::as_str), Some("size"));
    let e = build("name = \"b\"\nshape = \"sphere\"\nradius = 0.1\nvelocity = [1.0, 0.0, 0.0]\nwaypoints = [[0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]]").err().unwrap();
    assert!(e.message.contains("not both"));
    let e = build("name = \"h\"\nshape = \"halfspace\"\nnormal = [0.0, 0.0, 1.0]\nvelocity = [1.0, 0.0, 0.0]")
        .err()
        .unwrap();
    assert!(e.message.contains("does not move"));
    let e = build("name = \"m\"\nshape = \"mesh\"\nfile = \"nowhere.stl\"")
        .err()
        .unwrap();
    assert_eq!(e.key.last().map(String::as_str), Some("file"));
    let e = build("name = \"b\"\nshape = \"sphere\"\nradius = 0.1\nsize = [1.0, 1.0, 1.0]")
        .err()
        .unwrap();
    assert!(e.message.contains("a sphere has no `size`"), "{}", e.message);
}
