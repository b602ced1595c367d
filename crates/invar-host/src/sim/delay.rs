//! Actuation delay (`[control] delay_ticks`): the torque computed from the samples of tick k
//! acts from tick k + d on; and the prediction of the supervised state over the delay
//! (`[control] predict_delay`). Fixed capacity, no allocation.

use crate::scene::validate::MAX_DELAY_TICKS;
use invar_abi::{MAX_DOF, MAX_INPUTS};

const CAPACITY: usize = MAX_DELAY_TICKS as usize;

/// The torques in flight: a ring of the last `ticks` commands.
#[derive(Clone)]
pub(crate) struct Delay {
    ticks: usize,
    /// The oldest entry (applied next).
    head: usize,
    primed: bool,
    torques: [[f64; MAX_DOF]; CAPACITY],
}

impl Delay {
    /// A delay of `ticks ≤ MAX_DELAY_TICKS` (0: every torque acts in its own tick).
    pub(crate) fn new(ticks: u32) -> Delay {
        Delay {
            ticks: (ticks as usize).min(CAPACITY),
            head: 0,
            primed: false,
            torques: [[0.0; MAX_DOF]; CAPACITY],
        }
    }

    /// Queues this tick's torque and returns the torque that acts now: the one computed
    /// `ticks` ticks ago. Before the first command has come through, the first command acts
    /// (the controller is taken to have run at the initial state before the scene starts).
    pub(crate) fn pass(&mut self, tau: &[f64; MAX_DOF]) -> [f64; MAX_DOF] {
        if self.ticks == 0 {
            return *tau;
        }
        if !self.primed {
            self.torques[..self.ticks].fill(*tau);
            self.primed = true;
        }
        let out = self.torques[self.head];
        self.torques[self.head] = *tau;
        self.head = (self.head + 1) % self.ticks;
        out
    }

    /// Advances a double-integrator state (x, ẋ; `m` entries) over the delay, one tick of `dt`
    /// per torque in flight, oldest first, with the acceleration `accel` gives for that torque
    /// (held over its tick: exact zero-order hold): the state this tick's torque will act on.
    /// Before the first command nothing is in flight, and the state coasts.
    pub(crate) fn predict(
        &self,
        x: &mut [f64; MAX_INPUTS],
        v: &mut [f64; MAX_INPUTS],
        m: usize,
        dt: f64,
        accel: impl Fn(&[f64; MAX_DOF]) -> [f64; MAX_INPUTS],
    ) {
        for i in 0..self.ticks {
            let a = if self.primed {
                accel(&self.torques[(self.head + i) % self.ticks])
            } else {
                [0.0; MAX_INPUTS]
            };
            for k in 0..m.min(MAX_INPUTS) {
                x[k] += v[k] * dt + 0.5 * a[k] * dt * dt;
                v[k] += a[k] * dt;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tau(v: f64) -> [f64; MAX_DOF] {
        [v; MAX_DOF]
    }

    #[test]
    fn a_torque_acts_after_its_delay() {
        let mut d = Delay::new(2);
        // The first command fills the line; then each comes out two ticks after it went in.
        assert_eq!(d.pass(&tau(1.0))[0], 1.0);
        assert_eq!(d.pass(&tau(2.0))[0], 1.0);
        assert_eq!(d.pass(&tau(3.0))[0], 1.0);
        assert_eq!(d.pass(&tau(4.0))[0], 2.0);
        assert_eq!(d.pass(&tau(5.0))[0], 3.0);
        assert_eq!(Delay::new(0).pass(&tau(7.0))[0], 7.0);
    }

    #[test]
    fn the_prediction_integrates_the_torques_in_flight_oldest_first() {
        let (dt, mut d) = (0.001, Delay::new(3));
        for t in [1.0, 2.0, 3.0, 4.0] {
            d.pass(&tau(t));
        }
        // In flight: 2, 3, 4 (oldest first), from x = 0, v = 1, with acceleration = torque.
        let (mut x, mut v) = ([0.0; MAX_INPUTS], [0.0; MAX_INPUTS]);
        v[0] = 1.0;
        d.predict(&mut x, &mut v, 1, dt, |t| [t[0]; MAX_INPUTS]);
        // Closed form: v = 1 + 9 dt; x = dt (1 + (1 + 2dt) + (1 + 5dt)) + dt²/2 · 9.
        assert!((v[0] - (1.0 + 9.0 * dt)).abs() < 1e-15);
        assert!((x[0] - (3.0 * dt + 11.5 * dt * dt)).abs() < 1e-15);
    }
}
