//! Crow's partial-sum tables: `S(t)` stored at `N` evenly spaced points over the support
//! `[-r, r]` (the filter resolution `R_f` of the paper) and linearly interpolated between them.
//! `N` trades memory for accuracy; the error against the exact `S` falls as `O(N⁻²)` for
//! kernels whose `S` has a bounded second derivative.

use super::Filter;

/// `S(t)` sampled at `n` points `t_k = -r + 2r·k/(n-1)`, linearly interpolated.
#[derive(Clone, Debug)]
pub struct PartialSumTable {
    radius: f64,
    /// `(n - 1) / 2r`: table steps per pixel.
    scale: f64,
    values: Vec<f64>,
}

impl PartialSumTable {
    /// A table of `entries` points (at least 2) for `filter`.
    pub fn new(filter: Filter, entries: usize) -> Self {
        let n = entries.max(2);
        let radius = filter.radius();
        let step = 2.0 * radius / (n - 1) as f64;
        let values = (0..n)
            .map(|k| filter.partial_sum(-radius + step * k as f64))
            .collect();
        Self {
            radius,
            scale: (n - 1) as f64 / (2.0 * radius),
            values,
        }
    }

    /// Number of entries `N`.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Always false: a table has at least two entries.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Interpolated `S(t)`: 0 below `-r`, 1 above `r`.
    pub fn lookup(&self, t: f64) -> f64 {
        let pos = (t + self.radius) * self.scale;
        if pos <= 0.0 {
            return 0.0;
        }
        let last = self.values.len() - 1;
        if pos >= last as f64 {
            return 1.0;
        }
        let k = pos as usize;
        let frac = pos - k as f64;
        self.values[k] + (self.values[k + 1] - self.values[k]) * frac
    }

    /// Bytes held by the table.
    pub fn bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f64>()
    }
}
