//! Filtered coverage of one convex polygon at one pixel (DESIGN §5).

pub mod exact;
