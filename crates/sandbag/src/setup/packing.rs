//! A bed by its packing fraction (`bed.packing_fraction`): the pour that gives the target C0,
//! found by depositing the bed at trial pours (each trial a bed of the cache) and interpolating
//! between the two that bracket it (the Illinois variant of false position: C0 falls as the
//! pour's resistance rises, paper §4.2, but not smoothly, since each deposition is one random
//! packing).
//!
//! The pours lie on one axis, `u` (`Pour::at`): the deposition friction from 0 to 1, then, at
//! friction 1, rolling resistance in the pour from 0 to `ROLLING_MAX` (removed before the run,
//! `bed.deposition_rolling_friction`). Friction alone gives a global C0 no lower than about 0.568
//! on the 8 cm bed, above the paper's 0.54-0.56; the rolling segment is tried only for a target
//! below what friction reaches, so that a target friction reaches is searched as before.
//!
//! What is controlled is the bed as deposited, before any friction change (the paper's §4.1
//! "keeps C0 = 0.57 by depositing every bed with the same friction"), and before it is cut
//! thinner (a thickness study's parent bed); a pour with rolling resistance is measured with
//! the resistance removed and the bed settled again, at the deposition friction.

use crate::setup::bed::{Bed, BedSpec};
use serde::{Deserialize, Serialize};

/// The deposition frictions the search may use: frictionless grains pack densest; past 1 the
/// packing hardly loosens further (measured on the 8 cm bed: core C0 0.593 at 0.5, 0.589 at
/// 1.0).
pub const FRICTION_RANGE: (f64, f64) = (0.0, 1.0);

/// The largest rolling resistance a pour of the search uses (at deposition friction 1): on the
/// 8 cm bed, once removed, 0.1 gives a global C0 of 0.559 and 0.3 0.555, and more hardly
/// loosens the bed further (0.554 at 0.6; results/packing-rolling-2026-12-22.md).
pub const ROLLING_MAX: f64 = 0.3;

/// The end of the pour axis: friction 1 and rolling resistance `ROLLING_MAX`.
pub const U_MAX: f64 = 2.0;

/// Depositions a search may make, the two ends of the range included.
pub const MAX_TRIALS: usize = 8;

/// How a trial bed is poured: its deposition friction and the rolling resistance of the pour
/// (0: none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pour {
    pub friction: f64,
    pub rolling: f64,
}

impl Pour {
    /// The pour at `u` on the search's axis (see the module comment), each value rounded to six
    /// decimals: a pour the user can write back, and no two trials a rounding apart.
    pub fn at(u: f64) -> Pour {
        let round = |x: f64| (x * 1e6).round() / 1e6;
        let u = u.clamp(0.0, U_MAX);
        if u <= 1.0 {
            Pour {
                friction: round(u),
                rolling: 0.0,
            }
        } else {
            Pour {
                friction: FRICTION_RANGE.1,
                rolling: round((u - 1.0) * ROLLING_MAX),
            }
        }
    }

    /// A spec's own pour.
    pub fn of(spec: &BedSpec) -> Pour {
        Pour {
            friction: spec.deposition_friction,
            rolling: spec.deposition_rolling,
        }
    }

    /// Where a spec's own pour lies on the axis.
    pub fn u_of(spec: &BedSpec) -> f64 {
        if spec.deposition_rolling > 0.0 {
            1.0 + (spec.deposition_rolling / ROLLING_MAX).min(1.0)
        } else {
            spec.deposition_friction
                .clamp(FRICTION_RANGE.0, FRICTION_RANGE.1)
        }
    }

    fn describe(self) -> String {
        if self.rolling > 0.0 {
            format!(
                "deposition friction {:.4} with rolling resistance {:.4} in the pour",
                self.friction, self.rolling
            )
        } else {
            format!("deposition friction {:.4}", self.friction)
        }
    }
}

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
    /// The pour's rolling resistance (0: none; absent in a search stored before there was one).
    #[serde(default, skip_serializing_if = "crate::setup::bed::is_default")]
    pub deposition_rolling: f64,
    pub packing_fraction: f64,
}

impl Trial {
    fn pour(&self) -> Pour {
        Pour {
            friction: self.deposition_friction,
            rolling: self.deposition_rolling,
        }
    }
}

/// What a search found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Found {
    pub deposition_friction: f64,
    /// The pour's rolling resistance, removed before the run (0: none).
    #[serde(default, skip_serializing_if = "crate::setup::bed::is_default")]
    pub deposition_rolling: f64,
    pub packing_fraction: f64,
    /// Every deposition made, in order.
    pub trials: Vec<Trial>,
}

/// Why no pour was found; `E` is the deposit's own error (`Bed`), passed on as it is, so that
/// this stage names no error of the crate's.
#[derive(Debug, thiserror::Error)]
pub enum PackingError<E> {
    #[error(
        "bed.packing_fraction = {target}: outside what deposition can reach ({measure} C0 from {low:.4} at {pour_low} to {high:.4} at {pour_high}, tolerance {tol})"
    )]
    Unreachable {
        target: f64,
        measure: &'static str,
        low: f64,
        high: f64,
        pour_low: String,
        pour_high: String,
        tol: f64,
    },
    #[error(
        "bed.packing_fraction = {target}: not reached within bed.packing_tolerance = {tol} in {trials} depositions (closest: {measure} C0 {best:.4} at {pour}); a wider tolerance accepts it"
    )]
    NotConverged {
        target: f64,
        tol: f64,
        trials: usize,
        measure: &'static str,
        best: f64,
        pour: String,
    },
    #[error(transparent)]
    Bed(E),
}

/// The bed a trial deposits: `spec` as deposited (the parent if it is cut from one, at its
/// deposition friction), poured as `pour` (a pour's rolling resistance removed and the bed
/// settled again at the deposition friction).
pub fn trial_spec(spec: &BedSpec, pour: Pour) -> BedSpec {
    let mut s = spec.clone();
    if s.parent_thickness > s.thickness {
        s.thickness = s.parent_thickness;
    }
    s.parent_thickness = 0.0;
    s.deposition_friction = pour.friction;
    s.friction = pour.friction;
    s.deposition_rolling = pour.rolling;
    s
}

/// Find the pour whose deposited bed has `target`'s packing fraction: first the spec's own
/// pour, then the end of the friction range towards the target, and, for a target looser than
/// friction 1 gives, the end of the rolling segment (which also tells whether the target can be
/// reached; if not, the other end of the friction range is deposited too, to give the whole
/// reachable range), then false position between the bracketing trials. `deposit` obtains a
/// deposited bed (from the cache, or prepared and cached).
pub fn find<E: std::error::Error + 'static>(
    spec: &BedSpec,
    target: &Target,
    deposit: &mut dyn FnMut(&BedSpec) -> Result<Bed, E>,
    say: &dyn Fn(&str),
) -> Result<Found, PackingError<E>> {
    let tol = target.tolerance;
    // The trials by their place on the axis.
    let mut trials: Vec<(f64, Trial)> = Vec::new();
    let mut at = |u: f64, trials: &mut Vec<(f64, Trial)>| -> Result<f64, PackingError<E>> {
        let pour = Pour::at(u);
        if let Some((_, t)) = trials.iter().find(|(_, t)| t.pour() == pour) {
            return Ok(t.packing_fraction);
        }
        let bed = deposit(&trial_spec(spec, pour)).map_err(PackingError::Bed)?;
        let c = target.measure.of(&bed);
        say(&format!(
            "packing: {} gives {} C0 {c:.4} (target {} +- {tol})",
            pour.describe(),
            target.measure.name(),
            target.value
        ));
        trials.push((
            u,
            Trial {
                deposition_friction: pour.friction,
                deposition_rolling: pour.rolling,
                packing_fraction: c,
            },
        ));
        Ok(c)
    };
    let done = |u: f64, c: f64, trials: Vec<(f64, Trial)>| {
        let pour = Pour::at(u);
        Found {
            deposition_friction: pour.friction,
            deposition_rolling: pour.rolling,
            packing_fraction: c,
            trials: trials.into_iter().map(|(_, t)| t).collect(),
        }
    };
    let f = |c: f64| c - target.value;
    let u0 = Pour::u_of(spec);
    let c0 = at(u0, &mut trials)?;
    if f(c0).abs() <= tol {
        return Ok(done(u0, c0, trials));
    }
    // C0 falls along the axis: a denser bed than the target needs a rougher pour.
    let toward = if f(c0) > 0.0 {
        FRICTION_RANGE.1
    } else {
        FRICTION_RANGE.0
    };
    let mut end = toward;
    let mut c_end = at(end, &mut trials)?;
    if f(c_end).abs() <= tol {
        return Ok(done(end, c_end, trials));
    }
    if f(c0) > 0.0 && f(c_end) > 0.0 && u0 <= 1.0 {
        say(&format!(
            "packing: friction alone gives no {} C0 below {c_end:.4}; pouring with rolling resistance",
            target.measure.name()
        ));
        end = U_MAX;
        c_end = at(end, &mut trials)?;
        if f(c_end).abs() <= tol {
            return Ok(done(end, c_end, trials));
        }
    }
    let beyond = if f(c0) > 0.0 {
        f(c_end) > 0.0
    } else {
        f(c_end) < 0.0
    };
    if beyond {
        let other = if toward == FRICTION_RANGE.1 {
            FRICTION_RANGE.0
        } else {
            FRICTION_RANGE.1
        };
        at(other, &mut trials)?;
        // The range seen: C0 falls along the axis, but not strictly (each deposition is one
        // random packing; the core of a small bed holds few grains).
        let by_c0 = |a: &&(f64, Trial), b: &&(f64, Trial)| {
            a.1.packing_fraction.total_cmp(&b.1.packing_fraction)
        };
        let lo = trials.iter().min_by(by_c0).expect("trials").1;
        let hi = trials.iter().max_by(by_c0).expect("trials").1;
        return Err(PackingError::Unreachable {
            target: target.value,
            measure: target.measure.name(),
            low: lo.packing_fraction,
            high: hi.packing_fraction,
            pour_low: lo.pour().describe(),
            pour_high: hi.pour().describe(),
            tol,
        });
    }
    // Bracketed: (a, fa) with C0 above the target, (b, fb) below, the nearest such trials.
    let (mut a, mut fa) = trials
        .iter()
        .filter(|(_, t)| f(t.packing_fraction) > 0.0)
        .map(|&(u, t)| (u, f(t.packing_fraction)))
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .expect("a trial above the target");
    let (mut b, mut fb) = trials
        .iter()
        .filter(|(_, t)| f(t.packing_fraction) < 0.0)
        .map(|&(u, t)| (u, f(t.packing_fraction)))
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .expect("a trial below the target");
    let mut side = 0i8;
    while trials.len() < MAX_TRIALS {
        let u = ((a * fb - b * fa) / (fb - fa)).clamp(a.min(b), a.max(b));
        let u = (u * 1e6).round() / 1e6;
        if trials.iter().any(|(_, t)| t.pour() == Pour::at(u)) {
            break;
        }
        let c = at(u, &mut trials)?;
        let fc = f(c);
        if fc.abs() <= tol {
            return Ok(done(u, c, trials));
        }
        if fc > 0.0 {
            a = u;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = u;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
    }
    let best = trials
        .iter()
        .map(|(_, t)| *t)
        .min_by(|x, y| {
            (x.packing_fraction - target.value)
                .abs()
                .total_cmp(&(y.packing_fraction - target.value).abs())
        })
        .expect("at least one trial");
    Err(PackingError::NotConverged {
        target: target.value,
        tol,
        trials: trials.len(),
        measure: target.measure.name(),
        best: best.packing_fraction,
        pour: best.pour().describe(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::bed::BedStats;

    /// A deposition whose core C0 is 0.63 - 0.04 mu - 0.1 mu_r (the shape measured on the
    /// 8 cm bed, steeper), and which counts the depositions.
    fn fake(
        mu_log: &std::cell::RefCell<Vec<f64>>,
    ) -> impl FnMut(&BedSpec) -> Result<Bed, std::io::Error> + '_ {
        move |s: &BedSpec| {
            mu_log.borrow_mut().push(s.deposition_friction);
            assert_eq!(
                s.friction, s.deposition_friction,
                "a trial is the deposited bed"
            );
            assert!(
                s.deposition_rolling == 0.0 || s.deposition_friction == FRICTION_RANGE.1,
                "a pour with rolling resistance is at friction 1: {s:?}"
            );
            let c = 0.63 - 0.04 * s.deposition_friction - 0.1 * s.deposition_rolling;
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
        assert_eq!(f.deposition_rolling, 0.0);
    }

    #[test]
    fn a_target_below_what_friction_reaches_is_poured_with_rolling_resistance() {
        let rolls = std::cell::RefCell::new(Vec::new());
        let mut dep = fake(&rolls);
        let mut seen = Vec::new();
        let mut deposit = |s: &BedSpec| {
            seen.push((s.deposition_friction, s.deposition_rolling));
            dep(s)
        };
        // Friction 1 gives 0.59; 0.575 needs mu_r 0.15 there.
        let f = find(&BedSpec::paper(0.02), &target(0.575), &mut deposit, &|_| {}).unwrap();
        assert!((f.packing_fraction - 0.575).abs() <= 0.001, "{f:?}");
        assert_eq!(f.deposition_friction, 1.0);
        assert!((f.deposition_rolling - 0.15).abs() < 0.01, "{f:?}");
        // The spec's pour, friction 1, the end of the rolling segment, then the answer.
        assert_eq!(
            &seen[..3],
            &[(0.5, 0.0), (1.0, 0.0), (1.0, ROLLING_MAX)],
            "{seen:?}"
        );
        assert_eq!(f.trials.len(), seen.len());
        // A target friction reaches deposits no pour with rolling resistance.
        let mut seen = Vec::new();
        let mut deposit = |s: &BedSpec| {
            seen.push(s.deposition_rolling);
            dep(s)
        };
        find(&BedSpec::paper(0.02), &target(0.595), &mut deposit, &|_| {}).unwrap();
        assert!(seen.iter().all(|&r| r == 0.0), "{seen:?}");
    }

    #[test]
    fn the_pour_axis_is_friction_then_rolling_resistance() {
        assert_eq!(
            Pour::at(0.25),
            Pour {
                friction: 0.25,
                rolling: 0.0
            }
        );
        assert_eq!(
            Pour::at(1.5),
            Pour {
                friction: 1.0,
                rolling: 0.15
            }
        );
        assert_eq!(Pour::at(9.0), Pour::at(U_MAX));
        let mut spec = BedSpec::paper(0.02);
        spec.deposition_rolling = 0.15;
        assert_eq!(Pour::u_of(&spec), 1.5);
        // A search stored before the pour had rolling resistance reads as one without.
        let old: Found = serde_json::from_str(
            r#"{"deposition_friction":0.4,"packing_fraction":0.6,"trials":[{"deposition_friction":0.4,"packing_fraction":0.6}]}"#,
        )
        .unwrap();
        assert_eq!(
            (old.deposition_rolling, old.trials[0].deposition_rolling),
            (0.0, 0.0)
        );
    }

    #[test]
    fn an_unreachable_target_gives_the_reachable_range() {
        let log = std::cell::RefCell::new(Vec::new());
        let e = find(
            &BedSpec::paper(0.02),
            &target(0.55),
            &mut fake(&log),
            &|_| {},
        )
        .unwrap_err()
        .to_string();
        // The loosest is friction 1 with the most rolling resistance: 0.59 - 0.1 * 0.3.
        assert!(e.contains("0.5600") && e.contains("0.6300"), "{e}");
        assert!(e.contains("rolling resistance 0.3000"), "{e}");
        assert!(e.contains("bed.packing_fraction = 0.55"), "{e}");
    }

    #[test]
    fn a_thickness_studys_target_is_that_of_its_parent() {
        let mut spec = BedSpec::paper(0.02);
        spec.parent_thickness = 0.08;
        spec.friction = 0.1;
        spec.deposition_rolling = 0.2;
        let t = trial_spec(
            &spec,
            Pour {
                friction: 0.3,
                rolling: 0.0,
            },
        );
        assert_eq!(t.deposition_rolling, 0.0);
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
