//! Built-in scenes (DESIGN §8): every pattern builds valid geometry at every size, and each
//! scene really has the property it is named for, measured on the scene it returns.

use std::collections::{HashMap, HashSet};

use glam::{DVec2, DVec3, Vec3};
use prefilter::geometry::Plane;
use prefilter::geometry::clip::{intersect, is_convex, rect, signed_area, subtract};
use prefilter::scene::patterns::{self, CHORD_ERROR_PX, Pattern};
use prefilter::scene::{Mesh, Projection, Scene};

const NAMES: [&str; 23] = [
    "crow-parabolas",
    "slender-triangle",
    "picket-fence",
    "siemens-star",
    "zone-plate",
    "small-objects",
    "tessellated-plane",
    "rounded-cube",
    "rounded-cube-far",
    "behind-edge",
    "interpenetrating",
    "deep-stack",
    "deep-overlap",
    "crease-mesh",
    "gouraud-ramps",
    "cyclic-overlap",
    "coplanar-decals",
    "horizontal-edge",
    "checker-horizon",
    "glass-stack",
    "mesh-field",
    "faceted-field",
    "layers-20k",
];

fn pattern(name: &str) -> &'static Pattern {
    patterns::find(name).unwrap_or_else(|| panic!("no pattern {name}"))
}

fn build(name: &str, size: (u32, u32), t: f64) -> Scene {
    (pattern(name).build)(size.0, size.1, t)
}

fn sizes(p: &Pattern) -> [(u32, u32); 4] {
    [(32, 32), (97, 61), (256, 256), p.default_size]
}

fn dvec(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

fn is_flat(scene: &Scene) -> bool {
    matches!(scene.camera.projection, Projection::Orthographic { .. })
}

/// Pixel position and screen depth of a world point under `Camera::pixel_orthographic`.
fn to_pixel(scene: &Scene, v: Vec3) -> (DVec2, f64) {
    let v = dvec(v);
    let (w, h) = (f64::from(scene.width), f64::from(scene.height));
    (
        DVec2::new(v.x + w / 2.0, h / 2.0 - v.y),
        (1000.0 - v.z) / 2000.0,
    )
}

/// Pixel position of a world point under the scene's perspective camera.
fn perspective_pixel(scene: &Scene, v: Vec3) -> (DVec2, f64) {
    let Projection::Perspective { yfov, aspect } = scene.camera.projection else {
        panic!("not perspective")
    };
    let (w, h) = (f64::from(scene.width), f64::from(scene.height));
    let aspect = aspect.map_or(w / h, f64::from);
    let c = dvec(scene.camera.view.transform_point3(v));
    let f = 1.0 / (f64::from(yfov) / 2.0).tan();
    let ndc = DVec2::new(c.x * f / aspect, c.y * f) / -c.z;
    (
        DVec2::new((ndc.x + 1.0) / 2.0 * w, (1.0 - ndc.y) / 2.0 * h),
        -c.z,
    )
}

fn polygon_points(mesh: &Mesh, poly: &[u32]) -> Vec<DVec3> {
    poly.iter()
        .map(|&i| dvec(mesh.positions[i as usize]))
        .collect()
}

/// Newell's normal: twice the vector area.
fn newell(p: &[DVec3]) -> DVec3 {
    (0..p.len()).map(|i| p[i].cross(p[(i + 1) % p.len()])).sum()
}

/// Pixel polygons (with their depths) of every mesh of a flat scene, mesh by mesh, turned
/// round as the projection turns front faces: screen-clockwise, positive shoelace area, the
/// order `ScreenScene` and `geometry::clip` expect.
fn flat_polygons(scene: &Scene) -> Vec<Vec<Vec<(DVec2, f64)>>> {
    scene
        .meshes
        .iter()
        .map(|m| {
            m.polygons()
                .map(|poly| {
                    poly.iter()
                        .rev()
                        .map(|&i| to_pixel(scene, m.positions[i as usize]))
                        .collect()
                })
                .collect()
        })
        .collect()
}

fn points_2d(poly: &[(DVec2, f64)]) -> Vec<DVec2> {
    poly.iter().map(|p| p.0).collect()
}

fn depth_plane(poly: &[(DVec2, f64)]) -> Plane {
    Plane::fit(poly)
}

/// Structural validity of one scene; returns the number of polygons.
fn check_scene(scene: &Scene, w: u32, h: u32, what: &str) -> usize {
    assert_eq!((scene.width, scene.height), (w, h), "{what}");
    assert!(scene.background.is_finite(), "{what}");
    let mut count = 0;
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        let at = format!("{what} mesh {mi}");
        assert!(mesh.material < scene.materials.len(), "{at}");
        assert_eq!(mesh.offsets.first(), Some(&0), "{at}");
        assert_eq!(
            *mesh.offsets.last().unwrap() as usize,
            mesh.indices.len(),
            "{at}"
        );
        assert!(mesh.offsets.windows(2).all(|o| o[0] <= o[1]), "{at}");
        let n = mesh.positions.len();
        assert!(mesh.indices.iter().all(|&i| (i as usize) < n), "{at}");
        assert!(mesh.positions.iter().all(|p| p.is_finite()), "{at}");
        if let Some(c) = &mesh.colors {
            assert_eq!(c.len(), n, "{at}");
            assert!(c.iter().all(|c| c.is_finite()), "{at}");
        }
        if let Some(normals) = &mesh.normals {
            assert_eq!(normals.len(), n, "{at}");
            assert!(
                normals.iter().all(|v| (v.length() - 1.0).abs() < 1e-5),
                "{at}"
            );
        }
        for (k, poly) in mesh.polygons().enumerate() {
            let at = format!("{at} polygon {k}");
            assert!(poly.len() >= 3, "{at}");
            let p = polygon_points(mesh, poly);
            let normal = newell(&p);
            assert!(normal.length() > 0.0, "{at}: zero area");
            let unit = normal.normalize();
            let scale = 1.0 + p.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
            let off_plane = p
                .iter()
                .map(|v| (*v - p[0]).dot(unit).abs())
                .fold(0.0, f64::max);
            assert!(off_plane <= 1e-5 * scale, "{at}: not planar ({off_plane})");
            // Convex, counter-clockwise about its own normal.
            let e1 = (p[1] - p[0]).normalize();
            let e2 = unit.cross(e1);
            let flat: Vec<DVec2> = p
                .iter()
                .map(|v| DVec2::new((*v - p[0]).dot(e1), (*v - p[0]).dot(e2)))
                .collect();
            assert!(is_convex(&flat), "{at}: not convex");
            assert!(signed_area(&flat) > 0.0, "{at}");
            if is_flat(scene) {
                // Facing the camera above: counter-clockwise seen from it, a negative
                // shoelace area in y-down pixels; depth in (0, 1).
                let px: Vec<(DVec2, f64)> = poly
                    .iter()
                    .map(|&i| to_pixel(scene, mesh.positions[i as usize]))
                    .collect();
                assert!(signed_area(&points_2d(&px)) < 0.0, "{at}: faces away");
                assert!(unit.z > 0.0, "{at}: faces away");
                assert!(px.iter().all(|v| v.1 > 0.0 && v.1 < 1.0), "{at}: depth");
            } else {
                for &i in poly {
                    let (_, d) = perspective_pixel(scene, mesh.positions[i as usize]);
                    assert!(d > f64::from(scene.camera.znear), "{at}: before znear");
                    if let Some(f) = scene.camera.zfar {
                        assert!(d < f64::from(f), "{at}: past zfar");
                    }
                }
            }
            if let Some(normals) = &mesh.normals {
                for &i in poly {
                    let d = dvec(normals[i as usize]).dot(unit);
                    assert!(d > 0.5, "{at}: winding disagrees with vertex normal ({d})");
                }
            }
            count += 1;
        }
    }
    count
}

#[test]
fn every_pattern_builds_valid_geometry_at_several_sizes() {
    for p in patterns::all() {
        for size in sizes(p) {
            for t in [0.0, 0.37, 5.5] {
                let scene = (p.build)(size.0, size.1, t);
                let what = format!("{} {}x{} t={t}", p.name, size.0, size.1);
                assert!(
                    check_scene(&scene, size.0, size.1, &what) > 0,
                    "{what}: empty"
                );
            }
        }
    }
}

#[test]
fn every_pattern_builds_valid_geometry_at_the_largest_size() {
    for p in patterns::all() {
        let scene = (p.build)(2048, 2048, 1.0);
        assert!(
            check_scene(&scene, 2048, 2048, p.name) > 0,
            "{}: empty",
            p.name
        );
    }
}

#[test]
fn degenerate_sizes_and_times_do_not_panic() {
    for p in patterns::all() {
        for (w, h) in [(0, 0), (1, 1), (2, 700)] {
            for t in [0.0, f64::NAN, 1e300, -1e300] {
                let _ = (p.build)(w, h, t);
            }
        }
    }
}

#[test]
fn find_knows_every_name_and_nothing_else() {
    let names: Vec<&str> = patterns::all().iter().map(|p| p.name).collect();
    assert_eq!(names, NAMES);
    let unique: HashSet<&str> = names.iter().copied().collect();
    assert_eq!(unique.len(), names.len());
    for name in NAMES {
        assert_eq!(patterns::find(name).map(|p| p.name), Some(name));
    }
    for bad in [
        "",
        "crow",
        "Crow-Parabolas",
        "crow-parabolas ",
        "zone_plate",
    ] {
        assert!(patterns::find(bad).is_none(), "{bad}");
    }
    assert!(patterns::all().iter().all(|p| !p.summary.is_empty()));
}

#[test]
fn deep_overlap_stacks_n_jittered_triangles_whose_depth_order_shuffles_over_time() {
    use prefilter::scene::patterns::stress::{DEEP_OVERLAP_JITTER_PX, deep_overlap_with};
    use prefilter::scene::source::SceneSource;
    let (w, h) = (64, 64);
    let order = |t: f64| {
        let scene = deep_overlap_with(w, h, t, 300);
        assert_eq!(scene.meshes.len(), 300);
        let mut depths: Vec<(f64, usize)> = Vec::new();
        for (k, mesh) in scene.meshes.iter().enumerate() {
            assert_eq!(mesh.polygon_count(), 1);
            let pts: Vec<(DVec2, f64)> = mesh
                .positions
                .iter()
                .map(|&v| to_pixel(&scene, v))
                .collect();
            // Flat, and each corner within the jitter of the stack's corner.
            assert!(pts.iter().all(|p| (p.1 - pts[0].1).abs() < 1e-6));
            let corners = [(0.08, 0.1), (0.94, 0.28), (0.3, 0.93)];
            for (u, v) in corners {
                let c = DVec2::new(u * 64.0, v * 64.0);
                let near = pts
                    .iter()
                    .any(|p| (p.0 - c).abs().max_element() <= DEEP_OVERLAP_JITTER_PX + 1e-4);
                assert!(near, "{k}: no corner near {c}");
            }
            let color = scene.materials[mesh.material].base_color;
            assert!(color.max_element() < 1.0 && color.min_element() > 0.0);
            depths.push((pts[0].1, k));
        }
        depths.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert!(
            depths.windows(2).all(|d| d[0].0 < d[1].0),
            "depths not distinct at t = {t}"
        );
        depths.into_iter().map(|(_, k)| k).collect::<Vec<_>>()
    };
    let (first, later) = (order(0.0), order(2.0));
    assert_ne!(first, later, "t does not shuffle the order");
    // The default scene is the size parameter's default; `NAME:N` sets it.
    let source = SceneSource::parse("deep-overlap:300").unwrap();
    assert_eq!(source.name(), "deep-overlap:300");
    let loaded = source
        .load(
            Some((w, h)),
            0.0,
            &prefilter::scene::gltf::LoadOptions::DEFAULT,
        )
        .unwrap();
    assert_eq!(loaded.meshes.len(), 300);
    let default = build("deep-overlap", (w, h), 0.0);
    assert_eq!(
        default.meshes.len(),
        patterns::stress::DEEP_OVERLAP_LAYERS as usize
    );
    for bad in [
        "deep-overlap:0",
        "deep-overlap:x",
        "deep-overlap:",
        "siemens-star:3",
    ] {
        let err = SceneSource::parse(bad).expect_err(bad).to_string();
        assert!(err.contains(bad), "{err}");
    }
}

/// The x-intervals where the white bands of a flat scene cross pixel row `y`, left to right.
fn crossings(scene: &Scene, y: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = flat_polygons(scene)
        .into_iter()
        .flatten()
        .filter_map(|poly| {
            let pts = points_2d(&poly);
            let (lo, hi) = pts
                .iter()
                .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.y), a.1.max(p.y)));
            if y <= lo || y >= hi {
                return None;
            }
            let xs: Vec<f64> = (0..pts.len())
                .filter_map(|i| {
                    let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                    ((a.y - y) * (b.y - y) <= 0.0 && a.y != b.y)
                        .then(|| a.x + (b.x - a.x) * (y - a.y) / (b.y - a.y))
                })
                .collect();
            let lo = xs.iter().copied().fold(f64::MAX, f64::min);
            let hi = xs.iter().copied().fold(f64::MIN, f64::max);
            Some((lo, hi))
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Least-squares line through `(x, y)` pairs and its largest residual.
fn line_fit_residual(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |m, p| (m.0 + p.0 / n, m.1 + p.1 / n));
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    points
        .iter()
        .map(|&(x, y)| (my + slope * (x - mx) - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn crow_spacing_falls_linearly_below_a_pixel() {
    for size in sizes(pattern("crow-parabolas")) {
        let scene = build("crow-parabolas", size, 0.0);
        let (w, h) = (f64::from(size.0), f64::from(size.1));
        let n = patterns::crow::segments_per_arc(size.0) as f64;
        // Mid-height, between two cut rows; and near the top row.
        for y in [h / 2.0 + 0.3 * h / n, 0.3 * h / n] {
            let bands = crossings(&scene, y);
            assert!(bands.len() > 10, "{size:?}");
            let periods: Vec<(f64, f64)> = bands
                .windows(2)
                .map(|b| (b[0].0, b[1].0 - b[0].0))
                .collect();
            let widths: Vec<(f64, f64)> = bands.iter().map(|b| (b.0, b.1 - b.0)).collect();
            let (first, last) = (periods[0].1, periods.last().unwrap().1);
            assert!(first > 2.5, "{size:?} y={y}: left period {first}");
            assert!(last < 0.5, "{size:?} y={y}: right period {last} px");
            assert!(
                bands.last().unwrap().1 > w - 1.0,
                "{size:?}: pattern stops short"
            );
            // Gap after arc k is affine in its position at every height (module doc), up to
            // the chords' error.
            let (rp, rw) = (line_fit_residual(&periods), line_fit_residual(&widths));
            println!(
                "crow-parabolas {size:?} y={y:.2}: residual of period {rp:.5}, width {rw:.5} px"
            );
            assert!(
                rp < 4.0 * CHORD_ERROR_PX && rw < 2.0 * CHORD_ERROR_PX,
                "{rp} {rw}"
            );
        }
        let arcs = patterns::crow::arcs(size.0, size.1);
        let bulge = |a: &patterns::crow::Arc| a.x_at(0.0) - a.x0;
        assert!((bulge(&arcs[0]) - w / 4.0).abs() < 1e-9);
        assert!(
            bulge(arcs.last().unwrap()) < 0.1,
            "rightmost arc not straight"
        );
        let curv: Vec<(f64, f64)> = arcs.iter().map(|a| (a.x0, a.c)).collect();
        assert!(
            line_fit_residual(&curv) < 1e-12,
            "curvature not linear in position"
        );
        assert!(arcs.windows(2).all(|a| a[1].c < a[0].c));
    }
}

#[test]
fn crow_chords_stay_within_the_stated_error() {
    for size in sizes(pattern("crow-parabolas")) {
        let scene = build("crow-parabolas", size, 0.0);
        let arcs = patterns::crow::arcs(size.0, size.1);
        let mut worst: f64 = 0.0;
        let mut edges = 0;
        for poly in flat_polygons(&scene).into_iter().flatten() {
            let pts = points_2d(&poly);
            assert_eq!(pts.len(), 4);
            for i in 0..4 {
                let (a, b) = (pts[i], pts[(i + 1) % 4]);
                if a.y == b.y {
                    continue;
                }
                // The arc through `a`: arcs are ordered left to right at every height.
                let k = arcs.partition_point(|arc| arc.x_at(a.y) < a.x - 1e-3);
                let arc = arcs[k];
                assert!((arc.x_at(a.y) - a.x).abs() < 1e-3, "vertex off its arc");
                assert!((arc.x_at(b.y) - b.x).abs() < 1e-3, "edge leaves its arc");
                for s in 0..=32 {
                    let p = a.lerp(b, f64::from(s) / 32.0);
                    worst = worst.max((arc.x_at(p.y) - p.x).abs());
                }
                edges += 1;
            }
        }
        println!("crow-parabolas {size:?}: {edges} chords, max chord error {worst:.5} px");
        assert!(edges > 0);
        assert!(worst <= CHORD_ERROR_PX, "{size:?}: chord error {worst} px");
    }
}

#[test]
fn zone_plate_rings_sit_at_root_k_with_fine_chords() {
    for size in sizes(pattern("zone-plate")) {
        let scene = build("zone-plate", size, 0.0);
        let centre = DVec2::new(f64::from(size.0), f64::from(size.1)) / 2.0;
        let radii = patterns::radial::zone_radii(size.0, size.1);
        let r1_sq = radii[0] * radii[0];
        for (k, r) in radii.iter().enumerate() {
            assert!((r * r / (k + 1) as f64 - r1_sq).abs() < 1e-9 * r1_sq);
        }
        let rim = radii.len() - 1;
        let rim_period = radii[rim] - radii[rim - 2];
        assert!((0.95..=1.05).contains(&rim_period), "{rim_period}");
        let mut worst: f64 = 0.0;
        for poly in flat_polygons(&scene).into_iter().flatten() {
            let pts = points_2d(&poly);
            let on = |p: DVec2| {
                let d = p.distance(centre);
                let k = radii.partition_point(|&r| r < d - 1e-3);
                assert!(
                    k < radii.len() && (radii[k] - d).abs() < 1e-3,
                    "vertex off circles"
                );
                k
            };
            for i in 0..pts.len() {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                let k = on(a);
                if on(b) == k {
                    worst = worst.max(radii[k] - a.midpoint(b).distance(centre));
                }
            }
        }
        println!("zone-plate {size:?}: max sagitta {worst:.5} px");
        assert!(worst <= CHORD_ERROR_PX, "{worst}");
    }
}

#[test]
fn siemens_star_wedges_alternate_around_the_centre() {
    let size = (256, 256);
    let t = 3.0;
    let scene = build("siemens-star", size, t);
    let centre = DVec2::new(128.0, 128.0);
    let polys: Vec<_> = flat_polygons(&scene).into_iter().flatten().collect();
    assert_eq!(polys.len(), patterns::radial::STAR_WEDGES);
    let sector = std::f64::consts::TAU / 72.0;
    let mut starts = Vec::new();
    for poly in &polys {
        let pts = points_2d(poly);
        assert_eq!(pts.len(), 3);
        let c = pts
            .iter()
            .position(|p| p.distance(centre) < 1e-4)
            .expect("apex at centre");
        let (a, b) = (pts[(c + 1) % 3] - centre, pts[(c + 2) % 3] - centre);
        assert!((a.length() - 0.45 * 256.0).abs() < 1e-3);
        assert!((a.angle_to(b).abs() - sector).abs() < 1e-5);
        let start = if a.angle_to(b) > 0.0 { a } else { b };
        starts.push(start.y.atan2(start.x).rem_euclid(2.0 * sector));
    }
    // Every wedge starts at the same phase of the 2-sector period: alternating wedges.
    let turn = t / 8.0 / (0.45 * 256.0);
    for s in starts {
        let d = (s - turn).rem_euclid(2.0 * sector);
        assert!(d.min(2.0 * sector - d) < 1e-5, "{s} vs {turn}");
    }
}

#[test]
fn picket_fence_spans_nyquist_and_drifts_by_an_eighth() {
    use patterns::fields::{PICKET_DRIFT_PX, PICKET_LEFT_PERIOD_PX, PICKET_RIGHT_PERIOD_PX};
    for size in sizes(pattern("picket-fence")) {
        let bars0 = crossings(&build("picket-fence", size, 0.0), 0.5);
        let periods: Vec<f64> = bars0.windows(2).map(|b| b[1].0 - b[0].0).collect();
        assert!(periods[0] > PICKET_LEFT_PERIOD_PX - 0.5, "{periods:?}");
        let last = *periods.last().unwrap();
        assert!(
            last < 2.0,
            "{size:?}: right period {last} px is not past Nyquist"
        );
        if size.0 >= 256 {
            assert!(last < PICKET_RIGHT_PERIOD_PX + 0.1, "{last}");
        }
        for (b, p) in bars0.iter().zip(&periods) {
            assert!((0.45..0.55).contains(&((b.1 - b.0) / p)), "duty");
        }
        for t in [1.0, 3.0] {
            let bars = crossings(&build("picket-fence", size, t), 0.5);
            assert_eq!(bars.len(), bars0.len());
            for (a, b) in bars0.iter().zip(&bars) {
                assert!((b.0 - a.0 - PICKET_DRIFT_PX * t).abs() < 1e-4);
                assert!((b.1 - a.1 - PICKET_DRIFT_PX * t).abs() < 1e-4);
            }
        }
    }
}

#[test]
fn slender_triangle_is_long_thin_nearly_horizontal_and_drifts_slowly() {
    let p = pattern("slender-triangle");
    for size in sizes(p) {
        let tri = |t| points_2d(&flat_polygons(&build(p.name, size, t))[0][0]);
        let t0 = tri(0.0);
        assert_eq!(t0.len(), 3);
        let mut sides: Vec<(f64, DVec2)> = (0..3)
            .map(|i| (t0[i].distance(t0[(i + 1) % 3]), t0[(i + 1) % 3] - t0[i]))
            .collect();
        sides.sort_by(|a, b| a.0.total_cmp(&b.0));
        let base = sides[0].0;
        assert!((0.5..=1.0).contains(&base), "base {base}");
        let long = sides[2];
        assert!(long.0 >= 0.75 * f64::from(size.0), "length {}", long.0);
        let slope = (long.1.y / long.1.x).abs();
        assert!(slope > 0.0 && slope < 0.1, "slope {slope}");
        // Height: area / (length / 2).
        let height = 2.0 * signed_area(&t0) / long.0;
        assert!(height < 1.0);
        for t in [1.0, 2.0] {
            let moved = tri(t);
            for (a, b) in t0.iter().zip(&moved) {
                let d = a.distance(*b);
                assert!(d > 0.01 && d < 0.5 * t, "vertex moved {d} px at t={t}");
            }
            let dir = |q: &[DVec2]| {
                let apex = q
                    .iter()
                    .copied()
                    .max_by(|a, b| a.x.total_cmp(&b.x))
                    .unwrap();
                let rest: DVec2 = q.iter().copied().filter(|v| *v != apex).sum::<DVec2>() / 2.0;
                apex - rest
            };
            assert!(
                dir(&t0).angle_to(dir(&moved)).abs() > 1e-5,
                "does not rotate"
            );
        }
    }
}

#[test]
fn horizontal_edge_rises_a_sixteenth_per_unit_t() {
    for size in sizes(pattern("horizontal-edge")) {
        let top = |t: f64| {
            let poly = points_2d(&flat_polygons(&build("horizontal-edge", size, t))[0][0]);
            let y = poly.iter().map(|p| p.y).fold(f64::MAX, f64::min);
            assert_eq!(
                poly.iter().filter(|p| p.y == y).count(),
                2,
                "top edge not horizontal"
            );
            y
        };
        let y0 = top(0.0);
        for t in [1.0, 2.5, 16.0, -3.0] {
            assert!((y0 - top(t) - t / 16.0).abs() < 1e-5, "t={t}");
        }
    }
}

#[test]
fn small_objects_are_sub_pixel_and_cross_pixels() {
    let (lo, hi) = patterns::fields::SMALL_OBJECT_SIZE_PX;
    for size in sizes(pattern("small-objects")) {
        let centroids = |t: f64| -> Vec<DVec2> {
            let scene = build("small-objects", size, t);
            let meshes = flat_polygons(&scene);
            let colours = meshes.iter().filter(|m| !m.is_empty()).count();
            assert!(colours >= 3, "{colours} colours");
            meshes
                .into_iter()
                .flatten()
                .map(|poly| {
                    let pts = points_2d(&poly);
                    let extent = pts
                        .iter()
                        .flat_map(|a| pts.iter().map(move |b| a.distance(*b)))
                        .fold(0.0, f64::max);
                    assert!(extent >= lo - 1e-4 && extent <= hi + 1e-4, "{extent}");
                    assert!(signed_area(&pts) < 1.0);
                    pts.iter().sum::<DVec2>() / pts.len() as f64
                })
                .collect()
        };
        let (a, b) = (centroids(0.0), centroids(20.0));
        assert_eq!(a.len(), b.len());
        assert!(a.len() >= 16);
        let crossed = a
            .iter()
            .zip(&b)
            .filter(|(p, q)| p.floor() != q.floor())
            .count();
        assert!(
            crossed * 2 > a.len(),
            "only {crossed} of {} crossed a pixel",
            a.len()
        );
    }
}

#[test]
fn tessellated_plane_triangles_share_vertex_indices() {
    for size in sizes(pattern("tessellated-plane")) {
        let scene = build("tessellated-plane", size, 0.0);
        assert_eq!(scene.meshes.len(), 1);
        let mesh = &scene.meshes[0];
        let polys: Vec<&[u32]> = mesh.polygons().collect();
        assert!(polys.len() >= 8 && polys.len().is_multiple_of(2));
        for pair in polys.chunks_exact(2) {
            assert_eq!(pair[0].len(), 3);
            let shared = pair[0].iter().filter(|i| pair[1].contains(i)).count();
            assert_eq!(
                shared, 2,
                "a quad's triangles share their diagonal by index"
            );
        }
        // No position appears twice: adjacency can only come from shared indices.
        let unique: HashSet<[u32; 3]> = mesh
            .positions
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        assert_eq!(unique.len(), mesh.positions.len());
        // Interior edges are used twice, in opposite directions; the border 4n edges once.
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for poly in &polys {
            for i in 0..3 {
                *directed.entry((poly[i], poly[(i + 1) % 3])).or_default() += 1;
            }
        }
        assert!(directed.values().all(|&c| c == 1));
        let border = directed
            .keys()
            .filter(|(a, b)| !directed.contains_key(&(*b, *a)))
            .count();
        let n = ((polys.len() / 2) as f64).sqrt().round() as usize;
        assert_eq!(n * n * 2, polys.len());
        assert_eq!(border, 4 * n);
        // Turned: no edge is axis-aligned on the screen.
        for ((a, b), _) in directed {
            let (p, _) = to_pixel(&scene, mesh.positions[a as usize]);
            let (q, _) = to_pixel(&scene, mesh.positions[b as usize]);
            let d = q - p;
            assert!(d.x.abs() > 1e-3 && d.y.abs() > 1e-3, "axis-aligned edge");
        }
    }
}

#[test]
fn deep_stack_is_more_than_eight_deep_over_a_point() {
    for size in sizes(pattern("deep-stack")) {
        let scene = build("deep-stack", size, 0.0);
        let polys: Vec<Vec<(DVec2, f64)>> = flat_polygons(&scene).into_iter().flatten().collect();
        let n = patterns::visibility::STACK_LAYERS;
        assert_eq!(polys.len(), n);
        let depths: HashSet<u64> = polys
            .iter()
            .map(|p| (p[0].1 * 1e6).round() as u64)
            .collect();
        assert_eq!(depths.len(), n, "layers share depths");
        let colours: HashSet<[u32; 3]> = scene
            .materials
            .iter()
            .map(|m| m.base_color.to_array().map(f32::to_bits))
            .collect();
        assert_eq!(colours.len(), n);
        let c = DVec2::new(f64::from(size.0) / 2.0, f64::from(size.1) / 2.0);
        let inside = |poly: &[(DVec2, f64)], q: DVec2| {
            let pts = points_2d(poly);
            (0..pts.len()).all(|i| (pts[(i + 1) % pts.len()] - pts[i]).perp_dot(q - pts[i]) > 0.0)
        };
        let mut deepest = 0;
        for i in -30..=30 {
            for j in -30..=30 {
                let q = c + DVec2::new(f64::from(i), f64::from(j)) * 0.1;
                deepest = deepest.max(polys.iter().filter(|p| inside(p, q)).count());
            }
        }
        assert!(
            deepest > 8,
            "{size:?}: at most {deepest} layers over a point"
        );
        // The pixel holding the common corner is partly covered by every layer.
        let px = c.floor();
        let pixel = rect(px.x, px.y, px.x + 1.0, px.y + 1.0);
        let partial = polys
            .iter()
            .filter(|p| {
                let a = signed_area(&intersect(&pixel, &points_2d(p)));
                a > 1e-3 && a < 1.0 - 1e-3
            })
            .count();
        assert!(partial > 8, "{size:?}: {partial} edges through one pixel");
    }
}

#[test]
fn cyclic_overlap_has_no_back_to_front_order() {
    for size in sizes(pattern("cyclic-overlap")) {
        let scene = build("cyclic-overlap", size, 0.0);
        let polys: Vec<Vec<(DVec2, f64)>> = flat_polygons(&scene).into_iter().flatten().collect();
        assert_eq!(polys.len(), 3);
        let mut over: Vec<(usize, usize)> = Vec::new();
        for i in 0..3 {
            for j in i + 1..3 {
                let overlap = intersect(&points_2d(&polys[i]), &points_2d(&polys[j]));
                if signed_area(&overlap) <= 0.0 {
                    continue;
                }
                let (pi, pj) = (depth_plane(&polys[i]), depth_plane(&polys[j]));
                let diffs: Vec<f64> = overlap
                    .iter()
                    .map(|q| pi.at(q.x, q.y) - pj.at(q.x, q.y))
                    .collect();
                if diffs.iter().all(|&d| d < -1e-3) {
                    over.push((i, j));
                } else if diffs.iter().all(|&d| d > 1e-3) {
                    over.push((j, i));
                } else {
                    panic!("sticks {i} and {j} pierce each other");
                }
            }
        }
        assert_eq!(over.len(), 3, "every pair overlaps");
        // Kahn's algorithm: a back-to-front order exists iff it removes every stick.
        let mut left: Vec<usize> = (0..3).collect();
        while let Some(k) = left
            .iter()
            .position(|&s| !over.iter().any(|&(a, b)| b == s && left.contains(&a)))
        {
            left.remove(k);
        }
        assert_eq!(left.len(), 3, "{size:?}: relation {over:?} is not cyclic");
    }
}

#[test]
fn interpenetrating_depth_planes_cross_inside_the_image() {
    for size in sizes(pattern("interpenetrating")) {
        let scene = build("interpenetrating", size, 0.0);
        let polys: Vec<Vec<(DVec2, f64)>> = flat_polygons(&scene).into_iter().flatten().collect();
        assert_eq!(polys.len(), 2);
        let image = rect(0.0, 0.0, f64::from(size.0), f64::from(size.1));
        let overlap = intersect(
            &intersect(&points_2d(&polys[0]), &points_2d(&polys[1])),
            &image,
        );
        assert!(signed_area(&overlap) > 0.1 * f64::from(size.0 * size.1));
        let (a, b) = (depth_plane(&polys[0]), depth_plane(&polys[1]));
        let diffs: Vec<f64> = overlap
            .iter()
            .map(|q| a.at(q.x, q.y) - b.at(q.x, q.y))
            .collect();
        let (lo, hi) = diffs
            .iter()
            .fold((f64::MAX, f64::MIN), |m, &d| (m.0.min(d), m.1.max(d)));
        assert!(
            lo < -0.05 && hi > 0.05,
            "{size:?}: planes do not cross ({lo}, {hi})"
        );
        // The crossing line is normal to the gradient of the depth difference.
        let g = DVec2::new(a.a - b.a, a.b - b.b);
        assert!(
            g.x.abs() > 0.2 * g.length() && g.y.abs() > 0.2 * g.length(),
            "{g}"
        );
    }
}

#[test]
fn behind_edge_draws_the_near_polygon_first_and_the_far_one_behind_its_edge() {
    for size in sizes(pattern("behind-edge")) {
        let scene = build("behind-edge", size, 0.0);
        let meshes = flat_polygons(&scene);
        assert_eq!(meshes.len(), 2);
        let (near, far) = (&meshes[0][0], &meshes[1][0]);
        assert!(
            near.iter().all(|n| far.iter().all(|f| n.1 < f.1)),
            "first is not nearer"
        );
        let (np, fp) = (points_2d(near), points_2d(far));
        assert!(
            signed_area(&intersect(&fp, &np)) > 1.0,
            "far is not behind near"
        );
        assert!(
            subtract(&fp, &np)
                .iter()
                .map(|p| signed_area(p))
                .sum::<f64>()
                > 1.0
        );
        // A slanted edge of the near polygon crosses the far one.
        let slanted = (0..np.len()).any(|i| {
            let (a, b) = (np[i], np[(i + 1) % np.len()]);
            let d = b - a;
            d.x.abs() > 0.05 * d.length()
                && d.y.abs() > 0.05 * d.length()
                && (0..=64).any(|s| {
                    let q = a.lerp(b, f64::from(s) / 64.0);
                    q.x > fp[0].x.min(fp[2].x) + 0.5
                        && q.x < fp[0].x.max(fp[2].x) - 0.5
                        && q.y > fp[0].y.min(fp[2].y) + 0.5
                        && q.y < fp[0].y.max(fp[2].y) - 0.5
                })
        });
        assert!(slanted);
    }
}

/// Rounding polygons: those whose vertex normals are not all the same.
fn is_rounding(mesh: &Mesh, poly: &[u32]) -> bool {
    let normals = mesh.normals.as_ref().unwrap();
    poly.iter()
        .any(|&i| normals[i as usize] != normals[poly[0] as usize])
}

/// Width of a convex polygon: the least, over its edges, of the farthest vertex from the
/// edge's line (a convex polygon's narrowest strip is parallel to one of its edges).
fn width(pts: &[DVec2]) -> f64 {
    (0..pts.len())
        .filter_map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
            let d = (b - a).try_normalize()?;
            Some(
                pts.iter()
                    .map(|p| d.perp_dot(*p - a).abs())
                    .fold(0.0, f64::max),
            )
        })
        .fold(f64::MAX, f64::min)
}

/// Largest screen width of the rounding polygons of a perspective scene.
fn widest_rounding(scene: &Scene) -> f64 {
    let m = &scene.meshes[0];
    m.polygons()
        .filter(|p| is_rounding(m, p))
        .map(|p| {
            let pts: Vec<DVec2> = p
                .iter()
                .map(|&i| perspective_pixel(scene, m.positions[i as usize]).0)
                .collect();
            width(&pts)
        })
        .fold(0.0, f64::max)
}

fn projected_extent(scene: &Scene, mesh: &Mesh, poly: &[u32]) -> f64 {
    let pts: Vec<DVec2> = poly
        .iter()
        .map(|&i| perspective_pixel(scene, mesh.positions[i as usize]).0)
        .collect();
    pts.iter()
        .flat_map(|a| pts.iter().map(move |b| a.distance(*b)))
        .fold(0.0, f64::max)
}

#[test]
fn rounded_cube_is_closed_and_smooth_and_sub_pixel_when_far() {
    use patterns::cube::STRIPS_PER_EDGE;
    let scene = build("rounded-cube", (256, 256), 0.0);
    assert_eq!(scene.meshes.len(), 1);
    assert!(scene.materials[0].lit);
    let mesh = &scene.meshes[0];
    // Closed: each directed edge once, its reverse once.
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for poly in mesh.polygons() {
        for i in 0..poly.len() {
            *directed
                .entry((poly[i], poly[(i + 1) % poly.len()]))
                .or_default() += 1;
        }
    }
    assert!(directed.values().all(|&c| c == 1));
    assert!(
        directed
            .keys()
            .all(|(a, b)| directed.contains_key(&(*b, *a))),
        "not closed"
    );
    // Shared vertices everywhere: no position appears twice.
    let unique: HashSet<[u32; 3]> = mesh
        .positions
        .iter()
        .map(|p| p.to_array().map(f32::to_bits))
        .collect();
    assert_eq!(unique.len(), mesh.positions.len());
    // Normals: outward from the inner cube, and each vertex at distance r from it.
    let (a, r) = (patterns::cube::HALF_SIZE, patterns::cube::ROUND_RADIUS);
    for (p, n) in mesh.positions.iter().zip(mesh.normals.as_ref().unwrap()) {
        let (p, n) = (dvec(*p), dvec(*n));
        let q = p.clamp(DVec3::splat(r - a), DVec3::splat(a - r));
        assert!((p.distance(q) - r).abs() < 1e-6);
        assert!(((p - q) / r).distance(n) < 1e-5);
    }
    // Polygons: per face one flat quad, 2 strips on each of 4 sides, 4 corners × (2×2) × 2.
    let half = STRIPS_PER_EDGE / 2;
    let per_face = 1 + 4 * half + 4 * half * half * 2;
    assert_eq!(mesh.polygon_count(), 6 * per_face);
    let rounding = mesh.polygons().filter(|p| is_rounding(mesh, p)).count();
    assert_eq!(rounding, 6 * (per_face - 1));
    // Near: the rounding strips are pixels wide. Far: every rounding polygon is well under
    // a pixel wide, at every image size.
    let near_width = widest_rounding(&scene);
    println!("rounded-cube 256x256: widest rounding polygon {near_width:.2} px");
    assert!(near_width > 2.0, "near rounding only {near_width} px wide");
    for size in sizes(pattern("rounded-cube-far")) {
        let far = build("rounded-cube-far", size, 2.0);
        let m = &far.meshes[0];
        let widest = widest_rounding(&far);
        let face = m
            .polygons()
            .map(|p| projected_extent(&far, m, p))
            .fold(0.0, f64::max);
        println!(
            "rounded-cube-far {size:?}: widest rounding polygon {widest:.3} px, face {face:.2} px"
        );
        assert!(widest < 0.5, "{size:?}: rounding polygon {widest} px wide");
        assert!(face > 2.0 && face < 12.0, "{size:?}: face {face} px");
    }
}

#[test]
fn crease_mesh_splits_vertices_only_along_creases() {
    let scene = build("crease-mesh", (256, 256), 0.0);
    assert!(scene.materials[0].lit);
    let mesh = &scene.meshes[0];
    let normals = mesh.normals.as_ref().unwrap();
    let mut by_position: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
    for (i, p) in mesh.positions.iter().enumerate() {
        by_position
            .entry(p.to_array().map(f32::to_bits))
            .or_default()
            .push(i);
    }
    let mut creases = 0;
    for ids in by_position.values().filter(|ids| ids.len() > 1) {
        assert_eq!(ids.len(), 2);
        let angle = normals[ids[0]].angle_between(normals[ids[1]]).to_degrees();
        assert!(angle > 60.0, "vertex split without a crease ({angle}°)");
        creases += 1;
    }
    let arches = patterns::crease::ARCHES as usize;
    let rows = patterns::crease::ROWS as usize;
    assert_eq!(creases, (arches - 1) * (rows + 1));
    // Smooth elsewhere: interior vertices are shared by four quads.
    let mut uses = vec![0; mesh.positions.len()];
    for &i in &mesh.indices {
        uses[i as usize] += 1;
    }
    assert!(uses.iter().filter(|&&u| u == 4).count() > mesh.positions.len() / 2);
    assert_eq!(
        mesh.polygon_count(),
        arches * rows * patterns::crease::COLUMNS as usize
    );
}

#[test]
fn projection_keeps_every_front_polygon_of_every_pattern() {
    for p in patterns::all() {
        for size in sizes(p) {
            let scene = (p.build)(size.0, size.1, 0.37);
            let screen = prefilter::geometry::project(&scene, size.0, size.1);
            let s = &screen.stats;
            let what = format!("{} {size:?}: {s:?}", p.name);
            assert_eq!(
                s.input_polygons as usize,
                scene.meshes.iter().map(Mesh::polygon_count).sum::<usize>()
            );
            assert_eq!(
                (
                    s.near_clipped,
                    s.outside_depth_range,
                    s.degenerate,
                    s.triangulated
                ),
                (0, 0, 0, 0),
                "{what}"
            );
            if p.name.starts_with("rounded-cube") {
                // A closed solid: about half its polygons face away.
                assert!(
                    s.culled > s.input_polygons / 4 && s.culled < 3 * s.input_polygons / 4,
                    "{what}"
                );
            } else {
                assert_eq!(
                    s.culled, 0,
                    "{what}: flat and height-field scenes face the camera"
                );
            }
            assert_eq!(
                screen.polygons.len() as u64,
                s.input_polygons - s.culled,
                "{what}"
            );
        }
    }
}

#[test]
fn gouraud_ramps_go_from_0_to_1_across_8_px_normal_to_the_long_edge() {
    use patterns::ramps::{RAMP_TRIANGLES, RAMP_WIDTH_PX};
    for size in [(64, 64), (128, 128), (97, 61)] {
        for t in [0.0, 3.0] {
            let scene = build("gouraud-ramps", size, t);
            let screen = prefilter::geometry::project(&scene, size.0, size.1);
            assert_eq!(screen.polygons.len(), RAMP_TRIANGLES);
            let mut depths: Vec<f64> = Vec::new();
            for poly in &screen.polygons {
                let p: Vec<DVec2> = poly.points().collect();
                // The long edge, and the apex opposite it.
                let k = (0..3)
                    .max_by(|&i, &j| {
                        let len = |i: usize| (p[(i + 1) % 3] - p[i]).length();
                        len(i).total_cmp(&len(j))
                    })
                    .unwrap();
                let (a, b, apex) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
                let edge = (b - a).normalize();
                let height = (apex - a).perp_dot(edge).abs();
                assert!((height - RAMP_WIDTH_PX).abs() < 1e-3, "{height}");
                assert!(
                    edge.x.abs() > 0.05 && edge.y.abs() > 0.05,
                    "slanted: {edge}"
                );
                // Every channel's gradient is normal to the long edge; the largest goes from 0
                // to 1 over the 8 px.
                let mut steepest = 0.0f64;
                for c in [poly.color.r, poly.color.g, poly.color.b] {
                    let g = DVec2::new(c.a, c.b);
                    assert!(g.dot(edge).abs() < 1e-6, "gradient {g} along the edge");
                    assert!(c.at(a.x, a.y).abs() < 1e-6 && c.at(b.x, b.y).abs() < 1e-6);
                    steepest = steepest.max(g.length());
                }
                assert!((steepest * RAMP_WIDTH_PX - 1.0).abs() < 1e-5, "{steepest}");
                assert!(poly.depth.a.abs() < 1e-9 && poly.depth.b.abs() < 1e-9);
                depths.push(poly.depth.c);
            }
            // Distinct depths, drawn in an order unlike the depth order.
            let mut sorted = depths.clone();
            sorted.sort_by(f64::total_cmp);
            sorted.dedup();
            assert_eq!(sorted.len(), RAMP_TRIANGLES);
            assert_ne!(sorted, depths);
            // Each overlaps others.
            for (i, pi) in screen.polygons.iter().enumerate() {
                let a = pi.point_vec();
                let overlaps = screen
                    .polygons
                    .iter()
                    .enumerate()
                    .filter(|&(j, pj)| j != i && signed_area(&intersect(&a, &pj.point_vec())) > 1.0)
                    .count();
                assert!(overlaps >= 3, "{size:?}: triangle {i} overlaps {overlaps}");
            }
        }
    }
}
