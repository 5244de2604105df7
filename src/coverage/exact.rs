//! Exact filtered coverage.

use glam::DVec2;

use crate::filter::Filter;

/// `F(P, c) = ∫∫_P h(x - cx) h(y - cy)` for a convex, positive-area polygon `poly`.
pub fn coverage(poly: &[DVec2], filter: Filter, center: DVec2) -> f64 {
    let _ = (poly, filter, center);
    todo!()
}
