//! Charts for the lab (DESIGN §9: "speed-vs-accuracy and memory-vs-accuracy charts (Pareto
//! fronts)"), drawn with plotters into PNG and SVG from one description.
//!
//! Text needs a font, and a bare machine may have none: the bundled DejaVu Sans
//! ([`crate::imaging::font::DEJAVU_SANS`]) is registered with plotters' `ab_glyph` backend as
//! `sans-serif` on first use, so charts draw their text without any system font or
//! fontconfig.
//!
//! Each method family keeps one colour in every chart ([`family_color`]); series of one
//! family in one chart differ by their markers. The legend stands in a column of its own
//! right of the plot, never over the data.
//!
//! On a logarithmic axis, values that are not positive (an error of exactly zero) are drawn at
//! the axis floor, half the smallest positive value shown.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::LabError;
use crate::imaging::font::DEJAVU_SANS;
use crate::output::write_file;

/// The family name it is registered under.
const FAMILY: &str = "sans-serif";
/// Bitmap chart size, pixels.
pub const CHART_SIZE: (u32, u32) = (960, 640);

static REGISTER: Once = Once::new();

/// Registers the bundled font with plotters (once per process).
fn ensure_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType file shipped with the crate; a failure here would
        // leave charts without text, which the chart tests would catch.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS);
    });
}

/// One series of a chart.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub name: String,
    /// The method family the series belongs to (`records`, `scanline`, …): it picks the
    /// colour, the same in every chart.
    pub family: String,
    pub points: Vec<(f64, f64)>,
    /// Join the points (in the order given) with a line.
    pub line: bool,
    /// Text drawn beside a point, e.g. an overflow count.
    pub annotations: Vec<((f64, f64), String)>,
}

/// A chart: axes, series and optionally a Pareto front.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    pub series: Vec<Series>,
    /// Points of the Pareto front, in increasing x; marked with rings and joined.
    pub front: Vec<(f64, f64)>,
}

/// The colour of each built-in method family, in every chart.
const FAMILY_COLORS: [(&str, RGBColor); 6] = [
    ("point", RGBColor(31, 119, 180)),
    ("supersample", RGBColor(255, 127, 14)),
    ("scanline", RGBColor(44, 160, 44)),
    ("records", RGBColor(214, 39, 40)),
    ("priority", RGBColor(148, 103, 189)),
    ("reference", RGBColor(64, 64, 64)),
];

/// Colours of other families, chosen by a stable hash of the family's name.
const OTHER_COLORS: [RGBColor; 4] = [
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of a method family: fixed for the built-in ones, and for any other the same
/// in every chart (a stable hash of its name).
pub fn family_color(family: &str) -> RGBColor {
    FAMILY_COLORS
        .iter()
        .find(|(f, _)| *f == family)
        .map_or_else(
            || {
                let mut h = super::shard::Fnv1a::new();
                h.write(family.as_bytes());
                OTHER_COLORS[(h.finish() % OTHER_COLORS.len() as u64) as usize]
            },
            |&(_, c)| c,
        )
}

/// Marker shapes, in the order series of one family take them: disc, triangle, square,
/// cross, diamond, ring.
const SHAPES: usize = 6;

/// The corners of the diamond marker around its centre, pixels.
const DIAMOND: [(i32, i32); 4] = [(0, -6), (6, 0), (0, 6), (-6, 0)];

/// How each series is drawn: its family's colour and, counting the series of the same
/// family before it, its marker shape.
fn styles(series: &[Series]) -> Vec<(RGBColor, usize)> {
    series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let before = series[..i].iter().filter(|t| t.family == s.family).count();
            (family_color(&s.family), before)
        })
        .collect()
}

/// The legend's font size, line height and the room of its marker, pixels.
const LEGEND_FONT: u32 = 13;
const LEGEND_LINE: i32 = 20;
const LEGEND_MARK: i32 = 34;
/// Top of the legend's first line and the room kept under its last, pixels.
const LEGEND_TOP: i32 = 48;
const LEGEND_BOTTOM: i32 = 24;

/// One line of the legend.
struct LegendEntry {
    label: String,
    color: RGBColor,
    /// Marker shape; `None` for the Pareto front's ring.
    shape: Option<usize>,
    line: bool,
}

/// An axis range: `[min, max]` of the values, padded, with the floor for log axes.
#[derive(Clone, Copy, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    /// Value that non-positive values are drawn at (log axes only).
    floor: f64,
}

fn axis(values: impl Iterator<Item = f64>, log: bool) -> Axis {
    let finite: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if log {
        let pos = finite.iter().copied().filter(|&v| v > 0.0);
        let min = pos.clone().fold(f64::INFINITY, f64::min);
        let max = pos.fold(0.0f64, f64::max);
        let (min, max) = if min.is_finite() {
            (min, max)
        } else {
            (1.0, 1.0)
        };
        let floor = min / 2.0;
        let lo = if finite.iter().any(|&v| v <= 0.0) {
            floor
        } else {
            min
        };
        let (lo, hi) = (lo / 1.5, max * 1.5);
        Axis { lo, hi, floor }
    } else {
        let min = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let max = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (min, max) = if min.is_finite() {
            (min, max)
        } else {
            (0.0, 1.0)
        };
        let pad = if max > min {
            (max - min) * 0.05
        } else {
            min.abs().max(1.0) * 0.5
        };
        Axis {
            lo: min - pad,
            hi: max + pad,
            floor: f64::NEG_INFINITY,
        }
    }
}

impl Axis {
    fn place(&self, v: f64, log: bool) -> f64 {
        if log && v <= 0.0 { self.floor } else { v }
    }
}

impl Chart {
    /// Writes `stem.png` and `stem.svg`, returning both paths. Each is drawn in memory and
    /// written whole or not at all ([`crate::output`]).
    pub fn write(&self, stem: &Path) -> Result<Vec<PathBuf>, LabError> {
        ensure_font();
        let png = stem.with_extension("png");
        let svg = stem.with_extension("svg");
        let size = (CHART_SIZE.0 + self.legend_width(), CHART_SIZE.1);
        let (w, h) = size;
        let mut rgb = vec![0u8; 3 * w as usize * h as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            self.draw(&root).map_err(|reason| LabError::Chart {
                path: png.clone(),
                reason,
            })?;
            root.present().map_err(|e| LabError::Chart {
                path: png.clone(),
                reason: e.to_string(),
            })?;
        }
        let bitmap = image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| LabError::Chart {
            path: png.clone(),
            reason: "the bitmap has the wrong size".into(),
        })?;
        let mut encoded = std::io::Cursor::new(Vec::new());
        bitmap
            .write_to(&mut encoded, image::ImageFormat::Png)
            .map_err(|e| LabError::Chart {
                path: png.clone(),
                reason: e.to_string(),
            })?;
        write_file(&png, encoded.get_ref()).map_err(LabError::io(&png))?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            self.draw(&root).map_err(|reason| LabError::Chart {
                path: svg.clone(),
                reason,
            })?;
            root.present().map_err(|e| LabError::Chart {
                path: svg.clone(),
                reason: e.to_string(),
            })?;
        }
        write_file(&svg, text.as_bytes()).map_err(LabError::io(&svg))?;
        Ok(vec![png, svg])
    }

    fn all_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(self.front.iter().copied())
    }

    /// The legend's lines: the Pareto front's, then one per series.
    fn legend(&self) -> Vec<LegendEntry> {
        let front = (!self.front.is_empty()).then(|| LegendEntry {
            label: "Pareto front".into(),
            color: BLACK,
            shape: None,
            line: self.front.len() > 1,
        });
        front
            .into_iter()
            .chain(
                self.series
                    .iter()
                    .zip(styles(&self.series))
                    .map(|(s, (color, shape))| LegendEntry {
                        label: s.name.clone(),
                        color,
                        shape: Some(shape),
                        line: s.line,
                    }),
            )
            .collect()
    }

    /// Lines of the legend per column.
    fn legend_rows() -> usize {
        ((CHART_SIZE.1 as i32 - LEGEND_TOP - LEGEND_BOTTOM) / LEGEND_LINE).max(1) as usize
    }

    /// Width of one legend column: its widest label and its marker.
    fn legend_column_width(&self) -> u32 {
        let font = (FAMILY, LEGEND_FONT).into_font();
        let widest = self
            .legend()
            .iter()
            .map(|e| {
                font.box_size(&e.label)
                    .map_or(8 * e.label.len() as u32, |b| b.0)
            })
            .max()
            .unwrap_or(0);
        LEGEND_MARK as u32 + widest + 16
    }

    /// Width of the legend's area right of the plot (nothing without a legend).
    fn legend_width(&self) -> u32 {
        let n = self.legend().len();
        if n == 0 {
            return 0;
        }
        let columns = n.div_ceil(Self::legend_rows()) as u32;
        columns * self.legend_column_width()
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (plot, legend) = root.split_horizontally(CHART_SIZE.0);
        self.draw_legend(&legend)?;
        let x = axis(self.all_points().map(|p| p.0), self.x_log);
        let y = axis(self.all_points().map(|p| p.1), self.y_log);
        match (self.x_log, self.y_log) {
            (true, true) => self.plot(
                &plot,
                (x.lo..x.hi).log_scale(),
                (y.lo..y.hi).log_scale(),
                x,
                y,
            ),
            (true, false) => self.plot(&plot, (x.lo..x.hi).log_scale(), y.lo..y.hi, x, y),
            (false, true) => self.plot(&plot, x.lo..x.hi, (y.lo..y.hi).log_scale(), x, y),
            (false, false) => self.plot(&plot, x.lo..x.hi, y.lo..y.hi, x, y),
        }
    }

    /// The legend, in columns of [`Self::legend_rows`] lines, in its own area.
    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let column = self.legend_column_width() as i32;
        let font = (FAMILY, LEGEND_FONT).into_font().color(&BLACK);
        for (i, e) in self.legend().iter().enumerate() {
            let x = (i / Self::legend_rows()) as i32 * column + 4;
            let y = LEGEND_TOP + (i % Self::legend_rows()) as i32 * LEGEND_LINE;
            let mid = (x + LEGEND_MARK / 2 - 4, y);
            if e.line {
                let stroke = match e.shape {
                    Some(_) => e.color.stroke_width(2),
                    None => BLACK.mix(0.35).stroke_width(6),
                };
                area.draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_MARK - 8, y)],
                    stroke,
                ))
                .map_err(err)?;
            }
            let c = e.color;
            match e.shape.map(|s| s % SHAPES) {
                Some(0) => area.draw(&Circle::new(mid, 5, c.filled())),
                Some(1) => area.draw(&TriangleMarker::new(mid, 6, c.filled())),
                Some(2) => area.draw(
                    &(EmptyElement::at(mid) + Rectangle::new([(-4, -4), (4, 4)], c.filled())),
                ),
                Some(3) => area.draw(&Cross::new(mid, 5, c.stroke_width(2))),
                Some(4) => area.draw(&(EmptyElement::at(mid) + Polygon::new(DIAMOND, c.filled()))),
                Some(_) => area.draw(&Circle::new(mid, 5, c.stroke_width(2))),
                None => area.draw(&Circle::new(mid, 7, BLACK.stroke_width(2))),
            }
            .map_err(err)?;
            area.draw(&Text::new(
                e.label.clone(),
                (x + LEGEND_MARK, y - LEGEND_FONT as i32 / 2 - 1),
                font.clone(),
            ))
            .map_err(err)?;
        }
        Ok(())
    }

    fn plot<DB, XR, YR>(
        &self,
        root: &DrawingArea<DB, Shift>,
        x_range: XR,
        y_range: YR,
        x: Axis,
        y: Axis,
    ) -> Result<(), String>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        XR: AsRangedCoord<Value = f64>,
        YR: AsRangedCoord<Value = f64>,
        XR::CoordDescType: ValueFormatter<f64>,
        YR::CoordDescType: ValueFormatter<f64>,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let place = |p: (f64, f64)| (x.place(p.0, self.x_log), y.place(p.1, self.y_log));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FAMILY, 22))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(x_range, y_range)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            // Few enough tick labels that a log axis's never run together.
            .x_labels(7)
            .y_labels(9)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .x_label_formatter(&|v| short_number(*v))
            .y_label_formatter(&|v| short_number(*v))
            .draw()
            .map_err(err)?;

        if self.front.len() > 1 {
            chart
                .draw_series(LineSeries::new(
                    self.front.iter().map(|&p| place(p)),
                    BLACK.mix(0.35).stroke_width(6),
                ))
                .map_err(err)?;
        }
        if !self.front.is_empty() {
            chart
                .draw_series(
                    self.front
                        .iter()
                        .map(|&p| Circle::new(place(p), 9, BLACK.stroke_width(2))),
                )
                .map_err(err)?;
        }
        for (s, (c, shape)) in self.series.iter().zip(styles(&self.series)) {
            let pts: Vec<(f64, f64)> = s.points.iter().map(|&p| place(p)).collect();
            if s.line && pts.len() > 1 {
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                    .map_err(err)?;
            }
            let pts = pts.iter().copied();
            match shape % SHAPES {
                0 => chart.draw_series(pts.map(|p| Circle::new(p, 5, c.filled()))),
                1 => chart.draw_series(pts.map(|p| TriangleMarker::new(p, 6, c.filled()))),
                2 => {
                    chart.draw_series(pts.map(|p| {
                        EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], c.filled())
                    }))
                }
                3 => chart.draw_series(pts.map(|p| Cross::new(p, 5, c.stroke_width(2)))),
                4 => chart.draw_series(
                    pts.map(|p| EmptyElement::at(p) + Polygon::new(DIAMOND, c.filled())),
                ),
                _ => chart.draw_series(pts.map(|p| Circle::new(p, 5, c.stroke_width(2)))),
            }
            .map_err(err)?;
            chart
                .draw_series(s.annotations.iter().map(|&(p, ref text)| {
                    EmptyElement::at(place(p))
                        + Text::new(text.clone(), (6, -14), (FAMILY, 12).into_font().color(&c))
                }))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// A tick label: up to 3 significant digits, scientific outside `[1e-3, 1e5)`.
fn short_number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{:.3}", v);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        let t = format!("{v:.digits$}");
        if t.len() < s.len() { t } else { s.to_string() }
    } else {
        format!("{v:.0e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axis_floor_sits_below_the_smallest_positive_value() {
        let a = axis([0.0, 0.01, 1.0].into_iter(), true);
        assert_eq!(a.floor, 0.005);
        assert!(a.lo < a.floor && a.hi > 1.0);
        assert_eq!(a.place(0.0, true), 0.005);
        assert_eq!(a.place(0.5, true), 0.5);
        let flat = axis([2.0, 2.0].into_iter(), false);
        assert!(flat.lo < 2.0 && flat.hi > 2.0);
    }

    #[test]
    fn a_family_keeps_its_colour_and_its_series_differ_by_marker() {
        let series = |families: &[&str]| -> Vec<Series> {
            families
                .iter()
                .map(|f| Series {
                    family: f.to_string(),
                    ..Series::default()
                })
                .collect()
        };
        let a = styles(&series(&["point", "records", "scanline", "records"]));
        let b = styles(&series(&["scanline", "records", "point"]));
        assert_eq!(a[1].0, b[1].0);
        assert_eq!(a[2].0, b[0].0);
        assert_eq!(a[0].0, b[2].0);
        assert_eq!((a[1].1, a[3].1), (0, 1));
        assert_eq!(a[1].0, a[3].0);
        let colours: std::collections::HashSet<_> = FAMILY_COLORS.iter().map(|c| c.1).collect();
        assert_eq!(colours.len(), FAMILY_COLORS.len());
        assert_eq!(family_color("my-method"), family_color("my-method"));
    }

    #[test]
    fn the_legend_stands_right_of_the_plot_and_wraps_into_columns() {
        let chart = |n: usize| Chart {
            series: (0..n)
                .map(|i| Series {
                    name: format!("series {i:03}"),
                    family: "records".into(),
                    points: vec![(1.0, 1.0)],
                    ..Series::default()
                })
                .collect(),
            ..Chart::default()
        };
        assert_eq!(chart(0).legend_width(), 0);
        let one = chart(3).legend_width();
        assert!(one > 60, "{one}");
        assert_eq!(chart(Chart::legend_rows() + 1).legend_width(), 2 * one);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(short_number(0.001), "0.001");
        assert_eq!(short_number(0.25), "0.25");
        assert_eq!(short_number(100.0), "100");
        assert_eq!(short_number(1e-6), "1e-6");
        assert_eq!(short_number(0.0), "0");
    }
}
