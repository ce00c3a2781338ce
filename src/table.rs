//! Numeric tables a user hands the tool (a measured profile's `x_m, z_m`, an exposure boundary
//! table's `frequency_hz, exposure_h, a_rms_mps2`): named columns of finite numbers from a CSV
//! file with a header line or from an Arrow IPC file. Errors name the file and the line (CSV)
//! or the row (Arrow), and quote the file at most in a short excerpt.

use crate::error::{Error, Result};
use crate::text::excerpt;
use std::path::Path;

/// The named columns of a table, in the order asked for, with where each row came from.
#[derive(Clone, Debug)]
pub struct Columns {
    /// One vector per column asked for, each with one value per row.
    pub values: Vec<Vec<f64>>,
    /// The CSV line of each row; empty for an Arrow file (rows are counted from 0).
    lines: Vec<usize>,
}

impl Columns {
    /// Rows read.
    pub fn len(&self) -> usize {
        self.values.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Where row `i` is in its file: `line 12` (CSV) or `row 11` (Arrow).
    pub fn at(&self, i: usize) -> String {
        match self.lines.get(i) {
            Some(line) => format!("line {line}"),
            None => format!("row {i}"),
        }
    }
}

/// `a`, `a` and `b`, `a`, `b` and `c`: the names, each in backticks.
fn listed(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    joined(&quoted)
}

/// a, a and b, a, b and c.
fn plain_listed(names: &[&str]) -> String {
    let plain: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    joined(&plain)
}

fn joined(items: &[String]) -> String {
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// Reads columns `names` of the table in `bytes` (read from `path`): Arrow IPC when the bytes
/// start with Arrow's magic, CSV otherwise; `what` says what the file is in errors. Every value
/// must be a finite number.
pub fn read_columns(path: &Path, bytes: Vec<u8>, names: &[&str], what: &str) -> Result<Columns> {
    if bytes.starts_with(b"ARROW1") {
        read_arrow(path, bytes, names)
    } else {
        let text = crate::text::utf8(bytes).map_err(|m| {
            Error::input(
                path,
                format!("{m} ({what} in CSV is text; an Arrow IPC file starts with ARROW1)"),
            )
        })?;
        read_csv(path, &text, names)
    }
}

/// Checks one row's values (finite) and appends them.
fn push_row(
    columns: &mut [Vec<f64>],
    row: &[f64],
    names: &[&str],
    at: impl Fn() -> String,
) -> std::result::Result<(), String> {
    if row.iter().any(|v| !v.is_finite()) {
        return Err(format!("{}: expected finite {}", at(), plain_listed(names)));
    }
    for (c, v) in columns.iter_mut().zip(row) {
        c.push(*v);
    }
    Ok(())
}

fn read_csv(path: &Path, text: &str, names: &[&str]) -> Result<Columns> {
    let bad = |m: String| Error::input(path, m);
    // A byte-order mark (spreadsheets write one) is not part of the header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or_else(|| {
        bad(format!(
            "expected a header line naming the columns {}",
            listed(names)
        ))
    })?;
    let header_names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let index: Vec<usize> = names
        .iter()
        .map(|name| {
            header_names.iter().position(|n| n == name).ok_or_else(|| {
                bad(format!(
                    "line {header_line}: expected a header with columns {}, got `{}`",
                    listed(names),
                    excerpt(header.as_bytes())
                ))
            })
        })
        .collect::<Result<_>>()?;
    let mut columns = vec![Vec::new(); names.len()];
    let mut rows_at = Vec::new();
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(|s| s.trim()).collect();
        if fields.len() != header_names.len() {
            return Err(bad(format!(
                "line {line}: expected {} fields like the header, got {}",
                header_names.len(),
                fields.len()
            )));
        }
        let row = index
            .iter()
            .zip(names)
            .map(|(&c, name)| {
                fields[c].parse::<f64>().map_err(|_| {
                    bad(format!(
                        "line {line}: expected a number in column `{name}`, got `{}`",
                        excerpt(fields[c].as_bytes())
                    ))
                })
            })
            .collect::<Result<Vec<f64>>>()?;
        push_row(&mut columns, &row, names, || format!("line {line}")).map_err(bad)?;
        rows_at.push(line);
    }
    Ok(Columns {
        values: columns,
        lines: rows_at,
    })
}

fn read_arrow(path: &Path, bytes: Vec<u8>, names: &[&str]) -> Result<Columns> {
    use arrow::array::{Array, AsArray};
    use arrow::datatypes::{DataType, Float64Type};
    let bad = |m: String| Error::input(path, m);
    let reader = arrow::ipc::reader::FileReader::try_new(std::io::Cursor::new(bytes), None)
        .map_err(|e| bad(format!("cannot read the Arrow file: {e}")))?;
    let mut columns = vec![Vec::new(); names.len()];
    let mut row = 0usize;
    for batch in reader {
        let batch = batch.map_err(|e| bad(format!("cannot read the Arrow file: {e}")))?;
        let column = |name: &str| -> Result<arrow::array::ArrayRef> {
            let c = batch
                .column_by_name(name)
                .ok_or_else(|| bad(format!("expected a column `{name}`")))?;
            if !c.data_type().is_numeric() {
                return Err(bad(format!(
                    "column `{name}`: expected numbers, got {}",
                    c.data_type()
                )));
            }
            arrow::compute::cast(c, &DataType::Float64)
                .map_err(|e| bad(format!("column `{name}`: {e}")))
        };
        let cast = names
            .iter()
            .map(|n| column(n))
            .collect::<Result<Vec<_>>>()?;
        let cols: Vec<&arrow::array::PrimitiveArray<Float64Type>> = cast
            .iter()
            .map(|c| c.as_primitive::<Float64Type>())
            .collect();
        for i in 0..batch.num_rows() {
            if cols.iter().any(|c| c.is_null(i)) {
                return Err(bad(format!(
                    "row {}: expected {}, got a null",
                    row + i,
                    plain_listed(names)
                )));
            }
            let values: Vec<f64> = cols.iter().map(|c| c.value(i)).collect();
            push_row(&mut columns, &values, names, || format!("row {}", row + i)).map_err(bad)?;
        }
        row += batch.num_rows();
    }
    Ok(Columns {
        values: columns,
        lines: Vec::new(),
    })
}
