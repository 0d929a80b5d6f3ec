//! A mesh's triangles binned in a uniform grid by their bounding boxes, so that the triangles
//! near a grain are found in the cells its reach overlaps, not by a scan of the mesh.

use super::closest::closest_point;
use super::trimesh::TriMesh;
use glam::DVec3;

/// The most cells a mesh's grid holds: past it the cells grow (a large mesh of a few big
/// triangles must not cost memory for empty cells).
const MAX_CELLS: usize = 1 << 21;

#[derive(Debug, Clone, Default)]
pub struct Bins {
    origin: DVec3,
    cell: f64,
    dims: [usize; 3],
    /// Cell c's triangles: `tris[start[c]..start[c + 1]]`, in ascending order.
    start: Vec<u32>,
    tris: Vec<u32>,
}

impl Bins {
    /// The mesh's triangles binned in cells of side `cell` at least.
    pub fn new(mesh: &TriMesh, cell: f64) -> Self {
        let (lo, hi) = mesh.bounds();
        let span = (hi - lo).max(DVec3::splat(1e-12));
        // Cells no smaller than a 64th of the mesh: a body's search (one large sphere) then
        // reads a few cells, and a world without grains yet (cell 0) builds a small grid.
        let mut cell = cell.max(span.max_element() / 64.0);
        let dims = loop {
            let d = (span / cell).ceil().as_uvec3();
            let d = [d.x.max(1), d.y.max(1), d.z.max(1)].map(|x| x as usize);
            if d[0].saturating_mul(d[1]).saturating_mul(d[2]) <= MAX_CELLS {
                break d;
            }
            cell *= 2.0;
        };
        let mut b = Self {
            origin: lo,
            cell,
            dims,
            start: Vec::new(),
            tris: Vec::new(),
        };
        let ncell = dims[0] * dims[1] * dims[2];
        // Two passes (count, then fill), not a list per cell: a fine grid of many empty
        // cells costs one allocation, not one per cell.
        let cells_of = |t: usize| {
            let [a, bb, c] = mesh.corners(t);
            let (i0, i1) = (b.index3(a.min(bb).min(c)), b.index3(a.max(bb).max(c)));
            (i0[2]..=i1[2]).flat_map(move |z| {
                (i0[1]..=i1[1]).flat_map(move |y| (i0[0]..=i1[0]).map(move |x| [x, y, z]))
            })
        };
        let mut start = vec![0u32; ncell + 1];
        for t in 0..mesh.len() {
            for i in cells_of(t) {
                start[b.flat(i) + 1] += 1;
            }
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut tris = vec![0u32; start[ncell] as usize];
        for t in 0..mesh.len() {
            for i in cells_of(t) {
                let c = b.flat(i);
                tris[fill[c] as usize] = t as u32;
                fill[c] += 1;
            }
        }
        (b.start, b.tris) = (start, tris);
        b
    }

    /// The bins of the same mesh moved by `d`.
    pub fn translate(&mut self, d: DVec3) {
        self.origin += d;
    }

    /// Whether it was ever built (a default one holds no cells).
    pub fn is_empty(&self) -> bool {
        self.start.is_empty()
    }

    fn index3(&self, p: DVec3) -> [usize; 3] {
        let q = ((p - self.origin) / self.cell).floor();
        let c = |v: f64, d: usize| (v.max(0.0) as usize).min(d - 1);
        [
            c(q.x, self.dims[0]),
            c(q.y, self.dims[1]),
            c(q.z, self.dims[2]),
        ]
    }

    fn flat(&self, i: [usize; 3]) -> usize {
        (i[2] * self.dims[1] + i[1]) * self.dims[0] + i[0]
    }

    /// The triangles within `reach` of `p`, ascending, appended to `out`.
    pub fn near(&self, mesh: &TriMesh, p: DVec3, reach: f64, out: &mut Vec<u32>) {
        let (lo, hi) = mesh.bounds();
        if (p - lo).min_element() < -reach || (hi - p).min_element() < -reach {
            return;
        }
        let from = out.len();
        let (i0, i1) = (self.index3(p - reach), self.index3(p + reach));
        for z in i0[2]..=i1[2] {
            for y in i0[1]..=i1[1] {
                for x in i0[0]..=i1[0] {
                    let c = self.flat([x, y, z]);
                    let cell = &self.tris[self.start[c] as usize..self.start[c + 1] as usize];
                    for &t in cell {
                        let [a, b, cc] = mesh.corners(t as usize);
                        let (q, _) = closest_point(p, a, b, cc);
                        if (q - p).length_squared() < reach * reach {
                            out.push(t);
                        }
                    }
                }
            }
        }
        out[from..].sort_unstable();
        let mut k = from;
        for i in from..out.len() {
            if i == from || out[i] != out[k - 1] {
                out[k] = out[i];
                k += 1;
            }
        }
        out.truncate(k);
    }
}
