//! Quadrature for the exact path: Gauss–Legendre on `[0, 1]` and the collapsed (Duffy)
//! product rule on a triangle built from it.
//!
//! `crate::coverage::exact` has its own Gauss–Legendre rule, on purpose: the reference is the
//! independent oracle the coverage tilers are measured against, so it shares no code with
//! them (a fault in shared quadrature would cancel out of every comparison).

/// Gauss–Legendre nodes and weights on `[0, 1]` (weights sum to 1), by Newton's method on
/// the Legendre recurrence; exact for polynomials of degree `2n − 1`.
pub(super) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = p1;
                dp = n as f64 * (x * pn - p0) / (x * x - 1.0);
                let dx = pn / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (x + 1.0), 0.5 * w)
        })
        .collect()
}

/// A collapsed (Duffy) product rule on a triangle: `p = (1 − u) A + u (1 − v) B + u v C`,
/// Jacobian `2·area·u`; with `n` Gauss–Legendre points per direction it is exact for
/// polynomials of total degree `2n − 2` in `(x, y)`.
pub(super) struct TriangleRule {
    pub(super) order: usize,
    pub(super) points: Vec<RulePoint>,
    /// The 1-D Gauss–Legendre rule on `[0, 1]` it is made of (for rectangular cells).
    pub(super) line: Vec<(f64, f64)>,
}

/// Barycentric coordinates and weight (the weights sum to ½, the reference triangle's area).
pub(super) struct RulePoint {
    pub(super) l: [f64; 3],
    pub(super) w: f64,
}

impl TriangleRule {
    pub(super) fn new(order: usize) -> Self {
        let gl = gauss_legendre(order);
        let mut points = Vec::with_capacity(order * order);
        for &(u, wu) in &gl {
            for &(v, wv) in &gl {
                points.push(RulePoint {
                    l: [1.0 - u, u * (1.0 - v), u * v],
                    w: wu * wv * u,
                });
            }
        }
        Self {
            order,
            points,
            line: gl,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    pub(super) fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..=12 {
            let rule = gauss_legendre(n);
            for k in 0..2 * n {
                let got: f64 = rule.iter().map(|&(x, w)| w * x.powi(k as i32)).sum();
                let want = 1.0 / (k + 1) as f64;
                assert!((got - want).abs() < 1e-14, "n {n} k {k}: {got} vs {want}");
            }
        }
    }

    #[test]
    pub(super) fn triangle_rule_integrates_monomials_exactly() {
        // ∫∫ over the unit right triangle of x^i y^j = i! j! / (i + j + 2)!.
        let fact = |n: u32| (1..=n).map(f64::from).product::<f64>();
        for order in 2..=6 {
            let rule = TriangleRule::new(order);
            let max_degree = 2 * order as u32 - 2;
            for i in 0..=max_degree {
                for j in 0..=max_degree - i {
                    let got: f64 = rule
                        .points
                        .iter()
                        .map(|q| {
                            // A = (0,0), B = (1,0), C = (0,1).
                            let (x, y) = (q.l[1], q.l[2]);
                            q.w * x.powi(i as i32) * y.powi(j as i32)
                        })
                        .sum();
                    let want = fact(i) * fact(j) / fact(i + j + 2);
                    assert!((got - want).abs() < 1e-15, "order {order} x^{i} y^{j}");
                }
            }
        }
    }
}
