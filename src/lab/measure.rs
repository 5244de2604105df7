//! One measurement: a method rendered several times on one projected scene with one filter,
//! its wall times (median and spread), its memory, and its errors against the reference
//! image (DESIGN §9: RMSE, max, edge RMSE, energy, SSIM; the seam figure on
//! `tessellated-plane`).

use std::time::{Duration, Instant};

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::filter::Filter;
use crate::geometry::ScreenScene;
use crate::imaging::LinearImage;
use crate::metrics::{ErrorReport, PixelMask, SeamSpec, footprint_inside};
use crate::raster::{Method, RenderError, Rendered};
use crate::scene::Rgb;

use super::LabError;

/// Every figure of one method on one scene with one filter.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Measurement {
    pub scene: String,
    pub filter: String,
    pub width: u32,
    pub height: u32,
    /// Canonical method spec ([`Method::spec`]).
    pub spec: String,
    /// The spec shortened by [`super::short_spec`], for tables and labels.
    pub name: String,
    /// The spec's name (`supersample`, `scanline`, …).
    pub family: String,
    /// The method's own label with its parameters (`RenderStats::method`).
    pub label: String,
    /// Timed renders.
    pub repeats: usize,
    /// Median wall time of a render, seconds.
    #[serde(with = "super::json_float")]
    pub time_median_s: f64,
    /// Fastest render, seconds.
    #[serde(with = "super::json_float")]
    pub time_min_s: f64,
    /// Slowest render, seconds.
    #[serde(with = "super::json_float")]
    pub time_max_s: f64,
    /// `time_median_s` over `point`'s median on the same scene and filter.
    #[serde(with = "super::json_float")]
    pub time_vs_point: f64,
    /// Working memory per pixel, measured by the method.
    #[serde(with = "super::json_float")]
    pub bytes_per_pixel: f64,
    pub samples: u64,
    pub fragments: u64,
    pub overflows: u64,
    /// RMSE over every pixel and channel, linear light.
    #[serde(with = "super::json_float")]
    pub rmse: f64,
    /// PSNR (peak 1), dB; `inf` when equal to the reference.
    #[serde(with = "super::json_float")]
    pub psnr_db: f64,
    /// Largest channel error.
    #[serde(with = "super::json_float")]
    pub max_abs: f64,
    /// RMSE over the reference's edge pixels.
    #[serde(with = "super::json_float")]
    pub edge_rmse: f64,
    /// Largest channel error over the reference's edge pixels.
    #[serde(with = "super::json_float")]
    pub edge_max_abs: f64,
    /// Total intensity against the reference's, relative.
    #[serde(with = "super::json_float")]
    pub energy_relative: f64,
    /// Mean SSIM on luminance; NaN when the image is smaller than the SSIM window.
    #[serde(with = "super::json_float")]
    pub ssim: f64,
    /// Seam deviation (max, mean) inside the tessellated plane; only for that scene.
    pub seam: Option<(f64, f64)>,
    /// The method's notes (e.g. how the reference computed its image).
    pub notes: Vec<String>,
    /// The machine the method was timed on ([`super::manifest::host_name`]).
    pub host: String,
    /// Worker threads of the renders.
    pub threads: usize,
}

/// Renders `method` `repeats` times (at least once), returning the last render and every
/// wall time.
pub fn time_renders(
    method: &Method,
    screen: &ScreenScene,
    filter: Filter,
    repeats: usize,
) -> Result<(Rendered, Vec<Duration>), RenderError> {
    let mut timed = time_rounds(&[method], screen, filter, repeats)?;
    Ok(timed.pop().expect("one method"))
}

/// Renders each of `methods` `repeats` times (at least once) in interleaved rounds — every
/// method once per round, in order — so that a drift of the machine's speed falls on every
/// method alike. Returns each method's last render and its wall times, round by round.
pub fn time_rounds(
    methods: &[&Method],
    screen: &ScreenScene,
    filter: Filter,
    repeats: usize,
) -> Result<Vec<(Rendered, Vec<Duration>)>, RenderError> {
    for method in methods {
        method.validate(screen)?;
    }
    let mut out: Vec<(Option<Rendered>, Vec<Duration>)> = methods
        .iter()
        .map(|_| (None, Vec::with_capacity(repeats.max(1))))
        .collect();
    for _ in 0..repeats.max(1) {
        for (method, (last, times)) in methods.iter().zip(&mut out) {
            // The previous render is freed first, as a long-running caller would.
            *last = None;
            let start = Instant::now();
            let r = method.render(screen, filter)?;
            times.push(start.elapsed());
            *last = Some(r);
        }
    }
    Ok(out
        .into_iter()
        .map(|(last, times)| (last.expect("at least one round"), times))
        .collect())
}

/// The median over rounds of `times[k] / baseline[k]`: the time relative to a baseline
/// measured in the same rounds ([`time_rounds`]); NaN without rounds or with a zero baseline.
pub fn paired_ratio(times: &[Duration], baseline: &[Duration]) -> f64 {
    if times.is_empty() || times.len() != baseline.len() || baseline.iter().any(Duration::is_zero) {
        return f64::NAN;
    }
    let ratios = times
        .iter()
        .zip(baseline)
        .map(|(t, b)| t.as_secs_f64() / b.as_secs_f64())
        .collect();
    median_min_max(ratios).0
}

/// Median, min and max of `times`, in seconds (0 for none).
pub fn spread(times: &[Duration]) -> (f64, f64, f64) {
    median_min_max(times.iter().map(Duration::as_secs_f64).collect())
}

/// Median, min and max of `s` (0 for none).
fn median_min_max(mut s: Vec<f64>) -> (f64, f64, f64) {
    if s.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let median = if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    };
    (median, s[0], s[n - 1])
}

/// Where the seam figure is measured, for the scene called `scene`: on `tessellated-plane`
/// the pixels whose footprint lies inside the convex hull of all its vertices, against the
/// plane's one colour; `None` elsewhere.
pub fn seam_region(scene: &str, screen: &ScreenScene, filter: Filter) -> Option<(Rgb, PixelMask)> {
    if scene != "tessellated-plane" {
        return None;
    }
    let first = screen.polygons.first()?;
    let points: Vec<DVec2> = screen.polygons.iter().flat_map(|p| p.points()).collect();
    let hull = convex_hull(&points);
    if hull.len() < 3 {
        return None;
    }
    let c = first.points().sum::<DVec2>() / first.vertices.len() as f64;
    let color = first.color.at(c.x, c.y);
    let mask = footprint_inside(screen.width, screen.height, &hull, filter.radius());
    Some((color, mask))
}

/// Convex hull (Andrew's monotone chain) in the screen-clockwise, positive-shoelace order of
/// `ScreenScene` (y down), without collinear points.
fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p: Vec<DVec2> = points.iter().copied().filter(|v| v.is_finite()).collect();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    // The chain turns left in the shoelace sense (positive area), which with y down is
    // screen-clockwise, the order ScreenScene keeps.
    hull
}

/// Renders `method` `repeats` times on `screen`, measures it against `reference`, and returns
/// the figures and the image. `point_median_s` is `point`'s median time on the same scene and
/// filter (for [`Measurement::time_vs_point`]).
#[allow(clippy::too_many_arguments)]
pub fn measure(
    scene: &str,
    screen: &ScreenScene,
    filter: Filter,
    method: &Method,
    reference: &LinearImage,
    repeats: usize,
    point_median_s: f64,
    seam: Option<&(Rgb, PixelMask)>,
) -> Result<(Measurement, LinearImage), LabError> {
    let (rendered, times) = time_renders(method, screen, filter, repeats)?;
    let report = ErrorReport::compare(
        &rendered.image,
        reference,
        seam.map(|(c, m)| SeamSpec {
            true_color: *c,
            mask: m,
        }),
    )?;
    Ok((
        from_report(
            scene,
            screen,
            filter,
            method,
            &rendered,
            &times,
            point_median_s,
            &report,
        ),
        rendered.image,
    ))
}

/// The figures of a render already made and measured.
#[allow(clippy::too_many_arguments)]
pub fn from_report(
    scene: &str,
    screen: &ScreenScene,
    filter: Filter,
    method: &Method,
    rendered: &Rendered,
    times: &[Duration],
    point_median_s: f64,
    report: &ErrorReport,
) -> Measurement {
    let (median, min, max) = spread(times);
    let s = &rendered.stats;
    Measurement {
        scene: scene.to_string(),
        filter: filter.name().to_string(),
        width: screen.width,
        height: screen.height,
        spec: method.spec(),
        name: super::short_spec(&method.spec()),
        family: super::family(method),
        label: s.method.clone(),
        repeats: times.len(),
        time_median_s: median,
        time_min_s: min,
        time_max_s: max,
        time_vs_point: if point_median_s > 0.0 {
            median / point_median_s
        } else {
            f64::NAN
        },
        bytes_per_pixel: s.bytes_per_pixel,
        samples: s.samples,
        fragments: s.fragments,
        overflows: s.overflows,
        rmse: report.all.rmse,
        psnr_db: report.all.psnr_db,
        max_abs: report.all.max_abs,
        edge_rmse: report.edges.rmse,
        edge_max_abs: report.edges.max_abs,
        energy_relative: report.energy.relative,
        ssim: report.ssim.unwrap_or(f64::NAN),
        seam: report.seam.map(|x| (x.max, x.mean)),
        notes: s.notes.clone(),
        host: super::manifest::host_name().to_string(),
        threads: super::manifest::thread_count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::clip::signed_area;

    #[test]
    fn spread_is_median_min_max() {
        let ms = |v: u64| Duration::from_millis(v);
        assert_eq!(spread(&[ms(3), ms(1), ms(2)]), (0.002, 0.001, 0.003));
        assert_eq!(
            spread(&[ms(4), ms(1), ms(2), ms(3)]),
            (0.0025, 0.001, 0.004)
        );
        assert_eq!(spread(&[]), (0.0, 0.0, 0.0));
    }

    #[test]
    fn paired_ratio_is_the_median_of_the_rounds_ratios() {
        let ms = |v: u64| Duration::from_millis(v);
        // Ratios 2, 4 and 3; the ratio of the medians (4 ms / 1 ms) would say 4.
        let times = [ms(2), ms(4), ms(6)];
        assert_eq!(paired_ratio(&times, &[ms(1), ms(1), ms(2)]), 3.0);
        assert_eq!(paired_ratio(&times, &times), 1.0);
        assert!(paired_ratio(&times, &[ms(1), ms(1)]).is_nan());
        assert!(paired_ratio(&times, &[ms(1), ms(0), ms(1)]).is_nan());
        assert!(paired_ratio(&[], &[]).is_nan());
    }

    #[test]
    fn rounds_time_every_method_each_round_and_keep_its_last_render() {
        let mut scene = ScreenScene::new(8, 8, glam::Vec3::ZERO);
        scene.push_flat(
            &crate::geometry::clip::rect(1.3, 1.3, 6.6, 6.2),
            0.5,
            glam::Vec3::ONE,
        );
        let methods = [Method::Point, "records".parse::<Method>().unwrap()];
        let timed = time_rounds(&[&methods[0], &methods[1]], &scene, Filter::Box, 3).unwrap();
        assert_eq!(timed.len(), 2);
        for ((rendered, times), m) in timed.iter().zip(&methods) {
            assert_eq!(times.len(), 3);
            assert_eq!(rendered.image, m.render(&scene, Filter::Box).unwrap().image);
        }
        assert_eq!(
            time_rounds(&[&methods[0]], &scene, Filter::Box, 0).unwrap()[0]
                .1
                .len(),
            1
        );
    }

    #[test]
    fn hull_of_a_square_with_inner_points_is_the_square_clockwise() {
        let mut pts = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(4.0, 0.0),
            DVec2::new(4.0, 4.0),
            DVec2::new(0.0, 4.0),
            DVec2::new(2.0, 0.0), // collinear, dropped
        ];
        pts.extend((1..4).map(|i| DVec2::splat(i as f64)));
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4, "{h:?}");
        assert!(
            (signed_area(&h) - 16.0).abs() < 1e-12,
            "{}",
            signed_area(&h)
        );
    }
}
