//! Single collisions run with the engine's own law and integrator, the calibration of the
//! damping A from a target restitution, and the closed forms the tests compare against.

use crate::contact::ContactLaw;
use crate::error::{DemError, check, positive};
use crate::material::{Material, effective_mass, effective_radius};
use crate::state::body::Body;
use crate::state::walls::WallShape;
use crate::world::{World, WorldConfig};
use glam::DVec3;

/// What one simulated head-on collision gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Coefficient of restitution: separation speed / approach speed.
    pub restitution: f64,
    /// Largest normal force during the contact (N).
    pub peak_force: f64,
    /// Contact duration (s), from the zero crossings of the overlap (linear interpolation).
    pub contact_time: f64,
    pub max_overlap: f64,
}

/// Follows the overlap of one contact step by step and times its start and end.
struct Tracker {
    prev: f64,
    start: Option<f64>,
    end: Option<f64>,
    peak: f64,
    max_overlap: f64,
}

impl Tracker {
    fn new(overlap: f64) -> Self {
        Self {
            prev: overlap,
            start: None,
            end: None,
            peak: 0.0,
            max_overlap: 0.0,
        }
    }

    /// Record the state after a step ending at time `t`.
    fn record(&mut self, t: f64, dt: f64, overlap: f64, force: f64) {
        let cross = |a: f64, b: f64| t - dt + dt * (-a) / (b - a);
        if self.start.is_none() && self.prev <= 0.0 && overlap > 0.0 {
            self.start = Some(cross(self.prev, overlap));
        } else if self.start.is_some() && self.end.is_none() && self.prev > 0.0 && overlap <= 0.0 {
            self.end = Some(cross(self.prev, overlap));
        }
        self.peak = self.peak.max(force);
        self.max_overlap = self.max_overlap.max(overlap);
        self.prev = overlap;
    }

    fn done(&self) -> bool {
        self.end.is_some()
    }
}

const MAX_STEPS: u64 = 10_000_000;

/// A collision that ran past `MAX_STEPS` (`what` it failed to do), or whose stop was asked
/// for (`cancel::requested`, looked at every 1024 steps).
fn over_yet(w: &World, what: &str) -> Result<(), DemError> {
    if w.steps() > MAX_STEPS {
        return Err(DemError::Calibration(what.into()));
    }
    if w.steps() % 1024 == 0 && crate::cancel::requested() {
        return Err(DemError::Cancelled);
    }
    Ok(())
}

fn no_gravity(config: &WorldConfig) -> WorldConfig {
    WorldConfig {
        gravity: DVec3::ZERO,
        ..*config
    }
}

/// Head-on collision of two grains of radii `ra`, `rb` (the config's material and law),
/// approaching at relative speed `speed`, with no gravity.
pub fn collide_pair(
    config: &WorldConfig,
    ra: f64,
    rb: f64,
    speed: f64,
) -> Result<Collision, DemError> {
    positive("speed", speed)?;
    let mut w = World::new(no_gravity(config))?;
    let gap = 0.5 * speed * config.dt;
    let a = w.add_particle(DVec3::ZERO, DVec3::new(0.5 * speed, 0.0, 0.0), ra)?;
    let b = w.add_particle(
        DVec3::new(ra + rb + gap, 0.0, 0.0),
        DVec3::new(-0.5 * speed, 0.0, 0.0),
        rb,
    )?;
    let overlap = |w: &World| {
        let p = w.particles();
        let (ia, ib) = (p.index_of(a).unwrap(), p.index_of(b).unwrap());
        (
            ra + rb - (p.pos[ib] - p.pos[ia]).length(),
            p.force[ia].length(),
            p.vel[ib].x - p.vel[ia].x,
        )
    };
    let mut tr = Tracker::new(-gap);
    while !tr.done() {
        over_yet(&w, "the pair did not separate")?;
        w.step();
        let (o, f, _) = overlap(&w);
        tr.record(w.time(), config.dt, o, f);
    }
    // One more step so that the last contact force has been applied in full.
    w.step();
    let (_, _, vsep) = overlap(&w);
    Ok(Collision {
        restitution: vsep / speed,
        peak_force: tr.peak,
        contact_time: tr.end.unwrap() - tr.start.unwrap_or(0.0),
        max_overlap: tr.max_overlap,
    })
}

/// A sphere of `radius` and `mass` (elastic constants of `material`) dropped at `speed` onto a
/// plate of the config's material, no gravity. The peak force is the one the plate receives.
pub fn collide_plate(
    config: &WorldConfig,
    material: &Material,
    radius: f64,
    mass: f64,
    speed: f64,
) -> Result<Collision, DemError> {
    positive("speed", speed)?;
    let mut w = World::new(no_gravity(config))?;
    w.add_wall(
        WallShape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        config.friction,
    )?;
    let gap = 0.5 * speed * config.dt;
    w.set_body(
        Body {
            pos: DVec3::new(0.0, 0.0, radius + gap),
            vel: DVec3::new(0.0, 0.0, -speed),
            omega: DVec3::ZERO,
            radius,
            mass,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            friction_grain: config.friction,
            friction_wall: config.friction,
            orientation: glam::DQuat::IDENTITY,
            shape: None,
        },
        *material,
    )?;
    let mut tr = Tracker::new(-gap);
    while !tr.done() {
        over_yet(&w, "the sphere did not rebound")?;
        w.step();
        let b = w.body().unwrap();
        tr.record(
            w.time(),
            config.dt,
            radius - b.pos.z,
            w.wall_force(0).z.abs(),
        );
    }
    w.step();
    Ok(Collision {
        restitution: w.body().unwrap().vel.z / speed,
        peak_force: tr.peak,
        contact_time: tr.end.unwrap() - tr.start.unwrap_or(0.0),
        max_overlap: tr.max_overlap,
    })
}

/// Head-on collision of a grain of radius `ra` (the config's material) with a sphere of radius
/// `rb` of `other`'s elastic constants and the grains' density, approaching at `speed`, with no
/// gravity (the sphere is the world's body, so that its contact mixes the two materials).
pub fn collide_unlike(
    config: &WorldConfig,
    other: &Material,
    ra: f64,
    rb: f64,
    speed: f64,
) -> Result<Collision, DemError> {
    positive("speed", speed)?;
    let mut w = World::new(no_gravity(config))?;
    let gap = 0.5 * speed * config.dt;
    let a = w.add_particle(DVec3::ZERO, DVec3::new(0.5 * speed, 0.0, 0.0), ra)?;
    let mass = config.material.density * 4.0 / 3.0 * std::f64::consts::PI * rb.powi(3);
    w.set_body(
        Body {
            pos: DVec3::new(ra + rb + gap, 0.0, 0.0),
            vel: DVec3::new(-0.5 * speed, 0.0, 0.0),
            omega: DVec3::ZERO,
            radius: rb,
            mass,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            friction_grain: config.friction,
            friction_wall: config.friction,
            orientation: glam::DQuat::IDENTITY,
            shape: None,
        },
        Material {
            density: config.material.density,
            ..*other
        },
    )?;
    let state = |w: &World| {
        let (p, b) = (w.particles(), w.body().expect("the body"));
        let ia = p.index_of(a).expect("the grain");
        (
            ra + rb - (b.pos - p.pos[ia]).length(),
            b.force.length(),
            b.vel.x - p.vel[ia].x,
        )
    };
    let mut tr = Tracker::new(-gap);
    while !tr.done() {
        over_yet(&w, "the spheres did not separate")?;
        w.step();
        let (o, f, _) = state(&w);
        tr.record(w.time(), config.dt, o, f);
    }
    w.step();
    let (_, _, vsep) = state(&w);
    Ok(Collision {
        restitution: vsep / speed,
        peak_force: tr.peak,
        contact_time: tr.end.unwrap() - tr.start.unwrap_or(0.0),
        max_overlap: tr.max_overlap,
    })
}

/// Find the coefficient of the config's damping model (the paper's A in seconds, a viscous
/// eta in N s/m: `Setting::Calibrated`) for which two grains of `diameter` colliding head-on
/// at `speed` rebound with restitution `target`, simulating each trial collision with the
/// engine (so the time step's discretisation is part of the calibration).
pub fn calibrate_damping(
    config: &WorldConfig,
    diameter: f64,
    speed: f64,
    target: f64,
) -> Result<f64, DemError> {
    positive("diameter", diameter)?;
    let r = 0.5 * diameter;
    calibrate(config, speed, target, |c| {
        Ok(collide_pair(c, r, r, speed)?.restitution)
    })
}

/// As `calibrate_damping`, for the contact between the config's material and `other`: the
/// trial collision is of two spheres of `diameter` at the grains' density, one of each
/// material's elastic constants (`collide_unlike`). For `other` with the grains' elastic
/// constants use `calibrate_damping`, whose grain pair gives A to the last bit as the grains'.
pub fn calibrate_damping_between(
    config: &WorldConfig,
    other: &Material,
    diameter: f64,
    speed: f64,
    target: f64,
) -> Result<f64, DemError> {
    positive("diameter", diameter)?;
    let r = 0.5 * diameter;
    calibrate(config, speed, target, |c| {
        Ok(collide_unlike(c, other, r, r, speed)?.restitution)
    })
}

/// The A (bisection) for which `e_of` (a collision under a config of that damping) gives
/// `target`.
fn calibrate(
    config: &WorldConfig,
    speed: f64,
    target: f64,
    collision: impl Fn(&WorldConfig) -> Result<f64, DemError>,
) -> Result<f64, DemError> {
    positive("speed", speed)?;
    check(
        "restitution",
        target,
        target > 0.0 && target <= 1.0,
        "must lie in (0, 1]",
    )?;
    // The coefficient of the config's own damping model (the paper's A, a viscous eta, ...).
    let key = config.models.damping.key();
    let e_of = |a: f64| -> Result<f64, DemError> {
        let mut c = *config;
        c.models.damping =
            crate::contact::Damping::build(key, crate::contact::Set::Coefficient(a))?;
        collision(&c)
    };
    let e0 = e_of(0.0)?;
    if target >= e0 {
        // The undamped law already rebounds at (numerically) e = 1.
        return Ok(0.0);
    }
    let (mut lo, mut hi) = (0.0, 1e-7);
    while e_of(hi)? > target {
        lo = hi;
        hi *= 2.0;
        // No grain contact is damped this much in any model's unit (the paper's A in s, a
        // viscous eta in N s/m): a millimetre grain's contact is overdamped long before.
        if hi > 1e3 {
            return Err(DemError::Calibration(format!(
                "no {key} damping coefficient up to 1e3 gives e = {target} at {speed} m/s"
            )));
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if e_of(mid)? > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if (hi - lo) <= 1e-12 * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The restitution of `law` at impact speed `v` in closed form, where its damping has one for
/// its normal model (`DampingModel::restitution`: the Padé form of the paper's damping on
/// Hertz, the oscillator's on a linear spring, the Tsuji form's own); None where only a
/// collision tells (`collide_pair`).
pub fn restitution_closed_form(law: &ContactLaw, r_star: f64, m_star: f64, v: f64) -> Option<f64> {
    let e = law.elastic();
    crate::contact::with_damping!(law.models.damping, |d| crate::contact::with_normal!(
        law.models.normal,
        |n| { crate::contact::law::DampingModel::restitution(&d, &n, &e, r_star, m_star, v) }
    ))
}

/// Hertz's closed forms for an undamped head-on impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzImpact {
    pub max_overlap: f64,
    pub peak_force: f64,
    pub contact_time: f64,
}

/// x_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5}, F_max = 4/3 E* sqrt(R*) x_max^{3/2},
/// t_c = 2.868 (m*^2 / (R* E*^2 v))^{1/5}.
pub fn hertz_impact(e_star: f64, r_star: f64, m_star: f64, v: f64) -> HertzImpact {
    let x = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    HertzImpact {
        max_overlap: x,
        peak_force: 4.0 / 3.0 * e_star * r_star.sqrt() * x.powf(1.5),
        contact_time: 2.868 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2),
    }
}

/// Effective radius and mass of two equal grains of `diameter` of `material`.
pub fn pair_effective(material: &Material, diameter: f64) -> (f64, f64) {
    let r = 0.5 * diameter;
    let m = material.density * std::f64::consts::PI / 6.0 * diameter.powi(3);
    (effective_radius(r, r), effective_mass(m, m))
}
