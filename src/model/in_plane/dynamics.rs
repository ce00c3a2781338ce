//! The in-plane equations of motion (DESIGN §3.4): the state, the roads under the stations and
//! the derivative, M z̈ = Σ F_u,i − M g, I θ̈ = Σ a_i F_u,i, m_u,i z̈_u,i = F_c,i − F_u,i − m_u,i g.

use super::params::{InPlaneParams, UNITS_PER_STATION};
use crate::model::hsu::unit_force;
use crate::model::quarter_car::unilateral_contact_n;
use crate::model::road::RoadInput;
use crate::real::{Mask, Real};
use crate::study::spec::MAX_STATIONS;

crate::shared_struct! {
    /// Dynamic state: hull heave and pitch from static, and per station the wheel and its valve.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    pub struct InPlaneState<R> {
        pub hull_z_m: R,
        pub hull_v_mps: R,
        pub pitch_rad: R,
        pub pitch_rate_radps: R,
        pub wheel_z_m: [R; MAX_STATIONS],
        pub wheel_v_mps: [R; MAX_STATIONS],
        pub valve_opening: [R; MAX_STATIONS],
    }
}

/// What one station does at an instant: the quarter-car's outputs, with the hull above the
/// station, the lumped station's contact force and one unit's damper quantities.
pub type StationOutputs<R> = crate::model::quarter_car::QuarterCarOutputs<R>;

/// Outputs of the in-plane derivative.
#[derive(Clone, Copy, Debug)]
pub struct InPlaneOutputs<R: Real> {
    pub hull_accel_mps2: R,
    pub pitch_accel_radps2: R,
    /// z̈ + a_d θ̈ at the driver's seat, m/s².
    pub seat_accel_mps2: R,
    pub station: [StationOutputs<R>; MAX_STATIONS],
}

/// The roads under the stations at time t: station i reads x = V t − (a_1 − a_i).
#[inline(always)]
pub fn station_roads<R: Real>(
    p: &InPlaneParams<R>,
    road: &impl RoadInput<R>,
    t_s: R,
) -> [(R, R); MAX_STATIONS] {
    let mut roads = [(R::ZERO, R::ZERO); MAX_STATIONS];
    for (i, r) in roads.iter_mut().enumerate().take(p.stations as usize) {
        *r = road.road_behind(t_s, p.front_offset_m[i]);
    }
    roads
}

/// The roads under the stations at t_k = k dt (step k's start, step k − 1's end).
#[inline(always)]
pub fn station_roads_at_step<R: Real>(
    p: &InPlaneParams<R>,
    road: &impl RoadInput<R>,
    step: u32,
    dt_s: R,
) -> [(R, R); MAX_STATIONS] {
    station_roads(p, road, R::from_f64(step as f64) * dt_s)
}

/// State derivative of the in-plane vehicle; `valve_cmd` holds each station's command.
#[inline(always)]
pub fn in_plane_derivative<R: Real>(
    p: &InPlaneParams<R>,
    x: &InPlaneState<R>,
    roads: &[(R, R); MAX_STATIONS],
    valve_cmd: &[R; MAX_STATIONS],
) -> (InPlaneState<R>, InPlaneOutputs<R>) {
    let units = R::from_f64(UNITS_PER_STATION);
    let mut total_n = R::ZERO;
    let mut moment_nm = R::ZERO;
    // Each station's outputs; `hull_accel_mps2` holds the station's position until the hull's
    // accelerations are known.
    let mut station = [StationOutputs {
        hull_accel_mps2: R::ZERO,
        travel_m: R::ZERO,
        travel_rate_mps: R::ZERO,
        contact_force_n: R::ZERO,
        damper_n: R::ZERO,
        damper_dp_pa: R::ZERO,
        gas_pressure_pa: R::ZERO,
        stop_contact: R::Mask::splat(false),
    }; MAX_STATIONS];
    let mut dx = InPlaneState::default();
    for i in 0..p.stations as usize {
        let a = p.station_position_m[i];
        let hull_z = x.hull_z_m + a * x.pitch_rad;
        let hull_v = x.hull_v_mps + a * x.pitch_rate_radps;
        let travel_m = p.static_travel_m[i] + x.wheel_z_m[i] - hull_z;
        let travel_rate_mps = x.wheel_v_mps[i] - hull_v;
        let u = unit_force(&p.hsu, travel_m, travel_rate_mps, x.valve_opening[i]);
        let station_n = units * u.total_n;
        let (road_z, road_rate) = roads[i];
        let contact_n = unilateral_contact_n(
            p.station_contact_stiffness_n_per_m,
            p.station_contact_damping_ns_per_m,
            p.static_contact_deflection_m[i],
            road_z,
            road_rate,
            x.wheel_z_m[i],
            x.wheel_v_mps[i],
        );
        total_n = total_n + station_n;
        moment_nm = moment_nm + a * station_n;
        dx.wheel_z_m[i] = x.wheel_v_mps[i];
        dx.wheel_v_mps[i] =
            (contact_n - station_n) * p.inv_station_unsprung_mass_per_kg - p.gravity_mps2;
        dx.valve_opening[i] = if p.valve_is_state != 0 {
            (valve_cmd[i] - x.valve_opening[i]) * p.control.inv_valve_time_constant_per_s
        } else {
            R::ZERO
        };
        station[i] = StationOutputs {
            hull_accel_mps2: a,
            travel_m,
            travel_rate_mps,
            contact_force_n: contact_n,
            damper_n: u.damper_n,
            damper_dp_pa: u.damper_dp_pa,
            gas_pressure_pa: u.gas_pressure_pa,
            stop_contact: u.stop_contact,
        };
    }
    let hull_accel_mps2 = total_n * p.inv_hull_mass_per_kg - p.gravity_mps2;
    let pitch_accel_radps2 = moment_nm * p.inv_pitch_inertia_per_kgm2;
    dx.hull_z_m = x.hull_v_mps;
    dx.hull_v_mps = hull_accel_mps2;
    dx.pitch_rad = x.pitch_rate_radps;
    dx.pitch_rate_radps = pitch_accel_radps2;
    for s in station.iter_mut() {
        s.hull_accel_mps2 = hull_accel_mps2 + s.hull_accel_mps2 * pitch_accel_radps2;
    }
    (
        dx,
        InPlaneOutputs {
            hull_accel_mps2,
            pitch_accel_radps2,
            seat_accel_mps2: hull_accel_mps2 + p.driver_position_m * pitch_accel_radps2,
            station,
        },
    )
}
