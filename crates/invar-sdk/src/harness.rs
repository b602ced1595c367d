//! A test harness for plugin authors: create a plugin and call its tick on frames the test
//! builds, through the same `extern "C"` entry points the host calls, without a robot, a plant
//! or the host (a debug-build test runs in milliseconds).
//!
//! ```
//! use invar_sdk::harness::Harness;
//! use invar_sdk::{Context, Frame, Nominal, NominalPlugin, fields};
//!
//! struct Spring;
//! impl Nominal for Spring {
//!     invar_sdk::stateless!();
//!     type Config = invar_sdk::harness::NoConfig;
//!     const NAME: &'static core::ffi::CStr = c"spring";
//!     const READS: u64 = fields::STATE;
//!     fn create(_: Self::Config, _: &Context) -> Result<Self, invar_sdk::Error> { Ok(Spring) }
//!     fn nominal(&mut self, f: &Frame, u: &mut [f64]) -> Result<(), invar_sdk::Error> {
//!         for (i, u) in u.iter_mut().enumerate() { *u = -f.state_position[i]; }
//!         Ok(())
//!     }
//! }
//!
//! let mut h = Harness::of::<NominalPlugin<Spring>>().create("").unwrap();
//! h.frame_mut().state_position[0] = 0.25;
//! h.tick().unwrap();
//! assert_eq!(h.frame().u_nominal[0], -0.25);
//! ```
//!
//! After every call the harness runs the host's own checks ([`invar_abi::check`], one
//! implementation for both): the status (an error carries the message the plugin logged), that
//! nothing outside the kind's output changed ([`PluginKind::writes`]; a constraint set only its
//! own row slot), and that the output is finite, within the scene's `[limits]` ([`Setup::limits`])
//! and well formed (rows of relative degree 1–3 with a braking γ, a known unit; a supervisor
//! status naming rows that exist).

use crate::Plugin;
use core::ffi::c_void;
use invar_abi::check::{FrameGuard, OutputLimits, group_names, output_fault};
use invar_abi::{
    AbiRow, CreateInfo, CreateResult, ERROR_BYTES, Frame, LogLevel, MAX_DOF, MAX_ROWS, NAME_BYTES, PluginDeclaration,
    PluginKind, RowSlot, Supervised,
};
use std::cell::RefCell;

pub use crate::testing::NoConfig;

/// What the host would tell a plugin at creation: the defaults are the ViSHaRD3 scenes'
/// (dt = 0.5 ms, 3 joints, the tool point supervised), joint limits unbounded.
pub struct Setup {
    declaration: PluginDeclaration,
    info: CreateInfo,
    /// The scene text and its path, for plugins that read the world from it.
    scene: Option<(String, String)>,
    /// The scene's `[limits]` on outputs.
    limits: OutputLimits,
}

/// One log line a plugin sent.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLine {
    /// Its level.
    pub level: LogLevel,
    /// Its text.
    pub message: String,
}

/// Log lines collected from one instance (boxed, so that its address is stable).
type Log = RefCell<Vec<LogLine>>;

/// A created plugin instance and the frame the test drives it with.
pub struct Harness {
    declaration: PluginDeclaration,
    kind: PluginKind,
    instance: *mut c_void,
    slot: RowSlot,
    /// The groups the instance reads (as its `create` left them).
    reads: u64,
    limits: OutputLimits,
    row_names: Vec<String>,
    frame: Box<Frame>,
    log: Box<Log>,
}

/// The logging callback the harness gives a plugin: collects the lines.
///
/// # Safety
/// `context` is the harness's `Log` (alive as long as the instance); `message` points to `len`
/// readable bytes.
unsafe extern "C" fn collect(context: *mut c_void, level: u32, message: *const u8, len: usize) {
    if context.is_null() || message.is_null() {
        return;
    }
    // SAFETY: guaranteed by the caller (the harness passes its own boxed log, see # Safety).
    let log = unsafe { &*(context as *const Log) };
    // SAFETY: as above.
    let bytes = unsafe { std::slice::from_raw_parts(message, len) };
    let level = match level {
        1 => LogLevel::Error,
        2 => LogLevel::Warn,
        3 => LogLevel::Info,
        _ => LogLevel::Debug,
    };
    if let Ok(mut lines) = log.try_borrow_mut() {
        lines.push(LogLine {
            level,
            message: String::from_utf8_lossy(bytes).into_owned(),
        });
    }
}

/// A log callback for [`Setup::info`] before the harness installs its own.
unsafe extern "C" fn ignore(_: *mut c_void, _: u32, _: *const u8, _: usize) {}

impl Harness {
    /// A setup for the Rust plugin `P` (a kind wrapper such as `NominalPlugin<MyController>`),
    /// called through the entry points [`crate::export_plugin!`] exports for it.
    pub fn of<P: Plugin>() -> Setup {
        Harness::for_declaration(crate::shim::declaration::<P>(None))
    }

    /// A setup for any declaration, e.g. one a test looked up in a C library.
    pub fn for_declaration(declaration: PluginDeclaration) -> Setup {
        Setup {
            declaration,
            info: CreateInfo::new(5e-4, 3, 3, Supervised::Tool, ignore),
            scene: None,
            limits: OutputLimits::DEFAULT,
        }
    }
}

impl Setup {
    /// The control period (s).
    pub fn dt(mut self, dt: f64) -> Setup {
        self.info.dt = dt;
        self
    }

    /// The arm's joint count (≤ [`MAX_DOF`]); with joints supervised, also the inputs.
    pub fn dof(mut self, dof: usize) -> Setup {
        self.info.dof = dof.min(MAX_DOF) as u32;
        if self.info.supervised == Supervised::Joints as u32 {
            self.info.inputs = self.info.dof;
        }
        self
    }

    /// The supervised system: `Tool` and `Reference` have 3 inputs, `Joints` one per joint.
    pub fn supervised(mut self, supervised: Supervised) -> Setup {
        self.info.supervised = supervised as u32;
        self.info.inputs = if supervised == Supervised::Joints {
            self.info.dof
        } else {
            3
        };
        self
    }

    /// Joint `k`'s position limits (rad or m).
    pub fn joint_limits(mut self, k: usize, lower: f64, upper: f64) -> Setup {
        if k < MAX_DOF {
            self.info.joint_lower[k] = lower;
            self.info.joint_upper[k] = upper;
        }
        self
    }

    /// The first row of a constraint set's slot (the rows of the sets before it).
    pub fn row_offset(mut self, offset: usize) -> Setup {
        self.info.row_offset = offset.min(MAX_ROWS) as u32;
        self
    }

    /// The scene the plugin is told it runs in (TOML text) and that scene's path: for plugins
    /// that read the world from it (`Context::scene_text`).
    pub fn scene(mut self, text: &str, path: &str) -> Setup {
        self.scene = Some((text.to_string(), path.to_string()));
        self
    }

    /// The scene's `[limits]` on outputs (default: the host's defaults).
    pub fn limits(mut self, limits: OutputLimits) -> Setup {
        self.limits = limits;
        self
    }

    /// The creation info the plugin will get (its log callback is the harness's).
    pub fn info(&self) -> &CreateInfo {
        &self.info
    }

    /// Creates the instance with `config`, a TOML table's body as in a scene's
    /// `[plugins.config]` (`"kp = 100.0"`; empty for none). An `Err` is the plugin's own
    /// message, or what the host would refuse (a bad declaration, too many rows).
    pub fn create(self, config: &str) -> Result<Harness, crate::Error> {
        let d = &self.declaration;
        let kind = PluginKind::from_raw(d.kind).ok_or_else(|| format!("unknown plugin kind {}", d.kind))?;
        let (Some(create), Some(_), Some(_)) = (d.create, d.tick, d.destroy) else {
            return Err("the declaration lacks create, tick or destroy".into());
        };
        if d.writes & !kind.writes() != 0 {
            return Err(crate::error!(
                "a {} plugin declares writing more than its output",
                kind.name()
            ));
        }
        let log: Box<Log> = Box::new(RefCell::new(Vec::new()));
        let mut info = self.info;
        info.log = collect;
        info.log_context = &*log as *const Log as *mut c_void;
        if let Some((text, path)) = &self.scene {
            info.scene = text.as_ptr();
            info.scene_len = text.len();
            info.scene_path = path.as_ptr();
            info.scene_path_len = path.len();
        }
        let mut out = Box::new(CreateResult {
            instance: std::ptr::null_mut(),
            row_count: 0,
            _reserved: 0,
            reads: d.reads,
            row_names: [[0; NAME_BYTES]; MAX_ROWS],
            error: [0; ERROR_BYTES],
        });
        // SAFETY: the config, the info and the result are valid for the call; the info's log
        // context is the boxed log, which the harness keeps as long as the instance.
        let status = unsafe { create(config.as_ptr(), config.len(), &info, &mut *out) };
        if !status.is_ok() || out.instance.is_null() {
            let end = out.error.iter().position(|&b| b == 0).unwrap_or(ERROR_BYTES);
            let message = String::from_utf8_lossy(&out.error[..end]).into_owned();
            return Err(if message.is_empty() {
                crate::error!("create returned error code {}", status.code)
            } else {
                crate::Error::from_abi_text(message)
            });
        }
        let offset = info.row_offset as usize;
        let count = out.row_count as usize;
        let mut harness = Harness {
            declaration: self.declaration,
            kind,
            instance: out.instance,
            slot: RowSlot {
                offset: offset as u32,
                count: count as u32,
            },
            reads: out.reads,
            limits: self.limits,
            row_names: out.row_names[..count.min(MAX_ROWS)]
                .iter()
                .map(|n| {
                    let end = n.iter().position(|&b| b == 0).unwrap_or(NAME_BYTES);
                    String::from_utf8_lossy(&n[..end]).into_owned()
                })
                .collect(),
            frame: Box::new(Frame::new(
                info.dof,
                info.inputs,
                Supervised::from_raw(info.supervised).unwrap_or(Supervised::Tool),
                info.dt,
            )),
            log,
        };
        if offset + count > MAX_ROWS {
            return Err(crate::error!(
                "{count} rows at offset {offset} exceed the frame's {MAX_ROWS}"
            ));
        }
        harness.frame.row_count = (offset + count) as u32;
        Ok(harness)
    }
}

impl Harness {
    /// The frame the next tick sees: set the fields the plugin reads.
    pub fn frame_mut(&mut self) -> &mut Frame {
        &mut self.frame
    }

    /// The frame as the last call left it.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// The plugin's kind.
    pub fn kind(&self) -> PluginKind {
        self.kind
    }

    /// A constraint set's row names, as the host would prefix them with the scene entry's.
    pub fn row_names(&self) -> &[String] {
        &self.row_names
    }

    /// A constraint set's rows, as the last call wrote them.
    pub fn rows(&self) -> &[AbiRow] {
        let s = self.slot.offset as usize;
        &self.frame.rows[s..s + self.slot.count as usize]
    }

    /// The supervised system's input count (the length of `u_nominal` and `u_corrected`).
    pub fn inputs(&self) -> usize {
        self.frame.inputs as usize
    }

    /// Everything the plugin has logged so far.
    pub fn logs(&self) -> Vec<LogLine> {
        self.log.borrow().clone()
    }

    /// One tick at the frame's `tick`/`time`; then advances both by one period. An `Err`
    /// says why the host would fault the plugin.
    pub fn tick(&mut self) -> Result<(), crate::Error> {
        let tick = self.declaration.tick.ok_or("no tick")?;
        self.checked_call("tick", |instance, frame, slot| {
            // SAFETY: the instance is live (created, not destroyed) and the frame exclusively
            // borrowed for the call.
            unsafe { tick(instance, frame, slot) }
        })?;
        self.frame.tick += 1;
        self.frame.time = self.frame.tick as f64 * self.frame.dt;
        Ok(())
    }

    /// A constraint set's pure `evaluate` on the frame (rows written, no state advanced).
    pub fn evaluate(&mut self) -> Result<(), crate::Error> {
        let evaluate = self.declaration.evaluate.ok_or("the plugin has no evaluate")?;
        self.checked_call("evaluate", |instance, frame, slot| {
            // SAFETY: as in `tick`.
            unsafe { evaluate(instance, frame, slot) }
        })
    }

    /// Calls `f` and checks its outcome with the host's own checks
    /// ([`invar_abi::check`]): the status, then ownership as for a plugin followed by one that
    /// reads every group, then the output against the setup's limits.
    fn checked_call(
        &mut self,
        what: &str,
        f: impl FnOnce(*mut c_void, *mut Frame, RowSlot) -> invar_abi::Status,
    ) -> Result<(), crate::Error> {
        let mut guard = FrameGuard::new(&self.frame, &[(self.kind, self.reads), (PluginKind::Supervisor, !0)]);
        let logged = self.log.borrow().len();
        let status = f(self.instance, &mut *self.frame, self.slot);
        if !status.is_ok() {
            let last = self.log.borrow()[logged..]
                .iter()
                .rev()
                .find(|l| l.level == LogLevel::Error)
                .map(|l| l.message.clone());
            return Err(crate::Error::new(
                last.unwrap_or_else(|| format!("{what} returned error code {}", status.code)),
            ));
        }
        if let Some(trespass) = guard.check(&mut self.frame, 0, self.kind, self.slot) {
            return Err(trespass.into());
        }
        if let Some(fault) = output_fault(&self.frame, self.kind, self.slot, &self.limits) {
            return Err(fault.into());
        }
        guard.accept(&self.frame, self.kind, self.slot);
        match guard.finish(&mut self.frame) {
            Some(groups) => Err(crate::error!(
                "wrote {} outside its output; restored",
                group_names(groups)
            )),
            None => Ok(()),
        }
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        if let Some(destroy) = self.declaration.destroy {
            // SAFETY: the instance came from this declaration's `create` and is destroyed once.
            unsafe { destroy(self.instance) }
        }
    }
}
