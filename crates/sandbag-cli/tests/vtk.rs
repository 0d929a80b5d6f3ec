//! Contact snapshots and VTK output through the command line, the files read back: by a
//! reader of the format written here from its specification (VTK's "XML File Formats": the XML
//! header, then the appended raw block of UInt64-prefixed arrays), and, opt-in, by VTK's own
//! reader (the `vtk` package from PyPI, which `.ci/run` installs: `cargo test -- --ignored`).

use assert_cmd::Command;

const READ: &str = r#"
import sys, json, csv, xml.etree.ElementTree as ET
import vtk
d = sys.argv[1]
summary = json.load(open(d + '/summary.json'))
def read(name):
    r = vtk.vtkXMLPolyDataReader(); r.SetFileName(d + '/vtk/' + name); r.Update()
    return r.GetOutput()
p = read('snapshot_peak.vtp')
pd = p.GetPointData()
names = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
kind = pd.GetArray('kind')
body = [i for i in range(p.GetNumberOfPoints()) if kind.GetValue(i) == 1]
rows = list(csv.DictReader(open(d + '/snapshots/peak_contacts.csv')))
c = read('snapshot_peak_contacts.vtp')
fn = c.GetCellData().GetArray('normal_force')
frames = [e.get('file') for e in ET.parse(d + '/vtk/run.pvd').getroot().iter('DataSet')]
times = [float(e.get('timestep')) for e in ET.parse(d + '/vtk/run.pvd').getroot().iter('DataSet')]
box = read('container.vtp')
print(json.dumps({
  'points': p.GetNumberOfPoints(), 'particles': summary['particles'], 'names': names,
  'body_radius': pd.GetArray('radius').GetValue(body[0]) if body else None,
  'radius_range': pd.GetArray('radius').GetRange(),
  'lines': c.GetNumberOfLines(), 'csv_rows': len(rows),
  'fn_max_vtk': fn.GetRange()[1], 'fn_max_csv': max(float(r['normal_force_N']) for r in rows),
  'cell_names': sorted(c.GetCellData().GetArrayName(i) for i in range(c.GetCellData().GetNumberOfArrays())),
  'frames': frames, 'times': times, 'container_polys': box.GetNumberOfPolys(),
  'frame_points': read(frames[0]).GetNumberOfPoints(),
}))
"#;

/// The run every test here reads: snapshots at the peak, at P_b and at two times, VTK frames
/// every 2 ms. Made once per test binary.
fn snapshot_run() -> &'static std::path::Path {
    static RUN: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        let dir = t.path().join("run");
        Command::cargo_bin("sandbag")
            .unwrap()
            .env("SANDBAG_CACHE", t.path().join("cache"))
            .args([
                "run",
                "--set",
                "container.radius=0.03",
                "--set",
                "projectile.diameter=0.02",
                "--set",
                "projectile.mass=0.02",
                "--set",
                "run.duration=0.01",
                "--set",
                "bed.thickness=0.015",
                "--snapshots",
                "peak,P_b,0.0571,0.0575",
                "--vtk",
                "0.002",
                "--quiet",
                "--out",
            ])
            .arg(&dir)
            .assert()
            .success();
        t
    })
    .path()
    .join("run")
    .leak()
}

/// One array of a `.vtp` file: its name, components and values.
struct Array {
    name: String,
    components: usize,
    values: Vec<f64>,
}

/// A `.vtp` file read from its bytes: the piece's counts and every array (point data, cell
/// data, points, cells), decoded from the appended block.
struct Vtp {
    points: usize,
    lines: usize,
    polys: usize,
    arrays: Vec<(String, Array)>,
}

impl Vtp {
    fn read(path: &std::path::Path) -> Vtp {
        let bytes = std::fs::read(path).unwrap();
        let marker = b"<AppendedData encoding=\"raw\">";
        let at = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .expect("an appended block");
        let header = std::str::from_utf8(&bytes[..at]).unwrap();
        // The block starts after the marker, a newline and '_'.
        let mut start = at + marker.len();
        while bytes[start] != b'_' {
            start += 1;
        }
        let blob = &bytes[start + 1..];
        let mut reader = quick_xml::Reader::from_str(header);
        let (mut points, mut lines, mut polys) = (0, 0, 0);
        let mut section = String::new();
        let mut arrays = Vec::new();
        loop {
            match reader.read_event().unwrap() {
                quick_xml::events::Event::Eof => break,
                quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                    let name = e.name().as_ref().to_string();
                    let attr = |k: &str| {
                        e.attributes()
                            .flatten()
                            .find(|a| a.key.as_ref() == k)
                            .map(|a| a.value.to_string())
                    };
                    match name.as_str() {
                        "Piece" => {
                            let n = |k: &str| attr(k).unwrap().parse::<usize>().unwrap();
                            (points, lines, polys) =
                                (n("NumberOfPoints"), n("NumberOfLines"), n("NumberOfPolys"));
                        }
                        "DataArray" => {
                            assert_eq!(attr("format").as_deref(), Some("appended"));
                            let off: usize = attr("offset").unwrap().parse().unwrap();
                            let len = u64::from_le_bytes(blob[off..off + 8].try_into().unwrap());
                            let data = &blob[off + 8..off + 8 + len as usize];
                            let values: Vec<f64> = match attr("type").unwrap().as_str() {
                                "Float64" => data
                                    .chunks(8)
                                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                                    .collect(),
                                "Int64" => data
                                    .chunks(8)
                                    .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                                    .collect(),
                                t => panic!("unexpected type {t}"),
                            };
                            arrays.push((
                                section.clone(),
                                Array {
                                    name: attr("Name").unwrap(),
                                    components: attr("NumberOfComponents")
                                        .map_or(1, |c| c.parse().unwrap()),
                                    values,
                                },
                            ));
                        }
                        s => section = s.to_string(),
                    }
                }
                _ => {}
            }
        }
        Vtp {
            points,
            lines,
            polys,
            arrays,
        }
    }

    fn array(&self, section: &str, name: &str) -> &Array {
        &self
            .arrays
            .iter()
            .find(|(s, a)| s == section && a.name == name)
            .unwrap_or_else(|| panic!("no {section} array {name}"))
            .1
    }

    fn names(&self, section: &str) -> Vec<&str> {
        let mut v: Vec<&str> = self
            .arrays
            .iter()
            .filter(|(s, _)| s == section)
            .map(|(_, a)| a.name.as_str())
            .collect();
        v.sort();
        v
    }
}

#[test]
fn the_vtk_files_decode_to_the_snapshot_they_were_written_from() {
    let dir = snapshot_run();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let n = summary["particles"].as_u64().unwrap() as usize;
    let p = Vtp::read(&dir.join("vtk/snapshot_peak.vtp"));
    assert_eq!(p.points, n + 1, "grains and the projectile");
    assert_eq!(
        p.names("PointData"),
        ["force", "id", "kind", "radius", "velocity"]
    );
    let pts = p.array("Points", "Points");
    assert_eq!((pts.components, pts.values.len()), (3, 3 * (n + 1)));
    let (radius, kind) = (p.array("PointData", "radius"), p.array("PointData", "kind"));
    let body: Vec<usize> = (0..p.points).filter(|&k| kind.values[k] == 1.0).collect();
    assert_eq!(body.len(), 1);
    assert_eq!(radius.values[body[0]], 0.01);
    for k in (0..p.points).filter(|&k| kind.values[k] == 0.0) {
        let r = radius.values[k];
        assert!((2.0e-3..=2.5e-3).contains(&r), "grain radius {r}");
        // Every grain inside the cylinder (r = 3 cm) and above the plate.
        let (x, y, z) = (
            pts.values[3 * k],
            pts.values[3 * k + 1],
            pts.values[3 * k + 2],
        );
        assert!(x.hypot(y) < 0.03 && z > 0.0, "grain at ({x}, {y}, {z})");
    }
    // The contacts: one line per row of the contacts CSV, the same largest normal force.
    let c = Vtp::read(&dir.join("vtk/snapshot_peak_contacts.vtp"));
    let csv = std::fs::read_to_string(dir.join("snapshots/peak_contacts.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(c.lines, rows.len());
    assert_eq!(
        c.names("CellData"),
        [
            "id_a",
            "id_b",
            "kind",
            "normal_force",
            "overlap",
            "tangential_force"
        ]
    );
    let fn_vtk = c
        .array("CellData", "normal_force")
        .values
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let fn_csv = rows
        .iter()
        .map(|r| r[9].parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(
        (fn_vtk - fn_csv).abs() <= 1e-8 * fn_csv,
        "{fn_vtk} vs {fn_csv}"
    );
    assert_eq!(c.array("Lines", "offsets").values.len(), c.lines);
    assert!(Vtp::read(&dir.join("vtk/container.vtp")).polys > 8);
    // The index: frames every 2 ms and the snapshots, each file there, in time order.
    let pvd = std::fs::read_to_string(dir.join("vtk/run.pvd")).unwrap();
    let mut reader = quick_xml::Reader::from_str(&pvd);
    let mut entries = Vec::new();
    loop {
        match reader.read_event().unwrap() {
            quick_xml::events::Event::Eof => break,
            quick_xml::events::Event::Empty(e) if e.name().as_ref() == "DataSet" => {
                let attr = |k: &str| {
                    e.attributes()
                        .flatten()
                        .find(|a| a.key.as_ref() == k)
                        .map(|a| a.value.to_string())
                        .unwrap()
                };
                entries.push((attr("timestep").parse::<f64>().unwrap(), attr("file")));
            }
            _ => {}
        }
    }
    assert!(entries.len() >= 3 * (3 + 5), "{entries:?}");
    assert!(entries.windows(2).all(|w| w[0].0 <= w[1].0));
    for (_, f) in &entries {
        assert!(dir.join("vtk").join(f).exists(), "{f}");
    }
    let frame = entries.iter().find(|e| e.1.starts_with("frame_")).unwrap();
    assert_eq!(Vtp::read(&dir.join("vtk").join(&frame.1)).points, n + 1);
}

/// The same files through VTK's own reader (opt-in: needs Python's `vtk`, which `.ci/run`
/// installs).
#[test]
#[ignore = "needs Python's vtk package (pip install vtk); .ci/run installs it"]
fn snapshots_and_vtk_frames_are_read_back_by_vtks_own_reader() {
    let dir = snapshot_run();
    for f in [
        "snapshots/peak_contacts.csv",
        "snapshots/peak_chains.png",
        "snapshots/peak_chains.svg",
        "snapshots/peak_plate.png",
        "snapshots/peak_force_pdf.svg",
        "snapshots/P_b.json",
        "snapshots/t_57_1000ms_chains.png",
        "snapshots/series_chains.png",
        "snapshots/series_chains.svg",
        "vtk/run.pvd",
        "vtk/container.vtp",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("snapshots/t_57_1000ms.json")).unwrap(),
    )
    .unwrap();
    let ts = meta["time_s"].as_f64().unwrap();
    assert!((0.0571..0.0571 + 1.1e-5).contains(&ts), "{ts}");
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(READ)
        .arg(dir)
        .output()
        .expect("python3");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the VTK reader failed (pip install vtk): {err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = v["particles"].as_u64().unwrap();
    assert_eq!(
        v["points"].as_u64().unwrap(),
        n + 1,
        "grains and the projectile"
    );
    assert_eq!(v["frame_points"].as_u64().unwrap(), n + 1);
    assert_eq!(
        v["names"],
        serde_json::json!(["force", "id", "kind", "radius", "velocity"])
    );
    assert_eq!(v["body_radius"].as_f64().unwrap(), 0.01);
    let rr = &v["radius_range"];
    assert!(rr[0].as_f64().unwrap() >= 2.0e-3 && rr[1].as_f64().unwrap() == 0.01);
    assert_eq!(v["lines"], v["csv_rows"]);
    let (a, b) = (
        v["fn_max_vtk"].as_f64().unwrap(),
        v["fn_max_csv"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 1e-8 * b, "{a} vs {b}");
    assert_eq!(
        v["cell_names"],
        serde_json::json!([
            "id_a",
            "id_b",
            "kind",
            "normal_force",
            "overlap",
            "tangential_force"
        ])
    );
    assert!(v["container_polys"].as_u64().unwrap() > 8);
    // The index: frames every 2 ms and the three snapshots, each with its contacts and the
    // container, in time order.
    let files: Vec<&str> = v["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    let times: Vec<f64> = v["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(files.len() >= 3 * (3 + 5), "{files:?}");
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
    for f in &files {
        assert!(dir.join("vtk").join(f).exists(), "{f}");
    }
    assert!(files.contains(&"snapshot_peak.vtp") && files.contains(&"container.vtp"));
}

/// A container of meshes drawn as its triangles, read by VTK's own reader (opt-in, as above).
#[test]
#[ignore = "needs Python's vtk package (pip install vtk); .ci/run installs it"]
fn a_mesh_containers_triangles_are_read_back_by_vtks_own_reader() {
    let t = tempfile::tempdir().unwrap();
    let stl = t.path().join("box.stl");
    std::fs::write(
        &stl,
        sandbag::setup::meshes::ascii_box(0.095, 0.0, 0.3, 1.0),
    )
    .unwrap();
    let dir = t.path().join("run");
    Command::cargo_bin("sandbag")
        .unwrap()
        .env("SANDBAG_CACHE", t.path().join("cache"))
        .args([
            "run",
            "--preset",
            "paper",
            "--set",
            "bed.thickness=0",
            "--set",
        ])
        .arg(format!("container.mesh={}", stl.display()))
        .args(["--vtk", "0.001", "--quiet", "--out"])
        .arg(&dir)
        .assert()
        .success();
    // The frames' meshes too, with each triangle's force and pressure: the frame at the
    // largest total pressure (the projectile on the bottom).
    let read = r#"
import sys, json, vtk, glob
r = vtk.vtkXMLPolyDataReader(); r.SetFileName(sys.argv[1] + '/vtk/container.vtp'); r.Update()
o = r.GetOutput()
best = None
for f in sorted(glob.glob(sys.argv[1] + '/vtk/frame_*_meshes.vtp')):
    m = vtk.vtkXMLPolyDataReader(); m.SetFileName(f); m.Update()
    d = m.GetOutput().GetCellData()
    fz = [d.GetArray('force').GetTuple3(i)[2] for i in range(m.GetOutput().GetNumberOfPolys())]
    p = [d.GetArray('pressure').GetValue(i) for i in range(m.GetOutput().GetNumberOfPolys())]
    if best is None or sum(p) > best['pressure']:
        best = {'polys': m.GetOutput().GetNumberOfPolys(), 'fz': sum(fz), 'pressure': sum(p)}
print(json.dumps({'polys': o.GetNumberOfPolys(), 'wall': list(o.GetCellData().GetArray('wall').GetRange()),
  'zmax': o.GetBounds()[5], 'frame': best}))
"#;
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(read)
        .arg(&dir)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The box's 12 triangles: the bottom's 2 (wall 0, the plate) and the rest (wall 1).
    assert_eq!(v["polys"], 12);
    assert_eq!(v["wall"], serde_json::json!([0.0, 1.0]));
    assert!((v["zmax"].as_f64().unwrap() - 0.3).abs() < 1e-6);
    // A frame with the projectile on the bottom: the box's 12 triangles, pushed down.
    let f = &v["frame"];
    assert_eq!(f["polys"], 12, "{v}");
    assert!(f["fz"].as_f64().unwrap() < -100.0, "{v}");
    assert!(f["pressure"].as_f64().unwrap() > 0.0, "{v}");
}
