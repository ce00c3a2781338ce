//! The quarter-car (DESIGN §3.3): sprung mass on one hydro-gas unit, unsprung mass on a
//! unilateral wheel–track–ground contact; classical RK4 with the controller held over each step.
//!
//! m_s z̈_s = F_u − m_s g,  m_u z̈_u = F_c − F_u − m_u g,
//! F_c = max(0, k_t (z_r − z_u + d_t) + c_t (ż_r − ż_u)), δ = δ_static + z_u − z_s.

use crate::metrics::bands::{NoBands, SeatSpectrum};
use crate::metrics::comfort::{ComfortFilters, ComfortState};
use crate::metrics::{Accumulator, Metrics, Sample};
use crate::model::characteristics::{linearise, Linearised};
use crate::model::control::{
    control_update, initial_valve_opening, valve_is_state, ControlParams, ControllerState,
};
use crate::model::hsu::{static_travel_m, NoEquilibrium};
use crate::model::hsu::{unit_force, HsuParams};
use crate::model::road::RoadInput;
use crate::model::vehicle::{DetailColumn, Finished, RunEnd, VehicleModel};
use crate::real::{Count, Mask, Real, Scalar};
use crate::study::spec::{Model, G_MPS2};

crate::shared_struct! {
    /// Quarter-car parameters in the engine's precision, laid out as the shaders' `QuarterCarParams`.
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct QuarterCarParams<R> {
        pub hsu: HsuParams<R>,
        pub control: ControlParams<R>,
        pub sprung_mass_kg: R,
        pub unsprung_mass_kg: R,
        /// 1/m_s and 1/m_u, 1/kg.
        pub inv_sprung_mass_per_kg: R,
        pub inv_unsprung_mass_per_kg: R,
        pub contact_stiffness_n_per_m: R,
        pub contact_damping_ns_per_m: R,
        pub gravity_mps2: R,
        /// δ at static equilibrium, m.
        pub static_travel_m: R,
        /// d_t = (m_s + m_u) g / k_t, m.
        pub static_contact_deflection_m: R,
        /// 1 when the valve opening is an integrated state (the PID valve's first-order lag).
        pub valve_is_state: u32,
        /// The seat's (sprung mass's) comfort filters.
        pub comfort: ComfortFilters<R>,
    } gather
}

// SAFETY: `#[repr(C)]` structs of 4-byte fields only (f32 and u32, nested likewise): no padding,
// every bit pattern valid.
unsafe impl bytemuck::Zeroable for QuarterCarParams<f32> {}
unsafe impl bytemuck::Pod for QuarterCarParams<f32> {}

impl<R: Real> QuarterCarParams<R> {
    /// Builds the run parameters, solving the static equilibrium in f64.
    pub fn new(m: &Model) -> Result<Self, NoEquilibrium> {
        let hsu64 = HsuParams::<f64>::new(&m.suspension);
        let load_n = m.vehicle.sprung_mass_kg * G_MPS2;
        let static_travel = static_travel_m(&hsu64, load_n)?;
        let f = R::from_f64;
        Ok(QuarterCarParams {
            hsu: HsuParams::new(&m.suspension),
            control: ControlParams::new(&m.control, m.simulation.dt_s),
            sprung_mass_kg: f(m.vehicle.sprung_mass_kg),
            unsprung_mass_kg: f(m.vehicle.unsprung_mass_kg),
            inv_sprung_mass_per_kg: f(1.0 / m.vehicle.sprung_mass_kg),
            inv_unsprung_mass_per_kg: f(1.0 / m.vehicle.unsprung_mass_kg),
            contact_stiffness_n_per_m: f(m.vehicle.contact_stiffness_n_per_m),
            contact_damping_ns_per_m: f(m.vehicle.contact_damping_ns_per_m),
            gravity_mps2: f(G_MPS2),
            static_travel_m: f(static_travel),
            static_contact_deflection_m: f((m.vehicle.sprung_mass_kg + m.vehicle.unsprung_mass_kg)
                * G_MPS2
                / m.vehicle.contact_stiffness_n_per_m),
            valve_is_state: valve_is_state(&m.control),
            comfort: ComfortFilters::new(m.simulation.dt_s),
        })
    }

    /// Contact force at rest, (m_s + m_u) g, N.
    pub fn static_contact_force_n(&self) -> R {
        (self.sprung_mass_kg + self.unsprung_mass_kg) * self.gravity_mps2
    }
}

crate::shared_struct! {
    /// Dynamic state: displacements from static equilibrium, velocities, and the valve opening.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    pub struct QuarterCarState<R> {
        pub hull_z_m: R,
        pub hull_v_mps: R,
        pub wheel_z_m: R,
        pub wheel_v_mps: R,
        pub valve_opening: R,
    }
}

/// What the derivative also knows at a state (also what each in-plane station reports, where
/// `hull_accel_mps2` is the hull above the station, the contact force the lumped station's and
/// the damper quantities one unit's).
#[derive(Clone, Copy, Debug)]
pub struct QuarterCarOutputs<R: Real> {
    pub hull_accel_mps2: R,
    pub travel_m: R,
    pub travel_rate_mps: R,
    pub contact_force_n: R,
    pub damper_n: R,
    pub damper_dp_pa: R,
    pub gas_pressure_pa: R,
    pub stop_contact: R::Mask,
}

/// Unilateral contact F_c = max(0, k_t (z_r − z_u + d_t) + c_t (ż_r − ż_u)), with z_u measured
/// from static and d_t the static deflection; shared by the quarter-car and every in-plane
/// station.
#[inline(always)]
pub fn unilateral_contact_n<R: Real>(
    stiffness_n_per_m: R,
    damping_ns_per_m: R,
    static_deflection_m: R,
    road_z_m: R,
    road_rate_mps: R,
    wheel_z_m: R,
    wheel_v_mps: R,
) -> R {
    (stiffness_n_per_m * (road_z_m - wheel_z_m + static_deflection_m)
        + damping_ns_per_m * (road_rate_mps - wheel_v_mps))
        .max(R::ZERO)
}

/// The quarter-car's contact (see [`unilateral_contact_n`]).
#[inline(always)]
pub fn contact_force_n<R: Real>(
    p: &QuarterCarParams<R>,
    road_z_m: R,
    road_rate_mps: R,
    wheel_z_m: R,
    wheel_v_mps: R,
) -> R {
    unilateral_contact_n(
        p.contact_stiffness_n_per_m,
        p.contact_damping_ns_per_m,
        p.static_contact_deflection_m,
        road_z_m,
        road_rate_mps,
        wheel_z_m,
        wheel_v_mps,
    )
}

impl<R: Real> QuarterCarOutputs<R> {
    /// What the metrics take from these outputs: travel from static, damper power F_d δ̇, and
    /// from the controller `ctrl` whether the valve command was clipped or open on purpose.
    #[inline(always)]
    pub fn sample(&self, static_travel_m: R, ctrl: &ControllerState<R>) -> Sample<R> {
        Sample {
            accel_mps2: self.hull_accel_mps2,
            travel_from_static_m: self.travel_m - static_travel_m,
            stop_contact: self.stop_contact,
            contact_force_n: self.contact_force_n,
            damper_power_w: self.damper_n * self.travel_rate_mps,
            damper_dp_pa: self.damper_dp_pa,
            gas_pressure_pa: self.gas_pressure_pa,
            valve_clipped: ctrl.clipped.nonzero(),
            valve_open: ctrl.open.nonzero(),
        }
    }
}

/// State derivative of the quarter-car; `valve_cmd` is the held command (the valve's target).
#[inline(always)]
pub fn quarter_car_derivative<R: Real>(
    p: &QuarterCarParams<R>,
    x: &QuarterCarState<R>,
    road_z_m: R,
    road_rate_mps: R,
    valve_cmd: R,
) -> (QuarterCarState<R>, QuarterCarOutputs<R>) {
    let travel_m = p.static_travel_m + x.wheel_z_m - x.hull_z_m;
    let travel_rate_mps = x.wheel_v_mps - x.hull_v_mps;
    let unit = unit_force(&p.hsu, travel_m, travel_rate_mps, x.valve_opening);
    let contact_n = contact_force_n(p, road_z_m, road_rate_mps, x.wheel_z_m, x.wheel_v_mps);
    let hull_accel_mps2 = unit.total_n * p.inv_sprung_mass_per_kg - p.gravity_mps2;
    let wheel_accel_mps2 = (contact_n - unit.total_n) * p.inv_unsprung_mass_per_kg - p.gravity_mps2;
    let valve_rate = if p.valve_is_state != 0 {
        (valve_cmd - x.valve_opening) * p.control.inv_valve_time_constant_per_s
    } else {
        R::ZERO
    };
    (
        QuarterCarState {
            hull_z_m: x.hull_v_mps,
            hull_v_mps: hull_accel_mps2,
            wheel_z_m: x.wheel_v_mps,
            wheel_v_mps: wheel_accel_mps2,
            valve_opening: valve_rate,
        },
        QuarterCarOutputs {
            hull_accel_mps2,
            travel_m,
            travel_rate_mps,
            contact_force_n: contact_n,
            damper_n: unit.damper_n,
            damper_dp_pa: unit.damper_dp_pa,
            gas_pressure_pa: unit.gas_pressure_pa,
            stop_contact: unit.stop_contact,
        },
    )
}

/// x + h k, component-wise.
#[inline(always)]
pub fn state_axpy<R: Real>(
    x: &QuarterCarState<R>,
    h: R,
    k: &QuarterCarState<R>,
) -> QuarterCarState<R> {
    QuarterCarState {
        hull_z_m: x.hull_z_m + h * k.hull_z_m,
        hull_v_mps: x.hull_v_mps + h * k.hull_v_mps,
        wheel_z_m: x.wheel_z_m + h * k.wheel_z_m,
        wheel_v_mps: x.wheel_v_mps + h * k.wheel_v_mps,
        valve_opening: x.valve_opening + h * k.valve_opening,
    }
}

/// `a` where `m` is set, else `b`, component-wise.
#[inline(always)]
pub fn state_select<R: Real>(
    m: R::Mask,
    a: &QuarterCarState<R>,
    b: &QuarterCarState<R>,
) -> QuarterCarState<R> {
    QuarterCarState {
        hull_z_m: R::select(m, a.hull_z_m, b.hull_z_m),
        hull_v_mps: R::select(m, a.hull_v_mps, b.hull_v_mps),
        wheel_z_m: R::select(m, a.wheel_z_m, b.wheel_z_m),
        wheel_v_mps: R::select(m, a.wheel_v_mps, b.wheel_v_mps),
        valve_opening: R::select(m, a.valve_opening, b.valve_opening),
    }
}

/// The road at the start of step k, t = k dt: the end of step k − 1, so each step hands its
/// end to the next.
#[inline(always)]
pub fn road_at_step<R: Real>(road: &impl RoadInput<R>, step: u32, dt_s: R) -> (R, R) {
    road.road_input(R::from_f64(step as f64) * dt_s)
}

/// The RK4 weights: a + 2b + 2c + d.
#[inline(always)]
pub fn rk4_sum<R: Real>(a: R, b: R, c: R, d: R) -> R {
    let two = R::from_f64(2.0);
    a + two * b + two * c + d
}

/// Classical RK4 over one step from t_k = k dt, given the road at t_k; returns the new state,
/// the outputs at the step's start (the k1 evaluation, which the metrics sample) and the road at
/// t_k+1.
#[inline(always)]
pub fn quarter_car_rk4_step<R: Real>(
    p: &QuarterCarParams<R>,
    x: &QuarterCarState<R>,
    road: &impl RoadInput<R>,
    road_start: (R, R),
    step: u32,
    dt_s: R,
    valve_cmd: R,
) -> (QuarterCarState<R>, QuarterCarOutputs<R>, (R, R)) {
    let half = R::from_f64(0.5);
    let t_half = (R::from_f64(step as f64) + half) * dt_s;
    let (r0, v0) = road_start;
    let (rh, vh) = road.road_input(t_half);
    let (r1, v1) = road_at_step(road, step + 1, dt_s);
    let (k1, out) = quarter_car_derivative(p, x, r0, v0, valve_cmd);
    let (k2, _) = quarter_car_derivative(p, &state_axpy(x, half * dt_s, &k1), rh, vh, valve_cmd);
    let (k3, _) = quarter_car_derivative(p, &state_axpy(x, half * dt_s, &k2), rh, vh, valve_cmd);
    let (k4, _) = quarter_car_derivative(p, &state_axpy(x, dt_s, &k3), r1, v1, valve_cmd);
    let sixth = dt_s / R::from_f64(6.0);

    let next = QuarterCarState {
        hull_z_m: x.hull_z_m + sixth * rk4_sum(k1.hull_z_m, k2.hull_z_m, k3.hull_z_m, k4.hull_z_m),
        hull_v_mps: x.hull_v_mps
            + sixth * rk4_sum(k1.hull_v_mps, k2.hull_v_mps, k3.hull_v_mps, k4.hull_v_mps),
        wheel_z_m: x.wheel_z_m
            + sixth * rk4_sum(k1.wheel_z_m, k2.wheel_z_m, k3.wheel_z_m, k4.wheel_z_m),
        wheel_v_mps: x.wheel_v_mps
            + sixth
                * rk4_sum(
                    k1.wheel_v_mps,
                    k2.wheel_v_mps,
                    k3.wheel_v_mps,
                    k4.wheel_v_mps,
                ),
        valve_opening: x.valve_opening
            + sixth
                * rk4_sum(
                    k1.valve_opening,
                    k2.valve_opening,
                    k3.valve_opening,
                    k4.valve_opening,
                ),
    };
    (next, out, (r1, v1))
}

crate::shared_struct! {
    /// Everything a run carries between steps, resumable at any step (the shaders' `RunState`,
    /// kept in a storage buffer between dispatches).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct RunState<R: Real> {
        pub x: QuarterCarState<R>,
        pub ctrl: ControllerState<R>,
        pub acc: Accumulator<R>,
        /// Hull acceleration of the previous step: what an accelerometer gives the controller.
        pub hull_accel_mps2: R,
        /// Next step to integrate.
        pub step: R::Count,
        /// 1 once the state became non-finite (the run stops at `step`).
        pub diverged: R::Count,
        pub comfort: ComfortState<R>,
    }
}

// SAFETY: `#[repr(C)]`, 4-byte fields only (f32 and u32, nested likewise): no padding.
unsafe impl bytemuck::Zeroable for RunState<f32> {}
unsafe impl bytemuck::Pod for RunState<f32> {}

/// The state a run starts from: static equilibrium, valve at u_passive (u_ff for the PID valve).
pub fn quarter_car_initial_state<R: Real>(p: &QuarterCarParams<R>) -> RunState<R> {
    let valve_opening = initial_valve_opening(&p.control, p.valve_is_state);
    RunState {
        x: QuarterCarState {
            valve_opening,
            ..Default::default()
        },
        ctrl: ControllerState {
            u_cmd: valve_opening,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Advances a run over steps `first..until` (the step counter is shared by all lanes), lane by
/// lane up to its `step_end` or until it diverges: per step, the controller update, the RK4
/// step, the metrics sample from `metrics_from_step` on, and `observe(step, state, outputs,
/// valve command)` for traces; `bands` takes the seat's acceleration and a_w after the comfort
/// filters ([`NoBands`] when the study has none). A lane that has ended keeps its integrated state
/// and metrics (its controller memory, which nothing reads again, goes on updating). Every running
/// lane starts at `steps.start`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn quarter_car_advance<R: Real>(
    p: &QuarterCarParams<R>,
    road: &impl RoadInput<R>,
    dt_s: R,
    run: &mut RunState<R>,
    steps: std::ops::Range<u32>,
    step_end: R::Count,
    metrics_from_step: R::Count,
    bands: &mut impl SeatSpectrum<R>,
    mut observe: impl FnMut(u32, &QuarterCarState<R>, &QuarterCarOutputs<R>, R),
) {
    let static_contact_n = p.static_contact_force_n();
    let mut road_start = road_at_step(road, steps.start, dt_s);
    for step in steps {
        let active = step_end.above(step) & !run.diverged.nonzero();
        if !active.any() {
            break;
        }
        let x = run.x;
        let travel_m = p.static_travel_m + x.wheel_z_m - x.hull_z_m;
        control_update(
            &p.control,
            &p.hsu,
            &mut run.ctrl,
            step,
            travel_m,
            x.valve_opening,
            x.hull_v_mps,
            x.wheel_v_mps,
            run.hull_accel_mps2,
        );
        let mut x_step = x;
        if p.valve_is_state == 0 {
            x_step.valve_opening = run.ctrl.u_cmd;
        }
        let (next, out, road_end) =
            quarter_car_rk4_step(p, &x_step, road, road_start, step, dt_s, run.ctrl.u_cmd);
        road_start = road_end;
        observe(step, &x_step, &out, run.ctrl.u_cmd);
        let sampled = active & !metrics_from_step.above(step);
        run.acc.sample(
            &out.sample(p.static_travel_m, &run.ctrl),
            static_contact_n,
            sampled,
        );
        let aw = run
            .comfort
            .comfort_sample(&p.comfort, out.hull_accel_mps2, active, sampled);
        bands.sample(out.hull_accel_mps2, aw, active, sampled);
        run.hull_accel_mps2 = out.hull_accel_mps2;
        let finite = next.hull_z_m.is_finite()
            & next.hull_v_mps.is_finite()
            & next.wheel_z_m.is_finite()
            & next.wheel_v_mps.is_finite()
            & next.valve_opening.is_finite();
        let advanced = active & finite;
        run.x = state_select(advanced, &next, &state_select(active, &x_step, &x));
        run.step = R::Count::select(advanced, R::Count::splat(step + 1), run.step);
        run.diverged = R::Count::select(active & !finite, R::Count::splat(1), run.diverged);
    }
}

/// How lane `lane` of a finished run state ended, and its metrics.
pub fn quarter_car_finish<R: Real>(
    p: &QuarterCarParams<R>,
    run: &RunState<R>,
    lane: usize,
) -> (RunEnd, Metrics) {
    let end = if run.diverged.lane(lane) != 0 {
        RunEnd::Diverged(run.step.lane(lane))
    } else {
        RunEnd::Ok
    };
    let metrics = Metrics {
        comfort: run.comfort.finish(&p.comfort, lane),
        ..run.acc.finish(
            lane,
            p.static_travel_m.lane(lane),
            p.hsu.travel_max_m.lane(lane),
            p.static_contact_force_n().lane(lane),
        )
    };
    (end, metrics)
}

/// Integrates one run from static equilibrium for `steps` steps (see [`quarter_car_advance`]).
pub fn simulate_quarter_car<R: Scalar>(
    p: &QuarterCarParams<R>,
    road: &impl RoadInput<R>,
    dt_s: R,
    steps: u32,
    metrics_from_step: u32,
    observe: impl FnMut(u32, &QuarterCarState<R>, &QuarterCarOutputs<R>, R),
) -> (RunEnd, Metrics) {
    let mut run = quarter_car_initial_state(p);
    quarter_car_advance(
        p,
        road,
        dt_s,
        &mut run,
        0..steps,
        steps,
        metrics_from_step,
        &mut NoBands,
        observe,
    );
    quarter_car_finish(p, &run, 0)
}

/// The quarter-car as the engines run it.
pub struct QuarterCar;

impl VehicleModel for QuarterCar {
    const NAME: &'static str = "quarter_car";
    const WGSL: &'static [(&'static str, &'static str)] =
        &[("quarter_car.wgsl", include_str!("quarter_car.wgsl"))];
    const WGSL_ADVANCE: &'static str = "quarter_car_advance";
    const FIXED_KEYS: &'static [(&'static str, &'static str)] = &[];
    crate::vehicle_model_structs!(QuarterCarParams, RunState);

    fn prepare<R: Scalar>(m: &Model) -> Result<QuarterCarParams<R>, NoEquilibrium> {
        QuarterCarParams::new(m)
    }
    #[inline(always)]
    fn initial<R: Real>(p: &QuarterCarParams<R>) -> RunState<R> {
        quarter_car_initial_state(p)
    }
    #[inline(always)]
    fn advance<R: Real>(
        p: &QuarterCarParams<R>,
        road: &impl RoadInput<R>,
        dt_s: R,
        run: &mut RunState<R>,
        steps: std::ops::Range<u32>,
        step_end: R::Count,
        metrics_from_step: R::Count,
        bands: &mut impl SeatSpectrum<R>,
    ) {
        quarter_car_advance(
            p,
            road,
            dt_s,
            run,
            steps,
            step_end,
            metrics_from_step,
            bands,
            |_, _, _, _| {},
        )
    }
    fn finish<R: Real>(p: &QuarterCarParams<R>, run: &RunState<R>, lane: usize) -> Finished {
        let (end, metrics) = quarter_car_finish(p, run, lane);
        Finished {
            end,
            metrics,
            detail: None,
        }
    }
    fn progress(run: &RunState<f32>) -> (u32, bool) {
        (run.step, run.diverged != 0)
    }
    fn step_cost(_: &Model) -> u64 {
        1
    }
    fn bridge_m(_: &Model) -> Option<f64> {
        None
    }
    fn linearise(m: &Model) -> Result<Linearised, NoEquilibrium> {
        linearise(m)
    }
    /// One unit: its row's metrics are the whole result.
    fn detail_columns(_: &Model) -> Vec<DetailColumn> {
        Vec::new()
    }
}
