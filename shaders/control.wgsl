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

fn skyhook_coefficient(c: ControlParams, v_s: f32, v_rel: f32) -> f32 {
    if (v_s * v_rel > 0.0) {
        return c.csky_ns_per_m * v_s / v_rel;
    }
    return 0.0;
}

fn groundhook_coefficient(c: ControlParams, v_u: f32, v_rel: f32) -> f32 {
    if (v_u * v_rel < 0.0) {
        return -c.cground_ns_per_m * v_u / v_rel;
    }
    return 0.0;
}

fn desired_damping_ns_per_m(c: ControlParams, v_s: f32, v_u: f32, a_s: f32) -> f32 {
    let v_rel = v_s - v_u;
    switch (c.law) {
        case LAW_PASSIVE: {
            return 0.0;
        }
        case LAW_SKYHOOK_ON_OFF: {
            if (v_s * v_rel > 0.0) {
                return skyhook_coefficient(c, v_s, v_rel);
            }
            return c.c_min_ns_per_m;
        }
        case LAW_SKYHOOK_CONTINUOUS: {
            return clamp(skyhook_coefficient(c, v_s, v_rel), c.c_min_ns_per_m, c.c_max_ns_per_m);
        }
        case LAW_GROUNDHOOK: {
            return clamp(groundhook_coefficient(c, v_u, v_rel), c.c_min_ns_per_m, c.c_max_ns_per_m);
        }
        case LAW_HYBRID: {
            return clamp(c.hybrid_alpha * skyhook_coefficient(c, v_s, v_rel)
                + (1.0 - c.hybrid_alpha) * groundhook_coefficient(c, v_u, v_rel), c.c_min_ns_per_m, c.c_max_ns_per_m);
        }
        case LAW_ADD: {
            if (a_s * v_rel > 0.0) {
                return c.c_max_ns_per_m;
            }
            return c.c_min_ns_per_m;
        }
        default: {
            let alpha = c.sh_add_crossover_rad_per_s;
            var switch_value = a_s * v_rel;
            if (a_s * a_s <= alpha * alpha * v_s * v_s) {
                switch_value = v_s * v_rel;
            }
            if (switch_value > 0.0) {
                return c.c_max_ns_per_m;
            }
            return c.c_min_ns_per_m;
        }
    }
}

struct ControllerState {
    u_cmd: f32,
    integral_s: f32,
    error_prev: f32,
    saturated: u32,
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
        (*state).saturated = u32(c.u_passive <= 0.0 || c.u_passive >= 1.0);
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
        (*state).saturated = u32(v.u_raw <= 0.0 || v.u_raw >= 1.0);
        return;
    }
    if (step % c.pid_sample_steps != 0u) {
        return;
    }
    let force_n = damper_force_n(hsu, travel_rate_mps, kin, valve_opening).force_n;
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
    (*state).saturated = u32(u_raw <= 0.0 || u_raw >= 1.0);
}
