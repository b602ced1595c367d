//! Copies of a few leading entries of small fixed arrays (a row's gradient, velocity and Hessian
//! rows for `m` inputs), written so that they stay inline: `copy_from_slice` over a variable
//! length becomes a call to `memcpy`, which on these short copies costs more than the copy
//! (about 50 such calls per tick for six rows), and a loop over the whole capacity
//! ([`crate::MAX_INPUTS`] = 16) costs by it.

use invar_abi::AbiRow;

/// `dst[..m] = src[..m]` (`m` clamped to both lengths), entry by entry: a conditional copy over
/// the width that holds `m` ([`AbiRow::hessian_width`]: 4, 8 or the capacity, the one rule the
/// frame's copies and checks use), so that it costs by `m`.
#[inline(always)]
pub(crate) fn copy_prefix<const N: usize>(dst: &mut [f64; N], src: &[f64], m: usize) {
    let m = m.min(src.len()).min(N);
    match AbiRow::hessian_width(m) {
        4 => copy_within::<N, 4>(dst, src, m),
        8 => copy_within::<N, 8>(dst, src, m),
        _ => copy_within::<N, N>(dst, src, m),
    }
}

/// `dst[..m] = src[..m]` between two whole arrays, over the width that holds `m`
/// ([`AbiRow::hessian_width`]): a copy of a constant length (a few moves), which also copies
/// the entries from `m` to that width (readers of an `m`-input row ignore them).
#[inline(always)]
pub(crate) fn copy_width<const N: usize>(dst: &mut [f64; N], src: &[f64; N], m: usize) {
    match AbiRow::hessian_width(m) {
        4 if N >= 4 => dst[..4].copy_from_slice(&src[..4]),
        8 if N >= 8 => dst[..8].copy_from_slice(&src[..8]),
        _ => *dst = *src,
    }
}

/// `dst[..m] = src[..m]` for `m ≤ W` (and `m ≤ src.len()`), unrolled over `W`.
#[inline(always)]
fn copy_within<const N: usize, const W: usize>(dst: &mut [f64; N], src: &[f64], m: usize) {
    for j in 0..W.min(N) {
        // A conditional store: the loop is unrolled over W, never turned into a memcpy call.
        if j < m {
            dst[j] = src[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::copy_prefix;

    #[test]
    fn copies_only_the_prefix() {
        let mut d = [9.0; 6];
        copy_prefix(&mut d, &[1.0, 2.0, 3.0, 4.0], 3);
        assert_eq!(d, [1.0, 2.0, 3.0, 9.0, 9.0, 9.0]);
        // m beyond the source: the source's length bounds it.
        copy_prefix(&mut d, &[5.0, 6.0], 6);
        assert_eq!(d, [5.0, 6.0, 3.0, 9.0, 9.0, 9.0]);
    }
}
