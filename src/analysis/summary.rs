//! Robustness statistics (`hydrogas summarize`): each metric's mean, standard deviation, 95th
//! percentile and worst value over the runs of a group (by default a design, that is, over its
//! terrain realisations and speeds), counting only runs whose status is `ok`.

use crate::error::{Error, Result};
use crate::metrics::comfort::COMFORT_METRICS;
use crate::metrics::FLOAT_METRICS;
use crate::model::in_plane::PITCH_METRICS;
use crate::output::arrow::BOUNDARY_COLUMNS;
use arrow::array::{Array, ArrayRef, AsArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Float64Type, Int64Type, Schema, UInt32Type, UInt64Type};
use arrow::record_batch::RecordBatch;
use std::collections::BTreeMap;
use std::sync::Arc;

/// How each design is reduced over its terrain realisations and speeds (`--robust`): one of
/// its metrics' [`STATISTICS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Robust {
    Mean,
    P95,
    Worst,
}

impl Robust {
    /// The summary's statistic: `mean`, `p95`, `worst`.
    pub fn stat(self) -> &'static str {
        match self {
            Robust::Mean => "mean",
            Robust::P95 => "p95",
            Robust::Worst => "worst",
        }
    }
}

/// The statistics of each metric, in output order (column `{metric}_{stat}`).
pub const STATISTICS: [&str; 4] = ["mean", "std", "p95", "worst"];

/// Columns that identify a run rather than describe its design; never carried into a summary.
const RUN_COLUMNS: [&str; 6] = [
    "run_id",
    "terrain_id",
    "steps",
    "status",
    "speed_kmh",
    "comfort_label",
];

/// Whether a column is a per-run metric.
pub fn is_metric(name: &str) -> bool {
    metrics().any(|m| m == name)
}

/// Every per-run metric's column name (of either model; the exposure hours only with bands).
pub fn metrics() -> impl Iterator<Item = &'static str> {
    FLOAT_METRICS
        .iter()
        .chain(&COMFORT_METRICS)
        .chain(&PITCH_METRICS)
        .copied()
        .chain([BOUNDARY_COLUMNS[0], "stop_contacts"])
}

/// "`name` is not a metric", with the metrics it may have meant.
pub fn not_a_metric(name: &str) -> String {
    format!(
        "`{}` is not a metric{}",
        crate::text::terminal_safe(name),
        crate::text::hint(name, metrics())
    )
}

/// Whether a metric is a good, larger better: the hours of driving a day that reach an
/// exposure value or that a boundary table permits. Every other metric is a cost (larger is
/// worse); the band of the worst exposure, `exposure_boundary_band_hz`, is no metric at all.
pub fn larger_is_better(name: &str) -> bool {
    name.starts_with("exposure_") && name.ends_with("_h")
}

/// Whether a column is a varied design or terrain parameter (a dotted path, or `variant`).
pub fn is_factor(name: &str) -> bool {
    name == "variant" || (name.contains('.') && !is_metric(name))
}

/// A group key's part, ordered: integers, floats (by their total order) and strings.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    Null,
    Int(u64),
    Num(i64),
    Str(String),
}

/// f64 → i64 preserving the total order (IEEE 754 §5.10).
fn ordered(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

fn key_of(col: &ArrayRef, i: usize, name: &str) -> Result<Key> {
    if col.is_null(i) {
        return Ok(Key::Null);
    }
    Ok(match col.data_type() {
        DataType::UInt64 => Key::Int(col.as_primitive::<UInt64Type>().value(i)),
        DataType::UInt32 => Key::Int(col.as_primitive::<UInt32Type>().value(i) as u64),
        DataType::Int64 => Key::Num(ordered(col.as_primitive::<Int64Type>().value(i) as f64)),
        DataType::Float64 => Key::Num(ordered(col.as_primitive::<Float64Type>().value(i))),
        DataType::Utf8 => Key::Str(col.as_string::<i32>().value(i).to_string()),
        t => {
            return Err(Error::Run(format!(
                "column `{name}`: cannot group by a {t} column"
            )))
        }
    })
}

/// A numeric cell as f64: the result tables' number columns (Float64 metrics and factors,
/// Int64 index factors such as `terrain.realisation`, UInt64 ids, UInt32 counts); None when
/// null or not a number.
pub fn number_at(col: &dyn Array, i: usize) -> Option<f64> {
    if col.is_null(i) {
        return None;
    }
    match col.data_type() {
        DataType::Float64 => Some(col.as_primitive::<Float64Type>().value(i)),
        DataType::Int64 => Some(col.as_primitive::<Int64Type>().value(i) as f64),
        DataType::UInt64 => Some(col.as_primitive::<UInt64Type>().value(i) as f64),
        DataType::UInt32 => Some(col.as_primitive::<UInt32Type>().value(i) as f64),
        _ => None,
    }
}

/// Whether a column holds numbers [`number_at`] reads.
pub fn is_number_type(t: &DataType) -> bool {
    matches!(
        t,
        DataType::Float64 | DataType::Int64 | DataType::UInt64 | DataType::UInt32
    )
}

/// The 95th percentile by linear interpolation between order statistics (Hyndman & Fan type 7,
/// numpy's default): x_(⌊h⌋) + (h − ⌊h⌋)(x_(⌊h⌋+1) − x_(⌊h⌋)) with h = 0.95 (n − 1).
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    let h = q * (sorted.len() - 1) as f64;
    let i = h.floor() as usize;
    if i + 1 >= sorted.len() {
        return sorted[sorted.len() - 1];
    }
    // Equal neighbours (two infinities among them) need no interpolation.
    if sorted[i] == sorted[i + 1] {
        return sorted[i];
    }
    sorted[i] + (h - i as f64) * (sorted[i + 1] - sorted[i])
}

/// [mean, sample standard deviation (n − 1; None for one value), p95, worst (max)].
pub fn statistics(values: &mut [f64]) -> [Option<f64>; 4] {
    if values.is_empty() {
        return [None; 4];
    }
    let n = values.len() as f64;
    // Sums in a fixed (sorted) order, so the result does not depend on the order of the rows.
    values.sort_by(f64::total_cmp);
    let mean = values.iter().sum::<f64>() / n;
    let std = (values.len() > 1)
        .then(|| (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    [
        Some(mean),
        std,
        Some(percentile_sorted(values, 0.95)),
        Some(values[values.len() - 1]),
    ]
}

/// Summarises result rows grouped by the `by` columns: the keys, every column constant within
/// every group (the design's parameters), `runs`, `runs_ok`, then each metric's statistics.
/// The rows of each group of equal `by` values, in the order of the keys (an empty `by` makes
/// one group of every row).
pub fn group_rows(table: &RecordBatch, by: &[String]) -> Result<Vec<Vec<usize>>> {
    let keys: Vec<&ArrayRef> = by
        .iter()
        .map(|name| {
            table.column_by_name(name).ok_or_else(|| Error::Argument {
                name: "by",
                message: format!(
                    "expected a column of the results, got `{name}`{}",
                    crate::text::hint(
                        name,
                        table.schema().fields().iter().map(|f| f.name().as_str())
                    )
                ),
            })
        })
        .collect::<Result<_>>()?;
    let mut groups: BTreeMap<Vec<Key>, Vec<usize>> = BTreeMap::new();
    for i in 0..table.num_rows() {
        let k = keys
            .iter()
            .zip(by)
            .map(|(c, name)| key_of(c, i, name))
            .collect::<Result<Vec<_>>>()?;
        groups.entry(k).or_default().push(i);
    }
    Ok(groups.into_values().collect())
}

/// [`summarize_as`] with each metric's own sense ([`larger_is_better`]): `p95` and `worst` of
/// a cost are its 95th percentile and largest value, of a good its 5th percentile and least.
pub fn summarize(table: &RecordBatch, by: &[String]) -> Result<RecordBatch> {
    summarize_as(table, by, larger_is_better)
}

/// The summary with `better_high(column)` naming the metrics whose larger values are better.
pub fn summarize_as(
    table: &RecordBatch,
    by: &[String],
    better_high: impl Fn(&str) -> bool,
) -> Result<RecordBatch> {
    let groups = group_rows(table, by)?;
    let keys: Vec<&ArrayRef> = by.iter().filter_map(|b| table.column_by_name(b)).collect();
    let status = table
        .column_by_name("status")
        .and_then(|c| c.as_string_opt::<i32>())
        .ok_or_else(|| Error::Run("the dataset has no `status` column of strings".into()))?;
    let schema = table.schema();
    let firsts: Vec<usize> = groups.iter().map(|rows| rows[0]).collect();
    let take = |c: &ArrayRef| {
        arrow::compute::take(
            c,
            &UInt64Array::from_iter_values(firsts.iter().map(|&i| i as u64)),
            None,
        )
        .map_err(|e| Error::Run(e.to_string()))
    };
    let mut fields = Vec::new();
    let mut cols: Vec<ArrayRef> = Vec::new();
    for (name, c) in by.iter().zip(&keys) {
        fields.push(Field::new(
            name.clone(),
            c.data_type().clone(),
            c.null_count() > 0,
        ));
        cols.push(take(c)?);
    }
    // Carried: scalar non-metric columns that take one value in every group.
    for (f, c) in schema.fields().iter().zip(table.columns()) {
        let name = f.name().as_str();
        if by.iter().any(|b| b == name)
            || is_metric(name)
            || RUN_COLUMNS.contains(&name)
            || matches!(
                c.data_type(),
                DataType::FixedSizeList(..) | DataType::List(..)
            )
        {
            continue;
        }
        let constant = groups.iter().all(|rows| {
            let first = key_of(c, rows[0], name).ok();
            first.is_some() && rows.iter().all(|&r| key_of(c, r, name).ok() == first)
        });
        if constant {
            fields.push(f.as_ref().clone());
            cols.push(take(c)?);
        }
    }
    fields.push(Field::new("runs", DataType::UInt64, false));
    cols.push(Arc::new(UInt64Array::from_iter_values(
        groups.iter().map(|r| r.len() as u64),
    )));
    let ok: Vec<Vec<usize>> = groups
        .iter()
        .map(|rows| {
            rows.iter()
                .copied()
                .filter(|&r| status.is_valid(r) && status.value(r) == "ok")
                .collect()
        })
        .collect();
    fields.push(Field::new("runs_ok", DataType::UInt64, false));
    cols.push(Arc::new(UInt64Array::from_iter_values(
        ok.iter().map(|r| r.len() as u64),
    )));
    for (f, c) in schema.fields().iter().zip(table.columns()) {
        if !is_metric(f.name()) {
            continue;
        }
        // A good is summarised as the cost of its negative, then turned back.
        let sign = if better_high(f.name()) { -1.0 } else { 1.0 };
        let stats: Vec<[Option<f64>; 4]> = ok
            .iter()
            .map(|rows| {
                let mut v: Vec<f64> = rows
                    .iter()
                    .filter_map(|&r| number_at(c.as_ref(), r))
                    .map(|x| sign * x)
                    .collect();
                let [mean, std, p95, worst] = statistics(&mut v);
                [
                    mean.map(|m| sign * m),
                    std,
                    p95.map(|p| sign * p),
                    worst.map(|w| sign * w),
                ]
            })
            .collect();
        for (s, stat) in STATISTICS.iter().enumerate() {
            fields.push(Field::new(
                format!("{}_{stat}", f.name()),
                DataType::Float64,
                true,
            ));
            cols.push(Arc::new(Float64Array::from_iter(
                stats.iter().map(|st| st[s]),
            )));
        }
    }
    let metadata = schema.metadata().clone();
    RecordBatch::try_new(Arc::new(Schema::new(fields).with_metadata(metadata)), cols)
        .map_err(|e| Error::Run(format!("building the summary: {e}")))
}

/// The cell of column `name` at `row` as text; `-` when there is no such column.
pub fn value(table: &RecordBatch, name: &str, row: usize) -> String {
    table
        .column_by_name(name)
        .map_or("-".into(), |c| cell(c, row))
}

/// The cell of column `name` at `row` for JSON (`--json`, the report's data): integers as
/// integers (ids stay 40, not 40.0), finite floats as numbers, strings as strings, other kinds
/// as their text; null, non-finite or no such column as null.
pub fn json_cell(table: &RecordBatch, name: &str, row: usize) -> serde_json::Value {
    use serde_json::Value;
    let Some(c) = table.column_by_name(name) else {
        return Value::Null;
    };
    if c.is_null(row) {
        return Value::Null;
    }
    match c.data_type() {
        DataType::Float64 => {
            serde_json::Number::from_f64(c.as_primitive::<Float64Type>().value(row))
                .map_or(Value::Null, Value::Number)
        }
        DataType::UInt64 => c.as_primitive::<UInt64Type>().value(row).into(),
        DataType::UInt32 => c.as_primitive::<UInt32Type>().value(row).into(),
        DataType::Int64 => c.as_primitive::<Int64Type>().value(row).into(),
        DataType::Boolean => c.as_boolean().value(row).into(),
        DataType::Utf8 => c.as_string::<i32>().value(row).into(),
        _ => cell(c, row).into(),
    }
}

/// A key cell as text, for the printed table.
pub fn cell(c: &ArrayRef, i: usize) -> String {
    if c.is_null(i) {
        return "-".into();
    }
    match c.data_type() {
        DataType::UInt64 => c.as_primitive::<UInt64Type>().value(i).to_string(),
        DataType::UInt32 => c.as_primitive::<UInt32Type>().value(i).to_string(),
        DataType::Int64 => c.as_primitive::<Int64Type>().value(i).to_string(),
        DataType::Float64 => format!("{:.6}", c.as_primitive::<Float64Type>().value(i))
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string(),
        DataType::Utf8 => c
            .as_any()
            .downcast_ref::<StringArray>()
            .map_or(String::new(), |s| s.value(i).to_string()),
        _ => "?".into(),
    }
}
