//! Arrow IPC (Feather v2) output: one row per run — ids, each varied parameter under its dotted
//! path, `speed_kmh`, `status`, then the metrics (null unless `status` is `ok`). The schema's
//! metadata carries the tool version, the study text, the resolved base parameters as JSON, the
//! engine, precision and seed. Files are written under a temporary name and renamed when complete.

use crate::engine::RunResult;
use crate::error::{Error, Result};
use crate::metrics::FLOAT_METRICS;
use crate::study::plan::{DesignState, Plan};
use arrow::array::{ArrayRef, Float64Array, StringArray, UInt32Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::ipc::writer::FileWriter;
use arrow::record_batch::RecordBatch;
use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Value;

/// Who computed the results, for the metadata.
#[derive(Clone, Debug)]
pub struct Provenance {
    pub backend: String,
    pub adapter: String,
    pub precision: String,
}

fn axis_column(values: &[Value], index: impl Iterator<Item = usize>, numeric: bool) -> ArrayRef {
    if numeric {
        let num = |v: &Value| {
            v.as_float()
                .or(v.as_integer().map(|i| i as f64))
                .unwrap_or(f64::NAN)
        };
        Arc::new(Float64Array::from_iter_values(
            index.map(|i| num(&values[i])),
        ))
    } else {
        Arc::new(StringArray::from_iter_values(
            index.map(|i| values[i].as_str().unwrap_or_default().to_string()),
        ))
    }
}

/// The schema of a plan's result rows, with its metadata.
pub fn schema(plan: &Plan, provenance: &Provenance) -> Result<Arc<Schema>> {
    let mut fields = vec![
        Field::new("run_id", DataType::UInt64, false),
        Field::new("design_id", DataType::UInt64, false),
        Field::new("terrain_id", DataType::UInt64, false),
    ];
    for axis in plan.design_axes.iter().chain(&plan.terrain_axes) {
        let t = if axis.is_numeric() {
            DataType::Float64
        } else {
            DataType::Utf8
        };
        fields.push(Field::new(axis.name.clone(), t, false));
    }
    fields.push(Field::new("speed_kmh", DataType::Float64, false));
    fields.push(Field::new("status", DataType::Utf8, false));
    fields.push(Field::new("static_travel_m", DataType::Float64, true));
    fields.push(Field::new("steps", DataType::UInt32, false));
    for name in FLOAT_METRICS {
        fields.push(Field::new(name, DataType::Float64, true));
    }
    fields.push(Field::new("stop_contacts", DataType::UInt32, true));
    let base_json =
        serde_json::to_string(&plan.study.base).map_err(|e| Error::Run(e.to_string()))?;
    let metadata = HashMap::from([
        (
            "hydrogas.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("hydrogas.study".to_string(), plan.study.text.clone()),
        (
            "hydrogas.study_name".to_string(),
            plan.study.info.name.clone(),
        ),
        ("hydrogas.base_parameters".to_string(), base_json),
        ("hydrogas.backend".to_string(), provenance.backend.clone()),
        ("hydrogas.adapter".to_string(), provenance.adapter.clone()),
        (
            "hydrogas.precision".to_string(),
            provenance.precision.clone(),
        ),
        (
            "hydrogas.seed".to_string(),
            plan.study.info.seed.to_string(),
        ),
        ("hydrogas.model".to_string(), "quarter-car".to_string()),
    ]);
    Ok(Arc::new(Schema::new(fields).with_metadata(metadata)))
}

/// The record batch of runs `first_run ..` given their results.
pub fn record_batch(
    plan: &Plan,
    schema: &Arc<Schema>,
    first_run: u64,
    results: &[RunResult],
) -> Result<RecordBatch> {
    let ids: Vec<_> = (0..results.len() as u64)
        .map(|i| plan.run_index(first_run + i))
        .collect();
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(ids.iter().map(|r| r.run_id))),
        Arc::new(UInt64Array::from_iter_values(
            ids.iter().map(|r| r.design_id),
        )),
        Arc::new(UInt64Array::from_iter_values(
            ids.iter().map(|r| r.terrain_id),
        )),
    ];
    for (a, axis) in plan.design_axes.iter().enumerate() {
        let idx = ids
            .iter()
            .map(|r| plan.designs[r.design_id as usize].axis_index[a]);
        cols.push(axis_column(&axis.values, idx, axis.is_numeric()));
    }
    for (a, axis) in plan.terrain_axes.iter().enumerate() {
        let idx = ids
            .iter()
            .map(|r| plan.terrains[r.terrain_id as usize].axis_index[a]);
        cols.push(axis_column(&axis.values, idx, axis.is_numeric()));
    }
    cols.push(Arc::new(Float64Array::from_iter_values(
        ids.iter().map(|r| plan.speeds_kmh[r.speed_index]),
    )));
    cols.push(Arc::new(StringArray::from_iter_values(
        results.iter().map(|r| r.status.as_str()),
    )));
    cols.push(Arc::new(Float64Array::from_iter(ids.iter().map(|r| {
        match &plan.designs[r.design_id as usize].state {
            DesignState::Ready(_, lin) => Some(lin.static_travel_m),
            _ => None,
        }
    }))));
    cols.push(Arc::new(UInt32Array::from_iter_values(
        results.iter().map(|r| r.steps),
    )));
    for (k, _) in FLOAT_METRICS.iter().enumerate() {
        cols.push(Arc::new(Float64Array::from_iter(
            results.iter().map(|r| r.metrics.map(|m| m.floats()[k])),
        )));
    }
    cols.push(Arc::new(UInt32Array::from_iter(
        results.iter().map(|r| r.metrics.map(|m| m.stop_contacts)),
    )));
    RecordBatch::try_new(schema.clone(), cols)
        .map_err(|e| Error::Run(format!("building the result table: {e}")))
}

/// An Arrow IPC file being written under `NAME.partial`, renamed to `NAME` by [`finish`](Self::finish).
pub struct ArrowFile {
    path: PathBuf,
    partial: PathBuf,
    writer: FileWriter<BufWriter<File>>,
}

impl ArrowFile {
    /// Creates the temporary file now, so an unwritable location fails before any simulation.
    pub fn create(path: &Path, schema: &Arc<Schema>) -> Result<ArrowFile> {
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        let partial = path.with_file_name(name);
        let file = File::create(&partial).map_err(|e| {
            Error::input(
                path,
                format!(
                    "cannot write the output file (argument `-o`): {e}; expected a writable path"
                ),
            )
        })?;
        let writer = FileWriter::try_new(BufWriter::new(file), schema)
            .map_err(|e| Error::Run(format!("{}: {e}", path.display())))?;
        Ok(ArrowFile {
            path: path.to_path_buf(),
            partial,
            writer,
        })
    }

    pub fn write(&mut self, batch: &RecordBatch) -> Result<()> {
        self.writer
            .write(batch)
            .map_err(|e| Error::Run(format!("{}: writing results: {e}", self.partial.display())))
    }

    /// Closes the file and moves it to its final name.
    pub fn finish(mut self) -> Result<()> {
        let fail = |e: String| {
            Error::Run(format!(
                "{}: finishing results: {e}",
                self.partial.display()
            ))
        };
        self.writer.finish().map_err(|e| fail(e.to_string()))?;
        let file = self.writer.into_inner().map_err(|e| fail(e.to_string()))?;
        file.into_inner()
            .map_err(|e| fail(e.to_string()))?
            .sync_all()
            .map_err(|e| fail(e.to_string()))?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| fail(e.to_string()))
    }
}

/// Reads every record batch of an Arrow IPC file (tests and analysis).
pub fn read_batches(path: &Path) -> Result<Vec<RecordBatch>> {
    let file = File::open(path).map_err(|e| Error::input(path, format!("cannot read: {e}")))?;
    let reader = arrow::ipc::reader::FileReader::try_new(file, None)
        .map_err(|e| Error::input(path, format!("not an Arrow IPC file: {e}")))?;
    reader
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| Error::input(path, e.to_string()))
}
