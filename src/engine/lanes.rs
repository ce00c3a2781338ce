//! The CPU engine's fast path: N runs per [`Lanes`], so that the compiler vectorises the model
//! across runs (the way Mesa's lavapipe vectorises the WGSL across invocations), in f32 and in
//! f64, for the instruction set chosen at run time ([`LaneWidth`]: f32 8 lanes on AVX2, 16 on
//! AVX-512, one register; f64 8 on both, two AVX2 registers or one AVX-512; one source). Runs that share
//! their discrete settings (the u32 members of the model's parameters: law, actuator, spring and
//! damper kind, PID sampling, stations) and their length are grouped N at a time; every lane
//! computes exactly what one run of its precision computes.

use super::setup::{advance_with_bands, never, run_result, run_setup, Prepared, Steps, Stop};
use crate::metrics::bands::{BandFilters, BandState, SeatSpectrum};
use crate::model::road::{LaneRoads, Road};
use crate::model::vehicle::RunResult;
use crate::model::vehicle::VehicleModel;
use crate::model::{with_model, ModelTask};
use crate::real::{Counts, Element, Lanes, Word};
use crate::study::plan::Plan;
use rayon::prelude::*;
use std::ops::Range;

/// A precision the lane engine runs: how its parameters gather into lanes, and how many lanes
/// a group of each width holds.
pub trait LaneScalar: Element {
    /// Lanes per group: portable code, AVX2, AVX-512.
    const PORTABLE: usize;
    const AVX2: usize;
    const AVX512: usize;
    /// The discrete settings of a design's parameters.
    fn settings<M: VehicleModel>(p: &M::Params<Self>) -> Vec<u32>;
    /// N designs' parameters as one group's.
    fn gather<M: VehicleModel, const N: usize>(
        p: [&M::Params<Self>; N],
    ) -> Option<M::Params<Lanes<Self, N>>>;
    /// N designs' band filters as one group's.
    fn gather_bands<const N: usize>(p: [&BandFilters<Self>; N]) -> BandFilters<Lanes<Self, N>>;
    /// Runs a group of jobs in lanes as wide as it needs ([`group_in_lanes`] at this precision's
    /// widths).
    fn run_group<M: VehicleModel>(
        width: LaneWidth,
        plan: &Plan,
        jobs: &[&Job<M, Self>],
        stop: Stop,
    ) -> Option<Vec<(usize, RunResult)>>;
}

/// A [`LaneScalar`] impl: the precision, its lanes per width, and its model's gather and
/// settings.
macro_rules! lane_scalar {
    ($s:ty, $portable:literal, $avx2:literal, $avx512:literal, $gather:ident, $settings:ident) => {
        impl LaneScalar for $s {
            const PORTABLE: usize = $portable;
            const AVX2: usize = $avx2;
            const AVX512: usize = $avx512;
            fn settings<M: VehicleModel>(p: &M::Params<$s>) -> Vec<u32> {
                M::$settings(p)
            }
            #[inline(always)]
            fn gather<M: VehicleModel, const N: usize>(
                p: [&M::Params<$s>; N],
            ) -> Option<M::Params<Lanes<$s, N>>> {
                M::$gather(p)
            }
            fn gather_bands<const N: usize>(p: [&BandFilters<$s>; N]) -> BandFilters<Lanes<$s, N>> {
                crate::layout::Gather::<N>::gather(p)
                    .expect("band filters have no discrete settings")
            }
            fn run_group<M: VehicleModel>(
                width: LaneWidth,
                plan: &Plan,
                jobs: &[&Job<M, $s>],
                stop: Stop,
            ) -> Option<Vec<(usize, RunResult)>> {
                group_in_lanes::<M, $s, $portable, $avx2, $avx512>(width, plan, jobs, stop)
            }
        }
    };
}

// f64 on AVX2 in two registers per value: eight lanes measured faster than four (quarter-car
// 1.34e7 against 1.10e7 run-steps/s, in-plane 1.85e6 against 1.66e6) and than sixteen (8.5e6,
// 1.89e6); f32 in one (sixteen: 1.63e7 against 2.3e7 on the quarter-car).
lane_scalar!(f32, 8, 8, 16, gather, settings);
lane_scalar!(f64, 4, 8, 8, gather_f64, settings_f64);

/// A ready run, as the lane engine needs it.
pub struct Job<'a, M: VehicleModel, S: LaneScalar> {
    /// Index into the batch's results.
    slot: usize,
    design_id: u64,
    params: &'a M::Params<S>,
    road: Road<'a, S>,
    dt_s: S,
    steps: u32,
    metrics_from_step: u32,
    /// Its design's 1/3-octave filters, when the study asks for bands.
    bands: Option<&'a BandFilters<S>>,
    /// The discrete settings lanes must share, then the run length (grouping equal lengths
    /// keeps lanes from idling while their neighbours finish).
    key: Vec<u32>,
}

/// A group of N runs of model M, each stepped to its own end, its metrics from its own first
/// sampled step.
struct LaneGroup<'a, M: VehicleModel, S: LaneScalar, const N: usize> {
    p: &'a M::Params<Lanes<S, N>>,
    roads: &'a LaneRoads<'a, S, N>,
    dt_s: Lanes<S, N>,
    run: M::State<Lanes<S, N>>,
    step_end: Counts<S::Bits, N>,
    metrics_from: Counts<S::Bits, N>,
}

impl<M: VehicleModel, S: LaneScalar, const N: usize> Steps<Lanes<S, N>> for LaneGroup<'_, M, S, N> {
    // Inlined into the caller compiled for the processor's vector width.
    #[inline(always)]
    fn steps(&mut self, steps: Range<u32>, bands: &mut impl SeatSpectrum<Lanes<S, N>>) {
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
fn run_group<M: VehicleModel, S: LaneScalar, const N: usize>(
    plan: &Plan,
    jobs: &[&Job<M, S>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    // Lanes past the group's jobs repeat the last one with no steps to take.
    let lane = |i: usize| jobs[i.min(jobs.len() - 1)];
    let p = S::gather::<M, N>(std::array::from_fn(|i| lane(i).params))
        .expect("groups share their discrete settings");
    let roads = LaneRoads::new(std::array::from_fn(|i| lane(i).road));
    let dt_s = Lanes(std::array::from_fn(|i| lane(i).dt_s));
    let steps = |i: usize| if i < jobs.len() { jobs[i].steps } else { 0 };
    let step_end = Counts(std::array::from_fn(|i| S::Bits::from_u32(steps(i))));
    let metrics_from = Counts(std::array::from_fn(|i| {
        S::Bits::from_u32(lane(i).metrics_from_step)
    }));
    let until = jobs.iter().map(|j| j.steps).max().unwrap_or(0);
    // A plan's runs all have bands or none.
    let bands = jobs[0].bands.map(|_| {
        S::gather_bands::<N>(std::array::from_fn(|i| {
            lane(i).bands.expect("every run of the plan has bands")
        }))
    });
    let mut group = LaneGroup::<M, S, N> {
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

/// [`run_group`] compiled for AVX2 (eight f32 lanes in one register, eight f64 in two).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_group_avx2<M: VehicleModel, S: LaneScalar, const N: usize>(
    plan: &Plan,
    jobs: &[&Job<M, S>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    run_group::<M, S, N>(plan, jobs, stop)
}

/// [`run_group`] compiled for AVX-512 (sixteen f32 or eight f64 lanes in one register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_group_avx512<M: VehicleModel, S: LaneScalar, const N: usize>(
    plan: &Plan,
    jobs: &[&Job<M, S>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    run_group::<M, S, N>(plan, jobs, stop)
}

/// Runs a group in lanes as wide as it needs, at a precision's widths (`PORTABLE`, `AVX2`,
/// `AVX512` lanes): on AVX-512 the wide group for more jobs than an AVX2 group holds, else the
/// AVX2 group's lanes (compiled for AVX-512 too), so that a group of few runs does not pay for
/// idle lanes.
fn group_in_lanes<
    M: VehicleModel,
    S: LaneScalar,
    const PORTABLE: usize,
    const AVX2: usize,
    const AVX512: usize,
>(
    width: LaneWidth,
    plan: &Plan,
    jobs: &[&Job<M, S>],
    stop: Stop,
) -> Option<Vec<(usize, RunResult)>> {
    match width {
        // SAFETY: `available` offers a width only where the processor has its features
        // (AVX-512F implies AVX2).
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx512 if jobs.len() > AVX2 => unsafe {
            run_group_avx512::<M, S, AVX512>(plan, jobs, stop)
        },
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx512 => unsafe { run_group_avx512::<M, S, AVX2>(plan, jobs, stop) },
        #[cfg(target_arch = "x86_64")]
        LaneWidth::Avx2 => unsafe { run_group_avx2::<M, S, AVX2>(plan, jobs, stop) },
        _ => run_group::<M, S, PORTABLE>(plan, jobs, stop),
    }
}

/// The instruction set lane groups are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LaneWidth {
    /// Portable code: eight f32 or four f64 lanes.
    Portable,
    /// AVX2: eight f32 lanes (one 256-bit register) or eight f64 (two).
    Avx2,
    /// AVX-512F: sixteen f32 or eight f64 lanes (one 512-bit register).
    Avx512,
}

impl LaneWidth {
    /// The width the engine runs by default: AVX2 where the processor has it, also on one with
    /// AVX-512, where sixteen f32 lanes measured slower (quarter-car 1.76e7 against 2.8e7
    /// run-steps/s, in-plane 2.1e6 against 3.4e6); `hydrogas bench --lane-width avx512` times
    /// both precisions at the wider width.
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

    /// Runs per lane group of precision S (the widest group, for AVX-512).
    pub fn lanes<S: LaneScalar>(self) -> usize {
        match self {
            LaneWidth::Portable => S::PORTABLE,
            LaneWidth::Avx2 => S::AVX2,
            LaneWidth::Avx512 => S::AVX512,
        }
    }

    /// The instruction set and the lanes of each precision, e.g. "AVX2: 8 f32 / 4 f64 lanes".
    pub fn describe(self) -> String {
        let set = match self {
            LaneWidth::Portable => "portable",
            LaneWidth::Avx2 => "AVX2",
            LaneWidth::Avx512 => "AVX-512",
        };
        format!(
            "{set}: {} f32 / {} f64 lanes",
            self.lanes::<f32>(),
            self.lanes::<f64>()
        )
    }

    /// Runs a group of jobs (between checks of `stop`, which also hears the group's run-steps).
    fn run<M: VehicleModel, S: LaneScalar>(
        self,
        plan: &Plan,
        jobs: &[&Job<M, S>],
        stop: Stop,
    ) -> Option<Vec<(usize, RunResult)>> {
        if stop(0) {
            return None;
        }
        let results = S::run_group(self, plan, jobs, stop);
        // The group's run-steps, for progress; the group is finished whatever the answer.
        if results.is_some() {
            stop(jobs.iter().map(|j| j.steps as u64).sum());
        }
        results
    }
}

/// Simulates a range of runs in lane groups of the default width ([`LaneWidth::detect`]), in
/// parallel; results in run order.
pub fn run_range_lanes<S: LaneScalar>(
    plan: &Plan,
    prepared: &Prepared<S>,
    runs: Range<u64>,
) -> Vec<RunResult> {
    run_range_lanes_with(plan, prepared, runs, LaneWidth::detect())
}

/// [`run_range_lanes`] in lane groups of `width` (one this processor can run).
pub fn run_range_lanes_with<S: LaneScalar>(
    plan: &Plan,
    prepared: &Prepared<S>,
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
pub fn run_range_lanes_until<S: LaneScalar>(
    plan: &Plan,
    prepared: &Prepared<S>,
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
struct LaneRange<'a, S> {
    plan: &'a Plan,
    prepared: &'a Prepared<S>,
    runs: Range<u64>,
    stop: Stop<'a>,
    width: LaneWidth,
}

impl<S: LaneScalar> ModelTask for LaneRange<'_, S> {
    type Output = Option<Vec<RunResult>>;
    fn run<M: VehicleModel>(self) -> Option<Vec<RunResult>> {
        let (plan, prepared, runs) = (self.plan, self.prepared, self.runs);
        let mut results: Vec<Option<RunResult>> = vec![None; (runs.end - runs.start) as usize];
        let mut jobs: Vec<Job<M, S>> = Vec::new();
        for (slot, id) in runs.clone().enumerate() {
            let ix = plan.run_index(id);
            let speed_kmh = plan.speeds_kmh[ix.speed_index];
            let setup = run_setup(plan, prepared, ix.design_id, ix.terrain_id, speed_kmh);
            match (setup, prepared.params::<M>(ix.design_id)) {
                (Some(s), Some(params)) => {
                    let mut key = S::settings::<M>(params);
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
        let mut order: Vec<&Job<M, S>> = jobs.iter().collect();
        order.sort_by(|a, b| (&a.key, a.slot).cmp(&(&b.key, b.slot)));
        let lanes = self.width.lanes::<S>();
        let mut groups: Vec<&[&Job<M, S>]> = Vec::new();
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
