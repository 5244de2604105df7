//! The exact path's integrals: the visible pieces of each layered polygon (its clipped part
//! within what nearer polygons left uncovered of the footprint), cut along the kernel's knot lines into cells on which
//! the weighted colour is a polynomial, each cell integrated by the rules of
//! [`super::quadrature`] (a product of two 1-D rules on rectangles, a collapsed triangle rule
//! elsewhere).

use glam::{DVec2, DVec3};

use super::layering::{Clipped, boxes_overlap};
use super::{DEPTH_EPSILON, Prepared, Reason, as_dvec3, point_bounds};
use crate::geometry::ScreenPolygon;
use crate::geometry::clip::{self, HalfPlane};

/// Relative tolerance of [`as_rectangle`]: a cell this close to its bounding box is
/// integrated as the box (an error of at most this fraction of the cell's weight).
const RECTANGLE_TOLERANCE: f64 = 1e-13;

impl Prepared<'_> {
    /// The exact pixel value of the footprint centred at `center`, which `clipped` reach, or
    /// why it has none: not layered, or the visible region outgrew the piece
    /// limit.
    ///
    /// Front to back, the footprint's part not yet covered is kept as disjoint convex pieces;
    /// each polygon's visible part is its clipped part within them, and is then taken out of
    /// them. The depth order comes from depth ranges where they settle it: the polygons sorted
    /// by the least depth of their clipped parts fall into clusters of overlapping ranges
    /// (within [`DEPTH_EPSILON`]), every cluster wholly in front of the next, and only within
    /// a cluster are pairs ordered by their planes ([`Prepared::layer`]). Once the footprint is
    /// covered, nothing behind is looked at (nor needs to be layered).
    pub(super) fn exact_value(&self, clipped: &[Clipped], center: DVec2) -> Result<DVec3, Reason> {
        let limit = self.options.max_pieces as usize;
        let ranges: Vec<(f64, f64)> = clipped.iter().map(|c| self.depth_range(c)).collect();
        let mut by_depth: Vec<usize> = (0..clipped.len()).collect();
        by_depth.sort_by(|&a, &b| {
            ranges[a]
                .0
                .total_cmp(&ranges[b].0)
                .then_with(|| self.tie(clipped[a].index, clipped[b].index))
        });
        let r = self.radius;
        // Each piece with the transmittance of the transparent layers in front of it
        // (`super::transparency`); 1 everywhere without transparency.
        let footprint = clip::rect(center.x - r, center.y - r, center.x + r, center.y + r);
        let mut uncovered: Vec<(Vec<DVec2>, f64)> = vec![(footprint, 1.0)];
        let mut next: Vec<(Vec<DVec2>, f64)> = Vec::new();
        let mut total_weight = 0.0;
        let mut color = DVec3::ZERO;
        let mut cluster: Vec<usize> = Vec::new();
        let mut at = 0;
        while at < by_depth.len() && !uncovered.is_empty() {
            let mut end = at + 1;
            let mut far = ranges[by_depth[at]].1;
            while end < by_depth.len() && ranges[by_depth[end]].0 <= far + DEPTH_EPSILON {
                far = far.max(ranges[by_depth[end]].1);
                end += 1;
            }
            cluster.clear();
            cluster.extend_from_slice(&by_depth[at..end]);
            at = end;
            if cluster.len() > 1 {
                // The tie order, as the pairwise order's ties want it.
                cluster.sort_by(|&a, &b| self.tie(clipped[a].index, clipped[b].index));
                let members: Vec<&Clipped> = cluster.iter().map(|&k| &clipped[k]).collect();
                let order = self.layer(&members).map_err(|n| Reason::from(&n))?;
                let ordered: Vec<usize> = order.iter().map(|&i| cluster[i]).collect();
                cluster = ordered;
            }
            for &k in &cluster {
                let ck = &clipped[k];
                let poly = &self.scene.polygons[ck.index];
                let alpha = f64::from(poly.alpha.clamp(0.0, 1.0));
                next.clear();
                for (piece, transmittance) in uncovered.drain(..) {
                    // Boxes only: after many cuts a piece may have edges too short to give a
                    // separating axis a reliable direction, and clipping needs none.
                    let (lo, hi) = point_bounds(&piece);
                    if !boxes_overlap(lo, hi, ck.lo, ck.hi) {
                        next.push((piece, transmittance));
                        continue;
                    }
                    let visible = clip::intersect(&piece, &ck.pts);
                    if clip::signed_area(&visible) > self.area_epsilon {
                        let m = self.moments(&visible, center);
                        // Exact (× 1) for opaque layers in front of nothing transparent.
                        let absorbed = transmittance * alpha;
                        total_weight += absorbed * m.x;
                        color += absorbed * color_integral(poly, center, m);
                        if alpha < 1.0 {
                            next.push((visible, transmittance * (1.0 - alpha)));
                        }
                    }
                    next.extend(
                        clip::subtract(&piece, &ck.pts)
                            .into_iter()
                            .filter(|p| clip::signed_area(p) > self.area_epsilon)
                            .map(|p| (p, transmittance)),
                    );
                }
                std::mem::swap(&mut uncovered, &mut next);
                if uncovered.len() > limit {
                    return Err(Reason::TooComplex);
                }
                if uncovered.is_empty() {
                    break;
                }
            }
        }
        Ok(color + (1.0 - total_weight) * as_dvec3(self.scene.background))
    }

    /// `(∫ w, ∫ w·(x − cx), ∫ w·(y − cy))` over a convex piece, `w = h(x − cx) h(y − cy)`.
    pub(super) fn moments(&self, piece: &[DVec2], center: DVec2) -> DVec3 {
        let (lo, hi) = point_bounds(piece);
        let mut acc = DVec3::ZERO;
        let mut slab = Vec::new();
        let mut cell = Vec::new();
        let mut tmp = Vec::new();
        for xs in self.cuts.windows(2) {
            let (x0, x1) = (center.x + xs[0], center.x + xs[1]);
            if x1 <= lo.x || x0 >= hi.x {
                continue;
            }
            clip_slab(piece, DVec2::X, x0, x1, lo.x, hi.x, &mut slab, &mut tmp);
            if slab.is_empty() {
                continue;
            }
            let (slo, shi) = point_bounds(&slab);
            for ys in self.cuts.windows(2) {
                let (y0, y1) = (center.y + ys[0], center.y + ys[1]);
                if y1 <= slo.y || y0 >= shi.y {
                    continue;
                }
                clip_slab(&slab, DVec2::Y, y0, y1, slo.y, shi.y, &mut cell, &mut tmp);
                if let Some((clo, chi)) = as_rectangle(&cell) {
                    acc += self.rectangle_moments(clo, chi, center);
                    continue;
                }
                for t in 1..cell.len().saturating_sub(1) {
                    acc += self.triangle_moments(cell[0], cell[t], cell[t + 1], center);
                }
            }
        }
        acc
    }

    /// Moments over an axis-aligned rectangle: the integrand is separable, so two 1-D
    /// Gauss–Legendre sums give `∫h`, `∫h·t` in each direction.
    pub(super) fn rectangle_moments(&self, lo: DVec2, hi: DVec2, center: DVec2) -> DVec3 {
        let line = |a: f64, b: f64| {
            let len = b - a;
            self.rule.line.iter().fold((0.0, 0.0), |(s0, s1), &(u, w)| {
                let t = a + u * len;
                let h = w * len * self.filter.eval(t);
                (s0 + h, s1 + h * t)
            })
        };
        let (x0, x1) = line(lo.x - center.x, hi.x - center.x);
        let (y0, y1) = line(lo.y - center.y, hi.y - center.y);
        DVec3::new(x0 * y0, x1 * y0, x0 * y1)
    }

    pub(super) fn triangle_moments(&self, a: DVec2, b: DVec2, c: DVec2, center: DVec2) -> DVec3 {
        let twice_area = (b - a).perp_dot(c - a);
        if twice_area <= 0.0 {
            return DVec3::ZERO;
        }
        let mut acc = DVec3::ZERO;
        for q in &self.rule.points {
            let p = a * q.l[0] + b * q.l[1] + c * q.l[2] - center;
            let w = q.w * self.filter.eval(p.x) * self.filter.eval(p.y);
            acc += DVec3::new(w, w * p.x, w * p.y);
        }
        acc * twice_area
    }
}

/// area that of the box, both to rounding), or `None`.
pub(super) fn as_rectangle(cell: &[DVec2]) -> Option<(DVec2, DVec2)> {
    if cell.len() < 4 {
        return None;
    }
    let (lo, hi) = point_bounds(cell);
    let size = hi - lo;
    let tol = RECTANGLE_TOLERANCE * (1.0 + lo.abs().max(hi.abs()).max_element());
    let near = |a: f64, b: f64| (a - b).abs() <= tol;
    let corners = cell
        .iter()
        .all(|p| (near(p.x, lo.x) || near(p.x, hi.x)) && (near(p.y, lo.y) || near(p.y, hi.y)));
    let full = clip::signed_area(cell) >= (1.0 - RECTANGLE_TOLERANCE) * size.x * size.y;
    (corners && full).then_some((lo, hi))
}

/// Clips `poly` to `lo ≤ axis·p ≤ hi`, skipping a side the polygon does not cross
/// (`min`, `max`: its extent along `axis`). The result goes to `out`.
#[allow(clippy::too_many_arguments)]
pub(super) fn clip_slab(
    poly: &[DVec2],
    axis: DVec2,
    lo: f64,
    hi: f64,
    min: f64,
    max: f64,
    out: &mut Vec<DVec2>,
    tmp: &mut Vec<DVec2>,
) {
    out.clear();
    out.extend_from_slice(poly);
    if min < lo {
        clip::clip_into(
            out,
            HalfPlane {
                normal: -axis,
                offset: -lo,
            },
            tmp,
        );
        std::mem::swap(out, tmp);
    }
    if max > hi && !out.is_empty() {
        clip::clip_into(
            out,
            HalfPlane {
                normal: axis,
                offset: hi,
            },
            tmp,
        );
        std::mem::swap(out, tmp);
    }
}

/// `∫ w · colour` over a piece from its moments: the colour plane is affine, so
/// `∫ w (a x + b y + c) = (a cx + b cy + c) ∫w + a ∫w dx + b ∫w dy`.
pub(super) fn color_integral(poly: &ScreenPolygon, center: DVec2, m: DVec3) -> DVec3 {
    let ch = |p: &crate::geometry::Plane| p.at(center.x, center.y) * m.x + p.a * m.y + p.b * m.z;
    DVec3::new(ch(&poly.color.r), ch(&poly.color.g), ch(&poly.color.b))
}

/// The knots with each interval cut into equal parts no wider than `max_width`.
pub(super) fn subdivide(knots: &[f64], max_width: f64) -> Vec<f64> {
    let mut out = vec![knots[0]];
    for w in knots.windows(2) {
        let parts = ((w[1] - w[0]) / max_width).ceil().max(1.0) as usize;
        for k in 1..parts {
            out.push(w[0] + (w[1] - w[0]) * k as f64 / parts as f64);
        }
        out.push(w[1]);
    }
    out
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::super::quadrature::TriangleRule;
    use super::super::{ReferenceOptions, SMOOTH_ORDER};
    use super::*;
    use crate::filter::Filter;
    use crate::geometry::ScreenScene;

    #[test]
    pub(super) fn box_moments_are_area_and_first_moments() {
        // Box kernel: ∫w = area of piece ∩ pixel, ∫w dx = area · (centroid.x − cx).
        let scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let prepared = Prepared::new(&scene, Filter::Box, &ReferenceOptions::DEFAULT);
        let tri = [
            DVec2::new(1.1, 1.2),
            DVec2::new(1.9, 1.4),
            DVec2::new(1.3, 1.8),
        ];
        let center = DVec2::new(1.5, 1.5);
        let m = prepared.moments(&tri, center);
        let area = clip::signed_area(&tri);
        let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
        assert!((m.x - area).abs() < 1e-15);
        assert!((m.y - area * (centroid.x - center.x)).abs() < 1e-15);
        assert!((m.z - area * (centroid.y - center.y)).abs() < 1e-15);
    }

    #[test]
    pub(super) fn rectangle_cells_match_the_triangle_rule() {
        let scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let center = DVec2::new(1.5, 1.5);
        for filter in Filter::ALL {
            let prepared = Prepared::new(&scene, filter, &ReferenceOptions::DEFAULT);
            // A cell inside one knot interval in each direction.
            let (lo, hi) = (DVec2::new(1.55, 1.6), DVec2::new(1.9, 1.95));
            let cell = clip::rect(lo.x, lo.y, hi.x, hi.y);
            assert_eq!(as_rectangle(&cell), Some((lo, hi)));
            let by_box = prepared.rectangle_moments(lo, hi, center);
            let by_triangles = prepared.triangle_moments(cell[0], cell[1], cell[2], center)
                + prepared.triangle_moments(cell[0], cell[2], cell[3], center);
            assert!(
                (by_box - by_triangles).abs().max_element() < 1e-15,
                "{filter}"
            );
        }
        let tri = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0 + 1e-9),
        ];
        assert_eq!(as_rectangle(&tri), None);
    }

    #[test]
    pub(super) fn gaussian_triangle_rule_is_converged() {
        // The Gaussian is not polynomial: compare the production rule on a cell-sized
        // triangle against a much higher order.
        let scene = ScreenScene::new(4, 4, Vec3::ZERO);
        let mut prepared = Prepared::new(&scene, Filter::Gaussian, &ReferenceOptions::DEFAULT);
        let center = DVec2::new(1.5, 1.5);
        let (a, b, c) = (
            DVec2::new(1.0, 1.0),
            DVec2::new(1.5, 1.1),
            DVec2::new(1.2, 1.5),
        );
        let production = prepared.triangle_moments(a, b, c, center);
        prepared.rule = TriangleRule::new(24);
        let fine = prepared.triangle_moments(a, b, c, center);
        let err = (production - fine).abs().max_element();
        println!("gaussian triangle rule {SMOOTH_ORDER}x{SMOOTH_ORDER} vs 24x24: {err:.1e}");
        assert!(err < 1e-15, "{err}");
    }

    #[test]
    pub(super) fn subdivision_keeps_the_knots() {
        let cuts = subdivide(&[-1.5, 1.5], 0.5);
        assert_eq!(cuts.len(), 7);
        assert_eq!(cuts[0], -1.5);
        assert_eq!(cuts[6], 1.5);
        assert!((cuts[3]).abs() < 1e-15);
    }
}
