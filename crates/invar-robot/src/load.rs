//! URDF → [`Robot`]: parsing with `urdf-rs`, then every check the rest of Invar relies on.

use crate::description::{
    Geometry, Inertial, Joint, JointKind, JointLimits, Link, Mimic, Robot, Shape, UnresolvedMesh,
};
use crate::error::RobotError;
use crate::resolve::resolve_resource;
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

impl Robot {
    /// Reads and checks a URDF file. Relative and `package://` mesh paths resolve against it.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Robot, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Robot::from_urdf_str(&text, Some(path))
    }

    /// Parses and checks URDF text. `source` (the file it came from) names errors and anchors
    /// relative resource paths; without it they resolve against the working directory.
    pub fn from_urdf_str(text: &str, source: Option<&Path>) -> Result<Robot, RobotError> {
        let origin = source.map_or_else(|| "<string>".to_string(), |p| p.display().to_string());
        let parsed = urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
            origin: origin.clone(),
            message: e.to_string(),
        })?;
        Loader {
            origin,
            base: source.and_then(Path::parent).map(Path::to_path_buf),
            joint_lines: joint_lines(text),
        }
        .build(parsed, source.map(Path::to_path_buf))
    }
}

/// True for finite numbers ≥ 0 (false for NaN).
fn finite_non_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

/// Largest length a description may hold (m): origins, shape sizes. Beyond it a value is a typo
/// or an attack, and its squares overflow the model's arithmetic.
pub const MAX_LENGTH: f64 = 1e3;
/// Largest angle in an origin's rpy (rad).
pub const MAX_ANGLE: f64 = 1e3;
/// Largest link mass (kg) and inertia entry (kg·m²).
pub const MAX_MASS: f64 = 1e6;
/// Largest joint limit (rad or m), effort (N·m or N), velocity, damping and friction.
pub const MAX_LIMIT: f64 = 1e9;

struct Loader {
    origin: String,
    base: Option<PathBuf>,
    /// The line of each `<joint name="…">` in the text.
    joint_lines: HashMap<String, usize>,
}

/// The 1-based line of every `<joint … name="NAME"` element in URDF `text` (the first, for a
/// name given twice; `<joint>` inside `<transmission>` has no `type` and is not a joint element
/// of the tree, but naming the same joint it comes after the real one).
fn joint_lines(text: &str) -> HashMap<String, usize> {
    let mut out = HashMap::new();
    let mut from = 0;
    while let Some(i) = text[from..].find("<joint") {
        let start = from + i;
        from = start + 6;
        let Some(end) = text[start..].find('>') else { break };
        let tag = &text[start..start + end];
        let name = ["name=\"", "name='"].iter().find_map(|q| {
            let k = tag.find(q)? + q.len();
            let close = tag[k..].find(['"', '\''])?;
            Some(tag[k..k + close].to_string())
        });
        if let Some(name) = name {
            let line = text[..start].matches('\n').count() + 1;
            out.entry(name).or_insert(line);
        }
    }
    out
}

impl Loader {
    fn build(&self, urdf: urdf_rs::Robot, source: Option<PathBuf>) -> Result<Robot, RobotError> {
        let o = || self.origin.clone();
        let mut link_ids = HashMap::new();
        for (i, l) in urdf.links.iter().enumerate() {
            if link_ids.insert(l.name.as_str(), i).is_some() {
                return Err(RobotError::DuplicateLink {
                    origin: o(),
                    link: l.name.clone(),
                });
            }
        }
        let mut joint_names = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; urdf.links.len()];
        for (ji, j) in urdf.joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ji).is_some() {
                return Err(RobotError::DuplicateJoint {
                    origin: o(),
                    joint: j.name.clone(),
                });
            }
            let find = |name: &str, role| {
                link_ids.get(name).copied().ok_or_else(|| RobotError::UnknownLink {
                    origin: o(),
                    joint: j.name.clone(),
                    role,
                    link: name.to_string(),
                })
            };
            find(&j.parent.link, "parent")?;
            let child = find(&j.child.link, "child")?;
            if let Some(prev) = parent_of[child] {
                return Err(RobotError::MultipleParents {
                    origin: o(),
                    link: j.child.link.clone(),
                    first: urdf.joints[prev].name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_of[child] = Some(ji);
        }
        let roots: Vec<usize> = (0..urdf.links.len()).filter(|&i| parent_of[i].is_none()).collect();
        if roots.len() != 1 {
            if roots.is_empty() && !urdf.links.is_empty() {
                return Err(RobotError::Cycle {
                    origin: o(),
                    link: urdf.links[0].name.clone(),
                });
            }
            return Err(RobotError::Roots {
                origin: o(),
                found: roots.iter().map(|&i| urdf.links[i].name.clone()).collect(),
            });
        }
        // Breadth-first from the root gives tree order; links never reached sit on a cycle.
        // Children listed once per parent, so that the walk is linear in the links.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
        for j in &urdf.joints {
            children[link_ids[j.parent.link.as_str()]].push(link_ids[j.child.link.as_str()]);
        }
        let mut order = vec![roots[0]];
        let mut k = 0;
        while k < order.len() {
            order.extend_from_slice(&children[order[k]]);
            k += 1;
        }
        if order.len() != urdf.links.len() {
            let mut reached = vec![false; urdf.links.len()];
            for &i in &order {
                reached[i] = true;
            }
            let unreached = reached.iter().position(|r| !r).unwrap_or(0);
            return Err(RobotError::Cycle {
                origin: o(),
                link: urdf.links[unreached].name.clone(),
            });
        }
        let mut new_index = vec![0; urdf.links.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }

        let mut links = Vec::with_capacity(order.len());
        let mut joints = Vec::with_capacity(urdf.joints.len());
        for &old in &order {
            let l = &urdf.links[old];
            let parent_joint = match parent_of[old] {
                Some(ji) => {
                    let j = &urdf.joints[ji];
                    joints.push(self.joint(j, new_index[link_ids[j.parent.link.as_str()]], new_index[old])?);
                    Some(joints.len() - 1)
                }
                None => None,
            };
            links.push(self.link(l, parent_joint)?);
        }
        Ok(Robot {
            name: urdf.name,
            links,
            joints,
            source,
        })
    }

    fn pose(&self, p: &urdf_rs::Pose, element: &str) -> Result<Isometry3<f64>, RobotError> {
        let v = p.xyz.0.iter().chain(p.rpy.0.iter());
        if v.clone().any(|x| !x.is_finite()) {
            return Err(self.bad(element, "origin has a non-finite value".into()));
        }
        if let Some(x) = p.xyz.0.iter().find(|x| x.abs() > MAX_LENGTH) {
            return Err(self.bad(element, format!("origin xyz {x:e} is beyond ±{MAX_LENGTH} m")));
        }
        if let Some(x) = p.rpy.0.iter().find(|x| x.abs() > MAX_ANGLE) {
            return Err(self.bad(element, format!("origin rpy {x:e} is beyond ±{MAX_ANGLE} rad")));
        }
        let [x, y, z] = p.xyz.0;
        let [r, pi, ya] = p.rpy.0;
        Ok(Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, pi, ya),
        ))
    }

    fn bad(&self, element: &str, reason: String) -> RobotError {
        RobotError::BadValue {
            origin: self.origin.clone(),
            element: element.to_string(),
            reason,
        }
    }

    fn joint(&self, j: &urdf_rs::Joint, parent: usize, child: usize) -> Result<Joint, RobotError> {
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(RobotError::UnsupportedJoint {
                    origin: self.origin.clone(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        let element = format!("joint `{}`", j.name);
        let origin = self.pose(&j.origin, &element)?;
        let a = Vector3::from(j.axis.xyz.0);
        let axis = if kind.is_movable() {
            if !a.iter().all(|x| x.is_finite()) || a.norm() < 1e-12 {
                return Err(RobotError::BadAxis {
                    origin: self.origin.clone(),
                    joint: j.name.clone(),
                    axis: j.axis.xyz.0,
                });
            }
            Unit::new_normalize(a)
        } else {
            Vector3::x_axis()
        };
        let bad_limits = |reason: &str| RobotError::BadLimits {
            origin: self.origin.clone(),
            joint: j.name.clone(),
            reason: reason.to_string(),
        };
        let l = &j.limit;
        let (lower, upper) = match kind {
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (l.lower, l.upper),
        };
        if lower.is_nan() || upper.is_nan() || lower > upper {
            return Err(bad_limits(&format!("lower {lower} > upper {upper}")));
        }
        if !finite_non_negative(l.effort) || !finite_non_negative(l.velocity) {
            return Err(bad_limits(&format!(
                "effort {} and velocity {} must be non-negative",
                l.effort, l.velocity
            )));
        }
        let beyond = |x: f64| x.is_finite() && x.abs() > MAX_LIMIT;
        if [lower, upper, l.effort, l.velocity].into_iter().any(beyond) {
            return Err(bad_limits(&format!(
                "lower {lower:e}, upper {upper:e}, effort {:e}, velocity {:e}: each within ±{MAX_LIMIT:e}",
                l.effort, l.velocity
            )));
        }
        if kind != JointKind::Continuous && kind != JointKind::Fixed && !(lower.is_finite() && upper.is_finite()) {
            return Err(bad_limits(&format!("lower {lower} and upper {upper} must be finite")));
        }
        let mimic = match &j.mimic {
            Some(m) => {
                let (multiplier, offset) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                if !(multiplier.is_finite() && offset.is_finite() && multiplier.abs().max(offset.abs()) <= MAX_LIMIT) {
                    return Err(self.bad(
                        &element,
                        format!("<mimic> multiplier {multiplier} and offset {offset} must be finite"),
                    ));
                }
                Some(Mimic {
                    joint: m.joint.clone(),
                    multiplier,
                    offset,
                })
            }
            None => None,
        };
        let (damping, friction) = j.dynamics.as_ref().map_or((0.0, 0.0), |d| (d.damping, d.friction));
        if !finite_non_negative(damping) || !finite_non_negative(friction) || damping.max(friction) > MAX_LIMIT {
            return Err(self.bad(
                &element,
                format!("<dynamics> damping {damping} and friction {friction} must be finite and non-negative"),
            ));
        }
        Ok(Joint {
            name: j.name.clone(),
            kind,
            parent,
            child,
            origin,
            axis,
            limits: JointLimits {
                lower,
                upper,
                effort: l.effort,
                velocity: l.velocity,
            },
            damping,
            friction,
            mimic,
            line: self.joint_lines.get(&j.name).copied(),
        })
    }

    fn link(&self, l: &urdf_rs::Link, parent_joint: Option<usize>) -> Result<Link, RobotError> {
        let inertial = self.inertial(l)?;
        let mut visuals = Vec::with_capacity(l.visual.len());
        for (i, v) in l.visual.iter().enumerate() {
            let element = format!("link `{}` visual {i}", l.name);
            let color = v.material.as_ref().and_then(|m| m.color.as_ref()).map(|c| c.rgba.0);
            visuals.push(self.shape(&v.origin, &v.geometry, color, &element)?);
        }
        let mut collisions = Vec::with_capacity(l.collision.len());
        for (i, c) in l.collision.iter().enumerate() {
            let element = format!("link `{}` collision {i}", l.name);
            collisions.push(self.shape(&c.origin, &c.geometry, None, &element)?);
        }
        Ok(Link {
            name: l.name.clone(),
            inertial,
            visuals,
            collisions,
            parent_joint,
        })
    }

    fn inertial(&self, l: &urdf_rs::Link) -> Result<Option<Inertial>, RobotError> {
        let i = &l.inertial;
        let bad = |reason: String| RobotError::BadInertial {
            origin: self.origin.clone(),
            link: l.name.clone(),
            reason,
        };
        let m = i.mass.value;
        if !(0.0..=MAX_MASS).contains(&m) {
            return Err(bad(format!(
                "mass {m:e} must be finite, non-negative and at most {MAX_MASS:e} kg"
            )));
        }
        if m == 0.0 {
            return Ok(None);
        }
        let t = &i.inertia;
        let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
        if !local.iter().all(|x| x.is_finite()) {
            return Err(bad("inertia has a non-finite entry".into()));
        }
        if local.iter().any(|x| x.abs() > MAX_MASS) {
            return Err(bad(format!("an inertia entry is beyond ±{MAX_MASS:e} kg·m²")));
        }
        let ev = local.symmetric_eigenvalues();
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        let scale = a.abs().max(b.abs()).max(c.abs()).max(1e-300);
        if a.min(b).min(c) < -1e-12 * scale {
            return Err(bad(format!(
                "inertia is not positive semi-definite (eigenvalues {a:.3e}, {b:.3e}, {c:.3e})"
            )));
        }
        // Triangle inequality of principal moments (a physical body).
        let tol = 1e-9 * scale;
        if a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(bad(format!(
                "principal moments {a:.3e}, {b:.3e}, {c:.3e} violate the triangle inequality"
            )));
        }
        let frame = self.pose(&i.origin, &format!("link `{}` inertial", l.name))?;
        let r = frame.rotation.to_rotation_matrix();
        Ok(Some(Inertial {
            mass: m,
            com: frame.translation.vector,
            inertia: r.matrix() * local * r.matrix().transpose(),
        }))
    }

    fn shape(
        &self,
        origin: &urdf_rs::Pose,
        g: &urdf_rs::Geometry,
        color: Option<[f64; 4]>,
        element: &str,
    ) -> Result<Shape, RobotError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= MAX_LENGTH {
                Ok(v)
            } else {
                Err(self.bad(
                    element,
                    format!("{name} {v:e} must be positive and at most {MAX_LENGTH} m"),
                ))
            }
        };
        let geometry = match g {
            urdf_rs::Geometry::Box { size } => {
                let [x, y, z] = size.0;
                Geometry::Box {
                    size: Vector3::new(positive("box x", x)?, positive("box y", y)?, positive("box z", z)?),
                }
            }
            urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                radius: positive("radius", *radius)?,
                length: positive("length", *length)?,
            },
            urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                radius: positive("radius", *radius)?,
                length: positive("length", *length)?,
            },
            urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
                radius: positive("radius", *radius)?,
            },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let path = resolve_resource(filename, self.base.as_deref()).map_err(|reason| UnresolvedMesh {
                    origin: self.origin.to_string(),
                    uri: filename.clone(),
                    reason,
                });
                let s = scale.map_or([1.0; 3], |s| s.0);
                // A negative scale mirrors the mesh (left and right parts share one file).
                let nonzero = |name: &str, v: f64| {
                    if v.is_finite() && v != 0.0 && v.abs() <= MAX_LENGTH {
                        Ok(v)
                    } else {
                        Err(self.bad(
                            element,
                            format!("{name} {v:e} must be non-zero and at most {MAX_LENGTH} in magnitude"),
                        ))
                    }
                };
                Geometry::Mesh {
                    uri: filename.clone(),
                    path,
                    scale: Vector3::new(
                        nonzero("scale x", s[0])?,
                        nonzero("scale y", s[1])?,
                        nonzero("scale z", s[2])?,
                    ),
                }
            }
        };
        Ok(Shape {
            origin: self.pose(origin, element)?,
            geometry,
            color,
        })
    }
}
