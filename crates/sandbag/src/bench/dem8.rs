//! `sandbag bench --dem8`: the static bed with the material of the DEM8 penetration test
//! (E = 1 GPa, nu = 0.2, rho = 2500 kg/m^3, e = 0.5, mu = 0.3, dt = 5e-7 s) at about 25,000
//! and 100,000 grains, so that a reader can set sandbag's rate beside figures published for
//! that material and for LAMMPS (its unit: million atom-steps per second per core).
//!
//! The grains are the paper's bed's (sizes and places: cut to a narrower cylinder, or repeated
//! side by side as the scaling run does), given the DEM8 constants, their damping calibrated to
//! e = 0.5 and the time step fixed at 5e-7 s; the warm-up steps let the softer bed settle into
//! its new overlaps before the timing. The contact law stays the paper's (Hertz-Mindlin with
//! its damping), as DEM8's is Hertz-Mindlin.

use super::{Print, Source, median_by, range_of};
use crate::Result;
use crate::setup::bed::BedSpec;
use dem::Material;

/// The DEM8 penetration test's grains and contacts.
pub const YOUNG: f64 = 1.0e9;
pub const POISSON: f64 = 0.2;
pub const DENSITY: f64 = 2500.0;
pub const RESTITUTION: f64 = 0.5;
pub const FRICTION: f64 = 0.3;
pub const DT: f64 = 5.0e-7;

/// The rows: the source bed's container radius times this, and the grains it holds about.
pub const ROWS: [(f64, &str); 2] = [(0.983, "25k"), (1.97, "100k")];

/// What the DEM8 bench measures.
pub struct Plan {
    pub thickness: f64,
    pub steps: u64,
    pub threads: Vec<usize>,
    pub rounds: u32,
}

/// The bed's spec with DEM8's material, its time step 5e-7 s (eq. 6's alpha set to give it).
pub fn spec(thickness: f64, radius: f64) -> Result<BedSpec> {
    let mut s = BedSpec::paper(thickness);
    s.container_radius = radius;
    s.material = Material::new(YOUNG, POISSON, DENSITY)?;
    s.restitution = RESTITUTION;
    s.friction = FRICTION;
    s.deposition_friction = FRICTION;
    s.wall_friction = FRICTION;
    s.plate_friction = Some(FRICTION);
    s.alpha = DT / dem::timestep::time_step_unchecked(0.5 * s.d_min, &s.material, 1.0)?;
    Ok(s)
}

pub fn run(source: &Source, plan: &Plan, p: &dyn Print) -> Result<()> {
    let paper = BedSpec::paper(plan.thickness);
    let (pos, rad) = source.grains(&paper)?;
    let rc = paper.container_radius;
    p.out(&format!(
        "bench --dem8: the DEM8 penetration test's material (E = {YOUNG:e} Pa, nu = {POISSON}, rho = {DENSITY} kg/m^3, e = {RESTITUTION}, mu = {FRICTION}, dt = {DT:e} s) on the paper's grains ({} in R = {rc} m, cut or repeated), 200 warm-up steps, {} timed steps{}\n",
        pos.len(),
        plan.steps,
        if plan.rounds > 1 {
            format!(", {} rounds in turn (medians)", plan.rounds)
        } else {
            String::new()
        }
    ));
    p.out(&format!(
        "{:>6} {:>9} {:>8} {:>8} {:>13} {:>20} {:>10} {:>10} {:>9}\n",
        "row",
        "grains",
        "R (m)",
        "threads",
        "p-steps/s",
        "M atom-steps/s/core",
        "touching",
        "neighbour",
        "rebuilds"
    ));
    for (factor, label) in ROWS {
        let r = rc * factor;
        let (bp, br) = super::bed_of_radius(&pos, &rad, rc, paper.d_max, r);
        let spec = spec(plan.thickness, r)?;
        let mut runs: Vec<Vec<super::BenchResult>> =
            plan.threads.iter().map(|_| Vec::new()).collect();
        for round in 1..=plan.rounds {
            for (k, &t) in plan.threads.iter().enumerate() {
                let m = super::static_bed(
                    &spec,
                    &bp,
                    &br,
                    t,
                    200,
                    plan.steps,
                    Default::default(),
                    None,
                )?;
                if plan.rounds > 1 {
                    p.note(&format!(
                        "round {round}/{}: {label} {t} threads {:.3e} particle-steps/s",
                        plan.rounds, m.particle_steps_per_second
                    ));
                }
                runs[k].push(m);
            }
        }
        for (&t, rs) in plan.threads.iter().zip(&runs) {
            let m = &rs[median_by(rs, |r| 1.0 / r.particle_steps_per_second)];
            let spread = if rs.len() > 1 {
                let (lo, hi) = range_of(rs.iter().map(|r| r.particle_steps_per_second));
                format!("  (rounds {lo:.3e}-{hi:.3e})")
            } else {
                String::new()
            };
            let share = m.stages.neighbour.as_secs_f64() / m.stages.total().as_secs_f64();
            p.out(&format!(
                "{:>6} {:>9} {:>8.4} {:>8} {:>13.3e} {:>20.2} {:>10.2} {:>9.1}% {:>9}{spread}\n",
                label,
                m.particles,
                r,
                t,
                m.particle_steps_per_second,
                m.particle_steps_per_second / 1e6 / t as f64,
                m.touching_pairs as f64 / m.particles as f64,
                100.0 * share,
                m.stages.rebuilds
            ));
        }
    }
    p.out("touching: grain-grain contacts per grain at the end; neighbour: the neighbour stage's share of the timed steps, rebuilds: the lists built in them. For comparison (not measured here): LAMMPS GRANULAR's chute benchmark, Hooke with history on 32,000 grains, gives 20.6 M atom-steps/s on one core in its 2025 log in the LAMMPS repository.\n");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spec's time step is DEM8's, its grains DEM8's material.
    #[test]
    fn the_spec_has_dem8s_time_step_and_material() {
        let s = spec(0.02, 0.05).unwrap();
        assert!(
            (s.dt().unwrap() - DT).abs() < 1e-12 * DT,
            "{}",
            s.dt().unwrap()
        );
        assert_eq!(
            (s.material.young, s.material.poisson, s.material.density),
            (1e9, 0.2, 2500.0)
        );
        assert_eq!((s.friction, s.restitution), (0.3, 0.5));
    }
}
