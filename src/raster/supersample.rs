//! Supersampling: Crow's "increase the resolution" cure (Fig. 5–6, DESIGN §4, §7). The scene
//! is point-sampled at several sub-sample positions per pixel, each with its own depth test,
//! and the sub-samples are filtered down to pixels.
//!
//! **Patterns** ([`SamplePattern`]): `grid:N` (N × N sub-pixel centres), `rotated-grid` (the
//! 4-sample RGSS: one sample per quadrant, four distinct rows and columns), `jittered:N` (one
//! uniformly random sample in each cell of an N × N grid, from a fixed seed), and Crow's
//! discrete kernels `grid3` (Fig. 5, nine equal points) and `binomial5` (Fig. 6, 25 binomially
//! weighted points 0.4 px apart, reaching 0.8 px out of the pixel). Jittered offsets change from
//! pixel to pixel over a [`JITTER_TILE`]² block of pixels and repeat beyond it: that turns most of
//! the pattern's regular aliasing into noise while keeping every sub-sample on a lattice, so the
//! one edge walk serves all patterns.
//!
//! **Drawing** reuses the conventional tiler ([`edges::walk`]) — no second rasterizer. A grid is
//! walked once, as a lattice N times finer than the pixels; any other pattern is walked once
//! per sub-sample offset (and per pixel of the jitter tile), as a lattice with the pixel
//! spacing shifted by that offset. Visibility is a depth test at each sub-sample in the
//! z-buffer bands of [`super::bands`]: nearest wins, equal depths go to the polygon first in
//! the tie order ([`super::ties`]), so the image does not depend on drawing order.
//!
//! **Down-filter** ([`DownFilter`]): with `Pattern`, each pixel is the weighted sum of its own
//! sub-samples with the pattern's weights (equal weights — a box — for grids, RGSS and jitter;
//! Crow's weights for `grid3` and `binomial5`). With `Kernel`, the render's continuous
//! [`Filter`] is evaluated at every sub-sample position relative to the pixel centre,
//! `w = h(x − cx) h(y − cy)`, over the sub-samples of all pixels within its support, and the
//! sum is normalized by the sum of the weights present (so a uniformly covered region keeps its
//! colour exactly, at the image border too). A kernel wider than a pixel (tent2, gaussian,
//! mitchell) thus reads its neighbours' sub-samples; the box kernel on a grid equals the
//! pattern's box weights.
//!
//! Measured (tests/raster.rs, 12 random triangles in 16 × 16 pixels, box down-filter, 349
//! pixels crossed by an edge): the mean absolute error of pixel coverage against the exact area
//! of triangle ∩ pixel is 0.066, 0.022, 0.0077, 0.0024 at grid:2, 4, 8, 16 (about N^-1.6); the
//! worst pixel 0.235, 0.099, 0.038, 0.013 (about 1/N, the error of an edge along a sample row).
//!
//! **Parallel bands** ([`super::bands`]), as in the point sampler: polygons are binned by bands
//! of [`BAND_ROWS`] pixel rows, the bands are drawn in parallel, each keeping the spans whose
//! sub-samples belong to its pixel rows (the walk itself is the unbanded one), and the
//! down-filter runs in parallel over output rows once every band is drawn. Nothing depends on the band split or the thread count: the image is bit-identical
//! for any of them ([`SupersampleOptions::render_banded`]).
//!
//! Stats: `samples` counts depth tests; `bytes` is the sub-sample colour buffer (12 bytes per
//! sub-sample), the sub-sample keys of one band per drawing thread (8 bytes per sub-sample: a
//! band's keys are needed only while it is drawn, so they live in reused scratch rows), and
//! the output image; phases `draw`, `filter`.

use std::fmt;
use std::str::FromStr;

use glam::DVec3;
use rayon::prelude::*;

use super::bands::{BAND_ROWS, Bands, DepthKey, ZBand, band_scratch_bytes, bin_by_band};
use super::edges::{self, SampleLattice, ShaderInterpolator};
use super::ties::Contender;
use super::{RenderStats, Rendered, Renderer};
use crate::buffer;
use crate::filter::{DiscreteKernel, Filter};
use crate::geometry::ScreenScene;
use crate::imaging::LinearImage;
use crate::rng::SplitMix64;
use crate::texture::surface::Lookup;

/// Largest `N` of `grid:N` and `jittered:N` (N² = 4096 sub-samples per pixel). Larger values
/// are refused by the parser and clamped (with a note in the stats) by the renderer.
pub const MAX_GRID: u32 = 64;

/// Jittered offsets repeat every `JITTER_TILE` pixels in x and in y.
pub const JITTER_TILE: u32 = 4;

/// Seed of the jitter generator: every jittered render uses the same offsets.
pub const JITTER_SEED: u64 = 0x5EED_C0DE_1977_0001;

/// Where the sub-samples of a pixel are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SamplePattern {
    /// `N × N` sub-pixel centres, offsets `(k + ½)/N − ½`.
    Grid(u32),
    /// RGSS: 4 samples at offsets `(±⅛, ±⅜)` rotated so that rows and columns all differ.
    RotatedGrid,
    /// One uniform random sample per cell of an `N × N` grid (stratified), fixed seed.
    Jittered(u32),
    /// Crow Fig. 5 ([`DiscreteKernel::grid3`]).
    Grid3,
    /// Crow Fig. 6 ([`DiscreteKernel::binomial5`]).
    Binomial5,
}

/// RGSS offsets from the pixel centre: one per quadrant, in row order.
const RGSS: [(f64, f64); 4] = [
    (-0.125, -0.375),
    (0.375, -0.125),
    (-0.375, 0.125),
    (0.125, 0.375),
];

impl SamplePattern {
    /// `N`, clamped to `1..=MAX_GRID`, for the patterns that have one.
    fn size(self) -> Option<u32> {
        match self {
            SamplePattern::Grid(n) | SamplePattern::Jittered(n) => Some(n.clamp(1, MAX_GRID)),
            _ => None,
        }
    }

    /// Sub-samples per pixel.
    pub fn samples_per_pixel(self) -> usize {
        match self {
            SamplePattern::Grid(_) | SamplePattern::Jittered(_) => {
                let n = self.size().unwrap_or(1) as usize;
                n * n
            }
            SamplePattern::RotatedGrid => RGSS.len(),
            SamplePattern::Grid3 => 9,
            SamplePattern::Binomial5 => 25,
        }
    }

    /// The period in pixels after which the offsets repeat (1 unless jittered).
    pub fn tile(self) -> u32 {
        match self {
            SamplePattern::Jittered(_) => JITTER_TILE,
            _ => 1,
        }
    }

    /// The pattern's own down-filter weights, one per sub-sample, summing to 1.
    pub fn weights(self) -> Vec<f64> {
        match self {
            SamplePattern::Grid3 => DiscreteKernel::grid3().weights,
            SamplePattern::Binomial5 => DiscreteKernel::binomial5().weights,
            _ => {
                let s = self.samples_per_pixel();
                vec![1.0 / s as f64; s]
            }
        }
    }

    /// Offsets `(dx, dy)` from the centre of pixel `(i, j)` of its sub-samples, in sample
    /// order (row by row for the grid-like patterns).
    pub fn offsets(self, i: u32, j: u32) -> Vec<(f64, f64)> {
        let t = self.tile();
        let class = ((j % t) * t + i % t) as usize;
        let s = self.samples_per_pixel();
        self.all_offsets()[class * s..(class + 1) * s].to_vec()
    }

    /// Offsets of every pixel class of the tile, `class = (j mod T)·T + (i mod T)`.
    fn all_offsets(self) -> Vec<(f64, f64)> {
        match self {
            SamplePattern::Grid(_) => {
                let n = self.size().unwrap_or(1);
                let c = |k: u32| (k as f64 + 0.5) / n as f64 - 0.5;
                (0..n)
                    .flat_map(|a| (0..n).map(move |b| (c(b), c(a))))
                    .collect()
            }
            SamplePattern::RotatedGrid => RGSS.to_vec(),
            SamplePattern::Jittered(_) => {
                let n = self.size().unwrap_or(1);
                let cell = 1.0 / n as f64;
                let mut rng = SplitMix64(JITTER_SEED);
                let mut out = Vec::with_capacity((JITTER_TILE * JITTER_TILE * n * n) as usize);
                for _class in 0..JITTER_TILE * JITTER_TILE {
                    for a in 0..n {
                        for b in 0..n {
                            let ux = rng.next_unit();
                            let uy = rng.next_unit();
                            out.push(((b as f64 + ux) * cell - 0.5, (a as f64 + uy) * cell - 0.5));
                        }
                    }
                }
                out
            }
            SamplePattern::Grid3 => DiscreteKernel::grid3().offsets,
            SamplePattern::Binomial5 => DiscreteKernel::binomial5().offsets,
        }
    }

    /// The lattices the edge walk covers, with the map from lattice samples to sub-samples.
    fn layers(self, width: u32, height: u32) -> Vec<Layer> {
        if let SamplePattern::Grid(_) = self {
            let n = self.size().unwrap_or(1);
            let step = 1.0 / n as f64;
            return vec![Layer {
                lattice: SampleLattice {
                    x0: 0.5 * step,
                    dx: step,
                    nx: width.saturating_mul(n),
                    y0: 0.5 * step,
                    dy: step,
                    ny: height.saturating_mul(n),
                },
                fine: n,
                tile: 1,
                ti: 0,
                tj: 0,
                first_sample: 0,
            }];
        }
        let t = self.tile();
        let s = self.samples_per_pixel();
        let offsets = self.all_offsets();
        let count = |start: u32, len: u32| {
            if start < len {
                (len - start - 1) / t + 1
            } else {
                0
            }
        };
        let mut layers = Vec::with_capacity(offsets.len());
        for tj in 0..t {
            for ti in 0..t {
                let class = (tj * t + ti) as usize;
                for (k, &(ox, oy)) in offsets[class * s..(class + 1) * s].iter().enumerate() {
                    layers.push(Layer {
                        lattice: SampleLattice {
                            x0: ti as f64 + 0.5 + ox,
                            dx: t as f64,
                            nx: count(ti, width),
                            y0: tj as f64 + 0.5 + oy,
                            dy: t as f64,
                            ny: count(tj, height),
                        },
                        fine: 1,
                        tile: t,
                        ti,
                        tj,
                        first_sample: k as u32,
                    });
                }
            }
        }
        layers
    }
}

/// One lattice of the walk. Lattice sample `(m, k)` is sub-sample
/// `first_sample + (k mod fine)·fine + (m mod fine)` of pixel
/// `(ti + tile·⌊m / fine⌋, tj + tile·⌊k / fine⌋)`.
struct Layer {
    lattice: SampleLattice,
    fine: u32,
    tile: u32,
    ti: u32,
    tj: u32,
    first_sample: u32,
}

/// A pattern name that does not parse.
#[derive(Debug, thiserror::Error)]
#[error(
    "bad sample pattern `{0}` (expected grid:N, rotated-grid, jittered:N, grid3 or binomial5, \
     with 1 ≤ N ≤ {MAX_GRID})"
)]
pub struct BadPattern(pub String);

impl FromStr for SamplePattern {
    type Err = BadPattern;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || BadPattern(s.to_string());
        let size = |n: &str| match n.parse::<u32>() {
            Ok(n) if (1..=MAX_GRID).contains(&n) => Ok(n),
            _ => Err(bad()),
        };
        match s.split_once(':') {
            Some(("grid", n)) => Ok(SamplePattern::Grid(size(n)?)),
            Some(("jittered", n)) => Ok(SamplePattern::Jittered(size(n)?)),
            Some(_) => Err(bad()),
            None => match s {
                "rotated-grid" => Ok(SamplePattern::RotatedGrid),
                "grid3" => Ok(SamplePattern::Grid3),
                "binomial5" => Ok(SamplePattern::Binomial5),
                _ => Err(bad()),
            },
        }
    }
}

impl fmt::Display for SamplePattern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SamplePattern::Grid(n) => write!(f, "grid:{n}"),
            SamplePattern::RotatedGrid => f.write_str("rotated-grid"),
            SamplePattern::Jittered(n) => write!(f, "jittered:{n}"),
            SamplePattern::Grid3 => f.write_str("grid3"),
            SamplePattern::Binomial5 => f.write_str("binomial5"),
        }
    }
}

/// How sub-samples are weighted into pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DownFilter {
    /// The pattern's own weights over the pixel's own sub-samples
    /// ([`SamplePattern::weights`]).
    Pattern,
    /// The render's continuous [`Filter`] at the sub-sample offsets, over every pixel's
    /// sub-samples within its support, normalized by the sum of the weights.
    Kernel,
}

/// A down-filter name that is not `pattern` or `kernel`.
#[derive(Debug, thiserror::Error)]
#[error("bad down-filter `{0}` (expected pattern or kernel)")]
pub struct BadDownFilter(pub String);

impl FromStr for DownFilter {
    type Err = BadDownFilter;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "pattern" => Ok(DownFilter::Pattern),
            "kernel" => Ok(DownFilter::Kernel),
            _ => Err(BadDownFilter(s.to_string())),
        }
    }
}

impl fmt::Display for DownFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DownFilter::Pattern => "pattern",
            DownFilter::Kernel => "kernel",
        })
    }
}

/// Options of the supersampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SupersampleOptions {
    /// Sub-sample positions. Default `grid:4`.
    pub pattern: SamplePattern,
    /// Down-filter. Default [`DownFilter::Kernel`] (the render's filter, so the method is
    /// compared with the others under the same kernel).
    pub weights: DownFilter,
}

impl SupersampleOptions {
    /// `grid:4` with the kernel down-filter.
    pub const DEFAULT: Self = Self::new(SamplePattern::Grid(4), DownFilter::Kernel);

    /// Options from a pattern and a down-filter.
    pub const fn new(pattern: SamplePattern, weights: DownFilter) -> Self {
        Self { pattern, weights }
    }

    /// The label with the filter the render actually uses, e.g. `supersample grid:4 mitchell`
    /// (kernel down-filter) or `supersample binomial5 binomial` (pattern weights, whatever the
    /// filter). This is the method name in [`RenderStats`].
    pub fn label_for(&self, filter: Filter) -> String {
        match self.weights {
            DownFilter::Kernel => format!("supersample {} {}", self.pattern, filter.name()),
            DownFilter::Pattern => self.label(),
        }
    }

    /// Per pixel class of the tile: `(di, dj, sub-sample, weight)` entries, the sub-sample of
    /// pixel `(i + di, j + dj)` weighted into pixel `(i, j)`.
    fn filter_taps(&self, filter: Filter) -> Vec<Vec<(i32, i32, u32, f64)>> {
        let p = self.pattern;
        let t = p.tile();
        let s = p.samples_per_pixel();
        let offsets = p.all_offsets();
        let class_offsets = |ci: u32, cj: u32| {
            let c = (cj * t + ci) as usize;
            &offsets[c * s..(c + 1) * s]
        };
        let own_weights = p.weights();
        let reach = offsets
            .iter()
            .fold(0.0f64, |r, &(x, y)| r.max(x.abs()).max(y.abs()));
        let radius = (filter.radius() + reach).ceil() as i32;
        let mut taps = Vec::with_capacity((t * t) as usize);
        for tj in 0..t {
            for ti in 0..t {
                let mut list = Vec::new();
                match self.weights {
                    DownFilter::Pattern => {
                        list.extend(
                            own_weights
                                .iter()
                                .enumerate()
                                .map(|(k, &w)| (0, 0, k as u32, w)),
                        );
                    }
                    DownFilter::Kernel => {
                        for dj in -radius..=radius {
                            for di in -radius..=radius {
                                let ci = (ti as i32 + di).rem_euclid(t as i32) as u32;
                                let cj = (tj as i32 + dj).rem_euclid(t as i32) as u32;
                                for (k, &(ox, oy)) in class_offsets(ci, cj).iter().enumerate() {
                                    let w =
                                        filter.eval(di as f64 + ox) * filter.eval(dj as f64 + oy);
                                    if w != 0.0 {
                                        list.push((di, dj, k as u32, w));
                                    }
                                }
                            }
                        }
                    }
                }
                taps.push(list);
            }
        }
        taps
    }
}

impl Default for SupersampleOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Renderer for SupersampleOptions {
    /// `supersample <pattern> <weights>`: the pattern's own weights are named (`box` for equal
    /// weights, `binomial` for binomial5); the kernel down-filter says `kernel` because the
    /// filter arrives with the render (see [`SupersampleOptions::label_for`]).
    fn label(&self) -> String {
        let weights = match (self.weights, self.pattern) {
            (DownFilter::Kernel, _) => "kernel",
            (DownFilter::Pattern, SamplePattern::Binomial5) => "binomial",
            (DownFilter::Pattern, _) => "box",
        };
        format!("supersample {} {weights}", self.pattern)
    }

    fn render(&self, scene: &ScreenScene, filter: Filter) -> Rendered {
        self.render_banded(scene, filter, BAND_ROWS)
    }
}

impl SupersampleOptions {
    /// [`Renderer::render`] with bands of `band_rows` pixel rows (at least 1); the image and
    /// the stats other than times and bytes (one band of scratch keys per thread) do not
    /// depend on `band_rows` or on the thread count.
    pub(crate) fn render_banded(
        &self,
        scene: &ScreenScene,
        filter: Filter,
        band_rows: u32,
    ) -> Rendered {
        let mut stats = RenderStats::named(self.label_for(filter));
        if let SamplePattern::Grid(n) | SamplePattern::Jittered(n) = self.pattern
            && !(1..=MAX_GRID).contains(&n)
        {
            stats.notes.push(format!(
                "pattern size {n} clamped to {}",
                n.clamp(1, MAX_GRID)
            ));
        }
        let (width, height) = (scene.width, scene.height);
        let spp = self.pattern.samples_per_pixel();
        let lookup = Lookup::for_samples(spp);
        let sub_count = scene.pixel_count() * spp;
        let mut colors = buffer::filled(scene.background, sub_count);
        let layers = self.pattern.layers(width, height);
        let bands = Bands::new(height, band_rows, width as usize * spp);
        let samples = stats.time("draw", || {
            // Sub-samples lie within `reach` of their pixel centre: bin with that margin.
            let reach = self
                .pattern
                .all_offsets()
                .iter()
                .fold(0.0f64, |r, &(x, y)| r.max(x.abs()).max(y.abs()));
            let bins = bin_by_band(scene, bands.band_rows(), reach + 1.0);
            bands.draw(
                colors.par_chunks_mut(bands.chunk()),
                &bins,
                Vec::new,
                |scratch, rows, polygons, colors| {
                    let mut zbuffer = ZBand::new(&scene.polygons, scratch, colors.len());
                    let first = rows.start as usize * width as usize;
                    let mut samples = 0u64;
                    for &k in polygons {
                        let poly = &scene.polygons[k as usize];
                        let mut contender = Contender::new(k, poly);
                        for layer in &layers {
                            let shader = ShaderInterpolator::new(poly, &layer.lattice);
                            let f = layer.fine;
                            edges::walk(poly, &layer.lattice, |span| {
                                let j = layer.tj + layer.tile * (span.row / f);
                                if !rows.contains(&j) {
                                    return;
                                }
                                samples += u64::from(span.len());
                                let row_sample = layer.first_sample + (span.row % f) * f;
                                let row_base = j as usize * width as usize - first;
                                shader.shade(span, |m, z, color| {
                                    let i = (layer.ti + layer.tile * (m / f)) as usize;
                                    let s = (row_sample + m % f) as usize;
                                    let idx = (row_base + i) * spp + s;
                                    if zbuffer.test(idx, z, &mut contender) {
                                        let x = layer.lattice.x(m);
                                        colors[idx] = poly.textured(color, x, span.y, lookup);
                                    }
                                });
                            });
                        }
                    }
                    samples
                },
            )
        });
        stats.samples = samples;

        let mut image = LinearImage::filled(width, height, scene.background);
        stats.time("filter", || {
            let taps = self.filter_taps(filter);
            let t = self.pattern.tile();
            let (w, h) = (width as i64, height as i64);
            image
                .pixels
                .par_chunks_mut((width as usize).max(1))
                .enumerate()
                .for_each(|(j, row)| {
                    let j = j as u32;
                    for (i, px) in (0..width).zip(row.iter_mut()) {
                        let class = ((j % t) * t + i % t) as usize;
                        let mut acc = DVec3::ZERO;
                        let mut weight = 0.0;
                        for &(di, dj, s, wt) in &taps[class] {
                            let (ni, nj) = (i as i64 + di as i64, j as i64 + dj as i64);
                            if (0..w).contains(&ni) && (0..h).contains(&nj) {
                                let idx = (nj as usize * width as usize + ni as usize) * spp;
                                acc += wt * colors[idx + s as usize].as_dvec3();
                                weight += wt;
                            }
                        }
                        // The weights of a pixel's own sub-samples are positive for every
                        // pattern and filter here; the guard keeps a degenerate kernel from
                        // dividing by 0.
                        if weight > 0.0 {
                            *px = (acc / weight).as_vec3();
                        }
                    }
                });
        });
        stats.set_bytes(
            colors.len() * std::mem::size_of::<crate::scene::Rgb>()
                + band_scratch_bytes::<DepthKey>(sub_count, bands.chunk())
                + image.bytes(),
            scene.pixel_count(),
        );
        Rendered { image, stats }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_parse_and_print() {
        for s in [
            "grid:4",
            "rotated-grid",
            "jittered:3",
            "grid3",
            "binomial5",
            "grid:64",
        ] {
            assert_eq!(s.parse::<SamplePattern>().unwrap().to_string(), s);
        }
        for s in [
            "grid",
            "grid:0",
            "grid:65",
            "jittered:x",
            "rgss",
            "grid3:3",
            "",
        ] {
            assert!(s.parse::<SamplePattern>().is_err(), "{s}");
        }
        assert_eq!("kernel".parse::<DownFilter>().unwrap(), DownFilter::Kernel);
        assert!("box".parse::<DownFilter>().is_err());
    }

    #[test]
    fn labels_name_pattern_and_filter() {
        let o = SupersampleOptions::new(SamplePattern::Grid(4), DownFilter::Kernel);
        assert_eq!(o.label(), "supersample grid:4 kernel");
        assert_eq!(o.label_for(Filter::Mitchell), "supersample grid:4 mitchell");
        let b = SupersampleOptions::new(SamplePattern::Binomial5, DownFilter::Pattern);
        assert_eq!(b.label_for(Filter::Tent2), "supersample binomial5 binomial");
        let r = SupersampleOptions::new(SamplePattern::RotatedGrid, DownFilter::Pattern);
        assert_eq!(r.label(), "supersample rotated-grid box");
    }

    #[test]
    fn weights_sum_to_one_and_offsets_match_counts() {
        use SamplePattern::*;
        for p in [Grid(1), Grid(5), RotatedGrid, Jittered(3), Grid3, Binomial5] {
            let w = p.weights();
            assert_eq!(w.len(), p.samples_per_pixel());
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{p}");
            assert_eq!(p.offsets(7, 2).len(), p.samples_per_pixel());
        }
    }

    #[test]
    fn rotated_grid_has_one_sample_per_quadrant_and_distinct_rows_and_columns() {
        let o = SamplePattern::RotatedGrid.offsets(0, 0);
        let mut quadrants: Vec<_> = o.iter().map(|&(x, y)| (x > 0.0, y > 0.0)).collect();
        quadrants.sort();
        quadrants.dedup();
        assert_eq!(quadrants.len(), 4);
        for a in 0..4 {
            for b in a + 1..4 {
                assert_ne!(o[a].0, o[b].0);
                assert_ne!(o[a].1, o[b].1);
            }
        }
    }

    #[test]
    fn grid_layer_maps_fine_lattice_to_pixel_sub_samples() {
        // Sub-sample s of pixel (i, j) of grid:N sits at the offset the pattern reports.
        let p = SamplePattern::Grid(3);
        let layers = p.layers(5, 4);
        assert_eq!(layers.len(), 1);
        let l = &layers[0];
        let (m, k) = (7u32, 10u32); // pixel (2, 3), sub-sample row 1, column 1
        let (i, j) = (l.ti + m / l.fine, l.tj + k / l.fine);
        let s = (l.first_sample + (k % l.fine) * l.fine + m % l.fine) as usize;
        let (ox, oy) = p.offsets(i, j)[s];
        assert!((l.lattice.x(m) - (i as f64 + 0.5 + ox)).abs() < 1e-12);
        assert!((l.lattice.y(k) - (j as f64 + 0.5 + oy)).abs() < 1e-12);
    }
}
