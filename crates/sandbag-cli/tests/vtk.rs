//! Contact snapshots and VTK output through the command line, the files read back with a real
//! VTK reader (the `vtk` package from PyPI; `.ci/run` installs it, SANDBAG_SKIP_VTK=1 skips).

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

#[test]
fn snapshots_and_vtk_frames_are_written_and_read_back_by_vtk() {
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
    if std::env::var_os("SANDBAG_SKIP_VTK").is_some() {
        eprintln!("skipped the VTK reader: SANDBAG_SKIP_VTK is set");
        return;
    }
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(READ)
        .arg(&dir)
        .output()
        .expect("python3");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the VTK reader failed (pip install vtk, or set SANDBAG_SKIP_VTK=1): {err}"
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
