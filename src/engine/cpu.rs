//! The CPU engine: rayon over runs, generic over f32/f64. Each run depends only on its index,
//! and results are collected in run order, so output is identical for any thread count.

use super::{RunResult, Status};
use crate::metrics::bands::{BandFilters, BandState, NoBands, SeatBands, SeatSpectrum};
use crate::metrics::Metrics;
use crate::model::in_plane::{
    in_plane_advance, in_plane_finish, in_plane_initial_state, InPlaneMetrics, InPlaneParams,
    InPlaneRunState,
};
use crate::model::quarter_car::{
    quarter_car_advance, quarter_car_finish, quarter_car_initial_state, QuarterCarParams, Road,
    RunEnd, RunState,
};
use crate::real::{Real, Scalar};
use crate::study::plan::{DesignState, Plan};
use crate::study::spec::ModelKind;
use crate::terrain::Profile;
use rayon::prelude::*;
use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

/// A plan made ready for one precision: run parameters per design, profiles per terrain case
/// (bridged by the track for the in-plane model).
pub struct Prepared<R> {
    designs: Vec<Option<QuarterCarParams<R>>>,
    in_plane: Vec<Option<InPlaneParams<R>>>,
    profiles: Vec<Profile<R>>,
    /// The seat's 1/3-octave filters per ready design, when the study asks for bands.
    bands: Vec<Option<Arc<BandFilters<R>>>>,
}

impl<R: Scalar> Prepared<R> {
    pub fn new(plan: &Plan) -> Self {
        Prepared::with_bands(plan, plan.study.exposure.bands_on())
    }

    /// The plan made ready with or without the seat's band filters (`bands` false for work
    /// that reads no spectrum, such as a ride-limit search).
    pub fn with_bands(plan: &Plan, bands: bool) -> Self {
        let ready = |d: &crate::study::plan::Design| match &d.state {
            DesignState::Ready(model, _) => Some(model.clone()),
            _ => None,
        };
        let in_plane = plan.model() == ModelKind::InPlane;
        let designs = plan
            .designs
            .iter()
            .map(|d| {
                ready(d)
                    .filter(|_| !in_plane)
                    .and_then(|m| QuarterCarParams::new(&m).ok())
            })
            .collect();
        let in_plane_designs = plan
            .designs
            .iter()
            .map(|d| {
                ready(d)
                    .filter(|_| in_plane)
                    .and_then(|m| InPlaneParams::new(&m).ok())
            })
            .collect();
        let base = &plan.study.base;
        let profiles = (0..plan.terrains.len() as u64)
            .map(|id| {
                let p = plan.profile(id);
                if in_plane {
                    p.bridged(base.in_plane.track_contact_length_m)
                } else {
                    p
                }
            })
            .collect();
        // The filters depend on the step alone: one set per distinct step, shared.
        let mut by_step: HashMap<u64, Arc<BandFilters<R>>> = HashMap::new();
        let bands = if bands {
            plan.designs
                .iter()
                .map(|d| match &d.state {
                    DesignState::Ready(model, _) => {
                        let dt_s = model.simulation.dt_s;
                        let f = by_step
                            .entry(dt_s.to_bits())
                            .or_insert_with(|| Arc::new(BandFilters::new(dt_s)));
                        Some(f.clone())
                    }
                    _ => None,
                })
                .collect()
        } else {
            Vec::new()
        };
        Prepared {
            designs,
            in_plane: in_plane_designs,
            profiles,
            bands,
        }
    }

    /// Whether the runs carry the seat's band filters.
    pub fn has_bands(&self) -> bool {
        !self.bands.is_empty()
    }

    /// The 1/3-octave filters of a ready design (None when the study has no bands).
    pub fn band_filters(&self, design_id: u64) -> Option<&BandFilters<R>> {
        self.bands
            .get(design_id as usize)
            .and_then(|b| b.as_deref())
    }

    /// Quarter-car run parameters of a ready design.
    pub fn design(&self, design_id: u64) -> Option<&QuarterCarParams<R>> {
        self.designs[design_id as usize].as_ref()
    }

    /// In-plane run parameters of a ready design.
    pub fn in_plane_design(&self, design_id: u64) -> Option<&InPlaneParams<R>> {
        self.in_plane[design_id as usize].as_ref()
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
    let (status, metrics, steps) = match finished {
        Some((RunEnd::Ok, metrics)) => (Status::Ok, Some(plan.close_bands(metrics)), steps),
        Some((RunEnd::Diverged(step), _)) => (Status::Diverged, None, step),
        None => match plan.designs[design_id as usize].state {
            DesignState::Invalid(_) => (Status::Invalid, None, 0),
            _ => (Status::NoEquilibrium, None, 0),
        },
    };
    RunResult {
        status,
        metrics,
        steps,
        in_plane: None,
    }
}

/// The row of an in-plane run: its summary metrics and its per-station detail.
pub fn in_plane_result(plan: &Plan, end: RunEnd, m: InPlaneMetrics, steps: u32) -> RunResult {
    match end {
        RunEnd::Ok => RunResult {
            status: Status::Ok,
            metrics: Some(plan.close_bands(m.summary())),
            steps,
            in_plane: Some(Box::new(m)),
        },
        RunEnd::Diverged(step) => RunResult {
            status: Status::Diverged,
            metrics: None,
            steps: step,
            in_plane: None,
        },
    }
}

/// A request to stop a batch, asked between runs, lane groups and every [`STOP_CHECK_STEPS`]
/// steps of a run (what a stop signal sets; [`never`] for work that runs whole).
pub type Stop<'a> = &'a (dyn Fn() -> bool + Sync);

/// The stop request that never comes.
pub fn never() -> bool {
    false
}

/// Steps a run takes between two looks at the stop request: 2^16, some 30 ms of eight f32 lanes
/// or of one f64 in-plane run on the reference machine.
pub const STOP_CHECK_STEPS: u32 = 1 << 16;

/// Calls `advance(first..end)` over steps `0..steps` in chunks of [`STOP_CHECK_STEPS`], asking
/// `stop` before each; false when it stopped. The models resume at any step, so the chunks
/// compute the bits one call would.
pub fn advance_until(steps: u32, stop: Stop, mut advance: impl FnMut(Range<u32>)) -> bool {
    let mut first = 0;
    while first < steps {
        if stop() {
            return false;
        }
        let end = first.saturating_add(STOP_CHECK_STEPS).min(steps);
        advance(first..end);
        first = end;
    }
    true
}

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

/// What one run integrates: its road, step, length and the step its metrics start at.
pub struct RunSetup<'a, R: Scalar> {
    pub road: Road<'a, R>,
    pub dt_s: R,
    pub steps: u32,
    pub metrics_from_step: u32,
    /// The design's 1/3-octave filters, when the study asks for bands.
    pub bands: Option<&'a BandFilters<R>>,
}

/// The setup of design `design_id` (None unless it is ready) over terrain case `terrain_id`
/// at `speed_kmh`.
pub fn run_setup<'a, R: Scalar>(
    plan: &Plan,
    prepared: &'a Prepared<R>,
    design_id: u64,
    terrain_id: u64,
    speed_kmh: f64,
) -> Option<RunSetup<'a, R>> {
    let DesignState::Ready(model, _) = &plan.designs[design_id as usize].state else {
        return None;
    };
    let terrain = &plan.terrains[terrain_id as usize].terrain;
    let profile = &prepared.profiles[terrain_id as usize];
    Some(RunSetup {
        road: Road {
            z_m: &profile.z_m,
            cells_per_m: profile.cells_per_m,
            speed_mps: R::from_f64(speed_kmh / 3.6),
        },
        dt_s: R::from_f64(model.simulation.dt_s),
        steps: plan.steps(model, terrain, speed_kmh),
        metrics_from_step: (model.simulation.metrics_from_s / model.simulation.dt_s).ceil() as u32,
        bands: prepared.band_filters(design_id),
    })
}

/// A run (or a lane group) that integrates any range of steps, handing the seat's acceleration
/// and a_w to a band sink.
pub trait Steps<R: Real> {
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<R>);
}

/// Integrates `run` over `0..total` in stop-checked chunks ([`advance_until`]) with the bands of
/// `filters` summed into `state`, or with none: one loop per kind of sink, so that a run without
/// bands carries no band code. False when it stopped.
pub fn advance_with_bands<R: Real>(
    run: &mut impl Steps<R>,
    total: u32,
    stop: Stop,
    filters: Option<&BandFilters<R>>,
    state: &mut BandState<R>,
) -> bool {
    match filters {
        Some(filters) => {
            let mut sink = SeatBands { filters, state };
            advance_until(total, stop, |steps| run.steps(steps, &mut sink))
        }
        None => advance_until(total, stop, |steps| run.steps(steps, &mut NoBands)),
    }
}

/// A quarter-car run set up by `s`.
struct QuarterCarRun<'a, R: Scalar> {
    p: &'a QuarterCarParams<R>,
    s: &'a RunSetup<'a, R>,
    run: RunState<R>,
}

impl<R: Scalar> Steps<R> for QuarterCarRun<'_, R> {
    // A function of its own per sink, so that the two loops are compiled apart.
    #[inline(never)]
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<R>) {
        let s = self.s;
        quarter_car_advance(
            self.p,
            &s.road,
            s.dt_s,
            &mut self.run,
            steps,
            s.steps,
            s.metrics_from_step,
            bands,
            |_, _, _, _| {},
        )
    }
}

/// An in-plane run set up by `s`.
struct InPlaneRun<'a, R: Scalar> {
    p: &'a InPlaneParams<R>,
    s: &'a RunSetup<'a, R>,
    run: InPlaneRunState<R>,
}

impl<R: Scalar> Steps<R> for InPlaneRun<'_, R> {
    #[inline(never)]
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<R>) {
        let s = self.s;
        in_plane_advance(
            self.p,
            &s.road,
            s.dt_s,
            &mut self.run,
            steps.end,
            s.metrics_from_step,
            bands,
            |_, _, _| {},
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
    match (
        prepared.design(design_id),
        prepared.in_plane_design(design_id),
    ) {
        (Some(p), _) => {
            let mut r = QuarterCarRun {
                p,
                s: &s,
                run: quarter_car_initial_state(p),
            };
            let mut band_state = BandState::default();
            let done = advance_with_bands(&mut r, s.steps, stop, s.bands, &mut band_state);
            done.then(|| {
                let (end, mut m) = quarter_car_finish(p, &r.run, 0);
                m.bands = s.bands.map(|_| band_state.finish(0));
                run_result(plan, design_id, Some((end, m)), s.steps)
            })
        }
        (None, Some(p)) => {
            let mut r = InPlaneRun {
                p,
                s: &s,
                run: in_plane_initial_state(p),
            };
            let mut band_state = BandState::default();
            let done = advance_with_bands(&mut r, s.steps, stop, s.bands, &mut band_state);
            done.then(|| {
                let (end, mut m) = in_plane_finish(p, &r.run);
                m.bands = s.bands.map(|_| band_state.finish(0));
                in_plane_result(plan, end, m, s.steps)
            })
        }
        (None, None) => Some(run_result(plan, design_id, None, 0)),
    }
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
        .map(|id| run_one(plan, prepared, id, stop))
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

/// f32: quarter-car runs eight per lane group ([`super::lanes`]), bitwise equal to one run at a
/// time; in-plane runs one at a time.
impl CpuPrecision for f32 {
    fn run_range_until(
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
        stop: Stop,
    ) -> Option<Vec<RunResult>> {
        match plan.model() {
            ModelKind::QuarterCar => {
                super::lanes::run_range_lanes_until(plan, prepared, runs, stop)
            }
            ModelKind::InPlane => run_range_scalar_until(plan, prepared, runs, stop),
        }
    }
}

/// f64, the reference: one run at a time.
impl CpuPrecision for f64 {
    fn run_range_until(
        plan: &Plan,
        prepared: &Prepared<f64>,
        runs: Range<u64>,
        stop: Stop,
    ) -> Option<Vec<RunResult>> {
        run_range_scalar_until(plan, prepared, runs, stop)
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
