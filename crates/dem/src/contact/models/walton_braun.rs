//! Walton & Braun's (J. Rheol. 30, 949, 1986) elastic-plastic normal force: loading along a
//! spring k1, unloading and reloading along a stiffer one k2 from the largest overlap
//! reached, x_max, kept per contact (LIGGGHTS `model hooke/hysteresis`'s form):
//!
//!   F = k1 x_max - k2 (x_max - x), clamped at 0,
//!
//! so that a contact loaded to x_max stores 1/2 k1^2 x_max^2 / k2 of the 1/2 k1 x_max^2 put in:
//! two bodies meeting head-on rebound with e = sqrt(k1 / k2) at every speed, with no damping.
//! The model is set by that restitution (k2 = k1 / e^2) and by where k1 sits on Hertz's curve:
//! k1 = 4/3 E* R* sqrt(eps), the linear force equal to Hertz's at the overlap eps R*, so that
//! one parameter serves every contact (grain pairs, walls, a projectile) as Hertz's E* does.
//! The tangential spring is Mindlin's at that overlap, k_t = 8 G* R* sqrt(eps).

use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Elastic, Model, NormalKernel, NormalModel, Param, Touch};
use crate::error::DemError;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WaltonBraun {
    /// e = sqrt(k1 / k2).
    pub restitution: f64,
    /// eps: the relative overlap x / R* where k1's force meets Hertz's.
    pub strain: f64,
}

impl WaltonBraun {
    /// k1 R*-free: k1 = this times R*.
    fn k1_per_r<R: Real>(&self, e: &Elastic) -> R {
        R::splat(e.kn * self.strain.sqrt())
    }
    /// 1 - k1/k2 = 1 - e^2: where unloading from x_max reaches zero force, x_0 = x_max (1 - e^2).
    fn set(&self) -> f64 {
        1.0 - self.restitution * self.restitution
    }
}

impl Model for WaltonBraun {
    const KEY: &'static str = "walton-braun";
    const ABOUT: &'static str = "elastic-plastic (Walton & Braun 1986): loading k1, unloading k2 = k1/e^2 from the largest overlap kept per contact; e = sqrt(k1/k2) undamped";
    const PARAMS: &'static [Param] = &[
        Param {
            name: "plastic_restitution",
            unit: "",
            about: "Walton & Braun's restitution sqrt(k1/k2) with no damping (the damping calibrated to material.restitution adds nothing where this is at most it)",
            default: 0.8,
            min: 0.01,
            max: 1.0,
            expected: "must lie in [0.01, 1]",
        },
        Param {
            name: "plastic_strain",
            unit: "",
            about: "Walton & Braun's loading spring k1 = 4/3 E* R* sqrt(eps): its force equals Hertz's at the overlap eps R* (0.05: the paper's bare-plate peak as Hertz's, 13.47 against 13.48 kN)",
            default: 0.05,
            min: 1e-8,
            max: 1.0,
            expected: "must lie in [1e-8, 1]",
        },
    ];
    fn from_params(values: &[f64]) -> Option<Result<Self, DemError>> {
        let at = |k: usize| values.get(k).copied().unwrap_or(Self::PARAMS[k].default);
        let m = Self {
            restitution: at(0),
            strain: at(1),
        };
        Some(m.check().map(|_| m))
    }
    fn check(&self) -> Result<(), DemError> {
        Self::PARAMS[0].check(self.restitution)?;
        Self::PARAMS[1].check(self.strain)?;
        Ok(())
    }
    fn describe(&self) -> String {
        format!(
            "Walton-Braun normal force, e = sqrt(k1/k2) = {}, k1 = 4/3 E* R* sqrt({})",
            self.restitution, self.strain
        )
    }
}

impl NormalModel for WaltonBraun {
    /// Its own: the largest overlap it keeps per contact shapes the kernels' data.
    type Kernel = Self;
    fn kernel(&self) -> Self {
        *self
    }
    /// Virgin loading: 1/2 k1 x^2.
    fn energy(&self, e: &Elastic, sqrt_r_star: f64, delta: f64) -> f64 {
        let k1 = e.kn * self.strain.sqrt() * sqrt_r_star * sqrt_r_star;
        0.5 * k1 * delta * delta
    }
    /// On the unloading branch from x_max: 1/2 k2 (x - x_0)^2.
    fn energy_kept(&self, e: &Elastic, sqrt_r_star: f64, delta: f64, h: glam::DVec3) -> f64 {
        let k1 = e.kn * self.strain.sqrt() * sqrt_r_star * sqrt_r_star;
        let k2 = k1 / (self.restitution * self.restitution);
        let x0 = h.x.max(delta) * self.set();
        let u = (delta - x0).max(0.0);
        0.5 * k2 * u * u
    }
    fn undamped_restitution(&self) -> Option<f64> {
        Some(self.restitution)
    }
}

impl NormalKernel for WaltonBraun {
    const HISTORY: bool = true;
    /// The loading spring (a contact that has not yet been unloaded).
    #[inline(always)]
    fn stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, _: R) -> R {
        self.k1_per_r::<R>(e) * t.sqrt_r_star * t.sqrt_r_star
    }
    /// x_max in `h.x`, raised to the overlap; the secant F / x of the branch the contact is on.
    #[inline(always)]
    fn stiffness_kept<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R, h: &mut V3<R>) -> R {
        let k1 = self.stiffness(e, t, sd);
        let x_max = R::select(t.delta.gt(h.x), t.delta, h.x);
        h.x = x_max;
        let k2 = k1 / R::splat(self.restitution * self.restitution);
        // F = k1 x_max - k2 (x_max - x) = k2 (x - x_0), x_0 = x_max (1 - e^2).
        let f = (k2 * (t.delta - x_max * R::splat(self.set()))).max0();
        f / t.delta
    }
    #[inline(always)]
    fn tangential_stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, _: R) -> R {
        R::splat(e.ks * self.strain.sqrt()) * t.sqrt_r_star * t.sqrt_r_star
    }
    /// Loading from x_max to x_max': 1/2 k1 (x_max'^2 - x_max^2) put in, 1/2 k1 e^2 (...) of it
    /// stored.
    #[inline(always)]
    fn hysteresis<R: Real>(&self, e: &Elastic, t: &Touch<R>, before: V3<R>, after: V3<R>) -> R {
        let k1 = self.stiffness(e, t, R::splat(0.0));
        R::splat(0.5 * self.set()) * k1 * (after.x * after.x - before.x * before.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Normal;
    use crate::material::{Material, ShearForm};
    use crate::restitution::collide_pair;
    use crate::world::WorldConfig;

    /// Two glass grains meeting head-on with no damping rebound with e = sqrt(k1/k2) at every
    /// speed and every e, whatever eps (which sets the contact's duration, not its losses).
    #[test]
    fn the_rebound_is_sqrt_k1_over_k2() {
        let m = Material::paper_glass();
        let dt = crate::timestep::time_step(2.0e-3, &m, 0.2).unwrap() / 10.0;
        for (e, strain) in [(0.3, 0.005), (0.6, 1e-3), (0.95, 0.02)] {
            let mut cfg =
                WorldConfig::new(m, ShearForm::Mindlin, 0.0, 0.5, dt, 1e-3, glam::DVec3::ZERO);
            cfg.models.normal = Normal::WaltonBraun(WaltonBraun {
                restitution: e,
                strain,
            });
            for v in [0.1, 1.0, 10.0] {
                let c = collide_pair(&cfg, 2.25e-3, 2.25e-3, v).unwrap();
                eprintln!("e = {e}, eps = {strain}, v = {v} m/s: {}", c.restitution);
                assert!(
                    (c.restitution - e).abs() < 2e-3 * e,
                    "e = {e}, eps = {strain}, v = {v}: {}",
                    c.restitution
                );
            }
        }
    }

    /// The force's two branches: k1 x while loading, k2 (x - x_max (1 - e^2)) after, zero
    /// below x_0, the largest overlap kept.
    #[test]
    fn loading_and_unloading_follow_their_springs() {
        let wb = WaltonBraun {
            restitution: 0.5,
            strain: 0.01,
        };
        let el = Elastic { kn: 4e9, ks: 3e9 };
        let srs: f64 = 1e-3_f64.sqrt();
        let k1 = 4e9 * 0.1 * 1e-3;
        let k2 = k1 / 0.25;
        let touch = |delta: f64| Touch {
            delta,
            n: V3::zero(),
            sqrt_r_star: srs,
            v_rel: V3::zero(),
            w_rel: V3::zero(),
            m_star: 1.0,
        };
        let mut h = V3::<f64>::zero();
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let cases: [(f64, f64, f64); 6] = [
            (1e-6, k1 * 1e-6, 1e-6),
            (2e-6, k1 * 2e-6, 2e-6),
            (1.8e-6, k2 * (1.8e-6 - 2e-6 * 0.75), 2e-6),
            (1.4e-6, 0.0, 2e-6),
            (1.9e-6, k2 * (1.9e-6 - 2e-6 * 0.75), 2e-6),
            (2.5e-6, k1 * 2.5e-6, 2.5e-6),
        ];
        for (x, want, x_max) in cases {
            let t = touch(x);
            let k = wb.stiffness_kept(&el, &t, x.sqrt(), &mut h);
            assert!(
                (want == 0.0 && k == 0.0) || rel(k * x, want) < 1e-12,
                "x = {x:e}: F = {:e}, want {want:e}",
                k * x
            );
            assert_eq!(h.x, x_max);
        }
    }
}
