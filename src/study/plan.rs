//! The plan of a study: designs × terrain cases × speeds, each run a fully resolved parameter
//! set. A run's index fixes its design, terrain and speed, so shards and batches agree.

use super::limits::{self, over, Limits, Size};
use super::points::{Points, PointsSource};
use super::sample::{all_numbers, numbers_or_strings, Method, SampleSpec, Sampler};
use super::spec::{Model, ModelKind, Samples, Terrain, MAX_STATIONS};
use super::Study;
use crate::error::{Error, Result};
use crate::metrics::boundaries::BoundaryTable;
use crate::model::characteristics::Linearised;
use crate::model::hsu::NoEquilibrium;
use crate::model::vehicle::{DetailColumn, VehicleModel};
use crate::model::{with_model, ModelTask};
use crate::text::{hint, number};
use toml::Value;

/// One varied quantity and its values, named by its dotted path (the output column's name).
#[derive(Clone, Debug)]
pub struct Axis {
    pub name: String,
    pub values: Vec<Value>,
    /// Where the values come from: `variant`, `sweep`, or the sampler and the distribution.
    pub origin: String,
    /// How the values were chosen, for the output's field metadata (plots draw a grid as
    /// curves and samples as points, log-uniform ones on a log axis).
    pub kind: AxisKind,
}

/// How an axis's values were chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisKind {
    /// A grid of levels: a sweep, or a sample of `method = "grid"`.
    Sweep,
    Variant,
    Sampled,
    /// Sampled log-uniformly.
    SampledLog,
    Points,
}

impl AxisKind {
    /// The name in the output's field metadata (`hydrogas.axis`).
    pub fn as_str(self) -> &'static str {
        match self {
            AxisKind::Sweep => "sweep",
            AxisKind::Variant => "variant",
            AxisKind::Sampled => "sampled",
            AxisKind::SampledLog => "sampled log",
            AxisKind::Points => "points",
        }
    }
}

impl Axis {
    /// Whether every value is a number (Float64 column) rather than a string (Utf8 column).
    pub fn is_numeric(&self) -> bool {
        all_numbers(&self.values)
    }
}

/// What a design is before it runs.
#[derive(Clone, Debug)]
pub enum DesignState {
    /// Resolved, valid, with its static equilibrium and linearisation.
    Ready(Box<Model>, Box<Linearised>),
    /// A parameter outside its physical range (status `invalid`).
    Invalid(String),
    /// No static position inside the travel (status `no_equilibrium`).
    NoEquilibrium(String),
}

/// A design: its state and its index into each design axis' values.
#[derive(Clone, Debug)]
pub struct Design {
    pub state: DesignState,
    pub axis_index: Vec<usize>,
}

/// A terrain case: the course and its index into each terrain axis.
#[derive(Clone, Debug)]
pub struct TerrainCase {
    pub terrain: Terrain,
    pub axis_index: Vec<usize>,
}

/// Which design, terrain and speed a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunIndex {
    pub run_id: u64,
    pub design_id: u64,
    pub terrain_id: u64,
    pub speed_index: usize,
}

#[derive(Clone, Debug)]
pub struct Plan {
    pub study: Study,
    /// `variant` (when the study has `[[variant]]` cases) then the swept design paths.
    pub design_axes: Vec<Axis>,
    pub terrain_axes: Vec<Axis>,
    pub designs: Vec<Design>,
    pub terrains: Vec<TerrainCase>,
    pub speeds_kmh: Vec<f64>,
    /// Runs, steps, terrain samples and row bytes, checked against the study's `[limits]`.
    pub size: Size,
    /// The model's own result columns, after the shared ones (of the study's base).
    pub detail: Vec<DetailColumn>,
    /// The `[exposure] boundaries` table, read once.
    pub boundaries: Option<Boundaries>,
    /// The design points given as a table, read once.
    pub points: Option<std::sync::Arc<Points>>,
}

/// An exposure boundary table as the study names it, with the SHA-256 of the bytes read.
#[derive(Clone, Debug)]
pub struct Boundaries {
    pub file: String,
    pub table: BoundaryTable,
    pub sha256: String,
}

/// A design's linearisation at static by its model ([`VehicleModel::linearise`]).
struct Linearise<'a>(&'a Model);

impl ModelTask for Linearise<'_> {
    type Output = std::result::Result<Linearised, NoEquilibrium>;
    fn run<M: VehicleModel>(self) -> Self::Output {
        M::linearise(self.0)
    }
}

/// What the plan asks of its model once, given the study's base.
struct ModelFacts {
    /// Keys no sweep or variant may vary, with the reason ([`VehicleModel::FIXED_KEYS`]).
    fixed_keys: &'static [(&'static str, &'static str)],
    /// The model's own result columns ([`VehicleModel::detail_columns`]).
    detail: Vec<DetailColumn>,
    /// Bytes of one design as held, before its axis indices ([`design_bytes`]).
    design_bytes: u64,
}

/// The [`ModelFacts`] of the study's base model.
struct BaseModel<'a>(&'a Model);

impl ModelTask for BaseModel<'_> {
    type Output = ModelFacts;
    fn run<M: VehicleModel>(self) -> ModelFacts {
        ModelFacts {
            fixed_keys: M::FIXED_KEYS,
            detail: M::detail_columns(self.0),
            design_bytes: design_bytes::<M>(),
        }
    }
}

/// Keys no design may vary, whatever the model: the plan reads them from the study's base.
const STUDY_KEYS: [(&str, &str); 2] = [
    (
        "simulation.speed_kmh",
        "speeds are a run's, not a design's; sweep them as `speed_kmh` in [sweep]",
    ),
    (
        "simulation.terrain_spacing_m",
        "the profiles are built once per terrain case at the study's spacing; set it in [simulation]",
    ),
];

/// Sets `path` (dot-separated) in a serialised parameter tree. Every segment must already exist,
/// so a misspelt path is an error; integers and floats convert to the field's kind.
fn set_path(tree: &mut toml::Table, path: &str, value: &Value) -> std::result::Result<(), String> {
    let mut segments = path.split('.').peekable();
    let mut table = tree;
    while let Some(seg) = segments.next() {
        let slot = table
            .get_mut(seg)
            .ok_or_else(|| format!("`{path}` is not a parameter (no `{seg}`)"))?;
        if segments.peek().is_none() {
            *slot = match (&*slot, value) {
                (Value::Integer(_), Value::Float(f)) if f.fract() == 0.0 => {
                    Value::Integer(*f as i64)
                }
                (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
                _ => value.clone(),
            };
            return Ok(());
        }
        table = slot
            .as_table_mut()
            .ok_or_else(|| format!("`{path}`: `{seg}` is a value, not a table"))?;
    }
    Err(format!("`{path}` is empty"))
}

/// The leaves of a variant's override: `control = { law = "passive" }` (TOML's unquoted
/// dotted key `control.law`) sets `control.law` alone, not the whole `[control]` table.
fn flatten(path: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Table(t) => {
            for (k, sub) in t {
                flatten(&format!("{path}.{k}"), sub, out);
            }
        }
        _ => out.push((path.to_string(), v.clone())),
    }
}

/// `message` about `path`, which names no parameter of `base`, with the parameters (or the
/// speeds of a sweep, `speed_kmh`) it may have meant.
fn with_hint(base: &toml::Table, path: &str, message: String) -> String {
    let mut leaves = Vec::new();
    for (k, v) in base {
        flatten(k, v, &mut leaves);
    }
    let paths = leaves.iter().map(|(p, _)| p.as_str()).chain(["speed_kmh"]);
    format!("{message}{}", hint(path, paths))
}

/// Applies overrides to the base and deserialises the result strictly; a path that is not a
/// parameter is an error that suggests the parameters near it.
fn resolve(base: &toml::Table, overrides: &[(&str, &Value)]) -> std::result::Result<Model, String> {
    let mut tree = base.clone();
    for (path, value) in overrides {
        set_path(&mut tree, path, value).map_err(|m| with_hint(base, path, m))?;
    }
    Value::Table(tree)
        .try_into::<Model>()
        .map_err(|e| e.to_string().trim().to_string())
}

/// Values of one sweep entry: a list, or `{ from, to, steps }` evenly spaced (both ends
/// included), at most `max` of them (the ceiling `[limits] limit`), counted before they are made.
fn axis_values(
    key: &str,
    v: &Value,
    limit: &str,
    max: u64,
) -> std::result::Result<Vec<Value>, String> {
    let values = match v {
        Value::Array(a) => a.clone(),
        Value::Table(t) => {
            const RANGE: [&str; 3] = ["from", "to", "steps"];
            if let Some(k) = t.keys().find(|k| !RANGE.contains(&k.as_str())) {
                return Err(format!(
                    "key `sweep.\"{key}\".{k}`: expected only `from`, `to` and `steps`{}",
                    hint(k, RANGE)
                ));
            }
            let num = |k: &str| {
                t.get(k)
                    .and_then(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("key `sweep.\"{key}\".{k}`: expected a finite number"))
            };
            let (from, to) = (num("from")?, num("to")?);
            let steps = t
                .get("steps")
                .and_then(|x| x.as_integer())
                .filter(|&n| n >= 1)
                .ok_or_else(|| {
                    format!("key `sweep.\"{key}\".steps`: expected an integer of at least 1")
                })?;
            if steps as u64 > max {
                return Err(over(
                    &format!("key `sweep.\"{key}\".steps`"),
                    "the number of values",
                    steps,
                    limit,
                    max,
                ));
            }
            (0..steps)
                .map(|i| {
                    let f = if steps == 1 {
                        0.0
                    } else {
                        i as f64 / (steps - 1) as f64
                    };
                    Value::Float(from + (to - from) * f)
                })
                .collect()
        }
        _ => {
            return Err(format!(
                "key `sweep.\"{key}\"`: expected a list of values or {{ from, to, steps }}"
            ))
        }
    };
    if values.is_empty() {
        return Err(format!(
            "key `sweep.\"{key}\"`: expected at least one value"
        ));
    }
    if !numbers_or_strings(&values) {
        return Err(format!(
            "key `sweep.\"{key}\"`: expected all numbers or all strings"
        ));
    }
    Ok(values)
}

/// Why `path` cannot be one of the `what` (sampled factors, design points): a terrain or speed
/// key, or a path a sweep or a variant sets already; `None` when it can.
fn not_a_factor(
    path: &str,
    what: &str,
    variant_overrides: &[Vec<(String, Value)>],
    fixed: &[Axis],
) -> Option<String> {
    if path.starts_with("terrain.") || path == "speed_kmh" {
        return Some(format!(
            "{what} are design parameters; sweep terrain and speed in [sweep]"
        ));
    }
    (fixed.iter().any(|a| a.name == path)
        || variant_overrides
            .iter()
            .any(|ov| ov.iter().any(|(k, _)| k == path)))
    .then(|| "also set by [sweep] or a [[variant]]; set it in one place".to_string())
}

/// The sampled factors as design axes, each with one value per sample point. A factor must be
/// a design parameter set in no other place; its values are checked against the parameter's type.
fn sampled_axes(
    spec: &SampleSpec,
    base: &toml::Table,
    study: &Study,
    variant_overrides: &[Vec<(String, Value)>],
    fixed: &[Axis],
) -> std::result::Result<Vec<Axis>, String> {
    let sampler = Sampler::new(spec, study.info.seed);
    let mut axes = Vec::with_capacity(spec.factors.len());
    for (d, f) in spec.factors.iter().enumerate() {
        let key = format!("key `sample.factors.\"{}\"`", f.path);
        if let Some(why) = not_a_factor(&f.path, "sampled factors", variant_overrides, fixed) {
            return Err(format!("{key}: {why}"));
        }
        let values: Vec<Value> = (0..sampler.count())
            .map(|i| f.distribution.quantile(sampler.unit(i, d)))
            .collect();
        if let Err(m) = resolve(base, &[(&f.path, &values[0])]) {
            return Err(format!("{key}: {m}"));
        }
        axes.push(Axis {
            name: f.path.clone(),
            values,
            origin: format!("{}: {}", spec.method.as_str(), f.distribution.describe()),
            kind: if spec.method == Method::Grid {
                AxisKind::Sweep
            } else if f.distribution.is_log() {
                AxisKind::SampledLog
            } else {
                AxisKind::Sampled
            },
        });
    }
    Ok(axes)
}

/// The columns of given design points as design axes: each a design parameter set in no
/// other place, of one kind (numbers or strings) that its first value shows the parameter takes.
fn given_axes(
    points: &Points,
    base: &toml::Table,
    variant_overrides: &[Vec<(String, Value)>],
    fixed: &[Axis],
) -> std::result::Result<Vec<Axis>, String> {
    let mut axes = Vec::with_capacity(points.columns().len());
    for (path, values) in points.columns() {
        let column = format!("{}: column `{path}`", points.source());
        if let Some(why) = not_a_factor(path, "design points", variant_overrides, fixed) {
            return Err(format!("{column}: {why}"));
        }
        if let Err(m) = resolve(base, &[(path, &values[0])]) {
            // An unknown path is the column's fault; a value of the wrong kind, its row's.
            return Err(match get_path(base, path) {
                None => format!("{column}: {m}"),
                Some(_) => format!("{}: row 0, column `{path}`: {m}", points.source()),
            });
        }
        axes.push(Axis {
            name: path.clone(),
            values: values.clone(),
            origin: format!("points: {}", points.source()),
            kind: AxisKind::Points,
        });
    }
    Ok(axes)
}

/// Each path the variants set, as a design axis of one value per variant: the variant's, or
/// the base's where the variant leaves the path as it is. In the order the paths first appear.
fn variant_columns(base: &toml::Table, variant_overrides: &[Vec<(String, Value)>]) -> Vec<Axis> {
    let mut paths: Vec<&str> = Vec::new();
    for (k, _) in variant_overrides.iter().flatten() {
        if !paths.contains(&k.as_str()) {
            paths.push(k);
        }
    }
    paths
        .into_iter()
        .map(|path| {
            let base_value = get_path(base, path);
            let values = variant_overrides
                .iter()
                .map(|ov| {
                    ov.iter()
                        .find(|(k, _)| k == path)
                        .map(|(_, v)| v)
                        .or(base_value)
                        .cloned()
                        .expect("a variant's path resolved in the base")
                })
                .collect();
            Axis {
                name: path.to_string(),
                values,
                origin: "set by the variants".into(),
                kind: AxisKind::Variant,
            }
        })
        .collect()
}

/// The value at dotted `path` of a parameter tree.
pub(crate) fn get_path<'a>(tree: &'a toml::Table, path: &str) -> Option<&'a Value> {
    let mut segments = path.split('.');
    let mut value = tree.get(segments.next()?)?;
    for seg in segments {
        value = value.as_table()?.get(seg)?;
    }
    Some(value)
}

/// Reads the samples of a measured course (once per file, its path relative to the study file)
/// and checks that they cover the course.
fn read_measured(
    terrain: &mut Terrain,
    study_file: &std::path::Path,
    cache: &mut std::collections::HashMap<std::path::PathBuf, Samples>,
) -> Result<()> {
    let Terrain::Measured {
        file,
        start_m,
        length_m,
        samples,
        ..
    } = terrain
    else {
        return Ok(());
    };
    let path = study_file
        .parent()
        .unwrap_or(std::path::Path::new(""))
        .join(&*file);
    let read = match cache.get(&path) {
        Some(s) => s.clone(),
        None => {
            let s = Samples::read(&path)?;
            cache.insert(path.clone(), s.clone());
            s
        }
    };
    let span = read.span_m();
    let needed = *start_m + length_m.unwrap_or(0.0);
    if needed > span || *start_m >= span {
        return Err(Error::input(
            study_file,
            format!(
                "key `terrain.length_m`: the profile {} covers {span} m; the course needs at least {} m (terrain.start_m {start_m} + terrain.length_m {}); give a longer profile or a shorter course",
                path.display(),
                if length_m.is_some() { needed } else { *start_m },
                length_m.map_or("(all)".to_string(), |l| l.to_string()),
            ),
        ));
    }
    *samples = read;
    Ok(())
}

/// Mixed-radix decomposition of `index` over axes of the given sizes (last axis fastest).
fn digits(mut index: usize, sizes: &[usize]) -> Vec<usize> {
    let mut out = vec![0; sizes.len()];
    for (slot, &n) in out.iter_mut().zip(sizes).rev() {
        *slot = index % n;
        index /= n;
    }
    out
}

/// The key of a sweep axis (`variant` for the variants).
fn axis_key(name: &str) -> String {
    match name {
        "variant" => "variant".into(),
        "speed_kmh" => "sweep.speed_kmh".into(),
        _ => format!("sweep.\"{name}\""),
    }
}

/// The key of the factor with the most values (`study` when there is none).
fn largest(factors: &[(String, u64)]) -> &str {
    factors
        .iter()
        .max_by_key(|(_, n)| *n)
        .map_or("study", |(k, _)| k.as_str())
}

/// The product of `factors` (key, count) in checked arithmetic, or an error naming the largest
/// factor when it exceeds `max` (the ceiling `[limits] limit`).
fn product(
    factors: &[(String, u64)],
    what: &str,
    limit: &str,
    max: u64,
) -> std::result::Result<u64, String> {
    let n = factors
        .iter()
        .try_fold(1u64, |acc, (_, k)| acc.checked_mul(*k));
    if let Some(n) = n.filter(|&n| n <= max) {
        return Ok(n);
    }
    let terms: Vec<String> = factors.iter().map(|(k, n)| format!("{n} ({k})")).collect();
    Err(over(
        &format!("key `{}`", largest(factors)),
        &format!("the number of {what}, {},", terms.join(" × ")),
        n.map_or("more than 2^64".to_string(), |n| n.to_string()),
        limit,
        max,
    ))
}

/// Counts every terrain case's profile samples ([`Terrain::samples`]) into `size`, refusing a
/// profile or a total over `[limits] max_terrain_samples` (NaN and infinite counts included).
fn size_terrains(
    size: &mut Size,
    terrains: &[TerrainCase],
    spacing_m: f64,
    lim: &Limits,
) -> std::result::Result<(), String> {
    let max = lim.max_terrain_samples;
    let refuse = |what: String, n: f64| {
        over(
            "key `simulation.terrain_spacing_m` or the course's length",
            &what,
            format!("{n:.4e}"),
            "max_terrain_samples",
            max,
        )
    };
    for (t, case) in terrains.iter().enumerate() {
        let n = case.terrain.samples(spacing_m);
        if !at_most(n, max as f64) {
            return Err(refuse(
                format!(
                    "the profile of terrain case {t} ({} m: {}) at simulation.terrain_spacing_m = {spacing_m} m; its number of samples",
                    case.terrain.length_m(),
                    case.terrain.length_keys()
                ),
                n,
            ));
        }
        let total = size.terrain_samples.saturating_add(n as u64);
        if total > max {
            return Err(refuse(
                format!("the samples of the profiles of terrain cases 0 to {t}"),
                total as f64,
            ));
        }
        size.terrain_samples = total;
        size.max_profile_samples = size.max_profile_samples.max(n as u64);
    }
    Ok(())
}

/// x ≤ max, false when x is NaN.
fn at_most(x: f64, max: f64) -> bool {
    x <= max
}

/// Counts the steps of every run into `size` (the plan's order: design, terrain, speed),
/// refusing a run over `[limits] max_steps_per_run`, a run whose metrics window holds less than
/// one step, and a total over `[limits] max_run_steps`. A design with a fixed
/// `simulation.duration_s` is counted once for all its runs.
fn size_runs(
    size: &mut Size,
    designs: &[Design],
    terrains: &[TerrainCase],
    speeds_kmh: &[f64],
    lim: &Limits,
) -> std::result::Result<(), String> {
    let (mut min, mut max) = (u32::MAX, 0u32);
    let per_design = (terrains.len() * speeds_kmh.len()) as u64;
    for (d, design) in designs.iter().enumerate() {
        let DesignState::Ready(model, _) = &design.state else {
            continue;
        };
        let fixed = model.simulation.duration_s > 0.0;
        for (t, case) in terrains
            .iter()
            .enumerate()
            .take(if fixed { 1 } else { usize::MAX })
        {
            for (s, &v) in speeds_kmh
                .iter()
                .enumerate()
                .take(if fixed { 1 } else { usize::MAX })
            {
                let run = (d as u64 * terrains.len() as u64 + t as u64) * speeds_kmh.len() as u64
                    + s as u64;
                let steps = check_run(model, &case.terrain, v, run, lim)?;
                let runs = if fixed { per_design } else { 1 };
                size.run_steps = (steps as u64)
                    .checked_mul(runs)
                    .and_then(|n| size.run_steps.checked_add(n))
                    .filter(|&n| n <= lim.max_run_steps)
                    .ok_or_else(|| {
                        over(
                            "key `simulation.dt_s` or the runs' length",
                            &format!("the run-steps of runs 0 to {}", run + runs - 1),
                            format!("more than {}", lim.max_run_steps),
                            "max_run_steps",
                            lim.max_run_steps,
                        )
                    })?;
                (min, max) = (min.min(steps), max.max(steps));
            }
        }
    }
    (size.min_steps, size.max_steps) = if max > 0 { (min, max) } else { (0, 0) };
    Ok(())
}

/// The steps of run `run` (design `model` over `terrain` at `speed_kmh`), refused over
/// `[limits] max_steps_per_run` or with a metrics window of less than one step.
fn check_run(
    model: &Model,
    terrain: &Terrain,
    speed_kmh: f64,
    run: u64,
    lim: &Limits,
) -> std::result::Result<u32, String> {
    let sim = &model.simulation;
    let duration_s = run_duration_s(model, terrain, speed_kmh);
    // Called on every run of the plan: the explanation is built only for an error.
    let how = || {
        if sim.duration_s > 0.0 {
            format!("simulation.duration_s = {} s", number(duration_s))
        } else {
            format!(
                "simulation.duration_s = 0: the time to cross the {} m course ({}) at speed_kmh = {}",
                number(terrain.length_m()),
                terrain.length_keys(),
                number(speed_kmh)
            )
        }
    };
    let steps = run_steps_f64(model, terrain, speed_kmh);
    if !at_most(steps, lim.max_steps_per_run as f64) {
        return Err(over(
            if sim.duration_s > 0.0 {
                "keys `simulation.duration_s` and `simulation.dt_s`"
            } else {
                "keys `speed_kmh`, `simulation.dt_s` and the course's length"
            },
            &format!(
                "run {run} lasts {} s ({}) in steps of simulation.dt_s = {} s; its number of steps",
                number(duration_s),
                how(),
                number(sim.dt_s)
            ),
            format!("{steps:.4e}"),
            "max_steps_per_run",
            lim.max_steps_per_run,
        ));
    }
    if !at_most(sim.dt_s, duration_s - sim.metrics_from_s) {
        return Err(format!(
            "keys `simulation.metrics_from_s` and `simulation.duration_s`: the metrics window of run {run} is empty: the run lasts {} s ({}) and metrics start at simulation.metrics_from_s = {} s, which leaves less than one step of {} s; expected metrics_from_s at most the run's duration less one step",
            number(duration_s),
            how(),
            number(sim.metrics_from_s),
            number(sim.dt_s)
        ));
    }
    Ok(steps as u32)
}

/// Refuses a plan whose estimated memory on the engine that holds most exceeds
/// `[limits] max_memory_bytes`.
fn check_memory(size: &Size, design_axes: u64, lim: &Limits) -> std::result::Result<(), String> {
    let m = size.largest_memory(design_axes);
    if m.total() <= lim.max_memory_bytes {
        return Ok(());
    }
    Err(over(
        "the study's size",
        &format!(
            "the estimated memory of a run ({} designs: {}, profiles: {}, batches: {}, process: {})",
            size.designs,
            limits::bytes_label(m.designs),
            limits::bytes_label(m.profiles),
            limits::bytes_label(m.batches),
            limits::bytes_label(m.process)
        ),
        format!("{} B", m.total()),
        "max_memory_bytes",
        lim.max_memory_bytes,
    ))
}

/// Simulated duration of a run: `simulation.duration_s`, or the time to cross the course.
fn run_duration_s(model: &Model, terrain: &Terrain, speed_kmh: f64) -> f64 {
    if model.simulation.duration_s > 0.0 {
        model.simulation.duration_s
    } else {
        terrain.length_m() / (speed_kmh / 3.6)
    }
}

/// RK4 steps of a run, ceil(duration / dt), in f64 (inf or NaN for a degenerate run).
fn run_steps_f64(model: &Model, terrain: &Terrain, speed_kmh: f64) -> f64 {
    (run_duration_s(model, terrain, speed_kmh) / model.simulation.dt_s).ceil()
}

impl Plan {
    pub fn new(study: Study) -> Result<Plan> {
        let file = study.path.clone();
        let bad = |m: String| Error::input(&file, m);
        let base = match Value::try_from(&study.base).map_err(|e| bad(e.to_string()))? {
            Value::Table(t) => t,
            _ => unreachable!("a struct serialises to a table"),
        };
        let mut design_axes = Vec::new();
        let mut terrain_axes = Vec::new();
        let mut speeds_kmh = vec![study.base.simulation.speed_kmh];
        let mut variant_overrides: Vec<Vec<(String, Value)>> = Vec::new();
        if !study.variants.is_empty() {
            let mut names = Vec::new();
            for (i, t) in study.variants.iter().enumerate() {
                let name = t.get("name").and_then(|n| n.as_str()).ok_or_else(|| {
                    bad(format!(
                        "key `variant[{i}].name`: expected the variant's name (a string)"
                    ))
                })?;
                let mut ov = Vec::new();
                let mut leaves = Vec::new();
                for (k, v) in t.iter().filter(|(k, _)| k.as_str() != "name") {
                    flatten(k, v, &mut leaves);
                }
                for (k, v) in &leaves {
                    if k.starts_with("terrain.") || k == "speed_kmh" {
                        return Err(bad(format!(
                            "key `variant[{i}].\"{k}\"`: variants set design parameters; sweep terrain and speed in [sweep]"
                        )));
                    }
                    if let Err(m) = resolve(&base, &[(k, v)]) {
                        return Err(bad(format!("key `variant[{i}].\"{k}\"`: {m}")));
                    }
                    ov.push((k.clone(), v.clone()));
                }
                names.push(Value::String(name.to_string()));
                variant_overrides.push(ov);
            }
            design_axes.push(Axis {
                name: "variant".into(),
                values: names,
                origin: "variant".into(),
                kind: AxisKind::Variant,
            });
        }
        let lim = study.limits.clone();
        for (key, v) in &study.sweep {
            let (limit, max) = if key == "speed_kmh" {
                ("max_runs", lim.max_runs)
            } else if key.starts_with("terrain.") {
                ("max_terrains", lim.max_terrains)
            } else {
                ("max_designs", lim.max_designs)
            };
            let values = axis_values(key, v, limit, max).map_err(bad)?;
            if key == "speed_kmh" {
                speeds_kmh = values
                    .iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect::<Option<Vec<f64>>>()
                    .filter(|s| s.iter().all(|&x| x > 0.0 && x.is_finite()))
                    .ok_or_else(|| {
                        bad("key `sweep.speed_kmh`: expected positive speeds in km/h".into())
                    })?;
                continue;
            }
            if key == "simulation.speed_kmh" {
                return Err(bad(
                    "key `sweep.\"simulation.speed_kmh\"`: sweep speeds as `speed_kmh`".into(),
                ));
            }
            if variant_overrides
                .iter()
                .any(|ov| ov.iter().any(|(k, _)| k == key))
            {
                return Err(bad(format!(
                    "key `sweep.\"{key}\"`: also set by a [[variant]]; set it in one place"
                )));
            }
            let axis = Axis {
                name: key.clone(),
                values,
                origin: "sweep".into(),
                kind: AxisKind::Sweep,
            };
            if key.starts_with("terrain.") {
                terrain_axes.push(axis);
            } else {
                design_axes.push(axis);
            }
        }
        let model_kind = study.info.model;
        let facts = with_model(model_kind, BaseModel(&study.base));
        let points = match &study.points {
            None => None,
            Some(PointsSource::Table(p)) if p.rows() as u64 > lim.max_designs => {
                return Err(bad(over(
                    p.source(),
                    "the number of rows (designs)",
                    p.rows(),
                    "max_designs",
                    lim.max_designs,
                )))
            }
            Some(PointsSource::Table(p)) => Some(p.clone()),
            Some(PointsSource::File { named, path, key }) => {
                Some(std::sync::Arc::new(Points::read(path, named, key, &lim)?))
            }
        };
        let point_paths: Vec<&str> = points
            .iter()
            .flat_map(|p| p.columns().iter().map(|(k, _)| k.as_str()))
            .collect();
        for &(fixed, why) in facts.fixed_keys.iter().chain(&STUDY_KEYS) {
            if let Some(p) = points.as_ref().filter(|_| point_paths.contains(&fixed)) {
                return Err(bad(format!("{}: column `{fixed}`: {why}", p.source())));
            }
            if design_axes.iter().any(|a| a.name == fixed)
                || variant_overrides
                    .iter()
                    .any(|ov| ov.iter().any(|(k, _)| k == fixed))
                || study
                    .sample
                    .as_ref()
                    .is_some_and(|s| s.factors.iter().any(|f| f.path == fixed))
            {
                return Err(bad(format!("key `{fixed}`: {why}")));
            }
        }
        let has_variants = !variant_overrides.is_empty();
        // Mixed-radix digits of a design: one per variant/sweep axis, then one shared by
        // every sampled factor or points column (the point's index).
        let mut sizes: Vec<usize> = design_axes.iter().map(|a| a.values.len()).collect();
        // The counts, from the axes' lengths, before any design, sample or case is made.
        let mut design_factors: Vec<(String, u64)> = design_axes
            .iter()
            .map(|a| (axis_key(&a.name), a.values.len() as u64))
            .collect();
        if let Some(spec) = &study.sample {
            let points = spec
                .points()
                .expect("a sample's size is checked when it is parsed");
            design_factors.push((spec.count_key().into(), points as u64));
        }
        if let Some(p) = &points {
            design_factors.push((format!("{} (rows)", p.source()), p.rows() as u64));
        }
        let terrain_factors: Vec<(String, u64)> = terrain_axes
            .iter()
            .map(|a| (axis_key(&a.name), a.values.len() as u64))
            .collect();
        let n_designs =
            product(&design_factors, "designs", "max_designs", lim.max_designs).map_err(&bad)?;
        let n_terrains = product(
            &terrain_factors,
            "terrain cases",
            "max_terrains",
            lim.max_terrains,
        )
        .map_err(&bad)?;
        let run_factors = [
            (format!("{} (designs)", largest(&design_factors)), n_designs),
            (
                format!("{} (terrain cases)", largest(&terrain_factors)),
                n_terrains,
            ),
            (axis_key("speed_kmh"), speeds_kmh.len() as u64),
        ];
        let runs = product(&run_factors, "runs", "max_runs", lim.max_runs).map_err(&bad)?;
        // Each sampled factor or points column is a design axis holding one value per point;
        // each path a variant sets is one holding one value per variant.
        let (point_columns, n_points) = match (&study.sample, &points) {
            (Some(spec), _) => (spec.factors.len(), design_factors.last().map_or(0, |f| f.1)),
            (None, Some(p)) => (p.columns().len(), p.rows() as u64),
            (None, None) => (0, 0),
        };
        let variant_columns = variant_columns(&base, &variant_overrides);
        let n_axes = design_axes.len() + variant_columns.len() + point_columns;
        let mut size = Size {
            designs: n_designs,
            terrains: n_terrains,
            speeds: speeds_kmh.len() as u64,
            runs,
            axis_values: design_axes
                .iter()
                .map(|a| a.values.len() as u64)
                .sum::<u64>()
                + (variant_columns.len() * variant_overrides.len()) as u64
                + point_columns as u64 * n_points,
            row_bytes: limits::row_bytes(
                n_axes,
                terrain_axes.len(),
                &facts.detail,
                study.exposure.bands_on(),
            ) + 8 * match study.info.model {
                // The rows' `static_travel_m_per_station`.
                ModelKind::InPlane => study.base.in_plane.station_positions_m.len() as u64,
                ModelKind::QuarterCar => 0,
            },
            design_bytes: facts.design_bytes,
            ..Size::default()
        };
        check_memory(&size, n_axes as u64, &lim).map_err(&bad)?;
        // Each swept value resolves on its own, once the counts are known to be bounded.
        for axis in design_axes.iter().chain(&terrain_axes) {
            for x in axis.values.iter().filter(|_| axis.kind == AxisKind::Sweep) {
                if let Err(m) = resolve(&base, &[(&axis.name, x)]) {
                    return Err(bad(format!("key `sweep.\"{}\"`: {m}", axis.name)));
                }
            }
        }
        // The digit each design axis reads: its own, the variant's for the variants' columns,
        // and the point's for the sampled or given columns.
        let mut digit_of: Vec<usize> = (0..design_axes.len()).collect();
        let n_variant_columns = variant_columns.len();
        if has_variants {
            digit_of.splice(1..1, std::iter::repeat_n(0, n_variant_columns));
            design_axes.splice(1..1, variant_columns);
        }
        let point_axes = match (&study.sample, &points) {
            (Some(spec), _) => {
                sampled_axes(spec, &base, &study, &variant_overrides, &design_axes).map_err(&bad)?
            }
            (None, Some(p)) => {
                given_axes(p, &base, &variant_overrides, &design_axes).map_err(&bad)?
            }
            (None, None) => Vec::new(),
        };
        if let Some(first) = point_axes.first() {
            sizes.push(first.values.len());
            digit_of.extend(std::iter::repeat_n(sizes.len() - 1, point_axes.len()));
            design_axes.extend(point_axes);
        }
        let is_variant_column = |a: usize| has_variants && (1..=n_variant_columns).contains(&a);
        let n_designs = n_designs as usize;
        let given = study
            .sample
            .as_ref()
            .is_some_and(|s| s.method == Method::Given);
        let mut designs = Vec::with_capacity(n_designs);
        for d in 0..n_designs {
            let digit = digits(d, &sizes);
            let axis_index: Vec<usize> = digit_of.iter().map(|&k| digit[k]).collect();
            let mut ov: Vec<(&str, &Value)> = Vec::new();
            for (a, (axis, &i)) in design_axes.iter().zip(&axis_index).enumerate() {
                if has_variants && a == 0 {
                    ov.extend(variant_overrides[i].iter().map(|(k, v)| (k.as_str(), v)));
                } else if !is_variant_column(a) {
                    ov.push((axis.name.as_str(), &axis.values[i]));
                }
            }
            // A points row's design names its row and column in errors.
            let row = points
                .as_ref()
                .map(|p| (p, *digit.last().expect("a points digit")));
            let model = resolve(&base, &ov).map_err(|m| match row {
                // The column whose value of this row does not resolve on its own.
                Some((p, r)) => match p
                    .columns()
                    .iter()
                    .find(|(k, v)| resolve(&base, &[(k, &v[r])]).is_err())
                {
                    Some((k, _)) => bad(format!("{}: row {r}, column `{k}`: {m}", p.source())),
                    None => bad(format!("{}: row {r}: {m}", p.source())),
                },
                None => bad(m),
            })?;
            let which = match row {
                Some((p, r)) => format!(", {} row {r}", p.source()),
                None if n_designs > 1 => format!(", design {d}"),
                None => String::new(),
            };
            // The rows hold one value per station of the base (fixed-size lists): a design with
            // another number of stations could not be written.
            let stations = study.base.in_plane.station_positions_m.len();
            if model_kind == ModelKind::InPlane
                && model.in_plane.station_positions_m.len() != stations
            {
                return Err(bad(format!(
                    "key `in_plane.station_positions_m`: the result rows hold one value per station of the study's base, {stations}{which}; expected {stations} positions, got {}",
                    model.in_plane.station_positions_m.len()
                )));
            }
            let state = match super::validate_model(&model) {
                // A given value out of its range is the points' error; a design a variant or a
                // sweep puts out of range is `invalid`, as it is without points.
                Err(e) => match row {
                    Some((p, r)) if point_paths.contains(&e.key.as_str()) => {
                        return Err(bad(format!(
                            "{}: row {r}, column `{}`: expected {}, got {}",
                            p.source(),
                            e.key,
                            e.expected,
                            e.got
                        )))
                    }
                    _ => DesignState::Invalid(e.to_string()),
                },
                Ok(()) => match with_model(model_kind, Linearise(&model)) {
                    Err(e) => DesignState::NoEquilibrium(e.0),
                    Ok(lin) if given && model.simulation.dt_s > lin.max_stable_dt_s => {
                        // A program's point (an optimiser's child) is one design, not the
                        // study: it cannot run, as a design outside its range cannot.
                        DesignState::Invalid(format!(
                            "simulation.dt_s = {} is above the stable step of this design, {:.3e} s (2.8/ω of the stiffest mode)",
                            model.simulation.dt_s, lin.max_stable_dt_s
                        ))
                    }
                    Ok(lin) => {
                        if model.simulation.dt_s > lin.max_stable_dt_s {
                            return Err(bad(format!(
                                "key `simulation.dt_s`: expected a step of at most {:.3e} s (2.8/ω of the stiffest mode{which}), got {}",
                                lin.max_stable_dt_s,
                                model.simulation.dt_s
                            )));
                        }
                        let max_band_dt_s = crate::metrics::bands::max_band_dt_s();
                        if study.exposure.bands_on() && model.simulation.dt_s > max_band_dt_s {
                            return Err(bad(format!(
                                "key `simulation.dt_s`: the 1/3-octave bands of [exposure] (to 89.1 Hz) need a step of at most {max_band_dt_s:.3e} s{}, got {}",
                                if which.is_empty() { String::new() } else { format!(" ({})", &which[2..]) },
                                model.simulation.dt_s
                            )));
                        }
                        DesignState::Ready(Box::new(model), Box::new(lin))
                    }
                },
            };
            designs.push(Design { state, axis_index });
        }
        let tsizes: Vec<usize> = terrain_axes.iter().map(|a| a.values.len()).collect();
        let mut terrains = Vec::with_capacity(n_terrains as usize);
        let mut measured = std::collections::HashMap::new();
        for t in 0..n_terrains as usize {
            let axis_index = digits(t, &tsizes);
            let ov: Vec<(&str, &Value)> = terrain_axes
                .iter()
                .zip(&axis_index)
                .map(|(a, &i)| (a.name.as_str(), &a.values[i]))
                .collect();
            let mut terrain = resolve(&base, &ov).map_err(bad)?.terrain;
            terrain
                .validate()
                .map_err(|e| bad(format!("terrain case {t}: {e}")))?;
            read_measured(&mut terrain, &file, &mut measured)?;
            terrains.push(TerrainCase {
                terrain,
                axis_index,
            });
        }
        size_terrains(
            &mut size,
            &terrains,
            study.base.simulation.terrain_spacing_m,
            &lim,
        )
        .map_err(&bad)?;
        size_runs(&mut size, &designs, &terrains, &speeds_kmh, &lim).map_err(&bad)?;
        check_memory(&size, design_axes.len() as u64, &lim).map_err(&bad)?;
        let boundaries = match &study.exposure.boundaries {
            None => None,
            Some(name) => {
                let path = file.parent().unwrap_or(std::path::Path::new("")).join(name);
                // Errors name the study and its key, then the table and what is wrong in it.
                let (table, sha256) = BoundaryTable::read(&path)
                    .map_err(|e| bad(format!("key `exposure.boundaries`: {e}")))?;
                Some(Boundaries {
                    file: name.clone(),
                    table,
                    sha256,
                })
            }
        };
        Ok(Plan {
            points,
            boundaries,
            study,
            design_axes,
            terrain_axes,
            designs,
            terrains,
            speeds_kmh,
            size,
            detail: facts.detail,
        })
    }

    /// A finished run's metrics with the exposure its worst band permits, when the study gives
    /// a boundary table (the band-by-band rule of [`BoundaryTable::exposure`]).
    pub fn close_bands(&self, mut m: crate::metrics::Metrics) -> crate::metrics::Metrics {
        m.boundary = match (&self.boundaries, &m.bands) {
            (Some(b), Some(bands)) => Some(b.table.exposure(&bands.rms_mps2)),
            _ => None,
        };
        m
    }

    /// Refuses a plan whose designs vary anything but its `[sample.factors]` (a variant or a
    /// swept design parameter), for `what` (a sensitivity design, the optimiser) that varies
    /// the factors alone; terrain and speed axes are allowed.
    pub fn only_sampled_designs(&self, what: &str) -> Result<()> {
        let factors = self
            .study
            .sample
            .as_ref()
            .map_or(&[][..], |s| &s.factors[..]);
        match self
            .design_axes
            .iter()
            .find(|a| a.values.len() > 1 && !factors.iter().any(|f| f.path == a.name))
        {
            None => Ok(()),
            Some(axis) => Err(Error::input(
                &self.study.path,
                format!(
                    "key `{}`: {what} varies only the study's [sample.factors] (terrain and speed may be swept); make `{}` a factor or give it one value",
                    axis_key(&axis.name),
                    axis.name
                ),
            )),
        }
    }

    /// The vehicle model every run of the plan integrates.
    pub fn model(&self) -> ModelKind {
        self.study.info.model
    }

    /// The profile of terrain case `terrain_id` as the quarter-car sees it (the in-plane model
    /// bridges it over `in_plane.track_contact_length_m`): its realisation is seeded by the
    /// study seed and the case alone.
    pub fn profile<R: crate::real::Real>(&self, terrain_id: u64) -> crate::terrain::Profile<R> {
        self.terrains[terrain_id as usize].terrain.profile(
            self.study.base.simulation.terrain_spacing_m,
            crate::terrain::realisation_seed(self.study.info.seed, terrain_id),
        )
    }

    pub fn runs(&self) -> u64 {
        self.size.runs
    }

    /// run_id = (design_id · terrains + terrain_id) · speeds + speed index.
    pub fn run_index(&self, run_id: u64) -> RunIndex {
        let n_speeds = self.speeds_kmh.len() as u64;
        let n_terrains = self.terrains.len() as u64;
        RunIndex {
            run_id,
            design_id: run_id / (n_speeds * n_terrains),
            terrain_id: (run_id / n_speeds) % n_terrains,
            speed_index: (run_id % n_speeds) as usize,
        }
    }

    /// Simulated duration of a run: `simulation.duration_s`, or the time to cross the course.
    pub fn duration_s(&self, model: &Model, terrain: &Terrain, speed_kmh: f64) -> f64 {
        run_duration_s(model, terrain, speed_kmh)
    }

    /// Number of RK4 steps of a run (the plan's runs are bounded by `[limits]`; other speeds,
    /// such as a ride-limit search's, saturate at u32::MAX).
    pub fn steps(&self, model: &Model, terrain: &Terrain, speed_kmh: f64) -> u32 {
        run_steps_f64(model, terrain, speed_kmh) as u32
    }

    /// RK4 steps of run `run_id` (0 for a design that is not simulated).
    pub fn run_steps(&self, run_id: u64) -> u32 {
        let ix = self.run_index(run_id);
        match &self.designs[ix.design_id as usize].state {
            DesignState::Ready(model, _) => self.steps(
                model,
                &self.terrains[ix.terrain_id as usize].terrain,
                self.speeds_kmh[ix.speed_index],
            ),
            _ => 0,
        }
    }
}

/// Bytes per design as the plan and the engines hold it, before its axis indices (8 bytes
/// each): the model, its linearisation (with the in-plane stations' static travel, at most
/// [`MAX_STATIONS`]), and model M's run parameters in f64 (the larger precision).
pub fn design_bytes<M: VehicleModel>() -> u64 {
    let stations = if M::NAME == crate::model::in_plane::InPlane::NAME {
        MAX_STATIONS
    } else {
        0
    };
    (std::mem::size_of::<Design>()
        + std::mem::size_of::<Model>()
        + std::mem::size_of::<Linearised>()
        + 8 * stations
        + std::mem::size_of::<Option<M::Params<f64>>>()) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_that_is_not_a_parameter_suggests_the_parameters_near_it() {
        let Ok(Value::Table(base)) = Value::try_from(Model::default()) else {
            unreachable!("a struct serialises to a table")
        };
        let err = |path: &str| resolve(&base, &[(path, &Value::Float(1.0))]).unwrap_err();
        assert_eq!(
            err("suspension.prechrage_pa"),
            "`suspension.prechrage_pa` is not a parameter (no `prechrage_pa`); did you mean `suspension.precharge_pa`?"
        );
        assert_eq!(
            err("control.precharge_pa"),
            "`control.precharge_pa` is not a parameter (no `precharge_pa`); did you mean `suspension.precharge_pa`?"
        );
        assert_eq!(
            err("csky_ns_per_m"),
            "`csky_ns_per_m` is not a parameter (no `csky_ns_per_m`); did you mean `control.csky_ns_per_m`?"
        );
        assert_eq!(
            err("speed_kph"),
            "`speed_kph` is not a parameter (no `speed_kph`); did you mean `speed_kmh`?"
        );
        assert_eq!(
            err("vehicle.mass"),
            "`vehicle.mass` is not a parameter (no `mass`)"
        );
        let range: toml::Table = "from = 0\nto = 1\nstep = 2".parse().unwrap();
        assert_eq!(
            axis_values("a", &Value::Table(range), "max_designs", 9).unwrap_err(),
            "key `sweep.\"a\".step`: expected only `from`, `to` and `steps`; did you mean `steps`?"
        );
    }
}
