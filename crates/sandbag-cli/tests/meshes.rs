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
            "--snapshots",
            "0.01",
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
    // The bed at rest before the impact (the first sample): its weight on the box's bottom
    // triangles, each triangle's force in the snapshot, sums to the plate force measured.
    let snap = dir.join("snapshots");
    let text = std::fs::read_to_string(snap.join("t_10_0000ms_triangles.csv")).unwrap();
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(snap.join("t_10_0000ms.json")).unwrap())
            .unwrap();
    let plate = meta["bottom_force_N"].as_f64().unwrap();
    let mut on_bottom = 0.0;
    let mut triangles = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[1] == "plate" {
            on_bottom -= f[5].parse::<f64>().unwrap();
            triangles += 1;
            let pressure: f64 = f[7].parse().unwrap();
            assert!(pressure > 0.0, "{line}");
        }
    }
    assert!(triangles >= 1, "{text}");
    assert!(
        (on_bottom / plate - 1.0).abs() < 0.01,
        "the bottom's triangles bear {on_bottom} N, the plate force is {plate} N"
    );
}

/// An ASCII STL of the tetrahedron (0,0,0), (s,0,0), (0,s,0), (0,0,s), normals out (or in).
fn tetrahedron(s: f64, inward: bool) -> String {
    let v = [[0.0, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]];
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut out = String::from("solid t\n");
    for f in faces {
        let f = if inward { [f[0], f[2], f[1]] } else { f };
        out += "facet normal 0 0 0\nouter loop\n";
        for i in f {
            out += &format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]);
        }
        out += "endloop\nendfacet\n";
    }
    out + "endsolid t\n"
}

#[test]
fn a_mesh_projectile_lands_flat_on_the_bare_plate_without_turning_and_records_its_attitude() {
    let t = tempfile::tempdir().unwrap();
    let stl = t.path().join("cube.stl");
    // A cube of 4 cm side about its centre, in mm.
    std::fs::write(&stl, box_stl(20.0, -20.0, 40.0, 1.0)).unwrap();
    let dir = t.path().join("cube");
    let out = bare_plate(
        t.path(),
        &dir,
        &[
            &format!("projectile.mesh={}", stl.display()),
            "projectile.mesh_scale=1e-3",
            "output.vtk_interval=0.0005",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rows = sandbag::output::run_folder::read_timeseries(&text).unwrap();
    let hit = rows.iter().map(|r| r.bottom_force_n).fold(0.0, f64::max);
    // Its four corners bear the plate's whole force, straight up: it lands without turning.
    assert!(hit > 1000.0, "peak {hit} N");
    for r in &rows {
        assert_eq!(r.projectile_orientation, [1.0, 0.0, 0.0, 0.0]);
        assert!(r.projectile_omega_rad_s.iter().all(|w| w.abs() < 1e-9));
        assert!(r.projectile_bottom_m > -1e-3, "{}", r.projectile_bottom_m);
    }
    // Its bottom is the lowest vertex: 2 cm below its centre while it flies.
    let first = &rows[0];
    assert!((first.projectile_z_m - first.projectile_bottom_m - 0.02).abs() < 1e-9);
    // Its surface in every VTK frame (with the box's, if any), for ParaView, in the index.
    let frames: Vec<_> = std::fs::read_dir(dir.join("vtk"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with("_meshes.vtp"))
        .collect();
    assert!(!frames.is_empty());
    let pvd = std::fs::read_to_string(dir.join("vtk/run.pvd")).unwrap();
    assert!(pvd.contains(&frames[0]) && pvd.contains("part=\"3\""));
    // `show` says what body the mesh makes: a 4 cm cube of 0.3 kg, I = m a^2 / 6.
    let shown = sandbag(t.path())
        .args(["show", "--set"])
        .arg(format!("projectile.mesh={}", stl.display()))
        .args(["--set", "projectile.mesh_scale=1e-3"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&shown.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("# projectile mesh:"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        line.contains("12 triangles") && line.contains("volume 6.4000e-5 m^3"),
        "{line}"
    );
    assert!(
        line.contains("principal moments 8.0000e-5, 8.0000e-5, 8.0000e-5 kg m^2"),
        "{line}"
    );
    // The sphere's run has the same columns (its spin, here none).
    let sphere = t.path().join("sphere");
    assert!(bare_plate(t.path(), &sphere, &[]).status.success());
    let head = |d: &Path| {
        std::fs::read_to_string(d.join("timeseries.csv"))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(head(&dir), head(&sphere));
}

#[test]
fn a_missing_open_inside_out_or_misshaped_projectile_mesh_is_refused_by_name() {
    let t = tempfile::tempdir().unwrap();
    let p = |name: &str, text: &str| {
        let f = t.path().join(name);
        std::fs::write(&f, text).unwrap();
        format!("projectile.mesh={}", f.display())
    };
    refused(
        t.path(),
        &["projectile.mesh=nowhere.stl"],
        &["projectile.mesh", "nowhere.stl"],
    );
    let open = "solid f\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.01 0 0\nvertex 0 0.01 0\nendloop\nendfacet\nendsolid f\n";
    refused(
        t.path(),
        &[&p("open.stl", open)],
        &["open.stl", "bounds no volume"],
    );
    refused(
        t.path(),
        &[&p("inside-out.stl", &tetrahedron(0.03, true))],
        &["inside-out.stl", "inwards"],
    );
    refused(
        t.path(),
        &["projectile.vertex_radius=0.001"],
        &["projectile.vertex_radius", "projectile.mesh"],
    );
    let ok = p("tet.stl", &tetrahedron(0.03, false));
    refused(
        t.path(),
        &[&ok, "projectile.vertex_radius=-1"],
        &["projectile.vertex_radius", "-1"],
    );
    refused(
        t.path(),
        &[&ok, "projectile.mesh_scale=0"],
        &["projectile.mesh_scale"],
    );
    refused(
        t.path(),
        &[&ok, "projectile.mesh_smooth_angle=95"],
        &["projectile.mesh_smooth_angle", "95"],
    );
}

#[test]
fn a_cone_falls_into_a_bed_apex_first_and_keeps_its_bits_across_threads_kernels_and_a_resume() {
    let t = tempfile::tempdir().unwrap();
    let bed = lattice_bed_of(t.path(), 3);
    // The repository's cone (apex down, base radius = height = 1 m) at 3 cm.
    let cone = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/meshes/cone.stl");
    let run = |name: &str, threads: &str, kernel: &str| {
        let dir = t.path().join(name);
        let stop = if name == "cut" { "150" } else { "" };
        let out = sandbag(t.path())
            .env("DEM_KERNEL", kernel)
            .env("SANDBAG_STOP_AFTER_SAMPLES", stop)
            .args(["run", "--preset", "paper", "--quiet", "--threads", threads])
            .arg("--set")
            .arg(format!("bed.from={}", bed.display()))
            .arg("--set")
            .arg(format!("projectile.mesh={}", cone.display()))
            .args([
                "--set",
                "projectile.mesh_scale=0.03",
                "--set",
                "projectile.mesh_smooth_angle=6",
                "--set",
                "run.duration=0.004",
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        if stop.is_empty() {
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
        } else {
            // Stopped as by Ctrl-C, then resumed from its checkpoint.
            assert_eq!(
                out.status.code(),
                Some(130),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            sandbag(t.path())
                .arg("resume")
                .arg(&dir)
                .arg("--quiet")
                .assert()
                .success();
        }
        std::fs::read_to_string(dir.join("timeseries.csv")).unwrap()
    };
    // (`auto`: the AVX-512 pair kernel where the CPU has it.)
    let one = run("one", "1", "auto");
    assert_eq!(one, run("two", "2", "auto"));
    assert_eq!(one, run("portable", "2", "portable"));
    assert_eq!(one, run("cut", "2", "auto"));
    let rows = sandbag::output::run_folder::read_timeseries(&one).unwrap();
    let last = rows.last().unwrap();
    // Its apex went into the bed (the lattice's top at 11.25 mm + 2.25 mm) and was slowed.
    assert!(
        last.projectile_bottom_m < 0.0135 - 0.002,
        "{}",
        last.projectile_bottom_m
    );
    assert!(last.projectile_vz_m_s > rows[0].projectile_vz_m_s);
    assert!(rows.iter().any(|r| r.projectile_force_n > 0.0));
}

/// An ASCII STL of the square [-h, h]^2 at height z, normal up.
fn square_stl(h: f64, z: f64) -> String {
    let c = [[-h, -h], [h, -h], [h, h], [-h, h]];
    let mut out = String::from("solid s\n");
    for t in [[0, 1, 2], [0, 2, 3]] {
        out += "facet normal 0 0 1\nouter loop\n";
        for i in t {
            out += &format!("vertex {} {} {z}\n", c[i][0], c[i][1]);
        }
        out += "endloop\nendfacet\n";
    }
    out + "endsolid s\n"
}

#[test]
fn a_named_mesh_takes_the_projectiles_blow_and_its_columns_carry_the_impulse() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("anvil.stl"), square_stl(0.05, 0.0)).unwrap();
    // The anvil 1 cm above the plate, named in a scenario file (its path read against it).
    let scenario = t.path().join("anvil.toml");
    std::fs::write(
        &scenario,
        "[bed]\nthickness = 0.0\n\n[[meshes]]\nname = \"anvil\"\nfile = \"anvil.stl\"\noffset = [0.0, 0.0, 0.01]\nfriction = 0.3\n",
    )
    .unwrap();
    let dir = t.path().join("run");
    let out = sandbag(t.path())
        .args(["run", "--quiet", "--out"])
        .arg(&dir)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (fz, tx, t_s, vz) = (
        col("anvil_fz_N"),
        col("anvil_tx_N_m"),
        col("time_s"),
        col("projectile_vz_m_s"),
    );
    let rows: Vec<Vec<f64>> = (text.lines().skip(1))
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    // The plate below it felt nothing; the anvil took the blow.
    let plate = col("bottom_force_N");
    assert!(rows.iter().all(|r| r[plate] == 0.0));
    let peak = rows.iter().map(|r| -r[fz]).fold(0.0, f64::max);
    assert!(peak > 5000.0, "anvil's peak {peak} N");
    // Its force over the samples is the projectile's change of momentum less its weight's
    // (0.3 kg, g = 9.81): the columns are each sample's mean.
    let dt = rows[1][t_s] - rows[0][t_s];
    let impulse: f64 = rows[1..].iter().map(|r| -r[fz] * dt).sum();
    let (first, last) = (&rows[0], rows.last().unwrap());
    let change = 0.3 * (last[vz] - first[vz]) + 0.3 * 9.81 * (last[t_s] - first[t_s]);
    assert!(
        (impulse / change - 1.0).abs() < 1e-5,
        "impulse {impulse} N s, momentum {change} N s"
    );
    // Struck on the axis, 1 cm up: no torque about the origin worth the name.
    assert!(rows.iter().all(|r| r[tx].abs() < 1e-9 * peak));
    // An anvil of steel's stiffness (63 GPa against the grains' 5): Hertz's peak grows as
    // E*^(2/5), E* by 2 / (1 + 5/63): 1.28 x (its damping calibrated to the same restitution).
    std::fs::write(
        &scenario,
        "[bed]\nthickness = 0.0\n\n[[meshes]]\nname = \"anvil\"\nfile = \"anvil.stl\"\noffset = [0.0, 0.0, 0.01]\nfriction = 0.3\nyoung = 63e9\n",
    )
    .unwrap();
    let stiff = t.path().join("stiff");
    let out = sandbag(t.path())
        .args(["run", "--quiet", "--out"])
        .arg(&stiff)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(stiff.join("timeseries.csv")).unwrap();
    let hard = (text.lines().skip(1))
        .map(|l| -l.split(',').nth(fz).unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    let ratio = hard / peak;
    assert!(
        (1.2..1.36).contains(&ratio),
        "steel anvil's peak {hard} N, {ratio} x glass's"
    );
}

#[test]
fn a_named_mesh_with_a_bad_key_name_or_file_is_refused_by_name() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("a.stl"), square_stl(0.05, 0.01)).unwrap();
    let cases = [
        (
            "name = \"a\"\nfil = \"a.stl\"\n",
            vec!["meshes[0].fil", "not a key"],
        ),
        (
            "name = \"a b\"\nfile = \"a.stl\"\n",
            vec!["meshes[0].name", "a b"],
        ),
        (
            "name = \"a\"\nfile = \"nowhere.stl\"\n",
            vec!["\"a\"", "nowhere.stl"],
        ),
        (
            "name = \"a\"\nfile = \"a.stl\"\nscale = -2\n",
            vec!["meshes[0].scale", "-2"],
        ),
        (
            "name = \"a\"\nfile = \"a.stl\"\nvelocity = [0, 1]\n",
            vec!["meshes[0].velocity"],
        ),
        (
            "name = \"a\"\nfile = \"a.stl\"\npoisson = 0.7\n",
            vec!["meshes[0].poisson", "0.7"],
        ),
        (
            "name = \"a\"\nfile = \"a.stl\"\n\n[[meshes]]\nname = \"a\"\nfile = \"a.stl\"\n",
            vec!["meshes[1].name", "earlier mesh"],
        ),
    ];
    for (i, (table, what)) in cases.iter().enumerate() {
        let f = t.path().join(format!("s{i}.toml"));
        std::fs::write(&f, format!("[bed]\nthickness = 0.0\n\n[[meshes]]\n{table}")).unwrap();
        let dir = t.path().join(format!("out{i}"));
        let out = sandbag(t.path())
            .args(["run", "--quiet", "--out"])
            .arg(&dir)
            .arg(&f)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{table}: {err}");
        for w in what {
            assert!(err.contains(w), "{table}: {err} lacks {w:?}");
        }
        assert!(!dir.join("summary.json").exists(), "{table} wrote a run");
    }
}
