//! `hydrogas check`: validate a study and print its plan, its size and an estimate of its time.

use super::thread_pool;
use hydrogas::engine::cpu::{run_range, CpuPrecision, Prepared};
use hydrogas::engine::Precision;
use hydrogas::error::Result;
use hydrogas::metrics::comfort::COMFORT_METRICS;
use hydrogas::metrics::FLOAT_METRICS;
use hydrogas::study::plan::{Axis, DesignState, Plan};
use hydrogas::study::Study;
use std::path::Path;
use std::time::Instant;

pub fn check(study_path: &Path, precision: Precision, threads: Option<usize>) -> Result<()> {
    let plan = Plan::new(Study::load(study_path)?)?;
    let pool = thread_pool(threads)?;
    let info = &plan.study.info;
    println!("study      {} ({})", info.name, study_path.display());
    let model = match info.model {
        hydrogas::study::spec::ModelKind::QuarterCar => "quarter-car".to_string(),
        hydrogas::study::spec::ModelKind::InPlane => {
            format!(
                "in-plane, {} stations per side",
                plan.study.base.in_plane.station_positions_m.len()
            )
        }
    };
    println!("model      {model}, seed {}", info.seed);
    if let Some(spec) = &plan.study.sample {
        let points = plan.design_axes.last().map_or(0, |a| a.values.len());
        println!("sample     {points} points by {}", spec.method.as_str());
        if spec.method == hydrogas::study::sample::Method::Sobol && !points.is_power_of_two() {
            println!(
                "warning    a Sobol' sample is balanced in every stratum only at a power of two points; {points} is not (take {} or {})",
                points.next_power_of_two() / 2,
                points.next_power_of_two()
            );
        }
    }
    println!("designs    {}", plan.designs.len());
    for axis in &plan.design_axes {
        println!("  {}", factor_line(axis));
    }
    println!("terrains   {}", plan.terrains.len());
    for axis in &plan.terrain_axes {
        println!("  {}", factor_line(axis));
    }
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
        let s = plan.run_steps(id);
        if s > 0 {
            total_steps += s as u64;
            min_steps = min_steps.min(s);
            max_steps = max_steps.max(s);
        }
    }
    if total_steps > 0 {
        println!("steps      {total_steps} run-steps ({min_steps}–{max_steps} per run)");
    }
    let stations = match info.model {
        hydrogas::study::spec::ModelKind::QuarterCar => 0,
        hydrogas::study::spec::ModelKind::InPlane => {
            plan.study.base.in_plane.station_positions_m.len()
        }
    };
    // Per row: ids, axes, speed, status, static travel, steps, the metrics, the comfort metrics
    // and label, and for in-plane
    // runs the pitch figures and one value per station of every station metric.
    let row_bytes = 8
        * (8 + plan.design_axes.len()
            + plan.terrain_axes.len()
            + FLOAT_METRICS.len()
            + COMFORT_METRICS.len()
            + 2)
        + if stations > 0 {
            8 * 4 + 8 * stations * (FLOAT_METRICS.len() - 1) + 4 * stations
        } else {
            0
        };
    let bytes = plan.runs() as f64 * row_bytes as f64;
    let size = if bytes < (1 << 20) as f64 {
        format!("{:.1} KiB", bytes / 1024.0)
    } else {
        format!("{:.1} MiB", bytes / (1 << 20) as f64)
    };
    println!("memory     {size} of results ({row_bytes} B per run); per-run state does not grow with steps");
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

/// One factor of the plan: its name, where its values come from, how many distinct values it
/// takes and their range (numbers) or list (names).
fn factor_line(axis: &Axis) -> String {
    let mut distinct: Vec<&toml::Value> = Vec::new();
    for v in &axis.values {
        if !distinct.contains(&v) {
            distinct.push(v);
        }
    }
    let values = if axis.is_numeric() {
        let nums: Vec<f64> = axis
            .values
            .iter()
            .filter_map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            .collect();
        let (lo, hi) = nums
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
        let show = |x: f64| {
            if x.fract() == 0.0 && x.abs() < 1e15 {
                format!("{x}")
            } else {
                format!("{x:.4e}")
            }
        };
        if distinct.len() == 1 {
            show(lo)
        } else {
            format!("{} to {}", show(lo), show(hi))
        }
    } else {
        distinct
            .iter()
            .map(|v| v.as_str().unwrap_or_default())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{:<34} {:>6} values  {values}  ({})",
        axis.name,
        distinct.len(),
        axis.origin
    )
}
