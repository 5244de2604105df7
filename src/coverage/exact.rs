//! Exact filtered coverage by Green's theorem (DESIGN §5).
//!
//! Each edge block contributes `± ∫ S(x(t) - cx) h(y(t) - cy) y'(t) dt` over its parameter
//! `t ∈ [0, 1]` (parametrizing by `t`, not by `y`, keeps nearly horizontal edges accurate).
//! The range is split wherever `y - cy` or `x - cx` crosses a knot of `h`
//! ([`Filter::knots`], which include `±r`). On each piece:
//!
//! - `|y - cy| ≥ r` or `x - cx ≤ -r`: nothing (`h = 0` or `S = 0`);
//! - `x - cx ≥ r`: `S = 1`, the closed form `S(y1 - cy) - S(y0 - cy)`;
//! - otherwise `S(x(t) - cx) h(y(t) - cy)` is, for a polynomial kernel of degree `d`, a
//!   polynomial in `t` of degree `deg S + deg h = 2d + 1`, integrated exactly (to rounding) by
//!   `d + 1`-point Gauss–Legendre: 1 point for the box, 2 for the tents, 4 for Mitchell.
//!
//! Edges wholly outside the footprint take the closed forms directly, and vertical edges
//! (`S` constant) take `S(x - cx) (S(y1 - cy) - S(y0 - cy))`.
//!
//! The Gaussian is not polynomial: its pieces are further cut at every multiple of
//! [`GAUSSIAN_STEP`] in both `x - cx` and `y - cy` and integrated with
//! [`GAUSSIAN_POINTS`]-point Gauss–Legendre; against a 24-point rule on ⅛-pixel pieces the
//! edge terms agree to `1e-15` (measured by `gaussian_rule_is_converged`; 12 points gave
//! `1.4e-14`).
//!
//! The box also has a plain closed form, the area of `P ∩ pixel` ([`box_coverage`], by
//! [`clip::intersect`]); [`coverage`] uses the Green path for every kernel because it
//! allocates nothing, and the tests hold the two against each other.

use std::sync::LazyLock;

use glam::DVec2;

use super::EdgeBlock;
use crate::filter::Filter;
use crate::geometry::clip;

/// Extra cut spacing for the Gaussian, pixels.
pub const GAUSSIAN_STEP: f64 = 1.5;
/// Gauss–Legendre points per Gaussian piece.
pub const GAUSSIAN_POINTS: usize = 13;

/// `F(P, c) = ∫∫_P h(x - cx) h(y - cy)` for a convex, positive-area polygon `poly`.
pub fn coverage(poly: &[DVec2], filter: Filter, center: DVec2) -> f64 {
    let mut acc = 0.0;
    for e in EdgeBlock::of_polygon(poly) {
        acc += edge_term(filter, &e, center);
    }
    acc
}

/// Box coverage by its closed form: the area of `poly ∩ [cx - ½, cx + ½] × [cy - ½, cy + ½]`.
pub fn box_coverage(poly: &[DVec2], center: DVec2) -> f64 {
    let pixel = clip::rect(
        center.x - 0.5,
        center.y - 0.5,
        center.x + 0.5,
        center.y + 0.5,
    );
    clip::signed_area(&clip::intersect(poly, &pixel))
}

/// A Gauss–Legendre rule mapped to `[0, 1]`: `(node, weight)` pairs.
pub(super) struct Rule(pub(super) Vec<(f64, f64)>);

impl Rule {
    /// The `n`-point rule, by Newton's method on the Legendre polynomial.
    pub(super) fn gauss_legendre(n: usize) -> Rule {
        let mut pairs = Vec::with_capacity(n);
        for i in 0..n {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            if d.is_finite() {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            pairs.push((0.5 * (x + 1.0), 0.5 * w));
        }
        Rule(pairs)
    }
}

/// `(P_n(x), P_n'(x))`.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    if n == 0 {
        return (1.0, 0.0);
    }
    (p1, n as f64 * (x * p1 - p0) / (x * x - 1.0))
}

/// Per filter (in [`Filter::ALL`] order): the cut points and the rule.
pub(super) struct Plan {
    /// Ascending, `±r` included.
    pub(super) knots: Vec<f64>,
    /// The knots strictly inside `(-r, r)`, ascending.
    pub(super) inner: Vec<f64>,
    pub(super) rule: Rule,
}

impl Plan {
    pub(super) fn new(filter: Filter, knots: Vec<f64>, rule: Rule) -> Plan {
        let r = filter.radius();
        let inner = knots
            .iter()
            .copied()
            .filter(|&k| k != -r && k != r)
            .collect();
        Plan { knots, inner, rule }
    }
}

/// Where the edge integrals of `filter` are cut, ascending, `±r` included: its knots, and for
/// the Gaussian also every multiple of [`GAUSSIAN_STEP`] from `-r`.
pub(super) fn cut_knots(filter: Filter) -> Vec<f64> {
    if filter.polynomial_degree().is_some() {
        return filter.knots();
    }
    let r = filter.radius();
    let steps = (2.0 * r / GAUSSIAN_STEP).round() as usize;
    let mut knots: Vec<f64> = (0..=steps).map(|k| -r + k as f64 * GAUSSIAN_STEP).collect();
    knots.extend(filter.knots());
    knots.sort_by(f64::total_cmp);
    knots.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    knots
}

static PLANS: LazyLock<Vec<Plan>> = LazyLock::new(|| {
    Filter::ALL
        .iter()
        .map(|&f| {
            let points = f
                .polynomial_degree()
                .map_or(GAUSSIAN_POINTS, |d| d as usize + 1);
            Plan::new(f, cut_knots(f), Rule::gauss_legendre(points))
        })
        .collect()
});

fn plan(filter: Filter) -> &'static Plan {
    let i = Filter::ALL.iter().position(|&f| f == filter).unwrap_or(0);
    &PLANS[i]
}

/// Most knots (cut points of `h`) a plan may have; the Gaussian plan has 3.
pub(super) const MAX_KNOTS: usize = 32;
/// Most cut points on one edge: two ends, a crossing of `y - cy` per inner knot and of
/// `x - cx` per knot.
pub(super) const MAX_CUTS: usize = 2 + 2 * MAX_KNOTS;

/// The signed Green's-theorem term of one edge block at pixel centre `center`.
///
/// The polynomial kernels go through copies of `edge_term_with` specialised for their
/// constant filter, knot counts and rule length (the same operations in the same order, so the
/// same bits; the tests hold every copy against the generic one).
pub fn edge_term(filter: Filter, e: &EdgeBlock, center: DVec2) -> f64 {
    match filter {
        Filter::Box => edge_term_fixed::<2, 0, 1, 4>(Filter::Box, e, center),
        Filter::Tent1 => edge_term_fixed::<3, 1, 2, 6>(Filter::Tent1, e, center),
        Filter::Tent2 => edge_term_fixed::<3, 1, 2, 6>(Filter::Tent2, e, center),
        Filter::Mitchell => edge_term_fixed::<5, 3, 4, 10>(Filter::Mitchell, e, center),
        Filter::Gaussian => {
            let p = plan(filter);
            edge_term_with::<MAX_KNOTS, MAX_CUTS>(filter, &p.knots, &p.inner, &p.rule.0, e, center)
        }
    }
}

/// [`edge_term_with`] for a plan of `K` knots, `I` of them inner, and an `R`-point rule,
/// with room for the `C = 2 + K + I` cuts they can make, inlined with the constant `filter`
/// (the generic copy when the plan has other sizes). The plan is looked up only for edges
/// that no closed form covers.
#[inline(always)]
fn edge_term_fixed<const K: usize, const I: usize, const R: usize, const C: usize>(
    filter: Filter,
    e: &EdgeBlock,
    c: DVec2,
) -> f64 {
    let (top, bot) = match closed_form(filter, e, c) {
        Ok(term) => return term,
        Err(ends) => ends,
    };
    let p = plan(filter);
    match (
        <&[f64; K]>::try_from(p.knots.as_slice()),
        <&[f64; I]>::try_from(p.inner.as_slice()),
        <&[(f64, f64); R]>::try_from(p.rule.0.as_slice()),
    ) {
        (Ok(knots), Ok(inner), Ok(rule)) if C == 2 + K + I => {
            crossing_term::<K, C>(filter, (knots, inner, rule), e, top, bot)
        }
        _ => crossing_term::<MAX_KNOTS, MAX_CUTS>(
            filter,
            (&p.knots, &p.inner, &p.rule.0),
            e,
            top,
            bot,
        ),
    }
}

/// The edge term for ascending `knots` (`±r` included), their `inner` ones and `rule`, with
/// room for `K` knots and `C` cuts.
#[inline(always)]
fn edge_term_with<const K: usize, const C: usize>(
    filter: Filter,
    knots: &[f64],
    inner: &[f64],
    rule: &[(f64, f64)],
    e: &EdgeBlock,
    c: DVec2,
) -> f64 {
    match closed_form(filter, e, c) {
        Ok(term) => term,
        Err((top, bot)) => crossing_term::<K, C>(filter, (knots, inner, rule), e, top, bot),
    }
}

/// The edge term where a closed form gives it: the edge misses the footprint's rows or lies
/// wholly left of it (0), wholly right of it (`S = 1`) or is vertical. Otherwise the edge's
/// ends relative to the centre `c`, `(top, bottom)`.
#[inline(always)]
fn closed_form(filter: Filter, e: &EdgeBlock, c: DVec2) -> Result<f64, (DVec2, DVec2)> {
    let r = filter.radius();
    let top = e.top - c;
    let bot = e.bottom - c;
    if bot.y <= -r || top.y >= r {
        return Ok(0.0);
    }
    let (xmin, xmax) = (top.x.min(bot.x), top.x.max(bot.x));
    if xmax <= -r {
        return Ok(0.0);
    }
    let s = |t: f64| filter.partial_sum(t);
    if xmin >= r {
        return Ok(e.sign() * (s(bot.y) - s(top.y)));
    }
    if top.x == bot.x {
        return Ok(e.sign() * s(top.x) * (s(bot.y) - s(top.y)));
    }
    Err((top, bot))
}

/// The edge term of an edge crossing the footprint, with ends `top` and `bot` relative to the
/// centre: its parameter range cut where `y - cy` or `x - cx` crosses a knot, each piece by
/// the closed form or the Gauss rule.
#[inline(always)]
fn crossing_term<const K: usize, const C: usize>(
    filter: Filter,
    (knots, inner, rule): (&[f64], &[f64], &[(f64, f64)]),
    e: &EdgeBlock,
    top: DVec2,
    bot: DVec2,
) -> f64 {
    assert!(knots.len() <= K && 2 + knots.len() + inner.len() <= C);
    let r = filter.radius();
    let d = bot - top;
    let t_lo = ((-r - top.y) / d.y).max(0.0);
    let t_hi = ((r - top.y) / d.y).min(1.0);
    let mut cuts = [0.0f64; C];
    let n = ascending_cuts::<K>(&mut cuts, (t_lo, t_hi), knots, inner, top, d);
    e.sign() * integral_between_cuts(filter, rule, &cuts[..n], top, d)
}

/// `∫ S(x − cx)·h(y − cy) dy` along the edge from `top` (relative to the centre) by `d`,
/// piece by piece between the ascending parameters `cuts`: nothing left of the footprint,
/// the closed form right of it, else the Gauss `rule`.
#[inline(always)]
fn integral_between_cuts(
    filter: Filter,
    rule: &[(f64, f64)],
    cuts: &[f64],
    top: DVec2,
    d: DVec2,
) -> f64 {
    let r = filter.radius();
    let s = |t: f64| filter.partial_sum(t);
    let mut acc = 0.0;
    for w in cuts.windows(2) {
        let (ta, tb) = (w[0], w[1]);
        if tb <= ta {
            continue;
        }
        let xm = top.x + 0.5 * (ta + tb) * d.x;
        if xm <= -r {
            continue;
        }
        if xm >= r {
            acc += s(top.y + tb * d.y) - s(top.y + ta * d.y);
            continue;
        }
        let len = tb - ta;
        let mut q = 0.0;
        for &(node, weight) in rule {
            let t = ta + node * len;
            q += weight * s(top.x + t * d.x) * filter.eval(top.y + t * d.y);
        }
        acc += q * len * d.y;
    }
    acc
}

/// Writes to `cuts`, ascending, the edge parameters `t_lo`, then those strictly between
/// `t_lo` and `t_hi` where `y - cy` crosses an inner knot or `x - cx` crosses a knot, then
/// `t_hi`; returns their count. `top` is the edge's upper end relative to the centre and `d`
/// its extent (`d.y > 0`, `d.x ≠ 0`).
///
/// The `y` crossings ascend with the knot (`d.y > 0`) and the `x` crossings ascend or descend
/// with it (by the sign of `d.x`; rounding is monotone), so the two runs are merged instead of
/// sorted. Every cut between the ends is positive and not NaN (it exceeds `t_lo ≥ 0`), so
/// equal cuts have equal bits and the merge gives what any sort gives, bit for bit.
#[inline(always)]
pub(super) fn ascending_cuts<const K: usize>(
    cuts: &mut [f64],
    (t_lo, t_hi): (f64, f64),
    knots: &[f64],
    inner: &[f64],
    top: DVec2,
    d: DVec2,
) -> usize {
    let inside = |t: f64| t > t_lo && t < t_hi;
    cuts[0] = t_lo;
    let mut ny = 1;
    // At `y = ±r` the parameter is `t_lo` or `t_hi` before clamping: never strictly between
    // them, so only the inner knots are tried.
    for &k in inner {
        let t = (k - top.y) / d.y;
        if inside(t) {
            cuts[ny] = t;
            ny += 1;
        }
    }
    let mut xs = [0.0f64; K];
    let mut nx = 0;
    for i in 0..knots.len() {
        let k = if d.x > 0.0 {
            knots[i]
        } else {
            knots[knots.len() - 1 - i]
        };
        let t = (k - top.x) / d.x;
        if inside(t) {
            xs[nx] = t;
            nx += 1;
        }
    }
    // Merge `xs` into `cuts[1..ny]` from the back; what is left of the `y` run is in place.
    let (mut i, mut j) = (ny, nx);
    while j > 0 {
        if i > 1 && cuts[i - 1] > xs[j - 1] {
            cuts[i + j - 1] = cuts[i - 1];
            i -= 1;
        } else {
            cuts[i + j - 1] = xs[j - 1];
            j -= 1;
        }
    }
    cuts[ny + nx] = t_hi;
    ny + nx + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_rules_integrate_monomials_exactly() {
        for n in [1usize, 2, 4, 8, 24] {
            let rule = Rule::gauss_legendre(n);
            let wsum: f64 = rule.0.iter().map(|p| p.1).sum();
            assert!((wsum - 1.0).abs() < 1e-14, "n = {n}");
            for k in 0..2 * n as i32 {
                let q: f64 = rule.0.iter().map(|&(x, w)| w * x.powi(k)).sum();
                let want = 1.0 / (k as f64 + 1.0);
                assert!((q - want).abs() < 1e-14, "n = {n}, x^{k}: {q} vs {want}");
            }
        }
    }

    #[test]
    fn gaussian_rule_is_converged() {
        let f = Filter::Gaussian;
        let r = f.radius();
        let fine_knots: Vec<f64> = (0..=24).map(|k| -r + k as f64 * 0.125).collect();
        let fine = Rule::gauss_legendre(24);
        let mut worst = 0.0f64;
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let a = DVec2::new(rnd() * 5.0 - 2.5, rnd() * 5.0 - 2.5);
            let b = DVec2::new(rnd() * 5.0 - 2.5, rnd() * 5.0 - 2.5);
            let Some(e) = EdgeBlock::new(a, b) else {
                continue;
            };
            let got = edge_term(f, &e, DVec2::ZERO);
            let (knots, inner) = (&fine_knots[..], &fine_knots[1..24]);
            let want =
                edge_term_with::<MAX_KNOTS, MAX_CUTS>(f, knots, inner, &fine.0, &e, DVec2::ZERO);
            worst = worst.max((got - want).abs());
        }
        println!("gaussian edge term, {GAUSSIAN_POINTS}-point rule vs 24-point: {worst:.2e}");
        assert!(worst < 1e-14, "{worst}");
    }

    #[test]
    fn specialised_edge_terms_equal_the_generic_one_bit_for_bit() {
        // The plans have the sizes `edge_term` specialises for, so its fast copies are used.
        let sizes = |f: Filter| {
            let p = plan(f);
            (p.knots.len(), p.inner.len(), p.rule.0.len())
        };
        assert_eq!(sizes(Filter::Box), (2, 0, 1));
        assert_eq!(sizes(Filter::Tent1), (3, 1, 2));
        assert_eq!(sizes(Filter::Tent2), (3, 1, 2));
        assert_eq!(sizes(Filter::Mitchell), (5, 3, 4));
        let mut rng = crate::rng::SplitMix64(11);
        let mut coord = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0;
        for _ in 0..20_000 {
            let (a, b) = (DVec2::new(coord(), coord()), DVec2::new(coord(), coord()));
            let c = DVec2::new(coord() * 0.1, coord() * 0.1);
            let Some(e) = EdgeBlock::new(a, b) else {
                continue;
            };
            for f in Filter::ALL {
                let p = plan(f);
                let generic =
                    edge_term_with::<MAX_KNOTS, MAX_CUTS>(f, &p.knots, &p.inner, &p.rule.0, &e, c);
                assert_eq!(
                    edge_term(f, &e, c).to_bits(),
                    generic.to_bits(),
                    "{f}: {a} {b}"
                );
            }
        }
    }

    /// The edge term as first written: every cut collected, then sorted (the closed forms and
    /// the integration between the cuts are shared).
    fn sorted_edge_term(filter: Filter, e: &EdgeBlock, c: DVec2) -> f64 {
        let (top, bot) = match closed_form(filter, e, c) {
            Ok(term) => return term,
            Err(ends) => ends,
        };
        let (knots, rule) = (&plan(filter).knots, &plan(filter).rule.0);
        let r = filter.radius();
        let d = bot - top;
        let t_lo = ((-r - top.y) / d.y).max(0.0);
        let t_hi = ((r - top.y) / d.y).min(1.0);
        let mut cuts = vec![t_lo, t_hi];
        let mut cut = |t: f64| {
            if t > t_lo && t < t_hi {
                cuts.push(t);
            }
        };
        for &k in knots {
            if k != -r && k != r {
                cut((k - top.y) / d.y);
            }
            cut((k - top.x) / d.x);
        }
        cuts.sort_by(f64::total_cmp);
        e.sign() * integral_between_cuts(filter, rule, &cuts, top, d)
    }

    /// Coordinates: near the footprints, on knots, far away.
    fn coordinate() -> impl proptest::strategy::Strategy<Value = f64> {
        proptest::prop_oneof![
            -3.0f64..3.0,
            proptest::sample::select(vec![-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]),
            -1e12f64..1e12,
            -1e308f64..1e308,
        ]
    }

    /// Offsets of an edge's second end: none (vertical or horizontal), tiny, ordinary, huge.
    fn offset() -> impl proptest::strategy::Strategy<Value = f64> {
        proptest::prop_oneof![
            proptest::strategy::Just(0.0),
            -1e-300f64..1e-300,
            -1e-9f64..1e-9,
            -3.0f64..3.0,
            -1e12f64..1e12,
        ]
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(20_000))]
        #[test]
        fn merged_cuts_equal_sorted_cuts_bit_for_bit(
            (ax, ay) in (coordinate(), coordinate()),
            (bx, by) in (coordinate(), coordinate()),
            (ox, oy) in (offset(), offset()),
            near in proptest::bool::ANY,
            centre in proptest::prop_oneof![
                proptest::strategy::Just((0.0, 0.0)),
                (-0.5f64..0.5, -0.5f64..0.5),
                (-1e308f64..1e308, -1e308f64..1e308),
            ],
        ) {
            let a = DVec2::new(ax, ay);
            let b = if near { a + DVec2::new(ox, oy) } else { DVec2::new(bx, by) };
            let c = DVec2::from(centre);
            if let Some(e) = EdgeBlock::new(a, b) {
                for f in Filter::ALL {
                    let want = sorted_edge_term(f, &e, c).to_bits();
                    proptest::prop_assert_eq!(edge_term(f, &e, c).to_bits(), want, "{}", f);
                }
            }
        }
    }

    #[test]
    fn full_footprint_is_one_and_outside_is_zero() {
        let big = clip::rect(-10.0, -10.0, 10.0, 10.0);
        for f in Filter::ALL {
            let inside = coverage(&big, f, DVec2::new(0.3, -0.7));
            assert!((inside - 1.0).abs() < 1e-14, "{f}: {inside}");
            let outside = coverage(&big, f, DVec2::new(12.5, 0.0));
            assert_eq!(outside, 0.0, "{f}");
        }
    }
}
