//! `hydrogas sensitivity`: runs a study's Saltelli or Morris design ([`super::run::run_plan`]:
//! a result file or a dataset, resumable and shardable like any run), reduces each design to a
//! robust statistic of each metric over its terrain cases and speeds, and writes the Sobol'
//! indices or Morris measures ([`hydrogas::analysis::sensitivity`]) as an Arrow table, a
//! printed table and an SVG bar chart.

use super::common::{print_table, read_results};
use super::run::{run_plan, RunArgs};
use hydrogas::analysis::sensitivity::{morris_effects, sobol_indices, Bootstrap, Estimate};
use hydrogas::analysis::summary::{is_metric, summarize, Robust};
use hydrogas::error::{Error, Result};
use hydrogas::labels::label;
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{bar_chart, write_svg, Axis, Bar, BarPanel};
use hydrogas::study::plan::Plan;
use hydrogas::study::sample::{Method, SampleSpec, Sampler};
use hydrogas::study::Study;
use hydrogas::text::terminal_safe;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Most bootstrap resamples: each is one pass over the design's rows per metric, and its
/// estimates (2k + k(k − 1)/2 of them) are kept for the percentiles.
pub const MAX_RESAMPLES: usize = 10_000;

/// What `hydrogas sensitivity` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
    /// A metric to analyse (repeat for each).
    #[arg(long = "metric", required = true)]
    metrics: Vec<String>,
    /// Each design's value: this statistic of the metric over its terrain cases and speeds.
    #[arg(long, value_enum, default_value_t = Robust::Mean)]
    robust: Robust,
    /// Bootstrap resamples for the intervals.
    #[arg(long, default_value_t = 1000)]
    bootstrap: usize,
    /// Confidence level of the intervals.
    #[arg(long, default_value_t = 0.95)]
    confidence: f64,
    /// Output file of the indices (Arrow IPC, or Parquet for `.parquet`).
    #[arg(long)]
    indices: PathBuf,
    /// Also draw the indices as bars with their intervals to this SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

fn cli(message: String) -> Error {
    Error::Input {
        file: "command line".into(),
        message,
    }
}

/// One row of the indices table: `index` of `factor` (and `factor_2` for S2) for `metric`.
struct IndexRow {
    metric: String,
    index: &'static str,
    factor: String,
    factor_2: Option<String>,
    estimate: Estimate,
    /// Rows (Saltelli) or trajectories (Morris) used and left out.
    used: usize,
    left_out: usize,
}

/// The design a sensitivity analysis needs: a Saltelli or Morris sample and no other varied
/// design parameter (terrain and speed axes are the robustness dimension).
fn design_spec(plan: &Plan) -> Result<&SampleSpec> {
    let file = &plan.study.path;
    let spec = plan
        .study
        .sample
        .as_ref()
        .filter(|s| matches!(s.method, Method::Saltelli | Method::Morris))
        .ok_or_else(|| {
            Error::input(
                file,
                "key `sample.method`: a sensitivity analysis needs a design made for it: expected \"saltelli\" (Sobol' indices) or \"morris\" (elementary effects)",
            )
        })?;
    plan.only_sampled_designs("a sensitivity design")?;
    Ok(spec)
}

pub fn sensitivity(a: &Args) -> Result<()> {
    if a.bootstrap > MAX_RESAMPLES {
        return Err(cli(format!(
            "argument `--bootstrap`: expected at most {MAX_RESAMPLES} resamples, got {}",
            a.bootstrap
        )));
    }
    if !(a.confidence > 0.0 && a.confidence < 1.0) {
        return Err(cli(format!(
            "argument `--confidence`: expected a level between 0 and 1 (0.95 for 95 %), got {}",
            a.confidence
        )));
    }
    for m in &a.metrics {
        if !is_metric(m) {
            return Err(cli(format!(
                "argument `--metric`: expected a metric column (accel_rms_mps2, sws_used_fraction, absorbed_power_w …); {}",
                hydrogas::analysis::summary::not_a_metric(m)
            )));
        }
    }
    if hydrogas::output::target::FileId::of(&a.run.output)
        == hydrogas::output::target::FileId::of(Path::new("/dev/null"))
    {
        return Err(cli(
            "argument `-o`: the indices are computed from the runs, which /dev/null does not keep; expected a result file or a dataset directory".into(),
        ));
    }
    let plan = Plan::new(Study::load(&a.study)?)?;
    let spec = design_spec(&plan)?.clone();
    let mut outputs = Outputs::new(&[a.study.as_path(), a.run.output.as_path()]);
    let indices_target = outputs.file(&a.indices, "argument `--indices`")?;
    let plot_target = a
        .plot
        .as_deref()
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    // The metrics are checked against the columns the runs will have, before they run.
    let provenance = hydrogas::output::arrow::Provenance {
        backend: String::new(),
        adapter: String::new(),
        precision: String::new(),
    };
    let schema = hydrogas::output::arrow::schema(&plan, &provenance)?;
    let columns: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    for m in &a.metrics {
        if !columns.contains(&m.as_str()) {
            return Err(cli(format!(
                "argument `--metric`: {}",
                hydrogas::text::not_a_column(m, columns.iter().copied(), "this model's results")
            )));
        }
    }
    let summary = run_plan(&plan, &a.run)?;
    let keep = |c: &str| {
        ["run_id", "design_id", "status"].contains(&c) || a.metrics.iter().any(|m| m == c)
    };
    let (table, _) = read_results(std::slice::from_ref(&summary.output), &[], keep)?;
    if table.num_rows() as u64 != plan.runs() {
        eprintln!(
            "{} of the design's {} runs are in {}; the indices need them all: run the other shards, then `hydrogas sensitivity` again with `--resume`",
            table.num_rows(),
            plan.runs(),
            summary.output.display()
        );
        return Ok(());
    }
    let by_design = summarize(&table, &["design_id".to_string()])?;
    let sampler = Sampler::new(&spec, plan.study.info.seed);
    let k = spec.factors.len();
    let bootstrap = Bootstrap {
        resamples: a.bootstrap,
        confidence: a.confidence,
        seed: hydrogas::terrain::realisation_seed(plan.study.info.seed, u64::MAX),
    };
    let mut rows = Vec::new();
    for m in &a.metrics {
        let y = design_values(&by_design, m, a.robust, sampler.count())?;
        let factor = |i: usize| spec.factors[i].path.clone();
        let row = |index, i: usize, estimate, used, left_out| IndexRow {
            metric: m.clone(),
            index,
            factor: factor(i),
            factor_2: None,
            estimate,
            used,
            left_out,
        };
        let too_few = || {
            Error::Run(format!(
                "`{m}`: fewer than two {} of the design have every run ok and a varying value; no indices",
                if spec.method == Method::Saltelli { "rows" } else { "trajectories" }
            ))
        };
        match spec.method {
            Method::Saltelli => {
                let s = sobol_indices(&y, k, spec.second_order, &bootstrap).ok_or_else(too_few)?;
                for i in 0..k {
                    rows.push(row("S1", i, s.first[i], s.rows, s.rows_left_out));
                    rows.push(row("ST", i, s.total[i], s.rows, s.rows_left_out));
                }
                for &((i, l), e) in &s.second {
                    let mut r = row("S2", i, e, s.rows, s.rows_left_out);
                    r.factor_2 = Some(factor(l));
                    rows.push(r);
                }
            }
            _ => {
                let unit = |p: usize, d: usize| sampler.unit(p, d);
                let e = morris_effects(&y, k, &unit, &bootstrap).ok_or_else(too_few)?;
                let plain = |value| Estimate {
                    value,
                    low: f64::NAN,
                    high: f64::NAN,
                };
                for i in 0..k {
                    let (used, out) = (e.trajectories, e.trajectories_left_out);
                    rows.push(row("mu_star", i, e.mu_star[i], used, out));
                    rows.push(row("mu", i, plain(e.mu[i]), used, out));
                    rows.push(row("sigma", i, plain(e.sigma[i]), used, out));
                }
            }
        }
    }
    let batch = index_table(&rows, &plan, &spec, a)?;
    let mut f = ResultFile::create(&indices_target, &batch.schema())?;
    f.write(&batch)?;
    f.finish()?;
    print_indices(&rows, &spec, a);
    if let Some(target) = &plot_target {
        write_svg(target, &chart(&rows, &spec, a, &plan.study.info.name)?)?;
    }
    Ok(())
}

/// Each design's value of `metric`: its `robust` statistic over the design's runs, NaN where a
/// run is not ok (the estimators then leave its row or trajectory out).
fn design_values(
    by_design: &arrow::record_batch::RecordBatch,
    metric: &str,
    robust: Robust,
    designs: usize,
) -> Result<Vec<f64>> {
    use arrow::array::{Array, AsArray};
    use arrow::datatypes::{Float64Type, UInt64Type};
    let col = |name: &str| {
        by_design
            .column_by_name(name)
            .ok_or_else(|| Error::Run(format!("the design summary has no column `{name}`")))
    };
    let ids = col("design_id")?.as_primitive::<UInt64Type>().clone();
    let runs = col("runs")?.as_primitive::<UInt64Type>().clone();
    let ok = col("runs_ok")?.as_primitive::<UInt64Type>().clone();
    let value = col(&format!("{metric}_{}", robust.stat()))?
        .as_primitive::<Float64Type>()
        .clone();
    let mut y = vec![f64::NAN; designs];
    for i in 0..by_design.num_rows() {
        let d = ids.value(i) as usize;
        if d < designs && ok.value(i) == runs.value(i) && value.is_valid(i) {
            y[d] = value.value(i);
        }
    }
    Ok(y)
}

/// The indices as an Arrow table: metric, statistic, index, factor, factor_2, value, low,
/// high, used, left_out; the analysis' settings in the schema's metadata.
fn index_table(
    rows: &[IndexRow],
    plan: &Plan,
    spec: &SampleSpec,
    a: &Args,
) -> Result<arrow::record_batch::RecordBatch> {
    use arrow::array::{ArrayRef, Float64Array, StringArray, UInt64Array};
    use arrow::datatypes::{Field, Schema};
    let text = |f: fn(&IndexRow) -> String| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(rows.iter().map(f)))
    };
    let number = |f: fn(&Estimate) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter(rows.iter().map(|r| {
            let v = f(&r.estimate);
            v.is_finite().then_some(v)
        })))
    };
    let count = |f: fn(&IndexRow) -> usize| -> ArrayRef {
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| f(r) as u64),
        ))
    };
    let statistic = a.robust.stat().to_string();
    let columns: Vec<(&str, ArrayRef)> = vec![
        ("metric", text(|r| r.metric.clone())),
        (
            "statistic",
            Arc::new(StringArray::from_iter_values(
                rows.iter().map(|_| &statistic),
            )),
        ),
        ("index", text(|r| r.index.to_string())),
        ("factor", text(|r| r.factor.clone())),
        (
            "factor_2",
            Arc::new(StringArray::from_iter(
                rows.iter().map(|r| r.factor_2.clone()),
            )),
        ),
        ("value", number(|e| e.value)),
        ("low", number(|e| e.low)),
        ("high", number(|e| e.high)),
        ("used", count(|r| r.used)),
        ("left_out", count(|r| r.left_out)),
    ];
    let settings = serde_json::json!({
        "study": plan.study.info.name,
        "study_sha256": hydrogas::files::sha256_hex(plan.study.text.as_bytes()),
        "method": spec.method.as_str(),
        "count": spec.count,
        "levels": spec.levels,
        "second_order": spec.second_order,
        "points": plan.designs.len(),
        "runs": plan.runs(),
        "statistic": statistic,
        "bootstrap": a.bootstrap,
        "confidence": a.confidence,
        "seed": plan.study.info.seed,
        "version": env!("CARGO_PKG_VERSION"),
    });
    let fields: Vec<Field> = columns
        .iter()
        .map(|(name, c)| {
            Field::new(
                *name,
                c.data_type().clone(),
                c.null_count() > 0 || *name == "factor_2",
            )
        })
        .collect();
    let schema = Schema::new(fields)
        .with_metadata([("hydrogas.sensitivity".to_string(), settings.to_string())].into());
    arrow::record_batch::RecordBatch::try_new(
        Arc::new(schema),
        columns.into_iter().map(|(_, c)| c).collect(),
    )
    .map_err(|e| Error::Run(format!("building the indices table: {e}")))
}

/// The factors of `metric` in the order the table and chart show them: by ST (Saltelli) or μ*
/// (Morris), largest first, ties by name.
fn ranked<'r>(rows: &'r [IndexRow], metric: &str, key: &str) -> Vec<&'r IndexRow> {
    let mut out: Vec<&IndexRow> = rows
        .iter()
        .filter(|r| r.metric == metric && r.index == key)
        .collect();
    out.sort_by(|x, y| {
        y.estimate
            .value
            .total_cmp(&x.estimate.value)
            .then(x.factor.cmp(&y.factor))
    });
    out
}

/// The index `index` of `factor` for `metric`.
fn find<'r>(rows: &'r [IndexRow], metric: &str, index: &str, factor: &str) -> Option<&'r IndexRow> {
    rows.iter().find(|r| {
        r.metric == metric && r.index == index && r.factor == factor && r.factor_2.is_none()
    })
}

/// The indices the table and chart show per factor: (ranking key, the others).
fn shown(spec: &SampleSpec) -> (&'static str, &'static [&'static str]) {
    match spec.method {
        Method::Saltelli => ("ST", &["S1", "ST"]),
        _ => ("mu_star", &["mu_star", "mu", "sigma"]),
    }
}

fn estimate_cell(e: &Estimate) -> String {
    if e.low.is_finite() && e.high.is_finite() {
        format!("{:.3} [{:.3}, {:.3}]", e.value, e.low, e.high)
    } else {
        format!("{:.4}", e.value)
    }
}

fn print_indices(rows: &[IndexRow], spec: &SampleSpec, a: &Args) {
    let (key, columns) = shown(spec);
    for m in &a.metrics {
        let order = ranked(rows, m, key);
        let Some(first) = order.first() else { continue };
        say!(
            "{} ({} over terrain cases and speeds), {} {} used{}; intervals {:.0} % bootstrap of {}:",
            terminal_safe(m),
            a.robust.stat(),
            first.used,
            if spec.method == Method::Saltelli { "rows" } else { "trajectories" },
            if first.left_out > 0 {
                format!(", {} left out (a run not ok)", first.left_out)
            } else {
                String::new()
            },
            100.0 * a.confidence,
            a.bootstrap
        );
        let mut lines = vec![std::iter::once("factor".to_string())
            .chain(columns.iter().map(|c| c.to_string()))
            .collect::<Vec<_>>()];
        for r in &order {
            let mut line = vec![terminal_safe(&r.factor).into_owned()];
            for &c in columns {
                line.push(
                    find(rows, m, c, &r.factor).map_or("-".into(), |x| estimate_cell(&x.estimate)),
                );
            }
            lines.push(line);
        }
        let pairs: Vec<&IndexRow> = rows
            .iter()
            .filter(|r| r.metric == *m && r.index == "S2")
            .collect();
        for r in pairs {
            lines.push(vec![
                format!(
                    "{} × {}",
                    terminal_safe(&r.factor),
                    terminal_safe(r.factor_2.as_deref().unwrap_or(""))
                ),
                format!("S2 {}", estimate_cell(&r.estimate)),
                String::new(),
            ]);
        }
        print_table(&lines, "  ");
    }
}

/// One panel per metric: the factors' bars (S1 and ST, or μ*) with their intervals, ranked.
fn chart(rows: &[IndexRow], spec: &SampleSpec, a: &Args, study: &str) -> Result<String> {
    let (key, _) = shown(spec);
    let drawn: &[&str] = match spec.method {
        Method::Saltelli => &["S1", "ST"],
        _ => &["mu_star"],
    };
    let bar = |r: Option<&IndexRow>| {
        r.map_or(
            Bar {
                value: f64::NAN,
                low: f64::NAN,
                high: f64::NAN,
            },
            |r| Bar {
                value: r.estimate.value,
                low: r.estimate.low,
                high: r.estimate.high,
            },
        )
    };
    let mut titles = Vec::new();
    let mut labels = Vec::new();
    let mut series = Vec::new();
    for m in &a.metrics {
        let order = ranked(rows, m, key);
        titles.push(format!(
            "{} ({} over the realisations)",
            label(m).text,
            a.robust.stat()
        ));
        labels.push(
            order
                .iter()
                .map(|r| label(&r.factor).text)
                .collect::<Vec<_>>(),
        );
        series.push(
            drawn
                .iter()
                .map(|&c| {
                    let bars = order
                        .iter()
                        .map(|r| bar(find(rows, m, c, &r.factor)))
                        .collect();
                    (if c == "mu_star" { "μ*" } else { c }, bars)
                })
                .collect::<Vec<_>>(),
        );
    }
    let x_axis = |m: &str| match spec.method {
        Method::Saltelli => Axis::titled(
            &format!(
                "Sobol' index ({:.0} % bootstrap interval)",
                100.0 * a.confidence
            ),
            "–",
            1.0,
        ),
        _ => {
            let l = label(m);
            Axis::titled(
                &format!(
                    "μ*, change over a factor's range ({:.0} % interval)",
                    100.0 * a.confidence
                ),
                &l.unit,
                l.scale,
            )
        }
    };
    let panels: Vec<BarPanel> = (0..a.metrics.len())
        .map(|i| BarPanel {
            title: &titles[i],
            x: x_axis(&a.metrics[i]),
            labels: &labels[i],
            series: &series[i],
        })
        .collect();
    Ok(bar_chart(
        &format!(
            "{}: {} sensitivity",
            study,
            if spec.method == Method::Saltelli {
                "Sobol'"
            } else {
                "Morris"
            }
        ),
        &panels,
    ))
}
