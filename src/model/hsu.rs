//! The hydro-gas suspension unit (HSU) of one road wheel: trailing-arm + slider-crank
//! kinematics, polytropic gas spring, conductance-network damper with relief valve, stops and
//! seal friction (DESIGN §3.1, after Solomon & Padmanabhan 2011, §2). Travel δ is measured
//! from full rebound, positive in bump; forces are positive when they push the hull up.

use crate::real::{Mask, Real};
use crate::study::spec::{DamperKind, SpringKind, Suspension};

/// Orifice conductance g = C_d A sqrt(2/ρ), so that Q = g sqrt(Δp) (paper Eq. 5).
pub fn orifice_conductance(
    discharge_coefficient: f64,
    area_m2: f64,
    density_kg_per_m3: f64,
) -> f64 {
    discharge_coefficient * area_m2 * (2.0 / density_kg_per_m3).sqrt()
}

/// Conductances in series add as reciprocal squares: g = (1/g_a² + 1/g_b²)^(−1/2) (paper Eq. 6).
#[inline(always)]
pub fn series_conductance<R: Real>(g_a: R, g_b: R) -> R {
    R::ONE / (R::ONE / (g_a * g_a) + R::ONE / (g_b * g_b)).sqrt()
}

crate::shared_struct! {
    /// The unit's parameters in the engine's precision, with derived constants precomputed in f64.
    /// Laid out as the shaders' `HsuParams` (`shaders/hsu.wgsl`): 4-byte fields only, flags as u32.
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct HsuParams<R> {
        /// 1: the gas unit; 0: the linear test spring.
        pub spring_is_gas: u32,
        /// 1: the linear test dashpot; 0: the conductance network.
        pub damper_is_linear: u32,
        pub arm_length_m: R,
        /// 1/L_a, 1/m.
        pub inv_arm_length_per_m: R,
        pub sin_arm_rebound: R,
        /// cos β and sin β of the crank phase.
        pub cos_crank_phase: R,
        pub sin_crank_phase: R,
        pub crank_radius_m: R,
        pub rod_length_m: R,
        pub piston_offset_m: R,
        /// s(φ_r), piston position at full rebound, m.
        pub piston_position_rebound_m: R,
        /// δ_max = L_a (sin θ_b − sin θ_r), m.
        pub travel_max_m: R,
        pub piston_area_m2: R,
        pub precharge_pa: R,
        pub gas_volume_m3: R,
        pub polytropic_index: R,
        pub ambient_pressure_pa: R,
        pub linear_stiffness_n_per_m: R,
        pub linear_damping_ns_per_m: R,
        /// Conductances, m³/s/√Pa.
        pub g_bleed: R,
        pub g_bump: R,
        pub g_rebound: R,
        pub g_valve_min: R,
        pub g_valve_max: R,
        pub g_port: R,
        /// 1/g_port².
        pub inv_g_port_sq: R,
        pub g_relief_max: R,
        pub relief_crack_pa: R,
        pub relief_full_pa: R,
        /// sqrt(p_full) and 1/(p_full − p_crack).
        pub sqrt_relief_full_pa: R,
        pub inv_relief_span_per_pa: R,
        pub bump_stop_stiffness_n_per_m: R,
        pub bump_stop_cubic_n_per_m3: R,
        pub rebound_stop_stiffness_n_per_m: R,
        pub rebound_stop_cubic_n_per_m3: R,
        pub stop_damping_ns_per_m: R,
        pub seal_force_n: R,
        /// 1/v_ε, s/m.
        pub inv_friction_velocity_scale_s_per_m: R,
    } gather
}

impl<R: Real> HsuParams<R> {
    pub fn new(s: &Suspension) -> Self {
        let d = &s.damper;
        let g = |a: f64| {
            R::from_f64(orifice_conductance(
                d.discharge_coefficient,
                a,
                d.fluid_density_kg_per_m3,
            ))
        };
        let f = R::from_f64;
        let phi_r = s.arm_angle_rebound_rad + s.crank_phase_rad;
        let s_r = s.crank_radius_m * phi_r.cos()
            + (s.rod_length_m.powi(2)
                - (s.crank_radius_m * phi_r.sin() - s.piston_offset_m).powi(2))
            .sqrt();
        HsuParams {
            spring_is_gas: (s.spring == SpringKind::Gas) as u32,
            damper_is_linear: (d.model == DamperKind::Linear) as u32,
            arm_length_m: f(s.arm_length_m),
            inv_arm_length_per_m: f(1.0 / s.arm_length_m),
            sin_arm_rebound: f(s.arm_angle_rebound_rad.sin()),
            cos_crank_phase: f(s.crank_phase_rad.cos()),
            sin_crank_phase: f(s.crank_phase_rad.sin()),
            crank_radius_m: f(s.crank_radius_m),
            rod_length_m: f(s.rod_length_m),
            piston_offset_m: f(s.piston_offset_m),
            piston_position_rebound_m: f(s_r),
            travel_max_m: f(
                s.arm_length_m * (s.arm_angle_bump_rad.sin() - s.arm_angle_rebound_rad.sin())
            ),
            piston_area_m2: f(s.piston_area_m2),
            precharge_pa: f(s.precharge_pa),
            gas_volume_m3: f(s.gas_volume_m3),
            polytropic_index: f(s.polytropic_index),
            ambient_pressure_pa: f(s.ambient_pressure_pa),
            linear_stiffness_n_per_m: f(s.linear_stiffness_n_per_m),
            linear_damping_ns_per_m: f(d.linear_ns_per_m),
            g_bleed: g(d.bleed_area_m2),
            g_bump: g(d.bump_area_m2),
            g_rebound: g(d.rebound_area_m2),
            g_valve_min: g(d.valve_area_min_m2),
            g_valve_max: g(d.valve_area_max_m2),
            g_port: g(d.port_area_m2),
            inv_g_port_sq: f(1.0
                / orifice_conductance(
                    d.discharge_coefficient,
                    d.port_area_m2,
                    d.fluid_density_kg_per_m3,
                )
                .powi(2)),
            g_relief_max: g(d.relief_area_m2),
            relief_crack_pa: f(d.relief_crack_pa),
            relief_full_pa: f(d.relief_full_pa),
            sqrt_relief_full_pa: f(d.relief_full_pa.sqrt()),
            inv_relief_span_per_pa: f(1.0 / (d.relief_full_pa - d.relief_crack_pa)),
            bump_stop_stiffness_n_per_m: f(s.stops.bump_stiffness_n_per_m),
            bump_stop_cubic_n_per_m3: f(s.stops.bump_cubic_n_per_m3),
            rebound_stop_stiffness_n_per_m: f(s.stops.rebound_stiffness_n_per_m),
            rebound_stop_cubic_n_per_m3: f(s.stops.rebound_cubic_n_per_m3),
            stop_damping_ns_per_m: f(s.stops.damping_ns_per_m),
            seal_force_n: f(s.friction.seal_force_n),
            inv_friction_velocity_scale_s_per_m: f(1.0 / s.friction.velocity_scale_mps),
        }
    }
}

/// Slider-crank piston position s(φ) = r cos φ + sqrt(l² − (r sin φ − e)²) (paper Eq. 1–3) and
/// its slope ds/dφ = −r sin φ − (r sin φ − e) r cos φ / sqrt(l² − (r sin φ − e)²), from sin φ, cos φ.
#[inline(always)]
pub fn piston_position_m<R: Real>(p: &HsuParams<R>, sin_phi: R, cos_phi: R) -> (R, R) {
    let h = p.crank_radius_m * sin_phi - p.piston_offset_m;
    let root = (p.rod_length_m * p.rod_length_m - h * h).sqrt();
    let position_m = p.crank_radius_m * cos_phi + root;
    let slope_m = -p.crank_radius_m * sin_phi - h * p.crank_radius_m * cos_phi / root;
    (position_m, slope_m)
}

/// Piston compression and motion ratio at a wheel travel.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<R> {
    /// x_p = s(φ_r) − s(φ), m.
    pub piston_compression_m: R,
    /// R = dx_p/dδ = −s'(φ) / (L_a cos θ).
    pub motion_ratio: R,
}

/// Kinematics at travel δ: sin θ = δ/L_a + sin θ_r, cos θ = sqrt(1 − sin²θ) (|θ| < π/2), and
/// φ = θ + β by the angle-sum identities, so no trigonometric call is needed. Beyond [0, δ_max]
/// (on a stop) the piston is extrapolated linearly with the end motion ratio, so forces stay
/// continuous.
#[inline(always)]
pub fn kinematics<R: Real>(p: &HsuParams<R>, travel_m: R) -> Kinematics<R> {
    let travel_in = travel_m.clamp(R::ZERO, p.travel_max_m);
    let sin_theta = (travel_in * p.inv_arm_length_per_m + p.sin_arm_rebound).clamp(-R::ONE, R::ONE);
    let cos_theta = (R::ONE - sin_theta * sin_theta).sqrt();
    let sin_phi = sin_theta * p.cos_crank_phase + cos_theta * p.sin_crank_phase;
    let cos_phi = cos_theta * p.cos_crank_phase - sin_theta * p.sin_crank_phase;
    let (position_m, slope_m) = piston_position_m(p, sin_phi, cos_phi);
    let motion_ratio = -slope_m / (p.arm_length_m * cos_theta);
    let piston_compression_m =
        p.piston_position_rebound_m - position_m + motion_ratio * (travel_m - travel_in);
    Kinematics {
        piston_compression_m,
        motion_ratio,
    }
}

/// Polytropic gas pressure p = p_0 (V_0 / V)^n with V = V_0 − A_p x_p, Pa.
#[inline(always)]
pub fn gas_pressure_pa<R: Real>(p: &HsuParams<R>, piston_compression_m: R) -> R {
    gas_pressure_with(p, piston_compression_m, R::model_pow)
}

/// [`gas_pressure_pa`] with x^n computed by `pow`.
#[inline(always)]
fn gas_pressure_with<R: Real>(
    p: &HsuParams<R>,
    piston_compression_m: R,
    pow: impl Fn(R, R) -> R,
) -> R {
    let volume_m3 = p.gas_volume_m3 - p.piston_area_m2 * piston_compression_m;
    p.precharge_pa * pow(p.gas_volume_m3 / volume_m3, p.polytropic_index)
}

/// Spring force at the wheel: (p − p_atm) A_p R for the gas unit (virtual work), or k δ for the
/// linear test spring (free at full rebound). Returns (force N, gas pressure Pa).
#[inline(always)]
pub fn spring_force_n<R: Real>(p: &HsuParams<R>, travel_m: R, kin: &Kinematics<R>) -> (R, R) {
    spring_force_with(p, travel_m, kin, R::model_pow)
}

/// [`spring_force_n`] in f64 with libm's pow (correctly rounded to within an ulp): the
/// arithmetic of a design's preparation — its static equilibrium, linearisation and modes — which
/// every run starts from whatever its own precision, so that a prepared design does not depend
/// on the runs' arithmetic.
pub fn prepared_spring_force_n(
    p: &HsuParams<f64>,
    travel_m: f64,
    kin: &Kinematics<f64>,
) -> (f64, f64) {
    spring_force_with(p, travel_m, kin, f64::powf)
}

/// The static gas pressure at a piston compression, in the preparation's arithmetic
/// ([`prepared_spring_force_n`]), Pa.
pub fn prepared_gas_pressure_pa(p: &HsuParams<f64>, piston_compression_m: f64) -> f64 {
    gas_pressure_with(p, piston_compression_m, f64::powf)
}

/// [`spring_force_n`] with x^n computed by `pow`.
#[inline(always)]
fn spring_force_with<R: Real>(
    p: &HsuParams<R>,
    travel_m: R,
    kin: &Kinematics<R>,
    pow: impl Fn(R, R) -> R,
) -> (R, R) {
    if p.spring_is_gas != 0 {
        let pressure_pa = gas_pressure_with(p, kin.piston_compression_m, pow);
        (
            (pressure_pa - p.ambient_pressure_pa) * p.piston_area_m2 * kin.motion_ratio,
            pressure_pa,
        )
    } else {
        (p.linear_stiffness_n_per_m * travel_m, R::ZERO)
    }
}

/// Effective damper conductance at flow Q and valve opening u: the bleed, the check-valved bump
/// (Q > 0) or rebound (Q < 0) passage and the variable orifice
/// g_v(u) = g_v,min + u (g_v,max − g_v,min) in parallel, then in series with the port.
#[inline(always)]
pub fn damper_conductance<R: Real>(p: &HsuParams<R>, flow_m3ps: R, valve_opening: R) -> R {
    let g_check = R::select(flow_m3ps.gt(R::ZERO), p.g_bump, p.g_rebound);
    let g_valve = p.g_valve_min + valve_opening * (p.g_valve_max - p.g_valve_min);
    let g_parallel = p.g_bleed + g_check + g_valve;
    // series_conductance(g_parallel, g_port), as g / sqrt(1 + g²/g_port²): one division.
    g_parallel / (R::ONE + g_parallel * g_parallel * p.inv_g_port_sq).sqrt()
}

/// Relief-valve conductance g_rv(Δp) = g_rv,max clamp((Δp − p_crack)/(p_full − p_crack), 0, 1).
#[inline(always)]
pub fn relief_conductance<R: Real>(p: &HsuParams<R>, dp_pa: R) -> R {
    p.g_relief_max * ((dp_pa - p.relief_crack_pa) * p.inv_relief_span_per_pa).clamp(R::ZERO, R::ONE)
}

/// Newton iterations on the relief valve's opening range; the iteration is monotone from above
/// (h is increasing and convex there), so this fixed count gives full precision in f64.
pub const RELIEF_NEWTON_ITERATIONS: u32 = 8;

/// Pressure drop Δp ≥ 0 solving (g_eff + g_rv(Δp)) sqrt(Δp) = |Q|.
///
/// Closed at Δp ≤ p_crack: Δp = Q²/g_eff². Fully open at Δp ≥ p_full: Δp = Q²/(g_eff + g_rv,max)².
/// Between them y = sqrt(Δp) is the root of h(y) = k y³ + (g_eff − k p_crack) y − |Q| with
/// k = g_rv,max/(p_full − p_crack); h is increasing and convex on the bracket, so Newton from the
/// bracket's upper end converges monotonically, with a fixed iteration count on CPU and GPU.
#[inline(always)]
pub fn damper_pressure_drop_pa<R: Real>(p: &HsuParams<R>, flow_m3ps: R, g_eff: R) -> R {
    let q = flow_m3ps.abs();
    let y_closed = q / g_eff;
    let closed = (y_closed * y_closed).le(p.relief_crack_pa);
    let y_open = q / (g_eff + p.g_relief_max);
    let open = (y_open * y_open).ge(p.relief_full_pa);
    let opening = !(closed | open);
    let mut y = y_closed.min(p.sqrt_relief_full_pa);
    if opening.any() {
        let k = p.g_relief_max * p.inv_relief_span_per_pa;
        let b = g_eff - k * p.relief_crack_pa;
        for _ in 0..RELIEF_NEWTON_ITERATIONS {
            let h = k * y * y * y + b * y - q;
            let dh = R::from_f64(3.0) * k * y * y + b;
            y = y - h / dh;
        }
    }
    let y = R::select(closed, y_closed, R::select(open, y_open, y));
    y * y
}

/// Damper force at the wheel F_d = sign(Q) Δp A_p R with Q = A_p R δ̇ (paper §2.1), or c δ̇ for
/// the linear test dashpot. Returns (force N, pressure drop Pa).
#[inline(always)]
pub fn damper_force_n<R: Real>(
    p: &HsuParams<R>,
    travel_rate_mps: R,
    kin: &Kinematics<R>,
    valve_opening: R,
) -> (R, R) {
    if p.damper_is_linear != 0 {
        return (p.linear_damping_ns_per_m * travel_rate_mps, R::ZERO);
    }
    let flow_m3ps = p.piston_area_m2 * kin.motion_ratio * travel_rate_mps;
    let g_eff = damper_conductance(p, flow_m3ps, valve_opening);
    let dp_pa = damper_pressure_drop_pa(p, flow_m3ps, g_eff);
    (
        flow_m3ps.sign() * dp_pa * p.piston_area_m2 * kin.motion_ratio,
        dp_pa,
    )
}

/// Stop force: beyond full bump k_b e + k3_b e³ + c ė (≥ 0), beyond full rebound
/// −(k_r e + k3_r e³) + c δ̇ (≤ 0); zero inside the travel. Returns (force N, in contact).
#[inline(always)]
pub fn stop_force_n<R: Real>(p: &HsuParams<R>, travel_m: R, travel_rate_mps: R) -> (R, R::Mask) {
    let bump_m = travel_m - p.travel_max_m;
    let bump = p.bump_stop_stiffness_n_per_m * bump_m
        + p.bump_stop_cubic_n_per_m3 * bump_m * bump_m * bump_m
        + p.stop_damping_ns_per_m * travel_rate_mps;
    let rebound_m = -travel_m;
    let rebound = -(p.rebound_stop_stiffness_n_per_m * rebound_m
        + p.rebound_stop_cubic_n_per_m3 * rebound_m * rebound_m * rebound_m)
        + p.stop_damping_ns_per_m * travel_rate_mps;
    let on_bump = bump_m.gt(R::ZERO);
    let on_rebound = rebound_m.gt(R::ZERO);
    let force_n = R::select(
        on_bump,
        bump.max(R::ZERO),
        R::select(on_rebound, rebound.min(R::ZERO), R::ZERO),
    );
    (force_n, on_bump | on_rebound)
}

/// Seal friction F_c tanh(δ̇ / v_ε), a smooth Coulomb law (exactly 0 where F_c = 0).
#[inline(always)]
pub fn friction_force_n<R: Real>(p: &HsuParams<R>, travel_rate_mps: R) -> R {
    let has_friction = !p.seal_force_n.le(R::ZERO);
    if !has_friction.any() {
        return R::ZERO;
    }
    R::select(
        has_friction,
        p.seal_force_n * (travel_rate_mps * p.inv_friction_velocity_scale_s_per_m).model_tanh(),
        R::ZERO,
    )
}

/// Everything the unit does at one instant.
#[derive(Clone, Copy, Debug)]
pub struct UnitForces<R: Real> {
    /// F_u = F_gas R + F_d + F_stop + F_friction, on the hull (upwards), N.
    pub total_n: R,
    pub spring_n: R,
    pub damper_n: R,
    pub damper_dp_pa: R,
    pub gas_pressure_pa: R,
    pub motion_ratio: R,
    pub stop_contact: R::Mask,
}

/// The unit force on the hull at travel δ, rate δ̇ and valve opening u.
#[inline(always)]
pub fn unit_force<R: Real>(
    p: &HsuParams<R>,
    travel_m: R,
    travel_rate_mps: R,
    valve_opening: R,
) -> UnitForces<R> {
    let kin = kinematics(p, travel_m);
    let (spring_n, gas_pressure_pa) = spring_force_n(p, travel_m, &kin);
    let (damper_n, damper_dp_pa) = damper_force_n(p, travel_rate_mps, &kin, valve_opening);
    let (stop_n, stop_contact) = stop_force_n(p, travel_m, travel_rate_mps);
    let friction_n = friction_force_n(p, travel_rate_mps);
    UnitForces {
        total_n: spring_n + damper_n + stop_n + friction_n,
        spring_n,
        damper_n,
        damper_dp_pa,
        gas_pressure_pa,
        motion_ratio: kin.motion_ratio,
        stop_contact,
    }
}

/// Valve opening that makes the damper deliver a force of magnitude `force_n` at flow Q when the
/// relief valve is closed: invert Δp = Q²/g_eff² for g_eff, remove the series port, then the
/// bleed and check passages. Returns (u clipped to [0, 1], the unclipped request).
/// Zero force requests the fully open valve (minimum damping).
#[inline(always)]
pub fn valve_opening_for_force<R: Real>(
    p: &HsuParams<R>,
    flow_m3ps: R,
    motion_ratio: R,
    force_n: R,
) -> (R, R) {
    let g_needed = flow_m3ps.abs() * (p.piston_area_m2 * motion_ratio / force_n).sqrt();
    let g_parallel = g_needed / (R::ONE - g_needed * g_needed * p.inv_g_port_sq).sqrt();
    let g_check = R::select(flow_m3ps.gt(R::ZERO), p.g_bump, p.g_rebound);
    let g_valve = g_parallel - p.g_bleed - g_check;
    let u_raw = (g_valve - p.g_valve_min) / (p.g_valve_max - p.g_valve_min);
    let open = force_n.le(R::ZERO) | g_needed.ge(p.g_port);
    let two = R::ONE + R::ONE;
    (
        R::select(open, R::ONE, u_raw.clamp(R::ZERO, R::ONE)),
        R::select(open, two, u_raw),
    )
}

/// Rejects a linkage whose piston compression x_p(δ) is not strictly increasing over the travel,
/// whose rod cannot reach, or whose gas volume vanishes before full bump.
pub fn validate_geometry(s: &Suspension) -> Result<(), crate::study::spec::RangeError> {
    let err = |key: &str, expected: &str, got: String| {
        Err(crate::study::spec::RangeError {
            key: key.to_string(),
            expected: expected.to_string(),
            got,
        })
    };
    let p = HsuParams::<f64>::new(s);
    const SAMPLES: usize = 400;
    let mut previous_m = f64::NEG_INFINITY;
    for i in 0..=SAMPLES {
        let travel_m = p.travel_max_m * i as f64 / SAMPLES as f64;
        let theta = (travel_m / p.arm_length_m + p.sin_arm_rebound).asin();
        let h = p.crank_radius_m * (theta + s.crank_phase_rad).sin() - p.piston_offset_m;
        if h.abs() >= p.rod_length_m {
            return err(
                "suspension.rod_length_m",
                "a rod long enough to reach the piston line over the whole travel",
                format!("{} m (short at δ = {travel_m:.3} m)", s.rod_length_m),
            );
        }
        let kin = kinematics(&p, travel_m);
        if kin.piston_compression_m.is_nan()
            || kin.piston_compression_m <= previous_m
            || kin.motion_ratio <= 0.0
        {
            return err(
                "suspension.crank_phase_rad",
                "a slider-crank whose piston compression rises monotonically over the travel",
                format!(
                    "{} rad (motion ratio {:.4} at δ = {travel_m:.3} m)",
                    s.crank_phase_rad, kin.motion_ratio
                ),
            );
        }
        previous_m = kin.piston_compression_m;
    }
    let bump_volume_m3 = s.gas_volume_m3 - s.piston_area_m2 * previous_m;
    if bump_volume_m3 <= 0.0 {
        return err(
            "suspension.gas_volume_m3",
            "a gas volume larger than the piston's swept volume",
            format!(
                "{} m³ (swept {:.3e} m³)",
                s.gas_volume_m3,
                s.piston_area_m2 * previous_m
            ),
        );
    }
    Ok(())
}

/// Why a design has no static position inside its travel.
#[derive(Clone, Debug, PartialEq)]
pub struct NoEquilibrium(pub String);

/// Static travel δ_s where the spring carries `load_n`, by safeguarded Newton on [0, δ_max]
/// (f64, the preparation's arithmetic). The spring force must rise through the load inside the
/// travel.
pub fn static_travel_m(hsu: &HsuParams<f64>, load_n: f64) -> Result<f64, NoEquilibrium> {
    let force = |d: f64| prepared_spring_force_n(hsu, d, &kinematics(hsu, d)).0;
    let (mut lo, mut hi) = (0.0, hsu.travel_max_m);
    let (f_lo, f_hi) = (force(lo) - load_n, force(hi) - load_n);
    if f_lo > 0.0 {
        return Err(NoEquilibrium(format!(
            "the spring force at full rebound ({:.0} N) already exceeds the static load ({load_n:.0} N): lower the precharge",
            f_lo + load_n
        )));
    }
    if f_hi < 0.0 {
        return Err(NoEquilibrium(format!(
            "the spring force at full bump ({:.0} N) cannot carry the static load ({load_n:.0} N): raise the precharge",
            f_hi + load_n
        )));
    }
    let mut d = 0.5 * (lo + hi);
    for _ in 0..100 {
        let f = force(d) - load_n;
        if f.abs() <= 1e-13 * load_n {
            break;
        }
        if f > 0.0 {
            hi = d;
        } else {
            lo = d;
        }
        let h = 1e-7 * hsu.travel_max_m;
        let slope = (force(d + h) - force(d - h)) / (2.0 * h);
        let newton = d - f / slope;
        d = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    Ok(d)
}
