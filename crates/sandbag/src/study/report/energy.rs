//! Where the energy went, case by case (`output.energy_budget`): a stacked bar of each case's
//! mean shares (per protocol in a friction study), the shares with their intervals, and one
//! run's budget against time.

use super::figures::{BARS, Sink, Spread, case_histories, case_label, chart};
use crate::output::plot::{Curve, Kind};
use crate::run::energy::EnergySummary;
use crate::study::analysis::{self, CaseMetrics};
use crate::study::report::comparison::protocols;
use crate::study::result::{StudyKind, StudyResult};

/// The stacked shares, bottom to top.
const SHARES: [(&str, fn(&EnergySummary) -> f64); 5] = [
    ("damping", |e| e.damping),
    ("sliding friction", |e| e.friction),
    ("rolling resistance", |e| e.rolling),
    ("still kinetic", |e| e.kinetic),
    ("stored", |e| e.stored.max(0.0)),
];

/// The x of a case in this kind of study, and its axis label.
fn x_of(kind: StudyKind) -> (fn(&CaseMetrics) -> f64, &'static str) {
    match kind {
        StudyKind::Thickness => (|r| 100.0 * r.bed_thickness_target_m, "bed thickness H (cm)"),
        StudyKind::Friction => (|r| r.friction, "particle friction mu_pp"),
        StudyKind::Packing => (
            |r| r.packing_fraction_global,
            "packing fraction C0 (global)",
        ),
        _ => (|r| r.case as f64, "case"),
    }
}

/// The figures, where any run has a budget.
pub(super) fn energy_figures(sink: &mut Sink, s: &StudyResult) -> crate::Result<()> {
    if !s.rows.iter().any(|r| r.energy.is_some()) {
        return Ok(());
    }
    let kind = s.kind();
    let (x, xl) = x_of(kind);
    let groups = if kind == StudyKind::Friction {
        protocols(s)
    } else {
        vec![(String::new(), s.rows.clone())]
    };
    let mut stacks = Vec::new();
    let mut spreads = Vec::new();
    for (gi, (name, rows)) in groups.iter().enumerate() {
        let mut cases: Vec<(f64, EnergySummary)> = analysis::case_groups(rows)
            .into_iter()
            .filter_map(|g| {
                let ok: Vec<&CaseMetrics> = g.into_iter().filter(|r| !r.diverged).collect();
                let m = analysis::mean_of(&ok)?;
                let e: Option<Vec<EnergySummary>> = ok.iter().map(|r| r.energy).collect();
                Some((x(&m), EnergySummary::mean(&e?)?))
            })
            .collect();
        cases.sort_by(|a, b| a.0.total_cmp(&b.0));
        if cases.is_empty() {
            continue;
        }
        let mut below = vec![0.0; cases.len()];
        let mut curves = Vec::new();
        for (k, (share, of)) in SHARES.iter().enumerate() {
            let mut points = Vec::new();
            let mut bars = Vec::new();
            for (i, (xv, e)) in cases.iter().enumerate() {
                let top = below[i] + 100.0 * of(e);
                points.push((*xv, top));
                bars.push((below[i], top));
                below[i] = top;
            }
            curves.push(
                Curve::line(share, points)
                    .with(Kind::Stacked, k)
                    .with_bars(bars),
            );
        }
        let title = if name.is_empty() {
            "Where the energy went".to_string()
        } else {
            format!("Where the energy went ({name})")
        };
        stacks.push(chart(
            &title,
            xl,
            "share of the energy brought in (%)",
            curves,
        ));
        let tag = |m: &str| {
            if name.is_empty() {
                m.to_string()
            } else {
                format!("{m}, {name}")
            }
        };
        let pct = (1.0, 100.0);
        for (k, (m, of)) in [
            (
                "damping",
                (|r: &CaseMetrics| r.energy.map(|e| e.damping)) as fn(&_) -> _,
            ),
            ("sliding friction", |r| r.energy.map(|e| e.friction)),
            ("in the walls' contacts", |r| {
                r.energy.map(|e| e.walls_dissipated)
            }),
        ]
        .into_iter()
        .enumerate()
        {
            let sp = Spread::of_rows(rows, x, of, pct);
            spreads.extend(sp.curves(&tag(m), k + 3 * gi));
        }
    }
    let n = stacks.len();
    sink.put(
        "energy_shares",
        format!(
            "Where the energy brought in (the projectile's kinetic energy where the simulation starts, plus gravity's work since) went by the end of the run, each case's mean over its realisations, against {xl}: dissipated by the dashpots, by sliding friction and by rolling resistance, still kinetic (grains and projectile) and stored in contacts beyond what the bed held at rest. The stack falls short of 100 % by the residual (the integrator's first-order error) less the Mindlin springs' stiffening; study.csv has every share of every run."
        ),
        stacks,
        n.min(2),
        (if n > 1 { 1500 } else { 1000 }, 600),
    )?;
    sink.put(
        "energy_dissipation",
        format!(
            "The share of the energy dissipated by damping and by sliding friction, and the share dissipated in the contacts with the plate and cylinder, against {xl}. {BARS}"
        ),
        vec![chart(
            "Dissipation by mechanism",
            xl,
            "share of the energy brought in (%)",
            spreads,
        )],
        1,
        (1000, 600),
    )?;
    // One run's budget against time: the first realisation of the middle case.
    let cases = case_histories(s);
    if let Some(&(r, samples)) = cases.get(cases.len() / 2).and_then(|g| g.first())
        && let Some(e) = &r.energy
        && let Some(c) = crate::output::energy::budget_chart(
            &format!("Energy budget, {}", case_label(r, kind)),
            samples,
            e,
        )
    {
        sink.put(
            "energy_budget",
            format!(
                "The energy budget of one run ({}, realisation {}) against time: the stacked energies under the dashed line of the energy brought in so far.",
                case_label(r, kind),
                r.realisation
            ),
            vec![c],
            1,
            (1000, 600),
        )?;
    }
    Ok(())
}
