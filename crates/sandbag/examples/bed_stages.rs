//! Where a bed preparation spends its time: prepares the paper's bed (no cache) and prints the
//! wall time, the simulated time and the steps of each stage, then the bed's statistics.
//!
//!     cargo run --release --example bed_stages -- [THICKNESS_M] [SEED] [DEPOSITION_FRICTION] [FRICTION] [PARENT_M]
//!
//! e.g. `-- 0.08 1` (the 8 cm bed), `-- 0.02 1 0.5 0.5 0.08` (the 2 cm bed cut from it),
//! `-- 0.08 1 0.5 0.1` (the friction change to 0.1). Threads: RAYON_NUM_THREADS. With
//! BED_STAGES_TRACE set, every progress report (stage, simulated time, mean kinetic energy per
//! grain) goes to stderr.

use sandbag::setup::bed::{BedSpec, Stage, prepare};
use std::time::Instant;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|x| x.parse().expect("numbers"))
        .collect();
    let arg = |k: usize, d: f64| a.get(k).copied().unwrap_or(d);
    let mut spec = BedSpec::paper(arg(0, 0.08));
    spec.seed = arg(1, 1.0) as u64;
    spec.deposition_friction = arg(2, 0.5);
    spec.friction = arg(3, spec.deposition_friction);
    spec.parent_thickness = arg(4, 0.0);
    // (stage, wall s, simulated s at the last report, reports)
    let mut rows: Vec<(Stage, f64, f64, u32)> = Vec::new();
    let mut last = Instant::now();
    let t0 = last;
    let trace = std::env::var_os("BED_STAGES_TRACE").is_some();
    let mut progress = |stage: Stage, t: f64, e: f64| {
        if trace {
            eprintln!("{:<36} t {t:.5} KE {e:.3e} J/grain", stage.name());
        }
        let now = Instant::now();
        let dt = (now - last).as_secs_f64();
        last = now;
        match rows.last_mut() {
            Some(r) if r.0 == stage => {
                r.1 += dt;
                r.2 = t;
                r.3 += 1;
            }
            _ => rows.push((stage, dt, t, 1)),
        }
        true
    };
    let bed = rayon::scope(|_| prepare(&spec, &mut progress)).expect("bed prepared");
    let total = t0.elapsed().as_secs_f64();
    println!("{:<36} {:>9} {:>12}", "stage", "wall (s)", "sim. time");
    for (stage, wall, t, _) in &rows {
        println!("{:<36} {:>9.1} {:>12.4}", stage.name(), wall, t);
    }
    let s = &bed.stats;
    println!(
        "total {total:.1} s, {} grains, H {:.2} cm, C0 core {:.4} global {:.4}, Z {:.3}, {} steps in the last step, final KE {:.2e} J/grain, max speed {:.3} m/s, relaxed {:.1} ms",
        s.particles,
        100.0 * s.thickness_m,
        s.packing_fraction,
        s.packing_fraction_global,
        s.coordination,
        s.settle_steps,
        s.final_energy_per_grain_j,
        s.final_max_speed_m_s,
        1e3 * s.relax_time_s
    );
}
