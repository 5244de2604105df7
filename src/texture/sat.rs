//! Crow's summed-area table (Crow 1984): `S(i, j) = Σ_{i' < i, j' < j} t(i', j')`, so the
//! sum over any rectangle of texels is four look-ups, and the average of the texture over an
//! axis-aligned box costs the same whatever the box's size.
//!
//! Here the table integrates the texture's **bilinear** reconstruction `b(s, t) =
//! Σ t_ij φ(s − i − ½) φ(t − j − ½)` (φ the hat of half-width one texel) exactly. Along one
//! axis, `∫_{s0}^{s1} b = Σ_i w_i t_i` with `w_i = Φ(s1 − c_i) − Φ(s0 − c_i)` (Φ the hat's
//! integral, `c_i = i + ½`): 1 for the texels well inside the box, between 0 and 1 for the
//! two at each end. Summation by parts turns `Σ_i w_i t_i` into
//! `Σ_i (w_{i−1} − w_i) P(i)` with `P` the prefix sums, whose coefficients vanish inside the
//! box, so only the ends cost anything: at most eight prefix sums per axis, 64 table
//! look-ups of the 2-D table in all (a prefix beyond the image is a combination of at most
//! two prefixes inside it, by the wrap mode). Boxes of at most [`DIRECT_TEXELS`] texels are
//! summed directly instead, which is also the plain twin the table is tested against.
//!
//! Sums are `f64`; an entry is at most `W·H` times a texel, so a box average keeps about
//! `1e-16 · W·H / area` of absolute error, which the direct path avoids for small boxes.

use glam::{DVec2, DVec4, Vec4};

use super::{Texture, Wrap, floor_index};

/// Boxes whose texel windows hold at most this many texels are summed directly.
pub const DIRECT_TEXELS: i64 = 64;

/// Widths (texels) below this are treated as a point along that axis: the box average tends
/// to the bilinear value there, and the division by the width would lose precision.
const POINT_WIDTH: f64 = 1e-9;

/// The summed-area table of one texture: `(W + 1) × (H + 1)` prefix sums, `f64` RGBA.
#[derive(Debug, Clone)]
pub struct SummedArea {
    /// Row length, `W + 1`.
    stride: usize,
    sums: Vec<DVec4>,
}

impl SummedArea {
    /// Builds the table of `texture`.
    pub fn new(texture: &Texture) -> Self {
        let (w, h) = (texture.width() as usize, texture.height() as usize);
        let stride = w + 1;
        let mut sums = vec![DVec4::ZERO; stride * (h + 1)];
        for j in 0..h {
            let mut row = DVec4::ZERO;
            for i in 0..w {
                row += texture.texels()[j * w + i].as_dvec4();
                sums[(j + 1) * stride + i + 1] = sums[j * stride + i + 1] + row;
            }
        }
        Self { stride, sums }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.sums.as_slice())
    }

    /// `Σ_{i' < i, j' < j}` of the texels of the wrapped image, any `i`, `j`.
    fn prefix(&self, texture: &Texture, i: i64, j: i64) -> DVec4 {
        let xs = prefix_terms(texture.wrap()[0], i, i64::from(texture.width()));
        let ys = prefix_terms(texture.wrap()[1], j, i64::from(texture.height()));
        let mut sum = DVec4::ZERO;
        for &(y, cy) in ys.iter().flatten() {
            for &(x, cx) in xs.iter().flatten() {
                sum += self.sums[y * self.stride + x] * (cx * cy);
            }
        }
        sum
    }

    /// The average of `texture`'s bilinear reconstruction over the box `[lo, hi]` (texel
    /// units; a side narrower than about 1e-9 texels is taken as a point).
    pub fn box_average(&self, texture: &Texture, lo: DVec2, hi: DVec2) -> Vec4 {
        let (x, y) = (Axis::new(lo.x, hi.x), Axis::new(lo.y, hi.y));
        if x.span() * y.span() <= DIRECT_TEXELS {
            direct(texture, &x, &y)
        } else {
            self.table(texture, &x, &y)
        }
    }

    /// [`SummedArea::box_average`] by the table alone, whatever the box's size.
    pub fn table_average(&self, texture: &Texture, lo: DVec2, hi: DVec2) -> Vec4 {
        self.table(texture, &Axis::new(lo.x, hi.x), &Axis::new(lo.y, hi.y))
    }

    fn table(&self, texture: &Texture, x: &Axis, y: &Axis) -> Vec4 {
        let (xs, ys) = (x.prefix_coefficients(), y.prefix_coefficients());
        let mut sum = DVec4::ZERO;
        for &(j, cy) in ys.iter().flatten() {
            for &(i, cx) in xs.iter().flatten() {
                sum += self.prefix(texture, i, j) * (cx * cy);
            }
        }
        (sum / (x.norm * y.norm)).as_vec4()
    }
}

/// The average of `texture`'s bilinear reconstruction over `[lo, hi]`, summed texel by
/// texel: the plain twin of [`SummedArea::box_average`] (cost proportional to the box's area).
pub fn box_average_direct(texture: &Texture, lo: DVec2, hi: DVec2) -> Vec4 {
    direct(texture, &Axis::new(lo.x, hi.x), &Axis::new(lo.y, hi.y))
}

fn direct(texture: &Texture, x: &Axis, y: &Axis) -> Vec4 {
    let mut sum = DVec4::ZERO;
    for j in y.first..=y.last {
        let wy = y.weight(j);
        if wy == 0.0 {
            continue;
        }
        let mut row = DVec4::ZERO;
        for i in x.first..=x.last {
            let wx = x.weight(i);
            if wx != 0.0 {
                row += texture.texel(i, j).as_dvec4() * wx;
            }
        }
        sum += row * wy;
    }
    (sum / (x.norm * y.norm)).as_vec4()
}

/// The hat's integral `Φ(x) = ∫_{−∞}^{x} max(0, 1 − |s|) ds`.
#[inline]
fn hat_integral(x: f64) -> f64 {
    if x <= -1.0 {
        0.0
    } else if x <= 0.0 {
        0.5 * (1.0 + x) * (1.0 + x)
    } else if x < 1.0 {
        1.0 - 0.5 * (1.0 - x) * (1.0 - x)
    } else {
        1.0
    }
}

/// One axis of a box: the texel weights of the bilinear reconstruction's integral over
/// `[s0, s1]` (or its value at a point).
struct Axis {
    s0: f64,
    s1: f64,
    /// Treated as a point: the weights are the hat's values at `s0`.
    point: bool,
    /// The integral of the weights: the width, or 1 for a point.
    norm: f64,
    /// Texels with a possibly nonzero weight.
    first: i64,
    last: i64,
}

impl Axis {
    fn new(a: f64, b: f64) -> Self {
        let (s0, s1) = if a <= b { (a, b) } else { (b, a) };
        // A NaN width is not wide: a point.
        let wide = s1 - s0 >= POINT_WIDTH;
        let point = !wide;
        let (s0, s1) = if point {
            let m = 0.5 * (s0 + s1);
            (m, m)
        } else {
            (s0, s1)
        };
        Self {
            s0,
            s1,
            point,
            norm: if point { 1.0 } else { s1 - s0 },
            first: floor_index(s0 - 1.5),
            last: floor_index(s1 + 0.5) + 1,
        }
    }

    /// Texels in `first..=last`.
    fn span(&self) -> i64 {
        self.last.saturating_sub(self.first).saturating_add(1)
    }

    /// The weight of texel `i`.
    #[inline]
    fn weight(&self, i: i64) -> f64 {
        let c = i as f64 + 0.5;
        if self.point {
            (1.0 - (self.s0 - c).abs()).max(0.0)
        } else {
            hat_integral(self.s1 - c) - hat_integral(self.s0 - c)
        }
    }

    /// `(i, w_{i−1} − w_i)` for every `i` where the difference can be nonzero: around the
    /// two ends (for a point, around the point).
    fn prefix_coefficients(&self) -> [Option<(i64, f64)>; 8] {
        let mut out = [None; 8];
        let start = floor_index(self.s0 - 1.5);
        let end = floor_index(self.s1 - 1.5);
        let mut n = 0;
        let mut push = |i: i64| {
            if out[..n]
                .iter()
                .any(|o: &Option<(i64, f64)>| o.is_some_and(|(k, _)| k == i))
            {
                return;
            }
            let c = self.weight(i - 1) - self.weight(i);
            if c != 0.0 {
                out[n] = Some((i, c));
                n += 1;
            }
        };
        for k in 0..4 {
            push(start + k);
        }
        for k in 0..4 {
            push(end + k);
        }
        out
    }
}

/// A prefix `P(i) = Σ_{i' < i} t(ext(i'))` of an axis of `n` texels extended by `wrap`, as a
/// combination `Σ c·P(k)` of at most two prefixes `k ∈ [0, n]` inside the image.
fn prefix_terms(wrap: Wrap, i: i64, n: i64) -> [Option<(usize, f64)>; 2] {
    let term = |k: i64, c: i64| (c != 0 && k != 0).then_some((k as usize, c as f64));
    match wrap {
        Wrap::Repeat => {
            let (q, r) = (i.div_euclid(n), i.rem_euclid(n));
            [term(n, q), term(r, 1)]
        }
        Wrap::MirroredRepeat => {
            let (q, r) = (i.div_euclid(2 * n), i.rem_euclid(2 * n));
            if r <= n {
                [term(n, 2 * q), term(r, 1)]
            } else {
                // P(n) + (P(n) − P(2n − r)): the mirrored copy read backwards.
                [term(n, 2 * q + 2), term(2 * n - r, -1)]
            }
        }
        Wrap::ClampToEdge => {
            if i < 0 {
                // −(−i) copies of t(0), and t(0) = P(1).
                [term(1, i), None]
            } else if i <= n {
                [term(i, 1), None]
            } else {
                // P(n) + (i − n)·t(n − 1), and t(n − 1) = P(n) − P(n − 1).
                [term(n, 1 + (i - n)), term(n - 1, -(i - n))]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::tests::texture;
    use proptest::prelude::*;

    fn wrap_of(k: u8) -> Wrap {
        [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge][k as usize % 3]
    }

    /// A texture of pseudo-random texels in [0, 1].
    fn noise(w: u32, h: u32, wrap: [Wrap; 2], seed: u64) -> Texture {
        let mut rng = crate::rng::SplitMix64(seed);
        let mut unit = || rng.next_unit() as f32;
        let texels: Vec<Vec4> = (0..w * h)
            .map(|_| Vec4::new(unit(), unit(), unit(), unit()))
            .collect();
        Texture::new(w, h, texels, wrap).unwrap()
    }

    /// The box average by the midpoint rule on a fine grid of the bilinear reconstruction: an
    /// independent quadrature (each texel cell is bilinear, so `cells` points per texel
    /// converge as `1/cells²`).
    fn quadrature(t: &Texture, lo: DVec2, hi: DVec2, n: usize) -> DVec4 {
        let mut sum = DVec4::ZERO;
        for b in 0..n {
            for a in 0..n {
                let s = DVec2::new(
                    lo.x + (hi.x - lo.x) * (a as f64 + 0.5) / n as f64,
                    lo.y + (hi.y - lo.y) * (b as f64 + 0.5) / n as f64,
                );
                sum += super::super::bilinear_at(s, |i, j| t.texel(i, j)).as_dvec4();
            }
        }
        sum / (n * n) as f64
    }

    #[test]
    fn box_average_of_a_linear_ramp_is_its_value_at_the_centre() {
        // Away from the borders the bilinear reconstruction of texels a·i + b·j + c is that
        // affine function, so every box average is the value at the box's centre.
        let t = texture(64, 48, [Wrap::ClampToEdge; 2], |i, j| {
            Vec4::splat(0.01 * i as f32 + 0.02 * j as f32 + 0.1)
        });
        let sat = SummedArea::new(&t);
        for (lo, hi) in [
            (DVec2::new(3.2, 4.9), DVec2::new(40.7, 30.1)),
            (DVec2::new(10.0, 10.0), DVec2::new(10.3, 11.0)),
            (DVec2::new(1.5, 1.5), DVec2::new(62.5, 46.5)),
        ] {
            let c = 0.5 * (lo + hi);
            let want = 0.01 * (c.x - 0.5) + 0.02 * (c.y - 0.5) + 0.1;
            let got = sat.box_average(&t, lo, hi);
            assert!(
                (f64::from(got.x) - want).abs() < 2e-6,
                "{lo} {hi}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn whole_periods_of_a_repeated_texture_average_to_its_mean() {
        let t = noise(7, 5, [Wrap::Repeat; 2], 3);
        let mean = t.texels().iter().map(|v| v.as_dvec4()).sum::<DVec4>() / 35.0;
        let sat = SummedArea::new(&t);
        // 13 × 9 periods, shifted by a fraction: still whole periods.
        let lo = DVec2::new(-40.3, 17.6);
        let hi = lo + DVec2::new(7.0 * 13.0, 5.0 * 9.0);
        let got = sat.box_average(&t, lo, hi).as_dvec4();
        assert!((got - mean).abs().max_element() < 1e-6, "{got} vs {mean}");
    }

    #[test]
    fn box_average_matches_an_independent_quadrature() {
        for (k, wrap) in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge]
            .into_iter()
            .enumerate()
        {
            let t = noise(6, 4, [wrap, wrap], k as u64);
            let sat = SummedArea::new(&t);
            let (lo, hi) = (DVec2::new(-3.3, -1.9), DVec2::new(8.6, 5.4));
            let want = quadrature(&t, lo, hi, 2400);
            let got = sat.box_average(&t, lo, hi).as_dvec4();
            assert!(
                (got - want).abs().max_element() < 2e-6,
                "{wrap:?}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn a_vanishing_box_is_the_bilinear_value() {
        let t = noise(5, 5, [Wrap::Repeat; 2], 9);
        let s = DVec2::new(2.3, 3.7);
        let point = super::super::bilinear_at(s, |i, j| t.texel(i, j));
        let sat = SummedArea::new(&t);
        assert!((sat.box_average(&t, s, s) - point).abs().max_element() < 1e-6);
        assert!((sat.table_average(&t, s, s) - point).abs().max_element() < 1e-6);
        let tiny = sat.box_average(&t, s, s + DVec2::splat(1e-7));
        assert!((tiny - point).abs().max_element() < 1e-5);
    }

    proptest! {
        /// The table (any box size, any wrap) agrees with the texel-by-texel twin.
        #[test]
        fn table_agrees_with_the_direct_sum(
            (w, h) in (1u32..9, 1u32..9),
            (wx, wy) in (0u8..3, 0u8..3),
            seed in 0u64..1000,
            (x0, y0) in (-30.0f64..30.0, -30.0f64..30.0),
            (dx, dy) in (0.0f64..25.0, 0.0f64..25.0),
        ) {
            let t = noise(w, h, [wrap_of(wx), wrap_of(wy)], seed);
            let sat = SummedArea::new(&t);
            let (lo, hi) = (DVec2::new(x0, y0), DVec2::new(x0 + dx, y0 + dy));
            let fast = sat.table_average(&t, lo, hi);
            let plain = box_average_direct(&t, lo, hi);
            prop_assert!((fast - plain).abs().max_element() < 1e-5, "{fast} vs {plain}");
        }
    }
}
