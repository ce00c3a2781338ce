//! `hydrogas check`: validate a study and print its plan, its size (checked against its
//! `[limits]` by the plan), its memory and an estimate of its time, measured on a bounded
//! number of run-steps.

use super::common::{print_json, thread_pool};
use hydrogas::engine::cpu::{run_range_until, CpuPrecision, Prepared};
use hydrogas::engine::Precision;
use hydrogas::error::Result;
use hydrogas::study::facts::{axis_summary, facts};
use hydrogas::study::limits::{bytes_label, cpu_holding, GPU_HOLDING};
use hydrogas::study::plan::{Axis, DesignState, Plan};
use std::path::PathBuf;
use std::time::Instant;

/// What `hydrogas check` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    /// Design points, as `run --points` takes them.
    #[arg(long)]
    points: Option<PathBuf>,
    /// Number type of the CPU engine: f32 (as the GPU computes) or f64.
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    precision: Precision,
    /// Worker threads (default: all cores; at most four per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the plan as one JSON object (what the Python package's `check` returns, with
    /// the warnings and the time estimate).
    #[arg(long)]
    json: bool,
}

/// `hydrogas check`: the plan as text, as JSON (`--json`: [`facts`] with the warnings and the
/// time estimate), or under `-q` only its warnings on stderr.
pub fn check(a: &Args) -> Result<()> {
    let (study_path, precision, json) = (a.study.as_path(), a.precision, a.json);
    let plan = super::run::plan_with_points(study_path, a.points.as_deref())?;
    let pool = thread_pool(a.threads)?;
    let sample_warning = sample_warning(&plan);
    let design_warnings = design_warnings(&plan);
    if json {
        let mut out = facts(&plan);
        out["warnings"] = sample_warning
            .iter()
            .chain(&design_warnings)
            .cloned()
            .collect::<Vec<_>>()
            .into();
        out["estimate"] = match estimate(&plan, &pool, precision) {
            None => serde_json::Value::Null,
            Some(e) => serde_json::json!({
                "seconds": e.seconds,
                "lower_bound": e.rate.is_none(),
                "run_steps_per_s": e.rate,
                "precision": precision.as_str(),
                "threads": e.threads,
                "calibration_runs": e.runs,
                "calibration_run_steps": e.timed,
            }),
        };
        return print_json(&out);
    }
    if super::quiet::on() {
        for w in sample_warning.iter().chain(&design_warnings) {
            eprintln!("warning: {w}");
        }
        return Ok(());
    }
    let info = &plan.study.info;
    println!(
        "study      {} ({})",
        hydrogas::text::terminal_safe(&info.name),
        study_path.display()
    );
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
        use hydrogas::study::sample::Method;
        let k = spec.factors.len();
        let how = match spec.method {
            Method::Saltelli => format!(
                " (N = {} rows of A, B and {} A_B^i{} matrices)",
                spec.count,
                k,
                if spec.second_order { " and B_A^i" } else { "" }
            ),
            Method::Morris => format!(
                " ({} trajectories of {} points on a {}-level grid)",
                spec.count,
                k + 1,
                spec.levels
            ),
            _ => String::new(),
        };
        println!(
            "sample     {points} points by {}{how}",
            spec.method.as_str()
        );
        if let Some(w) = &sample_warning {
            println!("warning    {w}");
        }
    }
    if let Some(p) = &plan.points {
        println!(
            "points     {} rows of {} parameters from {}",
            p.rows(),
            p.columns().len(),
            hydrogas::text::terminal_safe(p.source())
        );
    }
    println!("designs    {}", plan.designs.len());
    for axis in &plan.design_axes {
        println!("  {}", factor_line(axis));
    }
    println!("terrains   {}", plan.terrains.len());
    for axis in &plan.terrain_axes {
        println!("  {}", factor_line(axis));
    }
    // Every speed when they are few, else their range (a swept axis may hold thousands).
    let speeds = &plan.speeds_kmh;
    let listed = if speeds.len() <= 12 {
        format!("{speeds:?}")
    } else {
        let (lo, hi) = speeds
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        format!("{lo} to {hi}")
    };
    println!("speeds     {}  {listed} km/h", speeds.len());
    println!("runs       {}", plan.runs());
    for w in &design_warnings {
        println!("warning    {w}");
    }
    let size = &plan.size;
    if size.run_steps > 0 {
        println!(
            "steps      {} run-steps ({}–{} per run)",
            size.run_steps, size.min_steps, size.max_steps
        );
    }
    println!(
        "terrain    {} profile samples ({} in the largest)",
        size.terrain_samples, size.max_profile_samples
    );
    let design_axes = plan.design_axes.len() as u64;
    let memory = size.memory(cpu_holding(precision == Precision::F64), design_axes);
    println!(
        "memory     {} ({} B) estimated on the CPU engine in {}: designs {}, profiles {}, batches {}, process {}; limit {} (`[limits] max_memory_bytes`)",
        bytes_label(memory.total()),
        memory.total(),
        precision.as_str(),
        bytes_label(memory.designs),
        bytes_label(memory.profiles),
        bytes_label(memory.batches),
        bytes_label(memory.process),
        bytes_label(plan.study.limits.max_memory_bytes)
    );
    let gpu = size.memory(GPU_HOLDING, design_axes);
    println!(
        "           {} on a GPU engine (profiles {}, batches {}); per-run state does not grow with steps",
        bytes_label(gpu.total()),
        bytes_label(gpu.profiles),
        bytes_label(gpu.batches)
    );
    if plan.study.exposure.bands_on() {
        println!(
            "exposure   seat 1/3-octave bands 1–80 Hz (20, unweighted and Wk){}",
            match &plan.boundaries {
                Some(b) => format!(
                    "; boundaries {} ({} curves, {}–{} h)",
                    hydrogas::text::quoted(&b.file),
                    b.table.curves.len(),
                    hydrogas::text::number(b.table.curves[0].exposure_h),
                    hydrogas::text::number(b.table.curves[b.table.curves.len() - 1].exposure_h)
                ),
                None => String::new(),
            }
        );
    }
    println!(
        "output     {} of results ({} B per run)",
        bytes_label(size.runs.saturating_mul(size.row_bytes)),
        size.row_bytes
    );
    match estimate(&plan, &pool, precision) {
        Some(Estimate {
            seconds,
            rate: Some(rate),
            threads,
            runs,
            ..
        }) => println!(
            "estimate   {seconds:.1} s on the CPU engine ({}, {threads} threads; {rate:.3e} run-steps/s measured on the first {runs} runs)",
            precision.as_str(),
        ),
        Some(Estimate {
            seconds,
            rate: None,
            threads,
            runs,
            timed,
        }) => println!(
            "estimate   more than {seconds:.0} s on the CPU engine ({}, {threads} threads: the first {runs} runs, {timed} run-steps, took more than {CALIBRATION_S} s)",
            precision.as_str(),
        ),
        None => {}
    }
    println!("ok");
    Ok(())
}

/// The warning of a Sobol' (or Saltelli) sample whose size is not a power of two.
fn sample_warning(plan: &Plan) -> Option<String> {
    use hydrogas::study::sample::Method;
    let spec = plan.study.sample.as_ref()?;
    let points = plan.design_axes.last().map_or(0, |a| a.values.len());
    // Sobol' points (Saltelli's rows too) fill every dyadic stratum at powers of two.
    let n = match spec.method {
        Method::Sobol => points,
        Method::Saltelli => spec.count,
        _ => return None,
    };
    (!n.is_power_of_two()).then(|| {
        format!(
            "a Sobol' sequence is balanced in every stratum only at a power of two points; {n} is not (take {} or {})",
            n.next_power_of_two() / 2,
            n.next_power_of_two()
        )
    })
}

/// How many designs will be `invalid` or `no_equilibrium`, with the first of each and why.
fn design_warnings(plan: &Plan) -> Vec<String> {
    let (mut invalid, mut no_eq) = (Vec::new(), Vec::new());
    for (i, d) in plan.designs.iter().enumerate() {
        match &d.state {
            DesignState::Invalid(m) => invalid.push((i, m)),
            DesignState::NoEquilibrium(m) => no_eq.push((i, m)),
            DesignState::Ready(..) => {}
        }
    }
    [("invalid", &invalid), ("no_equilibrium", &no_eq)]
        .into_iter()
        .filter_map(|(label, list)| {
            list.first()
                .map(|(i, m)| format!("{} designs will be `{label}`; design {i}: {m}", list.len()))
        })
        .collect()
}

/// The time estimate: the plan's run-steps at the rate measured on its first runs.
struct Estimate {
    /// Seconds of the whole study; a lower bound when `rate` is None.
    seconds: f64,
    /// Run-steps per second measured, None when the first runs took more than
    /// [`CALIBRATION_S`].
    rate: Option<f64>,
    threads: usize,
    /// The runs timed and their run-steps.
    runs: u64,
    timed: u64,
}

/// The [`Estimate`] of `plan` on the CPU engine in `precision`; None for a plan without steps.
fn estimate(plan: &Plan, pool: &rayon::ThreadPool, precision: Precision) -> Option<Estimate> {
    let total = plan.size.run_steps;
    if total == 0 {
        return None;
    }
    let (runs, timed) = calibration_runs(plan);
    let rate = pool.install(|| match precision {
        Precision::F32 => calibrate::<f32>(plan, runs),
        Precision::F64 => calibrate::<f64>(plan, runs),
    });
    Some(Estimate {
        seconds: match rate {
            Some(rate) => total as f64 / rate,
            None => total as f64 * CALIBRATION_S / timed as f64,
        },
        rate,
        threads: pool.current_num_threads(),
        runs,
        timed,
    })
}

/// Run-steps the time estimate measures: enough for a steady rate, few enough to take well
/// under a second on one core.
const CALIBRATION_RUN_STEPS: u64 = 2_000_000;
/// Seconds after which the estimate stops measuring (a few very long runs) and gives a bound.
const CALIBRATION_S: f64 = 10.0;

/// The first runs of the plan that hold [`CALIBRATION_RUN_STEPS`] (at least one run, at most
/// 4096), and their run-steps.
fn calibration_runs(plan: &Plan) -> (u64, u64) {
    let (mut runs, mut steps) = (0, 0);
    while runs < plan.runs().min(4096) && steps < CALIBRATION_RUN_STEPS {
        steps += plan.run_steps(runs) as u64;
        runs += 1;
    }
    (runs, steps)
}

/// Run-steps per second of the CPU engine on the first `runs` runs of the plan; None when they
/// take more than [`CALIBRATION_S`].
fn calibrate<R: CpuPrecision>(plan: &Plan, runs: u64) -> Option<f64> {
    let prepared = Prepared::<R>::new(plan);
    let start = Instant::now();
    let late = |_: u64| start.elapsed().as_secs_f64() > CALIBRATION_S;
    let steps: u64 = run_range_until(plan, &prepared, 0..runs, &late)?
        .iter()
        .map(|r| r.steps as u64)
        .sum();
    Some(steps.max(1) as f64 / start.elapsed().as_secs_f64().max(1e-9))
}

/// One factor of the plan: its name, where its values come from, how many distinct values it
/// takes and their range (numbers) or list (names).
fn factor_line(axis: &Axis) -> String {
    let s = axis_summary(axis);
    let show = |x: f64| {
        if x.fract() == 0.0 && x.abs() < 1e15 {
            format!("{x}")
        } else {
            format!("{x:.4e}")
        }
    };
    let values = match s.range {
        Some((lo, hi)) if s.distinct == 1 || lo == hi => show(lo),
        Some((lo, hi)) => format!("{} to {}", show(lo), show(hi)),
        None if s.distinct > s.names.len() => format!("{}, …", s.names.join(", ")),
        None => s.names.join(", "),
    };
    format!(
        "{:<34} {:>6} values  {values}  ({})",
        axis.name, s.distinct, axis.origin
    )
}
