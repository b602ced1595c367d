//! The plugin SDK: implement [`Plugin`] for one struct and add [`export_plugin!`]; the SDK
//! generates the `extern "C"` declaration and shims.
//!
//! The shims parse the plugin's TOML table into `Plugin::Config` (with `deny_unknown_fields`
//! on the author's struct, unknown keys are errors that name the key), catch every panic at the
//! boundary (`catch_unwind`, turned into [`Status::PANIC`]), and route [`Context`] logs to the
//! host's `tracing` through the host-owned callback. Plugins get time from the frame and never
//! read a clock.
//!
//! A plugin implements the trait of its kind — [`Reference`], [`Nominal`], [`Constraint`],
//! [`Supervisor`] or [`Operator`] — which sees the frame read-only and returns its own output;
//! the kind's wrapper declares the fields it writes. (The lower-level [`Plugin`] trait is what
//! the wrappers implement; it is there for plugins that need the whole frame.)
//!
//! ```
//! use invar_sdk::{Context, Frame, Nominal, NominalPlugin, fields};
//!
//! /// u_nom = k (x_d − x): a proportional controller.
//! pub struct Proportional { k: f64 }
//!
//! #[derive(serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! pub struct Config { k: f64 }
//!
//! impl Nominal for Proportional {
//!     invar_sdk::stateless!(); // nothing carried between ticks: snapshots are empty
//!     type Config = Config;
//!     const NAME: &'static core::ffi::CStr = c"proportional";
//!     const READS: u64 = fields::STATE | fields::REFERENCE;
//!     fn create(config: Config, _ctx: &Context) -> Result<Self, invar_sdk::Error> {
//!         Ok(Proportional { k: config.k })
//!     }
//!     fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
//!         for (i, u) in u.iter_mut().enumerate() {
//!             *u = self.k * (f.reference_position[i] - f.state_position[i]);
//!         }
//!         Ok(())
//!     }
//! }
//! invar_sdk::export_plugin!(NominalPlugin<Proportional>);
//! ```

/// The default `save_state`/`load_state` of every plugin trait: no snapshots.
macro_rules! default_state_methods {
    () => {
        /// Appends the state the instance carries from tick to tick to `out` (for snapshots).
        /// `Err(None)`, the default, says the plugin cannot: snapshots of its scenes fail with
        /// its name. Stateless plugins say so with [`stateless!`](crate::stateless).
        fn save_state(&self, out: &mut Vec<u8>) -> Result<(), Option<String>> {
            let _ = out;
            Err(None)
        }

        /// Restores what `save_state` wrote.
        fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
            let _ = bytes;
            Err(None)
        }
    };
}

pub mod config_key;
mod error;
pub mod harness;
mod heap;
mod kinds;
pub mod shim;
pub mod state;

pub use error::Error;
pub use heap::array_on_heap;
pub use invar_abi as abi;
pub use invar_abi::{
    AbiRow, CreateInfo, Frame, MAX_BODIES, MAX_DOF, MAX_INPUTS, MAX_ROWS, PluginKind, RowSlot, Status, Supervised,
    fields,
};
pub use kinds::{
    Constraint, ConstraintPlugin, Nominal, NominalPlugin, Operator, OperatorPlugin, Reference, ReferencePlugin,
    Supervisor, SupervisorPlugin,
};

use invar_abi::LogLevel;

/// What a plugin instance knows about its host: the creation info, the scene and the logging
/// callback.
pub struct Context {
    info: CreateInfo,
    scene: Option<String>,
    scene_path: Option<std::path::PathBuf>,
}

impl Context {
    /// Wraps the host's creation info, copying the scene text and path it points to (they are
    /// valid during `create` only; the copy's pointers are cleared).
    ///
    /// # Safety
    /// `info.scene` and `info.scene_path`, when not null, must point to `scene_len` and
    /// `scene_path_len` readable bytes, as the host's create info does during `create`.
    pub unsafe fn new(info: CreateInfo) -> Context {
        let text = |ptr: *const u8, len: usize| {
            (!ptr.is_null()).then(|| {
                // SAFETY: guaranteed by the caller (see # Safety).
                String::from_utf8_lossy(unsafe { std::slice::from_raw_parts(ptr, len) }).into_owned()
            })
        };
        let scene = text(info.scene, info.scene_len);
        let scene_path = text(info.scene_path, info.scene_path_len).map(std::path::PathBuf::from);
        let mut info = info;
        info.scene = core::ptr::null();
        info.scene_len = 0;
        info.scene_path = core::ptr::null();
        info.scene_path_len = 0;
        Context {
            info,
            scene,
            scene_path,
        }
    }

    /// The scene the plugin runs in, as TOML text (`None` in a test harness without one).
    pub fn scene_text(&self) -> Option<&str> {
        self.scene.as_deref()
    }

    /// The scene file's path: relative paths in the scene are relative to its directory.
    pub fn scene_path(&self) -> Option<&std::path::Path> {
        self.scene_path.as_deref()
    }

    /// The creation info (dt, joint count and limits, row slot offset).
    pub fn info(&self) -> &CreateInfo {
        &self.info
    }

    /// Number of robot joints.
    pub fn dof(&self) -> usize {
        self.info.dof as usize
    }

    /// Inputs of the supervised system: the length of a nominal controller's or a
    /// supervisor's output.
    pub fn inputs(&self) -> usize {
        self.info.inputs as usize
    }

    /// The supervised system (a host that sends an unknown value is treated as `Tool`).
    pub fn supervised(&self) -> Supervised {
        Supervised::from_raw(self.info.supervised).unwrap_or(Supervised::Tool)
    }

    /// Sends a log line to the host.
    pub fn log(&self, level: LogLevel, message: &str) {
        // SAFETY: the host guarantees `log` and `log_context` stay valid for the instance's life.
        unsafe { (self.info.log)(self.info.log_context, level as u32, message.as_ptr(), message.len()) }
    }

    /// Logs at info level.
    pub fn info_log(&self, message: &str) {
        self.log(LogLevel::Info, message);
    }

    /// Logs at warning level.
    pub fn warn(&self, message: &str) {
        self.log(LogLevel::Warn, message);
    }
}

/// A plugin: one struct, one implementation.
pub trait Plugin: Sized + 'static {
    /// The plugin's TOML table, deserialised (use `#[serde(deny_unknown_fields)]`).
    type Config: serde::de::DeserializeOwned;
    /// Name, as shown in logs and reports.
    const NAME: &'static core::ffi::CStr;
    /// Kind: fixes the tick phase.
    const KIND: PluginKind;
    /// [`fields`] read.
    const READS: u64;
    /// [`fields`] written.
    const WRITES: u64;

    /// Builds an instance from its configuration; an `Err` message names the offending key.
    fn create(config: Self::Config, ctx: &Context) -> Result<Self, crate::Error>;

    /// The [`fields`] this instance reads: [`Plugin::READS`] unless it needs less (never more).
    fn reads(&self) -> u64 {
        Self::READS
    }

    /// Names of the rows this plugin writes each tick (constraint sets); none by default.
    fn row_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// One tick: read the declared fields, write the declared outputs (rows only in `slot`).
    fn tick(&mut self, frame: &mut Frame, slot: RowSlot, ctx: &Context) -> Result<(), crate::Error>;

    /// Whether [`Plugin::evaluate`] is implemented (exported as the ABI's `evaluate`).
    const EVALUATES: bool = false;

    /// Constraint sets: the rows for the frame's state, into `slot`, without changing `self`.
    fn evaluate(&self, frame: &mut Frame, slot: RowSlot, ctx: &Context) -> Result<(), crate::Error> {
        let _ = (frame, slot, ctx);
        Err("this plugin has no evaluate".into())
    }

    default_state_methods!();
}

/// Inside a plugin's trait `impl` (of its kind, or of [`Plugin`]): the plugin keeps no state
/// between ticks, so a snapshot of it is empty.
#[macro_export]
macro_rules! stateless {
    () => {
        fn save_state(&self, _out: &mut Vec<u8>) -> Result<(), Option<String>> {
            Ok(())
        }
        fn load_state(&mut self, bytes: &[u8]) -> Result<(), Option<String>> {
            if bytes.is_empty() {
                Ok(())
            } else {
                Err(Some(format!(
                    "a stateless plugin got {} bytes of state",
                    bytes.len()
                )))
            }
        }
    };
}

/// Exports `$ty: Plugin` from this library as Invar's plugin declaration, and installs the
/// SDK's [`CountingAllocator`] as the library's global allocator so the host can verify that
/// ticks do not allocate. `export_plugin!(T, own_allocator)` leaves the allocator to the author.
#[macro_export]
macro_rules! export_plugin {
    ($ty:ty) => {
        #[global_allocator]
        static INVAR_ALLOCATOR: $crate::CountingAllocator = $crate::CountingAllocator::new();

        /// Allocations made by this library so far.
        extern "C" fn invar_allocations() -> u64 {
            INVAR_ALLOCATOR.count()
        }

        static INVAR_DECLARATION: $crate::abi::PluginDeclaration =
            $crate::shim::declaration::<$ty>(Some(invar_allocations));

        /// The plugin declaration Invar's host looks up.
        #[unsafe(no_mangle)]
        pub extern "C" fn invar_plugin_declaration() -> *const $crate::abi::PluginDeclaration {
            &INVAR_DECLARATION
        }
    };
    ($ty:ty, own_allocator) => {
        static INVAR_DECLARATION: $crate::abi::PluginDeclaration = $crate::shim::declaration::<$ty>(None);

        /// The plugin declaration Invar's host looks up.
        #[unsafe(no_mangle)]
        pub extern "C" fn invar_plugin_declaration() -> *const $crate::abi::PluginDeclaration {
            &INVAR_DECLARATION
        }
    };
}

/// The system allocator with a relaxed atomic count of allocations.
pub struct CountingAllocator {
    count: std::sync::atomic::AtomicU64,
}

impl CountingAllocator {
    /// A counter at zero.
    pub const fn new() -> CountingAllocator {
        CountingAllocator {
            count: std::sync::atomic::AtomicU64::new(0),
        }
    }

    /// Allocations (including reallocations) so far.
    pub fn count(&self) -> u64 {
        self.count.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl Default for CountingAllocator {
    fn default() -> Self {
        CountingAllocator::new()
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter has no
// effect on the memory handed out.
unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        self.count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { std::alloc::System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        self.count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { std::alloc::System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        self.count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}

pub mod kinematics;
/// Clamped cubic splines through waypoints (the `invar-spline` crate).
pub use invar_spline as spline;
pub mod testing;
