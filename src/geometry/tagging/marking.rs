//! Marking the tagged-pixel bitmap: every pixel whose filter footprint (the square of radius
//! `r` about its centre, closed) meets a segment, row span by row span.

use bitvec::vec::BitVec;
use glam::DVec2;
use rayon::prelude::*;

use crate::geometry::floor::{ceil_i64, floor_i64};

/// Marks the footprint pixels of every segment ([`mark_segment`] for each), a row span at a
/// time with word operations, in parallel over bands of words of the bitmap.
pub(super) fn mark_segments(
    pixels: &mut BitVec,
    width: u32,
    height: u32,
    segments: &[(DVec2, DVec2)],
    r: f64,
) {
    let w = width as usize;
    let raw = pixels.as_raw_mut_slice();
    if w == 0 || raw.is_empty() || segments.is_empty() {
        return;
    }
    let bits = usize::BITS as usize;
    let rows: Vec<(i64, i64)> = segments
        .iter()
        .map(|&(a, b)| footprint_rows(height, a, b, r))
        .collect();
    let bands = 4 * rayon::current_num_threads();
    let band_words = raw.len().div_ceil(bands).max(64);
    raw.par_chunks_mut(band_words)
        .enumerate()
        .for_each(|(k, words)| {
            let bit0 = k * band_words * bits;
            let bit1 = bit0 + words.len() * bits;
            let (row0, row1) = ((bit0 / w) as i64, ((bit1 - 1) / w) as i64);
            for (&(a, b), &(j0, j1)) in segments.iter().zip(&rows) {
                for j in j0.max(row0)..=j1.min(row1) {
                    if let Some((i0, i1)) = footprint_span(width, a, b, r, j) {
                        let row = j as usize * w;
                        let start = (row + i0 as usize).max(bit0);
                        let end = (row + i1 as usize + 1).min(bit1);
                        fill_bits(words, start.saturating_sub(bit0), end.saturating_sub(bit0));
                    }
                }
            }
        });
}

/// Sets bits `start..end` of `words` (least significant bit first, as the bitmap's order).
fn fill_bits(words: &mut [usize], start: usize, end: usize) {
    if start >= end {
        return;
    }
    let bits = usize::BITS as usize;
    let (w0, w1) = (start / bits, (end - 1) / bits);
    let low = !0usize << (start % bits);
    let high = !0usize >> (bits - 1 - (end - 1) % bits);
    if w0 == w1 {
        words[w0] |= low & high;
    } else {
        words[w0] |= low;
        words[w0 + 1..w1].fill(!0);
        words[w1] |= high;
    }
}

/// Marks every pixel whose footprint `[cx − r, cx + r] × [cy − r, cy + r]` meets the segment
/// `a–b` (conservatively: the footprint test uses closed intervals, so an edge exactly on the
/// footprint boundary tags the pixel).
pub fn mark_segment(pixels: &mut BitVec, width: u32, height: u32, a: DVec2, b: DVec2, r: f64) {
    let raw = pixels.as_raw_mut_slice();
    let bits = usize::BITS as usize;
    segment_footprint_pixels(width, height, a, b, r, |idx| {
        raw[idx / bits] |= 1usize << (idx % bits);
    });
}

/// Calls `f` with the row-major index of every pixel of a `width × height` image whose
/// footprint of radius `r` meets the segment `a–b` (closed intervals), row by row.
pub fn segment_footprint_pixels(
    width: u32,
    height: u32,
    a: DVec2,
    b: DVec2,
    r: f64,
    mut f: impl FnMut(usize),
) {
    let w = width as i64;
    let (j0, j1) = footprint_rows(height, a, b, r);
    for j in j0..=j1 {
        if let Some((i0, i1)) = footprint_span(width, a, b, r, j) {
            for i in i0..=i1 {
                f((j * w + i) as usize);
            }
        }
    }
}

/// The rows `j0..=j1` (within the image) whose footprints' y-range meets the segment `a–b`.
fn footprint_rows(height: u32, a: DVec2, b: DVec2, r: f64) -> (i64, i64) {
    // Pixel j's footprint spans y in [j + 0.5 - r, j + 0.5 + r].
    let j0 = ceil_i64(a.y.min(b.y) - r - 0.5).max(0);
    let j1 = floor_i64(a.y.max(b.y) + r - 0.5).min(height as i64 - 1);
    (j0, j1)
}

/// The pixels `i0..=i1` of row `j` (within the image) whose footprint meets the segment
/// `a–b`, if any.
fn footprint_span(width: u32, a: DVec2, b: DVec2, r: f64, j: i64) -> Option<(i64, i64)> {
    let cy = j as f64 + 0.5;
    // The part of the segment inside the footprint's y-range.
    let (t0, t1) = segment_y_range(a, b, cy - r, cy + r);
    if t0 > t1 {
        return None;
    }
    let xa = a.x + (b.x - a.x) * t0;
    let xb = a.x + (b.x - a.x) * t1;
    let i0 = ceil_i64(xa.min(xb) - r - 0.5).max(0);
    let i1 = floor_i64(xa.max(xb) + r - 0.5).min(width as i64 - 1);
    (i0 <= i1).then_some((i0, i1))
}
/// The parameter range `[t0, t1]` of `a + t(b − a)`, `t ∈ [0, 1]`, with `y0 ≤ y ≤ y1`.
fn segment_y_range(a: DVec2, b: DVec2, y0: f64, y1: f64) -> (f64, f64) {
    let dy = b.y - a.y;
    if dy == 0.0 {
        return if a.y >= y0 && a.y <= y1 {
            (0.0, 1.0)
        } else {
            (1.0, 0.0)
        };
    }
    let ta = (y0 - a.y) / dy;
    let tb = (y1 - a.y) / dy;
    (ta.min(tb).max(0.0), ta.max(tb).min(1.0))
}
