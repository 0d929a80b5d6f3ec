//! `sandbag calibrate`: the damping A (paper eq. 1) that gives a grain pair a restitution, and
//! the collision it gives, simulated and in closed form.

use crate::setup::bed::BedSpec;
use dem::DVec3;
use dem::restitution::{calibrate_damping, collide_pair, pair_effective, restitution_closed_form};

/// A calibration: the damping found and what the collision at the calibration speed gives.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// The damping A (s) in the paper's convention F_n = K_n x^1.5 + A K_n x^0.5 dx/dt.
    pub damping_a_s: f64,
    /// The same in Brilliantov's convention, A' = A / 1.5 (s).
    pub damping_brilliantov_s: f64,
    /// The time step of eq. (6) for these grains (s).
    pub dt_s: f64,
    /// The restitution the engine gives the pair with that damping.
    pub restitution_simulated: f64,
    /// The Padé closed form of the restitution at the same speed.
    pub restitution_pade: f64,
    /// The collision's duration (s) and peak force (N).
    pub contact_time_s: f64,
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: f64,
}

/// The damping A giving the restitution `e` to a pair of the paper's grains of diameter `d`
/// (m) colliding at `v` (m/s), with the time step of eq. (6) at fraction `alpha`.
pub fn calibrate(e: f64, d: f64, v: f64, alpha: f64) -> crate::Result<Calibration> {
    let bad = |key: &str, value: f64, why: &str| {
        Err(crate::Error::Input(format!(
            "{key} = {value:?} is invalid: {why}"
        )))
    };
    if !(e > 0.0 && e < 1.0) {
        return bad("restitution", e, "must be between 0 and 1 (exclusive)");
    }
    if !(d > 0.0 && d < 1.0) {
        return bad("diameter", d, "must be between 0 and 1 m (exclusive)");
    }
    use crate::setup::scenario::{MAX_CALIBRATION_SPEED, MIN_CALIBRATION_SPEED};
    if !(MIN_CALIBRATION_SPEED..=MAX_CALIBRATION_SPEED).contains(&v) {
        // A collision lasts ~v^(-1/5): at 1e-300 m/s it would never end.
        return bad(
            "speed",
            v,
            &format!("must lie in [{MIN_CALIBRATION_SPEED}, {MAX_CALIBRATION_SPEED}] m/s"),
        );
    }
    if !(alpha > 0.0 && alpha <= 1.0) {
        return bad("alpha", alpha, "must be above 0 and at most 1");
    }
    let mut spec = BedSpec::paper(0.0);
    spec.alpha = alpha;
    spec.restitution = e;
    let dt = spec.dt()?;
    let cfg = dem::WorldConfig::new(
        spec.material,
        spec.shear_form,
        0.0,
        spec.friction,
        dt,
        spec.skin,
        DVec3::ZERO,
    );
    let a = calibrate_damping(&cfg, d, v, e)?;
    let c = collide_pair(
        &dem::WorldConfig {
            models: dem::SubModels::paper(a),
            ..cfg
        },
        0.5 * d,
        0.5 * d,
        v,
    )?;
    let law = dem::ContactLaw::between(
        &spec.material,
        &spec.material,
        spec.shear_form,
        a,
        spec.friction,
    )?;
    let (rs, ms) = pair_effective(&spec.material, d);
    Ok(Calibration {
        damping_a_s: a,
        damping_brilliantov_s: a / 1.5,
        dt_s: dt,
        restitution_simulated: c.restitution,
        restitution_pade: restitution_closed_form(&law, rs, ms, v).unwrap_or(f64::NAN),
        contact_time_s: c.contact_time,
        peak_force_n: c.peak_force,
    })
}
