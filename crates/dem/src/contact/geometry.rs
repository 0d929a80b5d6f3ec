//! Contact geometry, once for every pass that needs it (forces, health, energies, snapshots):
//! two spheres, a sphere and a plane, a sphere inside a vertical cylinder. Each gives the
//! overlap and the unit normal from the sphere (A) towards the other body (B).

use super::lanes::{Real, V3};
use glam::DVec3;

/// Two spheres, B's centre at `d` from A's, radii summing to `sum`: the overlap
/// `sum - |d|` (negative when apart) and the unit normal d / |d| (+z for coincident centres).
/// One division, not three.
#[inline(always)]
pub fn spheres<R: Real>(d: V3<R>, sum: R) -> (R, V3<R>) {
    let dist = d.dot(d).sqrt();
    let n = V3::select(
        dist.gt(R::splat(0.0)),
        d.scale(R::splat(1.0) / dist),
        V3::splat(DVec3::Z),
    );
    (sum - dist, n)
}

/// Whether spheres whose centres are `d` apart, radii summing to `sum`, overlap (the pair
/// pass's first test, before any root).
#[inline(always)]
pub fn spheres_touch(d: DVec3, sum: f64) -> bool {
    d.length_squared() < sum * sum
}

/// A sphere (centre `c`, radius `r`) and the plane through `point` whose unit `normal` points
/// to the side the sphere belongs on.
#[inline(always)]
pub fn plane(c: DVec3, r: f64, point: DVec3, normal: DVec3) -> Option<(f64, DVec3)> {
    let delta = r - (c - point).dot(normal);
    (delta > 0.0).then_some((delta, -normal))
}

/// A sphere inside the cylinder of `radius` about the vertical axis through (`x`, `y`).
#[inline(always)]
pub fn cylinder_inside(c: DVec3, r: f64, x: f64, y: f64, radius: f64) -> Option<(f64, DVec3)> {
    let dx = c.x - x;
    let dy = c.y - y;
    let s2 = dx * dx + dy * dy;
    let reach = radius - r;
    if reach > 0.0 && s2 <= reach * reach {
        return None;
    }
    let s = s2.sqrt();
    if s == 0.0 {
        return None;
    }
    Some((s - reach, DVec3::new(dx / s, dy / s, 0.0)))
}

/// Two spheres, scalar: (overlap, normal A -> B), if they overlap.
#[inline(always)]
pub fn sphere_pair(pa: DVec3, ra: f64, pb: DVec3, rb: f64) -> Option<(f64, DVec3)> {
    let d = pb - pa;
    let sum = ra + rb;
    if !spheres_touch(d, sum) {
        return None;
    }
    let (delta, n) = spheres::<f64>(d.into(), sum);
    Some((delta, n.into()))
}
