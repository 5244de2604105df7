//! The single-pass scanning algorithm (DESIGN §7, "scanline"): the one hidden-surface class
//! that, as Crow says, "make\[s\] all necessary information simultaneously available", so it
//! gives a correct intensity at every sample — here it is the benchmark the records method is
//! measured against.
//!
//! The image is swept by `n` sub-scanlines per pixel row (and `r` beyond every border, where
//! the filter footprints of edge pixels reach). On each sub-scanline:
//! 1. an active edge list gives every polygon's span `[xl, xr]` with its depth and colour
//!    along the line (planes restricted to the line: linear in `x`);
//! 2. the exact 1-D visible segments follow by a depth-ordered sweep along the line, split
//!    where two polygons' depths cross (so interpenetration and cyclic overlap are handled);
//!    where depths are equal, the tie order ([`super::ties`]) decides, so the image does not
//!    depend on the order of the polygons ([`visible`]: Watkins' sweep, with the coherence of
//!    one sub-scanline to the next);
//! 3. each visible segment is a rectangle `[x0, x1] × [y − ½/n, y + ½/n]`, splatted with
//!    equation (5) into every pixel whose footprint it reaches. Its intensity is linear in `x`
//!    (Gouraud), so the splat uses the partial sum `S` and the first moment `M` of the kernel,
//!    `∫ (c₀ + c₁ u) h(u) du = c₀ ΔS + c₁ ΔM`, exact along the line. Under the box kernel,
//!    whose footprint is the pixel, that is the length of the segment's part within the pixel
//!    times the colour at the part's midpoint ([`splat_box_line`]: no kernel integrals).
//!    A textured polygon's colour per weight is then shaded by its textures at the pixel
//!    centre, each map filtered over the kernel's footprint ([`Lookup::for_filter`]), as the
//!    prefiltering methods take a texture.
//!
//! **Parallel bands** ([`super::bands`]). The output rows are cut into bands of [`BAND_ROWS`]
//! rows, drawn in parallel. A band sweeps every sub-scanline whose footprint reaches its rows
//! — the few near its borders are swept by both neighbours — over the polygons binned to it,
//! with its own active list, and splats only into its own rows. The active list is built from
//! each polygon's top vertex, and a span's ends on a sub-scanline depend only on the edge and
//! the sub-scanline, so every band sees the same spans as an unbanded sweep, and the segments
//! depend only on the spans: every pixel receives the same contributions in the same order,
//! and the image is bit-identical for any band height and thread count
//! ([`ScanlineOptions::render_banded`]).
//!
//! What is left unfiltered is the rectangle rule in `y`: the error falls as the sub-scanlines
//! grow (about as `n⁻²` where edges are smooth, slower near vertices and nearly horizontal
//! edges); `tests/methods.rs` prints the measured sequence.

#[cfg(test)]
mod plain;
mod visible;

use std::ops::Range;

use rayon::prelude::*;

use self::visible::{ActiveList, LineWindow, Segment, Visibility};
use super::bands::{BAND_ROWS, Bands, band_scratch_bytes, bin_by_band, reset_scratch};
use super::{RenderStats, Rendered, Renderer};
use crate::filter::{Filter, LineIntegrals};
use crate::geometry::floor::{ceil_i64, floor_i64};
use crate::geometry::polygon::PlaneRow;
use crate::geometry::{ScreenPolygon, ScreenScene};
use crate::imaging::LinearImage;
use crate::texture::surface::Lookup;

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

/// Per-pixel accumulators of one band of rows `row0..`: Σ weight·colour and Σ weight, in
/// `f64`, in the band's scratch.
struct Accumulator<'a> {
    width: usize,
    row0: usize,
    sums: &'a mut [[f64; 4]],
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
        self.render_with::<ActiveList>(scene, filter, band_rows)
    }

    /// [`Self::render_banded`] with the visible segments of each sub-scanline from `V`.
    fn render_with<V: Visibility>(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        let mut stats = RenderStats::named(self.label());
        let n = self.subscanlines.max(1) as f64;
        let r = filter.radius();
        let h = f64::from(scene.height);
        let first = ((-r) * n).floor() as i64;
        let last = ((h + r) * n).ceil() as i64;
        let bands = Bands::new(scene.height, band_rows, scene.width as usize);
        let (image, segments) = stats.time("draw", || {
            let polys = &scene.polygons;
            let top =
                |p: &ScreenPolygon| p.vertices.iter().map(|v| v.pos.y).fold(f64::MAX, f64::min);
            let tops: Vec<f64> = polys.par_iter().map(top).collect();
            // Every polygon active on a sub-scanline that reaches a band's rows, by band, in
            // order of activation (top y).
            let mut bins = bin_by_band(scene, bands.band_rows(), r + 3.0);
            bins.par_iter_mut().for_each(|bin| {
                bin.sort_by(|&a, &b| tops[a as usize].total_cmp(&tops[b as usize]));
            });
            let mut image = LinearImage::filled(scene.width, scene.height, scene.background);
            let bg = scene.background.as_dvec3();
            let segments = bands.draw(
                image.pixels.par_chunks_mut(bands.chunk()),
                &bins,
                Vec::new,
                |scratch, rows, order, pixels| {
                    let mut acc = Accumulator {
                        width: scene.width as usize,
                        row0: rows.start as usize,
                        sums: reset_scratch(scratch, pixels.len(), [0.0; 4]),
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
                    let segments = self.sweep_band::<V>(
                        scene,
                        filter,
                        order,
                        &tops,
                        s_lo..s_hi,
                        owner,
                        &mut acc,
                    );
                    // The background takes the weight left over.
                    for (px, sum) in pixels.iter_mut().zip(acc.sums.iter()) {
                        let c = glam::DVec3::new(sum[0], sum[1], sum[2]) + bg * (1.0 - sum[3]);
                        *px = c.as_vec3();
                    }
                    segments
                },
            );
            (image, segments)
        });
        stats.segments = segments;
        stats.samples = (last - first) as u64;
        stats.set_bytes(
            image.bytes() + band_scratch_bytes::<[f64; 4]>(scene.pixel_count(), bands.chunk()),
            scene.pixel_count(),
        );
        Rendered { image, stats }
    }

    /// Sweeps sub-scanlines `lines` (in order) over the polygons `order` into the band `acc`,
    /// splatting only into its rows. Each sub-scanline sees exactly the spans that the
    /// unbanded sweep sees, so every pixel of the band receives the same contributions in the
    /// same order. Returns the visible segments of the sub-scanlines the band `owns` (each
    /// sub-scanline is owned by one band), so counts add up across bands.
    #[allow(clippy::too_many_arguments)]
    fn sweep_band<V: Visibility>(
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
        let window = LineWindow {
            reach_lo: -r,
            reach_hi: w + r,
            clamp_lo: -r - 1.0,
            clamp_hi: w + r + 1.0,
        };
        let polys = &scene.polygons;
        let integrals = LineIntegrals::new(filter);
        let lookup = Lookup::for_filter(filter);
        let band_rows = acc.row0..acc.row0 + acc.sums.len() / acc.width.max(1);
        let mut next_poly = 0;
        let mut visibility = V::default();
        let mut segments = Vec::new();
        let mut row_weights: Vec<(usize, f64)> = Vec::new();
        let mut row_offsets: Vec<(usize, f64)> = Vec::new();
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
                visibility.activate(&polys[k], k);
                next_poly += 1;
            }
            segments.clear();
            visibility.segments(polys, y, window, &mut segments);
            if owned {
                segment_count += segments.len() as u64;
            }
            if row_weights.is_empty() {
                continue;
            }
            row_offsets.clear();
            row_offsets.extend(
                row_weights
                    .iter()
                    .map(|&(j, wy)| ((j - acc.row0) * acc.width, wy)),
            );
            if filter == Filter::Box {
                splat_box_line(acc, polys, &segments, y, lookup, &row_offsets);
            } else {
                splat_line(acc, &integrals, polys, &segments, y, lookup, &row_offsets);
            }
        }
        segment_count
    }
}

/// Most pixels whose footprint holds one point: `2r` for the widest kernel (Mitchell, `r = 2`).
const END_PIXELS: usize = 4;

/// The kernel integrals `(S, M)` of a segment's right end at the pixels whose footprint holds
/// it: the segment that starts there (its neighbour on the line) begins with them.
#[derive(Clone, Copy, Debug)]
struct EndCache {
    x: f64,
    first: i64,
    len: usize,
    values: [(f64, f64); END_PIXELS],
}

impl EndCache {
    const EMPTY: EndCache = EndCache {
        x: f64::NAN,
        first: 0,
        len: 0,
        values: [(0.0, 0.0); END_PIXELS],
    };

    /// The values at pixel `i` for the point `x`, when held.
    #[inline]
    fn get(&self, x: f64, i: i64) -> Option<(f64, f64)> {
        let k = i.wrapping_sub(self.first) as usize;
        (x == self.x && k < self.len).then(|| self.values[k])
    }

    /// Starts holding the values for the point `x`.
    #[inline]
    fn hold(&mut self, x: f64) {
        self.x = x;
        self.len = 0;
    }

    /// Holds `v` for pixel `i`, the next pixel after those held.
    #[inline]
    fn push(&mut self, i: i64, v: (f64, f64)) {
        if self.len == 0 {
            self.first = i;
        }
        if self.len < END_PIXELS {
            self.values[self.len] = v;
            self.len += 1;
        }
    }
}

/// Equation (5) for the visible segments of one sub-scanline at `y`, left to right: every
/// pixel whose footprint a segment reaches gets `wy · (c(cx) ΔS + c₁ ΔM)` of colour and
/// `wy · ΔS` of weight, for each of the rows `(offset, wy)` (`offset`: the row's first pixel
/// in the band). `S` and `M`, and the pixels whose footprint holds a point, are taken once at
/// each point where two segments meet. Textured polygons are shaded by `lookup`
/// ([`add_textured_to_rows`]).
fn splat_line(
    acc: &mut Accumulator,
    integrals: &LineIntegrals,
    polys: &[ScreenPolygon],
    segments: &[Segment],
    y: f64,
    lookup: Lookup,
    rows: &[(usize, f64)],
) {
    let r = integrals.radius();
    let end = acc.width as i64;
    // The ends of the last segment and of this one, by turns.
    let mut caches = [EndCache::EMPTY; 2];
    // The last segment's right end and its pixel bounds ([`footprint_bounds`]).
    let mut last = (f64::NAN, (0, 0));
    for (n, seg) in segments.iter().enumerate() {
        // The pixels whose footprint meets the segment's inside, centres in (x0 − r, x1 + r);
        // of those, the ones it covers whole, centres in [x0 + r, x1 − r], form a run between
        // the partly covered ones at either end.
        let (a0, b0) = if seg.x0 == last.0 {
            last.1
        } else {
            footprint_bounds(seg.x0, r)
        };
        let (a1, b1) = footprint_bounds(seg.x1, r);
        last = (seg.x1, (a1, b1));
        let i0 = a0.max(0).min(end);
        let i1 = b1.min(end).max(i0);
        let whole0 = b0.max(i0).min(i1);
        let whole1 = a1.max(whole0).min(i1);
        let poly = &polys[seg.poly];
        let c = &poly.color;
        let tex = poly.textures.is_some();
        let colour = Colour {
            planes: [c.r.along_row(y), c.g.along_row(y), c.b.along_row(y)],
            slope: [c.r.a, c.g.a, c.b.a],
        };
        let [a, b] = &mut caches;
        let (held, cache) = if n % 2 == 0 { (&*b, a) } else { (&*a, b) };
        cache.hold(seg.x1);
        for i in (i0..whole0).chain(whole1..i1) {
            let cx = i as f64 + 0.5;
            let (t0, t1) = (seg.x0 - cx, seg.x1 - cx);
            let (s0, m0) = if t0 <= -r {
                (0.0, 0.0)
            } else {
                held.get(seg.x0, i).unwrap_or_else(|| integrals.at(t0))
            };
            let (s1, m1) = if t1 >= r {
                (1.0, 0.0)
            } else {
                let v = integrals.at(t1);
                cache.push(i, v);
                v
            };
            let (ws, wm) = (s1 - s0, m1 - m0);
            if ws != 0.0 || wm != 0.0 {
                let v = colour.weighted(cx, ws, wm);
                if tex {
                    add_textured_to_rows(acc, rows, i as usize, v, (poly, cx, lookup));
                } else {
                    add_to_rows(acc, rows, i as usize, v);
                }
            }
        }
        for i in whole0..whole1 {
            let cx = i as f64 + 0.5;
            let v = colour.whole(cx);
            if tex {
                add_textured_to_rows(acc, rows, i as usize, v, (poly, cx, lookup));
            } else {
                add_to_rows(acc, rows, i as usize, v);
            }
        }
    }
}

/// Equation (5) for the visible segments of one sub-scanline at `y` under the box kernel,
/// whose footprint is the pixel `[i, i + 1]` and lies in one row: every pixel a segment meets
/// gets `wy · (c(m) ℓ, ℓ)` for the length `ℓ` of the segment within it and the midpoint `m`
/// of that part — the integral of the affine colour over it, without kernel integrals — and
/// a pixel it covers whole `wy · (c(cx), 1)`, and textured polygons are shaded, as in
/// [`splat_line`].
fn splat_box_line(
    acc: &mut Accumulator,
    polys: &[ScreenPolygon],
    segments: &[Segment],
    y: f64,
    lookup: Lookup,
    rows: &[(usize, f64)],
) {
    let last_pixel = acc.width as i64 - 1;
    for seg in segments {
        let first = floor_i64(seg.x0).max(0);
        let last = (ceil_i64(seg.x1) - 1).min(last_pixel);
        if first > last {
            continue;
        }
        let poly = &polys[seg.poly];
        let c = &poly.color;
        let tex = poly.textures.is_some();
        let planes = [c.r.along_row(y), c.g.along_row(y), c.b.along_row(y)];
        for i in first..=last {
            let (left, right) = (i as f64, (i + 1) as f64);
            let v = if seg.x0 <= left && right <= seg.x1 {
                let cx = i as f64 + 0.5;
                [planes[0].at(cx), planes[1].at(cx), planes[2].at(cx), 1.0]
            } else {
                let lo = if seg.x0 > left { seg.x0 } else { left };
                let hi = if seg.x1 < right { seg.x1 } else { right };
                let (len, m) = (hi - lo, 0.5 * (lo + hi));
                [
                    planes[0].at(m) * len,
                    planes[1].at(m) * len,
                    planes[2].at(m) * len,
                    len,
                ]
            };
            if tex {
                add_textured_to_rows(acc, rows, i as usize, v, (poly, i as f64 + 0.5, lookup));
            } else {
                add_to_rows(acc, rows, i as usize, v);
            }
        }
    }
}

/// [`add_to_rows`] for a textured polygon `poly`: in each row, `v` — a weighted colour and its
/// weight `(∫ c·w, ∫ w)` from the polygon's colour plane — has its colour per weight shaded by
/// the textures at the pixel's centre `(cx, row centre)` by `lookup` (`plane · base +
/// emissive · emission`) and is weighted again. No weight, no colour.
#[inline(never)]
fn add_textured_to_rows(
    acc: &mut Accumulator,
    rows: &[(usize, f64)],
    i: usize,
    v: [f64; 4],
    (poly, cx, lookup): (&ScreenPolygon, f64, Lookup),
) {
    let w = v[3];
    if w == 0.0 {
        return;
    }
    let plane = glam::Vec3::new((v[0] / w) as f32, (v[1] / w) as f32, (v[2] / w) as f32);
    for &(offset, wy) in rows {
        let cy = (acc.row0 + offset / acc.width) as f64 + 0.5;
        let c = poly.textured(plane, cx, cy, lookup).as_dvec3();
        add_weighted(
            &mut acc.sums[offset + i],
            wy,
            [c.x * w, c.y * w, c.z * w, w],
        );
    }
}

/// Adds `wy · v` to pixel `i` of each of `rows` (one row for a box kernel, whose footprint
/// ends on sub-scanline boundaries).
#[inline]
fn add_to_rows(acc: &mut Accumulator, rows: &[(usize, f64)], i: usize, v: [f64; 4]) {
    if let [(offset, wy)] = rows {
        add_weighted(&mut acc.sums[offset + i], *wy, v);
    } else {
        for &(offset, wy) in rows {
            add_weighted(&mut acc.sums[offset + i], wy, v);
        }
    }
}

/// For a point `x` on a sub-scanline, the first pixel whose footprint (radius `r`) ends right
/// of it and the first that lies wholly right of it: centres in `(x − r, …)` and `[x + r, …)`.
#[inline]
fn footprint_bounds(x: f64, r: f64) -> (i64, i64) {
    (floor_i64(x - r - 0.5) + 1, ceil_i64(x + r - 0.5))
}

/// `sum += wy · v`, channel by channel.
#[inline]
fn add_weighted(sum: &mut [f64; 4], wy: f64, v: [f64; 4]) {
    sum[0] += wy * v[0];
    sum[1] += wy * v[1];
    sum[2] += wy * v[2];
    sum[3] += wy * v[3];
}

/// A segment's colour along its sub-scanline: `c(x) = planes(x)`, `∂c/∂x = slope`.
struct Colour {
    planes: [PlaneRow; 3],
    slope: [f64; 3],
}

impl Colour {
    /// `(c(cx) ΔS + c₁ ΔM, ΔS)` of a pixel centred at `cx` that the segment covers in part.
    #[inline]
    fn weighted(&self, cx: f64, ws: f64, wm: f64) -> [f64; 4] {
        [
            self.planes[0].at(cx) * ws + self.slope[0] * wm,
            self.planes[1].at(cx) * ws + self.slope[1] * wm,
            self.planes[2].at(cx) * ws + self.slope[2] * wm,
            ws,
        ]
    }

    /// `(c(cx), 1)` of a pixel centred at `cx` that the segment covers whole (`ΔS = 1`,
    /// `ΔM = 0`: the kernel is symmetric).
    #[inline]
    fn whole(&self, cx: f64) -> [f64; 4] {
        [
            self.planes[0].at(cx),
            self.planes[1].at(cx),
            self.planes[2].at(cx),
            1.0,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::plain::{PlainLines, visible_segments};
    use super::visible::{LineSpan, sweep};
    use super::*;
    use crate::raster::ties::tie_key;
    use glam::{DVec2, Vec3};
    use proptest::prelude::*;

    /// Polygons for the spans to stand for, one per span (a polygon has one span on a line):
    /// distinct, so their tie order is strict.
    fn polygons() -> Vec<ScreenPolygon> {
        let mut s = ScreenScene::new(8, 8, Vec3::ZERO);
        for k in 0..40 {
            let pts = [(k as f64, 0.0), (k as f64 + 1.0, 0.0), (k as f64, 1.0)];
            s.push_flat(&pts.map(|(x, y)| DVec2::new(x, y)), 0.5, Vec3::ONE);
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

    /// The sweep's segments, the spans given in any order.
    fn swept(spans: &[LineSpan], polys: &[ScreenPolygon]) -> Vec<Segment> {
        let mut sorted = spans.to_vec();
        sorted.sort_by(|a, b| a.x0.total_cmp(&b.x0));
        let mut out = Vec::new();
        sweep(&sorted, polys, &mut Vec::new(), &mut out);
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The sweep shows the plain envelope's polygon everywhere on the line but within
        /// rounding of a segment end (where the plain envelope's midpoint test can miss a
        /// piece between two adjacent floats): random spans on a few coarse coordinates (so
        /// ends coincide, depths tie and crossings meet) and fine ones.
        #[test]
        fn the_sweep_agrees_with_the_plain_envelope(
            raw in proptest::collection::vec(
                (0u32..40, 1u32..30, -8i32..8, -4i32..4, proptest::bool::ANY),
                0..40,
            )
        ) {
            let polys = polygons();
            let spans: Vec<LineSpan> = raw
                .iter()
                .enumerate()
                .map(|(k, &(x, len, z, dz, fine))| {
                    let q = if fine { 0.37 } else { 0.5 };
                    let x0 = f64::from(x) * q;
                    let (z, dz) = (f64::from(z) * 0.25, f64::from(dz) * 0.125);
                    span(&polys, x0, x0 + f64::from(len) * q, z, dz, k as u32)
                })
                .collect();
            let mut plain = Vec::new();
            visible_segments(&spans, &polys, &mut Default::default(), &mut plain);
            let fast = swept(&spans, &polys);
            let near_an_end = |x: f64, segs: &[Segment]| {
                segs.iter().any(|s| (s.x0 - x).abs() < 1e-9 || (s.x1 - x).abs() < 1e-9)
            };
            let shown = |x: f64, segs: &[Segment]| {
                segs.iter().find(|s| s.x0 < x && x < s.x1).map(|s| s.poly)
            };
            for k in 0..2000 {
                let x = k as f64 * 0.0173;
                if !near_an_end(x, &fast) && !near_an_end(x, &plain) {
                    prop_assert_eq!(shown(x, &fast), shown(x, &plain), "at {}", x);
                }
            }
            // Neither splits a polygon's piece where the other does not, but within rounding.
            let pieces = |segs: &[Segment]| segs.iter().filter(|s| s.x1 - s.x0 > 1e-9).count();
            prop_assert_eq!(pieces(&fast), pieces(&plain), "{:?} against {:?}", fast, plain);
        }

        /// Whole renders with the sweep and with the plain twin agree to rounding: random
        /// triangles on tilted depth planes that pierce each other, some coplanar.
        #[test]
        fn renders_agree_with_the_plain_twin(
            raw in proptest::collection::vec(
                (0.0f64..30.0, 0.0f64..22.0, 1.0f64..12.0, 0.0f64..6.3, 0u8..4, -1.0f64..1.0),
                1..16,
            ),
            n in 1u32..6,
        ) {
            let mut s = ScreenScene::new(28, 20, Vec3::splat(0.2));
            for &(x, y, size, turn, kind, tilt) in &raw {
                let c = DVec2::new(x, y);
                let pts: Vec<DVec2> = (0..3)
                    .map(|k| c + DVec2::from_angle(turn + 2.0 * k as f64 + 0.3 * tilt) * size)
                    .collect();
                let colour = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE][kind as usize];
                if let Some(id) = s.push_flat(&pts, 0.5, colour)
                    && kind != 0
                {
                    // Tilted planes through depth ½ at the centre: they cross one another.
                    let (a, b) = (0.01 * tilt, 0.013 * f64::from(kind) * tilt);
                    s.polygons[id as usize].depth = crate::geometry::Plane {
                        a,
                        b,
                        c: 0.5 - a * c.x - b * c.y,
                    };
                }
            }
            let options = ScanlineOptions { subscanlines: n };
            for filter in [Filter::Box, Filter::Mitchell] {
                let fast = options.render_with::<ActiveList>(&s, filter, BAND_ROWS);
                let plain = options.render_with::<PlainLines>(&s, filter, BAND_ROWS);
                for (k, (a, b)) in fast.image.pixels.iter().zip(&plain.image.pixels).enumerate() {
                    prop_assert!(
                        (*a - *b).abs().max_element() <= 1e-9,
                        "{filter} pixel {k}: {a} against {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_sweep_splits_where_depths_cross() {
        // Span 0 rises, span 1 falls: they cross at x = 5.
        let polys = polygons();
        let spans = [
            span(&polys, 0.0, 10.0, 0.0, 0.1, 0),
            span(&polys, 2.0, 8.0, 1.0, -0.1, 1),
        ];
        let piece = |x0, x1, poly| Segment { x0, x1, poly };
        assert_eq!(
            swept(&spans, &polys),
            vec![piece(0.0, 5.0, 0), piece(5.0, 8.0, 1), piece(8.0, 10.0, 0)]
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
