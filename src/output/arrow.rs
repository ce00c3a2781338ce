//! Arrow IPC (Feather v2) output: one row per run — ids, each varied parameter under its dotted
//! path, `speed_kmh`, `status`, then the metrics (null unless `status` is `ok`). The schema's
//! metadata carries the tool version, the study text, the resolved base parameters as JSON, the
//! engine, precision and seed. [`crate::output::file`] writes them as Arrow IPC or Parquet.

use crate::error::{Error, Result};
use crate::metrics::bands::{band_centre_hz, BandMetrics, BANDS};
use crate::metrics::boundaries::BoundaryExposure;
use crate::metrics::comfort::{comfort_label, COMFORT_METRICS};
use crate::metrics::FLOAT_METRICS;
use crate::model::vehicle::RunResult;
use crate::model::vehicle::{DetailColumn, DetailKind, DetailValue};
use crate::study::plan::{get_path, Axis, DesignState, Plan};
use arrow::array::{
    ArrayRef, FixedSizeListArray, Float64Array, Int64Array, StringArray, UInt32Array, UInt64Array,
};
use arrow::buffer::NullBuffer;
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use std::collections::HashMap;
use std::sync::Arc;
use toml::Value;

/// Who computed the results, for the metadata.
#[derive(Clone, Debug)]
pub struct Provenance {
    pub backend: String,
    pub adapter: String,
    pub precision: String,
}

/// The types of the plan's axis columns, design axes then terrain axes: Int64 for a parameter
/// the model holds as an integer (a terrain realisation index, a number of waves) when every
/// value is whole, Float64 for other numbers, else Utf8 (names, and a list or table a variant
/// sets).
pub fn axis_types(plan: &Plan) -> Vec<DataType> {
    let tree = match Value::try_from(&plan.study.base) {
        Ok(Value::Table(t)) => t,
        _ => toml::Table::new(),
    };
    let integer = |axis: &Axis| {
        axis.values.iter().all(|v| {
            v.as_integer().is_some()
                || v.as_float()
                    .is_some_and(|f| f.fract() == 0.0 && f.abs() < 9e15)
        }) && get_path(&tree, &axis.name).is_some_and(Value::is_integer)
    };
    plan.design_axes
        .iter()
        .chain(&plan.terrain_axes)
        .map(|axis| match axis.is_numeric() {
            false => DataType::Utf8,
            true if integer(axis) => DataType::Int64,
            true => DataType::Float64,
        })
        .collect()
}

/// The column of an axis's values picked by `index`, of type `t` ([`axis_types`]): names as
/// they are, a list or table a variant sets as its TOML text.
pub fn axis_column(values: &[Value], index: impl Iterator<Item = usize>, t: &DataType) -> ArrayRef {
    let num = |v: &Value| {
        v.as_float()
            .or(v.as_integer().map(|i| i as f64))
            .unwrap_or(f64::NAN)
    };
    match t {
        DataType::Int64 => Arc::new(Int64Array::from_iter_values(index.map(|i| {
            values[i]
                .as_integer()
                .unwrap_or_else(|| num(&values[i]) as i64)
        }))),
        DataType::Float64 => Arc::new(Float64Array::from_iter_values(
            index.map(|i| num(&values[i])),
        )),
        _ => Arc::new(StringArray::from_iter_values(index.map(|i| {
            values[i]
                .as_str()
                .map_or_else(|| values[i].to_string(), str::to_string)
        }))),
    }
}

/// The schema of a plan's result rows, with its metadata.
pub fn schema(plan: &Plan, provenance: &Provenance) -> Result<Arc<Schema>> {
    let mut fields = vec![
        Field::new("run_id", DataType::UInt64, false),
        Field::new("design_id", DataType::UInt64, false),
        Field::new("terrain_id", DataType::UInt64, false),
    ];
    let types = axis_types(plan);
    for (axis, t) in plan.design_axes.iter().chain(&plan.terrain_axes).zip(types) {
        fields.push(
            Field::new(axis.name.clone(), t, false).with_metadata(HashMap::from([(
                AXIS_KEY.to_string(),
                axis.kind.as_str().to_string(),
            )])),
        );
    }
    fields.push(Field::new("speed_kmh", DataType::Float64, false));
    fields.push(Field::new("status", DataType::Utf8, false));
    fields.push(Field::new("static_travel_m", DataType::Float64, true));
    if let Some(n) = stations(plan) {
        fields.push(Field::new(
            STATION_STATIC_TRAVEL,
            DataType::FixedSizeList(
                Arc::new(Field::new("item", DataType::Float64, false)),
                n as i32,
            ),
            true,
        ));
    }
    fields.push(Field::new("steps", DataType::UInt32, false));
    for name in FLOAT_METRICS {
        fields.push(Field::new(name, DataType::Float64, true));
    }
    fields.push(Field::new("stop_contacts", DataType::UInt32, true));
    for name in COMFORT_METRICS {
        fields.push(Field::new(name, DataType::Float64, true));
    }
    fields.push(Field::new("comfort_label", DataType::Utf8, true));
    fields.extend(exposure_fields(plan));
    fields.extend(plan.detail.iter().map(detail_field));
    let base_json =
        serde_json::to_string(&plan.study.base).map_err(|e| Error::Run(e.to_string()))?;
    let mut metadata = HashMap::from([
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
        ("hydrogas.model".to_string(), plan.model().name()),
    ]);
    if let Some(p) = &plan.points {
        // What the points are, not where they were read (the run log names the file): the
        // rows' bytes do not depend on how a path was spelled.
        metadata.insert(
            "hydrogas.points".to_string(),
            format!(
                "{} rows of {}; SHA-256 {}",
                p.rows(),
                p.columns()
                    .iter()
                    .map(|(k, _)| k.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                p.sha256()
            ),
        );
    }
    if let Some(b) = &plan.boundaries {
        metadata.insert(
            BOUNDARIES_KEY.to_string(),
            serde_json::to_string(&b.table).map_err(|e| Error::Run(e.to_string()))?,
        );
        metadata.insert(
            "hydrogas.exposure_boundaries_file".to_string(),
            b.file.clone(),
        );
    }
    Ok(Arc::new(Schema::new(fields).with_metadata(metadata)))
}

/// The in-plane rows' column of every station's static travel, front first (`static_travel_m`
/// is the front station's, the unit the design is linearised by).
pub const STATION_STATIC_TRAVEL: &str = "static_travel_m_per_station";

/// Stations of an in-plane plan (None for the quarter-car).
fn stations(plan: &Plan) -> Option<usize> {
    (plan.model() == crate::study::spec::ModelKind::InPlane)
        .then_some(plan.study.base.in_plane.station_positions_m.len())
}

/// [`STATION_STATIC_TRAVEL`] of the runs `ids`: null for a design without an equilibrium.
fn station_static_travel(
    plan: &Plan,
    ids: &[crate::study::plan::RunIndex],
    n: usize,
) -> Result<ArrayRef> {
    let mut flat = Vec::with_capacity(ids.len() * n);
    let mut valid = Vec::with_capacity(ids.len());
    for r in ids {
        match &plan.designs[r.design_id as usize].state {
            DesignState::Ready(_, lin) if lin.station_static_travel_m.len() == n => {
                flat.extend_from_slice(&lin.station_static_travel_m);
                valid.push(true);
            }
            DesignState::Ready(_, lin) => {
                return Err(Error::Run(format!(
                    "building `{STATION_STATIC_TRAVEL}`: design {} has {} stations, the study {n}",
                    r.design_id,
                    lin.station_static_travel_m.len()
                )))
            }
            _ => {
                flat.extend(std::iter::repeat_n(0.0, n));
                valid.push(false);
            }
        }
    }
    let item = Arc::new(Field::new("item", DataType::Float64, false));
    FixedSizeListArray::try_new(
        item,
        n as i32,
        Arc::new(Float64Array::from(flat)),
        Some(NullBuffer::from(valid)),
    )
    .map(|a| Arc::new(a) as ArrayRef)
    .map_err(|e| Error::Run(format!("building `{STATION_STATIC_TRAVEL}`: {e}")))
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
    // Each axis's type as the schema has it (reading it off the values would scan a sampled
    // axis's million values for every record batch).
    let typed = |field: usize| schema.field(field).data_type();
    let n_design = plan.design_axes.len();
    for (a, axis) in plan.design_axes.iter().enumerate() {
        let idx = ids
            .iter()
            .map(|r| plan.designs[r.design_id as usize].axis_index[a]);
        cols.push(axis_column(&axis.values, idx, typed(3 + a)));
    }
    for (a, axis) in plan.terrain_axes.iter().enumerate() {
        let idx = ids
            .iter()
            .map(|r| plan.terrains[r.terrain_id as usize].axis_index[a]);
        cols.push(axis_column(&axis.values, idx, typed(3 + n_design + a)));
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
    if let Some(n) = stations(plan) {
        cols.push(station_static_travel(plan, &ids, n)?);
    }
    cols.push(Arc::new(UInt32Array::from_iter_values(
        results.iter().map(|r| r.steps),
    )));
    for (k, _) in FLOAT_METRICS.iter().enumerate() {
        cols.push(Arc::new(Float64Array::from_iter(
            results
                .iter()
                .map(|r| r.metrics.as_ref().map(|m| m.floats()[k])),
        )));
    }
    cols.push(Arc::new(UInt32Array::from_iter(
        results
            .iter()
            .map(|r| r.metrics.as_ref().map(|m| m.stop_contacts)),
    )));
    for k in 0..COMFORT_METRICS.len() {
        cols.push(Arc::new(Float64Array::from_iter(
            results
                .iter()
                .map(|r| r.metrics.as_ref().map(|m| m.comfort.floats()[k])),
        )));
    }
    cols.push(Arc::new(StringArray::from_iter(results.iter().map(|r| {
        r.metrics
            .as_ref()
            .map(|m| comfort_label(m.comfort.accel_wk_rms_mps2))
    }))));
    exposure_columns(plan, results, &mut cols)?;
    detail_columns(plan, results, &mut cols)?;
    RecordBatch::try_new(schema.clone(), cols)
        .map_err(|e| Error::Run(format!("building the result table: {e}")))
}

/// Schema metadata key of the boundary table a study's runs were judged against (JSON of
/// [`BoundaryTable`]), so that `plot exposure` draws the curves the rows used.
/// A design or terrain column's field metadata: how its values were chosen
/// ([`crate::study::plan::AxisKind::as_str`]).
pub const AXIS_KEY: &str = "hydrogas.axis";

pub const BOUNDARIES_KEY: &str = "hydrogas.exposure_boundaries";

/// Field metadata key of a band list column: its bands' exact centre frequencies (JSON).
pub const BAND_CENTRES_KEY: &str = "hydrogas.band_centres_hz";

/// The seat-band list columns (with `[exposure] bands`) and the band-by-band exposure columns
/// (with `[exposure] boundaries`).
fn exposure_fields(plan: &Plan) -> Vec<Field> {
    let mut fields = Vec::new();
    if plan.study.exposure.bands_on() {
        let centres: Vec<f64> = (0..BANDS).map(band_centre_hz).collect();
        let json = serde_json::to_string(&centres).expect("numbers serialise");
        for name in BAND_COLUMNS {
            fields.push(
                Field::new(
                    name,
                    DataType::FixedSizeList(
                        Arc::new(Field::new("item", DataType::Float64, false)),
                        BANDS as i32,
                    ),
                    true,
                )
                .with_metadata(HashMap::from([(
                    BAND_CENTRES_KEY.to_string(),
                    json.clone(),
                )])),
            );
        }
    }
    if plan.boundaries.is_some() {
        for name in BOUNDARY_COLUMNS {
            fields.push(Field::new(name, DataType::Float64, true));
        }
    }
    fields
}

/// The seat's 1/3-octave rms lists, unweighted and `Wk`-weighted, band k at 10^(k/10) Hz.
pub const BAND_COLUMNS: [&str; 2] = ["seat_band_rms_mps2", "seat_band_wk_rms_mps2"];

/// The exposure the worst band permits (h; 0 above the shortest tabulated time's curve, the
/// longest tabulated time at or below its curve) and that band's centre frequency (Hz).
pub const BOUNDARY_COLUMNS: [&str; 2] = ["exposure_boundary_h", "exposure_boundary_band_hz"];

fn exposure_columns(plan: &Plan, results: &[RunResult], cols: &mut Vec<ArrayRef>) -> Result<()> {
    if plan.study.exposure.bands_on() {
        let nulls = NullBuffer::from(
            results
                .iter()
                .map(|r| r.metrics.as_ref().is_some_and(|m| m.bands.is_some()))
                .collect::<Vec<bool>>(),
        );
        let pick: [fn(&BandMetrics) -> &[f64; BANDS]; 2] = [|b| &b.rms_mps2, |b| &b.wk_rms_mps2];
        for f in pick {
            let values: Vec<f64> = results
                .iter()
                .flat_map(
                    |r| match r.metrics.as_ref().and_then(|m| m.bands.as_ref()) {
                        Some(b) => *f(b),
                        None => [0.0; BANDS],
                    },
                )
                .collect();
            let item = Arc::new(Field::new("item", DataType::Float64, false));
            cols.push(Arc::new(
                FixedSizeListArray::try_new(
                    item,
                    BANDS as i32,
                    Arc::new(Float64Array::from(values)),
                    Some(nulls.clone()),
                )
                .map_err(|e| Error::Run(format!("building the band columns: {e}")))?,
            ));
        }
    }
    if plan.boundaries.is_some() {
        let boundary = |f: fn(&BoundaryExposure) -> f64| -> ArrayRef {
            Arc::new(Float64Array::from_iter(results.iter().map(|r| {
                r.metrics.as_ref().and_then(|m| m.boundary.as_ref()).map(f)
            })))
        };
        cols.push(boundary(|b| b.permitted_h));
        cols.push(boundary(|b| b.band_hz));
    }
    Ok(())
}

/// The field of a model's detail column: Float64, or a fixed-size list of one item per unit
/// (null unless the row's status is `ok`).
fn detail_field(c: &DetailColumn) -> Field {
    let list = |t: DataType, n: usize| {
        DataType::FixedSizeList(Arc::new(Field::new("item", t, false)), n as i32)
    };
    let t = match c.kind {
        DetailKind::Float => DataType::Float64,
        DetailKind::FloatPerUnit(n) => list(DataType::Float64, n),
        DetailKind::CountPerUnit(n) => list(DataType::UInt32, n),
    };
    Field::new(c.name.clone(), t, true)
}

/// The model's detail columns ([`Plan::detail`]), from each run's detail values (null where a
/// run has none; a list's units front first, as the model gives them).
fn detail_columns(plan: &Plan, results: &[RunResult], cols: &mut Vec<ArrayRef>) -> Result<()> {
    let nulls = NullBuffer::from(
        results
            .iter()
            .map(|r| r.detail.is_some())
            .collect::<Vec<bool>>(),
    );
    let columns = plan.detail.len();
    if let Some(d) = results
        .iter()
        .flat_map(|r| &r.detail)
        .find(|d| d.len() != columns)
    {
        return Err(Error::Run(format!(
            "building the model's columns: a run gives {} values for {columns} columns",
            d.len()
        )));
    }
    for (j, c) in plan.detail.iter().enumerate() {
        let fail = |e: String| Error::Run(format!("building the column `{}`: {e}", c.name));
        let list = |values: ArrayRef, t: DataType, n: usize| -> Result<ArrayRef> {
            let item = Arc::new(Field::new("item", t, false));
            Ok(Arc::new(
                FixedSizeListArray::try_new(item, n as i32, values, Some(nulls.clone()))
                    .map_err(|e| fail(e.to_string()))?,
            ))
        };
        let mismatch = || {
            fail(format!(
                "a run's value is not of the column's kind {:?}",
                c.kind
            ))
        };
        let values = results.iter().map(|r| r.detail.as_ref().map(|d| &d[j]));
        cols.push(match c.kind {
            DetailKind::Float => Arc::new(
                values
                    .map(|v| match v {
                        None => Ok(None),
                        Some(DetailValue::Float(x)) => Ok(Some(*x)),
                        Some(_) => Err(mismatch()),
                    })
                    .collect::<Result<Float64Array>>()?,
            ),
            DetailKind::FloatPerUnit(n) => {
                let flat = units(values, n, |v| match v {
                    DetailValue::FloatPerUnit(x) => Some(x),
                    _ => None,
                })
                .ok_or_else(mismatch)?;
                list(Arc::new(Float64Array::from(flat)), DataType::Float64, n)?
            }
            DetailKind::CountPerUnit(n) => {
                let flat = units(values, n, |v| match v {
                    DetailValue::CountPerUnit(x) => Some(x),
                    _ => None,
                })
                .ok_or_else(mismatch)?;
                list(Arc::new(UInt32Array::from(flat)), DataType::UInt32, n)?
            }
        });
    }
    Ok(())
}

/// The rows' unit lists of one column end to end, `n` zeros for a row without detail values;
/// None where `pick` finds a row's value of another kind.
fn units<'a, T: Copy + Default + 'a>(
    rows: impl Iterator<Item = Option<&'a DetailValue>>,
    n: usize,
    pick: impl Fn(&'a DetailValue) -> Option<&'a Vec<T>>,
) -> Option<Vec<T>> {
    let mut flat = Vec::new();
    for row in rows {
        match row {
            None => flat.extend(std::iter::repeat_n(T::default(), n)),
            Some(v) => flat.extend_from_slice(pick(v)?),
        }
    }
    Some(flat)
}

/// `table` with the columns `before` in front of its own and `after` behind them, its schema's
/// metadata kept; `what` names the table in an error.
pub fn with_columns(
    table: &RecordBatch,
    before: Vec<(Field, ArrayRef)>,
    after: Vec<(Field, ArrayRef)>,
    what: &str,
) -> Result<RecordBatch> {
    let schema = table.schema();
    let own = schema
        .fields()
        .iter()
        .map(|f| f.as_ref().clone())
        .zip(table.columns().iter().cloned());
    let (fields, cols): (Vec<Field>, Vec<ArrayRef>) =
        before.into_iter().chain(own).chain(after).unzip();
    RecordBatch::try_new(
        Arc::new(Schema::new(fields).with_metadata(schema.metadata().clone())),
        cols,
    )
    .map_err(|e| Error::Run(format!("building {what}: {e}")))
}
