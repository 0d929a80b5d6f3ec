//! PNG and SVG plots (plotters, with the DejaVu font embedded so that PNG text needs no system
//! font).

use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

pub fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Why a figure could not be drawn (plotters' message), before its file is known.
#[derive(Debug)]
pub struct DrawError(pub String);

/// What a drawing function over a plotters backend returns.
pub type Drawn = Result<(), DrawError>;

/// Draw one figure twice, as `stem`.png and `stem`.svg: `$draw(area, args...)` is a function
/// generic over the plotters backend returning `Drawn`. A failure names the file.
#[macro_export]
macro_rules! png_and_svg {
    ($stem:expr, $size:expr, $draw:ident ( $($arg:expr),* )) => {{
        use plotters::prelude::IntoDrawingArea as _;
        $crate::output::plot::register_font();
        let stem: &std::path::Path = $stem;
        let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
        let fail = |path: &std::path::Path| {
            let path = path.to_path_buf();
            move |e: $crate::output::plot::DrawError| $crate::error::Error::Plot { path, why: e.0 }
        };
        $draw(plotters::prelude::BitMapBackend::new(&png, $size).into_drawing_area(), $($arg),*)
            .map_err(fail(&png))?;
        // Drawn to memory and written compact (`output::svg`): the same picture, a fraction of
        // plotters' bytes.
        let mut text = String::new();
        $draw(plotters::prelude::SVGBackend::with_string(&mut text, $size).into_drawing_area(), $($arg),*)
            .map_err(fail(&svg))?;
        std::fs::write(&svg, $crate::output::svg::compact(&text))
            .map_err(|e| fail(&svg)($crate::output::plot::DrawError(e.to_string())))
    }};
}

/// Ten colours that stay apart on white (Tableau 10); plotters' Palette99 starts with a pale
/// yellow that vanishes on a white page.
pub fn color(k: usize) -> RGBColor {
    const C: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (214, 39, 40),
        (44, 160, 44),
        (255, 127, 14),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (23, 190, 207),
        (188, 189, 34),
        (127, 127, 127),
    ];
    let (r, g, b) = C[k % C.len()];
    RGBColor(r, g, b)
}

/// One curve: a name and its (x, y) points.
pub struct Series<'a> {
    pub name: &'a str,
    pub points: Vec<(f64, f64)>,
}

/// A line plot of several series, written as PNG and SVG beside each other (`stem`.png/.svg).
pub fn line_plot(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> crate::error::Result<()> {
    let chart = Chart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        curves: series
            .iter()
            .map(|s| Curve::line(s.name, s.points.clone()))
            .collect(),
        vlines: vec![],
        vspans: vec![],
    };
    figure(stem, &[chart], 1, (1000, 600))
}

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Line,
    /// Markers joined by a thin line (measured points).
    Points,
    /// A dashed line (a fit or a reference from the paper).
    Dashed,
    /// Small pale markers, unjoined (each realisation behind a mean).
    Faint,
    /// A thin pale line (a realisation's history behind the mean curve).
    FaintLine,
    /// A shaded band between `Curve::bars` (low, high) at each point's x (a mean curve's
    /// spread over realisations).
    Band,
    /// A filled bar at each point's x from its `Curve::bars` low to high: one layer of a
    /// stacked bar chart (each case's share of a whole, one curve per share).
    Stacked,
}

/// The width of a stacked bar: 70 % of the closest two x of the chart's stacked curves (a
/// tenth of the x range for one).
fn bar_width(c: &Chart) -> f64 {
    let mut xs: Vec<f64> = c
        .curves
        .iter()
        .filter(|s| s.kind == Kind::Stacked)
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .filter(|x| x.is_finite())
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let gap = xs
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if gap.is_finite() {
        0.7 * gap
    } else {
        0.1 * xs.first().map_or(1.0, |x| x.abs().max(1e-12))
    }
}

#[derive(Debug, Clone)]
pub struct Curve {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub kind: Kind,
    /// Palette index; curves of one quantity share it (a fit with its points).
    pub color: usize,
    /// Per point, the (low, high) of its error bar (an interval); empty: none. For
    /// `Kind::Band`, the band's edges.
    pub bars: Vec<(f64, f64)>,
}

impl Curve {
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            kind: Kind::Line,
            color: usize::MAX,
            bars: Vec::new(),
        }
    }

    /// Error bars (low, high), one per point.
    pub fn with_bars(mut self, bars: Vec<(f64, f64)>) -> Self {
        self.bars = bars;
        self
    }
    pub fn with(mut self, kind: Kind, color: usize) -> Self {
        self.kind = kind;
        self.color = color;
        self
    }
}

/// One panel.
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Vertical marker lines (x, label), e.g. the critical thickness.
    pub vlines: Vec<(f64, String)>,
    /// Shaded vertical spans (x from, x to, label), e.g. the interval of the critical thickness.
    pub vspans: Vec<(f64, f64, String)>,
}

impl Chart {
    /// A panel with no marker lines or spans.
    pub fn new(title: &str, x: &str, y: &str, curves: Vec<Curve>) -> Self {
        Self {
            title: title.into(),
            x_label: x.into(),
            y_label: y.into(),
            curves,
            vlines: vec![],
            vspans: vec![],
        }
    }
}

/// Layers stacked one on another at each x: `layers[k]` is (name, the layer's thickness at
/// each x), drawn as `kind` (`Stacked` bars or `Band`s) in colour k; a negative thickness is
/// drawn as none.
pub fn stack(xs: &[f64], layers: &[(&str, Vec<f64>)], kind: Kind) -> Vec<Curve> {
    let mut below = vec![0.0; xs.len()];
    layers
        .iter()
        .enumerate()
        .map(|(k, (name, thick))| {
            let mut points = Vec::new();
            let mut bars = Vec::new();
            for (i, (&x, &t)) in xs.iter().zip(thick).enumerate() {
                let top = below[i] + t.max(0.0);
                points.push((x, top));
                bars.push((below[i], top));
                below[i] = top;
            }
            Curve::line(name, points).with(kind, k).with_bars(bars)
        })
        .collect()
}

/// Panels in a grid of `cols` columns, as `stem`.png and `stem`.svg, `size` pixels in all.
pub fn figure(
    stem: &Path,
    charts: &[Chart],
    cols: usize,
    size: (u32, u32),
) -> crate::error::Result<()> {
    crate::png_and_svg!(stem, size, draw_grid(charts, cols))
}

fn draw_grid<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    charts: &[Chart],
    cols: usize,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let cols = cols.max(1);
    let rows = charts.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    let small = rows * cols > 2;
    for (c, area) in charts.iter().zip(areas) {
        draw(area, c, small)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    c: &Chart,
    small: bool,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    let (x0, x1, y0, y1) = bounds(c);
    let (cap, lab, desc) = if small { (18, 12, 13) } else { (26, 16, 18) };
    let mut chart = ChartBuilder::on(&root)
        .caption(&c.title, ("sans-serif", cap))
        .margin(if small { 8 } else { 15 })
        .x_label_area_size(if small { 38 } else { 50 })
        .y_label_area_size(if small { 58 } else { 80 })
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .label_style(("sans-serif", lab))
        .axis_desc_style(("sans-serif", desc))
        .draw()
        .map_err(e)?;
    let mut named = false;
    for (a, b, label) in &c.vspans {
        let grey = RGBColor(90, 90, 90);
        let anno = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(*a, y0), (*b, y1)],
                grey.mix(0.15).filled(),
            )))
            .map_err(e)?;
        if !label.is_empty() {
            named = true;
            anno.label(label.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], grey.mix(0.15).filled())
            });
        }
    }
    let cap = 0.006 * (x1 - x0);
    let spec = chart.as_coord_spec().clone();
    let px = move |p: (f64, f64)| spec.translate(&p);
    let mut auto = 0;
    for s in &c.curves {
        let k = if s.color == usize::MAX {
            auto += 1;
            auto - 1
        } else {
            s.color
        };
        let color = color(k).to_rgba();
        // A line is drawn from its decimation at the plot's pixels: the same picture at this
        // size (every column's vertical extent kept, so every peak), a fraction of the SVG's
        // bytes (a study's force histories were 21.7 MB of its report); the full series
        // stays in the CSV.
        let finite: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let finite = if matches!(s.kind, Kind::Line | Kind::FaintLine | Kind::Dashed) {
            decimate(&finite, &px)
        } else {
            finite
        };
        let pts = finite.iter().copied();
        if !matches!(s.kind, Kind::Band | Kind::Stacked) && !s.bars.is_empty() {
            for (p, (lo, hi)) in s.points.iter().zip(&s.bars) {
                if !(p.0.is_finite() && lo.is_finite() && hi.is_finite()) {
                    continue;
                }
                let style = color.stroke_width(1);
                chart
                    .draw_series([
                        PathElement::new(vec![(p.0, *lo), (p.0, *hi)], style),
                        PathElement::new(vec![(p.0 - cap, *lo), (p.0 + cap, *lo)], style),
                        PathElement::new(vec![(p.0 - cap, *hi), (p.0 + cap, *hi)], style),
                    ])
                    .map_err(e)?;
            }
        }
        let anno = match s.kind {
            Kind::Band => {
                // Each edge decimated as a line is: the same filled area at this size.
                let side = |f: fn(&(f64, f64)) -> f64| -> Vec<(f64, f64)> {
                    let v: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .zip(&s.bars)
                        .map(|(p, b)| (p.0, f(b)))
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .collect();
                    decimate(&v, &px)
                };
                let mut edge = side(|b| b.1);
                edge.extend(side(|b| b.0).into_iter().rev());
                chart
                    .draw_series(std::iter::once(Polygon::new(edge, color.mix(0.2).filled())))
                    .map_err(e)?
            }
            Kind::Stacked => {
                let h = 0.5 * bar_width(c);
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .zip(&s.bars)
                            .filter(|(p, b)| p.0.is_finite() && b.0.is_finite() && b.1.is_finite())
                            .map(|(p, b)| {
                                Rectangle::new([(p.0 - h, b.0), (p.0 + h, b.1)], color.filled())
                            }),
                    )
                    .map_err(e)?
            }
            Kind::Faint => chart
                .draw_series(pts.map(|p| Circle::new(p, 2, color.mix(0.35).filled())))
                .map_err(e)?,
            Kind::FaintLine => chart
                .draw_series(LineSeries::new(pts, color.mix(0.3).stroke_width(1)))
                .map_err(e)?,
            Kind::Line => chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(e)?,
            Kind::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 6, 4, color.stroke_width(2)))
                .map_err(e)?,
            Kind::Points => {
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(1)))
                    .map_err(e)?;
                chart
                    .draw_series(pts.map(|p| Circle::new(p, 4, color.filled())))
                    .map_err(e)?
            }
        };
        if !s.name.is_empty() {
            named = true;
            let kind = s.kind;
            anno.label(s.name.as_str()).legend(move |(x, y)| {
                let style = color.stroke_width(2);
                match kind {
                    Kind::Stacked => {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], color.stroke_width(8))
                            + Circle::new((10, 0), 0, color.filled())
                    }
                    Kind::Band => {
                        EmptyElement::at((x, y))
                            + PathElement::new(
                                vec![(0, 0), (20, 0)],
                                color.mix(0.2).stroke_width(8),
                            )
                            + Circle::new((10, 0), 0, color.filled())
                    }
                    Kind::Faint => {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (0, 0)], style)
                            + Circle::new((10, 0), 2, color.mix(0.35).filled())
                    }
                    Kind::Points => {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], style)
                            + Circle::new((10, 0), 4, color.filled())
                    }
                    _ => {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], style)
                            + Circle::new((10, 0), 0, color.filled())
                    }
                }
            });
        }
    }
    for (x, label) in &c.vlines {
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(DashedLineSeries::new(
                [(*x, y0), (*x, y1)],
                5,
                5,
                grey.stroke_width(2),
            ))
            .map_err(e)?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2))
            });
        named = true;
    }
    if named {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", lab))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// `points` (a path, in order) as drawn where `px` puts each point (its pixel): of each run
/// of consecutive points in one pixel column, the first, the lowest, the highest and the
/// last, in their order, one point kept of those at one pixel (the path's first or last,
/// else the column's highest, else its lowest); then the middle of three kept points on one pixel row or column, between
/// the other two, unless it is above or below both in the data. The line through what is
/// kept covers the same pixels: every column's vertical extent is kept, so every peak, and
/// the sample of each column's maximum is kept as it is.
pub fn decimate(points: &[(f64, f64)], px: impl Fn((f64, f64)) -> (i32, i32)) -> Vec<(f64, f64)> {
    let mut kept: Vec<((f64, f64), (i32, i32))> = Vec::with_capacity(points.len().min(4096));
    let mut start = 0;
    while start < points.len() {
        let c = px(points[start]).0;
        let mut end = start + 1;
        while end < points.len() && px(points[end]).0 == c {
            end += 1;
        }
        let run = &points[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in run.iter().enumerate() {
            if p.1 < run[lo].1 {
                lo = k;
            }
            if p.1 > run[hi].1 {
                hi = k;
            }
        }
        let mut order = [0, lo, hi, run.len() - 1];
        order.sort_unstable();
        let mut group: Vec<usize> = Vec::with_capacity(4);
        // The path's own ends stay as they are (a band's edges meet at them).
        let end_of_path = |k: usize| (start == 0 && k == 0) || start + k + 1 == points.len();
        let emit = |group: &mut Vec<usize>, kept: &mut Vec<_>| {
            let pick = if let Some(&k) = group.iter().find(|&&k| end_of_path(k)) {
                k
            } else if group.contains(&hi) {
                hi
            } else if group.contains(&lo) {
                lo
            } else {
                group[0]
            };
            kept.push((run[pick], px(run[pick])));
            group.clear();
        };
        for k in order {
            if group.last() == Some(&k) {
                continue;
            }
            if let Some(&g) = group.last()
                && px(run[g]) != px(run[k])
            {
                emit(&mut group, &mut kept);
            }
            group.push(k);
        }
        emit(&mut group, &mut kept);
        start = end;
    }
    let between = |a: i32, b: i32, c: i32| (a <= b && b <= c) || (c <= b && b <= a);
    let mut out: Vec<((f64, f64), (i32, i32))> = Vec::with_capacity(kept.len());
    for (k, &p) in kept.iter().enumerate() {
        if let (Some(&a), Some(&c)) = (out.last(), kept.get(k + 1)) {
            let (a, b, c): (((f64, f64), (i32, i32)), _, ((f64, f64), (i32, i32))) = (a, p, c);
            let straight = (a.1.1 == b.1.1 && b.1.1 == c.1.1 && between(a.1.0, b.1.0, c.1.0))
                || (a.1.0 == b.1.0 && b.1.0 == c.1.0 && between(a.1.1, b.1.1, c.1.1));
            let extreme = (b.0.1 > a.0.1 && b.0.1 > c.0.1) || (b.0.1 < a.0.1 && b.0.1 < c.0.1);
            if straight && !extreme {
                continue;
            }
        }
        out.push(p);
    }
    out.into_iter().map(|p| p.0).collect()
}

/// Axis ranges: the data's x range; y from 0 (or below, for negative data) to 5 % above the top.
fn bounds(c: &Chart) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for s in &c.curves {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        for (p, &(lo, hi)) in s.points.iter().zip(&s.bars) {
            if p.0.is_finite() && lo.is_finite() && hi.is_finite() {
                y0 = y0.min(lo);
                y1 = y1.max(hi);
            }
        }
    }
    for (x, _) in &c.vlines {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
    }
    for (a, b, _) in &c.vspans {
        if a.is_finite() && b.is_finite() {
            x0 = x0.min(*a);
            x1 = x1.max(*b);
        }
    }
    if !x0.is_finite() || x1 <= x0 {
        x0 = if x0.is_finite() { x0 - 0.5 } else { 0.0 };
        x1 = x0 + 1.0;
    }
    let bars = c.curves.iter().any(|s| s.kind == Kind::Stacked);
    let pad = if bars {
        0.6 * bar_width(c)
    } else {
        0.02 * (x1 - x0)
    };
    let y1 = if y1 > y0 {
        y1 + 0.05 * (y1 - y0)
    } else {
        y0 + 1.0
    };
    let y0 = if y0 < 0.0 { y0 - 0.05 * (y1 - y0) } else { 0.0 };
    (x0 - pad, x1 + pad, y0, y1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A force history of 20,000 samples, three sharp peaks (one sample wide), noise and a
    /// flat start: decimated at 600 pixel columns by 300 rows it keeps every peak the
    /// analysis reads (`run::drop::find_peaks`'s samples, each as it is), every column's
    /// extent in pixels, the path's ends, and far fewer points; a flat line keeps its ends.
    #[test]
    fn the_decimated_curve_keeps_every_peak_and_every_columns_extent() {
        let n = 20_000;
        let mut pts: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-6;
                let noise = ((k * 7919) % 1000) as f64 * 1e-3;
                let f = if k < 2000 {
                    0.0
                } else {
                    400.0 * (t * 300.0).sin().abs() + noise
                };
                (t, f)
            })
            .collect();
        for (k, f) in [(2345, 900.0), (9876, 1500.0), (17_001, 700.0)] {
            pts[k].1 = f;
        }
        let (x1, y1) = ((n - 1) as f64 * 1e-6, 1600.0);
        let px = |p: (f64, f64)| {
            (
                (40.0 + 600.0 * p.0 / x1).round() as i32,
                (310.0 - 300.0 * p.1 / y1).round() as i32,
            )
        };
        let d = decimate(&pts, px);
        assert!(d.len() <= 4 * 601 && d.len() < n / 8, "{} points", d.len());
        for k in [2345, 9876, 17_001] {
            assert!(d.contains(&pts[k]), "the peak at sample {k} kept");
        }
        // Every peak the run's analysis finds, as it is.
        let samples: Vec<crate::run::drop::Sample> = pts
            .iter()
            .map(|&(t, f)| crate::run::drop::Sample {
                time_s: t,
                bottom_force_n: f,
                projectile_force_n: 0.0,
                projectile_z_m: 0.0,
                projectile_vz_m_s: 0.0,
                kinetic_energy_j: 0.0,
                container_force_n: f,
                projectile_bottom_m: f64::NAN,
                projectile_orientation: [f64::NAN; 4],
                projectile_omega_rad_s: [f64::NAN; 3],
                energy: None,
            })
            .collect();
        let peaks = crate::run::drop::find_peaks(&samples, 0.0, 0.0);
        assert!(peaks.len() >= 4, "{peaks:?}");
        for p in &peaks {
            assert!(d.contains(&(p.time_s, p.force_n)), "{p:?} kept");
        }
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        // The zero force before the impact: one straight line, its two ends (and the start
        // of the rise).
        assert!(d.iter().filter(|p| p.1 == 0.0).count() <= 3);
        // Each column's lowest and highest pixel rows, as in the whole series, and the
        // drawn line (in pixels, between kept points) spans them.
        let extent = |v: &[(f64, f64)]| {
            let mut e = std::collections::BTreeMap::new();
            for w in v.windows(2) {
                let (a, b) = (px(w[0]), px(w[1]));
                for (c, y) in [(a.0, a.1), (b.0, b.1)] {
                    let r = e.entry(c).or_insert((i32::MAX, i32::MIN));
                    *r = (r.0.min(y), r.1.max(y));
                }
                // A straight run over columns: every column between at its row.
                if a.1 == b.1 {
                    for c in a.0.min(b.0)..=a.0.max(b.0) {
                        let r = e.entry(c).or_insert((i32::MAX, i32::MIN));
                        *r = (r.0.min(a.1), r.1.max(a.1));
                    }
                }
            }
            e
        };
        assert_eq!(extent(&d), extent(&pts));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0), "in order: a path");
        // A few points come back as they are.
        let few = [(0.0, 1.0), (0.5 * x1, 800.0), (x1, 3.0)];
        assert_eq!(decimate(&few, px), few.to_vec());
    }
}
