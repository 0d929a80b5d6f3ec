//! VTK XML PolyData (`.vtp`) for ParaView: grains (and the projectile) as points with their
//! arrays, contacts as line cells, the container as a surface, and `.pvd` time-series
//! indexes. Arrays are stored as appended raw binary (UInt64 headers), which every VTK reader
//! since 5.x accepts and which is compact for large beds.
//!
//! Written by hand: the one Rust VTK crate (vtkio) is stale, and the format needed is one XML
//! header and a byte blob.

use crate::run::snapshot::Snapshot;
use dem::Partner;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

/// One array of a piece.
enum Data {
    F64(Vec<f64>),
    I64(Vec<i64>),
}

struct Array {
    name: &'static str,
    components: usize,
    data: Data,
}

impl Array {
    fn f64(name: &'static str, components: usize, data: Vec<f64>) -> Self {
        Self {
            name,
            components,
            data: Data::F64(data),
        }
    }
    fn i64(name: &'static str, data: Vec<i64>) -> Self {
        Self {
            name,
            components: 1,
            data: Data::I64(data),
        }
    }
    fn bytes(&self) -> Vec<u8> {
        match &self.data {
            Data::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Data::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
    fn vtk_type(&self) -> &'static str {
        match self.data {
            Data::F64(_) => "Float64",
            Data::I64(_) => "Int64",
        }
    }
}

/// The cells of a piece: vertices, lines or polygons, as VTK connectivity + offsets.
struct Cells {
    kind: &'static str,
    connectivity: Vec<i64>,
    offsets: Vec<i64>,
}

/// Serialise one PolyData piece.
fn polydata(
    points: Vec<f64>,
    cells: Cells,
    point_data: Vec<Array>,
    cell_data: Vec<Array>,
) -> Vec<u8> {
    let n_points = points.len() / 3;
    let n_cells = cells.offsets.len();
    let mut blob: Vec<u8> = Vec::new();
    let mut xml = String::new();
    let mut put = |xml: &mut String, a: &Array| {
        let _ = writeln!(
            xml,
            "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>",
            a.vtk_type(),
            a.name,
            a.components,
            blob.len()
        );
        let b = a.bytes();
        blob.extend_from_slice(&(b.len() as u64).to_le_bytes());
        blob.extend_from_slice(&b);
    };
    let count = |k: &str| if cells.kind == k { n_cells } else { 0 };
    let _ = write!(
        xml,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n<Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
        count("Verts"),
        count("Lines"),
        count("Polys")
    );
    xml.push_str("<PointData>\n");
    for a in &point_data {
        put(&mut xml, a);
    }
    xml.push_str("</PointData>\n<CellData>\n");
    for a in &cell_data {
        put(&mut xml, a);
    }
    xml.push_str("</CellData>\n<Points>\n");
    put(&mut xml, &Array::f64("Points", 3, points));
    let _ = write!(xml, "</Points>\n<{}>\n", cells.kind);
    put(&mut xml, &Array::i64("connectivity", cells.connectivity));
    put(&mut xml, &Array::i64("offsets", cells.offsets));
    let _ = write!(
        xml,
        "</{}>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_",
        cells.kind
    );
    let mut out = xml.into_bytes();
    out.extend_from_slice(&blob);
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
}

/// Grains and the projectile as points: `radius`, `velocity`, `force`, `id` (-1: the
/// projectile) and `kind` (0 grain, 1 projectile).
pub fn particles_vtp(s: &Snapshot) -> Vec<u8> {
    let g = &s.grains;
    let n = g.id.len() + usize::from(s.body.is_some());
    let mut pts = Vec::with_capacity(3 * n);
    let mut radius = Vec::with_capacity(n);
    let mut vel = Vec::with_capacity(3 * n);
    let mut force = Vec::with_capacity(3 * n);
    let mut id = Vec::with_capacity(n);
    let mut kind = Vec::with_capacity(n);
    for k in 0..g.id.len() {
        pts.extend_from_slice(&g.pos[k]);
        radius.push(g.radius[k]);
        vel.extend_from_slice(&g.vel[k]);
        force.extend_from_slice(&g.force[k]);
        id.push(g.id[k] as i64);
        kind.push(0);
    }
    if let Some(b) = &s.body {
        pts.extend_from_slice(&b.pos);
        radius.push(b.radius);
        vel.extend_from_slice(&b.vel);
        force.extend_from_slice(&b.force);
        id.push(-1);
        kind.push(1);
    }
    let cells = Cells {
        kind: "Verts",
        connectivity: (0..n as i64).collect(),
        offsets: (1..=n as i64).collect(),
    };
    polydata(
        pts,
        cells,
        vec![
            Array::f64("radius", 1, radius),
            Array::f64("velocity", 3, vel),
            Array::f64("force", 3, force),
            Array::i64("id", id),
            Array::i64("kind", kind),
        ],
        vec![],
    )
}

/// Contacts as line cells from one centre to the other (for a wall, to the contact point):
/// cell arrays `normal_force`, `tangential_force` (3), `overlap`, `kind` (0 grain-grain,
/// 1 grain-wall, 2 grain-projectile, 3 projectile-wall), `id_a`, `id_b` (wall index for
/// walls, -1 for the projectile).
pub fn contacts_vtp(s: &Snapshot) -> Vec<u8> {
    let centre = s.centres();
    let n = s.contacts.len();
    let mut pts = Vec::with_capacity(6 * n);
    let (mut fn_, mut ft, mut ov, mut kind, mut ia, mut ib) = (
        Vec::with_capacity(n),
        Vec::with_capacity(3 * n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for c in &s.contacts {
        let a = centre(c.a);
        let (b, k, idb) = match c.b {
            Partner::Grain(j) => (centre(Some(j)), if c.a.is_some() { 0 } else { 2 }, j as i64),
            Partner::Wall(w) => (
                c.point.to_array(),
                if c.a.is_some() { 1 } else { 3 },
                w as i64,
            ),
            Partner::Body => (centre(None), 2, -1),
        };
        pts.extend_from_slice(&a);
        pts.extend_from_slice(&b);
        fn_.push(c.normal_force);
        ft.extend_from_slice(&c.tangential_force.to_array());
        ov.push(c.overlap);
        kind.push(k);
        ia.push(c.a.map_or(-1, |x| x as i64));
        ib.push(idb);
    }
    let cells = Cells {
        kind: "Lines",
        connectivity: (0..2 * n as i64).collect(),
        offsets: (1..=n as i64).map(|k| 2 * k).collect(),
    };
    polydata(
        pts,
        cells,
        vec![],
        vec![
            Array::f64("normal_force", 1, fn_),
            Array::f64("tangential_force", 3, ft),
            Array::f64("overlap", 1, ov),
            Array::i64("kind", kind),
            Array::i64("id_a", ia),
            Array::i64("id_b", ib),
        ],
    )
}

/// The cylinder wall (height `height`) and the plate as polygons, `segments` around.
pub fn container_vtp(radius: f64, height: f64, segments: usize) -> Vec<u8> {
    let m = segments.max(8);
    let mut pts = Vec::with_capacity(6 * m);
    for z in [0.0, height] {
        for k in 0..m {
            let a = 2.0 * PI * k as f64 / m as f64;
            pts.extend_from_slice(&[radius * a.cos(), radius * a.sin(), z]);
        }
    }
    let mut conn = Vec::new();
    let mut offs = Vec::new();
    let mut part = Vec::new();
    for k in 0..m as i64 {
        let k1 = (k + 1) % m as i64;
        conn.extend_from_slice(&[k, k1, k1 + m as i64, k + m as i64]);
        offs.push(conn.len() as i64);
        part.push(1);
    }
    // The plate: one polygon over the bottom ring.
    conn.extend(0..m as i64);
    offs.push(conn.len() as i64);
    part.push(0);
    polydata(
        pts,
        Cells {
            kind: "Polys",
            connectivity: conn,
            offsets: offs,
        },
        vec![],
        vec![Array::i64("wall", part)],
    )
}

/// Meshes as one PolyData of triangles, each cell with its mesh's `wall` number (the
/// container's plate 0, its wall 1, as `container_vtp` numbers them).
pub fn meshes_vtp(meshes: &[(&dem::TriMesh, i64)]) -> Vec<u8> {
    let parts: Vec<(Vec<[f64; 3]>, &[[u32; 3]], i64)> = (meshes.iter())
        .map(|(m, id)| {
            let v = m.vertices().iter().map(|v| v.to_array()).collect();
            (v, m.triangles(), *id)
        })
        .collect();
    triangles_vtp(parts.iter().map(|(v, t, id)| (&v[..], *t, *id)), vec![])
}

/// Triangles of several parts (vertices, corners' indices, the part's `wall` number) as one
/// PolyData, with `more` cell arrays (one value per triangle, in the parts' order).
fn triangles_vtp<'a>(
    parts: impl Iterator<Item = (&'a [[f64; 3]], &'a [[u32; 3]], i64)>,
    more: Vec<Array>,
) -> Vec<u8> {
    let mut pts = Vec::new();
    let (mut conn, mut offs, mut part) = (Vec::new(), Vec::new(), Vec::new());
    for (vertices, triangles, id) in parts {
        let base = (pts.len() / 3) as i64;
        pts.extend(vertices.iter().flatten());
        for t in triangles {
            conn.extend(t.iter().map(|&i| base + i as i64));
            offs.push(conn.len() as i64);
            part.push(id);
        }
    }
    polydata(
        pts,
        Cells {
            kind: "Polys",
            connectivity: conn,
            offsets: offs,
        },
        vec![],
        std::iter::once(Array::i64("wall", part))
            .chain(more)
            .collect(),
    )
}

/// A `.pvd` index: (time, part, file name relative to the index) per entry.
pub fn pvd(entries: &[(f64, usize, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, part, file) in entries {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{t:.9e}\" group=\"\" part=\"{part}\" file=\"{file}\"/>"
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

/// The world's meshes where they are (`Snapshot::meshes`) as triangles, with cell arrays
/// `wall` (the index among walls and meshes; -1: the projectile), `force` (N, what the triangle
/// receives) and `pressure` (Pa: its contacts' normal forces over its area): a pressure map on
/// any wall, for ParaView.
pub fn snapshot_meshes_vtp(s: &Snapshot) -> Option<Vec<u8>> {
    if s.meshes.is_empty() {
        return None;
    }
    let bytes = triangles_vtp(
        (s.meshes.iter()).map(|m| (&m.vertices[..], &m.triangles[..], m.wall)),
        vec![
            Array::f64(
                "force",
                3,
                s.meshes
                    .iter()
                    .flat_map(|m| m.force.iter().flatten().copied())
                    .collect(),
            ),
            Array::f64(
                "pressure",
                1,
                s.meshes.iter().flat_map(|m| m.pressure()).collect(),
            ),
        ],
    );
    Some(bytes)
}

/// The files one frame writes (relative to `dir`): grains, contacts and, where the world has
/// meshes, the meshes where they are with their triangles' forces.
pub fn frame_files(stem: &str, s: &Snapshot) -> Vec<String> {
    let mut out = vec![format!("{stem}.vtp"), format!("{stem}_contacts.vtp")];
    if !s.meshes.is_empty() {
        out.push(format!("{stem}_meshes.vtp"));
    }
    out
}

/// Write one frame into `dir` (`frame_files`): `<stem>.vtp`, `<stem>_contacts.vtp` and the
/// meshes' `<stem>_meshes.vtp`.
pub fn write_frame(dir: &Path, stem: &str, s: &Snapshot) -> std::io::Result<()> {
    crate::files::write_atomic(&dir.join(format!("{stem}.vtp")), &particles_vtp(s))?;
    crate::files::write_atomic(&dir.join(format!("{stem}_contacts.vtp")), &contacts_vtp(s))?;
    if let Some(bytes) = snapshot_meshes_vtp(s) {
        crate::files::write_atomic(&dir.join(format!("{stem}_meshes.vtp")), &bytes)?;
    }
    Ok(())
}

/// `run.pvd` over every frame file in `dir` (`<stem>.vtp` with a `<stem>.time` beside it is
/// not needed: the times are given), plus the container at each time.
pub fn write_index(dir: &Path, frames: &[(f64, String)]) -> std::io::Result<()> {
    let mut entries = Vec::new();
    let mut f: Vec<&(f64, String)> = frames.iter().collect();
    f.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (t, stem) in f {
        entries.push((*t, 0, format!("{stem}.vtp")));
        entries.push((*t, 1, format!("{stem}_contacts.vtp")));
        entries.push((*t, 2, "container.vtp".to_string()));
        let surface = format!("{stem}_meshes.vtp");
        if dir.join(&surface).is_file() {
            entries.push((*t, 3, surface));
        }
    }
    crate::files::write_atomic(&dir.join("run.pvd"), pvd(&entries).as_bytes())
}
