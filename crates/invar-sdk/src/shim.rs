//! The `extern "C"` entry points generated for a [`Plugin`]: every one catches panics.

use crate::{Context, Plugin};
use core::ffi::c_void;
use invar_abi::{
    ABI_VERSION, CreateInfo, CreateResult, ERROR_BYTES, Frame, LogLevel, NAME_BYTES, PluginDeclaration, RowSlot, Status,
};
use std::panic::{AssertUnwindSafe, catch_unwind};

struct Instance<T> {
    plugin: T,
    ctx: Context,
}

/// The declaration for `T` (used by [`crate::export_plugin!`]).
pub const fn declaration<T: Plugin>(allocations: Option<invar_abi::AllocationsFn>) -> PluginDeclaration {
    PluginDeclaration {
        abi_version: ABI_VERSION,
        declaration_size: core::mem::size_of::<PluginDeclaration>() as u32,
        frame_size: core::mem::size_of::<Frame>() as u32,
        kind: T::KIND as u32,
        name: T::NAME.as_ptr(),
        reads: T::READS,
        writes: T::WRITES,
        create: Some(create::<T>),
        tick: Some(tick::<T>),
        destroy: Some(destroy::<T>),
        evaluate: if T::EVALUATES { Some(evaluate::<T>) } else { None },
        save_state: Some(save_state::<T>),
        load_state: Some(load_state::<T>),
        allocations,
    }
}

fn write_message(buf: &mut [u8], message: &str) {
    let n = message.len().min(buf.len() - 1);
    // Cut at a character boundary.
    let n = (0..=n).rev().find(|&i| message.is_char_boundary(i)).unwrap_or(0);
    buf[..n].copy_from_slice(&message.as_bytes()[..n]);
    buf[n] = 0;
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

thread_local! {
    /// Whether this thread is inside one of the entry points (where a panic is caught).
    static INSIDE: core::cell::Cell<bool> = const { core::cell::Cell::new(false) };
}

/// Silences the default panic output for panics inside the entry points, which are caught and
/// reported through the host's log instead. Other panics (a test's failing assertion, when a
/// test links the plugin through [`crate::harness`]) still reach the previous hook.
fn quiet_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !INSIDE.with(|i| i.get()) {
                previous(info)
            }
        }))
    });
}

/// Runs `f` with its panics caught and not printed.
fn guarded<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    quiet_panics();
    let outer = INSIDE.with(|i| i.replace(true));
    let result = catch_unwind(AssertUnwindSafe(f));
    INSIDE.with(|i| i.set(outer));
    result
}

/// # Safety
/// `config` must point to `config_len` readable bytes, `info` to a valid [`CreateInfo`] and
/// `out` to a writable [`CreateResult`], all for the duration of the call.
unsafe extern "C" fn create<T: Plugin>(
    config: *const u8,
    config_len: usize,
    info: *const CreateInfo,
    out: *mut CreateResult,
) -> Status {
    let result = guarded(|| {
        // SAFETY: guaranteed by the caller (see # Safety).
        let (bytes, info, out) = unsafe { (std::slice::from_raw_parts(config, config_len), *info, &mut *out) };
        out.instance = core::ptr::null_mut();
        out.row_count = 0;
        out.error[0] = 0;
        let text = match std::str::from_utf8(bytes) {
            Ok(t) => t,
            Err(_) => {
                write_message(&mut out.error, "configuration is not UTF-8");
                return Status::BAD_CONFIG;
            }
        };
        let config: T::Config = match toml::from_str(text) {
            Ok(c) => c,
            Err(e) => {
                write_message(&mut out.error, &crate::config_key::config_error(text, &e).to_string());
                return Status::BAD_CONFIG;
            }
        };
        // SAFETY: the host's info is valid for this create call (see # Safety), its scene
        // pointers included; the context copies what they point to.
        let ctx = unsafe { Context::new(info) };
        let plugin = match T::create(config, &ctx) {
            Ok(p) => p,
            Err(e) => {
                write_message(&mut out.error, &e.to_string());
                return Status::BAD_CONFIG;
            }
        };
        let names = plugin.row_names();
        if names.len() > invar_abi::MAX_ROWS {
            write_message(&mut out.error, "more rows than the frame's capacity");
            return Status::BAD_CONFIG;
        }
        out.row_count = names.len() as u32;
        for (slot, name) in out.row_names.iter_mut().zip(&names) {
            let mut buf = [0u8; NAME_BYTES];
            write_message(&mut buf, name);
            *slot = buf;
        }
        let reads = plugin.reads();
        if reads & !T::READS != 0 {
            write_message(&mut out.error, "the instance reads fields its declaration does not");
            return Status::BAD_CONFIG;
        }
        out.reads = reads;
        out.instance = Box::into_raw(Box::new(Instance { plugin, ctx })) as *mut c_void;
        Status::OK
    });
    match result {
        Ok(status) => status,
        Err(payload) => {
            let msg = format!("panicked in create: {}", panic_message(payload.as_ref()));
            // SAFETY: `out` is valid per the caller's contract.
            unsafe {
                let out = &mut *out;
                let mut buf = [0u8; ERROR_BYTES];
                write_message(&mut buf, &msg);
                out.error = buf;
                out.instance = core::ptr::null_mut();
            }
            Status::PANIC
        }
    }
}

/// # Safety
/// `instance` must come from this library's `create` and not be destroyed; `frame` must point
/// to a valid, exclusively borrowed [`Frame`].
unsafe extern "C" fn tick<T: Plugin>(instance: *mut c_void, frame: *mut Frame, slot: RowSlot) -> Status {
    if instance.is_null() || frame.is_null() {
        return Status::ERROR;
    }
    // SAFETY: guaranteed by the caller (see # Safety).
    let inst = unsafe { &mut *(instance as *mut Instance<T>) };
    // SAFETY: as above.
    let frame = unsafe { &mut *frame };
    let result = guarded(|| inst.plugin.tick(frame, slot, &inst.ctx));
    status_of(&inst.ctx, "tick", result)
}

/// A frame call's outcome as a [`Status`]; errors and panics are logged to the host.
fn status_of(ctx: &Context, call: &str, result: std::thread::Result<Result<(), crate::Error>>) -> Status {
    match result {
        Ok(Ok(())) => Status::OK,
        Ok(Err(error)) => {
            ctx.log(LogLevel::Error, &error.to_string());
            Status::ERROR
        }
        Err(payload) => {
            ctx.log(
                LogLevel::Error,
                &format!("panicked in {call}: {}", panic_message(payload.as_ref())),
            );
            Status::PANIC
        }
    }
}

/// # Safety
/// `instance` must come from this library's `create` and not be destroyed; `frame` must point
/// to a valid, exclusively borrowed [`Frame`]; no tick may run at the same time.
unsafe extern "C" fn evaluate<T: Plugin>(instance: *const c_void, frame: *mut Frame, slot: RowSlot) -> Status {
    if instance.is_null() || frame.is_null() {
        return Status::ERROR;
    }
    // SAFETY: guaranteed by the caller (see # Safety).
    let inst = unsafe { &*(instance as *const Instance<T>) };
    // SAFETY: as above.
    let frame = unsafe { &mut *frame };
    let result = guarded(|| inst.plugin.evaluate(frame, slot, &inst.ctx));
    status_of(&inst.ctx, "evaluate", result)
}

/// # Safety
/// `instance` must come from this library's `create` and not be used afterwards.
unsafe extern "C" fn destroy<T: Plugin>(instance: *mut c_void) {
    if instance.is_null() {
        return;
    }
    let _ = guarded(|| {
        // SAFETY: guaranteed by the caller (see # Safety): ownership returns to Rust once.
        drop(unsafe { Box::from_raw(instance as *mut Instance<T>) });
    });
}

/// # Safety
/// `instance` must come from this library's `create` and not be destroyed; `buffer` must point
/// to `capacity` writable bytes (or be null with `capacity` 0) and `written` to a writable
/// `usize`, all for the duration of the call; no tick may run at the same time.
unsafe extern "C" fn save_state<T: Plugin>(
    instance: *mut c_void,
    buffer: *mut u8,
    capacity: usize,
    written: *mut usize,
) -> Status {
    if instance.is_null() || written.is_null() || (buffer.is_null() && capacity > 0) {
        return Status::ERROR;
    }
    // SAFETY: guaranteed by the caller (see # Safety).
    let inst = unsafe { &*(instance as *const Instance<T>) };
    let result = guarded(|| {
        let mut state = Vec::new();
        inst.plugin.save_state(&mut state).map(|()| state)
    });
    match result {
        Ok(Ok(state)) => {
            // SAFETY: `written` is writable per the caller's contract.
            unsafe { *written = state.len() };
            if state.len() > capacity {
                return Status::TOO_SMALL;
            }
            if !state.is_empty() {
                // SAFETY: `buffer` holds `capacity` ≥ `state.len()` writable bytes.
                unsafe { core::ptr::copy_nonoverlapping(state.as_ptr(), buffer, state.len()) };
            }
            Status::OK
        }
        Ok(Err(None)) => Status::NO_SNAPSHOT,
        Ok(Err(Some(message))) => {
            inst.ctx.log(LogLevel::Error, &format!("save_state: {message}"));
            Status::ERROR
        }
        Err(payload) => {
            inst.ctx.log(
                LogLevel::Error,
                &format!("panicked in save_state: {}", panic_message(payload.as_ref())),
            );
            Status::PANIC
        }
    }
}

/// # Safety
/// `instance` must come from this library's `create` and not be destroyed; `buffer` must point
/// to `len` readable bytes (or be null with `len` 0) for the duration of the call; no tick may
/// run at the same time.
unsafe extern "C" fn load_state<T: Plugin>(instance: *mut c_void, buffer: *const u8, len: usize) -> Status {
    if instance.is_null() || (buffer.is_null() && len > 0) {
        return Status::ERROR;
    }
    // SAFETY: guaranteed by the caller (see # Safety).
    let inst = unsafe { &mut *(instance as *mut Instance<T>) };
    let bytes: &[u8] = if len == 0 {
        &[]
    } else {
        // SAFETY: `buffer` holds `len` readable bytes per the caller's contract.
        unsafe { std::slice::from_raw_parts(buffer, len) }
    };
    let result = guarded(|| inst.plugin.load_state(bytes));
    match result {
        Ok(Ok(())) => Status::OK,
        Ok(Err(None)) => Status::NO_SNAPSHOT,
        Ok(Err(Some(message))) => {
            inst.ctx.log(LogLevel::Error, &format!("load_state: {message}"));
            Status::ERROR
        }
        Err(payload) => {
            inst.ctx.log(
                LogLevel::Error,
                &format!("panicked in load_state: {}", panic_message(payload.as_ref())),
            );
            Status::PANIC
        }
    }
}
