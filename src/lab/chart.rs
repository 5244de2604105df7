//! Charts for the lab (DESIGN §9: "speed-vs-accuracy and memory-vs-accuracy charts (Pareto
//! fronts)"), drawn with plotters into PNG and SVG from one description.
//!
//! Text needs a font, and a bare machine may have none: DejaVu Sans (Bitstream Vera licence,
//! `assets/fonts/DejaVuSans-LICENSE.txt`) is bundled with `include_bytes!` and registered with
//! plotters' `ab_glyph` backend as `sans-serif` on first use, so charts draw their text
//! without any system font or fontconfig.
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
use crate::output::write_file;

/// The bundled font (DejaVu Sans).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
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
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// One series of a chart.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub name: String,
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

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of series `i`.
fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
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
        let (w, h) = CHART_SIZE;
        let mut rgb = vec![0u8; 3 * w as usize * h as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, CHART_SIZE).into_drawing_area();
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
            let root = SVGBackend::with_string(&mut text, CHART_SIZE).into_drawing_area();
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let x = axis(self.all_points().map(|p| p.0), self.x_log);
        let y = axis(self.all_points().map(|p| p.1), self.y_log);
        match (self.x_log, self.y_log) {
            (true, true) => self.plot(
                root,
                (x.lo..x.hi).log_scale(),
                (y.lo..y.hi).log_scale(),
                x,
                y,
            ),
            (true, false) => self.plot(root, (x.lo..x.hi).log_scale(), y.lo..y.hi, x, y),
            (false, true) => self.plot(root, x.lo..x.hi, (y.lo..y.hi).log_scale(), x, y),
            (false, false) => self.plot(root, x.lo..x.hi, y.lo..y.hi, x, y),
        }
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
                .map_err(err)?
                .label("Pareto front")
                .legend(|(lx, ly)| Circle::new((lx + 10, ly), 6, BLACK.stroke_width(2)));
        }
        for (i, s) in self.series.iter().enumerate() {
            let c = color(i);
            let pts: Vec<(f64, f64)> = s.points.iter().map(|&p| place(p)).collect();
            if s.line && pts.len() > 1 {
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                    .map_err(err)?;
            }
            let shape = i / PALETTE.len() % 3;
            chart
                .draw_series(pts.iter().map(move |&p| -> DynElement<DB, (f64, f64)> {
                    match shape {
                        0 => Circle::new(p, 5, c.filled()).into_dyn(),
                        1 => TriangleMarker::new(p, 6, c.filled()).into_dyn(),
                        _ => Cross::new(p, 5, c.stroke_width(2)).into_dyn(),
                    }
                }))
                .map_err(err)?
                .label(s.name.as_str())
                .legend(move |(lx, ly)| {
                    Rectangle::new([(lx, ly - 5), (lx + 18, ly + 5)], c.filled())
                });
            chart
                .draw_series(s.annotations.iter().map(|&(p, ref text)| {
                    EmptyElement::at(place(p))
                        + Text::new(text.clone(), (6, -14), (FAMILY, 12).into_font().color(&c))
                }))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FAMILY, 13))
            .draw()
            .map_err(err)?;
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
    fn tick_labels_are_short() {
        assert_eq!(short_number(0.001), "0.001");
        assert_eq!(short_number(0.25), "0.25");
        assert_eq!(short_number(100.0), "100");
        assert_eq!(short_number(1e-6), "1e-6");
        assert_eq!(short_number(0.0), "0");
    }
}
