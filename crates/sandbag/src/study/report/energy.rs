//! Where the energy went, case by case (`output.energy_budget`): a stacked bar of each case's
//! mean shares (per protocol in a friction study), the shares with their intervals, and one
//! run's budget against time.

use crate::output::plot::{Chart, Curve, Kind, stack};
use crate::run::energy::EnergySummary;
use crate::study::analysis::{self, CaseMetrics};
use crate::study::report::comparison::protocols;
use crate::study::result::{StudyKind, StudyResult};
use crate::study::stats::Stat;

/// Where a figure goes: its name, caption, panels, columns and size (`figures::Sink::put`).
pub(super) type Put<'a> =
    &'a mut dyn FnMut(&str, String, Vec<Chart>, usize, (u32, u32)) -> crate::Result<()>;

/// A share of every case (in %): the case means with their 95 % intervals on the logit
/// scale (`Stat::of_fraction`), each realisation faint, in colour `col`.
fn share_curves(
    rows: &[CaseMetrics],
    x: fn(&CaseMetrics) -> f64,
    of: fn(&EnergySummary) -> f64,
    name: &str,
    col: usize,
) -> Vec<Curve> {
    let mut means = Vec::new();
    let mut each = Vec::new();
    for g in analysis::case_groups(rows) {
        let ok: Vec<&CaseMetrics> = g.into_iter().filter(|r| !r.diverged).collect();
        let Some(m) = analysis::mean_of(&ok) else {
            continue;
        };
        let v: Vec<f64> = ok.iter().filter_map(|r| r.energy.map(|e| of(&e))).collect();
        let Some(st) = Stat::of_fraction(&v) else {
            continue;
        };
        let bar = st
            .ci
            .map_or((f64::NAN, f64::NAN), |c| (100.0 * c.0, 100.0 * c.1));
        means.push(((x(&m), 100.0 * st.mean), bar));
        for r in &ok {
            if let Some(e) = r.energy {
                each.push((x(r), 100.0 * of(&e)));
            }
        }
    }
    means.sort_by(|a, b| a.0.0.total_cmp(&b.0.0));
    let mut v = vec![
        Curve::line(name, means.iter().map(|m| m.0).collect())
            .with(Kind::Points, col)
            .with_bars(means.iter().map(|m| m.1).collect()),
    ];
    if each.len() > means.len() {
        v.push(Curve::line("", each).with(Kind::Faint, col));
    }
    v
}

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
/// `label` names a case (`figures::case_label`).
pub(super) fn energy_figures(
    put: Put,
    s: &StudyResult,
    label: fn(&CaseMetrics, StudyKind) -> String,
) -> crate::Result<()> {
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
        let xs: Vec<f64> = cases.iter().map(|c| c.0).collect();
        let layers: Vec<(&str, Vec<f64>)> = SHARES
            .iter()
            .map(|(share, of)| (*share, cases.iter().map(|(_, e)| 100.0 * of(e)).collect()))
            .collect();
        let curves = stack(&xs, &layers, Kind::Stacked);
        let title = if name.is_empty() {
            "Where the energy went".to_string()
        } else {
            format!("Where the energy went ({name})")
        };
        stacks.push(Chart::new(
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
        for (k, (m, of)) in [
            ("damping", (|e: &EnergySummary| e.damping) as fn(&_) -> _),
            ("sliding friction", |e| e.friction),
            ("in the walls' contacts", |e| e.walls_dissipated),
        ]
        .into_iter()
        .enumerate()
        {
            spreads.extend(share_curves(rows, x, of, &tag(m), k + 3 * gi));
        }
    }
    let n = stacks.len();
    put(
        "energy_shares",
        format!(
            "Where the energy brought in (the projectile's kinetic energy where the simulation starts, plus gravity's work since) went by the end of the run, each case's mean over its realisations, against {xl}: dissipated by the dashpots, by sliding friction and by rolling resistance, still kinetic (grains and projectile) and stored in contacts beyond what the bed held at rest. The stack falls short of 100 % by the residual (the integrator's first-order error) less the Mindlin springs' stiffening; study.csv has every share of every run."
        ),
        stacks,
        n.min(2),
        (if n > 1 { 1500 } else { 1000 }, 600),
    )?;
    put(
        "energy_dissipation",
        format!(
            "The share of the energy dissipated by damping and by sliding friction, and the share dissipated in the contacts with the plate and cylinder, against {xl}. Points: case means over the bed realisations, bars their 95 % interval (on the logit scale, so inside 0-100 %), faint: each realisation."
        ),
        vec![Chart::new(
            "Dissipation by mechanism",
            xl,
            "share of the energy brought in (%)",
            spreads,
        )],
        1,
        (1000, 600),
    )?;
    // One run's budget against time: the first realisation of the middle case.
    let groups = analysis::case_group_indices(&s.rows);
    let first = groups
        .get(groups.len() / 2)
        .and_then(|g| g.iter().copied().find(|&k| !s.rows[k].diverged));
    if let Some(k) = first
        && let Some(samples) = s.histories.get(k)
        && let Some(e) = &s.rows[k].energy
        && let Some(c) = crate::output::energy::budget_chart(
            &format!("Energy budget, {}", label(&s.rows[k], kind)),
            samples,
            e,
        )
    {
        let r = &s.rows[k];
        put(
            "energy_budget",
            format!(
                "The energy budget of one run ({}, realisation {}) against time: the stacked energies under the dashed line of the energy brought in so far.",
                label(r, kind),
                r.realisation
            ),
            vec![c],
            1,
            (1000, 600),
        )?;
    }
    Ok(())
}
