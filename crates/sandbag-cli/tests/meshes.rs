//! Containers made of meshes as a user runs them: the paper's bare plate on a 12-triangle
//! box's bottom, the same box in millimetres placed by scale, rotation and offset, and the
//! inputs a careless user gives (no file, a broken or lying STL, placement keys without a
//! mesh, a bottom off z = 0, a mesh that cuts through the bed), each refused by name with
//! nothing written.

use assert_cmd::Command;
use std::path::Path;

mod common;
use common::lattice_bed_of;

fn sandbag(cache: &Path) -> Command {
    let mut c = Command::cargo_bin("sandbag").unwrap();
    c.env("SANDBAG_CACHE", cache);
    c
}

use sandbag::setup::meshes::ascii_box as box_stl;

fn bare_plate(cache: &Path, out: &Path, sets: &[&str]) -> std::process::Output {
    let mut c = sandbag(cache);
    c.args([
        "run",
        "--preset",
        "paper",
        "--set",
        "bed.thickness=0",
        "--quiet",
    ]);
    for s in sets {
        c.args(["--set", s]);
    }
    c.arg("--out").arg(out).output().unwrap()
}

fn peak(dir: &Path) -> f64 {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    s["peak_bottom_force_N"].as_f64().unwrap()
}

#[test]
fn the_bare_plate_on_a_twelve_triangle_box_is_the_analytic_plate_to_the_bit() {
    let t = tempfile::tempdir().unwrap();
    let stl = t.path().join("box.stl");
    std::fs::write(&stl, box_stl(0.095, 0.0, 0.30, 1.0)).unwrap();
    let (a, b) = (t.path().join("analytic"), t.path().join("box"));
    assert!(bare_plate(t.path(), &a, &[]).status.success());
    let mesh = format!("container.mesh={}", stl.display());
    let out = bare_plate(t.path(), &b, &[&mesh]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The paper's set-up gives 13,482 N on the analytic plate (Fig. 4: 13.46 kN).
    let p = peak(&b);
    assert!((p - 13482.0).abs() < 0.001 * 13482.0, "peak {p} N");
    assert_eq!(
        std::fs::read(a.join("timeseries.csv")).unwrap(),
        std::fs::read(b.join("timeseries.csv")).unwrap(),
        "the box's bottom is the plate, bit for bit"
    );
    // The same box written in mm, lying on its side 1 m off, put back by the placement keys.
    let mm = t.path().join("box-mm.stl");
    std::fs::write(&mm, box_stl(95.0, -150.0, 300.0, 1.0)).unwrap();
    let c = t.path().join("placed");
    let out = bare_plate(
        t.path(),
        &c,
        &[
            &format!("container.mesh={}", mm.display()),
            "container.mesh_scale=1e-3",
            "container.mesh_rotation=[0.0, 0.0, 90.0]",
            "container.mesh_offset=[0.0, 0.0, 0.15]",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!((peak(&c) - p).abs() < 1e-9 * p, "{} against {p}", peak(&c));
    // The scenario it wrote names the mesh by an absolute path, and reruns as is.
    let toml = std::fs::read_to_string(c.join("scenario.toml")).unwrap();
    assert!(
        toml.contains(&format!("mesh = {:?}", mm.display().to_string())),
        "{toml}"
    );
}

/// A run that must fail: exit code 2, the message naming `what`, no run folder.
fn refused(t: &Path, sets: &[&str], what: &[&str]) {
    let out_dir = t.join("refused");
    let out = bare_plate(t, &out_dir, sets);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{sets:?}: {err}");
    for w in what {
        assert!(err.contains(w), "{sets:?}: {err} lacks {w:?}");
    }
    assert!(
        !out_dir.join("summary.json").exists(),
        "{sets:?} wrote a run"
    );
}

#[test]
fn a_missing_broken_lying_or_misplaced_mesh_is_refused_by_name() {
    let t = tempfile::tempdir().unwrap();
    let p = |name: &str, bytes: &[u8]| {
        let f = t.path().join(name);
        std::fs::write(&f, bytes).unwrap();
        format!("container.mesh={}", f.display())
    };
    refused(
        t.path(),
        &["container.mesh=nowhere.stl"],
        &["container.mesh", "nowhere.stl"],
    );
    let mut lying = vec![0u8; 80];
    lying.extend_from_slice(&5000u32.to_le_bytes());
    lying.extend_from_slice(&[0u8; 100]);
    refused(
        t.path(),
        &[&p("lying.stl", &lying)],
        &["lying.stl", "claims 5000 triangles"],
    );
    refused(
        t.path(),
        &[&p("text.stl", b"not a mesh at all")],
        &["text.stl", "not an STL"],
    );
    let flat = "solid f\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 2 2 0\nendloop\nendfacet\nendsolid f\n";
    refused(
        t.path(),
        &[&p("flat.stl", flat.as_bytes())],
        &["flat.stl", "zero area"],
    );
    let high = p("high.stl", box_stl(0.095, 0.05, 0.3, 1.0).as_bytes());
    refused(t.path(), &[&high], &["high.stl", "z = 0"]);
    refused(
        t.path(),
        &["container.mesh_scale=0.001"],
        &["container.mesh_scale", "container.mesh"],
    );
    let ok = p("box.stl", box_stl(0.095, 0.0, 0.3, 1.0).as_bytes());
    refused(
        t.path(),
        &[&ok, "container.mesh_scale=-1"],
        &["container.mesh_scale", "-1"],
    );
    refused(
        t.path(),
        &[&ok, "container.mesh_rotation=[1.0, 2.0]"],
        &["container.mesh_rotation"],
    );
    refused(
        t.path(),
        &[&ok, "container.mesh_smooth_angle=90"],
        &["container.mesh_smooth_angle", "90"],
    );
}

#[test]
fn a_mesh_that_cuts_through_the_bed_or_leaves_grains_outside_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let bed = lattice_bed_of(t.path(), 2);
    // The lattice's grains reach 8 x 4.6 mm + 2.25 mm = 39.05 mm from the axis.
    for (h, what) in [(0.0372, "cuts through the bed"), (0.02, "outside the mesh")] {
        let stl = t.path().join(format!("box-{h}.stl"));
        std::fs::write(&stl, box_stl(h, 0.0, 0.3, 1.0)).unwrap();
        let out_dir = t.path().join(format!("run-{h}"));
        let out = sandbag(t.path())
            .args(["run", "--preset", "paper", "--quiet", "--set"])
            .arg(format!("bed.from={}", bed.display()))
            .arg("--set")
            .arg(format!("container.mesh={}", stl.display()))
            .args([
                "--set",
                "particles.diameter_min=4.5e-3",
                "--set",
                "particles.diameter_max=4.5e-3",
            ])
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(what) && err.contains("container.mesh"),
            "{err}"
        );
        assert!(!out_dir.join("summary.json").exists());
    }
}

#[test]
fn a_bed_is_prepared_inside_a_mesh_box_and_measured_over_its_section() {
    let t = tempfile::tempdir().unwrap();
    // A box 6 cm square, a tenth of the paper's cylinder's section: if the bed were made or
    // measured in the cylinder, its global packing would come out near 0.07, not 0.5-0.65.
    let stl = t.path().join("small-box.stl");
    std::fs::write(&stl, box_stl(0.03, 0.0, 0.1, 1.0)).unwrap();
    let dir = t.path().join("run");
    let out = sandbag(t.path())
        .args([
            "run",
            "--preset",
            "paper",
            "--quiet",
            "--set",
            "bed.thickness=0.01",
            "--set",
        ])
        .arg(format!("container.mesh={}", stl.display()))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let c0 = s["packing_fraction_global"].as_f64().unwrap();
    assert!((0.4..0.65).contains(&c0), "C0 global {c0}");
    let n = s["particles"].as_u64().unwrap();
    // 0.06^2 m^2 x 1 cm at C0 over a grain of 4.5 mm mean diameter: about 350.
    assert!((250..450).contains(&n), "{n} grains");
    assert_eq!(s["bed_at_rest"], true);
}
