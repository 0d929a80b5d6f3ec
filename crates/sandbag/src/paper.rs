//! The results Ji, Fan & Liang (2016) report, in one place: the report compares with these and
//! the tests check against them. Lengths in the fits are in cm and times in ms, as the paper
//! writes them.

/// Fig. 4: the peak bottom force of the bare plate (N).
pub const P0_N: f64 = 13_460.0;
/// Fig. 5: the largest bottom force of the H = 0.8 cm bed (N), and its buffer ratio.
pub const PEAK_0_8_CM_N: f64 = 6_730.0;
pub const LAMBDA_0_8_CM: f64 = 0.50;
/// Fig. 6b: the critical thickness (m), and the buffer ratio beyond it.
pub const H_C_M: f64 = 0.020;
pub const LAMBDA_BEYOND_H_C: f64 = 0.84;
/// Fig. 6a: the thickness at which the two peaks are equal (m).
pub const EQUAL_PEAKS_H_M: f64 = 0.0175;
/// Fig. 7a: dS = slope H + intercept (cm against cm).
pub const DS_FIT: (f64, f64) = (0.91, -0.32);
/// Fig. 7b: dt = slope H + intercept (ms against cm) below and above the break (cm; the
/// paper misprints it as 0.35 cm).
pub const DT_FIT_BELOW: (f64, f64) = (5.43, -4.65);
pub const DT_FIT_ABOVE: (f64, f64) = (10.36, -21.61);
pub const DT_BREAK_CM: f64 = 3.5;
/// §3.1: the projectile reaches the plate for H up to 6 cm and stops inside the 8 cm bed (m).
pub const REACHES_PLATE_UP_TO_M: f64 = 0.06;
pub const STOPS_INSIDE_AT_M: f64 = 0.08;
/// Fig. 13, H = 7 cm: the projectile at the surface (s since release), and the bottom-force
/// peak 1.4 ms later (55.8 to 57.2 ms).
pub const SURFACE_AT_7_CM_S: f64 = 55.8e-3;
pub const STRESS_PEAK_DELAY_7_CM_S: f64 = 1.4e-3;
/// Figs. 11-12: the packing fractions studied.
pub const C0_RANGE: (f64, f64) = (0.54, 0.61);
