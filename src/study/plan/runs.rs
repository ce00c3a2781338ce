//! What a plan holds — its design and terrain axes, designs, terrain cases and speeds, each
//! run's index (run_id = (design_id · terrains + terrain_id) · speeds + speed index) — and
//! what a run of it is: its duration, steps and profile.

use super::paths::axis_key;
use crate::error::{Error, Result};
use crate::metrics::boundaries::BoundaryTable;
use crate::model::characteristics::Linearised;
use crate::model::vehicle::{DetailColumn, VehicleModel};
use crate::study::limits::Size;
use crate::study::points::Points;
use crate::study::sample::all_numbers;
use crate::study::spec::{Model, ModelKind, Terrain, MAX_STATIONS};
use crate::study::Study;
use toml::Value;

/// One varied quantity and its values, named by its dotted path (the output column's name).
#[derive(Clone, Debug)]
pub struct Axis {
    pub name: String,
    pub values: Vec<Value>,
    /// Where the values come from: `variant`, `sweep`, or the sampler and the distribution.
    pub origin: String,
    /// How the values were chosen, for the output's field metadata (plots draw a grid as
    /// curves and samples as points, log-uniform ones on a log axis).
    pub kind: AxisKind,
}

/// How an axis's values were chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisKind {
    /// A grid of levels: a sweep, or a sample of `method = "grid"`.
    Sweep,
    Variant,
    Sampled,
    /// Sampled log-uniformly.
    SampledLog,
    Points,
}

impl AxisKind {
    /// The name in the output's field metadata (`hydrogas.axis`).
    pub fn as_str(self) -> &'static str {
        match self {
            AxisKind::Sweep => "sweep",
            AxisKind::Variant => "variant",
            AxisKind::Sampled => "sampled",
            AxisKind::SampledLog => "sampled log",
            AxisKind::Points => "points",
        }
    }
}

impl Axis {
    /// Whether every value is a number (Float64 column) rather than a string (Utf8 column).
    pub fn is_numeric(&self) -> bool {
        all_numbers(&self.values)
    }
}

/// What a design is before it runs.
#[derive(Clone, Debug)]
pub enum DesignState {
    /// Resolved, valid, with its static equilibrium and linearisation.
    Ready(Box<Model>, Box<Linearised>),
    /// A parameter outside its physical range (status `invalid`).
    Invalid(String),
    /// No static position inside the travel (status `no_equilibrium`).
    NoEquilibrium(String),
}

/// A design: its state and its index into each design axis' values.
#[derive(Clone, Debug)]
pub struct Design {
    pub state: DesignState,
    pub axis_index: Vec<usize>,
}

/// A terrain case: the course and its index into each terrain axis.
#[derive(Clone, Debug)]
pub struct TerrainCase {
    pub terrain: Terrain,
    pub axis_index: Vec<usize>,
}

/// Which design, terrain and speed a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunIndex {
    pub run_id: u64,
    pub design_id: u64,
    pub terrain_id: u64,
    pub speed_index: usize,
}

#[derive(Clone, Debug)]
pub struct Plan {
    pub study: Study,
    /// `variant` (when the study has `[[variant]]` cases) then the swept design paths.
    pub design_axes: Vec<Axis>,
    pub terrain_axes: Vec<Axis>,
    pub designs: Vec<Design>,
    pub terrains: Vec<TerrainCase>,
    pub speeds_kmh: Vec<f64>,
    /// Runs, steps, terrain samples and row bytes, checked against the study's `[limits]`.
    pub size: Size,
    /// The model's own result columns, after the shared ones (of the study's base).
    pub detail: Vec<DetailColumn>,
    /// The `[exposure] boundaries` table, read once.
    pub boundaries: Option<Boundaries>,
    /// The design points given as a table, read once.
    pub points: Option<std::sync::Arc<Points>>,
}

/// An exposure boundary table as the study names it, with the SHA-256 of the bytes read.
#[derive(Clone, Debug)]
pub struct Boundaries {
    pub file: String,
    pub table: BoundaryTable,
    pub sha256: String,
}

impl Plan {
    /// A finished run's metrics with the exposure its worst band permits, when the study gives
    /// a boundary table (the band-by-band rule of [`BoundaryTable::exposure`]).
    pub fn close_bands(&self, mut m: crate::metrics::Metrics) -> crate::metrics::Metrics {
        m.boundary = match (&self.boundaries, &m.bands) {
            (Some(b), Some(bands)) => Some(b.table.exposure(&bands.rms_mps2)),
            _ => None,
        };
        m
    }

    /// Refuses a plan whose designs vary anything but its `[sample.factors]` (a variant or a
    /// swept design parameter), for `what` (a sensitivity design, the optimiser) that varies
    /// the factors alone; terrain and speed axes are allowed.
    pub fn only_sampled_designs(&self, what: &str) -> Result<()> {
        let factors = self
            .study
            .sample
            .as_ref()
            .map_or(&[][..], |s| &s.factors[..]);
        match self
            .design_axes
            .iter()
            .find(|a| a.values.len() > 1 && !factors.iter().any(|f| f.path == a.name))
        {
            None => Ok(()),
            Some(axis) => Err(Error::input(
                &self.study.path,
                format!(
                    "key `{}`: {what} varies only the study's [sample.factors] (terrain and speed may be swept); make `{}` a factor or give it one value",
                    axis_key(&axis.name),
                    axis.name
                ),
            )),
        }
    }

    /// The vehicle model every run of the plan integrates.
    pub fn model(&self) -> ModelKind {
        self.study.info.model
    }

    /// The profile of terrain case `terrain_id` as the quarter-car sees it (the in-plane model
    /// bridges it over `in_plane.track_contact_length_m`): its realisation is seeded by the
    /// study seed and the case alone.
    pub fn profile<R: crate::real::Real>(&self, terrain_id: u64) -> crate::terrain::Profile<R> {
        self.terrains[terrain_id as usize].terrain.profile(
            self.study.base.simulation.terrain_spacing_m,
            crate::terrain::realisation_seed(self.study.info.seed, terrain_id),
        )
    }

    pub fn runs(&self) -> u64 {
        self.size.runs
    }

    /// run_id = (design_id · terrains + terrain_id) · speeds + speed index.
    pub fn run_index(&self, run_id: u64) -> RunIndex {
        let n_speeds = self.speeds_kmh.len() as u64;
        let n_terrains = self.terrains.len() as u64;
        RunIndex {
            run_id,
            design_id: run_id / (n_speeds * n_terrains),
            terrain_id: (run_id / n_speeds) % n_terrains,
            speed_index: (run_id % n_speeds) as usize,
        }
    }

    /// Simulated duration of a run: `simulation.duration_s`, or the time to cross the course.
    pub fn duration_s(&self, model: &Model, terrain: &Terrain, speed_kmh: f64) -> f64 {
        run_duration_s(model, terrain, speed_kmh)
    }

    /// Number of RK4 steps of a run (the plan's runs are bounded by `[limits]`; other speeds,
    /// such as a ride-limit search's, saturate at u32::MAX).
    pub fn steps(&self, model: &Model, terrain: &Terrain, speed_kmh: f64) -> u32 {
        run_steps_f64(model, terrain, speed_kmh) as u32
    }

    /// RK4 steps of run `run_id` (0 for a design that is not simulated).
    pub fn run_steps(&self, run_id: u64) -> u32 {
        let ix = self.run_index(run_id);
        match &self.designs[ix.design_id as usize].state {
            DesignState::Ready(model, _) => self.steps(
                model,
                &self.terrains[ix.terrain_id as usize].terrain,
                self.speeds_kmh[ix.speed_index],
            ),
            _ => 0,
        }
    }
}

/// Simulated duration of a run: `simulation.duration_s`, or the time to cross the course.
pub(super) fn run_duration_s(model: &Model, terrain: &Terrain, speed_kmh: f64) -> f64 {
    if model.simulation.duration_s > 0.0 {
        model.simulation.duration_s
    } else {
        terrain.length_m() / (speed_kmh / 3.6)
    }
}

/// RK4 steps of a run, ceil(duration / dt), in f64 (inf or NaN for a degenerate run).
pub(super) fn run_steps_f64(model: &Model, terrain: &Terrain, speed_kmh: f64) -> f64 {
    (run_duration_s(model, terrain, speed_kmh) / model.simulation.dt_s).ceil()
}

/// Bytes per design as the plan and the engines hold it, before its axis indices (8 bytes
/// each): the model, its linearisation (with the in-plane stations' static travel, at most
/// [`MAX_STATIONS`]), and model M's run parameters in f64 (the larger precision).
pub fn design_bytes<M: VehicleModel>() -> u64 {
    let stations = if M::NAME == crate::model::in_plane::InPlane::NAME {
        MAX_STATIONS
    } else {
        0
    };
    (std::mem::size_of::<Design>()
        + std::mem::size_of::<Model>()
        + std::mem::size_of::<Linearised>()
        + 8 * stations
        + std::mem::size_of::<Option<M::Params<f64>>>()) as u64
}
