//! A law's four sub-models as one value: what a contact law (`ContactLaw`), a world's
//! configuration (`WorldConfig`) and the typed law of a kernel (`law::Coefs`, the models as
//! types) each hold once, and what is passed whole wherever a law's models go. The rules
//! between the models (which damping fits which normal model, which models keep the contact's
//! one slot) live here, on the runtime form, so that no holder restates them.

use super::{Cohesion, Damping, Normal, Rolling};
use crate::error::DemError;
use serde::{Deserialize, Serialize};

/// The normal model, the damping, the rolling resistance and the cohesion of one law. The
/// runtime form holds the registry's enums; `law::Coefs` holds the models' own types.
///
/// Written as a struct of its four fields: nested in a checkpoint (postcard) it is the four
/// fields in this order, and each model is written by name (`registry!`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SubModels<N = Normal, D = Damping, Ro = Rolling, Co = Cohesion> {
    /// How the elastic normal force grows with the overlap (Hertz in the paper).
    pub normal: N,
    /// How the normal force is damped (the paper's Brilliantov A).
    pub damping: D,
    /// Rolling resistance (none in the paper).
    pub rolling: Ro,
    /// An attraction between touching bodies (none in the paper).
    pub cohesion: Co,
}

impl SubModels {
    /// The paper's models with `damping`: Hertz, no rolling resistance, no cohesion.
    pub fn paper(damping: impl Into<Damping>) -> Self {
        Self {
            normal: Normal::default(),
            damping: damping.into(),
            rolling: Rolling::NONE,
            cohesion: Cohesion::default(),
        }
    }

    /// Every model's parameters checked, and the rules between them: the damping fits the
    /// normal model (`fits`), at most one model keeps the contact's slot (`one_slot`).
    pub fn check(&self) -> Result<(), DemError> {
        self.normal.check()?;
        self.damping.check()?;
        self.fits()?;
        self.one_slot()?;
        self.rolling.check()?;
        self.cohesion.check()
    }

    /// Whether a contact of these models keeps the models' slot (`Springs::model`): a
    /// rolling spring, or the normal model's history.
    pub fn keeps_model_slot(&self) -> bool {
        self.rolling.has_spring() || self.normal.has_history()
    }

    /// At most one model keeps the contact's one slot.
    pub fn one_slot(&self) -> Result<(), DemError> {
        if self.rolling.has_spring() && self.normal.has_history() {
            return Err(DemError::Model(format!(
                "the {} normal model and the {} rolling resistance both keep a history per contact, and a contact holds one: choose one of them",
                self.normal.key(),
                self.rolling.key()
            )));
        }
        Ok(())
    }

    /// Whether the damping can damp the normal model.
    pub fn fits(&self) -> Result<(), DemError> {
        if self.damping.fits(&self.normal) {
            return Ok(());
        }
        Err(DemError::Model(format!(
            "the {} damping cannot damp the {} normal model (it reads a dashpot the normal model does not define)",
            self.damping.key(),
            self.normal.key()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nested in a checkpoint, the four models are written in their fields' order, each by
    /// name: the bytes are those of the four written one after the other.
    #[test]
    fn postcard_writes_the_four_models_in_order() {
        let m = SubModels::paper(1e-5);
        let whole = postcard::to_stdvec(&m).unwrap();
        let mut apart = postcard::to_stdvec(&m.normal).unwrap();
        apart.extend(postcard::to_stdvec(&m.damping).unwrap());
        apart.extend(postcard::to_stdvec(&m.rolling).unwrap());
        apart.extend(postcard::to_stdvec(&m.cohesion).unwrap());
        assert_eq!(whole, apart);
        let back: SubModels = postcard::from_bytes(&whole).unwrap();
        assert_eq!(back, m);
    }
}
