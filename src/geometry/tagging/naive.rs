//! The naive twin of the tag phase: polygon by polygon, then every pair of polygons sharing a
//! tile, marking pixel by pixel. The fast path ([`Tags::build`]) is held equal to it.

use std::collections::HashMap;

use bitvec::vec::BitVec;
use glam::DVec2;

use super::intersections::crossing;
use super::marking::mark_segment;
use super::shapes::{TILE, min_width};
use super::{TagOptions, Tags, gradient_jump};
use crate::geometry::adjacency::{Adjacency, edge_offsets};
use crate::geometry::{ScreenPolygon, ScreenScene};

impl Tags {
    /// The naive twin of [`Tags::build`], equal to it: polygon by polygon, then every pair of
    /// polygons sharing a tile, marking pixel by pixel. For tests.
    pub fn build_naive(
        scene: &ScreenScene,
        adjacency: &Adjacency,
        radius: f64,
        options: &TagOptions,
    ) -> Tags {
        let offsets = edge_offsets(scene);
        let mut edge_tags = BitVec::repeat(false, *offsets.last().unwrap() as usize);
        let mut pixels = BitVec::repeat(false, scene.pixel_count());
        let mut tagged_edges = 0;
        let mut small_polygons = 0;
        let mut points = Vec::new();
        for (p, poly) in scene.polygons.iter().enumerate() {
            points.clear();
            points.extend(poly.points());
            let small = poly.area() < options.small_area || min_width(&points) < options.thin_width;
            small_polygons += usize::from(small);
            let n = points.len();
            for e in 0..n {
                let tagged = small
                    || match adjacency.neighbour(poly.id, e) {
                        None => true,
                        Some(q) => {
                            let other = &scene.polygons[q as usize];
                            other.facing != poly.facing
                                || (options.crease < f64::INFINITY
                                    && gradient_jump(&poly.color, &other.color) > options.crease)
                        }
                    };
                if tagged {
                    edge_tags.set(offsets[p] as usize + e, true);
                    tagged_edges += 1;
                    mark_segment(
                        &mut pixels,
                        scene.width,
                        scene.height,
                        points[e],
                        points[(e + 1) % n],
                        radius,
                    );
                }
            }
        }
        let intersection_lines = if options.intersections {
            mark_intersections_naive(scene, adjacency, &mut pixels, radius)
        } else {
            0
        };
        Tags {
            edge_tags,
            offsets,
            pixels,
            tagged_edges,
            small_polygons,
            intersection_lines,
        }
    }
}

/// Tags the pixels along every line where two overlapping polygons' depth planes cross inside
/// their common region; returns the number of such lines. The naive twin of
/// [`intersection_segments`](super::intersections::intersection_segments): every pair of
/// polygons in each tile, polygons of the same geometry (positions and depth plane, bit for
/// bit) taken once, by the first of them.
///
/// Neighbours (polygons that share an edge in `adjacency`) are not tested: they share the
/// edge's ends in position and depth, so their depth planes meet on its line, and they lie on
/// either side of it. They touch; they do not cross.
fn mark_intersections_naive(
    scene: &ScreenScene,
    adjacency: &Adjacency,
    pixels: &mut BitVec,
    radius: f64,
) -> usize {
    let tiles_x = (scene.width as f64 / TILE).ceil().max(1.0) as usize;
    let tiles_y = (scene.height as f64 / TILE).ceil().max(1.0) as usize;
    let bounds: Vec<(DVec2, DVec2)> = scene.polygons.iter().map(|p| p.bounds()).collect();
    let z_range = |p: &ScreenPolygon| {
        p.vertices
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v.z), hi.max(v.z))
            })
    };
    let ranges: Vec<(f64, f64)> = scene.polygons.iter().map(z_range).collect();
    let tile_of = |v: f64, n: usize| ((v / TILE).floor().max(0.0) as usize).min(n - 1);
    // The first polygon of each geometry (positions and depth plane, bit for bit) only.
    let mut first_of: HashMap<Vec<u64>, usize> = HashMap::new();
    let first: Vec<bool> = scene
        .polygons
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let mut bits: Vec<u64> = p
                .vertices
                .iter()
                .flat_map(|v| [v.pos.x.to_bits(), v.pos.y.to_bits()])
                .collect();
            bits.extend([
                p.depth.a.to_bits(),
                p.depth.b.to_bits(),
                p.depth.c.to_bits(),
            ]);
            *first_of.entry(bits).or_insert(k) == k
        })
        .collect();
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * tiles_y];
    for (k, (lo, hi)) in bounds.iter().enumerate() {
        if hi.x < 0.0
            || hi.y < 0.0
            || lo.x > scene.width as f64
            || lo.y > scene.height as f64
            || !first[k]
        {
            continue;
        }
        for ty in tile_of(lo.y, tiles_y)..=tile_of(hi.y, tiles_y) {
            for tx in tile_of(lo.x, tiles_x)..=tile_of(hi.x, tiles_x) {
                bins[ty * tiles_x + tx].push(k as u32);
            }
        }
    }
    let mut lines = 0;
    let mut a_pts = Vec::new();
    let mut b_pts = Vec::new();
    for (t, bin) in bins.iter().enumerate() {
        let (tx, ty) = (t % tiles_x, t / tiles_x);
        for (n, &i) in bin.iter().enumerate() {
            for &j in &bin[n + 1..] {
                let (i, j) = (i as usize, j as usize);
                let (lo_i, hi_i) = bounds[i];
                let (lo_j, hi_j) = bounds[j];
                let lo = lo_i.max(lo_j);
                let hi = hi_i.min(hi_j);
                // Overlapping boxes and depth ranges; count the pair in the first tile only.
                if lo.x >= hi.x || lo.y >= hi.y {
                    continue;
                }
                if ranges[i].1 < ranges[j].0 || ranges[j].1 < ranges[i].0 {
                    continue;
                }
                if tile_of(lo.x, tiles_x) != tx || tile_of(lo.y, tiles_y) != ty {
                    continue;
                }
                if adjacency.neighbours(i as u32).contains(&(j as u32)) {
                    continue;
                }
                let (pi, pj) = (&scene.polygons[i], &scene.polygons[j]);
                a_pts.clear();
                a_pts.extend(pi.points());
                b_pts.clear();
                b_pts.extend(pj.points());
                if let Some((a, b)) = crossing(pi, pj, &a_pts, &b_pts) {
                    mark_segment(pixels, scene.width, scene.height, a, b, radius);
                    lines += 1;
                }
            }
        }
    }
    lines
}
