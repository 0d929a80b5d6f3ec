//! The energy budget drawn: a run's against time (`energy_budget.png/.svg` in the run folder,
//! and in a study's report for one run of a case).

use crate::output::plot::{Chart, Curve, Kind, stack};
use crate::run::drop::Sample;
use crate::run::energy::{EnergyRow, EnergySummary};

/// The layers of the budget, bottom to top: what each is, from a row (J).
const LAYERS: [(&str, fn(&EnergyRow, &EnergySummary) -> f64); 5] = [
    ("normal and tangential damping", |r, _| r.damping_j),
    ("sliding friction", |r, _| r.friction_j),
    ("rolling resistance", |r, _| r.rolling_j),
    ("kinetic (grains and projectile)", |r, _| r.kinetic_j()),
    ("stored in contacts (beyond the bed's own)", |r, e| {
        r.stored_j() - e.stored_start_j
    }),
];

/// The budget against time since release (ms): stacked bands, and a dashed line of the energy
/// brought in so far (the kinetic energy at the start and gravity's work since), which the
/// stack meets where the budget closes.
pub fn budget_chart(title: &str, samples: &[Sample], e: &EnergySummary) -> Option<Chart> {
    let rows: Vec<(f64, EnergyRow)> = samples
        .iter()
        .filter_map(|s| s.energy.map(|r| (1e3 * s.time_s, r)))
        .collect();
    if rows.is_empty() {
        return None;
    }
    let times: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let layers: Vec<(&str, Vec<f64>)> = LAYERS
        .iter()
        .map(|(name, of)| (*name, rows.iter().map(|(_, r)| of(r, e)).collect()))
        .collect();
    // A layer below zero (stored energy released) is drawn as none.
    let mut curves = stack(&times, &layers, Kind::Band);
    curves.push(
        Curve::line(
            "energy brought in so far",
            rows.iter()
                .map(|(t, r)| (*t, e.kinetic_start_j - r.potential_j))
                .collect(),
        )
        .with(Kind::Dashed, 9),
    );
    Some(Chart::new(
        title,
        "time since release (ms)",
        "energy (J)",
        curves,
    ))
}
