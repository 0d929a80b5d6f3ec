//! The built-in studies of the paper (`sandbag study thickness`, ...): their study files.

/// The built-in studies of the paper.
pub const BUILTINS: [&str; 7] = [
    "thickness",
    "friction",
    "packing",
    "chains",
    "sensitivity",
    "impact-laws",
    "stiffness",
];

/// §5, Figs. 13-16: contact snapshots at the bottom-force peak of H = 3, 5, 7 cm beds (and a
/// time series through the impact for 7 cm), of H = 8 cm beds at mu_pp = 0.2, 0.5, 1.0 (the
/// friction study's beds), and of H = 8 cm beds deposited loose, medium (the mu_pp = 0.5 bed
/// of the packing study) and dense. Its cases are cases of the other studies (`sandbag paper`
/// runs it first and the others copy its runs).
pub(crate) const CHAINS: &str = r#"name = "chains"
base = "paper"
realisations = 3
[set]
"output.snapshots" = ["peak", "P_b"]
[[cases]]
"bed.thickness" = 0.03
"bed.parent_thickness" = 0.08
[[cases]]
"bed.thickness" = 0.05
"bed.parent_thickness" = 0.08
[[cases]]
"bed.thickness" = 0.07
"bed.parent_thickness" = 0.08
"output.snapshots" = ["peak", "P_b", "0.0569", "0.0572", "0.0575", "0.0578", "0.0582", "0.059"]
[[cases]]
"bed.thickness" = 0.08
"material.friction" = 0.2
"bed.packing_fraction" = 0.57
"bed.packing_measure" = "global"
[[cases]]
"bed.thickness" = 0.08
"material.friction" = 0.5
"bed.packing_fraction" = 0.57
"bed.packing_measure" = "global"
[[cases]]
"bed.thickness" = 0.08
"material.friction" = 1.0
"bed.packing_fraction" = 0.57
"bed.packing_measure" = "global"
[[cases]]
"bed.thickness" = 0.08
"bed.deposition_friction" = 1.0
[[cases]]
"bed.thickness" = 0.08
"bed.deposition_friction" = 0.05
[[cases]]
"bed.thickness" = 0.08
"bed.deposition_friction" = 0.5
"#;

/// §3, Figs. 4-8: H = 0 to 8 cm, every 0.25 cm from 0.5 to 3 cm (thin beds are cheap) so
/// that H_c and the P_a = P_b crossing are located to a quarter centimetre, and the paper's
/// 0.4 and 0.8 cm. Realisations "auto": 3 beds each, then more for the cases an undecided
/// comparison reads, thinnest first, up to 9 (a bound on `sandbag paper`'s time). Every bed is cut from one
/// settled H = 8 cm bed and re-settled (`bed.parent_thickness`).
const THICKNESS: &str = r#"name = "thickness"
base = "paper"
realisations = "auto"
max_realisations = 9
[set]
"output.energy_budget" = true
"bed.parent_thickness" = 0.08
[sweep]
"bed.thickness" = [0.0, 0.004, 0.005, 0.0075, 0.008, 0.01, 0.0125, 0.015, 0.0175, 0.02, 0.0225, 0.025, 0.0275, 0.03, 0.035, 0.04, 0.045, 0.05, 0.06, 0.07, 0.08]
"#;

/// §4.1, Figs. 9-10: H = 8 cm, the grains' friction mu_pp swept under three protocols, so
/// that friction is seen apart from packing:
/// - `lowered`, the paper's: every bed deposited to C0 = 0.57 (global: our global C0 is 0.571
///   at the deposition friction 0.5, our core C0 0.593, and no deposition friction gets the
///   core below 0.589, `bed.packing_measure`), then the friction changed slowly to mu_pp and
///   the bed brought to rest again (lowered, it compacts: a frictionless bed to core C0 0.64);
/// - `raised`: deposited at the sweep's lowest friction (0) and raised to mu_pp, which moves
///   no grain: every case hits the same bed;
/// - `frozen`: the paper's deposited bed, its friction set to mu_pp only at release (the
///   structure of mu = 0.5, the friction of the run).
/// Five frictions of the paper's eight (0.4, 0.6 and 0.8 left out for the time of
/// `sandbag paper`; a raised or frozen bed at mu_pp >= 0.5 is the lowered one's).
const FRICTION: &str = r#"name = "friction"
base = "paper"
realisations = 3
[set]
"output.energy_budget" = true
"bed.thickness" = 0.08
[sweep]
"material.friction" = [0.0, 0.1, 0.2, 0.5, 1.0]
[[variants]]
name = "lowered"
"bed.deposition_friction" = 0.5
"bed.packing_fraction" = 0.57
"bed.packing_measure" = "global"
[[variants]]
name = "raised"
"bed.deposition_friction" = 0.0
[[variants]]
name = "frozen"
"bed.deposition_friction" = 0.5
"bed.packing_fraction" = 0.57
"bed.packing_measure" = "global"
"bed.friction_change" = "at-release"
"#;

/// §4.2, Figs. 11-12: H = 8 cm, the packing C0 set through the pour, the run at mu_pp = 0.5:
/// the deposition friction from 0 to 1 (global C0 0.618 to 0.568), then, for the paper's
/// looser beds (0.54-0.56), friction 1 with rolling resistance in the pour, removed before the
/// drop (0.559 and 0.555; more resistance hardly loosens the bed further).
const PACKING: &str = r#"name = "packing"
base = "paper"
realisations = 3
[set]
"output.energy_budget" = true
"bed.thickness" = 0.08
"material.friction" = 0.5
[[cases]]
"bed.deposition_friction" = 0.0
[[cases]]
"bed.deposition_friction" = 0.05
[[cases]]
"bed.deposition_friction" = 0.1
[[cases]]
"bed.deposition_friction" = 0.2
[[cases]]
"bed.deposition_friction" = 0.5
[[cases]]
"bed.deposition_friction" = 1.0
[[cases]]
"bed.deposition_friction" = 1.0
"bed.deposition_rolling_friction" = 0.1
[[cases]]
"bed.deposition_friction" = 1.0
"bed.deposition_rolling_friction" = 0.3
"#;

/// Why our beds cushion differently from the paper's: the paper as we read it (the
/// baseline) and each modelling choice the paper leaves open changed alone, over the paper's
/// thicknesses, then combinations: two chosen before the first run's results, from a first
/// probe of two realisations (the plate's friction did most at 0.8 and 2 cm; the signal and
/// the release are free), and one after it (the dense bed, the only variant that held the
/// projectile at 8 cm, with the plate's friction and rolling resistance that brought the
/// 0.8 cm peak to the paper's; results/sensitivity-2026-12-16/). Every variant that leaves the bed alone shares the baseline's beds; the
/// container-force variant re-reads the baseline's runs.
const SENSITIVITY: &str = r#"name = "sensitivity"
base = "paper"
realisations = 3
[set]
"bed.parent_thickness" = 0.08
[sweep]
"bed.thickness" = [0.0, 0.008, 0.02, 0.03, 0.05, 0.08]
[[variants]]
name = "baseline"
[[variants]]
name = "shear-as-printed"
"material.shear_form" = "as-printed"
[[variants]]
name = "plate-friction-0.5"
"material.plate_friction" = 0.5
[[variants]]
name = "calibrated-at-5m/s"
"material.calibration_speed" = 5.0
[[variants]]
name = "rolling-0.05"
"material.rolling_friction" = 0.05
[[variants]]
name = "loose-bed"
"bed.deposition_friction" = 1.0
[[variants]]
name = "dense-bed"
"bed.deposition_friction" = 0.05
[[variants]]
name = "steel-projectile"
"projectile.young" = 2.0e11
"projectile.poisson" = 0.3
[[variants]]
name = "release-from-centre"
"projectile.release_height_reference" = "centre"
[[variants]]
name = "container-force"
"analysis.force" = "container"
[[variants]]
name = "young-60GPa"
"material.young" = 6.0e10
[[variants]]
name = "surface-top-layer-mean"
"bed.surface" = "top-layer-mean"
[[variants]]
name = "rained-from-higher"
"bed.generation_fraction" = 0.2
[[variants]]
name = "plate-0.5+container"
"material.plate_friction" = 0.5
"analysis.force" = "container"
[[variants]]
name = "plate-0.5+rolling+centre"
"material.plate_friction" = 0.5
"material.rolling_friction" = 0.05
"projectile.release_height_reference" = "centre"
[[variants]]
name = "dense+plate-0.5+rolling"
"bed.deposition_friction" = 0.05
"material.plate_friction" = 0.5
"material.rolling_friction" = 0.05
"#;

/// Against the published laws of granular impact (Uehara et al. 2003, Ambroso et al. 2005,
/// Katsuragi & Durian 2007): drops from rest over h = 2 cm to 1 m and the paper's 5 m/s
/// impact on a 14 cm bed of the paper's grains (cut from an 18 cm one), the projectile's
/// density (2500, 4584, 7800 kg/m^3) and diameter (2.5, 3.5, 5 cm) varied at h = 0.2 m, and
/// the paper's impact again on the 18 cm bed to check that the plate does not reach the
/// depth, and on a dense 18 cm bed (deposited at mu = 0.05: the sensitivity study's
/// "dense-bed" variant). A run ends when the projectile has stopped (speed below `run.rest_speed`; the
/// grains' own motion, `run.rest_energy`, is not waited for: the laws concern the
/// projectile). The material's angle of repose, the laws' input, is measured by heaps of
/// the same grains when the study is collected (`sandbag repose`, `study::impact_laws`).
///
/// The grain size (Uehara's law comes from beads with D/d ~ 100; ours are 5.6-11): the
/// projectile of case 3 (5 cm, h = 0.2 m) on grains 1.5x and 2x the paper's (D/d 7.4 and
/// 5.6, the container kept), the depth's dependence on D/d at a fixed projectile; and
/// projectiles of 7.5 and 10 cm of the same density with the grains, the container and
/// the bed scaled with them (D/d 11 as in case 3, the same grain count), the size exponent
/// at matched D/d. A scaled bed is prepared to the same rest speed and to a rest energy per
/// grain scaled with the grain's mass (s^3), so that it settles as far as the paper's.
const IMPACT_LAWS: &str = r#"name = "impact-laws"
base = "paper"
realisations = 3
[set]
"bed.thickness" = 0.14
"bed.parent_thickness" = 0.18
"projectile.speed" = 0.0
"run.duration" = 0.4
"run.rest_speed" = 0.01
"run.rest_energy" = 1.0
[analysis]
repose_heaps = 5
[[cases]]
"projectile.release_height" = 0.02
[[cases]]
"projectile.release_height" = 0.05
[[cases]]
"projectile.release_height" = 0.1
[[cases]]
"projectile.release_height" = 0.2
[[cases]]
"projectile.release_height" = 0.5
[[cases]]
"projectile.release_height" = 1.0
[[cases]]
"projectile.release_height" = 0.3
"projectile.speed" = 5.0
[[cases]]
"projectile.release_height" = 0.2
"projectile.mass" = 0.16362
[[cases]]
"projectile.release_height" = 0.2
"projectile.mass" = 0.51051
[[cases]]
"projectile.release_height" = 0.2
"projectile.diameter" = 0.025
"projectile.mass" = 0.0375
[[cases]]
"projectile.release_height" = 0.2
"projectile.diameter" = 0.035
"projectile.mass" = 0.1029
[[cases]]
"projectile.release_height" = 0.3
"projectile.speed" = 5.0
"bed.thickness" = 0.18
[[cases]]
"projectile.release_height" = 0.3
"projectile.speed" = 5.0
"bed.thickness" = 0.18
"bed.deposition_friction" = 0.05
[[cases]]
"projectile.release_height" = 0.2
"particles.diameter_min" = 0.006
"particles.diameter_max" = 0.0075
"bed.rest_energy" = 3.375e-9
[[cases]]
"projectile.release_height" = 0.2
"particles.diameter_min" = 0.008
"particles.diameter_max" = 0.01
"bed.rest_energy" = 8.0e-9
[[cases]]
"projectile.release_height" = 0.2
"projectile.diameter" = 0.075
"projectile.mass" = 1.0125
"particles.diameter_min" = 0.006
"particles.diameter_max" = 0.0075
"container.radius" = 0.1425
"container.height" = 0.45
"bed.thickness" = 0.21
"bed.parent_thickness" = 0.27
"bed.rest_energy" = 3.375e-9
[[cases]]
"projectile.release_height" = 0.2
"projectile.diameter" = 0.1
"projectile.mass" = 2.4
"particles.diameter_min" = 0.008
"particles.diameter_max" = 0.01
"container.radius" = 0.19
"container.height" = 0.6
"bed.thickness" = 0.28
"bed.parent_thickness" = 0.36
"bed.rest_energy" = 8.0e-9
"#;

/// What the paper's softened glass (E = 5 GPa; glass is about 63 GPa) changes: Young's modulus
/// of grains, walls and projectile at five log-spaced values from 5 to 63 GPa (a ratio of
/// about 1.88), each with its own damping calibrated to the same restitution and its own bed
/// (poured at E/100 and brought back to E, as every bed is). At each: the bare plate (P0, for
/// lambda), the paper's impact on the 8 cm bed and on a 2 cm bed cut from it, and the early
/// stage at impact speeds of 1, 2, 4 and 6 m/s on the 8 cm bed (3 ms after the first contact:
/// the force on the projectile's first peak and the stress wave's arrival at the plate,
/// against Clark et al. 2015 and Krizou & Clark 2020; the 8 cm impact at 5.56 m/s is a fifth
/// speed). `study::stiffness` reads it.
const STIFFNESS: &str = r#"name = "stiffness"
base = "paper"
realisations = 3
[set]
"bed.parent_thickness" = 0.08
[sweep]
"material.young" = [5.0e9, 9.42e9, 1.775e10, 3.344e10, 6.3e10]
[[variants]]
name = "bare"
"bed.thickness" = 0.0
[[variants]]
name = "2cm"
"bed.thickness" = 0.02
[[variants]]
name = "8cm"
"bed.thickness" = 0.08
[[variants]]
name = "early-1m/s"
"bed.thickness" = 0.08
"projectile.speed" = 1.0
"projectile.release_height" = 0.001
"run.duration" = 0.003
[[variants]]
name = "early-2m/s"
"bed.thickness" = 0.08
"projectile.speed" = 2.0
"projectile.release_height" = 0.001
"run.duration" = 0.003
[[variants]]
name = "early-4m/s"
"bed.thickness" = 0.08
"projectile.speed" = 4.0
"projectile.release_height" = 0.001
"run.duration" = 0.003
[[variants]]
name = "early-6m/s"
"bed.thickness" = 0.08
"projectile.speed" = 6.0
"projectile.release_height" = 0.001
"run.duration" = 0.003
"#;

/// The TOML text of a built-in study.
pub fn builtin_text(name: &str) -> Option<&'static str> {
    match name {
        "thickness" => Some(THICKNESS),
        "friction" => Some(FRICTION),
        "packing" => Some(PACKING),
        "chains" => Some(CHAINS),
        "sensitivity" => Some(SENSITIVITY),
        "impact-laws" => Some(IMPACT_LAWS),
        "stiffness" => Some(STIFFNESS),
        _ => None,
    }
}
