//! Large buffers filled in parallel. A render's frame buffers are fresh memory, and the first
//! write to each page of it is a page fault (1.5–2.5 µs a page here, against 0.4 µs to write
//! it again): filled by one thread, a 1920×1080 colour and depth buffer took about 18 ms,
//! filled by two about 10 ms. Buffers needed only while a band is drawn are band scratch
//! instead (`raster::bands::reset_scratch`).

use rayon::prelude::*;

/// Buffers shorter than this are filled by the calling thread (their pages are few).
const PARALLEL_MIN: usize = 1 << 16;

/// `vec![value; len]`, its pages first written by the worker threads.
pub fn filled<T: Copy + Send + Sync>(value: T, len: usize) -> Vec<T> {
    if len < PARALLEL_MIN {
        return vec![value; len];
    }
    let mut v = Vec::with_capacity(len);
    v.par_extend(rayon::iter::repeat_n(value, len));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_the_vec_macro_at_every_size() {
        for len in [0, 1, PARALLEL_MIN - 1, PARALLEL_MIN, 3 * PARALLEL_MIN + 7] {
            assert_eq!(filled(7u64, len), vec![7u64; len]);
        }
    }
}
