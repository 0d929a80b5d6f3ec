//! Bed preparation: thickness, packing control through the deposition friction (paper §4.2).

use sandbag::setup::bed::{BedSpec, prepare};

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
    use sandbag::setup::bed::{agitation, world_of};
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
        e < spec.prep.rest_energy && v < spec.prep.rest_speed,
        "KE/grain {e:e} J, vmax {v} m/s"
    );
}

#[test]
fn an_interrupted_deposition_continues_to_the_same_bits() {
    use sandbag::setup::bed::{Deposition, Resume, deposit_resumable};
    let spec = small(0.5);
    let mut saved: Vec<Deposition> = Vec::new();
    let whole = deposit_resumable(
        &spec,
        &mut |_, _, _| true,
        Resume {
            from: None,
            save: &mut |d| saved.push(d.clone()),
        },
    )
    .unwrap();
    // Saved at every phase change (the trim, ten stiffening stages) and every 20,000 steps.
    assert!(saved.len() >= 11, "{} saves", saved.len());
    for k in [0, saved.len() / 2, saved.len() - 1] {
        let again = deposit_resumable(
            &spec,
            &mut |_, _, _| true,
            Resume {
                from: Some(saved[k].clone()),
                save: &mut |_| {},
            },
        )
        .unwrap();
        assert!(
            again == whole,
            "continued from save {k} ({:?})",
            saved[k].phase
        );
    }
    // A saved deposition of another bed is not continued: the bed is deposited afresh.
    let other = small(0.8);
    let fresh = deposit_resumable(
        &other,
        &mut |_, _, _| true,
        Resume {
            from: Some(saved[0].clone()),
            save: &mut |_| {},
        },
    )
    .unwrap();
    assert!(fresh == sandbag::setup::bed::deposit(&other, &mut |_, _, _| true).unwrap());
}

#[test]
fn the_cache_keeps_an_interrupted_deposition_and_continues_it() {
    use std::cell::RefCell;
    let spec = small(0.5);
    let t = tempfile::tempdir().unwrap();
    let lines = RefCell::new(Vec::<String>::new());
    let say = |l: String| lines.borrow_mut().push(l);
    // Stop (as Ctrl-C does) near the end of a whole deposition, past its last save.
    let mut total = 0;
    let whole = prepare(&spec, &mut |_, _, _| {
        total += 1;
        true
    })
    .unwrap();
    let mut calls = 0;
    let r = sandbag::setup::cache::obtain(Some(t.path()), &spec, &say, &mut |_, _, _| {
        calls += 1;
        calls < total - 2
    });
    assert!(matches!(r, Err(sandbag::setup::bed::BedError::Interrupted)));
    let partial = sandbag::setup::cache::path_for(t.path(), &spec).with_extension("partial");
    assert!(partial.exists());
    let (b, hit) =
        sandbag::setup::cache::obtain(Some(t.path()), &spec, &say, &mut |_, _, _| true).unwrap();
    assert!(!hit && !partial.exists());
    assert!(
        lines
            .borrow()
            .iter()
            .any(|l| l.contains("continuing the deposition")),
        "{:?}",
        lines.borrow()
    );
    assert!(b == whole);
    // A corrupt save is reported and the bed deposited afresh.
    std::fs::write(&partial, b"SANDBAG-DEPO garbage").unwrap();
    let other = tempfile::tempdir().unwrap();
    let p2 = sandbag::setup::cache::path_for(other.path(), &spec).with_extension("partial");
    std::fs::create_dir_all(p2.parent().unwrap()).unwrap();
    std::fs::copy(&partial, &p2).unwrap();
    let (b2, _) =
        sandbag::setup::cache::obtain(Some(other.path()), &spec, &say, &mut |_, _, _| true)
            .unwrap();
    assert!(b2 == b);
    assert!(
        lines
            .borrow()
            .iter()
            .any(|l| l.contains("depositing afresh"))
    );
}

/// The friction study's second protocol: a friction raised after deposition moves no grain, so
/// every friction raised from one deposition hits the same bed, bit for bit.
#[test]
fn raising_the_friction_gives_the_deposited_bed_bit_for_bit() {
    let mut low = small(0.0);
    low.thickness = 0.015;
    low.friction = 0.0;
    let deposited = prepare(&low, &mut |_, _, _| true).unwrap();
    assert!(deposited.stats.at_rest(&low), "{:?}", deposited.stats);
    for mu in [0.2, 1.0] {
        let raised_spec = BedSpec {
            friction: mu,
            ..low.clone()
        };
        let raised = prepare(&raised_spec, &mut |_, _, _| true).unwrap();
        let bits = |b: &sandbag::setup::bed::Bed| -> Vec<u64> {
            b.pos.iter().flatten().map(|x| x.to_bits()).collect()
        };
        assert_eq!(bits(&raised), bits(&deposited), "mu = {mu}");
        assert_eq!(raised.histories, deposited.histories, "mu = {mu}");
        assert_eq!(raised.stats.coordination, deposited.stats.coordination);
    }
}

/// A bed lowered to no friction compacts and keeps moving for longer than its free settle: it
/// is relaxed to rest, and says for how long.
#[test]
fn a_bed_lowered_to_no_friction_is_relaxed_to_rest() {
    let mut spec = small(0.5);
    spec.thickness = 0.015;
    spec.friction = 0.0;
    let b = prepare(&spec, &mut |_, _, _| true).unwrap();
    assert!(b.stats.at_rest(&spec), "{:?}", b.stats);
    assert!(b.stats.final_energy_per_grain_j < spec.prep.rest_energy);
    assert!(b.stats.relax_time_s >= 0.0 && b.stats.relax_time_s <= spec.prep.max_settle_time);
}

/// A bed given too little time to settle is reported as not at rest, not passed off as one.
#[test]
fn a_bed_released_early_is_not_at_rest() {
    let mut spec = small(0.5);
    spec.thickness = 0.015;
    spec.prep.max_settle_time = 0.002;
    let b = prepare(&spec, &mut |_, _, _| true).unwrap();
    assert!(!b.stats.at_rest(&spec), "{:?}", b.stats);
}

/// Rolling resistance in the pour alone: the bed is poured with it, loses it before the run
/// (no rolling springs left), is brought to rest without it, and stays looser than a bed poured
/// at the same friction without it.
#[test]
fn a_bed_poured_with_rolling_resistance_loses_it_and_stays_looser() {
    let mut plain = small(1.0);
    plain.thickness = 0.015;
    let mut rolled = plain.clone();
    rolled.deposition_rolling = 0.5;
    let dep = rolled
        .deposited()
        .expect("a bed poured with its own rolling resistance");
    assert_eq!(dep.models.rolling, rolled.deposition_law());
    assert!(matches!(dep.models.rolling, dem::Rolling::Epsd2(_)));
    let a = prepare(&plain, &mut |_, _, _| true).unwrap();
    let b = prepare(&rolled, &mut |_, _, _| true).unwrap();
    assert!(b.stats.at_rest(&rolled), "{:?}", b.stats);
    assert!(b.histories.pairs_rolling.is_empty() && b.histories.walls_rolling.is_empty());
    assert!(
        b.stats.packing_fraction_global < a.stats.packing_fraction_global,
        "with rolling resistance in the pour {} against {} without",
        b.stats.packing_fraction_global,
        a.stats.packing_fraction_global
    );
}
