//! `[[obstacles]]` in a scene: a named convex shape with a pose and a motion.
//!
//! ```toml
//! [[obstacles]]
//! name = "box"
//! shape = "box"                 # box, sphere, capsule, cylinder, halfspace, mesh
//! size = [0.2, 0.2, 0.3]        # box: full edge lengths (m)
//! position = [0.5, 0.0, 0.15]   # m (default 0)
//! rpy = [0.0, 0.0, 0.3]         # rad, roll-pitch-yaw as in URDF (default 0)
//! # velocity = [0.0, 0.5, 0.0]  # m/s, a constant velocity; or
//! # waypoints = [[0.0, 0.5, -0.4, 0.3], [2.0, 0.5, 0.4, 0.3]]   # [t (s), x, y, z (m)]
//! ```
//!
//! Sphere: `radius`; capsule and cylinder: `radius` and `length` along their z axis; halfspace:
//! `normal` (outward, the free side; the solid is n·(x − position) ≤ 0); mesh: `file` (STL,
//! OBJ or COLLADA, relative to the scene) and `scale`, used as its convex hull.

use crate::error::GeometryError;
use crate::motion::Motion;
use invar_spline::Path3;
use nalgebra::{Isometry3, Unit, Vector3};
use parry3d_f64::shape::SharedShape;
use std::path::Path;

/// The largest size or distance an obstacle may have (m), as for a robot's own lengths: beyond
/// it a value is a typo, and its squares overflow the distance queries.
const MAX_LENGTH: f64 = invar_robot::MAX_LENGTH;

/// An `[[obstacles]]` entry as written.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Its name (rows and the report use it).
    pub name: String,
    /// `box`, `sphere`, `capsule`, `cylinder`, `halfspace` or `mesh`.
    pub shape: String,
    /// Box edge lengths (m).
    pub size: Option<[f64; 3]>,
    /// Sphere, capsule or cylinder radius (m).
    pub radius: Option<f64>,
    /// Capsule or cylinder length along z (m; a capsule's without its caps).
    pub length: Option<f64>,
    /// Half-space outward normal.
    pub normal: Option<[f64; 3]>,
    /// Mesh file, relative to the scene.
    pub file: Option<String>,
    /// Mesh scale per axis (default 1).
    pub scale: Option<[f64; 3]>,
    /// Position (m) at t = 0 (with `waypoints`: leave it out, the first waypoint is it).
    pub position: Option<[f64; 3]>,
    /// Orientation, roll-pitch-yaw (rad).
    pub rpy: Option<[f64; 3]>,
    /// Constant velocity (m/s).
    pub velocity: Option<[f64; 3]>,
    /// Timed waypoints `[t, x, y, z]` of a clamped spline (s, m).
    pub waypoints: Option<Vec<[f64; 4]>>,
}

/// An obstacle ready for queries.
#[derive(Clone)]
pub struct Obstacle {
    /// Its name.
    pub name: String,
    /// The shape, in its own frame.
    pub shape: SharedShape,
    /// Its pose at t = 0 (for a spline, the rotation only; the position comes from the path).
    pub pose: Isometry3<f64>,
    /// How it moves.
    pub motion: Motion,
    /// Whether it is a half-space (unbounded: drawn as a large square).
    pub halfspace: bool,
    /// Its bounding sphere (or half-space), for skipping far pairs.
    pub bound: crate::Bound,
    /// Its form for the fast queries ([`crate::closest_convex`]).
    pub convex: Option<crate::Convex>,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("pose", &self.pose)
            .field("motion", &self.motion)
            .finish()
    }
}

fn finite_positive(v: Option<f64>, i: usize, key: &str, shape: &str) -> Result<f64, GeometryError> {
    match v {
        None => Err(GeometryError::obstacle(
            i,
            "shape",
            format!("a {shape} needs `{key}` (m, positive)"),
        )),
        Some(v) if v.is_finite() && v > 0.0 => Ok(v),
        Some(v) => Err(GeometryError::obstacle(
            i,
            key,
            format!("{v} must be positive and finite (m)"),
        )),
    }
}

/// Obstacle `i`'s shape (a mesh file relative to `scene_dir`), its pose in the obstacle's own
/// frame and whether it is a half-space; a key its shape does not take is an error.
fn shape_of(
    spec: &ObstacleSpec,
    i: usize,
    scene_dir: &Path,
) -> Result<(SharedShape, Isometry3<f64>, bool), GeometryError> {
    let err = |key: &str, m: String| GeometryError::obstacle(i, key, m);
    let unused = |keys: &[(&str, bool)]| -> Result<(), GeometryError> {
        match keys.iter().find(|(_, given)| *given) {
            Some((k, _)) => Err(err(k, format!("a {} has no `{k}`", spec.shape))),
            None => Ok(()),
        }
    };
    let (s, r, l, n, f) = (
        spec.size.is_some(),
        spec.radius.is_some(),
        spec.length.is_some(),
        spec.normal.is_some(),
        spec.file.is_some() || spec.scale.is_some(),
    );
    let mut local = Isometry3::identity();
    let mut halfspace = false;
    let shape = match spec.shape.as_str() {
        "box" => {
            unused(&[("radius", r), ("length", l), ("normal", n), ("file", f)])?;
            let size = spec
                .size
                .ok_or_else(|| err("shape", "a box needs `size` = [x, y, z] (m)".into()))?;
            if size.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(err(
                    "size",
                    format!("{size:?}: every edge must be positive and finite (m)"),
                ));
            }
            SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0)
        }
        "sphere" => {
            unused(&[("size", s), ("length", l), ("normal", n), ("file", f)])?;
            SharedShape::ball(finite_positive(spec.radius, i, "radius", "sphere")?)
        }
        "capsule" | "cylinder" => {
            unused(&[("size", s), ("normal", n), ("file", f)])?;
            let radius = finite_positive(spec.radius, i, "radius", &spec.shape)?;
            let length = finite_positive(spec.length, i, "length", &spec.shape)?;
            if spec.shape == "capsule" {
                SharedShape::capsule_z(length / 2.0, radius)
            } else {
                let (shape, turn) = crate::shape_for(&invar_robot::Geometry::Cylinder { radius, length })
                    .map_err(|m| err("shape", m.to_string()))?;
                local = turn;
                shape
            }
        }
        "halfspace" => {
            unused(&[("size", s), ("radius", r), ("length", l), ("file", f)])?;
            let nv = spec
                .normal
                .ok_or_else(|| err("shape", "a halfspace needs `normal` = [x, y, z] (outward)".into()))?;
            let v = Vector3::from(nv);
            if !(v.iter().all(|x| x.is_finite()) && v.norm() > 0.0) {
                return Err(err("normal", format!("{nv:?} must be a non-zero finite vector")));
            }
            halfspace = true;
            SharedShape::halfspace(crate::vec_to_parry(&Unit::new_normalize(v)))
        }
        "mesh" => {
            unused(&[("size", s), ("radius", r), ("length", l), ("normal", n)])?;
            let file = spec
                .file
                .as_ref()
                .ok_or_else(|| err("shape", "a mesh needs `file` (STL, OBJ or COLLADA)".into()))?;
            let scale = Vector3::from(spec.scale.unwrap_or([1.0; 3]));
            if !scale.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= MAX_LENGTH) {
                return Err(err(
                    "scale",
                    format!("{scale:?}: must be positive and at most {MAX_LENGTH}"),
                ));
            }
            let g = invar_robot::Geometry::Mesh {
                uri: file.clone(),
                path: Ok(scene_dir.join(file)),
                scale,
            };
            crate::shape_for(&g).map_err(|m| err("file", m.to_string()))?.0
        }
        other => {
            return Err(err(
                "shape",
                format!("unknown shape `{other}`: expected box, sphere, capsule, cylinder, halfspace or mesh"),
            ));
        }
    };
    Ok((shape, local, halfspace))
}

/// Obstacle `i`'s motion: fixed, a constant velocity or a spline through waypoints (a
/// half-space does not move).
fn motion_of(spec: &ObstacleSpec, i: usize, halfspace: bool) -> Result<Motion, GeometryError> {
    let err = |key: &str, m: String| GeometryError::obstacle(i, key, m);
    let motion = match (&spec.velocity, &spec.waypoints) {
        (Some(_), Some(_)) => return Err(err("waypoints", "give `velocity` or `waypoints`, not both".into())),
        (Some(v), None) => Motion::Velocity(Vector3::from(finite3(i, "velocity", Some(*v))?)),
        (None, Some(w)) => {
            if spec.position.is_some() {
                return Err(err(
                    "position",
                    "with `waypoints` the first waypoint is the position".into(),
                ));
            }
            if halfspace {
                return Err(err("waypoints", "a halfspace does not move".into()));
            }
            Motion::Spline(Path3::through(w).map_err(|m| err("waypoints", m.to_string()))?)
        }
        (None, None) => Motion::Fixed,
    };
    if halfspace && spec.velocity.is_some() {
        return Err(err("velocity", "a halfspace does not move".into()));
    }
    Ok(motion)
}

/// A 3-vector key of obstacle `i` (default zeros), finite and within ±1000.
fn finite3(i: usize, key: &str, v: Option<[f64; 3]>) -> Result<[f64; 3], GeometryError> {
    let v = v.unwrap_or([0.0; 3]);
    if v.iter().all(|x| x.is_finite() && x.abs() <= 1e3) {
        Ok(v)
    } else {
        Err(GeometryError::obstacle(
            i,
            key,
            format!("{v:?} must be finite and within ±1000"),
        ))
    }
}

impl Obstacle {
    /// Builds obstacle `index` of the scene (`scene_dir` resolves a mesh file). Errors name
    /// the key.
    pub fn new(spec: &ObstacleSpec, index: usize, scene_dir: &Path) -> Result<Obstacle, GeometryError> {
        if spec.name.is_empty() {
            return Err(GeometryError::obstacle(index, "name", "must not be empty"));
        }
        let (shape, local, halfspace) = shape_of(spec, index, scene_dir)?;
        let motion = motion_of(spec, index, halfspace)?;
        let pose = invar_robot::pose(
            Some(finite3(index, "position", spec.position)?),
            Some(finite3(index, "rpy", spec.rpy)?),
        ) * local;
        Ok(Obstacle {
            name: spec.name.clone(),
            bound: crate::Bound::of(&*shape.0),
            convex: crate::Convex::of(&shape),
            shape,
            pose,
            motion,
            halfspace,
        })
    }

    /// The obstacle's pose, linear velocity and linear acceleration at time `t` (s).
    pub fn at(&self, t: f64) -> (Isometry3<f64>, Vector3<f64>, Vector3<f64>) {
        let [p, v, a] = self.motion.at(t);
        let mut pose = self.pose;
        if self.motion.absolute() {
            pose.translation.vector = p;
        } else {
            pose.translation.vector += p;
        }
        (pose, v, a)
    }
}
