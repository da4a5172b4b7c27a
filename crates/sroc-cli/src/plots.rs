//! Small plotting layer over plotters shared by the commands: stacked or gridded time-series
//! panels with shaded intervals (singular regions), vertical event markers (region exits),
//! dashed reference lines (torque limits) and legends. Text uses DejaVu Sans embedded in the
//! binary (crate `dejavu`), so no system fonts are needed.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;

/// Result of drawing.
pub type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Registers the embedded DejaVu Sans as `sans-serif` (once per process).
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A categorical palette (Tableau 10), readable on white.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour of the shaded singular regions.
pub const REGION: RGBColor = RGBColor(240, 160, 40);

/// A polyline.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text (`None`: not in the legend).
    pub label: Option<String>,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub colour: RGBColor,
    /// Stroke width (px).
    pub width: u32,
    /// Dashed instead of solid.
    pub dashed: bool,
}

impl Line {
    /// A solid, 2 px line.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, colour: RGBColor) -> Self {
        Line { label: Some(label.into()), points, colour, width: 2, dashed: false }
    }
}

/// Shaded x intervals spanning the panel's height.
#[derive(Debug, Clone)]
pub struct Band {
    /// Legend text.
    pub label: Option<String>,
    /// `[x0, x1]` intervals.
    pub intervals: Vec<(f64, f64)>,
    /// Colour.
    pub colour: RGBColor,
    /// Opacity in `[0, 1]`.
    pub alpha: f64,
}

/// Vertical dashed lines at given x (events).
#[derive(Debug, Clone)]
pub struct Markers {
    /// Legend text.
    pub label: Option<String>,
    /// Positions.
    pub at: Vec<f64>,
    /// Colour.
    pub colour: RGBColor,
}

/// How a panel's y axis is scaled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum YScale {
    /// Linear, fitted to the data with a margin.
    Auto,
    /// Linear from 0 to the data's maximum (non-negative quantities such as errors).
    FromZero,
    /// Linear, fixed range.
    Fixed(f64, f64),
    /// Logarithmic (decades), values below `max / floor_ratio` drawn at that floor.
    Log {
        /// Decades shown below the maximum.
        decades: f64,
    },
}

/// One chart.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption above the chart.
    pub title: Option<String>,
    /// Y-axis description (with units).
    pub y_desc: String,
    /// Lines, drawn in order.
    pub lines: Vec<Line>,
    /// Shaded bands, drawn below the lines.
    pub bands: Vec<Band>,
    /// Event markers.
    pub markers: Vec<Markers>,
    /// Y scale.
    pub scale: YScale,
    /// Where the legend goes (`None`: the corner covering the fewest line points).
    pub legend: Option<SeriesLabelPosition>,
}

impl Panel {
    /// An empty panel.
    pub fn new(y_desc: impl Into<String>, scale: YScale) -> Self {
        Panel { title: None, y_desc: y_desc.into(), lines: Vec::new(), bands: Vec::new(), markers: Vec::new(), scale, legend: None }
    }
}

/// A figure: panels on a grid (row-major) sharing the x range.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title (bold, top).
    pub title: String,
    /// Optional second line below the title.
    pub subtitle: Option<String>,
    /// X-axis description (with units), on every panel.
    pub x_desc: String,
    /// X range.
    pub x_range: (f64, f64),
    /// Panels.
    pub panels: Vec<Panel>,
    /// Grid columns.
    pub columns: usize,
    /// Image size (px).
    pub size: (u32, u32),
}

/// Contiguous intervals where `flag` holds, as `[t_first, t_after]` (the time of the first sample
/// outside, or the last sample's time when it holds to the end).
pub fn intervals(t: &[f64], flag: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, (&ti, &f)) in t.iter().zip(flag).enumerate() {
        match (f, start) {
            (true, None) => start = Some(ti),
            (false, Some(s)) => {
                out.push((s, ti));
                start = None;
            }
            _ => {}
        }
        if i + 1 == t.len() {
            if let Some(s) = start {
                out.push((s, ti));
            }
        }
    }
    out
}

/// Times at which `flag` turns from true to false.
pub fn exits(t: &[f64], flag: &[bool]) -> Vec<f64> {
    (1..t.len()).filter(|&i| flag[i - 1] && !flag[i]).map(|i| t[i]).collect()
}

/// A tick label for a decade exponent `e` (10^e): `0.001`, `1`, `100`, `1e-6`, `1e5`.
fn decade_label(e: f64) -> String {
    if (e - e.round()).abs() > 1e-6 {
        return String::new();
    }
    let e = e.round() as i32;
    match e {
        -3..=-1 => format!("{:.*}", (-e) as usize, 10f64.powi(e)),
        0..=4 => format!("{}", 10i64.pow(e as u32)),
        _ => format!("1e{e}"),
    }
}

/// A compact linear tick label.
fn linear_label(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    if v.abs() >= 1e5 || (step < 1e-5 && v.abs() < 1e-3) {
        return format!("{v:.2e}");
    }
    // One digit more than the step needs (plotters may pick a finer step), trailing zeros trimmed.
    let digits = if step >= 1.0 { 1 } else { (-step.log10()).ceil().clamp(0.0, 8.0) as usize + 1 };
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Maps data values to plot coordinates (identity, or clamped `log10`).
type YTransform = Box<dyn Fn(f64) -> f64>;

/// The y range of a panel in plot coordinates and the transform from data to plot coordinates.
fn y_range(p: &Panel) -> ((f64, f64), YTransform) {
    let ys = || p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1)).filter(|y| y.is_finite());
    let hi = ys().fold(f64::NEG_INFINITY, f64::max);
    let lo = ys().fold(f64::INFINITY, f64::min);
    match p.scale {
        YScale::Fixed(a, b) => ((a, b), Box::new(|y| y)),
        YScale::Auto | YScale::FromZero => {
            let (mut a, mut b) = if hi.is_finite() { (lo, hi) } else { (0.0, 1.0) };
            if p.scale == YScale::FromZero {
                a = a.min(0.0);
            }
            let span = b - a;
            if span <= 1e-300 {
                let d = if a.abs() > 0.0 { 0.1 * a.abs() } else { 1.0 };
                (a, b) = (a - d, b + d);
            } else {
                b += 0.06 * span;
                if p.scale == YScale::Auto {
                    a -= 0.06 * span;
                }
            }
            ((a, b), Box::new(|y| y))
        }
        YScale::Log { decades } => {
            let top = if hi.is_finite() && hi > 0.0 { hi.log10() } else { 0.0 };
            let b = (top + 0.05).ceil();
            let a = (top - decades).floor();
            ((a, b), Box::new(move |y: f64| if y > 0.0 { y.log10().max(a) } else { a }))
        }
    }
}

/// Draws a figure to a PNG file.
pub fn draw(path: &Path, fig: &Figure) -> DrawResult<()> {
    register_fonts();
    let root = BitMapBackend::new(path, fig.size).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(&fig.title, ("sans-serif", 24).into_font().style(FontStyle::Bold))?;
    let root = match &fig.subtitle {
        Some(s) => root.titled(s, ("sans-serif", 16))?,
        None => root,
    };
    let cols = fig.columns.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    let (x0, x1) = fig.x_range;
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let x_step = nice_step((x1 - x0) / 10.0);
    for (p, area) in fig.panels.iter().zip(areas.iter()) {
        let ((ya, yb), tf) = y_range(p);
        let mut builder = ChartBuilder::on(area);
        builder.margin(10).margin_right(22).x_label_area_size(44).y_label_area_size(78);
        if let Some(t) = &p.title {
            builder.caption(t, ("sans-serif", 18).into_font().style(FontStyle::Bold));
        }
        let mut chart = builder.build_cartesian_2d(x0..x1, ya..yb)?;
        let log = matches!(p.scale, YScale::Log { .. });
        let y_step = nice_step((yb - ya) / 8.0);
        let x_fmt = |v: &f64| linear_label(*v, x_step);
        let y_fmt = |v: &f64| if log { decade_label(*v) } else { linear_label(*v, y_step) };
        let y_labels = if log { ((yb - ya).round() as usize + 1).min(12) } else { 9 };
        chart
            .configure_mesh()
            .x_desc(fig.x_desc.as_str())
            .y_desc(p.y_desc.as_str())
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_labels(11)
            .y_labels(y_labels)
            .bold_line_style(RGBColor(215, 215, 215).stroke_width(1))
            .light_line_style(RGBColor(242, 242, 242).stroke_width(1))
            .max_light_lines(4)
            .draw()?;
        let mut entries: Vec<usize> = Vec::new(); // label lengths (chars)
        for b in &p.bands {
            let style = b.colour.mix(b.alpha).filled();
            let s = chart.draw_series(b.intervals.iter().map(|&(a, c)| Rectangle::new([(a, ya), (c, yb)], style)))?;
            if let Some(l) = &b.label {
                entries.push(l.chars().count());
                s.label(l.as_str()).legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], style));
            }
        }
        let mut transformed: Vec<Vec<(f64, f64)>> = Vec::new();
        let columns = chart.plotting_area().dim_in_pixel().0.max(1) as usize;
        for l in &p.lines {
            let style = l.colour.stroke_width(l.width);
            let pts: Vec<(f64, f64)> = l.points.iter().filter(|q| q.1.is_finite()).map(|&(x, y)| (x, tf(y))).collect();
            let pts = decimate(pts, (x0, x1), columns);
            let s = if l.dashed {
                chart.draw_series(DashedLineSeries::new(pts.clone(), 10, 6, style))?
            } else {
                chart.draw_series(LineSeries::new(pts.clone(), style))?
            };
            if let Some(lab) = &l.label {
                entries.push(lab.chars().count());
                let legend_style = l.colour.stroke_width(l.width.min(3));
                if l.dashed {
                    s.label(lab.as_str()).legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 22, y)], 6, 4, legend_style));
                } else {
                    s.label(lab.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], legend_style));
                }
            }
            transformed.push(pts);
        }
        for m in &p.markers {
            let style = m.colour.stroke_width(2);
            let mut first = true;
            for &t in &m.at {
                let s = chart.draw_series(DashedLineSeries::new([(t, ya), (t, yb)], 7, 5, style))?;
                if first {
                    if let Some(l) = &m.label {
                        entries.push(l.chars().count());
                        s.label(l.as_str()).legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 22, y)], 5, 4, style));
                    }
                }
                first = false;
            }
        }
        if !entries.is_empty() {
            let position = match &p.legend {
                Some(pos) => pos.clone(),
                None => {
                    let (w, h) = chart.plotting_area().dim_in_pixel();
                    // Legend box in pixels (14 px font): swatch, text, padding; rows of ~19 px.
                    let bw = 48.0 + 8.0 * *entries.iter().max().unwrap_or(&10) as f64;
                    let bh = 16.0 + 19.0 * entries.len() as f64;
                    let fx = ((bw + 16.0) / w.max(1) as f64).min(1.0) * (x1 - x0);
                    let fy = ((bh + 16.0) / h.max(1) as f64).min(1.0) * (yb - ya);
                    let boxes = [
                        (SeriesLabelPosition::UpperRight, (x1 - fx, x1), (yb - fy, yb)),
                        (SeriesLabelPosition::UpperLeft, (x0, x0 + fx), (yb - fy, yb)),
                        (SeriesLabelPosition::LowerRight, (x1 - fx, x1), (ya, ya + fy)),
                        (SeriesLabelPosition::LowerLeft, (x0, x0 + fx), (ya, ya + fy)),
                        (SeriesLabelPosition::MiddleRight, (x1 - fx, x1), ((ya + yb - fy) / 2.0, (ya + yb + fy) / 2.0)),
                        (SeriesLabelPosition::UpperMiddle, ((x0 + x1 - fx) / 2.0, (x0 + x1 + fx) / 2.0), (yb - fy, yb)),
                    ];
                    // Points along the lines, with long segments subdivided (~400 per width).
                    let probe: Vec<(f64, f64)> = transformed
                        .iter()
                        .flat_map(|l| {
                            l.windows(2).flat_map(|w| {
                                let k = (((w[1].0 - w[0].0).abs() / (x1 - x0)) * 400.0).ceil().max(1.0) as usize;
                                (0..k).map(move |i| {
                                    let u = i as f64 / k as f64;
                                    (w[0].0 + u * (w[1].0 - w[0].0), w[0].1 + u * (w[1].1 - w[0].1))
                                })
                            })
                        })
                        .collect();
                    let count = |(bx, by): ((f64, f64), (f64, f64))| {
                        probe.iter().filter(|(x, y)| *x >= bx.0 && *x <= bx.1 && *y >= by.0 && *y <= by.1).count()
                    };
                    boxes.iter().min_by_key(|b| count((b.1, b.2))).map(|b| b.0.clone()).unwrap_or(SeriesLabelPosition::UpperRight)
                }
            };
            chart
                .configure_series_labels()
                .position(position)
                .margin(8)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.88))
                .border_style(RGBColor(160, 160, 160))
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}

/// Thins a polyline to at most four points per pixel column (first, lowest, highest, last, in
/// order), which keeps every extreme while avoiding the ragged look of thick lines drawn through
/// thousands of sub-pixel segments. Lines that are not ordered in x are returned unchanged.
fn decimate(pts: Vec<(f64, f64)>, (x0, x1): (f64, f64), columns: usize) -> Vec<(f64, f64)> {
    if pts.len() <= 2 * columns || !pts.windows(2).all(|w| w[1].0 >= w[0].0) {
        return pts;
    }
    let col = |x: f64| (((x - x0) / (x1 - x0)) * columns as f64).floor() as i64;
    let mut out = Vec::with_capacity(4 * columns);
    let mut i = 0;
    while i < pts.len() {
        let c = col(pts[i].0);
        let mut j = i;
        while j + 1 < pts.len() && col(pts[j + 1].0) == c {
            j += 1;
        }
        let bucket = &pts[i..=j];
        let lo = (0..bucket.len()).min_by(|&a, &b| bucket[a].1.total_cmp(&bucket[b].1)).unwrap_or(0);
        let hi = (0..bucket.len()).max_by(|&a, &b| bucket[a].1.total_cmp(&bucket[b].1)).unwrap_or(0);
        let mut keep = vec![0, lo, hi, bucket.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        out.extend(keep.into_iter().map(|k| bucket[k]));
        i = j + 1;
    }
    out
}

/// A "nice" tick step (1, 2 or 5 times a power of ten) near `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_and_exits() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let f = [false, true, true, false, true, true];
        assert_eq!(intervals(&t, &f), vec![(1.0, 3.0), (4.0, 5.0)]);
        assert_eq!(exits(&t, &f), vec![3.0]);
        assert!(intervals(&t, &[false; 6]).is_empty());
    }

    #[test]
    fn labels() {
        assert_eq!(decade_label(-2.0), "0.01");
        assert_eq!(decade_label(2.0), "100");
        assert_eq!(decade_label(-6.0), "1e-6");
        assert_eq!(decade_label(-2.5), "");
        assert_eq!(linear_label(0.25, 0.05), "0.25");
        assert_eq!(nice_step(0.37), 0.5);
    }

    #[test]
    fn decimation_keeps_extremes() {
        let pts: Vec<(f64, f64)> = (0..1000).map(|i| (i as f64 / 999.0, if i == 500 { 9.0 } else { 0.0 })).collect();
        let d = decimate(pts, (0.0, 1.0), 10);
        assert!(d.len() <= 40 && d.iter().any(|p| p.1 == 9.0));
        assert_eq!(d.first(), Some(&(0.0, 0.0)));
        assert_eq!(d.last(), Some(&(1.0, 0.0)));
    }
}
