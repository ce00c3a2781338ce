// The in-plane tracked vehicle: twin of the Rust in src/model/in_plane/. Arrays hold up to MAX_STATIONS
// stations; functions copy value arrays into `var`s where they index them at run time.

const MAX_STATIONS: u32 = 8u;
const UNITS_PER_STATION: f32 = 2.0;

struct InPlaneParams {
    hsu: HsuParams,
    control: ControlParams,
    stations: u32,
    valve_is_state: u32,
    hull_mass_kg: f32,
    inv_hull_mass_per_kg: f32,
    inv_pitch_inertia_per_kgm2: f32,
    inv_station_unsprung_mass_per_kg: f32,
    station_unsprung_mass_kg: f32,
    station_contact_stiffness_n_per_m: f32,
    station_contact_damping_ns_per_m: f32,
    gravity_mps2: f32,
    driver_position_m: f32,
    station_position_m: array<f32, 8>,
    front_offset_m: array<f32, 8>,
    static_travel_m: array<f32, 8>,
    static_contact_deflection_m: array<f32, 8>,
    static_contact_force_n: array<f32, 8>,
    comfort: ComfortFilters,
}

struct InPlaneState {
    hull_z_m: f32,
    hull_v_mps: f32,
    pitch_rad: f32,
    pitch_rate_radps: f32,
    wheel_z_m: array<f32, 8>,
    wheel_v_mps: array<f32, 8>,
    valve_opening: array<f32, 8>,
}

struct InPlaneOutputs {
    hull_accel_mps2: f32,
    pitch_accel_radps2: f32,
    seat_accel_mps2: f32,
    // Each station reports the quarter-car's outputs (the hull above it, the lumped contact,
    // one unit's damper).
    station: array<QuarterCarOutputs, 8>,
}

struct StationRoads {
    z_m: array<f32, 8>,
    rate_mps: array<f32, 8>,
}

fn station_roads(p: InPlaneParams, road: BankRoad, t_s: f32) -> StationRoads {
    var front = p.front_offset_m;
    var r: StationRoads;
    for (var i = 0u; i < MAX_STATIONS; i = i + 1u) {
        if (i < p.stations) {
            let x_m = road.speed_mps * t_s - front[i];
            let zs = terrain_sample(road, x_m);
            r.z_m[i] = zs.x;
            r.rate_mps[i] = road.speed_mps * zs.y;
        } else {
            r.z_m[i] = 0.0;
            r.rate_mps[i] = 0.0;
        }
    }
    return r;
}

struct InPlaneDerivative {
    dx: InPlaneState,
    out: InPlaneOutputs,
}

fn in_plane_derivative(p: InPlaneParams, x_in: InPlaneState, roads_in: StationRoads, valve_cmd_in: array<f32, 8>) -> InPlaneDerivative {
    var x = x_in;
    var roads = roads_in;
    var valve_cmd = valve_cmd_in;
    var pos = p.station_position_m;
    var travel0 = p.static_travel_m;
    var deflection0 = p.static_contact_deflection_m;
    let units = UNITS_PER_STATION;
    var total_n = 0.0;
    var moment_nm = 0.0;
    var dx: InPlaneState;
    var out: InPlaneOutputs;
    for (var i = 0u; i < p.stations; i = i + 1u) {
        let a = pos[i];
        let hull_z = x.hull_z_m + a * x.pitch_rad;
        let hull_v = x.hull_v_mps + a * x.pitch_rate_radps;
        let travel_m = travel0[i] + x.wheel_z_m[i] - hull_z;
        let travel_rate_mps = x.wheel_v_mps[i] - hull_v;
        let u = unit_force(p.hsu, travel_m, travel_rate_mps, x.valve_opening[i]);
        let station_n = units * u.total_n;
        let contact_n = unilateral_contact_n(p.station_contact_stiffness_n_per_m, p.station_contact_damping_ns_per_m,
            deflection0[i], roads.z_m[i], roads.rate_mps[i], x.wheel_z_m[i], x.wheel_v_mps[i]);
        total_n = total_n + station_n;
        moment_nm = moment_nm + a * station_n;
        dx.wheel_z_m[i] = x.wheel_v_mps[i];
        dx.wheel_v_mps[i] = (contact_n - station_n) * p.inv_station_unsprung_mass_per_kg - p.gravity_mps2;
        if (p.valve_is_state != 0u) {
            dx.valve_opening[i] = (valve_cmd[i] - x.valve_opening[i]) * p.control.inv_valve_time_constant_per_s;
        } else {
            dx.valve_opening[i] = 0.0;
        }
        out.station[i] = QuarterCarOutputs(0.0, travel_m, travel_rate_mps, contact_n, u.damper_n, u.damper_dp_pa,
            u.gas_pressure_pa, u.stop_contact);
    }
    let hull_accel_mps2 = total_n * p.inv_hull_mass_per_kg - p.gravity_mps2;
    let pitch_accel_radps2 = moment_nm * p.inv_pitch_inertia_per_kgm2;
    dx.hull_z_m = x.hull_v_mps;
    dx.hull_v_mps = hull_accel_mps2;
    dx.pitch_rad = x.pitch_rate_radps;
    dx.pitch_rate_radps = pitch_accel_radps2;
    for (var i = 0u; i < p.stations; i = i + 1u) {
        out.station[i].hull_accel_mps2 = hull_accel_mps2 + pos[i] * pitch_accel_radps2;
    }
    out.hull_accel_mps2 = hull_accel_mps2;
    out.pitch_accel_radps2 = pitch_accel_radps2;
    out.seat_accel_mps2 = hull_accel_mps2 + p.driver_position_m * pitch_accel_radps2;
    return InPlaneDerivative(dx, out);
}

fn in_plane_axpy(x_in: InPlaneState, h: f32, k_in: InPlaneState) -> InPlaneState {
    var x = x_in;
    var k = k_in;
    var r: InPlaneState;
    r.hull_z_m = x.hull_z_m + h * k.hull_z_m;
    r.hull_v_mps = x.hull_v_mps + h * k.hull_v_mps;
    r.pitch_rad = x.pitch_rad + h * k.pitch_rad;
    r.pitch_rate_radps = x.pitch_rate_radps + h * k.pitch_rate_radps;
    for (var i = 0u; i < MAX_STATIONS; i = i + 1u) {
        r.wheel_z_m[i] = x.wheel_z_m[i] + h * k.wheel_z_m[i];
        r.wheel_v_mps[i] = x.wheel_v_mps[i] + h * k.wheel_v_mps[i];
        r.valve_opening[i] = x.valve_opening[i] + h * k.valve_opening[i];
    }
    return r;
}

fn in_plane_rk4_combine(x_in: InPlaneState, dt_s: f32, k1_in: InPlaneState, k2_in: InPlaneState, k3_in: InPlaneState, k4_in: InPlaneState) -> InPlaneState {
    var x = x_in;
    var k1 = k1_in;
    var k2 = k2_in;
    var k3 = k3_in;
    var k4 = k4_in;
    let sixth = dt_s / 6.0;
    var r: InPlaneState;
    r.hull_z_m = x.hull_z_m + sixth * rk4_sum(k1.hull_z_m, k2.hull_z_m, k3.hull_z_m, k4.hull_z_m);
    r.hull_v_mps = x.hull_v_mps + sixth * rk4_sum(k1.hull_v_mps, k2.hull_v_mps, k3.hull_v_mps, k4.hull_v_mps);
    r.pitch_rad = x.pitch_rad + sixth * rk4_sum(k1.pitch_rad, k2.pitch_rad, k3.pitch_rad, k4.pitch_rad);
    r.pitch_rate_radps = x.pitch_rate_radps + sixth * rk4_sum(k1.pitch_rate_radps, k2.pitch_rate_radps, k3.pitch_rate_radps, k4.pitch_rate_radps);
    for (var i = 0u; i < MAX_STATIONS; i = i + 1u) {
        r.wheel_z_m[i] = x.wheel_z_m[i] + sixth * rk4_sum(k1.wheel_z_m[i], k2.wheel_z_m[i], k3.wheel_z_m[i], k4.wheel_z_m[i]);
        r.wheel_v_mps[i] = x.wheel_v_mps[i] + sixth * rk4_sum(k1.wheel_v_mps[i], k2.wheel_v_mps[i], k3.wheel_v_mps[i], k4.wheel_v_mps[i]);
        r.valve_opening[i] = x.valve_opening[i] + sixth * rk4_sum(k1.valve_opening[i], k2.valve_opening[i], k3.valve_opening[i], k4.valve_opening[i]);
    }
    return r;
}

struct InPlaneStep {
    next: InPlaneState,
    out: InPlaneOutputs,
    roads_end: StationRoads,
}

fn station_roads_at_step(p: InPlaneParams, road: BankRoad, step: u32, dt_s: f32) -> StationRoads {
    return station_roads(p, road, f32(step) * dt_s);
}

// The station roads at the step's start come in, those at its end (the next step's start) go out.
fn in_plane_rk4_step(p: InPlaneParams, x: InPlaneState, road: BankRoad, roads_start: StationRoads, step: u32, dt_s: f32, valve_cmd: array<f32, 8>) -> InPlaneStep {
    let half = 0.5;
    let rh = station_roads(p, road, (f32(step) + half) * dt_s);
    let r1 = station_roads_at_step(p, road, step + 1u, dt_s);
    let d1 = in_plane_derivative(p, x, roads_start, valve_cmd);
    let k2 = in_plane_derivative(p, in_plane_axpy(x, half * dt_s, d1.dx), rh, valve_cmd).dx;
    let k3 = in_plane_derivative(p, in_plane_axpy(x, half * dt_s, k2), rh, valve_cmd).dx;
    let k4 = in_plane_derivative(p, in_plane_axpy(x, dt_s, k3), r1, valve_cmd).dx;
    return InPlaneStep(in_plane_rk4_combine(x, dt_s, d1.dx, k2, k3, k4), d1.out, r1);
}

struct SeatAccumulator {
    samples: u32,
    accel_sq: KahanSum,
    accel_peak: f32,
    pitch_rate_sq: KahanSum,
    pitch_rate_peak: f32,
    pitch_accel_sq: KahanSum,
    pitch_accel_peak: f32,
}

fn seat_sample(a: ptr<function, SeatAccumulator>, seat_accel_mps2: f32, pitch_rate_radps: f32, pitch_accel_radps2: f32) {
    (*a).samples = (*a).samples + 1u;
    (*a).accel_sq = kahan_add((*a).accel_sq, seat_accel_mps2 * seat_accel_mps2);
    (*a).accel_peak = max((*a).accel_peak, abs(seat_accel_mps2));
    (*a).pitch_rate_sq = kahan_add((*a).pitch_rate_sq, pitch_rate_radps * pitch_rate_radps);
    (*a).pitch_rate_peak = max((*a).pitch_rate_peak, abs(pitch_rate_radps));
    (*a).pitch_accel_sq = kahan_add((*a).pitch_accel_sq, pitch_accel_radps2 * pitch_accel_radps2);
    (*a).pitch_accel_peak = max((*a).pitch_accel_peak, abs(pitch_accel_radps2));
}

struct InPlaneRunState {
    x: InPlaneState,
    ctrl: array<ControllerState, 8>,
    station: array<Accumulator, 8>,
    seat: SeatAccumulator,
    hull_accel_mps2: array<f32, 8>,
    step: u32,
    diverged: u32,
    comfort: ComfortState,
}

// With SEAT_BANDS, `bands` holds the run's band states and `design` indexes its band filters.
fn in_plane_advance(p: InPlaneParams, road: BankRoad, dt_s: f32, run: ptr<function, InPlaneRunState>, step_end: u32, metrics_from_step: u32, design: u32, bands: ptr<function, BandState>) {
    var pos = p.station_position_m;
    var travel0 = p.static_travel_m;
    var contact0 = p.static_contact_force_n;
    var roads_start = station_roads_at_step(p, road, (*run).step, dt_s);
    while ((*run).step < step_end && (*run).diverged == 0u) {
        let step = (*run).step;
        let x = (*run).x;
        var x_step = x;
        var cmd: array<f32, 8>;
        for (var i = 0u; i < p.stations; i = i + 1u) {
            let a = pos[i];
            let travel_m = travel0[i] + x_step.wheel_z_m[i] - (x.hull_z_m + a * x.pitch_rad);
            var ctrl = (*run).ctrl[i];
            control_update(p.control, p.hsu, &ctrl, step, travel_m, x_step.valve_opening[i],
                x.hull_v_mps + a * x.pitch_rate_radps, x_step.wheel_v_mps[i], (*run).hull_accel_mps2[i]);
            (*run).ctrl[i] = ctrl;
            cmd[i] = ctrl.u_cmd;
        }
        if (p.valve_is_state == 0u) {
            for (var i = 0u; i < p.stations; i = i + 1u) {
                x_step.valve_opening[i] = cmd[i];
            }
        }
        let s = in_plane_rk4_step(p, x_step, road, roads_start, step, dt_s, cmd);
        roads_start = s.roads_end;
        var out = s.out;
        let c = comfort_sample(p.comfort, (*run).comfort, out.seat_accel_mps2, step >= metrics_from_step);
        (*run).comfort = c.state;
        if (SEAT_BANDS) {
            bands_sample(design, bands, out.seat_accel_mps2, c.aw, step >= metrics_from_step);
        }
        if (step >= metrics_from_step) {
            var seat = (*run).seat;
            seat_sample(&seat, out.seat_accel_mps2, x_step.pitch_rate_radps, out.pitch_accel_radps2);
            (*run).seat = seat;
            for (var i = 0u; i < p.stations; i = i + 1u) {
                var acc = (*run).station[i];
                accumulator_sample(&acc, outputs_sample(out.station[i], travel0[i], (*run).ctrl[i]),
                    contact0[i]);
                (*run).station[i] = acc;
            }
        }
        for (var i = 0u; i < p.stations; i = i + 1u) {
            (*run).hull_accel_mps2[i] = out.station[i].hull_accel_mps2;
        }
        var n = s.next;
        var finite = is_finite(n.hull_z_m) && is_finite(n.hull_v_mps) && is_finite(n.pitch_rad)
            && is_finite(n.pitch_rate_radps);
        for (var i = 0u; i < p.stations; i = i + 1u) {
            finite = finite && is_finite(n.wheel_z_m[i]) && is_finite(n.wheel_v_mps[i]) && is_finite(n.valve_opening[i]);
        }
        if (finite) {
            (*run).x = n;
            (*run).step = step + 1u;
        } else {
            (*run).diverged = 1u;
        }
    }
}
