//! `--realtime` pacing: tick k starts at start + k·dt (absolute deadlines, no drift). The loop
//! sleeps on the absolute clock until a margin before the deadline, then spins to it, so the
//! wake-up's own lateness is hidden (the tick's caches are not: see docs/benchmarks.md's realtime
//! figures). While pacing, the loop thread asks
//! for its memory locked, one CPU, realtime priority and a 1 ns timer slack; what the system
//! granted goes into the report, and everything is given back when the pacer is dropped.

use crate::report::Granted;
use std::time::Duration;

/// The narrowest early wake-up margin (ns). The margin adapts to the wake-ups seen, up to half
/// a tick: a `SCHED_FIFO` thread that spins most of every tick is stopped by the kernel's
/// realtime throttling (measured: 50 ms a second when it never sleeps).
const MIN_MARGIN_NS: u64 = 20_000;
/// The first early wake-up margin (ns).
const START_MARGIN_NS: u64 = 100_000;

/// Paces ticks to the wall clock.
pub struct Pacer {
    start_ns: u64,
    dt_ns: u64,
    /// How long before a deadline the sleep ends (ns), adapted to the wake-ups seen.
    margin_ns: u64,
    granted: Granted,
    restore: os::Restore,
}

impl Pacer {
    /// Starts pacing now (tick 0 is due at once) with ticks of `dt`; asks for the realtime
    /// settings.
    pub fn start(dt: Duration) -> Pacer {
        let mut granted = Granted::default();
        let restore = os::acquire(&mut granted);
        let dt_ns = dt.as_nanos().max(1) as u64;
        Pacer {
            start_ns: os::now_ns(),
            dt_ns,
            margin_ns: START_MARGIN_NS.min(dt_ns / 2),
            granted,
            restore,
        }
    }

    /// What the system granted.
    pub fn granted(&self) -> &Granted {
        &self.granted
    }

    /// Waits until tick `k` is due; returns how late it starts (ns, 0 when on time).
    pub fn wait(&mut self, k: u64) -> u64 {
        let due = self.start_ns.saturating_add(k.saturating_mul(self.dt_ns));
        let wake = due.saturating_sub(self.margin_ns);
        if os::now_ns() < wake {
            os::sleep_until_ns(wake);
            let woke = os::now_ns();
            // Woken after the deadline: the margin was too short; widen it at once. Woken well
            // within it: narrow it slowly (by 1/64), never below the floor.
            let widest = self.dt_ns / 2;
            let narrowest = MIN_MARGIN_NS.min(widest);
            if woke > due {
                self.margin_ns = (self.margin_ns * 2).clamp(narrowest, widest);
            } else if due - woke > self.margin_ns / 2 {
                self.margin_ns = (self.margin_ns - self.margin_ns / 64).clamp(narrowest, widest);
            }
        }
        let mut now = os::now_ns();
        while now < due {
            std::hint::spin_loop();
            now = os::now_ns();
        }
        now - due
    }
}

impl Drop for Pacer {
    fn drop(&mut self) {
        os::release(&self.restore);
    }
}

#[cfg(target_os = "linux")]
mod os {
    use crate::report::Granted;

    /// What to give back when pacing ends.
    pub struct Restore {
        locked: bool,
        affinity: Option<libc::cpu_set_t>,
        policy: Option<(libc::c_int, libc::sched_param)>,
        slack: Option<libc::c_ulong>,
    }

    fn last_error() -> String {
        std::io::Error::last_os_error().to_string()
    }

    /// Asks for locked memory, one CPU, `SCHED_FIFO` and a 1 ns timer slack, noting in
    /// `granted` what was given and what refused.
    pub fn acquire(granted: &mut Granted) -> Restore {
        let mut restore = Restore {
            locked: false,
            affinity: None,
            policy: None,
            slack: None,
        };
        // SAFETY: mlockall takes flags only.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            granted.memory_locked = true;
            restore.locked = true;
        } else {
            granted.refused.push(format!("mlockall: {}", last_error()));
        }
        // SAFETY: a zeroed cpu_set_t is a valid empty set; the calls get its true size.
        unsafe {
            let mut old: libc::cpu_set_t = std::mem::zeroed();
            let size = std::mem::size_of::<libc::cpu_set_t>();
            if libc::sched_getaffinity(0, size, &mut old) == 0 {
                // The last CPU allowed: the first ones take the system's interrupts more often.
                let cpu = (0..libc::CPU_SETSIZE as usize)
                    .rev()
                    .find(|&c| libc::CPU_ISSET(c, &old));
                if let Some(cpu) = cpu {
                    let mut one: libc::cpu_set_t = std::mem::zeroed();
                    libc::CPU_SET(cpu, &mut one);
                    if libc::sched_setaffinity(0, size, &one) == 0 {
                        granted.cpu = Some(cpu);
                        restore.affinity = Some(old);
                    } else {
                        granted.refused.push(format!("sched_setaffinity: {}", last_error()));
                    }
                }
            } else {
                granted.refused.push(format!("sched_getaffinity: {}", last_error()));
            }
        }
        // SAFETY: sched_param is plain data; the calls read or write the calling thread's policy.
        unsafe {
            let mut old: libc::sched_param = std::mem::zeroed();
            let old_policy = libc::sched_getscheduler(0);
            if old_policy >= 0 && libc::sched_getparam(0, &mut old) == 0 {
                // Below the kernel's own threads (which run at 99 and 50): the loop sleeps most of
                // each tick, and the kernel's realtime throttling bounds a runaway.
                let priority = 40.min(libc::sched_get_priority_max(libc::SCHED_FIFO));
                let param = libc::sched_param {
                    sched_priority: priority,
                };
                if libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) == 0 {
                    granted.fifo_priority = Some(priority);
                    restore.policy = Some((old_policy, old));
                } else {
                    granted.refused.push(format!("SCHED_FIFO: {}", last_error()));
                }
            }
        }
        // SAFETY: PR_GET/SET_TIMERSLACK take and return plain integers.
        unsafe {
            let old = libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0);
            if old >= 0 && libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) == 0 {
                granted.timer_slack_ns = Some(1);
                restore.slack = Some(old as libc::c_ulong);
            } else {
                granted.refused.push(format!("PR_SET_TIMERSLACK: {}", last_error()));
            }
        }
        restore
    }

    /// Gives back what [`acquire`] was granted.
    pub fn release(r: &Restore) {
        // SAFETY: each call restores a value read from the system by `acquire`.
        unsafe {
            if let Some(slack) = r.slack {
                libc::prctl(libc::PR_SET_TIMERSLACK, slack, 0, 0, 0);
            }
            if let Some((policy, param)) = &r.policy {
                libc::sched_setscheduler(0, *policy, param);
            }
            if let Some(set) = &r.affinity {
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), set);
            }
            if r.locked {
                libc::munlockall();
            }
        }
    }

    /// CLOCK_MONOTONIC (the clock `Instant` reads), in ns.
    pub fn now_ns() -> u64 {
        let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: ts is a valid timespec to write; CLOCK_MONOTONIC always exists on Linux.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
    }

    /// Sleeps until CLOCK_MONOTONIC reads `t` (ns), or a signal interrupts the sleep.
    pub fn sleep_until_ns(t: u64) {
        let ts = libc::timespec {
            tv_sec: (t / 1_000_000_000) as libc::time_t,
            tv_nsec: (t % 1_000_000_000) as libc::c_long,
        };
        // SAFETY: ts is a valid absolute time; the remainder is not used with TIMER_ABSTIME.
        unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
    }
}

#[cfg(not(target_os = "linux"))]
mod os {
    use crate::report::Granted;
    use std::sync::OnceLock;
    use std::time::Instant;

    /// Nothing to give back: only Linux' settings are asked for.
    pub struct Restore;

    pub fn acquire(granted: &mut Granted) -> Restore {
        granted
            .refused
            .push("memory locking, pinning and realtime priority: Linux only".into());
        Restore
    }

    pub fn release(_: &Restore) {}

    fn epoch() -> Instant {
        static EPOCH: OnceLock<Instant> = OnceLock::new();
        *EPOCH.get_or_init(Instant::now)
    }

    pub fn now_ns() -> u64 {
        epoch().elapsed().as_nanos() as u64
    }

    pub fn sleep_until_ns(t: u64) {
        let now = now_ns();
        if t > now {
            std::thread::sleep(std::time::Duration::from_nanos(t - now));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_never_start_before_their_deadline() {
        let dt = Duration::from_micros(500);
        let mut pacer = Pacer::start(dt);
        for k in 0..200u64 {
            let late = pacer.wait(k);
            let due = pacer.start_ns + k * pacer.dt_ns;
            let now = os::now_ns();
            assert!(now >= due, "tick {k} started {} ns early", due - now);
            assert!(
                now - due >= late,
                "tick {k}: reported {late} ns late, is {} ns",
                now - due
            );
            assert!(pacer.margin_ns <= pacer.dt_ns / 2);
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn what_was_granted_is_given_back() {
        // SAFETY: zeroed cpu_set_t is a valid empty set; the calls read the thread's own state.
        let read = || unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
            (
                libc::CPU_COUNT(&set),
                libc::sched_getscheduler(0),
                libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0),
            )
        };
        let before = read();
        let pacer = Pacer::start(Duration::from_millis(1));
        let during = read();
        if pacer.granted().cpu.is_some() {
            assert_eq!(during.0, 1, "pinned to one CPU");
        }
        if pacer.granted().fifo_priority.is_some() {
            assert_eq!(during.1, libc::SCHED_FIFO);
        }
        if pacer.granted().timer_slack_ns.is_some() {
            // Realtime threads have no slack at all (recent kernels read it back as 0).
            assert!(during.2 <= 1, "timer slack {}", during.2);
        }
        drop(pacer);
        assert_eq!(read(), before);
    }
}
