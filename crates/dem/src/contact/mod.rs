//! The contact law: one composable law (`ContactLaw`: a normal model, a damping, a tangential
//! spring with a Coulomb cap, a rolling resistance, a cohesion), written once over any number
//! of lanes (`law`, `lanes`), its sub-models one file each (`models/`) listed in `models/mod.rs`,
//! and the contact geometry (`geometry`). Grain pairs, walls and the large body all go through
//! it: a wall is the other body with infinite radius (R* = R), as in LAMMPS GRANULAR.

/// Generates, from the list in `models/mod.rs`: per kind, the models' modules (`file::Type`:
/// the file `models/file.rs`), its enum (one variant per model, holding the model), `KEYS`,
/// `key()`, `about()`, `params()` (the parameters a model declares), `check()`, `describe()`,
/// `From` each model, the impls of `law::Of` (a model type from the enum, for typed dispatch),
/// serde by name (a model is written as a one-entry map from its variant's name to its
/// parameters: the JSON serde's default gives, so that no bed's cache key changed, and in a
/// checkpoint a name, not the variant's index, so that one written before the list was
/// reordered reads the same), the macro `with_<kind>!(value, |m| body)`
/// that expands `body` once per model with `m` of that model's type, and `<kind>_type!(key,
/// |T| body)`, `body` with `T` the type of the model named `key` (None for no such model).
/// `$d` is `$`, passed in so that the generated macros can have metavariables of their own.
macro_rules! registry {
    ($d:tt $( $(#[$meta:meta])* $kind:ident, $with:ident, $by_key:ident, $tr:ident {
        $( $variant:ident => $file:ident :: $ty:ident ),* $(,)?
    } )*) => {
        $( $(
            mod $file;
            pub use $file::$ty;
        )* )*

        $(
            $(#[$meta])*
            #[derive(Debug, Clone, Copy, PartialEq)]
            pub enum $kind {
                $( $variant($ty), )*
            }

            impl $kind {
                /// Every model's key, in the list's order.
                pub const KEYS: &'static [&'static str] =
                    &[$( <$ty as $crate::contact::law::Model>::KEY ),*];

                /// The model's key (as a scenario names it).
                pub fn key(&self) -> &'static str {
                    match self { $( $kind::$variant(_) => <$ty as $crate::contact::law::Model>::KEY, )* }
                }

                /// One line about the model named `key`, if any.
                pub fn about(key: &str) -> Option<&'static str> {
                    $( if key == <$ty as $crate::contact::law::Model>::KEY {
                        return Some(<$ty as $crate::contact::law::Model>::ABOUT);
                    } )*
                    None
                }

                /// The parameters the model named `key` declares, if there is such a model.
                pub fn params(key: &str) -> Option<&'static [$crate::contact::law::Param]> {
                    $( if key == <$ty as $crate::contact::law::Model>::KEY {
                        return Some(<$ty as $crate::contact::law::Model>::PARAMS);
                    } )*
                    None
                }

                /// The model named `key` from its declared parameters' values (None: no such
                /// model, or one not set by its parameters alone: `Model::from_params`).
                pub fn from_params(
                    key: &str,
                    values: &[f64],
                ) -> Option<Result<Self, $crate::error::DemError>> {
                    $( if key == <$ty as $crate::contact::law::Model>::KEY {
                        return <$ty as $crate::contact::law::Model>::from_params(values)
                            .map(|r| r.map($kind::$variant));
                    } )*
                    None
                }

                /// Its parameters checked; the error names the one that is wrong.
                pub fn check(&self) -> Result<(), $crate::error::DemError> {
                    match self { $( $kind::$variant(m) => $crate::contact::law::Model::check(m), )* }
                }

                /// The model with its parameters' values, in words.
                pub fn describe(&self) -> String {
                    match self { $( $kind::$variant(m) => $crate::contact::law::Model::describe(m), )* }
                }
            }

            impl serde::Serialize for $kind {
                fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    use serde::ser::SerializeMap;
                    let mut map = s.serialize_map(Some(1))?;
                    match self { $( $kind::$variant(m) => map.serialize_entry(stringify!($variant), m)?, )* }
                    map.end()
                }
            }

            impl<'de> serde::Deserialize<'de> for $kind {
                fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                    struct Named;
                    impl<'de> serde::de::Visitor<'de> for Named {
                        type Value = $kind;
                        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                            write!(f, "a {} model by name with its parameters", stringify!($kind))
                        }
                        fn visit_map<A: serde::de::MapAccess<'de>>(
                            self,
                            mut a: A,
                        ) -> Result<$kind, A::Error> {
                            use serde::de::Error;
                            let name: std::borrow::Cow<'de, str> = a
                                .next_key()?
                                .ok_or_else(|| A::Error::invalid_length(0, &self))?;
                            $( if name == stringify!($variant) {
                                return Ok($kind::$variant(a.next_value::<$ty>()?));
                            } )*
                            Err(A::Error::unknown_variant(&name, &[$( stringify!($variant) ),*]))
                        }
                    }
                    d.deserialize_map(Named)
                }
            }

            $(
                impl From<$ty> for $kind {
                    fn from(m: $ty) -> Self {
                        $kind::$variant(m)
                    }
                }
                impl $crate::contact::law::Of<$kind> for $ty {
                    #[inline(always)]
                    fn of(k: &$kind) -> Option<Self> {
                        #[allow(unreachable_patterns)]
                        match *k {
                            $kind::$variant(m) => Some(m),
                            _ => None,
                        }
                    }
                }
            )*

            macro_rules! $with {
                ($d v:expr, |$d m:ident| $d body:expr) => {
                    match $d v {
                        $( $crate::contact::$kind::$variant($d m) => $d body, )*
                    }
                };
            }
            #[allow(unused_imports)]
            pub(crate) use $with;

            #[allow(unused_macros)]
            macro_rules! $by_key {
                ($d key:expr, |$d t:ident| $d body:expr) => {{
                    let key: &str = $d key;
                    'found: {
                        $( if key == <$crate::contact::$ty as $crate::contact::law::Model>::KEY {
                            #[allow(dead_code)]
                            type $d t = $crate::contact::$ty;
                            break 'found Some($d body);
                        } )*
                        None
                    }
                }};
            }
            #[allow(unused_imports)]
            pub(crate) use $by_key;
        )*
    };
}

pub mod geometry;
pub mod lanes;
pub mod law;
pub mod models;
pub mod precision;
mod sub_models;

use crate::error::{DemError, check};
use crate::material::{Material, ShearForm};
use glam::DVec3;
pub use law::{Elastic, Exerted, LinearPull, Losses, Of, RootSpring, Springs, Touch, TypedLaw};
pub use law::{Param, Set, Setting};
pub use models::*;
pub use models::{Cohesion, Damping, Normal, Rolling};
#[allow(unused_imports)]
pub(crate) use models::{
    cohesion_type, damping_type, normal_type, rolling_type, with_cohesion, with_damping,
    with_normal, with_rolling,
};
use serde::{Deserialize, Serialize};
pub use sub_models::SubModels;

impl Default for Normal {
    fn default() -> Self {
        Normal::Hertz(Hertz)
    }
}

impl Normal {
    /// Whether a contact keeps this model's own history (`NormalKernel::HISTORY`).
    pub fn has_history(&self) -> bool {
        fn history<M: law::NormalModel>(_: &M) -> bool {
            <M::Kernel as law::NormalKernel>::HISTORY
        }
        with_normal!(*self, |m| history(&m))
    }

    /// Its kernel as type `K`, if that is its kernel's type (`law::Of` for kernel types).
    pub fn kernel_as<K: law::NormalKernel + 'static>(&self) -> Option<K> {
        with_normal!(*self, |m| downcast(&law::NormalModel::kernel(&m)))
    }

    /// Its rebound with no damping, where a closed form (`NormalModel::undamped_restitution`).
    pub fn undamped_restitution(&self) -> Option<f64> {
        with_normal!(*self, |m| law::NormalModel::undamped_restitution(&m))
    }

    /// The stiffness of a linear spring (N/m), if it is one (`NormalModel::linear_stiffness`).
    pub fn linear_stiffness(&self) -> Option<f64> {
        with_normal!(*self, |m| law::NormalModel::linear_stiffness(&m))
    }

    /// The model named `key` matched to Hertz's force at an impact (`NormalModel::matched`);
    /// None for no such model, or one never set so.
    pub fn matched(key: &str, e_star: f64, r_star: f64, m_star: f64, speed: f64) -> Option<Self> {
        normal_type!(key, |T| <T as law::NormalModel>::matched(
            e_star, r_star, m_star, speed
        )
        .map(Normal::from))
        .flatten()
    }

    /// The model for grains whose modulus is `factor` times its own (`NormalModel::softened`).
    pub fn softened(&self, factor: f64) -> Self {
        with_normal!(*self, |m| Normal::from(law::NormalModel::softened(
            &m, factor
        )))
    }

    /// Whether the force is Hertz's K_n x^{3/2} (`NormalModel::HERTZIAN`).
    pub fn is_hertzian(&self) -> bool {
        fn hertzian<N: law::NormalModel>(_: &N) -> bool {
            N::HERTZIAN
        }
        with_normal!(*self, |m| hertzian(&m))
    }
}

impl Default for Rolling {
    fn default() -> Self {
        Rolling::None(NoRolling)
    }
}

impl Default for Cohesion {
    fn default() -> Self {
        Cohesion::None(NoCohesion)
    }
}

impl Cohesion {
    /// Its kernel as type `K`, if that is its kernel's type (`law::Of` for kernel types).
    pub fn kernel_as<K: law::CohesionKernel + 'static>(&self) -> Option<K> {
        with_cohesion!(*self, |m| downcast(&law::CohesionModel::kernel(&m)))
    }
}

impl Damping {
    /// The Tsuji form for restitution `e` in (0, 1].
    pub fn tsuji(e: f64) -> Result<Self, DemError> {
        Ok(Damping::Tsuji(Tsuji::of_restitution(e)?))
    }

    /// How the model named `key` is set, from its declared parameters' values (None: no
    /// such damping model).
    pub fn setting(key: &str, params: &[f64]) -> Option<Setting> {
        damping_type!(key, |T| <T as law::DampingModel>::setting(params))
    }

    /// The model named `key` from `from` (`setting` says which value it takes).
    pub fn build(key: &str, from: Set) -> Result<Self, DemError> {
        damping_type!(key, |T| <T as law::DampingModel>::build(from)
            .map(Damping::from))
        .unwrap_or_else(|| Err(unknown("damping", key, Damping::KEYS)))
    }

    /// Whether it reads the contact's reduced mass (`DampingKernel::NEEDS_MASS`).
    pub fn needs_mass(&self) -> bool {
        fn needs<K: law::DampingKernel>(_: &K) -> bool {
            K::NEEDS_MASS
        }
        with_damping!(*self, |m| needs(&law::DampingModel::kernel(&m)))
    }

    /// Its kernel as type `K`, if that is its kernel's type (`law::Of` for kernel types).
    pub fn kernel_as<K: law::DampingKernel + 'static>(&self) -> Option<K> {
        with_damping!(*self, |m| downcast(&law::DampingModel::kernel(&m)))
    }

    /// The coefficient a calibration set (`Setting::Calibrated`), if any.
    pub fn coefficient(&self) -> Option<f64> {
        with_damping!(*self, |m| law::DampingModel::coefficient(&m))
    }

    /// Whether it can damp `normal` (Tsuji's needs the normal model's own dashpot).
    pub fn fits(&self, normal: &Normal) -> bool {
        Self::key_fits(self.key(), normal).unwrap_or(false)
    }

    /// Whether the damping model named `key` can damp `normal` (None: no such model).
    pub fn key_fits(key: &str, normal: &Normal) -> Option<bool> {
        damping_type!(key, |T| {
            fn of<D: law::DampingModel, N: law::NormalModel>(_: &N) -> bool {
                D::fits::<N>()
            }
            with_normal!(*normal, |n| of::<T, _>(&n))
        })
    }

    /// A of the Brilliantov form (None for others).
    pub fn a(&self) -> Option<f64> {
        match *self {
            Damping::Brilliantov(Brilliantov { a }) => Some(a),
            _ => None,
        }
    }
}

/// `k` as type `K`, if it is one: a model's kernel as the kernel type a typed law is compiled
/// for (`kernel_as`, whose `law::Of` makes a runtime model the typed law).
fn downcast<K: Copy + 'static>(k: &dyn std::any::Any) -> Option<K> {
    k.downcast_ref::<K>().copied()
}

/// The error for a model `key` of `kind` that is not in the list.
fn unknown(kind: &str, key: &str, keys: &[&str]) -> DemError {
    DemError::Model(format!(
        "no {kind} model is named \"{key}\" (the models: {})",
        keys.join(", ")
    ))
}

/// A damping A (s) of the paper's form.
impl From<f64> for Damping {
    fn from(a: f64) -> Self {
        Damping::Brilliantov(Brilliantov { a })
    }
}

impl Rolling {
    /// No rolling resistance.
    pub const NONE: Rolling = Rolling::None(NoRolling);

    /// Whether a contact keeps a rolling spring.
    pub fn has_spring(&self) -> bool {
        fn history<M: law::RollingModel>(_: &M) -> bool {
            M::HISTORY
        }
        with_rolling!(*self, |m| history(&m))
    }

    /// Whether it exerts a torque.
    pub fn is_active(&self) -> bool {
        fn active<M: law::RollingModel>(_: &M) -> bool {
            M::ACTIVE
        }
        with_rolling!(*self, |m| active(&m))
    }
}

/// Everything one kind of contact (grain-grain, grain-wall, ...) needs: the two materials'
/// elastic constants (with the radius-dependent factor sqrt(R*) left out: Hertz's K_n =
/// kn_coef sqrt(R*), K_s = ks_coef sqrt(R*)), the friction and the sub-models.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// 4/3 E* (Pa), eq. (4).
    pub kn_coef: f64,
    /// 8 G* (Pa), eq. (5).
    pub ks_coef: f64,
    /// Coulomb friction coefficient mu (eq. 3).
    pub friction: f64,
    pub models: SubModels,
}

impl ContactLaw {
    /// The law between bodies of materials `a` and `b`, mixed by the standard rules:
    /// 1/E* = (1 - nu_A^2)/E_A + (1 - nu_B^2)/E_B and G* by `form`. A wall is a sphere of
    /// infinite radius of its own material. Hertz, no rolling resistance, no cohesion
    /// (`with_normal`, `with_rolling`, `with_cohesion`).
    pub fn between(
        a: &Material,
        b: &Material,
        form: ShearForm,
        damping: impl Into<Damping>,
        friction: f64,
    ) -> Result<Self, DemError> {
        Self::of_models(a, b, form, SubModels::paper(damping), friction)
    }

    /// The law between materials `a` and `b` (mixed as in `between`) with the sub-models
    /// `models`, all checked together (`SubModels::check`).
    pub fn of_models(
        a: &Material,
        b: &Material,
        form: ShearForm,
        models: SubModels,
        friction: f64,
    ) -> Result<Self, DemError> {
        models.check()?;
        check("friction", friction, friction >= 0.0, "must be >= 0")?;
        Ok(Self {
            kn_coef: 4.0 / 3.0 * crate::material::e_star(a, b),
            ks_coef: 8.0 * crate::material::g_star(a, b, form),
            friction,
            models,
        })
    }

    /// The materials' constants as the normal model reads them.
    pub fn elastic(&self) -> Elastic {
        Elastic {
            kn: self.kn_coef,
            ks: self.ks_coef,
        }
    }

    /// The effective modulus E* = 1 / ((1-nu_A^2)/E_A + (1-nu_B^2)/E_B).
    pub fn e_star(&self) -> f64 {
        0.75 * self.kn_coef
    }

    /// Hertz's K_n of eq. (4) for effective radius `r_star` (N/m^{3/2}).
    pub fn kn(&self, r_star: f64) -> f64 {
        self.kn_coef * r_star.sqrt()
    }

    /// Hertz's K_s of eq. (5) for effective radius `r_star` (N/m^{3/2}).
    pub fn ks(&self, r_star: f64) -> f64 {
        self.ks_coef * r_star.sqrt()
    }

    pub fn with_friction(mut self, friction: f64) -> Result<Self, DemError> {
        check("friction", friction, friction >= 0.0, "must be >= 0")?;
        self.friction = friction;
        Ok(self)
    }

    pub fn with_damping(mut self, damping: impl Into<Damping>) -> Result<Self, DemError> {
        let d = damping.into();
        d.check()?;
        self.models.damping = d;
        Ok(self)
    }

    pub fn with_rolling(mut self, rolling: Rolling) -> Result<Self, DemError> {
        rolling.check()?;
        self.models.rolling = rolling;
        self.models.one_slot()?;
        Ok(self)
    }

    pub fn with_normal(mut self, normal: Normal) -> Result<Self, DemError> {
        normal.check()?;
        self.models.normal = normal;
        self.models.one_slot()?;
        Ok(self)
    }

    pub fn with_cohesion(mut self, cohesion: Cohesion) -> Result<Self, DemError> {
        cohesion.check()?;
        self.models.cohesion = cohesion;
        Ok(self)
    }

    /// Every sub-model's parameters checked (a law read back from a file).
    pub fn check(&self) -> Result<(), DemError> {
        check(
            "kn_coef",
            self.kn_coef,
            self.kn_coef > 0.0,
            "must be > 0 (Pa)",
        )?;
        check(
            "ks_coef",
            self.ks_coef,
            self.ks_coef >= 0.0,
            "must be >= 0 (Pa)",
        )?;
        check(
            "friction",
            self.friction,
            self.friction >= 0.0,
            "must be >= 0",
        )?;
        self.models.check()
    }

    /// The law for one contact (see `law::evaluate`).
    #[inline(always)]
    pub fn evaluate(&self, t: &Touch<f64>, s: &mut Springs<f64>, dt: f64) -> Exerted<f64> {
        dispatch!(self, |c| evaluate_called(&c, t, s, dt))
    }

    /// `evaluate` and the step's losses (`law::Losses`): the same force and springs.
    #[inline(always)]
    pub fn evaluate_losses(
        &self,
        t: &Touch<f64>,
        s: &mut Springs<f64>,
        dt: f64,
    ) -> (Exerted<f64>, law::Losses<f64>) {
        dispatch!(self, |c| evaluate_losses_called(&c, t, s, dt))
    }

    /// Energy stored in one contact (J): the normal model's elastic energy, the tangential
    /// spring's 1/2 k_t |x_s|^2, the rolling spring's and the cohesion's (negative).
    /// `rolling` is the contact's model slot (`Springs::model`), read by the model keeping it.
    pub fn energy(&self, sqrt_r_star: f64, delta: f64, tangential: DVec3, rolling: DVec3) -> f64 {
        let e = self.stored(sqrt_r_star, delta, tangential, rolling);
        e.normal + e.tangential + e.rolling + e.cohesion
    }

    /// `energy` by where it is stored.
    pub fn stored(
        &self,
        sqrt_r_star: f64,
        delta: f64,
        tangential: DVec3,
        rolling: DVec3,
    ) -> Stored {
        if delta <= 0.0 {
            return Stored::default();
        }
        let el = self.elastic();
        let sd = delta.sqrt();
        let t = Touch {
            delta,
            n: lanes::V3::zero(),
            sqrt_r_star,
            v_rel: lanes::V3::zero(),
            w_rel: lanes::V3::zero(),
            m_star: 0.0,
        };
        let (e_n, kt) = with_normal!(self.models.normal, |m| (
            law::NormalModel::energy_kept(&m, &el, sqrt_r_star, delta, rolling),
            law::NormalKernel::tangential_stiffness(&law::NormalModel::kernel(&m), &el, &t, sd)
        ));
        let r_star = sqrt_r_star * sqrt_r_star;
        Stored {
            normal: e_n,
            tangential: 0.5 * kt * tangential.length_squared(),
            rolling: with_rolling!(self.models.rolling, |m| law::RollingModel::energy(
                &m, kt, r_star, rolling
            )),
            cohesion: with_cohesion!(self.models.cohesion, |m| law::CohesionModel::energy(
                &m,
                sqrt_r_star,
                delta
            )),
        }
    }
}

/// The typed law called from `dispatch!`'s arms rather than inlined into each: one copy per
/// kernel type, shared by the models that have it (`DampingModel::Kernel`).
#[inline(never)]
fn evaluate_called<L: TypedLaw>(
    c: &L,
    t: &Touch<f64>,
    s: &mut Springs<f64>,
    dt: f64,
) -> Exerted<f64> {
    c.evaluate(t, s, dt)
}

#[inline(never)]
fn evaluate_losses_called<L: TypedLaw>(
    c: &L,
    t: &Touch<f64>,
    s: &mut Springs<f64>,
    dt: f64,
) -> (Exerted<f64>, law::Losses<f64>) {
    c.evaluate_losses(t, s, dt)
}

/// The energy one contact stores (J), by where (`ContactLaw::stored`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stored {
    /// The normal model's elastic energy.
    pub normal: f64,
    /// The tangential spring's 1/2 k_t |x_s|^2.
    pub tangential: f64,
    /// The rolling spring's (`epsd2`).
    pub rolling: f64,
    /// The cohesion's potential (<= 0).
    pub cohesion: f64,
}

/// `$body` with `$c` bound to the typed law (`law::Coefs`, a `TypedLaw`) of `$law`'s
/// sub-models: one copy of `$body` is compiled for each combination of the registry's models
/// (the kernels' static dispatch).
macro_rules! dispatch {
    ($law:expr, |$c:ident| $body:expr) => {{
        #[allow(unused_imports)]
        use $crate::contact::TypedLaw as _;
        let l = $law;
        let (elastic, friction) = (l.elastic(), l.friction);
        // Each model by its kernel (`NormalModel::Kernel`, `DampingModel::Kernel`,
        // `CohesionModel::Kernel`): models that share one, as Hertz and Hooke, the linear
        // dashpots, and SJKR and no cohesion do, share the compiled copies.
        $crate::contact::with_normal!(l.models.normal, |model| {
            let normal = $crate::contact::law::NormalModel::kernel(&model);
            $crate::contact::with_damping!(l.models.damping, |model| {
                let damping = $crate::contact::law::DampingModel::kernel(&model);
                $crate::contact::with_rolling!(l.models.rolling, |rolling| {
                    $crate::contact::with_cohesion!(l.models.cohesion, |model| {
                        let cohesion = $crate::contact::law::CohesionModel::kernel(&model);
                        let $c = $crate::contact::law::Coefs {
                            elastic,
                            friction,
                            models: $crate::contact::SubModels {
                                normal,
                                damping,
                                rolling,
                                cohesion,
                            },
                        };
                        $body
                    })
                })
            })
        })
    }};
}
pub(crate) use dispatch;

/// What one contact exerts on body A (the other body receives the opposite force).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForce {
    /// Total force on A (normal + tangential), N.
    pub force: DVec3,
    /// n x F_t (N): the torque on a body whose centre is at distance L from the contact point
    /// along -n (A) or +n (B) is L (n x F_t) for both bodies, so one vector serves both.
    pub lever: DVec3,
    /// Rolling-resistance torque on A (N m); B receives the opposite.
    pub roll: DVec3,
    /// The normal force's size along -n on A (N): >= 0 unless cohesion pulls.
    pub normal: f64,
}

impl From<Exerted<f64>> for ContactForce {
    fn from(e: Exerted<f64>) -> Self {
        Self {
            force: e.force.into(),
            lever: e.lever.into(),
            roll: e.roll.into(),
            normal: e.normal,
        }
    }
}

/// The law (with `law`'s damping and no rolling spring) for one contact of bodies at rest in
/// rotation: overlap `delta`, unit normal `n` from A to B, `v_rel` the velocity of A's contact
/// point relative to B's, `hist` the tangential spring (updated).
pub fn hertz_mindlin(
    law: &ContactLaw,
    sqrt_r_star: f64,
    delta: f64,
    n: DVec3,
    v_rel: DVec3,
    hist: &mut DVec3,
    dt: f64,
) -> ContactForce {
    let t = Touch {
        delta,
        n: n.into(),
        sqrt_r_star,
        v_rel: v_rel.into(),
        w_rel: lanes::V3::zero(),
        m_star: 0.0,
    };
    let mut s = Springs {
        tangential: (*hist).into(),
        model: lanes::V3::zero(),
    };
    let e = law.evaluate(&t, &mut s, dt);
    *hist = s.tangential.into();
    e.into()
}
