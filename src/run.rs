//! Running a study to a result file or a dataset directory ([`run_study`]): the engine and its
//! batches, a writer thread beside the engine, a dataset's shards, parts and resume, and the run
//! log. What a caller shows of it (progress, notes, warnings) and when it stops go through an
//! [`Observer`]; `hydrogas run` is this module with argument handling and printing around it.

use crate::engine::cpu::{CpuPrecision, Prepared};
use crate::engine::gpu::GpuEngine;
use crate::engine::{run_batch, Engine, Precision};
use crate::error::{Error, Result};
use crate::model::vehicle::{RunResult, Status};
use crate::output::arrow::{record_batch, schema, Provenance};
use crate::output::dataset::{with_identity, Identity, Part, Shard, Split};
use crate::output::file::{Format, ResultFile};
use crate::output::target::{write_atomic, Outputs, Target};
use crate::study::limits::ROWS_PER_RECORD_BATCH;
use crate::study::plan::Plan;
use arrow::datatypes::Schema;
use arrow::record_batch::RecordBatch;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Which engine runs the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The rayon CPU engine.
    Cpu,
    /// A GPU engine (wgpu); fails when none is available.
    Gpu,
    /// A hardware GPU if there is one, otherwise the CPU engine.
    Auto,
}

/// How a study runs: the engine, its precision and threads, the batch size and the format.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Which engine: the CPU's, a GPU's, or a hardware GPU's if there is one.
    pub backend: Backend,
    /// f32 (either engine) or f64 (the CPU engine).
    pub precision: Precision,
    /// Worker threads (None: all cores; at most four per core).
    pub threads: Option<usize>,
    /// Runs per engine batch (None: sized for the engine; at most 2^20). The bytes written do
    /// not depend on it.
    pub batch_runs: Option<u64>,
    /// How the results are stored.
    pub format: Format,
    /// Least seconds between two [`Observer::progress`] reports (0: after every batch).
    pub progress_every_s: f64,
    /// The engines print no warning of their own on stderr (a failed GPU batch rerun on the CPU).
    pub quiet: bool,
}

/// Where a run's results go.
#[derive(Clone, Debug)]
pub enum Sink {
    /// One result file, written whole or not at all, with its run log beside it
    /// ([`run_log_path`]); `/dev/null` is a dry run that keeps nothing.
    File(PathBuf),
    /// A dataset directory of parts, of which this process writes one shard.
    Dataset(PathBuf, Split),
    /// The record batches a result file would hold, kept in memory and returned in
    /// [`RunSummary::table`] (no file, no run log): for a program that uses the rows at once.
    /// Their size is checked against `[limits] max_memory_bytes` before any run.
    Memory,
}

/// The signal that stops a run: its name and number (`SIGINT`, 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stop {
    /// `SIGINT`, `SIGTERM`.
    pub name: &'static str,
    /// The signal's number: 2, 15.
    pub signal: i32,
}

/// Where a run stands, handed to [`Observer::progress`].
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Runs finished, or kept whole by a resume.
    pub done: u64,
    /// Runs this process runs: the study's, or its shard's.
    pub total: u64,
    /// Run-steps done: those of the finished runs, and those the engines have reported of the
    /// batch in flight (the share of a batch advances while it runs).
    pub run_steps: u64,
    /// Run-steps of the `total` runs as planned.
    pub run_steps_total: u64,
    /// Seconds since the runs began.
    pub elapsed_s: f64,
}

impl Progress {
    /// The share done, by run-steps (runs differ in length), 0 to 1.
    pub fn fraction(&self) -> f64 {
        if self.run_steps_total == 0 {
            return if self.done >= self.total { 1.0 } else { 0.0 };
        }
        (self.run_steps as f64 / self.run_steps_total as f64).clamp(0.0, 1.0)
    }

    /// Seconds left at the rate so far ([`time_left_s`]).
    pub fn left_s(&self) -> f64 {
        time_left_s(self.elapsed_s, self.fraction())
    }
}

/// Seconds left of work `fraction` done after `elapsed_s`, at the rate so far: elapsed ·
/// (1 − f) / f (infinite before anything is done).
pub fn time_left_s(elapsed_s: f64, fraction: f64) -> f64 {
    if fraction <= 0.0 {
        return f64::INFINITY;
    }
    elapsed_s * (1.0 - fraction) / fraction
}

/// What a run tells its caller while it goes, and asks it. Every method has a default that
/// shows nothing and never stops; `()` is such an observer.
pub trait Observer: Sync {
    /// How the study runs: which engine and adapter.
    fn note(&self, _text: &str) {}

    /// Something the caller should know that does not stop the run: an option capped, a file
    /// in a dataset directory left alone.
    fn warning(&self, _text: &str) {}

    /// Runs done so far: after every batch and every part a resume keeps, and while a batch
    /// runs as the engines report run-steps, at most every [`RunOptions::progress_every_s`]
    /// (and always when the last run is done).
    fn progress(&self, _progress: &Progress) {}

    /// The signal to stop on, once one has arrived: asked before every batch and during one.
    /// The run stops at the batch's end, keeping every finished part ([`RunSummary::stopped`]).
    fn stop(&self) -> Option<Stop> {
        None
    }

    /// Runs `start`, which starts the GPU adapters; their drivers may write to the process's
    /// stderr meanwhile (the CLI silences them under `--quiet`).
    fn gpu_start<T>(&self, start: impl FnOnce() -> T) -> T
    where
        Self: Sized,
    {
        start()
    }
}

/// Shows nothing and never stops.
impl Observer for () {}

/// What a run did: the runs written, the time it took, the engine, and whether it stopped early.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Counts of the runs written.
    pub counts: Counts,
    /// Runs this process had to run: the study's, or its shard's.
    pub runs_to_do: u64,
    /// Seconds from the start of the runs to the last file written.
    pub wall_s: f64,
    /// The adapter that ran the study (`cpu`, or the GPU's label).
    pub adapter: String,
    /// The engine as the run log names it: `f32, 2 threads` on the CPU, `f32` on a GPU.
    pub engine: String,
    /// The file or dataset directory written (symlinks resolved; `/dev/null` for a dry run).
    pub output: PathBuf,
    /// The signal the run stopped on; a single file is then not written, a dataset keeps its
    /// finished parts and the part in flight is discarded.
    pub stopped: Option<Stop>,
    /// The GPU engine's start-up (adapter, device, pipelines, first dispatch), when it ran.
    pub gpu_startup: Option<crate::engine::gpu::Startup>,
    /// For [`Sink::Memory`], the rows: the schema (with the metadata a result file has) and
    /// the record batches a result file of the study holds, in run order.
    pub table: Option<(Arc<Schema>, Vec<RecordBatch>)>,
}

/// Runs `plan` into `sink`: checks where the results and the run log go (never over an input,
/// a special file but /dev/null, or through a symlink), chooses the engine, runs the study in
/// batches while a writer thread writes them, and writes the run log.
pub fn run_study<O: Observer>(
    plan: &Plan,
    options: &RunOptions,
    sink: &Sink,
    observer: &O,
) -> Result<RunSummary> {
    let mut outputs = Outputs::of_plan(plan);
    let (target, log, split) = match sink {
        Sink::File(output) => {
            let target = outputs.file(output, "argument `-o`")?;
            let log = match &target {
                Target::Null => None,
                Target::File(p) => Some(outputs.file(&run_log_path(p), "the run log")?),
            };
            (target, log, None)
        }
        Sink::Dataset(output, d) => {
            let dir = outputs.dir(output, "argument `-o`")?;
            let log = d.run_log_path(&dir);
            (Target::File(dir), Some(Target::File(log)), Some(d))
        }
        Sink::Memory => {
            check_held_rows(plan)?;
            (Target::Null, None, None)
        }
    };
    let memory = matches!(sink, Sink::Memory);
    let precision = options.precision;
    let engine = choose_engine(options.backend, precision, observer)?;
    let pool = thread_pool(options.threads, &|w| observer.warning(w))?;
    let provenance = match &engine {
        Engine::Cpu => Provenance {
            backend: "cpu".into(),
            adapter: "cpu".into(),
            precision: precision.as_str().into(),
        },
        Engine::Gpu(g, _) => Provenance {
            backend: "gpu".into(),
            adapter: g.adapter.label(),
            precision: "f32".into(),
        },
    };
    let batch = match (options.batch_runs, &engine) {
        (Some(runs), _) => Batch {
            runs: capped_batch_runs(runs, observer),
            run_steps: None,
            min_runs: 1,
        },
        (None, Engine::Cpu) => Batch {
            runs: 4096,
            run_steps: Some(CPU_BATCH_RUN_STEPS),
            min_runs: 16 * pool.current_num_threads() as u64,
        },
        (None, Engine::Gpu(g, _)) => Batch {
            runs: g.max_batch_runs().min(1 << 18),
            run_steps: None,
            min_runs: 1,
        },
    };
    let identity = Identity::of(
        plan,
        &provenance.precision,
        &provenance.backend,
        split.map(|d| d.part_runs),
        options.format,
    )?;
    let start = Instant::now();
    // This process's runs and their run-steps: the study's, or its shard's (one pass).
    let (todo, todo_run_steps) = match split {
        None => (plan.runs(), plan.size.run_steps),
        Some(d) => d
            .runs(plan.runs())
            .fold((0, 0), |(n, s), i| (n + 1, s + plan.run_steps(i) as u64)),
    };
    let progress = Ticker::new(todo, todo_run_steps, options.progress_every_s, observer);
    let out = Output {
        plan,
        target: &target,
        identity: &identity,
        provenance: &provenance,
        batch,
        engine: &engine,
        quiet: options.quiet,
        dataset: split,
        progress: &progress,
        observer,
        format: options.format,
    };
    let mut counts = Counts::new();
    let written = pool.install(|| match precision {
        Precision::F32 => write_all::<f32>(&out, memory, &mut counts),
        Precision::F64 => write_all::<f64>(&out, memory, &mut counts),
    });
    let wall_s = start.elapsed().as_secs_f64();
    let engine_label = match &engine {
        Engine::Cpu => format!(
            "{}, {} threads",
            precision.as_str(),
            pool.current_num_threads()
        ),
        Engine::Gpu(..) => "f32".to_string(),
    };
    let gpu_startup = match &engine {
        Engine::Gpu(g, _) => Some(g.startup()),
        Engine::Cpu => None,
    };
    let (stopped, table) = match written {
        Ok(batches) => (None, memory.then(|| (schema_of_rows(&out), batches))),
        Err(Error::Interrupted { name, signal }) => (Some(Stop { name, signal }), None),
        Err(e) => return Err(e),
    };
    let table = table.map(|(s, b)| s.map(|s| (s, b))).transpose()?;
    let log = match (split, stopped) {
        // An interrupted single file is discarded; there is nothing for a log to describe.
        (None, Some(_)) => None,
        // A resume that found every part whole keeps the log of the run that wrote them.
        (Some(_), None) if counts.files == 0 => None,
        _ => log,
    };
    let summary = RunSummary {
        counts,
        runs_to_do: todo,
        wall_s,
        adapter: provenance.adapter,
        engine: engine_label,
        output: target.path().to_path_buf(),
        stopped,
        gpu_startup,
        table,
    };
    if let Some(log) = log {
        write_run_log(&log, plan, &summary)?;
    }
    Ok(summary)
}

/// The run's log next to its results (`OUT.run.json`; in a dataset, one per shard): wall time,
/// throughput, engine and the count of each status. Kept out of the result file so that its
/// bytes depend on the study alone; `hydrogas report` reads it.
fn write_run_log(target: &Target, plan: &Plan, summary: &RunSummary) -> Result<()> {
    let counts = &summary.counts;
    let statuses: serde_json::Map<String, serde_json::Value> = counts
        .statuses
        .iter()
        .map(|(s, n)| (s.as_str().to_string(), (*n).into()))
        .collect();
    let mut log = serde_json::json!({
        "study": plan.study.info.name,
        "runs": plan.runs(),
        "runs_done": counts.runs,
        "run_steps": counts.run_steps,
        "wall_s": summary.wall_s,
        "run_steps_per_s": counts.run_steps as f64 / summary.wall_s,
        "adapter": summary.adapter,
        "engine": summary.engine,
        "statuses": statuses,
    });
    if let Some(stop) = summary.stopped {
        log["interrupted_by"] = stop.name.into();
    }
    if let Some(p) = &plan.points {
        log["points"] = p.source().into();
    }
    // The study file as it was named (a study given as text has none): `report` offers the
    // command line that traces a run of it.
    if !plan.study.path.as_os_str().is_empty() {
        log["study_file"] = plan.study.path.display().to_string().into();
    }
    let text = serde_json::to_string_pretty(&log).map_err(|e| Error::Run(e.to_string()))?;
    write_atomic(target, text.as_bytes(), "the run log")
}

/// Where the run log of result file `output` lives.
pub fn run_log_path(output: &Path) -> PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".run.json");
    output.with_file_name(name)
}

/// `cpu`: the CPU engine. `gpu`: any adapter, software included; none is an error. `auto`: a
/// hardware adapter if there is one, else the CPU engine, saying which.
fn choose_engine<O: Observer>(
    backend: Backend,
    precision: Precision,
    observer: &O,
) -> Result<Engine> {
    match backend {
        Backend::Cpu => Ok(Engine::Cpu),
        Backend::Gpu => {
            if precision == Precision::F64 {
                return Err(Error::Argument {
                    name: "precision",
                    message: "the GPU engine computes in f32; expected f32 with the gpu backend (f64 runs on the cpu backend)".into(),
                });
            }
            let g = observer
                .gpu_start(|| GpuEngine::new(true))
                .map_err(|e| Error::Run(format!("--backend gpu: {e}")))?;
            observer.note(&format!("backend gpu: {}", g.adapter.label()));
            Ok(Engine::Gpu(Box::new(g), false))
        }
        Backend::Auto => {
            if precision == Precision::F64 {
                observer.note("backend auto: f64 runs on the CPU engine");
                return Ok(Engine::Cpu);
            }
            match observer.gpu_start(|| GpuEngine::new(false)) {
                Ok(g) => {
                    observer.note(&format!("backend auto: {}", g.adapter.label()));
                    Ok(Engine::Gpu(Box::new(g), true))
                }
                Err(e) => {
                    observer.note(&format!("backend auto: {e}; running on the CPU engine"));
                    Ok(Engine::Cpu)
                }
            }
        }
    }
}

/// A rayon pool with `threads` workers (all cores when None), at most 4 per core: more only
/// add switching and memory, so a larger `--threads` is capped with a warning (to `warn`).
pub fn thread_pool(threads: Option<usize>, warn: &dyn Fn(&str)) -> Result<rayon::ThreadPool> {
    const MAX_THREADS_PER_CORE: usize = 4;
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(Error::Argument {
                name: "threads",
                message: "expected at least 1 thread, got 0".into(),
            });
        }
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let cap = MAX_THREADS_PER_CORE * cores;
        if n > cap {
            warn(&format!(
                "{n} threads asked for: more than {MAX_THREADS_PER_CORE} threads per core ({cores} cores); using {cap}"
            ));
        }
        b = b.num_threads(n.min(cap));
    }
    b.build()
        .map_err(|e| Error::Run(format!("cannot start worker threads: {e}")))
}

/// Counts of the runs written (a part discarded on a stop signal counts for nothing).
#[derive(Clone, Debug)]
pub struct Counts {
    /// Runs of each status.
    pub statuses: [(Status, u64); 4],
    /// Integration steps over every run.
    pub run_steps: u64,
    pub runs: u64,
    /// Result files (parts) finished.
    pub files: u64,
}

impl Counts {
    fn new() -> Counts {
        Counts {
            statuses: [
                (Status::Ok, 0),
                (Status::Diverged, 0),
                (Status::NoEquilibrium, 0),
                (Status::Invalid, 0),
            ],
            run_steps: 0,
            runs: 0,
            files: 0,
        }
    }

    fn add(&mut self, other: &Counts) {
        self.runs += other.runs;
        self.files += other.files;
        self.run_steps += other.run_steps;
        for ((_, n), (_, m)) in self.statuses.iter_mut().zip(&other.statuses) {
            *n += m;
        }
    }
}

/// Runs and run-steps done, handed to the observer at most every `every_s` seconds.
struct Ticker<'a> {
    total: u64,
    run_steps_total: u64,
    state: std::sync::Mutex<TickerState>,
    start: Instant,
    every_s: f64,
    observer: &'a dyn Observer,
}

/// What a [`Ticker`] has counted, and when it last reported.
struct TickerState {
    runs: u64,
    /// Planned run-steps of the finished runs.
    run_steps: u64,
    /// Run-steps the engines reported of the batch in flight, at most `batch` (a GPU batch
    /// rerun on the CPU reports its steps twice).
    in_flight: u64,
    /// Planned run-steps of the batch in flight.
    batch: u64,
    reported: Instant,
}

impl Ticker<'_> {
    fn new(total: u64, run_steps_total: u64, every_s: f64, observer: &dyn Observer) -> Ticker<'_> {
        let now = Instant::now();
        Ticker {
            total,
            run_steps_total,
            state: std::sync::Mutex::new(TickerState {
                runs: 0,
                run_steps: 0,
                in_flight: 0,
                batch: 0,
                reported: now,
            }),
            start: now,
            every_s,
            observer,
        }
    }

    /// `runs` more runs, of `run_steps` planned run-steps, are done (a batch, or a part a
    /// resume keeps); what was reported of them in flight is replaced.
    fn tick(&self, runs: u64, run_steps: u64) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.runs += runs;
        state.run_steps += run_steps;
        state.in_flight = 0;
        let last = state.runs >= self.total;
        self.report(&mut state, last);
    }

    /// A batch of `run_steps` planned run-steps starts.
    fn begin_batch(&self, run_steps: u64) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.in_flight = 0;
        state.batch = run_steps;
    }

    /// The engine reports `run_steps` more done of the batch in flight.
    fn advance(&self, run_steps: u64) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.in_flight = (state.in_flight + run_steps).min(state.batch);
        self.report(&mut state, false);
    }

    fn report(&self, state: &mut TickerState, always: bool) {
        let now = Instant::now();
        if !always && now.duration_since(state.reported).as_secs_f64() < self.every_s {
            return;
        }
        state.reported = now;
        self.observer.progress(&Progress {
            done: state.runs,
            total: self.total,
            run_steps: (state.run_steps + state.in_flight).min(self.run_steps_total),
            run_steps_total: self.run_steps_total,
            elapsed_s: now.duration_since(self.start).as_secs_f64(),
        });
    }
}

/// Most runs one engine batch holds, whatever `--batch-runs` asks: a batch's results stay in
/// memory until written (2^20 runs are about 0.3 GiB), and the bytes do not depend on it.
const MAX_BATCH_RUNS: u64 = 1 << 20;

/// `--batch-runs`, capped at [`MAX_BATCH_RUNS`] with a warning.
fn capped_batch_runs(runs: u64, observer: &dyn Observer) -> u64 {
    if runs > MAX_BATCH_RUNS {
        observer.warning(&format!(
            "{runs} runs per batch asked for: more than {MAX_BATCH_RUNS} would hold their results in memory at once; using {MAX_BATCH_RUNS}"
        ));
    }
    runs.min(MAX_BATCH_RUNS)
}

/// Run-steps a default CPU batch stops at (about 4 s on two cores at 2.6e7 run-steps/s): long
/// runs make small batches, so progress and a stop signal are seen every few seconds.
const CPU_BATCH_RUN_STEPS: u64 = 100_000_000;

/// How many runs one engine batch takes: up to `runs`, and, with a `run_steps` cap, no more
/// once it holds that many run-steps and at least `min_runs` runs (enough for every CPU
/// thread's lanes).
#[derive(Clone, Copy)]
struct Batch {
    runs: u64,
    run_steps: Option<u64>,
    min_runs: u64,
}

impl Batch {
    /// The end of the batch that starts at run `first`, at most `end`, and its planned
    /// run-steps.
    fn end(&self, plan: &Plan, first: u64, end: u64) -> (u64, u64) {
        let last = (first + self.runs.max(1)).min(end);
        let cap = self.run_steps.unwrap_or(u64::MAX);
        let (mut stop, mut steps) = (first, 0u64);
        while stop < last && (steps < cap || stop - first < self.min_runs) {
            steps += plan.run_steps(stop) as u64;
            stop += 1;
        }
        (stop, steps)
    }
}

/// Where and how a study's runs are written.
struct Output<'a> {
    plan: &'a Plan,
    /// The result file, or the dataset directory.
    target: &'a Target,
    /// What the rows depend on, recorded in every file's metadata and every manifest.
    identity: &'a Identity,
    provenance: &'a Provenance,
    batch: Batch,
    engine: &'a Engine,
    quiet: bool,
    dataset: Option<&'a Split>,
    progress: &'a Ticker<'a>,
    observer: &'a dyn Observer,
    format: Format,
}

impl Output<'_> {
    /// The error to stop with, once the observer has a stop signal.
    fn check_stop(&self) -> Result<()> {
        match self.observer.stop() {
            None => Ok(()),
            Some(Stop { name, signal }) => Err(Error::Interrupted { name, signal }),
        }
    }
}

/// The writing of an [`Output`] with the engine's prepared inputs.
struct Job<'a, R: CpuPrecision> {
    out: &'a Output<'a>,
    prepared: Prepared<R>,
    prepared_f32: Option<Prepared<f32>>,
}

impl<R: CpuPrecision> Job<'_, R> {
    /// Runs `runs` and writes them to `output` (under a hidden `.NAME.partial` until finished), in record
    /// batches of a fixed size counted from the range's start, whatever the compute batch, so
    /// that the bytes depend on the study and the range alone. A writer thread turns each
    /// engine batch into rows while the engine computes the next one. A stop signal ends it
    /// before the next batch, and the unfinished file is removed.
    /// With no `output` the record batches are kept in memory and returned.
    fn write_range(
        &self,
        output: Option<&Target>,
        runs: std::ops::Range<u64>,
        total: &mut Counts,
    ) -> Result<Vec<RecordBatch>> {
        let plan = self.out.plan;
        let schema = schema_of_rows(self.out)?;
        let file = match output {
            Some(target) => Rows::File(ResultFile::create_as(target, &schema, self.out.format)?),
            None => Rows::Memory(Vec::new()),
        };
        let mut counts = Counts::new();
        std::thread::scope(|scope| {
            // One batch waits while the writer works on another: memory stays at two batches.
            let (batches, received) = std::sync::mpsc::sync_channel::<Written>(1);
            let writer = scope.spawn(move || write_rows(plan, &schema, file, runs.start, received));
            let computed = self.compute(runs.clone(), &mut counts, &batches);
            // The writer finishes the file only on `Written::End`; otherwise it is discarded.
            if computed.is_ok() {
                let _ = batches.send(Written::End);
            }
            drop(batches);
            let wrote = writer
                .join()
                .unwrap_or_else(|_| Err(Error::Run("the result writer panicked".into())));
            // A compute error (or a stop signal) explains a writer that stopped early.
            computed.and(wrote)
        })
        .inspect(|_| {
            counts.files = output.is_some() as u64;
            total.add(&counts);
        })
    }

    /// Computes `runs` batch by batch, counting them and handing each to the writer.
    fn compute(
        &self,
        runs: std::ops::Range<u64>,
        counts: &mut Counts,
        batches: &std::sync::mpsc::SyncSender<Written>,
    ) -> Result<()> {
        let plan = self.out.plan;
        let mut first = runs.start;
        while first < runs.end {
            self.out.check_stop()?;
            let (last, planned) = self.out.batch.end(plan, first, runs.end);
            self.out.progress.begin_batch(planned);
            let results = run_batch(
                plan,
                self.out.engine,
                &self.prepared,
                self.prepared_f32.as_ref(),
                first..last,
                self.out.quiet,
                &|run_steps| {
                    if run_steps > 0 {
                        self.out.progress.advance(run_steps);
                    }
                    self.out.observer.stop().is_some()
                },
            );
            // A stop signal wins over whatever the batch returned (a GPU batch abandoned for it).
            self.out.check_stop()?;
            let results = results?;
            self.out.progress.tick(results.len() as u64, planned);
            counts.runs += results.len() as u64;
            for r in &results {
                counts.run_steps += r.steps as u64;
                for (s, n) in counts.statuses.iter_mut() {
                    if *s == r.status {
                        *n += 1;
                    }
                }
            }
            if batches.send(Written::Batch(results)).is_err() {
                // The writer has stopped on an error, which it returns.
                return Ok(());
            }
            first = last;
        }
        Ok(())
    }
}

/// What the engine hands the writer thread.
enum Written {
    /// The next runs' results, in run order.
    Batch(Vec<RunResult>),
    /// Every run is computed: finish the file.
    End,
}

/// The writer thread: rows from `first_run` on, in record batches of
/// [`ROWS_PER_RECORD_BATCH`], finished on [`Written::End`] and discarded if the channel closes
/// without it.
fn write_rows(
    plan: &Plan,
    schema: &Arc<Schema>,
    mut file: Rows,
    first_run: u64,
    received: std::sync::mpsc::Receiver<Written>,
) -> Result<Vec<RecordBatch>> {
    let rows = ROWS_PER_RECORD_BATCH as usize;
    let mut pending = Vec::new();
    let mut written = first_run;
    for message in received {
        let end = match message {
            Written::Batch(results) => {
                pending.extend(results);
                false
            }
            Written::End => true,
        };
        // Whole record batches, and at the end the rest; what is left waits for the next batch
        // (one drain per message, not one per record batch: a GPU batch holds 16 of them).
        let mut from = 0;
        while pending.len() - from >= rows || (end && from < pending.len()) {
            let to = (from + rows).min(pending.len());
            file.write(record_batch(plan, schema, written, &pending[from..to])?)?;
            written += (to - from) as u64;
            from = to;
        }
        pending.drain(..from);
        if end {
            return file.finish();
        }
    }
    // The channel closed without `End`: the run stopped; dropping the file removes it.
    Ok(Vec::new())
}

/// Where the writer thread puts record batches: a result file, or memory.
enum Rows {
    File(ResultFile),
    Memory(Vec<RecordBatch>),
}

impl Rows {
    fn write(&mut self, batch: RecordBatch) -> Result<()> {
        match self {
            Rows::File(f) => f.write(&batch),
            Rows::Memory(held) => {
                held.push(batch);
                Ok(())
            }
        }
    }

    /// Finishes the file (nothing is returned), or returns the batches held.
    fn finish(self) -> Result<Vec<RecordBatch>> {
        match self {
            Rows::File(f) => f.finish().map(|()| Vec::new()),
            Rows::Memory(held) => Ok(held),
        }
    }
}

/// The schema of the rows with the metadata every result file of them carries.
fn schema_of_rows(out: &Output) -> Result<Arc<Schema>> {
    with_identity(&*schema(out.plan, out.provenance)?, out.identity)
}

/// Refuses to hold a plan's rows in memory ([`Sink::Memory`]) when they, with the run's own
/// estimate, would exceed `[limits] max_memory_bytes`.
fn check_held_rows(plan: &Plan) -> Result<()> {
    let size = &plan.size;
    let rows_bytes = size.runs.saturating_mul(size.row_bytes);
    let run_bytes = size.largest_memory(plan.design_axes.len() as u64).total();
    let max = plan.study.limits.max_memory_bytes;
    if rows_bytes.saturating_add(run_bytes) <= max {
        return Ok(());
    }
    Err(Error::input(
        &plan.study.path,
        crate::study::limits::over(
            "the results held in memory",
            &format!(
                "{} runs of {} B a row ({}) and the run's own {}",
                size.runs,
                size.row_bytes,
                crate::study::limits::bytes_label(rows_bytes),
                crate::study::limits::bytes_label(run_bytes)
            ),
            format!("{} B", rows_bytes.saturating_add(run_bytes)),
            "max_memory_bytes",
            max,
        ) + "; or write the results to a file or dataset (`hydrogas run -o`)",
    ))
}

/// Writes every run of `out`: the one result file, this process's shard of the dataset, or
/// (`memory`) the record batches returned.
fn write_all<R: CpuPrecision>(
    out: &Output,
    memory: bool,
    counts: &mut Counts,
) -> Result<Vec<RecordBatch>> {
    let job = Job::<R> {
        out,
        prepared: Prepared::<R>::new(out.plan),
        prepared_f32: matches!(out.engine, Engine::Gpu(..)).then(|| Prepared::<f32>::new(out.plan)),
    };
    match out.dataset {
        None => job.write_range((!memory).then_some(out.target), 0..out.plan.runs(), counts),
        Some(d) => write_dataset(&job, out.target.path(), d, counts).map(|()| Vec::new()),
    }
}

/// Writes this shard's parts into dataset `dir`: the [`Shard`] says which parts a resume keeps
/// and records each part written.
fn write_dataset<R: CpuPrecision>(
    job: &Job<R>,
    dir: &Path,
    d: &Split,
    counts: &mut Counts,
) -> Result<()> {
    let mut shard = Shard::claim(dir, d, job.out.identity, &|w| job.out.observer.warning(w))?;
    for i in shard.parts() {
        match shard.part(i)? {
            Part::Kept(runs) => {
                let plan = job.out.plan;
                job.out.progress.tick(
                    runs.end - runs.start,
                    runs.map(|i| plan.run_steps(i) as u64).sum(),
                );
            }
            Part::Write { runs, target } => {
                job.write_range(Some(&target), runs, counts)?;
                shard.written(i)?;
            }
        }
    }
    shard.complete()
}
