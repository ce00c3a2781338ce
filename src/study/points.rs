//! Design points given as a table: `[points] file = "designs.parquet"` in a study, `hydrogas
//! run --points FILE`, or a program's Arrow table (the Python package). One row per design and
//! one column per dotted parameter path; the plan combines the rows with the study's variants,
//! swept design axes, terrain cases and speeds as it does sampled points, and the values are
//! the design columns of the results.

use crate::error::{Error, Result};
use crate::files::sha256_hex;
use crate::study::limits::Limits;
use arrow::array::{Array, AsArray};
use arrow::datatypes::{DataType, Schema};
use arrow::record_batch::RecordBatch;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Value;

/// Most bytes of a points file: 10^6 designs of a dozen numbers are about 100 MB as CSV.
pub const MAX_POINTS_FILE_BYTES: u64 = 1 << 30;
/// Most columns (parameters) of a points table, as many as a sample's factors.
pub const MAX_POINT_COLUMNS: usize = super::sample::MAX_FACTORS;

/// Where a study's design points come from.
#[derive(Clone, Debug)]
pub enum PointsSource {
    /// A file: `named` as the study or the command line names it, `path` where it is read,
    /// `key` where it was given (``key `points.file` ``, ``argument `--points` ``).
    File {
        named: String,
        path: PathBuf,
        key: String,
    },
    /// A table already read (a program's).
    Table(Arc<Points>),
}

impl PointsSource {
    /// The file to read, if the points are in one (an input no output may replace).
    pub fn file(&self) -> Option<&Path> {
        match self {
            PointsSource::File { path, .. } => Some(path),
            PointsSource::Table(_) => None,
        }
    }
}

/// Design points: one value per design in each column, a column per parameter path. Made
/// only by [`Points::read`] and [`Points::from_batches`], which check its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Points {
    source: String,
    columns: Vec<(String, Vec<Value>)>,
    rows: usize,
    sha256: String,
}

/// Most bytes of a column name or a string cell: parameter paths and the names of a
/// parameter's choices are short.
pub const MAX_CELL_BYTES: usize = 256;

impl Points {
    /// Where the points came from, for errors: the file as named, or `the points table`.
    pub fn source(&self) -> &str {
        &self.source
    }
    /// Each parameter path and its values, one per row (numbers or strings).
    pub fn columns(&self) -> &[(String, Vec<Value>)] {
        &self.columns
    }
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// SHA-256 of the paths and values (every number as its f64 bits), whatever the format
    /// and the column types they came in: what the rows of the results depend on.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }
}

/// Bytes the plan holds per value of a points table: the table's and the design axis's copy.
fn held_bytes_per_value() -> u64 {
    2 * std::mem::size_of::<Value>() as u64
}

/// A cell's place for an error: `row 3` (0-based, as pandas and polars count), with the CSV
/// line when there is one.
fn at(row: usize, line: Option<usize>, column: &str) -> String {
    match line {
        Some(l) => format!("row {row} (line {l}), column `{column}`"),
        None => format!("row {row}, column `{column}`"),
    }
}

impl Points {
    /// Reads a points file: Parquet (`.parquet`), Arrow IPC (`.arrow`, `.feather`, `.ipc`) or
    /// CSV with a header row (`.csv`); at most `max_rows` rows (`[limits] max_designs`).
    /// `key` names where the file was given (``key `points.file` ``, ``argument `--points` ``).
    /// The rows and the memory they take are bounded by `limits` (`max_designs`,
    /// `max_memory_bytes`) as they are read.
    pub fn read(path: &Path, named: &str, key: &str, limits: &Limits) -> Result<Points> {
        let what = "the points file";
        let bytes = crate::files::read_regular_file(path, what, MAX_POINTS_FILE_BYTES)?;
        let bad = |m: String| Error::input(path, format!("{what} ({key}): {m}"));
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let points = match ext.as_str() {
            "csv" => Points::from_csv(named, &bytes, limits),
            "parquet" => parquet_batches(bytes, limits.max_designs)
                .and_then(|(s, b)| Points::from_batches(named, &s, &b, limits)),
            "arrow" | "feather" | "ipc" => ipc_batches(&bytes, limits.max_designs)
                .and_then(|(s, b)| Points::from_batches(named, &s, &b, limits)),
            _ => Err(format!(
                "expected a name ending in `.csv`, `.parquet`, `.arrow`, `.feather` or `.ipc`, got {}",
                crate::text::quoted(named)
            )),
        };
        points.map_err(bad)
    }

    /// The points of an Arrow table: every column numbers (floats or integers) or strings,
    /// without nulls; rows and memory within `limits`. `source` names the table in errors.
    pub fn from_batches(
        source: &str,
        schema: &Schema,
        batches: &[RecordBatch],
        limits: &Limits,
    ) -> std::result::Result<Points, String> {
        let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
        check_shape(schema.fields(), rows as u64, limits)?;
        let mut columns = Vec::with_capacity(schema.fields().len());
        for (c, field) in schema.fields().iter().enumerate() {
            let name = field.name();
            let mut values = Vec::with_capacity(rows);
            for b in batches {
                let first = values.len();
                column_values(b.column(c).as_ref(), name, first, &mut values)?;
            }
            columns.push((name.clone(), values));
        }
        Points::new(source, columns, rows)
    }

    /// The points of a CSV file (a header of parameter paths, then one row per design): a
    /// column with a number in it holds numbers (its other cells are errors), one without
    /// holds strings.
    fn from_csv(
        source: &str,
        bytes: &[u8],
        limits: &Limits,
    ) -> std::result::Result<Points, String> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes));
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| format!("cannot read the header row: {e}"))?
            .iter()
            .map(str::to_string)
            .collect();
        let fields: Vec<arrow::datatypes::Field> = header
            .iter()
            .map(|h| arrow::datatypes::Field::new(h, DataType::Utf8, false))
            .collect();
        check_shape(&fields.into(), 1, limits)?;
        let mut columns: Vec<Vec<Value>> = vec![Vec::new(); header.len()];
        let mut lines: Vec<usize> = Vec::new();
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| format!("row {row}: {e}"))?;
            check_shape_rows(header.len(), row as u64 + 1, limits)?;
            let line = record.position().map_or(row + 2, |p| p.line() as usize);
            for (c, cell) in record.iter().enumerate() {
                let here = || at(row, Some(line), &header[c]);
                if cell.is_empty() {
                    return Err(format!("{}: empty; expected a value", here()));
                }
                columns[c].push(match cell.parse::<f64>() {
                    Ok(x) => number(x).map_err(|m| format!("{}: {m}", here()))?,
                    Err(_) => Value::String(bounded(cell).map_err(|m| format!("{}: {m}", here()))?),
                });
            }
            lines.push(line);
        }
        let rows = lines.len();
        for (name, values) in header.iter().zip(&columns) {
            let numeric = values.iter().any(|v| v.as_float().is_some());
            if let Some(r) = values.iter().position(|v| numeric && v.as_str().is_some()) {
                return Err(format!(
                    "{}: expected a number (the column holds numbers), got {}",
                    at(r, Some(lines[r]), name),
                    crate::text::quoted(values[r].as_str().unwrap_or_default())
                ));
            }
        }
        Points::new(source, header.into_iter().zip(columns).collect(), rows)
    }

    /// Points of checked columns, with their hash; a column named twice is refused.
    fn new(
        source: &str,
        columns: Vec<(String, Vec<Value>)>,
        rows: usize,
    ) -> std::result::Result<Points, String> {
        if rows == 0 {
            return Err("expected at least one row (design), got none".into());
        }
        let mut hash = Vec::new();
        for (c, (name, values)) in columns.iter().enumerate() {
            if let Some(j) = columns[..c].iter().position(|(n, _)| n == name) {
                return Err(format!(
                    "column {c} is named `{name}`, as column {j} is; expected each parameter once"
                ));
            }
            hash.extend_from_slice(name.as_bytes());
            hash.push(0);
            for v in values {
                // A number is its f64 bits whatever its type: the run and the column see those.
                match v.as_float().or(v.as_integer().map(|i| i as f64)) {
                    Some(x) => {
                        hash.push(b'f');
                        hash.extend_from_slice(&x.to_bits().to_le_bytes());
                    }
                    None => {
                        let s = v.as_str().unwrap_or_default();
                        hash.push(b's');
                        hash.extend_from_slice(&(s.len() as u64).to_le_bytes());
                        hash.extend_from_slice(s.as_bytes());
                    }
                }
            }
        }
        Ok(Points {
            source: source.to_string(),
            columns,
            rows,
            sha256: sha256_hex(&hash),
        })
    }
}

/// A table of these columns (names at most [`MAX_CELL_BYTES`]) and `rows` rows within the
/// bounds.
fn check_shape(
    fields: &arrow::datatypes::Fields,
    rows: u64,
    limits: &Limits,
) -> std::result::Result<(), String> {
    if fields.is_empty() {
        return Err("expected one column per parameter path, got no columns".into());
    }
    if fields.len() > MAX_POINT_COLUMNS {
        return Err(format!(
            "expected at most {MAX_POINT_COLUMNS} columns (parameters), got {}",
            fields.len()
        ));
    }
    if let Some(f) = fields.iter().find(|f| f.name().len() > MAX_CELL_BYTES) {
        return Err(format!(
            "column {}: expected a parameter path of at most {MAX_CELL_BYTES} bytes",
            crate::text::quoted(f.name())
        ));
    }
    check_shape_rows(fields.len(), rows, limits)
}

/// `rows` rows of `columns` values within `[limits] max_designs` and `max_memory_bytes`.
fn check_shape_rows(columns: usize, rows: u64, limits: &Limits) -> std::result::Result<(), String> {
    if rows > limits.max_designs {
        return Err(too_many_rows(limits.max_designs));
    }
    let held = rows
        .saturating_mul(columns as u64)
        .saturating_mul(held_bytes_per_value());
    if held > limits.max_memory_bytes {
        return Err(crate::study::limits::over(
            "the points",
            &format!(
                "the memory of {rows} rows of {columns} values ({held_bytes} B each, held twice)",
                held_bytes = held_bytes_per_value() / 2
            ),
            format!("{held} B"),
            "max_memory_bytes",
            limits.max_memory_bytes,
        ));
    }
    Ok(())
}

/// A string cell of at most [`MAX_CELL_BYTES`].
fn bounded(cell: &str) -> std::result::Result<String, String> {
    if cell.len() > MAX_CELL_BYTES {
        return Err(format!(
            "expected a number or a name of at most {MAX_CELL_BYTES} bytes, got {} ({} bytes)",
            crate::text::quoted(cell),
            cell.len()
        ));
    }
    Ok(cell.to_string())
}

fn too_many_rows(max_rows: u64) -> String {
    crate::study::limits::over(
        "the points",
        "the number of rows (designs)",
        format!("more than {max_rows}"),
        "max_designs",
        max_rows,
    )
}

/// A finite number as a parameter value.
fn number(x: f64) -> std::result::Result<Value, String> {
    if x.is_finite() {
        Ok(Value::Float(x))
    } else {
        Err(format!("expected a finite number, got {x}"))
    }
}

/// Appends the values of one column's chunk (rows from `first`) to `out`.
fn column_values(
    a: &dyn Array,
    name: &str,
    first: usize,
    out: &mut Vec<Value>,
) -> std::result::Result<(), String> {
    use arrow::datatypes as t;
    if let Some(row) = (0..a.len()).find(|&i| a.is_null(i)) {
        return Err(format!(
            "{}: empty (null); expected a value",
            at(first + row, None, name)
        ));
    }
    let floats = |out: &mut Vec<Value>, xs: &mut dyn Iterator<Item = f64>| {
        for (i, x) in xs.enumerate() {
            out.push(number(x).map_err(|m| format!("{}: {m}", at(first + i, None, name)))?);
        }
        Ok::<(), String>(())
    };
    let strings = |out: &mut Vec<Value>, xs: &mut dyn Iterator<Item = Option<&str>>| {
        for (i, x) in xs.enumerate() {
            let s = bounded(x.unwrap_or_default())
                .map_err(|m| format!("{}: {m}", at(first + i, None, name)))?;
            out.push(Value::String(s));
        }
        Ok::<(), String>(())
    };
    let ints = |out: &mut Vec<Value>, xs: &mut dyn Iterator<Item = Option<i64>>| {
        for (i, x) in xs.enumerate() {
            let x = x.ok_or_else(|| {
                format!(
                    "{}: expected an integer of at most {}",
                    at(first + i, None, name),
                    i64::MAX
                )
            })?;
            out.push(Value::Integer(x));
        }
        Ok::<(), String>(())
    };
    match a.data_type() {
        DataType::Float64 => floats(
            out,
            &mut a.as_primitive::<t::Float64Type>().values().iter().copied(),
        ),
        DataType::Float32 => floats(
            out,
            &mut a
                .as_primitive::<t::Float32Type>()
                .values()
                .iter()
                .map(|&x| x as f64),
        ),
        DataType::Float16 => floats(
            out,
            &mut a
                .as_primitive::<t::Float16Type>()
                .values()
                .iter()
                .map(|x| x.to_f64()),
        ),
        DataType::Int8 => ints(
            out,
            &mut a
                .as_primitive::<t::Int8Type>()
                .values()
                .iter()
                .map(|&x| Some(x as i64)),
        ),
        DataType::Int16 => ints(
            out,
            &mut a
                .as_primitive::<t::Int16Type>()
                .values()
                .iter()
                .map(|&x| Some(x as i64)),
        ),
        DataType::Int32 => ints(
            out,
            &mut a
                .as_primitive::<t::Int32Type>()
                .values()
                .iter()
                .map(|&x| Some(x as i64)),
        ),
        DataType::Int64 => ints(
            out,
            &mut a
                .as_primitive::<t::Int64Type>()
                .values()
                .iter()
                .map(|&x| Some(x)),
        ),
        DataType::UInt8 => ints(
            out,
            &mut a
                .as_primitive::<t::UInt8Type>()
                .values()
                .iter()
                .map(|&x| Some(x as i64)),
        ),
        DataType::UInt16 => ints(
            out,
            &mut a
                .as_primitive::<t::UInt16Type>()
                .values()
                .iter()
                .map(|&x| Some(x as i64)),
        ),
        DataType::UInt32 => ints(
            out,
            &mut a
                .as_primitive::<t::UInt32Type>()
                .values()
                .iter()
                .map(|&x| Some(x as i64)),
        ),
        DataType::UInt64 => ints(
            out,
            &mut a
                .as_primitive::<t::UInt64Type>()
                .values()
                .iter()
                .map(|&x| i64::try_from(x).ok()),
        ),
        DataType::Utf8 => strings(out, &mut a.as_string::<i32>().iter()),
        DataType::LargeUtf8 => strings(out, &mut a.as_string::<i64>().iter()),
        DataType::Utf8View => strings(out, &mut a.as_string_view().iter()),
        DataType::Dictionary(_, v) if is_string(v) => {
            let d = a.as_any_dictionary();
            let mut words = Vec::new();
            column_values(d.values().as_ref(), name, 0, &mut words)
                .map_err(|m| format!("column `{name}`: its dictionary of names: {m}"))?;
            for k in d.normalized_keys() {
                out.push(words[k].clone());
            }
            Ok(())
        }
        other => Err(format!(
            "column `{name}`: expected numbers (floats or integers) or strings, got {other}"
        )),
    }
}

fn is_string(t: &DataType) -> bool {
    matches!(t, DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View)
}

/// The record batches of a Parquet file's bytes, its row count checked first.
fn parquet_batches(
    bytes: Vec<u8>,
    max_rows: u64,
) -> std::result::Result<(Arc<Schema>, Vec<RecordBatch>), String> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let not = |e: parquet::errors::ParquetError| format!("not a Parquet file: {e}");
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes)).map_err(not)?;
    let rows: u64 = builder
        .metadata()
        .row_groups()
        .iter()
        .map(|g| g.num_rows().max(0) as u64)
        .sum();
    if rows > max_rows {
        return Err(too_many_rows(max_rows));
    }
    let schema = builder.schema().clone();
    let (mut batches, mut read) = (Vec::new(), 0u64);
    for b in builder.build().map_err(not)? {
        let b = b.map_err(|e| format!("not a Parquet file: {e}"))?;
        read += b.num_rows() as u64;
        if read > max_rows {
            return Err(too_many_rows(max_rows));
        }
        batches.push(b);
    }
    Ok((schema, batches))
}

/// The record batches of an Arrow IPC file's (or stream's) bytes, counted while read.
fn ipc_batches(
    bytes: &[u8],
    max_rows: u64,
) -> std::result::Result<(Arc<Schema>, Vec<RecordBatch>), String> {
    let collect = |schema: Arc<Schema>,
                   reader: &mut dyn Iterator<
        Item = std::result::Result<RecordBatch, arrow::error::ArrowError>,
    >| {
        let (mut batches, mut rows) = (Vec::new(), 0u64);
        for b in reader {
            let b = b.map_err(|e| format!("not an Arrow IPC file: {e}"))?;
            rows += b.num_rows() as u64;
            if rows > max_rows {
                return Err(too_many_rows(max_rows));
            }
            batches.push(b);
        }
        Ok((schema, batches))
    };
    match arrow::ipc::reader::FileReader::try_new(std::io::Cursor::new(bytes), None) {
        Ok(mut r) => collect(r.schema(), &mut r),
        Err(file_error) => match arrow::ipc::reader::StreamReader::try_new(bytes, None) {
            Ok(mut r) => collect(r.schema(), &mut r),
            Err(_) => Err(format!("not an Arrow IPC file: {file_error}")),
        },
    }
}
