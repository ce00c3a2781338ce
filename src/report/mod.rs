//! The report of a result table: one self-contained HTML page (no network; its script and
//! styles inlined) with the study's size and run time, the Pareto fronts of comfort against
//! working space per group, the best designs of each group, sweep figures, and an explorer —
//! parallel coordinates with brushing linked to the front scatter and a sortable table, the
//! trace command of a chosen run. When designs have several runs per group (terrain
//! realisations), every figure and table is over designs reduced by a robust statistic.

use crate::analysis::fronts::{fronts, Fronts, Query};
use crate::analysis::pareto::Objective;
use crate::analysis::summary::{group_rows, is_factor, value, Robust};
use crate::error::{Error, Result};
use crate::labels::label;
use crate::plot::axis::format_value;
use crate::plot::figures::{front, sweep};
use crate::plot::svg::escape;
use arrow::array::Array;
use arrow::datatypes::DataType;
use arrow::record_batch::RecordBatch;
use serde_json::{json, Value};
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write;

/// Most rows the explorer embeds (the page stays responsive): the best ranked first.
pub const MAX_EXPLORE_ROWS: usize = 20_000;
/// Designs listed per group and objective in the best-designs tables.
pub const BEST_ROWS: usize = 5;

const SCRIPT: &str = include_str!("report.js");
const STYLE: &str = include_str!("report.css");

/// What a report is made of.
pub struct Input<'a> {
    /// The result rows (`hydrogas run`'s columns).
    pub table: RecordBatch,
    /// Warnings met reading them, shown at the top.
    pub warnings: &'a [String],
    /// The run log next to the results, if one was read.
    pub run_log: Option<Value>,
    /// Where the run log was looked for (named when there is none).
    pub run_log_name: String,
    /// The page's title when the results do not name their study.
    pub fallback_name: String,
    /// The groups the fronts and best designs are per (`None`: per speed when there are
    /// several).
    pub by: Option<String>,
    /// The statistic designs are reduced by over their runs (`None`: p95 when a design has
    /// several runs in a group, else none).
    pub robust: Option<Robust>,
}

/// The page and what it holds.
pub struct Report {
    pub html: String,
    pub fronts: usize,
    pub sweeps: usize,
    pub explored_rows: usize,
    pub robust: Option<Robust>,
}

fn distinct(table: &RecordBatch, name: &str) -> usize {
    (0..table.num_rows())
        .map(|i| value(table, name, i))
        .collect::<BTreeSet<_>>()
        .len()
}

/// A column's value at `row` as a number, when it is one.
fn number(table: &RecordBatch, name: &str, row: usize) -> Option<f64> {
    crate::analysis::summary::number_at(table.column_by_name(name)?.as_ref(), row)
}

/// A cell in display units (value × scale, four significant digits) or as its text.
fn shown(table: &RecordBatch, name: &str, row: usize) -> String {
    match number(table, name, row) {
        Some(v) if matches!(name, "design_id" | "run_id" | "terrain_id") => format!("{v}"),
        Some(v) => format_value(v * label(name).scale, 4),
        None => value(table, name, row),
    }
}

/// Label text as HTML: escaped, its `_{…}` subscripts as `<sub>` (as the figures set them).
fn rich(text: &str) -> String {
    crate::plot::svg::runs(text)
        .iter()
        .map(|(s, sub)| {
            if *sub {
                format!("<sub>{}</sub>", escape(s))
            } else {
                escape(s)
            }
        })
        .collect()
}

/// A table header: the column's label and unit.
fn header(name: &str) -> String {
    match name {
        "design_id" => "design".into(),
        "run_id" => "run".into(),
        _ => rich(&label(name).title()),
    }
}

/// Whether some design has more than one run in some group of `by` (realisations).
fn has_realisations(table: &RecordBatch, by: &[String]) -> Result<bool> {
    let mut keys = vec!["design_id".to_string()];
    keys.extend(by.iter().cloned());
    Ok(group_rows(table, &keys)?.iter().any(|g| g.len() > 1))
}

/// The report of `input`.
pub fn report(input: Input) -> Result<Report> {
    let table = &input.table;
    let meta = table.schema().metadata().clone();
    let name = meta
        .get("hydrogas.study_name")
        .cloned()
        .unwrap_or_else(|| input.fallback_name.clone());
    let comfort = if table.column_by_name("accel_wk_rms_mps2").is_some() {
        "accel_wk_rms_mps2"
    } else {
        "accel_rms_mps2"
    };
    let space = "sws_range_m";
    for c in [comfort, space, "status", "design_id", "speed_kmh", "run_id"] {
        if table.column_by_name(c).is_none() {
            return Err(Error::Argument {
                name: "dataset",
                message: format!("expected a result file of `hydrogas run` with a `{c}` column"),
            });
        }
    }
    let by: Vec<String> = match &input.by {
        Some(b) => vec![b.clone()],
        None if distinct(table, "speed_kmh") > 1 => vec!["speed_kmh".into()],
        None => Vec::new(),
    };
    let robust = match input.robust {
        Some(r) => Some(r),
        None if has_realisations(table, &by)? => Some(Robust::P95),
        None => None,
    };
    let objectives = [comfort, space].map(|c| Objective {
        column: c.into(),
        maximize: false,
    });
    let f = fronts(
        table.clone(),
        &Query {
            objectives: objectives.to_vec(),
            by: by.first().cloned(),
            robust,
            ..Query::default()
        },
    )?;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{0}</title>\n<style>\n{STYLE}</style></head><body>\n<h1>{0}</h1>\n",
        escape(&name)
    );
    for w in input.warnings {
        let _ = writeln!(
            h,
            "<p class=\"warning\"><strong>Warning:</strong> {}</p>",
            escape(w)
        );
    }
    size_section(&mut h, table, &meta, &input);
    let what = match robust {
        Some(r) => format!(
            "A design has several runs in a group (terrain realisations): each is reduced over them to its <strong>{}</strong>, and every figure and table below is of {} designs.",
            r.stat(),
            f.table.num_rows()
        ),
        None => "Each point and row below is one run.".into(),
    };
    let _ = writeln!(h, "<p>{what}</p>");
    fronts_section(&mut h, &f)?;
    let explored_rows = explore_section(&mut h, &f, table, &input, comfort)?;
    best_section(&mut h, &f);
    let sweeps = sweeps_section(&mut h, &f)?;
    if let Some(study) = meta.get("hydrogas.study") {
        let _ = writeln!(h, "<h2>Study</h2>\n<pre>{}</pre>", escape(study));
    }
    let _ = write!(
        h,
        "<script>\n{}</script>\n</body></html>\n",
        SCRIPT.replace("</script", "<\\/script")
    );
    Ok(Report {
        html: h,
        fronts: f.analysis.groups.len(),
        sweeps,
        explored_rows,
        robust,
    })
}

fn size_section(
    h: &mut String,
    table: &RecordBatch,
    meta: &HashMap<String, String>,
    input: &Input,
) {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for i in 0..table.num_rows() {
        let s = value(table, "status", i);
        match counts.iter_mut().find(|(k, _)| *k == s) {
            Some(c) => c.1 += 1,
            None => counts.push((s, 1)),
        }
    }
    let _ = write!(
        h,
        "<h2>Size and run time</h2>\n<table><tr><th>runs</th><th>designs</th><th>terrain cases</th><th>speeds</th><th>statuses</th><th>model</th><th>backend</th><th>precision</th></tr>\n<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr></table>\n",
        table.num_rows(),
        distinct(table, "design_id"),
        if table.column_by_name("terrain_id").is_some() { distinct(table, "terrain_id") } else { 1 },
        distinct(table, "speed_kmh"),
        escape(&counts.iter().map(|(k, n)| format!("{n} {k}")).collect::<Vec<_>>().join(", ")),
        escape(meta.get("hydrogas.model").map_or("-", |s| s.as_str())),
        escape(meta.get("hydrogas.adapter").map_or("-", |s| s.as_str())),
        escape(meta.get("hydrogas.precision").map_or("-", |s| s.as_str())),
    );
    match &input.run_log {
        Some(log) => {
            let _ = writeln!(
                h,
                "<p>Run time {} s on {} ({}): {} run-steps/s, {} run-steps.</p>",
                format_value(log["wall_s"].as_f64().unwrap_or(f64::NAN), 4),
                escape(log["adapter"].as_str().unwrap_or("-")),
                escape(log["engine"].as_str().unwrap_or("-")),
                format_value(log["run_steps_per_s"].as_f64().unwrap_or(f64::NAN), 4),
                log["run_steps"]
            );
        }
        None => {
            let _ = writeln!(
                h,
                "<p>Run time: not recorded (no run log {} next to the result file).</p>",
                escape(&input.run_log_name)
            );
        }
    }
}

fn fronts_section(h: &mut String, f: &Fronts) -> Result<()> {
    let (x, y) = (&f.objectives[0].column, &f.objectives[1].column);
    // Reference points and hypervolumes in the objectives' display units.
    let labels: Vec<_> = f.objectives.iter().map(|o| label(&o.column)).collect();
    let _ = writeln!(
        h,
        "<h2>Pareto fronts: {} against {}</h2>\n<figure>{}</figure>",
        rich(&label(y).text),
        rich(&label(x).text),
        front(f)?
    );
    let _ = writeln!(
        h,
        "<table><tr><th>group</th><th>on the front</th><th>ranked {}</th><th>hypervolume</th><th>reference point</th><th>knee design</th></tr>",
        escape(&f.row_noun())
    );
    for g in &f.analysis.groups {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            rich(&f.by.first().map_or("all".into(), |b| {
                crate::plot::figures::group_name(&f.table, b, g.first_row)
            })),
            g.front,
            g.ranked,
            g.hypervolume.map_or("-".into(), |v| format!(
                "{} {}",
                format_value(v * labels.iter().map(|l| l.scale).product::<f64>(), 4),
                rich(
                    &labels
                        .iter()
                        .map(|l| l.unit.as_str())
                        .collect::<Vec<_>>()
                        .join(" · ")
                )
            )),
            g.reference
                .iter()
                .zip(&labels)
                .map(|(v, l)| format!("{} {}", format_value(v * l.scale, 4), rich(&l.unit)))
                .collect::<Vec<_>>()
                .join(", "),
            g.knee_row
                .map_or("-".into(), |k| value(&f.table, "design_id", k)),
        );
    }
    h.push_str("</table>\n");
    Ok(())
}

/// The design factors of the ranked table, in column order.
fn factor_columns(t: &RecordBatch) -> Vec<String> {
    t.schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .filter(|n| is_factor(n) && !n.starts_with("terrain."))
        .collect()
}

/// Per group and objective, the best designs with their factors and both objectives.
fn best_section(h: &mut String, f: &Fronts) {
    let factors = factor_columns(&f.table);
    let id = if f.robust.is_some() {
        "design_id"
    } else {
        "run_id"
    };
    let mut cols = vec![id.to_string()];
    if f.robust.is_none() {
        cols.push("design_id".into());
    }
    cols.extend(factors);
    cols.extend(f.objectives.iter().map(|o| o.column.clone()));
    h.push_str("<h2>Best designs per group</h2>\n");
    for (g, members) in f.analysis.groups.iter().zip(&f.groups) {
        let group = f.by.first().map_or("all rows".into(), |b| {
            crate::plot::figures::group_name(&f.table, b, g.first_row)
        });
        for (m, o) in f.objectives.iter().enumerate() {
            let mut rows: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&i| f.analysis.rank[i] > 0)
                .collect();
            rows.sort_by(|&a, &b| f.points[a][m].total_cmp(&f.points[b][m]));
            let _ = writeln!(
                h,
                "<h3>{}: best {} by {}</h3>\n<table><tr>{}</tr>",
                rich(&group),
                rows.len().min(BEST_ROWS),
                rich(&label(&o.column).text),
                cols.iter()
                    .map(|c| format!("<th>{}</th>", header(c)))
                    .collect::<String>()
            );
            for &i in rows.iter().take(BEST_ROWS) {
                let _ = writeln!(
                    h,
                    "<tr>{}</tr>",
                    cols.iter()
                        .map(|c| format!("<td>{}</td>", escape(&shown(&f.table, c, i))))
                        .collect::<String>()
                );
            }
            h.push_str("</table>\n");
        }
    }
}

/// Each numeric design factor with at least three values (up to four) against both
/// objectives: returns how many figures.
fn sweeps_section(h: &mut String, f: &Fronts) -> Result<usize> {
    let factors: Vec<String> = factor_columns(&f.table)
        .into_iter()
        .filter(|n| {
            f.table
                .column_by_name(n)
                .is_some_and(|c| c.data_type() == &DataType::Float64)
                && distinct(&f.table, n) >= 3
        })
        .take(4)
        .collect();
    if factors.is_empty() {
        return Ok(0);
    }
    h.push_str("<h2>Sweeps</h2>\n");
    for x in &factors {
        for o in &f.objectives {
            let s = sweep(&f.table, x, &o.column, f.by.first().map(String::as_str))?;
            let _ = writeln!(h, "<figure>{}</figure>", s.svg);
        }
    }
    Ok(2 * factors.len())
}

/// The explorer's data: every ranked row's ids, group, factors and objectives (the best
/// [`MAX_EXPLORE_ROWS`] by rank), and the trace command of a row's run — under a robust
/// statistic, the design's run with the worst comfort in its group.
fn explore_section(
    h: &mut String,
    f: &Fronts,
    runs: &RecordBatch,
    input: &Input,
    comfort: &str,
) -> Result<usize> {
    let t = &f.table;
    let mut order: Vec<usize> = (0..t.num_rows())
        .filter(|&i| f.analysis.rank[i] > 0)
        .collect();
    order.sort_by_key(|&i| f.analysis.rank[i]);
    let cut = order.len().saturating_sub(MAX_EXPLORE_ROWS);
    order.truncate(MAX_EXPLORE_ROWS);
    let group = f.by.first().cloned();
    let mut columns = vec![
        json!({"key": "design_id", "label": "design", "unit": "", "scale": 1, "role": "id", "log": false}),
    ];
    columns.push(json!({
        "key": "run_id",
        "label": if f.robust.is_some() { "worst run" } else { "run" },
        "unit": "", "scale": 1, "role": "id", "log": false
    }));
    let log_axis = |name: &str| {
        t.schema()
            .field_with_name(name)
            .ok()
            .and_then(|fl| fl.metadata().get(crate::output::arrow::AXIS_KEY).cloned())
            .is_some_and(|k| k == "sampled log")
    };
    let mut keys: Vec<(String, &str)> = Vec::new();
    if let Some(g) = &group {
        keys.push((g.clone(), "group"));
    }
    keys.extend(
        factor_columns(t)
            .into_iter()
            .filter(|n| Some(n) != group.as_ref())
            .map(|n| (n, "factor")),
    );
    keys.extend(f.objectives.iter().map(|o| (o.column.clone(), "metric")));
    for (k, role) in &keys {
        let l = label(k);
        columns.push(json!({
            "key": k, "label": l.text, "unit": if l.unit == "–" { String::new() } else { l.unit.clone() },
            "scale": l.scale, "role": role, "log": log_axis(k),
        }));
    }
    columns.push(json!({"key": "front_rank", "label": "front rank", "unit": "", "scale": 1, "role": "rank", "log": false}));
    // The run each row traces: itself, or its design's worst-comfort run in its group.
    let worst_run: HashMap<(String, String), (f64, u64)> = if f.robust.is_some() {
        let mut m: HashMap<(String, String), (f64, u64)> = HashMap::new();
        for r in 0..runs.num_rows() {
            let (Some(v), Some(id)) = (number(runs, comfort, r), number(runs, "run_id", r)) else {
                continue;
            };
            let key = (
                value(runs, "design_id", r),
                group.as_ref().map_or(String::new(), |g| value(runs, g, r)),
            );
            let e = m.entry(key).or_insert((v, id as u64));
            if v > e.0 {
                *e = (v, id as u64);
            }
        }
        m
    } else {
        HashMap::new()
    };
    let cell = |name: &str, i: usize| crate::analysis::summary::json_cell(t, name, i);
    let rows: Vec<Value> = order
        .iter()
        .map(|&i| {
            let mut row = vec![cell("design_id", i)];
            row.push(if f.robust.is_some() {
                let key = (
                    value(t, "design_id", i),
                    group.as_ref().map_or(String::new(), |g| value(t, g, i)),
                );
                worst_run
                    .get(&key)
                    .map_or(Value::Null, |&(_, id)| json!(id))
            } else {
                cell("run_id", i)
            });
            row.extend(keys.iter().map(|(k, _)| cell(k, i)));
            row.push(json!(f.analysis.rank[i]));
            Value::Array(row)
        })
        .collect();
    let study_file = input
        .run_log
        .as_ref()
        .and_then(|l| l["study_file"].as_str().map(str::to_string));
    let points = input.run_log.as_ref().and_then(|l| {
        l["points"]
            .as_str()
            .map(|p| format!(" --points {}", shell_word(p)))
    });
    let trace =
        format!(
        "hydrogas trace {}{} --run {{run_id}} -o run-{{run_id}}.arrow --plot run-{{run_id}}.svg",
        study_file.as_deref().map_or("STUDY.toml".into(), shell_word),
        points.unwrap_or_default()
    );
    let data = json!({
        "columns": columns,
        "rows": rows,
        "x": f.objectives[0].column,
        "y": f.objectives[1].column,
        "group": group,
        "trace": trace,
    });
    let text = serde_json::to_string(&data).map_err(|e| Error::Run(e.to_string()))?;
    let _ = writeln!(
        h,
        "<section id=\"explore\"><h2>Explore the designs</h2>\n<p>Drag along an axis to keep a range (several axes combine); click an axis to clear it. Hover a point for its design; click a point or a row for the command that traces its run{}.{}</p>\n<div id=\"hg-parcoords\"></div>\n<div id=\"hg-scatter\"></div>\n<div id=\"hg-status\"></div>\n<div id=\"hg-trace\"></div>\n<div id=\"hg-table\"></div>\n</section>\n<script type=\"application/json\" id=\"hydrogas-data\">{}</script>",
        if study_file.is_none() {
            " (the run log does not name the study file: put it for STUDY.toml)"
        } else {
            ""
        },
        if cut > 0 {
            format!(" The {} best ranked of {} rows are shown.", MAX_EXPLORE_ROWS, MAX_EXPLORE_ROWS + cut)
        } else {
            String::new()
        },
        text.replace("</", "<\\/")
    );
    Ok(order.len())
}

/// A path as one shell word (single-quoted unless it is plain).
fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
