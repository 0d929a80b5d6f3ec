//! `World::step_cost`, the roofline's counts: the bytes it says each stage moves are the sizes
//! of the arrays the stage reads and writes (their lengths and element sizes, from the world
//! itself), and its flops grow with the contacts as the law's counted cost says.
mod common;
use common::*;
use dem::{ArrayTraffic, DVec3, Material, Rolling, StageCost};
use std::mem::size_of_val;

fn entry<'a>(s: &'a StageCost, name: &str) -> &'a ArrayTraffic {
    s.arrays
        .iter()
        .find(|a| a.array == name)
        .unwrap_or_else(|| panic!("no array {name} in {:?}", s.arrays))
}

#[test]
fn the_bytes_of_each_stage_are_the_sizes_of_its_arrays() {
    let mut cfg = paper_config(3.0e-6, 0.5);
    cfg.models.rolling = Rolling::Epsd2(dem::contact::Epsd2 { mu_r: 0.1 });
    let mut w = boxed_grains(cfg, 0.02, 0.03, false, 0.3, 7);
    w.set_body(small_body(), Material::paper_glass()).unwrap();
    // Every listed pair read, so that the pair arrays' entries are the list's.
    w.set_scan_all(true);
    w.run(60_000);
    let c = w.step_cost();
    let p = w.particles();
    let n = p.len();
    assert_eq!(c.grains, n);
    let size = |v: &[DVec3]| size_of_val(v) as u64;

    // The grains' arrays: read whole by the force pass; the gather reads and writes the
    // velocities and positions whole.
    let f = &c.forces;
    assert_eq!(entry(f, "pos").read, size(&p.pos));
    assert_eq!(entry(f, "vel").read, size(&p.vel));
    assert_eq!(entry(f, "omega").read, size(&p.omega));
    assert_eq!(entry(f, "radius").read, size_of_val(&p.radius[..]) as u64);
    assert_eq!(entry(f, "mass").read, size_of_val(&p.mass[..]) as u64);
    let g = &c.gather;
    for (name, v) in [("vel", &p.vel), ("omega", &p.omega), ("pos", &p.pos)] {
        let e = entry(g, name);
        assert_eq!((e.read, e.written), (size(v), size(v)), "{name}");
    }
    assert_eq!(
        entry(g, "inv_mass").read,
        size_of_val(&p.inv_mass[..]) as u64
    );
    // One 64-byte accumulator per grain, written by the force pass and read by the gather.
    assert_eq!(entry(f, "acc (own)").written, 64 * n as u64);
    assert_eq!(entry(g, "acc (own)").read, 64 * n as u64);

    // The pairs: two u32 indices and a state byte per listed pair; a spring of 24 bytes and a
    // rolling one per touching pair, read and written.
    assert_eq!(c.pass.scanned, w.listed_pairs());
    assert_eq!(c.pass.touching, w.touching_pairs());
    assert!(c.pass.touching > 10, "{} touching pairs", c.pass.touching);
    assert_eq!(entry(f, "pairs i, j").read, 8 * w.listed_pairs() as u64);
    let s = entry(f, "pair springs");
    assert_eq!((s.read, s.written), (24 * c.pass.touching as u64, s.read));
    assert_eq!(
        entry(f, "pair rolling springs").read,
        24 * c.pass.touching as u64
    );
    assert!(c.pass.touching_crossing <= c.pass.touching);
    // One block: its touching pairs eight at a time.
    assert_eq!(c.pass.groups_of_8, c.pass.touching.div_ceil(8));

    // The body is on its list and in contact.
    assert!(c.body_listed >= c.body_contacts);
    // The walls: the bed lies on the plate and against the cylinder.
    assert!(c.wall_contacts > 0 && c.near_wall >= c.wall_contacts / 2);

    // The totals are the entries' sums.
    let sum = |s: &StageCost| s.arrays.iter().map(|a| a.read + a.written).sum::<u64>();
    assert_eq!(f.bytes(), sum(f));
    assert_eq!(g.bytes(), sum(g));
}

#[test]
fn the_flops_grow_with_the_contacts_by_the_laws_count() {
    let cfg = paper_config(3.0e-6, 0.5);
    let mut w = boxed_grains(cfg, 0.02, 0.03, false, 0.3, 7);
    w.set_scan_all(true);
    w.run(60_000);
    let c = w.step_cost();
    let law = *w.law();
    let per_pair = dem::roofline::touching_pair_of(&law);
    let per_scan = dem::roofline::scanned_pair_of(&law);
    // A Hertz-Mindlin contact with Brilliantov damping: the root of the overlap, the normal's
    // division and root, the spring's rescaling root and division: several of each.
    assert!(
        per_pair.flops() > 100 && per_pair.divsqrt() >= 3,
        "{per_pair:?}"
    );
    assert_eq!(per_scan.flops(), 10, "{per_scan:?}");
    let pairs = c.pass.touching as u64 * per_pair.flops() + c.pass.scanned as u64 * 10;
    assert!(c.forces.flops >= pairs, "{} < {pairs}", c.forces.flops);
    assert_eq!(
        c.gather.flops,
        42 * c.grains as u64 + 6 * c.pass.crossing_slots as u64
    );
    assert!(c.sliding_extra > 0);
}

#[test]
fn a_world_not_yet_stepped_costs_its_grains_and_no_pairs() {
    let w = boxed_grains(paper_config(3.0e-6, 0.5), 0.02, 0.03, false, 0.3, 7);
    let c = w.step_cost();
    assert_eq!(c.grains, w.particles().len());
    assert_eq!(
        (c.pass.scanned, c.pass.touching, c.wall_contacts),
        (0, 0, 0)
    );
    assert_eq!(
        entry(&c.forces, "pos").read,
        size_of_val(&w.particles().pos[..]) as u64
    );
}
