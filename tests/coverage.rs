//! Filtered coverage (DESIGN §5) and Crow's filtering tiler (Fig. 12) against independent
//! oracles: clipped areas for the box, a 2-D quadrature over knot cells for the other kernels,
//! tilings of the plane (partition of unity), energy, and the naive per-pixel tiler.

use glam::DVec2;
use prefilter::coverage::tiler::tile_reference;
use prefilter::coverage::{Coverage, CoverageMode, FilterTiler, exact};
use prefilter::filter::Filter;
use prefilter::geometry::clip;

/// A small deterministic generator (PCG-style LCG).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Normal,
    Tiny,
    Sliver,
}

/// A random convex polygon of 3..=8 vertices on a rotated ellipse around `at`, positive area.
fn random_polygon(rng: &mut Rng, kind: Kind, at: DVec2) -> Vec<DVec2> {
    loop {
        let (a, b) = match kind {
            Kind::Normal => (rng.range(0.5, 5.0), rng.range(0.5, 5.0)),
            Kind::Tiny => (rng.range(0.01, 0.5), rng.range(0.01, 0.5)),
            Kind::Sliver => (rng.range(1.0, 6.0), rng.range(1e-3, 0.05)),
        };
        let k = 3 + (rng.next() * 6.0) as usize;
        let mut angles: Vec<f64> = (0..k)
            .map(|_| rng.range(0.0, std::f64::consts::TAU))
            .collect();
        angles.sort_by(f64::total_cmp);
        let rot = rng.range(0.0, std::f64::consts::TAU);
        let (s, c) = rot.sin_cos();
        let poly: Vec<DVec2> = angles
            .iter()
            .map(|&t| {
                let p = DVec2::new(a * t.cos(), b * t.sin());
                at + DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
            })
            .collect();
        if clip::signed_area(&poly) > 1e-9 {
            return poly;
        }
    }
}

fn kind_of(i: usize) -> Kind {
    [Kind::Normal, Kind::Tiny, Kind::Sliver][i % 3]
}

// ---------------------------------------------------------------------------------------------
// Independent 2-D integration: clip to knot-grid cells, fan-triangulate, Duffy-collapsed
// Gauss–Legendre on each triangle.

/// Gauss–Legendre on [0, 1], by bisection on the Legendre polynomial (independent of the
/// library's Newton construction).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let p = |x: f64| {
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let k = k as f64;
            let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
            p0 = p1;
            p1 = p2;
        }
        (p1, p0)
    };
    let mut out = Vec::new();
    let m = 20000;
    for s in 0..m {
        let (mut lo, mut hi) = (
            -1.0 + 2.0 * s as f64 / m as f64,
            -1.0 + 2.0 * (s + 1) as f64 / m as f64,
        );
        // Half-open: a root exactly on a grid point belongs to the interval it starts.
        if !(p(lo).0 == 0.0 || p(lo).0 * p(hi).0 < 0.0) {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if p(lo).0 * p(mid).0 <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let x = 0.5 * (lo + hi);
        let (pn, pn1) = p(x);
        let dp = n as f64 * (x * pn - pn1) / (x * x - 1.0);
        out.push((0.5 * (x + 1.0), 1.0 / ((1.0 - x * x) * dp * dp)));
    }
    assert_eq!(out.len(), n);
    out
}

/// `∫∫_tri f` with an `n × n` collapsed rule (exact for polynomials of degree `≤ 2n - 2`).
fn triangle_integral(
    a: DVec2,
    b: DVec2,
    c: DVec2,
    rule: &[(f64, f64)],
    f: &dyn Fn(DVec2) -> f64,
) -> f64 {
    let twice_area = (b - a).perp_dot(c - a);
    let mut acc = 0.0;
    for &(s, ws) in rule {
        for &(t, wt) in rule {
            let p = a + s * (b - a) + s * t * (c - b);
            acc += ws * wt * s * f(p);
        }
    }
    acc * twice_area
}

/// `∫∫_poly f` where `f` is smooth inside each cell `[xs[i], xs[i+1]] × [ys[j], ys[j+1]]`.
fn cell_integral(
    poly: &[DVec2],
    xs: &[f64],
    ys: &[f64],
    rule: &[(f64, f64)],
    f: &dyn Fn(DVec2) -> f64,
) -> f64 {
    let mut acc = 0.0;
    for wy in ys.windows(2) {
        for wx in xs.windows(2) {
            let piece = clip::intersect(poly, &clip::rect(wx[0], wy[0], wx[1], wy[1]));
            for k in 1..piece.len().saturating_sub(1) {
                acc += triangle_integral(piece[0], piece[k], piece[k + 1], rule, f);
            }
        }
    }
    acc
}

/// Cut points (relative to the centre) and rule for the independent integration of `h⊗h`.
fn reference_plan(filter: Filter) -> (Vec<f64>, Vec<(f64, f64)>) {
    let r = filter.radius();
    match filter {
        // Gaussian: ⅛-pixel cells, 12 × 12 points per triangle.
        Filter::Gaussian => (
            (0..=24).map(|k| -r + k as f64 * 0.125).collect(),
            gauss_legendre(12),
        ),
        // Piecewise polynomial of degree ≤ 3 per axis: the knots, 5 × 5 points (exact to 8).
        _ => (filter.knots(), gauss_legendre(5)),
    }
}

fn reference_coverage(poly: &[DVec2], filter: Filter, c: DVec2) -> f64 {
    let (cuts, rule) = reference_plan(filter);
    let xs: Vec<f64> = cuts.iter().map(|k| c.x + k).collect();
    let ys: Vec<f64> = cuts.iter().map(|k| c.y + k).collect();
    cell_integral(poly, &xs, &ys, &rule, &|p| {
        filter.eval(p.x - c.x) * filter.eval(p.y - c.y)
    })
}

fn centre_near(rng: &mut Rng, poly: &[DVec2], r: f64) -> DVec2 {
    let p = poly[(rng.next() * poly.len() as f64) as usize % poly.len()];
    p + DVec2::new(rng.range(-r - 0.3, r + 0.3), rng.range(-r - 0.3, r + 0.3))
}

// ---------------------------------------------------------------------------------------------

#[test]
fn independent_integrator_reaches_1e_minus_7() {
    // Self-check of the oracle: the whole footprint integrates to 1, and a half-plane through
    // the centre to ½ (symmetric kernels).
    for f in Filter::ALL {
        let c = DVec2::new(0.37, -0.21);
        let big = clip::rect(-9.0, -9.0, 9.0, 9.0);
        let whole = reference_coverage(&big, f, c);
        let n = DVec2::new(-0.3, 1.0);
        let tilted = clip::clip_to_half_plane(
            &big,
            clip::HalfPlane {
                normal: n,
                offset: n.dot(c),
            },
        );
        let half = reference_coverage(&tilted, f, c);
        println!(
            "oracle {f}: whole − 1 = {:.1e}, tilted half − ½ = {:.1e}",
            whole - 1.0,
            half - 0.5
        );
        assert!(
            (whole - 1.0).abs() < 1e-7 && (half - 0.5).abs() < 1e-7,
            "{f}: {whole} {half}"
        );
    }
}

#[test]
fn exact_box_equals_clipped_area() {
    let mut rng = Rng(1);
    let cov = Coverage::new(Filter::Box, CoverageMode::Exact).unwrap();
    let mut worst = 0.0f64;
    for i in 0..3000 {
        let at = DVec2::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let poly = random_polygon(&mut rng, kind_of(i), at);
        let c = centre_near(&mut rng, &poly, 0.5);
        let area = clip::signed_area(&clip::intersect(
            &poly,
            &clip::rect(c.x - 0.5, c.y - 0.5, c.x + 0.5, c.y + 0.5),
        ));
        let green = exact::coverage(&poly, Filter::Box, c);
        assert!(
            (green - area).abs() < 1e-6,
            "{poly:?} at {c}: {green} vs {area}"
        );
        assert_eq!(cov.eval(&poly, c), green);
        assert!((exact::box_coverage(&poly, c) - area).abs() < 1e-15);
        worst = worst.max((green - area).abs());
    }
    println!("box: Green's theorem vs clipped area, max error {worst:.2e} over 3000 polygons");
}

#[test]
fn exact_matches_independent_2d_integration() {
    for f in [
        Filter::Tent1,
        Filter::Tent2,
        Filter::Mitchell,
        Filter::Gaussian,
    ] {
        let mut rng = Rng(7);
        let mut worst = 0.0f64;
        let count = if f == Filter::Gaussian { 150 } else { 600 };
        for i in 0..count {
            let poly = random_polygon(&mut rng, kind_of(i), DVec2::ZERO);
            let c = centre_near(&mut rng, &poly, f.radius());
            let got = exact::coverage(&poly, f, c);
            let want = reference_coverage(&poly, f, c);
            assert!(
                (got - want).abs() < 1e-6,
                "{f}: {poly:?} at {c}: {got} vs {want}"
            );
            worst = worst.max((got - want).abs());
        }
        println!("{f}: exact vs 2-D quadrature, max error {worst:.2e} over {count} polygons");
    }
}

/// Random (polygon, centre) pairs where the footprint meets the polygon.
fn cases(seed: u64, count: usize, r: f64) -> Vec<(Vec<DVec2>, DVec2)> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|i| {
            let poly = random_polygon(&mut rng, kind_of(i), DVec2::ZERO);
            let c = centre_near(&mut rng, &poly, r);
            (poly, c)
        })
        .collect()
}

fn errors(cov: &Coverage, cases: &[(Vec<DVec2>, DVec2)]) -> (f64, f64) {
    let mut max = 0.0f64;
    let mut sum = 0.0;
    for (poly, c) in cases {
        let e = (cov.eval(poly, *c) - exact::coverage(poly, cov.filter(), *c)).abs();
        max = max.max(e);
        sum += e;
    }
    (max, sum / cases.len() as f64)
}

#[test]
fn table_converges_to_exact() {
    let settings = [(16usize, 1u32), (64, 4), (256, 16), (1024, 64)];
    for f in Filter::ALL {
        let cases = cases(11, 400, f.radius());
        let (mut maxes, mut means): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
        for (entries, subscanlines) in settings {
            let cov = Coverage::new(
                f,
                CoverageMode::Table {
                    subscanlines,
                    entries,
                },
            )
            .unwrap();
            let (max, mean) = errors(&cov, &cases);
            println!("{f:9} table:{entries}:{subscanlines:<3} max {max:.2e}  mean {mean:.2e}");
            maxes.push(max);
            means.push(mean);
        }
        // Near-horizontal edges keep the worst case at O(1/n) (one piece's x-range can span
        // the footprint); the mean falls faster.
        assert!(maxes.windows(2).all(|w| w[1] < w[0]), "{f}: {maxes:?}");
        assert!(means.windows(2).all(|w| w[1] < w[0]), "{f}: {means:?}");
        assert!(
            maxes[3] < maxes[0] / 100.0 && maxes[3] < 2e-3,
            "{f}: {maxes:?}"
        );
        assert!(means[3] < means[0] / 200.0, "{f}: {means:?}");
    }
}

#[test]
fn mask_converges_to_exact() {
    let bits = [16u32, 64, 256, 1024, 4096];
    for f in Filter::ALL {
        let cases = cases(13, 400, f.radius());
        let mut means = Vec::new();
        for b in bits {
            let cov = Coverage::new(f, CoverageMode::Mask { bits: b }).unwrap();
            let (max, mean) = errors(&cov, &cases);
            println!("{f:9} mask:{b:<5} max {max:.2e}  mean {mean:.2e}");
            means.push(mean);
        }
        assert!(means.windows(2).all(|w| w[1] < w[0]), "{f}: {means:?}");
        assert!(means[4] < means[0] / 8.0, "{f}: {means:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Tilings of the plane.

/// A fan of triangles from an interior point to points along the square `[0, s]²`'s boundary.
fn fan_tiling(rng: &mut Rng, s: f64) -> Vec<Vec<DVec2>> {
    let hub = DVec2::new(rng.range(0.3 * s, 0.7 * s), rng.range(0.3 * s, 0.7 * s));
    // Boundary points in positive (clockwise-on-screen) order: top, right, bottom, left.
    let mut boundary = Vec::new();
    let corners = [
        DVec2::new(0.0, 0.0),
        DVec2::new(s, 0.0),
        DVec2::new(s, s),
        DVec2::new(0.0, s),
    ];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let mut ts: Vec<f64> = (0..12).map(|_| rng.next()).collect();
        ts.sort_by(f64::total_cmp);
        boundary.push(a);
        boundary.extend(ts.iter().map(|&t| a + (b - a) * t));
    }
    (0..boundary.len())
        .map(|i| vec![hub, boundary[i], boundary[(i + 1) % boundary.len()]])
        .filter(|t| clip::signed_area(t) > 0.0)
        .collect()
}

/// A jittered grid of `[0, s]²`, each cell split into two triangles.
fn grid_tiling(rng: &mut Rng, s: f64, n: usize) -> Vec<Vec<DVec2>> {
    let h = s / n as f64;
    let mut v = vec![vec![DVec2::ZERO; n + 1]; n + 1];
    for (j, row) in v.iter_mut().enumerate() {
        for (i, p) in row.iter_mut().enumerate() {
            let jitter = |rng: &mut Rng, k: usize| {
                if k == 0 || k == n {
                    0.0
                } else {
                    rng.range(-0.2, 0.2) * h
                }
            };
            *p = DVec2::new(i as f64 * h + jitter(rng, i), j as f64 * h + jitter(rng, j));
        }
    }
    let mut out = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (v[j][i], v[j][i + 1], v[j + 1][i + 1], v[j + 1][i]);
            out.push(vec![a, b, c]);
            out.push(vec![a, c, d]);
        }
    }
    out
}

#[test]
fn tilings_partition_unity() {
    let s = 12.0;
    let mut rng = Rng(21);
    let tilings = [
        ("fan", fan_tiling(&mut rng, s)),
        ("grid", grid_tiling(&mut rng, s, 9)),
    ];
    for f in Filter::ALL {
        let r = f.radius();
        for mode in [
            CoverageMode::Exact,
            CoverageMode::Table {
                subscanlines: 4,
                entries: 64,
            },
            CoverageMode::Mask { bits: 256 },
        ] {
            let cov = Coverage::new(f, mode).unwrap();
            for (name, tiles) in &tilings {
                let mut worst = 0.0f64;
                let mut pixels = 0;
                for j in 0..s as u32 {
                    for i in 0..s as u32 {
                        let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                        if c.x - r < 0.0 || c.y - r < 0.0 || c.x + r > s || c.y + r > s {
                            continue;
                        }
                        let sum: f64 = tiles.iter().map(|t| cov.eval(t, c)).sum();
                        worst = worst.max((sum - 1.0).abs());
                        pixels += 1;
                    }
                }
                println!(
                    "{f:9} {mode:12} {name:4} ({} tiles): max |Σ F − 1| = {worst:.1e} over {pixels} pixels",
                    tiles.len()
                );
                assert!(pixels > 0 && worst < 1e-6, "{f} {mode} {name}: {worst}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Energy.

/// `g(x) = Σ_i h(x - i - ½)`: the kernel periodized over the pixel centres.
fn periodized(f: Filter, x: f64) -> f64 {
    let k = x.floor() as i64;
    (k - 3..=k + 3).map(|i| f.eval(x - i as f64 - 0.5)).sum()
}

#[test]
fn energy_is_the_weighted_area() {
    // Σ_pixels F(P, c) = ∫∫_P g(x) g(y). For the box, tent2 and Mitchell the integer shifts of
    // h sum to one (g = 1), so Σ F is the area; tent1 and the Gaussian do not, and the sum is
    // checked against an independent integration of g⊗g.
    let (w, h) = (40u32, 40u32);
    let mut tiler = FilterTiler::new();
    let mut rng = Rng(31);
    for f in Filter::ALL {
        let cov = Coverage::new(f, CoverageMode::Exact).unwrap();
        let (mut worst, mut worst_area) = (0.0f64, 0.0f64);
        for i in 0..60 {
            let at = DVec2::new(rng.range(8.0, 32.0), rng.range(8.0, 32.0));
            let poly = random_polygon(&mut rng, kind_of(i), at);
            let mut sum = 0.0;
            tiler.tile(&cov, &poly, w, h, |_, _, v| sum += v);
            let area = clip::signed_area(&poly);
            let want = match f {
                Filter::Box | Filter::Tent2 | Filter::Mitchell => area,
                _ => {
                    let step = if f == Filter::Tent1 { 0.5 } else { 0.125 };
                    let (lo, hi) = poly.iter().fold(
                        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                        |(lo, hi), &p| (lo.min(p), hi.max(p)),
                    );
                    let cuts = |a: f64, b: f64| -> Vec<f64> {
                        let (k0, k1) = ((a / step).floor() as i64, (b / step).ceil() as i64);
                        (k0..=k1).map(|k| k as f64 * step).collect()
                    };
                    let (xs, ys) = (cuts(lo.x, hi.x), cuts(lo.y, hi.y));
                    let rule = gauss_legendre(if f == Filter::Tent1 { 4 } else { 12 });
                    cell_integral(&poly, &xs, &ys, &rule, &|p| {
                        periodized(f, p.x) * periodized(f, p.y)
                    })
                }
            };
            assert!(
                (sum - want).abs() < 1e-9 * want.max(1.0),
                "{f}: {poly:?}: Σ F = {sum}, want {want}"
            );
            worst = worst.max((sum - want).abs());
            worst_area = worst_area.max((sum - area).abs() / area);
        }
        println!(
            "{f:9} energy: max |Σ F − ∫∫g⊗g| = {worst:.1e}; max |Σ F − area| / area = {worst_area:.1e}"
        );
    }
}

#[test]
fn thin_horizontal_sliver_within_one_scanline_is_filtered() {
    // A sliver 0.02 px tall lying inside one scan line (Crow: the filtering tiler may not
    // ignore edges with a vertical range of less than one scan line).
    let poly = [
        DVec2::new(3.2, 5.49),
        DVec2::new(13.7, 5.495),
        DVec2::new(13.1, 5.51),
        DVec2::new(3.6, 5.505),
    ];
    let area = clip::signed_area(&poly);
    let mut tiler = FilterTiler::new();
    for f in [Filter::Box, Filter::Tent2, Filter::Mitchell] {
        let cov = Coverage::new(f, CoverageMode::Exact).unwrap();
        let mut sum = 0.0;
        let mut rows = std::collections::BTreeSet::new();
        tiler.tile(&cov, &poly, 20, 12, |_, y, v| {
            sum += v;
            rows.insert(y);
        });
        assert!((sum - area).abs() < 1e-12, "{f}: {sum} vs {area}");
        assert_eq!(
            rows.len(),
            (2.0 * f.radius()) as usize + usize::from(f != Filter::Box),
            "{f}: {rows:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The filtering tiler against the per-pixel evaluator.

#[test]
fn tiler_matches_per_pixel_reference() {
    let (w, h) = (24u32, 20u32);
    let mut rng = Rng(41);
    let mut tiler = FilterTiler::new();
    let polys: Vec<Vec<DVec2>> = (0..90)
        .map(|i| {
            // Some centred, some straddling the image border.
            let at = if i % 4 == 0 {
                DVec2::new(rng.range(-3.0, 27.0), [-1.0, 21.0][i % 2])
            } else {
                DVec2::new(rng.range(-1.0, 25.0), rng.range(-1.0, 21.0))
            };
            random_polygon(&mut rng, kind_of(i), at)
        })
        .collect();
    for f in Filter::ALL {
        for mode in [
            CoverageMode::Exact,
            CoverageMode::Table {
                subscanlines: 4,
                entries: 64,
            },
            CoverageMode::Mask { bits: 64 },
        ] {
            let cov = Coverage::new(f, mode).unwrap();
            let (mut interior, mut edge, mut worst) = (0u64, 0u64, 0.0f64);
            for poly in &polys {
                let mut got = Vec::new();
                let stats = tiler.tile(&cov, poly, w, h, |x, y, v| got.push((y, x, v)));
                interior += stats.interior_pixels;
                edge += stats.edge_pixels;
                assert!(
                    got.windows(2).all(|p| (p[0].0, p[0].1) < (p[1].0, p[1].1)),
                    "{f} {mode}: not in scan order"
                );
                assert!(got.iter().all(|&(y, x, _)| x < w && y < h));
                let mut want = std::collections::BTreeMap::new();
                tile_reference(&cov, poly, w, h, |x, y, v| {
                    want.insert((y, x), v);
                });
                let got: std::collections::BTreeMap<(u32, u32), f64> =
                    got.into_iter().map(|(y, x, v)| ((y, x), v)).collect();
                for (&(y, x), &v) in &got {
                    match want.get(&(y, x)) {
                        Some(&r) => {
                            assert!((v - r).abs() < 1e-12, "{f} {mode} ({x},{y}): {v} vs {r}");
                            worst = worst.max((v - r).abs());
                        }
                        None => assert!(
                            v.abs() < 1e-12,
                            "{f} {mode}: extra pixel ({x},{y}) F = {v} in {poly:?}"
                        ),
                    }
                }
                for (&(y, x), &r) in &want {
                    assert!(
                        got.contains_key(&(y, x)) || r.abs() < 1e-12,
                        "{f} {mode}: missed pixel ({x},{y}) F = {r} in {poly:?}"
                    );
                }
            }
            println!(
                "{f:9} {mode:12} tiler vs per-pixel: max |ΔF| = {worst:.1e}; {edge} edge + {interior} interior pixels"
            );
        }
    }
}

#[test]
fn tiler_speed() {
    // Printed, not asserted: pixels per second of the filtering tiler on 2000 random triangles.
    let (w, h) = (256u32, 256u32);
    let mut rng = Rng(51);
    let polys: Vec<Vec<DVec2>> = (0..2000)
        .map(|i| {
            let at = DVec2::new(rng.range(0.0, 256.0), rng.range(0.0, 256.0));
            random_polygon(&mut rng, kind_of(i), at)
        })
        .collect();
    let mut tiler = FilterTiler::new();
    for f in [
        Filter::Box,
        Filter::Tent2,
        Filter::Mitchell,
        Filter::Gaussian,
    ] {
        for mode in [
            CoverageMode::Exact,
            CoverageMode::Table {
                subscanlines: 4,
                entries: 256,
            },
            CoverageMode::Mask { bits: 256 },
        ] {
            let cov = Coverage::new(f, mode).unwrap();
            let start = std::time::Instant::now();
            let mut stats = (0u64, 0u64);
            let mut total = 0.0;
            for p in &polys {
                let s = tiler.tile(&cov, p, w, h, |_, _, v| total += v);
                stats.0 += s.edge_pixels;
                stats.1 += s.interior_pixels;
            }
            let t = start.elapsed().as_secs_f64();
            println!(
                "{f:9} {mode:12} {:6.1} ms: {} edge px ({:.2} M/s), {} interior px",
                t * 1e3,
                stats.0,
                stats.0 as f64 / t / 1e6,
                stats.1
            );
            assert!(total.is_finite());
        }
    }
}
