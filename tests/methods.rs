//! Depth priority and the scanline method, against the reference and the records
//! method: where priority is right, where the paper says it is wrong, and how scanline
//! converges. Figures are printed (`-- --nocapture`).

mod support;

use glam::Vec3;
use prefilter::filter::Filter;
use prefilter::metrics::{errors, footprint_inside, seam_deviation};
use support::{FLAT_SCENES, REFERENCE, render, rmse, screen, screen_at};

#[test]
fn priority_leaks_the_background_along_shared_edges_unless_it_uses_adjacency() {
    let s = screen("tessellated-plane", 96, 96);
    let color = s.polygons[0].color.at(0.0, 0.0);
    let contrast = (color - s.background).abs().max_element();
    // Pixels whose footprint lies inside the plane: shrink the plane's outline by the radius.
    for f in [Filter::Box, Filter::Tent2] {
        let outline = hull(&s);
        let inside = footprint_inside(s.width, s.height, &outline, f.radius());
        let plain = seam_deviation(&render("priority", &s, f), color, &inside).unwrap();
        let adjacency =
            seam_deviation(&render("priority/adjacency", &s, f), color, &inside).unwrap();
        let records = seam_deviation(&render("records", &s, f), color, &inside).unwrap();
        println!(
            "tessellated-plane {f}: seam max/contrast — priority {:.3}, priority/adjacency {:.2e}, records {:.2e} (mean {:.3} / {:.2e} / {:.2e})",
            plain.max / contrast as f64,
            adjacency.max / contrast as f64,
            records.max / contrast as f64,
            plain.mean / contrast as f64,
            adjacency.mean / contrast as f64,
            records.mean / contrast as f64
        );
        assert!(
            plain.max > 0.2 * contrast as f64,
            "plain priority seams {}",
            plain.max
        );
        assert!(adjacency.max < 1e-5, "adjacency seams {}", adjacency.max);
    }
}

fn hull(s: &prefilter::geometry::ScreenScene) -> Vec<glam::DVec2> {
    // The tessellated plane is a rotated square: its outline is the convex hull of its vertices.
    let pts: Vec<glam::DVec2> = s.polygons.iter().flat_map(|p| p.points()).collect();
    let c = pts.iter().copied().sum::<glam::DVec2>() / pts.len() as f64;
    let mut far: Vec<glam::DVec2> = Vec::new();
    for dir in 0..4 {
        let a = std::f64::consts::FRAC_PI_4 + dir as f64 * std::f64::consts::FRAC_PI_2;
        let d = glam::DVec2::new(a.cos(), a.sin());
        let corner = pts
            .iter()
            .copied()
            .max_by(|p, q| (*p - c).dot(d).total_cmp(&(*q - c).dot(d)))
            .unwrap();
        far.push(corner);
    }
    if prefilter::geometry::clip::signed_area(&far) < 0.0 {
        far.reverse();
    }
    far
}

#[test]
fn priority_is_right_on_layered_scenes_without_shared_edges() {
    // Separate polygons, no shared edges: compositing by coverage is exact where no two
    // edges meet in one footprint.
    for name in ["small-objects", "slender-triangle"] {
        let s = screen_at(name, 64, 64, 3.0);
        for f in [Filter::Box, Filter::Tent2] {
            let e = rmse(&render("priority", &s, f), &render(REFERENCE, &s, f));
            println!("{name} {f}: priority RMSE {e:.2e}");
            assert!(e < 1e-3, "{name} {f}: {e}");
        }
    }
    // Where two disjoint polygons share one footprint (thin bars, wedges), alpha compositing
    // treats their coverages as independent — "there is no way of knowing whether two
    // surfaces involved in the same sample lie next to each other or overlap" — and the
    // error is F₁F₂ times the contrast: measured, not hidden.
    for name in ["picket-fence", "siemens-star"] {
        let s = screen_at(name, 64, 64, 3.0);
        let reference = render(REFERENCE, &s, Filter::Tent2);
        let pri = rmse(&render("priority", &s, Filter::Tent2), &reference);
        let rec = rmse(&render("records", &s, Filter::Tent2), &reference);
        println!(
            "{name} tent2: priority {pri:.2e} (neighbours in one footprint), records {rec:.2e}"
        );
        assert!(pri > 10.0 * rec);
    }
}

#[test]
fn priority_is_wrong_where_the_paper_says_and_records_and_scanline_are_not() {
    for name in ["interpenetrating", "cyclic-overlap"] {
        let s = screen(name, 64, 64);
        for f in [Filter::Box, Filter::Tent2] {
            let reference = render(REFERENCE, &s, f);
            let errs = |spec: &str| errors(&render(spec, &s, f), &reference).unwrap();
            let (pri, rec, scan) = (errs("priority"), errs("records"), errs("scanline/16"));
            println!(
                "{name} {f}: RMSE / max — priority {:.2e} / {:.3}, records {:.2e} / {:.3}, scanline {:.2e} / {:.3}",
                pri.rmse, pri.max_abs, rec.rmse, rec.max_abs, scan.rmse, scan.max_abs
            );
            // Wrong over a whole region (one polygon shown in front where it is behind): the
            // full colour difference of the two surfaces there.
            assert!(pri.max_abs > 0.1, "{name}: priority max {}", pri.max_abs);
            assert!(pri.max_abs > 4.0 * rec.max_abs.max(scan.max_abs));
            assert!(rec.rmse < 2e-3 && scan.rmse < 2e-3);
            assert!(pri.rmse > 5.0 * rec.rmse.max(scan.rmse));
        }
    }
}

#[test]
fn scanline_converges_as_sub_scanlines_grow() {
    for name in ["siemens-star", "slender-triangle", "zone-plate"] {
        let s = screen_at(name, 64, 64, 3.0);
        let reference = render(REFERENCE, &s, Filter::Box);
        let errs: Vec<f64> = [1, 4, 16, 64]
            .iter()
            .map(|n| {
                rmse(
                    &render(&format!("scanline/{n}"), &s, Filter::Box),
                    &reference,
                )
            })
            .collect();
        let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log(4.0)).collect();
        let show: Vec<String> = errs.iter().map(|e| format!("{e:.2e}")).collect();
        println!(
            "{name}: scanline RMSE at n = 1, 4, 16, 64: {show:?}; observed order {orders:.2?}"
        );
        for w in errs.windows(2) {
            assert!(w[1] < w[0], "{name}: {errs:?}");
        }
        // At least first order in 1/n overall (the midpoint rule in y; nearly horizontal edges
        // and vertices keep it from the full second order).
        assert!(errs[0] / errs[3] > 64.0 * 0.5, "{name}: {errs:?}");
    }
}

#[test]
fn scanline_agrees_with_records_on_every_flat_scene() {
    for name in FLAT_SCENES {
        let n = if name == "crow-parabolas" { 128 } else { 64 };
        let s = screen_at(name, n, n, 3.0);
        for f in [Filter::Box, Filter::Tent2] {
            let d = rmse(&render("scanline/64", &s, f), &render("records", &s, f));
            println!("{name} {f}: scanline/64 vs records {d:.2e}");
            assert!(d < 2e-3, "{name} {f}: {d}");
        }
    }
}

#[test]
fn exact_reference_dense_supersampler_and_scanline_agree_on_layered_scenes() {
    for name in ["behind-edge", "small-objects", "siemens-star", "deep-stack"] {
        let mut s = screen_at(name, 48, 48, 3.0);
        s.background = Vec3::new(0.2, 0.3, 0.4);
        for f in [Filter::Box, Filter::Tent2] {
            let exact = render("reference/exact", &s, f);
            let dense = render("reference/supersampled/samples=4096", &s, f);
            let scan = render("scanline/64", &s, f);
            let (a, b, c) = (
                rmse(&exact, &dense),
                rmse(&exact, &scan),
                rmse(&dense, &scan),
            );
            println!(
                "{name} {f}: exact~dense {a:.2e}, exact~scanline {b:.2e}, dense~scanline {c:.2e}"
            );
            assert!(
                exact.pixels.iter().all(|p| p.is_finite()),
                "{name} is not layered"
            );
            assert!(a < 1e-3 && b < 1e-3 && c < 1e-3);
        }
    }
}

#[test]
fn every_scene_renders_with_every_method_at_several_sizes() {
    for p in prefilter::scene::patterns::all() {
        for (w, h) in [(17, 9), (40, 40)] {
            let s = screen_at(p.name, w, h, 1.5);
            for spec in [
                "point",
                "supersample/2",
                "supersample/jittered:2",
                "records/k=2",
                "priority/adjacency",
                "scanline/2",
            ] {
                for f in [Filter::Box, Filter::Mitchell] {
                    let img = render(spec, &s, f);
                    assert_eq!((img.width, img.height), (w, h));
                    assert!(
                        img.pixels.iter().all(|c| c.is_finite()),
                        "{} {spec} {f}: non-finite pixel",
                        p.name
                    );
                }
            }
        }
    }
}

#[test]
fn a_polygon_crossing_the_camera_plane_renders_its_visible_part_only() {
    use prefilter::scene::{Camera, Lighting, Material, Mesh, Scene};
    // A floor quad running from behind the camera to far in front of it.
    let mut mesh = Mesh::new(0);
    mesh.push_polygon_at(&[
        Vec3::new(-1.0, -1.0, 5.0),
        Vec3::new(1.0, -1.0, 5.0),
        Vec3::new(1.0, -1.0, -20.0),
        Vec3::new(-1.0, -1.0, -20.0),
    ]);
    let scene = Scene {
        meshes: vec![mesh],
        materials: vec![Material {
            double_sided: true,
            ..Material::unlit(Vec3::ONE)
        }],
        camera: Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), 1.0, 0.1, Some(100.0)),
        lighting: Lighting::default(),
        background: Vec3::ZERO,
        width: 64,
        height: 64,
    };
    let s = prefilter::geometry::project(&scene, 64, 64);
    assert_eq!(s.stats.near_clipped, 1);
    let img = render("point", &s, Filter::Box);
    // Where the ray through a pixel centre meets the floor y = -1: y_ndc = -f/d.
    let f = 1.0 / 0.5f64.tan();
    let (mut wrong, mut lit_count) = (0, 0);
    for y in 0..64 {
        for x in 0..64 {
            let lit = img.get(x, y).x > 0.5;
            lit_count += usize::from(lit);
            let x_ndc = (x as f64 + 0.5) / 32.0 - 1.0;
            let y_ndc = 1.0 - (y as f64 + 0.5) / 32.0;
            if y_ndc >= 0.0 {
                // Above the horizon: the part behind the camera must not wrap around.
                assert!(!lit, "pixel ({x}, {y}) above the horizon is lit");
                continue;
            }
            let d = -f / y_ndc;
            let x_world = x_ndc * d / f;
            // Clearly inside or clearly outside (a pixel away from the floor's outline).
            let inside = d < 19.0 && x_world.abs() < 1.0 - 2.0 * d / (32.0 * f);
            let outside = d > 21.0 || x_world.abs() > 1.0 + 2.0 * d / (32.0 * f);
            if (inside && !lit) || (outside && lit) {
                wrong += 1;
            }
        }
    }
    assert!(lit_count > 100, "only {lit_count} pixels of floor");
    assert_eq!(wrong, 0);
}

/// Rectangles at distinct depths with integer top and bottom sides (on every sub-scanline
/// boundary) and arbitrary left and right ones, each with the colour ramp `gradient(k)`.
fn ramped_rectangles(gradient: impl Fn(usize) -> (f64, f64)) -> prefilter::geometry::ScreenScene {
    use prefilter::geometry::{ColorPlane, Plane, ScreenScene, clip};
    let mut s = ScreenScene::new(24, 16, Vec3::new(0.8, 0.8, 0.7));
    for k in 0..6 {
        let x0 = 1.3 + 3.1 * k as f64;
        let y0 = (1 + (k * 5) % 7) as f64;
        let rect = clip::rect(x0, y0, x0 + 6.77, y0 + 6.0);
        let id = s
            .push_flat(&rect, 0.1 + 0.13 * ((k * 4) % 6) as f64, Vec3::ZERO)
            .unwrap();
        let (a, b) = gradient(k);
        let plane = |c: f64| Plane {
            a,
            b,
            c: c - a * x0 - b * y0,
        };
        let p = &mut s.polygons[id as usize];
        p.color = ColorPlane {
            r: plane(0.1),
            g: plane(0.5),
            b: plane(0.9),
        };
        for v in &mut p.vertices {
            v.color = p.color.at(v.pos.x, v.pos.y);
        }
    }
    s
}

#[test]
fn scanline_integrates_colour_exactly_along_its_sub_scanlines() {
    // Colour ramps along x over rectangles whose horizontal sides lie on sub-scanline
    // boundaries: every visible segment is a rectangle and its colour is linear along it
    // (`c₀ ΔS + c₁ ΔM`), so scanline is exact for any n — to the f32 rounding of the images.
    let along_x = ramped_rectangles(|k| (0.1 * (k as f64 - 2.5), 0.0));
    // Ramps along y too: each sub-scanline takes its colour at its own y (the rectangle rule,
    // as for its coverage), exact where the footprint lies inside a surface in y and
    // converging with n where a horizontal edge cuts it.
    let both = ramped_rectangles(|k| (0.1 * (k as f64 - 2.5), 0.05 * (3.0 - k as f64)));
    for f in [Filter::Box, Filter::Tent2, Filter::Mitchell] {
        let reference = render(REFERENCE, &along_x, f);
        for n in [1, 4] {
            let e = errors(&render(&format!("scanline/{n}"), &along_x, f), &reference).unwrap();
            println!("ramps along x, {f}, scanline/{n}: max {:.2e}", e.max_abs);
            assert!(e.max_abs < 3e-7, "{f} n={n}: {}", e.max_abs);
        }
        let reference = render(REFERENCE, &both, f);
        let e: Vec<f64> = [1, 4, 16]
            .iter()
            .map(|n| rmse(&render(&format!("scanline/{n}"), &both, f), &reference))
            .collect();
        println!(
            "ramps along x and y, {f}, scanline/1, 4, 16: RMSE {:.2e} {:.2e} {:.2e}",
            e[0], e[1], e[2]
        );
        if f == Filter::Box {
            // The box's footprint ends on pixel rows, which are sub-scanline boundaries: the
            // strips' y-terms cancel about each centre.
            assert!(e.iter().all(|&e| e < 3e-7), "{f}: {e:?}");
        } else {
            assert!(e[1] < e[0] / 8.0 && e[2] < e[1] / 8.0, "{f}: {e:?}");
        }
    }
}

/// One polygon with an affine colour over the background: its pixel values are
/// `bg·(1 − F) + c(c)·F + ∇c·M` with `F` and `M` known in closed form, and `exact(i, j)` gives
/// `(F, M)` at each pixel. Returns the largest difference of priority from that, and of the
/// centre-colour composite `bg·(1 − F) + c(c)·F` from it (what exact shading corrects).
fn priority_against_closed_form(
    points: &[glam::DVec2],
    f: Filter,
    exact: impl Fn(glam::DVec2) -> (f64, glam::DVec2),
) -> (f64, f64) {
    use prefilter::geometry::{ColorPlane, Plane, ScreenScene};
    let mut s = ScreenScene::new(12, 10, Vec3::new(0.8, 0.75, 0.7));
    s.push_flat(points, 0.5, Vec3::ZERO).unwrap();
    let plane = |a: f64, b: f64, c: f64| Plane { a, b, c };
    let p = &mut s.polygons[0];
    p.color = ColorPlane {
        r: plane(0.06, -0.03, 0.2),
        g: plane(-0.05, 0.07, 0.5),
        b: plane(0.02, 0.04, 0.1),
    };
    for v in &mut p.vertices {
        v.color = p.color.at(v.pos.x, v.pos.y);
    }
    let color = s.polygons[0].color;
    let bg = s.background.as_dvec3();
    let image = render("priority", &s, f);
    let (mut err, mut centre_err) = (0.0f64, 0.0f64);
    for j in 0..s.height {
        for i in 0..s.width {
            let c = glam::DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
            let (cov, m) = exact(c);
            let ch = |p: &Plane| p.at(c.x, c.y);
            let at_c = glam::DVec3::new(ch(&color.r), ch(&color.g), ch(&color.b));
            let slope = |p: &Plane| p.a * m.x + p.b * m.y;
            let grad = glam::DVec3::new(slope(&color.r), slope(&color.g), slope(&color.b));
            let want = bg * (1.0 - cov) + at_c * cov + grad;
            let got = image.get(i, j).as_dvec3();
            err = err.max((got - want).abs().max_element());
            centre_err = centre_err.max(grad.abs().max_element());
        }
    }
    (err, centre_err)
}

#[test]
fn priority_integrates_an_affine_colour_over_its_coverage_exactly() {
    use glam::DVec2;
    use prefilter::geometry::clip;
    // The box over a slanted triangle: `F` and `M` of the triangle's part of the pixel square,
    // its area and first moment by the shoelace sums.
    let tri = [
        DVec2::new(1.3, 1.7),
        DVec2::new(10.6, 2.9),
        DVec2::new(4.2, 8.8),
    ];
    let (err, centre) = priority_against_closed_form(&tri, Filter::Box, |c| {
        let q = clip::intersect(
            &clip::rect(c.x - 0.5, c.y - 0.5, c.x + 0.5, c.y + 0.5),
            &tri,
        );
        let (mut area, mut moment) = (0.0, DVec2::ZERO);
        for k in 0..q.len() {
            let (a, b) = (q[k] - c, q[(k + 1) % q.len()] - c);
            let cross = a.perp_dot(b);
            area += cross / 2.0;
            moment += (a + b) * cross / 6.0;
        }
        (area, moment)
    });
    // To the f32 rounding of the image: half an ulp below 1 is 3e-8.
    println!("box, slanted triangle: max {err:.2e} (centre colour {centre:.2e})");
    assert!(err < 6e-8, "box: {err}");
    assert!(centre > 1e-3, "box: centre colour off by only {centre}");
    // Every filter over an axis-aligned rectangle: the integrals are separable, products of
    // the kernel's 1-D partial sums `S` and first moments `T`.
    let (x0, y0, x1, y1) = (2.3, 1.6, 9.45, 7.2);
    for f in Filter::ALL {
        let (s, t) = (|v: f64| f.partial_sum(v), |v: f64| f.first_moment(v));
        let (err, centre) = priority_against_closed_form(&clip::rect(x0, y0, x1, y1), f, |c| {
            let (sx, sy) = (s(x1 - c.x) - s(x0 - c.x), s(y1 - c.y) - s(y0 - c.y));
            let (tx, ty) = (t(x1 - c.x) - t(x0 - c.x), t(y1 - c.y) - t(y0 - c.y));
            (sx * sy, DVec2::new(tx * sy, sx * ty))
        });
        println!("{f}, rectangle: max {err:.2e} (centre colour {centre:.2e})");
        assert!(err < 6e-8, "{f}: {err}");
        assert!(centre > 1e-3, "{f}: centre colour off by only {centre}");
    }
}
