//! `hydrogas ride-limit`: the speed at which each design reaches the absorbed-power limit, or a
//! day's driving a daily exposure value, on each terrain case.

use super::common::thread_pool;
use arrow::array::{ArrayRef, Float64Array, StringArray, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::analysis::ride_limit::{
    ride_limits_reporting, Criterion, Method, RideLimit, SearchProgress, Target,
    ABSORBED_POWER_LIMIT_W,
};
use hydrogas::engine::Precision;
use hydrogas::error::{Error, Result};
use hydrogas::metrics::exposure::REFERENCE_DAY_H;
use hydrogas::output::arrow::{axis_column, axis_types};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use hydrogas::text::terminal_safe;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// What `hydrogas ride-limit` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    /// The ride-limited speed of every design and terrain case (Arrow IPC, or Parquet for a
    /// name ending in `.parquet`).
    #[arg(short, long)]
    output: PathBuf,
    /// What the speed reaches: the absorbed-power limit (NRMM), or a daily exposure value
    /// of Directive 2002/44/EC for a day of --day-h hours (A(8) or VDV, action or limit).
    #[arg(long, value_enum, default_value_t = Criterion::AbsorbedPower)]
    criterion: Criterion,
    /// Absorbed-power limit, W (the US Army ride limit is 6 W; absorbed-power only).
    #[arg(long)]
    limit_w: Option<f64>,
    /// Hours of driving a day for the exposure criteria (e.g. 4: the speed at which a 4 h
    /// day reaches the value); 8 when not given.
    #[arg(long)]
    day_h: Option<f64>,
    /// How the crossing speed is found: interpolated on the study's speed axis, or by bisection with extra runs.
    #[arg(long, value_enum, default_value_t = Method::Bisect)]
    method: Method,
    /// Width of the bisection's final bracket, km/h.
    #[arg(long, default_value_t = 0.1)]
    tolerance_kmh: f64,
    /// Number type of the CPU engine: f32 (as the GPU computes) or f64.
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    precision: Precision,
    /// Worker threads (default: all cores; at most four per core).
    #[arg(long)]
    threads: Option<usize>,
}

pub fn ride_limit(a: &Args) -> Result<()> {
    let (study_path, output) = (a.study.as_path(), a.output.as_path());
    let &Args {
        criterion,
        limit_w,
        day_h,
        method,
        tolerance_kmh,
        precision,
        threads,
        ..
    } = a;
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    let power = criterion == Criterion::AbsorbedPower;
    if power && day_h.is_some() {
        return Err(cli(
            "argument `--day-h`: the hours of a day belong to the exposure criteria (--criterion a8-action, a8-limit, vdv-action or vdv-limit), not to absorbed power".into(),
        ));
    }
    if !power && limit_w.is_some() {
        return Err(cli(
            "argument `--limit-w`: the absorbed-power limit belongs to --criterion absorbed-power; an exposure criterion's value is the Directive's".into(),
        ));
    }
    let limit_w = limit_w.unwrap_or(ABSORBED_POWER_LIMIT_W);
    let day_h = day_h.unwrap_or(REFERENCE_DAY_H);
    if !(limit_w > 0.0 && limit_w.is_finite()) {
        return Err(cli(format!(
            "argument `--limit-w`: expected a positive power in W, got {limit_w}"
        )));
    }
    if !(day_h > 0.0 && day_h <= 24.0) {
        return Err(cli(format!(
            "argument `--day-h`: expected hours of driving in a day, above 0 and at most 24, got {day_h}"
        )));
    }
    let goal = Target {
        criterion,
        limit_w,
        day_h,
    };
    if !(tolerance_kmh > 0.0 && tolerance_kmh.is_finite()) {
        return Err(cli(format!(
            "argument `--tolerance-kmh`: expected a positive speed in km/h, got {tolerance_kmh}"
        )));
    }
    let plan = Plan::new(Study::load(study_path)?)?;
    let target = Outputs::of_plan(&plan).file(output, "argument `-o`")?;
    if plan.speeds_kmh.len() < 2 {
        return Err(Error::input(
            study_path,
            "key `sweep.speed_kmh`: the ride-limited speed needs a speed axis of at least two speeds to bracket the limit",
        ));
    }
    let pool = thread_pool(threads)?;
    let start = Instant::now();
    let meter = super::run::Meter::new(10.0);
    let progress = |p: SearchProgress| match p {
        SearchProgress::Runs { run_steps, total } => meter.show(
            0,
            run_steps as f64 / total.max(1) as f64,
            &format!("speed-axis runs: {run_steps} of {total} run-steps"),
            run_steps >= total,
        ),
        SearchProgress::Bisect { pairs, total } => meter.show(
            1,
            pairs as f64 / total.max(1) as f64,
            &format!("bisection: {pairs} of {total} designs × terrain cases"),
            pairs == total,
        ),
    };
    let limits = pool.install(|| match precision {
        Precision::F32 => {
            ride_limits_reporting::<f32>(&plan, &goal, method, tolerance_kmh, &progress)
        }
        Precision::F64 => {
            ride_limits_reporting::<f64>(&plan, &goal, method, tolerance_kmh, &progress)
        }
    });
    meter.finish();
    let wall_s = start.elapsed().as_secs_f64();
    let batch = table(&plan, &limits, &goal, method, precision)?;
    let mut f = ResultFile::create(&target, &batch.schema())?;
    f.write(&batch)?;
    f.finish()?;
    for l in &limits {
        let factors: Vec<String> = plan
            .design_axes
            .iter()
            .zip(&plan.designs[l.design_id as usize].axis_index)
            .chain(
                plan.terrain_axes
                    .iter()
                    .zip(&plan.terrains[l.terrain_id as usize].axis_index),
            )
            .map(|(a, &i)| format!("{} = {}", a.name, a.values[i]))
            .collect();
        say!(
            "design {:>4}  terrain {:>4}  {:>12}  {}",
            l.design_id,
            l.terrain_id,
            l.speed_kmh
                .map_or(l.status.as_str().to_string(), |v| format!("{v:.2} km/h")),
            terminal_safe(&factors.join(", "))
        );
    }
    let runs: u64 = limits.iter().map(|l| l.runs as u64).sum();
    if !super::quiet::on() {
        eprintln!(
            "{}: {} ride-limited speeds at {} ({}, {}) from {runs} runs in {wall_s:.2} s -> {}",
            terminal_safe(&plan.study.info.name),
            limits.len(),
            goal.label(),
            match method {
                Method::Interpolate => "interpolated on the speed axis".to_string(),
                Method::Bisect =>
                    format!("bisected to {} km/h", hydrogas::text::number(tolerance_kmh)),
            },
            precision.as_str(),
            output.display()
        );
    }
    Ok(())
}

fn table(
    plan: &Plan,
    limits: &[RideLimit],
    goal: &Target,
    method: Method,
    precision: Precision,
) -> Result<RecordBatch> {
    let mut fields = vec![
        Field::new("design_id", DataType::UInt64, false),
        Field::new("terrain_id", DataType::UInt64, false),
    ];
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(
            limits.iter().map(|l| l.design_id),
        )),
        Arc::new(UInt64Array::from_iter_values(
            limits.iter().map(|l| l.terrain_id),
        )),
    ];
    // Each design axis, then each terrain axis, at the row's design or terrain case.
    let axes = plan
        .design_axes
        .iter()
        .enumerate()
        .map(|(a, axis)| (axis, a, true))
        .chain(
            plan.terrain_axes
                .iter()
                .enumerate()
                .map(|(a, axis)| (axis, a, false)),
        );
    for ((axis, a, is_design), t) in axes.zip(axis_types(plan)) {
        fields.push(Field::new(axis.name.clone(), t.clone(), false));
        let idx = limits.iter().map(|l| {
            if is_design {
                plan.designs[l.design_id as usize].axis_index[a]
            } else {
                plan.terrains[l.terrain_id as usize].axis_index[a]
            }
        });
        cols.push(axis_column(&axis.values, idx, &t));
    }
    fields.push(Field::new(
        "ride_limited_speed_kmh",
        DataType::Float64,
        true,
    ));
    cols.push(Arc::new(Float64Array::from_iter(
        limits.iter().map(|l| l.speed_kmh),
    )));
    fields.push(Field::new("ride_limit_status", DataType::Utf8, false));
    cols.push(Arc::new(StringArray::from_iter_values(
        limits.iter().map(|l| l.status.as_str()),
    )));
    fields.push(Field::new("runs", DataType::UInt32, false));
    cols.push(Arc::new(UInt32Array::from_iter_values(
        limits.iter().map(|l| l.runs),
    )));
    let metadata = HashMap::from([
        ("hydrogas.study".to_string(), plan.study.text.clone()),
        ("hydrogas.ride_limit_target".to_string(), goal.label()),
        (
            "hydrogas.ride_limit_threshold".to_string(),
            goal.threshold().to_string(),
        ),
        (
            "hydrogas.method".to_string(),
            match method {
                Method::Interpolate => "interpolate",
                Method::Bisect => "bisect",
            }
            .to_string(),
        ),
        (
            "hydrogas.precision".to_string(),
            precision.as_str().to_string(),
        ),
        (
            "hydrogas.seed".to_string(),
            plan.study.info.seed.to_string(),
        ),
    ]);
    // The absorbed-power limit keeps its key; an exposure criterion records its day.
    let mut metadata = metadata;
    match goal.criterion {
        Criterion::AbsorbedPower => {
            metadata.insert("hydrogas.limit_w".to_string(), goal.limit_w.to_string())
        }
        _ => metadata.insert("hydrogas.day_h".to_string(), goal.day_h.to_string()),
    };
    RecordBatch::try_new(Arc::new(Schema::new(fields).with_metadata(metadata)), cols)
        .map_err(|e| Error::Run(format!("building the ride-limit table: {e}")))
}
