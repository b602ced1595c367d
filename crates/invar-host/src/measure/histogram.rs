//! Tick timings in a fixed histogram: logarithmic buckets 1 % wide from 0.01 µs to 10 s, so
//! that memory does not grow with the run's length and recording a sample costs a logarithm
//! and an increment. Percentiles come out at a bucket's geometric middle (within 0.5 % of the
//! sample's value); the maximum is kept exactly.

use crate::report::Percentiles;

/// The smallest value resolved (µs); smaller ones count in the first bucket.
const LOWEST_US: f64 = 0.01;
/// Bucket width as a ratio.
const RATIO: f64 = 1.01;
/// Buckets: from `LOWEST_US` to beyond 1e7 µs (10 s); larger values count in the last one.
const BUCKETS: usize = 2084;

/// A histogram of durations (µs).
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Box<[u64; BUCKETS]>,
    n: u64,
    max: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram::new()
    }
}

impl Histogram {
    /// The median, the 99th percentile and the maximum.
    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            p50: self.quantile(0.5),
            p99: self.quantile(0.99),
            max: self.max(),
        }
    }

    /// An empty histogram (its buckets allocated once, here).
    pub fn new() -> Histogram {
        Histogram {
            counts: Box::new([0; BUCKETS]),
            n: 0,
            max: 0.0,
        }
    }

    /// Counts one sample (µs; negative or NaN count as 0).
    #[inline]
    pub fn record(&mut self, us: f64) {
        let us = if us.is_finite() && us > 0.0 { us } else { 0.0 };
        let k = if us <= LOWEST_US {
            0
        } else {
            (((us / LOWEST_US).ln() / RATIO.ln()) as usize + 1).min(BUCKETS - 1)
        };
        self.counts[k] += 1;
        self.n += 1;
        if us > self.max {
            self.max = us;
        }
    }

    /// Samples counted.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// Whether nothing was counted.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The value at quantile `q` ∈ [0, 1] (the sample of rank round((n − 1) q), to within its
    /// bucket), 0 when empty.
    pub fn quantile(&self, q: f64) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let rank = ((self.n - 1) as f64 * q.clamp(0.0, 1.0)).round() as u64;
        let mut seen = 0;
        for (k, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                if k == 0 {
                    return LOWEST_US.min(self.max);
                }
                // The bucket's geometric middle, never above the largest sample.
                let mid = LOWEST_US * RATIO.powf(k as f64 - 0.5);
                return mid.min(self.max);
            }
        }
        self.max
    }

    /// The largest sample.
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Samples at most `us` (to within a bucket: a bucket counts when its middle is ≤ `us`).
    pub fn count_at_most(&self, us: f64) -> u64 {
        let mut total = 0;
        for (k, &c) in self.counts.iter().enumerate() {
            let mid = if k == 0 {
                LOWEST_US
            } else {
                LOWEST_US * RATIO.powf(k as f64 - 0.5)
            };
            if mid > us {
                break;
            }
            total += c;
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_agree_with_sorted_samples_to_half_a_percent() {
        let mut h = Histogram::new();
        let mut samples: Vec<f64> = (0..100_000)
            .map(|i| {
                // A skewed spread over 1–5000 µs.
                let u = ((i as f64 * 0.618_033_988_75) % 1.0).max(1e-9);
                1.0 + 20.0 * (-u.ln()).powi(3)
            })
            .collect();
        for &s in &samples {
            h.record(s);
        }
        samples.sort_by(f64::total_cmp);
        for q in [0.0, 0.5, 0.9, 0.99, 0.999] {
            let exact = samples[((samples.len() - 1) as f64 * q).round() as usize];
            let got = h.quantile(q);
            assert!((got / exact - 1.0).abs() < 0.005, "q {q}: {got} against {exact}");
        }
        assert_eq!(h.max(), *samples.last().unwrap());
        assert_eq!(h.len(), 100_000);
        // Counts below a bound agree with the sorted samples to within a bucket's width.
        for bound in [2.0, 50.0, 1000.0] {
            let exact = samples.partition_point(|&s| s <= bound) as f64;
            let near = samples.partition_point(|&s| s <= bound * 1.011) as f64
                - samples.partition_point(|&s| s <= bound / 1.011) as f64;
            let got = h.count_at_most(bound) as f64;
            assert!((got - exact).abs() <= near, "≤ {bound}: {got} against {exact}");
        }
        assert_eq!(h.count_at_most(1e12), 100_000);
        // Out of range: counted, clamped.
        let mut h = Histogram::new();
        h.record(-1.0);
        h.record(f64::NAN);
        h.record(1e12);
        assert_eq!(h.len(), 3);
        assert_eq!(h.max(), 1e12);
    }
}
