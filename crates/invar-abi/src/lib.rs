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
//! The tick [`Frame`] is fixed-capacity: [`MAX_DOF`] joints, Cartesian vectors of 3, and
//! [`MAX_ROWS`] constraint rows. Each plugin declares which [`fields`] it reads and writes; the
//! host checks at load time that every field read is written earlier in the same tick.
//!
//! The C header `include/invar_plugin.h` is generated from this crate by cbindgen (a test
//! keeps it current).

#![no_std]

use core::ffi::{c_char, c_void};

/// The ABI version; bumped on every change to a type in this crate.
pub const ABI_VERSION: u32 = 1;
/// Name of the symbol every plugin library exports (NUL-terminated for `dlsym`).
pub const DECLARATION_SYMBOL: &[u8] = b"invar_plugin_declaration\0";
/// Joint capacity of the frame.
pub const MAX_DOF: usize = 8;
/// Constraint-row capacity of the frame, over all constraint plugins of a scene.
pub const MAX_ROWS: usize = 64;
/// Input capacity of a row's gain vector (the supervised system's input dimension, ≤ 8).
pub const MAX_INPUTS: usize = 8;
/// Bytes of a row name, NUL included.
pub const NAME_BYTES: usize = 48;
/// Bytes of an error message from `create`, NUL included.
pub const ERROR_BYTES: usize = 512;

/// Bits of [`PluginDeclaration::reads`] and [`PluginDeclaration::writes`]: frame field groups.
pub mod fields {
    /// `tick`, `time`, `dt`: written by the host.
    pub const TIME: u64 = 1 << 0;
    /// `q`, `qd`, `tool_position`, `tool_velocity`, `jacobian`, `jdot_qdot`: the sense phase.
    pub const ROBOT: u64 = 1 << 1;
    /// `measured_force`: the sense phase (F/T sensor model).
    pub const FORCE: u64 = 1 << 2;
    /// `state_position`, `state_velocity`: the supervised double integrator (host).
    pub const STATE: u64 = 1 << 3;
    /// `reference_*`: reference plugins.
    pub const REFERENCE: u64 = 1 << 4;
    /// `u_nominal`: nominal controllers.
    pub const U_NOMINAL: u64 = 1 << 5;
    /// `rows` (within the plugin's slot) and `row_count`: constraint sets.
    pub const ROWS: u64 = 1 << 6;
    /// `u_corrected` and `supervisor`: the supervisor.
    pub const U_CORRECTED: u64 = 1 << 7;
    /// `operator_force`: operator (world) plugins.
    pub const OPERATOR_FORCE: u64 = 1 << 8;
    /// What the host itself writes before any plugin runs.
    pub const HOST: u64 = TIME | ROBOT | FORCE | STATE;
}

/// The kind of a plugin, which fixes its phase in the tick.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PluginKind {
    /// Reference signals (writes `reference_*`).
    Reference = 1,
    /// Nominal controller (writes `u_nominal`).
    Nominal = 2,
    /// Constraint set (writes rows in its slot).
    Constraint = 3,
    /// Supervisor (writes `u_corrected`).
    Supervisor = 4,
    /// Acts on the world before the plant step (writes `operator_force`).
    Operator = 5,
}

impl PluginKind {
    /// The kind for a raw value, if valid.
    pub fn from_raw(v: u32) -> Option<PluginKind> {
        Some(match v {
            1 => PluginKind::Reference,
            2 => PluginKind::Nominal,
            3 => PluginKind::Constraint,
            4 => PluginKind::Supervisor,
            5 => PluginKind::Operator,
            _ => return None,
        })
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
    /// Number of robot joints.
    pub dof: u32,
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
    /// Host logging callback.
    pub log: LogFn,
    /// Opaque host context for `log`.
    pub log_context: *mut c_void,
}

/// What `create` hands back.
#[repr(C)]
pub struct CreateResult {
    /// The plugin's instance, passed to `tick` and `destroy`.
    pub instance: *mut c_void,
    /// Rows this plugin writes per tick (constraint sets; 0 otherwise).
    pub row_count: u32,
    /// Names of those rows, NUL-terminated UTF-8.
    pub row_names: [[u8; NAME_BYTES]; MAX_ROWS],
    /// On failure: a NUL-terminated UTF-8 message (naming the offending config key).
    pub error: [u8; ERROR_BYTES],
}

/// A constraint row: y and its derivatives below r, r, γ, and y⁽ʳ⁾ = b + aᵀu. Position rows on a
/// double integrator may attach their Hessian (first 3 × 3) for exact sampled prediction.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbiRow {
    /// y, ẏ, ÿ (first `degree` used).
    pub y: [f64; 3],
    /// Relative degree (1, 2 or 3).
    pub degree: u32,
    /// 1 if `hessian` is valid.
    pub has_hessian: u32,
    /// γ (0 for r = 1, negative otherwise).
    pub gamma: f64,
    /// aᵢ.
    pub a: [f64; MAX_INPUTS],
    /// bᵢ.
    pub b: f64,
    /// ∇²h for position rows (valid when `has_hessian == 1`).
    pub hessian: [[f64; 3]; 3],
}

impl AbiRow {
    /// An all-zero row of relative degree 1 (never binds).
    pub const EMPTY: AbiRow = AbiRow {
        y: [-1.0, 0.0, 0.0],
        degree: 1,
        has_hessian: 0,
        gamma: 0.0,
        a: [0.0; MAX_INPUTS],
        b: 0.0,
        hessian: [[0.0; 3]; 3],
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
    /// Padding.
    pub _reserved: u32,
    /// max Φᵢ.
    pub phi_max: f64,
}

/// The tick frame. The host owns it; plugins read and write the fields their declaration names.
/// Vectors of 3 are Cartesian (world frame, m, m/s, m/s², N).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// `size_of::<Frame>()` as the host built it.
    pub size: u32,
    /// Number of joints in use.
    pub dof: u32,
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
    /// Tool velocity ẋ = J q̇.
    pub tool_velocity: [f64; 3],
    /// Tool Jacobian J (3 × dof used).
    pub jacobian: [[f64; MAX_DOF]; 3],
    /// J̇q̇.
    pub jdot_qdot: [f64; 3],
    /// Force measured at the tool (operator on robot), from the F/T sensor model.
    pub measured_force: [f64; 3],
    /// Supervised double integrator: position (tool x, or the admittance reference x_d).
    pub state_position: [f64; 3],
    /// Supervised double integrator: velocity.
    pub state_velocity: [f64; 3],
    /// Reference position x_d(t) from a reference plugin.
    pub reference_position: [f64; 3],
    /// Reference velocity.
    pub reference_velocity: [f64; 3],
    /// Reference acceleration.
    pub reference_acceleration: [f64; 3],
    /// Nominal input u_nom (acceleration of the supervised system).
    pub u_nominal: [f64; 3],
    /// Corrected input u_cor.
    pub u_corrected: [f64; 3],
    /// External force the operator applies at the tool during the coming plant step.
    pub operator_force: [f64; 3],
    /// Rows in use (the sum of the constraint plugins' row counts).
    pub row_count: u32,
    /// Padding.
    pub _reserved: u32,
    /// Constraint rows; each constraint plugin writes its slot.
    pub rows: [AbiRow; MAX_ROWS],
    /// The supervisor's report.
    pub supervisor: SupervisorStatus,
}

impl Frame {
    /// A zeroed frame with `size` set.
    pub const fn new(dof: u32, dt: f64) -> Frame {
        Frame {
            size: core::mem::size_of::<Frame>() as u32,
            dof,
            tick: 0,
            time: 0.0,
            dt,
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            tool_position: [0.0; 3],
            tool_velocity: [0.0; 3],
            jacobian: [[0.0; MAX_DOF]; 3],
            jdot_qdot: [0.0; 3],
            measured_force: [0.0; 3],
            state_position: [0.0; 3],
            state_velocity: [0.0; 3],
            reference_position: [0.0; 3],
            reference_velocity: [0.0; 3],
            reference_acceleration: [0.0; 3],
            u_nominal: [0.0; 3],
            u_corrected: [0.0; 3],
            operator_force: [0.0; 3],
            row_count: 0,
            _reserved: 0,
            rows: [AbiRow::EMPTY; MAX_ROWS],
            supervisor: SupervisorStatus {
                considered: 0,
                binding: 0,
                feasible: 1,
                proposition1: 1,
                iterations: 0,
                _reserved: 0,
                phi_max: 0.0,
            },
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
/// and never move, so any host can check them before reading the rest.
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
    /// The plugin's name, NUL-terminated, static.
    pub name: *const c_char,
    /// [`fields`] bits the plugin reads.
    pub reads: u64,
    /// [`fields`] bits the plugin writes.
    pub writes: u64,
    /// Creates an instance.
    pub create: CreateFn,
    /// One tick.
    pub tick: TickFn,
    /// Frees an instance.
    pub destroy: DestroyFn,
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
