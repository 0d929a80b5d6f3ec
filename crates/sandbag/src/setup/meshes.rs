//! Triangle meshes from STL files: read (binary or ASCII, by `stl_io`), placed in the
//! scenario's frame (scale, then rotation, then offset), checked, and made into the walls a
//! run's world holds. `container.mesh` puts one in place of the paper's cylinder and plate:
//! its bottom (the triangles lying flat at its lowest level) becomes the plate, whose force is
//! the paper's P, the rest the wall. `MeshPlacement` is the scenario's keys as the bed's
//! specification holds them (the bed is prepared in the mesh container); `setup::mesh_input`
//! reads them from a scenario.

use dem::mesh::{MeshWall, TriMesh};
use dem::{DQuat, DVec3};
use std::path::Path;

/// The largest STL file read (a binary STL of five million triangles).
pub const MAX_STL_BYTES: u64 = 256 << 20;

/// Bytes a triangle costs the world (its vertices, normal, edges, bins and the grains' lists
/// near it), for the memory check.
const BYTES_PER_TRIANGLE: f64 = 400.0;

/// The container as meshes: the plate's (None: the mesh has no flat bottom, and the analytic
/// plate stays) and the wall's.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshContainer {
    pub plate: Option<TriMesh>,
    pub wall: Option<TriMesh>,
    pub smooth_angle: f64,
    /// Its cross-section at half its height (m^2; `section_area`), kept: a bed's grain count
    /// asks for it often.
    pub area: f64,
}

/// `container.mesh` as a bed's specification holds it: the file, its content's hash (so that
/// a changed file is another bed) and its placement.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshPlacement {
    pub path: String,
    pub fnv1a: String,
    pub scale: f64,
    /// Degrees about x, then y, then z.
    pub rotation: [f64; 3],
    pub offset: [f64; 3],
    /// Degrees.
    pub smooth_angle: f64,
}

impl MeshPlacement {
    /// The container it places: read, placed, checked (its bottom at z = 0) and split; read
    /// once per file content and placement in a process (a bed's preparation builds its
    /// world several times).
    pub fn load(&self) -> Result<std::sync::Arc<MeshContainer>, String> {
        use std::collections::HashMap;
        use std::sync::{Arc, Mutex, OnceLock};
        static MEMO: OnceLock<Mutex<HashMap<String, Arc<MeshContainer>>>> = OnceLock::new();
        let key = format!("{self:?}");
        let memo = MEMO.get_or_init(Default::default);
        if let Some(c) = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(c.clone());
        }
        let bad = |e: &dyn std::fmt::Display| format!("container.mesh = {:?}: {e}", self.path);
        let bytes =
            crate::files::read_input(Path::new(&self.path), MAX_STL_BYTES).map_err(|e| bad(&e))?;
        let mesh =
            parse_stl(&bytes, crate::files::available_memory_bytes()).map_err(|e| bad(&e))?;
        let placed = mesh
            .transformed(
                self.scale,
                rotation(self.rotation),
                DVec3::from_array(self.offset),
            )
            .map_err(|e| bad(&e))?;
        let (lo, hi) = placed.bounds();
        if lo.z > 1e-9 * (hi - lo).length() + 1e-12 || hi.z <= 0.0 {
            return Err(bad(&format!(
                "placed, it spans z = {:.4e} to {:.4e} m: the container's bottom must lie at z = 0 (the bed rests on it), set container.mesh_offset",
                lo.z, hi.z
            )));
        }
        let (plate, wall) = split_bottom(&placed);
        let mut c = MeshContainer {
            plate,
            wall,
            smooth_angle: self.smooth_angle.to_radians(),
            area: 0.0,
        };
        c.area = c.section_area();
        if !(c.area > 0.0) {
            return Err(bad(
                &"holds no volume: no point of its box at half its height lies inside it (a container needs walls around its bottom)",
            ));
        }
        let c = Arc::new(c);
        memo.lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, c.clone());
        Ok(c)
    }
}

/// `projectile.mesh` with its shaping: the file, its content's hash, its scale and attitude,
/// and the body's contact constants.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyMesh {
    pub path: String,
    pub fnv1a: String,
    pub scale: f64,
    /// Degrees about x, then y, then z.
    pub rotation: [f64; 3],
    /// Degrees.
    pub smooth_angle: f64,
    /// m.
    pub vertex_radius: f64,
}

impl BodyMesh {
    /// The mesh read, scaled and turned (about the file's origin: the drop places it), and
    /// checked closed with its normals out (a free body needs a volume).
    pub fn load(&self) -> Result<TriMesh, String> {
        let bad = |e: &dyn std::fmt::Display| format!("projectile.mesh = {:?}: {e}", self.path);
        let mesh = read_stl(
            Path::new(&self.path),
            crate::files::available_memory_bytes(),
        )
        .map_err(|e| bad(&e))?;
        let placed = mesh
            .transformed(self.scale, rotation(self.rotation), DVec3::ZERO)
            .map_err(|e| bad(&e))?;
        if let Some(why) = placed.why_not_closed() {
            return Err(bad(&format!(
                "bounds no volume, so it has no mass or inertia: {why}"
            )));
        }
        if !(placed.signed_volume() > 0.0) {
            return Err(bad(
                &"its normals point inwards (every triangle turned the wrong way)",
            ));
        }
        Ok(placed)
    }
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
    fn parts(&self) -> impl Iterator<Item = &TriMesh> {
        self.plate.iter().chain(self.wall.iter())
    }

    /// The box holding both parts.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.parts()
            .map(TriMesh::bounds)
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), (a, b)| {
                (l.min(a), h.max(b))
            })
    }

    /// Whether `p` lies inside the container: a ray from it across the container (along x,
    /// tilted off the mesh's edges) crosses its wall an odd number of times. At a height
    /// clamped into the wall's, so that a point above an open top is judged by the section
    /// below it.
    pub fn inside(&self, p: DVec3) -> bool {
        let (lo, hi) = self.bounds();
        let span = (hi - lo).length();
        let z = p.z.clamp(lo.z + 1e-6 * span, hi.z - 1e-6 * span);
        let o = DVec3::new(p.x, p.y, z);
        // An irrational tilt, so that the ray meets no edge or vertex of a regular mesh.
        let dir = DVec3::new(1.0, 0.000_137_235_9, 0.000_071_830_2).normalize();
        let mut crossings = 0;
        for m in self.parts() {
            for t in 0..m.len() {
                if ray_hits(o, dir, m.corners(t)) {
                    crossings += 1;
                }
            }
        }
        crossings % 2 == 1
    }

    /// The container's cross-section area (m^2) at half its height: the fraction of a
    /// 128 x 128 grid over its box that lies inside, times the box's section.
    pub fn section_area(&self) -> f64 {
        let (lo, hi) = self.bounds();
        let n = 128;
        let z = 0.5 * (lo.z + hi.z);
        let mut inside = 0usize;
        for i in 0..n {
            for j in 0..n {
                let x = lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / n as f64;
                let y = lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / n as f64;
                inside += self.inside(DVec3::new(x, y, z)) as usize;
            }
        }
        (hi.x - lo.x) * (hi.y - lo.y) * inside as f64 / (n * n) as f64
    }

    /// The largest distance of the container from the z axis in x or y: the half width of
    /// the square a bed's generation grid covers.
    pub fn half_width(&self) -> f64 {
        let (lo, hi) = self.bounds();
        lo.x.abs().max(hi.x.abs()).max(lo.y.abs()).max(hi.y.abs())
    }

    /// Whether a grain of radius `r` at `p` touches no triangle of the container.
    pub fn clear_of(&self, p: DVec3, r: f64) -> bool {
        self.parts().all(|m| {
            (0..m.len()).all(|t| {
                let [a, b, c] = m.corners(t);
                let (q, _) = dem::mesh::closest::closest_point(p, a, b, c);
                (q - p).length_squared() >= r * r
            })
        })
    }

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

/// An ASCII STL of the box [-h, h]^2 x [z0, z0 + z] as 12 triangles (normals out),
/// coordinates times `unit`: a container to start from, and the tests'.
pub fn ascii_box(h: f64, z0: f64, z: f64, unit: f64) -> String {
    let v = |i: usize| {
        [
            if i & 1 == 1 { h } else { -h },
            if i & 2 == 2 { h } else { -h },
            z0 + if i & 4 == 4 { z } else { 0.0 },
        ]
        .map(|x| x * unit)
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
            s += "facet normal 0 0 0\n outer loop\n";
            for i in t {
                let p = v(i);
                s += &format!("  vertex {:e} {:e} {:e}\n", p[0], p[1], p[2]);
            }
            s += " endloop\nendfacet\n";
        }
    }
    s + "endsolid box\n"
}

/// Whether the ray from `o` along `dir` crosses triangle `t` (Moller-Trumbore, ahead of
/// `o`).
fn ray_hits(o: DVec3, dir: DVec3, t: [DVec3; 3]) -> bool {
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    e2.dot(q) * inv > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_ascii_and_a_binary_box_read_alike_and_split_into_plate_and_wall() {
        let ascii = ascii_box(0.1, 0.0, 0.3, 1.0);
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
    fn a_box_container_knows_its_inside_and_its_section() {
        let (plate, wall) =
            split_bottom(&parse_stl(ascii_box(0.1, 0.0, 0.3, 1.0).as_bytes(), 1e12).unwrap());
        let c = MeshContainer {
            plate,
            wall,
            smooth_angle: 0.0,
            area: 0.0,
        };
        assert!(c.inside(DVec3::new(0.05, -0.09, 0.1)));
        assert!(
            c.inside(DVec3::new(0.0, 0.0, 0.5)),
            "above the top: judged below it"
        );
        assert!(!c.inside(DVec3::new(0.11, 0.0, 0.1)));
        assert!(!c.inside(DVec3::new(0.0, -0.2, 0.1)));
        assert!(
            (c.section_area() - 0.04).abs() < 1e-3 * 0.04,
            "{}",
            c.section_area()
        );
        assert!((c.half_width() - 0.1).abs() < 1e-7, "{}", c.half_width());
        assert!(c.clear_of(DVec3::new(0.0, 0.0, 0.01), 0.005));
        assert!(!c.clear_of(DVec3::new(0.098, 0.0, 0.1), 0.005));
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
