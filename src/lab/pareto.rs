//! Pareto fronts of (cost, error) points, both to be minimised (DESIGN §9: "speed-vs-accuracy
//! and memory-vs-accuracy charts (Pareto fronts)"): the methods no other method beats on both
//! counts at once are the ones worth choosing between.

/// Indices of the non-dominated points of `points`, where `(x, y)` dominates `(x', y')` when
/// `x ≤ x'` and `y ≤ y'` with at least one strict. Returned in increasing `x` (so decreasing
/// `y`). Of several identical points only the first is kept; points with a NaN coordinate
/// are never on the front.
///
/// ```
/// use prefilter::lab::pareto::pareto_front;
/// let pts = [(1.0, 5.0), (2.0, 2.0), (3.0, 3.0), (4.0, 1.0)];
/// assert_eq!(pareto_front(&pts), vec![0, 1, 3]);
/// ```
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| !points[i].0.is_nan() && !points[i].1.is_nan())
        .collect();
    order.sort_by(|&a, &b| {
        let (pa, pb) = (points[a], points[b]);
        pa.0.total_cmp(&pb.0)
            .then(pa.1.total_cmp(&pb.1))
            .then(a.cmp(&b))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        // Sorted by x then y: a point is dominated exactly when some earlier point (x no
        // larger) already has y no larger.
        if points[i].1 < best || (front.is_empty() && points[i].1 == f64::INFINITY) {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition, checked pair by pair.
    fn naive(points: &[(f64, f64)]) -> Vec<usize> {
        let dominates =
            |q: (f64, f64), p: (f64, f64)| q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1);
        let mut out: Vec<usize> = (0..points.len())
            .filter(|&i| {
                let p = points[i];
                !p.0.is_nan()
                    && !p.1.is_nan()
                    && !points.iter().any(|&q| dominates(q, p))
                    && !points[..i].contains(&p)
            })
            .collect();
        out.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
        out
    }

    #[test]
    fn hand_made_points() {
        // (time, error): 0 fast and bad, 1 slower and better, 2 dominated by 1, 3 the most
        // accurate, 4 ties 1 on time but worse, 5 duplicates 1, 6 NaN, 7 ties 3's error but
        // slower.
        let pts = [
            (1.0, 0.5),
            (2.0, 0.1),
            (3.0, 0.2),
            (10.0, 0.01),
            (2.0, 0.3),
            (2.0, 0.1),
            (f64::NAN, 0.0),
            (11.0, 0.01),
        ];
        assert_eq!(pareto_front(&pts), vec![0, 1, 3]);
        assert_eq!(pareto_front(&pts), naive(&pts));
        assert!(pareto_front(&[]).is_empty());
        assert_eq!(pareto_front(&[(5.0, 5.0)]), vec![0]);
        // Same cost, different error: only the better one.
        assert_eq!(pareto_front(&[(1.0, 2.0), (1.0, 1.0)]), vec![1]);
        // A staircase is all front; its reverse-ordered copy too.
        let stairs: Vec<(f64, f64)> = (0..6).map(|i| (i as f64, 6.0 - i as f64)).collect();
        assert_eq!(pareto_front(&stairs), vec![0, 1, 2, 3, 4, 5]);
        let rev: Vec<(f64, f64)> = stairs.iter().rev().copied().collect();
        assert_eq!(pareto_front(&rev), vec![5, 4, 3, 2, 1, 0]);
    }

    #[test]
    fn matches_the_definition_on_a_grid_of_points() {
        // Deterministic pseudo-random points on a coarse lattice (many ties).
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) % 7) as f64
        };
        for _ in 0..200 {
            let pts: Vec<(f64, f64)> = (0..12).map(|_| (next(), next())).collect();
            assert_eq!(pareto_front(&pts), naive(&pts), "{pts:?}");
        }
    }
}
