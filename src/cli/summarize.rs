//! `hydrogas summarize`: robustness statistics of every metric over terrain realisations.

use super::common::{print_json, print_table, read_results};
use hydrogas::analysis::summary::{
    cell, is_factor, json_cell, summarize as summary_table, STATISTICS,
};
use hydrogas::error::{Error, Result};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::text::terminal_safe;
use std::path::PathBuf;

/// What `summarize` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Result files of one study.
    #[arg(required = true)]
    datasets: Vec<PathBuf>,
    /// Columns to group by, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "design_id")]
    by: Vec<String>,
    /// Output file of every group and every metric's statistics (Arrow IPC, or Parquet for
    /// `.parquet`).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Metrics shown in the printed table, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "accel_rms_mps2,sws_range_m"
    )]
    metrics: Vec<String>,
    /// Largest number of groups printed.
    #[arg(long, default_value_t = 40)]
    rows: usize,
    /// Print the groups shown (keys, design factors, runs, the chosen metrics' statistics
    /// at full precision) as one JSON object.
    #[arg(long)]
    json: bool,
}

/// `hydrogas summarize`: the summary table to `-o` when given, and its first `rows` groups
/// printed with their keys, the design factors constant in each group, the runs and each
/// chosen metric's statistics (as text, or as JSON with `--json`).
pub fn summarize(a: &Args) -> Result<()> {
    let target = a
        .output
        .as_deref()
        .map(|o| Outputs::new(&a.datasets).file(o, "argument `-o`"))
        .transpose()?;
    // Files or dataset directories, every column (the statistics cover all metrics).
    let asked: Vec<(&str, String)> = a.by.iter().map(|b| ("by", b.clone())).collect();
    let (table, _) = read_results(&a.datasets, &asked, |_| true)?;
    let summary = summary_table(&table, &a.by)?;
    let schema = summary.schema();
    let metrics: Vec<&str> = schema
        .fields()
        .iter()
        .filter_map(|f| f.name().strip_suffix("_mean"))
        .collect();
    for m in &a.metrics {
        if !metrics.contains(&m.as_str()) {
            let hint = hydrogas::text::hint(m, metrics.iter().copied());
            return Err(Error::Input {
                file: "command line".into(),
                message: format!(
                    "argument `--metrics`: `{}` is not a metric of the dataset{hint}",
                    terminal_safe(m)
                ),
            });
        }
    }
    if let Some(out) = &target {
        let mut f = ResultFile::create(out, &summary.schema())?;
        f.write(&summary)?;
        f.finish()?;
    }
    // The design factors each group holds one value of (a design's parameters).
    let factors: Vec<String> = summary
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .filter(|n| is_factor(n) && !a.by.contains(n))
        .collect();
    let col = |n: &str| summary.column_by_name(n).expect("columns of the summary");
    let shown = summary.num_rows().min(a.rows);
    if a.json {
        use serde_json::{json, Map, Value};
        let cells = |names: &[String], i: usize| -> Map<String, Value> {
            names
                .iter()
                .map(|n| (n.clone(), json_cell(&summary, n, i)))
                .collect()
        };
        let groups: Vec<Value> = (0..shown)
            .map(|i| {
                let statistics: Map<String, Value> = a
                    .metrics
                    .iter()
                    .map(|m| {
                        let stats: Map<String, Value> = STATISTICS
                            .iter()
                            .map(|s| {
                                let name = format!("{m}_{s}");
                                (s.to_string(), json_cell(&summary, &name, i))
                            })
                            .collect();
                        (m.clone(), Value::Object(stats))
                    })
                    .collect();
                json!({
                    "key": cells(&a.by, i),
                    "factors": cells(&factors, i),
                    "runs": json_cell(&summary, "runs", i),
                    "runs_ok": json_cell(&summary, "runs_ok", i),
                    "statistics": statistics,
                })
            })
            .collect();
        return print_json(&json!({
            "by": a.by,
            "rows": table.num_rows(),
            "groups_total": summary.num_rows(),
            "more_groups": summary.num_rows() - shown,
            "metrics": a.metrics,
            "groups": groups,
            "output": target.as_ref().map(|t| t.path().display().to_string()),
        }));
    }
    if super::quiet::on() {
        return Ok(());
    }
    // The table: keys, factors, runs, then each chosen metric's statistics.
    let mut header: Vec<String> = a.by.to_vec();
    header.extend(factors.iter().cloned());
    header.push("ok/runs".into());
    for m in &a.metrics {
        header.extend(STATISTICS.iter().map(|s| format!("{m}_{s}")));
    }
    let mut lines = vec![header];
    for i in 0..shown {
        let mut line: Vec<String> =
            a.by.iter()
                .chain(&factors)
                .map(|b| terminal_safe(&cell(col(b), i)).into_owned())
                .collect();
        line.push(format!(
            "{}/{}",
            cell(col("runs_ok"), i),
            cell(col("runs"), i)
        ));
        for m in &a.metrics {
            for s in STATISTICS {
                let c = col(&format!("{m}_{s}"));
                line.push(if c.is_null(i) {
                    "-".into()
                } else {
                    let v = c
                        .as_any()
                        .downcast_ref::<arrow::array::Float64Array>()
                        .map_or(f64::NAN, |a| a.value(i));
                    significant(v)
                });
            }
        }
        lines.push(line);
    }
    print_table(&lines, "");
    if summary.num_rows() > a.rows {
        println!(
            "... {} more groups{}",
            summary.num_rows() - a.rows,
            a.output
                .as_ref()
                .map_or(String::new(), |o| format!(", all in {}", o.display()))
        );
    }
    if !super::quiet::on() {
        eprintln!(
            "{} rows in {} groups by {}; statistics over the runs whose status is ok",
            table.num_rows(),
            summary.num_rows(),
            a.by.join(", ")
        );
    }
    Ok(())
}

/// Five significant digits: fixed notation between 1e-3 and 1e6, scientific outside.
fn significant(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        return format!("{v:.4e}");
    }
    let decimals = if a == 0.0 {
        4
    } else {
        (4 - a.log10().floor() as i32).clamp(0, 8) as usize
    };
    format!("{v:.decimals$}")
}
