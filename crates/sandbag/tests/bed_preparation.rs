//! Bed preparation: thickness, packing control through the deposition friction (paper §4.2).

use sandbag::bed::{BedSpec, prepare};

fn small(deposition_friction: f64) -> BedSpec {
    let mut s = BedSpec::paper(0.03);
    s.container_radius = 0.03;
    s.deposition_friction = deposition_friction;
    s.friction = 0.5;
    s
}

#[test]
fn deposition_friction_sets_the_packing_and_the_surface_meets_the_target() {
    let loose = prepare(&small(0.8), &mut |_, _, _| true).unwrap();
    let dense = prepare(&small(0.05), &mut |_, _, _| true).unwrap();
    for b in [&loose, &dense] {
        // Within one mean diameter of the target thickness.
        assert!(
            (b.stats.thickness_m - 0.03).abs() < 4.5e-3,
            "surface at {}",
            b.stats.thickness_m
        );
        assert!(
            b.stats.final_energy_per_grain_j < 1e-9,
            "not at rest: {:?}",
            b.stats
        );
        assert!(
            b.pos
                .iter()
                .zip(&b.radius)
                .all(|(p, r)| p[2] >= 0.9 * r && p[0].hypot(p[1]) <= 0.03 - 0.9 * r)
        );
    }
    let (cl, cd) = (loose.stats.packing_fraction, dense.stats.packing_fraction);
    // Random packings: loose (high friction) about 0.55-0.6, dense (low friction) about 0.62-0.64.
    assert!(
        cd > cl + 0.02,
        "C0 with mu_dep = 0.05: {cd}, with 0.8: {cl}"
    );
    assert!(
        (0.5..0.66).contains(&cl) && (0.5..0.66).contains(&cd),
        "{cl} {cd}"
    );
}
