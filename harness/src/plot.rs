//! Line charts as PNG (PR curves, collision rate against recall, L2 against horizon), drawn with tiny-skia
//! and the built-in bitmap font, so pictures need no plotting library or font file.

use tiny_skia::{Color, LineCap, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use crate::font::{draw_text, text_width};

/// One named series of (x, y) points, drawn as a polyline with markers.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label; empty: no legend row (a spread bar drawn beside a labelled line).
    pub label: String,
    /// Points in data units, drawn in order.
    pub points: Vec<(f64, f64)>,
    /// RGB colour.
    pub rgb: [u8; 3],
}

/// A chart: title, axis labels, axis ranges in data units, series.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title line.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None` fits the data (from 0).
    pub y_range: Option<(f64, f64)>,
    /// The series.
    pub series: Vec<Series>,
    /// A labelled scatter: each series' points are markers only, its label written beside its first point,
    /// no legend (one series per compared system).
    pub scatter: bool,
}

/// Colours for series, in order.
pub const PALETTE: [[u8; 3]; 6] = [[31, 119, 180], [214, 39, 40], [44, 160, 44], [255, 127, 14], [148, 103, 189], [127, 127, 127]];

const W: u32 = 720;
const H: u32 = 480;
const LEFT: f32 = 70.0;
const RIGHT: f32 = 20.0;
const TOP: f32 = 58.0;
const BOTTOM: f32 = 50.0;

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgba8(c[0], c[1], c[2], 255)
}

fn data_range(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let finite = || chart.series.iter().flat_map(|s| s.points.iter()).filter(|(x, y)| x.is_finite() && y.is_finite());
    let fit = |vals: Vec<f64>, from_zero: bool| {
        let lo = if from_zero { 0f64 } else { vals.iter().copied().fold(f64::INFINITY, f64::min) };
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        match (lo.is_finite(), hi.is_finite()) {
            (true, true) if hi > lo => (lo, hi + (hi - lo) * 0.05),
            (true, true) => (lo, lo + 1.0),
            _ => (0.0, 1.0),
        }
    };
    let x = chart.x_range.unwrap_or_else(|| fit(finite().map(|p| p.0).collect(), false));
    let y = chart.y_range.unwrap_or_else(|| fit(finite().map(|p| p.1).collect(), true));
    (x, y)
}

/// A "nice" tick step for a span: 1, 2 or 5 times a power of ten, about five ticks.
fn tick_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag)
}

/// A straight stroke from `a` to `b`, `w` px wide, round caps.
fn line(pm: &mut Pixmap, a: (f32, f32), b: (f32, f32), c: Color, w: f32) {
    let mut pb = PathBuilder::new();
    pb.move_to(a.0, a.1);
    pb.line_to(b.0, b.1);
    if let Some(path) = pb.finish() {
        let mut paint = Paint::default();
        paint.set_color(c);
        paint.anti_alias = true;
        pm.stroke_path(&path, &paint, &Stroke { width: w, line_cap: LineCap::Round, ..Stroke::default() }, Transform::identity(), None);
    }
}

/// The tick values and labels of `[lo, hi]` at a round step.
fn ticks(lo: f64, hi: f64) -> Vec<(f64, String)> {
    let step = tick_step(hi - lo);
    let mut out = Vec::new();
    let mut v = (lo / step).ceil() * step;
    while v <= hi + step * 1e-9 {
        let label = if step >= 1.0 { format!("{v:.0}") } else { format!("{v:.*}", (-step.log10().floor()) as usize) };
        out.push((v, label));
        v += step;
    }
    out
}

/// Draws the chart; returns PNG bytes.
pub fn render_chart(chart: &Chart) -> Result<Vec<u8>, String> {
    let mut pm = Pixmap::new(W, H).ok_or("cannot allocate the chart")?;
    pm.fill(Color::WHITE);
    let ((x0, x1), (y0, y1)) = data_range(chart);
    let (pw, ph) = (W as f32 - LEFT - RIGHT, H as f32 - TOP - BOTTOM);
    let px = |x: f64| LEFT + ((x - x0) / (x1 - x0)) as f32 * pw;
    let py = |y: f64| TOP + ph - ((y - y0) / (y1 - y0)) as f32 * ph;
    let black = Color::from_rgba8(40, 40, 40, 255);
    let grid = Color::from_rgba8(225, 225, 225, 255);
    for (lo, hi, vertical) in [(x0, x1, true), (y0, y1, false)] {
        for (v, label) in ticks(lo, hi) {
            if vertical {
                line(&mut pm, (px(v), TOP), (px(v), TOP + ph), grid, 1.0);
                draw_text(&mut pm, px(v) - text_width(&label, 1.5) / 2.0, TOP + ph + 8.0, &label, 1.5, black);
            } else {
                line(&mut pm, (LEFT, py(v)), (LEFT + pw, py(v)), grid, 1.0);
                draw_text(&mut pm, LEFT - 8.0 - text_width(&label, 1.5), py(v) - 5.0, &label, 1.5, black);
            }
        }
    }
    line(&mut pm, (LEFT, TOP + ph), (LEFT + pw, TOP + ph), black, 1.5);
    line(&mut pm, (LEFT, TOP), (LEFT, TOP + ph), black, 1.5);
    draw_text(&mut pm, LEFT, 8.0, &chart.title, 2.0, black);
    draw_text(&mut pm, LEFT + pw / 2.0 - text_width(&chart.x_label, 1.5) / 2.0, H as f32 - 20.0, &chart.x_label, 1.5, black);
    draw_text(&mut pm, 8.0, TOP - 22.0, &chart.y_label, 1.5, black);
    let mut legend_row = 0usize;
    for s in &chart.series {
        let c = rgb(s.rgb);
        let pts: Vec<(f32, f32)> = s.points.iter().filter(|(x, y)| x.is_finite() && y.is_finite()).map(|&(x, y)| (px(x), py(y))).collect();
        if chart.scatter {
            let mut paint = Paint::default();
            paint.set_color(c);
            for p in &pts {
                if let Some(r) = Rect::from_xywh(p.0 - 4.0, p.1 - 4.0, 8.0, 8.0) {
                    pm.fill_rect(r, &paint, Transform::identity(), None);
                }
            }
            continue;
        }
        for w in pts.windows(2) {
            line(&mut pm, w[0], w[1], c, 2.0);
        }
        if pts.len() <= 40 {
            for p in &pts {
                if let Some(r) = Rect::from_xywh(p.0 - 3.0, p.1 - 3.0, 6.0, 6.0) {
                    let mut paint = Paint::default();
                    paint.set_color(c);
                    pm.fill_rect(r, &paint, Transform::identity(), None);
                }
            }
        }
        // A series without a label (a spread bar beside its line) has no legend row.
        if s.label.is_empty() {
            continue;
        }
        let ly = TOP + 10.0 + legend_row as f32 * 16.0;
        legend_row += 1;
        line(&mut pm, (LEFT + pw - 150.0, ly + 4.0), (LEFT + pw - 130.0, ly + 4.0), c, 3.0);
        draw_text(&mut pm, LEFT + pw - 124.0, ly, &s.label, 1.5, black);
    }
    if chart.scatter {
        // Labels last, placed around every marker so that none covers another label or a marker.
        let first: Vec<Option<(f32, f32)>> =
            chart.series.iter().map(|s| s.points.iter().find(|(x, y)| x.is_finite() && y.is_finite()).map(|&(x, y)| (px(x), py(y)))).collect();
        let markers: Vec<(f32, f32)> = chart
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| (px(x), py(y)))
            .collect();
        let wanted: Vec<(f32, f32, f32)> = first.iter().zip(&chart.series).filter_map(|(p, s)| p.map(|p| (p.0, p.1, text_width(&s.label, 1.5)))).collect();
        let placed = place_labels(&wanted, &markers, (LEFT, TOP, LEFT + pw, TOP + ph));
        let mut k = 0;
        for (p, s) in first.iter().zip(&chart.series) {
            let Some(p) = p else { continue };
            let (lx, ly) = placed[k];
            k += 1;
            let c = rgb(s.rgb);
            let w = text_width(&s.label, 1.5);
            // A leader from the marker to a label that had to move away from it.
            let (cx, cy) = (lx.max(p.0.min(lx + w)), ly.max(p.1.min(ly + LABEL_H)));
            if (cx - p.0).abs() > 10.0 || (cy - p.1).abs() > 10.0 {
                line(&mut pm, *p, (cx, cy), c, 1.0);
            }
            draw_text(&mut pm, lx, ly, &s.label, 1.5, c);
        }
    }
    pm.encode_png().map_err(|e| e.to_string())
}

/// One row of an interval chart: an estimate and its interval, in data units.
#[derive(Debug, Clone)]
pub struct IntervalRow {
    /// Row label, written left of the panels.
    pub label: String,
    /// The point estimate (a dot).
    pub estimate: f64,
    /// The interval's ends (a bar).
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// Rows of intervals in side-by-side panels (one panel per statistic, the same rows in each), with the zero line
/// drawn: a bar wholly below zero is blue, wholly above red, across zero grey. For differences "A - B" of
/// statistics where lower is better, blue says A is better. Returns PNG bytes.
pub fn render_intervals(title: &str, panels: &[(String, Vec<IntervalRow>)]) -> Result<Vec<u8>, String> {
    const PANEL_W: f32 = 250.0;
    const GAP: f32 = 24.0;
    const ROW_H: f32 = 26.0;
    let rows = panels.iter().map(|p| p.1.len()).max().unwrap_or(0);
    if panels.is_empty() || rows == 0 {
        return Err("an interval chart needs at least one panel and one row".into());
    }
    let labels: Vec<&str> = panels[0].1.iter().map(|r| r.label.as_str()).collect();
    let label_w = labels.iter().map(|l| text_width(l, 1.5)).fold(0.0, f32::max) + 20.0;
    let top = 64.0;
    let w = (label_w + panels.len() as f32 * (PANEL_W + GAP) + 10.0).ceil() as u32;
    let h = (top + rows as f32 * ROW_H + 44.0).ceil() as u32;
    let mut pm = Pixmap::new(w.max(text_width(title, 2.0) as u32 + 20), h).ok_or("cannot allocate the chart")?;
    pm.fill(Color::WHITE);
    let black = Color::from_rgba8(40, 40, 40, 255);
    let grid = Color::from_rgba8(225, 225, 225, 255);
    draw_text(&mut pm, 10.0, 8.0, title, 2.0, black);
    let row_y = |i: usize| top + (i as f32 + 0.5) * ROW_H;
    for (i, l) in labels.iter().enumerate() {
        draw_text(&mut pm, 10.0, row_y(i) - 5.0, l, 1.5, black);
    }
    let bottom = top + rows as f32 * ROW_H;
    for (k, (name, rs)) in panels.iter().enumerate() {
        let x_left = label_w + k as f32 * (PANEL_W + GAP);
        let finite = rs.iter().flat_map(|r| [r.lo, r.hi, r.estimate]).filter(|v| v.is_finite());
        let (mut lo, mut hi) = finite.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        if hi - lo <= 0.0 {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = 0.08 * (hi - lo);
        (lo, hi) = (lo - pad, hi + pad);
        let px = |v: f64| x_left + ((v - lo) / (hi - lo)) as f32 * PANEL_W;
        for (v, label) in ticks(lo, hi) {
            line(&mut pm, (px(v), top), (px(v), bottom), grid, 1.0);
            draw_text(&mut pm, px(v) - text_width(&label, 1.2) / 2.0, bottom + 8.0, &label, 1.2, black);
        }
        line(&mut pm, (px(0.0), top - 4.0), (px(0.0), bottom), black, 1.5);
        line(&mut pm, (x_left, bottom), (x_left + PANEL_W, bottom), black, 1.5);
        draw_text(&mut pm, x_left + PANEL_W / 2.0 - text_width(name, 1.5) / 2.0, top - 24.0, name, 1.5, black);
        for (i, r) in rs.iter().enumerate() {
            if !(r.lo.is_finite() && r.hi.is_finite() && r.estimate.is_finite()) {
                continue;
            }
            let c = if r.hi < 0.0 {
                rgb(PALETTE[0])
            } else if r.lo > 0.0 {
                rgb(PALETTE[1])
            } else {
                Color::from_rgba8(140, 140, 140, 255)
            };
            let y = row_y(i);
            line(&mut pm, (px(r.lo), y), (px(r.hi), y), c, 3.0);
            let mut paint = Paint::default();
            paint.set_color(c);
            if let Some(rect) = Rect::from_xywh(px(r.estimate) - 4.0, y - 4.0, 8.0, 8.0) {
                pm.fill_rect(rect, &paint, Transform::identity(), None);
            }
        }
    }
    pm.encode_png().map_err(|e| e.to_string())
}

/// Height of a label's box at scale 1.5 (the font's glyphs are 7 px tall).
const LABEL_H: f32 = 11.0;

/// Top-left corners for scatter labels, one per `(marker x, marker y, label width)` in pixels, in order.
///
/// Each label takes the first place, nearest first, where its box stays inside `bounds` (x0, y0, x1, y1) and
/// overlaps no marker in `markers` (8 px squares) and no label placed before it: right of its marker, left,
/// then rows above and below at growing distance (drawn with a leader). Where nothing is free, which needs
/// hundreds of labels, it falls back to the right of the marker.
fn place_labels(wanted: &[(f32, f32, f32)], markers: &[(f32, f32)], bounds: (f32, f32, f32, f32)) -> Vec<(f32, f32)> {
    let overlaps = |a: (f32, f32, f32, f32), b: (f32, f32, f32, f32)| a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3;
    let mut taken: Vec<(f32, f32, f32, f32)> = markers.iter().map(|m| (m.0 - 5.0, m.1 - 5.0, m.0 + 5.0, m.1 + 5.0)).collect();
    let mut out = Vec::with_capacity(wanted.len());
    for &(mx, my, w) in wanted {
        let mut candidates = vec![(mx + 8.0, my - 5.0), (mx - 8.0 - w, my - 5.0)];
        for row in 1..=40 {
            let dy = row as f32 * (LABEL_H + 2.0);
            for y in [my - 5.0 - dy, my - 5.0 + dy] {
                for x in [mx + 8.0, mx - w / 2.0, mx - 8.0 - w, mx + 8.0 + w / 2.0, mx - 8.0 - 1.5 * w] {
                    candidates.push((x, y));
                }
            }
        }
        let fits = |&(x, y): &(f32, f32)| {
            let r = (x - 1.0, y - 1.0, x + w + 1.0, y + LABEL_H + 1.0);
            r.0 >= bounds.0 && r.2 <= bounds.2 && r.1 >= bounds.1 && r.3 <= bounds.3 && !taken.iter().any(|t| overlaps(r, *t))
        };
        let (x, y) = candidates.iter().copied().find(|c| fits(c)).unwrap_or((mx + 8.0, my - 5.0));
        taken.push((x, y, x + w, y + LABEL_H));
        out.push((x, y));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A red series on the unit square.
    fn unit_chart(points: Vec<(f64, f64)>, scatter: bool) -> Chart {
        let series = vec![Series { label: "s".into(), points, rgb: [255, 0, 0] }];
        Chart { title: "t".into(), x_label: "x".into(), y_label: "y".into(), x_range: Some((0.0, 1.0)), y_range: Some((0.0, 1.0)), series, scatter }
    }

    #[test]
    fn tick_steps_are_round() {
        assert_eq!(tick_step(1.0), 0.2);
        assert_eq!(tick_step(3.0), 1.0);
        assert_eq!(tick_step(600.0), 200.0);
    }

    #[test]
    fn a_series_is_drawn_where_its_data_is() {
        let chart = unit_chart(vec![(0.0, 0.5), (1.0, 0.5)], false);
        let png = render_chart(&chart).expect("renders");
        let pm = Pixmap::decode_png(&png).expect("decodes");
        // The horizontal line y = 0.5 crosses the middle of the plot area.
        let (x, y) = ((LEFT + (W as f32 - LEFT - RIGHT) * 0.3) as u32, (TOP + (H as f32 - TOP - BOTTOM) * 0.5) as u32);
        let p = pm.pixel(x, y).expect("inside");
        assert!(p.red() > 200 && p.green() < 80, "pixel at the series: {p:?}");
        let q = pm.pixel(x, (TOP + 5.0) as u32 + 60).expect("inside");
        assert!(q.red() > 200 && q.green() > 200, "background above the series: {q:?}");
    }

    #[test]
    fn empty_and_non_finite_data_render() {
        let mut chart = Chart { title: "".into(), x_label: "".into(), y_label: "".into(), x_range: None, y_range: None, series: vec![], scatter: false };
        assert!(render_chart(&chart).is_ok());
        chart.series.push(Series { label: "nan".into(), points: vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)], rgb: [0, 0, 0] });
        assert!(render_chart(&chart).is_ok());
    }

    #[test]
    fn crowded_scatter_labels_overlap_nothing() {
        // Eight systems on one row (the benchmark's many rows at 0 collisions), two on the same spot.
        let xs = [400.0, 405.0, 410.0, 418.0, 425.0, 430.0, 430.0, 600.0];
        let wanted: Vec<(f32, f32, f32)> = xs.iter().map(|&x| (x, 420.0, 60.0)).collect();
        let markers: Vec<(f32, f32)> = wanted.iter().map(|w| (w.0, w.1)).collect();
        let bounds = (70.0, 58.0, 700.0, 430.0);
        let placed = place_labels(&wanted, &markers, bounds);
        let boxes: Vec<(f32, f32, f32, f32)> = placed.iter().zip(&wanted).map(|(p, w)| (p.0, p.1, p.0 + w.2, p.1 + LABEL_H)).collect();
        let overlaps = |a: (f32, f32, f32, f32), b: (f32, f32, f32, f32)| a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3;
        for (i, a) in boxes.iter().enumerate() {
            assert!(a.0 >= bounds.0 && a.2 <= bounds.2 && a.1 >= bounds.1 && a.3 <= bounds.3, "label {i} leaves the plot: {a:?}");
            for (j, b) in boxes.iter().enumerate().skip(i + 1) {
                assert!(!overlaps(*a, *b), "labels {i} and {j} overlap: {a:?} {b:?}");
            }
            for m in &markers {
                assert!(!overlaps(*a, (m.0 - 4.0, m.1 - 4.0, m.0 + 4.0, m.1 + 4.0)), "label {i} covers the marker at {m:?}");
            }
        }
        // A lone system keeps the place right of its marker.
        assert_eq!(placed[7], (608.0, 415.0));
    }

    #[test]
    fn a_scatter_draws_markers_without_lines() {
        let chart = unit_chart(vec![(0.2, 0.5), (0.8, 0.5)], true);
        let pm = Pixmap::decode_png(&render_chart(&chart).expect("renders")).expect("decodes");
        let (pw, ph) = (W as f32 - LEFT - RIGHT, H as f32 - TOP - BOTTOM);
        let at = |fx: f32| pm.pixel((LEFT + pw * fx) as u32, (TOP + ph * 0.5) as u32).expect("inside");
        // A marker at each point, nothing between them (a line chart would join them).
        assert!(at(0.2).red() > 200 && at(0.2).green() < 80, "{:?}", at(0.2));
        assert!(at(0.8).red() > 200 && at(0.8).green() < 80, "{:?}", at(0.8));
        assert!(at(0.5).green() > 200, "{:?}", at(0.5));
    }

    #[test]
    fn intervals_are_coloured_by_their_side_of_zero() {
        let row = |label: &str, lo: f64, hi: f64| IntervalRow { label: label.into(), estimate: (lo + hi) / 2.0, lo, hi };
        let panels = vec![("d".to_string(), vec![row("below", -3.0, -1.0), row("across", -1.0, 1.0), row("above", 1.0, 3.0)])];
        let png = render_intervals("t", &panels).unwrap();
        let pm = Pixmap::decode_png(&png).unwrap();
        // Count the bar colours (blue, grey, red), each in its own row.
        let at = |y: u32| (0..pm.width()).filter_map(|x| pm.pixel(x, y)).map(|p| (p.red(), p.green(), p.blue())).collect::<Vec<_>>();
        let rows: Vec<u32> = (0..3).map(|i| (64.0 + (i as f32 + 0.5) * 26.0) as u32).collect();
        assert!(at(rows[0]).contains(&(31, 119, 180)) && !at(rows[0]).contains(&(214, 39, 40)));
        assert!(at(rows[1]).contains(&(140, 140, 140)));
        assert!(at(rows[2]).contains(&(214, 39, 40)) && !at(rows[2]).contains(&(31, 119, 180)));
        assert!(render_intervals("t", &[]).is_err());
    }
}
