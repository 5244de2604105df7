//! The exact path's depth order: the polygons that reach a footprint, clipped to it; each
//! overlapping pair ordered by its depth planes over their common part (equal depth: the first
//! in the tie order in front); the order graph sorted topologically (Kahn, the first in the
//! tie order first among the ready ones).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::DVec2;

use super::{DEPTH_EPSILON, NotLayered, Prepared, ReferenceOptions, point_bounds};
use crate::filter::Filter;
use crate::geometry::clip;
use crate::geometry::{PolygonId, ScreenScene};

/// Two clipped polygons are separated when one has an edge with every vertex of the other at
/// most this far (pixels) inside it.
const SEPARATION_TOLERANCE: f64 = 1e-11;

/// [`clip::separated`] at [`SEPARATION_TOLERANCE`].
pub(super) fn separated(a: &[DVec2], b: &[DVec2]) -> bool {
    clip::separated(a, b, SEPARATION_TOLERANCE)
}

/// The front-to-back order of the polygons that reach pixel `(x, y)`'s footprint under
/// `filter`, or why the pixel is not layered. Polygons that fail the [`ScreenScene`]
/// invariants are ignored, as in rendering.
pub fn layer_order(
    scene: &ScreenScene,
    filter: Filter,
    x: u32,
    y: u32,
) -> Result<Vec<PolygonId>, NotLayered> {
    let prepared = Prepared::new(scene, filter, &ReferenceOptions::DEFAULT);
    let center = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
    let all: Vec<u32> = (0..scene.polygons.len() as u32)
        .filter(|&k| prepared.valid[k as usize])
        .collect();
    let clipped = prepared.clip_candidates(&all, center);
    let mut members: Vec<&Clipped> = clipped.iter().collect();
    members.sort_by(|a, b| prepared.tie(a.index, b.index));
    let order = prepared.layer(&members)?;
    Ok(order
        .iter()
        .map(|&k| prepared.scene.polygons[members[k].index].id)
        .collect())
}

/// One polygon clipped to a footprint.
pub(super) struct Clipped {
    /// Index (= id) in the scene.
    pub(super) index: usize,
    pub(super) pts: Vec<DVec2>,
    pub(super) lo: DVec2,
    pub(super) hi: DVec2,
}

impl Prepared<'_> {
    /// The polygons (indices, ascending) that meet the footprint centred at `center`,
    /// clipped to it.
    pub(super) fn clip_candidates(&self, candidates: &[u32], center: DVec2) -> Vec<Clipped> {
        let r = self.radius;
        let footprint = clip::rect(center.x - r, center.y - r, center.x + r, center.y + r);
        let mut out = Vec::new();
        for &k in candidates {
            let (lo, hi) = self.bounds[k as usize];
            if lo.x >= center.x + r
                || hi.x <= center.x - r
                || lo.y >= center.y + r
                || hi.y <= center.y - r
            {
                continue;
            }
            let poly = &self.scene.polygons[k as usize];
            let pts = clip::intersect(&poly.point_vec(), &footprint);
            if pts.is_empty() || clip::signed_area(&pts) <= self.area_epsilon {
                continue;
            }
            let (lo, hi) = point_bounds(&pts);
            out.push(Clipped {
                index: k as usize,
                pts,
                lo,
                hi,
            });
        }
        out
    }

    /// The least and greatest depth of a clipped polygon (over its vertices: the plane is
    /// affine).
    pub(super) fn depth_range(&self, c: &Clipped) -> (f64, f64) {
        let depth = &self.scene.polygons[c.index].depth;
        c.pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let z = depth.at(p.x, p.y);
                (lo.min(z), hi.max(z))
            })
    }

    /// Orders the clipped polygons (in the tie order, [`Prepared::tie`]) front to back, as
    /// indices into `clipped`, or says why they cannot be: every pair whose clipped parts
    /// overlap is ordered by its depth planes over the overlap (equal depth: the first in
    /// `clipped` in front), and the order graph sorted (the first in `clipped` first among the
    /// ready ones).
    pub(super) fn layer(&self, clipped: &[&Clipped]) -> Result<Vec<usize>, NotLayered> {
        let n = clipped.len();
        let polys = &self.scene.polygons;
        let mut behind: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut indegree = vec![0usize; n];
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (clipped[i], clipped[j]);
                if !boxes_overlap(a.lo, a.hi, b.lo, b.hi) || separated(&a.pts, &b.pts) {
                    continue;
                }
                let common = clip::intersect(&a.pts, &b.pts);
                if common.is_empty() || clip::signed_area(&common) <= self.area_epsilon {
                    continue;
                }
                let (pa, pb) = (&polys[a.index], &polys[b.index]);
                let (lo, hi) = common
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, p| {
                        let d = pa.depth.at(p.x, p.y) - pb.depth.at(p.x, p.y);
                        (acc.0.min(d), acc.1.max(d))
                    });
                // `clipped` is in the tie order, so on a tie `i` (before `j`) is in front.
                let i_in_front = if hi <= DEPTH_EPSILON && lo >= -DEPTH_EPSILON {
                    true
                } else if lo >= -DEPTH_EPSILON {
                    false
                } else if hi <= DEPTH_EPSILON {
                    true
                } else {
                    let (a, b) = (pa.id.min(pb.id), pa.id.max(pb.id));
                    return Err(NotLayered::Interpenetrating { a, b });
                };
                let (front, back) = if i_in_front { (i, j) } else { (j, i) };
                behind[front].push(back);
                indegree[back] += 1;
            }
        }
        let mut ready: BinaryHeap<Reverse<usize>> =
            (0..n).filter(|&k| indegree[k] == 0).map(Reverse).collect();
        let mut order = Vec::with_capacity(n);
        while let Some(Reverse(k)) = ready.pop() {
            order.push(k);
            for &b in &behind[k] {
                indegree[b] -= 1;
                if indegree[b] == 0 {
                    ready.push(Reverse(b));
                }
            }
        }
        if order.len() < n {
            let mut polygons: Vec<_> = (0..n)
                .filter(|&k| indegree[k] > 0)
                .map(|k| polys[clipped[k].index].id)
                .collect();
            polygons.sort_unstable();
            return Err(NotLayered::Cyclic { polygons });
        }
        Ok(order)
    }
}

pub(super) fn boxes_overlap(alo: DVec2, ahi: DVec2, blo: DVec2, bhi: DVec2) -> bool {
    alo.x < bhi.x && blo.x < ahi.x && alo.y < bhi.y && blo.y < ahi.y
}
