//! Filtered first moments of one convex polygon at one pixel (DESIGN §7, "Shading").
//!
//! Beside the filtered coverage `F = ∫∫_P H(p − c)` (§5) a region has the filtered first
//! moments about the pixel centre `c`,
//!
//! ```text
//! M = ∫∫_P H(p − c) · (p − c) dp      (two components, Mx and My)
//! ```
//!
//! and for a colour that is affine over the region, `col(p) = col(c) + ∇col · (p − c)`, the
//! filtered colour is exactly `col(c)·F + ∇col·M` ([`Moments::integrate`]): what Crow's
//! equation (3) gives for a shaded polygon, where `col(c)·F` alone is exact only for flat
//! colour.
//!
//! The moments are the same edge integrals as `F`, one power higher. With `S(t) = ∫_{-r}^t h`
//! (Crow's partial sum) and its first-moment twin `T(t) = ∫_{-r}^t s·h(s) ds`
//! ([`Filter::first_moment`], zero at both ends for these symmetric kernels), Green's theorem
//! with the weights `x − cx` and `y − cy` gives, per edge block and with `F`'s sign,
//!
//! ```text
//! F  = ± ∫_edge S(x − cx) · h(y − cy) dy
//! Mx = ± ∫_edge T(x − cx) · h(y − cy) dy
//! My = ± ∫_edge S(x − cx) · (y − cy) h(y − cy) dy
//! ```
//!
//! (`∂/∂x` of each integrand is `H`, `H·(x − cx)` and `H·(y − cy)`). The edge is cut where
//! `x − cx` or `y − cy` crosses a knot of `h`, as for `F` ([`exact`](super::exact)); on each
//! piece the integrands are polynomials in the edge parameter of degree `2d + 2` for a kernel
//! of degree `d`, so `d + 2`-point Gauss–Legendre is exact to rounding: 2 points for the box,
//! 3 for the tents, 5 for Mitchell (the Gaussian: 14 points on the pieces `F` uses, converged
//! to rounding, `gaussian_rule_is_converged`). Closed forms take the rest: an edge wholly
//! right of the footprint has `S = 1`, `T = 0`, so it adds `ΔS_y` to `F`, nothing to `Mx` and
//! `ΔT_y` to `My`; a vertical edge adds `S_x ΔS_y`, `T_x ΔS_y` and `S_x ΔT_y`.
//!
//! `F` comes out of the same pass; it equals [`exact::edge_term`](super::exact::edge_term)
//! to rounding, not bit for bit (one more Gauss point), and is bit-identical from both sides
//! of a shared edge, so the terms of adjacent polygons still cancel exactly.

use std::borrow::Borrow;
use std::ops::{Add, AddAssign, Mul};
use std::sync::LazyLock;

use glam::{DVec2, DVec3};

use super::EdgeBlock;
use super::exact::{MAX_CUTS, MAX_KNOTS, Plan, Rule, ascending_cuts, cut_knots};
use crate::filter::Filter;
use crate::geometry::{ColorPlane, Plane};

/// Gauss–Legendre points per Gaussian piece (one more than `F`'s
/// [`GAUSSIAN_POINTS`](super::exact::GAUSSIAN_POINTS)).
pub const GAUSSIAN_MOMENT_POINTS: usize = super::exact::GAUSSIAN_POINTS + 1;

/// The filtered coverage and first moments of a region at one pixel centre `c`:
/// `F = ∫∫ H(p − c)` and `M = ∫∫ H(p − c)·(p − c)`. Additive over disjoint regions (and
/// signed: a negative-area polygon gives `-F`, `-M`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// `F`.
    pub coverage: f64,
    /// `M = (Mx, My)`, pixel units.
    pub moment: DVec2,
}

impl Moments {
    /// The filtered integral of the affine function `plane` over the region:
    /// `plane(c)·F + ∇plane·M`, exact for any affine `plane`.
    #[inline]
    pub fn integrate(&self, plane: &Plane, c: DVec2) -> f64 {
        plane.at(c.x, c.y) * self.coverage + plane.a * self.moment.x + plane.b * self.moment.y
    }

    /// [`Self::integrate`] for each channel of an affine colour: the region's filtered
    /// colour `col(c)·F + ∇col·M`.
    #[inline]
    pub fn integrate_color(&self, color: &ColorPlane, c: DVec2) -> DVec3 {
        DVec3::new(
            self.integrate(&color.r, c),
            self.integrate(&color.g, c),
            self.integrate(&color.b, c),
        )
    }
}

impl Add for Moments {
    type Output = Moments;
    #[inline]
    fn add(self, o: Moments) -> Moments {
        Moments {
            coverage: self.coverage + o.coverage,
            moment: self.moment + o.moment,
        }
    }
}

impl AddAssign for Moments {
    #[inline]
    fn add_assign(&mut self, o: Moments) {
        *self = *self + o;
    }
}

impl Mul<f64> for Moments {
    type Output = Moments;
    #[inline]
    fn mul(self, k: f64) -> Moments {
        Moments {
            coverage: self.coverage * k,
            moment: self.moment * k,
        }
    }
}

/// Per filter (in [`Filter::ALL`] order): `F`'s cuts with the `d + 2`-point rule.
static PLANS: LazyLock<Vec<Plan>> = LazyLock::new(|| {
    Filter::ALL
        .iter()
        .map(|&f| {
            let points = f
                .polynomial_degree()
                .map_or(GAUSSIAN_MOMENT_POINTS, |d| d as usize + 2);
            Plan::new(f, cut_knots(f), Rule::gauss_legendre(points))
        })
        .collect()
});

fn plan(filter: Filter) -> &'static Plan {
    let i = Filter::ALL.iter().position(|&f| f == filter).unwrap_or(0);
    &PLANS[i]
}

/// `F` and `M` of a convex polygon `poly` (positive area) at pixel centre `c`.
pub fn moments(poly: &[DVec2], filter: Filter, c: DVec2) -> Moments {
    moments_of_edges(filter, EdgeBlock::of_polygon(poly), c)
}

/// `F` and `M` from edge blocks of a polygon: as for
/// [`Coverage::eval_edges`](super::Coverage::eval_edges), every edge whose `y`-range meets
/// the footprint must be among them, the others may be left out.
pub fn moments_of_edges<I>(filter: Filter, edges: I, c: DVec2) -> Moments
where
    I: IntoIterator,
    I::Item: Borrow<EdgeBlock>,
{
    let mut acc = Moments::default();
    for e in edges {
        acc += edge_moments(filter, e.borrow(), c);
    }
    acc
}

/// The signed Green's-theorem terms of one edge block for `F`, `Mx` and `My` at pixel centre
/// `c`.
pub fn edge_moments(filter: Filter, e: &EdgeBlock, c: DVec2) -> Moments {
    let p = plan(filter);
    edge_moments_with(filter, (&p.knots, &p.inner, &p.rule.0), e, c)
}

/// [`edge_moments`] for ascending `knots` (`±r` included), their `inner` ones and `rule`.
#[inline(always)]
fn edge_moments_with(
    filter: Filter,
    (knots, inner, rule): (&[f64], &[f64], &[(f64, f64)]),
    e: &EdgeBlock,
    c: DVec2,
) -> Moments {
    let r = filter.radius();
    let top = e.top - c;
    let bot = e.bottom - c;
    if bot.y <= -r || top.y >= r {
        return Moments::default();
    }
    let (xmin, xmax) = (top.x.min(bot.x), top.x.max(bot.x));
    if xmax <= -r {
        return Moments::default();
    }
    let s = |t: f64| filter.partial_sum(t);
    let m = |t: f64| filter.first_moment(t);
    let sign = e.sign();
    if xmin >= r {
        return Moments {
            coverage: sign * (s(bot.y) - s(top.y)),
            moment: DVec2::new(0.0, sign * (m(bot.y) - m(top.y))),
        };
    }
    if top.x == bot.x {
        let (dsy, dmy) = (s(bot.y) - s(top.y), m(bot.y) - m(top.y));
        return Moments {
            coverage: sign * s(top.x) * dsy,
            moment: DVec2::new(sign * m(top.x) * dsy, sign * s(top.x) * dmy),
        };
    }
    assert!(knots.len() <= MAX_KNOTS && 2 + knots.len() + inner.len() <= MAX_CUTS);
    let d = bot - top;
    let t_lo = ((-r - top.y) / d.y).max(0.0);
    let t_hi = ((r - top.y) / d.y).min(1.0);
    let mut cuts = [0.0f64; MAX_CUTS];
    let n = ascending_cuts::<MAX_KNOTS>(&mut cuts, (t_lo, t_hi), knots, inner, top, d);
    between_cuts(filter, rule, &cuts[..n], top, d) * sign
}

/// `F`, `Mx`, `My` along the edge from `top` (relative to the centre) by `d`, piece by piece
/// between the ascending parameters `cuts`: nothing left of the footprint, the closed form
/// right of it, else the Gauss `rule`.
#[inline(always)]
fn between_cuts(
    filter: Filter,
    rule: &[(f64, f64)],
    cuts: &[f64],
    top: DVec2,
    d: DVec2,
) -> Moments {
    let r = filter.radius();
    let (mut f, mut mx, mut my) = (0.0, 0.0, 0.0);
    for w in cuts.windows(2) {
        let (ta, tb) = (w[0], w[1]);
        if tb <= ta {
            continue;
        }
        let xm = top.x + 0.5 * (ta + tb) * d.x;
        if xm <= -r {
            continue;
        }
        let (ya, yb) = (top.y + ta * d.y, top.y + tb * d.y);
        if xm >= r {
            f += filter.partial_sum(yb) - filter.partial_sum(ya);
            my += filter.first_moment(yb) - filter.first_moment(ya);
            continue;
        }
        let len = tb - ta;
        let (mut qf, mut qx, mut qy) = (0.0, 0.0, 0.0);
        for &(node, weight) in rule {
            let t = ta + node * len;
            let (x, y) = (top.x + t * d.x, top.y + t * d.y);
            let hy = weight * filter.eval(y);
            let sx = filter.partial_sum(x);
            qf += sx * hy;
            qx += filter.first_moment(x) * hy;
            qy += sx * y * hy;
        }
        let k = len * d.y;
        f += qf * k;
        mx += qx * k;
        my += qy * k;
    }
    Moments {
        coverage: f,
        moment: DVec2::new(mx, my),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coverage::exact;
    use crate::geometry::clip;

    /// The convex hull of `points`, positive area (Andrew's monotone chain).
    fn hull(points: &[DVec2]) -> Vec<DVec2> {
        let mut p = points.to_vec();
        p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        p.dedup();
        if p.len() < 3 {
            return p;
        }
        let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
        let mut h: Vec<DVec2> = Vec::with_capacity(2 * p.len());
        for pass in 0..2 {
            let start = h.len();
            for &q in p.iter() {
                while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                    h.pop();
                }
                h.push(q);
            }
            h.pop();
            if pass == 0 {
                p.reverse();
            }
        }
        h
    }

    /// `∫∫_poly H(p − c)·g(p − c)` by area quadrature, independent of Green's theorem: the
    /// footprint is cut into cells along the knot lines of `h` (and every ⅛ pixel for the
    /// Gaussian), each cell ∩ `poly` is fan-triangulated and integrated with a collapsed
    /// (Duffy) product rule of 6 × 6 points, exact for polynomials of total degree 10 (the
    /// integrands here have degree at most 8).
    fn by_area(poly: &[DVec2], filter: Filter, c: DVec2, g: impl Fn(DVec2) -> f64) -> f64 {
        let r = filter.radius();
        let mut lines = filter.knots();
        if filter.polynomial_degree().is_none() {
            let n = (2.0 * r * 8.0).round() as usize;
            lines = (0..=n).map(|k| -r + k as f64 / 8.0).collect();
        }
        let gl = Rule::gauss_legendre(6).0;
        let mut acc = 0.0;
        for wx in lines.windows(2) {
            for wy in lines.windows(2) {
                let cell = clip::rect(c.x + wx[0], c.y + wy[0], c.x + wx[1], c.y + wy[1]);
                let piece = clip::intersect(poly, &cell);
                for k in 1..piece.len().saturating_sub(1) {
                    let (a, b, cc) = (piece[0], piece[k], piece[k + 1]);
                    let twice_area = (b - a).perp_dot(cc - a);
                    for &(u, wu) in &gl {
                        for &(v, wv) in &gl {
                            let p = (1.0 - u) * a + u * (1.0 - v) * b + u * v * cc;
                            let q = p - c;
                            let w = wu * wv * u * twice_area;
                            acc += w * filter.eval(q.x) * filter.eval(q.y) * g(q);
                        }
                    }
                }
            }
        }
        acc
    }

    fn polygon() -> impl proptest::strategy::Strategy<Value = Vec<DVec2>> {
        use proptest::prelude::*;
        prop_oneof![
            // Anywhere over (and beyond) the widest footprint.
            proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 3..9),
            // Small, near the centre.
            proptest::collection::vec((-0.6f64..0.6, -0.6f64..0.6), 3..6),
        ]
        .prop_map(|pts| hull(&pts.into_iter().map(DVec2::from).collect::<Vec<_>>()))
        .prop_filter("a polygon", |h| h.len() >= 3 && clip::signed_area(h) > 1e-6)
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(200))]
        #[test]
        fn moments_equal_area_quadrature(
            poly in polygon(),
            c in (-0.5f64..0.5, -0.5f64..0.5),
        ) {
            let c = DVec2::from(c);
            for f in Filter::ALL {
                let got = moments(&poly, f, c);
                let want = [
                    by_area(&poly, f, c, |_| 1.0),
                    by_area(&poly, f, c, |q| q.x),
                    by_area(&poly, f, c, |q| q.y),
                ];
                let tol = 1e-12;
                proptest::prop_assert!((got.coverage - want[0]).abs() < tol, "{f} F {} vs {}", got.coverage, want[0]);
                proptest::prop_assert!((got.moment.x - want[1]).abs() < tol, "{f} Mx {} vs {}", got.moment.x, want[1]);
                proptest::prop_assert!((got.moment.y - want[2]).abs() < tol, "{f} My {} vs {}", got.moment.y, want[2]);
                // F agrees with the coverage evaluator (to rounding).
                let f_exact = exact::coverage(&poly, f, c);
                proptest::prop_assert!((got.coverage - f_exact).abs() < 1e-14, "{f}");
            }
        }

        /// `col(c)·F + ∇col·M` over the visible pieces of a polygon behind two others is the
        /// filtered integral of its affine colour over what is visible.
        #[test]
        fn linear_colour_over_visible_regions_is_exact(
            poly in polygon(),
            front in proptest::collection::vec(polygon(), 0..3),
            c in (-0.5f64..0.5, -0.5f64..0.5),
            plane in (-1.0f64..1.0, -1.0f64..1.0, -2.0f64..2.0),
        ) {
            let c = DVec2::from(c);
            let plane = Plane { a: plane.0, b: plane.1, c: plane.2 };
            let mut visible = vec![poly];
            for occluder in &front {
                visible = visible.iter().flat_map(|p| clip::subtract(p, occluder)).collect();
            }
            let colour = |p: DVec2| plane.at(p.x, p.y);
            for f in Filter::ALL {
                let got: f64 = visible
                    .iter()
                    .map(|p| moments(p, f, c).integrate(&plane, c))
                    .sum();
                let want: f64 = visible.iter().map(|p| by_area(p, f, c, |q| colour(q + c))).sum();
                proptest::prop_assert!((got - want).abs() < 1e-11, "{f}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn gaussian_rule_is_converged() {
        let f = Filter::Gaussian;
        let r = f.radius();
        let fine_knots: Vec<f64> = (0..=24).map(|k| -r + k as f64 * 0.125).collect();
        let fine = Rule::gauss_legendre(24);
        let mut rng = crate::rng::SplitMix64(7);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let mut coord = || rng.next_unit() * 5.0 - 2.5;
            let (a, b) = (DVec2::new(coord(), coord()), DVec2::new(coord(), coord()));
            let Some(e) = EdgeBlock::new(a, b) else {
                continue;
            };
            let got = edge_moments(f, &e, DVec2::ZERO);
            let plan = (&fine_knots[..], &fine_knots[1..24], &fine.0[..]);
            let want = edge_moments_with(f, plan, &e, DVec2::ZERO);
            worst = worst
                .max((got.coverage - want.coverage).abs())
                .max((got.moment - want.moment).abs().max_element());
        }
        println!("gaussian moments, {GAUSSIAN_MOMENT_POINTS}-point rule vs 24-point: {worst:.2e}");
        assert!(worst < 1e-14, "{worst}");
    }

    #[test]
    fn full_footprint_has_no_moment_and_a_pixel_has_its_centroid() {
        let big = clip::rect(-10.0, -10.0, 10.0, 10.0);
        for f in Filter::ALL {
            let m = moments(&big, f, DVec2::new(0.3, -0.7));
            assert!((m.coverage - 1.0).abs() < 1e-14, "{f}");
            assert!(m.moment.abs().max_element() < 1e-14, "{f}: {}", m.moment);
        }
        // Box: the right half of the pixel has area ½ and centroid ¼ right of the centre.
        let right = clip::rect(0.5, -3.0, 3.0, 3.0);
        let m = moments(&right, Filter::Box, DVec2::new(0.5, 0.5));
        assert!((m.coverage - 0.5).abs() < 1e-15);
        assert!(
            (m.moment - DVec2::new(0.125, 0.0)).length() < 1e-15,
            "{}",
            m.moment
        );
    }

    #[test]
    fn shared_edges_cancel_exactly() {
        // Two triangles splitting a quad: their F and M sum to the quad's own, and the
        // diagonal's terms cancel bit for bit.
        let (a, b, cc, d) = (
            DVec2::new(-0.7, -0.9),
            DVec2::new(1.1, -0.4),
            DVec2::new(0.8, 1.3),
            DVec2::new(-0.9, 0.6),
        );
        let diagonal = |p, q| EdgeBlock::new(p, q).unwrap();
        for f in Filter::ALL {
            let one = edge_moments(f, &diagonal(a, cc), DVec2::ZERO);
            let other = edge_moments(f, &diagonal(cc, a), DVec2::ZERO);
            assert_eq!(one + other, Moments::default(), "{f}");
            let halves =
                moments(&[a, b, cc], f, DVec2::ZERO) + moments(&[a, cc, d], f, DVec2::ZERO);
            let whole = moments(&[a, b, cc, d], f, DVec2::ZERO);
            assert!((halves.coverage - whole.coverage).abs() < 1e-15, "{f}");
            assert!((halves.moment - whole.moment).length() < 1e-15, "{f}");
        }
    }
}
