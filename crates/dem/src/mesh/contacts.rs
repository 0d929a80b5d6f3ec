//! A sphere's contacts with one mesh, each counted once, and the springs that follow them.
//!
//! The rule (the usual one of triangulated walls, e.g. LIGGGHTS's `fix mesh/surface`, and
//! Kremmer & Favier 2001): the sphere touches a triangle at the triangle's closest point, on
//! its face, an edge or a vertex. A face contact always counts. An edge contact counts unless
//! a triangle of that edge touches the sphere on its face (a sphere on a flat sheet of
//! triangles near an edge: the face of its own triangle is the contact), and once however many
//! triangles share the edge (a convex ridge). A vertex contact counts unless a triangle of the
//! vertex touches on its face or an edge of the vertex touches, and once. An edge or vertex
//! contact whose point lies in the plane of a face the sphere touches is that face's too (a
//! sphere near the centre of a fan of many triangles, whose cap reaches edges of triangles
//! that do not share one with its own). Last, two contacts whose normals are within the
//! mesh's smooth angle are one (the deeper): coplanar triangles met exactly on their shared
//! edge, or the nearly coplanar facets of a curved surface.
//!
//! Springs: each grain keeps `SLOTS` springs per mesh, each with the normal of the contact it
//! last carried. A contact takes the spring whose normal is nearest its own (within the
//! matching angle), so that the spring follows a grain sliding or rolling across triangles;
//! a slot that carries no contact this step is cleared.

use super::closest::{Region, closest_point};
use super::trimesh::TriMesh;
use glam::DVec3;

/// The springs a grain keeps per mesh: the contacts it can have with one mesh at once (a
/// grain in the corner of a box has three).
pub const SLOTS: usize = 4;

/// The most triangles a grain touches that are sorted out per step; past it the shallowest
/// are not seen (a mesh far finer than the grains).
const SEEN: usize = 32;

/// The feature of the mesh a contact lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Feature {
    Face(u32),
    Edge(u32),
    Vertex(u32),
}

/// One contact of a sphere with a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshTouch {
    /// Overlap (m).
    pub delta: f64,
    /// Unit normal from the sphere towards the mesh.
    pub n: DVec3,
    /// The mesh's point closest to the sphere's centre.
    pub point: DVec3,
    /// The triangle it was found on (for a shared edge or vertex, the lowest of them).
    pub tri: u32,
    pub feature: Feature,
}

const NONE: MeshTouch = MeshTouch {
    delta: 0.0,
    n: DVec3::ZERO,
    point: DVec3::ZERO,
    tri: 0,
    feature: Feature::Face(0),
};

/// A sphere's contacts with a mesh, deepest first: at most `SLOTS`.
#[derive(Debug, Clone, Copy)]
pub struct Touches {
    pub len: usize,
    pub at: [MeshTouch; SLOTS],
}

impl Touches {
    pub fn as_slice(&self) -> &[MeshTouch] {
        &self.at[..self.len]
    }
}

/// The contact of the sphere (centre `c`, radius `r`) with triangle `t`, if they overlap.
#[inline]
pub fn touch_triangle(mesh: &TriMesh, t: usize, c: DVec3, r: f64) -> Option<MeshTouch> {
    let [a, b, cc] = mesh.corners(t);
    let (q, region) = closest_point(c, a, b, cc);
    let d = q - c;
    let d2 = d.length_squared();
    if d2 >= r * r {
        return None;
    }
    let tri = mesh.triangles()[t];
    let edges = mesh.tri_edges(t);
    // A centre over the triangle's boundary (the closest point on an edge or vertex, straight
    // below it) meets the face: so a sphere over the shared edge of a flat sheet, or over the
    // centre of a fan, touches faces, which the rule of `touches` counts once.
    let over_face = |d2: f64| {
        let s = d.dot(mesh.normal(t));
        s * s >= d2 * super::SAME_PLANE.cos().powi(2)
    };
    let region = match region {
        Region::Edge(_) | Region::Vertex(_) if d2 > 0.0 && over_face(d2) => Region::Face,
        r => r,
    };
    let (delta, n, feature) = match region {
        Region::Face => {
            // As the plane wall computes it, so that a face gives the plane's bits.
            let nt = mesh.normal(t);
            let s = (c - a).dot(nt);
            if s >= 0.0 {
                (r - s, -nt, Feature::Face(t as u32))
            } else {
                (r + s, nt, Feature::Face(t as u32))
            }
        }
        Region::Edge(k) | Region::Vertex(k) if d2 == 0.0 => {
            // The centre on the edge or vertex itself: no direction from it; the face's.
            let _ = k;
            (r, -mesh.normal(t), Feature::Face(t as u32))
        }
        Region::Edge(k) => {
            let dist = d2.sqrt();
            (r - dist, d / dist, Feature::Edge(edges[k as usize]))
        }
        Region::Vertex(k) => {
            let dist = d2.sqrt();
            (r - dist, d / dist, Feature::Vertex(tri[k as usize]))
        }
    };
    Some(MeshTouch {
        delta,
        n,
        point: q,
        tri: t as u32,
        feature,
    })
}

/// The sphere's contacts with the mesh among the triangles `cand` (those that could touch
/// it), each counted once (the module's rule), deepest first; `smooth_cos`: the cosine of the
/// mesh's smooth angle.
pub fn touches(mesh: &TriMesh, cand: &[u32], c: DVec3, r: f64, smooth_cos: f64) -> Touches {
    // Most grains near a mesh touch no triangle or one, which the rule keeps as it is: found
    // without the buffer the rule needs (zeroing it was 85 % of this function's
    // instructions, measured by callgrind on the 8 cm bed in a 96-facet cylinder).
    let mut one = None;
    for (k, &t) in cand.iter().enumerate() {
        if let Some(m) = touch_triangle(mesh, t as usize, c, r) {
            if one.is_some() {
                return sorted_out(mesh, &cand[k..], c, r, smooth_cos, one);
            }
            one = Some(m);
        }
    }
    let mut out = Touches {
        len: 0,
        at: [NONE; SLOTS],
    };
    if let Some(m) = one {
        out.at[0] = m;
        out.len = 1;
    }
    out
}

/// `touches` where two or more triangles touch: `first` (found before `cand`) and those of
/// `cand`, sorted out by the module's rule.
#[cold]
fn sorted_out(
    mesh: &TriMesh,
    cand: &[u32],
    c: DVec3,
    r: f64,
    smooth_cos: f64,
    first: Option<MeshTouch>,
) -> Touches {
    let mut seen = [NONE; SEEN];
    let mut len = 0;
    if let Some(m) = first {
        seen[0] = m;
        len = 1;
    }
    for &t in cand {
        let Some(m) = touch_triangle(mesh, t as usize, c, r) else {
            continue;
        };
        if len < SEEN {
            seen[len] = m;
            len += 1;
        } else {
            // Keep the deepest: replace the shallowest if this one is deeper.
            let (w, _) = seen
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.delta.total_cmp(&b.1.delta))
                .expect("SEEN > 0");
            if m.delta > seen[w].delta {
                seen[w] = m;
            }
        }
    }
    let seen = &mut seen[..len];
    // Deepest first, then by feature: a total order, so the result does not depend on the
    // candidates' order.
    seen.sort_unstable_by(|a, b| {
        b.delta
            .total_cmp(&a.delta)
            .then(a.feature.cmp(&b.feature))
            .then(a.tri.cmp(&b.tri))
    });
    let on_face = |pred: &dyn Fn(usize) -> bool| {
        seen.iter().any(|s| match s.feature {
            Feature::Face(t) => pred(t as usize),
            _ => false,
        })
    };
    // A point in the plane of a face the sphere touches, to rounding (the plane through the
    // face's foot point, whose offset from the centre is r - delta along its normal).
    let in_face_plane = |q: DVec3| {
        seen.iter().any(|f| {
            matches!(f.feature, Feature::Face(_)) && ((q - f.point).dot(f.n)).abs() <= 1e-9 * r
        })
    };
    let mut out = Touches {
        len: 0,
        at: [NONE; SLOTS],
    };
    for s in seen.iter() {
        if out.len == SLOTS {
            break;
        }
        let counted = match s.feature {
            Feature::Face(_) => true,
            Feature::Edge(e) => {
                !on_face(&|t| mesh.tri_edges(t).contains(&e)) && !in_face_plane(s.point)
            }
            Feature::Vertex(v) => {
                !on_face(&|t| mesh.triangles()[t].contains(&v))
                    && !in_face_plane(s.point)
                    && !seen.iter().any(|o| match o.feature {
                        Feature::Edge(e) => mesh.edge(e as usize).contains(&v),
                        _ => false,
                    })
            }
        };
        let repeated = out.as_slice().iter().any(|o| {
            (o.feature == s.feature && !matches!(s.feature, Feature::Face(_)))
                || o.n.dot(s.n) > smooth_cos
        });
        if counted && !repeated {
            out.at[out.len] = *s;
            out.len += 1;
        }
    }
    out
}

/// `assign` for a step: each contact's slot, the slots' keys set to their contacts' normals
/// and the others' cleared; returns the slots and which slots carry no contact now (whose
/// springs the caller clears).
pub fn take_slots(
    touches: &Touches,
    keys: &mut [DVec3],
    match_cos: f64,
) -> ([usize; SLOTS], [bool; SLOTS]) {
    let slots = assign(touches, keys, match_cos);
    let mut free = [true; SLOTS];
    for (m, &s) in touches.as_slice().iter().zip(&slots) {
        free[s] = false;
        keys[s] = m.n;
    }
    for (key, _) in keys.iter_mut().zip(free).filter(|(_, f)| *f) {
        *key = DVec3::ZERO;
    }
    (slots, free)
}

/// Which slot each contact takes (`keys`: each slot's last normal, zero when free): the one
/// whose normal is nearest, within `match_cos`, else a free one, else any not yet taken.
pub fn assign(touches: &Touches, keys: &[DVec3], match_cos: f64) -> [usize; SLOTS] {
    let mut taken = [false; SLOTS];
    let mut slot = [usize::MAX; SLOTS];
    for (i, m) in touches.as_slice().iter().enumerate() {
        let mut best = None;
        let mut best_cos = match_cos;
        for (s, k) in keys.iter().enumerate().take(SLOTS) {
            if !taken[s] && *k != DVec3::ZERO {
                let cos = k.dot(m.n);
                if cos > best_cos {
                    best_cos = cos;
                    best = Some(s);
                }
            }
        }
        let s = best
            .or_else(|| (0..SLOTS).find(|&s| !taken[s] && keys[s] == DVec3::ZERO))
            .or_else(|| (0..SLOTS).find(|&s| !taken[s]))
            .expect("no more contacts than slots");
        taken[s] = true;
        slot[i] = s;
    }
    slot
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::trimesh::tests::cube;

    fn all(m: &TriMesh) -> Vec<u32> {
        (0..m.len() as u32).collect()
    }

    const EXACT: f64 = 1.0 - 1e-12;

    #[test]
    fn a_grain_on_a_face_touches_once_as_a_plane() {
        let c = cube();
        let p = DVec3::new(0.3, 0.6, -0.04);
        let t = touches(&c, &all(&c), p, 0.05, EXACT);
        assert_eq!(t.len, 1);
        let (d, n) = crate::contact::geometry::plane(p, 0.05, DVec3::ZERO, -DVec3::Z).unwrap();
        assert_eq!((t.at[0].delta, t.at[0].n), (d, n));
    }

    #[test]
    fn a_grain_on_the_shared_edge_of_coplanar_triangles_touches_once() {
        let c = cube();
        // The z = 0 face's diagonal runs from (0,0) to (1,1): a grain below it, on it and
        // either side.
        for s in [-1e-3, -1e-15, 0.0, 1e-15, 1e-3] {
            let p = DVec3::new(0.5 + s, 0.5 - s, -0.04);
            let t = touches(&c, &all(&c), p, 0.05, EXACT);
            assert_eq!(t.len, 1, "at offset {s}: {:?}", t.as_slice());
            assert!((t.at[0].delta - 0.01).abs() < 1e-15);
            assert_eq!(t.at[0].n, DVec3::Z);
        }
    }

    #[test]
    fn a_convex_edge_and_vertex_touch_once_with_their_own_geometry() {
        let c = cube();
        // Beyond the edge x = 1, z = 0 (outside the cube, below and to the side).
        let p = DVec3::new(1.03, 0.5, -0.03);
        let t = touches(&c, &all(&c), p, 0.05, EXACT);
        assert_eq!(t.len, 1, "{:?}", t.as_slice());
        assert!(matches!(t.at[0].feature, Feature::Edge(_)));
        let dist = (0.03f64 * 0.03 * 2.0).sqrt();
        assert!((t.at[0].delta - (0.05 - dist)).abs() < 1e-15);
        // Beyond the corner (1, 1, 1).
        let p = DVec3::splat(1.02);
        let t = touches(&c, &all(&c), p, 0.05, EXACT);
        assert_eq!(t.len, 1, "{:?}", t.as_slice());
        assert!(matches!(t.at[0].feature, Feature::Vertex(_)));
        assert!((t.at[0].delta - (0.05 - 0.02 * 3f64.sqrt())).abs() < 1e-15);
    }

    #[test]
    fn a_grain_in_a_corner_of_the_box_touches_its_three_faces() {
        let c = cube();
        let p = DVec3::new(0.04, 0.03, 0.02);
        let t = touches(&c, &all(&c), p, 0.05, EXACT);
        assert_eq!(t.len, 3, "{:?}", t.as_slice());
        // Deepest first: the z = 0 face, 0.02 from the centre, then y = 0, then x = 0.
        for (m, (delta, n)) in
            t.as_slice()
                .iter()
                .zip([(0.03, -DVec3::Z), (0.02, -DVec3::Y), (0.01, -DVec3::X)])
        {
            assert!(matches!(m.feature, Feature::Face(_)));
            assert!((m.delta - delta).abs() < 1e-15);
            assert_eq!(m.n, n);
        }
    }

    #[test]
    fn a_grain_near_the_centre_of_a_fan_of_triangles_touches_once_as_a_plane() {
        // 96 triangles about the origin at z = 0, as a faceted cylinder's bottom.
        let n = 96;
        let mut v = vec![DVec3::ZERO];
        v.extend((0..n).map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            DVec3::new(a.cos(), a.sin(), 0.0)
        }));
        let t: Vec<[u32; 3]> = (0..n as u32)
            .map(|k| [0, 1 + k, 1 + (k + 1) % n as u32])
            .collect();
        let fan = TriMesh::new(v, t).unwrap();
        // Inside one triangle, inside another, on the apex, on a spoke (a shared edge).
        for foot in [
            DVec3::new(1e-4, 5e-5, 0.0),
            DVec3::new(-3e-5, 2e-5, 0.0),
            DVec3::ZERO,
            DVec3::new(1e-4, 0.0, 0.0),
        ] {
            let c = foot + DVec3::new(0.0, 0.0, 1.99e-3);
            let t = touches(&fan, &all(&fan), c, 2e-3, EXACT);
            assert_eq!(t.len, 1, "{foot}: {:?}", t.as_slice());
            assert!((t.at[0].delta - 1e-5).abs() < 1e-15);
            assert_eq!(t.at[0].n, -DVec3::Z);
        }
    }

    #[test]
    fn springs_follow_their_contacts_and_free_slots_are_reused() {
        let c = cube();
        let t = touches(&c, &all(&c), DVec3::new(0.04, 0.5, 0.04), 0.05, EXACT);
        assert_eq!(t.len, 2);
        let keys = [DVec3::ZERO; SLOTS];
        let s = assign(&t, &keys, 0.8);
        assert_eq!(&s[..2], &[0, 1]);
        // Next step the slots hold the normals, listed the other way round.
        let mut keys = [DVec3::ZERO; SLOTS];
        keys[0] = t.at[1].n;
        keys[3] = t.at[0].n;
        let s = assign(&t, &keys, 0.8);
        assert_eq!(&s[..2], &[3, 0]);
    }
}
