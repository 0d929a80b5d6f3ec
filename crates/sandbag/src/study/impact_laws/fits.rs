//! The fits of the impact-laws study: Uehara et al.'s depth for a drop, Katsuragi & Durian's
//! stopping force from a projectile's deceleration, and power-law exponents by least squares
//! of the logarithms.

use super::UEHARA_PREFACTOR;

/// d1 and k from the samples of the penetration: windows of the deceleration, then the
/// least squares of m (g - dv/dt) = (m v^2) / d1 + k z without intercept.
pub fn stopping_force_fit(
    samples: &[(f64, f64, f64)],
    mass: f64,
    g: f64,
) -> (Option<f64>, Option<f64>) {
    // (time, downward speed, depth) from contact to the stop.
    let n = samples.len();
    let w = (n / 20).max(5);
    if n < 2 * w {
        return (None, None);
    }
    let (mut s11, mut s12, mut s22, mut s1y, mut s2y) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut i = 0;
    while i + w < n {
        let (a, b) = (samples[i], samples[i + w]);
        let dvdt = (b.1 - a.1) / (b.0 - a.0);
        let win = &samples[i..=i + w];
        let v2 = win.iter().map(|s| s.1 * s.1).sum::<f64>() / win.len() as f64;
        let z = win.iter().map(|s| s.2).sum::<f64>() / win.len() as f64;
        let y = mass * (g - dvdt);
        let (x1, x2) = (mass * v2, z);
        s11 += x1 * x1;
        s12 += x1 * x2;
        s22 += x2 * x2;
        s1y += x1 * y;
        s2y += x2 * y;
        i += w;
    }
    let det = s11 * s22 - s12 * s12;
    if det.abs() <= f64::EPSILON * s11 * s22 {
        return (None, None);
    }
    let c1 = (s1y * s22 - s2y * s12) / det;
    let c2 = (s11 * s2y - s12 * s1y) / det;
    ((c1 > 0.0).then(|| 1.0 / c1), (c2 > 0.0).then_some(c2))
}

/// Uehara et al.'s depth (m) for a free fall of `h` (m).
pub fn uehara_depth(mu: f64, rho_p: f64, rho_g: f64, diameter: f64, h: f64) -> f64 {
    let c = UEHARA_PREFACTOR / mu * (rho_p / rho_g).sqrt() * diameter.powf(2.0 / 3.0);
    let mut d = c * h.max(1e-9).cbrt();
    for _ in 0..200 {
        d = c * (h + d).cbrt();
    }
    d
}

/// Least squares of y on an intercept and the columns `x` (each row one observation).
/// Returns the coefficients (intercept first), or None when the design is singular.
pub fn least_squares(x: &[Vec<f64>], y: &[f64]) -> Option<Vec<f64>> {
    let p = x.first()?.len() + 1;
    if y.len() < p {
        return None;
    }
    let mut a = vec![vec![0.0; p + 1]; p];
    for (row, &yi) in x.iter().zip(y) {
        let r: Vec<f64> = std::iter::once(1.0).chain(row.iter().copied()).collect();
        for i in 0..p {
            for j in 0..p {
                a[i][j] += r[i] * r[j];
            }
            a[i][p] += r[i] * yi;
        }
    }
    // Gauss-Jordan with partial pivoting.
    for c in 0..p {
        let piv = (c..p).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-12 * a[c][c].abs().max(1e-300) || a[piv][c] == 0.0 {
            return None;
        }
        a.swap(c, piv);
        for i in 0..p {
            if i != c {
                let f = a[i][c] / a[c][c];
                for j in c..=p {
                    a[i][j] -= f * a[c][j];
                }
            }
        }
    }
    Some((0..p).map(|i| a[i][p] / a[i][i]).collect())
}

/// Power-law exponents of `y` against the factors `x` (all positive) by least squares of the
/// logarithms, on the factors that vary (others None).
pub fn power_exponents(x: &[Vec<f64>], y: &[f64]) -> Vec<Option<f64>> {
    let k = x.first().map_or(0, Vec::len);
    let varies: Vec<bool> = (0..k)
        .map(|j| {
            let v: Vec<f64> = x.iter().map(|r| r[j].ln()).collect();
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &b| {
                (a.0.min(b), a.1.max(b))
            });
            hi - lo > 1e-6
        })
        .collect();
    let cols: Vec<usize> = (0..k).filter(|&j| varies[j]).collect();
    let lx: Vec<Vec<f64>> = x
        .iter()
        .map(|r| cols.iter().map(|&j| r[j].ln()).collect())
        .collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let mut out = vec![None; k];
    if cols.is_empty() || y.iter().any(|v| !(*v > 0.0)) {
        return out;
    }
    if let Some(c) = least_squares(&lx, &ly) {
        for (n, &j) in cols.iter().enumerate() {
            out[j] = Some(c[n + 1]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::impact_laws::LAW_EXPONENTS;

    #[test]
    fn exponents_of_a_known_power_law_are_recovered() {
        // d = 0.05 H^(1/3) rho^(1/2) D^(2/3), with 1 % multiplicative noise.
        let mut x = Vec::new();
        let mut y = Vec::new();
        let mut noise = 0.0f64;
        for &h in &[0.02f64, 0.1, 0.5, 1.5] {
            for &rho in &[2500.0f64, 4584.0, 7800.0] {
                for &d in &[0.025f64, 0.035, 0.05] {
                    noise = (noise * 7.3 + 0.37).fract();
                    x.push(vec![h, rho, d]);
                    y.push(
                        0.05 * h.cbrt()
                            * f64::sqrt(rho)
                            * f64::powf(d, 2.0 / 3.0)
                            * (1.0 + 0.01 * (noise - 0.5)),
                    );
                }
            }
        }
        let e = power_exponents(&x, &y);
        for (k, want) in LAW_EXPONENTS.iter().enumerate() {
            assert!((e[k].unwrap() - want).abs() < 0.01, "{k}: {:?}", e[k]);
        }
        // A factor that does not vary gets no exponent.
        let x1: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0], 1000.0]).collect();
        let e1 = power_exponents(&x1, &y[..]);
        assert!(e1[1].is_none() && e1[0].is_some());
    }

    #[test]
    fn the_stopping_force_fit_recovers_d1_and_k() {
        // Integrate m dv/dt = m g - m v^2 / d1 - k z from v0 = 3 m/s.
        let (m, g, d1, k) = (0.3, 9.81, 0.04, 600.0);
        let (mut t, mut v, mut z, dt) = (0.0, 3.0f64, 0.0, 1e-6);
        let mut track = Vec::new();
        let mut n = 0;
        while v > 0.0 {
            if n % 10 == 0 {
                track.push((t, v, z));
            }
            let a = g - v * v / d1 - k * z / m;
            v += a * dt;
            z += v * dt;
            t += dt;
            n += 1;
        }
        let (fd1, fk) = stopping_force_fit(&track, m, g);
        assert!((fd1.unwrap() / d1 - 1.0).abs() < 0.02, "{fd1:?}");
        assert!((fk.unwrap() / k - 1.0).abs() < 0.02, "{fk:?}");
    }

    #[test]
    fn the_law_depth_solves_its_own_equation() {
        let d = uehara_depth(0.4, 4584.0, 1570.0, 0.05, 1.574);
        let c = 0.14 / 0.4 * (4584.0f64 / 1570.0).sqrt() * 0.05f64.powf(2.0 / 3.0);
        assert!((d - c * (1.574 + d).cbrt()).abs() < 1e-12);
        // Deeper for a denser projectile, a higher drop, a lower friction.
        assert!(uehara_depth(0.4, 7800.0, 1570.0, 0.05, 1.574) > d);
        assert!(uehara_depth(0.4, 4584.0, 1570.0, 0.05, 2.0) > d);
        assert!(uehara_depth(0.3, 4584.0, 1570.0, 0.05, 1.574) > d);
    }
}
