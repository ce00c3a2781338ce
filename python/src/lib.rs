//! `hydrogas._native`: the Python package's native module. Studies are planned and run by the
//! library's run driver ([`hydrogas::run::run_study`] into [`Sink::Memory`]), with the GIL
//! released and Ctrl-C stopping the run; result rows come back as a `pyarrow.Table` through
//! the Arrow C data interface (no copy), and tables go in the same way. `hydrogas/__init__.py`
//! is the documented interface.

mod arrow_ffi;

use arrow::compute::concat_batches;
use arrow::datatypes::SchemaRef;
use arrow::record_batch::RecordBatch;
use clap::ValueEnum;
use hydrogas::analysis::fronts::{fronts, Query};
use hydrogas::analysis::pareto::Objective;
use hydrogas::analysis::summary::Robust;
use hydrogas::engine::Precision;
use hydrogas::error::Error;
use hydrogas::output::file::Format;
use hydrogas::run::{run_study, Backend, Observer, Progress, RunOptions, Sink, Stop};
use hydrogas::study::plan::Plan;
use hydrogas::study::points::{Points, PointsSource};
use hydrogas::study::Study;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pyo3::create_exception!(
    hydrogas._native,
    InputError,
    PyValueError,
    "Bad input: a study, a points table or an argument; the message names the file or argument, the key and what was expected."
);
pyo3::create_exception!(
    hydrogas._native,
    RunError,
    PyRuntimeError,
    "The work failed: an engine, or reading or writing a file."
);

/// The Python exception of a library error, with the same message as the command line's.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Argument { name, message } => {
            InputError::new_err(format!("argument `{name}`: {message}"))
        }
        Error::Input { .. } => InputError::new_err(e.to_string()),
        Error::Run(m) => RunError::new_err(m),
        Error::Interrupted { name, .. } => PyKeyboardInterrupt::new_err(name),
    }
}

fn argument(name: &'static str, message: String) -> PyErr {
    py_err(Error::Argument { name, message })
}

/// An error reading the table of argument `name`: the input's own (a `TypeError` or
/// `ValueError` of the import) as an [`InputError`] naming the argument, anything else (a
/// `KeyboardInterrupt` in the producer, a `MemoryError`) as it is.
fn input(name: &'static str, e: PyErr) -> PyErr {
    Python::attach(|py| {
        if e.is_instance_of::<pyo3::exceptions::PyTypeError>(py)
            || e.is_instance_of::<PyValueError>(py)
        {
            let err = argument(name, e.value(py).to_string());
            err.set_cause(py, Some(e));
            err
        } else {
            e
        }
    })
}

/// A value of a clap enumeration by its name, or an error listing the names.
fn choice<T: ValueEnum>(name: &'static str, value: &str) -> PyResult<T> {
    T::from_str(value, false).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| {
                v.to_possible_value()
                    .map(|p| format!("\"{}\"", p.get_name()))
            })
            .collect();
        argument(
            name,
            format!("expected one of {}, got \"{value}\"", names.join(", ")),
        )
    })
}

/// The study a call names: `kind` "path" (a file), "toml" (its text) or "json" (a dict's JSON).
/// A study given as text resolves the files it names from the working directory.
fn load_study(kind: &str, value: &str) -> Result<Study, Error> {
    match kind {
        "path" => Study::load(Path::new(value)),
        "toml" => Study::parse(Path::new("<study text>"), value.to_string()),
        "json" => {
            let name = Path::new("<study dict>");
            let tree: toml::Value = serde_json::from_str(value).map_err(|e| {
                Error::input(
                    name,
                    format!(
                        "expected a dict of study tables (strings, numbers, lists, dicts): {e}"
                    ),
                )
            })?;
            let text = toml::to_string(&tree)
                .map_err(|e| Error::input(name, format!("not a table of study keys: {e}")))?;
            Study::parse(name, text)
        }
        other => Err(Error::Run(format!("unknown study kind `{other}`"))),
    }
}

/// The plan of a study with the design points of `points` (any Arrow table) when given;
/// planning runs with the GIL released.
fn plan_of(
    py: Python<'_>,
    kind: &str,
    study: &str,
    points: Option<&Bound<'_, PyAny>>,
) -> PyResult<Plan> {
    let mut study = load_study(kind, study).map_err(py_err)?;
    if let Some(table) = points {
        let max_rows = study.limits.max_designs;
        let (schema, batches) =
            arrow_ffi::import_table(table, max_rows as usize).map_err(|e| input("points", e))?;
        let p = Points::from_batches("the points table", &schema, &batches, &study.limits)
            .map_err(|m| argument("points", m))?;
        study = study
            .with_points(PointsSource::Table(Arc::new(p)), "argument `points`")
            .map_err(py_err)?;
    }
    py.detach(|| Plan::new(study)).map_err(py_err)
}

/// The study's plan as JSON (`hydrogas.check` parses it into a dict).
#[pyfunction]
#[pyo3(signature = (kind, study, points = None))]
fn check(
    py: Python<'_>,
    kind: &str,
    study: &str,
    points: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let plan = plan_of(py, kind, study, points)?;
    Ok(hydrogas::study::facts::facts(&plan).to_string())
}

/// What the run tells the waiting Python thread: its latest progress and its messages.
#[derive(Default)]
struct Shared {
    progress: Mutex<Option<Progress>>,
    /// (is a warning, text), in order.
    messages: Mutex<Vec<(bool, String)>>,
}

/// The run's observer: keeps progress and messages for the Python thread, and stops once the
/// Python thread has seen Ctrl-C (`cancel`).
struct PyObserver<'a> {
    shared: &'a Shared,
    cancel: &'a AtomicBool,
}

impl Observer for PyObserver<'_> {
    fn note(&self, text: &str) {
        self.shared
            .messages
            .lock()
            .unwrap()
            .push((false, text.into()));
    }
    fn warning(&self, text: &str) {
        self.shared
            .messages
            .lock()
            .unwrap()
            .push((true, text.into()));
    }
    fn progress(&self, p: &Progress) {
        *self.shared.progress.lock().unwrap() = Some(*p);
    }
    fn stop(&self) -> Option<Stop> {
        self.cancel.load(Ordering::Relaxed).then_some(Stop {
            name: "SIGINT",
            signal: 2,
        })
    }
}

/// Writes what the run reported since the last call: notes and progress to `sys.stderr` (what a
/// notebook shows) when `show`, warnings through `warnings.warn` always.
fn report(py: Python<'_>, shared: &Shared, show: bool, shown: &mut Option<u64>) -> PyResult<()> {
    let messages = std::mem::take(&mut *shared.messages.lock().unwrap());
    let stderr = py.import("sys")?.getattr("stderr")?;
    for (warning, text) in messages {
        if warning {
            py.import("warnings")?
                .call_method1("warn", (format!("hydrogas: {text}"),))?;
        } else if show {
            stderr.call_method1("write", (format!("hydrogas: {text}\n"),))?;
        }
    }
    let progress = *shared.progress.lock().unwrap();
    if let (true, Some(p)) = (show, progress) {
        if *shown != Some(p.run_steps) {
            *shown = Some(p.run_steps);
            let rate = p.done as f64 / p.elapsed_s.max(1e-9);
            let left = if p.left_s().is_finite() {
                format!("{:.0} s left", p.left_s())
            } else {
                "time left unknown".into()
            };
            let end = if p.done >= p.total { "\n" } else { "" };
            stderr.call_method1(
                "write",
                (format!(
                    "\rhydrogas: {}/{} runs ({:.1} % of the run-steps), {rate:.1} runs/s, {left}   {end}",
                    p.done,
                    p.total,
                    100.0 * p.fraction()
                ),),
            )?;
            stderr.call_method0("flush")?;
        }
    }
    Ok(())
}

/// Runs a study and returns its rows as a `pyarrow.Table`: the record batches, schema and
/// metadata of the Arrow file `hydrogas run` writes for the same study and engine.
#[pyfunction]
#[pyo3(signature = (kind, study, points = None, backend = "auto", precision = "f32", threads = None, batch_runs = None, progress = true))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    kind: &str,
    study: &str,
    points: Option<&Bound<'py, PyAny>>,
    backend: &str,
    precision: &str,
    threads: Option<usize>,
    batch_runs: Option<u64>,
    progress: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let options = RunOptions {
        backend: choice::<Backend>("backend", backend)?,
        precision: choice::<Precision>("precision", precision)?,
        threads,
        batch_runs,
        format: Format::Arrow,
        progress_every_s: 0.0,
        quiet: !progress,
    };
    let plan = plan_of(py, kind, study, points)?;
    let shared = Shared::default();
    let mut shown = None;
    let mut last = Instant::now();
    let summary = arrow_ffi::run_interruptibly_with_ticks(
        py,
        arrow_ffi::DEFAULT_TICK,
        |cancel| {
            let observer = PyObserver {
                shared: &shared,
                cancel,
            };
            run_study(&plan, &options, &Sink::Memory, &observer)
        },
        |py| {
            if last.elapsed() < Duration::from_millis(500) {
                return Ok(());
            }
            last = Instant::now();
            report(py, &shared, progress, &mut shown)
        },
    );
    report(py, &shared, progress, &mut shown)?;
    let summary = summary?.map_err(py_err)?;
    if let Some(stop) = summary.stopped {
        return Err(PyKeyboardInterrupt::new_err(stop.name));
    }
    let (schema, batches) = summary
        .table
        .ok_or_else(|| RunError::new_err("the run returned no rows"))?;
    arrow_ffi::export_table(py, schema, batches)
}

/// Every row of an Arrow table in one record batch with plain `Utf8` strings (what the
/// analysis functions read); at most [`hydrogas::study::limits::MAX_RUNS`] rows.
fn one_batch(name: &'static str, table: &Bound<'_, PyAny>) -> PyResult<RecordBatch> {
    let (schema, batches) =
        arrow_ffi::import_table(table, hydrogas::study::limits::MAX_RUNS as usize)
            .map_err(|e| input(name, e))?;
    let schema: SchemaRef = arrow_ffi::normalised_schema(&schema);
    let batches = batches
        .iter()
        .map(arrow_ffi::normalise)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| argument(name, e.to_string()))?;
    concat_batches(&schema, &batches).map_err(|e| argument(name, e.to_string()))
}

/// Pareto fronts of a result table: the rows (or, with `robust`, the designs) with
/// `pareto_rank`, `crowding_distance` and `knee`, each group's front in the metadata
/// (`hydrogas.fronts`, JSON).
#[pyfunction]
#[pyo3(signature = (table, minimize, maximize, filter = None, by = None, robust = None, reference = None))]
#[allow(clippy::too_many_arguments)]
fn pareto<'py>(
    py: Python<'py>,
    table: &Bound<'py, PyAny>,
    minimize: Vec<String>,
    maximize: Vec<String>,
    filter: Option<String>,
    by: Option<String>,
    robust: Option<String>,
    reference: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let table = one_batch("table", table)?;
    let query = Query {
        objectives: Objective::from_args(&minimize, &maximize),
        filter,
        by,
        robust: robust.map(|r| choice::<Robust>("robust", &r)).transpose()?,
        reference,
    };
    let (ranked, groups) = py
        .detach(|| {
            let f = fronts(table, &query)?;
            let groups: Vec<serde_json::Value> = f
                .analysis
                .groups
                .iter()
                .map(|g| {
                    serde_json::json!({
                        "group": f.by.first().map(|b| hydrogas::analysis::summary::cell(
                            f.table.column_by_name(b).expect("a by column"),
                            g.first_row,
                        )),
                        "rows": g.rows,
                        "ranked": g.ranked,
                        "front": g.front,
                        "hypervolume": g.hypervolume,
                        "reference": g.reference,
                        "knee_row": g.knee_row,
                    })
                })
                .collect();
            Ok::<_, Error>((f.ranked()?, groups))
        })
        .map_err(py_err)?;
    let mut metadata = ranked.schema().metadata().clone();
    metadata.insert(
        "hydrogas.fronts".into(),
        serde_json::Value::from(groups).to_string(),
    );
    let schema = Arc::new(ranked.schema().as_ref().clone().with_metadata(metadata));
    let ranked = ranked
        .with_schema(schema.clone())
        .map_err(|e| RunError::new_err(e.to_string()))?;
    arrow_ffi::export_table(py, schema, vec![ranked])
}

/// Robustness statistics of every metric per group of a result table (`hydrogas summarize`).
#[pyfunction]
fn summarize<'py>(
    py: Python<'py>,
    table: &Bound<'py, PyAny>,
    by: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let table = one_batch("table", table)?;
    let summary = py
        .detach(|| hydrogas::analysis::summary::summarize(&table, &by))
        .map_err(py_err)?;
    arrow_ffi::export_table(py, summary.schema(), vec![summary])
}

/// The time histories of one run of a study (`hydrogas trace`).
#[pyfunction]
#[pyo3(signature = (kind, study, run, every = 1, points = None))]
fn trace<'py>(
    py: Python<'py>,
    kind: &str,
    study: &str,
    run: u64,
    every: u32,
    points: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let plan = plan_of(py, kind, study, points)?;
    let t = py
        .detach(|| hydrogas::trace::trace(&plan, run, every))
        .map_err(py_err)?;
    arrow_ffi::export_table(py, t.batch.schema(), vec![t.batch])
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(pareto, m)?)?;
    m.add_function(wrap_pyfunction!(summarize, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("RunError", m.py().get_type::<RunError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
