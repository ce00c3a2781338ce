//! What the engines see of a vehicle model ([`VehicleModel`]: parameters and run state
//! generic over the number type, the WGSL twin, the run's life) and what comes out of a run:
//! its end, its metrics and the model's own detail values ([`Finished`]), and the row of a
//! finished run ([`RunResult`]) that the output layer writes.

use crate::metrics::bands::SeatSpectrum;
use crate::metrics::Metrics;
use crate::model::characteristics::Linearised;
use crate::model::hsu::NoEquilibrium;
use crate::model::road::RoadInput;
use crate::real::{F32xN, F64xN, Real, Scalar};
use crate::study::spec::Model;
use std::ops::Range;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    Ok,
    /// A non-finite state at this step.
    Diverged(u32),
}

/// A model's own result column, after the shared ones.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DetailColumn {
    pub name: String,
    pub kind: DetailKind,
}

/// What a detail column holds per row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DetailKind {
    /// One f64.
    Float,
    /// A list of f64, one per unit (of this many units).
    FloatPerUnit(usize),
    /// A list of u32 counts, one per unit (of this many units).
    CountPerUnit(usize),
}

impl DetailKind {
    /// Bytes of one row's value: 8 per f64, 4 per u32.
    pub fn bytes(self) -> usize {
        match self {
            DetailKind::Float => 8,
            DetailKind::FloatPerUnit(n) => 8 * n,
            DetailKind::CountPerUnit(n) => 4 * n,
        }
    }
}

/// One row's value of a detail column, of the column's kind.
#[derive(Clone, Debug, PartialEq)]
pub enum DetailValue {
    Float(f64),
    FloatPerUnit(Vec<f64>),
    CountPerUnit(Vec<u32>),
}

/// One run's values of its model's detail columns, in their order; behind one thin pointer, so
/// that a row without them (a failed run, a model without detail columns) holds 8 bytes.
pub type Detail = Option<Box<Vec<DetailValue>>>;

/// What a finished run measured: the row's metrics and the model's detail values behind them
/// ([`VehicleModel::detail_columns`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    pub end: RunEnd,
    pub metrics: Metrics,
    pub detail: Detail,
}

/// A vehicle model as the engines see it: parameters and run state generic over the number
/// type (f32, f64, or N lanes of either), its WGSL twin, and the run's life — prepare, initial,
/// advance, finish. `advance` is one source for every number type: a lane computes the bits
/// the one-run path of its precision computes.
pub trait VehicleModel: Send + Sync + 'static {
    /// A short name for labels (GPU pipelines, their cache files).
    const NAME: &'static str;
    /// The WGSL modules of the model after the shared ones, in dependency order.
    const WGSL: &'static [(&'static str, &'static str)];
    /// WGSL names of the parameter and run-state structs and of the advance function, which
    /// the shared entry point (`shaders/main.wgsl`) reaches through aliases.
    const WGSL_PARAMS: &'static str;
    const WGSL_STATE: &'static str;
    const WGSL_ADVANCE: &'static str;
    /// Parameter keys no sweep or variant may vary, each with the reason (the error's text
    /// after the key).
    const FIXED_KEYS: &'static [(&'static str, &'static str)];

    /// One design's parameters: f32 and u32 members only, laid out as the WGSL struct.
    type Params<R: Real>: Copy + Send + Sync;
    /// Everything a run carries between steps, resumable at any step.
    type State<R: Real>: Copy + Send;

    /// Validates the design and solves its static equilibrium (in f64).
    fn prepare<R: Scalar>(m: &Model) -> Result<Self::Params<R>, NoEquilibrium>;
    /// The state a run starts from: static equilibrium.
    fn initial<R: Real>(p: &Self::Params<R>) -> Self::State<R>;
    /// Advances over steps `steps` (the step counter shared by all lanes; every running lane is
    /// at `steps.start`), each lane up to its `step_end` or until it diverges, with metrics from
    /// `metrics_from_step` on; the seat's acceleration and a_w go to `bands`.
    #[allow(clippy::too_many_arguments)]
    fn advance<R: Real>(
        p: &Self::Params<R>,
        road: &impl RoadInput<R>,
        dt_s: R,
        run: &mut Self::State<R>,
        steps: Range<u32>,
        step_end: R::Count,
        metrics_from_step: R::Count,
        bands: &mut impl SeatSpectrum<R>,
    );
    /// How lane `lane` ended and what it measured (the seat bands are the caller's).
    fn finish<R: Real>(p: &Self::Params<R>, run: &Self::State<R>, lane: usize) -> Finished;
    /// The next step and whether it diverged, of a one-run f32 state (the GPU's read-back).
    fn progress(run: &Self::State<f32>) -> (u32, bool);
    /// Cost of one step in quarter-car steps (sizes the GPU's dispatches).
    fn step_cost(m: &Model) -> u64;
    /// The track bridges the profile over this length before the wheels meet it, m.
    fn bridge_m(m: &Model) -> Option<f64>;
    /// The design's linearisation at static (its dt bound and static travel).
    fn linearise(m: &Model) -> Result<Linearised, NoEquilibrium>;
    /// The model's own result columns, after the shared ones, in the order of the values its
    /// `finish` gives.
    fn detail_columns(m: &Model) -> Vec<DetailColumn>;

    /// N designs' f32 parameters as one lane group's, or None when their discrete settings
    /// (u32 members) differ.
    fn gather<const N: usize>(p: [&Self::Params<f32>; N]) -> Option<Self::Params<F32xN<N>>>;
    /// The same for f64 parameters.
    fn gather_f64<const N: usize>(p: [&Self::Params<f64>; N]) -> Option<Self::Params<F64xN<N>>>;
    /// The discrete settings lanes must share.
    fn settings(p: &Self::Params<f32>) -> Vec<u32>;
    /// The same of f64 parameters.
    fn settings_f64(p: &Self::Params<f64>) -> Vec<u32>;
    /// The f32 instances' bytes, as the GPU shares them.
    fn params_bytes(p: &[Self::Params<f32>]) -> &[u8];
    fn state_bytes(s: &[Self::State<f32>]) -> &[u8];
    fn states_from_bytes(bytes: &[u8]) -> Vec<Self::State<f32>>;
}

/// How a run ended (DESIGN §3.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    Diverged,
    NoEquilibrium,
    Invalid,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::NoEquilibrium => "no_equilibrium",
            Status::Invalid => "invalid",
        }
    }
}

/// One run's outcome: metrics and the model's detail values exist for `ok` runs only. For the
/// in-plane model `metrics` holds the seat's accelerations and, for every station metric, the
/// largest over the stations; `detail` the pitch figures and each station's own metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    pub status: Status,
    pub metrics: Option<Metrics>,
    pub steps: u32,
    pub detail: Detail,
}

/// The items of a [`VehicleModel`] impl that follow from its two shared structs (declared with
/// [`shared_struct!`](crate::shared_struct), the parameters with `gather`): their WGSL names,
/// the lane gather and settings, and the bytes the GPU shares.
#[macro_export]
macro_rules! vehicle_model_structs {
    ($params:ident, $state:ident) => {
        const WGSL_PARAMS: &'static str = stringify!($params);
        const WGSL_STATE: &'static str = stringify!($state);
        type Params<R: $crate::real::Real> = $params<R>;
        type State<R: $crate::real::Real> = $state<R>;
        #[inline(always)]
        fn gather<const N: usize>(
            p: [&$params<f32>; N],
        ) -> Option<$params<$crate::real::F32xN<N>>> {
            $crate::layout::Gather::<N>::gather(p)
        }
        #[inline(always)]
        fn gather_f64<const N: usize>(
            p: [&$params<f64>; N],
        ) -> Option<$params<$crate::real::F64xN<N>>> {
            $crate::layout::Gather::<N>::gather(p)
        }
        fn settings(p: &$params<f32>) -> Vec<u32> {
            let mut out = Vec::new();
            $crate::layout::Gather::<1>::settings(p, &mut out);
            out
        }
        fn settings_f64(p: &$params<f64>) -> Vec<u32> {
            let mut out = Vec::new();
            $crate::layout::Gather::<1>::settings(p, &mut out);
            out
        }
        fn params_bytes(p: &[$params<f32>]) -> &[u8] {
            bytemuck::cast_slice(p)
        }
        fn state_bytes(s: &[$state<f32>]) -> &[u8] {
            bytemuck::cast_slice(s)
        }
        fn states_from_bytes(bytes: &[u8]) -> Vec<$state<f32>> {
            bytemuck::pod_collect_to_vec(bytes)
        }
    };
}
