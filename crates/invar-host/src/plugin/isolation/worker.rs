//! The worker's side of process isolation: loads the plugin's library, creates the instance
//! and serves its calls on stdin and stdout.

use super::{as_bytes, parts, write_message};
use crate::plugin::{Declaration, blank_result, create_error, load_declaration};
use invar_abi::{CreateInfo, CreateResult, Frame, LogLevel, MAX_ROWS, RowSlot};
use std::cell::RefCell;
use std::io::Read;
use std::path::Path;

/// The worker's side: serves one plugin instance on stdin/stdout until told to destroy it or
/// the host goes away. Returns the process exit code.
pub fn serve() -> i32 {
    let mut input = std::io::stdin().lock();
    let read_message = |input: &mut std::io::StdinLock<'_>| -> Option<(u8, Vec<u8>)> {
        let mut head = [0u8; 5];
        input.read_exact(&mut head).ok()?;
        let len = u32::from_le_bytes(head[1..5].try_into().ok()?) as usize;
        let mut body = vec![0u8; len];
        input.read_exact(&mut body).ok()?;
        Some((head[0], body))
    };
    let mut scratch = Vec::new();
    let mut reply = |code: i32, error: &str, payload: &[u8]| {
        let parts = [&code.to_le_bytes()[..], error.as_bytes(), payload];
        let _ = write_message(&mut std::io::stdout().lock(), &mut scratch, b'R', &parts);
    };
    let Some((b'C', body)) = read_message(&mut input) else {
        return 2;
    };
    let Some([path, _name, config, info, scene, scene_path]) = parts::<6>(&body) else {
        return 2;
    };
    let decl: Declaration = match load_declaration(Path::new(&*String::from_utf8_lossy(path))) {
        Ok(d) => d,
        Err(e) => {
            reply(1, &e.to_string(), &[]);
            return 1;
        }
    };
    if info.len() != std::mem::size_of::<CreateInfo>() {
        return 2;
    }
    // SAFETY: the host sent a `CreateInfo`'s bytes. Its log callback and context are the
    // host's addresses (non-null, so a valid value of the fields' types) and are replaced here
    // before anything can call them.
    let mut info = unsafe { std::ptr::read_unaligned(info.as_ptr() as *const CreateInfo) };
    info.log = worker_log;
    info.log_context = std::ptr::null_mut();
    // The host's scene pointers mean nothing here: point them at the copies it sent, which
    // live until the end of this function (past the create call).
    info.scene = scene.as_ptr();
    info.scene_len = scene.len();
    info.scene_path = scene_path.as_ptr();
    info.scene_path_len = scene_path.len();
    let mut result = blank_result(decl.reads());
    // SAFETY: as the host's own create call: every pointer is valid for the call.
    let status = unsafe { (decl.raw_create())(config.as_ptr(), config.len(), &info, &mut result) };
    let code = if status.is_ok() { 0 } else { status.code.max(1) };
    let error = if status.is_ok() {
        String::new()
    } else {
        create_error(status, &result).to_wire()
    };
    reply(code, &error, as_bytes(&result, std::mem::size_of::<CreateResult>()));
    if !status.is_ok() || result.instance.is_null() {
        return 1;
    }
    let slot = RowSlot {
        offset: info.row_offset,
        count: result.row_count.min(MAX_ROWS as u32),
    };
    let mut frame = Box::new(Frame::new(1, 1, invar_abi::Supervised::Tool, info.dt));
    loop {
        match read_message(&mut input) {
            Some((tag @ (b'T' | b'E'), body)) => {
                let Some([bytes]) = parts::<1>(&body) else {
                    return 2;
                };
                let n = bytes.len().min(std::mem::size_of::<Frame>());
                // SAFETY: at most a frame's bytes of plain data into the worker's own frame.
                unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), &mut *frame as *mut Frame as *mut u8, n) };
                let (status, doing) = if tag == b'T' {
                    // SAFETY: the instance came from create and is alive; the frame is ours.
                    (unsafe { (decl.raw_tick())(result.instance, &mut *frame, slot) }, "tick")
                } else if let Some(evaluate) = decl.raw_evaluate() {
                    // SAFETY: as for the tick; `evaluate` does not advance the instance.
                    (unsafe { evaluate(result.instance, &mut *frame, slot) }, "evaluate")
                } else {
                    reply(1, "the plugin offers no evaluate", &[]);
                    continue;
                };
                let code = if status.is_ok() { 0 } else { status.code.max(1) };
                let error = if status.is_ok() {
                    String::new()
                } else {
                    let last = LAST_ERROR.with(|e| e.borrow().clone());
                    if last.is_empty() {
                        format!("{doing} returned error code {}", status.code)
                    } else {
                        last
                    }
                };
                reply(code, &error, as_bytes(&*frame, n));
            }
            Some((b'D', _)) | None => {
                // SAFETY: the instance is destroyed exactly once, here.
                unsafe { (decl.raw_destroy())(result.instance) };
                reply(0, "", &[]);
                return 0;
            }
            Some(_) => return 2,
        }
    }
}

/// The worker's logging callback: each line to the host as an `L` message.
///
/// # Safety
/// `message` must point to `len` readable bytes.
unsafe extern "C" fn worker_log(_: *mut std::ffi::c_void, level: u32, message: *const u8, len: usize) {
    if message.is_null() {
        return;
    }
    // SAFETY: guaranteed by the caller.
    let text = unsafe { std::slice::from_raw_parts(message, len) };
    if level == LogLevel::Error as u32 {
        LAST_ERROR.with(|e| *e.borrow_mut() = String::from_utf8_lossy(text).into_owned());
    }
    let _ = write_message(
        &mut std::io::stdout().lock(),
        &mut Vec::new(),
        b'L',
        &[&level.to_le_bytes(), text],
    );
}

thread_local! {
    /// The plugin's last error line in the worker: the message of a failing call.
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}
