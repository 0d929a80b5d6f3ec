//! A bed's contact sub-models as one value (`BedModels`, the engine's `dem::SubModels` with
//! the damping held as a choice), and how a bed's spec writes them: the five keys it wrote
//! before they were one value, each left out at the paper's default, so that no bed's cache
//! key moved (`tests/stable_keys.rs` pins the paper's).

use dem::{Cohesion, Normal, Rolling};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;

/// The damping model's key when the scenario names none: the paper's eq. (1).
pub const DEFAULT_DAMPING: &str = "brilliantov";

/// A bed's damping: a model by its key, with the declared parameters the scenario sets
/// (`material.<name>`; absent: the declared default). A bed holds the choice, not a
/// `dem::Damping`, because the coefficient is calibrated afresh for each settling stage
/// (`BedSpec::damping_for`).
#[derive(Debug, Clone, PartialEq)]
pub struct DampingChoice {
    /// The model's key (`dem::Damping::KEYS`).
    pub model: String,
    pub params: BTreeMap<String, f64>,
}

impl Default for DampingChoice {
    /// The paper's damping, its parameters at their defaults.
    fn default() -> Self {
        Self {
            model: DEFAULT_DAMPING.into(),
            params: BTreeMap::new(),
        }
    }
}

/// A bed's sub-models: the run's normal model, rolling resistance and cohesion, and its
/// damping by choice.
pub type BedModels = dem::SubModels<Normal, DampingChoice, Rolling, Cohesion>;

/// The paper's: Hertz, its damping, no rolling resistance, no cohesion.
pub fn paper() -> BedModels {
    dem::SubModels {
        normal: Normal::default(),
        damping: DampingChoice::default(),
        rolling: Rolling::NONE,
        cohesion: Cohesion::default(),
    }
}

/// The engine's models of a bed: its own, with its damping choice calibrated to `damping`.
pub fn with_damping(m: &BedModels, damping: dem::Damping) -> dem::SubModels {
    dem::SubModels {
        normal: m.normal,
        damping,
        rolling: m.rolling,
        cohesion: m.cohesion,
    }
}

fn default_damping() -> String {
    DEFAULT_DAMPING.into()
}

fn is_default_damping(k: &str) -> bool {
    k == DEFAULT_DAMPING
}

/// The models as a bed's spec writes them (flattened into it): the keys and the order of
/// before, so that the JSON, and with it the cache key, is the same.
#[derive(Serialize, Deserialize)]
struct Written {
    #[serde(
        default = "default_damping",
        skip_serializing_if = "is_default_damping"
    )]
    damping_model: String,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    damping_params: BTreeMap<String, f64>,
    #[serde(default, skip_serializing_if = "crate::setup::bed::is_default")]
    rolling: Rolling,
    #[serde(default, skip_serializing_if = "crate::setup::bed::is_default")]
    normal: Normal,
    #[serde(default, skip_serializing_if = "crate::setup::bed::is_default")]
    cohesion: Cohesion,
}

/// `#[serde(flatten, with = "bed_models")]`: written as `Written`.
pub fn serialize<S: Serializer>(m: &BedModels, s: S) -> Result<S::Ok, S::Error> {
    Written {
        damping_model: m.damping.model.clone(),
        damping_params: m.damping.params.clone(),
        rolling: m.rolling,
        normal: m.normal,
        cohesion: m.cohesion,
    }
    .serialize(s)
}

pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BedModels, D::Error> {
    let w = Written::deserialize(d)?;
    Ok(dem::SubModels {
        normal: w.normal,
        damping: DampingChoice {
            model: w.damping_model,
            params: w.damping_params,
        },
        rolling: w.rolling,
        cohesion: w.cohesion,
    })
}
