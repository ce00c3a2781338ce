//! One classical RK4 step of the in-plane state, with the roads under the stations at the step's
//! start, middle and end.

use super::dynamics::{
    in_plane_derivative, station_roads, station_roads_at_step, InPlaneOutputs, InPlaneState,
};
use super::params::InPlaneParams;
use crate::model::road::RoadInput;
use crate::real::Real;
use crate::study::spec::MAX_STATIONS;

/// x + h k, component-wise.
#[inline(always)]
pub fn in_plane_axpy<R: Real>(x: &InPlaneState<R>, h: R, k: &InPlaneState<R>) -> InPlaneState<R> {
    let mut wheel_z_m = [R::ZERO; MAX_STATIONS];
    let mut wheel_v_mps = [R::ZERO; MAX_STATIONS];
    let mut valve_opening = [R::ZERO; MAX_STATIONS];
    for i in 0..MAX_STATIONS {
        wheel_z_m[i] = x.wheel_z_m[i] + h * k.wheel_z_m[i];
        wheel_v_mps[i] = x.wheel_v_mps[i] + h * k.wheel_v_mps[i];
        valve_opening[i] = x.valve_opening[i] + h * k.valve_opening[i];
    }
    InPlaneState {
        hull_z_m: x.hull_z_m + h * k.hull_z_m,
        hull_v_mps: x.hull_v_mps + h * k.hull_v_mps,
        pitch_rad: x.pitch_rad + h * k.pitch_rad,
        pitch_rate_radps: x.pitch_rate_radps + h * k.pitch_rate_radps,
        wheel_z_m,
        wheel_v_mps,
        valve_opening,
    }
}

/// x + dt/6 (k1 + 2 k2 + 2 k3 + k4), component-wise.
#[inline(always)]
fn in_plane_rk4_combine<R: Real>(
    x: &InPlaneState<R>,
    dt_s: R,
    k: [&InPlaneState<R>; 4],
) -> InPlaneState<R> {
    use crate::model::quarter_car::rk4_sum;
    let sixth = dt_s / R::from_f64(6.0);
    let [k1, k2, k3, k4] = k;
    let mut wheel_z_m = [R::ZERO; MAX_STATIONS];
    let mut wheel_v_mps = [R::ZERO; MAX_STATIONS];
    let mut valve_opening = [R::ZERO; MAX_STATIONS];
    for i in 0..MAX_STATIONS {
        wheel_z_m[i] = x.wheel_z_m[i]
            + sixth
                * rk4_sum(
                    k1.wheel_z_m[i],
                    k2.wheel_z_m[i],
                    k3.wheel_z_m[i],
                    k4.wheel_z_m[i],
                );
        wheel_v_mps[i] = x.wheel_v_mps[i]
            + sixth
                * rk4_sum(
                    k1.wheel_v_mps[i],
                    k2.wheel_v_mps[i],
                    k3.wheel_v_mps[i],
                    k4.wheel_v_mps[i],
                );
        valve_opening[i] = x.valve_opening[i]
            + sixth
                * rk4_sum(
                    k1.valve_opening[i],
                    k2.valve_opening[i],
                    k3.valve_opening[i],
                    k4.valve_opening[i],
                );
    }
    InPlaneState {
        hull_z_m: x.hull_z_m + sixth * rk4_sum(k1.hull_z_m, k2.hull_z_m, k3.hull_z_m, k4.hull_z_m),
        hull_v_mps: x.hull_v_mps
            + sixth * rk4_sum(k1.hull_v_mps, k2.hull_v_mps, k3.hull_v_mps, k4.hull_v_mps),
        pitch_rad: x.pitch_rad
            + sixth * rk4_sum(k1.pitch_rad, k2.pitch_rad, k3.pitch_rad, k4.pitch_rad),
        pitch_rate_radps: x.pitch_rate_radps
            + sixth
                * rk4_sum(
                    k1.pitch_rate_radps,
                    k2.pitch_rate_radps,
                    k3.pitch_rate_radps,
                    k4.pitch_rate_radps,
                ),
        wheel_z_m,
        wheel_v_mps,
        valve_opening,
    }
}

/// Classical RK4 over one step from t_k = k dt, given the station roads at t_k; returns the new
/// state, the outputs at the step's start (the k1 evaluation) and the station roads at t_k+1,
/// which are the next step's start (the quarter-car's order).
#[inline(always)]
pub fn in_plane_rk4_step<R: Real>(
    p: &InPlaneParams<R>,
    x: &InPlaneState<R>,
    road: &impl RoadInput<R>,
    roads_start: &[(R, R); MAX_STATIONS],
    step: u32,
    dt_s: R,
    valve_cmd: &[R; MAX_STATIONS],
) -> (InPlaneState<R>, InPlaneOutputs<R>, [(R, R); MAX_STATIONS]) {
    let half = R::from_f64(0.5);
    let rh = station_roads(p, road, (R::from_f64(step as f64) + half) * dt_s);
    let r1 = station_roads_at_step(p, road, step + 1, dt_s);
    let (k1, out) = in_plane_derivative(p, x, roads_start, valve_cmd);
    let (k2, _) = in_plane_derivative(p, &in_plane_axpy(x, half * dt_s, &k1), &rh, valve_cmd);
    let (k3, _) = in_plane_derivative(p, &in_plane_axpy(x, half * dt_s, &k2), &rh, valve_cmd);
    let (k4, _) = in_plane_derivative(p, &in_plane_axpy(x, dt_s, &k3), &r1, valve_cmd);
    (in_plane_rk4_combine(x, dt_s, [&k1, &k2, &k3, &k4]), out, r1)
}
