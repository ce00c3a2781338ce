//! An in-plane run between steps: its state (hull, stations, controllers, accumulators), where it
//! starts, and `in_plane_advance`, the loop over steps that every engine and trace runs.

use super::dynamics::{station_roads_at_step, InPlaneOutputs, InPlaneState};
use super::params::InPlaneParams;
use super::rk4::in_plane_rk4_step;
use super::seat::SeatAccumulator;
use crate::metrics::bands::SeatSpectrum;
use crate::metrics::comfort::ComfortState;
use crate::metrics::Accumulator;
use crate::model::control::{control_update, initial_valve_opening, ControllerState};
use crate::model::road::RoadInput;
use crate::real::{Count, Mask, Real};
use crate::study::spec::MAX_STATIONS;

crate::shared_struct! {
    /// Everything an in-plane run carries between steps.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct InPlaneRunState<R: Real> {
        pub x: InPlaneState<R>,
        pub ctrl: [ControllerState<R>; MAX_STATIONS],
        pub station: [Accumulator<R>; MAX_STATIONS],
        pub seat: SeatAccumulator<R>,
        /// Hull acceleration above each station at the previous step (the controllers' sensors).
        pub hull_accel_mps2: [R; MAX_STATIONS],
        pub step: R::Count,
        pub diverged: R::Count,
        pub comfort: ComfortState<R>,
    }
}

// SAFETY: `#[repr(C)]`, 4-byte fields only (f32 and u32, nested and in arrays): no padding.
unsafe impl bytemuck::Zeroable for InPlaneRunState<f32> {}
unsafe impl bytemuck::Pod for InPlaneRunState<f32> {}

/// The state an in-plane run starts from: static equilibrium, valves at u_passive (u_ff for
/// the PID valve).
pub fn in_plane_initial_state<R: Real>(p: &InPlaneParams<R>) -> InPlaneRunState<R> {
    let valve0 = initial_valve_opening(&p.control, p.valve_is_state);
    InPlaneRunState {
        x: InPlaneState {
            valve_opening: [valve0; MAX_STATIONS],
            ..Default::default()
        },
        ctrl: [ControllerState {
            u_cmd: valve0,
            ..Default::default()
        }; MAX_STATIONS],
        ..Default::default()
    }
}

/// `a` where `m` is set, else `b`, component-wise.
#[inline(always)]
fn in_plane_select<R: Real>(
    m: R::Mask,
    a: &InPlaneState<R>,
    b: &InPlaneState<R>,
) -> InPlaneState<R> {
    let mut wheel_z_m = [R::ZERO; MAX_STATIONS];
    let mut wheel_v_mps = [R::ZERO; MAX_STATIONS];
    let mut valve_opening = [R::ZERO; MAX_STATIONS];
    for i in 0..MAX_STATIONS {
        wheel_z_m[i] = R::select(m, a.wheel_z_m[i], b.wheel_z_m[i]);
        wheel_v_mps[i] = R::select(m, a.wheel_v_mps[i], b.wheel_v_mps[i]);
        valve_opening[i] = R::select(m, a.valve_opening[i], b.valve_opening[i]);
    }
    InPlaneState {
        hull_z_m: R::select(m, a.hull_z_m, b.hull_z_m),
        hull_v_mps: R::select(m, a.hull_v_mps, b.hull_v_mps),
        pitch_rad: R::select(m, a.pitch_rad, b.pitch_rad),
        pitch_rate_radps: R::select(m, a.pitch_rate_radps, b.pitch_rate_radps),
        wheel_z_m,
        wheel_v_mps,
        valve_opening,
    }
}

/// Advances an in-plane run over steps `steps` (the counter shared by all lanes), lane by lane
/// up to its `step_end` or until it diverges, in the quarter-car's order per step: every
/// station's controller, the RK4 step, the metrics samples from `metrics_from_step` on, and
/// `observe(step, state, outputs)` for traces. A lane that has ended keeps its integrated state
/// and metrics (its controller memory, which nothing reads again, goes on updating). Every
/// running lane starts at `steps.start`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn in_plane_advance<R: Real>(
    p: &InPlaneParams<R>,
    road: &impl RoadInput<R>,
    dt_s: R,
    run: &mut InPlaneRunState<R>,
    steps: std::ops::Range<u32>,
    step_end: R::Count,
    metrics_from_step: R::Count,
    bands: &mut impl SeatSpectrum<R>,
    mut observe: impl FnMut(u32, &InPlaneState<R>, &InPlaneOutputs<R>),
) {
    let n = p.stations as usize;
    let mut roads_start = station_roads_at_step(p, road, steps.start, dt_s);
    for step in steps {
        let active = step_end.above(step) & !run.diverged.nonzero();
        if !active.any() {
            break;
        }
        let x = run.x;
        let mut x_step = x;
        let mut cmd = [R::ZERO; MAX_STATIONS];
        for (i, cmd_i) in cmd.iter_mut().enumerate().take(n) {
            let a = p.station_position_m[i];
            let travel_m = p.static_travel_m[i] + x.wheel_z_m[i] - (x.hull_z_m + a * x.pitch_rad);
            control_update(
                &p.control,
                &p.hsu,
                &mut run.ctrl[i],
                step,
                travel_m,
                x.valve_opening[i],
                x.hull_v_mps + a * x.pitch_rate_radps,
                x.wheel_v_mps[i],
                run.hull_accel_mps2[i],
            );
            *cmd_i = run.ctrl[i].u_cmd;
            if p.valve_is_state == 0 {
                x_step.valve_opening[i] = *cmd_i;
            }
        }
        let (next, out, roads_end) =
            in_plane_rk4_step(p, &x_step, road, &roads_start, step, dt_s, &cmd);
        roads_start = roads_end;
        observe(step, &x_step, &out);
        let sampled = active & !metrics_from_step.above(step);
        let aw = run
            .comfort
            .comfort_sample(&p.comfort, out.seat_accel_mps2, active, sampled);
        bands.sample(out.seat_accel_mps2, aw, active, sampled);
        run.seat.sample(
            out.seat_accel_mps2,
            x_step.pitch_rate_radps,
            out.pitch_accel_radps2,
            sampled,
        );
        for i in 0..n {
            let s = &out.station[i];
            run.station[i].sample(
                &s.sample(p.static_travel_m[i], &run.ctrl[i]),
                p.static_contact_force_n[i],
                sampled,
            );
        }
        for i in 0..n {
            run.hull_accel_mps2[i] = out.station[i].hull_accel_mps2;
        }
        let mut finite = next.hull_z_m.is_finite()
            & next.hull_v_mps.is_finite()
            & next.pitch_rad.is_finite()
            & next.pitch_rate_radps.is_finite();
        for i in 0..n {
            finite = finite
                & next.wheel_z_m[i].is_finite()
                & next.wheel_v_mps[i].is_finite()
                & next.valve_opening[i].is_finite();
        }
        let advanced = active & finite;
        run.x = in_plane_select(advanced, &next, &x);
        run.step = R::Count::select(advanced, R::Count::splat(step + 1), run.step);
        run.diverged = R::Count::select(active & !finite, R::Count::splat(1), run.diverged);
    }
}
