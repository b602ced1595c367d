//! The host's side of process isolation: a plugin instance in a worker process, called over
//! its stdin and stdout within the call budget.

use super::{as_bytes, frame_bytes, parts, write_message};
use crate::plugin::{CallError, CreateError};
use invar_abi::{CreateInfo, CreateResult, Frame, LogLevel};
use std::io::Read;
use std::os::fd::AsRawFd;
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

/// A plugin instance living in a worker process.
pub(crate) struct Remote {
    child: Child,
    to: ChildStdin,
    from: ChildStdout,
    plugin: String,
    budget: Duration,
    dead: bool,
    /// The last message read (reused).
    buf: Vec<u8>,
    /// The next message to send (reused).
    out: Vec<u8>,
    /// The wait limit of the reply being read (for its message).
    limit: Duration,
}

/// The bytes at `ptr` (`len` of them), or none for a null pointer.
///
/// # Safety
/// A non-null `ptr` must point to `len` readable bytes that stay valid for `'a`.
unsafe fn raw_slice<'a>(ptr: *const u8, len: usize) -> &'a [u8] {
    if ptr.is_null() || len == 0 {
        return &[];
    }
    // SAFETY: guaranteed by the caller (see # Safety).
    unsafe { std::slice::from_raw_parts(ptr, len) }
}

impl Remote {
    /// Starts `worker` (program and arguments) and creates the plugin in it. Returns the remote
    /// and the plugin's create result.
    pub(crate) fn create(
        worker: &[String],
        library: &Path,
        entry_name: &str,
        config: &str,
        info: &CreateInfo,
        budget: Duration,
        create_budget: Duration,
    ) -> Result<(Remote, CreateResult), CreateError> {
        let failed = |e: CallError| CreateError::config_from_wire(&e.0).unwrap_or(CreateError::Failed(e.0));
        let (program, args) = worker
            .split_first()
            .ok_or_else(|| CreateError::Failed("no worker program".into()))?;
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| CreateError::Failed(format!("cannot start the plugin worker {program}: {e}")))?;
        let (Some(to), Some(from)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            return Err(CreateError::Failed("the plugin worker has no pipes".into()));
        };
        let mut remote = Remote {
            child,
            to,
            from,
            plugin: entry_name.to_string(),
            budget,
            dead: false,
            buf: Vec::new(),
            out: Vec::new(),
            limit: budget,
        };
        let path = library.to_string_lossy().into_owned();
        let info_bytes = as_bytes(info, std::mem::size_of::<CreateInfo>());
        // SAFETY: the host's create info points at its scene text and path (`sim/build.rs`), alive
        // for this create call, with their lengths.
        let (scene, scene_path) = unsafe {
            (
                raw_slice(info.scene, info.scene_len),
                raw_slice(info.scene_path, info.scene_path_len),
            )
        };
        let sent = write_message(
            &mut remote.to,
            &mut remote.out,
            b'C',
            &[
                path.as_bytes(),
                entry_name.as_bytes(),
                config.as_bytes(),
                info_bytes,
                // The scene and its path travel as bytes: the pointers in `info` are the host's.
                scene,
                scene_path,
            ],
        );
        if let Err(e) = sent {
            return Err(failed(remote.died(&format!("create could not be sent ({e})"))));
        }
        let (a, b) = remote.reply(create_budget, "create").map_err(failed)?;
        let payload = &remote.buf[a..b];
        if payload.len() != std::mem::size_of::<CreateResult>() {
            return Err(failed(remote.died("create's reply has the wrong size")));
        }
        // SAFETY: the payload holds exactly a `CreateResult`'s bytes, plain data for which any
        // bit pattern is valid (its instance pointer is the worker's and is never used here).
        let result = unsafe { std::ptr::read_unaligned(payload.as_ptr() as *const CreateResult) };
        Ok((remote, result))
    }

    /// One tick of the remote plugin on `frame` (its head and rows in use go there and back).
    pub(crate) fn tick(&mut self, frame: &mut Frame) -> Result<(), CallError> {
        self.call(b'T', "tick", frame)
    }

    /// The remote constraint set's pure `evaluate` on `frame` (as [`Remote::tick`]).
    pub(crate) fn evaluate(&mut self, frame: &mut Frame) -> Result<(), CallError> {
        self.call(b'E', "evaluate", frame)
    }

    /// Sends `frame` with `tag` and puts the reply's frame in its place.
    fn call(&mut self, tag: u8, doing: &str, frame: &mut Frame) -> Result<(), CallError> {
        if self.dead {
            return Err("its worker process has ended".into());
        }
        let n = frame_bytes(frame.row_count);
        if let Err(e) = write_message(&mut self.to, &mut self.out, tag, &[as_bytes(frame, n)]) {
            return Err(self.died(&format!("the {doing} could not be sent ({e})")));
        }
        let (a, b) = self.reply(self.budget, doing)?;
        let payload = &self.buf[a..b];
        if payload.len() != n {
            return Err(self.died(&format!("the {doing}'s reply has the wrong size")));
        }
        // SAFETY: `n` ≤ size_of::<Frame>() bytes of plain data (every bit pattern is a valid
        // value of the head's fields and of rows) into the exclusively borrowed frame.
        unsafe { std::ptr::copy_nonoverlapping(payload.as_ptr(), frame as *mut Frame as *mut u8, n) };
        Ok(())
    }

    /// Waits up to `limit` for the reply to `doing`, forwarding log lines; where its payload
    /// lies in `buf`, or the fault (the worker is killed on a timeout or a broken reply).
    fn reply(&mut self, limit: Duration, doing: &str) -> Result<(usize, usize), CallError> {
        self.limit = limit;
        let deadline = Instant::now() + limit;
        loop {
            let mut head = [0u8; 5];
            self.read_until(&mut head, deadline, doing)?;
            let len = u32::from_le_bytes([head[1], head[2], head[3], head[4]]) as usize;
            if len > 16 << 20 {
                return Err(self.died("sent a message of more than 16 MiB"));
            }
            let mut body = std::mem::take(&mut self.buf);
            body.resize(len, 0);
            self.read_until(&mut body, deadline, doing)?;
            match head[0] {
                b'L' => {
                    let Some([level, text]) = parts::<2>(&body).filter(|[l, _]| l.len() == 4) else {
                        return Err(self.died("sent a malformed log message"));
                    };
                    let text = String::from_utf8_lossy(text);
                    match u32::from_le_bytes([level[0], level[1], level[2], level[3]]) {
                        l if l == LogLevel::Error as u32 => tracing::error!(plugin = %self.plugin, "{text}"),
                        l if l == LogLevel::Warn as u32 => tracing::warn!(plugin = %self.plugin, "{text}"),
                        l if l == LogLevel::Info as u32 => tracing::info!(plugin = %self.plugin, "{text}"),
                        _ => tracing::debug!(plugin = %self.plugin, "{text}"),
                    }
                    self.buf = body;
                }
                b'R' => {
                    let Some([code, error, payload]) = parts::<3>(&body).filter(|[c, _, _]| c.len() == 4) else {
                        return Err(self.died("sent a malformed reply"));
                    };
                    let code = i32::from_le_bytes([code[0], code[1], code[2], code[3]]);
                    if code != 0 {
                        let error = String::from_utf8_lossy(error).into_owned();
                        return Err(CallError(if error.is_empty() {
                            format!("{doing} returned error code {code}")
                        } else {
                            error
                        }));
                    }
                    let start = payload.as_ptr() as usize - body.as_ptr() as usize;
                    let range = (start, start + payload.len());
                    self.buf = body;
                    return Ok(range);
                }
                _ => return Err(self.died("sent a message the host does not know")),
            }
        }
    }

    /// Fills `buf` from the worker by `deadline`, polling the pipe.
    fn read_until(&mut self, buf: &mut [u8], deadline: Instant, doing: &str) -> Result<(), CallError> {
        let mut filled = 0;
        while filled < buf.len() {
            let left = deadline.saturating_duration_since(Instant::now());
            let mut fd = libc::pollfd {
                fd: self.from.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            let ms = left.as_millis().min(i32::MAX as u128) as i32;
            // SAFETY: one valid pollfd for the duration of the call.
            let ready = unsafe { libc::poll(&mut fd, 1, ms) };
            if ready == 0 {
                let key = if doing == "create" {
                    "create_budget_ms"
                } else {
                    "call_budget_ms"
                };
                return Err(self.died(&format!(
                    "its {doing} did not return within the budget of {} ms ([limits] {key}); its worker process was killed",
                    self.limit.as_millis()
                )));
            }
            if ready < 0 {
                let e = std::io::Error::last_os_error();
                if e.kind() == std::io::ErrorKind::Interrupted {
                    continue;
                }
                return Err(self.died(&format!("waiting for its reply to {doing} failed ({e})")));
            }
            match self.from.read(&mut buf[filled..]) {
                Ok(0) => return Err(self.died(&format!("its worker process ended during {doing}"))),
                Ok(k) => filled += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.died(&format!("reading its reply to {doing} failed ({e})"))),
            }
        }
        Ok(())
    }

    /// Kills the worker (if it still runs) and says how it ended, after `what`.
    fn died(&mut self, what: &str) -> CallError {
        self.dead = true;
        let _ = self.child.kill();
        let how = match self.child.wait() {
            Ok(status) => {
                use std::os::unix::process::ExitStatusExt;
                match (status.code(), status.signal()) {
                    (Some(c), _) => format!("exited with status {c}"),
                    (None, Some(s)) => format!("killed by signal {s}{}", signal_name(s)),
                    _ => "ended".into(),
                }
            }
            Err(e) => format!("could not be waited for ({e})"),
        };
        CallError(format!("{what} (worker {how})"))
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        libc::SIGSEGV => " (SIGSEGV)",
        libc::SIGABRT => " (SIGABRT)",
        libc::SIGKILL => " (SIGKILL)",
        libc::SIGBUS => " (SIGBUS)",
        libc::SIGFPE => " (SIGFPE)",
        libc::SIGILL => " (SIGILL)",
        _ => "",
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        if !self.dead && write_message(&mut self.to, &mut self.out, b'D', &[]).is_ok() {
            let _ = self.reply(Duration::from_secs(1), "destroy");
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
