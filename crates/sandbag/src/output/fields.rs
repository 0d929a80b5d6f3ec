//! Coarse-grained fields of a snapshot (Goldhirsch, Granular Matter 12, 239, 2010; Weinhart
//! et al., Granular Matter 14, 289, 2012): density, velocity and stress, its contact and
//! kinetic parts, on a grid of the cylinder's (r, z) plane, averaged about the axis, with a
//! Gaussian kernel of standard deviation `width` cut at four widths.
//!
//! Written by hand: MercuryCG is C++ inside MercuryDPM, and no Rust crate coarse-grains
//! particles. The axial average of the 3D Gaussian is exact (the modified Bessel function I0
//! of the azimuthal integral); each contact's stress is spread along its branch vector (grain
//! centre to grain centre, or to the contact point on a wall or the projectile), so
//! that the stress is the momentum flux: across a horizontal plane the area integral of
//! sigma_zz is the vertical force the contacts carry through it (the plate force at the
//! plate). Tensor components are taken in each source's own (r, theta, z) frame: exact where
//! r is well above the width, an approximation within a width or two of the axis.

use crate::run::snapshot::Snapshot;
use dem::{DVec3, Partner};

/// The grid and kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSpec {
    /// The Gaussian's standard deviation (m).
    pub width: f64,
    /// Square cells of this side (m); cell (i, j) is centred at r = (i + 1/2) cell,
    /// z = (j + 1/2) cell.
    pub cell: f64,
    pub r_max: f64,
    pub z_max: f64,
}

/// The fields on the grid, row-major in z (`index(i, j) = j * nr + i`).
#[derive(Debug, Clone, PartialEq)]
pub struct Fields {
    pub spec: FieldSpec,
    pub nr: usize,
    pub nz: usize,
    /// Mass density (kg/m^3).
    pub density: Vec<f64>,
    /// Velocity (v_r, v_z) (m/s): momentum density over mass density, 0 where no mass.
    pub velocity: Vec<[f64; 2]>,
    /// Stress, compressive positive (Pa): (rr, zz, rz, theta-theta), from the contacts and
    /// from the grains' velocity fluctuations about the local mean.
    pub contact_stress: Vec<[f64; 4]>,
    pub kinetic_stress: Vec<[f64; 4]>,
}

/// e^-x I0(x), x >= 0 (Abramowitz & Stegun 9.8.1 and 9.8.2, relative error below 2e-7).
fn i0e(x: f64) -> f64 {
    if x < 3.75 {
        let t = (x / 3.75).powi(2);
        let i0 = 1.0
            + t * (3.5156229
                + t * (3.0899424
                    + t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813)))));
        i0 * (-x).exp()
    } else {
        let t = 3.75 / x;
        (0.39894228
            + t * (0.01328592
                + t * (0.00225319
                    + t * (-0.00157565
                        + t * (0.00916281
                            + t * (-0.02057706
                                + t * (0.02635537 + t * (-0.01647633 + t * 0.00392377))))))))
            / x.sqrt()
    }
}

impl Fields {
    fn new(spec: FieldSpec) -> Self {
        let nr = (spec.r_max / spec.cell).ceil().max(1.0) as usize;
        let nz = (spec.z_max / spec.cell).ceil().max(1.0) as usize;
        Self {
            spec,
            nr,
            nz,
            density: vec![0.0; nr * nz],
            velocity: vec![[0.0; 2]; nr * nz],
            contact_stress: vec![[0.0; 4]; nr * nz],
            kinetic_stress: vec![[0.0; 4]; nr * nz],
        }
    }

    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nr + i
    }

    /// The centre (r, z) of cell (i, j).
    pub fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        let c = self.spec.cell;
        ((i as f64 + 0.5) * c, (j as f64 + 0.5) * c)
    }

    fn grid(&self) -> Grid {
        Grid {
            spec: self.spec,
            nr: self.nr,
            nz: self.nz,
        }
    }
}

/// The grid alone, to spread sources over while the fields are written.
#[derive(Clone, Copy)]
struct Grid {
    spec: FieldSpec,
    nr: usize,
    nz: usize,
}

impl Grid {
    fn index(&self, i: usize, j: usize) -> usize {
        j * self.nr + i
    }

    fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        let c = self.spec.cell;
        ((i as f64 + 0.5) * c, (j as f64 + 0.5) * c)
    }

    /// The cell holding (r, z), if on the grid.
    fn cell_of(&self, r: f64, z: f64) -> Option<usize> {
        let c = self.spec.cell;
        let (i, j) = ((r / c).floor(), (z / c).floor());
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.nr && (j as usize) < self.nz)
            .then(|| self.index(i as usize, j as usize))
    }

    /// Add the axially averaged kernel of a source at `x` to every cell within `CUT` widths,
    /// through `add(cell, kernel value)`.
    fn spread(&self, x: DVec3, mut add: impl FnMut(usize, f64)) {
        let w = self.spec.width;
        let rho = x.x.hypot(x.y);
        let norm = (2.0 * std::f64::consts::PI * w * w).powf(-1.5) / KEPT;
        let c = self.spec.cell;
        let reach = CUT * w;
        let i0 = (((rho - reach) / c).floor().max(0.0)) as usize;
        let i1 = (((rho + reach) / c).ceil() as usize).min(self.nr);
        let j0 = (((x.z - reach) / c).floor().max(0.0)) as usize;
        let j1 = ((((x.z + reach) / c).ceil()).max(0.0) as usize).min(self.nz);
        for j in j0..j1 {
            for i in i0..i1 {
                let (r, z) = self.centre(i, j);
                let d2 = (r - rho).powi(2) + (z - x.z).powi(2);
                if d2 > reach * reach {
                    continue;
                }
                let k = norm * (-d2 / (2.0 * w * w)).exp() * i0e(r * rho / (w * w));
                add(self.index(i, j), k);
            }
        }
    }
}

/// The kernel is cut at `CUT` widths from its source in the (r, z) plane, and scaled by the
/// share of its mass kept there, 1 - exp(-CUT^2 / 2), so that a source's mass is kept to
/// about 1e-5 away from the axis (at 3 widths, unscaled, 1.1 % was lost).
const CUT: f64 = 4.0;
const KEPT: f64 = 1.0 - 3.354_626_279_025_119e-4;

/// The source's radial and tangential unit vectors (the x axis on the axis itself).
fn frame(x: DVec3) -> (DVec3, DVec3) {
    let rho = x.x.hypot(x.y);
    if rho > 0.0 {
        let er = DVec3::new(x.x / rho, x.y / rho, 0.0);
        (er, DVec3::new(-er.y, er.x, 0.0))
    } else {
        (DVec3::X, DVec3::Y)
    }
}

/// (rr, zz, rz, theta-theta) of a (f l) dyad in the frame at `x`, rz symmetrised.
fn components(f: DVec3, l: DVec3, x: DVec3) -> [f64; 4] {
    let (er, et) = frame(x);
    let (fr, lr) = (f.dot(er), l.dot(er));
    [
        fr * lr,
        f.z * l.z,
        0.5 * (fr * l.z + f.z * lr),
        f.dot(et) * l.dot(et),
    ]
}

/// Four-point Gauss-Legendre on [0, 1]: the branch's line integral.
const GAUSS: [(f64, f64); 4] = [
    (0.069_431_844_202_973_7, 0.173_927_422_568_726_9),
    (0.330_009_478_207_571_9, 0.326_072_577_431_273_1),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_1),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_9),
];

/// The fields of `snap`, its grains of density `grain_density` (kg/m^3).
pub fn coarse_grain(snap: &Snapshot, grain_density: f64, spec: FieldSpec) -> Fields {
    let mut f = Fields::new(spec);
    let grid = f.grid();
    let g = &snap.grains;
    let mass = |k: usize| grain_density * 4.0 / 3.0 * std::f64::consts::PI * g.radius[k].powi(3);
    let n = f.nr * f.nz;
    let mut momentum = vec![[0.0; 2]; n];
    for k in 0..g.id.len() {
        let x = DVec3::from_array(g.pos[k]);
        let v = DVec3::from_array(g.vel[k]);
        let (er, _) = frame(x);
        let m = mass(k);
        let (density, mom) = (&mut f.density, &mut momentum);
        grid.spread(x, |c, w| {
            density[c] += m * w;
            mom[c][0] += m * v.dot(er) * w;
            mom[c][1] += m * v.z * w;
        });
    }
    for c in 0..n {
        if f.density[c] > 0.0 {
            f.velocity[c] = [momentum[c][0] / f.density[c], momentum[c][1] / f.density[c]];
        }
    }
    // The fluctuations about the mean velocity of the grain's own cell.
    for k in 0..g.id.len() {
        let x = DVec3::from_array(g.pos[k]);
        let v = DVec3::from_array(g.vel[k]);
        let (er, et) = frame(x);
        let mean = grid
            .cell_of(x.x.hypot(x.y), x.z)
            .map_or([0.0; 2], |c| f.velocity[c]);
        let vp = DVec3::new(v.dot(er) - mean[0], v.dot(et), v.z - mean[1]);
        let m = mass(k);
        let dyad = [vp.x * vp.x, vp.z * vp.z, vp.x * vp.z, vp.y * vp.y];
        let ks = &mut f.kinetic_stress;
        grid.spread(x, |c, w| {
            for (s, d) in ks[c].iter_mut().zip(dyad) {
                *s += m * d * w;
            }
        });
    }
    let centre = snap.centres();
    for ct in &snap.contacts {
        let Some(a) = ct.a else {
            // The projectile on a wall: not the bed's stress.
            continue;
        };
        let xa = DVec3::from_array(centre(Some(a)));
        let xb = match ct.b {
            Partner::Grain(b) => DVec3::from_array(centre(Some(b))),
            // The walls and the projectile are the bed's boundaries: a branch ends where it
            // touches them, so that the projectile's inside carries no stress of the bed's.
            Partner::Wall(_) | Partner::Body => ct.point,
        };
        if !(xa.is_finite() && xb.is_finite()) {
            continue;
        }
        let force = -ct.normal_force * ct.normal + ct.tangential_force;
        let l = xa - xb;
        let cs = &mut f.contact_stress;
        for (s, wq) in GAUSS {
            let x = xb + s * l;
            let d = components(force, l, x);
            grid.spread(x, |c, w| {
                for (acc, v) in cs[c].iter_mut().zip(d) {
                    *acc += wq * v * w;
                }
            });
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::snapshot::Grains;
    use dem::Contact;

    /// A simple cubic lattice of `layers` layers of grains of diameter d in contact, on the
    /// plate, at rest under gravity g: each column's contact below layer k carries the weight
    /// of the layers above it, the plate the whole column's.
    fn lattice(d: f64, half: i32, layers: usize, m: f64, g: f64) -> Snapshot {
        let mut grains = Grains::default();
        let mut contacts = Vec::new();
        let mut id = 0;
        for i in -half..=half {
            for j in -half..=half {
                for k in 0..layers {
                    let p = DVec3::new(i as f64 * d, j as f64 * d, 0.5 * d + k as f64 * d);
                    grains.id.push(id);
                    grains.pos.push(p.to_array());
                    grains.vel.push([0.0; 3]);
                    grains.radius.push(0.5 * d);
                    grains.force.push([0.0; 3]);
                    let above = (layers - k) as f64 * m * g;
                    // The contact below the grain: with the grain under it, or the plate.
                    contacts.push(Contact {
                        a: Some(id),
                        b: if k == 0 {
                            Partner::Wall(0)
                        } else {
                            Partner::Grain(id - 1)
                        },
                        point: p - DVec3::new(0.0, 0.0, 0.5 * d),
                        normal: -DVec3::Z,
                        normal_force: above,
                        tangential_force: DVec3::ZERO,
                        overlap: 0.0,
                        triangle: None,
                    });
                    id += 1;
                }
            }
        }
        Snapshot {
            label: "lattice".into(),
            time_s: 0.0,
            bottom_force_n: 0.0,
            grains,
            body: None,
            contacts,
            meshes: Vec::new(),
        }
    }

    #[test]
    fn i0e_matches_its_series_and_asymptote() {
        // I0(1) = 1.2660658777520082, I0(10) = 2815.716628466254.
        assert!((i0e(1.0) * 1f64.exp() / 1.266_065_877_752_008 - 1.0).abs() < 1e-6);
        assert!((i0e(10.0) * 10f64.exp() / 2_815.716_628_466_254 - 1.0).abs() < 1e-6);
        assert_eq!(i0e(0.0), 1.0);
    }

    /// A lattice at rest: its density and the hydrostatic stress, sigma_zz = rho_b g (H - z)
    /// (rho_b = m / d^3, H the lattice's top), no radial stress, no kinetic stress, and the
    /// stress extrapolated to the plate gives the plate's force per area. The kernel's error
    /// on a lattice of spacing d is its aliasing, about 6 exp(-2 pi^2 (w / d)^2), 2e-8 at
    /// w = d (the Fourier series of the smoothed lattice), and its cut (`CUT`), 1e-5 off the
    /// axis: the test holds `TOL`.
    #[test]
    fn a_lattice_at_rest_gives_its_density_and_the_hydrostatic_stress() {
        // Measured 1e-4 at r = 2 widths, where the cut's curvature term is largest.
        const TOL: f64 = 2e-4;
        let (d, m, g, layers) = (4.5e-3, 1e-4, 9.81, 14);
        let snap = lattice(d, 16, layers, m, g);
        let spec = FieldSpec {
            width: d,
            cell: 0.5 * d,
            r_max: 8.0 * d,
            z_max: layers as f64 * d,
        };
        // (Grain density chosen so that each grain has mass m.)
        let rho_grain = m / (4.0 / 3.0 * std::f64::consts::PI * (0.5 * d).powi(3));
        let f = coarse_grain(&snap, rho_grain, spec);
        let rho_b = m / d.powi(3);
        let top = layers as f64 * d;
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for j in 0..f.nz {
            for i in 0..f.nr {
                let (r, z) = f.centre(i, j);
                // Three widths inside the lattice's top and bottom, and off the axis.
                if z < 4.0 * d || z > top - 4.0 * d || r < 2.0 * d || r > 7.0 * d {
                    continue;
                }
                let c = f.index(i, j);
                let e = f.density[c] / rho_b - 1.0;
                worst = worst.max(e.abs());
                assert!(e.abs() < TOL, "density {e:e} off at r {r}, z {z}");
                let want = rho_b * g * (top - z);
                let s = f.contact_stress[c];
                assert!(
                    (s[1] / want - 1.0).abs() < TOL,
                    "sigma_zz {} against {want}",
                    s[1]
                );
                assert!(s[0].abs() < 1e-9 * want && s[2].abs() < 1e-9 * want);
                assert!(f.kinetic_stress[c].iter().all(|x| *x == 0.0));
                assert_eq!(f.velocity[c], [0.0, 0.0]);
                checked += 1;
            }
        }
        assert!(checked > 50, "{checked} cells");
        println!("worst density error {worst:e}");
        // sigma_zz is linear inside; at z = 0 it is the plate's force per area, the weight of
        // a column over its d^2.
        let at = |z: f64| {
            let j = (z / spec.cell).floor() as usize;
            (f.centre(8, j).1, f.contact_stress[f.index(8, j)][1])
        };
        let ((z1, s1), (z2, s2)) = (at(4.0 * d), at(8.0 * d));
        let at_plate = s1 - z1 * (s2 - s1) / (z2 - z1);
        let plate = layers as f64 * m * g / (d * d);
        assert!(
            (at_plate / plate - 1.0).abs() < TOL,
            "{at_plate} against {plate}"
        );
    }
}

/// The fields as CSV, one row per cell: r_m, z_m, density, velocity, both stresses.
pub fn fields_csv(f: &Fields) -> String {
    let mut out = String::from(
        "r_m,z_m,density_kg_m3,v_r_m_s,v_z_m_s,sigma_rr_Pa,sigma_zz_Pa,sigma_rz_Pa,sigma_tt_Pa,kinetic_rr_Pa,kinetic_zz_Pa,kinetic_rz_Pa,kinetic_tt_Pa\n",
    );
    for j in 0..f.nz {
        for i in 0..f.nr {
            let (r, z) = f.centre(i, j);
            let c = f.index(i, j);
            let (v, s, k) = (f.velocity[c], f.contact_stress[c], f.kinetic_stress[c]);
            out += &format!(
                "{r:.6e},{z:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                f.density[c], v[0], v[1], s[0], s[1], s[2], s[3], k[0], k[1], k[2], k[3]
            );
        }
    }
    out
}

/// The fields as VTK XML ImageData for ParaView: the (r, z) plane as x and z of a grid one
/// cell thick in y, each field a point array.
pub fn fields_vti(f: &Fields) -> String {
    let c = f.spec.cell;
    let ext = format!("0 {} 0 0 0 {}", f.nr - 1, f.nz - 1);
    let mut out = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\">\n<ImageData WholeExtent=\"{ext}\" Origin=\"{:e} 0 {:e}\" Spacing=\"{c:e} {c:e} {c:e}\">\n<Piece Extent=\"{ext}\">\n<PointData Scalars=\"density\">\n",
        0.5 * c,
        0.5 * c
    );
    let mut array = |name: &str, comps: usize, v: &mut dyn Iterator<Item = f64>| {
        out += &format!(
            "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"ascii\">\n"
        );
        for x in v {
            out += &format!("{x:e} ");
        }
        out += "\n</DataArray>\n";
    };
    array("density", 1, &mut f.density.iter().copied());
    array(
        "velocity_rz",
        2,
        &mut f.velocity.iter().flat_map(|v| v.iter().copied()),
    );
    for (name, s) in [
        ("contact_stress", &f.contact_stress),
        ("kinetic_stress", &f.kinetic_stress),
    ] {
        for (k, part) in ["rr", "zz", "rz", "tt"].iter().enumerate() {
            array(&format!("{name}_{part}"), 1, &mut s.iter().map(|x| x[k]));
        }
    }
    out += "</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n";
    out
}

/// The vertical stress (contact and kinetic) on the (r, z) plane as a colour map, in kPa.
pub fn stress_figure(stem: &std::path::Path, f: &Fields, title: &str) -> crate::Result<()> {
    let aspect = f.spec.z_max / f.spec.r_max;
    let w = 900u32;
    let h = ((w as f64 - 160.0) * aspect + 110.0).clamp(300.0, 1400.0) as u32;
    crate::png_and_svg!(stem, (w, h), draw_stress(f, title))
}

/// Viridis at five stops, linearly between them: t in [0, 1].
fn colour(t: f64) -> plotters::style::RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let k = (x.floor() as usize).min(3);
    let u = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let m = |p: f64, q: f64| (p + u * (q - p)).round() as u8;
    plotters::style::RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

fn draw_stress<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    f: &Fields,
    title: &str,
) -> crate::output::plot::Drawn
where
    DB::ErrorType: 'static,
{
    use crate::output::plot::DrawError;
    use plotters::prelude::*;
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 110);
    let szz = |c: usize| (f.contact_stress[c][1] + f.kinetic_stress[c][1]) / 1e3;
    let top = (0..f.nr * f.nz).map(szz).fold(0.0, f64::max).max(1e-12);
    let cm = 100.0;
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..cm * f.spec.r_max, 0.0..cm * f.spec.z_max)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("r (cm)")
        .y_desc("z (cm)")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let c = f.spec.cell * cm;
    chart
        .draw_series((0..f.nz).flat_map(|j| {
            (0..f.nr).map(move |i| {
                let (r, z) = f.centre(i, j);
                let v = szz(f.index(i, j)).max(0.0) / top;
                Rectangle::new(
                    [
                        (cm * r - 0.5 * c, cm * z - 0.5 * c),
                        (cm * r + 0.5 * c, cm * z + 0.5 * c),
                    ],
                    colour(v).filled(),
                )
            })
        }))
        .map_err(e)?;
    // The colour bar, 0 to the largest sigma_zz.
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(57)
        .margin_right(50)
        .y_label_area_size(0)
        .right_y_label_area_size(45)
        .build_cartesian_2d(0.0..1.0, 0.0..top)
        .map_err(e)?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("sigma_zz (kPa)")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    scale
        .draw_series((0..100).map(|k| {
            let (a, b) = (k as f64 / 100.0, (k + 1) as f64 / 100.0);
            Rectangle::new([(0.0, a * top), (1.0, b * top)], colour(a).filled())
        }))
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}
