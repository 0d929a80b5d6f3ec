//! A plate pushed into the paper's bed at constant speed, and its resistance against depth:
//! the engine's moving meshes on a cached bed (the scenario has no key for it yet, issue 54).
//! Prints `depth_m,force_N` lines (the plate below the highest grain top under it, the
//! grains' vertical force on it, each averaged over 0.5 mm of travel) and, at the end, the
//! slope of the force against depth over its first half with the lithostatic scale
//! rho_b g A (the bed's bulk density over its thickness, the plate's area).
//!
//!     cargo run --release -p sandbag --example push_plate -- [THICKNESS_M] [SPEED_M_S] [DEPTH_M] [PLATE_RADIUS_M]
//!
//! defaults: the 8 cm bed, 0.1 m/s, 3 cm, a disc of radius 2.5 cm (the projectile's) as a fan
//! of 64 triangles. The bed comes from the bed cache (prepared once if missing).

use dem::mesh::{MeshWall, TriMesh};
use dem::{DVec3, World};
use sandbag::setup::bed::{BedSpec, bed_world};
use std::sync::atomic::AtomicBool;

fn disc(radius: f64, z: f64, n: usize) -> TriMesh {
    let mut v = vec![DVec3::new(0.0, 0.0, z)];
    v.extend((0..n).map(|k| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        DVec3::new(radius * a.cos(), radius * a.sin(), z)
    }));
    let t = (0..n as u32)
        .map(|k| [0, 1 + k, 1 + (k + 1) % n as u32])
        .collect();
    TriMesh::new(v, t).expect("a disc")
}

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|x| x.parse().expect("numbers"))
        .collect();
    let arg = |k: usize, d: f64| a.get(k).copied().unwrap_or(d);
    let (thickness, speed, depth, rp) = (arg(0, 0.08), arg(1, 0.1), arg(2, 0.03), arg(3, 0.025));
    let spec = BedSpec::paper(thickness);
    let stop = AtomicBool::new(false);
    let cache = sandbag::setup::cache::cache_dir();
    let source = sandbag::bench::Source {
        data: None,
        cache: Some(&cache),
        stop: &stop,
    };
    let (pos, rad) = source.grains(&spec).expect("the bed");
    let mut w: World = bed_world(&spec, &pos, &rad, spec.friction).expect("the bed's world");
    // Depth from the highest grain top under the plate, where it first meets the bed.
    let top = pos
        .iter()
        .zip(&rad)
        .filter(|(p, _)| p.x.hypot(p.y) < rp)
        .map(|(p, r)| p.z + r)
        .fold(0.0, f64::max);
    let surface = top;
    let mut plate = MeshWall::new("plate", disc(rp, top + 1e-4, 64), spec.friction);
    plate.velocity = DVec3::new(0.0, 0.0, -speed);
    let m = w.add_mesh(plate).expect("the plate");
    // Its force among the walls' (the walls first, then the meshes).
    let idx = w.walls().len() + m;
    let dt = w.dt();
    let bulk = rad
        .iter()
        .map(|r| spec.material.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum::<f64>()
        / (std::f64::consts::PI * spec.container_radius.powi(2) * thickness);
    eprintln!(
        "{} grains, highest top under the plate {surface:.4} m, plate from {:.4} m at {speed} m/s, dt {dt:.3e} s, rho_b {bulk:.0} kg/m^3",
        pos.len(),
        top + 1e-4
    );
    println!("depth_m,force_N");
    let per = ((0.5e-3 / speed) / dt).round().max(1.0) as u64;
    let mut rows = Vec::new();
    loop {
        let mut sum = 0.0;
        w.run_watching(per, |e| sum += e.wall_force[idx].z);
        let z = w.meshes()[0].mesh.bounds().0.z;
        let d = surface - z;
        let f = sum / per as f64;
        println!("{d:.5e},{f:.5e}");
        rows.push((d, f));
        if d >= depth {
            break;
        }
    }
    // The slope over the first half of the depth pushed (below the surface).
    let fit: Vec<(f64, f64)> = rows
        .iter()
        .copied()
        .filter(|&(d, _)| d > 0.0 && d < 0.5 * depth)
        .collect();
    let n = fit.len() as f64;
    let (mx, my) = (
        fit.iter().map(|p| p.0).sum::<f64>() / n,
        fit.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / fit.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    let scale = bulk * spec.gravity * std::f64::consts::PI * rp * rp;
    eprintln!(
        "slope over 0 to {:.3} m: {slope:.4e} N/m = {:.2} rho_b g A",
        0.5 * depth,
        slope / scale
    );
}
