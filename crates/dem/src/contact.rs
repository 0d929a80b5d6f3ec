//! The paper's contact law (eqs. 1-3) as a pure function of one contact's geometry, relative
//! motion and tangential history. Particle pairs, walls and the large body all call it: a wall
//! is the other body with infinite radius (R* = R), as LAMMPS GRANULAR does.

use crate::material::ContactLaw;
use glam::DVec3;

/// What one contact exerts on body A (the other body receives the opposite force).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForce {
    /// Total force on A (normal + tangential), N.
    pub force: DVec3,
    /// n x F_t (N): the torque on a body whose centre is at distance L from the contact point
    /// along -n (A) or +n (B) is L (n x F_t) for both bodies, so one vector serves both.
    pub lever: DVec3,
    /// |F_n| >= 0, N.
    pub normal: f64,
}

/// Evaluate eqs. (1)-(3) for one contact.
///
/// - `delta` > 0: overlap; `n`: unit normal from A to B; `v_rel`: velocity of A's contact
///   point relative to B's (so `v_rel . n` = d(delta)/dt).
/// - `hist`: the accumulated tangential displacement x_s of eq. (2), in A's frame (F_t on A =
///   -K_s sqrt(delta) x_s). It is turned into the current tangent plane with its length kept,
///   incremented by the tangential slip of this step, and truncated when the contact slides so
///   that the spring holds exactly mu F_n.
#[inline(always)]
pub fn hertz_mindlin(
    law: &ContactLaw,
    sqrt_r_star: f64,
    delta: f64,
    n: DVec3,
    v_rel: DVec3,
    hist: &mut DVec3,
    dt: f64,
) -> ContactForce {
    let sd = delta.sqrt();
    let vn = v_rel.dot(n);
    // eq. (1): F_n = K_n x^{3/2} + A K_n x^{1/2} dx/dt, never attractive.
    let kn_sd = law.kn_coef * sqrt_r_star * sd;
    let fn_ = (kn_sd * (delta + law.damping * vn)).max(0.0);

    // Tangential history: project onto the tangent plane, keep its length.
    let h_old = *hist;
    let mut h = h_old - h_old.dot(n) * n;
    let old2 = h_old.length_squared();
    let new2 = h.length_squared();
    if new2 > 0.0 && new2 != old2 {
        h *= (old2 / new2).sqrt();
    }
    let vt = v_rel - vn * n;
    h += vt * dt;
    // eq. (2): F_s* = K_s x_n^{1/2} x_s; eq. (3): |F_s| <= mu F_n.
    let ks_sd = law.ks_coef * sqrt_r_star * sd;
    let mut ft = -ks_sd * h;
    let fmax = law.friction * fn_;
    let ft2 = ft.length_squared();
    // ft2 > fmax^2 >= 0 implies ft2 > 0. Scaling the spring by the same factor as the force
    // keeps F_t = -K_s x^{1/2} x_s with |F_t| = mu F_n.
    if ft2 > fmax * fmax {
        let s = fmax / ft2.sqrt();
        ft *= s;
        h *= s;
    }
    *hist = h;
    ContactForce {
        force: ft - fn_ * n,
        lever: n.cross(ft),
        normal: fn_,
    }
}

/// Elastic energy stored in one contact (J): the Hertz part 2/5 K_n delta^{5/2} plus the
/// tangential spring 1/2 K_s sqrt(delta) |x_s|^2.
pub fn contact_energy(law: &ContactLaw, sqrt_r_star: f64, delta: f64, hist: DVec3) -> f64 {
    if delta <= 0.0 {
        return 0.0;
    }
    let sd = delta.sqrt();
    0.4 * law.kn_coef * sqrt_r_star * delta * delta * sd
        + 0.5 * law.ks_coef * sqrt_r_star * sd * hist.length_squared()
}
