//! Ceilings on a study's size, checked by the plan before it allocates or runs anything, and
//! the plan's size and memory as they are checked. A study that means to exceed a ceiling
//! raises it in a `[limits]` table, e.g. `[limits] max_runs = 1_000_000_000`.

use crate::metrics::bands::BANDS;
use crate::metrics::comfort::COMFORT_METRICS;
use crate::metrics::FLOAT_METRICS;
use crate::model::vehicle::DetailColumn;
use crate::model::vehicle::RunResult;
use serde::Deserialize;

/// Runs per study: a 10^6-run study is a night on a GPU; 10^8 is a hundred times that and a
/// result file of tens of GB.
pub const MAX_RUNS: u64 = 100_000_000;
/// Designs per study: each is resolved and linearised up front (some 2 KB and 20 µs each).
pub const MAX_DESIGNS: u64 = 1_000_000;
/// Terrain cases per study: each is resolved up front and holds a profile.
pub const MAX_TERRAINS: u64 = 1_000_000;
/// RK4 steps per run: 2^24, the largest count whose times t = k·dt the f32 engines hold
/// exactly (2.3 h of driving at the default 0.5 ms); the engines count steps in 32 bits.
pub const MAX_STEPS_PER_RUN: u64 = 1 << 24;
/// Run-steps per study: 10^13 is about four days of the CPU engine at 2.6e7 run-steps/s.
pub const MAX_RUN_STEPS: u64 = 10_000_000_000_000;
/// Terrain samples over every profile: 2^27 (2 700 km of road at 2 cm) holds 1.5 GiB as f32
/// and f64.
pub const MAX_TERRAIN_SAMPLES: u64 = 1 << 27;
/// Rows per record batch of a result file (the last may be shorter), independent of how many
/// runs each engine batch computes: the writer holds one while it fills it.
pub const ROWS_PER_RECORD_BATCH: u64 = 16_384;
/// Estimated memory of a run, bytes: 4 GiB.
pub const MAX_MEMORY_BYTES: u64 = 4 << 30;

/// `[limits]`: the ceilings of this study (each defaults to the constant of its name).
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    pub max_runs: u64,
    pub max_designs: u64,
    pub max_terrains: u64,
    pub max_steps_per_run: u64,
    pub max_run_steps: u64,
    pub max_terrain_samples: u64,
    pub max_memory_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_runs: MAX_RUNS,
            max_designs: MAX_DESIGNS,
            max_terrains: MAX_TERRAINS,
            max_steps_per_run: MAX_STEPS_PER_RUN,
            max_run_steps: MAX_RUN_STEPS,
            max_terrain_samples: MAX_TERRAIN_SAMPLES,
            max_memory_bytes: MAX_MEMORY_BYTES,
        }
    }
}

impl Limits {
    /// Every ceiling at least 1; steps per run within the engines' 32-bit counters.
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            ("max_runs", self.max_runs),
            ("max_designs", self.max_designs),
            ("max_terrains", self.max_terrains),
            ("max_steps_per_run", self.max_steps_per_run),
            ("max_run_steps", self.max_run_steps),
            ("max_terrain_samples", self.max_terrain_samples),
            ("max_memory_bytes", self.max_memory_bytes),
        ];
        if let Some((k, _)) = all.iter().find(|(_, v)| *v == 0) {
            return Err(format!("key `limits.{k}`: expected at least 1, got 0"));
        }
        // The engines count steps, designs and terrain cases in 32 bits, and index a profile's
        // samples as 32-bit signed integers (the CPU lanes' vector conversion).
        for (k, v, max, why) in [
            (
                "max_steps_per_run",
                self.max_steps_per_run,
                u32::MAX as u64,
                "count",
            ),
            ("max_designs", self.max_designs, u32::MAX as u64, "count"),
            ("max_terrains", self.max_terrains, u32::MAX as u64, "count"),
            (
                "max_terrain_samples",
                self.max_terrain_samples,
                i32::MAX as u64,
                "index samples",
            ),
        ] {
            if v > max {
                return Err(format!(
                    "key `limits.{k}`: expected at most {max} (the engines {why} in 32 bits), got {v}"
                ));
            }
        }
        Ok(())
    }
}

/// The message of a size over its ceiling: the keys responsible (`subject`), what was
/// computed, the limit and how to raise it.
pub fn over(
    subject: &str,
    what: &str,
    size: impl std::fmt::Display,
    limit: &str,
    max: u64,
) -> String {
    format!(
        "{subject}: {what} is {size}, over the limit of {max}; shrink the study, or raise the limit with `[limits] {limit} = ...` if you mean it"
    )
}

/// The size of a plan, computed before its profiles are built or its runs simulated.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Size {
    pub designs: u64,
    pub terrains: u64,
    pub speeds: u64,
    pub runs: u64,
    /// Values held by the design axes (a sampled factor holds one per point).
    pub axis_values: u64,
    /// RK4 steps over every simulated run.
    pub run_steps: u64,
    /// Fewest and most steps of a simulated run (0 when no run is simulated).
    pub min_steps: u32,
    pub max_steps: u32,
    /// Samples over every terrain profile, and of the largest one.
    pub terrain_samples: u64,
    pub max_profile_samples: u64,
    /// Bytes of one result row ([`row_bytes`]).
    pub row_bytes: u64,
    /// Bytes of one design as held, before its axis indices ([`design_bytes`] of the plan's
    /// model).
    pub design_bytes: u64,
}

/// How an engine holds a plan: bytes per stored profile sample and runs per batch.
#[derive(Clone, Copy, Debug)]
pub struct Holding {
    pub sample_bytes: u64,
    pub batch_runs: u64,
}

/// The CPU engine in f32 or f64 (a default batch of 4096 runs).
pub fn cpu_holding(f64_precision: bool) -> Holding {
    Holding {
        sample_bytes: if f64_precision { 8 } else { 4 },
        batch_runs: 4096,
    }
}

/// The GPU engine: the f32 profiles twice (the CPU fallback's and the bank's source) and
/// batches of up to 2^18 runs.
pub const GPU_HOLDING: Holding = Holding {
    sample_bytes: 8,
    batch_runs: 1 << 18,
};

/// Estimated memory of a run, bytes, by what holds it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Memory {
    /// Resolved designs with their run parameters, and the design axes' values.
    pub designs: u64,
    /// Stored profiles, plus the buffers of the largest one while it is built.
    pub profiles: u64,
    /// Batches in flight: the engine's, the writer's, and one record batch of rows.
    pub batches: u64,
    /// The process itself (code, thread stacks touched, allocator).
    pub process: u64,
}

impl Memory {
    pub fn total(&self) -> u64 {
        self.designs + self.profiles + self.batches + self.process
    }
}

/// Buffers of one profile while it is built, bytes per sample: the random section and its
/// spectrum (complex, half the samples), the f64 profile and the engine's copy.
const PROFILE_BUILD_BYTES_PER_SAMPLE: u64 = 8 + 8 + 8 + 8;

/// What the process holds before any plan: measured on the reference machine (`check` of a
/// one-run study).
const PROCESS_BYTES: u64 = 12 << 20;

impl Size {
    /// The memory of running the plan on the engine that holds most: the CPU's in f32 or f64,
    /// or a GPU's.
    pub fn largest_memory(&self, design_axes: u64) -> Memory {
        [cpu_holding(false), cpu_holding(true), GPU_HOLDING]
            .map(|h| self.memory(h, design_axes))
            .into_iter()
            .max_by_key(|m| m.total())
            .expect("three holdings")
    }

    /// The memory of running the plan held as `h` describes; every product saturates.
    pub fn memory(&self, h: Holding, design_axes: u64) -> Memory {
        let designs = self
            .designs
            .saturating_mul(self.design_bytes + 8 * design_axes)
            .saturating_add(self.axis_values.saturating_mul(32));
        let profiles = self
            .terrain_samples
            .saturating_mul(h.sample_bytes)
            .saturating_add(
                self.max_profile_samples
                    .saturating_mul(PROFILE_BUILD_BYTES_PER_SAMPLE),
            );
        let batch = self.runs.min(h.batch_runs);
        let result_bytes = std::mem::size_of::<RunResult>() as u64 + self.row_bytes;
        let rows = self.runs.min(ROWS_PER_RECORD_BATCH);
        Memory {
            designs,
            profiles,
            batches: (2 * batch).saturating_mul(result_bytes) + rows * self.row_bytes,
            process: PROCESS_BYTES,
        }
    }
}

/// Bytes of a result row: ids, axes, speed, status, static travel, steps, the metrics, the
/// comfort metrics and label (8 bytes each), and the model's `detail` columns
/// ([`DetailKind::bytes`](crate::model::vehicle::DetailKind::bytes)).
pub fn row_bytes(
    design_axes: usize,
    terrain_axes: usize,
    detail: &[DetailColumn],
    bands: bool,
) -> u64 {
    let base =
        8 * (8 + design_axes + terrain_axes + FLOAT_METRICS.len() + COMFORT_METRICS.len() + 2);
    // Two band lists and the boundary columns.
    let bands = if bands { 8 * (2 * BANDS + 2) } else { 0 };
    let detail: usize = detail.iter().map(|c| c.kind.bytes()).sum();
    (base + detail + bands) as u64
}

/// A byte count for people: `512 B`, `3.2 KiB`, `41.0 MiB`, `2.50 GiB`.
pub fn bytes_label(bytes: u64) -> String {
    let b = bytes as f64;
    match bytes {
        0..1024 => format!("{bytes} B"),
        1024..1_048_576 => format!("{:.1} KiB", b / 1024.0),
        1_048_576..1_073_741_824 => format!("{:.1} MiB", b / 1_048_576.0),
        _ => format!("{:.2} GiB", b / 1_073_741_824.0),
    }
}
