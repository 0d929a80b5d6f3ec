#![allow(dead_code)]
use dem::timestep::time_step;
use dem::{DVec3, Material, ShearForm, WorldConfig};

pub const G: f64 = 9.81;

/// Table 1 of the paper, dt from eq. (6) with R_min = 2 mm and alpha = 0.2.
pub fn paper_config(damping: f64, friction: f64) -> WorldConfig {
    let material = Material::paper_glass();
    WorldConfig::new(
        material,
        ShearForm::Mindlin,
        damping,
        friction,
        time_step(2.0e-3, &material, 0.2).unwrap(),
        1.0e-3,
        DVec3::new(0.0, 0.0, -G),
    )
}

/// The projectile of §3-5: D = 5 cm, 0.3 kg, same elastic constants as the grains.
pub fn projectile_material() -> Material {
    let v = std::f64::consts::PI / 6.0 * 0.05f64.powi(3);
    Material {
        density: 0.3 / v,
        ..Material::paper_glass()
    }
}

/// Speed at the plate after V0 = 5 m/s and a 0.30 m fall.
pub fn impact_speed() -> f64 {
    (5.0f64.powi(2) + 2.0 * G * 0.30).sqrt()
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A small deterministic generator for test set-ups (xorshift64*).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Grains of radius in [2, 2.45] mm on a jittered lattice of spacing 5 mm (no overlaps) inside
/// a cylinder of radius `rc` from z = 0 to `height`, with a plate below, the cylinder around
/// and (if `lid`) a plate above; random velocities up to `vmax` in each component.
pub fn boxed_grains(
    cfg: dem::WorldConfig,
    rc: f64,
    height: f64,
    lid: bool,
    vmax: f64,
    seed: u64,
) -> dem::World {
    use dem::{WallShape, World};
    let mut w = World::new(cfg).unwrap();
    w.add_wall(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        0.15,
    )
    .unwrap();
    w.add_wall(
        WallShape::CylinderInside {
            x: 0.0,
            y: 0.0,
            radius: rc,
        },
        0.15,
    )
    .unwrap();
    if lid {
        w.add_wall(
            WallShape::Plane {
                point: DVec3::new(0.0, 0.0, height),
                normal: -DVec3::Z,
            },
            0.15,
        )
        .unwrap();
    }
    let mut rng = Rng(seed);
    let s = 5.0e-3;
    let n = (rc / s).ceil() as i64;
    let mut z = 2.6e-3;
    while z < height - 2.6e-3 {
        for i in -n..=n {
            for j in -n..=n {
                let p = DVec3::new(
                    i as f64 * s + rng.range(-5e-5, 5e-5),
                    j as f64 * s + rng.range(-5e-5, 5e-5),
                    z,
                );
                if p.x.hypot(p.y) < rc - 2.6e-3 {
                    let v = DVec3::new(
                        rng.range(-vmax, vmax),
                        rng.range(-vmax, vmax),
                        rng.range(-vmax, vmax),
                    );
                    w.add_particle(p, v, rng.range(2.0e-3, 2.45e-3)).unwrap();
                }
            }
        }
        z += s;
    }
    w
}

/// A body of 20 g and radius 8 mm, 4.5 cm up and slightly off the axis, falling at 2 m/s:
/// what the small beds of `boxed_grains` are hit with.
pub fn small_body() -> dem::Body {
    dem::Body {
        pos: DVec3::new(0.003, 0.0, 0.045),
        vel: DVec3::new(0.0, 0.0, -2.0),
        omega: DVec3::ZERO,
        radius: 0.008,
        mass: 0.02,
        force: DVec3::ZERO,
        torque: DVec3::ZERO,
        friction_grain: 0.5,
        friction_wall: 0.15,
        orientation: dem::DQuat::IDENTITY,
        shape: None,
    }
}

/// The box [-a, a] x [-b, b] x [-c, c] as 12 triangles, normals out, turned by `q`, moved to `x`.
pub fn cuboid(a: f64, b: f64, c: f64, q: dem::DQuat, x: DVec3) -> dem::TriMesh {
    let v: Vec<DVec3> = (0..8)
        .map(|i| {
            let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
            q * DVec3::new(s(0) * a, s(1) * b, s(2) * c) + x
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let tris = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    dem::TriMesh::new(v, tris).unwrap()
}

/// The square [-h, h]^2 at z = 0 as two triangles (normal +z), diagonal from (-h,-h) to (h,h).
pub fn square(h: f64) -> dem::TriMesh {
    dem::TriMesh::new(
        vec![
            DVec3::new(-h, -h, 0.0),
            DVec3::new(h, -h, 0.0),
            DVec3::new(h, h, 0.0),
            DVec3::new(-h, h, 0.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
    .unwrap()
}
