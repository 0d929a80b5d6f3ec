//! Triangle meshes from STL files: read (binary or ASCII, by `stl_io`), placed in the
//! scenario's frame (scale, then rotation, then offset), checked, and made into the walls a
//! run's world holds. `container.mesh` puts one in place of the paper's cylinder and plate:
//! its bottom (the triangles lying flat at its lowest level) becomes the plate, whose force is
//! the paper's P, the rest the wall. (The scenario's keys are read in `setup::mesh_input`, so
//! that this module, which the container's set-up uses, does not depend on the scenario.)

use dem::mesh::{MeshWall, TriMesh};
use dem::{DQuat, DVec3};
use std::path::Path;

/// The largest STL file read (a binary STL of five million triangles).
pub const MAX_STL_BYTES: u64 = 256 << 20;

/// Bytes a triangle costs the world (its vertices, normal, edges, bins and the grains' lists
/// near it), for the memory check.
const BYTES_PER_TRIANGLE: f64 = 400.0;

/// The container as meshes: the plate's (None: the mesh has no flat bottom, and the analytic
/// plate stays) and the wall's, with the file's content hash.
#[derive(Debug, Clone)]
pub struct MeshContainer {
    pub plate: Option<TriMesh>,
    pub wall: Option<TriMesh>,
    pub smooth_angle: f64,
    pub fnv1a: String,
}

/// A triangle mesh read from an STL file, as its file has it (no transform).
pub fn read_stl(path: &Path, memory: f64) -> Result<TriMesh, String> {
    let bytes = crate::files::read_input(path, MAX_STL_BYTES).map_err(|e| e.to_string())?;
    parse_stl(&bytes, memory)
}

/// A triangle mesh from the bytes of an STL file, refused if its triangles would need more
/// than a quarter of `memory` (bytes available).
pub fn parse_stl(bytes: &[u8], memory: f64) -> Result<TriMesh, String> {
    let mut cursor = std::io::Cursor::new(bytes);
    let ascii = bytes.starts_with(b"solid")
        && stl_io::create_stl_reader(&mut std::io::Cursor::new(bytes))
            .is_ok_and(|mut r| r.next().is_none_or(|t| t.is_ok()));
    if !ascii {
        // A binary STL: an 80-byte header, a count, 50 bytes a triangle. The count is checked
        // against the size before anything is read, so that a file that lies about it is
        // named, not read past its end.
        if bytes.len() < 84 {
            return Err(format!(
                "is not an STL file: {} bytes, neither ASCII (\"solid ...\") nor a binary STL's 84-byte header",
                bytes.len()
            ));
        }
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        let want = 84 + 50 * count;
        if bytes.len() as u64 != want {
            return Err(format!(
                "is a binary STL whose header claims {count} triangles ({want} bytes), but it holds {} bytes",
                bytes.len()
            ));
        }
    }
    let need = (bytes.len() as f64 / 50.0) * BYTES_PER_TRIANGLE;
    let have = memory;
    if need > 0.25 * have {
        return Err(format!(
            "needs about {:.1} GiB for its triangles, more than a quarter of the {:.1} GiB of memory available",
            need / 1073741824.0,
            have / 1073741824.0
        ));
    }
    let reader = stl_io::create_stl_reader(&mut cursor)
        .map_err(|e| format!("is not a valid STL file: {e}"))?;
    let mut soup = Vec::new();
    for (k, t) in reader.enumerate() {
        let t = t.map_err(|e| format!("triangle {k} cannot be read: {e}"))?;
        soup.push(
            t.vertices
                .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)),
        );
    }
    TriMesh::from_soup(&soup).map_err(|e| e.to_string())
}

/// The rotation of `degrees` about x, then y, then z (axes fixed).
pub fn rotation(degrees: [f64; 3]) -> DQuat {
    let [x, y, z] = degrees.map(f64::to_radians);
    DQuat::from_rotation_z(z) * DQuat::from_rotation_y(y) * DQuat::from_rotation_x(x)
}

/// A mesh split into its bottom (the triangles lying flat, within 1e-6 rad, with every
/// vertex at its lowest level) and the rest; either None where it has no triangle.
pub fn split_bottom(m: &TriMesh) -> (Option<TriMesh>, Option<TriMesh>) {
    let (lo, hi) = m.bounds();
    let tol = 1e-9 * (hi - lo).length();
    let flat = |t: usize| {
        m.normal(t).z.abs() > (1e-6f64).cos() && m.corners(t).iter().all(|p| p.z - lo.z <= tol)
    };
    let part = |keep: bool| {
        let tris: Vec<[u32; 3]> = (0..m.len())
            .filter(|&t| flat(t) == keep)
            .map(|t| m.triangles()[t])
            .collect();
        (!tris.is_empty())
            .then(|| TriMesh::new(m.vertices().to_vec(), tris).expect("triangles of a valid mesh"))
    };
    (part(true), part(false))
}

impl MeshContainer {
    /// The meshes as walls: the plate first (its force is the plate force), then the wall.
    pub fn walls(&self, plate_friction: f64, wall_friction: f64) -> Vec<MeshWall> {
        let wall = |name: &str, m: &TriMesh, friction| MeshWall {
            smooth_angle: self.smooth_angle,
            ..MeshWall::new(name, m.clone(), friction)
        };
        (self.plate.iter().map(|m| wall("plate", m, plate_friction)))
            .chain(self.wall.iter().map(|m| wall("wall", m, wall_friction)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ASCII STL of the box [-h, h]^2 x [0, z].
    pub fn box_stl(h: f64, z: f64) -> String {
        let v = |i: usize| {
            [
                if i & 1 == 1 { h } else { -h },
                if i & 2 == 2 { h } else { -h },
                if i & 4 == 4 { z } else { 0.0 },
            ]
        };
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut s = String::from("solid box\n");
        for q in quads {
            for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                s += "facet normal 0 0 0\nouter loop\n";
                for i in t {
                    let p = v(i);
                    s += &format!("vertex {:e} {:e} {:e}\n", p[0], p[1], p[2]);
                }
                s += "endloop\nendfacet\n";
            }
        }
        s + "endsolid box\n"
    }

    #[test]
    fn an_ascii_and_a_binary_box_read_alike_and_split_into_plate_and_wall() {
        let ascii = box_stl(0.1, 0.3);
        let a = parse_stl(ascii.as_bytes(), 1e12).unwrap();
        assert_eq!((a.len(), a.vertices().len()), (12, 8));
        assert_eq!(a.why_not_closed(), None);
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&12u32.to_le_bytes());
        for t in 0..a.len() {
            bin.extend_from_slice(&[0u8; 12]);
            for p in a.corners(t) {
                for x in p.to_array() {
                    bin.extend_from_slice(&(x as f32).to_le_bytes());
                }
            }
            bin.extend_from_slice(&[0u8; 2]);
        }
        let b = parse_stl(&bin, 1e12).unwrap();
        assert_eq!(b.len(), 12);
        for t in 0..12 {
            for (p, q) in a.corners(t).iter().zip(b.corners(t)) {
                assert!((*p - q).length() < 1e-7);
            }
        }
        let (plate, wall) = split_bottom(&a);
        assert_eq!((plate.unwrap().len(), wall.unwrap().len()), (2, 10));
    }

    #[test]
    fn broken_files_are_named_for_what_is_wrong() {
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1000u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 50]);
        let e = parse_stl(&bin, 1e12).unwrap_err();
        assert!(e.contains("claims 1000 triangles"), "{e}");
        assert!(
            parse_stl(b"hello", 1e12)
                .unwrap_err()
                .contains("not an STL")
        );
        let degenerate = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 2 0 0\nendloop\nendfacet\nendsolid x\n";
        let e = parse_stl(degenerate.as_bytes(), 1e12).unwrap_err();
        assert!(e.contains("zero area"), "{e}");
        let broken = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n";
        assert!(parse_stl(broken.as_bytes(), 1e12).is_err());
    }
}
