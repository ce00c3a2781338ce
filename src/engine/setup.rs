//! What every engine shares: a plan made ready for one precision ([`Prepared`]), one run's
//! set-up ([`RunSetup`]: road, step, length, metrics start), the row a finished run gives
//! ([`run_result`]), and the stop-checked step loop ([`advance_with_bands`]).

use crate::metrics::bands::{
    BandFilters, BandMetrics, BandState, NoBands, SeatBands, SeatSpectrum,
};
use crate::model::in_plane::{InPlane, InPlaneParams};
use crate::model::quarter_car::{QuarterCar, QuarterCarParams};
use crate::model::road::Road;
use crate::model::vehicle::{Finished, RunEnd, VehicleModel};
use crate::model::vehicle::{RunResult, Status};
use crate::model::{with_model, ModelTask};
use crate::real::{Real, Scalar};
use crate::study::plan::{DesignState, Plan};
use crate::terrain::Profile;
use std::any::Any;
use std::collections::HashMap;
use std::marker::PhantomData;
use std::ops::Range;
use std::sync::Arc;

/// A plan made ready for one precision: the model's run parameters per design, profiles per
/// terrain case (bridged by the track where the model has one).
pub struct Prepared<R> {
    /// `Vec<Option<M::Params<R>>>` of the plan's model M, None for a design that is not ready.
    designs: Box<dyn Any + Send + Sync>,
    profiles: Vec<Profile<R>>,
    /// The seat's 1/3-octave filters per ready design, when the study asks for bands.
    bands: Vec<Option<Arc<BandFilters<R>>>>,
}

/// The parameters of every ready design, for model M.
struct PrepareDesigns<'a, R>(&'a Plan, PhantomData<R>);

impl<R: Scalar> ModelTask for PrepareDesigns<'_, R> {
    type Output = (Box<dyn Any + Send + Sync>, Option<f64>);
    fn run<M: VehicleModel>(self) -> Self::Output {
        let designs: Vec<Option<M::Params<R>>> = self
            .0
            .designs
            .iter()
            .map(|d| match &d.state {
                DesignState::Ready(model, _) => M::prepare(model).ok(),
                _ => None,
            })
            .collect();
        (Box::new(designs), M::bridge_m(&self.0.study.base))
    }
}

impl<R: Scalar> Prepared<R> {
    pub fn new(plan: &Plan) -> Self {
        Prepared::with_bands(plan, plan.study.exposure.bands_on())
    }

    /// The plan made ready with or without the seat's band filters (`bands` false for work
    /// that reads no spectrum, such as a ride-limit search).
    pub fn with_bands(plan: &Plan, bands: bool) -> Self {
        let (designs, bridge_m) = with_model(plan.model(), PrepareDesigns::<R>(plan, PhantomData));
        let profiles = (0..plan.terrains.len() as u64)
            .map(|id| {
                let p = plan.profile(id);
                match bridge_m {
                    Some(length_m) => p.bridged(length_m),
                    None => p,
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

    /// Model M's run parameters per design (None where M is not the plan's model).
    pub fn designs<M: VehicleModel>(&self) -> Option<&[Option<M::Params<R>>]> {
        self.designs
            .downcast_ref::<Vec<Option<M::Params<R>>>>()
            .map(|v| &v[..])
    }

    /// Model M's run parameters of a ready design (None if not ready or not M).
    pub fn params<M: VehicleModel>(&self, design_id: u64) -> Option<&M::Params<R>> {
        self.designs::<M>()?[design_id as usize].as_ref()
    }

    /// Quarter-car run parameters of a ready design.
    pub fn design(&self, design_id: u64) -> Option<&QuarterCarParams<R>> {
        self.params::<QuarterCar>(design_id)
    }

    /// In-plane run parameters of a ready design.
    pub fn in_plane_design(&self, design_id: u64) -> Option<&InPlaneParams<R>> {
        self.params::<InPlane>(design_id)
    }

    pub fn profiles(&self) -> &[Profile<R>] {
        &self.profiles
    }
}

impl Finished {
    /// The run's seat bands, in its row.
    pub fn with_bands(mut self, bands: Option<BandMetrics>) -> Self {
        self.metrics.bands = bands;
        self
    }
}

/// What a run's row says, given how its integration ended (None: it was never integrated,
/// and its design's state gives the status).
pub fn run_result(
    plan: &Plan,
    design_id: u64,
    finished: Option<Finished>,
    steps: u32,
) -> RunResult {
    let (status, metrics, steps, detail) = match finished {
        Some(Finished {
            end: RunEnd::Ok,
            metrics,
            detail,
        }) => (Status::Ok, Some(plan.close_bands(metrics)), steps, detail),
        Some(Finished {
            end: RunEnd::Diverged(step),
            ..
        }) => (Status::Diverged, None, step, None),
        None => match plan.designs[design_id as usize].state {
            DesignState::Invalid(_) => (Status::Invalid, None, 0, None),
            _ => (Status::NoEquilibrium, None, 0, None),
        },
    };
    RunResult {
        status,
        metrics,
        steps,
        detail,
    }
}

/// A request to stop a batch, asked between runs, lane groups and GPU dispatches and every
/// [`STOP_CHECK_STEPS`] steps of a run (what a stop signal sets; [`never`] for work that runs
/// whole). Its argument is the run-steps finished since that caller last asked (0 within a
/// run), so that a batch's progress can be shown while it runs.
pub type Stop<'a> = &'a (dyn Fn(u64) -> bool + Sync);

/// The stop request that never comes.
pub fn never(_run_steps_done: u64) -> bool {
    false
}

/// Steps a run takes between two looks at the stop request: 2^16, some 30 ms of eight f32 lanes
/// or of one f64 in-plane run on the reference machine.
pub const STOP_CHECK_STEPS: u32 = 1 << 16;

/// Integrates `run` over steps `0..steps` in chunks of [`STOP_CHECK_STEPS`], asking `stop`
/// before each; false when it stopped. The models resume at any step, so the chunks compute the
/// bits one call would. Inlined, closure-free, so that a lane group's loop is compiled for the
/// group's vector width (a closure here stayed a function of its own, built for the baseline).
#[inline(always)]
pub fn advance_until<R: Real>(
    run: &mut impl Steps<R>,
    steps: u32,
    stop: Stop,
    sink: &mut impl SeatSpectrum<R>,
) -> bool {
    let mut first = 0;
    while first < steps {
        if stop(0) {
            return false;
        }
        let end = first.saturating_add(STOP_CHECK_STEPS).min(steps);
        run.steps(first..end, sink);
        first = end;
    }
    true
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
/// at `speed_kmh`: V = speed/3.6 m/s, the plan's steps for the course at that speed, and
/// metrics from step ⌈metrics_from_s/dt⌉.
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
#[inline(always)]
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
            advance_until(run, total, stop, &mut sink)
        }
        None => advance_until(run, total, stop, &mut NoBands),
    }
}
