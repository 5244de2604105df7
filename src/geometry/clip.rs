//! Convex polygon clipping in `f64`: half-plane clips (Sutherland–Hodgman), convex ∩ convex,
//! convex − convex as a disjoint union of convex pieces, and areas. Shared by the exact box
//! coverage, the exact reference and the geometric resolve.
//!
//! Polygons are vertex lists in pixel coordinates with positive signed area (screen
//! clockwise, y down). A half-plane is kept where `n · p ≤ d`.

use glam::DVec2;

/// The closed half-plane `{ p : normal · p ≤ offset }`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    pub normal: DVec2,
    pub offset: f64,
}

impl HalfPlane {
    /// Signed distance-like value: `≤ 0` inside.
    #[inline]
    pub fn eval(&self, p: DVec2) -> f64 {
        self.normal.dot(p) - self.offset
    }

    /// The complement (boundary shared).
    pub fn flipped(&self) -> HalfPlane {
        HalfPlane {
            normal: -self.normal,
            offset: -self.offset,
        }
    }

    /// The inner side of the directed edge `a → b` of a positive-area polygon.
    pub fn inside_of_edge(a: DVec2, b: DVec2) -> HalfPlane {
        // With y down and positive shoelace area, the interior lies to the right of a → b in
        // the (x, y) frame, i.e. where cross(b - a, p - a) ≥ 0.
        let d = b - a;
        let normal = DVec2::new(d.y, -d.x);
        HalfPlane {
            normal,
            offset: normal.dot(a),
        }
    }
}

/// Shoelace signed area (positive for screen-clockwise polygons, y down). Inlined, so that
/// it unrolls for a fixed number of points.
#[inline]
pub fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    if n < 3 {
        return 0.0;
    }
    let mut acc = 0.0;
    for i in 0..n {
        let p = points[i];
        let q = points[(i + 1) % n];
        acc += p.x * q.y - q.x * p.y;
    }
    0.5 * acc
}

/// True when the polygon is convex (collinear vertices allowed) in either winding.
pub fn is_convex(points: &[DVec2]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        let c = points[(i + 2) % n];
        let cross = (b - a).perp_dot(c - b);
        if cross != 0.0 {
            if sign != 0.0 && cross.signum() != sign {
                return false;
            }
            sign = cross.signum();
        }
    }
    // A convex polygon turns once: the total signed turning must not exceed one revolution,
    // which for locally convex polygons is equivalent to the edge directions' winding being 1.
    let mut turning = 0.0;
    for i in 0..n {
        let d0 = points[(i + 1) % n] - points[i];
        let d1 = points[(i + 2) % n] - points[(i + 1) % n];
        turning += d0.perp_dot(d1).atan2(d0.dot(d1));
    }
    (turning.abs() - std::f64::consts::TAU).abs() < 1e-6
}

/// True when an edge of one convex polygon has the whole other polygon on its outer side, to
/// within `tolerance` pixels (the separating-axis test for convex polygons): their overlap is
/// then at most a sliver of that width. Touching polygons (a shared edge) are separated.
/// Allocation-free, so it screens pairs before [`intersect`]; inlined, so that it unrolls for
/// fixed numbers of points.
#[inline]
pub fn separated(a: &[DVec2], b: &[DVec2], tolerance: f64) -> bool {
    let one_way = |p: &[DVec2], q: &[DVec2]| {
        (0..p.len()).any(|i| {
            let h = HalfPlane::inside_of_edge(p[i], p[(i + 1) % p.len()]);
            let tol = tolerance * h.normal.length();
            // A repeated vertex (which clipping can leave) is no edge and separates nothing.
            h.normal != DVec2::ZERO && q.iter().all(|&v| h.eval(v) >= -tol)
        })
    };
    one_way(a, b) || one_way(b, a)
}

/// Clips a convex polygon to a half-plane; the result may be empty.
pub fn clip_to_half_plane(poly: &[DVec2], h: HalfPlane) -> Vec<DVec2> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    clip_into(poly, h, &mut out);
    out
}

/// [`clip_to_half_plane`] writing into `out` (cleared first).
pub fn clip_into(poly: &[DVec2], h: HalfPlane, out: &mut Vec<DVec2>) {
    out.clear();
    let n = poly.len();
    if n == 0 {
        return;
    }
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let dp = h.eval(p);
        let dq = h.eval(q);
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            let t = dp / (dp - dq);
            out.push(p + (q - p) * t);
        }
    }
    if out.len() < 3 {
        out.clear();
    }
}

/// The edges of a convex positive-area polygon as inner half-planes.
pub fn half_planes(poly: &[DVec2]) -> Vec<HalfPlane> {
    let n = poly.len();
    (0..n)
        .map(|i| HalfPlane::inside_of_edge(poly[i], poly[(i + 1) % n]))
        .collect()
}

/// `a ∩ b` for convex polygons.
pub fn intersect(a: &[DVec2], b: &[DVec2]) -> Vec<DVec2> {
    let mut cur = a.to_vec();
    let mut next = Vec::new();
    for h in half_planes(b) {
        clip_into(&cur, h, &mut next);
        std::mem::swap(&mut cur, &mut next);
        if cur.is_empty() {
            break;
        }
    }
    cur
}

/// `a − b` for convex polygons as disjoint convex pieces (at most one per edge of `b`):
/// piece `k` is `a` inside edges `0..k` of `b` and outside edge `k`. Repeated vertices of `b`
/// (which clipping can leave) are no edges and are skipped.
pub fn subtract(a: &[DVec2], b: &[DVec2]) -> Vec<Vec<DVec2>> {
    let mut pieces = Vec::new();
    let mut rest = a.to_vec();
    let mut tmp = Vec::new();
    for h in half_planes(b)
        .into_iter()
        .filter(|h| h.normal != DVec2::ZERO)
    {
        if rest.is_empty() {
            break;
        }
        clip_into(&rest, h.flipped(), &mut tmp);
        if !tmp.is_empty() && signed_area(&tmp) > 0.0 {
            pieces.push(tmp.clone());
        }
        clip_into(&rest, h, &mut tmp);
        std::mem::swap(&mut rest, &mut tmp);
    }
    pieces
}

/// The axis-aligned rectangle `[x0, x1] × [y0, y1]` as a positive-area polygon.
pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<DVec2> {
    vec![
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_minus_inner_square_keeps_the_ring_area() {
        let a = rect(0.0, 0.0, 4.0, 4.0);
        let b = rect(1.0, 1.0, 2.0, 3.0);
        let pieces = subtract(&a, &b);
        let area: f64 = pieces.iter().map(|p| signed_area(p)).sum();
        assert!((area - (16.0 - 2.0)).abs() < 1e-12);
        assert!(pieces.iter().all(|p| is_convex(p)));
    }

    #[test]
    fn a_repeated_vertex_in_the_subtrahend_adds_no_piece() {
        let a = rect(0.0, 0.0, 1.0, 1.0);
        let b = [
            DVec2::new(1.0, 1.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
        ];
        let area: f64 = subtract(&a, &b).iter().map(|p| signed_area(p)).sum();
        assert!((area - 0.75).abs() < 1e-12, "{area}");
    }

    #[test]
    fn intersection_of_overlapping_squares() {
        let a = rect(0.0, 0.0, 2.0, 2.0);
        let b = rect(1.0, 1.5, 3.0, 3.0);
        assert!((signed_area(&intersect(&a, &b)) - 0.5).abs() < 1e-12);
        assert!(intersect(&a, &rect(5.0, 5.0, 6.0, 6.0)).is_empty());
    }

    #[test]
    fn convexity() {
        assert!(is_convex(&rect(0.0, 0.0, 1.0, 1.0)));
        let arrow = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(0.0, 2.0),
            DVec2::new(1.0, 1.0),
        ];
        assert!(!is_convex(&arrow));
    }
}
