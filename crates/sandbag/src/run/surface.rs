//! The free surface of a pile of grains about a vertical axis, as the median profile over
//! sectors: a heap's flank (`run::heap`) and a crater's rim after an impact are read off it.

use dem::DVec3;
use std::f64::consts::PI;

/// Sectors about the axis whose median makes the profile: one sector's grain-scale steps
/// (a grain on top of the rim or missing from it) are outvoted.
pub const SECTORS: usize = 8;

/// Each sector's heights about the vertical axis through `centre` (x, y): `SECTORS` rows
/// of radial bins of `bin` out to `r_max` (a grain beyond counts in the last), each cell the
/// highest grain top above `base` (0 for an empty cell).
pub fn sectors(
    grains: &[(DVec3, f64)],
    centre: (f64, f64),
    base: f64,
    bin: f64,
    r_max: f64,
) -> Vec<Vec<f64>> {
    let bins = ((r_max / bin).ceil() as usize).max(1);
    let mut cells = vec![vec![0.0f64; bins]; SECTORS];
    for (x, r) in grains {
        let (dx, dy) = (x.x - centre.0, x.y - centre.1);
        let b = ((dx.hypot(dy) / bin) as usize).min(bins - 1);
        let phi = dy.atan2(dx) + PI;
        let s = ((phi / (2.0 * PI) * SECTORS as f64) as usize).min(SECTORS - 1);
        cells[s][b] = cells[s][b].max(x.z + r - base);
    }
    cells
}

/// The median over the sectors of `sectors`' cells: one point (bin centre, height) a bin.
pub fn median(cells: &[Vec<f64>], bin: f64) -> Vec<(f64, f64)> {
    let n = cells.len();
    (0..cells.first().map_or(0, Vec::len))
        .map(|b| {
            let mut v: Vec<f64> = cells.iter().map(|c| c[b]).collect();
            v.sort_by(f64::total_cmp);
            let med = 0.5 * (v[(n - 1) / 2] + v[n / 2]);
            ((b as f64 + 0.5) * bin, med)
        })
        .collect()
}

/// The profile: `median` of `sectors`.
pub fn profile(
    grains: &[(DVec3, f64)],
    centre: (f64, f64),
    base: f64,
    bin: f64,
    r_max: f64,
) -> Vec<(f64, f64)> {
    median(&sectors(grains, centre, base, bin, r_max), bin)
}

/// A crater's rim on a surface profile.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rim {
    /// The rim's radius (m): the crater's diameter is twice it, rim to rim, as Uehara et
    /// al. (PRL 90, 194301, 2003) and Walsh et al. (PRL 91, 104301, 2003) measure it.
    pub radius_m: f64,
    /// The rim's height above the surface before the impact (m; 0 where the crater has no
    /// raised rim and its edge is where the profile regains the old surface).
    pub height_m: f64,
    /// Where the profile regains the old surface (m), and the floor's depth below it (m).
    pub edge_m: f64,
    pub floor_depth_m: f64,
}

/// The rim of the crater in `profile` (radius, height, as `profile` gives) about its centre,
/// `surface` the height of the surface before the impact and `grain` a grain's diameter:
/// the floor is the profile's lowest point in its inner half; the edge where the profile
/// first climbs back to `surface` outward of it (interpolated between bins); the rim the
/// highest point from the edge out to twice the edge's radius, where it stands at least half
/// a grain above the old surface and the surface falls by half a grain outside it (else the
/// edge is the rim). None: no crater (the floor less than a grain below the surface), no edge
/// inside the profile, or a surface that rises from the edge and does not fall again (the
/// crater reaches the wall).
pub fn rim(profile: &[(f64, f64)], surface: f64, grain: f64) -> Option<Rim> {
    let inner = &profile[..profile.len().div_ceil(2)];
    let (k_floor, floor) = inner
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .map(|(k, p)| (k, p.1))?;
    if floor > surface - grain {
        return None;
    }
    let k_edge = (k_floor + 1..profile.len()).find(|&k| profile[k].1 >= surface)?;
    let (a, b) = (profile[k_edge - 1], profile[k_edge]);
    let edge = a.0 + (b.0 - a.0) * (surface - a.1) / (b.1 - a.1);
    let (k_top, top_h) = profile[k_edge..]
        .iter()
        .enumerate()
        .take_while(|(_, p)| p.0 <= 2.0 * edge)
        .fold((usize::MAX, surface), |m, (k, p)| {
            if p.1 > m.1 { (k_edge + k, p.1) } else { m }
        });
    let raised = top_h >= surface + 0.5 * grain;
    // A rim falls again outside it (by half a grain): a surface still rising at the window's
    // end or at the wall (grains thrown against it) has no rim inside the profile.
    if raised
        && !profile[k_top + 1..]
            .iter()
            .any(|p| p.1 < top_h - 0.5 * grain)
    {
        return None;
    }
    let top_r = if raised { profile[k_top].0 } else { edge };
    Some(Rim {
        radius_m: top_r,
        height_m: if raised { top_h - surface } else { 0.0 },
        edge_m: edge,
        floor_depth_m: surface - floor,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bed surface of grains on a fine lattice, its height `h(r)` about the axis.
    fn surface_of(h: impl Fn(f64) -> f64, radius: f64, grain: f64) -> Vec<(DVec3, f64)> {
        let mut out = Vec::new();
        let n = (radius / (0.5 * grain)) as i64;
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * 0.5 * grain, j as f64 * 0.5 * grain);
                let r = x.hypot(y);
                if r < radius {
                    // A little grain-scale roughness, the same in no two sectors.
                    let rough = 0.1 * grain * (((i * 31 + j * 17).rem_euclid(7)) as f64 / 7.0);
                    out.push((DVec3::new(x, y, h(r) - 0.5 * grain + rough), 0.5 * grain));
                }
            }
        }
        out
    }

    /// A bowl 3 cm deep and 4 cm across its edge with a rim 4 mm high peaking at 2.6 cm, in
    /// a bed whose surface was at 8 cm: the rim is found within a bin, and its height and
    /// the floor's depth within the roughness.
    #[test]
    fn the_rim_of_a_synthetic_crater_is_found() {
        let (surface, grain) = (0.08, 0.002);
        let h = |r: f64| {
            let bowl = if r < 0.02 {
                -0.03 * (1.0 - (r / 0.02).powi(2))
            } else {
                0.0
            };
            let rim = 0.004 * (-((r - 0.026) / 0.004).powi(2)).exp();
            surface + bowl + rim
        };
        let p = profile(&surface_of(h, 0.09, grain), (0.0, 0.0), 0.0, grain, 0.09);
        let found = rim(&p, surface, grain).expect("a crater");
        assert!((found.radius_m - 0.026).abs() <= grain, "{found:?}");
        assert!((found.height_m - 0.004).abs() <= 0.5 * grain, "{found:?}");
        assert!((found.floor_depth_m - 0.03).abs() <= grain, "{found:?}");
        assert!(
            found.edge_m > 0.017 && found.edge_m < found.radius_m,
            "{found:?}"
        );
    }

    /// A flat bed has no crater; a dent without a raised rim has its edge as its rim; a
    /// crater whose surface rises to the wall, or that reaches it, has no rim inside.
    #[test]
    fn no_crater_no_rim_and_a_rimless_dent() {
        let (surface, grain) = (0.05, 0.002);
        let flat = profile(
            &surface_of(|_| surface, 0.09, grain),
            (0.0, 0.0),
            0.0,
            grain,
            0.09,
        );
        assert_eq!(rim(&flat, surface, grain), None);
        let dent = |r: f64| {
            surface
                - if r < 0.03 {
                    0.01 * (1.0 - r / 0.03)
                } else {
                    0.0
                }
        };
        let p = profile(&surface_of(dent, 0.09, grain), (0.0, 0.0), 0.0, grain, 0.09);
        let d = rim(&p, surface, grain).expect("a dent");
        assert_eq!(d.height_m, 0.0);
        assert_eq!(d.radius_m, d.edge_m);
        assert!((d.edge_m - 0.03).abs() <= 2.0 * grain, "{d:?}");
        // Rising to the wall (grains thrown against it): no rim inside.
        let to_wall = |r: f64| {
            surface
                - if r < 0.03 {
                    0.01 * (1.0 - r / 0.03)
                } else {
                    -0.1 * (r - 0.03)
                }
        };
        let p = profile(
            &surface_of(to_wall, 0.09, grain),
            (0.0, 0.0),
            0.0,
            grain,
            0.09,
        );
        assert_eq!(rim(&p, surface, grain), None);
        let wide = |r: f64| surface - 0.01 * (1.0 - r / 0.2);
        let p = profile(&surface_of(wide, 0.09, grain), (0.0, 0.0), 0.0, grain, 0.09);
        assert_eq!(rim(&p, surface, grain), None);
    }
}
