//! SVG line charts for the report, drawn with `plotters` (SVG backend): a chart of lines with
//! optional markers, dashes and spread bands, and a 2 × 3 grid of such charts for the six
//! load components. Non-finite points (an excluded measurement) break a line instead of
//! reaching the axes. Tick labels carry a common power of ten, named on the axis label, so
//! that values of 10⁻⁵ read as 1.23 rather than 0.0000123.

use plotters::prelude::*;

/// Grey of the global (unmodified) wingbeat.
pub const GREY: RGBColor = RGBColor(140, 140, 140);

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend label (empty: not in the legend).
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// `(x, y)` points; a non-finite y breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Spread band `(x, lower, upper)`, drawn translucent under the line.
    pub band: Vec<(f64, f64, f64)>,
    /// Dashed.
    pub dashed: bool,
    /// A marker at every point.
    pub markers: bool,
    /// Stroke width (px).
    pub width: u32,
}

impl Line {
    /// A solid line of width 2 without markers.
    pub fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Line {
            label: label.into(),
            color,
            points,
            band: Vec::new(),
            dashed: false,
            markers: false,
            width: 2,
        }
    }

    /// With markers.
    pub fn markers(mut self) -> Self {
        self.markers = true;
        self
    }

    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// With a spread band.
    pub fn band(mut self, band: Vec<(f64, f64, f64)>) -> Self {
        self.band = band;
        self
    }

    /// Stroke width.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
}

/// Title and axis labels of a chart.
#[derive(Debug, Clone, Default)]
pub struct Axes {
    /// Title above the chart.
    pub title: String,
    /// x axis label (with unit).
    pub x_label: String,
    /// y axis label (with unit); the common power of ten is appended.
    pub y_label: String,
    /// Fixed x range; `None`: from the data.
    pub x_range: Option<(f64, f64)>,
    /// Draw the legend.
    pub legend: bool,
    /// Put the legend in the lower left corner instead of the upper left one (for data that
    /// falls from left to right).
    pub legend_lower: bool,
    /// A y range symmetric about zero (components whose model value is zero).
    pub y_symmetric: bool,
    /// x positions marked by a dashed vertical line (e.g. stroke reversal).
    pub x_marks: Vec<f64>,
}

/// A drawing failed (the SVG backend writes into a string, so this is a plotting bug).
#[derive(Debug, thiserror::Error)]
#[error("drawing the chart `{chart}`: {message}")]
pub struct PlotError {
    /// Chart title.
    pub chart: String,
    /// What plotters reported.
    pub message: String,
}

/// One chart as an SVG document of `size` pixels.
pub fn chart(axes: &Axes, lines: &[Line], size: (u32, u32)) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(&root, axes, lines).map_err(|e| PlotError {
            chart: axes.title.clone(),
            message: e.to_string(),
        })?;
        root.present().map_err(|e| PlotError {
            chart: axes.title.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(svg)
}

/// Six charts in two rows of three (`Fx Fy Fz` above `Mx My Mz`), one SVG document.
pub fn grid(panels: &[(Axes, Vec<Line>)], size: (u32, u32)) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let err = |e: &dyn std::fmt::Display| PlotError {
            chart: panels
                .first()
                .map(|p| p.0.title.clone())
                .unwrap_or_default(),
            message: e.to_string(),
        };
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let cols = 3;
        let rows = panels.len().div_ceil(cols).max(1);
        for (area, (axes, lines)) in root.split_evenly((rows, cols)).iter().zip(panels) {
            draw(area, axes, lines).map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// Smallest and largest finite value of `v`, padded by 6 %; a flat or empty set gets a range
/// around its value.
fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// The power of ten of the tick labels: that of the largest magnitude, 0 for moderate values.
fn exponent(lo: f64, hi: f64) -> i32 {
    let m = lo.abs().max(hi.abs());
    if m == 0.0 || (0.01..1000.0).contains(&m) {
        return 0;
    }
    m.log10().floor() as i32
}

fn superscript(e: i32) -> String {
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// Font size of tick labels and legends in the SVG's own pixels. The report draws charts at
/// most 1.2 times wider than the narrowest window it is laid out for (900 px), so that the
/// text stays at 12 px or more on screen.
pub const LABEL_PX: u32 = 15;

/// Tick label of `v` in units of `10^e`: the round numbers plotters places, without trailing
/// zeros (`2`, `2.5`, `-0.25`).
fn tick(v: f64, e: i32) -> String {
    let x = v / 10f64.powi(e);
    let x = if x.abs() < 1e-9 { 0.0 } else { x };
    let t = format!("{x:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.to_string() }
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    axes: &Axes,
    lines: &[Line],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.fill(&WHITE)?;
    let (x0, x1) = axes
        .x_range
        .unwrap_or_else(|| range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.0))));
    let (y0, y1) = range(lines.iter().flat_map(|l| {
        l.points
            .iter()
            .map(|p| p.1)
            .chain(l.band.iter().flat_map(|b| [b.1, b.2]))
    }));
    let (y0, y1) = if axes.y_symmetric {
        let m = y0.abs().max(y1.abs());
        (-m, m)
    } else {
        (y0, y1)
    };
    let (ex, ey) = (exponent(x0, x1), exponent(y0, y1));
    let x_label = if ex == 0 {
        axes.x_label.clone()
    } else {
        format!("{} (×10{})", axes.x_label, superscript(ex))
    };
    let y_label = if ey == 0 {
        axes.y_label.clone()
    } else {
        format!("{} (×10{})", axes.y_label, superscript(ey))
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&axes.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(46)
        .y_label_area_size(66)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v, ex))
        .y_label_formatter(&|v| tick(*v, ey))
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", LABEL_PX))
        .axis_desc_style(("sans-serif", LABEL_PX + 1))
        .draw()?;
    for &x in &axes.x_marks {
        chart.draw_series(DashedLineSeries::new(
            [(x, y0), (x, y1)],
            4,
            4,
            RGBColor(120, 120, 120).stroke_width(1),
        ))?;
    }
    if y0 < 0.0 && y1 > 0.0 {
        chart.draw_series(LineSeries::new(
            [(x0, 0.0), (x1, 0.0)],
            RGBColor(200, 200, 200).stroke_width(1),
        ))?;
    }
    for l in lines {
        if !l.band.is_empty() {
            let poly: Vec<(f64, f64)> = l
                .band
                .iter()
                .filter(|b| b.1.is_finite() && b.2.is_finite())
                .map(|b| (b.0, b.2))
                .chain(
                    l.band
                        .iter()
                        .rev()
                        .filter(|b| b.1.is_finite() && b.2.is_finite())
                        .map(|b| (b.0, b.1)),
                )
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                poly,
                l.color.mix(0.18).filled(),
            )))?;
        }
    }
    for l in lines {
        let style = l.color.stroke_width(l.width);
        let mut labelled = false;
        for seg in l.points.split(|p| !p.1.is_finite() || !p.0.is_finite()) {
            if seg.is_empty() {
                continue;
            }
            let drawn = if l.dashed {
                chart.draw_series(DashedLineSeries::new(seg.iter().copied(), 6, 4, style))?
            } else {
                chart.draw_series(LineSeries::new(seg.iter().copied(), style))?
            };
            if !labelled && !l.label.is_empty() {
                let (c, w, dashed) = (l.color, l.width, l.dashed);
                drawn.label(l.label.clone()).legend(move |(x, y)| {
                    let s = c.stroke_width(w);
                    if dashed {
                        PathElement::new(vec![(x, y), (x + 7, y)], s)
                    } else {
                        PathElement::new(vec![(x, y), (x + 18, y)], s)
                    }
                });
                labelled = true;
            }
        }
        if l.markers {
            chart.draw_series(
                l.points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .map(|p| Circle::new(*p, 3, l.color.filled())),
            )?;
        }
    }
    if axes.legend && lines.iter().any(|l| !l.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(190, 190, 190))
            .label_font(("sans-serif", LABEL_PX))
            .position(if axes.legend_lower {
                SeriesLabelPosition::LowerLeft
            } else {
                SeriesLabelPosition::UpperLeft
            })
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_is_svg_with_its_labels_and_skips_non_finite_points() {
        let axes = Axes {
            title: "t".into(),
            x_label: "step (× max)".into(),
            y_label: "ΔF*z (seed units)".into(),
            legend: true,
            ..Axes::default()
        };
        let l = Line::new(
            "measured",
            RED,
            vec![(0.0, 0.0), (0.5, f64::NAN), (1.0, -7.8e-5)],
        )
        .markers();
        let svg = chart(&axes, std::slice::from_ref(&l), (400, 300)).expect("chart");
        assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
        assert!(svg.contains("measured") && svg.contains("(×10⁻⁵)"), "{svg}");
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // Same input, same bytes.
        assert_eq!(svg, chart(&axes, &[l], (400, 300)).expect("chart"));
        assert_eq!(tick(-7.8e-5, -5), "-7.8");
        assert_eq!(tick(4.0, 0), "4");
        assert_eq!(tick(0.25, 0), "0.25");
        assert_eq!(tick(-1e-12, 0), "0");
        assert_eq!(exponent(-1e-4, 2e-5), -4);
        assert_eq!(range([].into_iter()), (-1.0, 1.0));
    }
}
