//! Large fixed-size scratch built where it lives: a plugin's rows with their Hessians (64 of
//! them are about 150 KB) made on the heap, never as a temporary on the caller's stack, whose
//! size the host's thread (or a user's) does not promise.

/// `N` copies of `value` in one heap allocation, built there (through a vector: no `N`-element
/// temporary on the stack, as `Box::new([value; N])` may make). For a plugin's `create`.
///
/// ```
/// let rows: Box<[f64; 4096]> = invar_sdk::array_on_heap(1.5);
/// assert!(rows.iter().all(|&v| v == 1.5));
/// ```
pub fn array_on_heap<T: Clone, const N: usize>(value: T) -> Box<[T; N]> {
    let Ok(array) = vec![value; N].into_boxed_slice().try_into() else {
        unreachable!("a vector of N elements is an array of N")
    };
    array
}
