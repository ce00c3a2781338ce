//! `hydrogas summarize`: robustness statistics of every metric over terrain realisations.

use hydrogas::analysis::summary::{cell, summarize as summary_table, STATISTICS};
use hydrogas::error::{Error, Result};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::text::terminal_safe;
use std::path::{Path, PathBuf};

pub fn summarize(
    datasets: &[PathBuf],
    by: &[String],
    output: Option<&Path>,
    metrics: &[String],
    rows: usize,
) -> Result<()> {
    let target = output
        .map(|o| Outputs::new(datasets).file(o, "argument `-o`"))
        .transpose()?;
    // Files or dataset directories, every column (the statistics cover all metrics).
    let (table, _) = super::read_results(datasets, |_| true)?;
    let summary = summary_table(&table, by)?;
    for m in metrics {
        if summary.column_by_name(&format!("{m}_mean")).is_none() {
            return Err(Error::Input {
                file: "command line".into(),
                message: format!("argument `--metrics`: `{m}` is not a metric of the dataset"),
            });
        }
    }
    if let Some(out) = &target {
        let mut f = ResultFile::create(out, &summary.schema())?;
        f.write(&summary)?;
        f.finish()?;
    }
    // The table: keys, runs, then each chosen metric's statistics.
    let mut header: Vec<String> = by.to_vec();
    header.push("ok/runs".into());
    for m in metrics {
        header.extend(STATISTICS.iter().map(|s| format!("{m}_{s}")));
    }
    let mut lines = vec![header];
    for i in 0..summary.num_rows().min(rows) {
        let col = |n: &str| summary.column_by_name(n).expect("columns of the summary");
        let mut line: Vec<String> = by
            .iter()
            .map(|b| terminal_safe(&cell(col(b), i)).into_owned())
            .collect();
        line.push(format!(
            "{}/{}",
            cell(col("runs_ok"), i),
            cell(col("runs"), i)
        ));
        for m in metrics {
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
    super::print_table(&lines, "");
    if summary.num_rows() > rows {
        println!(
            "... {} more groups{}",
            summary.num_rows() - rows,
            output.map_or(String::new(), |o| format!(", all in {}", o.display()))
        );
    }
    eprintln!(
        "{} rows in {} groups by {}; statistics over the runs whose status is ok",
        table.num_rows(),
        summary.num_rows(),
        by.join(", ")
    );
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
