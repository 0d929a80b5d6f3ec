//! The cell grid of the neighbour search: uniform cells over the grains' bounding box, sized
//! by the largest grain plus the skin, grains keyed by the Morton order of their cells.

use glam::DVec3;
use rayon::prelude::*;

/// Upper bound on the number of cells; a sparse cloud gets larger cells instead of more.
const MAX_CELLS: usize = 1 << 22;

/// A uniform grid over the bounding box of the particles.
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    origin: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
}

impl Grid {
    pub fn new(pos: &[DVec3], min_cell: f64) -> Self {
        let (lo, hi) = pos
            .par_iter()
            .fold(
                || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            )
            .reduce(
                || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        if pos.is_empty() || !lo.is_finite() || !hi.is_finite() {
            return Self {
                origin: DVec3::ZERO,
                inv_cell: 1.0 / min_cell,
                dims: [1, 1, 1],
            };
        }
        let span = (hi - lo).max(DVec3::splat(min_cell));
        let mut cell = min_cell;
        loop {
            let d = (span / cell).floor() + DVec3::ONE;
            let n = d.x * d.y * d.z;
            if n <= MAX_CELLS as f64 {
                return Self {
                    origin: lo,
                    inv_cell: 1.0 / cell,
                    dims: [d.x as usize, d.y as usize, d.z as usize],
                };
            }
            cell *= 1.26;
        }
    }

    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    pub fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    #[inline]
    fn coords(&self, p: DVec3) -> [usize; 3] {
        let c = (p - self.origin) * self.inv_cell;
        let f = |v: f64, d: usize| -> usize {
            if v.is_nan() || v < 0.0 {
                0
            } else {
                (v as usize).min(d - 1)
            }
        };
        [
            f(c.x, self.dims[0]),
            f(c.y, self.dims[1]),
            f(c.z, self.dims[2]),
        ]
    }

    /// Morton (Z-order) key of the cell: grains near in space end up near in memory in all
    /// three directions, which keeps the pair loop's reads local on wide beds.
    #[inline]
    pub fn morton(&self, p: DVec3) -> u64 {
        fn spread(v: usize) -> u64 {
            // Insert two zero bits between each of the low 21 bits.
            let mut x = v as u64 & 0x1f_ffff;
            x = (x | x << 32) & 0x1f00000000ffff;
            x = (x | x << 16) & 0x1f0000ff0000ff;
            x = (x | x << 8) & 0x100f00f00f00f00f;
            x = (x | x << 4) & 0x10c30c30c30c30c3;
            (x | x << 2) & 0x1249249249249249
        }
        let [x, y, z] = self.coords(p);
        spread(x) | spread(y) << 1 | spread(z) << 2
    }

    /// Linear cell index, x fastest.
    #[inline]
    pub fn index(&self, p: DVec3) -> u32 {
        let [x, y, z] = self.coords(p);
        (x + self.dims[0] * (y + self.dims[1] * z)) as u32
    }
}
