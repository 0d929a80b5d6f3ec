//! The closest point of a triangle to a point, and which feature of the triangle it lies on
//! (its face, one of its edges, one of its vertices): what a mesh contact needs to count a
//! contact once where triangles meet.
//!
//! Written here rather than taken from a geometry crate (parry's `Triangle` projection does
//! the same): the force pass calls it per grain and triangle every step on glam's vectors,
//! and the feature must come from the same comparisons that give the point, so that a grain
//! on a shared edge gets the edge from both triangles. Ericson, "Real-Time Collision
//! Detection" (2005), sec. 5.1.5: Voronoi regions by barycentric signs.

use glam::DVec3;

/// Where on triangle (a, b, c) the closest point lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    Face,
    /// Vertex 0, 1 or 2 (a, b, c).
    Vertex(u8),
    /// Edge k from vertex k to vertex (k + 1) % 3: 0 = ab, 1 = bc, 2 = ca.
    Edge(u8),
}

/// The point of triangle (a, b, c) closest to `p`, and its region.
#[inline]
pub fn closest_point(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, Region) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Region::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Region::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Region::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Region::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Region::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Region::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Region::Face)
}

/// The distance from `p` to the segment (a, b).
pub fn segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - (a + t * ab)).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closest point by brute force: the best of a fine barycentric sampling.
    fn sampled(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let q = a + u * (b - a) + v * (c - a);
                best = best.min((p - q).length());
            }
        }
        best
    }

    #[test]
    fn the_closest_point_is_no_farther_than_any_sampled_point_and_on_its_region() {
        let (a, b, c) = (
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.1, 0.0),
            DVec3::new(0.2, 0.9, 0.3),
        );
        let mut seen = std::collections::HashSet::new();
        for k in 0..200 {
            let f = k as f64;
            let p = DVec3::new(
                (f * 0.37).sin() * 1.5 + 0.4,
                (f * 0.73).cos() * 1.5 + 0.3,
                (f * 1.31).sin(),
            );
            let (q, region) = closest_point(p, a, b, c);
            let d = (p - q).length();
            let s = sampled(p, a, b, c);
            assert!(d <= s + 1e-12, "{p}: {d} > sampled {s}");
            assert!(s - d < 5e-3, "{p}: {d} much below sampled {s}");
            let on = match region {
                Region::Face => {
                    let n = (b - a).cross(c - a).normalize();
                    (q - a).dot(n).abs() < 1e-12
                }
                Region::Vertex(0) => q == a,
                Region::Vertex(1) => q == b,
                Region::Vertex(_) => q == c,
                Region::Edge(0) => segment_distance(q, a, b) < 1e-12,
                Region::Edge(1) => segment_distance(q, b, c) < 1e-12,
                Region::Edge(_) => segment_distance(q, c, a) < 1e-12,
            };
            assert!(on, "{p}: {q} not on {region:?}");
            seen.insert(format!("{region:?}"));
        }
        // The sampling reaches the face, every edge and every vertex.
        assert_eq!(seen.len(), 7, "{seen:?}");
    }
}
