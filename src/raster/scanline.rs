//! The single-pass scanning algorithm (DESIGN §7, "scanline"): the one hidden-surface class
//! that, as Crow says, "make\[s\] all necessary information simultaneously available", so it
//! gives a correct intensity at every sample — here it is the benchmark the records method is
//! measured against.
//!
//! The image is swept by `n` sub-scanlines per pixel row (and `r` beyond every border, where
//! the filter footprints of edge pixels reach). On each sub-scanline:
//! 1. an active polygon list, each with Crow's left and right edge blocks advanced as the line
//!    passes vertices, gives every polygon's span `[xl, xr]` with its depth and colour along the
//!    line (planes restricted to the line: linear in `x`);
//! 2. the exact 1-D visible segments are the lower envelope of those spans, split where two
//!    polygons' depths cross (so interpenetration and cyclic overlap are handled); where depths
//!    are equal, the tie order ([`super::ties`]) decides, so the image does not depend on the
//!    order of the polygons;
//! 3. each visible segment is a rectangle `[x0, x1] × [y − ½/n, y + ½/n]`, splatted with
//!    equation (5) into every pixel whose footprint it reaches. Its intensity is linear in `x`
//!    (Gouraud), so the splat uses the partial sum `S` and the first moment `M` of the kernel,
//!    `∫ (c₀ + c₁ u) h(u) du = c₀ ΔS + c₁ ΔM`, exact along the line.
//!
//! **Parallel bands.** The output rows are cut into bands of [`BAND_ROWS`] rows, drawn in
//! parallel. A band sweeps every sub-scanline whose footprint reaches its rows — the few
//! near its borders are swept by both neighbours — over the polygons binned to it, with its
//! own active list, and splats only into its own rows. The active list is rebuilt from each
//! polygon's top vertex, which gives the same edges and the same spans as the unbanded
//! incremental list (edge blocks only move down), in the same order (activation by top `y`,
//! then index), so every pixel receives the same contributions in the same order: the image
//! is bit-identical for any band height and thread count
//! ([`ScanlineOptions::render_banded`]).
//!
//! What is left unfiltered is the rectangle rule in `y`: the error falls as the sub-scanlines
//! grow (about as `n⁻²` where edges are smooth, slower near vertices and nearly horizontal
//! edges); `tests/methods.rs` prints the measured sequence.

use std::ops::Range;

use glam::DVec2;
use rayon::prelude::*;

use super::bands::{BAND_ROWS, band_range, bin_by_band};
use super::ties::{tie_key, tie_order_keyed};
use super::{RenderStats, Rendered, Renderer};
use crate::filter::Filter;
use crate::geometry::{ScreenPolygon, ScreenScene};
use crate::imaging::LinearImage;

/// Options of the scanline method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScanlineOptions {
    /// Sub-scanlines per pixel row. Default 16.
    pub subscanlines: u32,
}

impl ScanlineOptions {
    /// The documented defaults.
    pub const DEFAULT: ScanlineOptions = ScanlineOptions { subscanlines: 16 };
}

impl Default for ScanlineOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A polygon's span on one sub-scanline: depth and colour are linear in `x`.
#[derive(Clone, Copy, Debug)]
struct LineSpan {
    x0: f64,
    x1: f64,
    /// Depth `z(x) = z0 + dz·x`.
    z0: f64,
    dz: f64,
    poly: usize,
    /// The polygon's [`tie_key`].
    tie: u64,
}

impl LineSpan {
    #[inline]
    fn z(&self, x: f64) -> f64 {
        self.z0 + self.dz * x
    }

    /// Whether `self` is in front of `other` where their depths are equal at `x`: the one
    /// nearer to the right of `x` (the smaller slope), then the tie order.
    #[inline]
    fn wins_tie(&self, other: &LineSpan, polys: &[ScreenPolygon]) -> bool {
        self.dz < other.dz
            || self.dz == other.dz
                && tie_order_keyed(self.tie, &polys[self.poly], other.tie, &polys[other.poly])
                    .is_lt()
    }

    /// Whether `self` is in front of `other` at `x`.
    #[inline]
    fn nearer(&self, other: &LineSpan, x: f64, polys: &[ScreenPolygon]) -> bool {
        let (a, b) = (self.z(x), other.z(x));
        a < b || a == b && self.wins_tie(other, polys)
    }
}

/// A visible piece of a sub-scanline owned by one polygon.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    x0: f64,
    x1: f64,
    poly: usize,
}

/// Crow's edge blocks for one polygon: the left and right chains from the top vertex down.
#[derive(Clone, Debug)]
struct ActivePolygon {
    poly: usize,
    /// The polygon's [`tie_key`].
    tie: u64,
    /// Vertex indices of the current left and right edges (from, to).
    left: (usize, usize),
    right: (usize, usize),
    y_bottom: f64,
}

impl ActivePolygon {
    fn new(p: &ScreenPolygon, poly: usize) -> Self {
        let n = p.vertices.len();
        let (top, _) = p
            .vertices
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.pos.y.total_cmp(&b.1.pos.y).then(a.0.cmp(&b.0)))
            .expect("polygons have vertices");
        let y_bottom = p.vertices.iter().map(|v| v.pos.y).fold(f64::MIN, f64::max);
        // Screen-clockwise order: the vertex before the top starts the left chain.
        Self {
            poly,
            tie: tie_key(p),
            left: (top, (top + n - 1) % n),
            right: (top, (top + 1) % n),
            y_bottom,
        }
    }

    /// Advances both edge blocks so that they span `y`, and returns the span's ends.
    fn span_at(&mut self, p: &ScreenPolygon, y: f64) -> (f64, f64) {
        let n = p.vertices.len();
        let pos = |i: usize| p.vertices[i].pos;
        while pos(self.left.1).y <= y && pos(self.left.1).y < self.y_bottom {
            self.left = (self.left.1, (self.left.1 + n - 1) % n);
        }
        while pos(self.right.1).y <= y && pos(self.right.1).y < self.y_bottom {
            self.right = (self.right.1, (self.right.1 + 1) % n);
        }
        let x_on = |(a, b): (usize, usize)| edge_x(pos(a), pos(b), y);
        let (xl, xr) = (x_on(self.left), x_on(self.right));
        (xl.min(xr), xl.max(xr))
    }
}

/// `x` of the segment `a–b` at height `y` (clamped to the segment).
#[inline]
fn edge_x(a: DVec2, b: DVec2, y: f64) -> f64 {
    let dy = b.y - a.y;
    if dy == 0.0 {
        return a.x.min(b.x);
    }
    let t = ((y - a.y) / dy).clamp(0.0, 1.0);
    a.x + (b.x - a.x) * t
}

/// Reusable buffers of [`visible_segments`].
#[derive(Default)]
struct EnvelopeScratch {
    events: Vec<f64>,
    /// Span indices by `x0`.
    by_start: Vec<usize>,
    /// Spans over the current interval, in index order.
    active: Vec<usize>,
}

/// Appends the lower envelope of `spans` (nearest depth wins; equal depth: the one nearer to
/// the right, then the tie order, [`LineSpan::wins_tie`]) to `out`, merging touching pieces of
/// one polygon. `polys` are the scene's polygons, which the spans index.
///
/// Between consecutive span ends the candidates are the spans over the interval's midpoint.
/// The midpoints increase, so the candidate set is kept incrementally — spans enter in order
/// of `x0` and leave once `x1` falls behind — and is visited in index order, as the naive
/// scan over all spans (the naive twin in the tests) visits it: the same comparisons
/// in the same order, hence the same segments, in time linear in the spans over each interval
/// rather than in all spans of the line.
fn visible_segments(
    spans: &[LineSpan],
    polys: &[ScreenPolygon],
    s: &mut EnvelopeScratch,
    out: &mut Vec<Segment>,
) {
    s.events.clear();
    for sp in spans {
        s.events.push(sp.x0);
        s.events.push(sp.x1);
    }
    s.events.sort_by(f64::total_cmp);
    s.events.dedup();
    s.by_start.clear();
    s.by_start
        .extend((0..spans.len()).filter(|&i| !spans[i].x0.is_nan() && !spans[i].x1.is_nan()));
    s.by_start
        .sort_by(|&i, &j| spans[i].x0.total_cmp(&spans[j].x0));
    s.active.clear();
    let mut entered = 0;
    for w in s.events.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let mid = 0.5 * (a + b);
        while entered < s.by_start.len() && spans[s.by_start[entered]].x0 <= mid {
            let i = s.by_start[entered];
            let at = s.active.partition_point(|&k| k < i);
            s.active.insert(at, i);
            entered += 1;
        }
        s.active.retain(|&i| spans[i].x1 >= mid);
        let mut active = s.active.iter().map(|&i| &spans[i]);
        let Some(first) = active.next() else {
            continue;
        };
        let mut cur = *active.fold(
            first,
            |best, s| {
                if s.nearer(best, a, polys) { s } else { best }
            },
        );
        let mut x = a;
        loop {
            // The earliest point in (x, b) where another span dips below the current one; of
            // several there, the one in front just after it.
            let mut next: Option<(f64, LineSpan)> = None;
            for sp in s.active.iter().map(|&i| &spans[i]) {
                if sp.dz < cur.dz {
                    let xc = (sp.z0 - cur.z0) / (cur.dz - sp.dz);
                    if xc > x
                        && xc < b
                        && next
                            .is_none_or(|(bx, bs)| xc < bx || xc == bx && sp.wins_tie(&bs, polys))
                    {
                        next = Some((xc, *sp));
                    }
                }
            }
            let end = next.map_or(b, |(xc, _)| xc);
            push_segment(out, x, end, cur.poly);
            match next {
                Some((xc, sp)) => {
                    x = xc;
                    cur = sp;
                }
                None => break,
            }
        }
    }
}

fn push_segment(out: &mut Vec<Segment>, x0: f64, x1: f64, poly: usize) {
    if let Some(last) = out.last_mut()
        && last.poly == poly
        && last.x1 == x0
    {
        last.x1 = x1;
        return;
    }
    out.push(Segment { x0, x1, poly });
}

/// Per-pixel accumulators of one band of rows `row0..`: Σ weight·colour and Σ weight, in
/// `f64`.
struct Accumulator<'a> {
    width: usize,
    row0: usize,
    color: &'a mut [[f64; 3]],
    weight: &'a mut [f64],
}

impl Renderer for ScanlineOptions {
    fn label(&self) -> String {
        format!("scanline n={}", self.subscanlines)
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.render_banded(scene, filter, BAND_ROWS)
    }
}

impl ScanlineOptions {
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1); the image and
    /// the stats other than times do not depend on `band_rows` or on the thread count.
    pub(crate) fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        let mut stats = RenderStats::named(self.label());
        let (w, h) = (scene.width as usize, scene.height as usize);
        let mut color = vec![[0.0; 3]; w * h];
        let mut weight = vec![0.0; w * h];
        let (segments, lines) = stats.time("draw", || {
            self.sweep(scene, filter, band_rows.max(1), &mut color, &mut weight)
        });
        stats.segments = segments;
        stats.samples = lines;
        let image = stats.time("resolve", || {
            let mut image = LinearImage::filled(scene.width, scene.height, scene.background);
            let bg = scene.background;
            image
                .pixels
                .par_iter_mut()
                .zip(color.par_iter().zip(weight.par_iter()))
                .for_each(|(px, (c, wt))| {
                    let rest = 1.0 - wt;
                    *px = glam::Vec3::new(
                        (c[0] + f64::from(bg.x) * rest) as f32,
                        (c[1] + f64::from(bg.y) * rest) as f32,
                        (c[2] + f64::from(bg.z) * rest) as f32,
                    );
                });
            image
        });
        stats.set_bytes(
            std::mem::size_of_val(color.as_slice())
                + std::mem::size_of_val(weight.as_slice())
                + image.bytes(),
            w * h,
        );
        Rendered { image, stats }
    }

    /// Sweeps all sub-scanlines into the accumulators, band by band in parallel; returns
    /// (visible segments, sub-scanlines).
    fn sweep(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
        color: &mut [[f64; 3]],
        weight: &mut [f64],
    ) -> (u64, u64) {
        let n = self.subscanlines.max(1) as f64;
        let r = filter.radius();
        let h = f64::from(scene.height);
        let first = ((-r) * n).floor() as i64;
        let last = ((h + r) * n).ceil() as i64;
        let polys = &scene.polygons;
        let top = |p: &ScreenPolygon| p.vertices.iter().map(|v| v.pos.y).fold(f64::MAX, f64::min);
        let tops: Vec<f64> = polys.iter().map(top).collect();
        // Every polygon active on a sub-scanline that reaches a band's rows, by band, in
        // activation order (top y, then index).
        let mut bins = bin_by_band(scene, band_rows, r + 3.0);
        for bin in &mut bins {
            bin.sort_by(|&a, &b| {
                tops[a as usize]
                    .total_cmp(&tops[b as usize])
                    .then(a.cmp(&b))
            });
        }
        let chunk = (band_rows as usize * scene.width as usize).max(1);
        let segments = color
            .par_chunks_mut(chunk)
            .zip(weight.par_chunks_mut(chunk))
            .zip(bins.par_iter())
            .enumerate()
            .map(|(band, ((color, weight), order))| {
                let rows = band_range(band, band_rows, scene.height);
                let mut acc = Accumulator {
                    width: scene.width as usize,
                    row0: rows.start as usize,
                    color,
                    weight,
                };
                // Sub-scanlines whose footprint rows may meet the band (a superset).
                let (a, b) = (f64::from(rows.start), f64::from(rows.end));
                let s_lo = (((a - 1.5 - r) * n).floor() as i64 - 1).max(first);
                let s_hi = (((b + r + 0.5) * n).ceil() as i64 + 1).min(last);
                let owner = |s: i64| {
                    let y = (s as f64 + 0.5) / n;
                    let j = y.floor().clamp(0.0, h - 1.0) as u32;
                    rows.contains(&j)
                };
                self.sweep_band(scene, filter, order, &tops, s_lo..s_hi, owner, &mut acc)
            })
            .sum();
        (segments, (last - first) as u64)
    }

    /// Sweeps sub-scanlines `lines` (in order) over the polygons `order` into the band `acc`,
    /// splatting only into its rows. Each sub-scanline sees exactly the active spans that the
    /// unbanded sweep sees, in the same order, so every pixel of the band receives the same
    /// contributions in the same order. Returns the visible segments of the sub-scanlines the
    /// band `owns` (each sub-scanline is owned by one band), so counts add up across bands.
    #[allow(clippy::too_many_arguments)]
    fn sweep_band(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        order: &[u32],
        tops: &[f64],
        lines: Range<i64>,
        owns: impl Fn(i64) -> bool,
        acc: &mut Accumulator,
    ) -> u64 {
        let mut segment_count = 0u64;
        let n = self.subscanlines.max(1) as f64;
        let r = filter.radius();
        let w = f64::from(scene.width);
        let polys = &scene.polygons;
        let band_rows = acc.row0..acc.row0 + acc.weight.len() / acc.width.max(1);
        let mut next_poly = 0;
        let mut active: Vec<ActivePolygon> = Vec::new();
        let mut spans: Vec<LineSpan> = Vec::new();
        let mut envelope = EnvelopeScratch::default();
        let mut segments = Vec::new();
        let mut row_weights: Vec<(usize, f64)> = Vec::new();
        for s in lines {
            let y = (s as f64 + 0.5) / n;
            let (y_lo, y_hi) = (s as f64 / n, (s + 1) as f64 / n);
            // Rows whose footprint the band reaches, with eq. (5)'s y factor.
            row_weights.clear();
            let j0 = ((y_lo - r - 0.5).floor() as i64).max(0);
            let j1 = ((y_hi + r - 0.5).ceil() as i64).min(scene.height as i64 - 1);
            for j in j0..=j1 {
                let cy = j as f64 + 0.5;
                let wy = filter.interval_weight(y_lo - cy, y_hi - cy);
                if wy != 0.0 {
                    row_weights.push((j as usize, wy));
                }
            }
            if row_weights.is_empty() {
                continue;
            }
            let owned = owns(s);
            row_weights.retain(|(j, _)| band_rows.contains(j));
            if row_weights.is_empty() && !owned {
                continue;
            }
            while next_poly < order.len() && tops[order[next_poly] as usize] <= y {
                let k = order[next_poly] as usize;
                active.push(ActivePolygon::new(&polys[k], k));
                next_poly += 1;
            }
            active.retain(|a| a.y_bottom > y);
            spans.clear();
            for a in &mut active {
                let p = &polys[a.poly];
                let (x0, x1) = a.span_at(p, y);
                if x1 > x0 && x1 > -r && x0 < w + r {
                    spans.push(LineSpan {
                        x0: x0.max(-r - 1.0),
                        x1: x1.min(w + r + 1.0),
                        z0: p.depth.b * y + p.depth.c,
                        dz: p.depth.a,
                        poly: a.poly,
                        tie: a.tie,
                    });
                }
            }
            segments.clear();
            visible_segments(&spans, polys, &mut envelope, &mut segments);
            if owned {
                segment_count += segments.len() as u64;
            }
            for seg in &segments {
                splat(
                    acc,
                    filter,
                    &polys[seg.poly],
                    seg,
                    y,
                    &row_weights,
                    scene.width,
                );
            }
        }
        segment_count
    }
}

/// Equation (5) for one visible segment: every pixel whose footprint it reaches gets
/// `wy · (c(cx) ΔS + c₁ ΔM)` of colour and `wy · ΔS` of weight.
fn splat(
    acc: &mut Accumulator,
    filter: Filter,
    poly: &ScreenPolygon,
    seg: &Segment,
    y: f64,
    rows: &[(usize, f64)],
    width: u32,
) {
    let r = filter.radius();
    let i0 = ((seg.x0 - r - 0.5).floor() as i64).max(0);
    let i1 = ((seg.x1 + r - 0.5).ceil() as i64).min(width as i64 - 1);
    let c = &poly.color;
    let slope = [c.r.a, c.g.a, c.b.a];
    for i in i0..=i1 {
        let cx = i as f64 + 0.5;
        let (t0, t1) = (seg.x0 - cx, seg.x1 - cx);
        let (ws, wm) = if t0 <= -r && t1 >= r {
            (1.0, 0.0)
        } else {
            (
                filter.interval_weight(t0, t1),
                filter.first_moment(t1) - filter.first_moment(t0),
            )
        };
        if ws == 0.0 && wm == 0.0 {
            continue;
        }
        let base = [c.r.at(cx, y), c.g.at(cx, y), c.b.at(cx, y)];
        let contrib = [
            base[0] * ws + slope[0] * wm,
            base[1] * ws + slope[1] * wm,
            base[2] * ws + slope[2] * wm,
        ];
        for &(j, wy) in rows {
            let k = (j - acc.row0) * acc.width + i as usize;
            for (a, c) in acc.color[k].iter_mut().zip(contrib) {
                *a += wy * c;
            }
            acc.weight[k] += wy * ws;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The naive twin of [`visible_segments`]: every span tested against every interval.
    fn visible_segments_naive(spans: &[LineSpan], polys: &[ScreenPolygon], out: &mut Vec<Segment>) {
        let mut events = Vec::new();
        for s in spans {
            events.push(s.x0);
            events.push(s.x1);
        }
        events.sort_by(f64::total_cmp);
        events.dedup();
        for w in events.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b <= a {
                continue;
            }
            let mid = 0.5 * (a + b);
            let mut active = spans.iter().filter(|s| s.x0 <= mid && s.x1 >= mid);
            let Some(first) = active.next() else {
                continue;
            };
            let mut cur = *active.fold(
                first,
                |best, s| {
                    if s.nearer(best, a, polys) { s } else { best }
                },
            );
            let mut x = a;
            loop {
                // The earliest point in (x, b) where another span dips below the current one.
                let mut next: Option<(f64, LineSpan)> = None;
                for s in spans.iter().filter(|s| s.x0 <= mid && s.x1 >= mid) {
                    if s.dz < cur.dz {
                        let xc = (s.z0 - cur.z0) / (cur.dz - s.dz);
                        if xc > x
                            && xc < b
                            && next.is_none_or(|(bx, bs)| {
                                xc < bx || xc == bx && s.wins_tie(&bs, polys)
                            })
                        {
                            next = Some((xc, *s));
                        }
                    }
                }
                let end = next.map_or(b, |(xc, _)| xc);
                push_segment(out, x, end, cur.poly);
                match next {
                    Some((xc, s)) => {
                        x = xc;
                        cur = s;
                    }
                    None => break,
                }
            }
        }
    }
    use glam::Vec3;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

        /// The incremental envelope gives the naive scan's segments, bit for bit: random spans
        /// on a few coarse coordinates (so ends coincide and depths tie) and fine ones.
        #[test]
        fn envelope_equals_the_naive_scan(
            raw in proptest::collection::vec(
                (0u32..40, 1u32..30, -8i32..8, -4i32..4, 0u32..6, proptest::bool::ANY),
                0..40,
            )
        ) {
            let polys = polygons();
            let spans: Vec<LineSpan> = raw
                .iter()
                .enumerate()
                .map(|(k, &(x, len, z, dz, id, fine))| {
                    let q = if fine { 0.37 } else { 0.5 };
                    let x0 = f64::from(x) * q;
                    span(&polys, x0, x0 + f64::from(len) * q, f64::from(z) * 0.25, f64::from(dz) * 0.125, id + k as u32 % 2)
                })
                .collect();
            let (mut fast, mut naive) = (Vec::new(), Vec::new());
            visible_segments(&spans, &polys, &mut EnvelopeScratch::default(), &mut fast);
            visible_segments_naive(&spans, &polys, &mut naive);
            proptest::prop_assert_eq!(fast, naive);
        }
    }

    /// Polygons for the spans to stand for: distinct, so their tie order is strict.
    fn polygons() -> Vec<ScreenPolygon> {
        let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
        for k in 0..8 {
            let pts = [(k as f64, 0.0), (k as f64 + 1.0, 0.0), (k as f64, 1.0)];
            s.push_flat(&pts.map(|(x, y)| glam::DVec2::new(x, y)), 0.5, Vec3::ONE);
        }
        s.polygons
    }

    fn span(polys: &[ScreenPolygon], x0: f64, x1: f64, z0: f64, dz: f64, id: u32) -> LineSpan {
        LineSpan {
            x0,
            x1,
            z0,
            dz,
            poly: id as usize,
            tie: tie_key(&polys[id as usize]),
        }
    }

    #[test]
    fn envelope_splits_where_depths_cross() {
        // Span 0 rises, span 1 falls: they cross at x = 5.
        let polys = polygons();
        let spans = [
            span(&polys, 0.0, 10.0, 0.0, 0.1, 0),
            span(&polys, 2.0, 8.0, 1.0, -0.1, 1),
        ];
        let mut out = Vec::new();
        visible_segments(&spans, &polys, &mut EnvelopeScratch::default(), &mut out);
        assert_eq!(
            out,
            vec![
                Segment {
                    x0: 0.0,
                    x1: 5.0,
                    poly: 0
                },
                Segment {
                    x0: 5.0,
                    x1: 8.0,
                    poly: 1
                },
                Segment {
                    x0: 8.0,
                    x1: 10.0,
                    poly: 0
                },
            ]
        );
    }

    #[test]
    fn a_flat_square_gets_its_exact_box_coverage() {
        let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
        s.push_flat(
            &crate::geometry::clip::rect(2.25, 2.5, 5.75, 6.0),
            0.5,
            Vec3::ONE,
        );
        let img = ScanlineOptions { subscanlines: 4 }
            .render(&s, Filter::Box)
            .image;
        // Axis-aligned edges on sub-scanline boundaries: exact.
        assert!((img.get(2, 3).x - 0.75).abs() < 1e-6);
        assert!((img.get(3, 2).x - 0.5).abs() < 1e-6);
        assert!((img.get(2, 2).x - 0.375).abs() < 1e-6);
        assert!((img.get(4, 4).x - 1.0).abs() < 1e-6);
        assert_eq!(img.get(0, 0).x, 0.0);
    }
}
