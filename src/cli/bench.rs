//! `hydrogas bench`: run-steps per second of each engine on this machine, measured in one
//! process, and the CPU/GPU ratios.

use super::common::{print_json, thread_pool};
use hydrogas::bench::bench_plan;
use hydrogas::engine::cpu::Prepared;
use hydrogas::engine::gpu::{adapters, GpuEngine};
use hydrogas::engine::lanes::{run_range_lanes_with, LaneWidth};
use hydrogas::error::{Error, Result};
use hydrogas::study::spec::ModelKind;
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

fn steps_of(results: &[hydrogas::model::vehicle::RunResult]) -> u64 {
    results.iter().map(|r| r.steps as u64).sum()
}

/// What to time, and how.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Numbers of runs to time, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1000u64, 10000, 100000])]
    sizes: Vec<u64>,
    /// RK4 steps per run (0.5 ms each).
    #[arg(long, default_value_t = 2000)]
    steps: u32,
    /// Worker threads (default: all cores; at most four per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Time the CPU engine only.
    #[arg(long)]
    cpu_only: bool,
    /// Time each engine without and with the seat's 1/3-octave bands, and their cost.
    #[arg(long)]
    bands: bool,
    /// Vehicle models to time, comma-separated.
    #[arg(long, value_delimiter = ',', default_values = ["quarter-car", "in-plane"])]
    models: Vec<ModelKind>,
    /// The CPU engine's lane groups (default: AVX2 where the processor has it: eight f32 or
    /// four f64 lanes).
    #[arg(long)]
    lane_width: Option<LaneWidth>,
    /// Print every measurement and ratio as one JSON object once all are measured.
    #[arg(long)]
    json: bool,
}

/// One measurement: an engine's run-steps per second on one size of one model.
#[derive(serde::Serialize)]
struct Measured {
    model: String,
    engine: String,
    bands: bool,
    runs: u64,
    run_steps: u64,
    seconds: f64,
    run_steps_per_s: f64,
}

/// A ratio of two measurements of one run: the CPU f32 engine's run-steps/s over a GPU's
/// (below 1: the GPU is faster), or an engine's time with the seat bands over its time without.
#[derive(serde::Serialize)]
struct Ratio {
    model: String,
    runs: u64,
    engine: String,
    what: &'static str,
    ratio: f64,
}

/// Everything `bench --json` prints.
#[derive(serde::Serialize)]
struct Report {
    workload: String,
    cpu_threads: usize,
    lane_width: String,
    steps_per_run: u32,
    measurements: Vec<Measured>,
    ratios: Vec<Ratio>,
    gpu_startup: Vec<GpuStartup>,
}

/// A GPU's start-up: device, the pipelines compiled for the measurements, first dispatch.
#[derive(serde::Serialize)]
struct GpuStartup {
    adapter: String,
    seconds_before_first_dispatch: f64,
    first_dispatch_s: Option<f64>,
    summary: String,
}

pub fn bench(a: &Args) -> Result<()> {
    let (sizes, steps, threads, cpu_only, bands) =
        (&a.sizes, a.steps, a.threads, a.cpu_only, a.bands);
    let width = a.lane_width.unwrap_or_else(LaneWidth::detect);
    if !LaneWidth::available().contains(&width) {
        return Err(Error::Input {
            file: "--lane-width".into(),
            message: format!(
                "{} is not available here; this processor runs {}",
                width.describe(),
                LaneWidth::available()
                    .iter()
                    .map(|w| w.describe())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    let pool = thread_pool(threads)?;
    let gpus: Vec<GpuEngine> = if cpu_only {
        Vec::new()
    } else {
        super::quiet::without_driver_messages(super::quiet::on(), || {
            (0..adapters().len())
                .filter_map(|i| GpuEngine::with_adapter(i).ok())
                .collect()
        })
    };
    let mut report = Report {
        workload: format!(
            "on-off sky-hook, ideal valve, paper course at 40 km/h, {steps} steps per run{}",
            if bands {
                "; each engine without and with the seat's 1/3-octave bands"
            } else {
                ""
            }
        ),
        cpu_threads: pool.current_num_threads(),
        lane_width: width.describe(),
        steps_per_run: steps,
        measurements: Vec::new(),
        ratios: Vec::new(),
        gpu_startup: Vec::new(),
    };
    let text = !a.json;
    if text {
        say!(
            "workload: {}; cpu engine on {} threads, {}; fastest of 3 below 5e7 run-steps",
            report.workload,
            report.cpu_threads,
            report.lane_width
        );
    }
    for &model in &a.models {
        bench_model(
            &pool,
            &gpus,
            model,
            sizes,
            steps,
            bands,
            width,
            text,
            &mut report,
        )?;
    }
    for g in &gpus {
        let s = g.startup();
        if text {
            say!("{} on {}", s.summary(), g.adapter.name);
        }
        report.gpu_startup.push(GpuStartup {
            adapter: g.adapter.label(),
            seconds_before_first_dispatch: s.before_dispatch_s(),
            first_dispatch_s: s.first_dispatch_s,
            summary: s.summary(),
        });
    }
    if a.json {
        print_json(&report)?;
    }
    Ok(())
}

/// One model's table: every size on every engine, and the ratios, printed as measured when
/// `text` and added to `report`.
#[allow(clippy::too_many_arguments)]
fn bench_model(
    pool: &rayon::ThreadPool,
    gpus: &[GpuEngine],
    model: ModelKind,
    sizes: &[u64],
    steps: u32,
    bands: bool,
    width: LaneWidth,
    text: bool,
    report: &mut Report,
) -> Result<()> {
    if text {
        say!(
            "{:<48} {:>8} {:>12} {:>9} {:>14}",
            format!("{} engine", model.name()),
            "runs",
            "run-steps",
            "seconds",
            "run-steps/s"
        );
    }
    let variants: &[bool] = if bands { &[false, true] } else { &[false] };
    for &runs in sizes {
        let planned = runs * steps as u64;
        // (engine, bands) → run-steps/s, in the order measured.
        let mut rates: Vec<(String, bool, f64)> = Vec::new();
        for &with_bands in variants {
            let plan = bench_plan(model, runs, steps, with_bands)?;
            let suffix = if with_bands { " +bands" } else { "" };
            let (p32, p64) = (Prepared::<f32>::new(&plan), Prepared::<f64>::new(&plan));
            let mut measured = vec![
                (
                    "cpu f32".to_string(),
                    pool.install(|| {
                        timed(planned, || {
                            Ok(steps_of(&run_range_lanes_with(
                                &plan,
                                &p32,
                                0..plan.runs(),
                                width,
                            )))
                        })
                    })?,
                ),
                (
                    "cpu f64".to_string(),
                    pool.install(|| {
                        timed(planned, || {
                            Ok(steps_of(&run_range_lanes_with(
                                &plan,
                                &p64,
                                0..plan.runs(),
                                width,
                            )))
                        })
                    })?,
                ),
            ];
            for g in gpus {
                let m = timed(planned, || {
                    let results = g
                        .run_range(&plan, &p32, 0..plan.runs())
                        .map_err(|e| Error::Run(format!("{}: {e}", g.adapter.label())))?;
                    Ok(results.iter().map(|r| r.steps as u64).sum())
                })?;
                measured.push((format!("gpu f32 {}", g.adapter.name), m));
            }
            for (name, (n, s)) in measured {
                if text {
                    say!(
                        "{:<48} {runs:>8} {n:>12} {s:>9.3} {:>14.4e}",
                        format!("{name}{suffix}"),
                        n as f64 / s
                    );
                }
                report.measurements.push(Measured {
                    model: model.name(),
                    engine: name.clone(),
                    bands: with_bands,
                    runs,
                    run_steps: n,
                    seconds: s,
                    run_steps_per_s: n as f64 / s,
                });
                rates.push((name, with_bands, n as f64 / s));
            }
        }
        let plain: Vec<&(String, bool, f64)> = rates.iter().filter(|r| !r.1).collect();
        for (name, _, rate) in plain.iter().skip(2) {
            let ratio = plain[0].2 / rate;
            if text {
                say!("  ratio cpu f32 / {name} at {runs} runs: {ratio:.3}");
            }
            report.ratios.push(Ratio {
                model: model.name(),
                runs,
                engine: name.clone(),
                what: "cpu f32 run-steps/s over this engine's",
                ratio,
            });
        }
        for (name, _, with) in rates.iter().filter(|r| r.1) {
            let without = plain
                .iter()
                .find(|r| &r.0 == name)
                .map_or(f64::NAN, |r| r.2);
            let ratio = without / with;
            if text {
                say!(
                    "  cost of the bands on {name} at {runs} runs: {ratio:.2}x the run-steps time"
                );
            }
            report.ratios.push(Ratio {
                model: model.name(),
                runs,
                engine: name.clone(),
                what: "time with the seat bands over without",
                ratio,
            });
        }
    }
    Ok(())
}
