//! `hydrogas check`: validate a study and print its plan, its size and an estimate of its time.

use super::thread_pool;
use hydrogas::engine::cpu::{run_range, CpuPrecision, Prepared};
use hydrogas::engine::Precision;
use hydrogas::error::Result;
use hydrogas::metrics::FLOAT_METRICS;
use hydrogas::study::plan::{DesignState, Plan};
use hydrogas::study::Study;
use std::path::Path;
use std::time::Instant;

pub fn check(study_path: &Path, precision: Precision, threads: Option<usize>) -> Result<()> {
    let plan = Plan::new(Study::load(study_path)?)?;
    let pool = thread_pool(threads)?;
    let info = &plan.study.info;
    println!("study      {} ({})", info.name, study_path.display());
    println!("model      quarter-car, seed {}", info.seed);
    let names = |axes: &[hydrogas::study::plan::Axis]| -> String {
        axes.iter()
            .map(|a| format!("{} ×{}", a.name, a.values.len()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "designs    {}  [{}]",
        plan.designs.len(),
        names(&plan.design_axes)
    );
    println!(
        "terrains   {}  [{}]",
        plan.terrains.len(),
        names(&plan.terrain_axes)
    );
    println!(
        "speeds     {}  {:?} km/h",
        plan.speeds_kmh.len(),
        plan.speeds_kmh
    );
    println!("runs       {}", plan.runs());
    let (mut invalid, mut no_eq) = (Vec::new(), Vec::new());
    for (i, d) in plan.designs.iter().enumerate() {
        match &d.state {
            DesignState::Invalid(m) => invalid.push((i, m)),
            DesignState::NoEquilibrium(m) => no_eq.push((i, m)),
            DesignState::Ready(..) => {}
        }
    }
    for (label, list) in [("invalid", &invalid), ("no_equilibrium", &no_eq)] {
        if let Some((i, m)) = list.first() {
            println!(
                "warning    {} designs will be `{label}`; design {i}: {m}",
                list.len()
            );
        }
    }
    let mut total_steps: u64 = 0;
    let (mut min_steps, mut max_steps) = (u32::MAX, 0);
    for id in 0..plan.runs() {
        let ix = plan.run_index(id);
        if let DesignState::Ready(model, _) = &plan.designs[ix.design_id as usize].state {
            let s = plan.steps(
                model,
                &plan.terrains[ix.terrain_id as usize].terrain,
                plan.speeds_kmh[ix.speed_index],
            );
            total_steps += s as u64;
            min_steps = min_steps.min(s);
            max_steps = max_steps.max(s);
        }
    }
    if total_steps > 0 {
        println!("steps      {total_steps} run-steps ({min_steps}–{max_steps} per run)");
    }
    let columns = 8 + plan.design_axes.len() + plan.terrain_axes.len() + FLOAT_METRICS.len();
    println!(
        "memory     {:.1} MiB of results ({} columns × 8 B per run); per-run state does not grow with steps",
        (plan.runs() as f64 * columns as f64 * 8.0) / (1 << 20) as f64,
        columns
    );
    if total_steps > 0 {
        let sample = plan.runs().min(256);
        let rate = pool.install(|| match precision {
            Precision::F32 => calibrate::<f32>(&plan, sample),
            Precision::F64 => calibrate::<f64>(&plan, sample),
        });
        println!(
            "estimate   {:.1} s on the CPU engine ({}, {} threads; {:.3e} run-steps/s measured on the first {sample} runs)",
            total_steps as f64 / rate,
            precision.as_str(),
            pool.current_num_threads(),
            rate
        );
    }
    println!("ok");
    Ok(())
}

/// Run-steps per second of the CPU engine on the first `runs` runs of the plan.
fn calibrate<R: CpuPrecision>(plan: &Plan, runs: u64) -> f64 {
    let prepared = Prepared::<R>::new(plan);
    let start = Instant::now();
    let steps: u64 = run_range(plan, &prepared, 0..runs)
        .iter()
        .map(|r| r.steps as u64)
        .sum();
    steps.max(1) as f64 / start.elapsed().as_secs_f64().max(1e-9)
}
