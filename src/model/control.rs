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

crate::shared_struct! {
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
    } gather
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

/// The laws' dead-band on velocity, m/s. On the flat lead-in a vehicle at rest has velocities
/// of rounding noise only: the f64 static equilibrium rounded to f32 leaves a few ulp of the
/// ~40 kN static unit force unbalanced (~1e-2 N), which moves the masses at up to 1.5e-6 m/s in
/// f32 and 1e-13 m/s in f64 (measured on the bundled studies' lead-ins), and the sign of
/// v_s v_rel, on which the on-off sky-hook decides, then flips from step to step. The
/// velocities that matter to a damper are 0.01–1 m/s (the seal friction's own scale is
/// 0.01 m/s), and Csky · 1e-4 m/s = 1.5 N or c_max · 1e-4 m/s = 6 N at the defaults is nothing
/// against a 40 kN unit. So a law's "on" condition asks the hull or wheel velocity it tests
/// (v_s, v_u) to exceed 1e-4 m/s in magnitude — 70× above f32 rest noise, 100× below the
/// smallest damper velocity of interest — and while |v_rel| ≤ 1e-4 m/s the law's off state
/// asks for no force (the fully open valve) instead of c_min |v_rel|.
pub const REST_VELOCITY_MPS: f64 = 1e-4;

/// The matching dead-band on the hull acceleration that `add` and `sh-add` test, m/s²: a
/// velocity of 1e-4 m/s oscillating at the body mode (~1 Hz) has an acceleration of
/// 2π · 1 Hz · 1e-4 m/s ≈ 6e-4 m/s². At rest f32 rounding gives at most 7e-6 m/s² (f64:
/// 6e-13 m/s²), 150× below, and the accelerations a rider feels start near 1e-2 m/s²
/// (ISO 2631-1's "not uncomfortable" ends at 0.315 m/s²).
pub const REST_ACCEL_MPS2: f64 = 1e-3;

/// x v_rel > 0 with |x| > `x_rest`: the sign test of every switching law, false inside the
/// dead-band of x (the hull or wheel velocity, or the hull acceleration), so that a vehicle at
/// rest commands one state. v_rel keeps its plain sign test: where it changes sign in motion
/// the damper's force is near zero on both sides of the switch, and a dead-band there would
/// only add a switching point.
#[inline(always)]
pub fn same_sign_beyond_rest<R: Real>(x: R, x_rest: R, v_rel: R) -> R::Mask {
    (x * v_rel).gt(R::ZERO) & x.abs().gt(x_rest)
}

/// Sky-hook coefficient: Csky v_s / v_rel where v_s v_rel > 0 (the force −Csky v_s is
/// dissipative there) and |v_s| > [`REST_VELOCITY_MPS`], else 0 (Karnopp 1974). The division
/// is taken only there, where v_rel ≠ 0.
#[inline(always)]
pub fn skyhook_coefficient<R: Real>(c: &ControlParams<R>, v_s: R, v_rel: R) -> R {
    R::select(
        same_sign_beyond_rest(v_s, R::from_f64(REST_VELOCITY_MPS), v_rel),
        c.csky_ns_per_m * v_s / v_rel,
        R::ZERO,
    )
}

/// Ground-hook coefficient: −Cgnd v_u / v_rel where v_u v_rel < 0 (wheel force −Cgnd v_u) and
/// |v_u| > [`REST_VELOCITY_MPS`], else 0 (Valášek 1997).
#[inline(always)]
pub fn groundhook_coefficient<R: Real>(c: &ControlParams<R>, v_u: R, v_rel: R) -> R {
    R::select(
        same_sign_beyond_rest(-v_u, R::from_f64(REST_VELOCITY_MPS), v_rel),
        -c.cground_ns_per_m * v_u / v_rel,
        R::ZERO,
    )
}

/// The damping of a law's off state, N s/m: c_min, or 0 (no force, the fully open valve) while
/// |v_rel| ≤ [`REST_VELOCITY_MPS`] — a request c_min |v_rel| there would switch the ideal valve
/// between open at v_rel = 0 and closed at rounding noise when c_min > 0.
#[inline(always)]
pub fn off_damping_ns_per_m<R: Real>(c: &ControlParams<R>, v_rel: R) -> R {
    R::select(
        v_rel.abs().gt(R::from_f64(REST_VELOCITY_MPS)),
        c.c_min_ns_per_m,
        R::ZERO,
    )
}

/// Desired damping coefficient c ≥ 0, N s/m, of each law, with c_off from
/// [`off_damping_ns_per_m`] and each sign test through [`same_sign_beyond_rest`]
/// (|v_s|, |v_u| > [`REST_VELOCITY_MPS`], |a_s| > [`REST_ACCEL_MPS2`]):
/// - `skyhook-on-off` (the paper's): Csky v_s/v_rel when v_s v_rel > 0, else c_off;
/// - `skyhook-continuous`: the same clipped to [c_off, c_max];
/// - `groundhook`: −Cgnd v_u/v_rel when v_u v_rel < 0, else c_off, clipped;
/// - `hybrid`: α·sky-hook + (1 − α)·ground-hook, clipped (Ahmadian 2004);
/// - `add`: c_max when a_s v_rel > 0, else c_off (Savaresi 2005, acceleration-driven damper);
/// - `sh-add`: sky-hook's switch where a_s² ≤ α² v_s², ADD's elsewhere (Savaresi 2007);
/// - `passive`: not used (the valve stays at u_passive).
///
/// A vehicle at rest (every velocity and the acceleration inside the dead-band) thus gets
/// c = 0 from every law: no force, the fully open valve, the same command every step.
#[inline(always)]
pub fn desired_damping_ns_per_m<R: Real>(c: &ControlParams<R>, v_s: R, v_u: R, a_s: R) -> R {
    let v_rel = v_s - v_u;
    let v_rest = R::from_f64(REST_VELOCITY_MPS);
    let a_rest = R::from_f64(REST_ACCEL_MPS2);
    let c_off = off_damping_ns_per_m(c, v_rel);
    match c.law {
        LAW_PASSIVE => R::ZERO,
        LAW_SKYHOOK_ON_OFF => R::select(
            same_sign_beyond_rest(v_s, v_rest, v_rel),
            skyhook_coefficient(c, v_s, v_rel),
            c_off,
        ),
        LAW_SKYHOOK_CONTINUOUS => skyhook_coefficient(c, v_s, v_rel).clamp(c_off, c.c_max_ns_per_m),
        LAW_GROUNDHOOK => groundhook_coefficient(c, v_u, v_rel).clamp(c_off, c.c_max_ns_per_m),
        LAW_HYBRID => (c.hybrid_alpha * skyhook_coefficient(c, v_s, v_rel)
            + (R::ONE - c.hybrid_alpha) * groundhook_coefficient(c, v_u, v_rel))
        .clamp(c_off, c.c_max_ns_per_m),
        LAW_ADD => R::select(
            same_sign_beyond_rest(a_s, a_rest, v_rel),
            c.c_max_ns_per_m,
            c_off,
        ),
        _ => {
            let alpha = c.sh_add_crossover_rad_per_s;
            let low_frequency = (a_s * a_s).le(alpha * alpha * v_s * v_s);
            let on = (low_frequency & same_sign_beyond_rest(v_s, v_rest, v_rel))
                | (!low_frequency & same_sign_beyond_rest(a_s, a_rest, v_rel));
            R::select(on, c.c_max_ns_per_m, c_off)
        }
    }
}

crate::shared_struct! {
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
        /// 1 when the last command could not deliver the force the law asked for: the opening it
        /// needed lay at or beyond 0 or 1 (see [`record_valve_limits`]).
        pub clipped: R::Count,
        /// 1 when the last command was the fully open valve because the law asked for no force
        /// (its minimum-damping state, open on purpose), or a passive valve set at u_passive = 1.
        pub open: R::Count,
    }
}

/// Sorts a command that reached a limit of [0, 1]: `open` when the law asked for no force
/// (F_des ≤ 0) and the unclipped command `u_raw` is at or above 1 — the valve fully open on
/// purpose, not a limit of the unit; `clipped` for any other `u_raw` ≤ 0 or ≥ 1 — the law asked
/// for a force the valve could not give (less than the closed valve's, more than the open
/// valve's, or, for the PID, a command still beyond a limit). The two together are the command
/// at a limit.
#[inline(always)]
pub fn record_valve_limits<R: Real>(state: &mut ControllerState<R>, force_des_n: R, u_raw: R) {
    let flag = |m: R::Mask| R::Count::select(m, R::Count::splat(1), R::Count::splat(0));
    let open = force_des_n.le(R::ZERO) & u_raw.ge(R::ONE);
    let at_limit = u_raw.le(R::ZERO) | u_raw.ge(R::ONE);
    state.open = flag(open);
    state.clipped = flag(at_limit & !open);
}

/// One controller update at a step (the valve opening for `ideal`/`passive`, or the PID's
/// command for `pid-valve`, only on its sample steps — zero-order hold between them).
///
/// The desired force is the magnitude |F_des| = c |v_rel| ≥ 0 of the law's dissipative force
/// (c from [`desired_damping_ns_per_m`]). PID on the force magnitudes,
/// e = (|F_d| − |F_des|)/F_ref (the damper force on the hull opposes v_rel, so signed forces
/// would invert the loop; e > 0: too much damping, open the valve):
/// u_cmd = clamp(u_ff + Kp e + Ki ∫e + Kd ė, 0, 1), with conditional integration as anti-windup
/// (the integral is frozen while the command is at a limit and the error would push it
/// further). A passive valve wants no change of force: it is never clipped, and open only when
/// u_passive = 1.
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
    if c.law == LAW_PASSIVE {
        state.u_cmd = c.u_passive;
        state.clipped = R::Count::splat(0);
        state.open = R::Count::select(
            c.u_passive.ge(R::ONE),
            R::Count::splat(1),
            R::Count::splat(0),
        );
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
            record_valve_limits(state, force_des_n, u_raw);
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
            record_valve_limits(state, force_des_n, u_raw);
        }
    }
}
