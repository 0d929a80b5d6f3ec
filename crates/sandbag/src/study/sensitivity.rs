//! "What would reproduce the paper": a study of variants (`[[variants]]`) over the bed
//! thickness, each variant's reading of §3 against the paper's numbers, ranked by how much
//! of the baseline's gap it closes (`sandbag study sensitivity`).
//!
//! Six targets, each from the paper: P0 (13.46 kN), the largest bottom force at H = 0.8 cm
//! (6.73 kN), the plateau of the largest force beyond H_c ((1 - 0.84) P0 = 2.15 kN), H_c
//! (2.0 cm), P_b at 8 cm (the projectile stops inside that bed, so its largest force is the
//! stress wave's: the plateau again) and the projectile stopping inside the 8 cm bed (every
//! realisation). A variant's gap is the mean over the targets of |ours - paper| / paper,
//! each capped at 1 (a target it cannot give counts 1; for the stop, the fraction of runs
//! that reached the plate).

use crate::paper;
use crate::study::analysis::{CaseMetrics, case_groups, mean_of, thickness_analysis};
use crate::study::result::StudyResult;
use crate::study::stats::{Boot, Reference, Stat, Verdict, bootstrap, judge_boot_as, judge_single};
use crate::study::summary::Fraction;
use serde::Serialize;

/// Seed of the bootstrap (fixed: the same intervals each time the study is collected).
const SEED: u64 = 2016;
/// Relative tolerance of "agrees" for every target but the stop (as the comparison with the
/// paper uses for peaks: the paper's figures are read off plots to about 10 %).
const TOLERANCE: f64 = 0.10;
/// The thinnest bed of the paper's table, and its thickest.
const THIN_M: f64 = 0.008;
const THICK_M: f64 = paper::STOPS_INSIDE_AT_M;

/// The paper's plateau of the largest bottom force beyond H_c (N).
pub fn paper_plateau_n() -> f64 {
    (1.0 - paper::LAMBDA_BEYOND_H_C) * paper::P0_N
}

/// One target of one variant.
#[derive(Debug, Clone, Serialize)]
pub struct Target {
    pub what: &'static str,
    pub paper: f64,
    /// Ours: the estimate and the 95 % interval its verdict reads (None: not given by the
    /// runs): the prediction interval of one realisation, since the paper's values are single
    /// runs (`stats::Reference::SingleRun`); the Wilson interval for the stop.
    pub ours: Option<f64>,
    pub ci: Option<(f64, f64)>,
    /// |ours - paper| / paper, capped at 1 (1 where ours is None).
    pub gap: f64,
    pub verdict: Verdict,
    /// The target in the units of the table (kN, cm, fraction) as text.
    pub text: String,
}

/// One variant over its thicknesses and realisations.
#[derive(Debug, Clone, Serialize)]
pub struct VariantRow {
    pub name: String,
    /// Its keys, as the study file gives them.
    pub keys: String,
    pub runs: usize,
    pub targets: Vec<Target>,
    /// The mean of the targets' gaps.
    pub gap: f64,
    /// Fraction of the baseline's gap this variant closes: 1 - gap / baseline's gap
    /// (negative: it widens it).
    pub closes: f64,
}

impl VariantRow {
    /// Every target given and none differs from the paper.
    pub fn consistent(&self) -> bool {
        self.targets.iter().all(|t| {
            matches!(
                t.verdict,
                Verdict::Agrees | Verdict::Consistent | Verdict::CannotTell
            )
        })
    }

    /// Every target agrees, or (a single published run) is consistent.
    pub fn reproduces(&self) -> bool {
        self.targets
            .iter()
            .all(|t| matches!(t.verdict, Verdict::Agrees | Verdict::Consistent))
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    /// The first variant, against which the others are measured.
    pub baseline: String,
    /// Ranked: the smallest gap first.
    pub rows: Vec<VariantRow>,
    pub conclusion: String,
}

fn variant_of(r: &CaseMetrics) -> Option<String> {
    r.values
        .iter()
        .find(|(k, _)| k == "variant")
        .map(|(_, v)| v.trim_matches('"').to_string())
}

fn stat_target(what: &'static str, paper: f64, st: Option<Stat>, scale: f64, unit: &str) -> Target {
    let (ours, ci) = st.map_or((None, None), |s| (Some(s.mean), s.pi));
    let (verdict, _) = match ours {
        Some(m) => judge_single(m, ci, paper, TOLERANCE),
        None => (Verdict::NotSupported, String::new()),
    };
    let text = match st {
        Some(s) => format!(
            "{} {unit}",
            s.scaled(scale).text_for(Reference::SingleRun, 2)
        ),
        None => "none".into(),
    };
    Target {
        what,
        paper,
        ours,
        ci,
        gap: gap(ours, paper),
        verdict,
        text,
    }
}

fn boot_target(what: &'static str, paper: f64, b: Boot, scale: f64, unit: &str) -> Target {
    let verdict = judge_boot_as(
        &b,
        Reference::SingleRun,
        paper,
        TOLERANCE,
        "none in the range",
    )
    .0;
    Target {
        what,
        paper,
        ours: b.estimate,
        ci: b.pi,
        gap: gap(b.estimate, paper),
        verdict,
        text: format!("{} {unit}", b.text_for(Reference::SingleRun, scale, 2)),
    }
}

/// A share in whole percent, -0 printed as 0.
pub fn percent(x: f64) -> f64 {
    (100.0 * x).round() + 0.0
}

fn gap(ours: Option<f64>, paper: f64) -> f64 {
    ours.map_or(1.0, |o| ((o - paper) / paper).abs().min(1.0))
}

/// The runs of one thickness of a variant that did not diverge.
fn at(rows: &[&CaseMetrics], h: f64) -> Vec<f64> {
    rows.iter()
        .filter(|r| !r.diverged && (r.bed_thickness_target_m - h).abs() < 1e-9)
        .map(|r| r.max_peak_n)
        .collect()
}

fn variant_row(name: String, keys: String, rows: &[&CaseMetrics], s: &StudyResult) -> VariantRow {
    let owned: Vec<CaseMetrics> = rows.iter().map(|r| (*r).clone()).collect();
    let groups: Vec<Vec<&CaseMetrics>> = case_groups(&owned)
        .into_iter()
        .map(|g| g.into_iter().filter(|r| !r.diverged).collect::<Vec<_>>())
        .filter(|g| !g.is_empty())
        .collect();
    let b = bootstrap(&groups, 2, SEED, |g| {
        let m: Vec<CaseMetrics> = g.iter().filter_map(|x| mean_of(x)).collect();
        let t = thickness_analysis(&m, &s.keys);
        vec![t.as_ref().map(|t| t.plateau_n), t.and_then(|t| t.h_c_m)]
    });
    let thick: Vec<&CaseMetrics> = rows
        .iter()
        .copied()
        .filter(|r| !r.diverged && (r.bed_thickness_target_m - THICK_M).abs() < 1e-9)
        .collect();
    let p_b: Vec<f64> = thick
        .iter()
        .filter_map(|r| r.p_b.map(|p| p.force_n))
        .collect();
    let stopped = thick.iter().filter(|r| !r.reached_plate).count();
    let stop = Fraction::of(stopped, thick.len());
    let stop_target = Target {
        what: "stops inside the 8 cm bed",
        paper: 1.0,
        ours: (stop.n > 0).then_some(stop.value),
        ci: (stop.n > 0).then_some(stop.ci),
        gap: if stop.n > 0 { 1.0 - stop.value } else { 1.0 },
        // With the Wilson interval: the paper's "every time" must lie inside it.
        verdict: if stop.n == 0 {
            Verdict::NotSupported
        } else if stop.ci.1 < 1.0 {
            Verdict::Differs
        } else if stop.k == stop.n {
            Verdict::Agrees
        } else {
            Verdict::CannotTell
        },
        text: if stop.n > 0 {
            format!(
                "{} of {} [{:.2}, {:.2}]",
                stop.k, stop.n, stop.ci.0, stop.ci.1
            )
        } else {
            "none".into()
        },
    };
    let targets = vec![
        stat_target(
            "P0 (kN)",
            paper::P0_N,
            Stat::of_positive(&at(rows, 0.0)),
            1e-3,
            "kN",
        ),
        stat_target(
            "largest force at 0.8 cm (kN)",
            paper::PEAK_0_8_CM_N,
            Stat::of_positive(&at(rows, THIN_M)),
            1e-3,
            "kN",
        ),
        boot_target(
            "plateau beyond H_c (kN)",
            paper_plateau_n(),
            b[0],
            1e-3,
            "kN",
        ),
        boot_target("H_c (cm)", paper::H_C_M, b[1], 100.0, "cm"),
        stat_target(
            "P_b at 8 cm (kN)",
            paper_plateau_n(),
            Stat::of_positive(&p_b),
            1e-3,
            "kN",
        ),
        stop_target,
    ];
    let gap = targets.iter().map(|t| t.gap).sum::<f64>() / targets.len() as f64;
    VariantRow {
        name,
        keys,
        runs: rows.len(),
        targets,
        gap,
        closes: 0.0,
    }
}

/// The variants' keys as the study file gives them ("material.plate_friction = 0.5").
fn variant_keys(s: &StudyResult) -> Vec<(String, String)> {
    let Ok(spec) = crate::study::spec::StudySpec::from_toml(&s.study_toml) else {
        return Vec::new();
    };
    spec.variants
        .iter()
        .map(|t| {
            let name = t
                .get("name")
                .and_then(|v| v.as_str())
                .unwrap_or_default()
                .to_string();
            let keys = t
                .iter()
                .filter(|(k, _)| k.as_str() != "name")
                .map(|(k, v)| format!("{k} = {v}"))
                .collect::<Vec<_>>()
                .join(", ");
            (
                name,
                if keys.is_empty() {
                    "as stated".into()
                } else {
                    keys
                },
            )
        })
        .collect()
}

/// The variants against the paper, for a study of variants (`StudyKind::Sensitivity`); None
/// for another study.
pub fn of(s: &StudyResult) -> Option<Sensitivity> {
    (s.kind() == crate::study::result::StudyKind::Sensitivity)
        .then(|| sensitivity(s))
        .flatten()
}

/// The analysis of a study of variants; None for a study without them.
pub fn sensitivity(s: &StudyResult) -> Option<Sensitivity> {
    let keys = variant_keys(s);
    if keys.is_empty() {
        return None;
    }
    let mut rows = Vec::new();
    for (name, k) in &keys {
        let mine: Vec<&CaseMetrics> = s
            .rows
            .iter()
            .filter(|r| variant_of(r).as_deref() == Some(name))
            .collect();
        if mine.is_empty() {
            continue;
        }
        rows.push(variant_row(name.clone(), k.clone(), &mine, s));
    }
    let base = rows.first()?.clone();
    for r in &mut rows {
        r.closes = if base.gap > 0.0 {
            1.0 - r.gap / base.gap
        } else {
            0.0
        };
    }
    rows.sort_by(|a, b| a.gap.total_cmp(&b.gap).then(a.name.cmp(&b.name)));
    let conclusion = conclude(&base, &rows, s);
    Some(Sensitivity {
        baseline: base.name,
        rows,
        conclusion,
    })
}

fn conclude(base: &VariantRow, rows: &[VariantRow], s: &StudyResult) -> String {
    let mut t = String::new();
    if !s.paper_like() {
        t += "This study's set-up (container, grains, material, projectile or release of its baseline) is not the paper's §3-4 one, so its gaps to the paper's numbers measure that difference too. ";
    }
    if !s.missing.is_empty() {
        t += &format!(
            "{} runs are missing, so this is a partial answer. ",
            s.missing.len()
        );
    }
    let best = &rows[0];
    let repro: Vec<&str> = rows
        .iter()
        .filter(|r| r.reproduces())
        .map(|r| r.name.as_str())
        .collect();
    let consistent: Vec<&str> = rows
        .iter()
        .filter(|r| r.consistent())
        .map(|r| r.name.as_str())
        .collect();
    if !repro.is_empty() {
        t += &format!(
            "Reproduces the paper (every target where one run of ours would fall, within 10 %: the paper's values are single runs): {}. ",
            repro.join(", ")
        );
    } else if !consistent.is_empty() {
        t += &format!(
            "No variant reproduces the paper outright; consistent with it (every target given, none differs, but some cannot tell yet, so more realisations are needed): {}. ",
            consistent.join(", ")
        );
    } else {
        t += "No variant reproduces the paper: every one differs from it in at least one target. ";
    }
    t += &format!(
        "The closest is {:?} ({}): it closes {:.0} % of the gap of {:?} (gap {:.2} against {:.2}); ",
        best.name,
        best.keys,
        percent(best.closes),
        base.name,
        best.gap,
        base.gap
    );
    let differs: Vec<&str> = best
        .targets
        .iter()
        .filter(|x| x.verdict == Verdict::Differs)
        .map(|x| x.what)
        .collect();
    if differs.is_empty() {
        t += "none of its targets differs from the paper.";
    } else {
        t += &format!("it still differs in {}.", differs.join(", "));
    }
    t
}

/// The table as text, for `sandbag study collect`.
pub fn text(x: &Sensitivity) -> String {
    let mut o = String::from("What would reproduce the paper (ranked by gap, smallest first):\n");
    for r in &x.rows {
        o += &format!(
            "  {:<22} gap {:.2}, closes {:>4.0} % of {:?}'s gap ({}; {} runs)\n",
            r.name,
            r.gap,
            percent(r.closes),
            x.baseline,
            r.keys,
            r.runs
        );
        for t in &r.targets {
            o += &format!(
                "      {:<30} {:<40} [{}]\n",
                t.what,
                t.text,
                t.verdict.word()
            );
        }
    }
    o += &format!("  {}\n", x.conclusion);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gap_is_relative_and_capped() {
        assert_eq!(gap(Some(2.0), 1.0), 1.0);
        assert!((gap(Some(1.1), 1.0) - 0.1).abs() < 1e-12);
        assert_eq!(gap(None, 1.0), 1.0);
        assert!((paper_plateau_n() - 2153.6).abs() < 0.1);
    }
}
