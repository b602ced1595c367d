//! The plugin ABI: everything that crosses the boundary between the Invar host and a plugin
//! library is defined here, `#[repr(C)]`, with no Rust-only types.
//!
//! A plugin library exports one symbol, [`DECLARATION_SYMBOL`] (`invar_plugin_declaration`), an
//! `extern "C" fn() -> *const PluginDeclaration`. The host reads the declaration's first two
//! fields — [`ABI_VERSION`] and the declaration's own size — before anything else, and refuses
//! the library if either differs from its own. Then it calls `create` once per scene entry,
//! `tick` once per control tick, and `destroy` at the end; libraries are never unloaded while
//! the process runs.
//!
//! The tick [`Frame`] is fixed-capacity, its dimensions are values: `dof ≤` [`MAX_DOF`] joints,
//! a supervised system of `inputs ≤` [`MAX_INPUTS`] inputs ([`Supervised`]: the tool point, a
//! reference, or the joints), and `row_count ≤` [`MAX_ROWS`] constraint rows. Each plugin
//! declares which [`fields`] it reads and writes; the host checks at load time that every field
//! read is written earlier in the same tick, and after every call that the plugin changed
//! nothing outside its kind's output ([`PluginKind::writes`]). The frame's rows come last, so
//! everything before [`Frame::rows`] is one contiguous block.
//!
//! The C header `include/invar_plugin.h` is generated from this crate by cbindgen (a test
//! keeps it current).

#![no_std]

#[cfg(feature = "check")]
extern crate alloc;

use core::ffi::{c_char, c_void};

/// The ABI version; bumped on every change to a type in this crate.
pub const ABI_VERSION: u32 = 5;
/// Name of the symbol every plugin library exports (NUL-terminated for `dlsym`).
pub const DECLARATION_SYMBOL: &[u8] = b"invar_plugin_declaration\0";
/// Joint capacity of the frame.
pub const MAX_DOF: usize = 16;
/// Constraint-row capacity of the frame, over all constraint plugins of a scene.
pub const MAX_ROWS: usize = 64;
/// Input capacity of the supervised system (its state, its inputs, a row's gain and Hessian).
pub const MAX_INPUTS: usize = 16;
/// Body capacity of the per-link kinematics: the base and one body per movable joint.
pub const MAX_BODIES: usize = MAX_DOF + 1;
/// Bytes of a row name, NUL included.
pub const NAME_BYTES: usize = 48;
/// Bytes of an error message from `create`, NUL included.
pub const ERROR_BYTES: usize = 512;

#[cfg(feature = "check")]
pub mod check;

/// Bits of [`PluginDeclaration::reads`] and [`PluginDeclaration::writes`]: frame field groups.
pub mod fields {
    /// `tick`, `time`, `dt`: written by the host.
    pub const TIME: u64 = 1 << 0;
    /// `q`, `qd`, the tool's pose, twist, 6 × n Jacobian and J̇q̇, and the per-link kinematics
    /// (`body_*`, `joint_*`): the sense phase.
    pub const ROBOT: u64 = 1 << 1;
    /// `measured_force`: the sense phase (F/T sensor model).
    pub const FORCE: u64 = 1 << 2;
    /// `state_position`, `state_velocity`: the supervised double integrator (host).
    pub const STATE: u64 = 1 << 3;
    /// `reference_*`: reference plugins.
    pub const REFERENCE: u64 = 1 << 4;
    /// `u_nominal`: nominal controllers.
    pub const U_NOMINAL: u64 = 1 << 5;
    /// `rows`, within the plugin's own slot: constraint sets (the host owns `row_count`).
    pub const ROWS: u64 = 1 << 6;
    /// `u_corrected` and `supervisor`: the supervisor.
    pub const U_CORRECTED: u64 = 1 << 7;
    /// `operator_force`: operator (world) plugins.
    pub const OPERATOR_FORCE: u64 = 1 << 8;
    /// `input_limit_count`, `input_limits`: what the actuators deliver this tick, as bounds on
    /// the supervised input (host, written only when a plugin reads it).
    pub const ACTUATION: u64 = 1 << 9;
    /// What the host itself writes before any plugin runs.
    pub const HOST: u64 = TIME | ROBOT | FORCE | STATE | ACTUATION;
    /// Every group with its name, in frame order.
    pub const NAMES: [(u64, &str); 10] = [
        (TIME, "time"),
        (ROBOT, "robot"),
        (FORCE, "force"),
        (STATE, "state"),
        (ACTUATION, "actuation"),
        (REFERENCE, "reference"),
        (U_NOMINAL, "u_nominal"),
        (ROWS, "rows"),
        (U_CORRECTED, "u_corrected"),
        (OPERATOR_FORCE, "operator_force"),
    ];
}

/// Values of [`AbiRow::unit`]: what a row's y measures once scaled by [`AbiRow::scale`].
pub mod units {
    /// Not said: a row with a Hessian counts as a distance in metres (ABI v1's reading), any
    /// other row as a plain value.
    pub const NONE: u32 = 0;
    /// A distance in metres (a point against a surface).
    pub const METRE: u32 = 1;
    /// An angle in radians (a revolute joint's position, an axis against a cone).
    pub const RADIAN: u32 = 2;
    /// Something else (a velocity limit, …): never counted as a position violation.
    pub const OTHER: u32 = 3;
}

/// The kind of a plugin, which fixes its phase in the tick and the one field group it writes.
/// This is the only table of kinds: the host's scene names, phases and write checks read it.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PluginKind {
    /// Reference signals (writes `reference_*`).
    Reference = 1,
    /// Nominal controller (writes `u_nominal`).
    Nominal = 2,
    /// Constraint set (writes rows in its slot).
    Constraint = 3,
    /// Supervisor (writes `u_corrected` and `supervisor`).
    Supervisor = 4,
    /// Acts on the world before the plant step (writes `operator_force`).
    Operator = 5,
}

impl PluginKind {
    /// Every kind, in tick (phase) order.
    pub const ALL: [PluginKind; 5] = [
        PluginKind::Reference,
        PluginKind::Nominal,
        PluginKind::Constraint,
        PluginKind::Supervisor,
        PluginKind::Operator,
    ];

    /// The kind for a raw value, if valid.
    pub fn from_raw(v: u32) -> Option<PluginKind> {
        PluginKind::ALL.into_iter().find(|k| *k as u32 == v)
    }

    /// The kind as scenes spell it (`kind = "nominal"`).
    pub const fn name(self) -> &'static str {
        match self {
            PluginKind::Reference => "reference",
            PluginKind::Nominal => "nominal",
            PluginKind::Constraint => "constraint",
            PluginKind::Supervisor => "supervisor",
            PluginKind::Operator => "operator",
        }
    }

    /// The kind a scene spelling names.
    pub fn from_name(name: &str) -> Option<PluginKind> {
        PluginKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Its phase in the tick: plugins run in increasing phase, in scene order within one.
    pub const fn phase(self) -> u8 {
        self as u8 - 1
    }

    /// The [`fields`] group a plugin of this kind writes, and nothing else.
    pub const fn writes(self) -> u64 {
        match self {
            PluginKind::Reference => fields::REFERENCE,
            PluginKind::Nominal => fields::U_NOMINAL,
            PluginKind::Constraint => fields::ROWS,
            PluginKind::Supervisor => fields::U_CORRECTED,
            PluginKind::Operator => fields::OPERATOR_FORCE,
        }
    }
}

/// Which double integrator the supervisor acts on (a scene's `[control] supervised`, by
/// [`Supervised::name`]; the one definition, which the host's scene reads too).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Supervised {
    /// The paper's Fig. 1: the tool point's Cartesian double integrator ẍ = u (3 inputs),
    /// realised by resolved acceleration control. The default.
    #[default]
    Tool = 1,
    /// The paper's Fig. 6: a reference (x_d, ẋ_d) with ẍ_d = u (3 inputs), integrated by the
    /// host and tracked by the inner position loop.
    Reference = 2,
    /// The arm's joints: q̈ = u (`dof` inputs), realised by computed torque τ = M(q) u + n(q, q̇).
    Joints = 3,
}

impl Supervised {
    /// Every supervised system, in ABI order.
    pub const ALL: [Supervised; 3] = [Supervised::Tool, Supervised::Reference, Supervised::Joints];

    /// The value for a raw value, if valid.
    pub fn from_raw(v: u32) -> Option<Supervised> {
        Supervised::ALL.into_iter().find(|s| *s as u32 == v)
    }

    /// Its name in a scene: `tool`, `reference`, `joints`.
    pub const fn name(self) -> &'static str {
        match self {
            Supervised::Tool => "tool",
            Supervised::Reference => "reference",
            Supervised::Joints => "joints",
        }
    }

    /// The system a scene names (`robot` is the ABI v1 spelling of `tool`).
    pub fn from_name(name: &str) -> Option<Supervised> {
        match name {
            "robot" => Some(Supervised::Tool),
            _ => Supervised::ALL.into_iter().find(|s| s.name() == name),
        }
    }

    /// Its input count on an arm of `dof` joints: 3 for the tool and a reference, one per
    /// joint for the joints.
    pub const fn inputs(self, dof: usize) -> usize {
        match self {
            Supervised::Tool | Supervised::Reference => 3,
            Supervised::Joints => dof,
        }
    }
}

/// Result of a plugin call: `code == 0` is success, anything else an error.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status {
    /// 0 = ok; [`Status::PANIC`] = the plugin panicked (caught); other values are the plugin's.
    pub code: i32,
}

impl Status {
    /// Success.
    pub const OK: Status = Status { code: 0 };
    /// Generic failure.
    pub const ERROR: Status = Status { code: 1 };
    /// Bad configuration in `create`.
    pub const BAD_CONFIG: Status = Status { code: 2 };
    /// A panic caught at the boundary.
    pub const PANIC: Status = Status { code: -1 };
    /// A non-finite value produced by the plugin.
    pub const NON_FINITE: Status = Status { code: 3 };
    /// `save_state`: the buffer is smaller than the state; `written` holds the size needed.
    pub const TOO_SMALL: Status = Status { code: 4 };
    /// `save_state`/`load_state`: the plugin keeps state it cannot save (no snapshots).
    pub const NO_SNAPSHOT: Status = Status { code: 5 };

    /// True for success.
    pub fn is_ok(self) -> bool {
        self.code == 0
    }
}

/// Log levels of the host's logging callback.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// Errors.
    Error = 1,
    /// Warnings.
    Warn = 2,
    /// Information.
    Info = 3,
    /// Debugging detail.
    Debug = 4,
}

/// The host's logging callback: `context` is [`CreateInfo::log_context`], the message is UTF-8
/// of `len` bytes (not NUL-terminated).
pub type LogFn = unsafe extern "C" fn(context: *mut c_void, level: u32, message: *const u8, len: usize);

/// What the host tells a plugin at creation.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct CreateInfo {
    /// Tick length (s).
    pub dt: f64,
    /// Number of robot joints (≤ [`MAX_DOF`]).
    pub dof: u32,
    /// Inputs of the supervised system (≤ [`MAX_INPUTS`]): 3 for the tool or a reference, `dof`
    /// for the joints. Nominal controllers and supervisors write this many values.
    pub inputs: u32,
    /// The supervised system, a [`Supervised`] value.
    pub supervised: u32,
    /// First row index of this plugin's slot (constraint sets).
    pub row_offset: u32,
    /// Lower joint position limits (rad or m; −inf if none).
    pub joint_lower: [f64; MAX_DOF],
    /// Upper joint position limits.
    pub joint_upper: [f64; MAX_DOF],
    /// Joint velocity limits.
    pub joint_velocity: [f64; MAX_DOF],
    /// Joint torque limits in force for the scene.
    pub joint_effort: [f64; MAX_DOF],
    /// 1 for a prismatic joint, 0 for a revolute one.
    pub joint_prismatic: [u32; MAX_DOF],
    /// Host logging callback.
    pub log: LogFn,
    /// Opaque host context for `log`.
    pub log_context: *mut c_void,
    /// The scene the plugin runs in, as TOML text (UTF-8, `scene_len` bytes, not
    /// NUL-terminated; valid during `create` only): for plugins that need the world, such as
    /// the robot's file or the scene's obstacles. Null (and 0) when there is no scene, as in a
    /// test harness.
    pub scene: *const u8,
    /// Bytes at `scene`.
    pub scene_len: usize,
    /// The scene file's path (UTF-8, `scene_path_len` bytes, not NUL-terminated; valid during
    /// `create` only): relative paths in the scene are relative to its directory. Null (and 0)
    /// when there is none.
    pub scene_path: *const u8,
    /// Bytes at `scene_path`.
    pub scene_path_len: usize,
}

impl CreateInfo {
    /// The info for an arm of `dof` joints supervised as `supervised` with `inputs` inputs at
    /// period `dt`: every joint unbounded (no limits, speed or effort; revolute), the first
    /// row at 0, no scene, `log` with no context. The host and the SDK's harness fill in the
    /// rest.
    pub fn new(dt: f64, dof: u32, inputs: u32, supervised: Supervised, log: LogFn) -> CreateInfo {
        CreateInfo {
            dt,
            dof,
            inputs,
            supervised: supervised as u32,
            row_offset: 0,
            joint_lower: [f64::NEG_INFINITY; MAX_DOF],
            joint_upper: [f64::INFINITY; MAX_DOF],
            joint_velocity: [f64::INFINITY; MAX_DOF],
            joint_effort: [f64::INFINITY; MAX_DOF],
            joint_prismatic: [0; MAX_DOF],
            log,
            log_context: core::ptr::null_mut(),
            scene: core::ptr::null(),
            scene_len: 0,
            scene_path: core::ptr::null(),
            scene_path_len: 0,
        }
    }
}

/// What `create` hands back.
#[repr(C)]
pub struct CreateResult {
    /// The plugin's instance, passed to `tick` and `destroy`.
    pub instance: *mut c_void,
    /// Rows this plugin writes per tick (constraint sets; 0 otherwise), at most [`MAX_ROWS`].
    pub row_count: u32,
    /// Padding.
    pub _reserved: u32,
    /// The [`fields`] this instance reads, a subset of the declaration's `reads` (a controller
    /// that needs the reference only without a fixed target says so here). The host sets it to
    /// the declaration's `reads` before `create`, checks the wiring with it, and compares after
    /// each call only what later readers use.
    pub reads: u64,
    /// Names of those rows, NUL-terminated UTF-8.
    pub row_names: [[u8; NAME_BYTES]; MAX_ROWS],
    /// On failure: a NUL-terminated UTF-8 message (naming the offending config key).
    pub error: [u8; ERROR_BYTES],
}

/// A constraint row: y and its derivatives below r, r, γ, and y⁽ʳ⁾ = b + aᵀu, with u the
/// supervised system's input (`inputs` entries of `a` used). A position row h(s) on the
/// supervised double integrator s̈ = u may attach its Hessian ∇²h over the supervised state
/// (`inputs` × `inputs` used) for exact sampled prediction; its velocity is the frame's
/// `state_velocity`.
#[repr(C, align(64))]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbiRow {
    /// y, ẏ, ÿ (first `degree` used).
    pub y: [f64; 3],
    /// Relative degree (1, 2 or 3).
    pub degree: u32,
    /// 1 if `hessian` is valid.
    pub has_hessian: u32,
    /// What y measures, a [`units`] value: for the report, which figure a violation counts in.
    pub unit: u32,
    /// Padding.
    pub _reserved: u32,
    /// γ (0 for r = 1, negative otherwise).
    pub gamma: f64,
    /// bᵢ.
    pub b: f64,
    /// For reports: the factor that turns y into a first-order signed distance to the row's
    /// boundary in the units of the supervised geometry (m for a point, rad for a joint or an
    /// angle): 1/‖∇h‖ with ∇h in those units. 0 when the row does not say: the host then uses
    /// 1/‖a‖ for rows with a Hessian (right on a Cartesian double integrator, not on the
    /// joints, where a = Jᵀ∇h) and 1 for the others.
    pub scale: f64,
    /// aᵢ (`inputs` entries used). After the scalars, so that the used part of a row before
    /// its Hessian is one contiguous block.
    pub a: [f64; MAX_INPUTS],
    /// ∇²h over the supervised state (valid when `has_hessian == 1`).
    pub hessian: [[f64; MAX_INPUTS]; MAX_INPUTS],
}

impl AbiRow {
    /// Copies from `src` what a supervisor of `inputs` inputs reads: the scalars, the gradient's
    /// first entries and the Hessian's first `inputs` rows, each as far as
    /// [`AbiRow::hessian_width`] (a copy that costs by the inputs, not the capacity), and no
    /// Hessian at all when `src` has none (`has_hessian == 0`: nothing reads it).
    #[inline]
    pub fn copy_used_from(&mut self, src: &AbiRow, inputs: usize) {
        let k = inputs.min(MAX_INPUTS);
        self.y = src.y;
        self.degree = src.degree;
        self.has_hessian = src.has_hessian;
        self.unit = src.unit;
        self._reserved = src._reserved;
        self.gamma = src.gamma;
        self.b = src.b;
        self.scale = src.scale;
        // The gradient and the Hessian's first `k` rows, each by a fixed-size prefix of at
        // least `k` entries: a few moves, no memcpy call (`copy_from_slice` over `k` would be
        // one; called for every row every tick), and a copy that grows with the inputs, not
        // the capacity (nor touches a cache line nobody reads).
        let hessian = src.has_hessian != 0;
        match k {
            0..=4 => self.copy_width::<4>(src, k, hessian),
            5..=8 => self.copy_width::<8>(src, k, hessian),
            _ => self.copy_width::<MAX_INPUTS>(src, k, hessian),
        }
    }

    /// The first `W` entries of the gradient and, with `hessian`, of the Hessian's first `k`
    /// rows.
    #[inline(always)]
    fn copy_width<const W: usize>(&mut self, src: &AbiRow, k: usize, hessian: bool) {
        self.a[..W].copy_from_slice(&src.a[..W]);
        if hessian {
            for (d, s) in self.hessian.iter_mut().zip(&src.hessian).take(k) {
                d[..W].copy_from_slice(&s[..W]);
            }
        }
    }

    /// The width of the Hessian's rows that [`AbiRow::copy_used_from`] copies for `inputs`
    /// inputs (at least `inputs`): what a comparison of the used parts must cover.
    pub const fn hessian_width(inputs: usize) -> usize {
        match inputs {
            0..=4 => 4,
            5..=8 => 8,
            _ => MAX_INPUTS,
        }
    }

    /// [`AbiRow::copy_used_from`] over slices of equal length.
    pub fn copy_used(dst: &mut [AbiRow], src: &[AbiRow], inputs: usize) {
        for (d, s) in dst.iter_mut().zip(src) {
            d.copy_used_from(s, inputs);
        }
    }

    /// An all-zero row of relative degree 1 (never binds).
    pub const EMPTY: AbiRow = AbiRow {
        y: [-1.0, 0.0, 0.0],
        degree: 1,
        has_hessian: 0,
        unit: units::NONE,
        _reserved: 0,
        gamma: 0.0,
        a: [0.0; MAX_INPUTS],
        b: 0.0,
        scale: 0.0,
        hessian: [[0.0; MAX_INPUTS]; MAX_INPUTS],
    };
}

/// One bound of what the actuators deliver, on the supervised input u:
/// `lower ≤ gᵀu ≤ upper` (`inputs` entries of `g` used). The host writes one per joint with a
/// finite torque limit or torque-rate limit: g is that joint's row of the affine map
/// τ = G u + c its actuation applies at the sensed state, and the bounds are the joint's
/// torque limits (and its last torque ± the rate limit · dt) less cᵢ. Any u within every
/// bound is delivered unsaturated.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputLimit {
    /// The bound's normal on u.
    pub g: [f64; MAX_INPUTS],
    /// Lower bound on gᵀu (may be −∞).
    pub lower: f64,
    /// Upper bound on gᵀu (may be +∞).
    pub upper: f64,
    /// The most gᵀu may change from one tick to the next (the joint's rate limit · dt;
    /// +∞ for none): a supervisor that plans braking needs it for the ticks ahead.
    pub step: f64,
}

impl InputLimit {
    /// No bound: zero normal, infinite bounds.
    pub const NONE: InputLimit = InputLimit {
        g: [0.0; MAX_INPUTS],
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        step: f64::INFINITY,
    };
}

/// What the supervisor reports each tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SupervisorStatus {
    /// Rows in the QP (bit i = row i).
    pub considered: u64,
    /// Rows binding at the solution.
    pub binding: u64,
    /// 1 if all constraints were met, 0 for a least-violation input.
    pub feasible: u32,
    /// 1 if Proposition 1 holds over the binding rows.
    pub proposition1: u32,
    /// QP iterations.
    pub iterations: u32,
    /// 1 if the answer is knowingly short of the rows: a sampled supervisor whose last
    /// refinement pass still predicts some Φᵢ(x⁺) > 0 beyond rounding (the host counts these
    /// ticks as `unsettled_ticks`). 0 otherwise, and from supervisors that do not say.
    pub unsettled: u32,
    /// max Φᵢ.
    pub phi_max: f64,
}

/// The tick frame. The host owns it; plugins read the fields their declaration names and write
/// only their kind's output. Cartesian vectors are in the world frame (m, m/s, m/s², N);
/// rotations are row-major 3 × 3 matrices taking body-frame vectors to the world frame.
///
/// Layout by owner and phase: the header and the sense block (host), then each kind's output in
/// tick order, then the rows. Body `b` is the base for `b = 0` and the body moved by joint
/// `b − 1` otherwise (bodies joined by fixed joints are one body).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// `size_of::<Frame>()` as the host built it.
    pub size: u32,
    /// Number of joints in use.
    pub dof: u32,
    /// Inputs of the supervised system in use (see [`CreateInfo::inputs`]).
    pub inputs: u32,
    /// The supervised system, a [`Supervised`] value.
    pub supervised: u32,
    /// Bodies in use in `body_*` (`dof + 1`).
    pub bodies: u32,
    /// Rows in use (the sum of the constraint plugins' row counts); the host's, read-only.
    pub row_count: u32,
    /// Tick index from 0.
    pub tick: u64,
    /// Simulated time at the start of the tick (s).
    pub time: f64,
    /// Tick length (s).
    pub dt: f64,
    /// Joint positions (measured).
    pub q: [f64; MAX_DOF],
    /// Joint velocities (measured).
    pub qd: [f64; MAX_DOF],
    /// Tool point x = FK(q).
    pub tool_position: [f64; 3],
    /// Tool orientation (the tool link's frame).
    pub tool_rotation: [[f64; 3]; 3],
    /// Tool velocity ẋ = J q̇.
    pub tool_velocity: [f64; 3],
    /// Tool angular velocity ω (rad/s).
    pub tool_angular_velocity: [f64; 3],
    /// Tool Jacobian (6 × dof used): rows 0–2 linear (ẋ), rows 3–5 angular (ω).
    pub jacobian: [[f64; MAX_DOF]; 6],
    /// J̇q̇ (6 used: linear, then angular).
    pub jdot_qdot: [f64; 6],
    /// World origin of each body's frame (`bodies` used).
    pub body_position: [[f64; 3]; MAX_BODIES],
    /// World orientation of each body's frame.
    pub body_rotation: [[[f64; 3]; 3]; MAX_BODIES],
    /// World unit axis of each joint.
    pub joint_axis: [[f64; 3]; MAX_DOF],
    /// World origin of each joint's frame (a point on a revolute joint's axis).
    pub joint_origin: [[f64; 3]; MAX_DOF],
    /// Force measured at the tool (operator on robot), from the F/T sensor model.
    pub measured_force: [f64; 3],
    /// Supervised double integrator: position (`inputs` used): the tool x, the admittance
    /// reference x_d, or q.
    pub state_position: [f64; MAX_INPUTS],
    /// Supervised double integrator: velocity.
    pub state_velocity: [f64; MAX_INPUTS],
    /// Bounds in use in `input_limits` (0 when no plugin reads [`fields::ACTUATION`], or when
    /// the actuators are unbounded).
    pub input_limit_count: u32,
    /// Padding.
    pub _reserved: u32,
    /// What the actuators deliver this tick (`input_limit_count` used), one per bounded joint.
    pub input_limits: [InputLimit; MAX_DOF],
    /// Reference position from a reference plugin (its own dimension, e.g. 3 for a tool path).
    pub reference_position: [f64; MAX_INPUTS],
    /// Reference velocity.
    pub reference_velocity: [f64; MAX_INPUTS],
    /// Reference acceleration.
    pub reference_acceleration: [f64; MAX_INPUTS],
    /// Nominal input u_nom (acceleration of the supervised system, `inputs` used).
    pub u_nominal: [f64; MAX_INPUTS],
    /// Corrected input u_cor.
    pub u_corrected: [f64; MAX_INPUTS],
    /// The supervisor's report.
    pub supervisor: SupervisorStatus,
    /// External force the operator applies at the tool during the coming plant step.
    pub operator_force: [f64; 3],
    /// Padding (zero): the rows start on a 64-byte boundary, so that each row and each of its
    /// Hessian's rows begins a cache line (a row's used entries then touch the fewest).
    pub _align_rows: [u64; 2],
    /// Constraint rows (`row_count` used); each constraint plugin writes only its slot.
    pub rows: [AbiRow; MAX_ROWS],
}

impl Frame {
    /// A zeroed frame with `size` set, for `dof` joints and `inputs` supervised inputs.
    pub const fn new(dof: u32, inputs: u32, supervised: Supervised, dt: f64) -> Frame {
        Frame {
            size: core::mem::size_of::<Frame>() as u32,
            dof,
            inputs,
            supervised: supervised as u32,
            bodies: dof + 1,
            row_count: 0,
            tick: 0,
            time: 0.0,
            dt,
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            tool_position: [0.0; 3],
            tool_rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            tool_velocity: [0.0; 3],
            tool_angular_velocity: [0.0; 3],
            jacobian: [[0.0; MAX_DOF]; 6],
            jdot_qdot: [0.0; 6],
            body_position: [[0.0; 3]; MAX_BODIES],
            body_rotation: [[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]; MAX_BODIES],
            joint_axis: [[0.0; 3]; MAX_DOF],
            joint_origin: [[0.0; 3]; MAX_DOF],
            measured_force: [0.0; 3],
            state_position: [0.0; MAX_INPUTS],
            state_velocity: [0.0; MAX_INPUTS],
            input_limit_count: 0,
            _reserved: 0,
            input_limits: [InputLimit::NONE; MAX_DOF],
            reference_position: [0.0; MAX_INPUTS],
            reference_velocity: [0.0; MAX_INPUTS],
            reference_acceleration: [0.0; MAX_INPUTS],
            u_nominal: [0.0; MAX_INPUTS],
            u_corrected: [0.0; MAX_INPUTS],
            supervisor: SupervisorStatus {
                considered: 0,
                binding: 0,
                feasible: 1,
                proposition1: 1,
                iterations: 0,
                unsettled: 0,
                phi_max: 0.0,
            },
            operator_force: [0.0; 3],
            _align_rows: [0; 2],
            rows: [AbiRow::EMPTY; MAX_ROWS],
        }
    }

    /// Bytes of the frame before [`Frame::rows`]: every field but the rows.
    pub const HEAD_BYTES: usize = core::mem::offset_of!(Frame, rows);
    // No implicit padding anywhere: the rows start where the head ends, on a cache line, and
    // a row is a whole number of lines (so C, which is not told the alignment, lays the frame
    // out the same).
    const _ALIGNED: () = assert!(
        Frame::HEAD_BYTES.is_multiple_of(64)
            && core::mem::size_of::<AbiRow>().is_multiple_of(64)
            && core::mem::offset_of!(AbiRow, hessian).is_multiple_of(64)
            && core::mem::size_of::<Frame>() == Frame::HEAD_BYTES + MAX_ROWS * core::mem::size_of::<AbiRow>()
    );

    /// Copies every field but the rows from `other` (the rows stay as they are).
    pub fn clone_from_head(&mut self, other: &Frame) {
        // SAFETY: both are valid, distinct `Frame`s (`&mut self` excludes aliasing); the first
        // `HEAD_BYTES` bytes are the fields before `rows`, plain integers and floats for which
        // any bytes copied from another frame are valid.
        unsafe {
            core::ptr::copy_nonoverlapping(
                other as *const Frame as *const u8,
                self as *mut Frame as *mut u8,
                Frame::HEAD_BYTES,
            )
        }
    }

    /// The byte range of a field group in the frame (for [`fields::ROWS`], the whole row array).
    /// Groups are contiguous by layout; the header (`size` … `row_count`) is in none of them.
    pub const fn group_bytes(group: u64) -> (usize, usize) {
        use core::mem::offset_of;
        match group {
            fields::TIME => (offset_of!(Frame, tick), offset_of!(Frame, q)),
            fields::ROBOT => (offset_of!(Frame, q), offset_of!(Frame, measured_force)),
            fields::FORCE => (offset_of!(Frame, measured_force), offset_of!(Frame, state_position)),
            fields::STATE => (offset_of!(Frame, state_position), offset_of!(Frame, input_limit_count)),
            fields::ACTUATION => (
                offset_of!(Frame, input_limit_count),
                offset_of!(Frame, reference_position),
            ),
            fields::REFERENCE => (offset_of!(Frame, reference_position), offset_of!(Frame, u_nominal)),
            fields::U_NOMINAL => (offset_of!(Frame, u_nominal), offset_of!(Frame, u_corrected)),
            fields::U_CORRECTED => (offset_of!(Frame, u_corrected), offset_of!(Frame, operator_force)),
            fields::OPERATOR_FORCE => (offset_of!(Frame, operator_force), offset_of!(Frame, rows)),
            fields::ROWS => (offset_of!(Frame, rows), core::mem::size_of::<Frame>()),
            _ => (0, offset_of!(Frame, tick)),
        }
    }
}

/// The rows a constraint plugin owns in [`Frame::rows`] this tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowSlot {
    /// First row.
    pub offset: u32,
    /// Number of rows.
    pub count: u32,
}

/// `create(config, config_len, info, out)`: config is the plugin's TOML table as UTF-8 text.
pub type CreateFn = unsafe extern "C" fn(
    config: *const u8,
    config_len: usize,
    info: *const CreateInfo,
    out: *mut CreateResult,
) -> Status;
/// `tick(instance, frame, slot)`.
pub type TickFn = unsafe extern "C" fn(instance: *mut c_void, frame: *mut Frame, slot: RowSlot) -> Status;
/// `evaluate(instance, frame, slot)`: a constraint set's rows for the frame's state, written
/// into its slot, without changing the instance (no state advances); the host calls it to
/// measure the rows on other coordinates than the supervised ones (the robot's real tool in
/// Fig. 6 scenes).
pub type EvaluateFn = unsafe extern "C" fn(instance: *const c_void, frame: *mut Frame, slot: RowSlot) -> Status;
/// `destroy(instance)`.
pub type DestroyFn = unsafe extern "C" fn(instance: *mut c_void);
/// `save_state(instance, buffer, capacity, written)`: serialise the state the instance carries
/// from tick to tick into `buffer` (optional). Sets `written` to the state's size; returns
/// [`Status::TOO_SMALL`] (nothing written) if that exceeds `capacity`, and
/// [`Status::NO_SNAPSHOT`] if the plugin cannot save its state. Called between ticks.
pub type SaveStateFn =
    unsafe extern "C" fn(instance: *mut c_void, buffer: *mut u8, capacity: usize, written: *mut usize) -> Status;
/// `load_state(instance, buffer, len)`: restore what `save_state` wrote (optional), so that the
/// following ticks repeat those after the save bit for bit.
pub type LoadStateFn = unsafe extern "C" fn(instance: *mut c_void, buffer: *const u8, len: usize) -> Status;

/// `allocations()`: the library's heap allocation count so far.
pub type AllocationsFn = unsafe extern "C" fn() -> u64;

/// The declaration a plugin library exports. `abi_version` and `declaration_size` come first
/// and never move, so any host can check them before reading the rest. Every function pointer
/// may be null in the bytes a library exports; the host refuses a declaration whose `create`,
/// `tick` or `destroy` is null.
#[repr(C)]
pub struct PluginDeclaration {
    /// Must equal the host's [`ABI_VERSION`].
    pub abi_version: u32,
    /// Must equal the host's `size_of::<PluginDeclaration>()`.
    pub declaration_size: u32,
    /// `size_of::<Frame>()` the plugin was built against.
    pub frame_size: u32,
    /// A [`PluginKind`] value.
    pub kind: u32,
    /// The plugin's name: NUL-terminated UTF-8, static, shorter than [`NAME_BYTES`] bytes (the
    /// host reads no further and refuses a name without its NUL there).
    pub name: *const c_char,
    /// [`fields`] bits the plugin reads.
    pub reads: u64,
    /// [`fields`] bits the plugin writes.
    pub writes: u64,
    /// Creates an instance (a [`CreateFn`]; required).
    pub create: Option<
        unsafe extern "C" fn(
            config: *const u8,
            config_len: usize,
            info: *const CreateInfo,
            out: *mut CreateResult,
        ) -> Status,
    >,
    /// One tick (a [`TickFn`]; required).
    pub tick: Option<unsafe extern "C" fn(instance: *mut c_void, frame: *mut Frame, slot: RowSlot) -> Status>,
    /// Frees an instance (a [`DestroyFn`]; required).
    pub destroy: Option<unsafe extern "C" fn(instance: *mut c_void)>,
    /// Constraint sets: pure row evaluation (an [`EvaluateFn`]; null if absent).
    pub evaluate: Option<unsafe extern "C" fn(instance: *const c_void, frame: *mut Frame, slot: RowSlot) -> Status>,
    /// Optional state saving (a [`SaveStateFn`]; null if absent).
    pub save_state: Option<
        unsafe extern "C" fn(instance: *mut c_void, buffer: *mut u8, capacity: usize, written: *mut usize) -> Status,
    >,
    /// Optional state loading (a [`LoadStateFn`]; null if absent).
    pub load_state: Option<unsafe extern "C" fn(instance: *mut c_void, buffer: *const u8, len: usize) -> Status>,
    /// Optional: heap allocations the library has made so far (an [`AllocationsFn`], the SDK's
    /// counting allocator; null if absent), so hosts and tests can check that ticks do not
    /// allocate.
    pub allocations: Option<unsafe extern "C" fn() -> u64>,
}

// SAFETY: a declaration is immutable static data (function pointers and a pointer to a static
// string); sharing it between threads is sound.
unsafe impl Sync for PluginDeclaration {}

/// The signature of the exported [`DECLARATION_SYMBOL`].
pub type DeclarationFn = unsafe extern "C" fn() -> *const PluginDeclaration;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_tile_the_frame_after_the_header() {
        let mut end = Frame::group_bytes(0).1;
        for (bit, name) in fields::NAMES {
            if bit == fields::ROWS {
                continue;
            }
            let (s, e) = Frame::group_bytes(bit);
            assert!(s <= e, "{name}");
            assert_eq!(s, end, "{name} does not follow its predecessor");
            end = e;
        }
        assert_eq!(end, Frame::HEAD_BYTES);
        assert_eq!(
            Frame::group_bytes(fields::ROWS),
            (Frame::HEAD_BYTES, core::mem::size_of::<Frame>())
        );
    }

    #[test]
    fn kinds_are_one_table() {
        for (i, k) in PluginKind::ALL.into_iter().enumerate() {
            assert_eq!(PluginKind::from_raw(k as u32), Some(k));
            assert_eq!(PluginKind::from_name(k.name()), Some(k));
            assert_eq!(k.phase() as usize, i);
            assert_eq!(k.writes().count_ones(), 1);
        }
    }
}
