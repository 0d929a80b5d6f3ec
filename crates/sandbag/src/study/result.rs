//! A collected study: its cases' metrics and histories, what kind of study it is, and
//! whether the paper's numbers apply to it.

use crate::run::drop::Sample;
use crate::study::analysis::{self, CaseMetrics, ThicknessAnalysis};
use crate::study::summary::CaseSummary;
use crate::study::uncertainty::ThicknessUncertainty;
use serde::Serialize;
use std::path::PathBuf;

/// A case's contact snapshot, as the report reads it back.
pub use crate::output::snapshots::SavedSnapshot as CaseSnap;

/// Everything the report needs of one study.
pub struct StudyResult {
    pub name: String,
    /// The study file (TOML) and the scenario of its first case.
    pub study_toml: String,
    pub scenario_toml: String,
    pub rows: Vec<CaseMetrics>,
    /// Each case's time series, in case order.
    pub histories: Vec<Vec<Sample>>,
    pub keys: crate::study::analysis::AnalysisKeys,
    /// Cases still missing (not run yet, or interrupted).
    pub missing: Vec<usize>,
    /// Each case's contact snapshots (empty where none were asked for), in case order.
    pub snaps: Vec<Vec<CaseSnap>>,
    /// Each case's folder, in case order.
    pub case_dirs: Vec<PathBuf>,
    /// Bed realisations per case the study asks for.
    pub realisations: usize,
    /// Each case's resolved scenario, in case order.
    pub scenarios: Vec<crate::setup::scenario::Scenario>,
    /// The grains' angle of repose, where the study measured it (`repose/`).
    pub repose: Option<crate::run::heap::Repose>,
}

/// What kind of study this is, from its swept key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StudyKind {
    Thickness,
    Friction,
    Packing,
    /// Variants of the scenario over the bed thickness (`[[variants]]`).
    Sensitivity,
    /// Drops that vary the projectile and its fall and ask for the heaps
    /// (`analysis.repose_heaps`, as `impact-laws` does): against the published laws of
    /// granular impact.
    ImpactLaws,
    /// Young's modulus swept, alone or with variants (`sandbag study stiffness`): what the
    /// grains' stiffness changes.
    Stiffness,
    Other,
}

impl StudyResult {
    /// The runs averaged over each case's realisations (see `analysis::case_means`): what
    /// the analysis, the comparison and the plots against a swept value use.
    pub fn means(&self) -> Vec<CaseMetrics> {
        analysis::case_means(&self.rows)
    }

    /// The level the study's verdicts are judged at: 95 %, or for `realisations = "auto"`
    /// the 5 % split over its looks (`spec::level`).
    pub fn verdict_level(&self) -> f64 {
        match crate::study::spec::StudySpec::from_toml(&self.study_toml) {
            Ok(spec) if spec.auto_realisations => {
                crate::study::spec::level(spec.realisations, spec.max_realisations)
            }
            _ => crate::study::stats::LEVEL,
        }
    }

    /// Each case's statistics over its realisations.
    pub fn summaries(&self) -> Vec<CaseSummary> {
        crate::study::summary::summarise(&self.rows, self.p0())
    }

    /// P0 of the buffer ratio: `analysis.p0` if set, else the mean largest bottom force of
    /// the study's bare-plate (H = 0) runs, if it has any.
    pub fn p0(&self) -> Option<f64> {
        if self.keys.p0 > 0.0 {
            return Some(self.keys.p0);
        }
        let bare: Vec<f64> = self
            .rows
            .iter()
            .filter(|r| !r.diverged && r.bed_thickness_target_m == 0.0)
            .map(|r| r.max_peak_n)
            .collect();
        (!bare.is_empty()).then(|| bare.iter().sum::<f64>() / bare.len() as f64)
    }

    /// The runs of each case, in case order (diverged ones included).
    pub fn groups(&self) -> Vec<Vec<&CaseMetrics>> {
        analysis::case_groups(&self.rows)
    }

    /// The thickness study's conclusions with their bootstrap intervals.
    pub fn thickness_uncertainty(&self) -> Option<ThicknessUncertainty> {
        (self.kind() == StudyKind::Thickness)
            .then(|| crate::study::uncertainty::thickness_uncertainty(&self.rows, &self.keys))
    }

    pub fn kind(&self) -> StudyKind {
        // A sweep of run.seed beside one key is that key's study, averaged over realisations.
        let keys: Vec<&str> = self
            .rows
            .first()
            .map(|r| {
                r.values
                    .iter()
                    .map(|v| v.0.as_str())
                    .filter(|k| *k != "run.seed")
                    .collect()
            })
            .unwrap_or_default();
        let projectile = |k: &str| {
            matches!(
                k,
                "projectile.release_height"
                    | "projectile.speed"
                    | "projectile.mass"
                    | "projectile.diameter"
            )
        };
        let all: Vec<&str> = self
            .rows
            .iter()
            .flat_map(|r| r.values.iter().map(|v| v.0.as_str()))
            .filter(|k| *k != "run.seed")
            .collect();
        // Only a study that asks for the heaps (the laws' input) is compared with the laws: a
        // sweep of the projectile over a thin bed is not an impact-laws study. Its cases may
        // also change the bed, the grains' size and the container (the grain-size series).
        let setting = |k: &str| {
            projectile(k)
                || k.starts_with("bed.")
                || k.starts_with("particles.")
                || k.starts_with("container.")
        };
        if self.keys.repose_heaps > 0
            && all.iter().any(|k| projectile(k))
            && all.iter().all(|k| setting(k))
        {
            return StudyKind::ImpactLaws;
        }
        // The packing study's pours: the deposition friction, and at its end rolling
        // resistance in the pour.
        let pour =
            |k: &str| k == "bed.deposition_friction" || k == "bed.deposition_rolling_friction";
        if keys.contains(&"bed.deposition_friction") && all.iter().all(|k| pour(k)) {
            return StudyKind::Packing;
        }
        match keys.as_slice() {
            ["bed.thickness"] => StudyKind::Thickness,
            ["material.friction"] | ["variant", "material.friction"] => StudyKind::Friction,
            ["variant", "bed.thickness"] => StudyKind::Sensitivity,
            ["material.young"] | ["variant", "material.young"] => StudyKind::Stiffness,
            _ => StudyKind::Other,
        }
    }

    /// Whether the study's set-up is the paper's §3-4 one (container, grains, material,
    /// projectile and its release), so that the paper's numbers apply.
    pub fn paper_like(&self) -> bool {
        let Ok(s) = crate::setup::scenario::Scenario::from_toml(
            &self.scenario_toml,
            &crate::setup::scenario::Scenario::default(),
        ) else {
            return false;
        };
        let p = crate::setup::scenario::Scenario::paper();
        s.container == p.container
            && s.particles == p.particles
            && (
                s.material.young,
                s.material.poisson,
                s.material.density,
                s.material.restitution,
            ) == (
                p.material.young,
                p.material.poisson,
                p.material.density,
                p.material.restitution,
            )
            && s.projectile.diameter == p.projectile.diameter
            && s.projectile.mass == p.projectile.mass
            && s.projectile.release_height == p.projectile.release_height
            && s.projectile.speed == p.projectile.speed
            && s.run.gravity == p.run.gravity
    }

    /// The drops against the laws of granular impact, for an impact-laws study.
    pub fn impact_laws(&self) -> Option<crate::study::impact_laws::ImpactLaws> {
        (self.kind() == StudyKind::ImpactLaws)
            .then(|| {
                crate::study::impact_laws::analyse(
                    &self.rows,
                    &self.scenarios,
                    &self.histories,
                    self.repose.clone(),
                )
            })
            .flatten()
    }

    /// What the grains' stiffness changes, for a stiffness study.
    pub fn stiffness(&self) -> Option<crate::study::stiffness::Stiffness> {
        (self.kind() == StudyKind::Stiffness)
            .then(|| crate::study::stiffness::analyse(&self.rows, &self.scenarios, &self.histories))
            .flatten()
    }

    pub fn thickness(&self) -> Option<ThicknessAnalysis> {
        (self.kind() == StudyKind::Thickness)
            .then(|| analysis::thickness_analysis(&self.means(), &self.keys))
            .flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::analysis::CaseMetrics;
    use crate::study::spec::StudySpec;

    /// A study as `folder::collect` builds it from the built-in `name`, every run finished
    /// with no samples.
    fn builtin(name: &str) -> StudyResult {
        let (spec, dir) = StudySpec::load(name).expect("a built-in study");
        let cases = spec.expand(&dir).expect("it expands");
        let rows = cases
            .iter()
            .map(|c| {
                let values = c
                    .values
                    .iter()
                    .map(|(k, v)| (k.clone(), v.to_string()))
                    .collect();
                CaseMetrics::new(
                    c.point,
                    values,
                    &c.scenario,
                    &Default::default(),
                    &[],
                    &spec.analysis,
                )
            })
            .collect();
        StudyResult {
            name: spec.name.clone(),
            study_toml: spec.to_toml(),
            scenario_toml: cases[0].scenario.to_toml(),
            rows,
            histories: vec![Vec::new(); cases.len()],
            keys: spec.analysis.clone(),
            missing: Vec::new(),
            snaps: cases.iter().map(|_| Vec::new()).collect(),
            case_dirs: Vec::new(),
            realisations: spec.realisations,
            scenarios: cases.iter().map(|c| c.scenario.clone()).collect(),
            repose: None,
        }
    }

    /// Each built-in study is read as its kind: the impact-laws study's grain-size cases,
    /// which change the grains and the container, did once make it "other", and its
    /// comparison with the laws silently absent.
    #[test]
    fn every_builtin_study_is_read_as_its_kind() {
        for (name, kind) in [
            ("thickness", StudyKind::Thickness),
            ("friction", StudyKind::Friction),
            ("packing", StudyKind::Packing),
            ("sensitivity", StudyKind::Sensitivity),
            ("impact-laws", StudyKind::ImpactLaws),
            ("stiffness", StudyKind::Stiffness),
        ] {
            assert_eq!(builtin(name).kind(), kind, "{name}");
        }
    }
}
