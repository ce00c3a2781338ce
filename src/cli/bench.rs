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

fn cpu_rate<R: CpuPrecision>(plan: &Plan) -> (u64, f64) {
    let prepared = Prepared::<R>::new(plan);
    let start = Instant::now();
    let steps: u64 = run_range(plan, &prepared, 0..plan.runs())
        .iter()
        .map(|r| r.steps as u64)
        .sum();
    (steps, start.elapsed().as_secs_f64())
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
        "workload: on-off sky-hook, ideal valve, paper course at 40 km/h, {steps} steps per run; cpu engine on {} threads",
        pool.current_num_threads()
    );
    println!(
        "{:<48} {:>8} {:>12} {:>9} {:>14}",
        "engine", "runs", "run-steps", "seconds", "run-steps/s"
    );
    for &runs in sizes {
        let plan = bench_plan(runs, steps)?;
        let mut rates = Vec::new();
        for (name, (n, s)) in [
            ("cpu f32", pool.install(|| cpu_rate::<f32>(&plan))),
            ("cpu f64", pool.install(|| cpu_rate::<f64>(&plan))),
        ] {
            println!(
                "{name:<48} {runs:>8} {n:>12} {s:>9.3} {:>14.4e}",
                n as f64 / s
            );
            rates.push((name.to_string(), n as f64 / s));
        }
        let prepared = Prepared::<f32>::new(&plan);
        for g in &gpus {
            let start = Instant::now();
            let results = g
                .run_range(&plan, &prepared, 0..plan.runs())
                .map_err(|e| Error::Run(format!("{}: {e}", g.adapter.label())))?;
            let s = start.elapsed().as_secs_f64();
            let n: u64 = results.iter().map(|r| r.steps as u64).sum();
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
