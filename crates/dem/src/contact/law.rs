//! The contact law, written once, generic over the number type (`lanes::Real`: one contact,
//! eight, sixteen) and over its sub-models' kernels (static dispatch: each combination of the
//! kernels the models name is compiled on its own, the default one to the code the paper's law
//! alone gave, save the zero terms of the kernels it shares). `evaluate` composes them:
//!
//! - normal (`NormalModel`): the elastic force as a stiffness times the overlap (Hertz,
//!   K_n x^{1/2}; Hooke, k_n), the tangential spring's stiffness, the dashpot for a restitution;
//! - damping (`DampingModel`): the paper's Brilliantov form, or the Tsuji form;
//! - tangential: a spring of the normal model's stiffness with a Coulomb cap mu F_n (eqs. 2, 3);
//! - rolling resistance (`RollingModel`): none, `epsd2`, a constant torque;
//! - cohesion (`CohesionModel`): none, or an attraction while touching (SJKR).
//!
//! The models are in `models/`, one file each, listed in `models/mod.rs`. Each kernel calls
//! `TypedLaw::evaluate` and nothing else of the physics.

use super::lanes::{Real, V3};
use crate::error::DemError;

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
    /// m* = m_A m_B / (m_A + m_B) (read where `TypedLaw::NEEDS_MASS`).
    pub m_star: R,
}

/// The contact's history.
#[derive(Clone, Copy)]
pub struct Springs<R> {
    /// The accumulated tangential displacement x_s of eq. (2), in A's frame (F_t on A =
    /// -k_t x_s).
    pub tangential: V3<R>,
    /// The models' own slot (zero where no model keeps one): the rolling spring's torque on
    /// B (`epsd2`; A receives its opposite), or a normal model's history (`NormalModel::
    /// HISTORY`: an elastic-plastic spring's largest overlap in x). One slot, so a law keeps
    /// at most one of them (`ContactLaw::check`); the kernels, the neighbour lists, the walls'
    /// and the body's slots and the checkpoints carry it where `TypedLaw::MODEL_HISTORY`.
    pub model: V3<R>,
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
    /// The normal force's size along -n on A: >= 0, unless cohesion pulls.
    pub normal: R,
}

/// The energy a contact took out of the bodies' motion in one step (J), by mechanism: what
/// the energy budget sums (`World::set_energy_budget`). Zero where the step advances no
/// spring (`dt` = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Losses<R> {
    /// The normal dashpot's work, (F_n - k(x) x) v_n dt (F_n after its clamp at zero), and a
    /// sticking contact's tangential dashpot's, -F_d . v_t dt.
    pub damping: R,
    /// Sliding friction's work, mu F_n times the slip the Coulomb cap removed from the
    /// spring, (|F_s*| - mu F_n) / k_t.
    pub friction: R,
    /// The rolling torque's work on the relative rotation, -M_r . (omega_A - omega_B) dt (what
    /// its spring holds included: `RollingModel::energy`).
    pub rolling: R,
    /// What the tangential spring's energy 1/2 k_t |x_s|^2 gained with no work done, as its
    /// stiffness followed the overlap (Mindlin's k_t ~ x_n^{1/2}; zero for a constant k_t):
    /// the spring model's own non-conservation, ~1/2 |x_s|^2 (k_t(x_n) - k_t(x_n - v_n dt)).
    pub stiffening: R,
}

impl<R: Real> Losses<R> {
    pub fn zero() -> Self {
        let z = R::splat(0.0);
        Self {
            damping: z,
            friction: z,
            rolling: z,
            stiffening: z,
        }
    }
}

impl Losses<f64> {
    pub fn add(&mut self, l: &Self) {
        self.damping += l.damping;
        self.friction += l.friction;
        self.rolling += l.rolling;
        self.stiffening += l.stiffening;
    }
}

/// The two materials' elastic constants (what `ContactLaw::between` mixes), as the normal
/// model reads them: kn = 4/3 E* (Pa, eq. 4), ks = 8 G* (Pa, eq. 5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elastic {
    pub kn: f64,
    pub ks: f64,
}

/// A parameter a model declares of itself: a front end's key for it (sandbag's scenario
/// reads it as `material.<name>`), its unit and meaning, its default and the values it may
/// take. Declared once, in the model's file: the scenario's keys, their validation, `sandbag
/// show` and `docs/keys.md` come from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    pub name: &'static str,
    pub unit: &'static str,
    pub about: &'static str,
    pub default: f64,
    /// The valid range, both ends included.
    pub min: f64,
    pub max: f64,
    /// The range in words, as an error states it ("must be >= 0").
    pub expected: &'static str,
}

impl Param {
    /// `value` checked against the declared range; the error names the parameter.
    pub fn check(&self, value: f64) -> Result<f64, DemError> {
        crate::error::check(
            self.name,
            value,
            value >= self.min && value <= self.max,
            self.expected,
        )
    }
}

/// What every sub-model says of itself: the key a scenario names it by, one line about it,
/// the parameters a front end sets it by (`PARAMS`, none by default: a model set from the
/// front end's own keys), its parameters' check (naming the one that is wrong), and its
/// description with values.
pub trait Model: Copy {
    const KEY: &'static str;
    const ABOUT: &'static str;
    const PARAMS: &'static [Param] = &[];
    /// The model from its declared parameters' values (in `PARAMS`' order), checked; None
    /// for a model a front end builds from its own keys (a calibrated damping: `DampingModel::
    /// build`; Hooke's matched stiffness).
    fn from_params(_values: &[f64]) -> Option<Result<Self, DemError>> {
        None
    }
    fn check(&self) -> Result<(), DemError>;
    fn describe(&self) -> String;
}

/// How a damping model is set from a front end's keys (`DampingModel::setting`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// By one coefficient found so that a grain pair rebounds with the scenario's restitution
    /// at its calibration speed (`restitution::calibrate_damping`): `Set::Coefficient`.
    Calibrated,
    /// By the restitution itself, the model holding it at every speed: `Set::Restitution`.
    Restitution,
    /// By its declared parameters alone: `Set::Params`.
    Given,
}

/// A value a damping model is built from, as its `Setting` says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Set<'a> {
    Coefficient(f64),
    Restitution(f64),
    /// The declared parameters' values, in `Model::PARAMS`' order.
    Params(&'a [f64]),
}

/// The elastic normal force, written F = k(x) x with k the secant stiffness (Hertz:
/// K_n x^{1/2}), and what follows from it: what a front end sets and reads of the model. What
/// the kernels compute is its `Kernel`.
pub trait NormalModel: Model {
    /// The force as the kernels compute it: `Self` for a model of its own form, or a form it
    /// shares with others (Hertz's and a linear spring's, `RootSpring`), so that the kernels
    /// are compiled once per form, not once per model (`dispatch!`).
    type Kernel: NormalKernel + Of<super::Normal> + 'static;
    fn kernel(&self) -> Self::Kernel;
    /// The elastic energy stored at overlap `delta` (J).
    fn energy(&self, e: &Elastic, sqrt_r_star: f64, delta: f64) -> f64;
    /// The elastic energy stored at overlap `delta` with the contact's history `h` (J; where
    /// `NormalKernel::HISTORY`).
    fn energy_kept(&self, e: &Elastic, sqrt_r_star: f64, delta: f64, _h: glam::DVec3) -> f64 {
        self.energy(e, sqrt_r_star, delta)
    }
    /// The rebound of two bodies meeting head-on with this force and no damping, where it is
    /// a closed form the same at every speed (1 for an elastic force; an elastic-plastic
    /// spring's sqrt(k1/k2)); the registry's tests collide each model against it.
    fn undamped_restitution(&self) -> Option<f64> {
        Some(1.0)
    }
    /// Whether its kernel's `restitution_dashpot` and `tangential_dashpot` are defined (a
    /// damping that reads them, Tsuji's, combines only with a model that has them:
    /// `DampingModel::fits`).
    const DASHPOT: bool = false;
    /// The stiffness of a linear spring (its oscillator's closed-form restitution), if it is one.
    fn linear_stiffness(&self) -> Option<f64> {
        None
    }
    /// Whether the force is Hertz's, K_n x^{3/2} (the Padé restitution of Brilliantov's
    /// damping holds for it).
    const HERTZIAN: bool = false;
    /// The model matched to Hertz's force for a head-on impact of a pair of effective radius
    /// `r_star` and mass `m_star` at `speed`, the materials' E* = `e_star`: how a front end
    /// sets a model whose stiffness it was not given (`Model::from_params` gave None; LIGGGHTS'
    /// rule for a linear spring). None for a model that is never set so.
    fn matched(_e_star: f64, _r_star: f64, _m_star: f64, _speed: f64) -> Option<Self> {
        None
    }
    /// The model for grains whose modulus is `factor` times the one it was set for (a softened
    /// settling stage): itself where its stiffness comes from the modulus (`Elastic`, as
    /// Hertz's does); a spring given in N/m scales its stiffness with the modulus.
    fn softened(&self, _factor: f64) -> Self {
        *self
    }
}

/// A normal force as the kernels compute it (`NormalModel::Kernel`).
pub trait NormalKernel: Copy {
    /// Whether two spheres whose centres are `d2`^{1/2} apart, radii summing to `sum`, are in
    /// contact: by default when they overlap. A model whose contact outlasts the overlap (a
    /// JKR neck) widens it here; both pair kernels' first pass call it.
    #[inline(always)]
    fn touches<R: Real>(d2: R, sum: R) -> R::Mask {
        (sum * sum).gt(d2)
    }
    /// k(x) from `sd` = x^{1/2}.
    fn stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R) -> R;
    /// The tangential spring's stiffness k_t(x).
    fn tangential_stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R) -> R;
    /// The normal dashpot coefficient that gives restitution e (`beta` = |ln e| /
    /// sqrt(ln^2 e + pi^2)) at every speed (read by the Tsuji damping, where the model's
    /// `NormalModel::DASHPOT`).
    fn restitution_dashpot<R: Real>(&self, _e: &Elastic, _t: &Touch<R>, _sd: R, _beta: f64) -> R {
        R::splat(0.0)
    }
    /// The tangential dashpot of a sticking contact, from its stiffness `kt` (where `DASHPOT`).
    fn tangential_dashpot<R: Real>(&self, _kt: R, _t: &Touch<R>, _beta: f64) -> R {
        R::splat(0.0)
    }
    /// Whether the model keeps a history of its own per contact (`Springs::model`, zero when
    /// the contact begins): then `stiffness_kept`, `NormalModel::energy_kept` and
    /// `hysteresis` read it. It shapes the kernels' data (the contact's slot).
    const HISTORY: bool = false;
    /// k(x) with the contact's history `h`, updated (an elastic-plastic spring's largest
    /// overlap); the law calls this, which is `stiffness` for a model without history.
    #[inline(always)]
    fn stiffness_kept<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R, _h: &mut V3<R>) -> R {
        self.stiffness(e, t, sd)
    }
    /// The energy the step's change of history from `before` to `after` took out of the
    /// motion (J; an elastic-plastic spring's plastic work), counted with the damping's.
    #[inline(always)]
    fn hysteresis<R: Real>(&self, _e: &Elastic, _t: &Touch<R>, _before: V3<R>, _after: V3<R>) -> R {
        R::splat(0.0)
    }
}

/// Hertz's and a linear spring's one kernel: k(x) = w K_n x^{1/2} + k_n, k_t(x) = w K_s x^{1/2}
/// + k_t, with K_n, K_s the materials' (`Elastic` times sqrt(R*)). Hertz is w = 1, k_n = k_t = 0,
/// to the bit (y + 0 = y for the y > 0 of a touching pair); a linear spring is w = 0 and its
/// k_n, k_t, to the bit (0 + k = k). The dashpots (Tsuji's) are each model's own, chosen by w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootSpring {
    /// The weight of Hertz's K_n x^{1/2}: 1 or 0.
    pub w: f64,
    /// The constant normal stiffness (N/m).
    pub kn: f64,
    /// The constant tangential stiffness (N/m).
    pub kt: f64,
}

impl RootSpring {
    pub const HERTZ: RootSpring = RootSpring {
        w: 1.0,
        kn: 0.0,
        kt: 0.0,
    };
}

impl NormalKernel for RootSpring {
    #[inline(always)]
    fn stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R) -> R {
        R::splat(e.kn * self.w) * t.sqrt_r_star * sd + R::splat(self.kn)
    }
    #[inline(always)]
    fn tangential_stiffness<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R) -> R {
        R::splat(e.ks * self.w) * t.sqrt_r_star * sd + R::splat(self.kt)
    }
    /// Hertz: Tsuji et al. (1992) with the coefficients of LIGGGHTS `model hertz`, gamma_n =
    /// sqrt(5) |beta| sqrt(K_n m*) x^{1/4}, which keeps e the same at every speed. A linear
    /// spring: LIGGGHTS' gamma_n = 2 |beta| sqrt(k_n m*), damping ratio |beta| (sandbag's
    /// contact never pulls, so its rebound is Schwager & Pöschel's for that ratio:
    /// `Tsuji::restitution`). Branched per group on the law's constant w, not selected: only the
    /// Tsuji damping calls it.
    #[inline(always)]
    fn restitution_dashpot<R: Real>(&self, e: &Elastic, t: &Touch<R>, sd: R, beta: f64) -> R {
        if self.w != 0.0 {
            R::splat(5f64.sqrt() * beta)
                * (R::splat(e.kn) * t.sqrt_r_star * t.m_star).sqrt()
                * sd.sqrt()
        } else {
            R::splat(2.0 * beta * self.kn.sqrt()) * t.m_star.sqrt()
        }
    }
    /// Hertz: gamma_t = 2 sqrt(5/6) |beta| sqrt(K_s x^{1/2} m*) (LIGGGHTS `tangential
    /// history`); a linear spring: 2 |beta| sqrt(k_t m*).
    #[inline(always)]
    fn tangential_dashpot<R: Real>(&self, ks_sd: R, t: &Touch<R>, beta: f64) -> R {
        if self.w != 0.0 {
            R::splat(2.0 * (5.0f64 / 6.0).sqrt() * beta) * (ks_sd * t.m_star).sqrt()
        } else {
            R::splat(2.0 * beta * self.kt.sqrt()) * t.m_star.sqrt()
        }
    }
}

impl Of<super::Normal> for RootSpring {
    #[inline(always)]
    fn of(k: &super::Normal) -> Option<Self> {
        k.kernel_as::<Self>()
    }
}

/// How the normal force is damped (and the sticking tangential force with it): what a front
/// end sets (`setting`, `build`) and what the model is as a kernel computes it (`Kernel`).
pub trait DampingModel: Model {
    /// The force as the kernels compute it: `Self` for a model of its own form, or a form it
    /// shares with others (the linear dashpots, `LinearDashpot`), so that the kernels are
    /// compiled once per form, not once per model (`dispatch!`).
    type Kernel: DampingKernel + Of<super::Damping> + 'static;
    fn kernel(&self) -> Self::Kernel;
    /// How a front end sets it, from its declared parameters' values (in `PARAMS`' order).
    fn setting(params: &[f64]) -> Setting;
    /// The model from the value its `setting` names (an error naming what is wrong; a `Set`
    /// it is not set by is refused).
    fn build(from: Set) -> Result<Self, DemError>;
    /// The coefficient `Set::Coefficient` gave it (what a calibration found), if any.
    fn coefficient(&self) -> Option<f64> {
        None
    }
    /// Whether it can damp normal model `N` (by default any).
    fn fits<N: NormalModel>() -> bool {
        true
    }
    /// The restitution of a head-on impact at `v` in closed form, for normal model `n` with
    /// the materials' constants `e`, if there is one (else a front end measures it by a
    /// collision, `restitution::collide_pair`).
    fn restitution<N: NormalModel>(
        &self,
        _n: &N,
        _e: &Elastic,
        _r_star: f64,
        _m_star: f64,
        _v: f64,
    ) -> Option<f64> {
        None
    }
}

/// A damping's force as the kernels compute it.
pub trait DampingKernel: Copy {
    /// Whether `Touch::m_star` is read.
    const NEEDS_MASS: bool;
    /// F_n before the clamp at zero, from the normal model's stiffness `k` at x (`sd` = x^{1/2})
    /// and the normal rate `vn`.
    #[allow(clippy::too_many_arguments)]
    fn normal<R: Real, N: NormalKernel>(
        &self,
        n: &N,
        e: &Elastic,
        t: &Touch<R>,
        k: R,
        sd: R,
        vn: R,
    ) -> R;
    /// The tangential force of a sticking contact, from the spring's alone.
    fn sticking<R: Real, N: NormalKernel>(
        &self,
        _n: &N,
        ft: V3<R>,
        _kt: R,
        _t: &Touch<R>,
        _vt: V3<R>,
    ) -> V3<R> {
        ft
    }
}

/// The linear dashpots' one kernel: F_n = k(x) (x + a dx/dt) + eta dx/dt, the paper's damping
/// (a = A, eta = 0) and a constant dashpot (a = 0, eta) alike. With eta = 0 it is the paper's
/// form to the bit, and a dashpot of a = 0 is k x + eta dx/dt to the bit (x + 0 = x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearDashpot {
    /// The part proportional to the stiffness (s).
    pub a: f64,
    /// The constant part (N s/m).
    pub eta: f64,
}

impl DampingKernel for LinearDashpot {
    const NEEDS_MASS: bool = false;
    #[inline(always)]
    fn normal<R: Real, N: NormalKernel>(
        &self,
        _: &N,
        _: &Elastic,
        t: &Touch<R>,
        k: R,
        _: R,
        vn: R,
    ) -> R {
        let f = k * (t.delta + R::splat(self.a) * vn);
        // Selected, not branched on: a branch would have the compiler copy the kernels' loops.
        let eta = R::splat(self.eta);
        R::select(eta.gt(R::splat(0.0)), f + eta * vn, f)
    }
}

impl Of<super::Damping> for LinearDashpot {
    #[inline(always)]
    fn of(k: &super::Damping) -> Option<Self> {
        k.kernel_as::<Self>()
    }
}

/// A torque resisting the relative rolling of the two bodies.
pub trait RollingModel: Model {
    /// Whether it exerts any torque (else `roll` is zero and need not be added anywhere).
    const ACTIVE: bool = true;
    /// Whether it keeps a spring per contact (`Springs::rolling`).
    const HISTORY: bool;
    /// The torque on A, from the repulsive normal force `fn_`, the tangential stiffness `kt`
    /// and the rolling part of the relative rotation; updates the spring.
    fn torque<R: Real>(&self, t: &Touch<R>, fn_: R, kt: R, dt: R, spring: &mut V3<R>) -> V3<R>;
    /// The energy of its spring (J).
    fn energy(&self, _kt: f64, _r_star: f64, _spring: glam::DVec3) -> f64 {
        0.0
    }
}

/// An attraction of touching bodies, subtracted from the (clamped) normal force: what a front
/// end sets and reads of the model. What the kernels compute is its `Kernel`.
pub trait CohesionModel: Model {
    /// The attraction as the kernels compute it: a form models share (`LinearPull`: no
    /// cohesion is its zero), so that the kernels are compiled once per form (`dispatch!`).
    type Kernel: CohesionKernel + Of<super::Cohesion> + 'static;
    fn kernel(&self) -> Self::Kernel;
    /// Its potential energy at overlap `delta` (J, <= 0).
    fn energy(&self, sqrt_r_star: f64, delta: f64) -> f64;
}

/// An attraction as the kernels compute it (`CohesionModel::Kernel`).
pub trait CohesionKernel: Copy {
    /// The attraction's size (N, >= 0).
    fn pull<R: Real>(&self, t: &Touch<R>) -> R;
}

/// An attraction c R* x while touching (SJKR's, c = 2 pi k_c; no cohesion is c = 0, to the bit:
/// F_n - 0 = F_n for the F_n >= 0 of the clamped force). Computed for every contact, the
/// paper's included: four operations a group, where a kernel of its own for no cohesion would
/// double the compiled kernels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearPull {
    /// c (J/m^3).
    pub c: f64,
}

impl CohesionKernel for LinearPull {
    #[inline(always)]
    fn pull<R: Real>(&self, t: &Touch<R>) -> R {
        R::splat(self.c) * (t.sqrt_r_star * t.sqrt_r_star) * t.delta
    }
}

impl Of<super::Cohesion> for LinearPull {
    #[inline(always)]
    fn of(k: &super::Cohesion) -> Option<Self> {
        k.kernel_as::<Self>()
    }
}

/// The law's constants with its sub-models as types (`ContactLaw` is the runtime form).
#[derive(Clone, Copy, Debug)]
pub struct Coefs<N, D, Ro, Co> {
    pub elastic: Elastic,
    /// Coulomb friction coefficient mu (eq. 3).
    pub friction: f64,
    pub models: super::SubModels<N, D, Ro, Co>,
}

/// A law with its sub-models as types: all a kernel knows of the physics.
pub trait TypedLaw: Copy {
    /// Whether `Touch::m_star` is read.
    const NEEDS_MASS: bool;
    /// Whether a rolling torque is exerted.
    const ROLLING: bool;
    /// Whether a contact keeps the models' slot (`Springs::model`): a rolling spring or a
    /// normal model's history.
    const MODEL_HISTORY: bool;
    /// This law's sub-model types with the parameters of `law`, if its models are of them.
    fn of(law: &super::ContactLaw) -> Option<Self>;
    /// Whether a pair is in contact (`NormalKernel::touches`).
    fn touches<R: Real>(d2: R, sum: R) -> R::Mask;
    /// One contact, or one group of lanes (see `evaluate`).
    fn evaluate<R: Real>(&self, t: &Touch<R>, s: &mut Springs<R>, dt: R) -> Exerted<R>;
    /// `evaluate` and the step's losses: the same bits of `Exerted` and springs.
    fn evaluate_losses<R: Real>(
        &self,
        t: &Touch<R>,
        s: &mut Springs<R>,
        dt: R,
    ) -> (Exerted<R>, Losses<R>);
}

/// A model type out of its kind's enum (the list implements it for every model): how a
/// runtime choice becomes the typed law.
pub trait Of<K>: Sized {
    fn of(k: &K) -> Option<Self>;
}

impl<N, D, Ro, Co> TypedLaw for Coefs<N, D, Ro, Co>
where
    N: NormalKernel + Of<super::Normal>,
    D: DampingKernel + Of<super::Damping>,
    Ro: RollingModel + Of<super::Rolling>,
    Co: CohesionKernel + Of<super::Cohesion>,
{
    const NEEDS_MASS: bool = D::NEEDS_MASS;
    const ROLLING: bool = Ro::ACTIVE;
    const MODEL_HISTORY: bool = Ro::HISTORY || N::HISTORY;

    #[inline(always)]
    fn touches<R: Real>(d2: R, sum: R) -> R::Mask {
        N::touches(d2, sum)
    }

    fn of(law: &super::ContactLaw) -> Option<Self> {
        Some(Self {
            elastic: law.elastic(),
            friction: law.friction,
            models: super::SubModels {
                normal: N::of(&law.models.normal)?,
                damping: D::of(&law.models.damping)?,
                rolling: Ro::of(&law.models.rolling)?,
                cohesion: Co::of(&law.models.cohesion)?,
            },
        })
    }

    #[inline(always)]
    fn evaluate<R: Real>(&self, t: &Touch<R>, s: &mut Springs<R>, dt: R) -> Exerted<R> {
        evaluate(self, t, s, dt)
    }

    #[inline(always)]
    fn evaluate_losses<R: Real>(
        &self,
        t: &Touch<R>,
        s: &mut Springs<R>,
        dt: R,
    ) -> (Exerted<R>, Losses<R>) {
        evaluate_with::<R, N, D, Ro, Co, true>(self, t, s, dt)
    }
}

/// Eqs. (1)-(5) and the sub-models for one contact or one group of lanes.
///
/// The tangential spring is turned into the current tangent plane with its length kept,
/// incremented by this step's tangential slip (`dt`: 0 evaluates without slip), and truncated
/// when the contact slides so that it holds exactly mu F_n.
#[inline(always)]
pub fn evaluate<
    R: Real,
    N: NormalKernel,
    D: DampingKernel,
    Ro: RollingModel,
    Co: CohesionKernel,
>(
    c: &Coefs<N, D, Ro, Co>,
    t: &Touch<R>,
    s: &mut Springs<R>,
    dt: R,
) -> Exerted<R> {
    evaluate_with::<R, N, D, Ro, Co, false>(c, t, s, dt).0
}

/// `evaluate`, with the step's losses where `LOSSES` (else zero, and nothing of them computed).
/// The losses are computed beside the law from its intermediate values and feed nothing back:
/// the force and springs have the same bits either way.
#[inline(always)]
fn evaluate_with<
    R: Real,
    N: NormalKernel,
    D: DampingKernel,
    Ro: RollingModel,
    Co: CohesionKernel,
    const LOSSES: bool,
>(
    c: &Coefs<N, D, Ro, Co>,
    t: &Touch<R>,
    s: &mut Springs<R>,
    dt: R,
) -> (Exerted<R>, Losses<R>) {
    let m = &c.models;
    let mut losses = Losses::zero();
    let zero = R::splat(0.0);
    let n = t.n;
    let sd = t.delta.sqrt();
    let vn = t.v_rel.dot(n);
    // eq. (1): F_n = k(x) x + damping, never attractive (cohesion comes after).
    let kept = s.model;
    let k = m.normal.stiffness_kept(&c.elastic, t, sd, &mut s.model);
    let fn_ = m.damping.normal(&m.normal, &c.elastic, t, k, sd, vn).max0();

    // Tangential spring: projected onto the tangent plane, its length kept.
    let h_old = s.tangential;
    let mut h = h_old.sub(n.scale(h_old.dot(n)));
    let old2 = h_old.dot(h_old);
    let new2 = h.dot(h);
    let turn = new2.gt(zero) & new2.ne(old2);
    h = V3::select_with(turn, || h.scale((old2 / new2).sqrt()), h);
    let vt = t.v_rel.sub(n.scale(vn));
    h = h.add(vt.scale(dt));
    // eq. (2): F_s* = k_t x_s (Mindlin: K_s x_n^{1/2} x_s); eq. (3): |F_s| <= mu F_n.
    let ks_sd = m.normal.tangential_stiffness(&c.elastic, t, sd);
    let mut ft = h.scale(-ks_sd);
    let fmax = R::splat(c.friction) * fn_;
    let ft2 = ft.dot(ft);
    let slide = ft2.gt(fmax * fmax);
    // Most groups in a bed at rest have no sliding contact: skip the root and the division.
    // Scaling the spring by the force's factor keeps F_t = -k_t x_s, |F_t| = mu F_n.
    let stuck = m.damping.sticking(&m.normal, ft, ks_sd, t, vt);
    if LOSSES {
        let half = R::splat(0.5);
        // The dashpot's part of a sticking contact's force, against the tangential slip.
        let dashpot = R::select(slide, zero, -(stuck.sub(ft).dot(vt) * dt));
        losses.damping = (fn_ - k * t.delta) * vn * dt + dashpot;
        if N::HISTORY {
            losses.damping = losses.damping + m.normal.hysteresis(&c.elastic, t, kept, s.model);
        }
        // Coulomb's force over the slip the cap removed, mu F_n (|F_s*| - mu F_n) / k_t: the
        // trial spring's excess over the cap was never a force, so not energy held.
        let slip = fmax * (ft2.sqrt() - fmax) / ks_sd;
        losses.friction = R::select(slide, slip, zero);
        // The spring as it was (turned, its length kept) at the stiffness of the overlap one
        // step ago, x_n - v_n dt.
        let before = (t.delta - vn * dt).max0();
        let ks_before = m.normal.tangential_stiffness(&c.elastic, t, before.sqrt());
        losses.stiffening = (ks_sd - ks_before) * old2 * half;
    }
    if R::any(slide) {
        let f = fmax / ft2.sqrt();
        h = V3::select(slide, h.scale(f), h);
        ft = V3::select(slide, ft.scale(f), stuck);
    } else {
        ft = stuck;
    }
    s.tangential = h;
    let roll = m.rolling.torque(t, fn_, ks_sd, dt, &mut s.model);
    if LOSSES && Ro::ACTIVE {
        losses.rolling = -(roll.dot(t.w_rel) * dt);
    }
    let normal = fn_ - m.cohesion.pull(t);
    let e = Exerted {
        force: ft.sub(n.scale(normal)),
        lever: n.cross(ft),
        roll,
        normal,
    };
    (e, losses)
}
