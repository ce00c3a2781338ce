// The hydro-gas unit: twin of src/model/hsu.rs, function by function.

struct HsuParams {
    spring_is_gas: u32,
    damper_is_linear: u32,
    arm_length_m: f32,
    inv_arm_length_per_m: f32,
    sin_arm_rebound: f32,
    cos_crank_phase: f32,
    sin_crank_phase: f32,
    crank_radius_m: f32,
    rod_length_m: f32,
    piston_offset_m: f32,
    piston_position_rebound_m: f32,
    travel_max_m: f32,
    piston_area_m2: f32,
    precharge_pa: f32,
    gas_volume_m3: f32,
    polytropic_index: f32,
    ambient_pressure_pa: f32,
    linear_stiffness_n_per_m: f32,
    linear_damping_ns_per_m: f32,
    g_bleed: f32,
    g_bump: f32,
    g_rebound: f32,
    g_valve_min: f32,
    g_valve_max: f32,
    g_port: f32,
    inv_g_port_sq: f32,
    g_relief_max: f32,
    relief_crack_pa: f32,
    relief_full_pa: f32,
    sqrt_relief_full_pa: f32,
    inv_relief_span_per_pa: f32,
    bump_stop_stiffness_n_per_m: f32,
    bump_stop_cubic_n_per_m3: f32,
    rebound_stop_stiffness_n_per_m: f32,
    rebound_stop_cubic_n_per_m3: f32,
    stop_damping_ns_per_m: f32,
    seal_force_n: f32,
    inv_friction_velocity_scale_s_per_m: f32,
}

fn series_conductance(g_a: f32, g_b: f32) -> f32 {
    return 1.0 / sqrt(1.0 / (g_a * g_a) + 1.0 / (g_b * g_b));
}

struct PistonPosition {
    position_m: f32,
    slope_m: f32,
}

fn piston_position_m(p: HsuParams, sin_phi: f32, cos_phi: f32) -> PistonPosition {
    let h = p.crank_radius_m * sin_phi - p.piston_offset_m;
    let root = sqrt(p.rod_length_m * p.rod_length_m - h * h);
    let position_m = p.crank_radius_m * cos_phi + root;
    let slope_m = -p.crank_radius_m * sin_phi - h * p.crank_radius_m * cos_phi / root;
    return PistonPosition(position_m, slope_m);
}

struct Kinematics {
    piston_compression_m: f32,
    motion_ratio: f32,
}

fn kinematics(p: HsuParams, travel_m: f32) -> Kinematics {
    let travel_in = clamp(travel_m, 0.0, p.travel_max_m);
    let sin_theta = clamp(travel_in * p.inv_arm_length_per_m + p.sin_arm_rebound, -1.0, 1.0);
    let cos_theta = sqrt(1.0 - sin_theta * sin_theta);
    let sin_phi = sin_theta * p.cos_crank_phase + cos_theta * p.sin_crank_phase;
    let cos_phi = cos_theta * p.cos_crank_phase - sin_theta * p.sin_crank_phase;
    let pp = piston_position_m(p, sin_phi, cos_phi);
    let motion_ratio = -pp.slope_m / (p.arm_length_m * cos_theta);
    let piston_compression_m = p.piston_position_rebound_m - pp.position_m + motion_ratio * (travel_m - travel_in);
    return Kinematics(piston_compression_m, motion_ratio);
}

fn gas_pressure_pa(p: HsuParams, piston_compression_m: f32) -> f32 {
    let volume_m3 = p.gas_volume_m3 - p.piston_area_m2 * piston_compression_m;
    return p.precharge_pa * model_pow(p.gas_volume_m3 / volume_m3, p.polytropic_index);
}

struct SpringForce {
    force_n: f32,
    pressure_pa: f32,
}

fn spring_force_n(p: HsuParams, travel_m: f32, kin: Kinematics) -> SpringForce {
    if (p.spring_is_gas != 0u) {
        let pressure_pa = gas_pressure_pa(p, kin.piston_compression_m);
        return SpringForce((pressure_pa - p.ambient_pressure_pa) * p.piston_area_m2 * kin.motion_ratio, pressure_pa);
    }
    return SpringForce(p.linear_stiffness_n_per_m * travel_m, 0.0);
}

fn damper_conductance(p: HsuParams, flow_m3ps: f32, valve_opening: f32) -> f32 {
    var g_check = p.g_rebound;
    if (flow_m3ps > 0.0) {
        g_check = p.g_bump;
    }
    let g_valve = p.g_valve_min + valve_opening * (p.g_valve_max - p.g_valve_min);
    let g_parallel = p.g_bleed + g_check + g_valve;
    return g_parallel / sqrt(1.0 + g_parallel * g_parallel * p.inv_g_port_sq);
}

fn relief_conductance(p: HsuParams, dp_pa: f32) -> f32 {
    return p.g_relief_max * clamp((dp_pa - p.relief_crack_pa) * p.inv_relief_span_per_pa, 0.0, 1.0);
}

const RELIEF_NEWTON_ITERATIONS: u32 = 8u;

fn damper_pressure_drop_pa(p: HsuParams, flow_m3ps: f32, g_eff: f32) -> f32 {
    let q = abs(flow_m3ps);
    let y_closed = q / g_eff;
    if (y_closed * y_closed <= p.relief_crack_pa) {
        return y_closed * y_closed;
    }
    let y_open = q / (g_eff + p.g_relief_max);
    if (y_open * y_open >= p.relief_full_pa) {
        return y_open * y_open;
    }
    let k = p.g_relief_max * p.inv_relief_span_per_pa;
    let b = g_eff - k * p.relief_crack_pa;
    var y = min(y_closed, p.sqrt_relief_full_pa);
    for (var i = 0u; i < RELIEF_NEWTON_ITERATIONS; i = i + 1u) {
        let h = k * y * y * y + b * y - q;
        let dh = 3.0 * k * y * y + b;
        y = y - h / dh;
    }
    return y * y;
}

struct DamperForce {
    force_n: f32,
    dp_pa: f32,
}

fn damper_force_n(p: HsuParams, travel_rate_mps: f32, kin: Kinematics, valve_opening: f32) -> DamperForce {
    if (p.damper_is_linear != 0u) {
        return DamperForce(p.linear_damping_ns_per_m * travel_rate_mps, 0.0);
    }
    let flow_m3ps = p.piston_area_m2 * kin.motion_ratio * travel_rate_mps;
    let g_eff = damper_conductance(p, flow_m3ps, valve_opening);
    let dp_pa = damper_pressure_drop_pa(p, flow_m3ps, g_eff);
    return DamperForce(sign(flow_m3ps) * dp_pa * p.piston_area_m2 * kin.motion_ratio, dp_pa);
}

struct StopForce {
    force_n: f32,
    contact: bool,
}

fn stop_force_n(p: HsuParams, travel_m: f32, travel_rate_mps: f32) -> StopForce {
    let bump_m = travel_m - p.travel_max_m;
    if (bump_m > 0.0) {
        let f = p.bump_stop_stiffness_n_per_m * bump_m
            + p.bump_stop_cubic_n_per_m3 * bump_m * bump_m * bump_m
            + p.stop_damping_ns_per_m * travel_rate_mps;
        return StopForce(max(f, 0.0), true);
    }
    let rebound_m = -travel_m;
    if (rebound_m > 0.0) {
        let f = -(p.rebound_stop_stiffness_n_per_m * rebound_m
            + p.rebound_stop_cubic_n_per_m3 * rebound_m * rebound_m * rebound_m)
            + p.stop_damping_ns_per_m * travel_rate_mps;
        return StopForce(min(f, 0.0), true);
    }
    return StopForce(0.0, false);
}

fn friction_force_n(p: HsuParams, travel_rate_mps: f32) -> f32 {
    if (p.seal_force_n <= 0.0) {
        return 0.0;
    }
    return p.seal_force_n * model_tanh(travel_rate_mps * p.inv_friction_velocity_scale_s_per_m);
}

struct UnitForces {
    total_n: f32,
    spring_n: f32,
    damper_n: f32,
    damper_dp_pa: f32,
    gas_pressure_pa: f32,
    motion_ratio: f32,
    stop_contact: bool,
}

fn unit_force(p: HsuParams, travel_m: f32, travel_rate_mps: f32, valve_opening: f32) -> UnitForces {
    let kin = kinematics(p, travel_m);
    let spring = spring_force_n(p, travel_m, kin);
    let damper = damper_force_n(p, travel_rate_mps, kin, valve_opening);
    let stop = stop_force_n(p, travel_m, travel_rate_mps);
    let friction_n = friction_force_n(p, travel_rate_mps);
    return UnitForces(
        spring.force_n + damper.force_n + stop.force_n + friction_n,
        spring.force_n,
        damper.force_n,
        damper.dp_pa,
        spring.pressure_pa,
        kin.motion_ratio,
        stop.contact,
    );
}

struct ValveOpening {
    u: f32,
    u_raw: f32,
}

fn valve_opening_for_force(p: HsuParams, flow_m3ps: f32, motion_ratio: f32, force_n: f32) -> ValveOpening {
    if (force_n <= 0.0) {
        return ValveOpening(1.0, 2.0);
    }
    let g_needed = abs(flow_m3ps) * sqrt(p.piston_area_m2 * motion_ratio / force_n);
    if (g_needed >= p.g_port) {
        return ValveOpening(1.0, 2.0);
    }
    let g_parallel = g_needed / sqrt(1.0 - g_needed * g_needed * p.inv_g_port_sq);
    var g_check = p.g_rebound;
    if (flow_m3ps > 0.0) {
        g_check = p.g_bump;
    }
    let g_valve = g_parallel - p.g_bleed - g_check;
    let u_raw = (g_valve - p.g_valve_min) / (p.g_valve_max - p.g_valve_min);
    return ValveOpening(clamp(u_raw, 0.0, 1.0), u_raw);
}
