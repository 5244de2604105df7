//! Discrete point kernels: weighted sample offsets around a pixel centre. Crow's Fig. 5 (nine
//! equal points, "tripling the resolution") and Fig. 6 (25 unequally weighted points) are
//! kernels of this kind; supersampling down-filters with them.

/// Sample offsets `(dx, dy)` from the pixel centre, in pixels, with weights summing to 1.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteKernel {
    /// Offsets from the pixel centre, pixels.
    pub offsets: Vec<(f64, f64)>,
    /// One weight per offset; they sum to 1.
    pub weights: Vec<f64>,
}

impl DiscreteKernel {
    /// Crow Fig. 5: a 3 × 3 grid of equal weights at offsets `{-⅓, 0, ⅓}`, the sub-pixel
    /// centres of a pixel split in three each way.
    pub fn grid3() -> Self {
        Self::separable(&[-1.0 / 3.0, 0.0, 1.0 / 3.0], &[1.0 / 3.0; 3])
    }

    /// Crow Fig. 6: a 5 × 5 grid at offsets `{-0.8, -0.4, 0, 0.4, 0.8}` with binomial weights
    /// `(1 4 6 4 1)/16` each way (spacing 0.4 px, so the kernel spans about two sample
    /// intervals as the paper's filters do).
    pub fn binomial5() -> Self {
        let w = [1.0, 4.0, 6.0, 4.0, 1.0].map(|v: f64| v / 16.0);
        Self::separable(&[-0.8, -0.4, 0.0, 0.4, 0.8], &w)
    }

    /// The outer product of a 1-D set of offsets and weights.
    pub fn separable(offsets: &[f64], weights: &[f64]) -> Self {
        let mut o = Vec::new();
        let mut w = Vec::new();
        for (&dy, &wy) in offsets.iter().zip(weights) {
            for (&dx, &wx) in offsets.iter().zip(weights) {
                o.push((dx, dy));
                w.push(wx * wy);
            }
        }
        Self {
            offsets: o,
            weights: w,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// True when the kernel has no points.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }
}
