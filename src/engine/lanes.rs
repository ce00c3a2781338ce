//! The CPU engine's fast path: N runs per [`F32xN`], so that the compiler vectorises the model
//! across runs (the way Mesa's lavapipe vectorises the WGSL across invocations): 8 lanes
//! compiled for AVX2, or 16 compiled for AVX-512 ([`LaneWidth`], chosen at run time; one
//! source). Runs that share
//! their discrete settings (the u32 members of the model's parameters: law, actuator, spring and
//! damper kind, PID sampling, stations) and their length are grouped N at a time; every lane
//! computes exactly what the scalar f32 engine computes.

use super::setup::{advance_with_bands, never, run_result, run_setup, Prepared, Steps, Stop};
use crate::metrics::bands::{BandFilters, BandState, SeatSpectrum};
use crate::model::road::{LaneRoads, Road};
use crate::model::vehicle::RunResult;
use crate::model::vehicle::VehicleModel;
use crate::model::{with_model, ModelTask};
use crate::real::{F32xN, U32xN, LANES, WIDE_LANES};
use crate::study::plan::Plan;
use rayon::prelude::*;
use std::ops::Range;

/// A ready run, as the lane engine needs it.
struct Job<'a, M: VehicleModel> {
    /// Index into the batch's results.
    slot: usize,
    design_id: u64,
    params: &'a M::Params<f32>,
    road: Road<'a, f32>,
    dt_s: f32,
    steps: u32,
    metrics_from_step: u32,
    /// Its design's 1/3-octave filters, when the study asks for bands.
    bands: Option<&'a BandFilters<f32>>,
    /// The discrete settings lanes must share, then the run length (grouping equal lengths
    /// keeps lanes from idling while their neighbours finish).
    key: Vec<u32>,
}

/// Eight or sixteen designs' band filters, lane by lane.
fn gather_bands<const N: usize>(p: [&BandFilters<f32>; N]) -> BandFilters<F32xN<N>> {
    crate::layout::Gather::<N>::gather(p).expect("band filters have no discrete settings")
}

/// A group of N runs of model M, each stepped to its own end, its metrics from its own first
/// sampled step.
struct LaneGroup<'a, M: VehicleModel, const N: usize> {
    p: &'a M::Params<F32xN<N>>,
    roads: &'a LaneRoads<'a, N>,
    dt_s: F32xN<N>,
    run: M::State<F32xN<N>>,
    step_end: U32xN<N>,
    metrics_from: U32xN<N>,
}

impl<M: VehicleModel, const N: usize> Steps<F32xN<N>> for LaneGroup<'_, M, N> {
    // Inlined into the caller compiled for the processor's vector width.
    #[inline(always)]
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<F32xN<N>>) {
        M::advance(
            self.p,
            self.roads,
            self.dt_s,
            &mut self.run,
            steps,
            self.step_end,
            self.metrics_from,
            bands,
        )
    }
}

/// Integrates up to N jobs together; (slot, result) for each, or None if `stop` asked between
/// chunks of steps.
#[inline(always)]
fn run_group<M: VehicleModel, const N: usize>(
    plan: &Plan,
    jobs: &[&Job<M>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    // Lanes past the group's jobs repeat the last one with no steps to take.
    let lane = |i: usize| jobs[i.min(jobs.len() - 1)];
    let p = M::gather::<N>(std::array::from_fn(|i| lane(i).params))
        .expect("groups share their discrete settings");
    let roads = LaneRoads::new(std::array::from_fn(|i| lane(i).road));
    let dt_s = F32xN(std::array::from_fn(|i| lane(i).dt_s));
    let step_end = U32xN(std::array::from_fn(|i| {
        if i < jobs.len() {
            jobs[i].steps
        } else {
            0
        }
    }));
    let metrics_from = U32xN(std::array::from_fn(|i| lane(i).metrics_from_step));
    let until = step_end.0.iter().copied().max().unwrap_or(0);
    // A plan's runs all have bands or none.
    let bands = jobs[0].bands.map(|_| {
        gather_bands::<N>(std::array::from_fn(|i| {
            lane(i).bands.expect("every run of the plan has bands")
        }))
    });
    let mut group = LaneGroup::<M, N> {
        p: &p,
        roads: &roads,
        dt_s,
        run: M::initial(&p),
        step_end,
        metrics_from,
    };
    let mut band_state = BandState::default();
    if !advance_with_bands(&mut group, until, stop, bands.as_ref(), &mut band_state) {
        return None;
    }
    let results = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let finished = M::finish(&p, &group.run, i)
                .with_bands(bands.as_ref().map(|_| band_state.finish(i)));
            (
                j.slot,
                run_result(plan, j.design_id, Some(finished), j.steps),
            )
        })
        .collect();
    Some(results)
}

/// [`run_group`] compiled for AVX2 (eight f32 lanes in one register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_group_avx2<M: VehicleModel>(
    plan: &Plan,
    jobs: &[&Job<M>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    run_group::<M, LANES>(plan, jobs, stop)
}

/// [`run_group`] compiled for AVX-512 (sixteen f32 lanes in one register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_group_avx512<M: VehicleModel>(
    plan: &Plan,
    jobs: &[&Job<M>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    run_group::<M, WIDE_LANES>(plan, jobs, stop)
}

/// The instruction set lane groups are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LaneWidth {
    /// Eight lanes in portable code.
    Portable,
    /// Eight lanes, AVX2.
    Avx2,
    /// Sixteen lanes, AVX-512F.
    Avx512,
}

impl LaneWidth {
    /// The width the engine runs by default: eight lanes compiled for AVX2 where the processor
    /// has it, also on one with AVX-512, where sixteen lanes measured slower (quarter-car 1.76e7
    /// against 2.8e7 run-steps/s, in-plane 2.1e6 against 3.4e6; `hydrogas bench --lane-width
    /// avx512` times them).
    pub fn detect() -> LaneWidth {
        match LaneWidth::widest() {
            LaneWidth::Avx512 => LaneWidth::Avx2,
            w => w,
        }
    }

    /// The widest this processor runs.
    pub fn widest() -> LaneWidth {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
            {
                return LaneWidth::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return LaneWidth::Avx2;
            }
        }
        LaneWidth::Portable
    }

    /// Every width this processor can run, narrowest first.
    pub fn available() -> Vec<LaneWidth> {
        let widest = LaneWidth::widest();
        [LaneWidth::Portable, LaneWidth::Avx2, LaneWidth::Avx512]
            .into_iter()
            .filter(|w| *w as u8 <= widest as u8)
            .collect()
    }

    /// Runs per lane group.
    pub fn lanes(self) -> usize {
        match self {
            LaneWidth::Avx512 => WIDE_LANES,
            _ => LANES,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            LaneWidth::Portable => "8 lanes",
            LaneWidth::Avx2 => "8 lanes, AVX2",
            LaneWidth::Avx512 => "16 lanes, AVX-512",
        }
    }

    /// Runs a group in lanes as wide as it needs: sixteen (AVX-512) for more than eight jobs,
    /// else eight, so that a group of few runs does not pay for idle lanes.
    fn run<M: VehicleModel>(
        self,
        plan: &Plan,
        jobs: &[&Job<M>],
        stop: Stop,
    ) -> Option<Vec<(usize, RunResult)>> {
        if stop(0) {
            return None;
        }
        let results = match self {
            // SAFETY: `available` offers a width only where the processor has its features
            // (AVX-512F implies AVX2).
            #[cfg(target_arch = "x86_64")]
            LaneWidth::Avx512 if jobs.len() > LANES => unsafe {
                run_group_avx512(plan, jobs, stop)
            },
            #[cfg(target_arch = "x86_64")]
            LaneWidth::Avx512 | LaneWidth::Avx2 => unsafe { run_group_avx2(plan, jobs, stop) },
            _ => run_group::<M, LANES>(plan, jobs, stop),
        };
        // The group's run-steps, for progress; the group is finished whatever the answer.
        if results.is_some() {
            stop(jobs.iter().map(|j| j.steps as u64).sum());
        }
        results
    }
}

/// Simulates a range of runs in f32, in lane groups of the default width ([`LaneWidth::detect`]),
/// in parallel; results in run order.
pub fn run_range_lanes(plan: &Plan, prepared: &Prepared<f32>, runs: Range<u64>) -> Vec<RunResult> {
    run_range_lanes_with(plan, prepared, runs, LaneWidth::detect())
}

/// [`run_range_lanes`] in lane groups of `width` (one this processor can run).
pub fn run_range_lanes_with(
    plan: &Plan,
    prepared: &Prepared<f32>,
    runs: Range<u64>,
    width: LaneWidth,
) -> Vec<RunResult> {
    assert!(
        LaneWidth::available().contains(&width),
        "{width:?} is not available"
    );
    with_model(
        plan.model(),
        LaneRange {
            plan,
            prepared,
            runs,
            stop: &never,
            width,
        },
    )
    .expect("never stops")
}

/// [`run_range_lanes`], abandoned (None) when `stop` asks: before each lane group and between
/// chunks of its steps.
pub fn run_range_lanes_until(
    plan: &Plan,
    prepared: &Prepared<f32>,
    runs: Range<u64>,
    stop: Stop,
) -> Option<Vec<RunResult>> {
    with_model(
        plan.model(),
        LaneRange {
            plan,
            prepared,
            runs,
            stop,
            width: LaneWidth::detect(),
        },
    )
}

/// A range of runs for the plan's model.
struct LaneRange<'a> {
    plan: &'a Plan,
    prepared: &'a Prepared<f32>,
    runs: Range<u64>,
    stop: Stop<'a>,
    width: LaneWidth,
}

impl ModelTask for LaneRange<'_> {
    type Output = Option<Vec<RunResult>>;
    fn run<M: VehicleModel>(self) -> Option<Vec<RunResult>> {
        let (plan, prepared, runs) = (self.plan, self.prepared, self.runs);
        let mut results: Vec<Option<RunResult>> = vec![None; (runs.end - runs.start) as usize];
        let mut jobs: Vec<Job<M>> = Vec::new();
        for (slot, id) in runs.clone().enumerate() {
            let ix = plan.run_index(id);
            let speed_kmh = plan.speeds_kmh[ix.speed_index];
            let setup = run_setup(plan, prepared, ix.design_id, ix.terrain_id, speed_kmh);
            match (setup, prepared.params::<M>(ix.design_id)) {
                (Some(s), Some(params)) => {
                    let mut key = M::settings(params);
                    key.push(s.steps);
                    jobs.push(Job {
                        slot,
                        design_id: ix.design_id,
                        params,
                        road: s.road,
                        dt_s: s.dt_s,
                        steps: s.steps,
                        metrics_from_step: s.metrics_from_step,
                        bands: s.bands,
                        key,
                    });
                }
                _ => results[slot] = Some(run_result(plan, ix.design_id, None, 0)),
            }
        }
        let mut order: Vec<&Job<M>> = jobs.iter().collect();
        order.sort_by(|a, b| (&a.key, a.slot).cmp(&(&b.key, b.slot)));
        let lanes = self.width.lanes();
        let mut groups: Vec<&[&Job<M>]> = Vec::new();
        let mut rest = &order[..];
        while !rest.is_empty() {
            let key = &rest[0].key;
            let n = rest
                .iter()
                .take(lanes)
                .take_while(|j| &j.key == key)
                .count();
            groups.push(&rest[..n]);
            rest = &rest[n..];
        }
        let (width, stop) = (self.width, self.stop);
        let done: Vec<Option<Vec<(usize, RunResult)>>> = groups
            .par_iter()
            .map(|g| width.run(plan, g, stop))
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
}
