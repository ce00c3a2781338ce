// Semi-active control laws and actuators: twin of src/model/control.rs.

const LAW_PASSIVE: u32 = 0u;
const LAW_SKYHOOK_ON_OFF: u32 = 1u;
const LAW_SKYHOOK_CONTINUOUS: u32 = 2u;
const LAW_GROUNDHOOK: u32 = 3u;
const LAW_HYBRID: u32 = 4u;
const LAW_ADD: u32 = 5u;
const LAW_SH_ADD: u32 = 6u;
const ACTUATOR_IDEAL: u32 = 0u;
const ACTUATOR_PID_VALVE: u32 = 1u;

struct ControlParams {
    law: u32,
    actuator: u32,
    u_passive: f32,
    csky_ns_per_m: f32,
    cground_ns_per_m: f32,
    hybrid_alpha: f32,
    c_min_ns_per_m: f32,
    c_max_ns_per_m: f32,
    sh_add_crossover_rad_per_s: f32,
    kp: f32,
    ki_per_s: f32,
    kd_s: f32,
    u_ff: f32,
    pid_sample_steps: u32,
    pid_sample_period_s: f32,
    inv_valve_time_constant_per_s: f32,
    force_ref_n: f32,
}

// Twins of REST_VELOCITY_MPS and REST_ACCEL_MPS2: the laws' dead-band (see control.rs).
const REST_VELOCITY_MPS: f32 = 1e-4;
const REST_ACCEL_MPS2: f32 = 1e-3;

fn same_sign_beyond_rest(x: f32, x_rest: f32, v_rel: f32) -> bool {
    return x * v_rel > 0.0 && abs(x) > x_rest;
}

fn skyhook_coefficient(c: ControlParams, v_s: f32, v_rel: f32) -> f32 {
    if (same_sign_beyond_rest(v_s, REST_VELOCITY_MPS, v_rel)) {
        return c.csky_ns_per_m * v_s / v_rel;
    }
    return 0.0;
}

fn groundhook_coefficient(c: ControlParams, v_u: f32, v_rel: f32) -> f32 {
    if (same_sign_beyond_rest(-v_u, REST_VELOCITY_MPS, v_rel)) {
        return -c.cground_ns_per_m * v_u / v_rel;
    }
    return 0.0;
}

fn off_damping_ns_per_m(c: ControlParams, v_rel: f32) -> f32 {
    if (abs(v_rel) > REST_VELOCITY_MPS) {
        return c.c_min_ns_per_m;
    }
    return 0.0;
}

fn desired_damping_ns_per_m(c: ControlParams, v_s: f32, v_u: f32, a_s: f32) -> f32 {
    let v_rel = v_s - v_u;
    let c_off = off_damping_ns_per_m(c, v_rel);
    switch (c.law) {
        case LAW_PASSIVE: {
            return 0.0;
        }
        case LAW_SKYHOOK_ON_OFF: {
            if (same_sign_beyond_rest(v_s, REST_VELOCITY_MPS, v_rel)) {
                return skyhook_coefficient(c, v_s, v_rel);
            }
            return c_off;
        }
        case LAW_SKYHOOK_CONTINUOUS: {
            return clamp(skyhook_coefficient(c, v_s, v_rel), c_off, c.c_max_ns_per_m);
        }
        case LAW_GROUNDHOOK: {
            return clamp(groundhook_coefficient(c, v_u, v_rel), c_off, c.c_max_ns_per_m);
        }
        case LAW_HYBRID: {
            return clamp(c.hybrid_alpha * skyhook_coefficient(c, v_s, v_rel)
                + (1.0 - c.hybrid_alpha) * groundhook_coefficient(c, v_u, v_rel), c_off, c.c_max_ns_per_m);
        }
        case LAW_ADD: {
            if (same_sign_beyond_rest(a_s, REST_ACCEL_MPS2, v_rel)) {
                return c.c_max_ns_per_m;
            }
            return c_off;
        }
        default: {
            let alpha = c.sh_add_crossover_rad_per_s;
            let low_frequency = a_s * a_s <= alpha * alpha * v_s * v_s;
            let on = (low_frequency && same_sign_beyond_rest(v_s, REST_VELOCITY_MPS, v_rel))
                || (!low_frequency && same_sign_beyond_rest(a_s, REST_ACCEL_MPS2, v_rel));
            if (on) {
                return c.c_max_ns_per_m;
            }
            return c_off;
        }
    }
}

struct ControllerState {
    u_cmd: f32,
    integral_s: f32,
    error_prev: f32,
    clipped: u32,
    open: u32,
}

fn record_valve_limits(state: ptr<function, ControllerState>, force_des_n: f32, u_raw: f32) {
    let open = force_des_n <= 0.0 && u_raw >= 1.0;
    let at_limit = u_raw <= 0.0 || u_raw >= 1.0;
    (*state).open = u32(open);
    (*state).clipped = u32(at_limit && !open);
}

fn control_update(
    c: ControlParams,
    hsu: HsuParams,
    state: ptr<function, ControllerState>,
    step: u32,
    travel_m: f32,
    valve_opening: f32,
    v_s: f32,
    v_u: f32,
    a_s: f32,
) {
    if (c.law == LAW_PASSIVE) {
        (*state).u_cmd = c.u_passive;
        (*state).clipped = 0u;
        (*state).open = u32(c.u_passive >= 1.0);
        return;
    }
    let v_rel = v_s - v_u;
    let travel_rate_mps = -v_rel;
    let force_des_n = desired_damping_ns_per_m(c, v_s, v_u, a_s) * abs(v_rel);
    let kin = kinematics(hsu, travel_m);
    if (c.actuator == ACTUATOR_IDEAL) {
        let flow_m3ps = hsu.piston_area_m2 * kin.motion_ratio * travel_rate_mps;
        let v = valve_opening_for_force(hsu, flow_m3ps, kin.motion_ratio, force_des_n);
        (*state).u_cmd = v.u;
        record_valve_limits(state, force_des_n, v.u_raw);
        return;
    }
    if (step % c.pid_sample_steps != 0u) {
        return;
    }
    let force_n = damper_force_n(hsu, travel_rate_mps, kin, valve_opening).force_n;
    // e = (|F_d| − |F_des|)/F_ref on force magnitudes (force_des_n = c |v_rel| ≥ 0).
    let error = (abs(force_n) - force_des_n) / c.force_ref_n;
    var derivative = 0.0;
    if (step != 0u) {
        derivative = (error - (*state).error_prev) / c.pid_sample_period_s;
    }
    let integral = (*state).integral_s + error * c.pid_sample_period_s;
    let u_raw = c.u_ff + c.kp * error + c.ki_per_s * integral + c.kd_s * derivative;
    let winding_up = (u_raw >= 1.0 && error > 0.0) || (u_raw <= 0.0 && error < 0.0);
    if (!winding_up) {
        (*state).integral_s = integral;
    }
    (*state).error_prev = error;
    (*state).u_cmd = clamp(u_raw, 0.0, 1.0);
    record_valve_limits(state, force_des_n, u_raw);
}
