//! The CPU engine: rayon over runs, generic over f32/f64 and over the vehicle model. Each run
//! depends only on its index, and results are collected in run order, so output is identical
//! for any thread count.

pub use super::setup::{
    advance_until, advance_with_bands, never, run_result, run_setup, Prepared, RunSetup, Steps,
    Stop, STOP_CHECK_STEPS,
};
use crate::metrics::bands::{BandState, SeatSpectrum};
use crate::model::vehicle::RunResult;
use crate::model::vehicle::VehicleModel;
use crate::model::{with_model, ModelTask};
use crate::real::Scalar;
use crate::study::plan::Plan;
use rayon::prelude::*;
use std::ops::Range;

/// Simulates one run of the plan (None if `stop` asked first).
pub fn run_one<R: Scalar>(
    plan: &Plan,
    prepared: &Prepared<R>,
    run_id: u64,
    stop: Stop,
) -> Option<RunResult> {
    let ix = plan.run_index(run_id);
    run_at_speed_until(
        plan,
        prepared,
        ix.design_id,
        ix.terrain_id,
        plan.speeds_kmh[ix.speed_index],
        stop,
    )
}

/// One run of model M set up by `s`.
struct OneRun<'a, M: VehicleModel, R: Scalar> {
    p: &'a M::Params<R>,
    s: &'a RunSetup<'a, R>,
    run: M::State<R>,
}

impl<M: VehicleModel, R: Scalar> Steps<R> for OneRun<'_, M, R> {
    // A function of its own per sink, so that the two loops are compiled apart.
    #[inline(never)]
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<R>) {
        let s = self.s;
        M::advance(
            self.p,
            &s.road,
            s.dt_s,
            &mut self.run,
            steps,
            s.steps,
            s.metrics_from_step,
            bands,
        )
    }
}

/// Simulates design `design_id` over terrain case `terrain_id` at any speed (the plan's runs
/// and the extra passes of a ride-limited-speed search alike).
pub fn run_at_speed<R: Scalar>(
    plan: &Plan,
    prepared: &Prepared<R>,
    design_id: u64,
    terrain_id: u64,
    speed_kmh: f64,
) -> RunResult {
    run_at_speed_until(plan, prepared, design_id, terrain_id, speed_kmh, &never)
        .expect("never stops")
}

/// One run at a speed, for the plan's model.
struct AtSpeed<'a, R: Scalar> {
    plan: &'a Plan,
    prepared: &'a Prepared<R>,
    design_id: u64,
    s: RunSetup<'a, R>,
    stop: Stop<'a>,
}

impl<R: Scalar> ModelTask for AtSpeed<'_, R> {
    type Output = Option<RunResult>;
    fn run<M: VehicleModel>(self) -> Option<RunResult> {
        let (plan, design_id, s) = (self.plan, self.design_id, &self.s);
        let Some(p) = self.prepared.params::<M>(design_id) else {
            return Some(run_result(plan, design_id, None, 0));
        };
        let mut r = OneRun::<M, R> {
            p,
            s,
            run: M::initial(p),
        };
        let mut band_state = BandState::default();
        let done = advance_with_bands(&mut r, s.steps, self.stop, s.bands, &mut band_state);
        done.then(|| {
            let finished =
                M::finish(p, &r.run, 0).with_bands(s.bands.map(|_| band_state.finish(0)));
            run_result(plan, design_id, Some(finished), s.steps)
        })
    }
}

/// [`run_at_speed`], abandoned (None) when `stop` asks between chunks of steps.
pub fn run_at_speed_until<R: Scalar>(
    plan: &Plan,
    prepared: &Prepared<R>,
    design_id: u64,
    terrain_id: u64,
    speed_kmh: f64,
    stop: Stop,
) -> Option<RunResult> {
    let Some(s) = run_setup(plan, prepared, design_id, terrain_id, speed_kmh) else {
        return Some(run_result(plan, design_id, None, 0));
    };
    with_model(
        plan.model(),
        AtSpeed {
            plan,
            prepared,
            design_id,
            s,
            stop,
        },
    )
}

/// Simulates a range of runs one run per task on the current rayon pool, in run order.
pub fn run_range_scalar<R: Scalar>(
    plan: &Plan,
    prepared: &Prepared<R>,
    runs: Range<u64>,
) -> Vec<RunResult> {
    run_range_scalar_until(plan, prepared, runs, &never).expect("never stops")
}

/// [`run_range_scalar`], abandoned (None) when `stop` asks.
pub fn run_range_scalar_until<R: Scalar>(
    plan: &Plan,
    prepared: &Prepared<R>,
    runs: Range<u64>,
    stop: Stop,
) -> Option<Vec<RunResult>> {
    let done: Vec<Option<RunResult>> = runs
        .into_par_iter()
        .map(|id| {
            let r = run_one(plan, prepared, id, stop);
            // The run's planned steps (a diverged run stops early), for progress; the run is
            // finished whatever the answer.
            if r.is_some() {
                stop(plan.run_steps(id) as u64);
            }
            r
        })
        .collect();
    done.into_iter().collect()
}

/// A precision the CPU engine runs in, with its fastest way through a range of runs.
pub trait CpuPrecision: Scalar {
    fn run_range_until(
        plan: &Plan,
        prepared: &Prepared<Self>,
        runs: Range<u64>,
        stop: Stop,
    ) -> Option<Vec<RunResult>>;
}

/// f32: runs of either model in lane groups ([`super::lanes`]), bitwise equal to one run at a
/// time.
impl CpuPrecision for f32 {
    fn run_range_until(
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
        stop: Stop,
    ) -> Option<Vec<RunResult>> {
        super::lanes::run_range_lanes_until(plan, prepared, runs, stop)
    }
}

/// f64, the reference: in lane groups too, bitwise equal to one run at a time.
impl CpuPrecision for f64 {
    fn run_range_until(
        plan: &Plan,
        prepared: &Prepared<f64>,
        runs: Range<u64>,
        stop: Stop,
    ) -> Option<Vec<RunResult>> {
        super::lanes::run_range_lanes_until(plan, prepared, runs, stop)
    }
}

/// Simulates a range of runs in parallel on the current rayon pool, in run order.
pub fn run_range<R: CpuPrecision>(
    plan: &Plan,
    prepared: &Prepared<R>,
    runs: Range<u64>,
) -> Vec<RunResult> {
    run_range_until(plan, prepared, runs, &never).expect("never stops")
}

/// [`run_range`], abandoned (None) when `stop` asks: between lane groups or runs, and every
/// [`STOP_CHECK_STEPS`] steps inside them.
pub fn run_range_until<R: CpuPrecision>(
    plan: &Plan,
    prepared: &Prepared<R>,
    runs: Range<u64>,
    stop: Stop,
) -> Option<Vec<RunResult>> {
    R::run_range_until(plan, prepared, runs, stop)
}
