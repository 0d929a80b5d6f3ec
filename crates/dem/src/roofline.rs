//! What one step asks of the arithmetic, counted rather than guessed: `Counted`, a float that
//! counts the operations done on it, runs the contact law itself (the law is written over any
//! `Real`), so the flops of a contact are those of the code the kernels run. `World::step_cost`
//! (`world/cost.rs`) puts them beside the bytes each stage moves; `sandbag bench` divides both by
//! the measured stage times and the machine's measured roofs.
//!
//! A flop is an add, subtract, multiply, divide or square root of one f64 lane. Comparisons,
//! selects, negations and maxima are counted apart (`other`): they take issue slots but are no
//! arithmetic. Divisions and roots are also counted on their own (`div`, `sqrt`): on every x86
//! core they go to one unit of far lower throughput, which is a roof of its own.

use crate::contact::lanes::{Real, V3};
use crate::contact::law::{Springs, Touch, TypedLaw};
use crate::contact::{ContactLaw, dispatch, geometry};
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Operations counted on this thread since the last `tally`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub add: u64,
    pub mul: u64,
    pub div: u64,
    pub sqrt: u64,
    /// Comparisons, selects, maxima, negations.
    pub other: u64,
}

impl Tally {
    /// Adds, multiplies, divisions and roots.
    pub fn flops(&self) -> u64 {
        self.add + self.mul + self.div + self.sqrt
    }

    /// Divisions and roots (the divider's work).
    pub fn divsqrt(&self) -> u64 {
        self.div + self.sqrt
    }

    fn plus(self, o: Tally) -> Tally {
        Tally {
            add: self.add + o.add,
            mul: self.mul + o.mul,
            div: self.div + o.div,
            sqrt: self.sqrt + o.sqrt,
            other: self.other + o.other,
        }
    }
}

thread_local! {
    static TALLY: Cell<Tally> = Cell::new(Tally::default());
}

fn count(f: impl FnOnce(&mut Tally)) {
    TALLY.with(|t| {
        let mut v = t.get();
        f(&mut v);
        t.set(v);
    });
}

/// Run `f`, returning what it counted (on this thread) with its result.
pub fn tally<T>(f: impl FnOnce() -> T) -> (T, Tally) {
    let before = TALLY.with(|t| t.replace(Tally::default()));
    let out = f();
    let counted = TALLY.with(|t| t.get());
    TALLY.with(|t| t.set(before.plus(counted)));
    (out, counted)
}

/// An f64 whose operations are counted (`tally`). Its values are the f64 ones, bit for bit.
/// Like a group of lanes (`Real::ONE` false), both sides of a select are computed: the count
/// is that of the lane kernels, which run both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Counted(pub f64);

macro_rules! counted_op {
    ($tr:ident, $f:ident, $field:ident, $op:tt) => {
        impl $tr for Counted {
            type Output = Counted;
            #[inline]
            // The count's `+= 1` is not the operation counted.
            #[allow(clippy::suspicious_arithmetic_impl)]
            fn $f(self, o: Counted) -> Counted {
                count(|t| t.$field += 1);
                Counted(self.0 $op o.0)
            }
        }
    };
}
counted_op!(Add, add, add, +);
counted_op!(Sub, sub, add, -);
counted_op!(Mul, mul, mul, *);
counted_op!(Div, div, div, /);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        count(|t| t.other += 1);
        Counted(-self.0)
    }
}

impl Real for Counted {
    type Mask = bool;
    fn splat(x: f64) -> Self {
        Counted(x)
    }
    fn sqrt(self) -> Self {
        count(|t| t.sqrt += 1);
        Counted(self.0.sqrt())
    }
    fn max0(self) -> Self {
        count(|t| t.other += 1);
        Counted(self.0.max(0.0))
    }
    fn gt(self, o: Self) -> bool {
        count(|t| t.other += 1);
        self.0 > o.0
    }
    fn ne(self, o: Self) -> bool {
        count(|t| t.other += 1);
        self.0 != o.0
    }
    fn select(m: bool, t: Self, f: Self) -> Self {
        count(|c| c.other += 1);
        if m { t } else { f }
    }
    fn any(m: bool) -> bool {
        m
    }
}

fn v3(x: f64, y: f64, z: f64) -> V3<Counted> {
    V3::new(Counted(x), Counted(y), Counted(z))
}

/// The first pass's arithmetic on one listed pair (`pairs::touching_pass`): the squared
/// distance, the radii's sum and the law's touch test.
pub fn scanned_pair<L: TypedLaw>(_law: &L) -> Tally {
    tally(|| {
        let d = v3(0.0, 0.0, 2.0e-3).sub(v3(0.0, 0.0, 0.0));
        let sum = Counted(1.0e-3) + Counted(1.0e-3);
        L::touches(d.dot(d), sum)
    })
    .1
}

/// Whether the contact counted by `touching_pair` slides (its Coulomb cap reached), which adds
/// a root and a division per group of lanes that holds one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slip {
    Stuck,
    Sliding,
}

/// The second pass's arithmetic on one touching pair, as `pairs::portable_with` does it per
/// lane: the relative motion from the grains' arrays, the geometry, the law, the two torques
/// and the four sums into the accumulators. A sliding contact is one whose spring is long
/// enough to reach the cap.
pub fn touching_pair<L: TypedLaw>(c: &L, slip: Slip) -> Tally {
    tally(|| {
        let (ra, rb) = (Counted(1.0e-3), Counted(1.1e-3));
        let (ma, mb) = (Counted(1.0e-5), Counted(1.3e-5));
        let d = v3(0.0, 1.0e-4, 2.09e-3).sub(v3(0.0, 0.0, 0.0));
        let vlin = v3(0.0, 1.0e-3, -1.0e-2).sub(v3(0.0, 0.0, 0.0));
        let (wa, wb) = (v3(1.0, 0.0, 0.0), v3(0.0, 1.0, 0.0));
        let spin = wa.scale(ra).add(wb.scale(rb));
        let w_rel = if L::ROLLING { wa.sub(wb) } else { V3::zero() };
        let m_star = if L::NEEDS_MASS {
            ma * mb / (ma + mb)
        } else {
            Counted(0.0)
        };
        let (delta, n) = geometry::spheres(d, ra + rb);
        let v_rel = vlin.add(spin.cross(n));
        let t = Touch {
            delta,
            n,
            sqrt_r_star: Counted(7.2e-4),
            v_rel,
            w_rel,
            m_star,
        };
        let spring = match slip {
            Slip::Stuck => 1.0e-12,
            Slip::Sliding => 1.0,
        };
        let mut s = Springs {
            tangential: v3(spring, 0.0, 0.0),
            model: V3::zero(),
        };
        let e = c.evaluate(&t, &mut s, Counted(1.5e-6));
        let (mut ta, mut tb) = (e.lever.scale(ra), e.lever.scale(rb));
        if L::ROLLING {
            ta = ta.add(e.roll);
            tb = tb.sub(e.roll);
        }
        // The sums into the two grains' accumulators.
        let acc = V3::zero();
        (acc.add(e.force), acc.add(ta), acc.sub(e.force), acc.add(tb))
    })
    .1
}

/// A grain's contact with a wall, as `forces::wall_touch` and the block pass do it: the
/// relative motion, the law, the torque and the sums (the wall's shape test is counted by
/// the caller, `WALL_TEST`).
pub fn wall_contact<L: TypedLaw>(c: &L) -> Tally {
    tally(|| {
        let r = Counted(1.0e-3);
        let n = v3(0.0, 0.0, -1.0);
        let (vel, omega) = (v3(0.0, 1.0e-3, -1.0e-2), v3(1.0, 0.0, 0.0));
        let t = Touch {
            delta: Counted(1.0e-6),
            n,
            sqrt_r_star: r.sqrt(),
            v_rel: vel.add(omega.scale(r).cross(n)),
            w_rel: omega,
            m_star: Counted(1.0e-5),
        };
        let mut s = Springs {
            tangential: v3(1.0e-12, 0.0, 0.0),
            model: V3::zero(),
        };
        let e = c.evaluate(&t, &mut s, Counted(1.5e-6));
        let mut ta = e.lever.scale(r);
        if L::ROLLING {
            ta = ta.add(e.roll);
        }
        let acc = V3::zero();
        (acc.add(e.force), acc.add(ta), acc.sub(e.force))
    })
    .1
}

/// `touching_pair` (stuck) for a law given by value (its sub-models dispatched).
pub fn touching_pair_of(law: &ContactLaw) -> Tally {
    dispatch!(*law, |c| touching_pair(&c, Slip::Stuck))
}

/// `scanned_pair` for a law given by value.
pub fn scanned_pair_of(law: &ContactLaw) -> Tally {
    dispatch!(*law, |c| scanned_pair(&c))
}

/// A wall's shape test of one grain near it (`WallShape::touch`): for the plate, (c - p) . n
/// and r minus it (3 subtractions, 3 multiplies, 2 adds, 1 subtraction); for the cylinder, two
/// differences, the squared distance and the reach squared (2 + 3 + 1 + 1), and where it
/// touches a root and two divisions more. Counted by hand: the shapes are not written over
/// `Real`. The larger (9, the plate's) for either.
pub const WALL_TEST: u64 = 9;

/// A grain's arithmetic in the force pass besides its contacts: its weight, m g.
pub const GRAIN_FORCES: u64 = 3;

/// The gather's arithmetic per grain (`gather::gather` with the drift): the second half kick
/// of v and omega (2 x (1 + 3 multiplies, 3 adds)), the next first half kick (the same), the
/// drift (3 multiplies, 3 adds) and the squared displacement (3 subtractions, 3 multiplies,
/// 2 adds): 28 + 14.
pub const GATHER_GRAIN: u64 = 42;

/// The gather's arithmetic per crossing slot: its force and torque added (6 adds).
pub const GATHER_SLOT: u64 = 6;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::lanes::V3;

    #[test]
    fn a_cross_product_is_six_multiplies_and_three_subtractions() {
        let (_, t) = tally(|| v3(1.0, 2.0, 3.0).cross(v3(4.0, 5.0, 6.0)));
        assert_eq!((t.mul, t.add, t.div, t.sqrt), (6, 3, 0, 0));
        assert_eq!(t.flops(), 9);
    }

    #[test]
    fn counted_values_are_the_f64_values_bit_for_bit() {
        let a = V3::new(0.1f64, 0.2, 0.3);
        let b = V3::new(Counted(0.1), Counted(0.2), Counted(0.3));
        let (n, _) = geometry::spheres(a, 0.5);
        let (m, _) = geometry::spheres(b, Counted(0.5));
        assert_eq!(n.to_bits(), m.0.to_bits());
    }

    #[test]
    fn nested_tallies_leave_the_outer_count_whole() {
        let ((_, inner), outer) = tally(|| {
            let _ = Counted(1.0) + Counted(2.0);
            tally(|| Counted(1.0) * Counted(2.0))
        });
        assert_eq!((inner.add, inner.mul), (0, 1));
        assert_eq!((outer.add, outer.mul), (1, 1));
    }
}
