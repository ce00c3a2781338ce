//! The CPU engine's fast path: eight runs per [`F32x8`], so that the compiler vectorises the
//! model across runs (the way Mesa's lavapipe vectorises the WGSL across invocations). Runs that
//! share their discrete settings (law, actuator, spring and damper kind, PID sampling) are
//! grouped eight at a time; every lane computes exactly what the scalar f32 engine computes.

use super::cpu::{advance_with_bands, never, run_result, Prepared, Steps, Stop};
use super::RunResult;
use crate::metrics::bands::{BandFilters, BandState, SeatSpectrum};
use crate::metrics::comfort::{ComfortFilters, OnePole, Svf};
use crate::model::control::ControlParams;
use crate::model::hsu::HsuParams;
use crate::model::quarter_car::{
    quarter_car_advance, quarter_car_finish, quarter_car_initial_state, LaneRoads,
    QuarterCarParams, Road, RunState,
};
use crate::real::{F32x8, U32x8, LANES};
use crate::study::plan::{DesignState, Plan};
use rayon::prelude::*;
use std::ops::Range;

fn lanes<T>(p: &[&T; LANES], f: impl Fn(&T) -> f32) -> F32x8 {
    F32x8(std::array::from_fn(|i| f(p[i])))
}

/// A discrete setting every lane must share; None when the lanes disagree.
fn uniform<T>(p: &[&T; LANES], f: impl Fn(&T) -> u32) -> Option<u32> {
    let v = f(p[0]);
    p.iter().all(|q| f(q) == v).then_some(v)
}

/// Gathers eight units' parameters lane by lane (None if their discrete settings differ).
pub fn gather_hsu(p: &[&HsuParams<f32>; LANES]) -> Option<HsuParams<F32x8>> {
    Some(HsuParams {
        spring_is_gas: uniform(p, |q| q.spring_is_gas)?,
        damper_is_linear: uniform(p, |q| q.damper_is_linear)?,
        arm_length_m: lanes(p, |q| q.arm_length_m),
        inv_arm_length_per_m: lanes(p, |q| q.inv_arm_length_per_m),
        sin_arm_rebound: lanes(p, |q| q.sin_arm_rebound),
        cos_crank_phase: lanes(p, |q| q.cos_crank_phase),
        sin_crank_phase: lanes(p, |q| q.sin_crank_phase),
        crank_radius_m: lanes(p, |q| q.crank_radius_m),
        rod_length_m: lanes(p, |q| q.rod_length_m),
        piston_offset_m: lanes(p, |q| q.piston_offset_m),
        piston_position_rebound_m: lanes(p, |q| q.piston_position_rebound_m),
        travel_max_m: lanes(p, |q| q.travel_max_m),
        piston_area_m2: lanes(p, |q| q.piston_area_m2),
        precharge_pa: lanes(p, |q| q.precharge_pa),
        gas_volume_m3: lanes(p, |q| q.gas_volume_m3),
        polytropic_index: lanes(p, |q| q.polytropic_index),
        ambient_pressure_pa: lanes(p, |q| q.ambient_pressure_pa),
        linear_stiffness_n_per_m: lanes(p, |q| q.linear_stiffness_n_per_m),
        linear_damping_ns_per_m: lanes(p, |q| q.linear_damping_ns_per_m),
        g_bleed: lanes(p, |q| q.g_bleed),
        g_bump: lanes(p, |q| q.g_bump),
        g_rebound: lanes(p, |q| q.g_rebound),
        g_valve_min: lanes(p, |q| q.g_valve_min),
        g_valve_max: lanes(p, |q| q.g_valve_max),
        g_port: lanes(p, |q| q.g_port),
        inv_g_port_sq: lanes(p, |q| q.inv_g_port_sq),
        g_relief_max: lanes(p, |q| q.g_relief_max),
        relief_crack_pa: lanes(p, |q| q.relief_crack_pa),
        relief_full_pa: lanes(p, |q| q.relief_full_pa),
        sqrt_relief_full_pa: lanes(p, |q| q.sqrt_relief_full_pa),
        inv_relief_span_per_pa: lanes(p, |q| q.inv_relief_span_per_pa),
        bump_stop_stiffness_n_per_m: lanes(p, |q| q.bump_stop_stiffness_n_per_m),
        bump_stop_cubic_n_per_m3: lanes(p, |q| q.bump_stop_cubic_n_per_m3),
        rebound_stop_stiffness_n_per_m: lanes(p, |q| q.rebound_stop_stiffness_n_per_m),
        rebound_stop_cubic_n_per_m3: lanes(p, |q| q.rebound_stop_cubic_n_per_m3),
        stop_damping_ns_per_m: lanes(p, |q| q.stop_damping_ns_per_m),
        seal_force_n: lanes(p, |q| q.seal_force_n),
        inv_friction_velocity_scale_s_per_m: lanes(p, |q| q.inv_friction_velocity_scale_s_per_m),
    })
}

/// Gathers eight controllers' parameters lane by lane (None if their discrete settings differ).
pub fn gather_control(p: &[&ControlParams<f32>; LANES]) -> Option<ControlParams<F32x8>> {
    Some(ControlParams {
        law: uniform(p, |q| q.law)?,
        actuator: uniform(p, |q| q.actuator)?,
        u_passive: lanes(p, |q| q.u_passive),
        csky_ns_per_m: lanes(p, |q| q.csky_ns_per_m),
        cground_ns_per_m: lanes(p, |q| q.cground_ns_per_m),
        hybrid_alpha: lanes(p, |q| q.hybrid_alpha),
        c_min_ns_per_m: lanes(p, |q| q.c_min_ns_per_m),
        c_max_ns_per_m: lanes(p, |q| q.c_max_ns_per_m),
        sh_add_crossover_rad_per_s: lanes(p, |q| q.sh_add_crossover_rad_per_s),
        kp: lanes(p, |q| q.kp),
        ki_per_s: lanes(p, |q| q.ki_per_s),
        kd_s: lanes(p, |q| q.kd_s),
        u_ff: lanes(p, |q| q.u_ff),
        pid_sample_steps: uniform(p, |q| q.pid_sample_steps)?,
        pid_sample_period_s: lanes(p, |q| q.pid_sample_period_s),
        inv_valve_time_constant_per_s: lanes(p, |q| q.inv_valve_time_constant_per_s),
        force_ref_n: lanes(p, |q| q.force_ref_n),
    })
}

/// Gathers eight quarter-cars' parameters lane by lane (None if their discrete settings differ).
pub fn gather_quarter_car(p: &[&QuarterCarParams<f32>; LANES]) -> Option<QuarterCarParams<F32x8>> {
    Some(QuarterCarParams {
        hsu: gather_hsu(&(*p).map(|q| &q.hsu))?,
        control: gather_control(&(*p).map(|q| &q.control))?,
        sprung_mass_kg: lanes(p, |q| q.sprung_mass_kg),
        unsprung_mass_kg: lanes(p, |q| q.unsprung_mass_kg),
        inv_sprung_mass_per_kg: lanes(p, |q| q.inv_sprung_mass_per_kg),
        inv_unsprung_mass_per_kg: lanes(p, |q| q.inv_unsprung_mass_per_kg),
        contact_stiffness_n_per_m: lanes(p, |q| q.contact_stiffness_n_per_m),
        contact_damping_ns_per_m: lanes(p, |q| q.contact_damping_ns_per_m),
        gravity_mps2: lanes(p, |q| q.gravity_mps2),
        static_travel_m: lanes(p, |q| q.static_travel_m),
        static_contact_deflection_m: lanes(p, |q| q.static_contact_deflection_m),
        valve_is_state: uniform(p, |q| q.valve_is_state)?,
        comfort: gather_comfort(&(*p).map(|q| &q.comfort)),
    })
}

fn gather_svf(p: &[&Svf<f32>; LANES]) -> Svf<F32x8> {
    Svf {
        k: lanes(p, |q| q.k),
        a1: lanes(p, |q| q.a1),
        a2: lanes(p, |q| q.a2),
        a3: lanes(p, |q| q.a3),
        m_high: lanes(p, |q| q.m_high),
        m_band: lanes(p, |q| q.m_band),
        m_low: lanes(p, |q| q.m_low),
    }
}

/// Gathers eight designs' comfort filters lane by lane (their steps may differ).
pub fn gather_comfort(p: &[&ComfortFilters<f32>; LANES]) -> ComfortFilters<F32x8> {
    ComfortFilters {
        wk: std::array::from_fn(|i| gather_svf(&p.map(|q| &q.wk[i]))),
        absorbed: gather_svf(&p.map(|q| &q.absorbed)),
        absorbed_pole: OnePole {
            g: lanes(p, |q| q.absorbed_pole.g),
            m_high: lanes(p, |q| q.absorbed_pole.m_high),
            m_low: lanes(p, |q| q.absorbed_pole.m_low),
        },
        shock: std::array::from_fn(|i| gather_svf(&p.map(|q| &q.shock[i]))),
        mtvv_decay: lanes(p, |q| q.mtvv_decay),
        mtvv_gain: lanes(p, |q| q.mtvv_gain),
        dt_s: lanes(p, |q| q.dt_s),
    }
}

/// Eight designs' band filters, lane by lane.
pub fn gather_bands(p: &[&BandFilters<f32>; LANES]) -> BandFilters<F32x8> {
    BandFilters {
        sections: std::array::from_fn(|k| {
            std::array::from_fn(|j| gather_svf(&p.map(|q| &q.sections[k][j])))
        }),
    }
}

/// A ready run, as the lane engine needs it.
struct Job<'a> {
    /// Index into the batch's results.
    slot: usize,
    design_id: u64,
    params: &'a QuarterCarParams<f32>,
    road: Road<'a, f32>,
    dt_s: f32,
    steps: u32,
    metrics_from_step: u32,
    /// Its design's 1/3-octave filters, when the study asks for bands.
    bands: Option<&'a BandFilters<f32>>,
}

/// The discrete settings lanes must share, and the run length (grouping equal lengths keeps
/// lanes from idling while their neighbours finish).
fn group_key(j: &Job) -> (u32, u32, u32, u32, u32, u32, u32) {
    let (h, c) = (&j.params.hsu, &j.params.control);
    (
        c.law,
        c.actuator,
        h.spring_is_gas,
        h.damper_is_linear,
        j.params.valve_is_state,
        c.pid_sample_steps,
        j.steps,
    )
}

/// Integrates up to eight jobs together; returns (slot, result) for each, or None if `stop`
/// asked between chunks of steps.
/// A group of eight quarter-car runs, each stepped to its own end, its metrics from its own
/// first sampled step.
struct LaneGroup<'a> {
    p: &'a QuarterCarParams<F32x8>,
    roads: &'a LaneRoads<'a>,
    dt_s: F32x8,
    run: RunState<F32x8>,
    step_end: U32x8,
    metrics_from: U32x8,
}

impl Steps<F32x8> for LaneGroup<'_> {
    // Inlined into the caller compiled for AVX2.
    #[inline(always)]
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<F32x8>) {
        quarter_car_advance(
            self.p,
            self.roads,
            self.dt_s,
            &mut self.run,
            steps,
            self.step_end,
            self.metrics_from,
            bands,
            |_, _, _, _| {},
        )
    }
}

#[inline(always)]
fn run_group(plan: &Plan, jobs: &[&Job], stop: Stop) -> Option<Vec<(usize, RunResult)>> {
    let lane = |i: usize| jobs[i.min(jobs.len() - 1)];
    let params: [&QuarterCarParams<f32>; LANES] = std::array::from_fn(|i| lane(i).params);
    let p = gather_quarter_car(&params).expect("groups share their discrete settings");
    let roads = LaneRoads::new(std::array::from_fn(|i| lane(i).road));
    let dt_s = F32x8(std::array::from_fn(|i| lane(i).dt_s));
    // Lanes past the group's jobs repeat the last one with no steps to take.
    let step_end = U32x8(std::array::from_fn(|i| {
        if i < jobs.len() {
            jobs[i].steps
        } else {
            0
        }
    }));
    let metrics_from = U32x8(std::array::from_fn(|i| lane(i).metrics_from_step));
    let until = step_end.0.iter().copied().max().unwrap_or(0);
    // A plan's runs all have bands or none.
    let bands: Option<BandFilters<F32x8>> = jobs[0].bands.map(|_| {
        let filters: [&BandFilters<f32>; LANES] =
            std::array::from_fn(|i| lane(i).bands.expect("every run of the plan has bands"));
        gather_bands(&filters)
    });
    let mut group = LaneGroup {
        p: &p,
        roads: &roads,
        dt_s,
        run: quarter_car_initial_state(&p),
        step_end,
        metrics_from,
    };
    let mut band_state = BandState::default();
    let done = advance_with_bands(&mut group, until, stop, bands.as_ref(), &mut band_state);
    if !done {
        return None;
    }
    let results = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let (end, mut m) = quarter_car_finish(&p, &group.run, i);
            m.bands = bands.as_ref().map(|_| band_state.finish(i));
            (
                j.slot,
                run_result(plan, j.design_id, Some((end, m)), j.steps),
            )
        })
        .collect();
    Some(results)
}

/// [`run_group`] compiled for AVX2 (eight f32 lanes in one register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_group_avx2(
    plan: &Plan,
    jobs: &[&Job],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    run_group(plan, jobs, stop)
}

/// Whether lane groups run the AVX2 build on this processor.
pub fn uses_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

fn run_group_best(plan: &Plan, jobs: &[&Job], stop: Stop) -> Option<Vec<(usize, RunResult)>> {
    if stop() {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: the CPU has AVX2, the only feature the function is compiled for.
        return unsafe { run_group_avx2(plan, jobs, stop) };
    }
    run_group(plan, jobs, stop)
}

/// Simulates a range of runs in f32, eight per lane group, in parallel; results in run order.
pub fn run_range_lanes(plan: &Plan, prepared: &Prepared<f32>, runs: Range<u64>) -> Vec<RunResult> {
    run_range_lanes_until(plan, prepared, runs, &never).expect("never stops")
}

/// [`run_range_lanes`], abandoned (None) when `stop` asks: before each lane group and between
/// chunks of its steps.
pub fn run_range_lanes_until(
    plan: &Plan,
    prepared: &Prepared<f32>,
    runs: Range<u64>,
    stop: Stop,
) -> Option<Vec<RunResult>> {
    let mut results: Vec<Option<RunResult>> = vec![None; (runs.end - runs.start) as usize];
    let mut jobs = Vec::new();
    for (slot, id) in runs.clone().enumerate() {
        let ix = plan.run_index(id);
        match (
            &plan.designs[ix.design_id as usize].state,
            prepared.design(ix.design_id),
        ) {
            (DesignState::Ready(model, _), Some(params)) => {
                let terrain = &plan.terrains[ix.terrain_id as usize].terrain;
                let speed_kmh = plan.speeds_kmh[ix.speed_index];
                let profile = &prepared.profiles()[ix.terrain_id as usize];
                let dt_s = model.simulation.dt_s;
                jobs.push(Job {
                    slot,
                    design_id: ix.design_id,
                    params,
                    road: Road {
                        z_m: &profile.z_m,
                        cells_per_m: profile.cells_per_m,
                        speed_mps: (speed_kmh / 3.6) as f32,
                    },
                    dt_s: dt_s as f32,
                    steps: plan.steps(model, terrain, speed_kmh),
                    metrics_from_step: (model.simulation.metrics_from_s / dt_s).ceil() as u32,
                    bands: prepared.band_filters(ix.design_id),
                });
            }
            _ => results[slot] = Some(run_result(plan, ix.design_id, None, 0)),
        }
    }
    let mut order: Vec<&Job> = jobs.iter().collect();
    order.sort_by_key(|j| (group_key(j), j.slot));
    let mut groups: Vec<&[&Job]> = Vec::new();
    let mut rest = &order[..];
    while !rest.is_empty() {
        let key = group_key(rest[0]);
        let n = rest
            .iter()
            .take(LANES)
            .take_while(|j| group_key(j) == key)
            .count();
        groups.push(&rest[..n]);
        rest = &rest[n..];
    }
    let done: Vec<Option<Vec<(usize, RunResult)>>> = groups
        .par_iter()
        .map(|g| run_group_best(plan, g, stop))
        .collect();
    for (slot, r) in done
        .into_iter()
        .collect::<Option<Vec<_>>>()?
        .into_iter()
        .flatten()
    {
        results[slot] = Some(r);
    }
    Some(
        results
            .into_iter()
            .map(|r| r.expect("every run has a result"))
            .collect(),
    )
}
