//! Analytic checks of every reconstruction filter (DESIGN §4, Crow eq. 5 and Figs. 5–8), in the
//! spirit of pbrt-v4's `filters_test.cpp`: the closed-form partial sums `S` against an
//! independent numerical integral of `eval`, the support, symmetry and normalization, where the
//! kernels are not smooth (their knots), Crow's partial-sum tables converging at the
//! interpolation rate, and the discrete kernels of Figs. 5 and 6.
//!
//! The numerical integrals here never use the filter's own knots or partial sums: composite
//! five-point Gauss–Legendre on uniform cells no wider than `1e-4` px, so a kink inside a cell
//! costs at most `~|Δh'|·w²/100 ≈ 1e-9`.

use prefilter::filter::{DiscreteKernel, Filter, PartialSumTable};

/// Five-point Gauss–Legendre nodes and weights on `[-1, 1]`.
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// `∫_a^b f` by composite five-point Gauss–Legendre on cells of width at most `max_cell`.
fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, max_cell: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let cells = ((b - a) / max_cell).ceil().max(1.0) as usize;
    let w = (b - a) / cells as f64;
    let mut sum = 0.0;
    for c in 0..cells {
        let mid = a + (c as f64 + 0.5) * w;
        let mut cell = 0.0;
        for (x, wt) in GL5 {
            cell += wt * f(mid + 0.5 * w * x);
        }
        sum += cell * 0.5 * w;
    }
    sum
}

/// Points spread over `[lo, hi]`: a uniform grid plus a fixed pseudo-random scatter (so the
/// grid's alignment with the knots cannot hide anything).
fn sample_points(lo: f64, hi: f64, grid: usize, scatter: usize) -> Vec<f64> {
    let mut pts: Vec<f64> = (0..=grid)
        .map(|k| lo + (hi - lo) * k as f64 / grid as f64)
        .collect();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..scatter {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64;
        pts.push(lo + (hi - lo) * u);
    }
    pts
}

#[test]
fn partial_sum_is_zero_at_minus_r_and_one_at_r() {
    for f in Filter::ALL {
        let r = f.radius();
        assert_eq!(f.partial_sum(-r), 0.0, "{f}: S(-r)");
        assert_eq!(f.partial_sum(r), 1.0, "{f}: S(r)");
        assert_eq!(f.partial_sum(-r - 3.0), 0.0, "{f}: S below the support");
        assert_eq!(f.partial_sum(r + 3.0), 1.0, "{f}: S above the support");
        // The closed form must also approach the ends continuously, not just by clamping.
        assert!(f.partial_sum(-r + 1e-9).abs() < 1e-8, "{f}: S(-r+)");
        assert!((f.partial_sum(r - 1e-9) - 1.0).abs() < 1e-8, "{f}: S(r-)");
        assert!((f.partial_sum(0.0) - 0.5).abs() < 1e-15, "{f}: S(0)");
    }
}

#[test]
fn partial_sum_matches_numerical_integral_of_eval() {
    for f in Filter::ALL {
        let r = f.radius();
        let mut worst: f64 = 0.0;
        let mut points = sample_points(-r, r, 200, 100);
        points.sort_by(f64::total_cmp);
        // ∫_{-r}^{t} accumulated segment by segment between the sorted points.
        let (mut from, mut numeric) = (-r, 0.0);
        for t in points {
            numeric += integrate(|x| f.eval(x), from, t, 1e-4);
            from = t;
            let err = (f.partial_sum(t) - numeric).abs();
            worst = worst.max(err);
            assert!(
                err < 1e-6,
                "{f}: S({t}) = {} but ∫h = {numeric}",
                f.partial_sum(t)
            );
        }
        println!("{f}: max |S - ∫h| = {worst:.2e}");
    }
}

#[test]
fn eval_integrates_to_one() {
    for f in Filter::ALL {
        let r = f.radius();
        // Integrate a little past the support on both sides: eval must vanish there.
        let total = integrate(|x| f.eval(x), -r - 0.5, r + 0.5, 1e-4);
        assert!((total - 1.0).abs() < 1e-8, "{f}: ∫h = {total}");
    }
}

#[test]
fn eval_vanishes_outside_the_support() {
    for f in Filter::ALL {
        let r = f.radius();
        for t in sample_points(r, r + 4.0, 400, 50) {
            assert_eq!(f.eval(t), 0.0, "{f}: h({t})");
            assert_eq!(f.eval(-t), 0.0, "{f}: h({})", -t);
        }
        assert_eq!(f.eval(f64::INFINITY), 0.0, "{f}: h(∞)");
        // Just inside the support the kernel is not identically zero (the radius is tight)
        // for every kernel except at a zero crossing, so look at the last tenth of the support.
        let inner = sample_points(0.9 * r, r - 1e-9, 100, 0);
        assert!(
            inner.iter().any(|&t| f.eval(t) != 0.0),
            "{f}: h vanishes on [0.9r, r), so r is not its radius"
        );
    }
}

#[test]
fn eval_and_partial_sum_are_symmetric() {
    for f in Filter::ALL {
        let r = f.radius();
        for t in sample_points(0.0, r, 300, 100) {
            assert_eq!(f.eval(t), f.eval(-t), "{f}: h({t}) ≠ h(-{t})");
            let s = f.partial_sum(t) + f.partial_sum(-t);
            assert!((s - 1.0).abs() < 1e-14, "{f}: S({t}) + S(-{t}) = {s}");
        }
    }
}

#[test]
fn kernels_take_their_documented_values() {
    // Box and tents: heights 1, 2 (base one interval), 1 (base two intervals).
    assert_eq!(Filter::Box.eval(0.0), 1.0);
    assert_eq!(Filter::Tent1.eval(0.0), 2.0);
    assert_eq!(Filter::Tent1.eval(0.25), 1.0);
    assert_eq!(Filter::Tent2.eval(0.0), 1.0);
    assert_eq!(Filter::Tent2.eval(0.5), 0.5);
    // Mitchell–Netravali with B = C = 1/3: h(0) = (6 - 2B)/6 = 8/9, h(1) = B/6 = 1/18.
    assert!((Filter::Mitchell.eval(0.0) - 8.0 / 9.0).abs() < 1e-15);
    assert!((Filter::Mitchell.eval(1.0) - 1.0 / 18.0).abs() < 1e-15);
    // Truncated, shifted Gaussian of σ = ½: h(t)/h(0) = (e^{-2t²} - e^{-4.5}) / (1 - e^{-4.5}).
    let g0 = Filter::Gaussian.eval(0.0);
    for t in [0.25f64, 0.5, 1.0, 1.4] {
        let want = ((-2.0 * t * t).exp() - (-4.5f64).exp()) / (1.0 - (-4.5f64).exp());
        assert!(
            (Filter::Gaussian.eval(t) / g0 - want).abs() < 1e-14,
            "t = {t}"
        );
    }
}

#[test]
fn mitchell_has_negative_lobes() {
    let f = Filter::Mitchell;
    let lobe = sample_points(1.0, 2.0, 1000, 0);
    let min = lobe
        .iter()
        .map(|&t| f.eval(t))
        .fold(f64::INFINITY, f64::min);
    assert!(min < -0.03, "Mitchell's lobe minimum is {min}");
    assert!(f.eval(1.5) < 0.0 && f.eval(-1.5) < 0.0);
    // So coverage can leave [0, 1]: the weight of the outer lobe alone is negative.
    assert!(f.partial_sum(-1.0) < 0.0, "S(-1) = {}", f.partial_sum(-1.0));
    assert!(f.partial_sum(1.0) > 1.0, "S(1) = {}", f.partial_sum(1.0));
    // No other kernel goes negative.
    for g in [Filter::Box, Filter::Tent1, Filter::Tent2, Filter::Gaussian] {
        let r = g.radius();
        assert!(
            sample_points(-r, r, 2000, 0)
                .iter()
                .all(|&t| g.eval(t) >= 0.0),
            "{g} goes negative"
        );
    }
}

/// Taylor coefficients `[f, f', f''/2, f'''/6]` at `x`, from the cubic through
/// `f(x + side·h·k)` for `k = 1..=4` (one side only, never `x` itself).
fn one_sided_taylor(f: impl Fn(f64) -> f64, x: f64, side: f64, h: f64) -> [f64; 4] {
    // Newton forward differences at nodes s = 1..4 (in units of side·h), then expand the
    // interpolating cubic in powers of s and evaluate its Taylor coefficients at s = 0.
    let y: Vec<f64> = (1..=4).map(|k| f(x + side * h * k as f64)).collect();
    let d1 = [y[1] - y[0], y[2] - y[1], y[3] - y[2]];
    let d2 = [d1[1] - d1[0], d1[2] - d1[1]];
    let d3 = d2[1] - d2[0];
    // p(s) = y0 + d1(s-1) + d2/2 (s-1)(s-2) + d3/6 (s-1)(s-2)(s-3)
    let (a, b, c, d) = (y[0], d1[0], d2[0] / 2.0, d3 / 6.0);
    // Expand in powers of s.
    let c0 = a - b + 2.0 * c - 6.0 * d;
    let c1 = b - 3.0 * c + 11.0 * d;
    let c2 = c - 6.0 * d;
    let c3 = d;
    // Convert from powers of s to powers of (t - x) = side·h·s.
    let u = side * h;
    [c0, c1 / u, c2 / (u * u), c3 / (u * u * u)]
}

/// The lowest derivative order (0 = the value) whose one-sided limits differ at `x`, looking
/// at orders up to `max_order`.
fn lowest_jump(f: Filter, x: f64, h: f64, max_order: usize, tol: f64) -> Option<usize> {
    let left = one_sided_taylor(|t| f.eval(t), x, -1.0, h);
    let right = one_sided_taylor(|t| f.eval(t), x, 1.0, h);
    (0..=max_order).find(|&k| (left[k] - right[k]).abs() > tol * (1.0 + left[k].abs()))
}

#[test]
fn knots_are_where_the_kernel_is_not_smooth() {
    // The lowest derivative that jumps at each knot, by kernel. Mitchell is C¹ by design: its
    // first derivative never jumps; h'' jumps at ±1 and ±2, and h''' (the |t|³ term) at 0.
    let expected: [(Filter, &[(f64, usize)]); 5] = [
        (Filter::Box, &[(-0.5, 0), (0.5, 0)]),
        (Filter::Tent1, &[(-0.5, 1), (0.0, 1), (0.5, 1)]),
        (Filter::Tent2, &[(-1.0, 1), (0.0, 1), (1.0, 1)]),
        (Filter::Gaussian, &[(-1.5, 1), (1.5, 1)]),
        (
            Filter::Mitchell,
            &[(-2.0, 2), (-1.0, 2), (0.0, 3), (1.0, 2), (2.0, 2)],
        ),
    ];
    for (f, jumps) in expected {
        let knots = f.knots();
        let positions: Vec<f64> = jumps.iter().map(|j| j.0).collect();
        assert_eq!(knots, positions, "{f}: knots");
        for &(x, order) in jumps {
            assert_eq!(
                lowest_jump(f, x, 1e-2, 3, 1e-6),
                Some(order),
                "{f}: derivative jump at knot {x}"
            );
        }
        // Between knots nothing jumps: exactly so for the piecewise cubics (the one-sided
        // cubic fits agree to rounding); for the Gaussian the fits' truncation error limits
        // the check to the value and slope.
        let max_order = if f.polynomial_degree().is_some() {
            3
        } else {
            1
        };
        let h = if f.polynomial_degree().is_some() {
            1e-2
        } else {
            1e-3
        };
        for w in knots.windows(2) {
            let (lo, hi) = (w[0] + 5.0 * h, w[1] - 5.0 * h);
            for x in sample_points(lo, hi, 20, 20) {
                assert_eq!(
                    lowest_jump(f, x, h, max_order, 1e-6),
                    None,
                    "{f}: unexpected derivative jump at {x}, between knots {w:?}"
                );
            }
        }
    }
}

/// The largest `|S_table(t) - S(t)|` over a dense grid of the support plus the outside.
fn table_error(f: Filter, n: usize) -> f64 {
    let table = PartialSumTable::new(f, n);
    let r = f.radius();
    sample_points(-r - 0.25, r + 0.25, 100_000, 10_000)
        .into_iter()
        .map(|t| (table.lookup(t) - f.partial_sum(t)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn partial_sum_table_error_falls_at_the_interpolation_rate() {
    const SIZES: [usize; 5] = [8, 16, 32, 64, 256];
    for f in Filter::ALL {
        let r = f.radius();
        let errors: Vec<f64> = SIZES.iter().map(|&n| table_error(f, n)).collect();
        println!(
            "{f:>8}: {}",
            SIZES
                .iter()
                .zip(&errors)
                .map(|(n, e)| format!("N={n}: {e:.3e}"))
                .collect::<Vec<_>>()
                .join("  ")
        );
        assert_eq!(PartialSumTable::new(f, 32).len(), 32);
        if f == Filter::Box {
            // S of the box is linear over the whole support: the table is exact at any N.
            assert!(errors.iter().all(|&e| e < 1e-15), "box table: {errors:?}");
            continue;
        }
        // Linear interpolation of S (S' = h continuous, S'' = h' bounded) errs by at most
        // Δ²/8 · max|h'| with spacing Δ = 2r/(N-1).
        let max_slope = sample_points(-r, r, 200_000, 0)
            .windows(2)
            .map(|w| ((f.eval(w[1]) - f.eval(w[0])) / (w[1] - w[0])).abs())
            .fold(0.0, f64::max);
        for (&n, &e) in SIZES.iter().zip(&errors) {
            let spacing = 2.0 * r / (n - 1) as f64;
            let bound = spacing * spacing / 8.0 * max_slope * (1.0 + 1e-6);
            assert!(
                e <= bound,
                "{f} N={n}: error {e:.3e} above Δ²/8·max|h'| = {bound:.3e}"
            );
        }
        for (i, pair) in errors.windows(2).enumerate() {
            assert!(
                pair[1] < pair[0],
                "{f}: error rose from N={} to N={}",
                SIZES[i],
                SIZES[i + 1]
            );
            // Observed order against the spacing ratio (N-1): O(N⁻²) means p ≈ 2.
            let ratio = (SIZES[i + 1] - 1) as f64 / (SIZES[i] - 1) as f64;
            let p = (pair[0] / pair[1]).ln() / ratio.ln();
            println!("{f:>8}: order N={}→{}: {p:.3}", SIZES[i], SIZES[i + 1]);
            assert!(
                (1.7..=2.3).contains(&p),
                "{f}: observed order {p:.3} from N={} to N={}",
                SIZES[i],
                SIZES[i + 1]
            );
        }
    }
}

#[test]
fn discrete_kernel_weights_sum_to_one() {
    for (name, k, len) in [
        ("grid3", DiscreteKernel::grid3(), 9),
        ("binomial5", DiscreteKernel::binomial5(), 25),
    ] {
        assert_eq!(k.len(), len, "{name}");
        assert_eq!(k.weights.len(), k.offsets.len(), "{name}");
        let sum: f64 = k.weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-15, "{name}: weights sum to {sum}");
        assert!(
            k.weights.iter().all(|&w| w > 0.0),
            "{name}: non-positive weight"
        );
        // Symmetric about the pixel centre: the weighted centroid is the centre.
        let cx: f64 = k.offsets.iter().zip(&k.weights).map(|(o, w)| o.0 * w).sum();
        let cy: f64 = k.offsets.iter().zip(&k.weights).map(|(o, w)| o.1 * w).sum();
        assert!(
            cx.abs() < 1e-15 && cy.abs() < 1e-15,
            "{name}: centroid ({cx}, {cy})"
        );
    }
    // Fig. 5: nine equal weights. Fig. 6: binomial (1 4 6 4 1)² / 256.
    let g = DiscreteKernel::grid3();
    assert!(g.weights.iter().all(|&w| (w - 1.0 / 9.0).abs() < 1e-16));
    let b = DiscreteKernel::binomial5();
    assert!((b.weights[0] - 1.0 / 256.0).abs() < 1e-16);
    assert!((b.weights[12] - 36.0 / 256.0).abs() < 1e-16);
    assert_eq!(b.offsets[12], (0.0, 0.0));
}
