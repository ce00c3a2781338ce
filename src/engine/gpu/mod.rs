//! The GPU engine (DESIGN §6): wgpu 30 and the WGSL twins of the model, one invocation per run.
//! A run's whole state lives in a storage buffer and each dispatch advances every run by a
//! chunk of steps, so no dispatch runs long; only the final states (the metric accumulators)
//! are read back, and the CPU closes them with the same `Accumulator::finish`.
//!
//! The engine and its device are in `engine.rs`, found through `adapter.rs`; its pipelines are
//! compiled in `pipeline.rs`, through the on-disk cache of `cache.rs`, and timed in `startup.rs`;
//! a range of runs goes in batches (`batch.rs`) whose buffers are `buffers.rs`'s, sized and
//! dispatched by `dispatch.rs`, with the structs the shaders share in `runs.rs`; `error.rs` says
//! why it failed.

mod adapter;
mod batch;
mod buffers;
mod cache;
mod dispatch;
mod engine;
mod error;
mod pipeline;
mod runs;
mod startup;

pub use adapter::{adapters, AdapterSummary};
pub use cache::{pipeline_cache_dir, CacheUse, PIPELINE_CACHE_DIR_ENV};
pub use engine::GpuEngine;
pub use error::GpuError;
pub use runs::{BankRoad, Chunk, RunSpec};
pub use startup::Startup;
