//! `hydrogas pareto`: ranked fronts over chosen objectives, optionally per group and over
//! designs aggregated across terrain realisations.

use arrow::array::{Array, ArrayRef, BooleanArray, Float64Array, UInt32Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::analysis::filter::Expr;
use hydrogas::analysis::pareto::{analyse, minimisation_values, Analysis, FrontSummary, Objective};
pub use hydrogas::analysis::summary::Robust;
use hydrogas::analysis::summary::{cell, group_rows, is_factor, is_metric, summarize_as};
use hydrogas::error::{Error, Result};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{front_chart, write_svg, FrontGroup};
use hydrogas::text::terminal_safe;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub struct Args<'a> {
    pub datasets: &'a [PathBuf],
    pub minimize: &'a [String],
    pub maximize: &'a [String],
    pub filter: Option<&'a str>,
    pub by: Option<&'a str>,
    pub robust: Option<Robust>,
    pub reference: Option<&'a [f64]>,
    pub output: &'a Path,
    pub plot: Option<&'a Path>,
    pub rows: usize,
}

fn cli(message: String) -> Error {
    Error::Input {
        file: "command line".into(),
        message,
    }
}

/// Columns that identify a run or a design, carried into the output.
fn carried(name: &str) -> bool {
    ["run_id", "design_id", "terrain_id", "speed_kmh", "status"].contains(&name) || is_factor(name)
}

pub fn pareto(a: Args) -> Result<()> {
    let mut objectives: Vec<Objective> = Objective::from_args(a.minimize, a.maximize);
    if objectives.len() < 2 {
        return Err(cli(
            "arguments `--minimize`/`--maximize`: expected at least two objectives".into(),
        ));
    }
    if let Some(r) = a.reference {
        if let Some(x) = r.iter().find(|x| !x.is_finite()) {
            return Err(cli(format!(
                "argument `--reference`: expected finite values, got {x}"
            )));
        }
        if r.len() != objectives.len() {
            return Err(cli(format!(
                "argument `--reference`: expected {} values, one per objective, got {}",
                objectives.len(),
                r.len()
            )));
        }
    }
    if a.plot.is_some() && objectives.len() != 2 {
        return Err(cli(
            "argument `--plot`: a front is drawn for two objectives".into(),
        ));
    }
    let mut outputs = Outputs::new(a.datasets);
    let target = outputs.file(a.output, "argument `-o`")?;
    let plot = a
        .plot
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    let filter = a
        .filter
        .map(Expr::parse)
        .transpose()
        .map_err(|m| cli(format!("argument `--where`: {m}")))?;
    let mut needed: Vec<String> = objectives.iter().map(|o| o.column.clone()).collect();
    needed.extend(a.by.map(str::to_string));
    needed.extend(filter.iter().flat_map(|f| f.columns()));
    let (table, _) =
        super::read_results(a.datasets, |n| carried(n) || needed.iter().any(|c| c == n))?;
    for c in &needed {
        if table.column_by_name(c).is_none() {
            return Err(cli(format!("`{c}` is not a column of the dataset")));
        }
    }
    let all_rows = table.num_rows();
    let table = match &filter {
        None => table,
        Some(f) => f
            .apply(&table)
            .map_err(|m| cli(format!("argument `--where`: {m}")))?,
    };
    let by: Vec<String> = a.by.map(str::to_string).into_iter().collect();
    let table = match a.robust {
        None => table,
        Some(robust) => {
            objectives = robust_objectives(&objectives, robust)?;
            robust_table(&table, &objectives, &by, robust)?
        }
    };
    let points = minimisation_values(&table, &objectives).map_err(cli)?;
    let groups = group_rows(&table, &by)?;
    let analysis = analyse(&points, &objectives, &groups, a.reference);
    let out = with_ranks(&table, &analysis)?;
    let mut file = ResultFile::create(&target, &out.schema())?;
    file.write(&out)?;
    file.finish()?;
    let fronts = Fronts {
        table: &table,
        objectives: &objectives,
        by: &by,
        groups: &groups,
        analysis: &analysis,
        points: &points,
    };
    print_fronts(&fronts, a.rows, all_rows);
    if let Some(svg) = plot {
        write_svg(&svg, &front_svg(&fronts)?)?;
        println!("plot       {}", svg.path().display());
    }
    println!("wrote      {}", target.path().display());
    Ok(())
}

/// The objectives' robust columns: `{column}_{stat}` of the summary.
fn robust_objectives(objectives: &[Objective], robust: Robust) -> Result<Vec<Objective>> {
    objectives
        .iter()
        .map(|o| {
            if !is_metric(&o.column) {
                return Err(cli(format!(
                    "argument `--robust`: aggregates metrics over realisations; `{}` is not a metric",
                    o.column
                )));
            }
            Ok(Objective {
                column: format!("{}_{}", o.column, robust.stat()),
                maximize: o.maximize,
            })
        })
        .collect()
}

/// Each design (and `by` value) over its runs: the summary of `summarize`, computed on the
/// objectives in minimisation form so that `worst` and `p95` of a maximised column mean its
/// lowest and its 5th percentile; the result is turned back to the column's sense.
fn robust_table(
    table: &RecordBatch,
    objectives: &[Objective],
    by: &[String],
    robust: Robust,
) -> Result<RecordBatch> {
    let original = |o: &Objective| {
        o.column
            .strip_suffix(&format!("_{}", robust.stat()))
            .unwrap_or(&o.column)
            .to_string()
    };
    let mut cols: Vec<ArrayRef> = table.columns().to_vec();
    let schema = table.schema();
    for o in objectives.iter().filter(|o| o.maximize) {
        let name = original(o);
        let i = schema
            .index_of(&name)
            .map_err(|_| cli(format!("`{name}` is not a column of the dataset")))?;
        let v = arrow::compute::cast(&cols[i], &DataType::Float64)
            .map_err(|e| Error::Run(e.to_string()))?;
        let v = v
            .as_any()
            .downcast_ref::<Float64Array>()
            .expect("cast to Float64");
        cols[i] = Arc::new(Float64Array::from_iter(v.iter().map(|x| x.map(|x| -x))));
    }
    let fields: Vec<Field> = schema
        .fields()
        .iter()
        .zip(&cols)
        .map(|(f, c)| Field::new(f.name(), c.data_type().clone(), f.is_nullable()))
        .collect();
    let negated = RecordBatch::try_new(Arc::new(Schema::new(fields)), cols)
        .map_err(|e| Error::Run(e.to_string()))?;
    let mut keys = vec!["design_id".to_string()];
    keys.extend(by.iter().cloned());
    if negated.column_by_name("design_id").is_none() {
        return Err(cli(
            "argument `--robust`: the dataset has no `design_id` column to aggregate by".into(),
        ));
    }
    // After the negation every objective is a cost, whatever its column's own sense.
    let summary = summarize_as(&negated, &keys, |_| false)?;
    let mut cols: Vec<ArrayRef> = summary.columns().to_vec();
    let schema = summary.schema();
    for o in objectives.iter().filter(|o| o.maximize) {
        for stat in ["mean", "p95", "worst"] {
            let name = format!("{}_{stat}", original(o));
            if let Ok(i) = schema.index_of(&name) {
                let v = cols[i]
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .expect("statistics are Float64");
                cols[i] = Arc::new(Float64Array::from_iter(v.iter().map(|x| x.map(|x| -x))));
            }
        }
    }
    RecordBatch::try_new(schema, cols).map_err(|e| Error::Run(e.to_string()))
}

/// The table with `pareto_rank` (0: not ranked, an objective missing), `crowding_distance`
/// and `knee` appended.
fn with_ranks(table: &RecordBatch, a: &Analysis) -> Result<RecordBatch> {
    let after: Vec<(Field, ArrayRef)> = vec![
        (
            Field::new("pareto_rank", DataType::UInt32, false),
            Arc::new(UInt32Array::from(a.rank.clone())),
        ),
        (
            Field::new("crowding_distance", DataType::Float64, true),
            Arc::new(Float64Array::from(a.crowding.clone())),
        ),
        (
            Field::new("knee", DataType::Boolean, false),
            Arc::new(BooleanArray::from(a.knee.clone())),
        ),
    ];
    hydrogas::output::arrow::with_columns(table, Vec::new(), after, "the front table")
}

pub(super) fn value(table: &RecordBatch, name: &str, row: usize) -> String {
    table
        .column_by_name(name)
        .map_or("-".into(), |c| cell(c, row))
}

/// A group's name, `COLUMN = value` of its first `--by` column; `None` when ungrouped.
pub(super) fn group_label(table: &RecordBatch, by: &[String], g: &FrontSummary) -> Option<String> {
    by.first()
        .map(|b| format!("{b} = {}", value(table, b, g.first_row)))
}

/// Numbers in scientific notation with `digits` decimals, comma-separated; `-` for none.
pub(super) fn scientific(values: &[f64], digits: usize) -> String {
    if values.is_empty() {
        return "-".into();
    }
    values
        .iter()
        .map(|v| format!("{v:.digits$e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn print_fronts(f: &Fronts, rows: usize, all_rows: usize) {
    let Fronts {
        table,
        objectives,
        by,
        groups,
        analysis: a,
        points,
    } = *f;
    let senses: Vec<String> = objectives
        .iter()
        .map(|o| format!("{} {}", if o.maximize { "max" } else { "min" }, o.column))
        .collect();
    println!(
        "objectives {}  ({} {} from {all_rows} rows)",
        senses.join(", "),
        table.num_rows(),
        if table.column_by_name("run_id").is_some() {
            "rows selected"
        } else {
            "aggregated designs"
        }
    );
    let id = if table.column_by_name("run_id").is_some() {
        "run_id"
    } else {
        "design_id"
    };
    for (g, members) in a.groups.iter().zip(groups) {
        let label =
            group_label(table, by, g).map_or(String::new(), |l| format!("{}: ", terminal_safe(&l)));
        println!(
            "{label}front of {} ({} ranked of {} rows); hypervolume {} against reference ({}){}",
            g.front,
            g.ranked,
            g.rows,
            scientific(g.hypervolume.as_slice(), 6),
            scientific(&g.reference, 6),
            g.knee_row.map_or(String::new(), |k| format!(
                "; knee at {id} {}",
                value(table, id, k)
            ))
        );
        let mut front: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| a.rank[i] == 1)
            .collect();
        front.sort_by(|&x, &y| points[x][0].total_cmp(&points[y][0]));
        let mut header = vec![id.to_string()];
        header.extend(objectives.iter().map(|o| o.column.clone()));
        header.push("crowding".into());
        header.push("knee".into());
        let mut lines = vec![header];
        for &i in front.iter().take(rows) {
            let mut l = vec![value(table, id, i)];
            l.extend(objectives.iter().map(|o| value(table, &o.column, i)));
            l.push(a.crowding[i].map_or("-".into(), |c| {
                if c.is_infinite() {
                    "inf".into()
                } else {
                    format!("{c:.4}")
                }
            }));
            l.push(if a.knee[i] { "*".into() } else { String::new() });
            lines.push(l);
        }
        super::print_table(&lines, "  ");
        if front.len() > rows {
            println!("  ... {} more on the front", front.len() - rows);
        }
    }
}

/// The plot: every ranked row faint, each group's first front highlighted, its knee marked,
/// and the passive unit's rows when the dataset names one.
/// The ranked rows and what they were ranked by, for the printed table and the plot.
pub(super) struct Fronts<'a> {
    pub table: &'a RecordBatch,
    pub objectives: &'a [Objective],
    pub by: &'a [String],
    pub groups: &'a [Vec<usize>],
    pub analysis: &'a Analysis,
    /// Each row's objectives in minimisation form.
    pub points: &'a [Vec<f64>],
}

pub(super) fn front_svg(f: &Fronts) -> Result<String> {
    let Fronts {
        table,
        objectives,
        by,
        groups,
        analysis: a,
        points,
    } = *f;
    let original = |i: usize| -> (f64, f64) {
        let s = |m: usize| if objectives[m].maximize { -1.0 } else { 1.0 };
        (s(0) * points[i][0], s(1) * points[i][1])
    };
    // The passive unit's rows, where the dataset names one (by law or by variant).
    let mut passive = vec![false; table.num_rows()];
    for column in ["control.law", "variant"] {
        if table
            .column_by_name(column)
            .is_some_and(|c| c.data_type() == &DataType::Utf8)
        {
            let rows = Expr::parse(&format!("`{column}` == \"passive\""))
                .and_then(|e| e.rows(table))
                .map_err(Error::Run)?;
            for (p, r) in passive.iter_mut().zip(rows) {
                *p |= r;
            }
        }
    }
    let ranked: Vec<usize> = (0..table.num_rows()).filter(|&i| a.rank[i] > 0).collect();
    // At most 20 000 faint points (an even stride through the rows), so the SVG stays small.
    let stride = ranked.len().div_ceil(20_000).max(1);
    let cloud: Vec<(f64, f64)> = ranked
        .iter()
        .step_by(stride)
        .map(|&i| original(i))
        .collect();
    let baseline: Vec<(f64, f64)> = ranked
        .iter()
        .filter(|&&i| passive[i])
        .map(|&i| original(i))
        .collect();
    let fronts: Vec<FrontGroup> = a
        .groups
        .iter()
        .zip(groups)
        .map(|(g, members)| {
            let mut front: Vec<(f64, f64)> = members
                .iter()
                .copied()
                .filter(|&i| a.rank[i] == 1)
                .map(original)
                .collect();
            front.sort_by(|p, q| p.0.total_cmp(&q.0));
            FrontGroup {
                label: by.first().map_or("front".into(), |b| {
                    format!("{b} = {}", value(table, b, g.first_row))
                }),
                front,
                knee: g.knee_row.map(original),
            }
        })
        .collect();
    front_chart(
        &format!("Pareto front ({} rows)", ranked.len()),
        &objectives[0].column,
        &objectives[1].column,
        &cloud,
        &fronts,
        &baseline,
    )
}
