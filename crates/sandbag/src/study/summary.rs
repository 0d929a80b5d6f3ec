//! The statistics of each case over its bed realisations: `summary.csv` (one row per case)
//! and the `cases` of `study.json`.

use crate::study::analysis::{CaseMetrics, case_groups};
use crate::study::stats::{Stat, wilson};
use serde::Serialize;

/// A quantity of `study.csv` summarised over realisations: its column stem and how to read it
/// from a run (None: the run does not have it, e.g. P_a of a projectile that stayed in the bed).
pub struct Metric {
    pub name: &'static str,
    pub of: fn(&CaseMetrics, Option<f64>) -> Option<f64>,
    /// The values it can have, which its interval respects.
    pub range: Range,
}

/// What values a quantity can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    Any,
    /// Not negative: a force, a time, a depth, a count (`Stat::of_positive`).
    Positive,
    /// A share of a whole, in [0, 1] (`Stat::of_fraction`).
    Fraction,
}

impl Range {
    pub fn stat(self, v: &[f64]) -> Option<Stat> {
        match self {
            Range::Any => Stat::of(v),
            Range::Positive => Stat::of_positive(v),
            Range::Fraction => Stat::of_fraction(v),
        }
    }
}

/// Every quantity summarised, in the order of summary.csv. `lambda` uses the study's P0 (the
/// second argument; None: not a study with a bare plate or an `analysis.p0`).
pub const METRICS: &[Metric] = &[
    Metric {
        name: "P_b_N",
        of: |r, _| r.p_b.map(|p| p.force_n),
        range: Range::Positive,
    },
    Metric {
        name: "P_a_N",
        of: |r, _| r.p_a.map(|p| p.force_n),
        range: Range::Positive,
    },
    Metric {
        name: "max_peak_N",
        of: |r, _| Some(r.max_peak_n),
        range: Range::Positive,
    },
    Metric {
        name: "lambda",
        of: |r, p0| p0.map(|p0| (p0 - r.max_peak_n) / p0),
        range: Range::Any,
    },
    Metric {
        name: "peak_dt_s",
        of: |r, _| r.peak_dt_s,
        range: Range::Positive,
    },
    Metric {
        name: "peak_dS_m",
        of: |r, _| r.peak_ds_m,
        range: Range::Positive,
    },
    Metric {
        name: "impact_duration_s",
        of: |r, _| Some(r.impact_duration_s),
        range: Range::Positive,
    },
    Metric {
        name: "crater_depth_m",
        of: |r, _| Some(r.crater_depth_m),
        range: Range::Positive,
    },
    Metric {
        name: "crater_diameter_m",
        of: |r, _| {
            r.crater_diameter_m
                .is_finite()
                .then_some(r.crater_diameter_m)
        },
        range: Range::Positive,
    },
    Metric {
        name: "packing_fraction",
        of: |r, _| Some(r.packing_fraction),
        range: Range::Positive,
    },
    Metric {
        name: "packing_fraction_global",
        of: |r, _| Some(r.packing_fraction_global),
        range: Range::Positive,
    },
    Metric {
        name: "coordination",
        of: |r, _| Some(r.coordination),
        range: Range::Positive,
    },
    Metric {
        name: "bed_thickness_m",
        of: |r, _| Some(r.bed_thickness_m),
        range: Range::Positive,
    },
    Metric {
        name: "particles",
        of: |r, _| Some(r.particles as f64),
        range: Range::Positive,
    },
    Metric {
        name: "contact_time_s",
        of: |r, _| Some(r.contact_time_s),
        range: Range::Positive,
    },
    Metric {
        name: "P_b_time_s",
        of: |r, _| r.p_b.map(|p| p.time_s),
        range: Range::Positive,
    },
    Metric {
        name: "P_a_time_s",
        of: |r, _| r.p_a.map(|p| p.time_s),
        range: Range::Positive,
    },
    Metric {
        name: "max_peak_time_s",
        of: |r, _| Some(r.max_peak_time_s),
        range: Range::Positive,
    },
    // Where the energy brought in went by the end of the run (`output.energy_budget`).
    Metric {
        name: "damping_fraction",
        of: |r, _| r.energy.map(|e| e.damping),
        range: Range::Fraction,
    },
    Metric {
        name: "friction_fraction",
        of: |r, _| r.energy.map(|e| e.friction),
        range: Range::Fraction,
    },
    Metric {
        name: "rolling_fraction",
        of: |r, _| r.energy.map(|e| e.rolling),
        range: Range::Fraction,
    },
    Metric {
        name: "kinetic_fraction",
        of: |r, _| r.energy.map(|e| e.kinetic),
        range: Range::Fraction,
    },
    Metric {
        name: "stored_fraction",
        of: |r, _| r.energy.map(|e| e.stored),
        range: Range::Any,
    },
    Metric {
        name: "walls_dissipated_fraction",
        of: |r, _| r.energy.map(|e| e.walls_dissipated),
        range: Range::Fraction,
    },
    Metric {
        name: "projectile_dissipated_fraction",
        of: |r, _| r.energy.map(|e| e.projectile_dissipated),
        range: Range::Fraction,
    },
    Metric {
        name: "energy_residual_fraction",
        of: |r, _| r.energy.map(|e| e.residual),
        range: Range::Any,
    },
];

/// A fraction of realisations, with its 95 % Wilson interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fraction {
    pub k: usize,
    pub n: usize,
    pub value: f64,
    pub ci: (f64, f64),
}

impl Fraction {
    pub fn of(k: usize, n: usize) -> Self {
        Self {
            k,
            n,
            value: if n > 0 { k as f64 / n as f64 } else { f64::NAN },
            ci: wilson(k, n),
        }
    }
}

/// One case over its realisations.
#[derive(Debug, Clone, Serialize)]
pub struct CaseSummary {
    pub case: usize,
    /// The swept values, `run.seed` left out (it is what the realisations vary).
    pub values: Vec<(String, String)>,
    /// Runs of the case found, and of them those that diverged (left out of the statistics).
    pub runs: usize,
    pub diverged: usize,
    /// Per quantity of `METRICS`, by name: None where no realisation has it.
    pub stats: Vec<(&'static str, Option<Stat>)>,
    /// Whether the projectile reached the plate, as a fraction of the realisations.
    pub reached_plate: Fraction,
}

impl CaseSummary {
    pub fn stat(&self, name: &str) -> Option<&Stat> {
        self.stats
            .iter()
            .find(|s| s.0 == name)
            .and_then(|s| s.1.as_ref())
    }

    /// Realisations in the statistics (the runs that did not diverge).
    pub fn n(&self) -> usize {
        self.runs - self.diverged
    }
}

/// The statistics of every case of `rows` (grouped as `analysis::case_groups`), `p0` the P0
/// of the buffer ratio.
pub fn summarise(rows: &[CaseMetrics], p0: Option<f64>) -> Vec<CaseSummary> {
    case_groups(rows)
        .into_iter()
        .map(|g| {
            let ok: Vec<&CaseMetrics> = g.iter().copied().filter(|r| !r.diverged).collect();
            let stats = METRICS
                .iter()
                .map(|m| {
                    let v: Vec<f64> = ok.iter().filter_map(|r| (m.of)(r, p0)).collect();
                    (m.name, m.range.stat(&v))
                })
                .collect();
            CaseSummary {
                case: g[0].case,
                values: g[0]
                    .values
                    .iter()
                    .filter(|v| v.0 != "run.seed")
                    .cloned()
                    .collect(),
                runs: g.len(),
                diverged: g.len() - ok.len(),
                stats,
                reached_plate: Fraction::of(
                    ok.iter().filter(|r| r.reached_plate).count(),
                    ok.len(),
                ),
            }
        })
        .collect()
}

/// `summary.csv`: one row per case, the swept values first, then for every quantity its
/// number of realisations, mean, standard deviation, 95 % interval and range (blank where
/// undefined: no realisation has it, or one realisation has no spread).
pub fn summary_csv(cases: &[CaseSummary]) -> String {
    let mut keys: Vec<String> = Vec::new();
    for c in cases {
        for (k, _) in &c.values {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let mut out = String::from("case");
    for k in &keys {
        out += &format!(",{k}");
    }
    out += ",runs,diverged";
    for m in METRICS {
        for part in ["n", "mean", "sd", "ci_low", "ci_high", "min", "max"] {
            out += &format!(",{}_{part}", m.name);
        }
    }
    out += ",reached_plate_fraction,reached_plate_ci_low,reached_plate_ci_high\n";
    let e = |x: f64| format!("{x:.6e}");
    for c in cases {
        out += &c.case.to_string();
        for k in &keys {
            let v = c
                .values
                .iter()
                .find(|x| &x.0 == k)
                .map_or("", |x| x.1.as_str());
            out += &format!(",{}", crate::study::analysis::csv_value(v));
        }
        out += &format!(",{},{}", c.runs, c.diverged);
        for (_, s) in &c.stats {
            match s {
                None => out += ",0,,,,,,",
                Some(s) => {
                    out += &format!(
                        ",{},{},{},{},{},{},{}",
                        s.n,
                        e(s.mean),
                        s.sd.map_or(String::new(), e),
                        s.ci.map_or(String::new(), |c| e(c.0)),
                        s.ci.map_or(String::new(), |c| e(c.1)),
                        e(s.min),
                        e(s.max)
                    );
                }
            }
        }
        let f = &c.reached_plate;
        if f.n > 0 {
            out += &format!(",{:.4},{:.4},{:.4}\n", f.value, f.ci.0, f.ci.1);
        } else {
            out += ",,,\n";
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::run_folder::Summary;
    use crate::setup::scenario::Scenario;
    use crate::study::analysis::AnalysisKeys;

    fn run(h: &str, seed: u64, peak: f64, reached: bool) -> CaseMetrics {
        let mut r = CaseMetrics::new(
            0,
            vec![("bed.thickness".into(), h.into())],
            &Scenario::paper(),
            &Summary {
                end_reason: crate::run::drop::RunEnd::Rest,
                reached_plate: reached,
                ..Default::default()
            },
            &[],
            &AnalysisKeys::default(),
        );
        r.seed = seed;
        r.max_peak_n = peak;
        r
    }

    #[test]
    fn a_case_is_summarised_over_its_realisations() {
        let rows = vec![
            run("0.01", 1, 3000.0, true),
            run("0.01", 2, 4000.0, true),
            run("0.01", 3, 5000.0, false),
            run("0.02", 1, 2000.0, false),
        ];
        let s = summarise(&rows, Some(10_000.0));
        assert_eq!(s.len(), 2);
        let p = s[0].stat("max_peak_N").unwrap();
        assert_eq!((p.n, p.mean, p.min, p.max), (3, 4000.0, 3000.0, 5000.0));
        assert!((p.sd.unwrap() - 1000.0).abs() < 1e-9);
        let l = s[0].stat("lambda").unwrap();
        assert!((l.mean - 0.6).abs() < 1e-12);
        assert_eq!((s[0].reached_plate.k, s[0].reached_plate.n), (2, 3));
        // No P_a in any run: no statistic.
        assert!(s[0].stat("P_a_N").is_none());
        // One realisation: a mean and no interval; blank columns in the CSV.
        assert!(s[1].stat("max_peak_N").unwrap().ci.is_none());
        let csv = summary_csv(&s);
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(header.len(), row.len());
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        assert_eq!(row[col("max_peak_N_mean")], "4.000000e3");
        assert_eq!(row[col("max_peak_N_n")], "3");
        assert_eq!(row[col("P_a_N_n")], "0");
        let row2: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
        assert_eq!(row2[col("max_peak_N_ci_low")], "");
    }
}
