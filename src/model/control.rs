//! Semi-active control (DESIGN §3.2): laws give a desired damping coefficient c ≥ 0 (the damper
//! is asked for the hull force −c v_rel, always dissipative), actuators turn it into a valve
//! opening. v_s: hull velocity, v_u: wheel velocity, v_rel = v_s − v_u, a_s: hull acceleration.

use crate::model::hsu::{damper_force_n, kinematics, valve_opening_for_force, HsuParams};
use crate::real::{Count, Real};
use crate::study::spec::{Actuator, Control, Law};

/// Control laws as the u32 codes the parameter structs carry (shared with the shaders).
pub const LAW_PASSIVE: u32 = Law::Passive as u32;
pub const LAW_SKYHOOK_ON_OFF: u32 = Law::SkyhookOnOff as u32;
pub const LAW_SKYHOOK_CONTINUOUS: u32 = Law::SkyhookContinuous as u32;
pub const LAW_GROUNDHOOK: u32 = Law::Groundhook as u32;
pub const LAW_HYBRID: u32 = Law::Hybrid as u32;
pub const LAW_ADD: u32 = Law::Add as u32;
pub const LAW_SH_ADD: u32 = Law::ShAdd as u32;
pub const ACTUATOR_IDEAL: u32 = Actuator::Ideal as u32;
pub const ACTUATOR_PID_VALVE: u32 = Actuator::PidValve as u32;

/// Controller parameters in the engine's precision, laid out as the shaders' `ControlParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ControlParams<R> {
    /// One of the `LAW_*` codes.
    pub law: u32,
    /// One of the `ACTUATOR_*` codes.
    pub actuator: u32,
    pub u_passive: R,
    pub csky_ns_per_m: R,
    pub cground_ns_per_m: R,
    pub hybrid_alpha: R,
    pub c_min_ns_per_m: R,
    pub c_max_ns_per_m: R,
    pub sh_add_crossover_rad_per_s: R,
    pub kp: R,
    pub ki_per_s: R,
    pub kd_s: R,
    pub u_ff: R,
    /// Steps between controller samples (f_ctrl = 1 / (steps dt)).
    pub pid_sample_steps: u32,
    pub pid_sample_period_s: R,
    /// 1/τ_v of the valve's first-order lag, 1/s.
    pub inv_valve_time_constant_per_s: R,
    pub force_ref_n: R,
}

impl<R: Real> ControlParams<R> {
    pub fn new(c: &Control, dt_s: f64) -> Self {
        let f = R::from_f64;
        let steps = ((1.0 / (c.pid.sample_rate_hz * dt_s)).round() as u32).max(1);
        ControlParams {
            law: c.law as u32,
            actuator: c.actuator as u32,
            u_passive: f(c.u_passive),
            csky_ns_per_m: f(c.csky_ns_per_m),
            cground_ns_per_m: f(c.cground_ns_per_m),
            hybrid_alpha: f(c.hybrid_alpha),
            c_min_ns_per_m: f(c.c_min_ns_per_m),
            c_max_ns_per_m: f(c.c_max_ns_per_m),
            sh_add_crossover_rad_per_s: f(c.sh_add_crossover_rad_per_s),
            kp: f(c.pid.kp),
            ki_per_s: f(c.pid.ki),
            kd_s: f(c.pid.kd),
            u_ff: f(c.pid.u_ff),
            pid_sample_steps: steps,
            pid_sample_period_s: f(steps as f64 * dt_s),
            inv_valve_time_constant_per_s: f(1.0 / c.pid.valve_time_constant_s),
            force_ref_n: f(c.pid.force_ref_n),
        }
    }
}

/// 1 when the valve opening is an integrated state: the PID valve's first-order lag (a passive
/// unit's valve stays put whatever the actuator).
pub fn valve_is_state(c: &Control) -> u32 {
    (c.actuator == Actuator::PidValve && c.law != Law::Passive) as u32
}

/// The valve opening a run starts from: u_ff for the PID valve, u_passive otherwise.
pub fn initial_valve_opening<R: Real>(c: &ControlParams<R>, valve_is_state: u32) -> R {
    if valve_is_state != 0 {
        c.u_ff
    } else {
        c.u_passive
    }
}

/// Sky-hook coefficient: Csky v_s / v_rel where v_s v_rel > 0 (the force −Csky v_s is
/// dissipative there), else 0 (Karnopp 1974).
#[inline(always)]
pub fn skyhook_coefficient<R: Real>(c: &ControlParams<R>, v_s: R, v_rel: R) -> R {
    R::select(
        (v_s * v_rel).gt(R::ZERO),
        c.csky_ns_per_m * v_s / v_rel,
        R::ZERO,
    )
}

/// Ground-hook coefficient: −Cgnd v_u / v_rel where v_u v_rel < 0 (wheel force −Cgnd v_u), else 0
/// (Valášek 1997).
#[inline(always)]
pub fn groundhook_coefficient<R: Real>(c: &ControlParams<R>, v_u: R, v_rel: R) -> R {
    R::select(
        (v_u * v_rel).lt(R::ZERO),
        -c.cground_ns_per_m * v_u / v_rel,
        R::ZERO,
    )
}

/// Desired damping coefficient c ≥ 0, N s/m, of each law:
/// - `skyhook-on-off` (the paper's): Csky v_s/v_rel when v_s v_rel > 0, else c_min;
/// - `skyhook-continuous`: the same clipped to [c_min, c_max];
/// - `groundhook`: −Cgnd v_u/v_rel when v_u v_rel < 0, else c_min, clipped;
/// - `hybrid`: α·sky-hook + (1 − α)·ground-hook, clipped (Ahmadian 2004);
/// - `add`: c_max when a_s v_rel > 0, else c_min (Savaresi 2005, acceleration-driven damper);
/// - `sh-add`: sky-hook's switch where a_s² ≤ α² v_s², ADD's elsewhere (Savaresi 2007);
/// - `passive`: not used (the valve stays at u_passive).
#[inline(always)]
pub fn desired_damping_ns_per_m<R: Real>(c: &ControlParams<R>, v_s: R, v_u: R, a_s: R) -> R {
    let v_rel = v_s - v_u;
    match c.law {
        LAW_PASSIVE => R::ZERO,
        LAW_SKYHOOK_ON_OFF => R::select(
            (v_s * v_rel).gt(R::ZERO),
            skyhook_coefficient(c, v_s, v_rel),
            c.c_min_ns_per_m,
        ),
        LAW_SKYHOOK_CONTINUOUS => {
            skyhook_coefficient(c, v_s, v_rel).clamp(c.c_min_ns_per_m, c.c_max_ns_per_m)
        }
        LAW_GROUNDHOOK => {
            groundhook_coefficient(c, v_u, v_rel).clamp(c.c_min_ns_per_m, c.c_max_ns_per_m)
        }
        LAW_HYBRID => (c.hybrid_alpha * skyhook_coefficient(c, v_s, v_rel)
            + (R::ONE - c.hybrid_alpha) * groundhook_coefficient(c, v_u, v_rel))
        .clamp(c.c_min_ns_per_m, c.c_max_ns_per_m),
        LAW_ADD => R::select(
            (a_s * v_rel).gt(R::ZERO),
            c.c_max_ns_per_m,
            c.c_min_ns_per_m,
        ),
        _ => {
            let alpha = c.sh_add_crossover_rad_per_s;
            let switch = R::select(
                (a_s * a_s).le(alpha * alpha * v_s * v_s),
                v_s * v_rel,
                a_s * v_rel,
            );
            R::select(switch.gt(R::ZERO), c.c_max_ns_per_m, c.c_min_ns_per_m)
        }
    }
}

/// Controller memory carried from step to step (the shaders' `ControllerState`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct ControllerState<R: Real> {
    /// Opening held for this step (ideal actuator, passive) or the commanded opening (PID).
    pub u_cmd: R,
    /// ∫e dt of the PID.
    pub integral_s: R,
    /// Error at the previous PID sample.
    pub error_prev: R,
    /// 1 when the last command was clipped at 0 or 1.
    pub saturated: R::Count,
}

/// One controller update at a step (the valve opening for `ideal`/`passive`, or the PID's
/// command for `pid-valve`, only on its sample steps — zero-order hold between them).
///
/// PID on e = (|F_d| − |F_des|)/F_ref, both dissipative magnitudes (e > 0: too much damping,
/// open the valve): u_cmd = clamp(u_ff + Kp e + Ki ∫e + Kd ė, 0, 1), with conditional
/// integration as anti-windup (the integral is frozen while the command is saturated and the
/// error would push it further).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn control_update<R: Real>(
    c: &ControlParams<R>,
    hsu: &HsuParams<R>,
    state: &mut ControllerState<R>,
    step: u32,
    travel_m: R,
    valve_opening: R,
    v_s: R,
    v_u: R,
    a_s: R,
) {
    let saturated = |u: R| {
        R::Count::select(
            u.le(R::ZERO) | u.ge(R::ONE),
            R::Count::splat(1),
            R::Count::splat(0),
        )
    };
    if c.law == LAW_PASSIVE {
        state.u_cmd = c.u_passive;
        state.saturated = saturated(c.u_passive);
        return;
    }
    let v_rel = v_s - v_u;
    let travel_rate_mps = -v_rel;
    let force_des_n = desired_damping_ns_per_m(c, v_s, v_u, a_s) * v_rel.abs();
    let kin = kinematics(hsu, travel_m);
    match c.actuator {
        ACTUATOR_IDEAL => {
            let flow_m3ps = hsu.piston_area_m2 * kin.motion_ratio * travel_rate_mps;
            let (u, u_raw) = valve_opening_for_force(hsu, flow_m3ps, kin.motion_ratio, force_des_n);
            state.u_cmd = u;
            state.saturated = saturated(u_raw);
        }
        _ => {
            if !step.is_multiple_of(c.pid_sample_steps) {
                return;
            }
            let (force_n, _) = damper_force_n(hsu, travel_rate_mps, &kin, valve_opening);
            let error = (force_n.abs() - force_des_n) / c.force_ref_n;
            let derivative = if step == 0 {
                R::ZERO
            } else {
                (error - state.error_prev) / c.pid_sample_period_s
            };
            let integral = state.integral_s + error * c.pid_sample_period_s;
            let u_raw = c.u_ff + c.kp * error + c.ki_per_s * integral + c.kd_s * derivative;
            let winding_up =
                (u_raw.ge(R::ONE) & error.gt(R::ZERO)) | (u_raw.le(R::ZERO) & error.lt(R::ZERO));
            state.integral_s = R::select(winding_up, state.integral_s, integral);
            state.error_prev = error;
            state.u_cmd = u_raw.clamp(R::ZERO, R::ONE);
            state.saturated = saturated(u_raw);
        }
    }
}
