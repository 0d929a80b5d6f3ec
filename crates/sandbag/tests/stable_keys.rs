//! The keys every user's cached beds and reusable runs are found by, pinned: the bed cache key
//! of the paper's default bed and the physics key of the default run. A change that moves them
//! (a key with a default added to the scenario, a model's parameter written where no selected
//! model reads it, a model list reordered) would silently orphan every bed in every user's
//! cache and make every finished run run again; declared model parameters are written only
//! when set, and models are written by name, so that adding a model moves neither.
//!
//! Bumping `setup::cache::BED_REVISION` or the package version moves both on purpose: then
//! update the pins below with the values the failure prints.

use sandbag::files::fnv1a;
use sandbag::setup::cache;
use sandbag::setup::packing::Pour;
use sandbag::setup::scenario::Scenario;
use sandbag::study::reuse::physics_key;

fn keys(s: &Scenario) -> (String, String) {
    let pour = Pour {
        friction: s.bed.deposition_friction,
        rolling: 0.0,
    };
    (
        cache::key(&s.bed_spec()),
        format!("{:016x}", fnv1a(physics_key(s, pour).as_bytes())),
    )
}

#[test]
fn the_paper_beds_cache_key_and_the_default_runs_physics_key_are_pinned() {
    let (bed, run) = keys(&Scenario::paper());
    assert_eq!(
        (bed.as_str(), run.as_str()),
        (PINNED_BED, PINNED_RUN),
        "the default bed's cache key or the default run's physics key moved: every user's cached beds and finished runs would be orphaned (see this file's head)"
    );
}

/// The default bed's key as it was when pinned (sandbag 0.1.0, bed revision 10), the same before
/// the models declared their parameters (computed on the commit before, f599093).
const PINNED_BED: &str = "5d9d3a6217b0007e";
/// The default run's physics key's FNV-1a hash, as it was when pinned.
const PINNED_RUN: &str = "5cb4786d7b4b08e8";

/// Setting a model's declared parameter to its default where the model is selected, or
/// selecting the paper's models by name, moves neither key: the key holds what the physics is.
#[test]
fn naming_the_paper_models_moves_no_key() {
    let s = Scenario::paper();
    let named = s
        .with_sets(&[
            "material.damping_model=brilliantov".into(),
            "material.normal_model=hertz".into(),
        ])
        .unwrap();
    assert_eq!(keys(&s), keys(&named));
    let viscous = s
        .with_sets(&["material.damping_model=viscous".into()])
        .unwrap();
    assert_ne!(
        keys(&s).0,
        keys(&viscous).0,
        "another damping is another bed"
    );
}
