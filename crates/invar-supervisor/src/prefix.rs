//! Copies of a few leading entries of small fixed arrays (a row's gradient, velocity and Hessian
//! rows for `m` ≤ 6 inputs), written so that they stay inline: `copy_from_slice` over a
//! variable length becomes a call to `memcpy`, which on these 24-byte copies cost more than the
//! copy (about 50 such calls per tick for six rows).

/// `dst[..m] = src[..m]` (`m` clamped to both lengths), entry by entry.
#[inline(always)]
pub(crate) fn copy_prefix<const N: usize>(dst: &mut [f64; N], src: &[f64], m: usize) {
    for j in 0..N {
        // A conditional store: the loop is unrolled over N, never turned into a memcpy call.
        if j < m && j < src.len() {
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
