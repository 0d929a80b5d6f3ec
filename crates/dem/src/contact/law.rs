//! The contact law, written once, generic over the number type (`lanes::Real`: one contact,
//! eight, sixteen) and over its sub-models (static dispatch: each combination is compiled on
//! its own, the default one to the code the paper's law alone gave):
//!
//! - normal: Hertz, F = K_n x^{3/2} with K_n = 4/3 E* sqrt(R*) (eqs. 1, 4);
//! - damping (`NormalDamping`): the paper's Brilliantov form A K_n x^{1/2} dx/dt (eq. 1), or
//!   the Tsuji form of LIGGGHTS `model hertz`, whose restitution does not depend on speed;
//! - tangential: a Mindlin spring K_s x^{1/2} x_s with K_s = 8 G* sqrt(R*) (eqs. 2, 5) and a
//!   Coulomb cap mu F_n (eq. 3);
//! - rolling resistance (`RollingModel`): none (the paper), LIGGGHTS' elastic-plastic spring
//!   `epsd2`, or a constant torque (LIGGGHTS `cdt`).
//!
//! Adding a sub-model: a type implementing `NormalDamping` or `RollingModel` here, a variant of
//! `Damping` or `Rolling` in `contact/mod.rs` and its arm in `dispatch!` there.

use super::lanes::{Real, V3};

/// One contact, or one group of lanes, as the law reads it.
#[derive(Clone, Copy)]
pub struct Touch<R> {
    /// Overlap x_n > 0 (m).
    pub delta: R,
    /// Unit normal from A to B.
    pub n: V3<R>,
    /// sqrt(R*) (R* = R for a wall).
    pub sqrt_r_star: R,
    /// Velocity of A's contact point relative to B's (so `v_rel . n` = dx_n/dt).
    pub v_rel: V3<R>,
    /// omega_A - omega_B (read by rolling resistance only).
    pub w_rel: V3<R>,
    /// m* = m_A m_B / (m_A + m_B) (read by the Tsuji damping only).
    pub m_star: R,
}

/// The contact's history.
#[derive(Clone, Copy)]
pub struct Springs<R> {
    /// The accumulated tangential displacement x_s of eq. (2), in A's frame (F_t on A =
    /// -K_s x^{1/2} x_s).
    pub tangential: V3<R>,
    /// The rolling spring's torque on B (`epsd2` only; A receives its opposite).
    pub rolling: V3<R>,
}

/// What the contact exerts.
#[derive(Clone, Copy)]
pub struct Exerted<R> {
    /// Total force on A (normal + tangential); B receives the opposite.
    pub force: V3<R>,
    /// n x F_t: the torque of F_t about a centre at distance L along -n (A) or +n (B) is
    /// L (n x F_t) for both bodies.
    pub lever: V3<R>,
    /// The rolling-resistance torque on A; B receives its opposite.
    pub roll: V3<R>,
    /// |F_n| >= 0.
    pub normal: R,
}

/// How the normal force is damped (and, for Tsuji, the sticking tangential force too).
pub trait NormalDamping: Copy {
    /// Whether `Touch::m_star` is read.
    const NEEDS_MASS: bool;
    /// This sub-model with the parameters of `d`, if `d` is of this kind.
    fn of(d: &super::Damping) -> Option<Self>;
    /// F_n before the clamp at zero, from kn_sd = K_n x^{1/2}.
    fn normal<R: Real>(&self, kn_coef: f64, t: &Touch<R>, kn_sd: R, sd: R, vn: R) -> R;
    /// The tangential force of a sticking contact, from the spring's alone.
    fn sticking<R: Real>(&self, ft: V3<R>, _ks_sd: R, _t: &Touch<R>, _vt: V3<R>) -> V3<R> {
        ft
    }
}

/// The paper's eq. (1): F_n = K_n x^{3/2} + A K_n x^{1/2} dx/dt (Brilliantov et al. 1996 with
/// A = 1.5 A' of their and MercuryDPM's convention). No tangential damping (eqs. 2-3).
#[derive(Clone, Copy, Debug)]
pub struct Brilliantov {
    /// A (s).
    pub a: f64,
}

impl NormalDamping for Brilliantov {
    const NEEDS_MASS: bool = false;
    fn of(d: &super::Damping) -> Option<Self> {
        match *d {
            super::Damping::Brilliantov { a } => Some(Self { a }),
            _ => None,
        }
    }
    #[inline(always)]
    fn normal<R: Real>(&self, _kn: f64, t: &Touch<R>, kn_sd: R, _sd: R, vn: R) -> R {
        kn_sd * (t.delta + R::splat(self.a) * vn)
    }
}

/// LIGGGHTS `model hertz` (Tsuji et al. 1992 with the coefficients of Antypov & Elliott):
/// F_n = K_n x^{3/2} + gamma_n dx/dt, gamma_n = 2 sqrt(5/6) |beta| sqrt(S_n m*) with
/// S_n = 2 E* sqrt(R* x) = 1.5 K_n x^{1/2}, i.e. gamma_n = sqrt(5) |beta| sqrt(K_n m*) x^{1/4};
/// beta = ln e / sqrt(ln^2 e + pi^2). The restitution is e at every speed. A sticking contact's
/// tangential force gets -gamma_t v_t with gamma_t = 2 sqrt(5/6) |beta| sqrt(S_t m*),
/// S_t = K_s x^{1/2} (LIGGGHTS `tangential history`, whose damping acts only while sticking).
#[derive(Clone, Copy, Debug)]
pub struct Tsuji {
    /// |beta|.
    pub beta: f64,
}

impl Tsuji {
    pub fn of_restitution(e: f64) -> Self {
        let l = e.ln();
        Self {
            beta: (l / (l * l + std::f64::consts::PI.powi(2)).sqrt()).abs(),
        }
    }
}

impl NormalDamping for Tsuji {
    const NEEDS_MASS: bool = true;
    fn of(d: &super::Damping) -> Option<Self> {
        match *d {
            super::Damping::Tsuji { beta, .. } => Some(Self { beta }),
            _ => None,
        }
    }
    #[inline(always)]
    fn normal<R: Real>(&self, kn_coef: f64, t: &Touch<R>, kn_sd: R, sd: R, vn: R) -> R {
        let gamma = R::splat(5f64.sqrt() * self.beta)
            * (R::splat(kn_coef) * t.sqrt_r_star * t.m_star).sqrt()
            * sd.sqrt();
        kn_sd * t.delta + gamma * vn
    }
    #[inline(always)]
    fn sticking<R: Real>(&self, ft: V3<R>, ks_sd: R, t: &Touch<R>, vt: V3<R>) -> V3<R> {
        let gamma = R::splat(2.0 * (5.0f64 / 6.0).sqrt() * self.beta) * (ks_sd * t.m_star).sqrt();
        ft.sub(vt.scale(gamma))
    }
}

/// A torque resisting the relative rolling of the two bodies.
pub trait RollingModel: Copy {
    /// Whether it exerts any torque (else `roll` is zero and need not be added anywhere).
    const ACTIVE: bool = true;
    /// Whether it keeps a spring per contact (`Springs::rolling`).
    const HISTORY: bool;
    /// This sub-model with the parameters of `r`, if `r` is of this kind.
    fn of(r: &super::Rolling) -> Option<Self>;
    /// The torque on A, from the normal force `fn_`, K_s x^{1/2} (`ks_sd`) and the rolling
    /// part of the relative rotation; updates the spring.
    fn torque<R: Real>(&self, t: &Touch<R>, fn_: R, ks_sd: R, dt: R, spring: &mut V3<R>) -> V3<R>;
}

/// No rolling resistance (the paper).
#[derive(Clone, Copy, Debug)]
pub struct NoRolling;

impl RollingModel for NoRolling {
    const ACTIVE: bool = false;
    const HISTORY: bool = false;
    fn of(r: &super::Rolling) -> Option<Self> {
        matches!(r, super::Rolling::None).then_some(Self)
    }
    #[inline(always)]
    fn torque<R: Real>(&self, _: &Touch<R>, _: R, _: R, _: R, _: &mut V3<R>) -> V3<R> {
        V3::zero()
    }
}

/// The rolling part of omega_A - omega_B: its component along n (twisting) removed.
#[inline(always)]
fn rolling_rate<R: Real>(t: &Touch<R>) -> V3<R> {
    t.w_rel.sub(t.n.scale(t.w_rel.dot(t.n)))
}

/// LIGGGHTS `rolling_friction epsd2` (Iwashita & Oda 1998; Ai et al. 2011): a spring whose
/// torque grows by k_r (omega_rel, rolling part) dt with k_r = K_s x^{1/2} R*^2 (the
/// tangential stiffness times R*^2), capped at mu_r R* F_n (full mobilisation), no dashpot.
/// As in LIGGGHTS the stored torque is not turned with the contact.
#[derive(Clone, Copy, Debug)]
pub struct Epsd2 {
    pub mu_r: f64,
}

impl RollingModel for Epsd2 {
    const HISTORY: bool = true;
    fn of(r: &super::Rolling) -> Option<Self> {
        match *r {
            super::Rolling::Epsd2 { mu_r } => Some(Self { mu_r }),
            _ => None,
        }
    }
    #[inline(always)]
    fn torque<R: Real>(&self, t: &Touch<R>, fn_: R, ks_sd: R, dt: R, spring: &mut V3<R>) -> V3<R> {
        let r_star = t.sqrt_r_star * t.sqrt_r_star;
        let kr = ks_sd * r_star * r_star;
        let m = spring.add(rolling_rate(t).scale(kr * dt));
        let cap = R::splat(self.mu_r) * r_star * fn_;
        let m2 = m.dot(m);
        let over = m2.gt(cap * cap);
        let m = V3::select(over, m.scale(cap / m2.sqrt()), m);
        *spring = m;
        m.neg()
    }
}

/// A constant torque mu_r R* F_n against the relative rolling (LIGGGHTS `rolling_friction
/// cdt`). It has no rest state: a body at rest on it is kicked back and forth by dt.
#[derive(Clone, Copy, Debug)]
pub struct ConstantTorque {
    pub mu_r: f64,
}

impl RollingModel for ConstantTorque {
    const HISTORY: bool = false;
    fn of(r: &super::Rolling) -> Option<Self> {
        match *r {
            super::Rolling::ConstantTorque { mu_r } => Some(Self { mu_r }),
            _ => None,
        }
    }
    #[inline(always)]
    fn torque<R: Real>(&self, t: &Touch<R>, fn_: R, _: R, _: R, _: &mut V3<R>) -> V3<R> {
        let w = rolling_rate(t);
        let w2 = w.dot(w);
        let zero = R::splat(0.0);
        let size = R::splat(self.mu_r) * t.sqrt_r_star * t.sqrt_r_star * fn_;
        V3::select(w2.gt(zero), w.scale(-(size / w2.sqrt())), V3::zero())
    }
}

/// The law's constants with its sub-models as types (see `ContactLaw` for the runtime form).
#[derive(Clone, Copy, Debug)]
pub struct Coefs<D, Ro> {
    /// 4/3 E* (Pa), eq. (4).
    pub kn: f64,
    /// 8 G* (Pa), eq. (5).
    pub ks: f64,
    /// Coulomb friction coefficient mu (eq. 3).
    pub friction: f64,
    pub damping: D,
    pub rolling: Ro,
}

impl<D: NormalDamping, Ro: RollingModel> Coefs<D, Ro> {
    /// `law` with these sub-model types, if its sub-models are of these kinds.
    pub fn of(law: &super::ContactLaw) -> Option<Self> {
        Some(Self {
            kn: law.kn_coef,
            ks: law.ks_coef,
            friction: law.friction,
            damping: D::of(&law.damping)?,
            rolling: Ro::of(&law.rolling)?,
        })
    }
}

/// Eqs. (1)-(5) and the sub-models for one contact or one group of lanes.
///
/// The tangential spring is turned into the current tangent plane with its length kept,
/// incremented by this step's tangential slip (`dt`: 0 evaluates without slip), and truncated
/// when the contact slides so that it holds exactly mu F_n.
#[inline(always)]
pub fn evaluate<R: Real, D: NormalDamping, Ro: RollingModel>(
    c: &Coefs<D, Ro>,
    t: &Touch<R>,
    s: &mut Springs<R>,
    dt: R,
) -> Exerted<R> {
    let zero = R::splat(0.0);
    let n = t.n;
    let sd = t.delta.sqrt();
    let vn = t.v_rel.dot(n);
    // eq. (1): F_n = K_n x^{3/2} + damping, never attractive.
    let kn_sd = R::splat(c.kn) * t.sqrt_r_star * sd;
    let fn_ = c.damping.normal(c.kn, t, kn_sd, sd, vn).max0();

    // Tangential spring: projected onto the tangent plane, its length kept.
    let h_old = s.tangential;
    let mut h = h_old.sub(n.scale(h_old.dot(n)));
    let old2 = h_old.dot(h_old);
    let new2 = h.dot(h);
    let turn = new2.gt(zero) & new2.ne(old2);
    h = V3::select_with(turn, || h.scale((old2 / new2).sqrt()), h);
    let vt = t.v_rel.sub(n.scale(vn));
    h = h.add(vt.scale(dt));
    // eq. (2): F_s* = K_s x_n^{1/2} x_s; eq. (3): |F_s| <= mu F_n.
    let ks_sd = R::splat(c.ks) * t.sqrt_r_star * sd;
    let mut ft = h.scale(-ks_sd);
    let fmax = R::splat(c.friction) * fn_;
    let ft2 = ft.dot(ft);
    let slide = ft2.gt(fmax * fmax);
    // Most groups in a bed at rest have no sliding contact: skip the root and the division.
    // Scaling the spring by the force's factor keeps F_t = -K_s x^{1/2} x_s, |F_t| = mu F_n.
    let stuck = c.damping.sticking(ft, ks_sd, t, vt);
    if R::any(slide) {
        let f = fmax / ft2.sqrt();
        h = V3::select(slide, h.scale(f), h);
        ft = V3::select(slide, ft.scale(f), stuck);
    } else {
        ft = stuck;
    }
    s.tangential = h;
    let roll = c.rolling.torque(t, fn_, ks_sd, dt, &mut s.rolling);
    Exerted {
        force: ft.sub(n.scale(fn_)),
        lever: n.cross(ft),
        roll,
        normal: fn_,
    }
}
