//! The CPU engine: rayon over runs, generic over f32/f64. Each run depends only on its index,
//! and results are collected in run order, so output is identical for any thread count.

use super::{RunResult, Status};
use crate::metrics::Metrics;
use crate::model::quarter_car::{simulate_quarter_car, QuarterCarParams, Road, RunEnd};
use crate::real::Scalar;
use crate::study::plan::{DesignState, Plan};
use crate::terrain::Profile;
use rayon::prelude::*;
use std::ops::Range;

/// A plan made ready for one precision: run parameters per design, profiles per terrain case.
pub struct Prepared<R> {
    designs: Vec<Option<QuarterCarParams<R>>>,
    profiles: Vec<Profile<R>>,
}

impl<R: Scalar> Prepared<R> {
    pub fn new(plan: &Plan) -> Self {
        let designs = plan
            .designs
            .iter()
            .map(|d| match &d.state {
                DesignState::Ready(model, _) => QuarterCarParams::new(model).ok(),
                _ => None,
            })
            .collect();
        let spacing_m = plan.study.base.simulation.terrain_spacing_m;
        let profiles = plan
            .terrains
            .iter()
            .map(|t| t.terrain.profile(spacing_m))
            .collect();
        Prepared { designs, profiles }
    }

    /// Run parameters of a ready design.
    pub fn design(&self, design_id: u64) -> Option<&QuarterCarParams<R>> {
        self.designs[design_id as usize].as_ref()
    }

    pub fn profiles(&self) -> &[Profile<R>] {
        &self.profiles
    }
}

/// What a run's row says, given how its integration ended (None: it was never integrated,
/// and its design's state gives the status).
pub fn run_result(
    plan: &Plan,
    design_id: u64,
    finished: Option<(RunEnd, Metrics)>,
    steps: u32,
) -> RunResult {
    match finished {
        Some((RunEnd::Ok, metrics)) => RunResult {
            status: Status::Ok,
            metrics: Some(metrics),
            steps,
        },
        Some((RunEnd::Diverged(step), _)) => RunResult {
            status: Status::Diverged,
            metrics: None,
            steps: step,
        },
        None => {
            let status = match plan.designs[design_id as usize].state {
                DesignState::Invalid(_) => Status::Invalid,
                _ => Status::NoEquilibrium,
            };
            RunResult {
                status,
                metrics: None,
                steps: 0,
            }
        }
    }
}

/// Simulates one run of the plan.
pub fn run_one<R: Scalar>(plan: &Plan, prepared: &Prepared<R>, run_id: u64) -> RunResult {
    let ix = plan.run_index(run_id);
    let (model, params) = match (
        &plan.designs[ix.design_id as usize].state,
        prepared.design(ix.design_id),
    ) {
        (DesignState::Ready(model, _), Some(p)) => (model, p),
        _ => return run_result(plan, ix.design_id, None, 0),
    };
    let terrain = &plan.terrains[ix.terrain_id as usize].terrain;
    let speed_kmh = plan.speeds_kmh[ix.speed_index];
    let steps = plan.steps(model, terrain, speed_kmh);
    let dt_s = model.simulation.dt_s;
    let metrics_from_step = (model.simulation.metrics_from_s / dt_s).ceil() as u32;
    let profile = &prepared.profiles[ix.terrain_id as usize];
    let road = Road {
        z_m: &profile.z_m,
        cells_per_m: profile.cells_per_m,
        speed_mps: R::from_f64(speed_kmh / 3.6),
    };
    let finished = simulate_quarter_car(
        params,
        &road,
        R::from_f64(dt_s),
        steps,
        metrics_from_step,
        |_, _, _, _| {},
    );
    run_result(plan, ix.design_id, Some(finished), steps)
}

/// Simulates a range of runs one run per task on the current rayon pool, in run order.
pub fn run_range_scalar<R: Scalar>(
    plan: &Plan,
    prepared: &Prepared<R>,
    runs: Range<u64>,
) -> Vec<RunResult> {
    runs.into_par_iter()
        .map(|id| run_one(plan, prepared, id))
        .collect()
}

/// A precision the CPU engine runs in, with its fastest way through a range of runs.
pub trait CpuPrecision: Scalar {
    fn run_range(plan: &Plan, prepared: &Prepared<Self>, runs: Range<u64>) -> Vec<RunResult>;
}

/// f32: eight runs per lane group ([`super::lanes`]), bitwise equal to one run at a time.
impl CpuPrecision for f32 {
    fn run_range(plan: &Plan, prepared: &Prepared<f32>, runs: Range<u64>) -> Vec<RunResult> {
        super::lanes::run_range_lanes(plan, prepared, runs)
    }
}

/// f64, the reference: one run at a time.
impl CpuPrecision for f64 {
    fn run_range(plan: &Plan, prepared: &Prepared<f64>, runs: Range<u64>) -> Vec<RunResult> {
        run_range_scalar(plan, prepared, runs)
    }
}

/// Simulates a range of runs in parallel on the current rayon pool, in run order.
pub fn run_range<R: CpuPrecision>(
    plan: &Plan,
    prepared: &Prepared<R>,
    runs: Range<u64>,
) -> Vec<RunResult> {
    R::run_range(plan, prepared, runs)
}
