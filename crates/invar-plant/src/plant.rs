//! The rapier multibody built from a [`SerialChain`], and its step.

use crate::convert::{pose_from_rapier, pose_to_rapier, vec_from_rapier, vec_to_rapier, x_to};
use crate::separation::{LOOKAHEAD, REACH_MARGIN, Separation};
use invar_robot::{Geometry, Joint, MAX_DOF, Robot, RobotError, SerialChain};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

/// Why a plant could not be built or set.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The robot is not a usable serial chain.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// An option that does not fit the robot.
    #[error("plant option `{option}`: {reason}")]
    Option {
        /// The option's name.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A collision shape the plant cannot represent.
    #[error("link `{link}`: {reason}")]
    Geometry {
        /// The link.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A state of the wrong size or with non-finite values.
    #[error("invalid state: {0}")]
    State(String),
}

/// How the plant is simulated.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantOptions {
    /// Step length (s).
    pub dt: f64,
    /// Gravity in the world frame (m/s²).
    pub gravity: Vector3<f64>,
    /// Per-joint reflected rotor inertia (kg·m²); empty = zero. Replaces rapier's default.
    pub armature: Vec<f64>,
    /// Per-joint viscous damping (N·m·s/rad); `None` = the URDF's `<dynamics damping>`.
    /// Always replaces rapier's default per-DoF damping of 0.1.
    pub damping: Option<Vec<f64>>,
    /// Per-joint dry friction (N·m); `None` = the URDF's `<dynamics friction>`.
    pub friction: Option<Vec<f64>>,
    /// Enforce the URDF position limits as hard stops.
    pub joint_limits: bool,
    /// rapier's `num_solver_iterations` (substeps of the TGS solver). 1 is exact enough for a
    /// contact-free chain; see the crate README for the measured trade-off.
    pub solver_iterations: usize,
    /// Step the multibody alone (`Multibody::step_unconstrained`, rapier's pipeline skipped)
    /// wherever that is the pipeline's step: inside the joints' stops and, among obstacles,
    /// while no link is within contact reach of one. Bit for bit the pipeline's run, except
    /// that in contact rapier's narrow phase may hold its pairs in another order (they entered
    /// it at other times), which can change the last bits. `false` runs the whole pipeline
    /// every step (for checking the two against each other).
    pub direct_steps: bool,
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            dt: 0.0005,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            armature: Vec::new(),
            damping: None,
            friction: None,
            joint_limits: true,
            solver_iterations: 1,
            direct_steps: true,
        }
    }
}

/// A saved [`Plant`] state (see [`Plant::state`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    q: [f64; MAX_DOF],
    qd: [f64; MAX_DOF],
    qdd: [f64; MAX_DOF],
    tau: [f64; MAX_DOF],
    tool_force: Vector3<f64>,
    time: f64,
    /// Each chain body's pose and velocity as rapier holds them after a step (integrated, not
    /// recomputed from the joint coordinates: the two differ in the last bits).
    bodies: [(Isometry3<f64>, Vector3<f64>, Vector3<f64>); MAX_DOF + 1],
}

/// The simulated robot.
pub struct Plant {
    world: PhysicsWorld,
    /// Rigid body of chain body b (0 = the fixed base).
    bodies: Vec<RigidBodyHandle>,
    /// Any joint handle of the multibody (to find it in the joint set).
    joint: MultibodyJointHandle,
    /// Multibody link id of body k + 1.
    link_ids: [usize; MAX_DOF],
    n: usize,
    prismatic: [bool; MAX_DOF],
    /// Joint k's axis in body k + 1's frame.
    axes: [Vector3<f64>; MAX_DOF],
    tool: Vector3<f64>,
    tau: [f64; MAX_DOF],
    tool_force: Vector3<f64>,
    q: [f64; MAX_DOF],
    qd: [f64; MAX_DOF],
    qdd: [f64; MAX_DOF],
    time: f64,
    link_body: Vec<(usize, Isometry3<f64>)>,
    link_names: Vec<String>,
    joint_names: Vec<String>,
    /// The scene's obstacles in the world (moving ones kinematic) and their motion.
    obstacles: Vec<(RigidBodyHandle, invar_geometry::Obstacle)>,
    /// The deepest penetration between a link and an obstacle after the last step (m; 0
    /// when touching, `None` without contact).
    penetration: Option<f64>,
    /// With obstacles: whether the links are out of contact reach of them.
    separation: Option<Separation>,
    /// rapier's last pipeline step left no contact point between a link and an obstacle, so
    /// that its narrow phase holds nothing a later step would take over (warm starts).
    contacts_clear: bool,
    /// Direct steps have moved the links and the obstacles since the last pipeline step
    /// without rapier's colliders and kinematic bodies ([`Plant::sync_colliders`]).
    colliders_stale: bool,
    /// Joint k's hard stops (±∞ without).
    stops: [(f64, f64); MAX_DOF],
    /// Whether a step may be the multibody's own: the options allow it (one solver iteration,
    /// no dry friction); contacts and joints at their stops are checked per step.
    direct: bool,
    /// Steps taken by the multibody alone.
    direct_count: u64,
    /// The world was changed from outside a step (built, state set or restored): the next step goes through the pipeline, which takes in such changes (world
    /// mass properties among them) before the direct step can follow it exactly.
    changed: bool,
    /// The last step was the multibody's own: the bodies' velocities are current for the next.
    last_direct: bool,
    /// rapier's constraint-only augmented mass was formed by the last step (always by a
    /// pipeline step; by a direct one only where rapier's energy guard may use it).
    constraint_mass_current: bool,
}

fn per_joint(option: &'static str, v: &[f64], n: usize) -> Result<(), PlantError> {
    if v.len() != n {
        return Err(PlantError::Option {
            option,
            reason: format!("has {} entries for {n} joints", v.len()),
        });
    }
    if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(PlantError::Option {
            option,
            reason: "entries must be finite and non-negative".into(),
        });
    }
    Ok(())
}

impl Plant {
    /// Builds the plant for the chain from the root to `tool_link` (deepest leaf when `None`).
    pub fn new(robot: &Robot, tool_link: Option<&str>, options: &PlantOptions) -> Result<Plant, PlantError> {
        let chain = robot.serial_chain(tool_link)?;
        Plant::from_chain(robot, &chain, options)
    }

    /// Builds the plant for an already extracted chain, at q = 0, q̇ = 0.
    pub fn from_chain(robot: &Robot, chain: &SerialChain, options: &PlantOptions) -> Result<Plant, PlantError> {
        let n = chain.dof();
        check_options(options, n)?;
        let joints: Vec<_> = chain.joints.iter().map(|&j| &robot.joints[j]).collect();
        let damping: Vec<f64> = match &options.damping {
            Some(d) => {
                per_joint("damping", d, n)?;
                d.clone()
            }
            None => joints.iter().map(|j| j.damping).collect(),
        };
        let friction: Vec<f64> = match &options.friction {
            Some(f) => {
                per_joint("friction", f, n)?;
                f.clone()
            }
            None => joints.iter().map(|j| j.friction).collect(),
        };

        let mut world = PhysicsWorld::new();
        world.gravity = vec_to_rapier(&options.gravity);
        world.integration_parameters.dt = options.dt;
        world.integration_parameters.num_solver_iterations = options.solver_iterations;
        // rapier's contact recycling keeps a pair's contacts, not recomputed, while the pair's
        // relative pose drifts less than 5 cm (2 cm without contacts): contacts that lag the
        // links and depend on the narrow phase's history. The plant recomputes them every step.
        world.integration_parameters.contact_recycling = false;

        let bodies = insert_bodies(&mut world, robot, chain)?;
        let Inserted {
            joint,
            axes,
            prismatic,
            stops,
        } = insert_joints(&mut world, &joints, chain, &bodies, options)?;
        let mut link_ids = [0; MAX_DOF];
        {
            let (mb, _) = world.multibody_joints.get_mut(joint).expect("just inserted");
            mb.set_self_contacts_enabled(false);
        }
        for k in 0..n {
            let link = world
                .multibody_joints
                .rigid_body_link(bodies[k + 1])
                .expect("every moving body is a multibody link");
            link_ids[k] = link.id;
        }
        let mut plant = Plant {
            world,
            bodies,
            joint,
            link_ids,
            n,
            prismatic,
            axes,
            tool: chain.tool.translation.vector,
            tau: [0.0; MAX_DOF],
            tool_force: Vector3::zeros(),
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            qdd: [0.0; MAX_DOF],
            time: 0.0,
            link_body: chain.link_body.clone(),
            link_names: robot.links.iter().map(|l| l.name.clone()).collect(),
            joint_names: joints.iter().map(|j| j.name.clone()).collect(),
            obstacles: Vec::new(),
            penetration: None,
            separation: None,
            contacts_clear: true,
            colliders_stale: false,
            stops,
            // Dry friction is a velocity constraint in rapier's solver at every step.
            direct: options.direct_steps && options.solver_iterations == 1 && friction.iter().all(|&f| f == 0.0),
            direct_count: 0,
            changed: true,
            last_direct: false,
            constraint_mass_current: false,
        };
        {
            let (mb, _) = plant.world.multibody_joints.get_mut(joint).expect("present");
            for k in 0..n {
                let a = mb.link(link_ids[k]).expect("link").assembly_id();
                mb.damping_mut()[a] = damping[k];
                mb.frictions_mut()[a] = friction[k];
                mb.armature_mut()[a] = options.armature.get(k).copied().unwrap_or(0.0);
            }
        }
        plant.set_state(&[0.0; MAX_DOF][..n], &[0.0; MAX_DOF][..n])?;
        Ok(plant)
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Step length (s).
    pub fn dt(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// Simulated time since construction (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Names of the movable joints, root to tool.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Joint positions.
    pub fn q(&self) -> &[f64] {
        &self.q[..self.n]
    }

    /// Joint velocities.
    pub fn qd(&self) -> &[f64] {
        &self.qd[..self.n]
    }

    /// Joint accelerations over the last step, (q̇ₖ₊₁ − q̇ₖ) / dt.
    pub fn qdd(&self) -> &[f64] {
        &self.qdd[..self.n]
    }

    /// Everything a step depends on: joint state, the last step's accelerations, the commanded
    /// torques and tool force, and the time. [`Plant::restore`] brings it back exactly.
    pub fn state(&self) -> PlantState {
        PlantState {
            q: self.q,
            qd: self.qd,
            qdd: self.qdd,
            tau: self.tau,
            tool_force: self.tool_force,
            time: self.time,
            bodies: std::array::from_fn(|b| match self.bodies.get(b) {
                Some(&h) => {
                    let rb = &self.world.bodies[h];
                    (
                        pose_from_rapier(rb.position()),
                        vec_from_rapier(rb.linvel()),
                        vec_from_rapier(rb.angvel()),
                    )
                }
                None => (Isometry3::identity(), Vector3::zeros(), Vector3::zeros()),
            }),
        }
    }

    /// Restores a [`Plant::state`] of this plant: the following steps repeat bit for bit.
    pub fn restore(&mut self, state: &PlantState) -> Result<(), PlantError> {
        let n = self.n;
        self.set_state(&state.q[..n], &state.qd[..n])?;
        for (b, &h) in self.bodies.iter().enumerate() {
            let (pose, v, w) = &state.bodies[b];
            let rb = &mut self.world.bodies[h];
            rb.set_position(pose_to_rapier(pose), false);
            rb.set_linvel(vec_to_rapier(v), false);
            rb.set_angvel(vec_to_rapier(w), false);
        }
        self.qdd = state.qdd;
        self.tau = state.tau;
        self.tool_force = state.tool_force;
        self.time = state.time;
        self.place_obstacles(self.time, false);
        Ok(())
    }

    /// Teleports the robot to (q, q̇), keeping torques and forces.
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), PlantError> {
        let n = self.n;
        if q.len() != n || qd.len() != n {
            return Err(PlantError::State(format!(
                "expected {n} positions and velocities, got {} and {}",
                q.len(),
                qd.len()
            )));
        }
        if q.iter().chain(qd).any(|x| !x.is_finite()) {
            return Err(PlantError::State("non-finite position or velocity".into()));
        }
        let (mb, _) = self.world.multibody_joints.get_mut(self.joint).expect("present");
        let ndofs = mb.ndofs();
        // rapier moves joints by displacements: coord + (q − coord) can miss q by an ulp, and a
        // second pass (now exact: the difference is representable) lands on q bit for bit, so
        // that restoring a saved state reproduces the run exactly.
        for _pass in 0..2 {
            let mut disp = [0.0; 64];
            for k in 0..n {
                let link = mb.link(self.link_ids[k]).expect("link");
                let a = link.assembly_id();
                let coord = link.joint().coords()[if self.prismatic[k] { 0 } else { 3 }];
                disp[a] = q[k] - coord;
            }
            mb.apply_displacements(&disp[..ndofs]);
        }
        for k in 0..n {
            let a = mb.link(self.link_ids[k]).expect("link").assembly_id();
            mb.generalized_velocity_mut()[a] = qd[k];
        }
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, false);
        self.read_state();
        self.qdd = [0.0; MAX_DOF];
        self.changed = true;
        Ok(())
    }

    fn read_state(&mut self) {
        let (mb, _) = self.world.multibody_joints.get(self.joint).expect("present");
        for k in 0..self.n {
            let link = mb.link(self.link_ids[k]).expect("link");
            self.q[k] = link.joint().coords()[if self.prismatic[k] { 0 } else { 3 }];
            self.qd[k] = mb.generalized_velocity()[link.assembly_id()];
        }
    }

    /// Joint torques (forces for prismatic joints) for the next steps, until set again.
    /// Entries beyond [`Plant::dof`] are ignored; missing ones are zero.
    pub fn set_torques(&mut self, tau: &[f64]) {
        self.tau = [0.0; MAX_DOF];
        for (t, v) in self.tau.iter_mut().zip(tau.iter().take(self.n)) {
            *t = *v;
        }
    }

    /// External force (N, world frame) at the tool point for the next steps, until set again.
    pub fn set_tool_force(&mut self, force: Vector3<f64>) {
        self.tool_force = force;
    }

    /// The external tool force currently applied.
    pub fn tool_force(&self) -> Vector3<f64> {
        self.tool_force
    }

    /// World pose of chain body `b` (0 = base, k + 1 = moved by joint k).
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        pose_from_rapier(self.world.bodies[self.bodies[b]].position())
    }

    /// World pose of link `l` (index into [`Robot::links`]).
    pub fn link_pose(&self, l: usize) -> Isometry3<f64> {
        let (b, pose) = self.link_body[l];
        self.body_pose(b) * pose
    }

    /// Names of all links, indexed as in [`Robot::links`].
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// World pose of the tool frame: the last body's orientation at the tool point.
    pub fn tool_pose(&self) -> Isometry3<f64> {
        self.body_pose(self.n) * nalgebra::Translation3::from(self.tool)
    }

    /// World position of the tool point.
    pub fn tool_position(&self) -> Vector3<f64> {
        (self.body_pose(self.n) * nalgebra::Point3::from(self.tool)).coords
    }

    /// Puts the scene's obstacles into the world, and the robot's collision shapes (`bodies`,
    /// massless, so that the dynamics do not change) with them: links then touch obstacles
    /// (never each other), and [`Plant::penetration`] reports the deepest contact. Without
    /// obstacles nothing is added (colliders cost time in every step). A moving obstacle is a
    /// kinematic body driven along its motion.
    pub fn add_obstacles(&mut self, bodies: &invar_geometry::BodyShapes, obstacles: &[invar_geometry::Obstacle]) {
        if obstacles.is_empty() {
            return;
        }
        const LINKS: Group = Group::GROUP_1;
        const OBSTACLES: Group = Group::GROUP_2;
        let links = InteractionGroups::new(LINKS, OBSTACLES, InteractionTestMode::And);
        let things = InteractionGroups::new(OBSTACLES, LINKS, InteractionTestMode::And);
        for (b, shapes) in bodies.bodies.iter().enumerate().take(self.bodies.len()) {
            for shape in shapes {
                let collider = ColliderBuilder::new(shape.shape.clone())
                    .position(pose_to_rapier(&shape.local))
                    .density(0.0)
                    .collision_groups(links);
                self.world.insert_collider(collider, Some(self.bodies[b]));
            }
        }
        let moving = |b: usize| b < self.bodies.len() && self.world.bodies[self.bodies[b]].is_dynamic();
        self.separation = Some(Separation::new(bodies, moving, obstacles));
        for o in obstacles {
            let (pose, _, _) = o.at(self.time);
            let builder = if o.motion.moves() {
                RigidBodyBuilder::kinematic_position_based()
            } else {
                RigidBodyBuilder::fixed()
            };
            let h = self.world.insert_body(builder.pose(pose_to_rapier(&pose)));
            let collider = ColliderBuilder::new(o.shape.clone()).collision_groups(things);
            self.world.insert_collider(collider, Some(h));
            self.obstacles.push((h, o.clone()));
        }
    }

    /// The deepest penetration between a link and an obstacle after the last step (m, ≥ 0),
    /// `None` when nothing touches.
    pub fn penetration(&self) -> Option<f64> {
        self.penetration
    }

    /// Places the moving obstacles at time `t`: now, or (`next`) as the target of the next step.
    fn place_obstacles(&mut self, t: f64, next: bool) {
        for (h, o) in &self.obstacles {
            if o.motion.moves() {
                let pose = pose_to_rapier(&o.at(t).0);
                let rb = &mut self.world.bodies[*h];
                if next {
                    rb.set_next_kinematic_position(pose);
                } else {
                    rb.set_position(pose, false);
                }
            }
        }
    }

    /// The deepest link–obstacle contact rapier found in the last step, and whether it found
    /// no contact point at all (within its prediction distance).
    fn contacts(&self) -> (Option<f64>, bool) {
        if self.obstacles.is_empty() {
            return (None, true);
        }
        let (mut deepest, mut clear): (Option<f64>, bool) = (None, true);
        for pair in self.world.narrow_phase.contact_pairs() {
            let active = pair.has_any_active_contact();
            for m in pair.manifolds() {
                clear &= m.points.is_empty();
                if !active {
                    continue;
                }
                for c in &m.points {
                    if c.dist <= 0.0 {
                        deepest = Some(deepest.map_or(-c.dist, |d: f64| d.max(-c.dist)));
                    }
                }
            }
        }
        (deepest, clear)
    }

    /// Nearer than this (m), a link and an obstacle may make a contact: rapier's prediction
    /// distance and [`REACH_MARGIN`].
    fn contact_reach(&self) -> f64 {
        self.world.integration_parameters.prediction_distance() + REACH_MARGIN
    }

    /// The chain bodies' poses as rapier holds them.
    fn body_poses(&self) -> [Isometry3<f64>; MAX_DOF + 1] {
        let mut poses = [Isometry3::identity(); MAX_DOF + 1];
        for (pose, &h) in poses.iter_mut().zip(&self.bodies) {
            *pose = pose_from_rapier(self.world.bodies[h].position());
        }
        poses
    }

    /// Before a pipeline step that follows direct ones: the moving obstacles where they are
    /// now, set from outside, so that rapier takes their velocity from where they are to where
    /// the step sends them. The links' colliders are where the last pipeline step left them,
    /// at least [`LOOKAHEAD`] beyond every obstacle's contact reach; rapier moves them to the
    /// links at the end of this step, as it always does. Its narrow phase finds no contact
    /// there, and none where the links are if they too are out of reach now (every shape moved
    /// less than [`LOOKAHEAD`] in the last step): then the step is the pipeline's bit for bit.
    /// Otherwise the colliders are put where the links are from outside (a collider at its
    /// body's pose times its pose on the body), which gives the same contacts, though rapier's
    /// narrow phase may then order them differently.
    fn sync_colliders(&mut self) {
        for (h, o) in &self.obstacles {
            if o.motion.moves() {
                let pose = pose_to_rapier(&o.at(self.time).0);
                self.world.bodies[*h].set_position(pose, true);
            }
        }
        self.colliders_stale = false;
        let (reach, poses) = (self.contact_reach(), self.body_poses());
        if let Some(separation) = &mut self.separation
            && separation.apart(reach, self.time, &poses)
        {
            return;
        }
        for &h in &self.bodies {
            let rb = &self.world.bodies[h];
            let pose = *rb.position();
            for &c in rb.colliders() {
                let co = &mut self.world.colliders[c];
                if let Some(local) = co.position_wrt_parent().copied() {
                    co.set_position(pose * local);
                }
            }
        }
    }

    /// Advances the simulation by one step of [`Plant::dt`] under the current torques and force.
    pub fn step(&mut self) {
        for &h in &self.bodies {
            let rb = &mut self.world.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for k in 0..self.n {
            let child = self.bodies[k + 1];
            let pose = self.body_pose(k + 1);
            let z = vec_to_rapier(&(pose.rotation * self.axes[k]));
            let t = self.tau[k];
            if self.prismatic[k] {
                let p = vec_to_rapier(&pose.translation.vector);
                self.world.bodies[child].add_force_at_point(z * t, p, false);
                if k > 0 {
                    self.world.bodies[self.bodies[k]].add_force_at_point(z * -t, p, false);
                }
            } else {
                self.world.bodies[child].add_torque(z * t, false);
                if k > 0 {
                    self.world.bodies[self.bodies[k]].add_torque(z * -t, false);
                }
            }
        }
        if self.tool_force != Vector3::zeros() {
            let p = vec_to_rapier(&self.tool_position());
            let f = vec_to_rapier(&self.tool_force);
            let rb = &mut self.world.bodies[self.bodies[self.n]];
            // The moment about the centre of mass at the body's current pose (rapier's
            // `add_force_at_point` uses a centre cached by its last step, which a restored
            // state cannot reproduce bit for bit).
            let com = rb.mass_properties().local_mprops.world_com(rb.position());
            rb.add_force(f, false);
            rb.add_torque((p - com).cross(f), false);
        }
        let before = self.qd;
        if self.direct_step_is_exact() {
            let gravity = self.world.gravity;
            let dt = self.world.integration_parameters.dt;
            let (mb, _) = self
                .world
                .multibody_joints
                .get_mut_internal(self.joint)
                .expect("present");
            self.constraint_mass_current = mb.step_unconstrained(&mut self.world.bodies, gravity, dt, self.last_direct);
            self.direct_count += 1;
            self.last_direct = true;
            self.colliders_stale = !self.obstacles.is_empty();
            // Out of reach (`direct_step_is_exact`): nothing touches.
            self.penetration = None;
        } else {
            if self.colliders_stale {
                self.sync_colliders();
            }
            if !self.obstacles.is_empty() {
                self.place_obstacles(self.time + self.dt(), true);
            }
            self.world.step();
            self.changed = false;
            self.last_direct = false;
            self.constraint_mass_current = true;
            (self.penetration, self.contacts_clear) = self.contacts();
        }
        self.read_state();
        let dt = self.dt();
        for k in 0..self.n {
            self.qdd[k] = (self.qd[k] - before[k]) / dt;
        }
        self.time += dt;
    }

    /// Whether this step, taken by the multibody alone, is the pipeline's: the options allow
    /// it, the last change from outside has been through a pipeline step, every joint is
    /// inside its stops (rapier's limit constraint acts only on a joint found beyond a stop at
    /// the step's start; inside, its impulse is bounded to zero), and with obstacles, rapier's
    /// last pipeline step found no contact point and every link is [`LOOKAHEAD`] beyond its
    /// contact reach of every obstacle now (its narrow phase would find no contact: no contact
    /// constraint).
    fn direct_step_is_exact(&mut self) -> bool {
        if !self.direct
            || self.changed
            || !(0..self.n).all(|k| self.q[k] >= self.stops[k].0 && self.q[k] <= self.stops[k].1)
        {
            return false;
        }
        if self.separation.is_none() {
            return true;
        }
        if !self.contacts_clear {
            return false;
        }
        let (reach, poses) = (self.contact_reach() + LOOKAHEAD, self.body_poses());
        self.separation
            .as_mut()
            .is_some_and(|s| s.apart(reach, self.time, &poses))
    }

    /// Steps taken by the multibody alone, rapier's pipeline skipped
    /// ([`PlantOptions::direct_steps`]).
    pub fn direct_steps(&self) -> u64 {
        self.direct_count
    }

    /// rapier's inverse augmented mass matrix of the chain, (M + armature + dt·D)⁻¹ at the start
    /// of the last step, as a dense n × n row-major array (for checking a model against the
    /// plant); `None` when that step was the multibody's own and did not form it (only rapier's
    /// constraints and, at speed, its energy guard use it).
    pub fn inverse_augmented_mass(&self) -> Option<Vec<f64>> {
        if !self.constraint_mass_current {
            return None;
        }
        let (mb, _) = self.world.multibody_joints.get(self.joint).expect("present");
        let n = self.n;
        let mut out = vec![0.0; n * n];
        for c in 0..n {
            let mut e = nalgebra::DVector::zeros(mb.ndofs());
            let ac = mb.link(self.link_ids[c]).expect("link").assembly_id();
            e[ac] = 1.0;
            mb.inv_augmented_mass().solve_mut(&mut e);
            for r in 0..n {
                let ar = mb.link(self.link_ids[r]).expect("link").assembly_id();
                out[r * n + c] = e[ar];
            }
        }
        Some(out)
    }

    /// World axis of joint k at the current state.
    pub fn joint_axis(&self, k: usize) -> Vector3<f64> {
        self.body_pose(k + 1).rotation * self.axes[k]
    }

    /// Orientation of body `b`.
    pub fn body_rotation(&self, b: usize) -> UnitQuaternion<f64> {
        self.body_pose(b).rotation
    }

    /// The rapier rigid-body velocity of body `b` (linear at its centre of mass, angular).
    pub fn body_velocity(&self, b: usize) -> (Vector3<f64>, Vector3<f64>) {
        let rb = &self.world.bodies[self.bodies[b]];
        (vec_from_rapier(rb.linvel()), vec_from_rapier(rb.angvel()))
    }
}

/// rapier's mass properties of an inertial, its principal axes found by nalgebra's symmetric
/// eigensolver: `MassProperties::with_inertia_matrix` uses a lower-precision one, which put the
/// SO-101's joint-space inertia 5e-4 (relative) off the model (`tests/plant/arms.rs`).
fn mass_properties(i: &invar_robot::Inertial) -> MassProperties {
    let mut eigen = i.inertia.symmetric_eigen();
    if eigen.eigenvectors.determinant() < 0.0 {
        eigen.eigenvectors.swap_columns(1, 2);
        eigen.eigenvalues.swap_rows(1, 2);
    }
    let frame = UnitQuaternion::from_matrix(&eigen.eigenvectors);
    let principal = Vector3::new(
        eigen.eigenvalues[0].max(0.0),
        eigen.eigenvalues[1].max(0.0),
        eigen.eigenvalues[2].max(0.0),
    );
    MassProperties::with_principal_inertia_frame(
        vec_to_rapier(&i.com),
        i.mass,
        vec_to_rapier(&principal),
        crate::convert::rot_to_rapier(&frame),
    )
}

fn collider_for(link: &str, g: &Geometry) -> Result<ColliderBuilder, PlantError> {
    Ok(match g {
        Geometry::Box { size } => ColliderBuilder::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
        Geometry::Sphere { radius } => ColliderBuilder::ball(*radius),
        Geometry::Capsule { radius, length } => ColliderBuilder::capsule_z(length / 2.0, *radius),
        Geometry::Cylinder { radius, length } => {
            // parry's cylinder is along y; URDF's along z.
            let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            let c = ColliderBuilder::cylinder(length / 2.0, *radius);
            let shape = c.shape.clone();
            return Ok(ColliderBuilder::compound(vec![(
                pose_to_rapier(&Isometry3::from_parts(Default::default(), turn)),
                shape,
            )]));
        }
        Geometry::Mesh { path, scale, .. } => {
            // A mesh becomes its convex hull (parry's, through rapier).
            let err = |reason: String| PlantError::Geometry {
                link: link.to_string(),
                reason,
            };
            let path = path.as_ref().map_err(|e| err(e.to_string()))?;
            let points: Vec<_> = invar_robot::mesh_vertices(path, scale)
                .map_err(|e| err(e.to_string()))?
                .iter()
                .map(|p| vec_to_rapier(&p.coords))
                .collect();
            return ColliderBuilder::convex_hull(&points).ok_or_else(|| {
                err(format!(
                    "the mesh {} has no convex hull ({} vertices, all on a plane or fewer than four)",
                    path.display(),
                    points.len()
                ))
            });
        }
    })
}

/// The options a plant of `n` joints can take: a movable joint, a positive step, at least one
/// solver iteration, one armature per joint.
fn check_options(options: &PlantOptions, n: usize) -> Result<(), PlantError> {
    if n == 0 {
        return Err(PlantError::Option {
            option: "robot",
            reason: "the chain has no movable joint".into(),
        });
    }
    if !(options.dt.is_finite() && options.dt > 0.0) {
        return Err(PlantError::Option {
            option: "dt",
            reason: format!("{} must be positive", options.dt),
        });
    }
    if options.solver_iterations == 0 {
        return Err(PlantError::Option {
            option: "solver_iterations",
            reason: "must be at least 1".into(),
        });
    }
    if !options.armature.is_empty() {
        per_joint("armature", &options.armature, n)?;
    }
    Ok(())
}

/// Inserts the chain's bodies (the base fixed at the origin, body k + 1 at its q = 0 pose, with
/// its inertia) and checks their collision shapes.
fn insert_bodies(
    world: &mut PhysicsWorld,
    robot: &Robot,
    chain: &SerialChain,
) -> Result<Vec<RigidBodyHandle>, PlantError> {
    let n = chain.dof();
    let mut poses = vec![Isometry3::identity(); n + 1];
    for k in 0..n {
        poses[k + 1] = poses[k] * chain.joint_origins[k];
    }
    let mut bodies = Vec::with_capacity(n + 1);
    for (b, pose) in poses.iter().enumerate() {
        let builder = if b == 0 {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let mut builder = builder.pose(pose_to_rapier(pose)).can_sleep(false);
        if let Some(i) = chain.body_inertial(robot, b, |_| 1.0).filter(|_| b > 0) {
            let props = mass_properties(&i);
            builder = builder.additional_mass_properties(props);
        }
        let handle = world.insert_body(builder);
        // Collision shapes are checked but not put into the world: with self-contacts off
        // and nothing else to touch they take part in no contact, and as colliders they
        // cost about 0.5 µs per step in rapier's broad and narrow phases (README).
        for (l, _) in chain.body_links(b) {
            let link = &robot.links[l];
            for shape in &link.collisions {
                let _checked = collider_for(&link.name, &shape.geometry)?;
            }
        }
        bodies.push(handle);
    }
    Ok(bodies)
}

/// What [`insert_joints`] inserted: the multibody's last joint and each joint's axis, kind and
/// stops.
struct Inserted {
    joint: MultibodyJointHandle,
    axes: [Vector3<f64>; MAX_DOF],
    prismatic: [bool; MAX_DOF],
    stops: [(f64, f64); MAX_DOF],
}

/// Inserts the chain's joints between consecutive bodies. Rapier's revolute/prismatic DoF is
/// about/along the local x axis, so both joint frames are turned to put x on the URDF axis.
fn insert_joints(
    world: &mut PhysicsWorld,
    joints: &[&Joint],
    chain: &SerialChain,
    bodies: &[RigidBodyHandle],
    options: &PlantOptions,
) -> Result<Inserted, PlantError> {
    let mut axes = [Vector3::x(); MAX_DOF];
    let mut prismatic = [false; MAX_DOF];
    let mut stops = [(f64::NEG_INFINITY, f64::INFINITY); MAX_DOF];
    let mut handle = None;
    for (k, j) in joints.iter().enumerate() {
        let axis = j.axis.into_inner();
        axes[k] = axis;
        prismatic[k] = !j.kind.is_rotational();
        let to_axis = x_to(&axis);
        let o = chain.joint_origins[k];
        let frame1 = Isometry3::from_parts(o.translation, o.rotation * to_axis);
        let frame2 = Isometry3::from_parts(Default::default(), to_axis);
        let (mask, dof_axis) = if prismatic[k] {
            (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX)
        } else {
            (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX)
        };
        let mut builder = GenericJointBuilder::new(mask)
            .local_frame1(pose_to_rapier(&frame1))
            .local_frame2(pose_to_rapier(&frame2))
            .contacts_enabled(false);
        if options.joint_limits && j.limits.lower.is_finite() && j.limits.upper.is_finite() {
            builder = builder.limits(dof_axis, [j.limits.lower, j.limits.upper]);
            stops[k] = (j.limits.lower, j.limits.upper);
        }
        let h = world
            .multibody_joints
            .insert(bodies[k], bodies[k + 1], builder.build(), true)
            .ok_or_else(|| PlantError::Option {
                option: "robot",
                reason: format!("rapier refused joint `{}`", j.name),
            })?;
        handle = Some(h);
    }
    Ok(Inserted {
        joint: handle.expect("n > 0 joints were inserted"),
        axes,
        prismatic,
        stops,
    })
}
