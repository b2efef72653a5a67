//! Figures (SVG and PNG through plotters, DejaVu Sans embedded so no system fonts are needed).

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid by construction; a failure would only mean text is missing.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// One curve of a panel.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values (same length).
    pub y: Vec<f64>,
    /// Palette index (joint number).
    pub color: usize,
    /// Dashed (e.g. the learned planner) or solid (e.g. the optimal one).
    pub dashed: bool,
    /// Draw unconnected markers instead of a line (for per-query values).
    pub points: bool,
}

/// One panel of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Curves.
    pub curves: Vec<Curve>,
    /// Horizontal reference lines (value, label), drawn grey.
    pub hlines: Vec<(f64, String)>,
}

/// Joint colours.
pub fn color(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    C[i % C.len()]
}

fn bounds(p: &Panel) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for c in &p.curves {
        for (&x, &y) in c.x.iter().zip(&c.y) {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    for (v, _) in &p.hlines {
        y0 = y0.min(*v);
        y1 = y1.max(*v);
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.06).max(1e-9);
    // A little room on both sides so that markers at the extremes are not cut by the frame.
    let xpad = (x1 - x0) * 0.02;
    (x0 - xpad, x1 + xpad, y0 - pad, y1 + pad)
}

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {x:?}");
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (p, area) in panels.iter().zip(areas) {
        let (x0, x1, y0, y1) = bounds(p);
        let mut chart = ChartBuilder::on(&area)
            .caption(&p.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 12))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        for (v, label) in &p.hlines {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x0, *v), (x1, *v)],
                    6,
                    4,
                    BLACK.mix(0.5).stroke_width(1),
                ))
                .map_err(e)?
                .label(label.clone())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.mix(0.5)));
        }
        for c in &p.curves {
            let col = color(c.color);
            let pts: Vec<(f64, f64)> =
                c.x.iter()
                    .copied()
                    .zip(c.y.iter().copied())
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
            let style = col.stroke_width(2);
            let anno = if c.points {
                chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, col.filled())))
                    .map_err(e)?
            } else if c.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 5, 3, style))
                    .map_err(e)?
            } else {
                chart.draw_series(LineSeries::new(pts, style)).map_err(e)?
            };
            if !c.label.is_empty() {
                anno.label(c.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2))
                });
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 11))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// What one figure holds: line/point panels or box-plot panels.
enum Figure<'a> {
    Lines(&'a [Panel]),
    Boxes(&'a [BoxPanel]),
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    fig: &Figure<'_>,
    cols: usize,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    match fig {
        Figure::Lines(p) => draw_panels(root, title, p, cols),
        Figure::Boxes(p) => draw_boxes(root, title, p, cols),
    }
}

/// Writes `stem.svg` and `stem.png` of one figure, creating the folder.
fn write_figure(
    stem: &Path,
    title: &str,
    fig: Figure<'_>,
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    register_font();
    if let Some(d) = stem.parent() {
        std::fs::create_dir_all(d)?;
    }
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(
        SVGBackend::new(&svg, size).into_drawing_area(),
        title,
        &fig,
        cols,
    )?;
    draw(
        BitMapBackend::new(&png, size).into_drawing_area(),
        title,
        &fig,
        cols,
    )?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` with the panels laid out in `cols` columns.
pub fn write_panels(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    write_figure(stem, title, Figure::Lines(panels), cols, size)
}

/// A box-plot panel: for every group (e.g. a payload) one box per series (e.g. a planner).
#[derive(Clone, Debug)]
pub struct BoxPanel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label (the groups).
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Group labels.
    pub groups: Vec<String>,
    /// Series names (legend), one colour each.
    pub series: Vec<String>,
    /// `values[g][k]`: the samples of series `k` in group `g`.
    pub values: Vec<Vec<Vec<f64>>>,
    /// Horizontal reference lines (value, label).
    pub hlines: Vec<(f64, String)>,
}

/// Quartiles, whiskers (the furthest samples within 1.5 IQR of the box) and outliers.
pub struct BoxStats {
    /// Lower whisker.
    pub lo: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Upper whisker.
    pub hi: f64,
    /// Samples beyond the whiskers.
    pub outliers: Vec<f64>,
}

/// Box statistics of the finite values (None when there are none).
pub fn box_stats(v: &[f64]) -> Option<BoxStats> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return None;
    }
    s.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let t = p * (s.len() - 1) as f64;
        let (i, f) = (t.floor() as usize, t - t.floor());
        s[i] + f * (s[(i + 1).min(s.len() - 1)] - s[i])
    };
    let (q1, median, q3) = (q(0.25), q(0.5), q(0.75));
    let iqr = q3 - q1;
    let (wlo, whi) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let inside: Vec<f64> = s
        .iter()
        .copied()
        .filter(|x| *x >= wlo && *x <= whi)
        .collect();
    Some(BoxStats {
        lo: inside.first().copied().unwrap_or(q1),
        q1,
        median,
        q3,
        hi: inside.last().copied().unwrap_or(q3),
        outliers: s.iter().copied().filter(|x| *x < wlo || *x > whi).collect(),
    })
}

fn draw_boxes<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[BoxPanel],
    cols: usize,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {x:?}");
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (p, area) in panels.iter().zip(areas) {
        let all: Vec<f64> = p
            .values
            .iter()
            .flatten()
            .flatten()
            .copied()
            .filter(|x| x.is_finite())
            .chain(p.hlines.iter().map(|h| h.0))
            .collect();
        let (mut y0, mut y1) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if !y0.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        let pad = ((y1 - y0) * 0.06).max(1e-9);
        let ng = p.groups.len().max(1);
        let groups = p.groups.clone();
        let mut chart = ChartBuilder::on(&area)
            .caption(&p.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.5f64..(ng as f64 - 0.5), (y0 - pad)..(y1 + pad))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .x_labels(ng)
            .x_label_formatter(&move |x: &f64| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < groups.len() {
                    groups[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 12))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        for (v, label) in &p.hlines {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(-0.5, *v), (ng as f64 - 0.5, *v)],
                    6,
                    4,
                    BLACK.mix(0.5).stroke_width(1),
                ))
                .map_err(e)?
                .label(label.clone())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.mix(0.5)));
        }
        let ns = p.series.len().max(1);
        let slot = 0.8 / ns as f64;
        for (k, name) in p.series.iter().enumerate() {
            let col = color(k);
            let mut elems: Vec<PathElement<(f64, f64)>> = Vec::new();
            let mut rects = Vec::new();
            let mut dots = Vec::new();
            for (g, per) in p.values.iter().enumerate() {
                let Some(b) = per.get(k).and_then(|v| box_stats(v)) else {
                    continue;
                };
                let c = g as f64 - 0.4 + slot * (k as f64 + 0.5);
                let w = slot * 0.38;
                rects.push(Rectangle::new(
                    [(c - w, b.q1), (c + w, b.q3)],
                    col.mix(0.35).filled(),
                ));
                rects.push(Rectangle::new(
                    [(c - w, b.q1), (c + w, b.q3)],
                    col.stroke_width(1),
                ));
                elems.push(PathElement::new(
                    vec![(c - w, b.median), (c + w, b.median)],
                    col.stroke_width(2),
                ));
                elems.push(PathElement::new(
                    vec![(c, b.q3), (c, b.hi)],
                    col.stroke_width(1),
                ));
                elems.push(PathElement::new(
                    vec![(c, b.q1), (c, b.lo)],
                    col.stroke_width(1),
                ));
                elems.push(PathElement::new(
                    vec![(c - w / 2.0, b.hi), (c + w / 2.0, b.hi)],
                    col.stroke_width(1),
                ));
                elems.push(PathElement::new(
                    vec![(c - w / 2.0, b.lo), (c + w / 2.0, b.lo)],
                    col.stroke_width(1),
                ));
                dots.extend(
                    b.outliers
                        .iter()
                        .map(|&y| Circle::new((c, y), 2, col.stroke_width(1))),
                );
            }
            chart
                .draw_series(rects)
                .map_err(e)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.mix(0.5).filled())
                });
            chart.draw_series(elems).map_err(e)?;
            chart.draw_series(dots).map_err(e)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 11))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `stem.svg` and `stem.png` with box-plot panels in `cols` columns.
pub fn write_boxes(
    stem: &Path,
    title: &str,
    panels: &[BoxPanel],
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    write_figure(stem, title, Figure::Boxes(panels), cols, size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_stats_quartiles_and_outliers() {
        // 1..=9 and one far outlier: quartiles by linear interpolation on the 10 sorted values.
        let mut v: Vec<f64> = (1..=9).map(f64::from).collect();
        v.push(100.0);
        v.push(f64::NAN);
        let b = box_stats(&v).unwrap();
        assert!((b.median - 5.5).abs() < 1e-12);
        assert!((b.q1 - 3.25).abs() < 1e-12 && (b.q3 - 7.75).abs() < 1e-12);
        assert_eq!(b.outliers, vec![100.0]);
        assert_eq!((b.lo, b.hi), (1.0, 9.0));
        assert!(box_stats(&[f64::NAN]).is_none());
    }

    #[test]
    fn writes_svg_and_png() {
        let dir = std::env::temp_dir().join(format!("tomp-plots-{}", std::process::id()));
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        let panel = Panel {
            title: "q".into(),
            x_label: "t (s)".into(),
            y_label: "rad".into(),
            curves: vec![Curve {
                label: "joint 1".into(),
                y: x.iter().map(|t| t.sin()).collect(),
                x: x.clone(),
                color: 0,
                dashed: true,
                points: false,
            }],
            hlines: vec![(1.0, "limit".into())],
        };
        let stem = dir.join("fig");
        let mut dots = panel.clone();
        dots.curves[0].points = true;
        write_panels(&stem, "test", &[panel, dots], 2, (800, 300)).unwrap();
        let png = std::fs::read(stem.with_extension("png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("joint 1"));
        let boxes = BoxPanel {
            title: "durations".into(),
            x_label: "payload (kg)".into(),
            y_label: "s".into(),
            groups: vec!["0".into(), "4".into()],
            series: vec!["optimal".into(), "learned".into()],
            values: vec![vec![x.clone(), x.clone()], vec![x.clone(), vec![]]],
            hlines: vec![],
        };
        let stem = dir.join("boxes");
        write_boxes(&stem, "test", &[boxes], 1, (600, 300)).unwrap();
        let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
        assert!(svg.contains("learned") && svg.contains("payload (kg)"));
        let _ = std::fs::remove_dir_all(dir);
    }
}
