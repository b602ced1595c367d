//! The watchdog: an in-process plugin call that never returns (a tick that sleeps or spins, a
//! `create` that blocks) ends the run instead of hanging it.
//!
//! The host marks the start and the end of every in-process call in a beacon: plain atomic
//! stores from the one thread that calls plugins, no lock, no allocation, no clock. The
//! watchdog's own thread looks at the beacon every eighth of the open call's budget (at most
//! every 50 ms); once the same call has been open for longer than its budget (`[limits]
//! call_budget_ms` for a tick or an `evaluate`, `create_budget_ms` for `create`) it hands a
//! [`Hang`] to the handler given to [`Watchdog::start`], which typically writes the report and
//! ends the process (`invar run` exits with status 1). The call is detected between one and
//! 1.25 budgets after it began, plus the handler's time.
//!
//! The plugin's thread itself cannot be stopped safely: in process, the watchdog can only end
//! the run. `isolation = "process"` survives a hang and goes on without the plugin.

use crate::report::{Fault, Report, UNMEASURED, Unmeasured};
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Which plugin entry point a [`Hang`] is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Call {
    /// `create`.
    Create = 0,
    /// `tick`.
    Tick = 1,
    /// `evaluate` (the rows on the true state).
    Evaluate = 2,
}

impl Call {
    /// The entry point's name.
    pub fn name(self) -> &'static str {
        match self {
            Call::Create => "create",
            Call::Tick => "tick",
            Call::Evaluate => "evaluate",
        }
    }

    fn from_u32(v: u32) -> Call {
        match v {
            0 => Call::Create,
            2 => Call::Evaluate,
            _ => Call::Tick,
        }
    }
}

/// A call that stayed open beyond its budget.
#[derive(Debug, Clone, PartialEq)]
pub struct Hang {
    /// The plugin's scene entry name.
    pub plugin: String,
    /// The entry point.
    pub call: Call,
    /// The tick it was called in (0 for `create`).
    pub tick: u64,
    /// Its budget.
    pub budget: Duration,
    /// How long the watchdog saw it open.
    pub waited: Duration,
}

impl Hang {
    /// One line naming the plugin, the call and the budget.
    pub fn message(&self) -> String {
        let key = match self.call {
            Call::Create => "create_budget_ms",
            _ => "call_budget_ms",
        };
        format!(
            "its {} did not return within {:.0} ms ([limits] {key}; open {:.0} ms when the watchdog ended the run); \
             in process a call that never returns cannot be cut off: isolation = \"process\" survives it",
            self.call.name(),
            self.budget.as_secs_f64() * 1e3,
            self.waited.as_secs_f64() * 1e3,
        )
    }
}

/// What the calling thread writes and the watchdog reads.
#[derive(Debug, Default)]
struct Beacon {
    /// Calls begun plus calls ended: odd while a call is open. Written last on entry (Release),
    /// so that the fields below are those of the open call.
    seq: AtomicU64,
    plugin: AtomicU32,
    call: AtomicU32,
    tick: AtomicU64,
    budget_us: AtomicU64,
    /// Plugin names by id, registered while the scene is built.
    names: Mutex<Vec<String>>,
}

/// A handle to a running watchdog (cheap to clone; the thread ends when the last handle is
/// dropped).
#[derive(Debug, Clone)]
pub struct Watchdog {
    beacon: Arc<Beacon>,
}

impl Watchdog {
    /// Starts the watchdog's thread; `on_hang` runs on it, once, for the first call that stays
    /// open beyond its budget.
    pub fn start(on_hang: impl FnOnce(Hang) + Send + 'static) -> std::io::Result<Watchdog> {
        let beacon = Arc::new(Beacon::default());
        let watched = Arc::clone(&beacon);
        std::thread::Builder::new()
            .name("invar-watchdog".into())
            .spawn(move || {
                if let Some(hang) = watch(&watched) {
                    on_hang(hang);
                }
            })?;
        Ok(Watchdog { beacon })
    }

    /// Registers a plugin's name (while the scene is built); the id for [`Watchdog::enter`].
    pub(crate) fn register(&self, name: &str) -> u32 {
        let mut names = self.beacon.names.lock().unwrap_or_else(|e| e.into_inner());
        names.push(name.to_string());
        (names.len() - 1) as u32
    }

    /// Plugin `id` is being called (`call`, in `tick`, within `budget`). Only one thread calls.
    #[inline]
    pub(crate) fn enter(&self, id: u32, call: Call, tick: u64, budget: Duration) {
        let b = &*self.beacon;
        b.plugin.store(id, Ordering::Relaxed);
        b.call.store(call as u32, Ordering::Relaxed);
        b.tick.store(tick, Ordering::Relaxed);
        b.budget_us.store(budget.as_micros() as u64, Ordering::Relaxed);
        let s = b.seq.load(Ordering::Relaxed);
        b.seq.store(s | 1, Ordering::Release);
    }

    /// The call [`Watchdog::enter`] marked has returned.
    #[inline]
    pub(crate) fn leave(&self) {
        let s = self.beacon.seq.load(Ordering::Relaxed);
        self.beacon.seq.store((s | 1) + 1, Ordering::Release);
    }
}

/// The watchdog's loop: the first call open beyond its budget, or `None` once every handle but
/// the thread's own is gone.
fn watch(b: &Arc<Beacon>) -> Option<Hang> {
    // The open call the loop is timing (its sequence number) and when it first saw it.
    let mut timing: Option<(u64, Instant)> = None;
    loop {
        if Arc::strong_count(b) == 1 {
            return None;
        }
        let seq = b.seq.load(Ordering::Acquire);
        let budget = Duration::from_micros(b.budget_us.load(Ordering::Relaxed));
        let poll = (budget / 8).clamp(Duration::from_millis(1), Duration::from_millis(50));
        if seq & 1 == 1 {
            match timing {
                Some((s, since)) if s == seq => {
                    let waited = since.elapsed();
                    if waited > budget {
                        let (id, call, tick) = (
                            b.plugin.load(Ordering::Relaxed),
                            b.call.load(Ordering::Relaxed),
                            b.tick.load(Ordering::Relaxed),
                        );
                        // Still the same call: the fields read are its own.
                        if b.seq.load(Ordering::Acquire) == seq {
                            let names = b.names.lock().unwrap_or_else(|e| e.into_inner());
                            let plugin = names
                                .get(id as usize)
                                .cloned()
                                .unwrap_or_else(|| format!("plugin #{id}"));
                            return Some(Hang {
                                plugin,
                                call: Call::from_u32(call),
                                tick,
                                budget,
                                waited,
                            });
                        }
                    }
                }
                _ => timing = Some((seq, Instant::now())),
            }
        } else {
            timing = None;
        }
        std::thread::sleep(poll);
    }
}

impl Report {
    /// The report of a run the watchdog ended (`hang`), from `self`, a report of the same run
    /// made after its last completed checkpoint: the figures are those up to that tick
    /// (`ticks`), the hang is a fault, and every constraint set is unmeasured from then on, so
    /// that no gate passes on figures that stop before the run did.
    pub fn ended_by_watchdog(mut self, hang: &Hang) -> Report {
        let from = self.ticks;
        let reason = format!(
            "the watchdog ended the run at tick {}: {}'s {} did not return; figures cover ticks before {from}",
            hang.tick,
            hang.plugin,
            hang.call.name()
        );
        for p in self.plugins.iter().filter(|p| p.kind == "constraint") {
            if !self.unmeasured.iter().any(|u| u.set == p.name) {
                self.unmeasured.push(Unmeasured {
                    set: p.name.clone(),
                    since_tick: from,
                    reason: reason.clone(),
                });
            }
        }
        for c in &mut self.constraints {
            c.measured_on = UNMEASURED.into();
        }
        self.faults.push(Fault {
            tick: hang.tick,
            plugin: hang.plugin.clone(),
            message: format!("{}; the run ended", hang.message()),
        });
        self.faulted = true;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn a_call_open_beyond_its_budget_is_reported_once_and_short_calls_never() {
        let (tx, rx) = mpsc::channel();
        let w = Watchdog::start(move |h| tx.send(h).unwrap()).unwrap();
        let quick = w.register("quick");
        let slow = w.register("slow");
        let budget = Duration::from_millis(100);
        // Many short calls, each well within the budget.
        let start = Instant::now();
        while start.elapsed() < Duration::from_millis(300) {
            w.enter(quick, Call::Tick, 7, budget);
            std::thread::sleep(Duration::from_millis(2));
            w.leave();
        }
        assert!(rx.try_recv().is_err(), "a short call was reported");
        let begun = Instant::now();
        w.enter(slow, Call::Evaluate, 9, budget);
        let h = rx
            .recv_timeout(Duration::from_secs(5))
            .expect("the open call was not reported");
        let after = begun.elapsed();
        assert_eq!((h.plugin.as_str(), h.call, h.tick), ("slow", Call::Evaluate, 9));
        // Detected after one budget and before two (polled every budget/8).
        assert!(after >= budget && after < 2 * budget, "{after:?}");
        assert!(h.message().contains("evaluate did not return within 100 ms"));
    }
}
