//! Every scenario key with its unit and one line of meaning: what `sandbag show` prints beside
//! each value, what `--set` reads a value with a unit against (`bed.thickness=8mm`), and the
//! table of docs/keys.md. A test (in `scenario`) holds it to the keys the scenario accepts,
//! so that neither can gain or lose a key alone.

/// One key: its unit ("" for a number without one, "text" for a word, "bool", "list") and
/// what it means.
#[derive(Debug, Clone, Copy)]
pub struct KeyDoc {
    pub key: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn k(key: &'static str, unit: &'static str, meaning: &'static str) -> KeyDoc {
    KeyDoc { key, unit, meaning }
}

/// The keys of the scenario's own fields, by hand; `all` adds what the engine's models
/// declare.
const KEYS: &[KeyDoc] = &[
    k("container.radius", "m", "inner radius of the cylinder"),
    k(
        "container.height",
        "m",
        "height of the cylinder (no grain may start above it)",
    ),
    k(
        "container.mesh",
        "text",
        "an STL file (binary or ASCII) in place of the cylinder and the plate in the drop; its flat bottom is the plate (unset: the analytic container)",
    ),
    k(
        "container.mesh_scale",
        "",
        "the mesh file's unit in m (1e-3 for a file in mm; unset: 1)",
    ),
    k(
        "container.mesh_rotation",
        "list",
        "degrees about x, then y, then z (fixed axes) after the scale (unset: none)",
    ),
    k(
        "container.mesh_offset",
        "list",
        "metres the mesh is moved by after the rotation (unset: none); its bottom must end at z = 0",
    ),
    k(
        "container.mesh_smooth_angle",
        "deg",
        "two contacts with the mesh whose normals are this close are one (a curved wall of facets; unset: 0)",
    ),
    k(
        "particles.diameter_min",
        "m",
        "smallest grain diameter (uniform distribution)",
    ),
    k("particles.diameter_max", "m", "largest grain diameter"),
    k(
        "material.young",
        "Pa",
        "Young's modulus of the grains and walls",
    ),
    k("material.poisson", "", "Poisson's ratio"),
    k("material.density", "kg/m^3", "grain density"),
    k(
        "material.restitution",
        "",
        "coefficient of restitution the damping A is calibrated to",
    ),
    k(
        "material.friction",
        "",
        "grain-grain friction during the run",
    ),
    k(
        "material.wall_friction",
        "",
        "grain-cylinder friction (the paper's mu_pw)",
    ),
    k(
        "material.plate_friction",
        "",
        "grain-plate friction (unset: wall_friction)",
    ),
    k(
        "material.shear_form",
        "text",
        "mindlin (G* = G/(2(2-nu))) or as-printed (the paper's G/(2(1-nu)))",
    ),
    k(
        "material.calibration_speed",
        "m/s",
        "speed of the grain-pair collision A is calibrated at",
    ),
    k(
        "material.damping_model",
        "text",
        "the damping model (the paper's: brilliantov, eq. 1, A calibrated)",
    ),
    k(
        "material.rolling_friction",
        "",
        "rolling friction mu_r of every contact; 0: none (the paper)",
    ),
    k(
        "material.rolling_model",
        "text",
        "the rolling resistance (read when rolling_friction > 0)",
    ),
    k(
        "material.normal_model",
        "text",
        "the normal model (the paper's: hertz, eqs. 1, 4)",
    ),
    k(
        "material.hooke_stiffness",
        "N/m",
        "k_n of the Hooke model; 0: matched to Hertz at the impact speed",
    ),
    k(
        "material.cohesion_energy_density",
        "J/m^3",
        "SJKR cohesion k_c of every contact; 0: none (the paper)",
    ),
    k(
        "material.cohesion_model",
        "text",
        "the cohesion model; unset: the one whose parameter is set (cohesion_energy_density > 0: sjkr)",
    ),
    k(
        "bed.thickness",
        "m",
        "target height of the settled bed's top; 0: no bed (the bare plate)",
    ),
    k(
        "bed.from",
        "text",
        "a LAMMPS data file used as the bed instead of preparing one; empty: prepare",
    ),
    k(
        "bed.deposition_friction",
        "",
        "grain-grain friction while depositing (sets the packing fraction)",
    ),
    k(
        "bed.deposition_rolling_friction",
        "",
        "rolling resistance (epsd2 mu_r) while depositing only, removed before the run: loosens the bed below what deposition friction gives (0: none)",
    ),
    k(
        "bed.packing_fraction",
        "",
        "target C0: the pour giving it is searched for, the deposition friction, then rolling resistance in the pour at friction 1 (unset: none)",
    ),
    k(
        "bed.packing_tolerance",
        "",
        "how close to packing_fraction the deposited bed must come",
    ),
    k(
        "bed.packing_measure",
        "text",
        "which C0 packing_fraction is: core or global",
    ),
    k(
        "bed.surface",
        "text",
        "how the surface is found: median-column-top or top-layer-mean",
    ),
    k(
        "bed.friction_change",
        "text",
        "slow (the paper's §4.1, over friction_ramp_time) or at-release",
    ),
    k(
        "bed.generation_fraction",
        "",
        "packing fraction of the random cloud generated before settling",
    ),
    k(
        "bed.count_fraction",
        "",
        "packing fraction assumed to size the grain count",
    ),
    k(
        "bed.rest_speed",
        "m/s",
        "a bed is at rest: fastest grain below this ...",
    ),
    k(
        "bed.rest_energy",
        "J",
        "... and mean kinetic energy per grain below this",
    ),
    k(
        "bed.max_settle_time",
        "s",
        "longest a settling stage runs (and then its relaxation)",
    ),
    k(
        "bed.friction_ramp_time",
        "s",
        "the friction change's duration (slow)",
    ),
    k(
        "bed.parent_thickness",
        "m",
        "cut the bed from the settled bed of this thickness; 0: deposit it",
    ),
    k("projectile.diameter", "m", "the projectile's diameter"),
    k(
        "projectile.mass",
        "kg",
        "the projectile's mass (its density follows)",
    ),
    k(
        "projectile.young",
        "Pa",
        "the projectile's Young's modulus (unset: the grains')",
    ),
    k(
        "projectile.poisson",
        "",
        "the projectile's Poisson's ratio (unset: the grains')",
    ),
    k(
        "projectile.release_height",
        "m",
        "height above the bed surface at release of its lowest point (or centre)",
    ),
    k(
        "projectile.release_height_reference",
        "text",
        "bottom (the lowest point) or centre (§2.2's H1)",
    ),
    k("projectile.speed", "m/s", "downward speed at release"),
    k("projectile.friction", "", "projectile-grain friction"),
    k("projectile.wall_friction", "", "projectile-wall friction"),
    k(
        "projectile.mesh",
        "text",
        "a closed STL mesh as the projectile in place of the sphere: a rigid body of projectile.mass, its inertia from the shape, dropped with its centre of mass on the axis (unset: the sphere)",
    ),
    k(
        "projectile.mesh_scale",
        "",
        "the projectile mesh file's unit in m (1e-3 for a file in mm; unset: 1)",
    ),
    k(
        "projectile.mesh_rotation",
        "list",
        "the projectile's attitude at release: degrees about x, then y, then z (fixed axes) after the scale (unset: as in its file)",
    ),
    k(
        "projectile.mesh_smooth_angle",
        "deg",
        "two contacts with the projectile mesh whose normals are this close are one (a curved side of facets; unset: 0)",
    ),
    k(
        "projectile.vertex_radius",
        "m",
        "each vertex of the projectile mesh meets the walls and the plate as a sphere of this radius (its faces meet only the grains; unset: the smallest grain's radius)",
    ),
    k("run.seed", "", "the seed of the bed's random cloud"),
    k(
        "run.threads",
        "",
        "worker threads; 0: all cores (results do not depend on it)",
    ),
    k(
        "run.alpha",
        "",
        "dt = alpha t_max (eq. 6); above 1 only with allow_unstable_dt",
    ),
    k(
        "run.allow_unstable_dt",
        "bool",
        "accept alpha > 1 (a warning is printed)",
    ),
    k("run.skin", "m", "the neighbour list's skin"),
    k(
        "run.law_precision",
        "text",
        "f64 (default) or f32: the drop's grain-pair law in single precision, for speed",
    ),
    k("run.gravity", "m/s^2", "gravitational acceleration"),
    k(
        "run.duration",
        "s",
        "longest simulated time after first contact",
    ),
    k(
        "run.rest_speed",
        "m/s",
        "the drop ends at rest: projectile speed below this ...",
    ),
    k(
        "run.rest_energy",
        "J",
        "... and mean kinetic energy per grain below this",
    ),
    k(
        "run.rebound_quiet_time",
        "s",
        "end once the rebound is plainly over for this long; 0: this rule off (rest and a rebound clear of the bed still end a run)",
    ),
    k(
        "run.max_overlap",
        "",
        "an overlap above this fraction of the smaller radius (a grain pair; the grain's on a wall or the projectile; the projectile's on a wall) stops the run as diverged",
    ),
    k(
        "output.sample_interval",
        "s",
        "time-series interval; forces are the maxima over each",
    ),
    k(
        "output.checkpoint_interval",
        "s",
        "simulated time between checkpoints; 0: only on Ctrl-C",
    ),
    k(
        "output.snapshots",
        "list",
        "contact snapshots: peak, P_a, P_b or times since release (s)",
    ),
    k(
        "output.vtk_interval",
        "s",
        "simulated time between VTK frames; 0: none",
    ),
    k(
        "output.chain_threshold",
        "",
        "force chains: contacts above this many times the mean contact force",
    ),
    k(
        "output.slab_width",
        "m",
        "force chains: width of the slab through the axis",
    ),
    k(
        "output.cg_width",
        "m",
        "coarse-grained fields of each snapshot: the Gaussian kernel's standard deviation (grid cells of half of it)",
    ),
    k(
        "output.energy_budget",
        "bool",
        "sum where the energy goes (damping, friction, rolling, stored, kinetic) at every sample: columns in timeseries.csv, fractions in summary.json (about 15 % of a drop's time: 8 % in the force pass, the rest a pass over the contacts per sample; off unless set, on in the built-in factor studies)",
    ),
];

/// Every key's doc: the table above, with the model keys' meanings listing the engine's
/// models, and after `[material]`'s own keys the parameters the engine's models declare
/// (`scenario::declared_params`), each with the unit and meaning of its model's declaration.
pub fn all() -> &'static [KeyDoc] {
    static ALL: std::sync::OnceLock<Vec<KeyDoc>> = std::sync::OnceLock::new();
    // Built once per process; the generated texts live as long as it.
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    ALL.get_or_init(|| {
        use crate::setup::models::{all_params, model_keys};
        let mut out: Vec<KeyDoc> = Vec::new();
        let last_material = KEYS
            .iter()
            .rposition(|d| d.key.starts_with("material."))
            .expect("the table has material keys");
        for (i, d) in KEYS.iter().enumerate() {
            let kind = d
                .key
                .strip_prefix("material.")
                .and_then(|k| k.strip_suffix("_model"));
            match kind {
                Some(kind) => {
                    let models: Vec<&str> = model_keys(kind)
                        .iter()
                        .copied()
                        // "none" is the rolling model of rolling_friction = 0, not one to name.
                        .filter(|k| !(kind == "rolling" && *k == "none"))
                        .collect();
                    out.push(KeyDoc {
                        meaning: leak(format!(
                            "{}: {} (`sandbag show` says what each is)",
                            d.meaning,
                            models.join(" | ")
                        )),
                        ..*d
                    });
                }
                None => out.push(*d),
            }
            if i == last_material {
                // Those of `[material]`'s own keys are documented above.
                for p in all_params()
                    .into_iter()
                    .filter(|p| KEYS.iter().all(|d| d.key != p.key()))
                {
                    out.push(KeyDoc {
                        key: leak(p.key()),
                        unit: p.param.unit,
                        meaning: leak(format!(
                            "{} (read by material.{}_model = \"{}\")",
                            p.param.about, p.kind, p.model
                        )),
                    });
                }
            }
        }
        out
    })
}

/// The doc of `key`.
pub fn doc(key: &str) -> Option<&'static KeyDoc> {
    all().iter().find(|d| d.key == key)
}

/// The factor that turns a value written in `unit` into the key's unit `si`, where `unit`
/// is `si` itself or `si` with an SI prefix (or, for kg, grams): `8mm` for m, `5cm/s` for m/s.
pub fn factor(unit: &str, si: &str) -> Option<f64> {
    if unit == si {
        return Some(1.0);
    }
    // A prefix on the unit's first symbol; kg's is g with its own prefixes.
    let (first, rest) = match si.find('/') {
        Some(i) => (&si[..i], &si[i..]),
        None => (si, ""),
    };
    let stem = unit.strip_suffix(rest)?;
    let (base, scale) = if first == "kg" {
        ("g", 1e-3)
    } else {
        (first, 1.0)
    };
    let prefix = stem.strip_suffix(base)?;
    let p = match prefix {
        "" => 1.0,
        "k" => 1e3,
        "M" => 1e6,
        "G" => 1e9,
        "c" => 1e-2,
        "m" => 1e-3,
        "u" | "µ" | "μ" => 1e-6,
        "n" => 1e-9,
        _ => return None,
    };
    Some(p * scale)
}

/// A value written with a unit (`8mm`, `5 m/s`, `4.5e-3m`) for a key of unit `si`, in `si`;
/// the error lists the forms accepted.
pub fn with_unit(text: &str, si: &str) -> Result<f64, String> {
    let t = text.trim();
    let split = t
        .char_indices()
        .find(|&(i, c)| {
            c.is_alphabetic()
                && !(matches!(c, 'e' | 'E')
                    && t[i + 1..].starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+'))
        })
        .map(|(i, _)| i);
    let accepted = || {
        if si.is_empty() || matches!(si, "text" | "bool" | "list") {
            "a number".to_string()
        } else {
            format!("a number in {si}, or with a unit: {}", examples(si))
        }
    };
    let Some(i) = split else {
        return Err(format!("expected {}", accepted()));
    };
    let (num, unit) = (t[..i].trim(), t[i..].trim());
    let x: f64 = num
        .parse()
        .map_err(|_| format!("expected {}", accepted()))?;
    match factor(unit, si) {
        Some(f) if !si.is_empty() => Ok(x * f),
        _ => Err(format!(
            "{unit:?} is not a unit of this key; expected {}",
            accepted()
        )),
    }
}

fn examples(si: &str) -> String {
    match si {
        "m" => "8mm, 0.8cm, 8e-3m".into(),
        "s" => "50ms, 0.05s".into(),
        "m/s" => "5m/s, 500cm/s".into(),
        "kg" => "300g, 0.3kg".into(),
        "Pa" => "5GPa, 5e9Pa".into(),
        _ => format!("1{si}, or with a prefix (k, M, G, c, m, u, n)"),
    }
}

/// A scenario's TOML (`Scenario::to_toml`) with each key's unit and meaning after it, and
/// each optional key the scenario leaves unset as a comment where it would go: still a
/// scenario file, and every key there is.
pub fn annotated(toml_text: &str) -> String {
    let mut out = String::new();
    let mut section = String::new();
    let mut seen: Vec<String> = Vec::new();
    let unset = |section: &str, seen: &[String], out: &mut String| {
        for d in all()
            .iter()
            .filter(|d| d.key.split_once('.').is_some_and(|(s, _)| s == section))
        {
            if !seen.iter().any(|k| k == d.key) {
                let name = &d.key[section.len() + 1..];
                *out += &format!("# {name} = (unset){}\n", note(d));
            }
        }
    };
    for line in toml_text.lines() {
        let t = line.trim();
        if let Some(name) = t.strip_prefix('[').and_then(|x| x.strip_suffix(']')) {
            if !section.is_empty() {
                unset(&section, &seen, &mut out);
                out += "\n";
            }
            section = name.to_string();
            out += line;
            out += "\n";
            continue;
        }
        if t.is_empty() {
            continue;
        }
        let key = t
            .split_once('=')
            .map(|(k, _)| format!("{section}.{}", k.trim()));
        match key.as_deref().and_then(doc) {
            Some(d) => {
                seen.push(d.key.to_string());
                out += &format!("{line}{}\n", note(d));
            }
            None => {
                out += line;
                out += "\n";
            }
        }
    }
    if !section.is_empty() {
        unset(&section, &seen, &mut out);
    }
    out
}

/// "  # m: the meaning" ("  # the meaning" for a key without a unit).
fn note(d: &KeyDoc) -> String {
    match d.unit {
        "" | "text" | "bool" | "list" => format!("  # {}", d.meaning),
        u => format!("  # {u}: {}", d.meaning),
    }
}

/// docs/keys.md: the table of every key, its unit, its default (the paper preset's) and
/// meaning.
pub fn markdown(defaults: &toml::Table) -> String {
    let mut out = String::from(
        "# Scenario keys\n\nEvery key a scenario accepts (`sandbag show` prints them with the scenario's values;\nthis file is `cargo run -p sandbag --example keys_doc > docs/keys.md`, and a test holds it\nto the program). SI units; `--set` also takes a value with a unit (`bed.thickness=8mm`).\n\n| key | unit | default | meaning |\n|---|---|---|---|\n",
    );
    for d in all() {
        let (sec, name) = d.key.split_once('.').expect("section.key");
        let default = defaults
            .get(sec)
            .and_then(|s| s.get(name))
            .map_or("(unset)".to_string(), |v| v.to_string());
        let unit = match d.unit {
            "" => "-",
            u => u,
        };
        out += &format!(
            "| `{}` | {unit} | `{default}` | {} |\n",
            d.key,
            d.meaning.replace('|', "\\|")
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_with_units_are_read_in_the_keys_unit_and_others_refused_with_the_forms() {
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(near(with_unit("8mm", "m").unwrap(), 0.008));
        assert!(near(with_unit("0.8 cm", "m").unwrap(), 0.008));
        assert!(near(with_unit("4.5e-3m", "m").unwrap(), 4.5e-3));
        assert!(near(with_unit("5m/s", "m/s").unwrap(), 5.0));
        assert!(near(with_unit("500cm/s", "m/s").unwrap(), 5.0));
        assert!(near(with_unit("300g", "kg").unwrap(), 0.3));
        assert!(near(with_unit("5GPa", "Pa").unwrap(), 5e9));
        assert!(near(with_unit("50ms", "s").unwrap(), 0.05));
        assert!(near(with_unit("2650kg/m^3", "kg/m^3").unwrap(), 2650.0));
        let e = with_unit("8 furlongs", "m").unwrap_err();
        assert!(e.contains("8mm, 0.8cm"), "{e}");
        let e = with_unit("8s", "m").unwrap_err();
        assert!(e.contains("\"s\" is not a unit of this key"), "{e}");
        assert!(with_unit("0.5mm", "").is_err());
    }
}
