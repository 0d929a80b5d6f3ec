//! The drop's energy budget (`output.energy_budget`): at every sample, where the energy is
//! (`EnergyRow`, the extra columns of `timeseries.csv`), and at the end, what fraction of the
//! energy brought in each mechanism took (`EnergySummary`, in `summary.json`).
//!
//! The engine sums each contact's losses in its force pass (`dem::World::set_energy_budget`);
//! this module only reads `dem::Budget` against the one at the start of the drop.

use dem::Budget;
use serde::{Deserialize, Serialize};

/// Where the energy is at one sample (J). Potential energy and the ledger's work are counted
/// from the start of the simulated drop (the projectile just above the bed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyRow {
    pub grains_translation_j: f64,
    pub grains_rotation_j: f64,
    /// The projectile's kinetic energy.
    pub projectile_kinetic_j: f64,
    /// Gravitational potential of grains and projectile, less its value at the start.
    pub potential_j: f64,
    /// What the contacts store: normal springs, tangential springs, rolling springs (the
    /// cohesion's negative energy, where a model has one, is in `stored_normal_j`).
    pub stored_normal_j: f64,
    pub stored_tangential_j: f64,
    pub stored_rolling_j: f64,
    /// Work of the normal (and sticking tangential) dashpots, since the start.
    pub damping_j: f64,
    /// Work of sliding friction (Coulomb-capped contacts' force times slip).
    pub friction_j: f64,
    /// Rolling resistance's dissipation: its torques' work less what its springs hold.
    pub rolling_j: f64,
    /// What the Mindlin tangential springs gained as their stiffness followed the overlap, no
    /// work done (the spring model's own non-conservation; may be negative).
    pub stiffening_j: f64,
    /// Of the dissipation (damping, friction, rolling), what the contacts with the plate and
    /// the cylinder took, and what the projectile's contacts with grains took. The rigid,
    /// fixed walls do no work: what reaches them is dissipated in these contacts.
    pub walls_dissipated_j: f64,
    pub projectile_dissipated_j: f64,
    /// Everything above summed, less the total at the start: zero if the budget closed
    /// (the integrator's first-order error, `dem::world::energy`).
    pub residual_j: f64,
}

impl EnergyRow {
    /// The columns `timeseries.csv` gives these fields, in order.
    pub const COLUMNS: [&'static str; 14] = [
        "grains_translation_J",
        "grains_rotation_J",
        "projectile_kinetic_J",
        "potential_J",
        "stored_normal_J",
        "stored_tangential_J",
        "stored_rolling_J",
        "damping_J",
        "friction_J",
        "rolling_J",
        "stiffening_J",
        "walls_dissipated_J",
        "projectile_dissipated_J",
        "residual_J",
    ];

    /// The row of `now`, counted from `start` (the budget when the drop began).
    pub fn new(start: &Budget, now: &Budget) -> Self {
        let (l, l0) = (now.ledger, start.ledger);
        let d = |a: dem::Dissipated, b: dem::Dissipated| {
            a.damping + a.friction + a.rolling - (b.damping + b.friction + b.rolling)
        };
        let (all, all0) = (l.all(), l0.all());
        Self {
            grains_translation_j: now.grains_translation,
            grains_rotation_j: now.grains_rotation,
            projectile_kinetic_j: now.body_kinetic,
            potential_j: now.potential - start.potential,
            stored_normal_j: now.stored_normal + now.stored_cohesion,
            stored_tangential_j: now.stored_tangential,
            stored_rolling_j: now.stored_rolling,
            damping_j: all.damping - all0.damping,
            friction_j: all.friction - all0.friction,
            rolling_j: (all.rolling - now.stored_rolling) - (all0.rolling - start.stored_rolling),
            stiffening_j: all.stiffening - all0.stiffening,
            walls_dissipated_j: d(l.walls, l0.walls),
            projectile_dissipated_j: d(l.body, l0.body),
            residual_j: now.total() - start.total(),
        }
    }

    pub fn values(&self) -> [f64; 14] {
        [
            self.grains_translation_j,
            self.grains_rotation_j,
            self.projectile_kinetic_j,
            self.potential_j,
            self.stored_normal_j,
            self.stored_tangential_j,
            self.stored_rolling_j,
            self.damping_j,
            self.friction_j,
            self.rolling_j,
            self.stiffening_j,
            self.walls_dissipated_j,
            self.projectile_dissipated_j,
            self.residual_j,
        ]
    }

    pub fn from_values(v: &[f64]) -> Self {
        Self {
            grains_translation_j: v[0],
            grains_rotation_j: v[1],
            projectile_kinetic_j: v[2],
            potential_j: v[3],
            stored_normal_j: v[4],
            stored_tangential_j: v[5],
            stored_rolling_j: v[6],
            damping_j: v[7],
            friction_j: v[8],
            rolling_j: v[9],
            stiffening_j: v[10],
            walls_dissipated_j: v[11],
            projectile_dissipated_j: v[12],
            residual_j: v[13],
        }
    }

    pub fn kinetic_j(&self) -> f64 {
        self.grains_translation_j + self.grains_rotation_j + self.projectile_kinetic_j
    }

    pub fn stored_j(&self) -> f64 {
        self.stored_normal_j + self.stored_tangential_j + self.stored_rolling_j
    }
}

/// Where the energy brought in went, by the end of the run: fractions of `energy_in_J`, the
/// kinetic energy at the start of the simulated drop plus the work gravity did since (the
/// projectile's 0.3 m fall is before the start, in its speed). damping + friction + rolling
/// + kinetic + stored = 1 + stiffening (what the spring model added) + residual.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergySummary {
    #[serde(rename = "energy_in_J")]
    pub energy_in_j: f64,
    /// The kinetic energy and the contacts' stored energy at the start (J): the bed's own.
    #[serde(rename = "kinetic_start_J")]
    pub kinetic_start_j: f64,
    #[serde(rename = "stored_start_J")]
    pub stored_start_j: f64,
    pub damping: f64,
    pub friction: f64,
    pub rolling: f64,
    /// Still kinetic (grains and projectile) at the end, and stored in contacts beyond what
    /// the bed's contacts held at the start.
    pub kinetic: f64,
    pub stored: f64,
    pub stiffening: f64,
    /// Of the dissipated, what the plate's and cylinder's contacts took, and the projectile's.
    pub walls_dissipated: f64,
    pub projectile_dissipated: f64,
    pub residual: f64,
    /// The largest |residual| at any sample, as a fraction of `energy_in_J`.
    pub worst_residual: f64,
}

impl EnergySummary {
    /// From the energy at the start (kinetic and stored, J) and a run's rows (None: the run
    /// has no budget).
    pub fn new(kinetic_start: f64, stored_start: f64, rows: &[EnergyRow]) -> Option<Self> {
        let end = rows.last()?;
        let energy_in = kinetic_start - end.potential_j;
        if !(energy_in > 0.0) {
            return None;
        }
        let f = |x: f64| x / energy_in;
        let worst = rows.iter().map(|r| r.residual_j.abs()).fold(0.0, f64::max);
        Some(Self {
            energy_in_j: energy_in,
            kinetic_start_j: kinetic_start,
            stored_start_j: stored_start,
            damping: f(end.damping_j),
            friction: f(end.friction_j),
            rolling: f(end.rolling_j),
            kinetic: f(end.kinetic_j()),
            stored: f(end.stored_j() - stored_start),
            stiffening: f(end.stiffening_j),
            walls_dissipated: f(end.walls_dissipated_j),
            projectile_dissipated: f(end.projectile_dissipated_j),
            residual: f(end.residual_j),
            worst_residual: f(worst),
        })
    }

    /// The mean of each field over `runs` (None: no runs).
    pub fn mean(runs: &[Self]) -> Option<Self> {
        if runs.is_empty() {
            return None;
        }
        let m = |f: fn(&Self) -> f64| runs.iter().map(f).sum::<f64>() / runs.len() as f64;
        Some(Self {
            energy_in_j: m(|e| e.energy_in_j),
            kinetic_start_j: m(|e| e.kinetic_start_j),
            stored_start_j: m(|e| e.stored_start_j),
            damping: m(|e| e.damping),
            friction: m(|e| e.friction),
            rolling: m(|e| e.rolling),
            kinetic: m(|e| e.kinetic),
            stored: m(|e| e.stored),
            stiffening: m(|e| e.stiffening),
            walls_dissipated: m(|e| e.walls_dissipated),
            projectile_dissipated: m(|e| e.projectile_dissipated),
            residual: m(|e| e.residual),
            worst_residual: runs.iter().map(|e| e.worst_residual).fold(0.0, f64::max),
        })
    }

    /// The three dissipated fractions.
    pub fn dissipated(&self) -> f64 {
        self.damping + self.friction + self.rolling
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fractions_of_a_closed_budget_sum_to_one() {
        // A made-up end state: 4 J in (3.5 kinetic at the start, gravity's 0.5 since),
        // 2.53 damped, 1 slid, 0.25 rolled, 0.2 moving, 0.05 stored beyond the 0.01 of the
        // start: 0.03 more than came in, 0.02 from the springs' stiffening, 0.01 of residual.
        let row = EnergyRow::from_values(&[
            0.1, 0.05, 0.05, -0.5, 0.05, 0.01, 0.0, 2.53, 1.0, 0.25, 0.02, 0.4, 0.3, 0.01,
        ]);
        let s = EnergySummary::new(3.5, 0.01, &[row]).unwrap();
        assert_eq!(s.energy_in_j, 4.0);
        let sum = s.dissipated() + s.kinetic + s.stored - s.stiffening - s.residual;
        assert!((sum - 1.0).abs() < 1e-12, "{sum}");
        assert_eq!(s.damping, 2.53 / 4.0);
        assert_eq!(EnergyRow::from_values(&row.values()), row);
        assert!(EnergySummary::new(0.0, 0.0, &[]).is_none());
    }
}
