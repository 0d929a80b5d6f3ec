//! The early stage of an impact read from a run's samples: when the stress wave reaches the
//! plate, and the first peak of the force on the projectile (Krizou & Clark's "early-stage
//! force").

use crate::run::drop::Sample;

/// The stage read: the first 3 ms after the first contact (the stiffness study's early runs
/// last this long; on the 8 cm bed the front reaches the plate in 0.3-2.3 ms).
pub const WINDOW_S: f64 = 3e-3;
/// The front has reached the plate when the bottom force has risen above the bed's weight
/// by this fraction of its largest rise within the window: the foot of the wave, not its
/// crest (which is the paper's P_b).
pub const FRONT_FRACTION: f64 = 0.1;
/// The bed's weight on the plate: the mean bottom force over this time before the first
/// contact.
const BASELINE_S: f64 = 2e-4;

/// The stress wave at the plate: when its foot arrives and when its first crest is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Front {
    /// From the first contact to the front's arrival (s), linear between the two samples it
    /// falls between.
    pub arrival_s: f64,
    /// The largest bottom force of the window (N) and its time after the first contact (s).
    pub crest_n: f64,
    pub crest_s: f64,
}

/// The front at the plate after the first contact `t0`, within the window and before the
/// projectile's lowest point comes within `reach` of the plate (the study's P_b rule: a
/// thin bed's projectile reaches the plate within the window); None without samples before
/// the contact, with no rise, or with a rise under 1 % of the bed's weight (a bare plate has
/// no front).
pub fn front(samples: &[Sample], t0: f64, reach: f64) -> Option<Front> {
    let before: Vec<f64> = samples
        .iter()
        .filter(|s| s.time_s < t0 && s.time_s >= t0 - BASELINE_S)
        .map(|s| s.bottom_force_n)
        .collect();
    if before.is_empty() {
        return None;
    }
    let base = before.iter().sum::<f64>() / before.len() as f64;
    let after: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.time_s >= t0 && s.time_s <= t0 + WINDOW_S)
        .take_while(|s| !(s.projectile_bottom_m < reach))
        .collect();
    // The first of equal maxima: a crest held flat is where it began.
    let crest = after.iter().copied().reduce(|a, b| {
        if b.bottom_force_n > a.bottom_force_n {
            b
        } else {
            a
        }
    })?;
    let rise = crest.bottom_force_n - base;
    if !(rise > 0.01 * base.abs()) || !(base > 0.0) {
        return None;
    }
    let level = base + FRONT_FRACTION * rise;
    let mut prev = (t0, base);
    for s in after {
        if s.bottom_force_n >= level {
            let f = (level - prev.1) / (s.bottom_force_n - prev.1);
            return Some(Front {
                arrival_s: prev.0 + f.clamp(0.0, 1.0) * (s.time_s - prev.0) - t0,
                crest_n: crest.bottom_force_n,
                crest_s: crest.time_s - t0,
            });
        }
        prev = (s.time_s, s.bottom_force_n);
    }
    None
}

/// The first peak of the grains' force on the projectile: m (dv/dt + g) upward, dv/dt by
/// the central difference over two sample intervals of the projectile's velocity (the
/// momentum it lost, not the per-interval maxima of `projectile_force_N`: with a projectile
/// 11 grains across the instantaneous force is a train of single collisions), its largest
/// value until `horizon` after the first contact `t0` (the study: the time to travel one
/// grain diameter, d / v0, at most the window). Returns (force N, time since contact s).
pub fn early_force(
    samples: &[Sample],
    t0: f64,
    mass: f64,
    gravity: f64,
    horizon: f64,
) -> Option<(f64, f64)> {
    let i0 = samples.iter().position(|s| s.time_s >= t0)?.max(1);
    let end = t0 + horizon.min(WINDOW_S);
    let mut best: Option<(f64, f64)> = None;
    for i in i0..samples.len().saturating_sub(1) {
        if samples[i].time_s > end {
            break;
        }
        let (a, b) = (&samples[i - 1], &samples[i + 1]);
        let dt = b.time_s - a.time_s;
        if !(dt > 0.0) {
            continue;
        }
        let f = mass * ((b.projectile_vz_m_s - a.projectile_vz_m_s) / dt + gravity);
        if best.is_none_or(|x| f > x.0) {
            best = Some((f, samples[i].time_s - t0));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, bottom: f64, vz: f64) -> Sample {
        Sample {
            time_s: t,
            bottom_force_n: bottom,
            projectile_force_n: 0.0,
            projectile_z_m: 0.0,
            projectile_vz_m_s: vz,
            kinetic_energy_j: 0.0,
            container_force_n: f64::NAN,
            projectile_bottom_m: f64::NAN,
            projectile_orientation: [f64::NAN; 4],
            projectile_omega_rad_s: [f64::NAN; 3],
            energy: None,
        }
    }

    /// A bed of weight 30 N hit at t0 = 1 ms; the bottom force steps up linearly from
    /// t0 + 0.5 ms to 130 N at t0 + 1.5 ms: 10 % of the rise (40 N) is reached at t0 + 0.6 ms.
    #[test]
    fn the_front_is_the_foot_of_the_rise() {
        let t0 = 1e-3;
        let s: Vec<Sample> = (0..400)
            .map(|k| {
                let t = k as f64 * 1e-5;
                let x = ((t - t0 - 5e-4) / 1e-3).clamp(0.0, 1.0);
                sample(t, 30.0 + 100.0 * x, -1.0)
            })
            .collect();
        let f = front(&s, t0, 0.005).unwrap();
        assert!((f.arrival_s - 6e-4).abs() < 1e-9, "{f:?}");
        assert!(
            (f.crest_n - 130.0).abs() < 1e-9 && (f.crest_s - 1.5e-3).abs() < 1.1e-5,
            "{f:?}"
        );
        // The projectile at the plate from t0 + 1 ms: the crest is read before it.
        let mut near = s.clone();
        for x in near.iter_mut().filter(|x| x.time_s >= t0 + 1e-3) {
            x.projectile_bottom_m = 0.001;
        }
        let f = front(&near, t0, 0.005).unwrap();
        assert!(f.crest_s < 1e-3 && f.crest_n < 81.0, "{f:?}");
        // No bed (a bare plate's zero force before contact): no front.
        let bare: Vec<Sample> = s.iter().map(|x| sample(x.time_s, 0.0, -1.0)).collect();
        assert_eq!(front(&bare, t0, 0.005), None);
    }

    /// A projectile of 0.3 kg in free fall until t0, then decelerated by a force
    /// F(t) = 40 N sin(pi t / 0.2 ms) for 0.2 ms, then by 5 N: the peak is 40 N at 0.1 ms.
    #[test]
    fn the_early_force_is_the_first_peak_of_the_momentum_lost() {
        let (m, g, t0, dt) = (0.3, 9.81, 1e-3, 1e-6);
        let mut v = -1.0;
        let mut s = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * dt;
            let f = if t < t0 {
                0.0
            } else if t < t0 + 2e-4 {
                40.0 * (std::f64::consts::PI * (t - t0) / 2e-4).sin()
            } else {
                5.0
            };
            v += (f / m - g) * dt;
            s.push(sample(t + dt, 0.0, v));
        }
        let (f, t) = early_force(&s, t0, m, g, 1e-3).unwrap();
        assert!((f - 40.0).abs() < 0.1, "{f}");
        assert!((t - 1e-4).abs() < 3e-6, "{t}");
    }
}
