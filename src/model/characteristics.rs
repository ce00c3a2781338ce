//! Characteristics of a unit at its static position (DESIGN §3.1): linearised stiffness,
//! natural frequencies, critical damping, damping ratio, the sanity figures of the default set,
//! the dt stability bound, and the curves of the paper's Figs. 3, 5 and 6.

use crate::model::hsu::{
    damper_force_n, kinematics, prepared_spring_force_n, static_travel_m, unit_force, HsuParams,
    NoEquilibrium,
};
use crate::study::spec::{Model, G_MPS2};

/// Travel rate at which the passive damping ratio is quoted, m/s (DESIGN §3.1).
pub const DAMPING_RATIO_RATE_MPS: f64 = 0.3;
/// Stop penetration at which the stop's tangent stiffness enters the stability bound, m.
pub const STOP_PENETRATION_FOR_BOUND_M: f64 = 0.025;
/// RK4's stability limit on the imaginary axis is |λ dt| ≤ 2.83; DESIGN §3.6 uses 2.8.
pub const RK4_STABILITY_LIMIT: f64 = 2.8;

/// The linearised unit and quarter-car at static equilibrium.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Linearised {
    pub travel_max_m: f64,
    pub static_travel_m: f64,
    pub static_travel_fraction: f64,
    pub static_gas_pressure_pa: f64,
    pub static_motion_ratio: f64,
    /// dF/dδ of the spring at static, N/m.
    pub wheel_rate_n_per_m: f64,
    /// Body (lower) and wheel-hop (upper) frequencies of the linearised 2-DOF quarter-car, Hz.
    pub body_frequency_hz: f64,
    pub wheel_hop_frequency_hz: f64,
    /// c_crit = 2 sqrt(k m_s), N s/m (the paper quotes about 20 000 N s/m).
    pub critical_damping_ns_per_m: f64,
    /// Equivalent linear damping F/δ̇ of the passive damper at 0.3 m/s in bump and rebound.
    pub bump_damping_ns_per_m: f64,
    pub rebound_damping_ns_per_m: f64,
    /// ζ of the mean of bump and rebound equivalent damping.
    pub damping_ratio: f64,
    /// Spring force at full bump over the static load.
    pub full_bump_force_ratio: f64,
    /// V at full bump over V_0.
    pub bump_volume_fraction: f64,
    /// Largest stable step, 2.8/|λ|_max, s.
    pub max_stable_dt_s: f64,
    /// The in-plane model's static travel of every station, front first, m (empty for the
    /// quarter-car); the unit linearised above is the front station's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub station_static_travel_m: Vec<f64>,
}

/// Largest |λ| of m s² + c s + k = 0, rad/s.
pub fn mode_speed_rad_per_s(mass_kg: f64, damping_ns_per_m: f64, stiffness_n_per_m: f64) -> f64 {
    let a = damping_ns_per_m / (2.0 * mass_kg);
    let w2 = stiffness_n_per_m / mass_kg;
    if a * a >= w2 {
        a + (a * a - w2).sqrt()
    } else {
        w2.sqrt()
    }
}

/// Linearises the design at its static position (f64).
pub fn linearise(m: &Model) -> Result<Linearised, NoEquilibrium> {
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let ms = m.vehicle.sprung_mass_kg;
    let mu = m.vehicle.unsprung_mass_kg;
    let kt = m.vehicle.contact_stiffness_n_per_m;
    let load_n = ms * G_MPS2;
    let d0 = static_travel_m(&hsu, load_n)?;
    let force = |d: f64| prepared_spring_force_n(&hsu, d, &kinematics(&hsu, d)).0;
    let h = 1e-6;
    let k = (force(d0 + h) - force(d0 - h)) / (2.0 * h);
    // Eigenfrequencies of M⁻¹K with K = [[k, −k], [−k, k + k_t]].
    let (a, b, c) = (k / ms, k / mu, (k + kt) / mu);
    let tr = a + c;
    let det = a * c - (k / ms) * b;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    let w_lo = (tr / 2.0 - disc).sqrt();
    let w_hi = (tr / 2.0 + disc).sqrt();
    let kin0 = kinematics(&hsu, d0);
    let u = m.control.u_passive;
    let v = DAMPING_RATIO_RATE_MPS;
    let c_bump = damper_force_n(&hsu, v, &kin0, u).0.abs() / v;
    let c_rebound = damper_force_n(&hsu, -v, &kin0, u).0.abs() / v;
    let c_crit = 2.0 * (k * ms).sqrt();
    let kin_b = kinematics(&hsu, hsu.travel_max_m);
    // Stiffest mode: the wheel on its contact with the bump stop engaged.
    let e = STOP_PENETRATION_FOR_BOUND_M;
    let s = &m.suspension.stops;
    let k_stop = s.bump_stiffness_n_per_m.max(s.rebound_stiffness_n_per_m)
        + 3.0 * s.bump_cubic_n_per_m3.max(s.rebound_cubic_n_per_m3) * e * e;
    let k_bump = (force(hsu.travel_max_m) - force(hsu.travel_max_m - h)) / h;
    let c_wheel = m.vehicle.contact_damping_ns_per_m
        + s.damping_ns_per_m
        + m.suspension.friction.seal_force_n / m.suspension.friction.velocity_scale_mps;
    let mut lambda_max = mode_speed_rad_per_s(mu, c_wheel, kt + k_bump.max(k) + k_stop).max(w_hi);
    if m.control.actuator == crate::study::spec::Actuator::PidValve {
        lambda_max = lambda_max.max(1.0 / m.control.pid.valve_time_constant_s);
    }
    Ok(Linearised {
        travel_max_m: hsu.travel_max_m,
        static_travel_m: d0,
        static_travel_fraction: d0 / hsu.travel_max_m,
        static_gas_pressure_pa: crate::model::hsu::prepared_gas_pressure_pa(
            &hsu,
            kin0.piston_compression_m,
        ),
        static_motion_ratio: kin0.motion_ratio,
        wheel_rate_n_per_m: k,
        body_frequency_hz: w_lo / (2.0 * std::f64::consts::PI),
        wheel_hop_frequency_hz: w_hi / (2.0 * std::f64::consts::PI),
        critical_damping_ns_per_m: c_crit,
        bump_damping_ns_per_m: c_bump,
        rebound_damping_ns_per_m: c_rebound,
        damping_ratio: 0.5 * (c_bump + c_rebound) / c_crit,
        full_bump_force_ratio: force(hsu.travel_max_m) / load_n,
        bump_volume_fraction: 1.0
            - hsu.piston_area_m2 * kin_b.piston_compression_m / hsu.gas_volume_m3,
        max_stable_dt_s: RK4_STABILITY_LIMIT / lambda_max,
        station_static_travel_m: Vec::new(),
    })
}

/// Wheel-rig test (paper Fig. 6): wheel held at δ(t) = mean + A sin 2πft with the hull fixed;
/// returns (t, δ, δ̇, force on the fixed end, Δp) over one period sampled `n` times, starting at
/// the bottom of the stroke.
pub fn rig_test(
    m: &Model,
    mean_m: f64,
    amplitude_m: f64,
    frequency_hz: f64,
    n: usize,
) -> Vec<[f64; 5]> {
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let w = 2.0 * std::f64::consts::PI * frequency_hz;
    (0..=n)
        .map(|i| {
            let t = i as f64 / (n as f64 * frequency_hz);
            let phase = w * t - std::f64::consts::FRAC_PI_2;
            let d = mean_m + amplitude_m * phase.sin();
            let rate = amplitude_m * w * phase.cos();
            let f = unit_force(&hsu, d, rate, m.control.u_passive);
            [t, d, rate, f.total_n, f.damper_dp_pa]
        })
        .collect()
}

/// Wheel travel at which the relief valve first cracks on the bump stroke of a rig test, m.
pub fn relief_crack_travel_m(
    m: &Model,
    mean_m: f64,
    amplitude_m: f64,
    frequency_hz: f64,
) -> Option<f64> {
    let crack = m.suspension.damper.relief_crack_pa;
    rig_test(m, mean_m, amplitude_m, frequency_hz, 20_000)
        .into_iter()
        .find(|r| r[2] > 0.0 && r[4] >= crack)
        .map(|r| r[1])
}
