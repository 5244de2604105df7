//! Reconstruction filters (DESIGN §4): separable kernels `H(x, y) = h(x) h(y)` of finite
//! support `[-r, r]` in pixel units with `∫h = 1`, their exact partial sums
//! `S(t) = ∫_{-r}^{t} h` (Crow's running sums behind equation (5)), and the discrete point
//! kernels of Crow's Fig. 5 and Fig. 6.
//!
//! Every continuous kernel here is symmetric. The polynomial kernels (box, tents, Mitchell) are
//! stored as piecewise polynomials in `|t|` between knots, so `S` is exact to rounding and the
//! exact coverage evaluator (§5) can split edges at the knots.

mod discrete;
mod table;

pub use discrete::DiscreteKernel;
pub use table::PartialSumTable;

use std::fmt;
use std::str::FromStr;

/// A separable, symmetric reconstruction kernel `h` (pixel units).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Filter {
    /// `h = 1` on `[-½, ½]`: plain area coverage.
    Box,
    /// Triangle with a base of one sample interval (`r = ½`), Crow Fig. 7.
    Tent1,
    /// Triangle with a base of two sample intervals (`r = 1`), Crow Fig. 8.
    Tent2,
    /// Gaussian of standard deviation `σ = ½`, truncated at `r = 1.5` with the boundary value
    /// subtracted (so `h` is continuous and zero at `±r`) and renormalized.
    Gaussian,
    /// Mitchell–Netravali cubic with `B = C = ⅓` (`r = 2`); has negative lobes.
    Mitchell,
}

/// Gaussian standard deviation, pixels.
const GAUSSIAN_SIGMA: f64 = 0.5;
/// Gaussian truncation radius, pixels (3σ).
const GAUSSIAN_RADIUS: f64 = 1.5;
/// Mitchell–Netravali parameters.
const MITCHELL_B: f64 = 1.0 / 3.0;
const MITCHELL_C: f64 = 1.0 / 3.0;

/// One polynomial piece of a symmetric kernel: `h(t) = Σ c[k] |t|^k` for `|t|` in `[lo, hi]`.
#[derive(Clone, Copy, Debug)]
struct Piece {
    lo: f64,
    hi: f64,
    coeffs: [f64; 4],
}

impl Piece {
    fn eval(&self, u: f64) -> f64 {
        let c = &self.coeffs;
        ((c[3] * u + c[2]) * u + c[1]) * u + c[0]
    }
    /// `∫_lo^u` of the piece.
    fn integral_to(&self, u: f64) -> f64 {
        let anti = |x: f64| {
            let c = &self.coeffs;
            (((c[3] / 4.0 * x + c[2] / 3.0) * x + c[1] / 2.0) * x + c[0]) * x
        };
        anti(u) - anti(self.lo)
    }
    /// `∫_lo^u x·h` of the piece.
    fn moment_to(&self, u: f64) -> f64 {
        let anti = |x: f64| {
            let c = &self.coeffs;
            (((c[3] / 5.0 * x + c[2] / 4.0) * x + c[1] / 3.0) * x + c[0] / 2.0) * x * x
        };
        anti(u) - anti(self.lo)
    }
}

const fn piece(lo: f64, hi: f64, coeffs: [f64; 4]) -> Piece {
    Piece { lo, hi, coeffs }
}

const BOX_PIECES: [Piece; 1] = [piece(0.0, 0.5, [1.0, 0.0, 0.0, 0.0])];
// Tent of radius r: h = (1 - u/r)/r.
const TENT1_PIECES: [Piece; 1] = [piece(0.0, 0.5, [2.0, -4.0, 0.0, 0.0])];
const TENT2_PIECES: [Piece; 1] = [piece(0.0, 1.0, [1.0, -1.0, 0.0, 0.0])];
const B: f64 = MITCHELL_B;
const C: f64 = MITCHELL_C;
const MITCHELL_PIECES: [Piece; 2] = [
    piece(
        0.0,
        1.0,
        [
            (6.0 - 2.0 * B) / 6.0,
            0.0,
            (-18.0 + 12.0 * B + 6.0 * C) / 6.0,
            (12.0 - 9.0 * B - 6.0 * C) / 6.0,
        ],
    ),
    piece(
        1.0,
        2.0,
        [
            (8.0 * B + 24.0 * C) / 6.0,
            (-12.0 * B - 48.0 * C) / 6.0,
            (6.0 * B + 30.0 * C) / 6.0,
            (-B - 6.0 * C) / 6.0,
        ],
    ),
];

impl Filter {
    /// Every kernel, in a fixed order (for listings and tests).
    pub const ALL: [Filter; 5] = [
        Filter::Box,
        Filter::Tent1,
        Filter::Tent2,
        Filter::Gaussian,
        Filter::Mitchell,
    ];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Box => "box",
            Filter::Tent1 => "tent1",
            Filter::Tent2 => "tent2",
            Filter::Gaussian => "gaussian",
            Filter::Mitchell => "mitchell",
        }
    }

    /// Support radius `r` in pixels: `h(t) = 0` for `|t| ≥ r`.
    #[inline]
    pub fn radius(self) -> f64 {
        match self {
            Filter::Box | Filter::Tent1 => 0.5,
            Filter::Tent2 => 1.0,
            Filter::Gaussian => GAUSSIAN_RADIUS,
            Filter::Mitchell => 2.0,
        }
    }

    #[inline]
    fn pieces(self) -> Option<&'static [Piece]> {
        match self {
            Filter::Box => Some(&BOX_PIECES),
            Filter::Tent1 => Some(&TENT1_PIECES),
            Filter::Tent2 => Some(&TENT2_PIECES),
            Filter::Mitchell => Some(&MITCHELL_PIECES),
            Filter::Gaussian => None,
        }
    }

    /// True when `h ≥ 0` everywhere (every kernel but Mitchell's): no region weighs less than
    /// zero.
    pub fn is_nonnegative(self) -> bool {
        self != Filter::Mitchell
    }

    /// Highest polynomial degree of `h` on a piece between knots, or `None` when `h` is not
    /// piecewise polynomial (Gaussian).
    pub fn polynomial_degree(self) -> Option<u32> {
        match self {
            Filter::Box => Some(0),
            Filter::Tent1 | Filter::Tent2 => Some(1),
            Filter::Mitchell => Some(3),
            Filter::Gaussian => None,
        }
    }

    /// The knots of `h` in `[-r, r]`, ascending, ends included: `h` is smooth between them.
    /// A Gaussian has only its ends.
    pub fn knots(self) -> Vec<f64> {
        let r = self.radius();
        match self.pieces() {
            None => vec![-r, r],
            Some(pieces) => {
                // Pieces are polynomials in |t|: odd powers kink at 0 unless the piece is constant.
                let mut k: Vec<f64> = pieces.iter().rev().map(|p| -p.hi).collect();
                if self.polynomial_degree() != Some(0) {
                    k.push(0.0);
                }
                k.extend(pieces.iter().map(|p| p.hi));
                k
            }
        }
    }

    /// `h(t)`, zero outside `(-r, r)`.
    #[inline]
    pub fn eval(self, t: f64) -> f64 {
        let u = t.abs();
        if u >= self.radius() {
            return 0.0;
        }
        match (self, self.pieces()) {
            // The box piece's `((0·u + 0)·u + 0)·u + 1` is 1 for any finite `u ≥ 0`, so this
            // is the piecewise evaluation bit for bit (NaN finds no piece: 0).
            (Filter::Box, _) => {
                if u <= BOX_PIECES[0].hi {
                    1.0
                } else {
                    0.0
                }
            }
            (_, Some(pieces)) => pieces.iter().find(|p| u <= p.hi).map_or(0.0, |p| p.eval(u)),
            (_, None) => gaussian::eval(u),
        }
    }

    /// The exact partial sum `S(t) = ∫_{-r}^{t} h`: 0 at `-r`, 1 at `r`, ½ at 0.
    #[inline]
    pub fn partial_sum(self, t: f64) -> f64 {
        let r = self.radius();
        if t <= -r {
            return 0.0;
        }
        if t >= r {
            return 1.0;
        }
        let u = t.abs();
        let half = match self {
            // The box piece's antiderivative `(((0·x + 0)·x + 0)·x + 1)·x` is `x` for any
            // finite `x ≥ 0`, and `0.0 + (x - 0)` is `x`: so `∫_0^u h` by the pieces is
            // `u.min(½)` bit for bit, at `u = 0` and for NaN (`u.min(½) = ½`) too.
            Filter::Box => u.min(BOX_PIECES[0].hi),
            _ => self.integral_from_zero(u),
        };
        if t >= 0.0 { 0.5 + half } else { 0.5 - half }
    }

    /// `∫_0^u h` for `u ≥ 0` (or NaN), piece by piece.
    #[inline]
    fn integral_from_zero(self, u: f64) -> f64 {
        match self.pieces() {
            Some(pieces) => {
                let mut acc = 0.0;
                for p in pieces {
                    if u <= p.lo {
                        break;
                    }
                    acc += p.integral_to(u.min(p.hi));
                }
                acc
            }
            None => gaussian::integral_from_zero(u),
        }
    }

    /// The first moment `M(t) = ∫_{-r}^{t} u·h(u) du`: `M(±r) = 0` for these symmetric
    /// kernels. With `S` it integrates a linear intensity exactly along a span:
    /// `∫ (c₀ + c₁u) h(u) du = c₀ ΔS + c₁ ΔM`.
    pub fn first_moment(self, t: f64) -> f64 {
        let r = self.radius();
        if t <= -r || t >= r {
            return 0.0;
        }
        // ∫_{-r}^{-u} x h = -∫_u^r x h = ∫_0^u x h - ∫_0^r x h, the same for t and -t.
        self.moment_from_zero(t.abs()) - self.moment_from_zero(r)
    }

    /// `∫_0^u x·h` for `u ≥ 0`, piece by piece.
    #[inline]
    fn moment_from_zero(self, u: f64) -> f64 {
        match self.pieces() {
            Some(pieces) => pieces
                .iter()
                .take_while(|p| u > p.lo)
                .map(|p| p.moment_to(u.min(p.hi)))
                .sum::<f64>(),
            None => gaussian::moment_from_zero(u),
        }
    }

    /// The weight of the 1-D interval `[t0, t1]` (relative to the pixel centre):
    /// `S(t1) - S(t0)`.
    pub fn interval_weight(self, t0: f64, t1: f64) -> f64 {
        self.partial_sum(t1) - self.partial_sum(t0)
    }

    /// The weight of the rectangle `[x0, x1] × [y0, y1]` (relative to the pixel centre):
    /// Crow's equation (5) without the intensity.
    pub fn rect_weight(self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        self.interval_weight(x0, x1) * self.interval_weight(y0, y1)
    }
}

/// `S(t)` and `M(t)` of a kernel together, equal bit for bit to [`Filter::partial_sum`] and
/// [`Filter::first_moment`], with what does not depend on `t` — the antiderivatives'
/// coefficients, their values at the pieces' lower ends, `∫_0^r x·h` — taken once: what a
/// scanline splat evaluates at the ends of its segments.
#[derive(Clone, Copy, Debug)]
pub struct LineIntegrals {
    filter: Filter,
    r: f64,
    /// The polynomial pieces (none for the Gaussian).
    pieces: [PieceIntegrals; MAX_PIECES],
    count: usize,
    /// `∫_0^r x·h`.
    moment_r: f64,
}

/// Most pieces of a kernel.
const MAX_PIECES: usize = 2;
const _: () = assert!(
    BOX_PIECES.len() <= MAX_PIECES
        && TENT1_PIECES.len() <= MAX_PIECES
        && TENT2_PIECES.len() <= MAX_PIECES
        && MITCHELL_PIECES.len() <= MAX_PIECES
);

/// A [`Piece`]'s antiderivatives, their coefficients divided out: the same operations as
/// [`Piece::integral_to`] and [`Piece::moment_to`] give the same values.
#[derive(Clone, Copy, Debug, Default)]
struct PieceIntegrals {
    lo: f64,
    hi: f64,
    /// `c₀, c₁/2, c₂/3, c₃/4` and the antiderivative at `lo`.
    s: [f64; 4],
    s_lo: f64,
    /// `c₀/2, c₁/3, c₂/4, c₃/5` and the antiderivative at `lo`.
    m: [f64; 4],
    m_lo: f64,
}

impl PieceIntegrals {
    fn new(p: &Piece) -> Self {
        let c = &p.coeffs;
        let mut out = Self {
            lo: p.lo,
            hi: p.hi,
            s: [c[0], c[1] / 2.0, c[2] / 3.0, c[3] / 4.0],
            m: [c[0] / 2.0, c[1] / 3.0, c[2] / 4.0, c[3] / 5.0],
            ..Self::default()
        };
        out.s_lo = out.s_anti(p.lo);
        out.m_lo = out.m_anti(p.lo);
        out
    }

    #[inline]
    fn s_anti(&self, x: f64) -> f64 {
        let k = &self.s;
        (((k[3] * x + k[2]) * x + k[1]) * x + k[0]) * x
    }

    #[inline]
    fn m_anti(&self, x: f64) -> f64 {
        let k = &self.m;
        (((k[3] * x + k[2]) * x + k[1]) * x + k[0]) * x * x
    }
}

impl LineIntegrals {
    /// The integrals of `filter`.
    pub fn new(filter: Filter) -> Self {
        let r = filter.radius();
        let mut pieces = [PieceIntegrals::default(); MAX_PIECES];
        let all = filter.pieces().unwrap_or(&[]);
        for (p, q) in pieces.iter_mut().zip(all) {
            *p = PieceIntegrals::new(q);
        }
        Self {
            filter,
            r,
            pieces,
            count: all.len(),
            moment_r: filter.moment_from_zero(r),
        }
    }

    /// The kernel's radius `r`.
    pub fn radius(&self) -> f64 {
        self.r
    }

    /// `(S(t), M(t))`.
    #[inline]
    pub fn at(&self, t: f64) -> (f64, f64) {
        if t <= -self.r {
            return (0.0, 0.0);
        }
        if t >= self.r {
            return (1.0, 0.0);
        }
        let u = t.abs();
        let pieces = &self.pieces[..self.count];
        let (half, moment) = match self.filter {
            Filter::Gaussian => (
                gaussian::integral_from_zero(u),
                gaussian::moment_from_zero(u),
            ),
            _ => {
                let half = if self.filter == Filter::Box {
                    u.min(BOX_PIECES[0].hi)
                } else {
                    let mut acc = 0.0;
                    for p in pieces {
                        if u <= p.lo {
                            break;
                        }
                        acc += p.s_anti(u.min(p.hi)) - p.s_lo;
                    }
                    acc
                };
                let moment = pieces
                    .iter()
                    .take_while(|p| u > p.lo)
                    .map(|p| p.m_anti(u.min(p.hi)) - p.m_lo)
                    .sum::<f64>();
                (half, moment)
            }
        };
        (
            if t >= 0.0 { 0.5 + half } else { 0.5 - half },
            moment - self.moment_r,
        )
    }
}

impl fmt::Display for Filter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A filter name that is not one of [`Filter::ALL`].
#[derive(Debug, thiserror::Error)]
#[error("unknown filter `{0}` (expected one of: box, tent1, tent2, gaussian, mitchell)")]
pub struct UnknownFilter(pub String);

impl FromStr for Filter {
    type Err = UnknownFilter;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Filter::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| UnknownFilter(s.to_string()))
    }
}

/// The truncated, shifted Gaussian: `h(u) = (exp(-u²/2σ²) - exp(-r²/2σ²)) / Z`.
mod gaussian {
    use super::{GAUSSIAN_RADIUS as R, GAUSSIAN_SIGMA as SIGMA};

    /// `exp(-r²/2σ²)` and the normalizer `Z`, computed once.
    fn constants() -> (f64, f64) {
        static CONSTANTS: std::sync::OnceLock<(f64, f64)> = std::sync::OnceLock::new();
        *CONSTANTS.get_or_init(|| {
            let edge = (-R * R / (2.0 * SIGMA * SIGMA)).exp();
            (edge, 2.0 * raw_integral_with(R, edge))
        })
    }

    fn edge_value() -> f64 {
        constants().0
    }

    /// `∫_0^u` of the unnormalized kernel.
    fn raw_integral_with(u: f64, edge: f64) -> f64 {
        SIGMA * (std::f64::consts::PI / 2.0).sqrt() * erf(u / (SIGMA * std::f64::consts::SQRT_2))
            - edge * u
    }

    fn raw_integral(u: f64) -> f64 {
        raw_integral_with(u, edge_value())
    }

    /// `∫_{-r}^{r}` of the unnormalized kernel (cached: the `erf` series is slow).
    fn normalizer() -> f64 {
        constants().1
    }

    pub(super) fn eval(u: f64) -> f64 {
        ((-u * u / (2.0 * SIGMA * SIGMA)).exp() - edge_value()) / normalizer()
    }

    pub(super) fn integral_from_zero(u: f64) -> f64 {
        raw_integral(u) / normalizer()
    }

    /// `∫_0^u x·h(x) dx`.
    pub(super) fn moment_from_zero(u: f64) -> f64 {
        let s2 = SIGMA * SIGMA;
        let raw = s2 * (1.0 - (-u * u / (2.0 * s2)).exp()) - edge_value() * u * u / 2.0;
        raw / normalizer()
    }

    /// `erf(x)` by its Maclaurin series; the arguments here stay below 2.2, where 60 terms
    /// reach full `f64` precision.
    pub(super) fn erf(x: f64) -> f64 {
        let x2 = x * x;
        let mut term = x; // (-1)^n x^(2n+1) / n!
        let mut sum = x;
        for n in 1..80 {
            term *= -x2 / n as f64;
            let add = term / (2 * n + 1) as f64;
            sum += add;
            if add.abs() < 1e-18 {
                break;
            }
        }
        sum * 2.0 / std::f64::consts::PI.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_known_values() {
        assert!((gaussian::erf(0.5) - 0.520_499_877_813_046_5).abs() < 1e-14);
        assert!((gaussian::erf(2.0) - 0.995_322_265_018_952_7).abs() < 1e-14);
    }

    #[test]
    fn line_integrals_are_the_partial_sum_and_moment_bit_for_bit() {
        for f in Filter::ALL {
            let line = LineIntegrals::new(f);
            for k in -300..=300 {
                let t = k as f64 * 0.00731;
                let (s, m) = line.at(t);
                assert_eq!(s.to_bits(), f.partial_sum(t).to_bits(), "{f} S({t})");
                assert_eq!(m.to_bits(), f.first_moment(t).to_bits(), "{f} M({t})");
            }
        }
    }

    #[test]
    fn first_moment_matches_numeric_integration() {
        for f in Filter::ALL {
            let r = f.radius();
            let steps = 20_000;
            let dt = 2.0 * r / steps as f64;
            let mut acc = 0.0;
            for k in 0..steps {
                let t0 = -r + k as f64 * dt;
                // Three-point Gauss–Legendre on each step (interior nodes only, so the box's
                // jumps at ±r fall on step ends).
                let g = (0.6f64).sqrt() / 2.0;
                let nodes = [(0.5 - g, 5.0), (0.5, 8.0), (0.5 + g, 5.0)];
                acc += nodes
                    .iter()
                    .map(|&(x, w)| {
                        let t = t0 + x * dt;
                        w / 18.0 * dt * t * f.eval(t)
                    })
                    .sum::<f64>();
                let t = t0 + dt;
                assert!(
                    (f.first_moment(t) - acc).abs() < 1e-9,
                    "{f} at {t}: {} vs {acc}",
                    f.first_moment(t)
                );
            }
        }
    }

    /// The box's `h` and `∫_0^u h` by the pieces, as [`Filter::eval`] and
    /// [`Filter::partial_sum`] computed them before their box shortcuts.
    fn box_by_pieces(u: f64) -> (f64, f64) {
        let h = BOX_PIECES
            .iter()
            .find(|p| u <= p.hi)
            .map_or(0.0, |p| p.eval(u));
        (h, Filter::Box.integral_from_zero(u))
    }

    fn assert_box_shortcuts_exact(t: f64) {
        let u = t.abs();
        let (h, half) = box_by_pieces(u);
        if u < Filter::Box.radius() || u.is_nan() {
            assert_eq!(Filter::Box.eval(t).to_bits(), h.to_bits(), "h({t})");
        }
        let want = if t >= 0.0 { 0.5 + half } else { 0.5 - half };
        if t > -0.5 && t < 0.5 || t.is_nan() {
            assert_eq!(
                Filter::Box.partial_sum(t).to_bits(),
                want.to_bits(),
                "S({t})"
            );
        }
    }

    #[test]
    fn box_shortcuts_equal_the_pieces_at_special_values() {
        let below_half = f64::from_bits(0.5f64.to_bits() - 1);
        for t in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            below_half,
            0.25,
            f64::NAN,
        ] {
            assert_box_shortcuts_exact(t);
            assert_box_shortcuts_exact(-t);
        }
    }

    proptest::proptest! {
        #[test]
        fn box_shortcuts_equal_the_pieces(t in -0.6f64..0.6, k in 0i32..1100) {
            assert_box_shortcuts_exact(t);
            assert_box_shortcuts_exact(t * 2f64.powi(-k));
        }
    }

    #[test]
    fn knots_are_sorted_and_span_the_support() {
        for f in Filter::ALL {
            let k = f.knots();
            assert_eq!(k[0], -f.radius());
            assert_eq!(*k.last().unwrap(), f.radius());
            assert!(k.windows(2).all(|w| w[0] < w[1]), "{f}: {k:?}");
        }
        assert_eq!(Filter::Mitchell.knots(), vec![-2.0, -1.0, 0.0, 1.0, 2.0]);
        assert_eq!(Filter::Box.knots(), vec![-0.5, 0.5]);
    }
}
