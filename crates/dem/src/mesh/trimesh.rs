//! A triangle mesh: shared vertices, triangles as vertex triples, and what the contacts read
//! of it (each triangle's unit normal and edges, each edge's vertices), checked when built.

use crate::error::DemError;
use glam::{DQuat, DVec3};
use std::collections::HashMap;

/// A triangle mesh. Built by `new` or `from_soup`, which refuse what no contact can use (no
/// triangles, a vertex not finite, an index out of range, a triangle of no area); the derived
/// arrays are rebuilt, not read, when a mesh is read back (`serde(try_from)`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Raw", into = "Raw")]
pub struct TriMesh {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    /// Unit normal of each triangle, (b - a) x (c - a) normalised: the right-hand rule of its
    /// vertex order.
    normals: Vec<DVec3>,
    /// Each triangle's edges: edge k joins its vertices k and (k + 1) % 3.
    tri_edges: Vec<[u32; 3]>,
    /// Each edge's vertices (lower index first).
    edges: Vec<[u32; 2]>,
    /// How many triangles use each edge, and how many of them run it from its lower vertex.
    edge_uses: Vec<(u32, u32)>,
    lo: DVec3,
    hi: DVec3,
}

/// A mesh as written: its vertices and triangles.
#[derive(serde::Serialize, serde::Deserialize)]
struct Raw {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
}

impl TryFrom<Raw> for TriMesh {
    type Error = DemError;
    fn try_from(r: Raw) -> Result<Self, DemError> {
        TriMesh::new(r.vertices, r.triangles)
    }
}

impl From<TriMesh> for Raw {
    fn from(m: TriMesh) -> Raw {
        Raw {
            vertices: m.vertices,
            triangles: m.triangles,
        }
    }
}

fn bad(what: String) -> DemError {
    DemError::Mesh(what)
}

/// A triangle's area below this fraction of its longest edge squared is no area: its normal
/// would be noise.
const THIN: f64 = 1e-12;

impl TriMesh {
    pub fn new(vertices: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Self, DemError> {
        if triangles.is_empty() {
            return Err(bad("the mesh has no triangles".into()));
        }
        if let Some(k) = vertices.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("vertex {k} is not finite: {}", vertices[k])));
        }
        let nv = vertices.len();
        let mut normals = Vec::with_capacity(triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= nv) {
                return Err(bad(format!(
                    "triangle {t} names vertex {i}, of {nv} vertices"
                )));
            }
            let [a, b, c] = tri.map(|i| vertices[i as usize]);
            let n = (b - a).cross(c - a);
            let longest = (b - a)
                .length_squared()
                .max((c - b).length_squared())
                .max((a - c).length_squared());
            if !(n.length() > THIN * longest) {
                return Err(bad(format!(
                    "triangle {t} has zero area (vertices {a}, {b}, {c})"
                )));
            }
            normals.push(n.normalize());
        }
        let mut index: HashMap<[u32; 2], u32> = HashMap::new();
        let mut edges = Vec::new();
        let mut edge_uses: Vec<(u32, u32)> = Vec::new();
        let tri_edges = triangles
            .iter()
            .map(|tri| {
                std::array::from_fn(|k| {
                    let (u, v) = (tri[k], tri[(k + 1) % 3]);
                    let key = [u.min(v), u.max(v)];
                    let e = *index.entry(key).or_insert_with(|| {
                        edges.push(key);
                        edge_uses.push((0, 0));
                        edges.len() as u32 - 1
                    });
                    let uses = &mut edge_uses[e as usize];
                    uses.0 += 1;
                    uses.1 += (u < v) as u32;
                    e
                })
            })
            .collect();
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for tri in &triangles {
            for &i in tri {
                lo = lo.min(vertices[i as usize]);
                hi = hi.max(vertices[i as usize]);
            }
        }
        Ok(Self {
            vertices,
            triangles,
            normals,
            tri_edges,
            edges,
            edge_uses,
            lo,
            hi,
        })
    }

    /// A mesh from a triangle soup (as STL holds it: three corners per triangle), corners
    /// with the same bits welded into one vertex, in order of first use.
    pub fn from_soup(soup: &[[DVec3; 3]]) -> Result<Self, DemError> {
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let triangles = soup
            .iter()
            .map(|corners| {
                corners.map(|p| {
                    *index
                        .entry([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
                        .or_insert_with(|| {
                            vertices.push(p);
                            vertices.len() as u32 - 1
                        })
                })
            })
            .collect();
        Self::new(vertices, triangles)
    }

    /// This mesh scaled about the origin, then rotated, then translated.
    pub fn transformed(
        &self,
        scale: f64,
        rotation: DQuat,
        translation: DVec3,
    ) -> Result<Self, DemError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(bad(format!("scale {scale} must be a finite number > 0")));
        }
        let vertices = self
            .vertices
            .iter()
            .map(|&v| rotation * (scale * v) + translation)
            .collect();
        Self::new(vertices, self.triangles.clone())
    }

    /// The same mesh moved by `d` (a prescribed motion's step).
    pub fn translated(&mut self, d: DVec3) {
        for v in &mut self.vertices {
            *v += d;
        }
        self.lo += d;
        self.hi += d;
    }

    /// This mesh made `local` (of the same triangles) turned by `q` and moved by `x`: a rigid
    /// body's surface at its pose. The normals are computed as `new` computes them, so that a
    /// mesh read back (rebuilt by `new`) has the same bits.
    pub fn pose_from(&mut self, local: &TriMesh, q: DQuat, x: DVec3) {
        debug_assert_eq!(self.vertices.len(), local.vertices.len());
        for (v, &l) in self.vertices.iter_mut().zip(&local.vertices) {
            *v = q * l + x;
        }
        // The box as `new` finds it (over the triangles' corners).
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for tri in &self.triangles {
            for &i in tri {
                lo = lo.min(self.vertices[i as usize]);
                hi = hi.max(self.vertices[i as usize]);
            }
        }
        for (n, tri) in self.normals.iter_mut().zip(&self.triangles) {
            let [a, b, c] = tri.map(|i| self.vertices[i as usize]);
            *n = (b - a).cross(c - a).normalize();
        }
        (self.lo, self.hi) = (lo, hi);
    }

    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Triangle `t`'s corners.
    #[inline(always)]
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    #[inline(always)]
    pub fn normal(&self, t: usize) -> DVec3 {
        self.normals[t]
    }

    #[inline(always)]
    pub(crate) fn tri_edges(&self, t: usize) -> [u32; 3] {
        self.tri_edges[t]
    }

    #[inline(always)]
    pub(crate) fn edge(&self, e: usize) -> [u32; 2] {
        self.edges[e]
    }

    /// The box holding every vertex (lowest corner, highest corner).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }

    /// Each triangle's area.
    pub fn areas(&self) -> Vec<f64> {
        (0..self.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .collect()
    }

    /// Why the mesh bounds no volume, if it does not: an edge used by other than two
    /// triangles (a hole or a non-manifold edge), or two triangles running an edge the same
    /// way (the normals of a surface turned inconsistently).
    pub fn why_not_closed(&self) -> Option<String> {
        for (e, &(uses, forward)) in self.edge_uses.iter().enumerate() {
            let [u, v] = self.edges[e];
            let (a, b) = (self.vertices[u as usize], self.vertices[v as usize]);
            if uses != 2 {
                return Some(format!(
                    "the edge from {a} to {b} belongs to {uses} triangle{} (a closed surface has 2)",
                    if uses == 1 { "" } else { "s" }
                ));
            }
            if forward != 1 {
                return Some(format!(
                    "the two triangles on the edge from {a} to {b} run it the same way: their \
                     normals are turned inconsistently"
                ));
            }
        }
        None
    }

    /// The volume a closed mesh bounds, positive when its normals point out (the divergence
    /// theorem over its triangles, about its box's centre for accuracy).
    pub fn signed_volume(&self) -> f64 {
        let o = 0.5 * (self.lo + self.hi);
        (0..self.len())
            .map(|t| {
                let [a, b, c] = self.corners(t).map(|p| p - o);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Whether `p` lies inside the closed mesh: its winding number (the solid angle the
    /// triangles subtend at `p`, over 4 pi; van Oosterom & Strackee 1983), above a half. Of
    /// any orientation of the normals, exact away from the surface.
    pub fn contains(&self, p: DVec3) -> bool {
        if (p - self.lo).min_element() < 0.0 || (self.hi - p).min_element() < 0.0 {
            return false;
        }
        let mut omega = 0.0;
        for t in 0..self.len() {
            let [a, b, c] = self.corners(t).map(|v| v - p);
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let num = a.dot(b.cross(c));
            let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
            omega += 2.0 * num.atan2(den);
        }
        (omega / (4.0 * std::f64::consts::PI)).abs() > 0.5
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The unit cube [0, 1]^3 as 12 triangles, normals out.
    pub fn cube() -> TriMesh {
        let v: Vec<DVec3> = (0..8)
            .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let quads = [
            [0, 2, 3, 1], // z = 0, normal -z
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let tris = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriMesh::new(v, tris).unwrap()
    }

    #[test]
    fn a_cube_is_closed_with_its_volume_and_knows_its_inside() {
        let c = cube();
        assert_eq!(c.len(), 12);
        assert_eq!(c.why_not_closed(), None);
        assert!((c.signed_volume() - 1.0).abs() < 1e-14);
        assert!(c.contains(DVec3::splat(0.5)));
        assert!(c.contains(DVec3::new(0.01, 0.99, 0.5)));
        assert!(!c.contains(DVec3::new(1.01, 0.5, 0.5)));
        assert!(!c.contains(DVec3::new(0.5, 0.5, -0.2)));
        let big = c
            .transformed(2.0, DQuat::from_rotation_z(0.3), DVec3::X)
            .unwrap();
        assert!((big.signed_volume() - 8.0).abs() < 1e-12);
    }

    #[test]
    fn open_inverted_and_degenerate_meshes_are_named() {
        let c = cube();
        let open = TriMesh::new(c.vertices.clone(), c.triangles[..11].to_vec()).unwrap();
        assert!(
            open.why_not_closed()
                .unwrap()
                .contains("belongs to 1 triangle")
        );
        let mut flipped = c.triangles.clone();
        flipped[0].swap(1, 2);
        let turned = TriMesh::new(c.vertices.clone(), flipped).unwrap();
        assert!(turned.why_not_closed().unwrap().contains("same way"));
        let inside_out: Vec<[u32; 3]> = c.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
        let inv = TriMesh::new(c.vertices.clone(), inside_out).unwrap();
        assert_eq!(inv.why_not_closed(), None);
        assert!(inv.signed_volume() < 0.0);
        let flat = TriMesh::new(vec![DVec3::ZERO, DVec3::X, 2.0 * DVec3::X], vec![[0, 1, 2]]);
        assert!(flat.unwrap_err().to_string().contains("zero area"));
        let out = TriMesh::new(vec![DVec3::ZERO, DVec3::X], vec![[0, 1, 2]]);
        assert!(out.unwrap_err().to_string().contains("names vertex 2"));
        assert!(TriMesh::new(vec![], vec![]).is_err());
    }

    #[test]
    fn a_soup_is_welded_and_a_mesh_reads_back_as_it_was() {
        let c = cube();
        let soup: Vec<[DVec3; 3]> = (0..c.len()).map(|t| c.corners(t)).collect();
        let w = TriMesh::from_soup(&soup).unwrap();
        assert_eq!(w.vertices().len(), 8);
        assert_eq!(w.why_not_closed(), None);
        let json = serde_json::to_string(&w).unwrap();
        let back: TriMesh = serde_json::from_str(&json).unwrap();
        assert_eq!(back, w);
    }
}
