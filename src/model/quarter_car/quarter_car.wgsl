// The quarter-car and its RK4 step: twin of src/model/quarter_car/mod.rs.

struct QuarterCarParams {
    hsu: HsuParams,
    control: ControlParams,
    sprung_mass_kg: f32,
    unsprung_mass_kg: f32,
    inv_sprung_mass_per_kg: f32,
    inv_unsprung_mass_per_kg: f32,
    contact_stiffness_n_per_m: f32,
    contact_damping_ns_per_m: f32,
    gravity_mps2: f32,
    static_travel_m: f32,
    static_contact_deflection_m: f32,
    valve_is_state: u32,
    comfort: ComfortFilters,
}

struct QuarterCarState {
    hull_z_m: f32,
    hull_v_mps: f32,
    wheel_z_m: f32,
    wheel_v_mps: f32,
    valve_opening: f32,
}

struct QuarterCarOutputs {
    hull_accel_mps2: f32,
    travel_m: f32,
    travel_rate_mps: f32,
    contact_force_n: f32,
    damper_n: f32,
    damper_dp_pa: f32,
    gas_pressure_pa: f32,
    stop_contact: bool,
}

fn static_contact_force_n(p: QuarterCarParams) -> f32 {
    return (p.sprung_mass_kg + p.unsprung_mass_kg) * p.gravity_mps2;
}

fn unilateral_contact_n(stiffness_n_per_m: f32, damping_ns_per_m: f32, static_deflection_m: f32,
    road_z_m: f32, road_rate_mps: f32, wheel_z_m: f32, wheel_v_mps: f32) -> f32 {
    return max(stiffness_n_per_m * (road_z_m - wheel_z_m + static_deflection_m)
        + damping_ns_per_m * (road_rate_mps - wheel_v_mps), 0.0);
}

fn contact_force_n(p: QuarterCarParams, road_z_m: f32, road_rate_mps: f32, wheel_z_m: f32, wheel_v_mps: f32) -> f32 {
    return unilateral_contact_n(p.contact_stiffness_n_per_m, p.contact_damping_ns_per_m,
        p.static_contact_deflection_m, road_z_m, road_rate_mps, wheel_z_m, wheel_v_mps);
}

// Twin of `QuarterCarOutputs::sample`.
fn outputs_sample(out: QuarterCarOutputs, static_travel_m: f32, ctrl: ControllerState) -> Sample {
    return Sample(out.hull_accel_mps2, out.travel_m - static_travel_m, out.stop_contact, out.contact_force_n,
        out.damper_n * out.travel_rate_mps, out.damper_dp_pa, out.gas_pressure_pa, ctrl.clipped != 0u,
        ctrl.open != 0u);
}

struct Derivative {
    dx: QuarterCarState,
    out: QuarterCarOutputs,
}

fn quarter_car_derivative(p: QuarterCarParams, x: QuarterCarState, road_z_m: f32, road_rate_mps: f32, valve_cmd: f32) -> Derivative {
    let travel_m = p.static_travel_m + x.wheel_z_m - x.hull_z_m;
    let travel_rate_mps = x.wheel_v_mps - x.hull_v_mps;
    let unit = unit_force(p.hsu, travel_m, travel_rate_mps, x.valve_opening);
    let contact_n = contact_force_n(p, road_z_m, road_rate_mps, x.wheel_z_m, x.wheel_v_mps);
    let hull_accel_mps2 = unit.total_n * p.inv_sprung_mass_per_kg - p.gravity_mps2;
    let wheel_accel_mps2 = (contact_n - unit.total_n) * p.inv_unsprung_mass_per_kg - p.gravity_mps2;
    var valve_rate = 0.0;
    if (p.valve_is_state != 0u) {
        valve_rate = (valve_cmd - x.valve_opening) * p.control.inv_valve_time_constant_per_s;
    }
    return Derivative(
        QuarterCarState(x.hull_v_mps, hull_accel_mps2, x.wheel_v_mps, wheel_accel_mps2, valve_rate),
        QuarterCarOutputs(hull_accel_mps2, travel_m, travel_rate_mps, contact_n, unit.damper_n,
            unit.damper_dp_pa, unit.gas_pressure_pa, unit.stop_contact),
    );
}

fn state_axpy(x: QuarterCarState, h: f32, k: QuarterCarState) -> QuarterCarState {
    return QuarterCarState(
        x.hull_z_m + h * k.hull_z_m,
        x.hull_v_mps + h * k.hull_v_mps,
        x.wheel_z_m + h * k.wheel_z_m,
        x.wheel_v_mps + h * k.wheel_v_mps,
        x.valve_opening + h * k.valve_opening,
    );
}

fn road_input(road: BankRoad, t_s: f32) -> vec2<f32> {
    let zs = terrain_sample(road, road.speed_mps * t_s);
    return vec2<f32>(zs.x, road.speed_mps * zs.y);
}

fn rk4_sum(a: f32, b: f32, c: f32, d: f32) -> f32 {
    return a + 2.0 * b + 2.0 * c + d;
}

fn road_at_step(road: BankRoad, step: u32, dt_s: f32) -> vec2<f32> {
    return road_input(road, f32(step) * dt_s);
}

struct Step {
    next: QuarterCarState,
    out: QuarterCarOutputs,
    road_end: vec2<f32>,
}

fn quarter_car_rk4_step(p: QuarterCarParams, x: QuarterCarState, road: BankRoad, road_start: vec2<f32>, step: u32, dt_s: f32, valve_cmd: f32) -> Step {
    let half = 0.5;
    let t_half = (f32(step) + half) * dt_s;
    let r0 = road_start;
    let rh = road_input(road, t_half);
    let r1 = road_at_step(road, step + 1u, dt_s);
    let d1 = quarter_car_derivative(p, x, r0.x, r0.y, valve_cmd);
    let k1 = d1.dx;
    let k2 = quarter_car_derivative(p, state_axpy(x, half * dt_s, k1), rh.x, rh.y, valve_cmd).dx;
    let k3 = quarter_car_derivative(p, state_axpy(x, half * dt_s, k2), rh.x, rh.y, valve_cmd).dx;
    let k4 = quarter_car_derivative(p, state_axpy(x, dt_s, k3), r1.x, r1.y, valve_cmd).dx;
    let sixth = dt_s / 6.0;
    let next = QuarterCarState(
        x.hull_z_m + sixth * rk4_sum(k1.hull_z_m, k2.hull_z_m, k3.hull_z_m, k4.hull_z_m),
        x.hull_v_mps + sixth * rk4_sum(k1.hull_v_mps, k2.hull_v_mps, k3.hull_v_mps, k4.hull_v_mps),
        x.wheel_z_m + sixth * rk4_sum(k1.wheel_z_m, k2.wheel_z_m, k3.wheel_z_m, k4.wheel_z_m),
        x.wheel_v_mps + sixth * rk4_sum(k1.wheel_v_mps, k2.wheel_v_mps, k3.wheel_v_mps, k4.wheel_v_mps),
        x.valve_opening + sixth * rk4_sum(k1.valve_opening, k2.valve_opening, k3.valve_opening, k4.valve_opening),
    );
    return Step(next, d1.out, r1);
}

struct RunState {
    x: QuarterCarState,
    ctrl: ControllerState,
    acc: Accumulator,
    hull_accel_mps2: f32,
    step: u32,
    diverged: u32,
    comfort: ComfortState,
}

fn is_finite(v: f32) -> bool {
    // NaN fails both comparisons; ±inf fails the bound.
    return abs(v) <= 3.4028234663852886e38;
}

// With SEAT_BANDS, `bands` holds the run's band states and `design` indexes its band filters.
fn quarter_car_advance(p: QuarterCarParams, road: BankRoad, dt_s: f32, run: ptr<function, RunState>, step_end: u32, metrics_from_step: u32, design: u32, bands: ptr<function, BandState>) {
    let static_contact_n = static_contact_force_n(p);
    var road_start = road_at_step(road, (*run).step, dt_s);
    while ((*run).step < step_end && (*run).diverged == 0u) {
        let step = (*run).step;
        let travel_m = p.static_travel_m + (*run).x.wheel_z_m - (*run).x.hull_z_m;
        var ctrl = (*run).ctrl;
        control_update(p.control, p.hsu, &ctrl, step, travel_m, (*run).x.valve_opening,
            (*run).x.hull_v_mps, (*run).x.wheel_v_mps, (*run).hull_accel_mps2);
        (*run).ctrl = ctrl;
        if (p.valve_is_state == 0u) {
            (*run).x.valve_opening = (*run).ctrl.u_cmd;
        }
        let s = quarter_car_rk4_step(p, (*run).x, road, road_start, step, dt_s, (*run).ctrl.u_cmd);
        road_start = s.road_end;
        let out = s.out;
        if (step >= metrics_from_step) {
            var acc = (*run).acc;
            accumulator_sample(&acc, outputs_sample(out, p.static_travel_m, (*run).ctrl),
                static_contact_n);
            (*run).acc = acc;
        }
        let c = comfort_sample(p.comfort, (*run).comfort, out.hull_accel_mps2, step >= metrics_from_step);
        (*run).comfort = c.state;
        if (SEAT_BANDS) {
            bands_sample(design, bands, out.hull_accel_mps2, c.aw, step >= metrics_from_step);
        }
        (*run).hull_accel_mps2 = out.hull_accel_mps2;
        let n = s.next;
        let finite = is_finite(n.hull_z_m) && is_finite(n.hull_v_mps) && is_finite(n.wheel_z_m)
            && is_finite(n.wheel_v_mps) && is_finite(n.valve_opening);
        if (finite) {
            (*run).x = n;
            (*run).step = step + 1u;
        } else {
            (*run).diverged = 1u;
        }
    }
}
