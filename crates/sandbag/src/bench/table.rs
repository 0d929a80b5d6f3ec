//! `sandbag bench`: the static bed at each thread count, in rounds (medians), then the impact;
//! the table, the peak memory and the line `bench/run.sh` reads.

use super::{BenchResult, Print, Source, median_by, range_of};
use crate::Result;
use crate::setup::bed::BedSpec;

/// What the static bench measures.
pub struct Plan {
    pub thickness: f64,
    pub steps: u64,
    pub threads: Vec<usize>,
    pub impact_steps: u64,
    pub rounds: u32,
    pub rolling_friction: f64,
    /// The energy budget summed, the law's precision.
    pub options: super::StepOptions,
    /// An STL container in place of the paper's (`container.mesh`, as the file holds it).
    pub container_mesh: Option<std::path::PathBuf>,
}

pub fn run(source: &Source, plan: &Plan, p: &dyn Print) -> Result<()> {
    let Plan {
        thickness,
        steps,
        ref threads,
        impact_steps,
        rounds,
        rolling_friction,
        options,
        ref container_mesh,
    } = *plan;
    super::check(&super::Asked {
        thickness,
        steps,
        threads,
        impact_steps,
        rounds,
        rolling_friction,
    })?;
    let mut spec = BedSpec::paper(thickness);
    if rolling_friction > 0.0 {
        spec.models.rolling = dem::Rolling::Epsd2(dem::contact::Epsd2 {
            mu_r: rolling_friction,
        });
    }
    // A container of meshes: the bed prepared in it (cached), so that it is at rest there.
    let mut bed_spec = BedSpec::paper(thickness);
    let container = match container_mesh {
        None => None,
        Some(path) => {
            let mut s = crate::setup::scenario::Scenario::paper();
            s.container.mesh = Some(crate::setup::scenario::anchor(
                std::path::Path::new("."),
                &path.to_string_lossy(),
            ));
            bed_spec.container_mesh = s.mesh_placement();
            spec.container_mesh = s.mesh_placement();
            let c = crate::setup::mesh_input::container(&s)
                .map_err(|e| crate::Error::Input(format!("--container-mesh: {e}")))?;
            p.out(&format!(
                "bench: in the container of meshes {} ({} triangles)\n",
                path.display(),
                c.iter()
                    .flat_map(|c| c.plate.iter().chain(c.wall.iter()))
                    .map(|m| m.len())
                    .sum::<usize>()
            ));
            c
        }
    };
    // The bed is the paper's (cached), whatever the law measured on it.
    let (pos, rad) = source.grains(&bed_spec)?;
    p.out(&format!(
        "bench: static bed, {} grains, dt = {:.4e} s, skin = {} m, {} timed steps, the pair law in {}{}{}\n",
        pos.len(),
        spec.dt()?,
        spec.skin,
        steps,
        options.precision,
        if options.energy_budget {
            ", the energy budget summed"
        } else {
            ""
        },
        if rounds > 1 {
            format!(", {rounds} rounds of the thread counts in turn (medians)")
        } else {
            String::new()
        }
    ));
    let mut runs: Vec<Vec<BenchResult>> = threads.iter().map(|_| Vec::new()).collect();
    for round in 1..=rounds {
        for (k, &t) in threads.iter().enumerate() {
            let r = super::static_bed(
                &spec,
                &pos,
                &rad,
                t,
                200,
                steps,
                options,
                container.as_ref(),
            )?;
            if rounds > 1 {
                p.note(&format!(
                    "round {round}/{rounds}: {t} threads {:.3e} particle-steps/s",
                    r.particle_steps_per_second
                ));
            }
            runs[k].push(r);
        }
    }
    let runs_pps: Vec<Vec<f64>> = runs
        .iter()
        .map(|rs| rs.iter().map(|r| r.particle_steps_per_second).collect())
        .collect();
    let mut results = Vec::new();
    for (&t, mut rs) in threads.iter().zip(runs) {
        // The median by cost per particle-step, its stages with it.
        let m = median_by(&rs, |r| 1.0 / r.particle_steps_per_second);
        let spread = (rs.len() > 1).then(|| {
            let (lo, hi) = range_of(rs.iter().map(|r| r.particle_steps_per_second));
            format!("rounds {lo:.3e}-{hi:.3e}, ")
        });
        let r = rs.swap_remove(m);
        p.out(&format!(
            "\nthreads = {t}: {:.3e} particle-steps/s ({:.1} ns of wall time per particle-step), {} listed pairs ({:.2} per grain), {} touching ({:.2} per grain)\n",
            r.particle_steps_per_second,
            1e9 / r.particle_steps_per_second,
            r.listed_pairs,
            r.listed_pairs as f64 / r.particles as f64,
            r.touching_pairs,
            r.touching_pairs as f64 / r.particles as f64
        ));
        // LAMMPS's unit, so that a reader can set the figure beside published ones.
        p.out(&format!(
            "in LAMMPS's unit: {:.2} million atom-steps/s per core ({t} thread(s))\n",
            r.particle_steps_per_second / 1e6 / t as f64
        ));
        if let Some(spread) = spread {
            p.out(&format!("{spread}the median's stages:\n"));
        }
        p.out(&r.stages.report());
        let roofs = super::roofline::measure(t, r.engine_bytes)?;
        p.out(&super::roofline::table(&r, &roofs));
        results.push(r);
    }
    let mut impact = None;
    if impact_steps > 0 {
        let r = super::impact(
            &spec,
            &pos,
            &rad,
            2,
            impact_steps,
            options.precision,
            container.as_ref(),
        )?;
        p.out(&format!(
            "\nimpact, threads = 2: {:.3e} particle-steps/s over {} steps (projectile 1 mm above the bed at {:.4} m/s)\n",
            r.particle_steps_per_second,
            r.steps,
            (25.0 + 2.0 * spec.gravity * 0.299f64).sqrt()
        ));
        p.out(&r.stages.report());
        let roofs = super::roofline::measure(2, r.engine_bytes)?;
        p.out(&super::roofline::table(&r, &roofs));
        impact = Some(r);
    }
    if let Some(b) = super::peak_rss_bytes() {
        p.out(&format!(
            "\npeak memory (VmHWM): {:.1} MiB, {:.0} bytes per grain (process total)\n",
            b as f64 / 1048576.0,
            b as f64 / pos.len().max(1) as f64
        ));
    }
    if let Some(r) = results.first() {
        p.out(&format!(
            "engine arrays: {:.0} bytes per grain\n",
            r.engine_bytes as f64 / r.particles.max(1) as f64
        ));
    }
    if results.len() >= 2 {
        // Each round's two counts ran one after the other, in the same minute of the
        // machine's drift.
        let per_round = if rounds > 1 {
            let r: Vec<String> = (0..rounds as usize)
                .map(|k| format!("{:.2}", runs_pps[1][k] / runs_pps[0][k]))
                .collect();
            format!(" (the medians' ratio; round by round {})", r.join(", "))
        } else {
            String::new()
        };
        p.out(&format!(
            "speedup {} -> {} threads: {:.2}x{per_round}\n",
            results[0].threads,
            results[1].threads,
            results[1].particle_steps_per_second / results[0].particle_steps_per_second
        ));
    }
    let pps = |t: usize| {
        results
            .iter()
            .find(|r| r.threads == t)
            .map_or(0.0, |r| r.particle_steps_per_second)
    };
    p.out(&format!(
        "sandbag_pps static_1={:.4e} static_2={:.4e} impact_2={:.4e}\n",
        pps(1),
        pps(2),
        impact.as_ref().map_or(0.0, |r| r.particle_steps_per_second)
    ));
    Ok(())
}
