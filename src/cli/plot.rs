//! `hydrogas plot sweep`: a metric against a varied parameter, one curve per value of a column
//! (the paper's Figs. 8 and 9: rms acceleration and working space against Csky per speed).

use arrow::record_batch::RecordBatch;
use hydrogas::analysis::filter::Expr;
use hydrogas::analysis::pareto::{minimisation_values, Objective};
use hydrogas::analysis::summary::{cell, group_rows};
use hydrogas::error::{Error, Result};
use hydrogas::output::target::Outputs;
use hydrogas::plot::{line_chart, write_svg, Series};
use std::path::{Path, PathBuf};

pub fn sweep(
    datasets: &[PathBuf],
    x: &str,
    y: &str,
    by: Option<&str>,
    filter: Option<&str>,
    output: &Path,
) -> Result<()> {
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    let target = Outputs::new(datasets).file(output, "argument `-o`")?;
    let filter = filter
        .map(Expr::parse)
        .transpose()
        .map_err(|m| cli(format!("argument `--where`: {m}")))?;
    let mut needed = vec![x.to_string(), y.to_string(), "status".to_string()];
    needed.extend(by.map(str::to_string));
    needed.extend(filter.iter().flat_map(|f| f.columns()));
    let (table, _) = super::read_results(datasets, |n| needed.iter().any(|c| c == n))?;
    for c in needed.iter().filter(|c| c.as_str() != "status") {
        if table.column_by_name(c).is_none() {
            return Err(cli(format!("`{c}` is not a column of the dataset")));
        }
    }
    let table = match &filter {
        None => table,
        Some(f) => f
            .apply(&table)
            .map_err(|m| cli(format!("argument `--where`: {m}")))?,
    };
    let (svg, curves, points) = sweep_svg(&table, x, y, by)?;
    write_svg(&target, &svg)?;
    println!(
        "plot       {} ({curves} curves, {points} points)",
        target.path().display()
    );
    Ok(())
}

/// The sweep chart of `table`: (SVG, curves, points).
pub(super) fn sweep_svg(
    table: &RecordBatch,
    x: &str,
    y: &str,
    by: Option<&str>,
) -> Result<(String, usize, usize)> {
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    let xy = minimisation_values(
        table,
        &[
            Objective {
                column: x.into(),
                maximize: false,
            },
            Objective {
                column: y.into(),
                maximize: false,
            },
        ],
    )
    .map_err(cli)?;
    let keys: Vec<String> = by.map(str::to_string).into_iter().collect();
    let groups = group_rows(table, &keys)?;
    // Per group, the mean y at each x (several rows share an x when other factors vary).
    let curves: Vec<(String, Vec<(f64, f64)>)> = groups
        .iter()
        .map(|rows| {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .map(|&i| (xy[i][0], xy[i][1]))
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut mean: Vec<(f64, f64, usize)> = Vec::new();
            for (a, b) in pts {
                match mean.last_mut() {
                    Some(last) if last.0 == a => {
                        last.1 += b;
                        last.2 += 1;
                    }
                    _ => mean.push((a, b, 1)),
                }
            }
            let label = by.map_or(y.to_string(), |b| {
                format!(
                    "{b} = {}",
                    cell(table.column_by_name(b).expect("checked"), rows[0])
                )
            });
            (
                label,
                mean.into_iter()
                    .map(|(a, s, n)| (a, s / n as f64))
                    .collect(),
            )
        })
        .collect();
    let series: Vec<Series> = curves
        .iter()
        .map(|(name, points)| Series { name, points })
        .collect();
    let svg = line_chart(&format!("{y} against {x}"), x, y, &series)?;
    Ok((svg, series.len(), curves.iter().map(|c| c.1.len()).sum()))
}
