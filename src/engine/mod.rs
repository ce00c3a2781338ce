//! Engines (DESIGN §6): they turn a plan's runs into one result row each.

pub mod cpu;
pub mod gpu;
pub mod lanes;
pub mod setup;
pub mod shaders;

use crate::model::vehicle::RunResult;

/// Floating-point precision of an engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    pub fn as_str(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

/// The engine a run uses; a GPU chosen by `--backend auto` hands a failed batch to the CPU
/// (`true`), one chosen by `--backend gpu` fails the run (`false`).
pub enum Engine {
    Cpu,
    Gpu(Box<gpu::GpuEngine>, bool),
}

/// Runs one batch on the chosen engine. Under `auto` a GPU failure (device lost, out of memory,
/// a run cut short) reruns the batch on the CPU engine with a warning on stderr. `stop` is asked
/// between GPU dispatches, and on the CPU between lane groups or runs and every
/// [`cpu::STOP_CHECK_STEPS`] steps; when it says so the batch is abandoned with an error (the
/// caller says why).
pub fn run_batch<R: cpu::CpuPrecision>(
    plan: &crate::study::plan::Plan,
    engine: &Engine,
    prepared: &cpu::Prepared<R>,
    prepared_f32: Option<&cpu::Prepared<f32>>,
    runs: std::ops::Range<u64>,
    quiet: bool,
    stop: cpu::Stop,
) -> crate::error::Result<Vec<RunResult>> {
    let stopped = || {
        crate::error::Error::Run(format!(
            "runs {}..{}: {}",
            runs.start,
            runs.end,
            gpu::GpuError::Stopped
        ))
    };
    let cpu = || cpu::run_range_until(plan, prepared, runs.clone(), stop).ok_or_else(stopped);
    match (engine, prepared_f32) {
        (Engine::Gpu(g, fallback), Some(p32)) => {
            match g.run_range_until(plan, p32, runs.clone(), stop) {
                Ok(r) => Ok(r),
                Err(gpu::GpuError::Stopped) => Err(stopped()),
                Err(e) if *fallback => {
                    if !quiet {
                        eprintln!(
                            "warning: {e}; runs {}..{} rerun on the CPU engine",
                            runs.start, runs.end
                        );
                    }
                    cpu()
                }
                Err(e) => Err(crate::error::Error::Run(format!(
                    "{}: {e}",
                    g.adapter.label()
                ))),
            }
        }
        _ => cpu(),
    }
}
