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

#[test]
fn a_bed_keeps_its_contact_springs_and_loads_again_at_rest() {
    use sandbag::bed::{agitation, world_of};
    let spec = small(0.5);
    let bed = prepare(&spec, &mut |_, _, _| true).unwrap();
    assert!(!bed.histories.pairs.is_empty() && !bed.histories.walls.is_empty());
    let mut w = world_of(&spec, &bed, spec.friction).unwrap();
    w.prime();
    // The springs are back where they were, on the same contacts.
    // The same springs on the same contacts. Priming re-applies the Coulomb cap with the
    // damping of grains at rest, so a spring at the cap (sliding) can move; the others are kept
    // to the last bits.
    let h = w.histories();
    let keys = |v: &[(u64, dem::DVec3)]| v.iter().map(|x| x.0).collect::<Vec<_>>();
    assert_eq!(keys(&h.pairs), keys(&bed.histories.pairs));
    let same = h
        .pairs
        .iter()
        .zip(&bed.histories.pairs)
        .filter(|(a, b)| (a.1 - b.1).length() <= 1e-12 * b.1.length())
        .count();
    // Measured: 92 % (the rest sit at the cap).
    assert!(
        same * 100 >= 85 * h.pairs.len(),
        "{same} of {} springs kept",
        h.pairs.len()
    );
    assert_eq!(h.walls.len(), bed.histories.walls.len());
    w.run(2000);
    let (e, v) = agitation(&w);
    assert!(
        e < spec.rest_energy && v < spec.rest_speed,
        "KE/grain {e:e} J, vmax {v} m/s"
    );
}
