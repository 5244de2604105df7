//! The polygon setups of the records method: what each polygon that reaches a tagged pixel
//! brings to every one of its fragments, computed once per polygon for the whole image — its
//! place in the tie order, its depth slopes and their spread over a footprint, its surface,
//! and its vertices in one shared pool (so that `F`, masks and edges are computed from a
//! slice, allocating nothing). A [`Fragment`](super::fragment::Fragment) names its setup; the resolve fills in
//! the rest from here ([`Setups::layer`]).

use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;

use super::fragment::{Fragment, Layer, OrderKey};
use super::options::DepthMode;
use crate::coverage::Coverage;
use crate::coverage::moments::moments;
use crate::filter::Filter;
use crate::geometry::clip::HalfPlane;
use crate::geometry::{Plane, ScreenScene};
use crate::raster::ties::{tie_key, tie_order_keyed};
use crate::scene::Rgb;
use crate::texture::surface::Lookup;

/// What one polygon gives each of its fragments.
#[derive(Clone, Copy, Debug)]
pub struct PolygonSetup {
    /// Index of the polygon in the scene.
    pub polygon: u32,
    /// Its surface (mesh) id.
    pub surface: u32,
    /// Its place among the setups in the tie order ([`crate::raster::ties`]): at equal depth
    /// the smaller is in front.
    pub tie: u32,
    /// Half the depth spread over a footprint: `(|a| + |b|) r` in the kept depth mode.
    pub spread: f64,
    /// Depth slopes per pixel, as fragments compare them; zero in [`DepthMode::Center`].
    pub dz: [f32; 2],
    /// Its vertices in [`Setups`]' pool: `first..first + len`.
    first: u32,
    len: u32,
}

impl PolygonSetup {
    /// Nearest and farthest depth of the polygon's plane over a footprint whose centre has
    /// depth `z`, as records compare them (`f32`).
    #[inline]
    pub fn depth_range(&self, z: f64) -> (f32, f32) {
        ((z - self.spread) as f32, (z + self.spread) as f32)
    }

    /// Whether only the centre depth is kept.
    #[inline]
    fn is_flat(&self) -> bool {
        self.dz == [0.0, 0.0]
    }
}

/// `setup_of` of a polygon without a setup.
const NO_SETUP: u32 = u32::MAX;

/// The setups of the polygons whose footprint meets a tagged pixel, numbered in scene order.
#[derive(Clone, Debug)]
pub struct Setups {
    setups: Vec<PolygonSetup>,
    points: Vec<DVec2>,
    /// Per scene polygon, its setup or [`NO_SETUP`].
    setup_of: Vec<u32>,
    /// How the polygons' textures are looked up over a pixel's footprint.
    lookup: Lookup,
    /// The filter whose first moments the layers of shaded polygons take
    /// ([`Setups::with_shading`]); none: every layer keeps the centre colour.
    shading: Option<Filter>,
}

impl Setups {
    /// The setups of the polygons listed in `lists` (each listed polygon once, in scene
    /// order whatever the lists' order), for depth mode `depth`, footprint radius `r` and
    /// texture lookup `lookup`.
    pub fn new<'a>(
        scene: &ScreenScene,
        lists: impl IntoIterator<Item = &'a [u32]>,
        depth: DepthMode,
        r: f64,
        lookup: Lookup,
    ) -> Self {
        let mut setup_of = vec![NO_SETUP; scene.polygons.len()];
        for list in lists {
            for &k in list {
                setup_of[k as usize] = 0;
            }
        }
        let needed: Vec<u32> = (0..scene.polygons.len() as u32)
            .filter(|&k| setup_of[k as usize] != NO_SETUP)
            .collect();
        let mut first = 0u32;
        let mut setups = Vec::with_capacity(needed.len());
        for (n, &k) in needed.iter().enumerate() {
            setup_of[k as usize] = n as u32;
            let poly = &scene.polygons[k as usize];
            let len = poly.vertices.len() as u32;
            let dz = match depth {
                DepthMode::Plane => (poly.depth.a, poly.depth.b),
                DepthMode::Center => (0.0, 0.0),
            };
            setups.push(PolygonSetup {
                polygon: k,
                surface: poly.surface,
                tie: 0,
                spread: (dz.0.abs() + dz.1.abs()) * r,
                dz: [dz.0 as f32, dz.1 as f32],
                first,
                len,
            });
            first += len;
        }
        // Places in the tie order: the polygons sorted by it (identical polygons, which draw
        // the same, by index).
        let keys: Vec<u64> = setups
            .par_iter()
            .map(|s| tie_key(&scene.polygons[s.polygon as usize]))
            .collect();
        let mut by_tie: Vec<u32> = (0..setups.len() as u32).collect();
        by_tie.par_sort_unstable_by(|&a, &b| {
            let (pa, pb) = (setups[a as usize].polygon, setups[b as usize].polygon);
            tie_order_keyed(
                keys[a as usize],
                &scene.polygons[pa as usize],
                keys[b as usize],
                &scene.polygons[pb as usize],
            )
            .then(a.cmp(&b))
        });
        for (place, &i) in by_tie.iter().enumerate() {
            setups[i as usize].tie = place as u32;
        }
        let mut points = Vec::with_capacity(first as usize);
        for s in &setups {
            points.extend(scene.polygons[s.polygon as usize].points());
        }
        Self {
            setups,
            points,
            setup_of,
            lookup,
            shading: None,
        }
    }

    /// The setups, whose layers take the first moments of `filter` where their polygon's
    /// colour varies (untextured): exact shading ([`Layer::shade`]). With exact coverage only:
    /// approximate `F` (tables, masks) keep the centre colour.
    pub fn with_shading(mut self, filter: Option<Filter>) -> Self {
        self.shading = filter;
        self
    }

    /// The setup number of scene polygon `polygon` (it must have one).
    #[inline]
    pub fn index_of(&self, polygon: u32) -> u32 {
        self.setup_of[polygon as usize]
    }

    /// Setup `i`.
    #[inline]
    pub fn get(&self, i: u32) -> &PolygonSetup {
        &self.setups[i as usize]
    }

    /// The vertices of setup `i`'s polygon.
    #[inline]
    pub fn points(&self, i: u32) -> &[DVec2] {
        let s = &self.setups[i as usize];
        &self.points[s.first as usize..(s.first + s.len) as usize]
    }

    /// `F` of setup `i`'s polygon at the pixel centred on `c` as a fragment stores it: exactly
    /// 1 where the filtering tiler found the footprint inside the polygon (`full`), else
    /// `coverage` over the polygon's edges.
    #[inline]
    pub fn coverage(&self, coverage: &Coverage, i: u32, full: bool, c: DVec2) -> f32 {
        if full {
            1.0
        } else {
            coverage.eval(self.points(i), c) as f32
        }
    }

    /// The colour of setup `i`'s polygon at the pixel centred on `c`, textured over the
    /// pixel's footprint.
    #[inline]
    pub fn color(&self, scene: &ScreenScene, i: u32, c: DVec2) -> Rgb {
        let poly = &scene.polygons[self.get(i).polygon as usize];
        poly.color_at(c.x, c.y, self.lookup)
    }

    /// The order key of `frag` in its record.
    #[inline]
    pub fn order(&self, frag: &Fragment) -> OrderKey {
        OrderKey::new(frag.depth, self.get(frag.setup).tie)
    }

    /// `a` is before `b` in a record's order (nearer, or as near and first in the tie order):
    /// the setups are read only for equal depths.
    #[inline]
    pub fn before(&self, a: &Fragment, b: &Fragment) -> bool {
        let (da, db) = (
            crate::ordered::ordered_bits(a.depth),
            crate::ordered::ordered_bits(b.depth),
        );
        da < db || da == db && self.order(a) < self.order(b)
    }

    /// `frag` at the pixel centred on `c` as the resolve reads it.
    #[inline]
    pub fn layer(&self, scene: &ScreenScene, frag: &Fragment, c: DVec2) -> Layer {
        let s = self.get(frag.setup);
        let poly = &scene.polygons[s.polygon as usize];
        let (gradient, moment) = match self.shading {
            Some(filter) if poly.textures.is_none() && !poly.color.is_constant() => {
                let p = &poly.color;
                let gradient = [
                    DVec3::new(p.r.a, p.g.a, p.b.a).as_vec3(),
                    DVec3::new(p.r.b, p.g.b, p.b.b).as_vec3(),
                ];
                // A polygon over the whole footprint has M = 0 (the kernels are symmetric).
                let moment = if frag.is_full() {
                    DVec2::ZERO
                } else {
                    moments(self.points(frag.setup), filter, c).moment
                };
                (gradient, moment)
            }
            _ => ([Vec3::ZERO; 2], DVec2::ZERO),
        };
        Layer {
            depth: frag.depth,
            dz_dx: s.dz[0],
            dz_dy: s.dz[1],
            color: self.color(scene, frag.setup, c),
            coverage: frag.coverage,
            full: frag.is_full(),
            surface: s.surface,
            gradient,
            moment,
        }
    }

    /// The depth plane the geometric resolve uses for setup `i` at the pixel centred on `c`:
    /// the polygon's, or the constant centre depth in [`DepthMode::Center`].
    #[inline]
    pub fn depth_plane(&self, scene: &ScreenScene, i: u32, c: DVec2) -> Plane {
        let s = self.get(i);
        let depth = scene.polygons[s.polygon as usize].depth;
        if s.is_flat() {
            Plane {
                a: 0.0,
                b: 0.0,
                c: depth.at(c.x, c.y),
            }
        } else {
            depth
        }
    }

    /// The canonical edge half-planes of setup `i`'s polygon into `out`
    /// ([`super::geometry::edge_planes`]).
    #[inline]
    pub fn planes_into(&self, i: u32, out: &mut Vec<HalfPlane>) {
        super::geometry::edge_planes_into(self.points(i), out);
    }

    /// Number of setups.
    pub fn len(&self) -> usize {
        self.setups.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.setups.is_empty()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(self.setups.as_slice())
            + size_of_val(self.points.as_slice())
            + size_of_val(self.setup_of.as_slice())
    }
}
