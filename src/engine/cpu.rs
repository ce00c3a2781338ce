//! The CPU engine: rayon over runs, generic over f32/f64. Each run depends only on its index,
//! and results are collected in run order, so output is identical for any thread count.

use super::{RunResult, Status};
use crate::model::quarter_car::{simulate_quarter_car, QuarterCarParams, Road, RunEnd};
use crate::real::Real;
use crate::study::plan::{DesignState, Plan};
use crate::terrain::Profile;
use rayon::prelude::*;
use std::ops::Range;

/// A plan made ready for one precision: run parameters per design, profiles per terrain case.
pub struct Prepared<R> {
    designs: Vec<Option<QuarterCarParams<R>>>,
    profiles: Vec<Profile<R>>,
}

impl<R: Real> Prepared<R> {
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
}

/// Simulates one run of the plan.
pub fn run_one<R: Real>(plan: &Plan, prepared: &Prepared<R>, run_id: u64) -> RunResult {
    let ix = plan.run_index(run_id);
    let design = &plan.designs[ix.design_id as usize];
    let model = match &design.state {
        DesignState::Ready(model, _) => model,
        DesignState::Invalid(_) => {
            return RunResult {
                status: Status::Invalid,
                metrics: None,
                steps: 0,
            }
        }
        DesignState::NoEquilibrium(_) => {
            return RunResult {
                status: Status::NoEquilibrium,
                metrics: None,
                steps: 0,
            }
        }
    };
    let params = prepared.designs[ix.design_id as usize]
        .as_ref()
        .expect("ready designs have parameters");
    let terrain = &plan.terrains[ix.terrain_id as usize].terrain;
    let speed_kmh = plan.speeds_kmh[ix.speed_index];
    let steps = plan.steps(model, terrain, speed_kmh);
    let dt_s = model.simulation.dt_s;
    let metrics_from_step = (model.simulation.metrics_from_s / dt_s).ceil() as u32;
    let profile = &prepared.profiles[ix.terrain_id as usize];
    let (end, metrics) = simulate_quarter_car(
        params,
        &Road {
            z_m: &profile.z_m,
            spacing_m: profile.spacing_m,
            speed_mps: R::from_f64(speed_kmh / 3.6),
        },
        R::from_f64(dt_s),
        steps,
        metrics_from_step,
        |_, _, _, _| {},
    );
    match end {
        RunEnd::Ok => RunResult {
            status: Status::Ok,
            metrics: Some(metrics),
            steps,
        },
        RunEnd::Diverged(step) => RunResult {
            status: Status::Diverged,
            metrics: None,
            steps: step,
        },
    }
}

/// Simulates a range of runs in parallel on the current rayon pool, in run order.
pub fn run_range<R: Real>(plan: &Plan, prepared: &Prepared<R>, runs: Range<u64>) -> Vec<RunResult> {
    runs.into_par_iter()
        .map(|id| run_one(plan, prepared, id))
        .collect()
}
