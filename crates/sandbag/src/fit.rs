//! The least-squares line: the one fit every layer uses (a heap's flank in `run::heap`, the
//! studies' trends and broken lines in `study::analysis`), kept below both.

use serde::Serialize;

/// y = slope x + intercept by least squares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fit {
    pub slope: f64,
    pub intercept: f64,
    pub r2: f64,
    pub n: usize,
}

pub fn linear_fit(pts: &[(f64, f64)]) -> Option<Fit> {
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = pts
        .iter()
        .map(|p| (p.1 - slope * p.0 - intercept).powi(2))
        .sum();
    Some(Fit {
        slope,
        intercept,
        r2: if syy > 0.0 { 1.0 - sse / syy } else { 1.0 },
        n,
    })
}

impl Fit {
    pub(crate) fn sse(&self, pts: &[(f64, f64)]) -> f64 {
        pts.iter()
            .map(|p| (p.1 - self.slope * p.0 - self.intercept).powi(2))
            .sum()
    }
}
