//! Statistics over bed realisations: mean, standard deviation, the Student-t 95 % interval of
//! the mean, the prediction interval of one more realisation and the range of a sample; the
//! t-calibrated stratified bootstrap for statistics that are not means (a critical thickness,
//! fit coefficients, a rank correlation); the Wilson interval of a fraction; and the verdicts
//! of a comparison with a reference value, chosen by what the reference is (`Reference`).
//!
//! Which interval is set against which reference, and why (docs/validation.md, "How a row is
//! judged"): a published single simulation is one draw of its own bed, so it is compared with
//! where one more realisation of ours would fall (the prediction interval), never with the
//! interval of our mean, which shrinks as realisations are added while one run's scatter does
//! not; a law or an average is compared with our mean's interval, by an equivalence rule
//! (the whole interval within the tolerance). The coverage of every interval is measured on
//! synthetic studies with our own realisations' noise (`study::coverage`).
//!
//! The t quantile is computed here (the regularised incomplete beta function by its continued
//! fraction, then bisection) rather than taken from `statrs`, which would bring `nalgebra`
//! into the build for this one function.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

/// The confidence level of every interval sandbag reports, but the verdicts of a study with
/// `realisations = "auto"` (`at_level`).
pub const LEVEL: f64 = 0.95;

thread_local! {
    static LEVEL_NOW: std::cell::Cell<f64> = const { std::cell::Cell::new(LEVEL) };
}

/// The level the intervals computed on this thread are at: `LEVEL`, or the one `at_level`
/// sets for the work it runs.
pub fn level() -> f64 {
    LEVEL_NOW.with(|l| l.get())
}

/// Runs `f` with every interval it computes on this thread at `level` (the level restored
/// after, also on a panic). A study with `realisations = "auto"` judges its rows so: it looks
/// at them after every round and stops when they are decided, and a sequential rule must
/// spend its 5 % over its looks (`study::auto::level`).
pub fn at_level<R>(level: f64, f: impl FnOnce() -> R) -> R {
    struct Restore(f64);
    impl Drop for Restore {
        fn drop(&mut self) {
            LEVEL_NOW.with(|l| l.set(self.0));
        }
    }
    let _restore = Restore(LEVEL_NOW.with(|l| l.replace(level)));
    f()
}

/// "95 %", or the level in force with its decimals ("98.75 %").
pub fn level_text() -> String {
    let p = 100.0 * level();
    if (p - p.round()).abs() < 1e-9 {
        format!("{p:.0} %")
    } else {
        format!("{p:.2} %")
    }
}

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
    /// The 95 % prediction interval of one more realisation: mean -+ t(0.975, n - 1) sd
    /// sqrt(1 + 1/n) (on the log or logit scale for `of_positive` and `of_fraction`); what a
    /// single published run is set against. None for one value.
    pub pi: Option<(f64, f64)>,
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
        let (mean, sd) = mean_sd(v);
        let (sd, ci, pi) = match sd {
            Some(sd) => {
                let t = t_quantile(0.5 + 0.5 * level(), (n - 1) as f64);
                let h = t * sd / (n as f64).sqrt();
                let p = t * sd * (1.0 + 1.0 / n as f64).sqrt();
                (
                    Some(sd),
                    Some((mean - h, mean + h)),
                    Some((mean - p, mean + p)),
                )
            }
            None => (None, None, None),
        };
        Some(Stat {
            n,
            mean,
            sd,
            ci,
            pi,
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
    ///
    /// The prediction interval is the Student-t one of the logarithms, exp(m -+ t s sqrt(1 +
    /// 1/n)) with m and s the mean and sd of ln x: a peak force's scatter is skewed (one bed's
    /// draws at 0.8 cm: 3.73, 7.56, 3.88 kN), and on the log scale a single run's interval
    /// covers in the coverage study where the linear one does not. A zero among the values
    /// keeps the linear one, cut at 0.
    pub fn of_positive(v: &[f64]) -> Option<Stat> {
        let mut st = Stat::of(v)?;
        if v.iter().any(|x| *x < 0.0) {
            return Some(st);
        }
        if let Some((lo, hi)) = st.pi {
            st.pi = Some(if v.iter().all(|x| *x > 0.0) {
                log_prediction(v, f64::ln, f64::exp)
            } else {
                (lo.max(0.0), hi)
            });
        }
        if let (Some(sd), Some(_)) = (st.sd, st.ci) {
            st.ci = Some(if st.mean > 0.0 {
                let h =
                    t_quantile(0.5 + 0.5 * level(), (st.n - 1) as f64) * sd / (st.n as f64).sqrt();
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
        if let Some((lo, hi)) = st.pi {
            let inv = |x: f64| 1.0 / (1.0 + (-x).exp());
            st.pi = Some(if v.iter().all(|x| *x > 0.0 && *x < 1.0) {
                log_prediction(v, |x| (x / (1.0 - x)).ln(), inv)
            } else {
                (lo.max(0.0), hi.min(1.0))
            });
        }
        if let (Some(sd), Some(_)) = (st.sd, st.ci) {
            let m = st.mean;
            st.ci = Some(if m > 0.0 && m < 1.0 {
                let h = t_quantile(0.5 + 0.5 * level(), (st.n - 1) as f64) * sd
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
            pi: self.pi.map(|(a, b)| {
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

    /// "3.91 [3.10, 4.72] (N = 3)" with `digits` decimals; against a single run, the
    /// prediction interval: "3.91, one run [2.20, 6.95] (N = 3)".
    pub fn text_for(&self, reference: Reference, digits: usize) -> String {
        match (reference, self.pi) {
            (Reference::SingleRun, Some((a, b))) => format!(
                "{:.d$}, one run [{:.d$}, {:.d$}] (N = {})",
                self.mean,
                a,
                b,
                self.n_text(),
                d = digits
            ),
            _ => self.text(digits),
        }
    }

    fn n_text(&self) -> String {
        // Every realisation the same value: a case that draws nothing at random (a bare
        // plate, a bed from a file), whose interval is that value, not a small sample's.
        if self.n > 1 && self.min == self.max {
            format!("{}, all the same: nothing random", self.n)
        } else if self.n == 2 {
            "2 only: an interval from two values".to_string()
        } else {
            self.n.to_string()
        }
    }

    /// "3.91 [3.10, 4.72] (N = 3)" with `digits` decimals.
    pub fn text(&self, digits: usize) -> String {
        let n = self.n_text();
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

/// The mean and the sample standard deviation (None for fewer than two values).
pub fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, None);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, Some(var.sqrt()))
}

/// The Student-t prediction interval of one more value on a transformed scale (`to`, back
/// with `from`): from(m -+ t s sqrt(1 + 1/n)), m and s of the transformed values.
fn log_prediction(v: &[f64], to: impl Fn(f64) -> f64, from: impl Fn(f64) -> f64) -> (f64, f64) {
    if v.iter().all(|x| *x == v[0]) {
        // No spread: the value itself, not its round trip through the scale.
        return (v[0], v[0]);
    }
    let y: Vec<f64> = v.iter().map(|x| to(*x)).collect();
    let (m, s) = mean_sd(&y);
    let s = s.unwrap_or(0.0);
    let n = y.len() as f64;
    let h = t_quantile(0.5 + 0.5 * level(), n - 1.0) * s * (1.0 + 1.0 / n).sqrt();
    (from(m - h), from(m + h))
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

/// A bootstrap estimate: the statistic on the data, its 95 % interval and the prediction
/// interval of a one-realisation study's value. Where the statistic is undefined for some
/// resamples (a critical thickness not found, peaks that do not cross) `defined` says how
/// often it was.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Boot {
    /// On the data themselves (None: not defined there).
    pub estimate: Option<f64>,
    /// The t-calibrated interval, estimate -+ t(df) se (`bootstrap`); None: fewer than two
    /// realisations in some group, or defined in no resample.
    pub ci: Option<(f64, f64)>,
    /// Where the same statistic of a study with one realisation per case (the paper's
    /// figures are single runs) would fall: estimate -+ t(df) sqrt(sum (m_g + 1) v_g).
    pub pi: Option<(f64, f64)>,
    /// The plain percentile interval of the resamples, kept beside for the coverage study: at
    /// 3 realisations per case it is too narrow (docs/validation.md).
    pub percentile: Option<(f64, f64)>,
    /// The Welch-Satterthwaite degrees of freedom of `ci` and `pi`.
    pub df: f64,
    /// Fraction of the resamples in which it is defined.
    pub defined: f64,
    pub resamples: usize,
}

impl Boot {
    /// The intervals cut to [lo, hi], the range the statistic can take (a rank correlation's
    /// [-1, 1]: estimate -+ t se knows no bound).
    pub fn within(mut self, lo: f64, hi: f64) -> Boot {
        let cut = |iv: Option<(f64, f64)>| iv.map(|(a, b)| (a.clamp(lo, hi), b.clamp(lo, hi)));
        self.ci = cut(self.ci);
        self.pi = cut(self.pi);
        self
    }

    /// "2.00 [1.75, 2.50]" with `digits` decimals, `scale` applied.
    pub fn text(&self, scale: f64, digits: usize) -> String {
        self.text_of(self.ci, "", scale, digits)
    }

    /// As `text`, with the interval `reference` is judged by (`pi` for a single run).
    pub fn text_for(&self, reference: Reference, scale: f64, digits: usize) -> String {
        match reference {
            Reference::SingleRun => self.text_of(self.pi, "one run ", scale, digits),
            _ => self.text(scale, digits),
        }
    }

    fn text_of(&self, iv: Option<(f64, f64)>, tag: &str, scale: f64, digits: usize) -> String {
        let e = self.estimate.map_or("none".to_string(), |x| {
            format!("{:.d$}", scale * x, d = digits)
        });
        match iv {
            Some((a, b)) => {
                let (a, b) = if scale >= 0.0 { (a, b) } else { (b, a) };
                let sep = if tag.is_empty() { " " } else { ", " };
                let mut s = format!(
                    "{e}{sep}{tag}[{:.d$}, {:.d$}]",
                    scale * a,
                    scale * b,
                    d = digits
                );
                if self.defined < 1.0 {
                    s += &format!(" (defined in {:.0} % of resamples)", 100.0 * self.defined);
                }
                s
            }
            None => e,
        }
    }
}

/// The spread of a statistic that each group of realisations contributes, from the
/// jackknife: leaving out one member of group g at a time, v_g = (m_g - 1)/m_g sum_i
/// (theta_(gi) - mean_i theta_(gi))^2. For a mean of one group it is s^2/m exactly. Only the
/// shares of the v_g are used (`bootstrap`); None where a group cannot be left out of.
fn jackknife_shares<T, F>(groups: &[Vec<T>], k: usize, stat: &F) -> Vec<Option<Vec<f64>>>
where
    T: Clone,
    F: Fn(&[Vec<T>]) -> Vec<Option<f64>>,
{
    let mut v = vec![Some(vec![0.0; groups.len()]); k];
    let mut draw: Vec<Vec<T>> = groups.to_vec();
    for (g, members) in groups.iter().enumerate() {
        let m = members.len();
        let mut per: Vec<Vec<f64>> = vec![Vec::with_capacity(m); k];
        for i in 0..m {
            draw[g] = members
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, x)| x.clone())
                .collect();
            for (p, x) in per.iter_mut().zip(stat(&draw)) {
                if let Some(x) = x.filter(|x| x.is_finite()) {
                    p.push(x);
                }
            }
        }
        draw[g] = members.clone();
        for (slot, p) in v.iter_mut().zip(per) {
            if let Some(vs) = slot {
                if p.len() < 2 {
                    vs[g] = 0.0;
                    continue;
                }
                let mean = p.iter().sum::<f64>() / p.len() as f64;
                let ss = p.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
                vs[g] = (m as f64 - 1.0) / m as f64 * ss;
            }
        }
    }
    v
}

/// The t-calibrated stratified bootstrap over groups of realisations (the cases of a study).
/// Each resample draws, in every group, as many members as it has, with replacement, and
/// `stat` computes the statistic of the resampled groups (a vector of them, so that several
/// statistics share the resamples). `seed` makes the resampling repeatable. Groups with one
/// member are resampled as they are, but then no interval is given: one realisation says
/// nothing about spread.
///
/// Why not the percentile interval of the resamples: with m = 3 realisations per case there
/// are 10 distinct resamples of a case, the bootstrap's variance is (m - 1)/m of the
/// unbiased one, and the normal quantile stands where Student's t(2) = 4.30 should: for one
/// case's mean the percentile interval is about 2.7x too narrow and covers about 70 %. Here
/// the resamples give the standard error, corrected for the (m_g - 1)/m_g of each group by
/// the groups' shares of the spread (the jackknife, `jackknife_shares`), and the quantile is
/// Student's at the Welch-Satterthwaite degrees of freedom of those shares, so that the
/// interval of one case's mean is exactly its Student-t interval and a statistic spread over
/// many cases gets the degrees of freedom it has. Its coverage, and the percentile's, are
/// measured in `study::coverage` (docs/validation.md).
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
    let shares = if spread {
        jackknife_shares(groups, k, &stat)
    } else {
        vec![None; k]
    };
    let m: Vec<f64> = groups.iter().map(|g| g.len() as f64).collect();
    estimate
        .into_iter()
        .zip(values)
        .zip(shares)
        .map(|((e, mut v), share)| {
            v.sort_by(f64::total_cmp);
            let lo = 0.5 * (1.0 - level());
            let percentile =
                (!v.is_empty()).then(|| (quantile_sorted(&v, lo), quantile_sorted(&v, 1.0 - lo)));
            let defined = if resamples > 0 {
                v.len() as f64 / resamples as f64
            } else {
                f64::from(u8::from(e.is_some()))
            };
            let (ci, pi, df) = match (calibrate(&v, share.as_deref(), &m), percentile) {
                (Some(c), Some(_)) => {
                    let centre = e.unwrap_or(0.5 * (v[0] + v[v.len() - 1]));
                    let t = t_quantile(0.5 + 0.5 * level(), c.df);
                    (
                        Some((centre - t * c.se, centre + t * c.se)),
                        Some((centre - t * c.se_one_run, centre + t * c.se_one_run)),
                        c.df,
                    )
                }
                _ => (None, None, 0.0),
            };
            Boot {
                estimate: e,
                ci,
                pi,
                percentile,
                df,
                defined,
                resamples,
            }
        })
        .collect()
}

/// The standard errors and degrees of freedom of a bootstrapped statistic.
struct Calibrated {
    /// Of the estimate.
    se: f64,
    /// Of the difference between a one-realisation study's value and the estimate.
    se_one_run: f64,
    df: f64,
}

/// From the resampled values `v` and the groups' jackknife shares of the spread: the
/// bootstrap variance s_b^2 is sum (m_g - 1)/m_g V_g for the groups' true contributions V_g,
/// so with the shares w_g (summing to 1, from the jackknife) V_g = w_g s_b^2 / sum w_h (m_h -
/// 1)/m_h; the se is sqrt(sum V_g); a one-realisation study's value scatters by sum m_g V_g
/// about the truth; and df = (sum V_g)^2 / sum V_g^2 / (m_g - 1). Where the jackknife sees no
/// spread at all (a statistic that one left-out member does not move, a threshold's case),
/// the groups share it equally and df is the smallest group's m - 1.
fn calibrate(v: &[f64], shares: Option<&[f64]>, m: &[f64]) -> Option<Calibrated> {
    if v.len() < 2 || m.iter().any(|m| *m < 2.0) {
        return None;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var_b = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    let total: f64 = shares.map_or(0.0, |s| s.iter().sum());
    let (w, smooth): (Vec<f64>, bool) = match shares {
        Some(s) if total > 0.0 && total.is_finite() => {
            (s.iter().map(|x| x / total).collect(), true)
        }
        _ => (vec![1.0 / m.len() as f64; m.len()], false),
    };
    let shrink: f64 = w.iter().zip(m).map(|(w, m)| w * (m - 1.0) / m).sum();
    let big_v: Vec<f64> = w.iter().map(|w| w * var_b / shrink).collect();
    let var: f64 = big_v.iter().sum();
    let var_one: f64 = big_v.iter().zip(m).map(|(v, m)| v * (m + 1.0)).sum();
    let df = if smooth && var > 0.0 {
        let den: f64 = big_v.iter().zip(m).map(|(v, m)| v * v / (m - 1.0)).sum();
        let lo = m.iter().fold(f64::INFINITY, |a, m| a.min(m - 1.0));
        let hi: f64 = m.iter().map(|m| m - 1.0).sum();
        (var * var / den).clamp(lo, hi)
    } else {
        m.iter().fold(f64::INFINITY, |a, m| a.min(m - 1.0))
    };
    Some(Calibrated {
        se: var.sqrt(),
        se_one_run: var_one.sqrt(),
        df,
    })
}

/// What a comparison's reference is, and so which of our intervals it is set against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reference {
    /// One published simulation (the paper's figures): set against our prediction interval
    /// of one realisation; "consistent" or "differs".
    SingleRun,
    /// A published law's value, an average, or a closed form: set against our mean's
    /// interval by the equivalence rule; "agrees", "differs" or "cannot tell".
    Mean,
    /// A published direction (rises, falls): the sign of a rank correlation's interval.
    Trend,
    /// A rule over realisations counted (how many reached the plate, a range reached).
    Count,
}

impl Reference {
    /// What the row is judged by, as the report and study.json say it.
    pub fn basis(self) -> &'static str {
        match self {
            Reference::SingleRun => {
                "one published run: our 95 % prediction interval of one realisation"
            }
            Reference::Mean => "a law or an average: our mean's 95 % interval, equivalence rule",
            Reference::Trend => "a direction: the sign of our rank correlation's 95 % interval",
            Reference::Count => "a rule over the realisations, counted",
        }
    }
}

/// What an interval says about a reference value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Agrees,
    /// A single published run lies where one realisation of ours would (`judge_single`).
    Consistent,
    Differs,
    CannotTell,
    /// The study does not cover what the row needs (its cases, its range).
    NotSupported,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Consistent => "consistent",
            Verdict::Differs => "differs",
            Verdict::CannotTell => "cannot tell",
            Verdict::NotSupported => "not supported",
        }
    }

    /// Decided: more realisations are not asked for (`realisations = "auto"`).
    pub fn decided(self) -> bool {
        !matches!(self, Verdict::CannotTell)
    }
}

/// Equivalence of our mean with a reference (a law, an average), as two one-sided tests
/// would have it: with our 95 % interval `ci` (None: a single realisation) and the relative
/// tolerance `tol`, agrees only when the whole interval lies within tol |reference| of it;
/// differs when the reference lies outside the interval widened by tol |reference| on each
/// side (the whole interval is then at least the tolerance away); cannot tell otherwise.
/// Returns the verdict and its reason.
pub fn judge(mean: f64, ci: Option<(f64, f64)>, paper: f64, tol: f64) -> (Verdict, String) {
    let band = tol * paper.abs();
    let Some((lo, hi)) = ci else {
        return (
            Verdict::CannotTell,
            no_interval("no interval", mean, paper, tol),
        );
    };
    let why = interval_why("", mean, (lo, hi), paper, tol);
    if paper < lo - band || paper > hi + band {
        (Verdict::Differs, why)
    } else if lo >= paper - band && hi <= paper + band {
        (Verdict::Agrees, why)
    } else {
        (Verdict::CannotTell, why)
    }
}

/// A single published run against our prediction interval of one realisation `pi`, widened
/// by the tolerance (what reading a figure and the row's precision allow): consistent when
/// the reference lies inside, differs when outside; cannot tell with one realisation. Never
/// "agrees": one run inside the scatter of ours is all a single run can show.
pub fn judge_single(mean: f64, pi: Option<(f64, f64)>, paper: f64, tol: f64) -> (Verdict, String) {
    let band = tol * paper.abs();
    let Some((lo, hi)) = pi else {
        return (
            Verdict::CannotTell,
            no_interval("no prediction interval", mean, paper, tol),
        );
    };
    let why = interval_why("one run's ", mean, (lo, hi), paper, tol);
    if paper < lo - band || paper > hi + band {
        (Verdict::Differs, why)
    } else {
        (Verdict::Consistent, why)
    }
}

/// Percent of `paper` that `x` lies from it.
fn relative(x: f64, paper: f64) -> f64 {
    100.0 * (x - paper) / paper.abs()
}

/// "one realisation, no interval (mean -42 %, tolerance 10 %)".
fn no_interval(what: &str, mean: f64, paper: f64, tol: f64) -> String {
    format!(
        "one realisation, {what} (mean {:+.0} %, tolerance {:.0} %)",
        relative(mean, paper),
        100.0 * tol
    )
}

/// "mean -42 %, one run's 95 % interval -60 to -20 %, tolerance 10 %".
fn interval_why(tag: &str, mean: f64, (lo, hi): (f64, f64), paper: f64, tol: f64) -> String {
    format!(
        "mean {:+.0} %, {tag}{} interval {:+.0} to {:+.0} %, tolerance {:.0} %",
        relative(mean, paper),
        level_text(),
        relative(lo, paper),
        relative(hi, paper),
        100.0 * tol
    )
}

/// A bootstrapped quantity that may be undefined (no H_c in the range, no crossing) against
/// a reference: with one realisation, cannot tell; defined in at most 2.5 % of the
/// resamples, differs (`none` says what ours is instead); in less than 97.5 %, cannot tell;
/// else `judge` on its interval (a law's value) or `judge_single` on its prediction interval
/// (a single published run). The comparison table, the sensitivity study's targets and the
/// impact laws all judge this way.
pub fn judge_boot_as(
    b: &Boot,
    reference: Reference,
    paper: f64,
    tol: f64,
    none: &str,
) -> (Verdict, String) {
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
        match reference {
            Reference::SingleRun => judge_single(e, b.pi, paper, tol),
            _ => judge(e, b.ci, paper, tol),
        }
    }
}

/// `judge_boot_as` against a law's value or an average (the mean's interval).
pub fn judge_boot(b: &Boot, paper: f64, tol: f64, none: &str) -> (Verdict, String) {
    judge_boot_as(b, Reference::Mean, paper, tol, none)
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
            let why = format!(
                "Spearman {e:+.2}, {} interval {lo:+.2} to {hi:+.2}",
                level_text()
            );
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
        let (lo, hi) = b.percentile.unwrap();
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
        // Interval 9.74 to 10.66. Equivalence: the whole interval within 10 % of the
        // reference. Against 10 (band 9 to 11) it is; against 11.5 (band 10.35 to 12.65) its
        // lower part is not, and 11.5 is inside the interval widened by 1.15 (to 11.81): the
        // mean is 1.3 from 11.5, under twice the tolerance, and no longer "agrees".
        assert_eq!(judge(s.mean, s.ci, 10.0, 0.10).0, Verdict::Agrees);
        assert_eq!(judge(s.mean, s.ci, 11.5, 0.10).0, Verdict::CannotTell);
        assert_eq!(judge(s.mean, s.ci, 10.9, 0.10).0, Verdict::CannotTell);
        assert_eq!(judge(s.mean, s.ci, 10.4, 0.05).0, Verdict::CannotTell);
        assert_eq!(judge(s.mean, s.ci, 13.0, 0.10).0, Verdict::Differs);
        assert_eq!(judge(s.mean, s.ci, 8.5, 0.10).0, Verdict::Differs);
        // A tolerance of 2 %: the interval (half-width 0.46) is wider than the band (0.2).
        assert_eq!(judge(s.mean, s.ci, 10.0, 0.02).0, Verdict::CannotTell);
        assert_eq!(judge(s.mean, None, 10.0, 0.10).0, Verdict::CannotTell);
        let b = |lo: f64, hi: f64| Boot {
            estimate: Some(0.5 * (lo + hi)),
            ci: Some((lo, hi)),
            defined: 1.0,
            resamples: 10,
            ..Boot::default()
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
            pi: (defined > 0.0).then_some((1.5, 2.5)),
            defined,
            resamples,
            ..Boot::default()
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
        // The same value twice (a bare plate's copies): said so, not "two values".
        let same = Stat::of_positive(&[13.48, 13.48]).unwrap().text(2);
        assert!(
            same.contains("N = 2, all the same: nothing random"),
            "{same}"
        );
        assert!(!same.contains("only"), "{same}");
    }

    #[test]
    fn a_single_run_is_set_against_where_one_realisation_falls() {
        // The case: nine draws of the 0.8 cm peak (kN) with a heavy tail. The mean's
        // interval does not hold the paper's single run, 6.73 kN; one run's does.
        let v = [3.73, 7.56, 3.88, 4.40, 5.10, 4.05, 6.20, 4.70, 5.48];
        let st = Stat::of_positive(&v).unwrap();
        let (lo, hi) = st.ci.unwrap();
        assert!(hi < 6.73, "{st:?}");
        let (plo, phi) = st.pi.unwrap();
        assert!(plo < lo && phi > 6.73, "{st:?}");
        assert_ne!(judge(st.mean, st.ci, 6.73, 0.10).0, Verdict::Agrees);
        assert_eq!(
            judge_single(st.mean, st.pi, 6.73, 0.10).0,
            Verdict::Consistent
        );
        assert_eq!(judge_single(st.mean, st.pi, 20.0, 0.10).0, Verdict::Differs);
        assert_eq!(
            judge_single(st.mean, None, 6.73, 0.10).0,
            Verdict::CannotTell
        );
        // The linear prediction interval: mean -+ t(8) sd sqrt(1 + 1/9).
        let lin = Stat::of(&v).unwrap();
        let (a, b) = lin.pi.unwrap();
        let h = t_quantile(0.975, 8.0) * lin.sd.unwrap() * (1.0 + 1.0 / 9.0f64).sqrt();
        assert!((a - (lin.mean - h)).abs() < 1e-12 && (b - (lin.mean + h)).abs() < 1e-12);
        // A deterministic case (the bare plate): the interval is the value itself.
        let p0 = Stat::of_positive(&[13_480.0, 13_480.0, 13_480.0]).unwrap();
        assert_eq!(p0.pi, Some((13_480.0, 13_480.0)));
        assert_eq!(
            judge_single(p0.mean, p0.pi, 13_460.0, 0.02).0,
            Verdict::Consistent
        );
    }

    #[test]
    fn the_calibrated_bootstrap_of_one_mean_is_its_student_interval() {
        // One group of three: the jackknife gives the whole spread to it, the degrees of
        // freedom are 2, and the interval is the mean -+ t(2) s / sqrt(3) up to the Monte
        // Carlo error of the resamples' spread (2000 of them: about 3 %). The percentile
        // interval is far narrower (the 2.7x).
        let v = vec![vec![3.73, 7.56, 3.88]];
        let mean = |g: &[Vec<f64>]| vec![Some(g[0].iter().sum::<f64>() / g[0].len() as f64)];
        let b = bootstrap(&v, 1, 11, mean)[0];
        let st = Stat::of(&v[0]).unwrap();
        let (lo, hi) = b.ci.unwrap();
        let (slo, shi) = st.ci.unwrap();
        assert!((b.df - 2.0).abs() < 1e-9, "{b:?}");
        assert!(((hi - lo) / (shi - slo) - 1.0).abs() < 0.06, "{b:?} {st:?}");
        let (plo, phi) = b.percentile.unwrap();
        assert!((phi - plo) < 0.5 * (hi - lo), "{b:?}");
        // Its one-run interval is the Student prediction interval.
        let (a, c) = b.pi.unwrap();
        let (sa, sc) = st.pi.unwrap();
        assert!(((c - a) / (sc - sa) - 1.0).abs() < 0.06, "{b:?} {st:?}");
    }

    #[test]
    fn a_statistic_over_many_cases_gets_their_degrees_of_freedom() {
        // The mean over 10 groups of 3 equally spread values: df about 10 x 2 = 20.
        let g: Vec<Vec<f64>> = (0..10)
            .map(|k| vec![k as f64 - 1.0, k as f64, k as f64 + 1.0])
            .collect();
        let all = |g: &[Vec<f64>]| {
            let n: usize = g.iter().map(|x| x.len()).sum();
            vec![Some(g.iter().flatten().sum::<f64>() / n as f64)]
        };
        let b = bootstrap(&g, 1, 5, all)[0];
        assert!((b.df - 20.0).abs() < 1e-6, "{b:?}");
        // One group carries all the spread: df falls to its own 2.
        let mut g2 = g.clone();
        for x in g2.iter_mut().skip(1) {
            *x = vec![x[1]; 3];
        }
        let b2 = bootstrap(&g2, 1, 5, all)[0];
        assert!((b2.df - 2.0).abs() < 1e-6, "{b2:?}");
    }
}
