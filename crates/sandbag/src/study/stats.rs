//! Statistics over bed realisations: mean, standard deviation, the Student-t 95 % interval of
//! the mean and the range of a sample; the percentile bootstrap for statistics that are not
//! means (a critical thickness, fit coefficients, a rank correlation); the Wilson interval of
//! a fraction; and the verdict of a comparison with a reference value from an interval.
//!
//! The t quantile is computed here (the regularised incomplete beta function by its continued
//! fraction, then bisection) rather than taken from `statrs`, which would bring `nalgebra`
//! into the build for this one function.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

/// The confidence level of every interval sandbag reports.
pub const LEVEL: f64 = 0.95;

/// Resamples of a bootstrap: enough that the 2.5 % and 97.5 % percentiles move by well under
/// the interval's width from one seed of the resampling to another.
pub const RESAMPLES: usize = 2000;

/// A sample of one quantity over realisations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stat {
    /// Realisations that have the quantity.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n - 1 in the denominator); None for one value.
    pub sd: Option<f64>,
    /// The 95 % interval of the mean: mean -+ t(0.975, n - 1) sd / sqrt(n); None for one value.
    pub ci: Option<(f64, f64)>,
    pub min: f64,
    pub max: f64,
}

impl Stat {
    /// None for an empty sample (or one holding a non-finite value).
    pub fn of(v: &[f64]) -> Option<Stat> {
        if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let (sd, ci) = if n >= 2 {
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let sd = var.sqrt();
            let h = t_quantile(0.5 + 0.5 * LEVEL, (n - 1) as f64) * sd / (n as f64).sqrt();
            (Some(sd), Some((mean - h, mean + h)))
        } else {
            (None, None)
        };
        Some(Stat {
            n,
            mean,
            sd,
            ci,
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    }

    /// As `of`, for a quantity that cannot be negative (a force, a duration, a depth): the
    /// interval is taken on the log scale, mean x/ exp(t sd / (mean sqrt(n))) (the delta
    /// method's standard error of ln(mean)), so that it never reaches below zero however few
    /// the realisations or wide their spread; to first order in sd / mean it is the Student-t
    /// interval. A sample with a negative value, or a zero mean, keeps the Student-t interval,
    /// its lower bound cut at 0 where the values are all >= 0.
    pub fn of_positive(v: &[f64]) -> Option<Stat> {
        let mut st = Stat::of(v)?;
        if v.iter().any(|x| *x < 0.0) {
            return Some(st);
        }
        if let (Some(sd), Some(_)) = (st.sd, st.ci) {
            st.ci = Some(if st.mean > 0.0 {
                let h =
                    t_quantile(0.5 + 0.5 * LEVEL, (st.n - 1) as f64) * sd / (st.n as f64).sqrt();
                let f = (h / st.mean).exp();
                (st.mean / f, st.mean * f)
            } else {
                (0.0, 0.0)
            });
        }
        Some(st)
    }

    /// As `of`, for a fraction of a whole (a share of the energy): the interval is taken on
    /// the logit scale, logit(mean) -+ t sd / (mean (1 - mean) sqrt(n)) (the delta method),
    /// so that it stays inside (0, 1); to first order in sd it is the Student-t interval. A
    /// sample with a value outside [0, 1] keeps the Student-t interval.
    pub fn of_fraction(v: &[f64]) -> Option<Stat> {
        let mut st = Stat::of(v)?;
        if v.iter().any(|x| !(0.0..=1.0).contains(x)) {
            return Some(st);
        }
        if let (Some(sd), Some(_)) = (st.sd, st.ci) {
            let m = st.mean;
            st.ci = Some(if m > 0.0 && m < 1.0 {
                let h = t_quantile(0.5 + 0.5 * LEVEL, (st.n - 1) as f64) * sd
                    / (m * (1.0 - m) * (st.n as f64).sqrt());
                let logit = (m / (1.0 - m)).ln();
                let inv = |x: f64| 1.0 / (1.0 + (-x).exp());
                (inv(logit - h), inv(logit + h))
            } else {
                (m, m)
            });
        }
        Some(st)
    }

    /// The same statistic of `scale` times the values.
    pub fn scaled(&self, scale: f64) -> Stat {
        let s = |x: f64| scale * x;
        let (lo, hi) = if scale >= 0.0 {
            (s(self.min), s(self.max))
        } else {
            (s(self.max), s(self.min))
        };
        Stat {
            n: self.n,
            mean: s(self.mean),
            sd: self.sd.map(|x| scale.abs() * x),
            ci: self.ci.map(|(a, b)| {
                if scale >= 0.0 {
                    (s(a), s(b))
                } else {
                    (s(b), s(a))
                }
            }),
            min: lo,
            max: hi,
        }
    }

    /// "3.91 [3.10, 4.72] (N = 3)" with `digits` decimals.
    pub fn text(&self, digits: usize) -> String {
        let n = if self.n == 2 {
            "2 only: an interval from two values".to_string()
        } else {
            self.n.to_string()
        };
        match self.ci {
            Some((a, b)) => format!(
                "{:.d$} [{:.d$}, {:.d$}] (N = {n})",
                self.mean,
                a,
                b,
                d = digits
            ),
            None => format!("{:.d$} (N = 1)", self.mean, d = digits),
        }
    }
}

/// The Wilson score interval of a fraction `k` of `n` at 95 %: unlike mean -+ t sd / sqrt(n)
/// it stays inside [0, 1] and is not empty when every realisation agrees.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = Z_95;
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let d = 1.0 + z * z / nf;
    let c = (p + z * z / (2.0 * nf)) / d;
    let h = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / d;
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, 9 terms: about 15 digits).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (k, g) in G.iter().enumerate().skip(1) {
        a += g / (x + k as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The continued fraction of the incomplete beta function (modified Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..400 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// The regularised incomplete beta function I_x(a, b).
pub fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    // The fraction converges fast on one side of the mean of the beta distribution.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// The distribution function of Student's t with `df` degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let tail = 0.5 * incomplete_beta(0.5 * df, 0.5, df / (df + t * t));
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// The quantile of Student's t (p in (0, 1), df >= 1), by bisection of `t_cdf`.
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if p == 0.5 {
        return 0.0;
    }
    if p < 0.5 {
        return -t_quantile(1.0 - p, df);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while t_cdf(hi, df) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-14 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The standard normal's 97.5 % quantile (Python's `statistics.NormalDist().inv_cdf(0.975)`),
/// for the 95 % Wilson interval.
const Z_95: f64 = 1.959_963_984_540_054;

/// The p-quantile of sorted values, interpolated linearly between order statistics (the
/// definition R calls type 7 and numpy `percentile` uses by default).
pub fn quantile_sorted(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = (v.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let (k, f) = (h.floor() as usize, h.fract());
    if k + 1 < v.len() {
        v[k] + f * (v[k + 1] - v[k])
    } else {
        v[k]
    }
}

/// A percentile-bootstrap interval: the statistic on the data, and the 2.5 % and 97.5 %
/// percentiles of it over resamples. Where the statistic is undefined for some resamples (a
/// critical thickness not found, peaks that do not cross) `defined` says how often it was.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Boot {
    /// On the data themselves (None: not defined there).
    pub estimate: Option<f64>,
    /// The interval over the resamples where it is defined (None: fewer than two realisations
    /// in some group, or defined in no resample).
    pub ci: Option<(f64, f64)>,
    /// Fraction of the resamples in which it is defined.
    pub defined: f64,
    pub resamples: usize,
}

impl Boot {
    /// "2.00 [1.75, 2.50]" with `digits` decimals, `scale` applied.
    pub fn text(&self, scale: f64, digits: usize) -> String {
        let e = self.estimate.map_or("none".to_string(), |x| {
            format!("{:.d$}", scale * x, d = digits)
        });
        match self.ci {
            Some((a, b)) => {
                let mut s = format!("{e} [{:.d$}, {:.d$}]", scale * a, scale * b, d = digits);
                if self.defined < 1.0 {
                    s += &format!(" (defined in {:.0} % of resamples)", 100.0 * self.defined);
                }
                s
            }
            None => e,
        }
    }
}

/// Stratified percentile bootstrap over groups of realisations: each resample draws, in every
/// group, as many members as it has, with replacement, and `stat` computes the statistic of
/// the resampled groups (a vector of them, so that several statistics share the resamples).
/// `seed` makes the resampling repeatable. Groups with one member are resampled as they are,
/// but then no interval is given (`Boot::ci` None): one realisation says nothing about spread.
pub fn bootstrap<T, F>(groups: &[Vec<T>], k: usize, seed: u64, stat: F) -> Vec<Boot>
where
    T: Clone,
    F: Fn(&[Vec<T>]) -> Vec<Option<f64>>,
{
    let estimate = stat(groups);
    assert_eq!(estimate.len(), k, "the statistic returns {k} values");
    let spread = !groups.is_empty() && groups.iter().all(|g| g.len() >= 2);
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); k];
    let resamples = if spread { RESAMPLES } else { 0 };
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut draw: Vec<Vec<T>> = groups.to_vec();
    for _ in 0..resamples {
        for (g, d) in groups.iter().zip(draw.iter_mut()) {
            for slot in d.iter_mut() {
                *slot = g[rng.random_range(0..g.len())].clone();
            }
        }
        for (v, x) in values.iter_mut().zip(stat(&draw)) {
            if let Some(x) = x.filter(|x| x.is_finite()) {
                v.push(x);
            }
        }
    }
    estimate
        .into_iter()
        .zip(values)
        .map(|(e, mut v)| {
            v.sort_by(f64::total_cmp);
            let lo = 0.5 * (1.0 - LEVEL);
            Boot {
                estimate: e,
                ci: (!v.is_empty())
                    .then(|| (quantile_sorted(&v, lo), quantile_sorted(&v, 1.0 - lo))),
                defined: if resamples > 0 {
                    v.len() as f64 / resamples as f64
                } else {
                    f64::from(u8::from(e.is_some()))
                },
                resamples,
            }
        })
        .collect()
}

/// What an interval says about a reference value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Agrees,
    Differs,
    CannotTell,
    /// The study does not cover what the row needs (its cases, its range).
    NotSupported,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Differs => "differs",
            Verdict::CannotTell => "cannot tell",
            Verdict::NotSupported => "not supported",
        }
    }
}

/// Our 95 % interval `ci` (None: a single realisation) and estimate `mean` against the
/// reference `paper`, with the relative tolerance `tol`: the interval widened by tol |paper|
/// on each side must hold the reference (else: differs); then the interval must be no wider
/// than the tolerance band, half-width <= tol |paper| (else: cannot tell, our uncertainty is
/// larger than the effect the row looks for). Returns the verdict and its reason.
pub fn judge(mean: f64, ci: Option<(f64, f64)>, paper: f64, tol: f64) -> (Verdict, String) {
    let band = tol * paper.abs();
    let rel = |x: f64| 100.0 * (x - paper) / paper.abs();
    let Some((lo, hi)) = ci else {
        return (
            Verdict::CannotTell,
            format!(
                "one realisation, no interval (mean {:+.0} %, tolerance {:.0} %)",
                rel(mean),
                100.0 * tol
            ),
        );
    };
    let why = format!(
        "mean {:+.0} %, 95 % interval {:+.0} to {:+.0} %, tolerance {:.0} %",
        rel(mean),
        rel(lo),
        rel(hi),
        100.0 * tol
    );
    if paper < lo - band || paper > hi + band {
        (Verdict::Differs, why)
    } else if 0.5 * (hi - lo) > band {
        (Verdict::CannotTell, why)
    } else {
        (Verdict::Agrees, why)
    }
}

/// A bootstrapped quantity that may be undefined (no H_c in the range, no crossing) against
/// the paper's value: with one realisation, cannot tell; defined in at most 2.5 % of the
/// resamples, differs (`none` says what ours is instead); in less than 97.5 %, cannot tell;
/// else `judge` on its interval. The comparison table and the sensitivity study's targets
/// both judge this way.
pub fn judge_boot(b: &Boot, paper: f64, tol: f64, none: &str) -> (Verdict, String) {
    if b.resamples == 0 {
        let (_, why) = match b.estimate {
            Some(e) => judge(e, None, paper, tol),
            None => (Verdict::CannotTell, format!("one realisation: {none}")),
        };
        (Verdict::CannotTell, why)
    } else if b.defined <= 0.025 {
        (
            Verdict::Differs,
            format!("{none} in {:.0} % of resamples", 100.0 * (1.0 - b.defined)),
        )
    } else if b.defined < 0.975 {
        (
            Verdict::CannotTell,
            format!("{none} in {:.0} % of resamples", 100.0 * (1.0 - b.defined)),
        )
    } else {
        let e = b.estimate.unwrap_or_else(|| {
            let (lo, hi) = b.ci.unwrap_or((f64::NAN, f64::NAN));
            0.5 * (lo + hi)
        });
        judge(e, b.ci, paper, tol)
    }
}

/// A trend against the paper's sign (+1 rises, -1 falls) from the bootstrap interval of a
/// rank correlation: agrees when the whole interval has the paper's sign, "differs" when the
/// whole interval has the other, cannot tell when it holds 0.
pub fn judge_sign(b: &Boot, sign: f64) -> (Verdict, String) {
    match (b.estimate, b.ci) {
        (None, _) => (Verdict::NotSupported, "too few cases".into()),
        (Some(e), None) => (
            Verdict::CannotTell,
            format!("one realisation, no interval (Spearman {e:+.2})"),
        ),
        (Some(e), Some((lo, hi))) => {
            let why = format!("Spearman {e:+.2}, 95 % interval {lo:+.2} to {hi:+.2}");
            if lo * sign > 0.0 && hi * sign > 0.0 {
                (Verdict::Agrees, why)
            } else if lo * sign < 0.0 && hi * sign < 0.0 {
                (Verdict::Differs, format!("opposite: {why}"))
            } else {
                (Verdict::CannotTell, why)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_table() {
        // Two-sided 95 % critical values, NIST/SEMATECH e-Handbook of Statistical Methods,
        // §1.3.6.7.2 (table of the t distribution), to its 3 decimals.
        for (df, t) in [
            (1.0, 12.706),
            (2.0, 4.303),
            (3.0, 3.182),
            (4.0, 2.776),
            (9.0, 2.262),
            (29.0, 2.045),
            (100.0, 1.984),
        ] {
            let q = t_quantile(0.975, df);
            assert!((q - t).abs() < 6e-4, "df {df}: {q} against {t}");
        }
        assert!((t_quantile(0.975, 1e5) - Z_95).abs() < 1e-4);
        // The distribution function at known points: t(1) is the Cauchy distribution.
        assert!((t_cdf(1.0, 1.0) - 0.75).abs() < 1e-12);
        assert!((t_cdf(-1.0, 1.0) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn mean_sd_interval_of_a_fixed_sample() {
        // Reference (docs/stats_reference.py): mean 10.2, stdev 0.3674234614174763 (Python's
        // statistics module); t(0.975, 4) = 2.7764451051978 (the density integrated).
        let s = Stat::of(&[9.8, 10.2, 10.4, 9.9, 10.7]).unwrap();
        assert_eq!(s.n, 5);
        assert!((s.mean - 10.2).abs() < 1e-12);
        let sd = s.sd.unwrap();
        assert!((sd - 0.367_423_461_417_476_3).abs() < 1e-12);
        let h = 2.776_445_105_197_8 * sd / 5f64.sqrt();
        let (lo, hi) = s.ci.unwrap();
        assert!((lo - (10.2 - h)).abs() < 1e-9 && (hi - (10.2 + h)).abs() < 1e-9);
        assert_eq!((s.min, s.max), (9.8, 10.7));
        // One value: a mean, no spread.
        let one = Stat::of(&[3.0]).unwrap();
        assert!(one.sd.is_none() && one.ci.is_none());
        assert!(Stat::of(&[]).is_none());
    }

    #[test]
    fn wilson_interval_of_fractions() {
        // Reference: Wilson (1927) score interval with z from Python's NormalDist
        // (docs/stats_reference.py): 3 of 3 gives [0.43850, 1], 0 of 3 [0, 0.56150], 5 of 10
        // [0.23659, 0.76341].
        let (a, b) = wilson(3, 3);
        assert!((a - 0.438_50).abs() < 1e-4 && (b - 1.0).abs() < 1e-12);
        let (a, b) = wilson(0, 3);
        assert!(a.abs() < 1e-12 && (b - 0.561_50).abs() < 1e-4);
        let (a, b) = wilson(5, 10);
        assert!((a - 0.236_59).abs() < 1e-4 && (b - 0.763_41).abs() < 1e-4);
    }

    #[test]
    fn quantiles_are_numpys() {
        // Type-7 percentiles of [1, 2, 3, 4, 10] (docs/stats_reference.py): 1.1, 3.0, 9.4.
        let v = [1.0, 2.0, 3.0, 4.0, 10.0];
        assert!((quantile_sorted(&v, 0.025) - 1.1).abs() < 1e-12);
        assert_eq!(quantile_sorted(&v, 0.5), 3.0);
        assert!((quantile_sorted(&v, 0.975) - 9.4).abs() < 1e-12);
    }

    #[test]
    fn bootstrap_of_a_mean_matches_the_exact_bootstrap() {
        // The exact bootstrap distribution of the mean of [1, 2, 3, 4, 10] enumerates all 5^5
        // equally likely resamples; its 2.5 % and 97.5 % percentiles (numpy type 7 over the
        // 3125 means, docs/stats_reference.py) are 1.8 and 7.2. The Monte Carlo bootstrap of
        // 2000 resamples lands within its sampling error of them.
        let g = vec![vec![1.0, 2.0, 3.0, 4.0, 10.0]];
        let mean = |g: &[Vec<f64>]| vec![Some(g[0].iter().sum::<f64>() / g[0].len() as f64)];
        let b = bootstrap(&g, 1, 7, mean)[0];
        assert_eq!(b.estimate, Some(4.0));
        let (lo, hi) = b.ci.unwrap();
        assert!(
            (lo - 1.8).abs() <= 0.2 && (hi - 7.2).abs() <= 0.4,
            "{lo} {hi}"
        );
        assert_eq!(b.defined, 1.0);
        // The same seed, the same interval.
        assert_eq!(bootstrap(&g, 1, 7, mean)[0], b);
        // A group of one: no interval.
        let one = bootstrap(&[vec![1.0], vec![2.0, 3.0]], 1, 7, |g: &[Vec<f64>]| {
            vec![Some(g[0][0])]
        })[0];
        assert!(one.ci.is_none());
    }

    #[test]
    fn bootstrap_counts_undefined_resamples() {
        // Defined only when the resampled group holds its largest member.
        let g = vec![vec![1.0, 2.0, 3.0]];
        let b = bootstrap(&g, 1, 3, |g: &[Vec<f64>]| {
            vec![g[0].contains(&3.0).then_some(1.0)]
        })[0];
        // P(3 drawn at least once in 3 draws) = 1 - (2/3)^3 = 0.7037.
        assert!((b.defined - 0.7037).abs() < 0.03, "{}", b.defined);
    }

    #[test]
    fn verdicts_flip_when_the_reference_leaves_the_interval() {
        let s = Stat::of(&[9.8, 10.2, 10.4, 9.9, 10.7]).unwrap();
        // Interval 9.74 to 10.66; 10 % of 10 widens it to 8.74 to 11.66.
        assert_eq!(judge(s.mean, s.ci, 10.0, 0.10).0, Verdict::Agrees);
        assert_eq!(judge(s.mean, s.ci, 11.5, 0.10).0, Verdict::Agrees);
        assert_eq!(judge(s.mean, s.ci, 13.0, 0.10).0, Verdict::Differs);
        assert_eq!(judge(s.mean, s.ci, 8.5, 0.10).0, Verdict::Differs);
        // A tolerance of 2 %: the interval (half-width 0.44) is wider than the band (0.2).
        assert_eq!(judge(s.mean, s.ci, 10.0, 0.02).0, Verdict::CannotTell);
        assert_eq!(judge(s.mean, None, 10.0, 0.10).0, Verdict::CannotTell);
        let b = |lo: f64, hi: f64| Boot {
            estimate: Some(0.5 * (lo + hi)),
            ci: Some((lo, hi)),
            defined: 1.0,
            resamples: 10,
        };
        assert_eq!(judge_sign(&b(0.2, 0.9), 1.0).0, Verdict::Agrees);
        assert_eq!(judge_sign(&b(0.2, 0.9), -1.0).0, Verdict::Differs);
        assert_eq!(judge_sign(&b(-0.2, 0.9), 1.0).0, Verdict::CannotTell);
    }

    #[test]
    fn an_undefined_quantity_differs_only_when_almost_no_resample_defines_it() {
        let b = |estimate: Option<f64>, defined: f64, resamples: usize| Boot {
            estimate,
            ci: (defined > 0.0).then_some((1.8, 2.2)),
            defined,
            resamples,
        };
        let v = |x: Boot| judge_boot(&x, 2.0, 0.15, "none in the range").0;
        assert_eq!(v(b(None, 0.0, 1000)), Verdict::Differs);
        assert_eq!(v(b(None, 0.02, 1000)), Verdict::Differs);
        assert_eq!(v(b(None, 0.5, 1000)), Verdict::CannotTell);
        assert_eq!(v(b(Some(2.0), 0.96, 1000)), Verdict::CannotTell);
        assert_eq!(v(b(Some(2.0), 1.0, 1000)), Verdict::Agrees);
        // One realisation: no resamples, nothing can be told either way.
        assert_eq!(v(b(None, 0.0, 0)), Verdict::CannotTell);
        assert_eq!(v(b(Some(2.0), 0.0, 0)), Verdict::CannotTell);
        // Moved far from the interval, the paper's value differs.
        assert_eq!(
            judge_boot(&b(Some(2.0), 1.0, 1000), 4.0, 0.15, "-").0,
            Verdict::Differs
        );
    }

    #[test]
    fn a_quantity_that_cannot_be_negative_never_gets_a_negative_bound() {
        // The draws of the 0.8 cm peak (kN) and a pair far apart.
        for v in [
            &[3.82, 7.64, 3.99][..],
            &[4.89, 0.1][..],
            &[1e-3, 5.0, 0.0][..],
            &[2.0, 2.0][..],
        ] {
            let lin = Stat::of(v).unwrap();
            let pos = Stat::of_positive(v).unwrap();
            let (lo, hi) = pos.ci.unwrap();
            assert!(
                lo >= 0.0 && lo <= pos.mean && hi >= pos.mean,
                "{v:?}: {pos:?}"
            );
            assert_eq!((pos.mean, pos.sd), (lin.mean, lin.sd));
        }
        assert!(Stat::of(&[3.82, 7.64, 3.99]).unwrap().ci.unwrap().0 < 0.0);
        // Close values: about the Student-t interval.
        let (a, b) = (
            Stat::of(&[10.0, 10.2, 9.9, 10.1]).unwrap().ci.unwrap(),
            Stat::of_positive(&[10.0, 10.2, 9.9, 10.1])
                .unwrap()
                .ci
                .unwrap(),
        );
        assert!(
            (a.0 - b.0).abs() < 0.01 && (a.1 - b.1).abs() < 0.01,
            "{a:?} {b:?}"
        );
        // A negative value: the quantity can be negative after all, the Student-t interval.
        assert_eq!(
            Stat::of_positive(&[-1.0, 2.0, 3.0]).unwrap().ci,
            Stat::of(&[-1.0, 2.0, 3.0]).unwrap().ci
        );
    }

    #[test]
    fn an_interval_from_two_values_is_marked() {
        let t = Stat::of_positive(&[4.0, 5.0]).unwrap().text(2);
        assert!(t.contains("N = 2 only"), "{t}");
        assert!(!Stat::of(&[4.0, 5.0, 6.0]).unwrap().text(2).contains("only"));
    }
}
