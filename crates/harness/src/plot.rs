//! Minimal SVG charts (line plots, grouped bars, scatter) for plans and sweeps. Plain text
//! output, deterministic, no dependencies.

use std::fmt::Write;

/// One line or point set of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Draw as dots instead of a polyline.
    pub dots: bool,
    /// Dashed line.
    pub dashed: bool,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            dots: false,
            dashed: false,
        }
    }
}

/// A line / scatter chart.
#[derive(Debug, Clone, Default)]
pub struct Chart {
    /// Title on top.
    pub title: String,
    /// x axis label (with unit).
    pub x_label: String,
    /// y axis label (with unit).
    pub y_label: String,
    /// The data.
    pub series: Vec<Series>,
    /// Equal scale on both axes (for x–y ground plots).
    pub equal_axes: bool,
}

const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
];
/// Width of the plot area, px; the chart is as wide as this plus its margins.
const PW: f64 = 520.0;
const H: f64 = 420.0;
const ML: f64 = 70.0;
const MT: f64 = 36.0;
const MB: f64 = 50.0;

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A horizontal grid line at pixel height `y` with its tick label `value`.
fn y_gridline(s: &mut String, y: f64, pw: f64, value: f64) {
    let _ = writeln!(
        s,
        r##"<line x1="{ML}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
        ML + pw,
        ML - 6.0,
        y + 4.0,
        fmt_tick(value)
    );
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Right margin that holds the legend: its longest label (about 7 px per character at the
/// 12 px font) after a 34 px colour key, at least 120 px.
fn legend_margin<'a>(labels: impl Iterator<Item = &'a str>) -> f64 {
    let chars = labels.map(|l| l.chars().count()).max().unwrap_or(0);
    (34.0 + 7.0 * chars as f64 + 12.0).max(120.0)
}

fn frame(s: &mut String, w: f64, title: &str, x_label: &str, y_label: &str) {
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{H}" viewBox="0 0 {w} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
        ML + PW / 2.0,
        esc(title)
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        ML + PW / 2.0,
        H - 10.0,
        esc(x_label)
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{}" text-anchor="middle" transform="rotate(-90 16 {})">{}</text>"#,
        (MT + H - MB) / 2.0,
        (MT + H - MB) / 2.0,
        esc(y_label)
    );
}

impl Chart {
    /// Renders the chart as an SVG document.
    pub fn to_svg(&self) -> String {
        let (mut x0, mut x1) = bounds(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let (mut y0, mut y1) = bounds(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        let pw = PW;
        let ph = H - MT - MB;
        let w = ML + PW + legend_margin(self.series.iter().map(|s| s.label.as_str()));
        if self.equal_axes {
            let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            x0 = cx - scale * pw / 2.0;
            x1 = cx + scale * pw / 2.0;
            y0 = cy - scale * ph / 2.0;
            y1 = cy + scale * ph / 2.0;
        }
        let px = |x: f64| ML + (x - x0) / (x1 - x0) * pw;
        let py = |y: f64| MT + ph - (y - y0) / (y1 - y0) * ph;
        let mut s = String::new();
        frame(&mut s, w, &self.title, &self.x_label, &self.y_label);
        let _ = writeln!(
            s,
            r##"<rect x="{ML}" y="{MT}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##
        );
        for t in nice_ticks(x0, x1) {
            let x = px(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{MT}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                MT + ph,
                MT + ph + 16.0,
                fmt_tick(t)
            );
        }
        for t in nice_ticks(y0, y1) {
            y_gridline(&mut s, py(t), pw, t);
        }
        for (i, se) in self.series.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            if se.dots {
                for &(x, y) in &se.points {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{c}"/>"#,
                        px(x),
                        py(y)
                    );
                }
            } else {
                let dash = if se.dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                };
                // A non-finite point lifts the pen: one series can hold several outlines.
                for run in se.points.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                    if run.is_empty() {
                        continue;
                    }
                    let pts: Vec<String> = run
                        .iter()
                        .map(|&(x, y)| format!("{:.2},{:.2}", px(x), py(y)))
                        .collect();
                    let _ = writeln!(
                        s,
                        r#"<polyline fill="none" stroke="{c}" stroke-width="1.5"{dash} points="{}"/>"#,
                        pts.join(" ")
                    );
                }
            }
            let ly = MT + 14.0 + 18.0 * i as f64;
            let lx = ML + pw + 12.0;
            let _ = writeln!(
                s,
                r#"<rect x="{lx}" y="{:.1}" width="14" height="4" fill="{c}"/><text x="{:.1}" y="{:.1}">{}</text>"#,
                ly - 4.0,
                lx + 20.0,
                ly + 2.0,
                esc(&se.label)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Grouped bar chart: one group per category (e.g. joint), one bar per case.
#[derive(Debug, Clone, Default)]
pub struct BarChart {
    /// Title.
    pub title: String,
    /// y axis label (with unit).
    pub y_label: String,
    /// Category names along x.
    pub categories: Vec<String>,
    /// (case label, one value per category).
    pub cases: Vec<(String, Vec<f64>)>,
}

impl BarChart {
    /// Renders the chart as an SVG document.
    pub fn to_svg(&self) -> String {
        let pw = PW;
        let ph = H - MT - MB - 30.0;
        let w = ML + PW + legend_margin(self.cases.iter().map(|c| c.0.as_str()));
        let ymax = self
            .cases
            .iter()
            .flat_map(|c| c.1.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max)
            .max(1e-12)
            * 1.08;
        let py = |y: f64| MT + ph - y / ymax * ph;
        let mut s = String::new();
        frame(&mut s, w, &self.title, "", &self.y_label);
        let _ = writeln!(
            s,
            r##"<rect x="{ML}" y="{MT}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##
        );
        for t in nice_ticks(0.0, ymax) {
            y_gridline(&mut s, py(t), pw, t);
        }
        let ng = self.categories.len().max(1) as f64;
        let gw = pw / ng;
        let nb = self.cases.len().max(1) as f64;
        let bw = gw * 0.8 / nb;
        for (g, cat) in self.categories.iter().enumerate() {
            let gx = ML + g as f64 * gw;
            for (b, (_, vals)) in self.cases.iter().enumerate() {
                let v = vals.get(g).copied().unwrap_or(0.0);
                if !v.is_finite() {
                    continue;
                }
                let x = gx + gw * 0.1 + b as f64 * bw;
                let _ = writeln!(
                    s,
                    r#"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}"/>"#,
                    py(v),
                    bw * 0.95,
                    MT + ph - py(v),
                    COLORS[b % COLORS.len()]
                );
            }
            let cx = gx + gw / 2.0;
            let cy = MT + ph + 12.0;
            let _ = writeln!(
                s,
                r#"<text x="{cx:.1}" y="{cy:.1}" text-anchor="end" transform="rotate(-35 {cx:.1} {cy:.1})" font-size="10">{}</text>"#,
                esc(cat)
            );
        }
        for (i, (label, _)) in self.cases.iter().enumerate() {
            let ly = MT + 14.0 + 18.0 * i as f64;
            let lx = ML + pw + 12.0;
            let _ = writeln!(
                s,
                r#"<rect x="{lx}" y="{:.1}" width="14" height="10" fill="{}"/><text x="{:.1}" y="{:.1}">{}</text>"#,
                ly - 9.0,
                COLORS[i % COLORS.len()],
                lx + 20.0,
                ly,
                esc(label)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_point_lifts_the_pen_and_the_legend_fits() {
        let label = "a rather long legend label that used to be cut off";
        let chart = Chart {
            title: "t".into(),
            series: vec![Series::line(
                label,
                vec![
                    (0.0, 0.0),
                    (1.0, 1.0),
                    (f64::NAN, f64::NAN),
                    (2.0, 0.0),
                    (3.0, 1.0),
                ],
            )],
            ..Chart::default()
        };
        let svg = chart.to_svg();
        assert_eq!(svg.matches("<polyline").count(), 2, "{svg}");
        let width: f64 = svg
            .split("width=\"")
            .nth(1)
            .and_then(|w| w.split('"').next())
            .and_then(|w| w.parse().ok())
            .unwrap();
        // Legend text starts 32 px right of the plot; about 7 px per character.
        assert!(
            width >= ML + PW + 32.0 + 7.0 * label.len() as f64,
            "{width}"
        );
    }
}
