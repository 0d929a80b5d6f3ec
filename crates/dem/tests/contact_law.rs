//! The contact law itself, evaluated directly (eqs. 1-5).
mod common;
use common::*;
use dem::contact::hertz_mindlin;
use dem::{ContactLaw, DVec3, DemError, Material, ShearForm};

#[test]
fn damping_uses_the_papers_convention_a_kn_sqrt_x_xdot() {
    // F_n = K_n x^{3/2} + A K_n x^{1/2} dx/dt with A in seconds (A_paper = 1.5 A'_Brilliantov).
    let m = Material::paper_glass();
    let a = 3.0e-6;
    let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, a, 0.5).unwrap();
    let (r_star, x, xdot): (f64, f64, f64) = (1.125e-3, 2.0e-6, 0.3);
    let mut h = DVec3::ZERO;
    let c = hertz_mindlin(
        &law,
        r_star.sqrt(),
        x,
        DVec3::X,
        DVec3::new(xdot, 0.0, 0.0),
        &mut h,
        1e-6,
    );
    let kn = 4.0 / 3.0 * (5e9 / (2.0 * (1.0 - 0.22f64 * 0.22))) * r_star.sqrt();
    let expect = kn * x.powf(1.5) + a * kn * x.sqrt() * xdot;
    assert!(rel(c.normal, expect) < 1e-12, "{} vs {}", c.normal, expect);
    // The force on A pushes A away from B (n = +x).
    assert!(rel(-c.force.x, expect) < 1e-12);
}

#[test]
fn normal_force_is_never_attractive() {
    let m = Material::paper_glass();
    let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 1e-4, 0.5).unwrap();
    let mut h = DVec3::ZERO;
    // Separating fast: the damping term exceeds the elastic one.
    let c = hertz_mindlin(
        &law,
        1e-3f64.sqrt(),
        1e-7,
        DVec3::X,
        DVec3::new(-5.0, 0.3, 0.0),
        &mut h,
        1e-6,
    );
    assert_eq!(c.normal, 0.0);
    assert_eq!(
        c.force,
        DVec3::ZERO,
        "no normal force, so no friction either"
    );
    assert_eq!(h, DVec3::ZERO);
}

#[test]
fn stiffness_ratio_mindlin_and_as_printed() {
    let m = Material::paper_glass();
    let std = ContactLaw::between(&m, &m, ShearForm::Mindlin, 0.0, 0.5).unwrap();
    let printed = ContactLaw::between(&m, &m, ShearForm::AsPrinted, 0.0, 0.5).unwrap();
    // Tangential over tangent normal stiffness, 8 G* a / (2 E* a) (the tangent normal stiffness
    // dF_n/dx = 3/2 K_n x^{1/2}): 2(1-nu)/(2-nu) = 0.876 for Mindlin's G/(2(2-nu)) at
    // nu = 0.22, 2 as printed.
    let ratio = |l: &ContactLaw| l.ks(1e-3) / (1.5 * l.kn(1e-3));
    assert!((ratio(&std) - 0.8764).abs() < 5e-4, "{}", ratio(&std));
    assert!((ratio(&printed) - 2.0).abs() < 1e-12, "{}", ratio(&printed));
}

#[test]
fn sliding_contact_holds_exactly_mu_fn() {
    let m = Material::paper_glass();
    let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 0.0, 0.3).unwrap();
    let mut h = DVec3::ZERO;
    let mut last = Default::default();
    for _ in 0..200 {
        last = hertz_mindlin(
            &law,
            1e-3f64.sqrt(),
            1e-6,
            DVec3::Z,
            DVec3::new(1.0, 0.0, 0.0),
            &mut h,
            1e-6,
        );
    }
    let ft = last.force - last.force.dot(DVec3::Z) * DVec3::Z;
    assert!(rel(ft.length(), 0.3 * last.normal) < 1e-12);
    assert!(ft.x < 0.0, "friction opposes the slip");
}

#[test]
fn history_is_turned_into_the_new_tangent_plane_with_its_length_kept() {
    let m = Material::paper_glass();
    let law = ContactLaw::between(&m, &m, ShearForm::Mindlin, 0.0, 10.0).unwrap();
    let mut h = DVec3::new(1e-7, 0.0, 0.0);
    let n = DVec3::new(0.1, 0.0, 1.0).normalize();
    hertz_mindlin(&law, 1e-3f64.sqrt(), 1e-6, n, DVec3::ZERO, &mut h, 1e-6);
    assert!(h.dot(n).abs() < 1e-20);
    assert!(rel(h.length(), 1e-7) < 1e-12);
}

#[test]
fn invalid_inputs_are_errors_naming_the_quantity() {
    let name = |e: DemError| match e {
        DemError::Invalid { name, .. } => name,
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(
        name(Material::new(5e9, 0.5, 2650.0).unwrap_err()),
        "poisson"
    );
    assert_eq!(
        name(Material::new(5e9, -1.0, 2650.0).unwrap_err()),
        "poisson"
    );
    assert_eq!(name(Material::new(-1.0, 0.2, 2650.0).unwrap_err()), "young");
    assert_eq!(name(Material::new(5e9, 0.2, 0.0).unwrap_err()), "density");
    let m = Material::paper_glass();
    assert_eq!(
        name(ContactLaw::between(&m, &m, ShearForm::Mindlin, 0.0, -0.1).unwrap_err()),
        "friction"
    );
    let mut w = dem::World::new(paper_config(0.0, 0.5)).unwrap();
    let e = w.add_particle(DVec3::ZERO, DVec3::ZERO, -1e-3).unwrap_err();
    assert_eq!(name(e.clone()), "radius");
    assert!(e.to_string().contains("radius = -0.001"), "{e}");
    let cfg = paper_config(0.0, 0.5);
    let e = dem::restitution::calibrate_damping(&cfg, 4.5e-3, 1.0, 1.5).unwrap_err();
    assert_eq!(name(e), "restitution");
    let e = dem::restitution::calibrate_damping(&cfg, 4.5e-3, 1.0, 0.0).unwrap_err();
    assert_eq!(name(e), "restitution");
    assert_eq!(
        name(dem::timestep::time_step(2e-3, &m, 1.5).unwrap_err()),
        "alpha"
    );
    assert_eq!(
        name(
            w.add_wall(
                dem::WallShape::CylinderInside {
                    x: 0.0,
                    y: 0.0,
                    radius: 0.1
                },
                -0.2
            )
            .unwrap_err()
        ),
        "wall friction"
    );
}

#[test]
fn time_step_of_eq_6() {
    let m = Material::paper_glass();
    let t = dem::timestep::rayleigh_time(2.0e-3, &m).unwrap();
    assert!(rel(t, 7.83e-6) < 1e-3, "{t}");
    assert!(rel(dem::timestep::time_step(2.0e-3, &m, 0.2).unwrap(), 1.566e-6) < 1e-3);
}
