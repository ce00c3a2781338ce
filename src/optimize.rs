//! Multi-objective optimisation of a study's `[sample.factors]` by NSGA-II
//! ([`crate::analysis::nsga2`], Deb et al. 2002), each generation one engine batch
//! ([`run_study`]): the objectives are robust statistics of metrics over the study's terrain
//! cases and speeds, the constraints `--where` expressions with Deb's constrained domination.
//!
//! The variables are the factors' unit coordinates (each factor's quantile scale: linear for a
//! uniform factor, logarithmic for a log-uniform one), a choice factor's index for a choice.
//! A directory holds one optimisation: per generation its runs (`generation-NNNN.runs.arrow`, an
//! ordinary result file) and its designs (`generation-NNNN.arrow`: the summary of each design
//! over its runs with the generation, violation, rank, crowding and whether it survived), a
//! checkpoint after each generation (`checkpoint.json`, the population and the generator's
//! state, floats as their bits) and at the end the front (`front.arrow`). A resumed run starts
//! from the checkpoint and writes the same bytes as an uninterrupted one; it may ask for more
//! generations than the run it continues (nothing before a generation depends on how many
//! follow).

use crate::analysis::filter::Expr;
use crate::analysis::nsga2::{
    front_summary, initial_population, offspring, rank_and_crowding, survivors, Individual,
    Settings, Variable,
};
use crate::analysis::pareto::{minimisation_values, Objective};
use crate::analysis::summary::{is_metric, summarize, Robust};
use crate::error::{Error, Result};
use crate::output::arrow::with_columns;
use crate::output::file::ResultFile;
use crate::output::reader::read_results;
use crate::output::target::{write_atomic, Outputs, Target};
use crate::run::{run_study, Observer, RunOptions, Sink};
use crate::study::plan::Plan;
use crate::study::sample::{Distribution, Method, SampleSpec};
use crate::study::Study;
use crate::terrain::SplitMix64;
use arrow::array::{ArrayRef, AsArray, BooleanArray, Float64Array, UInt32Array};
use arrow::datatypes::{DataType, Field, UInt64Type};
use arrow::record_batch::RecordBatch;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Largest population (each generation is one batch of this many designs).
pub const MAX_POPULATION: usize = 1 << 16;
/// Most generations of one optimisation.
pub const MAX_GENERATIONS: usize = 100_000;

/// What to optimise: objectives, constraints, the robust statistic and the algorithm's size.
#[derive(Clone, Debug)]
pub struct Problem {
    pub objectives: Vec<Objective>,
    /// `--where` expressions over the design table (metrics by name, as their robust value).
    pub constraints: Vec<String>,
    pub robust: Robust,
    pub population: usize,
    pub generations: usize,
    /// Hypervolume reference point in the objectives' units (default: from generation 0).
    pub reference: Option<Vec<f64>>,
}

/// One generation's progress.
#[derive(Clone, Debug)]
pub struct Generation {
    pub generation: usize,
    /// Designs evaluated so far.
    pub evaluations: u64,
    /// Of the feasible first front, against the reference (None for more than three
    /// objectives or before a feasible design).
    pub hypervolume: Option<f64>,
    /// Members of the population's feasible first front, and feasible members.
    pub front: usize,
    pub feasible: usize,
    /// Seconds this process spent on the generation (0 for one kept from a checkpoint).
    pub wall_s: f64,
    /// Whether it was read from the checkpoint rather than run.
    pub resumed: bool,
}

/// What an optimisation left: its directory's front and the reference its hypervolumes used.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub history: Vec<Generation>,
    /// The reference point in the objectives' own units.
    pub reference: Option<Vec<f64>>,
    /// The final front's rows (a table of `generation-NNNN.arrow` rows).
    pub front: RecordBatch,
    pub front_path: PathBuf,
    /// The adapter that ran it (`cpu` or the GPU's label).
    pub adapter: String,
}

/// A population member as the checkpoint keeps it: floats as their bits, and where its row is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Member {
    x: Vec<u64>,
    objectives: Vec<u64>,
    violation: u64,
    generation: usize,
    design_id: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct HistoryRecord {
    generation: usize,
    evaluations: u64,
    hypervolume: Option<u64>,
    front: usize,
    feasible: usize,
}

/// What a checkpoint's optimisation is: a resume must ask for the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    version: String,
    study: String,
    study_sha256: String,
    objectives: Vec<(String, bool)>,
    constraints: Vec<String>,
    robust: String,
    population: usize,
    reference: Option<Vec<u64>>,
    precision: String,
    adapter: String,
    /// The files the runs read (measured profiles, a boundary table), by name, with the SHA-256
    /// of their bytes.
    inputs: std::collections::BTreeMap<String, String>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Checkpoint {
    setup: Setup,
    /// The last generation finished.
    generation: usize,
    rng: u64,
    evaluations: u64,
    /// The hypervolume reference in minimisation form (bits), once fixed.
    reference_min: Option<Vec<u64>>,
    population: Vec<Member>,
    history: Vec<HistoryRecord>,
}

const CHECKPOINT: &str = "checkpoint.json";

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn floats(v: &[u64]) -> Vec<f64> {
    v.iter().map(|&b| f64::from_bits(b)).collect()
}

/// The optimiser's variables: a factor's unit coordinate in [0, 1], or a choice's index. A
/// `simulation.*` factor is refused: the step, duration and metrics window are the same for
/// every design, and a child outside the probed points could make a run the plan refuses
/// (too many steps, an empty metrics window), which would stop the optimisation for good.
fn variables(spec: &SampleSpec, file: &Path) -> Result<Vec<Variable>> {
    if let Some(f) = spec
        .factors
        .iter()
        .find(|f| f.path.starts_with("simulation."))
    {
        return Err(Error::input(
            file,
            format!(
                "key `sample.factors.\"{}\"`: the optimiser varies design parameters; the simulation's settings are the same for every design (set it in [simulation])",
                f.path
            ),
        ));
    }
    spec.factors
        .iter()
        .map(|f| match &f.distribution {
            Distribution::Choice { values } => Ok(Variable::Choice {
                count: values.len(),
            }),
            Distribution::Normal { min: None, .. } | Distribution::Normal { max: None, .. } => {
                Err(Error::input(
                    file,
                    format!(
                        "key `sample.factors.\"{}\"`: the optimiser searches within each factor's bounds; give a normal factor both `min` and `max`",
                        f.path
                    ),
                ))
            }
            _ => Ok(Variable::Continuous { min: 0.0, max: 1.0 }),
        })
        .collect()
}

/// The unit coordinates of a design: continuous variables as they are, a choice index i of n
/// at (i + ½)/n, the middle of its stretch of the quantile.
fn unit_point(vars: &[Variable], x: &[f64]) -> Vec<f64> {
    vars.iter()
        .zip(x)
        .map(|(v, &x)| match v {
            Variable::Continuous { .. } => x,
            Variable::Choice { count } => (x + 0.5) / *count as f64,
        })
        .collect()
}

/// The checks a problem must pass before anything runs.
fn check_problem(problem: &Problem) -> Result<()> {
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    if problem.objectives.is_empty() {
        return Err(cli(
            "arguments `--minimize`/`--maximize`: expected at least one objective".into(),
        ));
    }
    for o in &problem.objectives {
        if !is_metric(&o.column) {
            return Err(cli(format!(
                "argument `--{}`: the optimiser's objectives are metrics (robust over terrain cases and speeds); {}",
                if o.maximize { "maximize" } else { "minimize" },
                crate::analysis::summary::not_a_metric(&o.column)
            )));
        }
    }
    if !(4..=MAX_POPULATION).contains(&problem.population) || !problem.population.is_multiple_of(2)
    {
        return Err(cli(format!(
            "argument `--population`: expected an even number from 4 to {MAX_POPULATION}, got {}",
            problem.population
        )));
    }
    if problem.generations > MAX_GENERATIONS {
        return Err(cli(format!(
            "argument `--generations`: expected at most {MAX_GENERATIONS}, got {}",
            problem.generations
        )));
    }
    if let Some(r) = &problem.reference {
        if r.len() != problem.objectives.len() || !r.iter().all(|x| x.is_finite()) {
            return Err(cli(format!(
                "argument `--reference`: expected {} finite values, one per objective",
                problem.objectives.len()
            )));
        }
    }
    for c in &problem.constraints {
        Expr::parse(c).map_err(|e| cli(format!("argument `--where` `{c}`: {e}")))?;
    }
    Ok(())
}

/// The objectives in minimisation form (maximised ones negated): a reference point's too.
pub fn minimised(objectives: &[Objective], values: &[f64]) -> Vec<f64> {
    objectives
        .iter()
        .zip(values)
        .map(|(o, &v)| if o.maximize { -v } else { v })
        .collect()
}

/// A generation's designs evaluated: each design's summary over its runs, its objectives and
/// its violation.
struct Evaluated {
    individuals: Vec<Individual>,
    table: RecordBatch,
    adapter: String,
}

/// Runs `xs` (one design each) over the study's terrain cases and speeds into
/// `generation-NNNN.runs.arrow` and reduces each design to its objectives and violation.
#[allow(clippy::too_many_arguments)]
fn evaluate<O: Observer>(
    study: &Study,
    vars: &[Variable],
    xs: &[Vec<f64>],
    problem: &Problem,
    options: &RunOptions,
    dir: &Path,
    generation: usize,
    inputs: &std::collections::BTreeMap<String, String>,
    observer: &O,
) -> Result<Evaluated> {
    let mut study = study.clone();
    let spec = study
        .sample
        .as_mut()
        .expect("an optimised study has factors");
    spec.method = Method::Given;
    spec.given = xs.iter().map(|x| unit_point(vars, x)).collect();
    let plan = Plan::new(study)?;
    if plan_inputs(&plan)? != *inputs {
        return Err(Error::Run(format!(
            "generation {generation}: a file the study reads (a measured profile or a boundary table) has changed since the optimisation began; restore it, or start the optimisation again in another directory"
        )));
    }
    let runs_path = dir.join(format!("generation-{generation:04}.runs.arrow"));
    let summary = run_study(&plan, options, &Sink::File(runs_path.clone()), observer)?;
    if let Some(stop) = summary.stopped {
        return Err(Error::Interrupted {
            name: stop.name,
            signal: stop.signal,
        });
    }
    let results = read_results(&[runs_path], |_| true)?;
    let (table, judged) = judge(&results.table, problem)?;
    let individuals = judged
        .into_iter()
        .zip(xs)
        .map(|((objectives, violation), x)| Individual {
            x: x.clone(),
            objectives,
            violation,
        })
        .collect();
    Ok(Evaluated {
        individuals,
        table,
        adapter: summary.adapter,
    })
}

/// A design's objectives in minimisation form and its total constraint violation.
pub type Verdict = (Vec<f64>, f64);

/// Each design of result rows `runs` judged as the optimiser judges it: the summary of its runs
/// (by `design_id`, in design order), and per design its objectives in minimisation form and
/// its total violation of the constraints (infinite when a run is not ok). The same for the
/// optimiser's generations and for a design of experiments of the same problem.
pub fn judge(runs: &RecordBatch, problem: &Problem) -> Result<(RecordBatch, Vec<Verdict>)> {
    check_problem(problem)?;
    let table = summarize(runs, &["design_id".to_string()])?;
    let stat = problem.robust.stat();
    let robust: Vec<Objective> = problem
        .objectives
        .iter()
        .map(|o| Objective {
            column: format!("{}_{stat}", o.column),
            maximize: o.maximize,
        })
        .collect();
    let objectives = minimisation_values(&table, &robust).map_err(|m| Error::Input {
        file: "command line".into(),
        message: format!("{m} (this model's results)"),
    })?;
    // Constraints see each metric under its own name, as its robust value.
    let as_metrics: Vec<(Field, ArrayRef)> = table
        .schema()
        .fields()
        .iter()
        .filter_map(|f| {
            let metric = f.name().strip_suffix(&format!("_{stat}"))?;
            (is_metric(metric) && table.column_by_name(metric).is_none()).then(|| {
                (
                    Field::new(metric, DataType::Float64, true),
                    table
                        .column_by_name(f.name())
                        .expect("a field's column")
                        .clone(),
                )
            })
        })
        .collect();
    let view = with_columns(&table, Vec::new(), as_metrics, "the constraints' view")?;
    let mut violation = vec![0.0; table.num_rows()];
    for c in &problem.constraints {
        let expr = Expr::parse(c).expect("checked with the problem");
        let v = expr.violation(&view).map_err(|e| Error::Input {
            file: "command line".into(),
            message: format!("argument `--where` `{c}`: {e}"),
        })?;
        for (a, b) in violation.iter_mut().zip(v) {
            *a += b;
        }
    }
    let count = |name: &str| -> Result<Vec<u64>> {
        Ok(table
            .column_by_name(name)
            .ok_or_else(|| Error::Run(format!("the design summary has no `{name}`")))?
            .as_primitive::<UInt64Type>()
            .values()
            .to_vec())
    };
    let (runs_all, ok) = (count("runs")?, count("runs_ok")?);
    let judged = objectives
        .into_iter()
        .enumerate()
        .map(|(i, objectives)| {
            let v = if ok[i] < runs_all[i] {
                f64::INFINITY
            } else {
                violation[i]
            };
            (objectives, v)
        })
        .collect();
    Ok((table, judged))
}

/// Writes a generation's design table with its generation, violation, rank, crowding and
/// survival.
fn write_generation(
    path: &Path,
    table: &RecordBatch,
    generation: usize,
    individuals: &[Individual],
    rank: &[u32],
    crowding: &[f64],
    survived: &[bool],
) -> Result<()> {
    let n = table.num_rows();
    let violation: Vec<f64> = individuals
        .iter()
        .map(|i| i.effective_violation())
        .collect();
    let feasible: Vec<bool> = violation.iter().map(|&v| v == 0.0).collect();
    let column =
        |name: &str, kind: DataType, values: ArrayRef| (Field::new(name, kind, false), values);
    let batch = with_columns(
        table,
        vec![column(
            "generation",
            DataType::UInt32,
            Arc::new(UInt32Array::from(vec![generation as u32; n])),
        )],
        vec![
            column(
                "violation",
                DataType::Float64,
                Arc::new(Float64Array::from(violation)),
            ),
            column(
                "feasible",
                DataType::Boolean,
                Arc::new(BooleanArray::from(feasible)),
            ),
            column(
                "rank",
                DataType::UInt32,
                Arc::new(UInt32Array::from(rank.to_vec())),
            ),
            column(
                "crowding",
                DataType::Float64,
                Arc::new(Float64Array::from(crowding.to_vec())),
            ),
            column(
                "survived",
                DataType::Boolean,
                Arc::new(BooleanArray::from(survived.to_vec())),
            ),
        ],
        &format!("generation {generation}'s table"),
    )?;
    let mut f = ResultFile::create(&Target::File(path.to_path_buf()), &batch.schema())?;
    f.write(&batch)?;
    f.finish()
}

/// The default reference: each objective's worst over the feasible designs plus a tenth of its
/// range, or 1e-9 of its size where that is more (minimisation form); None without a feasible
/// design.
fn default_reference(pop: &[Individual]) -> Option<Vec<f64>> {
    let feasible: Vec<&Individual> = pop
        .iter()
        .filter(|p| p.effective_violation() == 0.0)
        .collect();
    let k = feasible.first()?.objectives.len();
    Some(
        (0..k)
            .map(|m| {
                let (lo, hi) = feasible
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.objectives[m]), hi.max(p.objectives[m]))
                    });
                // At least a sliver beyond a constant objective, so its front has a volume.
                hi + (0.1 * (hi - lo)).max(1e-9 * hi.abs().max(1.0))
            })
            .collect(),
    )
}

/// The files `plan` read, by name, with the SHA-256 of their bytes (its identity's inputs).
fn plan_inputs(plan: &Plan) -> Result<std::collections::BTreeMap<String, String>> {
    let id = crate::output::dataset::Identity::of(
        plan,
        "",
        "",
        None,
        crate::output::file::Format::Arrow,
    )?;
    let mut inputs = id.terrain_inputs;
    inputs.extend(id.exposure_inputs);
    Ok(inputs)
}

/// Reads the checkpoint of `dir`, if any; a damaged one is an error naming it.
fn read_checkpoint(dir: &Path) -> Result<Option<Checkpoint>> {
    let path = dir.join(CHECKPOINT);
    match std::fs::read(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::input(
            &path,
            format!("cannot read the checkpoint: {e}"),
        )),
        Ok(bytes) => serde_json::from_slice(&bytes).map(Some).map_err(|e| {
            Error::input(
                &path,
                format!("not an optimisation checkpoint of this version: {e}"),
            )
        }),
    }
}

/// Runs (or, with `resume`, continues) the optimisation of `study` described by `problem` in
/// directory `dir`, reporting each generation to `report`.
pub fn optimize<O: Observer>(
    study: &Study,
    problem: &Problem,
    options: &RunOptions,
    dir: &Path,
    resume: bool,
    observer: &O,
    report: &mut dyn FnMut(&Generation),
) -> Result<Outcome> {
    check_problem(problem)?;
    let file = &study.path;
    let spec = study.sample.as_ref().ok_or_else(|| {
        Error::input(file, "key `sample.factors`: the optimiser varies a study's [sample.factors]; expected a [sample] block")
    })?;
    let vars = variables(spec, file)?;
    let probe = Plan::new(study.clone())?;
    probe.only_sampled_designs("the optimiser")?;
    let lim = &study.limits;
    let cases = probe.terrains.len() as u64 * probe.speeds_kmh.len() as u64;
    let population = problem.population as u64;
    if population > lim.max_designs || population.saturating_mul(cases) > lim.max_runs {
        return Err(Error::Input {
            file: "command line".into(),
            message: format!(
                "argument `--population`: a generation of {population} designs over the study's {cases} terrain cases and speeds exceeds its `[limits]` (max_designs {}, max_runs {}); expected fewer designs or higher limits",
                lim.max_designs, lim.max_runs
            ),
        });
    }
    let inputs = plan_inputs(&probe)?;
    let mut outputs = Outputs::of_plan(&probe);
    let dir = outputs.dir(dir, "argument `-o`")?;
    std::fs::create_dir_all(&dir).map_err(|e| {
        Error::input(
            &dir,
            format!("argument `-o`: cannot create the directory: {e}"),
        )
    })?;
    let mut setup = Setup {
        version: env!("CARGO_PKG_VERSION").into(),
        study: study.info.name.clone(),
        study_sha256: crate::files::sha256_hex(study.text.as_bytes()),
        objectives: problem
            .objectives
            .iter()
            .map(|o| (o.column.clone(), o.maximize))
            .collect(),
        constraints: problem.constraints.clone(),
        robust: problem.robust.stat().into(),
        population: problem.population,
        reference: problem.reference.as_deref().map(bits),
        precision: options.precision.as_str().into(),
        adapter: String::new(),
        inputs: inputs.clone(),
    };
    let checkpoint = read_checkpoint(&dir)?;
    let checkpoint = match (checkpoint, resume) {
        (Some(_), false) => {
            return Err(Error::input(
                &dir,
                "argument `-o`: holds an optimisation (checkpoint.json); give `--resume` to continue it, or another directory",
            ))
        }
        (None, _) => {
            let strays: Vec<String> = std::fs::read_dir(&dir)
                .map_err(|e| Error::input(&dir, format!("cannot list the directory: {e}")))?
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| {
                    !(n.starts_with("generation-")
                        || n.starts_with("front.")
                        || n == "hypervolume.svg"
                        || n.starts_with('.'))
                })
                .collect();
            if let Some(s) = strays.first() {
                return Err(Error::input(
                    &dir,
                    format!("argument `-o`: holds `{s}`, which no optimisation wrote; expected an empty or new directory"),
                ));
            }
            let earlier = std::fs::read_dir(&dir)
                .map_err(|e| Error::input(&dir, format!("cannot list the directory: {e}")))?
                .filter_map(|e| e.ok())
                .any(|e| e.file_name().to_string_lossy().starts_with("generation-"));
            if earlier && !resume {
                return Err(Error::input(
                    &dir,
                    "argument `-o`: holds the generations of an optimisation stopped before its first checkpoint; give `--resume` to start it again there, or another directory",
                ));
            }
            None
        }
        (Some(c), true) => {
            let mut asked = setup.clone();
            asked.adapter = c.setup.adapter.clone();
            if asked != c.setup {
                return Err(Error::input(
                    &dir.join(CHECKPOINT),
                    "`--resume`: the checkpoint is of another optimisation (study text, input files, objectives, constraints, robust statistic, population, reference, precision or version differ); expected the same arguments as the run it continues",
                ));
            }
            // Nothing before a generation depends on how many follow: more may be asked for.
            if problem.generations < c.generation {
                return Err(Error::Input {
                    file: "command line".into(),
                    message: format!(
                        "argument `--generations`: the checkpoint in {} has finished generation {}; expected at least {} to resume it",
                        dir.display(),
                        c.generation,
                        c.generation
                    ),
                });
            }
            setup.adapter = c.setup.adapter.clone();
            Some(c)
        }
    };
    let settings = Settings::new(problem.population);
    let mut history: Vec<Generation> = Vec::new();
    let (mut rng, mut population, mut evaluations, mut reference_min, mut next) = match &checkpoint
    {
        Some(c) => {
            for h in &c.history {
                let g = Generation {
                    generation: h.generation,
                    evaluations: h.evaluations,
                    hypervolume: h.hypervolume.map(f64::from_bits),
                    front: h.front,
                    feasible: h.feasible,
                    wall_s: 0.0,
                    resumed: true,
                };
                report(&g);
                history.push(g);
            }
            let population: Vec<(Individual, usize, u64)> = c
                .population
                .iter()
                .map(|m| {
                    (
                        Individual {
                            x: floats(&m.x),
                            objectives: floats(&m.objectives),
                            violation: f64::from_bits(m.violation),
                        },
                        m.generation,
                        m.design_id,
                    )
                })
                .collect();
            (
                SplitMix64(c.rng),
                population,
                c.evaluations,
                c.reference_min.as_deref().map(floats),
                c.generation + 1,
            )
        }
        None => (
            SplitMix64(crate::terrain::realisation_seed(
                study.info.seed,
                u64::MAX - 1,
            )),
            Vec::new(),
            0,
            problem
                .reference
                .as_ref()
                .map(|r| minimised(&problem.objectives, r)),
            0,
        ),
    };
    while next <= problem.generations {
        if let Some(stop) = observer.stop() {
            return Err(Error::Interrupted {
                name: stop.name,
                signal: stop.signal,
            });
        }
        let start = Instant::now();
        let parents: Vec<Individual> = population.iter().map(|(i, _, _)| i.clone()).collect();
        let xs = if next == 0 {
            initial_population(&vars, problem.population, &mut rng)
        } else {
            let (rank, crowding) = rank_and_crowding(&parents);
            offspring(&parents, &rank, &crowding, &vars, &settings, &mut rng)
        };
        let e = evaluate(
            study, &vars, &xs, problem, options, &dir, next, &inputs, observer,
        )?;
        if setup.adapter.is_empty() {
            setup.adapter = e.adapter.clone();
        } else if setup.adapter != e.adapter {
            return Err(Error::Run(format!(
                "generation {next} ran on {} but the optimisation began on {}; resume it on the same engine (`--backend`), so that its designs are computed alike",
                e.adapter, setup.adapter
            )));
        }
        evaluations += xs.len() as u64;
        let children: Vec<(Individual, usize, u64)> = e
            .individuals
            .iter()
            .cloned()
            .enumerate()
            .map(|(d, i)| (i, next, d as u64))
            .collect();
        let combined: Vec<(Individual, usize, u64)> =
            population.iter().cloned().chain(children).collect();
        let all: Vec<Individual> = combined.iter().map(|(i, _, _)| i.clone()).collect();
        let (rank, crowding) = rank_and_crowding(&all);
        let keep = survivors(&all, problem.population);
        let mut survived = vec![false; all.len()];
        for &i in &keep {
            survived[i] = true;
        }
        let offset = population.len();
        write_generation(
            &dir.join(format!("generation-{next:04}.arrow")),
            &e.table,
            next,
            &e.individuals,
            &rank[offset..],
            &crowding[offset..],
            &survived[offset..],
        )?;
        population = keep.iter().map(|&i| combined[i].clone()).collect();
        let members: Vec<Individual> = population.iter().map(|(i, _, _)| i.clone()).collect();
        if reference_min.is_none() {
            reference_min = default_reference(&members);
        }
        let (hv, front, feasible) = front_summary(&members, reference_min.as_deref());
        let g = Generation {
            generation: next,
            evaluations,
            hypervolume: hv,
            front,
            feasible,
            wall_s: start.elapsed().as_secs_f64(),
            resumed: false,
        };
        history.push(g.clone());
        let c = Checkpoint {
            setup: setup.clone(),
            generation: next,
            rng: rng.0,
            evaluations,
            reference_min: reference_min.as_deref().map(bits),
            population: population
                .iter()
                .map(|(i, g, d)| Member {
                    x: bits(&i.x),
                    objectives: bits(&i.objectives),
                    violation: i.violation.to_bits(),
                    generation: *g,
                    design_id: *d,
                })
                .collect(),
            history: history
                .iter()
                .map(|h| HistoryRecord {
                    generation: h.generation,
                    evaluations: h.evaluations,
                    hypervolume: h.hypervolume.map(f64::to_bits),
                    front: h.front,
                    feasible: h.feasible,
                })
                .collect(),
        };
        let text = serde_json::to_string_pretty(&c).map_err(|e| Error::Run(e.to_string()))?;
        write_atomic(
            &Target::File(dir.join(CHECKPOINT)),
            text.as_bytes(),
            "the checkpoint",
        )?;
        report(&g);
        next += 1;
    }
    let front_path = dir.join("front.arrow");
    let front = write_front(&dir, &front_path, &population)?;
    Ok(Outcome {
        history,
        reference: reference_min.map(|r| minimised(&problem.objectives, &r)),
        front,
        front_path,
        adapter: setup.adapter,
    })
}

/// The final population's feasible first front: its rows from the generation tables, with the
/// rank and crowding of the final population; written to `path`.
fn write_front(
    dir: &Path,
    path: &Path,
    population: &[(Individual, usize, u64)],
) -> Result<RecordBatch> {
    let members: Vec<Individual> = population.iter().map(|(i, _, _)| i.clone()).collect();
    let (rank, crowding) = rank_and_crowding(&members);
    let mut rows: Vec<(usize, u64, f64)> = population
        .iter()
        .zip(rank.iter().zip(&crowding))
        .filter(|((i, _, _), (&r, _))| r == 1 && i.effective_violation() == 0.0)
        .map(|((_, g, d), (_, &c))| (*g, *d, c))
        .collect();
    rows.sort_by_key(|r| (r.0, r.1));
    rows.dedup_by(|a, b| (a.0, a.1) == (b.0, b.1));
    let mut parts = Vec::new();
    let mut generation: Option<(usize, RecordBatch)> = None;
    for (g, d, c) in &rows {
        // Rows come by generation: each generation's table is read once.
        if generation.as_ref().is_none_or(|(at, _)| at != g) {
            let t = read_generation(&dir.join(format!("generation-{g:04}.arrow")))?;
            generation = Some((*g, t));
        }
        let t = &generation.as_ref().expect("read above").1;
        let ids = t
            .column_by_name("design_id")
            .ok_or_else(|| Error::Run(format!("generation {g}'s table has no design_id")))?
            .as_primitive::<UInt64Type>();
        // Designs are in design_id order, one row each.
        let i = *d as usize;
        if i >= t.num_rows() || ids.value(i) != *d {
            return Err(Error::Run(format!(
                "generation {g}'s table has no design {d}"
            )));
        }
        let row = t.slice(i, 1);
        let schema = row.schema();
        let mut cols = row.columns().to_vec();
        if let (Ok(ci), Ok(ri)) = (schema.index_of("crowding"), schema.index_of("rank")) {
            cols[ci] = Arc::new(Float64Array::from(vec![*c]));
            cols[ri] = Arc::new(UInt32Array::from(vec![1u32]));
        }
        parts.push(RecordBatch::try_new(schema, cols).map_err(|e| Error::Run(e.to_string()))?);
    }
    let schema = match parts.first() {
        Some(p) => p.schema(),
        None => read_generation(&dir.join("generation-0000.arrow"))?.schema(),
    };
    let front =
        arrow::compute::concat_batches(&schema, &parts).map_err(|e| Error::Run(e.to_string()))?;
    let mut f = ResultFile::create(&Target::File(path.to_path_buf()), &front.schema())?;
    f.write(&front)?;
    f.finish()?;
    Ok(front)
}

fn read_generation(path: &Path) -> Result<RecordBatch> {
    let batches = crate::output::file::read_batches(path)?;
    let schema = batches
        .first()
        .map(|b| b.schema())
        .ok_or_else(|| Error::input(path, "an empty generation table"))?;
    arrow::compute::concat_batches(&schema, &batches).map_err(|e| Error::Run(e.to_string()))
}
