//! The engine's contact models as the scenario sees them: the kinds (`material.<kind>_model`),
//! each kind's model keys, and the parameters each model declares (`dem::contact::Param`),
//! read from the engine's list. Below both `scenario` (which validates them) and `keys` (which
//! documents them): sandbag keeps no list of models of its own.

/// The engine's kinds of sub-model with their scenario key (`material.<kind>_model`; the
/// cohesion has none: the model whose declared parameter is set, `Scenario::cohesion`), their
/// models' keys, and the parameters the model named `key` declares.
pub const MODEL_KINDS: [&str; 4] = ["normal", "damping", "rolling", "cohesion"];

/// The keys of the `kind` models (`MODEL_KINDS`).
pub fn model_keys(kind: &str) -> &'static [&'static str] {
    match kind {
        "normal" => dem::Normal::KEYS,
        "damping" => dem::Damping::KEYS,
        "rolling" => dem::Rolling::KEYS,
        "cohesion" => dem::Cohesion::KEYS,
        _ => &[],
    }
}

/// The parameters the `kind` model named `key` declares (none for no such model).
pub fn model_params(kind: &str, key: &str) -> &'static [dem::contact::Param] {
    match kind {
        "normal" => dem::Normal::params(key),
        "damping" => dem::Damping::params(key),
        "rolling" => dem::Rolling::params(key),
        "cohesion" => dem::Cohesion::params(key),
        _ => None,
    }
    .unwrap_or(&[])
}

/// One parameter a model of the engine declares, as the scenario's key `material.<name>`.
#[derive(Debug, Clone, Copy)]
pub struct ModelParam {
    pub kind: &'static str,
    pub model: &'static str,
    pub param: &'static dem::contact::Param,
}

impl ModelParam {
    pub fn key(&self) -> String {
        format!("material.{}", self.param.name)
    }
}

/// Every parameter every model of the engine declares.
pub fn all_params() -> Vec<ModelParam> {
    let mut out = Vec::new();
    for kind in MODEL_KINDS {
        for model in model_keys(kind) {
            for param in model_params(kind, model) {
                out.push(ModelParam { kind, model, param });
            }
        }
    }
    out
}

/// The values of `params` in their declared order: those in `set`, else the declared default.
pub fn values_of(
    params: &[dem::contact::Param],
    set: &std::collections::BTreeMap<String, f64>,
) -> Vec<f64> {
    params
        .iter()
        .map(|p| *set.get(p.name).unwrap_or(&p.default))
        .collect()
}
