//! Construction of a [`Model`] from a robot description, with optional parameter perturbation.

use crate::MAX_DOF;
use invar_robot::{JointLimits, Robot, RobotError, SerialChain};
use nalgebra::{Isometry3, Matrix3, Vector3};

/// Why a model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The robot is not a usable serial chain.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// An option that does not fit the robot.
    #[error("model option `{option}`: {reason}")]
    Option {
        /// The option's name.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// Options for building a [`Model`]: armature, gravity, and deliberate model error.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOptions {
    /// Gravity in the world frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Per-joint reflected rotor inertia added to the diagonal of M (kg·m² or kg); empty = zero.
    pub armature: Vec<f64>,
    /// Factor on every link mass and, with it, its rotational inertia (a density change; 1 = exact).
    pub mass_scale: f64,
    /// Extra factor on every link's rotational inertia about its centre of mass (1 = exact).
    pub inertia_scale: f64,
    /// Per-link mass factors by link name, applied on top of `mass_scale`.
    pub link_mass_scale: Vec<(String, f64)>,
    /// Factor on the joint damping taken from the URDF (1 = exact).
    pub damping_scale: f64,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            gravity: Vector3::from(crate::GRAVITY),
            armature: Vec::new(),
            mass_scale: 1.0,
            inertia_scale: 1.0,
            link_mass_scale: Vec::new(),
            damping_scale: 1.0,
        }
    }
}

/// Mass properties of one moving body, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Body {
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, body frame.
    pub inertia: Matrix3<f64>,
}

impl Body {
    const ZERO: Body = Body {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };
}

/// A serial robot as the controller knows it: fixed-capacity arrays, no allocation after `new`.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) n: usize,
    pub(crate) prismatic: [bool; MAX_DOF],
    /// Joint k's frame in body k's frame (body 0 = world-fixed base).
    pub(crate) origin: [Isometry3<f64>; MAX_DOF],
    /// Joint k's unit axis in its own frame.
    pub(crate) axis: [Vector3<f64>; MAX_DOF],
    /// Body k + 1, moved by joint k.
    pub(crate) body: [Body; MAX_DOF],
    /// Tool point in the last body's frame.
    pub(crate) tool: Vector3<f64>,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) armature: [f64; MAX_DOF],
    pub(crate) damping: [f64; MAX_DOF],
    pub(crate) friction: [f64; MAX_DOF],
    pub(crate) limits: [JointLimits; MAX_DOF],
    joint_names: Vec<String>,
    tool_frame: String,
}

impl Model {
    /// Builds the model of the chain from the root to `tool_link` (deepest leaf when `None`).
    pub fn new(robot: &Robot, tool_link: Option<&str>, options: &ModelOptions) -> Result<Model, ModelError> {
        let chain = robot.serial_chain(tool_link)?;
        Model::from_chain(robot, &chain, options)
    }

    /// Builds the model of an already extracted chain.
    pub fn from_chain(robot: &Robot, chain: &SerialChain, options: &ModelOptions) -> Result<Model, ModelError> {
        let n = chain.dof();
        let opt_err = |option, reason: String| ModelError::Option { option, reason };
        if !options.armature.is_empty() && options.armature.len() != n {
            return Err(opt_err(
                "armature",
                format!("has {} entries for {n} joints", options.armature.len()),
            ));
        }
        if options.armature.iter().any(|a| !(a.is_finite() && *a >= 0.0)) {
            return Err(opt_err("armature", "entries must be finite and non-negative".into()));
        }
        for (name, s) in [
            ("mass_scale", options.mass_scale),
            ("inertia_scale", options.inertia_scale),
            ("damping_scale", options.damping_scale),
        ] {
            if !(s.is_finite() && s >= 0.0) {
                return Err(opt_err(name, format!("{s} must be finite and non-negative")));
            }
        }
        if !options.gravity.iter().all(|g| g.is_finite()) {
            return Err(opt_err("gravity", "must be finite".into()));
        }
        for (name, s) in &options.link_mass_scale {
            if robot.link_index(name).is_none() {
                return Err(opt_err("link_mass_scale", format!("no link named `{name}`")));
            }
            if !(s.is_finite() && *s >= 0.0) {
                return Err(opt_err(
                    "link_mass_scale",
                    format!("factor {s} for `{name}` must be finite and non-negative"),
                ));
            }
        }
        let unlimited = JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
        };
        let mut m = Model {
            n,
            prismatic: [false; MAX_DOF],
            origin: [Isometry3::identity(); MAX_DOF],
            axis: [Vector3::x(); MAX_DOF],
            body: [Body::ZERO; MAX_DOF],
            tool: chain.tool.translation.vector,
            gravity: options.gravity,
            armature: [0.0; MAX_DOF],
            damping: [0.0; MAX_DOF],
            friction: [0.0; MAX_DOF],
            limits: [unlimited; MAX_DOF],
            joint_names: Vec::with_capacity(n),
            tool_frame: robot.links[chain.tool_link].name.clone(),
        };
        for (k, &ji) in chain.joints.iter().enumerate() {
            let j = &robot.joints[ji];
            m.prismatic[k] = !j.kind.is_rotational();
            m.origin[k] = chain.joint_origins[k];
            m.axis[k] = j.axis.into_inner();
            m.armature[k] = options.armature.get(k).copied().unwrap_or(0.0);
            m.damping[k] = j.damping * options.damping_scale;
            m.friction[k] = j.friction;
            m.limits[k] = j.limits;
            m.joint_names.push(j.name.clone());
        }
        let scale = |l: usize| {
            let name = &robot.links[l].name;
            options.mass_scale
                * options
                    .link_mass_scale
                    .iter()
                    .filter(|(n, _)| n == name)
                    .map(|(_, s)| *s)
                    .product::<f64>()
        };
        for k in 0..n {
            if let Some(i) = chain.body_inertial(robot, k + 1, scale) {
                m.body[k] = Body {
                    mass: i.mass,
                    com: i.com,
                    inertia: i.inertia * options.inertia_scale,
                };
            }
        }
        Ok(m)
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Names of the movable joints, root to tool.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Name of the link whose origin is the tool point.
    pub fn tool_frame(&self) -> &str {
        &self.tool_frame
    }

    /// Joint limits, root to tool.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits[..self.n]
    }

    /// Viscous joint damping the model assumes (N·m·s/rad).
    pub fn damping(&self) -> &[f64] {
        &self.damping[..self.n]
    }

    /// Dry joint friction the model assumes (N·m).
    pub fn friction(&self) -> &[f64] {
        &self.friction[..self.n]
    }

    /// Armature added to M's diagonal.
    pub fn armature(&self) -> &[f64] {
        &self.armature[..self.n]
    }

    /// Gravity in the world frame.
    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Mass of moving body `k` (moved by joint `k`), after perturbation.
    pub fn body_mass(&self, k: usize) -> f64 {
        self.body[k].mass
    }
}
