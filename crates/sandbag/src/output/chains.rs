//! The pictures of the paper's §5 from contact snapshots: force chains in a vertical slab
//! through the axis (Figs. 13-15), the force on the bottom plate as a map and a radial profile
//! (Fig. 14), and the probability density of contact forces (Fig. 16).

use crate::output::plot::{DrawError, Drawn, color};
use crate::run::snapshot::Snapshot;
use dem::Partner;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plate contacts: (x, y, |F_n|) per grain touching the plate.
pub type PlateForces = Vec<(f64, f64, f64)>;

/// What a force-chain picture shows.
#[derive(Debug, Clone, Copy)]
pub struct ChainStyle {
    /// Contacts whose normal force exceeds this many times the mean contact force (the
    /// paper: 1, "above the mean").
    pub threshold: f64,
    /// Width of the vertical slab |y| < width / 2 through the axis (m).
    pub slab_width: f64,
    pub container_radius: f64,
}

/// One segment of a chain in the x-z plane, with its force.
pub struct Segment {
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub force: f64,
}

/// The chain segments of a snapshot: contacts above the threshold whose contact point lies in
/// the slab, from centre to centre (to the contact point for a wall or the projectile). Also
/// returns the mean normal force over the loaded contacts (F_n > 0) of every kind.
pub fn chain_segments(s: &Snapshot, st: &ChainStyle) -> (Vec<Segment>, f64) {
    // Contacts in touch whose damping cancels the elastic force carry nothing: not counted.
    let loaded: Vec<f64> = s
        .contacts
        .iter()
        .map(|c| c.normal_force)
        .filter(|f| *f > 0.0)
        .collect();
    let mean = loaded.iter().sum::<f64>() / loaded.len().max(1) as f64;
    let centre = s.centres();
    let mut out = Vec::new();
    for c in &s.contacts {
        if c.normal_force <= st.threshold * mean || c.point.y.abs() > 0.5 * st.slab_width {
            continue;
        }
        let a = centre(c.a);
        let b = match c.b {
            Partner::Grain(j) => centre(Some(j)),
            _ => c.point.to_array(),
        };
        out.push(Segment {
            a: (a[0], a[2]),
            b: (b[0], b[2]),
            force: c.normal_force,
        });
    }
    (out, mean)
}

/// White (nothing) through orange to dark red, by fraction of the largest value (0..1).
fn pressure_color(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t) as u8;
    if f < 0.5 {
        let t = 2.0 * f;
        RGBColor(
            lerp(255.0, 245.0, t),
            lerp(255.0, 150.0, t),
            lerp(255.0, 40.0, t),
        )
    } else {
        let t = 2.0 * f - 1.0;
        RGBColor(
            lerp(245.0, 140.0, t),
            lerp(150.0, 0.0, t),
            lerp(40.0, 0.0, t),
        )
    }
}

fn heat(f: f64) -> RGBColor {
    // Light orange to dark red, by force fraction (0..1).
    let f = f.clamp(0.0, 1.0);
    RGBColor(
        (250.0 - 110.0 * f) as u8,
        (190.0 - 190.0 * f) as u8,
        (60.0 - 60.0 * f) as u8,
    )
}

/// Height of the highest grain top or of the projectile's top (m).
pub(crate) fn top_of(s: &Snapshot) -> f64 {
    s.grains
        .pos
        .iter()
        .zip(&s.grains.radius)
        .map(|(p, r)| p[2] + r)
        .fold(0.0, f64::max)
        .max(s.body.as_ref().map_or(0.0, |b| b.pos[2] + b.radius))
}

fn draw_chains<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    s: &Snapshot,
    st: &ChainStyle,
    title: &str,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    chains_panel(&root, s, st, title, false)?;
    root.present().map_err(|e| DrawError(e.to_string()))
}

/// One force-chain picture into `root`; `compact`: a panel of a series (short caption, no
/// line of figures).
fn chains_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &Snapshot,
    st: &ChainStyle,
    title: &str,
    compact: bool,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let (segs, mean) = chain_segments(s, st);
    let rc = st.container_radius;
    let top = top_of(s) + 0.005;
    let fmax = segs.iter().map(|x| x.force).fold(0.0, f64::max).max(1e-300);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", if compact { 16 } else { 22 }))
        .margin(if compact { 6 } else { 12 })
        .x_label_area_size(if compact { 30 } else { 45 })
        .y_label_area_size(if compact { 40 } else { 60 })
        .build_cartesian_2d(-100.0 * rc * 1.02..100.0 * rc * 1.02, 0.0..100.0 * top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (cm)")
        .y_desc("z (cm)")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series([PathElement::new(
            vec![
                (-100.0 * rc, 100.0 * top),
                (-100.0 * rc, 0.0),
                (100.0 * rc, 0.0),
                (100.0 * rc, 100.0 * top),
            ],
            grey.stroke_width(2),
        )])
        .map_err(e)?;
    let mut sorted: Vec<&Segment> = segs.iter().collect();
    // Strong chains drawn last, on top.
    sorted.sort_by(|a, b| a.force.total_cmp(&b.force));
    chart
        .draw_series(sorted.iter().map(|g| {
            // In 32 steps of colour and width: runs of segments drawn alike, which the SVG
            // writes as one path each (`output::svg`); finer steps are not seen.
            let f = (32.0 * g.force / fmax).round() / 32.0;
            PathElement::new(
                vec![
                    (100.0 * g.a.0, 100.0 * g.a.1),
                    (100.0 * g.b.0, 100.0 * g.b.1),
                ],
                heat(f).stroke_width(1 + (5.0 * f).round() as u32),
            )
        }))
        .map_err(e)?;
    if let Some(b) = &s.body {
        let ring: Vec<(f64, f64)> = (0..=72)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / 72.0;
                (
                    100.0 * (b.pos[0] + b.radius * a.cos()),
                    100.0 * (b.pos[2] + b.radius * a.sin()),
                )
            })
            .collect();
        chart
            .draw_series([PathElement::new(ring, color(0).stroke_width(2))])
            .map_err(e)?;
    }
    if compact {
        return Ok(());
    }
    root.draw(&Text::new(
        format!(
            "t = {:.2} ms, bottom force {:.3} kN; {} contacts above {} x the mean {:.2} N in |y| < {:.1} cm; widest line {:.1} N",
            1e3 * s.time_s,
            s.bottom_force_n / 1e3,
            segs.len(),
            st.threshold,
            mean,
            50.0 * st.slab_width,
            fmax
        ),
        (90, 42),
        ("sans-serif", 14),
    ))
    .map_err(e)?;
    Ok(())
}

fn draw_series<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    snaps: &[&Snapshot],
    st: &ChainStyle,
    cols: usize,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| DrawError(e.to_string()))?;
    let rows = snaps.len().div_ceil(cols);
    for (s, area) in snaps.iter().zip(root.split_evenly((rows, cols))) {
        let title = format!(
            "t = {:.2} ms, bottom force {:.3} kN",
            1e3 * s.time_s,
            s.bottom_force_n / 1e3
        );
        chains_panel(&area, s, st, &title, true)?;
    }
    root.present().map_err(|e| DrawError(e.to_string()))
}

/// Force chains of several snapshots (a time series, Fig. 13) as panels, `stem`.png and .svg.
/// Each panel scales its lines to its own strongest contact.
pub fn series_figure(
    stem: &Path,
    snaps: &[&Snapshot],
    st: &ChainStyle,
) -> crate::error::Result<()> {
    let cols = 3.min(snaps.len()).max(1);
    let top = snaps.iter().map(|s| top_of(s)).fold(0.02, f64::max);
    let w = 500u32;
    let h =
        ((w as f64 - 50.0) * top / (2.0 * st.container_radius) + 70.0).clamp(200.0, 900.0) as u32;
    let rows = snaps.len().div_ceil(cols) as u32;
    crate::png_and_svg!(
        stem,
        (w * cols as u32, h * rows),
        draw_series(snaps, st, cols)
    )
}

/// The force-chain picture of a snapshot, `stem`.png and .svg.
pub fn chains_figure(
    stem: &Path,
    s: &Snapshot,
    st: &ChainStyle,
    title: &str,
) -> crate::error::Result<()> {
    let top = top_of(s).max(0.02);
    // Equal scales on both axes.
    let w = 1000u32;
    let h =
        ((w as f64 - 80.0) * top / (2.0 * st.container_radius) + 110.0).clamp(300.0, 1400.0) as u32;
    crate::png_and_svg!(stem, (w, h), draw_chains(s, st, title))
}

/// The plate force binned: squares of side `bin` over the plate (x, y, pressure Pa) and
/// annuli of width `bin` (r mid, pressure Pa).
pub fn plate_profile(
    s: &Snapshot,
    plate: u32,
    rc: f64,
    bin: f64,
) -> (PlateForces, Vec<(f64, f64)>) {
    let f = s.plate_forces(plate);
    let n = (2.0 * rc / bin).ceil() as usize;
    let mut grid = vec![0.0; n * n];
    for &(x, y, fz) in &f {
        let i = (((x + rc) / bin) as usize).min(n - 1);
        let j = (((y + rc) / bin) as usize).min(n - 1);
        grid[i + n * j] += fz;
    }
    let mut map = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (-rc + (i as f64 + 0.5) * bin, -rc + (j as f64 + 0.5) * bin);
            if x.hypot(y) < rc {
                map.push((x, y, grid[i + n * j] / (bin * bin)));
            }
        }
    }
    (map, radial_profile(&f, rc, bin))
}

/// Plate force per annulus of width `bin` over its area: (r mid, pressure Pa).
pub fn radial_profile(f: &[(f64, f64, f64)], rc: f64, bin: f64) -> Vec<(f64, f64)> {
    let nr = (rc / bin).ceil() as usize;
    let mut ring = vec![0.0; nr];
    for &(x, y, fz) in f {
        ring[((x.hypot(y) / bin) as usize).min(nr - 1)] += fz;
    }
    (0..nr)
        .map(|k| {
            let (r1, r2) = (k as f64 * bin, ((k + 1) as f64 * bin).min(rc));
            (
                0.5 * (r1 + r2),
                ring[k] / (std::f64::consts::PI * (r2 * r2 - r1 * r1)),
            )
        })
        .collect()
}

fn draw_plate<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    s: &Snapshot,
    rc: f64,
    bin: f64,
    title: &str,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let (map, prof) = plate_profile(s, crate::setup::container::PLATE as u32, rc, bin);
    let pmax = map.iter().map(|x| x.2).fold(0.0, f64::max).max(1e-300);
    let (left, right) = root.split_horizontally(520);
    let cm = 100.0;
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("{title}: plate pressure"), ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-cm * rc..cm * rc, -cm * rc..cm * rc)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (cm)")
        .y_desc("y (cm)")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    // The cells in 64 shades, drawn shade by shade (they do not overlap): runs of cells
    // drawn alike, one path each in the SVG (`output::svg`).
    let shade = |p: f64| (64.0 * p / pmax).round() as i64;
    let mut cells: Vec<&(f64, f64, f64)> = map.iter().collect();
    cells.sort_by_key(|c| shade(c.2));
    chart
        .draw_series(cells.into_iter().map(|&(x, y, p)| {
            let h = 0.5 * bin;
            Rectangle::new(
                [(cm * (x - h), cm * (y - h)), (cm * (x + h), cm * (y + h))],
                pressure_color(shade(p) as f64 / 64.0).filled(),
            )
        }))
        .map_err(e)?;
    left.draw(&Text::new(
        format!("darkest: {:.1} kPa (bins {:.1} cm)", pmax / 1e3, cm * bin),
        (60, 40),
        ("sans-serif", 13),
    ))
    .map_err(e)?;
    let ymax = prof.iter().map(|x| x.1).fold(0.0, f64::max).max(1e-3) / 1e3 * 1.08;
    let mut c2 = ChartBuilder::on(&right)
        .caption("radial profile", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .build_cartesian_2d(0.0..cm * rc, 0.0..ymax)
        .map_err(e)?;
    c2.configure_mesh()
        .x_desc("distance from the axis r (cm)")
        .y_desc("mean pressure (kPa)")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let pts: Vec<(f64, f64)> = prof.iter().map(|&(r, p)| (cm * r, p / 1e3)).collect();
    c2.draw_series(LineSeries::new(pts.clone(), color(1).stroke_width(2)))
        .map_err(e)?;
    c2.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color(1).filled())))
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// The plate-force map and radial profile of a snapshot, `stem`.png and .svg.
pub fn plate_figure(stem: &Path, s: &Snapshot, rc: f64, title: &str) -> crate::error::Result<()> {
    crate::png_and_svg!(stem, (1100, 520), draw_plate(s, rc, 0.01, title))
}

/// Probability density of f / <f> in bins of `width` from 0: (bin centre, density).
pub fn force_pdf(forces: &[f64], width: f64) -> Vec<(f64, f64)> {
    let f: Vec<f64> = forces.iter().copied().filter(|x| *x > 0.0).collect();
    if f.is_empty() {
        return vec![];
    }
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    let top = f.iter().copied().fold(0.0, f64::max) / mean;
    let nb = (top / width).ceil() as usize + 1;
    let mut count = vec![0usize; nb];
    for x in &f {
        count[((x / mean / width) as usize).min(nb - 1)] += 1;
    }
    count
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0)
        .map(|(k, &c)| {
            (
                (k as f64 + 0.5) * width,
                c as f64 / (f.len() as f64 * width),
            )
        })
        .collect()
}

fn draw_pdf<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    curves: &[(String, Vec<(f64, f64)>)],
    title: &str,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let xmax = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .fold(1.0, f64::max)
        .min(12.0);
    let ymin = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .fold(1.0, f64::min)
        .max(1e-6);
    let ymax = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .fold(1e-3, f64::max)
        * 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..xmax, (ymin * 0.5..ymax).log_scale())
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("normal contact force / mean")
        .y_desc("probability density")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for (k, (name, pts)) in curves.iter().enumerate() {
        let c = color(k);
        let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 <= xmax).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
            .map_err(e)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
            .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Contact-force PDFs of several snapshots on one log-scale plot, `stem`.png and .svg.
pub fn pdf_figure(
    stem: &Path,
    curves: &[(String, Vec<f64>)],
    title: &str,
) -> crate::error::Result<()> {
    let pdfs: Vec<(String, Vec<(f64, f64)>)> = curves
        .iter()
        .map(|(n, f)| (n.clone(), force_pdf(f, 0.25)))
        .collect();
    crate::png_and_svg!(stem, (1000, 650), draw_pdf(&pdfs, title))
}

/// What the report needs of a contacts CSV written by `Snapshot::contacts_csv`: the
/// grain-grain normal forces, and the plate contacts (x, y, |F_n|).
pub fn profiles_figure(
    stem: &Path,
    curves: &[(String, PlateForces)],
    rc: f64,
    title: &str,
) -> crate::error::Result<()> {
    let bin = 0.01;
    let charts = vec![crate::output::plot::Chart {
        title: title.into(),
        x_label: "distance from the axis r (cm)".into(),
        y_label: "mean plate pressure (kPa)".into(),
        curves: curves
            .iter()
            .enumerate()
            .map(|(k, (name, f))| {
                let pts = radial_profile(f, rc, bin)
                    .into_iter()
                    .map(|(r, p)| (100.0 * r, p / 1e3))
                    .collect();
                crate::output::plot::Curve::line(name, pts)
                    .with(crate::output::plot::Kind::Points, k)
            })
            .collect(),
        vlines: vec![],
        vspans: vec![],
    }];
    crate::output::plot::figure(stem, &charts, 1, (1000, 600))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pdf_integrates_to_one_and_has_mean_one() {
        let f: Vec<f64> = (1..=1000)
            .map(|k| (k as f64 * 0.37).sin().abs() * 3.0 + 0.01)
            .collect();
        let p = force_pdf(&f, 0.25);
        let area: f64 = p.iter().map(|x| x.1 * 0.25).sum();
        assert!((area - 1.0).abs() < 1e-12, "{area}");
        let mean: f64 = p.iter().map(|x| x.0 * x.1 * 0.25).sum();
        assert!((mean - 1.0).abs() < 0.13, "{mean}");
    }
}
