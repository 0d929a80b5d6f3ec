//! `realisations = "auto"`: a case gets more bed realisations while a comparison it feeds is
//! undecided ("cannot tell"), the cheapest cases first, until every comparison is decided
//! (agrees, differs, or not supported for a reason more realisations cannot change) or the
//! cases it reads have `max_realisations`.
//!
//! The rule, one round: the cases (points of the sweep) read by an undecided comparison that
//! have fewer than the cap are the candidates; the cheaper half of them (by grains, the
//! drop's cost; ties by point) get `STEP` more realisations each. Cheap cases are the thin
//! beds, which is where the thickness study's knee is: H_c and the 0.8 cm peak get more beds
//! long before an 8 cm bed does. The rounds are a function of the runs' results alone, so a
//! study stopped and rerun takes the same rounds and gets the same bits.

use crate::study::report::comparison::{Comparison, comparisons};
use crate::study::result::StudyResult;
use crate::study::stats::Verdict;

pub use crate::study::spec::{STEP, level, looks};

/// The counts of the next round, or None when the study is done: `undecided` holds, for each
/// undecided comparison, the points it reads (None: every point); `cost` the cost of each
/// point.
pub fn grow(
    undecided: &[Option<Vec<usize>>],
    cost: &[f64],
    counts: &[usize],
    cap: usize,
) -> Option<Vec<usize>> {
    let mut cand: Vec<usize> = Vec::new();
    for u in undecided {
        let pts: Vec<usize> = match u {
            Some(p) => p.clone(),
            None => (0..counts.len()).collect(),
        };
        for p in pts {
            if p < counts.len() && counts[p] < cap && !cand.contains(&p) {
                cand.push(p);
            }
        }
    }
    if cand.is_empty() {
        return None;
    }
    cand.sort_by(|a, b| {
        let c = |p: usize| cost.get(p).copied().unwrap_or(f64::INFINITY);
        c(*a).total_cmp(&c(*b)).then(a.cmp(b))
    });
    let take = cand.len().div_ceil(2);
    let mut next = counts.to_vec();
    for p in &cand[..take] {
        next[*p] = (next[*p] + STEP).min(cap);
    }
    Some(next)
}

/// The comparisons of one study that more realisations could decide, each with the points it
/// reads.
fn undecided(rows: &[Comparison]) -> Vec<Option<Vec<usize>>> {
    rows.iter()
        .filter(|c| c.verdict == Verdict::CannotTell)
        .map(|c| c.points.clone())
        .collect()
}

/// The cost of each point of a study: the mean grains of its runs (+1, so that the bare plate
/// is cheapest but not free), infinite for a point with no finished run.
fn costs(r: &StudyResult, points: usize) -> Vec<f64> {
    (0..points)
        .map(|p| {
            let g: Vec<f64> = r
                .rows
                .iter()
                .filter(|x| x.case == p)
                .map(|x| x.particles as f64)
                .collect();
            if g.is_empty() {
                f64::INFINITY
            } else {
                1.0 + g.iter().sum::<f64>() / g.len() as f64
            }
        })
        .collect()
}

/// The next round of an auto study collected as `r` with `counts` realisations per point.
pub fn next_round(r: &StudyResult, counts: &[usize], cap: usize) -> Option<Vec<usize>> {
    let rows = comparisons(std::slice::from_ref(r));
    grow(&undecided(&rows), &costs(r, counts.len()), counts, cap)
}

/// Realisations per point found in a study's runs (finished or not: what was asked).
pub fn counts_of(cases: &[crate::study::spec::Case], points: usize) -> Vec<usize> {
    let mut n = vec![0; points];
    for c in cases {
        if c.point < points {
            n[c.point] = n[c.point].max(c.realisation + 1);
        }
    }
    n
}

/// Why each point has the realisations it has, for the report: (point, realisations, why).
pub fn status(r: &StudyResult, cap: usize) -> Vec<(usize, usize, String)> {
    let rows = comparisons(std::slice::from_ref(r));
    let mut points: Vec<usize> = r.rows.iter().map(|x| x.case).collect();
    points.sort_unstable();
    points.dedup();
    points
        .into_iter()
        .map(|p| {
            let n = r.rows.iter().filter(|x| x.case == p).count();
            let open: Vec<&Comparison> = rows
                .iter()
                .filter(|c| {
                    c.verdict == Verdict::CannotTell
                        && c.points.as_ref().is_none_or(|v| v.contains(&p))
                })
                .collect();
            let why = if open.is_empty() {
                "every comparison it feeds is decided".to_string()
            } else if n >= cap {
                format!(
                    "the cap ({cap}) reached with {} undecided: {}",
                    open.len(),
                    open.iter()
                        .map(|c| c.what.as_str())
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            } else {
                "stopped before its comparisons decided (the study was not run to its end)"
                    .to_string()
            };
            (p, n, why)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decided_comparisons_stop_the_rounds() {
        assert_eq!(grow(&[], &[1.0, 2.0], &[3, 3], 12), None);
    }

    #[test]
    fn the_cheaper_half_of_the_cases_an_undecided_row_reads_grows_first() {
        // Four points, an undecided row reading all of them: the two cheapest grow.
        let next = grow(&[None], &[40.0, 10.0, 30.0, 20.0], &[3, 3, 3, 3], 12).unwrap();
        assert_eq!(next, vec![3, 5, 3, 5]);
        // A row reading one point grows it alone.
        let next = grow(
            &[Some(vec![2])],
            &[40.0, 10.0, 30.0, 20.0],
            &[3, 3, 3, 3],
            12,
        )
        .unwrap();
        assert_eq!(next, vec![3, 3, 5, 3]);
    }

    #[test]
    fn the_cap_stops_a_case_and_then_the_study() {
        // Point 1 at the cap: the others are the candidates; the step stops at the cap.
        let next = grow(&[None], &[1.0, 1.0, 2.0], &[11, 12, 3], 12).unwrap();
        assert_eq!(next, vec![12, 12, 3]);
        // Every point the undecided row reads is at the cap: done.
        assert_eq!(grow(&[Some(vec![0, 1])], &[1.0, 1.0], &[12, 12], 12), None);
        // Rounds from 3 reach the cap and end, whatever stays undecided.
        let mut counts = vec![3; 5];
        let mut rounds = 0;
        while let Some(n) = grow(&[None], &[5.0, 4.0, 3.0, 2.0, 1.0], &counts, 12) {
            assert!(n.iter().all(|&k| k <= 12));
            assert_ne!(n, counts);
            counts = n;
            rounds += 1;
            assert!(rounds < 100);
        }
        assert_eq!(counts, vec![12; 5]);
    }

    #[test]
    fn the_level_is_split_over_the_looks() {
        // 3 beds up to 9, two at a time: looks at 3, 5, 7 and 9.
        assert_eq!(looks(3, 9), 4);
        assert!((level(3, 9) - (1.0 - 0.05 / 4.0)).abs() < 1e-15);
        // 3 up to 12: 3, 5, 7, 9, 11, 12.
        assert_eq!(looks(3, 12), 6);
        // No room to grow: one look at 95 %.
        assert_eq!(looks(3, 3), 1);
        assert!((level(3, 3) - 0.95).abs() < 1e-15);
        // The level reaches the intervals computed under it, and is restored after.
        let v = [3.0, 4.0, 5.0];
        let wide = crate::study::stats::at_level(level(3, 9), || {
            crate::study::stats::Stat::of(&v).unwrap().ci.unwrap()
        });
        let plain = crate::study::stats::Stat::of(&v).unwrap().ci.unwrap();
        assert!(wide.0 < plain.0 && wide.1 > plain.1, "{wide:?} {plain:?}");
        assert_eq!(crate::study::stats::level(), 0.95);
    }
}
