//! The impact-laws study's intervals in synthetic studies: the built-in study's own cases
//! (`sandbag study impact-laws`, its 17 drops), each drop's depth, stopping time, fitted drag
//! (d1, k) and crater width set by power laws shaped like what sandbag measured, times
//! (1 + r), r drawn from the residuals of that quantity over the real study's realisations
//! (the pool's `law_*` groups, `tools/residual_pool.py --laws`). Each synthetic study is
//! analysed by the study's own code (`impact_laws::law_boots`), and an interval covers when
//! it holds the statistic of the true case means.
//!
//! The truth (nothing here is fitted to the real drops; the shapes only make the design
//! points fall where the real ones did):
//! - depth: Uehara et al.'s law with mu = 0.41 on rho_g = 1566 kg/m^3, times (D/d over the
//!   paper's 11.1)^0.3 (the depth still growing with the grains' ratio, as ours does), so
//!   that the size exponent at fixed grains is about 0.97 and at matched D/d the law's 2/3;
//! - stopping time 72 ms (D / 5 cm)^(1/2) (rho_p / 4584)^0.3, independent of v0 (Goldman &
//!   Umbanhowar);
//! - d1 and k: the exponents our fits gave (d1 ~ rho_p^0.92 D^1.49 v0^0.23, k ~ rho_p^0.58
//!   D^2 v0^-0.26);
//! - the crater's width 12 cm (rho_p D^3 H over the paper's impact's)^(1/4).

use super::{Held, Pool, holds};
use crate::setup::scenario::Scenario;
use crate::study::impact_laws::{LAW_STATISTICS, LawRun, law_boots, uehara_depth};
use crate::study::stats::Boot;
use rand::SeedableRng;
use rand_pcg::Pcg64;

/// The statistics the impact-laws rows judge, by their index in `LAW_STATISTICS`, each with
/// the t-calibrated bootstrap the rows read; the first four also with the percentile
/// bootstrap the rows read before 2026-12-24.
const JUDGED: [usize; 13] = [0, 1, 2, 4, 6, 7, 8, 10, 11, 12, 13, 14, 15];
const WITH_PERCENTILE: [usize; 4] = [0, 1, 2, 4];

/// The rows this module adds to the coverage table, in its order.
pub(super) fn statistics() -> Vec<(&'static str, &'static str)> {
    let mut v: Vec<(&'static str, &'static str)> = WITH_PERCENTILE
        .iter()
        .map(|&k| {
            (
                LAW_STATISTICS[k],
                "impact laws, percentile bootstrap (before): of the true means",
            )
        })
        .collect();
    v.extend(JUDGED.iter().map(|&k| {
        (
            LAW_STATISTICS[k],
            "impact laws, t-calibrated bootstrap (used): of the true means",
        )
    }));
    v
}

const RHO_G: f64 = 1566.0;
const MU: f64 = 0.41;
const G: f64 = 9.81;
/// The paper's projectile's D/d on the paper's grains (5 cm on 4-5 mm).
const RATIO_REF: f64 = 0.05 / 0.0045;
/// The paper's impact's rho_p D^3 H (kg/m^3 m^4), the crater width's scale.
const CRATER_REF: f64 = 4584.0 * 1.25e-4 * 1.66;

/// The pool's quantities, the real study's realisations of each.
const QUANTITIES: [&str; 5] = [
    "law_depth_m",
    "law_stop_time_s",
    "law_d1_m",
    "law_k_n_m",
    "law_crater_diameter_m",
];

/// A drop of the built-in study's case `s` as its truth: (depth, stop, d1, k, crater).
fn truth(s: &Scenario) -> (LawRun, [f64; 5]) {
    let d = s.projectile.diameter;
    let rho_p = s.projectile.mass / (std::f64::consts::PI / 6.0 * d.powi(3));
    let grain = 0.5 * (s.particles.diameter_min + s.particles.diameter_max);
    let v0 = (s.projectile.speed.powi(2) + 2.0 * G * s.projectile.release_height).sqrt();
    let h = v0 * v0 / (2.0 * G);
    let depth = uehara_depth(MU, rho_p, RHO_G, d, h) * (d / grain / RATIO_REF).powf(0.3);
    let (rp, dd, vv) = (rho_p / 4584.0, d / 0.05, v0 / 5.56);
    let values = [
        depth,
        0.072 * dd.sqrt() * rp.powf(0.3),
        0.047 * rp.powf(0.92) * dd.powf(1.49) * vv.powf(0.23),
        98.0 * rp.powf(0.58) * dd.powi(2) * vv.powf(-0.26),
        0.12 * (rho_p * d.powi(3) * (h + depth) / CRATER_REF).powf(0.25),
    ];
    let run = LawRun {
        case: 0,
        realisation: 0,
        bed_thickness_m: s.bed.thickness,
        bed_density: RHO_G,
        deposition_friction: s.bed.deposition_friction,
        projectile_density: rho_p,
        projectile_diameter_m: d,
        projectile_mass_kg: s.projectile.mass,
        grain_diameter_m: grain,
        container_radius_m: s.container.radius,
        release_height_m: s.projectile.release_height,
        release_speed_m_s: s.projectile.speed,
        impact_speed_m_s: v0,
        drop_height_m: h,
        depth_m: depth,
        total_drop_m: h + depth,
        stop_time_s: values[1],
        d1_m: Some(values[2]),
        k_n_m: Some(values[3]),
        crater_diameter_m: Some(values[4]),
        reached_plate: false,
    };
    (run, values)
}

/// The built-in study's cases as truths, one per point of its sweep.
pub(super) struct Design {
    cases: Vec<(LawRun, [f64; 5])>,
    /// Where the noise comes from (`noise`).
    pool: Pool,
    /// The statistics of the true case means (`LAW_STATISTICS`' order).
    truth: Vec<Option<f64>>,
}

/// The pool that gives the laws' noise: `pool` where it holds the `law_*` groups, else the
/// built-in one (a user's pool from a thickness study has none).
fn noise(pool: &Pool) -> Pool {
    if QUANTITIES.iter().all(|q| pool.has(q)) {
        pool.clone()
    } else {
        Pool::builtin()
    }
}

impl Design {
    pub(super) fn new(pool: &Pool) -> Design {
        let (spec, dir) = crate::study::spec::StudySpec::load("impact-laws")
            .expect("the built-in impact-laws study loads");
        let mut spec = spec;
        spec.set_realisations("1").expect("one realisation");
        let cases: Vec<(LawRun, [f64; 5])> = spec
            .expand(&dir)
            .expect("the built-in impact-laws study expands")
            .iter()
            .map(|c| {
                let (mut r, v) = truth(&c.scenario);
                r.case = c.point;
                (r, v)
            })
            .collect();
        let pool = noise(pool);
        let exact: Vec<LawRun> = cases
            .iter()
            .map(|(r, v)| drawn(r, v, 0, |q, x| pool.mean(q, r.bed_thickness_m, x)))
            .collect();
        let truth = law_boots(&exact)
            .map(|(_, _, b)| b.iter().map(|b| b.estimate).collect())
            .unwrap_or_else(|| vec![None; LAW_STATISTICS.len()]);
        Design { cases, pool, truth }
    }

    /// One synthetic study of `n` realisations per case: which intervals held their truths.
    pub(super) fn one_draw(&self, n: usize, seed: u64) -> Held {
        let pool = &self.pool;
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x1a75);
        let mut runs = Vec::with_capacity(self.cases.len() * n);
        for (r, v) in &self.cases {
            for j in 0..n {
                runs.push(drawn(r, v, j, |q, x| {
                    pool.draw(q, r.bed_thickness_m, x, &mut rng)
                }));
            }
        }
        let boots: Vec<Boot> = law_boots(&runs)
            .map(|(_, _, b)| b)
            .unwrap_or_else(|| vec![Boot::default(); LAW_STATISTICS.len()]);
        let mut held: Held = WITH_PERCENTILE
            .iter()
            .map(|&k| holds(boots[k].percentile, self.truth[k]))
            .collect();
        held.extend(JUDGED.iter().map(|&k| holds(boots[k].ci, self.truth[k])));
        held
    }
}

/// Realisation `j` of a case, each quantity `value(quantity, truth)`.
fn drawn(r: &LawRun, v: &[f64; 5], j: usize, mut value: impl FnMut(&str, f64) -> f64) -> LawRun {
    let mut x = r.clone();
    x.realisation = j;
    x.depth_m = value(QUANTITIES[0], v[0]);
    x.total_drop_m = x.drop_height_m + x.depth_m;
    x.stop_time_s = value(QUANTITIES[1], v[1]);
    x.d1_m = Some(value(QUANTITIES[2], v[2]));
    x.k_n_m = Some(value(QUANTITIES[3], v[3]));
    x.crater_diameter_m = Some(value(QUANTITIES[4], v[4]));
    x
}
