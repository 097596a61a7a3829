//! Figures of a run as SVG: line charts and orbits, written directly (text is left to the
//! viewer, so no font is needed to build or run). Dense series are reduced to the minimum and
//! maximum per pixel column, so spikes such as impacts survive.

use std::fmt::Write as _;
use std::path::Path;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A solid line through the points.
    #[default]
    Line,
    /// A dashed line.
    Dashed,
    /// A filled dot per point.
    Dots,
    /// An open ring per point.
    Rings,
}

/// One curve.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// SVG colour.
    pub color: &'static str,
    /// (x, y) points, x increasing for line charts.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, color: &'static str, points: Vec<(f64, f64)>) -> Self {
        Self { label: label.into(), color, points, style: Style::Line }
    }

    /// The same points drawn in another style.
    pub fn styled(self, style: Style) -> Self {
        Self { style, ..self }
    }
}

/// Text for SVG: the five characters XML reserves, escaped.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

/// A chart: title, axis labels, curves, and optional equal axis scales (orbits).
pub struct Chart<'a> {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: &'a str,
    /// y-axis label with unit.
    pub y_label: &'a str,
    /// Curves.
    pub series: Vec<Series>,
    /// Equal scales on both axes, and curves drawn as paths in order (orbits).
    pub equal_axes: bool,
}

const WIDTH: f64 = 900.0;
const HEIGHT: f64 = 520.0;
const LEFT: f64 = 90.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 50.0;
const BOTTOM: f64 = 60.0;

/// "Nice" tick positions covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let raw = span / 6.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step =
        [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * magnitude).find(|s| span / s <= 7.0).unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// The opening of a figure: the SVG element, a white background and the title.
fn begin(title: &str) -> String {
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="28" font-size="16" text-anchor="middle">{}</text>"#,
        WIDTH / 2.0,
        escape(title)
    );
    svg
}

/// The axis labels below and left of a plot area `pw` × `ph`.
fn axis_labels(svg: &mut String, x_label: &str, y_label: &str, pw: f64, ph: f64) {
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        LEFT + pw / 2.0,
        HEIGHT - 15.0,
        escape(x_label)
    );
    let _ = writeln!(
        svg,
        r#"<text x="20" y="{}" text-anchor="middle" transform="rotate(-90 20 {})">{}</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        escape(y_label)
    );
}

impl Chart<'_> {
    /// Writes the chart to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in all() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = 0.05 * (y1 - y0).max(1e-12);
        (y0, y1) = (y0 - pad, y1 + pad);
        let (pw, ph) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
        if self.equal_axes {
            let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            (x0, x1) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
            (y0, y1) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
        }
        let px = |x: f64| LEFT + (x - x0) / (x1 - x0).max(f64::MIN_POSITIVE) * pw;
        let py = |y: f64| TOP + ph - (y - y0) / (y1 - y0).max(f64::MIN_POSITIVE) * ph;
        let mut svg = begin(&self.title);
        for t in ticks(x0, x1) {
            let x = px(t);
            let _ = writeln!(svg, r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{}" stroke="#ddd"/>"##, TOP + ph);
            let _ = writeln!(
                svg,
                r#"<text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"#,
                TOP + ph + 18.0,
                format_tick(t)
            );
        }
        for t in ticks(y0, y1) {
            let y = py(t);
            let _ = writeln!(svg, r##"<line x1="{LEFT}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/>"##, LEFT + pw);
            let _ = writeln!(
                svg,
                r#"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"#,
                LEFT - 6.0,
                y + 4.0,
                format_tick(t)
            );
        }
        let _ = writeln!(svg, r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#);
        axis_labels(&mut svg, self.x_label, self.y_label, pw, ph);
        let legend_height = 18.0 * self.series.len() as f64 + 8.0;
        // About 7.5 px per character of the 13 px sans-serif font, after the 30 px swatch.
        let longest = self.series.iter().map(|s| s.label.chars().count()).max().unwrap_or(0);
        let legend_width = (45.0 + 7.5 * longest as f64).max(185.0);
        let _ = writeln!(
            svg,
            r##"<rect x="{}" y="{}" width="{legend_width}" height="{legend_height}" fill="white" fill-opacity="0.85" stroke="#bbb"/>"##,
            LEFT + pw - legend_width - 10.0,
            TOP + 6.0
        );
        for (i, s) in self.series.iter().enumerate() {
            let ly = TOP + 18.0 + 18.0 * i as f64;
            let (lx0, lx1) = (LEFT + pw - legend_width - 5.0, LEFT + pw - legend_width + 20.0);
            match s.style {
                Style::Line | Style::Dashed => {
                    let points =
                        if self.equal_axes { s.points.clone() } else { min_max_per_column(&s.points, x0, x1, pw) };
                    let mut d = String::new();
                    for (j, &(x, y)) in points.iter().enumerate() {
                        let _ = write!(d, "{}{:.1},{:.1} ", if j == 0 { "M" } else { "L" }, px(x), py(y));
                    }
                    let dash = if s.style == Style::Dashed { r#" stroke-dasharray="6 4""# } else { "" };
                    let _ =
                        writeln!(svg, r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.2"{dash}/>"#, s.color);
                    let _ = writeln!(
                        svg,
                        r#"<line x1="{lx0}" y1="{ly}" x2="{lx1}" y2="{ly}" stroke="{}" stroke-width="3"{dash}/>"#,
                        s.color
                    );
                }
                Style::Dots | Style::Rings => {
                    let fill = if s.style == Style::Dots { s.color } else { "none" };
                    for &(x, y) in &s.points {
                        let _ = writeln!(
                            svg,
                            r#"<circle cx="{:.1}" cy="{:.1}" r="2.5" fill="{fill}" stroke="{}"/>"#,
                            px(x),
                            py(y),
                            s.color
                        );
                    }
                    let _ = writeln!(
                        svg,
                        r#"<circle cx="{:.1}" cy="{ly}" r="4" fill="{fill}" stroke="{}"/>"#,
                        0.5 * (lx0 + lx1),
                        s.color
                    );
                }
            }
            let _ = writeln!(svg, r#"<text x="{}" y="{}">{}</text>"#, lx1 + 7.0, ly + 4.0, escape(&s.label));
        }
        svg.push_str("</svg>\n");
        plant::files::write_file(path, svg.as_bytes())
    }
}

/// A heat map: one coloured cell per (x, y) value with its number written in it; empty cells
/// (no run) are grey.
pub struct Heatmap<'a> {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Column labels, left to right.
    pub columns: Vec<String>,
    /// Row labels, bottom to top.
    pub rows: Vec<String>,
    /// values[row][column].
    pub values: Vec<Vec<Option<f64>>>,
}

/// A colour of the viridis scale at f ∈ [0, 1], interpolated between five of its stops.
fn viridis(f: f64) -> String {
    const STOPS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let x = f.clamp(0.0, 1.0) * 4.0;
    let i = (x.floor() as usize).min(3);
    let t = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |u: f64, v: f64| (u + (v - u) * t).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Heatmap<'_> {
    /// Writes the heat map to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let known = || self.values.iter().flatten().flatten().copied();
        let (lo, hi) = known().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (pw, ph) = (WIDTH - LEFT - RIGHT - 60.0, HEIGHT - TOP - BOTTOM);
        let (cw, ch) = (pw / self.columns.len().max(1) as f64, ph / self.rows.len().max(1) as f64);
        let mut svg = begin(&self.title);
        for (r, row) in self.values.iter().enumerate() {
            let y = TOP + ph - (r + 1) as f64 * ch;
            for (c, value) in row.iter().enumerate() {
                let x = LEFT + c as f64 * cw;
                let (fill, text) = match value {
                    Some(v) => {
                        let f = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                        (viridis(f), format!("{v:.4}"))
                    }
                    None => ("#cccccc".to_string(), "–".to_string()),
                };
                let ink = if value.is_some_and(|v| hi > lo && (v - lo) / (hi - lo) > 0.6) { "black" } else { "white" };
                let _ = writeln!(
                    svg,
                    r#"<rect x="{x:.1}" y="{y:.1}" width="{cw:.1}" height="{ch:.1}" fill="{fill}" stroke="white"/>"#
                );
                let _ = writeln!(
                    svg,
                    r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" fill="{ink}">{}</text>"#,
                    x + cw / 2.0,
                    y + ch / 2.0 + 4.0,
                    escape(&format_tick_text(&text))
                );
            }
        }
        for (c, label) in self.columns.iter().enumerate() {
            let x = LEFT + (c as f64 + 0.5) * cw;
            let _ = writeln!(
                svg,
                r#"<text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"#,
                TOP + ph + 18.0,
                escape(label)
            );
        }
        for (r, label) in self.rows.iter().enumerate() {
            let y = TOP + ph - (r as f64 + 0.5) * ch + 4.0;
            let _ = writeln!(svg, r#"<text x="{}" y="{y:.1}" text-anchor="end">{}</text>"#, LEFT - 6.0, escape(label));
        }
        axis_labels(&mut svg, self.x_label, self.y_label, pw, ph);
        // The colour scale, low at the bottom.
        let sx = LEFT + pw + 20.0;
        for i in 0..20 {
            let f = i as f64 / 19.0;
            let y = TOP + ph - (i + 1) as f64 * ph / 20.0;
            let _ = writeln!(
                svg,
                r#"<rect x="{sx}" y="{y:.1}" width="16" height="{:.1}" fill="{}"/>"#,
                ph / 20.0 + 0.5,
                viridis(f)
            );
        }
        if lo.is_finite() {
            let _ = writeln!(svg, r#"<text x="{}" y="{}">{}</text>"#, sx, TOP + ph + 16.0, format_tick(lo));
            let _ = writeln!(svg, r#"<text x="{}" y="{}">{}</text>"#, sx, TOP - 6.0, format_tick(hi));
        }
        svg.push_str("</svg>\n");
        plant::files::write_file(path, svg.as_bytes())
    }
}

/// A cell's number without trailing zeros.
fn format_tick_text(text: &str) -> String {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text.to_string()
    }
}

fn format_tick(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Keeps, per pixel column, the first point and the column's minimum and maximum in x order.
fn min_max_per_column(points: &[(f64, f64)], x0: f64, x1: f64, width: f64) -> Vec<(f64, f64)> {
    let columns = width.ceil() as usize;
    if points.len() <= 4 * columns {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(3 * columns);
    let column = |x: f64| (((x - x0) / (x1 - x0)) * width) as usize;
    let mut start = 0;
    while start < points.len() {
        let c = column(points[start].0);
        let mut end = start;
        while end < points.len() && column(points[end].0) == c {
            end += 1;
        }
        let chunk = &points[start..end];
        let lo = chunk.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1)).expect("non-empty");
        let hi = chunk.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)).expect("non-empty");
        out.push(chunk[0]);
        let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
        out.push(a);
        out.push(b);
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_cover_the_range_with_round_steps() {
        let unit = ticks(0.0, 1.0);
        assert_eq!(unit.len(), 6, "{unit:?}");
        assert!(unit.iter().enumerate().all(|(i, t)| (t - 0.2 * i as f64).abs() < 1e-12), "{unit:?}");
        let t = ticks(-3.2e-4, 3.2e-4);
        assert!(t.len() >= 3 && t.iter().all(|x| x.abs() <= 3.2e-4));
    }

    #[test]
    fn decimation_keeps_the_spikes() {
        let points: Vec<(f64, f64)> = (0..100_000).map(|i| (i as f64, if i == 54_321 { 9.0 } else { 0.0 })).collect();
        let reduced = min_max_per_column(&points, 0.0, 100_000.0, 800.0);
        assert!(reduced.len() < 3000);
        assert!(reduced.iter().any(|p| p.1 == 9.0));
    }
}
