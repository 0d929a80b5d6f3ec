//! A bed by its packing fraction (`bed.packing_fraction`): the deposition friction that gives
//! the target C0, found by depositing the bed at trial frictions (each trial a bed of the
//! cache) and interpolating between the two that bracket it (the Illinois variant of false
//! position: C0 falls as the deposition friction rises, paper §4.2, but not smoothly, since
//! each deposition is one random packing).
//!
//! What is controlled is the bed as deposited, before any friction change (the paper's §4.1
//! "keeps C0 = 0.57 by depositing every bed with the same friction"), and before it is cut
//! thinner (a thickness study's parent bed).

use crate::setup::bed::{Bed, BedSpec};
use serde::{Deserialize, Serialize};

/// The deposition frictions the search may use: frictionless grains pack densest; past 1 the
/// packing hardly loosens further (measured on the 8 cm bed: core C0 0.593 at 0.5, 0.589 at
/// 1.0).
pub const FRICTION_RANGE: (f64, f64) = (0.0, 1.0);

/// Depositions a search may make, the two ends of the range included.
pub const MAX_TRIALS: usize = 8;

/// Which packing fraction the target is of (`bed.packing_measure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Measure {
    /// The core of the bed: 2 d_max from the wall, d_max from the plate and the surface (free
    /// of the layering at the walls).
    #[default]
    Core,
    /// Solid volume over pi R^2 H, the whole bed (what a paper that gives one number for a
    /// bed most likely means; the paper does not say how it measured C0).
    Global,
}

impl Measure {
    pub fn of(self, bed: &Bed) -> f64 {
        match self {
            Measure::Core => bed.stats.packing_fraction,
            Measure::Global => bed.stats.packing_fraction_global,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Measure::Core => "core",
            Measure::Global => "global",
        }
    }
}

/// A target packing fraction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    pub value: f64,
    pub tolerance: f64,
    pub measure: Measure,
}

/// One deposition of the search: its friction and what it gave.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    pub deposition_friction: f64,
    pub packing_fraction: f64,
}

/// What a search found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Found {
    pub deposition_friction: f64,
    pub packing_fraction: f64,
    /// Every deposition made, in order.
    pub trials: Vec<Trial>,
}

#[derive(Debug, thiserror::Error)]
pub enum PackingError {
    #[error(
        "bed.packing_fraction = {target}: outside what deposition can reach ({measure} C0 from {low:.4} at deposition friction {mu_high} to {high:.4} at {mu_low}, tolerance {tol})"
    )]
    Unreachable {
        target: f64,
        measure: &'static str,
        low: f64,
        high: f64,
        mu_low: f64,
        mu_high: f64,
        tol: f64,
    },
    #[error(
        "bed.packing_fraction = {target}: not reached within bed.packing_tolerance = {tol} in {trials} depositions (closest: {measure} C0 {best:.4} at deposition friction {mu:.4}); a wider tolerance accepts it"
    )]
    NotConverged {
        target: f64,
        tol: f64,
        trials: usize,
        measure: &'static str,
        best: f64,
        mu: f64,
    },
    #[error(transparent)]
    Bed(#[from] crate::Error),
}

/// The bed a trial deposits: `spec` as deposited (the parent if it is cut from one, at its
/// deposition friction), with deposition friction `mu`.
pub fn trial_spec(spec: &BedSpec, mu: f64) -> BedSpec {
    let mut s = spec.clone();
    if s.parent_thickness > s.thickness {
        s.thickness = s.parent_thickness;
    }
    s.parent_thickness = 0.0;
    s.deposition_friction = mu;
    s.friction = mu;
    s
}

/// Find the deposition friction whose deposited bed has `target`'s packing fraction: first
/// the spec's own deposition friction, then the end of the range towards the target (which
/// also tells whether the target can be reached; if not, the other end is deposited too, to
/// give the whole reachable range), then false position between the bracketing trials.
/// `deposit` obtains a deposited bed (from the cache, or prepared and cached).
pub fn find(
    spec: &BedSpec,
    target: &Target,
    deposit: &mut dyn FnMut(&BedSpec) -> Result<Bed, crate::Error>,
    say: &dyn Fn(&str),
) -> Result<Found, PackingError> {
    let (lo_mu, hi_mu) = FRICTION_RANGE;
    let tol = target.tolerance;
    let mut trials: Vec<Trial> = Vec::new();
    let mut at = |mu: f64, trials: &mut Vec<Trial>| -> Result<f64, PackingError> {
        if let Some(t) = trials.iter().find(|t| t.deposition_friction == mu) {
            return Ok(t.packing_fraction);
        }
        let bed = deposit(&trial_spec(spec, mu))?;
        let c = target.measure.of(&bed);
        say(&format!(
            "packing: deposition friction {mu:.4} gives {} C0 {c:.4} (target {} +- {tol})",
            target.measure.name(),
            target.value
        ));
        trials.push(Trial {
            deposition_friction: mu,
            packing_fraction: c,
        });
        Ok(c)
    };
    let done = |mu: f64, c: f64, trials: Vec<Trial>| Found {
        deposition_friction: mu,
        packing_fraction: c,
        trials,
    };
    let mu0 = spec.deposition_friction.clamp(lo_mu, hi_mu);
    let c0 = at(mu0, &mut trials)?;
    if (c0 - target.value).abs() <= tol {
        return Ok(done(mu0, c0, trials));
    }
    // C0 falls with friction: a denser bed than the target needs more friction.
    let toward = if c0 > target.value { hi_mu } else { lo_mu };
    let c_end = at(toward, &mut trials)?;
    if (c_end - target.value).abs() <= tol {
        return Ok(done(toward, c_end, trials));
    }
    let beyond = if c0 > target.value {
        c_end > target.value
    } else {
        c_end < target.value
    };
    if beyond {
        let other = if toward == hi_mu { lo_mu } else { hi_mu };
        at(other, &mut trials)?;
        // The range seen: C0 falls with the friction, but not strictly (each deposition is one
        // random packing; the core of a small bed holds few grains).
        let lo = trials
            .iter()
            .min_by(|a, b| a.packing_fraction.total_cmp(&b.packing_fraction))
            .expect("trials");
        let hi = trials
            .iter()
            .max_by(|a, b| a.packing_fraction.total_cmp(&b.packing_fraction))
            .expect("trials");
        return Err(PackingError::Unreachable {
            target: target.value,
            measure: target.measure.name(),
            low: lo.packing_fraction,
            high: hi.packing_fraction,
            mu_low: hi.deposition_friction,
            mu_high: lo.deposition_friction,
            tol,
        });
    }
    // Bracketed: (a, fa) with C0 above the target, (b, fb) below.
    let f = |c: f64| c - target.value;
    let ((mut a, mut fa), (mut b, mut fb)) = if f(c0) > 0.0 {
        ((mu0, f(c0)), (toward, f(c_end)))
    } else {
        ((toward, f(c_end)), (mu0, f(c0)))
    };
    let mut side = 0i8;
    while trials.len() < MAX_TRIALS {
        let mu = ((a * fb - b * fa) / (fb - fa)).clamp(a.min(b), a.max(b));
        // Six decimals: a friction the user can write back, and no two trials a rounding apart.
        let mu = (mu * 1e6).round() / 1e6;
        if trials.iter().any(|t| t.deposition_friction == mu) {
            break;
        }
        let c = at(mu, &mut trials)?;
        let fc = f(c);
        if fc.abs() <= tol {
            return Ok(done(mu, c, trials));
        }
        if fc > 0.0 {
            a = mu;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = mu;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
    }
    let best = trials
        .iter()
        .min_by(|x, y| {
            (x.packing_fraction - target.value)
                .abs()
                .total_cmp(&(y.packing_fraction - target.value).abs())
        })
        .copied()
        .expect("at least one trial");
    Err(PackingError::NotConverged {
        target: target.value,
        tol,
        trials: trials.len(),
        measure: target.measure.name(),
        best: best.packing_fraction,
        mu: best.deposition_friction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::bed::BedStats;

    /// A deposition whose core C0 is 0.63 - 0.04 mu (the shape measured on the 8 cm bed,
    /// steeper), and which counts the depositions.
    fn fake(
        mu_log: &std::cell::RefCell<Vec<f64>>,
    ) -> impl FnMut(&BedSpec) -> Result<Bed, crate::Error> + '_ {
        move |s: &BedSpec| {
            mu_log.borrow_mut().push(s.deposition_friction);
            assert_eq!(
                s.friction, s.deposition_friction,
                "a trial is the deposited bed"
            );
            let c = 0.63 - 0.04 * s.deposition_friction;
            Ok(Bed {
                pos: vec![],
                radius: vec![],
                stats: BedStats {
                    packing_fraction: c,
                    packing_fraction_global: c - 0.02,
                    ..Default::default()
                },
                histories: Default::default(),
            })
        }
    }

    fn target(value: f64) -> Target {
        Target {
            value,
            tolerance: 0.001,
            measure: Measure::Core,
        }
    }

    #[test]
    fn a_reachable_target_is_found_within_its_tolerance() {
        let log = std::cell::RefCell::new(Vec::new());
        let mut spec = BedSpec::paper(0.02);
        spec.friction = 0.2;
        let f = find(&spec, &target(0.6), &mut fake(&log), &|_| {}).unwrap();
        assert!((f.packing_fraction - 0.6).abs() <= 0.001, "{f:?}");
        assert!((f.deposition_friction - 0.75).abs() < 0.03, "{f:?}");
        // Linear: the spec's friction, the end of the range, then the answer.
        assert_eq!(log.borrow().len(), 3);
        // Already there: one deposition.
        let log = std::cell::RefCell::new(Vec::new());
        let f = find(&spec, &target(0.61), &mut fake(&log), &|_| {}).unwrap();
        assert_eq!((f.deposition_friction, log.borrow().len()), (0.5, 1));
    }

    #[test]
    fn an_unreachable_target_gives_the_reachable_range() {
        let log = std::cell::RefCell::new(Vec::new());
        let e = find(
            &BedSpec::paper(0.02),
            &target(0.57),
            &mut fake(&log),
            &|_| {},
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("0.5900") && e.contains("0.6300"), "{e}");
        assert!(e.contains("bed.packing_fraction = 0.57"), "{e}");
    }

    #[test]
    fn a_thickness_studys_target_is_that_of_its_parent() {
        let mut spec = BedSpec::paper(0.02);
        spec.parent_thickness = 0.08;
        spec.friction = 0.1;
        let t = trial_spec(&spec, 0.3);
        assert_eq!(
            (
                t.thickness,
                t.parent_thickness,
                t.friction,
                t.deposition_friction
            ),
            (0.08, 0.0, 0.3, 0.3)
        );
    }
}
