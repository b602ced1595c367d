//! What the supervisor carries from step to step: the QP's working set and the input history
//! its predictor extrapolates.

use crate::MAX_INPUTS;

/// What a [`Supervisor`](crate::Supervisor) carries from one step to the next, so a snapshot can restore it and
/// the following steps repeat bit for bit: the last QP's working set (the warm start), and the
/// last two outputs with the predictor of the next input that fitted best so far (sampled mode
/// linearises its exact one-step prediction at that predicted input first).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WarmStart {
    pub(crate) active: u128,
    /// u of the last two steps, newest first; `known` of them are valid.
    history: [[f64; MAX_INPUTS]; 2],
    known: u8,
    /// 0: the last input; 1: the one before (a period-2 input, e.g. at rest on a curved wall);
    /// 2: their linear extrapolation (a smooth input).
    predictor: u8,
}

impl WarmStart {
    /// Size of [`WarmStart::to_bytes`].
    pub const BYTES: usize = 8 * (3 + 2 * MAX_INPUTS);

    /// Little-endian words: the working set (2), `known` and `predictor` (1), the history.
    pub fn to_bytes(&self) -> [u8; WarmStart::BYTES] {
        let mut w = [0u64; 3 + 2 * MAX_INPUTS];
        w[0] = self.active as u64;
        w[1] = (self.active >> 64) as u64;
        w[2] = self.known as u64 | (self.predictor as u64) << 8;
        for (k, v) in self.history.iter().flatten().enumerate() {
            w[3 + k] = v.to_bits();
        }
        let mut out = [0u8; WarmStart::BYTES];
        for (k, word) in w.iter().enumerate() {
            out[8 * k..8 * k + 8].copy_from_slice(&word.to_le_bytes());
        }
        out
    }

    /// Back from [`WarmStart::to_bytes`]; `None` for a slice of the wrong size or values no
    /// supervisor writes.
    pub fn from_bytes(bytes: &[u8]) -> Option<WarmStart> {
        if bytes.len() != WarmStart::BYTES {
            return None;
        }
        let word = |k: usize| u64::from_le_bytes(bytes[8 * k..8 * k + 8].try_into().expect("8 bytes"));
        let (known, predictor) = ((word(2) & 0xff) as u8, (word(2) >> 8) as u8);
        if known > 2 || predictor > 2 || word(2) >> 16 != 0 {
            return None;
        }
        Some(WarmStart {
            active: word(0) as u128 | (word(1) as u128) << 64,
            history: std::array::from_fn(|h| std::array::from_fn(|k| f64::from_bits(word(3 + h * MAX_INPUTS + k)))),
            known,
            predictor,
        })
    }

    /// The last step's output, if there was one.
    #[inline]
    pub(crate) fn last(&self) -> Option<[f64; MAX_INPUTS]> {
        (self.known > 0).then_some(self.history[0])
    }

    /// The predicted input for this step, if there is a history.
    #[inline]
    pub(crate) fn predicted(&self) -> Option<[f64; MAX_INPUTS]> {
        let [last, before] = self.history;
        match (self.known, self.predictor) {
            (0, _) => None,
            (1, _) | (_, 0) => Some(last),
            (_, 1) => Some(before),
            _ => Some(std::array::from_fn(|k| 2.0 * last[k] - before[k])),
        }
    }

    /// Records this step's output `u` (m inputs, zero beyond): picks the predictor that would
    /// have come closest to it, then shifts the history.
    #[inline]
    pub(crate) fn record(&mut self, u: &[f64; MAX_INPUTS], m: usize) {
        if self.known == 2 {
            let [last, before] = &self.history;
            // Squared errors of: the last input, the one before, their extrapolation.
            let mut errors = [0.0f64; 3];
            for k in 0..m {
                let (l, b) = (last[k] - u[k], before[k] - u[k]);
                errors[0] += l * l;
                errors[1] += b * b;
                errors[2] += (2.0 * l - b) * (2.0 * l - b);
            }
            self.predictor = (0..3).fold(0, |best, p| if errors[p] < errors[best] { p } else { best }) as u8;
        }
        self.history[1] = self.history[0];
        self.history[0] = *u;
        self.known = (self.known + 1).min(2);
    }
}
