//! The stiffness study in the report: its figures (the paper's quantities against E, the
//! front's and the early force's collapses) and its section (the statement, the rows
//! against the laws, the tables).

use crate::output::plot::{Chart, Curve, Kind};
use crate::study::report::esc;
use crate::study::stiffness::Stiffness;
use std::fmt::Write;

/// Where a figure goes: its name, caption and panels.
pub(super) type Put<'a> = dyn FnMut(&str, String, Vec<Chart>) -> crate::Result<()> + 'a;

pub(super) fn figures(put: &mut Put, x: &Stiffness) -> crate::Result<()> {
    // Each quantity over its value at the softest E, against E: one panel per bed.
    let charts: Vec<Chart> = x
        .beds
        .iter()
        .map(|t| {
            let lo = (0..t.youngs_pa.len())
                .min_by(|a, b| t.youngs_pa[*a].total_cmp(&t.youngs_pa[*b]))
                .unwrap_or(0);
            let curves: Vec<Curve> = t
                .quantities
                .iter()
                .enumerate()
                .filter(|(_, q)| q.exponent.is_some())
                .filter_map(|(k, q)| {
                    let base = q.per_young.get(lo).copied().flatten()?.mean;
                    if !(base > 0.0) {
                        return None;
                    }
                    let (pts, bars): (Vec<(f64, f64)>, Vec<(f64, f64)>) = t
                        .youngs_pa
                        .iter()
                        .zip(&q.per_young)
                        .filter_map(|(e, s)| {
                            let s = (*s)?;
                            let (a, b) = s.ci.unwrap_or((s.mean, s.mean));
                            Some(((1e-9 * e, s.mean / base), (a / base, b / base)))
                        })
                        .unzip();
                    Some(
                        Curve::line(&q.name, pts)
                            .with_bars(bars)
                            .with(Kind::Points, k),
                    )
                })
                .collect();
            Chart::new(
                &format!("{:.0} cm bed", 1e2 * t.bed_thickness_m),
                "Young's modulus E (GPa)",
                "over its value at the softest E",
                curves,
            )
        })
        .collect();
    if !charts.is_empty() {
        put(
            "quantities",
            "The paper's quantities against the grains' Young's modulus, each over its own value at the softest E (the paper's 5 GPa): points are the case means over the bed realisations, bars their 95 % interval (Student t).".into(),
            charts,
        )?;
    }
    // The collapses, one series per E.
    let by_young = |f: &dyn Fn(&crate::study::stiffness::EarlyCase) -> Option<(f64, f64)>| {
        x.youngs_pa
            .iter()
            .enumerate()
            .filter_map(|(k, e)| {
                let mut pts: Vec<(f64, f64)> = x
                    .early
                    .iter()
                    .filter(|c| c.young_pa == *e)
                    .filter_map(f)
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                (!pts.is_empty()).then(|| {
                    Curve::line(&format!("E = {:.1} GPa", 1e-9 * e), pts).with(Kind::Points, k)
                })
            })
            .collect::<Vec<_>>()
    };
    let front = by_young(&|c| Some((1e2 * c.m_prime, c.front_collapsed?)));
    let force = by_young(&|c| {
        Some((
            c.speed_ratio.log10(),
            c.force_collapsed.filter(|v| *v > 0.0)?.log10(),
        ))
    });
    let time = by_young(&|c| {
        Some((
            c.speed_ratio.log10(),
            c.time_collapsed.filter(|v| *v > 0.0)?.log10(),
        ))
    });
    if front.iter().chain(&force).any(|c| !c.points.is_empty()) {
        put(
            "early_stage",
            format!(
                "The early stage on the {:.0} cm bed, each (E, v0) a point (case means): left, the front's speed v_f = H / t_arrival times t_c / d against M' = t_c v0 / d (Clark et al. 2015: one constant while M' << 1); middle and right, the early force F_p and its time t_p in Krizou & Clark's variables (a single curve if they depend on v0, D, rho and E alone).",
                1e2 * x.early_bed_m.unwrap_or(0.0)
            ),
            vec![
                Chart::new(
                    "Force front (Clark et al.)",
                    "M' x 100",
                    "v_f t_c / d",
                    front,
                ),
                Chart::new(
                    "Early force (Krizou & Clark)",
                    "log10(v0 / c), c = sqrt(E / rho)",
                    "log10(F_p / (rho D^2 v0^2))",
                    force,
                ),
                Chart::new(
                    "Early force's time",
                    "log10(v0 / c)",
                    "log10(t_p v0 / D)",
                    time,
                ),
            ],
        )?;
    }
    Ok(())
}

/// "What the softened stiffness changes": the statements, the rows, the tables.
pub(super) fn section(html: &mut String, x: &Stiffness) {
    html.push_str("<h3>What the softened stiffness changes</h3><p>The grains', walls' and projectile's Young's modulus E swept from the paper's 5 GPa towards glass's 63 GPa, each E with its own damping calibrated to the same restitution and its own bed (poured at E/100 and brought back to E). Per quantity: the case means over the bed realisations with 95 % intervals, the exponent of ln(mean) against ln E and the change from the stiffest to the softest, both with the t-calibrated stratified bootstrap over the realisations. The early stage: the front's arrival at the plate (where the bottom force has risen by 10 % of its largest rise in the first 3 ms) and the early force (the largest m (dv/dt + g) of the projectile while it travels its first grain diameter).</p>");
    for s in &x.statements {
        let _ = write!(html, "<p><b>{}</b></p>", esc(s));
    }
    super::law_table(html, &x.rows);
    html.push_str("<ul>");
    for c in &x.collapses {
        let _ = write!(
            html,
            "<li>{}: every case mean within {:.0} % of the curve ({}; worst at {})</li>",
            esc(&c.what),
            100.0 * c.worst,
            if c.holds {
                "holds, within 10 %"
            } else {
                "fails the 10 %"
            },
            esc(&c.worst_at)
        );
    }
    html.push_str("</ul>");
    for t in &x.beds {
        let _ = write!(
            html,
            "<table><thead><tr><th>{:.0} cm bed</th>",
            1e2 * t.bed_thickness_m
        );
        for e in &t.youngs_pa {
            let _ = write!(html, "<th>E = {:.1} GPa</th>", 1e-9 * e);
        }
        html.push_str("<th>exponent</th><th>change, stiffest to softest</th></tr></thead><tbody>");
        for q in &t.quantities {
            let unit = if q.unit.is_empty() {
                String::new()
            } else {
                format!(" ({})", q.unit)
            };
            let _ = write!(html, "<tr><td>{}{}</td>", esc(&q.name), esc(&unit));
            for s in &q.per_young {
                let _ = write!(
                    html,
                    "<td>{}</td>",
                    s.map_or("-".into(), |s| esc(&s.scaled(q.scale).text(2)))
                );
            }
            let change = if q.exponent.is_some() {
                q.change.text(100.0, 0) + " %"
            } else {
                q.change.text(1.0, 3)
            };
            let _ = write!(
                html,
                "<td>{}</td><td>{}</td></tr>",
                q.exponent.map_or("-".into(), |b| esc(&b.text(1.0, 3))),
                esc(&change)
            );
        }
        html.push_str("<tr><td>reached the plate</td>");
        for (k, n) in &t.reached_plate {
            let _ = write!(html, "<td>{k} of {n}</td>");
        }
        html.push_str("<td></td><td></td></tr></tbody></table>");
    }
    html.push_str("<table><thead><tr><th>case</th><th>E (GPa)</th><th>v0 (m/s)</th><th>M'</th><th>arrival (ms)</th><th>v_f (m/s)</th><th>v_f t_c / d</th><th>F_p (N)</th><th>t_p (ms)</th></tr></thead><tbody>");
    for c in &x.early {
        let _ = write!(
            html,
            "<tr><td>{} {}</td><td>{:.1}</td><td>{:.2}</td><td>{:.4}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            c.case,
            esc(&c.variant),
            1e-9 * c.young_pa,
            c.impact_speed_m_s,
            c.m_prime,
            c.arrival
                .map_or("-".into(), |s| esc(&s.scaled(1e3).text(3))),
            c.front_speed.map_or("-".into(), |s| esc(&s.text(0))),
            c.front_collapsed.map_or("-".into(), |v| format!("{v:.3}")),
            c.early_force.map_or("-".into(), |s| esc(&s.text(1))),
            c.early_time
                .map_or("-".into(), |s| esc(&s.scaled(1e3).text(3))),
        );
    }
    html.push_str("</tbody></table>");
}
