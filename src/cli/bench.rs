//! `hydrogas bench`: run-steps per second of each engine on this machine, measured in one
//! process, and the CPU/GPU ratios.

use super::thread_pool;
use hydrogas::bench::bench_plan;
use hydrogas::engine::cpu::CpuPrecision;
use hydrogas::engine::cpu::{run_range, Prepared};
use hydrogas::engine::gpu::{adapters, GpuEngine};
use hydrogas::error::{Error, Result};
use hydrogas::study::plan::Plan;
use std::time::Instant;

/// Run-steps up to which a measurement is repeated three times and the fastest kept (warm
/// caches and threads; longer ones are timed once).
const REPEAT_BELOW_RUN_STEPS: u64 = 50_000_000;

/// (run-steps, seconds) of the fastest of the repetitions of `work`.
fn timed(run_steps: u64, mut work: impl FnMut() -> Result<u64>) -> Result<(u64, f64)> {
    let repeats = if run_steps < REPEAT_BELOW_RUN_STEPS {
        3
    } else {
        1
    };
    let mut best = (0, f64::INFINITY);
    for _ in 0..repeats {
        let start = Instant::now();
        let steps = work()?;
        let s = start.elapsed().as_secs_f64();
        if s < best.1 {
            best = (steps, s);
        }
    }
    Ok(best)
}

fn cpu_steps<R: CpuPrecision>(plan: &Plan, prepared: &Prepared<R>) -> Result<u64> {
    Ok(run_range(plan, prepared, 0..plan.runs())
        .iter()
        .map(|r| r.steps as u64)
        .sum())
}

pub fn bench(sizes: &[u64], steps: u32, threads: Option<usize>, cpu_only: bool) -> Result<()> {
    let pool = thread_pool(threads)?;
    let gpus: Vec<GpuEngine> = if cpu_only {
        Vec::new()
    } else {
        (0..adapters().len())
            .filter_map(|i| GpuEngine::with_adapter(i).ok())
            .collect()
    };
    println!(
        "workload: on-off sky-hook, ideal valve, paper course at 40 km/h, {steps} steps per run; cpu engine on {} threads; fastest of 3 below 5e7 run-steps",
        pool.current_num_threads()
    );
    println!(
        "{:<48} {:>8} {:>12} {:>9} {:>14}",
        "engine", "runs", "run-steps", "seconds", "run-steps/s"
    );
    for &runs in sizes {
        let plan = bench_plan(runs, steps)?;
        let planned = runs * steps as u64;
        let (p32, p64) = (Prepared::<f32>::new(&plan), Prepared::<f64>::new(&plan));
        let mut rates = Vec::new();
        for (name, (n, s)) in [
            (
                "cpu f32",
                pool.install(|| timed(planned, || cpu_steps(&plan, &p32)))?,
            ),
            (
                "cpu f64",
                pool.install(|| timed(planned, || cpu_steps(&plan, &p64)))?,
            ),
        ] {
            println!(
                "{name:<48} {runs:>8} {n:>12} {s:>9.3} {:>14.4e}",
                n as f64 / s
            );
            rates.push((name.to_string(), n as f64 / s));
        }
        for g in &gpus {
            let (n, s) = timed(planned, || {
                let results = g
                    .run_range(&plan, &p32, 0..plan.runs())
                    .map_err(|e| Error::Run(format!("{}: {e}", g.adapter.label())))?;
                Ok(results.iter().map(|r| r.steps as u64).sum())
            })?;
            let name = format!("gpu f32 {}", g.adapter.name);
            println!(
                "{name:<48} {runs:>8} {n:>12} {s:>9.3} {:>14.4e}",
                n as f64 / s
            );
            rates.push((name, n as f64 / s));
        }
        for (name, rate) in rates.iter().skip(2) {
            println!(
                "  ratio cpu f32 / {name} at {runs} runs: {:.3}",
                rates[0].1 / rate
            );
        }
    }
    Ok(())
}
