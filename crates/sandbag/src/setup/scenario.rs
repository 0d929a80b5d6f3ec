//! The scenario: every input of a run, typed, with the paper's values as defaults, read from
//! TOML and `--set key=value` overrides. Unknown keys are refused with the nearest valid key.

use crate::setup::bed::{BedSpec, Preparation};
use crate::setup::bed::{DEFAULT_DAMPING, DEFAULT_NORMAL, DEFAULT_ROLLING};
pub use crate::setup::models::{MODEL_KINDS, ModelParam, model_keys, model_params};
use crate::setup::packing::{Measure, Target};
use dem::contact::law::Model as _;
use dem::{Material, Precision, ShearForm};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct Scenario {
    pub container: Container,
    pub particles: ParticleSizes,
    pub material: MaterialKeys,
    pub bed: BedKeys,
    pub projectile: Projectile,
    pub run: Run,
    pub output: Output,
    /// Walls of the user's own (`[[meshes]]`): each a named STL mesh, fixed or moving at a
    /// prescribed velocity during the drop, its force and torque in `timeseries.csv`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub meshes: Vec<NamedMesh>,
}

/// One `[[meshes]]` table: a wall made of a mesh, with a name its columns carry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NamedMesh {
    /// Letters, digits, `_` and `-`: its columns are `<name>_fx_N` ... in `timeseries.csv`.
    pub name: String,
    /// An STL file (binary or ASCII), read against the folder of the file that names it.
    pub file: String,
    /// The file's unit in m; then degrees about x, y, z (fixed axes); then metres.
    pub scale: f64,
    pub rotation: [f64; 3],
    pub offset: [f64; 3],
    /// Friction with the grains.
    pub friction: f64,
    /// Its Young's modulus (Pa) and Poisson's ratio (unset: the grains', as the paper's
    /// walls); its contacts damped as the walls' are.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub young: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poisson: Option<f64>,
    /// Its prescribed velocity (m/s) from the drop's start (zero: fixed).
    pub velocity: [f64; 3],
    /// Degrees within which two of its contacts' normals are one contact.
    pub smooth_angle: f64,
}

impl Default for NamedMesh {
    fn default() -> Self {
        Self {
            name: String::new(),
            file: String::new(),
            scale: 1.0,
            rotation: [0.0; 3],
            offset: [0.0; 3],
            friction: 0.15,
            young: None,
            poisson: None,
            velocity: [0.0; 3],
            smooth_angle: 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Container {
    /// Inner radius of the cylinder (m).
    pub radius: f64,
    /// Height of the cylinder (m).
    pub height: f64,
    /// An STL file (binary or ASCII) in place of the cylinder and the plate during the drop
    /// (`setup::meshes`): its flat bottom is the plate. Unset: the analytic container. The
    /// `mesh_*` keys place it; each is left out of `scenario.toml` while unset, so that runs
    /// from before them keep their physics key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// The file's units in m (1e-3 for a file in mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_scale: Option<f64>,
    /// Degrees about x, then y, then z (fixed axes), after the scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_rotation: Option<[f64; 3]>,
    /// Metres, after the rotation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_offset: Option<[f64; 3]>,
    /// Degrees within which two contacts' normals are one contact (a curved wall of facets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_smooth_angle: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleSizes {
    /// Grain diameters are uniform in [diameter_min, diameter_max] (m).
    pub diameter_min: f64,
    pub diameter_max: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
// (Unknown keys are refused before serde sees them, by `set_in`: `flatten` rules out
// `deny_unknown_fields`.)
#[serde(default)]
pub struct MaterialKeys {
    pub young: f64,
    pub poisson: f64,
    pub density: f64,
    /// Coefficient of restitution the damping A is calibrated to.
    pub restitution: f64,
    /// Grain-grain friction during the run.
    pub friction: f64,
    /// Grain-wall friction (the paper's mu_pw, which it gives for the cylinder wall).
    pub wall_friction: f64,
    /// Grain-plate friction (unset: `wall_friction`). The paper names no friction for the
    /// bottom plate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate_friction: Option<f64>,
    /// "mindlin" (G* = G/(2(2-nu))) or "as-printed" (the paper's G/(2(1-nu))).
    pub shear_form: ShearForm,
    /// Speed (m/s) of the grain-pair collision used to calibrate A.
    pub calibration_speed: f64,
    /// The damping model, by its key in the engine's list (`dem::Damping::KEYS`: the
    /// paper's "brilliantov", "tsuji", ...).
    pub damping_model: String,
    /// Rolling friction coefficient mu_r of every contact; 0: no rolling resistance (the
    /// paper).
    pub rolling_friction: f64,
    /// The rolling resistance, by its key (`dem::Rolling::KEYS`: "epsd2", an elastic-plastic
    /// spring, LIGGGHTS `epsd2`; "constant-torque", LIGGGHTS `cdt`). Read when
    /// `rolling_friction` > 0.
    pub rolling_model: String,
    /// The normal model, by its key (`dem::Normal::KEYS`: "hertz", the paper's eqs. 1, 4;
    /// "hooke", a linear spring-dashpot, LIGGGHTS `model hooke`, k_t = 2/7 k_n).
    pub normal_model: String,
    /// k_n of the Hooke model (N/m); 0: LIGGGHTS' rule, the linear spring whose largest
    /// overlap in a head-on impact of the mean grain pair at the projectile's impact speed is
    /// Hertz's. Read when `normal_model` = "hooke".
    pub hooke_stiffness: f64,
    /// Cohesion energy density k_c of every contact (J/m^3; SJKR, LIGGGHTS `cohesion sjkr`);
    /// 0: no cohesion (the paper).
    pub cohesion_energy_density: f64,
    /// The cohesion model, by its key (`dem::Cohesion::KEYS`: "none", "sjkr"). Unset: the
    /// model whose declared parameter is set (`cohesion_energy_density` > 0: "sjkr"), else
    /// none. Unset leaves it out of `scenario.toml`, so that runs from before the key keep
    /// their physics key (`study::reuse`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cohesion_model: Option<String>,
    /// The parameters the engine's models declare (`dem::contact::Param`), each as
    /// `material.<name>`, that the scenario sets: written only when set, so that a scenario
    /// of the paper's models keeps the text (and the runs their physics key) it had before any
    /// model declared one (`model_params`).
    #[serde(flatten)]
    pub models: std::collections::BTreeMap<String, f64>,
}

/// Keys that may be unset (their default follows another key's value), with the kind of
/// value they take.
/// The keys that name a file, anchored to the folder of the file that names them
/// (`Scenario::anchor_paths`, a study's `anchor_paths`).
pub const PATH_KEYS: [&str; 3] = ["bed.from", "container.mesh", "projectile.mesh"];

const OPTIONAL_KEYS: [(&str, &str); 16] = [
    ("projectile.mesh", "a string"),
    ("projectile.mesh_scale", "a number"),
    ("projectile.mesh_rotation", "a list"),
    ("projectile.mesh_smooth_angle", "a number"),
    ("projectile.vertex_radius", "a number"),
    ("container.mesh", "a string"),
    ("container.mesh_scale", "a number"),
    ("container.mesh_rotation", "a list"),
    ("container.mesh_offset", "a list"),
    ("container.mesh_smooth_angle", "a number"),
    ("material.plate_friction", "a number"),
    ("material.cohesion_model", "a string"),
    ("bed.packing_fraction", "a number"),
    ("bed.deposition_rolling_friction", "a number"),
    ("projectile.young", "a number"),
    ("projectile.poisson", "a number"),
];

/// (Unknown keys are refused before serde sees them, by `set_in`; `flatten` rules out
/// `deny_unknown_fields` here.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BedKeys {
    /// Target height of the settled bed's top surface (m); 0 = no bed.
    pub thickness: f64,
    /// A LAMMPS/LIGGGHTS data file (atom_style granular, `.xz` accepted) to use as the bed
    /// instead of preparing one; its thickness is measured. Empty: prepare.
    pub from: String,
    /// Grain-grain friction while depositing (sets the packing fraction C0).
    pub deposition_friction: f64,
    /// Rolling resistance (`epsd2` mu_r) while depositing only: with `deposition_friction`,
    /// loosens the bed below what friction alone gives; removed before the run, the bed then
    /// brought to rest again. Unset (or 0): none beyond `material.rolling_friction`. Unset
    /// leaves it out of `scenario.toml`, so that runs from before the key keep their physics
    /// key (`study::reuse`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deposition_rolling_friction: Option<f64>,
    /// Target packing fraction C0 of the bed as deposited: the deposition friction that gives
    /// it is searched for (`setup::packing`), starting from `deposition_friction`. Unset:
    /// `deposition_friction` as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing_fraction: Option<f64>,
    /// How close to `packing_fraction` the deposited bed must come.
    pub packing_tolerance: f64,
    /// Which C0 `packing_fraction` is: "core" (away from the walls, plate and surface) or
    /// "global" (solid volume over pi R^2 H).
    pub packing_measure: Measure,
    /// How the surface is found: "median-column-top" (the median over columns of the highest
    /// grain top) or "top-layer-mean" (the mean of the columns' highest centres plus a mean
    /// radius). The paper does not say. It moves the surface used for the release, the crater
    /// depth and the drop's `surface_m`; the cut of a thinner bed is the same.
    pub surface: SurfaceDefinition,
    /// When the grains' friction goes from `deposition_friction` to `material.friction`:
    /// "slow" (the paper's §4.1: changed over `friction_ramp_time` after deposition, lowered
    /// slowly, raised at once, then the bed brought to rest again) or "at-release" (the bed
    /// as deposited, its structure frozen, the friction set when the projectile is released:
    /// a control that changes the friction alone).
    pub friction_change: FrictionChange,
    /// generation_fraction, count_fraction, rest_speed, rest_energy, max_settle_time,
    /// friction_ramp_time: see `Preparation`.
    #[serde(flatten)]
    pub prep: Preparation,
    /// Cut the bed from the settled bed of this thickness (same other keys) and re-settle it,
    /// instead of depositing it on its own (m; 0: deposit). Thickness studies use it: one
    /// deposition serves every thinner case.
    pub parent_thickness: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Projectile {
    pub diameter: f64,
    pub mass: f64,
    /// Young's modulus (Pa) and Poisson's ratio (unset: the grains'). The paper names no
    /// material for the projectile; its density follows from `mass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson: Option<f64>,
    /// Height above the bed surface at release (m) of the projectile's lowest point or of its
    /// centre (`release_height_reference`).
    pub release_height: f64,
    /// "bottom" (the lowest point, as we read §3) or "centre": §2.2 defines H1 as the height
    /// of the centre of mass above the bed surface ("其质心位置距颗粒层表面的高度 H₁").
    pub release_height_reference: ReleaseReference,
    /// Downward speed at release (m/s).
    pub speed: f64,
    /// Friction with the grains and with the walls.
    pub friction: f64,
    pub wall_friction: f64,
    /// A closed STL mesh (binary or ASCII) as the projectile in place of the sphere: a rigid
    /// body of `mass` spread uniformly through it (its inertia from the shape), dropped with
    /// its centre of mass on the axis and its lowest point where the sphere's would be.
    /// `diameter` stays the size the analyses use. The `mesh_*` keys and `vertex_radius`
    /// shape it; each is left out of `scenario.toml` while unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// The file's units in m (1e-3 for a file in mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_scale: Option<f64>,
    /// Degrees about x, then y, then z (fixed axes), after the scale: its attitude at release.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_rotation: Option<[f64; 3]>,
    /// Degrees within which two of its contacts' normals are one contact (a curved side of
    /// facets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_smooth_angle: Option<f64>,
    /// The radius of the sphere each vertex meets the walls and the plate with (m; unset:
    /// the smallest grain's radius). The body's faces and edges meet only the grains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertex_radius: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Run {
    pub seed: u64,
    /// Worker threads; 0 = all cores.
    pub threads: usize,
    /// dt = alpha t_max (eq. 6). Above 1 (past the stability limit t_max) only with
    /// `allow_unstable_dt = true`.
    pub alpha: f64,
    /// Accept alpha > 1 (a warning is printed).
    pub allow_unstable_dt: bool,
    pub skin: f64,
    pub gravity: f64,
    /// Longest simulated time after first contact (s).
    pub duration: f64,
    /// At rest after the impact: projectile speed below this (m/s) ...
    pub rest_speed: f64,
    /// ... and mean kinetic energy per grain below this (J).
    pub rest_energy: f64,
    /// End the run once, for this long (s), the projectile has moved up touching nothing and
    /// the plate's force has stayed below 5 % of its rise to its peak, if the projectile's
    /// free flight cannot bring it back down before `duration` is up: the impact is over and
    /// nothing a study reads (peaks, impact duration, crater depth) can change. 0 turns this
    /// rule off (a run still ends at rest, or risen clear of the bed: `RunEnd::ReboundClear`). (Replayed on 323 full-window runs: every peak, duration and crater
    /// the same; 26-33 % less simulated grain-time; results/speed-2026-12-16/README.md.)
    pub rebound_quiet_time: f64,
    /// A contact overlap above this fraction of the smaller radius stops the run as diverged.
    /// Grains pinched between the projectile and the plate of a thin bed reach 15-30 % (kN on
    /// one grain), so the default is a blow-up guard, not a bound on Hertz theory's validity.
    pub max_overlap: f64,
    /// The drop's grain-pair law in "f64" (the default) or "f32", an accuracy option for speed
    /// (`dem::Precision`; the bed is prepared in f64 either way).
    pub law_precision: Precision,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Time-series sample interval (s); forces are the maxima over each interval.
    pub sample_interval: f64,
    /// Simulated time between checkpoints of the drop (s); 0: only on Ctrl-C / SIGTERM.
    pub checkpoint_interval: f64,
    /// Contact snapshots: "peak" (the largest bottom force), "P_a", "P_b", or times since
    /// release in seconds as strings ("57.2e-3"). Each is written to snapshots/ (contacts CSV,
    /// force chains, plate pressure, force PDF) and vtk/.
    pub snapshots: Vec<String>,
    /// Simulated time between VTK frames of the drop (s); 0: none.
    pub vtk_interval: f64,
    /// Force chains: contacts above this many times the mean contact force.
    pub chain_threshold: f64,
    /// Force chains: width of the vertical slab through the axis (m).
    pub slab_width: f64,
    /// Sum the energy budget (where the energy goes: damping, friction, rolling, stored,
    /// kinetic) at every sample: extra columns in timeseries.csv, fractions in summary.json.
    /// Off by default: it costs about 15 % of a drop's time (8 % for the losses in the force
    /// pass, the rest a pass over the contacts per sample). The built-in factor studies turn
    /// it on.
    pub energy_budget: bool,
    /// Coarse-grained fields of each snapshot: the Gaussian kernel's standard deviation (m).
    pub cg_width: f64,
}

impl Default for Container {
    fn default() -> Self {
        Self {
            radius: 0.095,
            height: 0.30,
            mesh: None,
            mesh_scale: None,
            mesh_rotation: None,
            mesh_offset: None,
            mesh_smooth_angle: None,
        }
    }
}
impl Default for ParticleSizes {
    fn default() -> Self {
        Self {
            diameter_min: 4.0e-3,
            diameter_max: 5.0e-3,
        }
    }
}
impl Default for MaterialKeys {
    fn default() -> Self {
        let m = Material::paper_glass();
        Self {
            young: m.young,
            poisson: m.poisson,
            density: m.density,
            restitution: 0.8,
            friction: 0.5,
            wall_friction: 0.15,
            plate_friction: None,
            shear_form: ShearForm::Mindlin,
            calibration_speed: crate::REFERENCE_SPEED,
            damping_model: DEFAULT_DAMPING.into(),
            rolling_friction: 0.0,
            rolling_model: DEFAULT_ROLLING.into(),
            normal_model: DEFAULT_NORMAL.into(),
            hooke_stiffness: 0.0,
            cohesion_energy_density: 0.0,
            cohesion_model: None,
            models: Default::default(),
        }
    }
}
impl Default for BedKeys {
    fn default() -> Self {
        let b = BedSpec::paper(0.02);
        Self {
            thickness: b.thickness,
            from: String::new(),
            deposition_friction: b.deposition_friction,
            deposition_rolling_friction: None,
            packing_fraction: None,
            packing_tolerance: 0.005,
            packing_measure: Measure::Core,
            surface: SurfaceDefinition::MedianColumnTop,
            friction_change: FrictionChange::Slow,
            prep: b.prep,
            parent_thickness: 0.0,
        }
    }
}
impl Default for Projectile {
    fn default() -> Self {
        Self {
            diameter: 0.05,
            mass: 0.3,
            young: None,
            poisson: None,
            release_height: 0.30,
            release_height_reference: ReleaseReference::Bottom,
            speed: 5.0,
            friction: 0.5,
            wall_friction: 0.15,
            mesh: None,
            mesh_scale: None,
            mesh_rotation: None,
            mesh_smooth_angle: None,
            vertex_radius: None,
        }
    }
}
impl Default for Run {
    fn default() -> Self {
        Self {
            seed: 1,
            threads: 0,
            alpha: 0.2,
            allow_unstable_dt: false,
            skin: 1.0e-3,
            gravity: 9.81,
            duration: 0.05,
            rest_speed: 0.01,
            rest_energy: 1e-8,
            rebound_quiet_time: 2e-3,
            max_overlap: 0.5,
            law_precision: Precision::F64,
        }
    }
}
impl Default for Output {
    fn default() -> Self {
        Self {
            sample_interval: 1.0e-5,
            checkpoint_interval: 0.01,
            snapshots: Vec::new(),
            vtk_interval: 0.0,
            chain_threshold: 1.0,
            slab_width: 0.01,
            energy_budget: false,
            cg_width: 2.25e-3,
        }
    }
}

/// Which point of the projectile `projectile.release_height` is measured to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReleaseReference {
    #[default]
    Bottom,
    Centre,
}

/// How the bed's surface (its thickness H, the release and the crater depth) is found
/// (`bed.surface`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceDefinition {
    /// The median over columns of side 2 d_mean of the highest grain top z + r.
    #[default]
    MedianColumnTop,
    /// The mean over the same columns of the highest grain centre, plus the mean radius.
    TopLayerMean,
}

/// When the friction of the run replaces the deposition friction (`bed.friction_change`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionChange {
    /// After deposition, as part of the bed's preparation (the paper).
    #[default]
    Slow,
    /// At release: the deposited bed is hit with the run's friction.
    AtRelease,
}

/// What `output.snapshots` asks for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum When {
    /// The largest bottom force of the run.
    Peak,
    /// The largest bottom force while the projectile is on the plate (within d_max).
    PA,
    /// The largest bottom force before the projectile first gets there.
    PB,
    /// The first sample at or after this time since release (s).
    At(f64),
}

impl When {
    /// A token of `output.snapshots`; the error says what is valid.
    pub fn parse(token: &str) -> Result<Self, BadWhen> {
        match token.trim() {
            "peak" => Ok(When::Peak),
            "P_a" | "Pa" | "p_a" => Ok(When::PA),
            "P_b" | "Pb" | "p_b" => Ok(When::PB),
            t => match t.parse::<f64>() {
                Ok(x) if x > 0.0 && x.is_finite() => Ok(When::At(x)),
                _ => Err(BadWhen(format!(
                    "{t:?}: expected peak, P_a, P_b or a time since release in seconds (> 0)"
                ))),
            },
        }
    }

    pub fn label(&self) -> String {
        match self {
            When::Peak => "peak".into(),
            When::PA => "P_a".into(),
            When::PB => "P_b".into(),
            When::At(t) => format!("t={:.4}ms", t * 1e3),
        }
    }
}

/// A snapshot time that is not one (see `When::parse`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct BadWhen(pub String);

/// The range of `material.calibration_speed` (m/s).
pub const MIN_CALIBRATION_SPEED: f64 = 1e-4;
pub const MAX_CALIBRATION_SPEED: f64 = 1e3;

/// The longest `run.duration` (s).
pub const MAX_DURATION: f64 = 10.0;

/// The most simulated time one settle of a bed's preparation may take (s): `bed.max_settle_time`.
pub const MAX_SETTLE_TIME: f64 = 10.0;

/// The most heaps one angle-of-repose measurement pours (`sandbag repose --realisations`, a
/// study's `analysis.repose_heaps`): each is a pour of minutes.
pub const MAX_HEAPS: usize = 1000;

/// The most overlap, as a fraction of the reduced radius, that cohesion may hold two resting
/// grains at (a fifth of the preparation's divergence threshold, `bed::BED_MAX_OVERLAP`).
pub const MAX_COHESIVE_SINK: f64 = 0.05;

/// The most of the smallest grain's radius the projectile may travel in one time step.
pub const MAX_STEP_TRAVEL: f64 = 0.1;

/// The most simulated time a friction change may be spread over (s).
pub const MAX_FRICTION_RAMP_TIME: f64 = 1.0;
/// The longest sample interval (s): about 640 steps of the paper's, the longest a run goes
/// without looking at Ctrl-C.
pub const MAX_SAMPLE_INTERVAL: f64 = 1.0e-3;
/// The most samples a run's `run.duration` may hold (`output.sample_interval`).
pub const MAX_SAMPLES: f64 = 1.0e7;

/// The most worker threads a run may ask for (`run.threads`, `--threads`).
pub const MAX_THREADS: usize = 1024;

/// Names of the built-in presets.
pub const PRESETS: [&str; 2] = ["paper", "paper-validation"];

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    // (Each message goes through `in_words`: serde's Rust type names told as numbers.)
    #[error("unknown key `{key}`{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    UnknownKey {
        key: String,
        suggestion: Option<String>,
    },
    #[error("{key} = {value}: {}", in_words(why))]
    BadValue {
        key: String,
        value: String,
        why: String,
    },
    #[error("--set `{0}`: expected KEY=VALUE, e.g. bed.thickness=0.008")]
    BadSet(String),
    #[error("{}", in_words(.0))]
    Toml(String),
    #[error("unknown preset `{0}` (presets: paper, paper-validation)")]
    UnknownPreset(String),
    /// A study's base scenario that cannot be read.
    #[error("{0}")]
    Base(String),
}

/// A parser's message in a user's words: serde names the Rust type it wanted ("expected
/// usize"), which a user of a scenario file should not need to know.
pub fn in_words(message: &str) -> String {
    message
        .replace("expected usize", "expected a whole number >= 0")
        .replace("expected u64", "expected a whole number >= 0")
        .replace("expected u32", "expected a whole number >= 0")
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected a whole number")
}

impl Scenario {
    /// §3-5 of the paper: m = 0.3 kg, V0 = 5 m/s, released 0.30 m above the bed, H = 2 cm.
    pub fn paper() -> Self {
        Self::default()
    }

    /// §2.2: M = 0.167 kg released 0.50 m above the bed at rest.
    pub fn paper_validation() -> Self {
        let mut s = Self::default();
        s.projectile.mass = 0.167;
        s.projectile.release_height = 0.50;
        s.projectile.speed = 0.0;
        s
    }

    pub fn preset(name: &str) -> Result<Self, ScenarioError> {
        match name {
            "paper" => Ok(Self::paper()),
            "paper-validation" => Ok(Self::paper_validation()),
            _ => Err(ScenarioError::UnknownPreset(name.into())),
        }
    }

    /// A relative `bed.from`, `container.mesh` or `projectile.mesh` (`PATH_KEYS`) made absolute against `dir`, the folder of the file that names
    /// it (as a study's `base`), so that the same file is read whatever folder a command runs
    /// from, and a run folder's `scenario.toml` still names it when resumed from elsewhere.
    pub fn anchor_paths(&mut self, dir: &std::path::Path) {
        self.bed.from = anchor(dir, &self.bed.from);
        if let Some(m) = &mut self.container.mesh {
            *m = anchor(dir, m);
        }
        if let Some(m) = &mut self.projectile.mesh {
            *m = anchor(dir, m);
        }
        for m in &mut self.meshes {
            m.file = anchor(dir, &m.file);
        }
    }

    /// Every dotted key of a scenario.
    pub fn keys() -> Vec<String> {
        let v = toml::Value::try_from(Scenario::default()).expect("scenario serialises");
        let mut out: Vec<String> = OPTIONAL_KEYS.iter().map(|k| k.0.to_string()).collect();
        out.extend(declared_params().iter().map(ModelParam::key));
        if let toml::Value::Table(t) = v {
            for (sec, inner) in t {
                if let toml::Value::Table(inner) = inner {
                    for k in inner.keys() {
                        out.push(format!("{sec}.{k}"));
                    }
                }
            }
        }
        out
    }

    /// Parse a TOML text over the defaults of `base`.
    pub fn from_toml(text: &str, base: &Scenario) -> Result<Self, ScenarioError> {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ScenarioError::Toml(e.to_string()))?;
        let mut merged = base.to_table();
        let mut meshes = None;
        for (sec, v) in table {
            match v {
                toml::Value::Table(inner) => {
                    for (k, v) in inner {
                        merged = set_in(merged, &format!("{sec}.{k}"), v)?;
                    }
                }
                toml::Value::Array(list) if sec == "meshes" => meshes = Some(named_meshes(list)?),
                _ => return Err(unknown(&sec)),
            }
        }
        let mut s = Self::from_table(merged)?;
        if let Some(m) = meshes {
            // A file's `[[meshes]]` replace the base's.
            s.meshes = m;
        }
        Ok(s)
    }

    /// Apply `key=value` overrides (value in TOML syntax; a bare word is taken as a string).
    pub fn with_sets(&self, sets: &[String]) -> Result<Self, ScenarioError> {
        let mut t = self.to_table();
        for s in sets {
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| ScenarioError::BadSet(s.clone()))?;
            let (k, v) = (k.trim(), v.trim());
            let value = match format!("v = {v}").parse::<toml::Table>() {
                Ok(mut t) => t.remove("v").expect("just parsed"),
                // Not TOML: a number with a unit (`8mm`) for a key with one, else a word.
                Err(_) => match crate::setup::keys::doc(k).map(|d| d.unit) {
                    Some(u) if !u.is_empty() && !matches!(u, "text" | "bool" | "list") => {
                        let x = crate::setup::keys::with_unit(v, u).map_err(|why| {
                            ScenarioError::BadValue {
                                key: k.to_string(),
                                value: v.to_string(),
                                why,
                            }
                        })?;
                        toml::Value::Float(x)
                    }
                    _ => toml::Value::String(v.to_string()),
                },
            };
            t = set_in(t, k, value)?;
        }
        Self::from_table(t)
    }

    /// Apply typed overrides (dotted key, TOML value), as `with_sets` does for text.
    pub fn with_values(&self, values: &[(String, toml::Value)]) -> Result<Self, ScenarioError> {
        let mut t = self.to_table();
        for (k, v) in values {
            t = set_in(t, k, v.clone())?;
        }
        Self::from_table(t)
    }

    /// A preset name, or else a scenario file (read over the defaults).
    pub fn preset_or_file(name: &str) -> Result<Self, ScenarioError> {
        if PRESETS.contains(&name) {
            return Self::preset(name);
        }
        let text = crate::files::read_input_text(
            std::path::Path::new(name),
            crate::files::MAX_TEXT_INPUT_BYTES,
        )
        .map_err(|e| {
            ScenarioError::Base(format!(
                "base = {name:?}: not a preset ({}) and not a readable file: {e}",
                PRESETS.join(", ")
            ))
        })?;
        let mut s = Self::from_toml(&text, &Self::default())
            .map_err(|e| ScenarioError::Base(format!("{name}: {e}")))?;
        s.anchor_paths(
            std::path::Path::new(name)
                .parent()
                .unwrap_or(std::path::Path::new(".")),
        );
        Ok(s)
    }

    fn to_table(&self) -> toml::Table {
        match toml::Value::try_from(self).expect("scenario serialises") {
            toml::Value::Table(t) => t,
            _ => unreachable!("a struct serialises to a table"),
        }
    }

    fn from_table(t: toml::Table) -> Result<Self, ScenarioError> {
        let s: Scenario =
            toml::Value::Table(t.clone())
                .try_into()
                .map_err(|e: toml::de::Error| {
                    // serde's message does not say which key: find it by trying each key alone on top
                    // of the defaults.
                    let defaults = Scenario::default().to_table();
                    for (sec, inner) in &t {
                        let toml::Value::Table(inner) = inner else {
                            continue;
                        };
                        for (k, v) in inner {
                            let mut one = defaults.clone();
                            if let Some(toml::Value::Table(d)) = one.get_mut(sec) {
                                d.insert(k.clone(), v.clone());
                            }
                            if let Err(e1) = toml::Value::Table(one).try_into::<Scenario>() {
                                return ScenarioError::BadValue {
                                    key: format!("{sec}.{k}"),
                                    value: v.to_string(),
                                    why: e1.message().to_string(),
                                };
                            }
                        }
                    }
                    ScenarioError::Toml(e.message().to_string())
                })?;
        s.validate()?;
        Ok(s)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scenario serialises")
    }

    /// Check every value; the error names the key, the value and what is valid. Pure: the
    /// same scenario is accepted or refused on any machine (what it needs of this one,
    /// memory, is `check_resources`, asked when work starts).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validate_geometry()?;
        self.validate_materials()?;
        self.validate_bed()?;
        self.validate_projectile()?;
        self.validate_run()?;
        self.validate_output()?;
        self.validate_together()
    }

    /// Whether this machine can run the scenario: the memory its bed needs (about
    /// `BYTES_PER_GRAIN` a grain) against what is available now. Asked when a run or a
    /// study starts, not when a scenario is read.
    pub fn check_resources(&self) -> Result<(), ScenarioError> {
        let spec = self.bed_spec();
        let n = spec.estimated_count();
        if let Err(why) = memory_for(n) {
            return bad(
                "bed.thickness",
                self.bed.thickness,
                &format!("needs about {why}"),
            );
        }
        if self.deposits_a_bed() {
            let grid = crate::setup::bed::generation_grid_bytes(&spec, n);
            let have = available_memory_bytes();
            if grid > 0.25 * have {
                return bad(
                    "bed.generation_fraction",
                    self.bed.prep.generation_fraction,
                    &format!(
                        "spreads the {n} grains over a cloud {:.3e} m tall whose placement grid needs {:.1} GiB, more than a quarter of the {:.1} GiB of memory available: raise it (or narrow container.radius)",
                        crate::setup::bed::cloud_height(&spec, n),
                        grid / 1073741824.0,
                        have / 1073741824.0
                    ),
                );
            }
        }
        Ok(())
    }

    /// The container and the grain sizes.
    fn validate_geometry(&self) -> Result<(), ScenarioError> {
        pos("container.radius", self.container.radius)?;
        pos("container.height", self.container.height)?;
        pos("particles.diameter_min", self.particles.diameter_min)?;
        pos("particles.diameter_max", self.particles.diameter_max)?;
        if self.particles.diameter_min > self.particles.diameter_max {
            return bad(
                "particles.diameter_min",
                self.particles.diameter_min,
                "must be <= particles.diameter_max",
            );
        }
        if self.particles.diameter_max >= self.container.radius {
            return bad(
                "particles.diameter_max",
                self.particles.diameter_max,
                "must be smaller than container.radius",
            );
        }
        self.validate_mesh()?;
        self.validate_projectile_mesh()?;
        self.validate_named_meshes()
    }

    /// The `[[meshes]]` tables' values (their files are read when a run starts).
    fn validate_named_meshes(&self) -> Result<(), ScenarioError> {
        let text = |key: String, v: String, why: &str| {
            Err(ScenarioError::BadValue {
                key,
                value: v,
                why: why.into(),
            })
        };
        // The container's plate and wall, then these, then a mesh projectile's surface.
        let room = dem::state::walls::MAX_WALLS - 3;
        if self.meshes.len() > room {
            return text(
                "meshes".into(),
                format!("{} tables", self.meshes.len()),
                &format!(
                    "at most {room} (the engine holds 8 walls and meshes, the container and a mesh projectile take 3)"
                ),
            );
        }
        for (i, m) in self.meshes.iter().enumerate() {
            let key = |k: &str| format!("meshes[{i}].{k}");
            let good = !m.name.is_empty()
                && m.name.len() <= 64
                && (m.name.chars()).all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !good {
                return text(
                    key("name"),
                    format!("{:?}", m.name),
                    "must be 1 to 64 letters, digits, '_' or '-' (it names the mesh's columns)",
                );
            }
            if self.meshes[..i].iter().any(|o| o.name == m.name) {
                return text(
                    key("name"),
                    format!("{:?}", m.name),
                    "is the name of an earlier mesh",
                );
            }
            if m.file.is_empty() {
                return text(key("file"), "\"\"".into(), "must name an STL file");
            }
            pos(&key("scale"), m.scale)?;
            nonneg(&key("friction"), m.friction)?;
            if let Some(e) = m.young {
                pos(&key("young"), e)?;
            }
            if let Some(nu) = m.poisson
                && !(nu > -1.0 && nu < 0.5)
            {
                return bad(&key("poisson"), nu, "must be in (-1, 0.5)");
            }
            for (k, v) in [
                ("rotation", m.rotation),
                ("offset", m.offset),
                ("velocity", m.velocity),
            ] {
                if v.iter().any(|x| !x.is_finite()) {
                    return text(key(k), format!("{v:?}"), "must be three finite numbers");
                }
            }
            if !(0.0..90.0).contains(&m.smooth_angle) {
                return bad(
                    &key("smooth_angle"),
                    m.smooth_angle,
                    "must be in [0, 90) degrees",
                );
            }
        }
        Ok(())
    }

    /// The container mesh's placement (its file is read when a run starts).
    fn validate_mesh(&self) -> Result<(), ScenarioError> {
        let c = &self.container;
        let text = |key: &str, v: String, why: &str| {
            Err(ScenarioError::BadValue {
                key: key.into(),
                value: v,
                why: why.into(),
            })
        };
        let given = c.mesh.as_deref().is_some_and(|m| !m.is_empty());
        if c.mesh.as_deref() == Some("") {
            return text(
                "container.mesh",
                "\"\"".into(),
                "must name an STL file (leave the key out for the analytic container)",
            );
        }
        if !given {
            for (key, set) in [
                ("container.mesh_scale", c.mesh_scale.is_some()),
                ("container.mesh_rotation", c.mesh_rotation.is_some()),
                ("container.mesh_offset", c.mesh_offset.is_some()),
                ("container.mesh_smooth_angle", c.mesh_smooth_angle.is_some()),
            ] {
                if set {
                    return text(key, "set".into(), "places container.mesh, which is not set");
                }
            }
            return Ok(());
        }
        if let Some(x) = c.mesh_scale {
            pos("container.mesh_scale", x)?;
        }
        for (key, v) in [
            ("container.mesh_rotation", c.mesh_rotation),
            ("container.mesh_offset", c.mesh_offset),
        ] {
            if let Some(v) = v
                && v.iter().any(|x| !x.is_finite())
            {
                return text(key, format!("{v:?}"), "must be three finite numbers");
            }
        }
        if let Some(a) = c.mesh_smooth_angle
            && !(0.0..90.0).contains(&a)
        {
            return bad(
                "container.mesh_smooth_angle",
                a,
                "must be in [0, 90) degrees",
            );
        }
        Ok(())
    }

    /// The projectile mesh's keys (its file is read when a run starts).
    fn validate_projectile_mesh(&self) -> Result<(), ScenarioError> {
        let p = &self.projectile;
        let text = |key: &str, v: String, why: &str| {
            Err(ScenarioError::BadValue {
                key: key.into(),
                value: v,
                why: why.into(),
            })
        };
        if p.mesh.as_deref() == Some("") {
            return text(
                "projectile.mesh",
                "\"\"".into(),
                "must name an STL file (leave the key out for the sphere)",
            );
        }
        if p.mesh.is_none() {
            for (key, set) in [
                ("projectile.mesh_scale", p.mesh_scale.is_some()),
                ("projectile.mesh_rotation", p.mesh_rotation.is_some()),
                (
                    "projectile.mesh_smooth_angle",
                    p.mesh_smooth_angle.is_some(),
                ),
                ("projectile.vertex_radius", p.vertex_radius.is_some()),
            ] {
                if set {
                    return text(
                        key,
                        "set".into(),
                        "shapes projectile.mesh, which is not set",
                    );
                }
            }
            return Ok(());
        }
        if let Some(x) = p.mesh_scale {
            pos("projectile.mesh_scale", x)?;
        }
        if let Some(x) = p.vertex_radius {
            pos("projectile.vertex_radius", x)?;
        }
        if let Some(v) = p.mesh_rotation
            && v.iter().any(|x| !x.is_finite())
        {
            return text(
                "projectile.mesh_rotation",
                format!("{v:?}"),
                "must be three finite numbers",
            );
        }
        if let Some(a) = p.mesh_smooth_angle
            && !(0.0..90.0).contains(&a)
        {
            return bad(
                "projectile.mesh_smooth_angle",
                a,
                "must be in [0, 90) degrees",
            );
        }
        Ok(())
    }

    /// The grains' material and contact models, the projectile's own constants.
    fn validate_materials(&self) -> Result<(), ScenarioError> {
        self.validate_models()?;
        pos("material.young", self.material.young)?;
        let nu = self.material.poisson;
        if !(nu > -1.0 && nu < 0.5) {
            return bad("material.poisson", nu, "must lie in (-1, 0.5)");
        }
        pos("material.density", self.material.density)?;
        let e = self.material.restitution;
        if !(e > 0.0 && e <= 1.0) {
            return bad("material.restitution", e, "must lie in (0, 1]");
        }
        nonneg("material.friction", self.material.friction)?;
        nonneg("material.wall_friction", self.material.wall_friction)?;
        if let Some(mu) = self.material.plate_friction {
            nonneg("material.plate_friction", mu)?;
        }
        let v = self.material.calibration_speed;
        if !(MIN_CALIBRATION_SPEED..=MAX_CALIBRATION_SPEED).contains(&v) {
            // A collision's duration grows as v^(-1/5): at 1e-300 m/s the calibration would
            // never end.
            return bad(
                "material.calibration_speed",
                v,
                &format!(
                    "must lie in [{MIN_CALIBRATION_SPEED}, {MAX_CALIBRATION_SPEED}] m/s (the paper's grains move at 0.1-5 m/s)"
                ),
            );
        }
        let mu_r = self.material.rolling_friction;
        if !(mu_r >= 0.0 && mu_r <= 1.0) {
            return bad(
                "material.rolling_friction",
                mu_r,
                "must lie in [0, 1] (0: no rolling resistance)",
            );
        }
        let k = self.material.hooke_stiffness;
        if !(k >= 0.0 && k.is_finite()) {
            return bad(
                "material.hooke_stiffness",
                k,
                "must be a finite number >= 0 (N/m; 0: matched to Hertz at the impact speed)",
            );
        }
        // The time step is Hertz's (eq. 6); a linear spring stiffer than the step resolves
        // would blow up. Its contact of the lightest pair must last 10 steps or more. The
        // error names the model's first declared parameter (its stiffness), where it has one.
        if let Some(kn) = self.normal().linear_stiffness() {
            let m = self.material();
            let (_, m_min) = dem::restitution::pair_effective(&m, self.particles.diameter_min);
            let dt = self.bed_spec().dt().unwrap_or(f64::NAN);
            let k_max = m_min * (std::f64::consts::PI / (10.0 * dt)).powi(2);
            if kn.is_nan() || k_max.is_nan() || kn > k_max {
                let key = model_params("normal", &self.material.normal_model)
                    .first()
                    .map_or("material.normal_model".to_string(), |p| {
                        format!("material.{}", p.name)
                    });
                return bad(
                    &key,
                    kn,
                    &format!(
                        "gives contacts shorter than 10 time steps: at most {k_max:.4e} N/m at dt = {dt:.4e} s"
                    ),
                );
            }
        }
        let kc = self.material.cohesion_energy_density;
        if !(0.0..=1e9).contains(&kc) {
            return bad(
                "material.cohesion_energy_density",
                kc,
                "must lie in [0, 1e9] J/m^3 (0: no cohesion)",
            );
        }
        if kc > 0.0 && self.normal().is_hertzian() {
            // SJKR pulls with k_c pi a^2 = k_c pi R* x, Hertz pushes with 4/3 E* sqrt(R*) x^1.5:
            // they balance at x / R* = (3 pi k_c / (4 E*))^2, whatever the size. Past a few %
            // the grains sink into each other (and through the plate) instead of touching;
            // a pour does so at its softened modulus (E / 100: 1e7 J/m^3 diverged a 4 mm
            // pour at step 500).
            let (modulus, stage) = if self.deposits_a_bed() {
                (
                    self.material.young / crate::setup::bed::POUR_SOFTENING,
                    "the pour's softened modulus, material.young / 100",
                )
            } else {
                (self.material.young, "material.young")
            };
            let e_star = modulus / (2.0 * (1.0 - self.material.poisson.powi(2)));
            let sink = (3.0 * std::f64::consts::PI * kc / (4.0 * e_star)).powi(2);
            if !(sink <= MAX_COHESIVE_SINK) {
                let most = 4.0 * e_star / (3.0 * std::f64::consts::PI) * MAX_COHESIVE_SINK.sqrt();
                return bad(
                    "material.cohesion_energy_density",
                    kc,
                    &format!(
                        "would hold two grains overlapping by {:.1} % of their reduced radius at rest (cohesion against Hertz at {stage}), past the {:.0} % a contact law can mean: at most {most:.3e} J/m^3 here",
                        100.0 * sink,
                        100.0 * MAX_COHESIVE_SINK
                    ),
                );
            }
        }
        if let Some(e) = self.projectile.young {
            pos("projectile.young", e)?;
        }
        if let Some(nu) = self.projectile.poisson
            && !(nu > -1.0 && nu < 0.5)
        {
            return bad("projectile.poisson", nu, "must lie in (-1, 0.5)");
        }
        Ok(())
    }

    /// Whether the run deposits its bed (a bed of grains not read from `bed.from`).
    pub fn deposits_a_bed(&self) -> bool {
        self.bed.thickness > 0.0 && self.bed.from.is_empty()
    }

    /// The bed and its preparation.
    fn validate_bed(&self) -> Result<(), ScenarioError> {
        nonneg("bed.thickness", self.bed.thickness)?;
        if self.bed.thickness >= self.container.height {
            return bad(
                "bed.thickness",
                self.bed.thickness,
                "must be below container.height",
            );
        }
        // The cut keeps a grain whose centre lies below H - r/2; a resting grain's centre is
        // at r: a bed thinner than the smallest diameter keeps none (or a few small ones), a
        // bare plate under another name.
        if self.bed.thickness > 0.0
            && self.bed.thickness < self.particles.diameter_min
            && self.bed.from.is_empty()
        {
            return bad(
                "bed.thickness",
                self.bed.thickness,
                &format!(
                    "must be 0 (the bare plate) or at least particles.diameter_min = {} m: a thinner bed keeps no grain",
                    self.particles.diameter_min
                ),
            );
        }
        nonneg("bed.deposition_friction", self.bed.deposition_friction)?;
        if let Some(mu_r) = self.bed.deposition_rolling_friction
            && !(0.0..=1.0).contains(&mu_r)
        {
            return bad(
                "bed.deposition_rolling_friction",
                mu_r,
                "must be 0 (none) to 1",
            );
        }
        if let Some(c) = self.bed.packing_fraction {
            if !(c > 0.3 && c < 0.74) {
                return bad(
                    "bed.packing_fraction",
                    c,
                    "must lie in (0.3, 0.74) (a packing of spheres)",
                );
            }
            if !self.bed.from.is_empty() {
                return bad(
                    "bed.packing_fraction",
                    c,
                    "cannot be asked of a bed read from bed.from (it is not deposited)",
                );
            }
            if let Some(mu_r) = self.bed.deposition_rolling_friction
                && mu_r > 0.0
            {
                return bad(
                    "bed.deposition_rolling_friction",
                    mu_r,
                    &format!(
                        "cannot be set with bed.packing_fraction = {c}: its search chooses the pour (the deposition friction, then rolling resistance at friction 1)"
                    ),
                );
            }
        }
        let tol = self.bed.packing_tolerance;
        if !(tol > 0.0 && tol <= 0.05) {
            return bad("bed.packing_tolerance", tol, "must lie in (0, 0.05]");
        }
        let g = self.bed.prep.generation_fraction;
        if !(g > 0.0 && g <= 0.35) {
            return bad(
                "bed.generation_fraction",
                g,
                "must lie in (0, 0.35] (random sequential addition jams above)",
            );
        }
        let c = self.bed.prep.count_fraction;
        if !(c > 0.0 && c < 0.75) {
            return bad("bed.count_fraction", c, "must lie in (0, 0.75)");
        }
        if self.deposits_a_bed() {
            // The grains are poured from a cloud and fall under run.gravity: with none they
            // float where they were made (a cloud reported as a bed at rest). (A cloud too tall
            // to land within bed.max_settle_time is reported as a bed not at rest.)
            let gr = self.run.gravity;
            if gr <= 0.0 {
                return bad(
                    "run.gravity",
                    gr,
                    "must be > 0 for a bed to be deposited (its grains fall from a cloud); a bed from bed.from may be run without gravity",
                );
            }
        }
        pos("bed.rest_speed", self.bed.prep.rest_speed)?;
        pos("bed.rest_energy", self.bed.prep.rest_energy)?;
        // Upper bounds that make every preparation end, whatever the rest criteria: each settle
        // stops at rest or after bed.max_settle_time of simulated time.
        pos("bed.max_settle_time", self.bed.prep.max_settle_time)?;
        if self.bed.prep.max_settle_time > MAX_SETTLE_TIME {
            return bad(
                "bed.max_settle_time",
                self.bed.prep.max_settle_time,
                &format!(
                    "must be at most {MAX_SETTLE_TIME} s (simulated time per settle; the paper's beds settle in under 1 s)"
                ),
            );
        }
        nonneg("bed.friction_ramp_time", self.bed.prep.friction_ramp_time)?;
        if self.bed.prep.friction_ramp_time > MAX_FRICTION_RAMP_TIME {
            return bad(
                "bed.friction_ramp_time",
                self.bed.prep.friction_ramp_time,
                &format!("must be at most {MAX_FRICTION_RAMP_TIME} s (simulated time)"),
            );
        }
        let pt = self.bed.parent_thickness;
        nonneg("bed.parent_thickness", pt)?;
        if pt > 0.0 && pt < self.bed.thickness {
            return bad(
                "bed.parent_thickness",
                pt,
                "must be 0 (deposit the bed on its own) or >= bed.thickness",
            );
        }
        if pt >= self.container.height {
            return bad("bed.parent_thickness", pt, "must be below container.height");
        }
        Ok(())
    }

    /// The projectile and its release.
    fn validate_projectile(&self) -> Result<(), ScenarioError> {
        pos("projectile.diameter", self.projectile.diameter)?;
        if self.projectile.diameter >= 2.0 * self.container.radius {
            return bad(
                "projectile.diameter",
                self.projectile.diameter,
                "must be smaller than the cylinder's diameter",
            );
        }
        pos("projectile.mass", self.projectile.mass)?;
        pos("projectile.release_height", self.projectile.release_height)?;
        if self.projectile.release_height_reference == ReleaseReference::Centre
            && self.projectile.release_height < 0.5 * self.projectile.diameter
        {
            return bad(
                "projectile.release_height",
                self.projectile.release_height,
                &format!(
                    "with projectile.release_height_reference = \"centre\", must be at least the projectile's radius ({} m)",
                    0.5 * self.projectile.diameter
                ),
            );
        }
        if !self.projectile.speed.is_finite() {
            return bad(
                "projectile.speed",
                self.projectile.speed,
                "must be finite (m/s, downward)",
            );
        }
        nonneg("projectile.friction", self.projectile.friction)?;
        nonneg("projectile.wall_friction", self.projectile.wall_friction)?;
        Ok(())
    }

    /// The run: time step, duration, its ends.
    fn validate_run(&self) -> Result<(), ScenarioError> {
        let a = self.run.alpha;
        if !(a > 0.0 && a.is_finite()) {
            return bad("run.alpha", a, "must be > 0");
        }
        if a > 1.0 && !self.run.allow_unstable_dt {
            return bad(
                "run.alpha",
                a,
                "puts dt above the stability limit t_max of eq. (6): use alpha <= 1 (the paper: 0.2), or set run.allow_unstable_dt = true to run anyway",
            );
        }
        pos("run.skin", self.run.skin)?;
        // The neighbour list holds every pair within d + skin: a skin of metres lists every
        // pair of the bed (memory as N^2).
        if self.run.skin > self.particles.diameter_max {
            return bad(
                "run.skin",
                self.run.skin,
                &format!(
                    "must be at most particles.diameter_max = {:?} m (the neighbour list holds every pair closer than a diameter plus the skin; LAMMPS uses a fraction of a diameter)",
                    self.particles.diameter_max
                ),
            );
        }
        nonneg("run.gravity", self.run.gravity)?;
        pos("run.duration", self.run.duration)?;
        if self.run.duration > MAX_DURATION {
            return bad(
                "run.duration",
                self.run.duration,
                &format!("must be at most {MAX_DURATION} s (an impact is over in tens of ms)"),
            );
        }
        pos("run.rest_speed", self.run.rest_speed)?;
        pos("run.rest_energy", self.run.rest_energy)?;
        nonneg("run.rebound_quiet_time", self.run.rebound_quiet_time)?;
        if self.run.rebound_quiet_time > self.run.duration {
            return bad(
                "run.rebound_quiet_time",
                self.run.rebound_quiet_time,
                "must be at most run.duration (0 switches the rebound end off)",
            );
        }
        if !(self.run.max_overlap > 0.0 && self.run.max_overlap <= 1.0) {
            return bad(
                "run.max_overlap",
                self.run.max_overlap,
                "must lie in (0, 1] (fraction of the radius)",
            );
        }
        Ok(())
    }

    /// What the run writes.
    fn validate_output(&self) -> Result<(), ScenarioError> {
        pos("output.sample_interval", self.output.sample_interval)?;
        pos("output.cg_width", self.output.cg_width)?;
        // The fields' grid has cells of half the width over the whole container: a width far
        // below a grain resolves nothing a grain does and only allocates (1e-9 m asked for
        // 1.5e17 bytes, 1e-300 overflowed the grid's index).
        let least = 0.1 * self.particles.diameter_min;
        if !(self.output.cg_width >= least) {
            return Err(ScenarioError::BadValue {
                key: "output.cg_width".into(),
                // Debug: 1e-300 as written, not as 300 digits.
                value: format!("{:?}", self.output.cg_width),
                why: format!(
                    "must be at least a tenth of particles.diameter_min = {} m ({least} m): a narrower kernel resolves nothing a grain does, and its grid would not fit in memory",
                    self.particles.diameter_min
                ),
            });
        }
        if self.output.cg_width > 0.25 * self.container.radius {
            return Err(ScenarioError::BadValue {
                key: "output.cg_width".into(),
                value: self.output.cg_width.to_string(),
                why: format!(
                    "must be at most a quarter of container.radius = {} m (a field smoothed over the whole container)",
                    self.container.radius
                ),
            });
        }
        nonneg(
            "output.checkpoint_interval",
            self.output.checkpoint_interval,
        )?;
        for t in &self.output.snapshots {
            if let Err(why) = When::parse(t) {
                return Err(ScenarioError::BadValue {
                    key: "output.snapshots".into(),
                    value: format!("{:?}", self.output.snapshots),
                    why: why.0,
                });
            }
        }
        nonneg("output.vtk_interval", self.output.vtk_interval)?;
        if self.output.vtk_interval > 0.0 && self.output.vtk_interval < self.output.sample_interval
        {
            return bad(
                "output.vtk_interval",
                self.output.vtk_interval,
                "must be 0 (no frames) or >= output.sample_interval",
            );
        }
        pos("output.chain_threshold", self.output.chain_threshold)?;
        pos("output.slab_width", self.output.slab_width)?;
        Ok(())
    }

    /// Bounds that tie sections together (the time step, the samples, the projectile's density).
    fn validate_together(&self) -> Result<(), ScenarioError> {
        let dt = self.bed_spec().dt().map_err(|e| ScenarioError::BadValue {
            key: "run.alpha".into(),
            value: format!("{}", self.run.alpha),
            why: e.to_string(),
        })?;
        // Bounds that make every accepted run end: a sample (where the run checks whether to
        // stop, and for Ctrl-C) at least every run.duration, and a projectile that reaches
        // the bed.
        if self.output.sample_interval < self.run.duration / MAX_SAMPLES {
            return bad(
                "output.sample_interval",
                self.output.sample_interval,
                &format!(
                    "must be at least run.duration / {MAX_SAMPLES:e} = {:e} s (timeseries.csv would pass {MAX_SAMPLES:e} rows)",
                    self.run.duration / MAX_SAMPLES
                ),
            );
        }
        let most = self.run.duration.min(MAX_SAMPLE_INTERVAL);
        if self.output.sample_interval > most {
            return bad(
                "output.sample_interval",
                self.output.sample_interval,
                &format!(
                    "must be at most {most} s (run.duration, and {MAX_SAMPLE_INTERVAL} s: the run checks its end and Ctrl-C once a sample)"
                ),
            );
        }
        if self.run.gravity == 0.0 && self.projectile.speed <= 0.0 {
            return bad(
                "projectile.speed",
                self.projectile.speed,
                "with run.gravity = 0 the projectile must be thrown downward (speed > 0) to reach the bed",
            );
        }
        // The step must resolve the impact: the projectile moving a tenth of the smallest
        // grain's radius in one step is already a coarse contact; beyond, it passes through
        // grains (1000 m/s went 72 % of its radius into the plate in one step). Past it only
        // with run.allow_unstable_dt, as for the step itself, and then the run is caught as
        // diverged where the overlap passes run.max_overlap.
        let v = self.impact_speed();
        let v_max = MAX_STEP_TRAVEL * 0.5 * self.particles.diameter_min / dt;
        if !(v <= v_max) && !self.run.allow_unstable_dt {
            let (key, value) = if self.projectile.speed * self.projectile.speed
                > 2.0 * self.run.gravity * self.projectile.release_height
            {
                ("projectile.speed", self.projectile.speed)
            } else {
                ("projectile.release_height", self.projectile.release_height)
            };
            return bad(
                key,
                value,
                &format!(
                    "gives an impact speed of {v:.4e} m/s, more than the {v_max:.4e} m/s at which the projectile moves a tenth of the smallest grain's radius in one time step (dt = {dt:.4e} s): the contact would not be resolved (run.allow_unstable_dt = true runs it anyway)"
                ),
            );
        }
        let density = self.projectile_material().density;
        if !(density.is_finite() && (1.0..=1.0e6).contains(&density)) {
            return bad(
                "projectile.mass",
                self.projectile.mass,
                &format!(
                    "gives the {} m projectile a density of {density:.3e} kg/m^3: outside 1 to 1e6 kg/m^3",
                    self.projectile.diameter
                ),
            );
        }
        if self.run.threads > MAX_THREADS {
            return Err(ScenarioError::BadValue {
                key: "run.threads".into(),
                value: self.run.threads.to_string(),
                why: format!("must be 0 (all cores) to {MAX_THREADS}"),
            });
        }
        if self.output.sample_interval < dt {
            return bad(
                "output.sample_interval",
                self.output.sample_interval,
                &format!("must be >= the time step dt = {dt:.4e} s"),
            );
        }
        Ok(())
    }

    /// The projectile's material: its own elastic constants where set (else the grains'), the
    /// density of its mass.
    pub fn projectile_material(&self) -> Material {
        let s = self;
        let d = s.projectile.diameter;
        let g = s.material();
        Material {
            young: s.projectile.young.unwrap_or(g.young),
            poisson: s.projectile.poisson.unwrap_or(g.poisson),
            density: s.projectile.mass / (std::f64::consts::PI / 6.0 * d * d * d),
        }
    }

    /// The projectile's material with the damping of its contacts (with the grains and with the
    /// plate, which is of the grains' material): the grains' own unless its elastic constants
    /// differ (`BedSpec::damping_between`).
    pub fn projectile_body_material(&self, dt: f64) -> Result<dem::BodyMaterial, dem::DemError> {
        let material = self.projectile_material();
        let damping = self.bed_spec().damping_between(&material, dt)?;
        Ok(dem::BodyMaterial {
            material,
            damping_grain: damping,
            damping_wall: damping,
        })
    }

    /// The normal model of every contact.
    pub fn normal(&self) -> dem::Normal {
        let key = self.material.normal_model.as_str();
        let v = crate::setup::models::values_of(
            dem::Normal::params(key).unwrap_or(&[]),
            &self.model_values("normal", key),
        );
        match dem::Normal::from_params(key, &v) {
            Some(Ok(n)) => n,
            // One the validation refuses (an unknown key, a bad value) gives the paper's.
            Some(Err(_)) => dem::Normal::default(),
            // A model not given its stiffness (Hooke's k_n = 0): matched to Hertz for the
            // mean grain pair at the impact speed, LIGGGHTS' rule.
            None => {
                let m = self.material();
                let d = 0.5 * (self.particles.diameter_min + self.particles.diameter_max);
                let (r_star, m_star) = dem::restitution::pair_effective(&m, d);
                let e_star = dem::material::e_star(&m, &m);
                dem::Normal::matched(key, e_star, r_star, m_star, self.impact_speed())
                    .unwrap_or_default()
            }
        }
    }

    /// The model keys known to the engine, each parameter set read by the selected model and
    /// within its declared range, and a damping that can damp the normal model.
    fn validate_models(&self) -> Result<(), ScenarioError> {
        let m = &self.material;
        let named = [
            ("normal", Some(&m.normal_model)),
            ("damping", Some(&m.damping_model)),
            ("rolling", Some(&m.rolling_model)),
            ("cohesion", m.cohesion_model.as_ref()),
        ];
        for (kind, key) in named.into_iter().filter_map(|(k, v)| Some((k, v?))) {
            // "none" is the rolling model of material.rolling_friction = 0, not one to name.
            let keys: Vec<&str> = model_keys(kind)
                .iter()
                .copied()
                .filter(|k| !(kind == "rolling" && *k == dem::contact::NoRolling::KEY))
                .collect();
            if !keys.contains(&key.as_str()) {
                return Err(ScenarioError::BadValue {
                    key: format!("material.{kind}_model"),
                    value: format!("{key:?}"),
                    why: format!("no such {kind} model (the models: {})", keys.join(", ")),
                });
            }
        }
        let declared = declared_params();
        for (name, &v) in &m.models {
            let key = format!("material.{name}");
            let of: Vec<&ModelParam> = declared.iter().filter(|d| d.param.name == name).collect();
            if of.is_empty() {
                return Err(unknown(&key));
            }
            let selected = |kind: &str| self.selected_model(kind);
            let Some(d) = of.iter().find(|d| d.model == selected(d.kind)) else {
                let d = of[0];
                return bad(
                    &key,
                    v,
                    &format!(
                        "is read by material.{}_model = {:?} only, and material.{}_model is {:?}",
                        d.kind,
                        d.model,
                        d.kind,
                        selected(d.kind)
                    ),
                );
            };
            if let Err(e) = d.param.check(v) {
                return bad(
                    &key,
                    v,
                    &format!("{} ({}; {})", d.param.expected, d.param.unit, e),
                );
            }
        }
        self.validate_cohesion_model()?;
        if dem::Damping::key_fits(&m.damping_model, &self.normal()) == Some(false) {
            return Err(ScenarioError::BadValue {
                key: "material.damping_model".into(),
                value: format!("{:?}", m.damping_model),
                why: format!(
                    "cannot damp material.normal_model = {:?} (it reads a dashpot that model does not define)",
                    m.normal_model
                ),
            });
        }
        if self.normal().has_history() && self.rolling().has_spring() {
            return Err(ScenarioError::BadValue {
                key: "material.rolling_model".into(),
                value: format!("{:?}", m.rolling_model),
                why: format!(
                    "keeps a spring per contact, as material.normal_model = {:?} keeps its history, and a contact holds one: choose one of them (or material.rolling_friction = 0)",
                    m.normal_model
                ),
            });
        }
        Ok(())
    }

    /// `material.cohesion_model`, where set (a model of the engine's list: `validate_models`):
    /// its declared parameters set as it needs, and no other cohesion model's parameter set.
    fn validate_cohesion_model(&self) -> Result<(), ScenarioError> {
        let Some(key) = self.material.cohesion_model.as_deref() else {
            return Ok(());
        };
        let name = "material.cohesion_model";
        // Another model's parameter set away from its default would be silently unread.
        for other in dem::Cohesion::KEYS.iter().filter(|k| **k != key) {
            let values = self.model_values("cohesion", other);
            for p in model_params("cohesion", other) {
                let v = values.get(p.name).copied().unwrap_or(p.default);
                if v != p.default {
                    return bad(
                        &format!("material.{}", p.name),
                        v,
                        &format!(
                            "is read by {name} = {other:?} only, and {name} is {key:?} (unset {name} to select the model by its parameter)"
                        ),
                    );
                }
            }
        }
        let params = model_params("cohesion", key);
        match self.cohesion_named(key) {
            Some(Ok(_)) => Ok(()),
            Some(Err(e)) => Err(ScenarioError::BadValue {
                key: name.into(),
                value: format!("{key:?}"),
                why: e.to_string(),
            }),
            None => Err(ScenarioError::BadValue {
                key: name.into(),
                value: format!("{key:?}"),
                why: format!(
                    "is set by {}, which is at its default",
                    params
                        .iter()
                        .map(|p| format!("material.{} ({}: {})", p.name, p.unit, p.about))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            }),
        }
    }

    /// The key of the `kind` model selected (`MODEL_KINDS`; the cohesion's is
    /// `material.cohesion_model`, or follows from `material.cohesion_energy_density`).
    pub fn selected_model(&self, kind: &str) -> &str {
        let m = &self.material;
        match kind {
            "normal" => m.normal_model.as_str(),
            "damping" => m.damping_model.as_str(),
            "rolling" => m.rolling_model.as_str(),
            _ => self.cohesion().key(),
        }
    }

    /// The parameters of the `kind` model `key` (normal, damping, rolling, cohesion) that the
    /// scenario sets (`material.<name>`).
    pub fn model_values(&self, kind: &str, key: &str) -> std::collections::BTreeMap<String, f64> {
        let declared = model_params(kind, key);
        let mut values: std::collections::BTreeMap<String, f64> = self
            .material
            .models
            .iter()
            .filter(|(name, _)| declared.iter().any(|p| p.name == name.as_str()))
            .map(|(n, v)| (n.clone(), *v))
            .collect();
        // A declared parameter that is one of the material table's own keys (written always,
        // as `material.rolling_friction` and `material.hooke_stiffness` were before the models
        // declared theirs) takes that key's value.
        if let Ok(toml::Value::Table(own)) = toml::Value::try_from(&self.material) {
            for p in declared {
                if let Some(v) = own.get(p.name).and_then(toml::Value::as_float) {
                    values.insert(p.name.to_string(), v);
                }
            }
        }
        values
    }

    /// The cohesion model `key` from the scenario's values of its declared parameters (None:
    /// no such model, or one its parameters at their defaults leave unset).
    fn cohesion_named(&self, key: &str) -> Option<Result<dem::Cohesion, dem::DemError>> {
        let v = crate::setup::models::values_of(
            model_params("cohesion", key),
            &self.model_values("cohesion", key),
        );
        dem::Cohesion::from_params(key, &v)
    }

    /// The cohesion of every contact.
    pub fn cohesion(&self) -> dem::Cohesion {
        let of = |key: &str| self.cohesion_named(key).and_then(Result::ok);
        // `material.cohesion_model` names it (checked by `validate_cohesion_model`).
        if let Some(key) = self.material.cohesion_model.as_deref() {
            return of(key).unwrap_or_default();
        }
        // Unset: the model is the one whose declared parameter the scenario sets
        // (`material.cohesion_energy_density` > 0: SJKR), none while none is set.
        dem::Cohesion::KEYS
            .iter()
            .filter(|key| !model_params("cohesion", key).is_empty())
            .find_map(|key| of(key))
            .unwrap_or_default()
    }

    /// The rolling resistance of every contact.
    pub fn rolling(&self) -> dem::Rolling {
        let mu_r = self.material.rolling_friction;
        // Every rolling model takes its coefficient from material.rolling_friction.
        if mu_r == 0.0 {
            return dem::Rolling::NONE;
        }
        dem::Rolling::from_params(&self.material.rolling_model, &[mu_r])
            .and_then(Result::ok)
            .unwrap_or(dem::Rolling::NONE)
    }

    /// The projectile's speed when its lowest point reaches the bed surface (m/s):
    /// sqrt(V0^2 + 2 g h), h the fall of that point (H1, or H1 - D/2 when H1 is measured to
    /// the centre).
    pub fn impact_speed(&self) -> f64 {
        let p = &self.projectile;
        let fall = match p.release_height_reference {
            ReleaseReference::Bottom => p.release_height,
            ReleaseReference::Centre => p.release_height - 0.5 * p.diameter,
        };
        (p.speed * p.speed + 2.0 * self.run.gravity * fall).sqrt()
    }

    /// The grain-plate friction.
    pub fn plate_friction(&self) -> f64 {
        self.material
            .plate_friction
            .unwrap_or(self.material.wall_friction)
    }

    pub fn material(&self) -> Material {
        Material {
            young: self.material.young,
            poisson: self.material.poisson,
            density: self.material.density,
        }
    }

    /// What determines the bed (the cache key).
    /// The packing fraction the bed is deposited to, if one is asked for (and there is a bed).
    pub fn packing_target(&self) -> Option<Target> {
        self.bed
            .packing_fraction
            .filter(|_| self.bed.thickness > 0.0 && self.bed.from.is_empty())
            .map(|value| Target {
                value,
                tolerance: self.bed.packing_tolerance,
                measure: self.bed.packing_measure,
            })
    }

    pub fn bed_spec(&self) -> BedSpec {
        BedSpec {
            container_radius: self.container.radius,
            thickness: self.bed.thickness,
            d_min: self.particles.diameter_min,
            d_max: self.particles.diameter_max,
            material: self.material(),
            shear_form: self.material.shear_form,
            restitution: self.material.restitution,
            calibration_speed: self.material.calibration_speed,
            deposition_friction: self.bed.deposition_friction,
            deposition_rolling: self.bed.deposition_rolling_friction.unwrap_or(0.0),
            // At release: the bed prepared is the deposited one; the drop sets the friction.
            friction: match self.bed.friction_change {
                FrictionChange::Slow => self.material.friction,
                FrictionChange::AtRelease => self.bed.deposition_friction,
            },
            wall_friction: self.material.wall_friction,
            plate_friction: self.material.plate_friction,
            models: dem::SubModels {
                normal: self.normal(),
                damping: crate::setup::bed_models::DampingChoice {
                    model: self.material.damping_model.clone(),
                    params: self.model_values("damping", &self.material.damping_model),
                },
                rolling: self.rolling(),
                cohesion: self.cohesion(),
            },
            alpha: self.run.alpha,
            skin: self.run.skin,
            gravity: self.run.gravity,
            seed: self.run.seed,
            prep: self.bed.prep.clone(),
            // A parent no thicker than the bed is the bed itself: one cache entry for both.
            parent_thickness: if self.bed.parent_thickness > self.bed.thickness {
                self.bed.parent_thickness
            } else {
                0.0
            },
            container_mesh: self.mesh_placement(),
        }
    }

    /// `projectile.mesh` and its shaping, with the file's content hash (None: the sphere).
    pub fn projectile_mesh(&self) -> Option<crate::setup::meshes::BodyMesh> {
        let p = &self.projectile;
        let path = p.mesh.as_deref().filter(|p| !p.is_empty())?;
        Some(crate::setup::meshes::BodyMesh {
            path: path.to_string(),
            fnv1a: crate::setup::lammps::content_hash(std::path::Path::new(path))
                .unwrap_or_else(|e| e.to_string()),
            scale: p.mesh_scale.unwrap_or(1.0),
            rotation: p.mesh_rotation.unwrap_or([0.0; 3]),
            smooth_angle: p.mesh_smooth_angle.unwrap_or(0.0),
            vertex_radius: p.vertex_radius.unwrap_or(0.5 * self.particles.diameter_min),
        })
    }

    /// `container.mesh` and its placement, with the file's content hash (None: the analytic
    /// container).
    pub fn mesh_placement(&self) -> Option<crate::setup::meshes::MeshPlacement> {
        let c = &self.container;
        let path = c.mesh.as_deref().filter(|p| !p.is_empty())?;
        Some(crate::setup::meshes::MeshPlacement {
            path: path.to_string(),
            fnv1a: crate::setup::lammps::content_hash(std::path::Path::new(path))
                .unwrap_or_else(|e| e.to_string()),
            scale: c.mesh_scale.unwrap_or(1.0),
            rotation: c.mesh_rotation.unwrap_or([0.0; 3]),
            offset: c.mesh_offset.unwrap_or([0.0; 3]),
            smooth_angle: c.mesh_smooth_angle.unwrap_or(0.0),
        })
    }
}

/// Memory a bed needs per grain, peak (bytes).
pub const BYTES_PER_GRAIN: f64 = 1200.0;

/// Every parameter the engine's models declare that is not one of `[material]`'s own keys
/// (the rolling models' `rolling_friction` is): the keys the scenario takes from the models.
pub fn declared_params() -> Vec<ModelParam> {
    let own = match toml::Value::try_from(MaterialKeys::default()) {
        Ok(toml::Value::Table(t)) => t,
        _ => unreachable!("the material table serialises"),
    };
    crate::setup::models::all_params()
        .into_iter()
        .filter(|p| !own.contains_key(p.param.name))
        .collect()
}

/// A refusal of `key = value` and why (Debug: 1e308 as written, not as 309 digits).
fn bad<T>(key: &str, value: f64, why: &str) -> Result<T, ScenarioError> {
    Err(ScenarioError::BadValue {
        key: key.into(),
        value: format!("{value:?}"),
        why: why.into(),
    })
}

/// `key` must be a finite number > 0.
fn pos(key: &str, v: f64) -> Result<(), ScenarioError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        bad(
            key,
            v,
            if v.is_nan() || v > 0.0 {
                "must be a finite number > 0"
            } else {
                "must be > 0"
            },
        )
    }
}

/// `key` must be a finite number >= 0.
fn nonneg(key: &str, v: f64) -> Result<(), ScenarioError> {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        bad(
            key,
            v,
            if v.is_nan() || v > 0.0 {
                "must be a finite number >= 0"
            } else {
                "must be >= 0"
            },
        )
    }
}

/// `path` (a file named in a file of the folder `dir`) as an absolute path: relative ones
/// joined to `dir`, itself made absolute against the current folder. An empty path stays
/// empty (no file).
pub fn anchor(dir: &std::path::Path, path: &str) -> String {
    let p = std::path::Path::new(path);
    if path.is_empty() || p.is_absolute() {
        return path.to_string();
    }
    // `Path::new("st.toml").parent()` is the empty path, which neither canonicalize nor
    // absolute accepts: it is the current folder.
    let dir = if dir.as_os_str().is_empty() {
        std::path::Path::new(".")
    } else {
        dir
    };
    // The folder as the system names it (its `..` resolved), then the name's own `.` and
    // `..` taken lexically (the file itself may not exist yet: it is refused later, named).
    let base = std::fs::canonicalize(dir)
        .or_else(|_| std::path::absolute(dir))
        .unwrap_or_else(|_| dir.to_path_buf());
    let mut out = base;
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out.to_string_lossy().into_owned()
}

/// Whether `n` grains fit in the memory available now; else why not ("N grains, X GiB, more
/// than ..."). Peak memory measured at about 1 KB per grain (`sandbag bench --scaling`);
/// `BYTES_PER_GRAIN` leaves room for the preparation's scratch.
pub fn memory_for(n: usize) -> Result<(), String> {
    let need = n as f64 * BYTES_PER_GRAIN;
    let have = available_memory_bytes();
    if need > have {
        return Err(format!(
            "{n} grains, {:.1} GiB, more than the {:.1} GiB of memory available",
            need / 1073741824.0,
            have / 1073741824.0
        ));
    }
    Ok(())
}

/// MemAvailable from /proc/meminfo (Linux), else 16 GiB.
pub(crate) use crate::files::available_memory_bytes;

/// `[[meshes]]` tables read, each refused by its index and key when it does not fit.
fn named_meshes(list: Vec<toml::Value>) -> Result<Vec<NamedMesh>, ScenarioError> {
    list.into_iter()
        .enumerate()
        .map(|(i, v)| {
            let toml::Value::Table(t) = v else {
                return Err(ScenarioError::BadValue {
                    key: format!("meshes[{i}]"),
                    value: v.to_string(),
                    why: "must be a table ([[meshes]] with name, file, ...)".into(),
                });
            };
            // Each key alone on the defaults, so that the error names it.
            let defaults = toml::Value::try_from(NamedMesh::default()).expect("serialises");
            for (k, x) in &t {
                let mut one = defaults.as_table().expect("a table").clone();
                let known = one.contains_key(k);
                one.insert(k.clone(), x.clone());
                if let Err(e) = toml::Value::Table(one).try_into::<NamedMesh>() {
                    return Err(ScenarioError::BadValue {
                        key: format!("meshes[{i}].{k}"),
                        value: x.to_string(),
                        why: if known {
                            e.message().to_string()
                        } else {
                            "is not a key of [[meshes]] (name, file, scale, rotation, offset, friction, young, poisson, velocity, smooth_angle)".into()
                        },
                    });
                }
            }
            toml::Value::Table(t)
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Toml(e.to_string()))
        })
        .collect()
}

fn unknown(key: &str) -> ScenarioError {
    let keys = Scenario::keys();
    let best = keys.iter().min_by_key(|k| {
        // Compare against the whole key and against its last part, so that `thickness` finds
        // `bed.thickness`.
        let last = k.rsplit('.').next().unwrap_or(k);
        levenshtein(k, key).min(levenshtein(last, key) + 1)
    });
    ScenarioError::UnknownKey {
        key: key.into(),
        suggestion: best.cloned(),
    }
}

fn set_in(mut t: toml::Table, key: &str, value: toml::Value) -> Result<toml::Table, ScenarioError> {
    let Some((sec, k)) = key.split_once('.') else {
        return Err(unknown(key));
    };
    let Some(toml::Value::Table(inner)) = t.get_mut(sec) else {
        return Err(unknown(key));
    };
    let expected = match inner.get(k) {
        Some(toml::Value::Float(_)) => "a number",
        Some(toml::Value::Integer(_)) => "an integer",
        Some(toml::Value::String(_)) => "a string",
        Some(toml::Value::Boolean(_)) => "true or false",
        Some(toml::Value::Array(_)) => "a list",
        Some(_) => "another type",
        None => match OPTIONAL_KEYS.iter().find(|o| o.0 == key) {
            Some(o) => o.1,
            None if declared_params().iter().any(|d| d.key() == key) => "a number",
            None => return Err(unknown(key)),
        },
    };
    // An integer where a float is expected is what a user means.
    let value = match (expected, value) {
        ("a number", toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (e, v) if e != kind(&v) => {
            return Err(ScenarioError::BadValue {
                key: key.into(),
                value: v.to_string(),
                why: format!("expected {expected}"),
            });
        }
        (_, v) => v,
    };
    inner.insert(k.to_string(), value);
    Ok(t)
}

fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::Float(_) => "a number",
        toml::Value::Integer(_) => "an integer",
        toml::Value::String(_) => "a string",
        toml::Value::Boolean(_) => "true or false",
        toml::Value::Array(_) => "a list",
        _ => "another type",
    }
}

/// Edit distance, for "did you mean" (a dozen lines; no crate needed for it).
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + (ca != *cb) as usize).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The seed of realisation `k` of a case whose `run.seed` is `seed`: the seed itself for
/// k = 0 (a study of one realisation is the study it was before realisations), else a
/// SplitMix64 mix of the two, kept below 2^53 so that TOML and JSON hold it exactly.
pub fn realisation_seed(seed: u64, k: usize) -> u64 {
    if k == 0 {
        return seed;
    }
    let mut z = seed
        .wrapping_add((k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) & ((1 << 53) - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_every_key_the_scenario_accepts_once() {
        let mut accepted = Scenario::keys();
        accepted.sort();
        let mut documented: Vec<String> = crate::setup::keys::all()
            .iter()
            .map(|d| d.key.to_string())
            .collect();
        documented.sort();
        assert_eq!(documented, accepted);
    }

    #[test]
    fn docs_keys_md_is_the_table() {
        let defaults: toml::Table = toml::from_str(&Scenario::paper().to_toml()).unwrap();
        assert_eq!(
            include_str!("../../../../docs/keys.md"),
            crate::setup::keys::markdown(&defaults),
            "docs/keys.md is stale: cargo run -p sandbag --example keys_doc > docs/keys.md"
        );
    }

    /// Every model of the engine's list is a value of its scenario key, each maps to the model
    /// of that name, and a key the list lacks is refused naming the list: the two cannot drift
    /// apart, since the scenario keeps no list of its own.
    #[test]
    fn model_keys_are_the_registrys() {
        for key in dem::Normal::KEYS {
            let s = Scenario::paper()
                .with_sets(&[format!("material.normal_model={key}")])
                .unwrap();
            assert_eq!(s.normal().key(), *key);
        }
        for key in dem::Damping::KEYS {
            let s = Scenario::paper()
                .with_sets(&[format!("material.damping_model={key}")])
                .unwrap();
            s.validate().unwrap();
            assert_eq!(
                s.bed_spec().damping_for(s.material(), 1e-7).unwrap().key(),
                *key
            );
        }
        for key in dem::Rolling::KEYS.iter().filter(|k| **k != "none") {
            let s = Scenario::paper()
                .with_sets(&[
                    format!("material.rolling_model={key}"),
                    "material.rolling_friction=0.05".into(),
                ])
                .unwrap();
            s.validate().unwrap();
            assert_eq!(s.rolling().key(), *key);
        }
        let mut s = Scenario::default();
        assert_eq!(s.cohesion().key(), "none");
        s.material.cohesion_energy_density = 1e4;
        assert_eq!(s.cohesion().key(), "sjkr");
        // `material.cohesion_model` names it; each model's parameters as it needs them.
        for key in dem::Cohesion::KEYS {
            let mut sets = vec![format!("material.cohesion_model={key}")];
            for p in model_params("cohesion", key) {
                sets.push(format!("material.{}=1e4", p.name));
            }
            let s = Scenario::paper().with_sets(&sets).unwrap();
            s.validate().unwrap();
            assert_eq!(s.cohesion().key(), *key);
            assert_eq!(s.selected_model("cohesion"), *key);
        }
        let refused = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|x| x.to_string()).collect();
            let r = Scenario::paper().with_sets(&sets);
            r.and_then(|s| s.validate().map(|()| s))
                .unwrap_err()
                .to_string()
        };
        let e = refused(&["material.cohesion_model=jkr"]);
        assert!(
            e.contains("material.cohesion_model") && e.contains(&dem::Cohesion::KEYS.join(", ")),
            "{e}"
        );
        let e = refused(&["material.cohesion_model=sjkr"]);
        assert!(
            e.contains("material.cohesion_model") && e.contains("material.cohesion_energy_density"),
            "{e}"
        );
        let e = refused(&[
            "material.cohesion_model=none",
            "material.cohesion_energy_density=1e4",
        ]);
        assert!(
            e.contains("material.cohesion_energy_density") && e.contains("\"sjkr\" only"),
            "{e}"
        );
        // Unset, it is not written: no run's physics key moved (`tests/stable_keys.rs`).
        assert!(!Scenario::paper().to_toml().contains("cohesion_model"));
        let e = Scenario::paper()
            .with_sets(&["material.damping_model=stokes".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("material.damping_model") && e.contains("\"stokes\""),
            "{e}"
        );
        assert!(e.contains(&dem::Damping::KEYS.join(", ")), "{e}");
        let e = Scenario::paper()
            .with_sets(&["material.rolling_model=none".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no such rolling model"), "{e}");
    }

    /// A parameter a model declares is a key: taken with `--set`, checked against its declared
    /// range, refused where the selected model does not read it, written only when set.
    #[test]
    fn declared_parameters_are_keys_of_their_model() {
        let declared = declared_params();
        assert!(
            !declared.is_empty(),
            "the viscous damping declares its coefficient"
        );
        for d in &declared {
            let key = d.key();
            assert!(Scenario::keys().contains(&key), "{key}");
            let select = format!("material.{}_model={}", d.kind, d.model);
            let ok = Scenario::paper()
                .with_sets(&[select.clone(), format!("{key}={}", d.param.default)])
                .unwrap();
            ok.validate().unwrap();
            assert!(ok.to_toml().contains(d.param.name), "set, it is written");
            assert!(
                !Scenario::paper().to_toml().contains(d.param.name),
                "unset, it is not written"
            );
            if d.param.min > f64::MIN {
                let low = d.param.min - 1.0 - d.param.min.abs();
                let e = Scenario::paper()
                    .with_sets(&[select.clone(), format!("{key}={low:e}")])
                    .unwrap_err()
                    .to_string();
                assert!(e.contains(&key) && e.contains(d.param.expected), "{e}");
            }
            // Read by another model than the one selected: refused, naming both.
            let other = model_keys(d.kind).iter().find(|k| {
                **k != d.model && **k != "none" && !model_params(d.kind, k).contains(d.param)
            });
            if let Some(other) = other {
                let e = Scenario::paper()
                    .with_sets(&[
                        format!("material.{}_model={other}", d.kind),
                        format!("{key}={}", d.param.default),
                    ])
                    .unwrap_err()
                    .to_string();
                assert!(
                    e.contains(&key) && e.contains(d.model) && e.contains(other),
                    "{e}"
                );
            }
        }
    }

    #[test]
    fn toml_round_trips() {
        let s = Scenario::paper()
            .with_sets(&["bed.thickness=0.008".into(), "material.friction=0.2".into()])
            .unwrap();
        let back = Scenario::from_toml(&s.to_toml(), &Scenario::default()).unwrap();
        assert_eq!(s, back);
        assert_eq!(back.bed.thickness, 0.008);
    }

    #[test]
    fn unknown_key_suggests_the_nearest() {
        let e = Scenario::paper()
            .with_sets(&["bed.thicknes=0.01".into()])
            .unwrap_err();
        assert_eq!(
            e,
            ScenarioError::UnknownKey {
                key: "bed.thicknes".into(),
                suggestion: Some("bed.thickness".into())
            }
        );
        let e = Scenario::from_toml("[projectile]\nmas = 0.2\n", &Scenario::default()).unwrap_err();
        assert!(e.to_string().contains("projectile.mass"), "{e}");
    }

    #[test]
    fn bad_values_name_key_and_value() {
        let e = Scenario::paper()
            .with_sets(&["material.poisson=0.6".into()])
            .unwrap_err();
        assert!(e.to_string().contains("material.poisson = 0.6"), "{e}");
        let e = Scenario::paper()
            .with_sets(&["bed.thickness=\"thick\"".into()])
            .unwrap_err();
        assert!(
            e.to_string().contains("bed.thickness") && e.to_string().contains("number"),
            "{e}"
        );
    }

    /// A packing target chooses the pour itself: a rolling resistance set beside it is
    /// refused, naming both keys; 0 is none and is accepted.
    #[test]
    fn a_packing_target_is_not_given_a_pour_of_its_own() {
        let e = Scenario::paper()
            .with_sets(&[
                "bed.packing_fraction=0.56".into(),
                "bed.deposition_rolling_friction=0.2".into(),
            ])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bed.deposition_rolling_friction = 0.2")
                && e.contains("bed.packing_fraction = 0.56"),
            "{e}"
        );
        Scenario::paper()
            .with_sets(&[
                "bed.packing_fraction=0.56".into(),
                "bed.deposition_rolling_friction=0".into(),
            ])
            .unwrap();
    }

    #[test]
    fn integers_are_accepted_for_floats() {
        let s = Scenario::paper()
            .with_sets(&["bed.thickness=0".into()])
            .unwrap();
        assert_eq!(s.bed.thickness, 0.0);
    }
}
