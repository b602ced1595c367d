//! Loading plugin libraries and calling them through the C ABI.
//!
//! Libraries are loaded once per path and never unloaded (their code may run until the process
//! ends). The declaration's version and size are read before anything else. Its parts:
//! `isolation` (a plugin in a worker process, client and worker), `watchdog` (a call that
//! never returns ends the run), `error` (why a load, a create or a call failed).

mod error;
pub(crate) mod isolation;
pub(crate) mod watchdog;

pub use error::{CallError, CreateError, LoadError};

use invar_abi::{
    ABI_VERSION, CreateFn, CreateInfo, CreateResult, DECLARATION_SYMBOL, DeclarationFn, DestroyFn, ERROR_BYTES,
    EvaluateFn, Frame, LogLevel, MAX_ROWS, NAME_BYTES, PluginDeclaration, PluginKind, RowSlot, Status, TickFn,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::c_void;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A checked declaration from a loaded library.
#[derive(Clone, Copy)]
pub struct Declaration {
    raw: &'static PluginDeclaration,
    /// The plugin's name, read once at load (bounded: see [`bounded_name`]).
    name: &'static str,
    create: CreateFn,
    tick: TickFn,
    destroy: DestroyFn,
}

impl Declaration {
    /// The checked `create` entry point (for the process-isolation worker).
    pub(crate) fn raw_create(&self) -> CreateFn {
        self.create
    }

    /// The checked `tick` entry point.
    pub(crate) fn raw_tick(&self) -> TickFn {
        self.tick
    }

    /// The checked `destroy` entry point.
    pub(crate) fn raw_destroy(&self) -> DestroyFn {
        self.destroy
    }

    /// The optional `evaluate` entry point.
    pub(crate) fn raw_evaluate(&self) -> Option<EvaluateFn> {
        self.raw.evaluate
    }

    /// The plugin's own name.
    pub fn name(&self) -> String {
        self.name.to_string()
    }

    /// The declared kind.
    pub fn kind(&self) -> PluginKind {
        PluginKind::from_raw(self.raw.kind).expect("checked at load")
    }

    /// Fields read.
    pub fn reads(&self) -> u64 {
        self.raw.reads
    }

    /// Fields written.
    pub fn writes(&self) -> u64 {
        self.raw.writes
    }

    /// The library's allocation count, if it keeps one.
    pub fn allocations(&self) -> Option<u64> {
        // SAFETY: an ABI function pointer of a library that is never unloaded.
        self.raw.allocations.map(|f| unsafe { f() })
    }

    /// Whether the plugin has the pure `evaluate` entry point (constraint sets).
    pub fn evaluates(&self) -> bool {
        self.raw.evaluate.is_some()
    }

    /// A value identifying the library (its declaration's address).
    pub fn identity(&self) -> *const () {
        self.raw as *const PluginDeclaration as *const ()
    }
}

static LIBRARIES: Mutex<Option<HashMap<PathBuf, Declaration>>> = Mutex::new(None);

/// Loads `path` (once per canonical path) and checks its declaration. The error explains what is
/// wrong: missing file or symbol, ABI version or declaration size mismatch, bad kind or name.
pub fn load_declaration(path: &Path) -> Result<Declaration, LoadError> {
    let canonical = path.canonicalize().map_err(|e| LoadError::Open {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut guard = LIBRARIES.lock().unwrap_or_else(|p| p.into_inner());
    let cache = guard.get_or_insert_with(HashMap::new);
    if let Some(d) = cache.get(&canonical) {
        return Ok(*d);
    }
    // SAFETY: loading a library runs its initialisers; plugin libraries are trusted code the
    // scene names explicitly, resolved only from the scene directory and the plugin directories.
    let library = unsafe { libloading::Library::new(&canonical) }.map_err(|e| LoadError::Load {
        path: canonical.clone(),
        reason: e.to_string(),
    })?;
    // Never unloaded: the library's code may run (and its instances live) until the process ends.
    let library: &'static libloading::Library = Box::leak(Box::new(library));
    // SAFETY: the symbol's type is fixed by the ABI (`DeclarationFn`); a library exporting the
    // name with another type is not an Invar plugin and breaks the ABI contract.
    let get: libloading::Symbol<'static, DeclarationFn> =
        unsafe { library.get(DECLARATION_SYMBOL) }.map_err(|_| LoadError::NoDeclaration {
            path: canonical.clone(),
        })?;
    // SAFETY: calling the exported declaration function takes no arguments and returns a pointer.
    let ptr = unsafe { get() };
    if ptr.is_null() {
        return Err(LoadError::NullDeclaration);
    }
    // Version and size first, read as plain u32s before the rest of the struct is trusted.
    // SAFETY: every declaration of every ABI version starts with these two u32 fields.
    let (version, size) = unsafe {
        (
            std::ptr::read(ptr as *const u32),
            std::ptr::read((ptr as *const u32).add(1)),
        )
    };
    if version != ABI_VERSION {
        return Err(LoadError::Version { found: version });
    }
    let expected = std::mem::size_of::<PluginDeclaration>() as u32;
    if size != expected {
        return Err(LoadError::DeclarationSize { found: size, expected });
    }
    // SAFETY: version and size match this host's definition, so the struct layout is ours; it
    // is static data of a library that is never unloaded.
    let raw: &'static PluginDeclaration = unsafe { &*ptr };
    if raw.frame_size != std::mem::size_of::<Frame>() as u32 {
        return Err(LoadError::FrameSize {
            found: raw.frame_size,
            expected: std::mem::size_of::<Frame>(),
        });
    }
    if PluginKind::from_raw(raw.kind).is_none() {
        return Err(LoadError::Kind(raw.kind));
    }
    // SAFETY: the declaration is 'static and its name is a pointer into the library, which is
    // never unloaded.
    let name = unsafe { bounded_name(raw.name) }?;
    let (Some(create), Some(tick), Some(destroy)) = (raw.create, raw.tick, raw.destroy) else {
        let missing: Vec<_> = [
            ("create", raw.create.is_none()),
            ("tick", raw.tick.is_none()),
            ("destroy", raw.destroy.is_none()),
        ]
        .iter()
        .filter(|(_, m)| *m)
        .map(|(n, _)| *n)
        .collect();
        return Err(LoadError::EntryPoints(missing));
    };
    let d = Declaration {
        raw,
        // Once per library (declarations are cached by path): a bounded leak, like the library.
        name: Box::leak(name.into_boxed_str()),
        create,
        tick,
        destroy,
    };
    cache.insert(canonical, d);
    Ok(d)
}

/// A declaration's name: NUL-terminated UTF-8 of fewer than [`NAME_BYTES`] bytes. The host
/// reads at most [`NAME_BYTES`] bytes, so a name without its NUL is refused instead of read on
/// into whatever memory follows it.
///
/// # Safety
///
/// `name` is null or points to at least one readable byte; if it holds no NUL within its first
/// [`NAME_BYTES`] bytes, those bytes must be readable (true of any string in a library's data,
/// short of one ending at the last bytes of a mapping).
unsafe fn bounded_name(name: *const std::ffi::c_char) -> Result<String, LoadError> {
    if name.is_null() {
        return Err(LoadError::Name("the declaration has no name".into()));
    }
    let mut bytes = Vec::with_capacity(NAME_BYTES);
    for i in 0..NAME_BYTES {
        // SAFETY: within the first NAME_BYTES bytes, stopping at the first NUL (the caller's
        // contract above).
        let b = unsafe { *name.add(i) } as u8;
        if b == 0 {
            return String::from_utf8(bytes).map_err(|_| LoadError::Name("the plugin name is not UTF-8".into()));
        }
        bytes.push(b);
    }
    Err(LoadError::Name(format!(
        "the plugin name has no terminating NUL within {NAME_BYTES} bytes (names are shorter than {NAME_BYTES} bytes)"
    )))
}

/// Per-instance context of the logging callback: the entry name and its last error message.
pub struct LogContext {
    plugin: String,
    last_error: RefCell<String>,
}

/// The host's logging callback: plugin log lines into `tracing`.
///
/// # Safety
/// `context` must be a `LogContext` pointer handed out by [`Instance::create`], and `message`
/// must point to `len` readable bytes.
unsafe extern "C" fn host_log(context: *mut c_void, level: u32, message: *const u8, len: usize) {
    if context.is_null() || message.is_null() {
        return;
    }
    // SAFETY: guaranteed by the caller (see # Safety).
    let (ctx, bytes) = unsafe {
        (
            &*(context as *const LogContext),
            std::slice::from_raw_parts(message, len),
        )
    };
    let text = String::from_utf8_lossy(bytes);
    match level {
        l if l == LogLevel::Error as u32 => {
            tracing::error!(plugin = %ctx.plugin, "{text}");
            if let Ok(mut e) = ctx.last_error.try_borrow_mut() {
                e.clear();
                e.push_str(&text);
            }
        }
        l if l == LogLevel::Warn as u32 => tracing::warn!(plugin = %ctx.plugin, "{text}"),
        l if l == LogLevel::Info as u32 => tracing::info!(plugin = %ctx.plugin, "{text}"),
        _ => tracing::debug!(plugin = %ctx.plugin, "{text}"),
    }
}

/// How to run a plugin in a worker process.
#[derive(Debug, Clone, Copy)]
pub struct Isolated<'a> {
    /// The worker's program and arguments.
    pub worker: &'a [String],
    /// The plugin's library, which the worker loads.
    pub library: &'a Path,
    /// The longest a tick may take before the worker is killed.
    pub budget: std::time::Duration,
    /// The longest `create` may take.
    pub create_budget: std::time::Duration,
}

/// A created plugin instance.
pub struct Instance {
    decl: Declaration,
    backend: Backend,
    /// The instance's row slot in the frame.
    pub slot: RowSlot,
    /// Names of its rows.
    pub row_names: Vec<String>,
    /// The fields it reads (its `create`'s answer, within the declaration's).
    pub reads: u64,
    log: Box<LogContext>,
    /// The watchdog its in-process calls are marked in, its id there and its call budget.
    watch: Option<(crate::Watchdog, u32, std::time::Duration)>,
}

/// Where an instance lives.
enum Backend {
    /// In this process: the pointer the library's `create` returned.
    Local(*mut c_void),
    /// In a worker process, which holds the library's pointer.
    Remote(crate::plugin::isolation::client::Remote),
}

/// A `CreateResult` for `create` to fill, with the declaration's `reads` as the default.
pub(crate) fn blank_result(reads: u64) -> CreateResult {
    CreateResult {
        instance: std::ptr::null_mut(),
        row_count: 0,
        _reserved: 0,
        reads,
        row_names: [[0; NAME_BYTES]; MAX_ROWS],
        error: [0; ERROR_BYTES],
    }
}

/// Why `create` failed (`status`, with the plugin's text in `out.error`): the ABI's
/// ``key `KEY`: …`` (the SDK's, or a C plugin's `invar_config_error`) is read here, once, into
/// [`CreateError::Config`].
pub(crate) fn create_error(status: Status, out: &CreateResult) -> CreateError {
    let msg = c_text(&out.error);
    let what = if status == Status::PANIC {
        "panicked in create"
    } else if status == Status::BAD_CONFIG {
        "bad config"
    } else {
        "create failed"
    };
    if let Some(e) = CreateError::config_from_wire(&msg) {
        e
    } else if msg.is_empty() {
        CreateError::Failed(what.to_string())
    } else if msg.starts_with("panicked") {
        CreateError::Failed(msg)
    } else {
        CreateError::Failed(format!("{what}: {msg}"))
    }
}

fn c_text(buf: &[u8]) -> String {
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..end]).into_owned()
}

impl Instance {
    /// Calls the plugin's `create` with its TOML table as text.
    pub fn create(
        decl: Declaration,
        entry_name: &str,
        config: &str,
        mut info: CreateInfo,
        row_offset: u32,
    ) -> Result<Instance, CreateError> {
        let log = Box::new(LogContext {
            plugin: entry_name.to_string(),
            last_error: RefCell::new(String::new()),
        });
        info.log = host_log;
        info.log_context = &*log as *const LogContext as *mut c_void;
        info.row_offset = row_offset;
        let mut out = Box::new(blank_result(decl.reads()));
        // SAFETY: all pointers are valid for the call; `config` is readable for its length.
        let status = unsafe { (decl.create)(config.as_ptr(), config.len(), &info, &mut *out) };
        Instance::created(decl, status, *out, log, row_offset, None)
    }

    /// [`Instance::create`] in a worker process, as `isolated` says.
    pub fn create_isolated(
        decl: Declaration,
        isolated: &Isolated<'_>,
        entry_name: &str,
        config: &str,
        mut info: CreateInfo,
        row_offset: u32,
    ) -> Result<Instance, CreateError> {
        let Isolated {
            worker,
            library,
            budget,
            create_budget,
        } = *isolated;
        let log = Box::new(LogContext {
            plugin: entry_name.to_string(),
            last_error: RefCell::new(String::new()),
        });
        info.row_offset = row_offset;
        let (remote, out) = crate::plugin::isolation::client::Remote::create(
            worker,
            library,
            entry_name,
            config,
            &info,
            budget,
            create_budget,
        )?;
        Instance::created(decl, Status::OK, out, log, row_offset, Some(remote))
    }

    fn created(
        decl: Declaration,
        status: Status,
        out: CreateResult,
        log: Box<LogContext>,
        row_offset: u32,
        remote: Option<crate::plugin::isolation::client::Remote>,
    ) -> Result<Instance, CreateError> {
        if !status.is_ok() {
            return Err(create_error(status, &out));
        }
        // A remote instance's pointer is the worker's (the worker checked it); never used here.
        if remote.is_none() && out.instance.is_null() {
            return Err(CreateError::Failed("create returned no instance".into()));
        }
        if out.reads & !decl.reads() != 0 {
            return Err(CreateError::Failed(format!(
                "create says the instance reads fields (bits {:#x}) its declaration does not",
                out.reads & !decl.reads()
            )));
        }
        let count = out.row_count.min(MAX_ROWS as u32);
        let row_names = (0..count as usize).map(|i| c_text(&out.row_names[i])).collect();
        Ok(Instance {
            decl,
            backend: match remote {
                Some(r) => Backend::Remote(r),
                None => Backend::Local(out.instance),
            },
            slot: RowSlot {
                offset: row_offset,
                count,
            },
            row_names,
            reads: out.reads,
            log,
            watch: None,
        })
    }

    /// The declaration.
    pub fn declaration(&self) -> Declaration {
        self.decl
    }

    /// One tick; on failure the plugin's last error message.
    pub fn tick(&mut self, frame: &mut Frame) -> Result<(), CallError> {
        let instance = match &mut self.backend {
            Backend::Remote(remote) => return remote.tick(frame),
            Backend::Local(instance) => *instance,
        };
        self.enter(crate::plugin::watchdog::Call::Tick, frame.tick);
        // SAFETY: `instance` came from this declaration's `create` and is alive; `frame` is
        // exclusively borrowed for the call.
        let status = unsafe { (self.decl.tick)(instance, frame, self.slot) };
        self.leave();
        if status.is_ok() {
            return Ok(());
        }
        Err(self.last_error(status, "tick"))
    }

    /// Whether [`Instance::evaluate`] is offered (the plugin has `evaluate`; a process-isolated
    /// one is called in its worker).
    pub fn has_evaluate(&self) -> bool {
        self.decl.raw.evaluate.is_some()
    }

    /// A constraint set's rows for `frame`'s state, into its slot, without advancing the
    /// instance (the ABI's `evaluate`); `None` if the plugin has no `evaluate`.
    pub fn evaluate(&mut self, frame: &mut Frame) -> Option<Result<(), CallError>> {
        let evaluate: EvaluateFn = self.decl.raw.evaluate?;
        let instance = match &mut self.backend {
            Backend::Remote(remote) => return Some(remote.evaluate(frame)),
            Backend::Local(instance) => *instance,
        };
        self.enter(crate::plugin::watchdog::Call::Evaluate, frame.tick);
        // SAFETY: `instance` came from this declaration's `create` and is alive; `frame` is
        // exclusively borrowed for the call; no tick runs meanwhile (the host is single-threaded
        // per simulation and calls it between plugin ticks).
        let status = unsafe { evaluate(instance, frame, self.slot) };
        self.leave();
        Some(if status.is_ok() {
            Ok(())
        } else {
            Err(self.last_error(status, "evaluate"))
        })
    }
}

impl Instance {
    /// Marks its in-process calls in `watchdog` (as plugin `id`, each within `budget`).
    pub(crate) fn watch(&mut self, watchdog: &crate::Watchdog, id: u32, budget: std::time::Duration) {
        if matches!(self.backend, Backend::Local(_)) {
            self.watch = Some((watchdog.clone(), id, budget));
        }
    }

    #[inline]
    fn enter(&self, call: crate::plugin::watchdog::Call, tick: u64) {
        if let Some((w, id, budget)) = &self.watch {
            w.enter(*id, call, tick, *budget);
        }
    }

    #[inline]
    fn leave(&self) {
        if let Some((w, ..)) = &self.watch {
            w.leave();
        }
    }

    /// The in-process instance, for the calls a worker does not serve (snapshots).
    fn local(&self) -> Result<*mut c_void, CallError> {
        match self.backend {
            Backend::Local(instance) => Ok(instance),
            Backend::Remote(_) => Err("does not support snapshots (it runs in a worker process)".into()),
        }
    }

    fn last_error(&self, status: Status, doing: &str) -> CallError {
        let msg = self.log.last_error.borrow().clone();
        CallError(if status == Status::NO_SNAPSHOT {
            format!("does not support snapshots (its {doing} says it keeps state it cannot save)")
        } else if msg.is_empty() {
            format!("{doing} returned error code {}", status.code)
        } else {
            msg
        })
    }

    /// The state the instance carries between ticks (`save_state`); an error if the plugin has
    /// no `save_state` or cannot save. Not for the tick path: it allocates.
    pub fn save_state(&mut self) -> Result<Vec<u8>, CallError> {
        let instance = self.local()?;
        let Some(save) = self.decl.raw.save_state else {
            return Err("does not support snapshots (no save_state)".into());
        };
        let mut buf = vec![0u8; 256];
        for _attempt in 0..2 {
            let mut written = 0usize;
            // SAFETY: `instance` is alive; `buf` has `buf.len()` writable bytes and `written`
            // is a valid `usize` for the call; no tick runs meanwhile (we hold `&mut self`).
            let status = unsafe { save(instance, buf.as_mut_ptr(), buf.len(), &mut written) };
            if status.is_ok() {
                buf.truncate(written.min(buf.len()));
                return Ok(buf);
            }
            if status != Status::TOO_SMALL {
                return Err(self.last_error(status, "save_state"));
            }
            buf.resize(written, 0);
        }
        Err("save_state asked for a larger buffer twice".into())
    }

    /// Restores what [`Instance::save_state`] returned.
    pub fn load_state(&mut self, state: &[u8]) -> Result<(), CallError> {
        let instance = self.local()?;
        let Some(load) = self.decl.raw.load_state else {
            return Err("does not support snapshots (no load_state)".into());
        };
        // SAFETY: `instance` is alive; `state` is readable for its length; no tick runs
        // meanwhile (we hold `&mut self`).
        let status = unsafe { load(instance, state.as_ptr(), state.len()) };
        if status.is_ok() {
            Ok(())
        } else {
            Err(self.last_error(status, "load_state"))
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // A remote instance is destroyed by its worker (`Remote`'s drop).
        if let Backend::Local(instance) = self.backend {
            // SAFETY: `instance` came from `create` and is destroyed exactly once, here.
            unsafe { (self.decl.destroy)(instance) };
        }
    }
}
