//! The values a scenario derives (not keys), as `sandbag show` prints them: the time step, the
//! law of each kind of contact with its calibrated damping, the projectile, the grain count.

use crate::setup::scenario::Scenario;

/// The values a scenario derives (not keys): time step, the law of each kind of contact with
/// its calibrated damping, the projectile, the grain count.
pub fn text(s: &Scenario) -> crate::Result<String> {
    Ok(derive(s)?.0)
}

/// The same values by name, in SI units (Python's `sandbag.derived()`): `dt_s`, `t_max_s`,
/// `grains_estimate`, `impact_speed_m_s`, `contacts` (by kind: `E_star_Pa`, `K_n`, `friction`,
/// `damping`), `projectile`, `cost`.
pub fn values(s: &Scenario) -> crate::Result<serde_json::Value> {
    Ok(derive(s)?.1)
}

/// `text` and `values`, from one pass, so that they cannot disagree.
fn derive(s: &Scenario) -> crate::Result<(String, serde_json::Value)> {
    use serde_json::json;
    use std::fmt::Write as _;
    let mut v = serde_json::Map::new();
    let mut contacts = serde_json::Map::new();
    let spec = s.bed_spec();
    let dt = spec.dt()?;
    let grains = spec.damping_for(spec.material, dt)?;
    let pm = s.projectile_material();
    let body = s.projectile_body_material(dt)?;
    let form = spec.shear_form;
    let law = |a: &dem::Material, b: &dem::Material, d: dem::Damping, mu: f64| {
        let models = crate::setup::bed_models::with_damping(&spec.models, d);
        dem::ContactLaw::of_models(a, b, form, models, mu)
    };
    let g = &spec.material;
    let gg = law(g, g, grains, s.material.friction)?;
    let gp = law(g, g, grains, spec.plate_friction())?;
    let gw = law(g, g, grains, spec.wall_friction)?;
    let pg = law(
        &pm,
        g,
        body.damping_grain.unwrap_or(grains),
        s.projectile.friction,
    )?;
    let pp = law(
        &pm,
        g,
        body.damping_wall.unwrap_or(grains),
        s.projectile.wall_friction,
    )?;
    let r = 0.25 * (spec.d_min + spec.d_max);
    let rb = 0.5 * s.projectile.diameter;
    // A calibrated coefficient says what it was calibrated to.
    let damping = |d: dem::Damping, own: bool| match d.coefficient() {
        Some(_) if own => format!("{} (the grains')", d.describe()),
        Some(_) => format!(
            "{} (e = {} for a {:.2} mm pair at {} m/s)",
            d.describe(),
            spec.restitution,
            2e3 * r,
            spec.calibration_speed
        ),
        None => d.describe(),
    };
    let rolling = spec.models.rolling.describe();
    let mut o = String::from("\n# derived (not keys):\n");
    v.insert("dt_s".into(), json!(dt));
    v.insert("t_max_s".into(), json!(dt / s.run.alpha));
    let _ = writeln!(
        o,
        "# dt = {dt:.6e} s  (alpha {} x t_max {:.6e} s, eq. 6, R_min = {} m)",
        s.run.alpha,
        dt / s.run.alpha,
        0.5 * spec.d_min
    );
    let _ = writeln!(
        o,
        "# {}, {}, {rolling} (every contact)",
        spec.models.normal.describe(),
        spec.models.cohesion.describe()
    );
    let _ = writeln!(
        o,
        "# the engine's models: normal {}; damping {}; rolling {}; cohesion {}",
        dem::Normal::KEYS.join(" | "),
        dem::Damping::KEYS.join(" | "),
        dem::Rolling::KEYS.join(" | "),
        dem::Cohesion::KEYS.join(" | ")
    );
    // The selected models' declared parameters, with their values and units.
    let mut declared = serde_json::Map::new();
    for p in crate::setup::scenario::declared_params() {
        if p.model != s.selected_model(p.kind) {
            continue;
        }
        let set = s.material.models.get(p.param.name).copied();
        let value = set.unwrap_or(p.param.default);
        declared.insert(p.key(), json!(value));
        let _ = writeln!(
            o,
            "# {} model {}: {} = {value}{}{} ({})",
            p.kind,
            p.model,
            p.key(),
            if p.param.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", p.param.unit)
            },
            if set.is_none() { ", the default" } else { "" },
            p.param.about
        );
    }
    v.insert("model_parameters".into(), json!(declared));
    let mut kind = |o: &mut String, name: &str, l: &dem::ContactLaw, r_star: f64, d: String| {
        // Hertz's stiffness for this pair's R*; any other model as it describes itself.
        let hertz = l.models.normal.is_hertzian();
        let stiffness = if hertz {
            json!({
                "K_n_N_m1_5": l.kn(r_star),
                "R_star_m": r_star,
                "K_s_over_K_n": l.ks_coef / (1.5 * l.kn_coef),
            })
        } else {
            json!({"model": l.models.normal.key(), "k_n_N_m": l.models.normal.linear_stiffness(), "about": l.models.normal.describe()})
        };
        let key = name.split(' ').next().unwrap_or(name).to_string();
        contacts.insert(
            key,
            json!({"E_star_Pa": l.e_star(), "stiffness": stiffness, "friction": l.friction, "damping": d}),
        );
        let elastic = if hertz {
            format!(
                "K_n = {:.6e} N/m^1.5 (R* = {:.4e} m), K_s/K_n = {:.4}",
                l.kn(r_star),
                r_star,
                l.ks_coef / (1.5 * l.kn_coef)
            )
        } else {
            l.models.normal.describe()
        };
        let _ = writeln!(
            o,
            "# {name}: E* = {:.4e} Pa, {elastic}, friction {}, {d}",
            l.e_star(),
            l.friction
        );
    };
    kind(
        &mut o,
        "grain-grain (mean pair)",
        &gg,
        0.5 * r,
        damping(grains, false),
    );
    kind(
        &mut o,
        "grain-plate (mean grain)",
        &gp,
        r,
        damping(grains, true),
    );
    kind(
        &mut o,
        "grain-cylinder (mean grain)",
        &gw,
        r,
        damping(grains, true),
    );
    let pd = |d: Option<dem::Damping>| match d {
        None => damping(grains, true),
        Some(d) => format!(
            "{}, a grain against a sphere of the projectile's elastic constants and the grains' density",
            damping(d, false)
        ),
    };
    kind(
        &mut o,
        "projectile-grain (mean grain)",
        &pg,
        r * rb / (r + rb),
        pd(body.damping_grain),
    );
    // A mesh projectile meets the plate at its vertices' spheres.
    let r_plate = s.projectile_mesh().map_or(rb, |m| m.vertex_radius);
    kind(
        &mut o,
        "projectile-plate",
        &pp,
        r_plate,
        pd(body.damping_wall),
    );
    v.insert("contacts".into(), serde_json::Value::Object(contacts));
    v.insert(
        "projectile".into(),
        json!({"young_Pa": pm.young, "poisson": pm.poisson, "density_kg_m3": pm.density}),
    );
    let _ = writeln!(
        o,
        "# projectile: E = {:.4e} Pa, nu = {}, density = {:.1} kg/m^3",
        pm.young, pm.poisson, pm.density
    );
    if let Some(m) = s.projectile_mesh() {
        // The rigid body the drop will make of the mesh: what its shape gives.
        let mesh = m.load().map_err(crate::Error::Input)?;
        let unit = dem::mesh::mass::mass_properties(&mesh, 1.0)
            .map_err(|e| crate::Error::Input(format!("projectile.mesh = {:?}: {e}", m.path)))?;
        let b = dem::Body::of_mesh(
            &mesh,
            s.projectile.mass,
            dem::DVec3::ZERO,
            m.vertex_radius,
            (0.0, 0.0),
        )
        .map_err(|e| crate::Error::Input(format!("projectile.mesh = {:?}: {e}", m.path)))?;
        let principal = b
            .shape
            .as_ref()
            .map_or([0.0; 3], |x| x.principal.to_array());
        let volume = unit.mass;
        let _ = writeln!(
            o,
            "# projectile mesh: {} triangles, volume {volume:.4e} m^3, so density {:.1} kg/m^3 at projectile.mass; principal moments {:.4e}, {:.4e}, {:.4e} kg m^2; {:.4} m from its centre of mass to its farthest vertex, {:.4} m to its lowest; its vertices meet the walls as spheres of {} m",
            mesh.len(),
            s.projectile.mass / volume,
            principal[0],
            principal[1],
            principal[2],
            b.radius,
            b.pos.z - b.bottom(),
            m.vertex_radius
        );
        v.insert(
            "projectile_mesh".into(),
            json!({
                "triangles": mesh.len(),
                "volume_m3": volume,
                "density_kg_m3": s.projectile.mass / volume,
                "principal_kg_m2": principal,
                "reach_m": b.radius,
                "centre_above_lowest_m": b.pos.z - b.bottom(),
                "vertex_radius_m": m.vertex_radius,
            }),
        );
    }
    let unset: Vec<String> = [
        (
            s.material.plate_friction.is_none(),
            "material.plate_friction",
            spec.plate_friction(),
            "material.wall_friction",
        ),
        (
            s.projectile.young.is_none(),
            "projectile.young",
            pm.young,
            "material.young",
        ),
        (
            s.projectile.poisson.is_none(),
            "projectile.poisson",
            pm.poisson,
            "material.poisson",
        ),
    ]
    .iter()
    .filter(|u| u.0)
    .map(|u| format!("{} = {} (as {})", u.1, u.2, u.3))
    .collect();
    if !unset.is_empty() {
        let _ = writeln!(o, "# unset, so: {}", unset.join(", "));
    }
    let speed = s.impact_speed();
    v.insert("impact_speed_m_s".into(), json!(speed));
    let _ = writeln!(
        o,
        "# speed at the bed surface = {speed:.4} m/s (released {} m above it, measured to the projectile's {})",
        s.projectile.release_height,
        match s.projectile.release_height_reference {
            crate::setup::scenario::ReleaseReference::Bottom => "lowest point",
            crate::setup::scenario::ReleaseReference::Centre => "centre",
        }
    );
    let grains_estimate = if s.bed.thickness > 0.0 {
        spec.estimated_count()
    } else {
        0
    };
    v.insert("grains_estimate".into(), json!(grains_estimate));
    let _ = writeln!(o, "# grains (estimate) = {grains_estimate}");
    // What bounds the run (s.validate keeps these finite and small enough to end).
    if let Ok(dt) = spec.dt()
        && (s.bed.thickness > 0.0 && s.bed.from.is_empty())
    {
        let _ = writeln!(
            o,
            "# each settle of the bed's preparation ends at rest or after bed.max_settle_time = {} s of simulated time (at most {} s; about {:.3e} steps)",
            s.bed.prep.max_settle_time,
            crate::setup::scenario::MAX_SETTLE_TIME,
            s.bed.prep.max_settle_time / dt
        );
    }
    if let Ok(dt) = spec.dt() {
        let samples = (s.run.duration / s.output.sample_interval).ceil();
        let _ = writeln!(
            o,
            "# the drop ends at most run.duration = {} s (at most {} s) after first contact (about {:.3e} steps; it stops sooner at rest or rebounded), so timeseries.csv has at most about {:.0} rows ({:.1} MB)",
            s.run.duration,
            crate::setup::scenario::MAX_DURATION,
            s.run.duration / dt,
            samples,
            samples * 120.0 / 1e6
        );
    }
    if let Ok(c) = cost(s) {
        let _ = writeln!(o, "# {}", c.text());
        v.insert(
            "cost".into(),
            json!({
                "drop_particle_steps": c.drop_particle_steps,
                "drop_thread_s": c.drop_s,
                "bed_preparation_s": c.bed_s,
            }),
        );
    }
    Ok((o, serde_json::Value::Object(v)))
}

/// What a run will cost, estimated from the developers' 2-core machine (an Intel Xeon with
/// AVX-512; `sandbag bench` measures yours): the drop's steps with the fall before contact,
/// and the bed's preparation unless it is cached or read from a file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cost {
    pub grains: usize,
    /// The drop's particle-steps at most (it stops sooner at rest or rebounded).
    pub drop_particle_steps: f64,
    /// Seconds of one thread for the drop at most.
    pub drop_s: f64,
    /// Seconds (on 2 threads) to prepare the bed from nothing; 0: no bed or `bed.from`.
    pub bed_s: f64,
    /// Where the speed the estimate uses comes from, in words (`setup::speed::known`).
    pub speed_source: String,
}

/// Bytes a VTK frame takes per grain: its grains' file and its contacts' file, measured at
/// 113 and 136 bytes a grain on a settled bed hit by the projectile (`--vtk`).
const VTK_BYTES_PER_GRAIN: f64 = 250.0;

/// What `output.vtk_interval` writes at most: the frames over the drop's window (the
/// simulated drop starts just above the bed and lasts run.duration after contact at most; it
/// often ends sooner, rebounded or at rest) and their bytes. None: no frames asked for.
pub fn vtk_volume(s: &Scenario) -> Option<(f64, f64)> {
    let every = s.output.vtk_interval;
    if every <= 0.0 {
        return None;
    }
    let grains = if s.bed.thickness > 0.0 {
        s.bed_spec().estimated_count()
    } else {
        0
    };
    let frames = (s.run.duration / every).floor() + 1.0;
    Some((
        frames,
        frames * (grains.max(1) as f64) * VTK_BYTES_PER_GRAIN,
    ))
}

impl Cost {
    pub fn text(&self) -> String {
        format!(
            "cost (estimate at {}): the drop at most {:.2e} particle-steps, {:.0} s of one thread (less where it ends sooner){}",
            self.speed_source,
            self.drop_particle_steps,
            self.drop_s,
            if self.bed_s > 0.0 {
                format!(
                    "; preparing the bed, unless cached, about {:.0} s on 2 threads",
                    self.bed_s
                )
            } else {
                String::new()
            }
        )
    }
}

/// The cost of a run of `s` (`Cost`) at this machine's recorded speed.
pub fn cost(s: &Scenario) -> crate::Result<Cost> {
    cost_at(
        s,
        crate::setup::speed::known(Some(&crate::setup::cache::cache_dir())),
    )
}

/// The cost of a run of `s` at `speed` (particle-steps per thread-second, and where it comes
/// from in words: `setup::speed::known`), read once for a study's many cases.
pub fn cost_at(s: &Scenario, speed: (f64, String)) -> crate::Result<Cost> {
    let spec = s.bed_spec();
    let dt = spec.dt()?;
    let grains = if s.bed.thickness > 0.0 {
        spec.estimated_count()
    } else {
        0
    };
    // The drop's window after contact, with at most the fall from release before it.
    let fall = s.projectile.release_height / s.projectile.speed.max(1e-3);
    let steps = (s.run.duration + fall.min(s.run.duration)) / dt;
    let drop_particle_steps = steps * (grains.max(1) as f64);
    // Measured on 2 threads: 6.4k grains in 2.8 s, 27k in 20 s (the 2 cm and 8 cm beds): a
    // power law through both. A cut bed costs its parent's preparation.
    let prepared = |n: f64| 2.8 * (n / 6376.0).powf(1.368);
    let bed_s = if grains > 0 && s.bed.from.is_empty() {
        let parent = spec.parent().map_or(0, |p| p.estimated_count());
        prepared(grains.max(parent) as f64)
    } else {
        0.0
    };
    let (rate, speed_source) = speed;
    Ok(Cost {
        grains,
        drop_particle_steps,
        drop_s: drop_particle_steps / rate,
        bed_s,
        speed_source,
    })
}
