//! `hydrogas run`: study → Arrow file, with a closing summary.

use super::interrupt::Interrupt;
use super::{thread_pool, Backend};
use hydrogas::engine::cpu::CpuPrecision;
use hydrogas::engine::cpu::Prepared;
use hydrogas::engine::gpu::GpuEngine;
use hydrogas::engine::{run_batch, Engine};
use hydrogas::engine::{Precision, Status};
use hydrogas::error::{Error, Result};
use hydrogas::output::arrow::{record_batch, schema, Provenance};
use hydrogas::output::dataset::{
    manifest_path, part_path, part_range, sha256_file, shard_parts, survey, with_identity,
    write_manifest, Identity, Manifest,
};
use hydrogas::output::file::{Format, ResultFile, ROWS_PER_RECORD_BATCH};
use hydrogas::output::target::{write_atomic, Outputs, Target};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[allow(clippy::too_many_arguments)]
pub fn run(
    study_path: &Path,
    output: &Path,
    backend: Backend,
    precision: Precision,
    threads: Option<usize>,
    batch_runs: Option<u64>,
    quiet: bool,
    dataset: Option<DatasetArgs>,
    progress_every_s: f64,
    format: Option<Format>,
) -> Result<()> {
    if batch_runs == Some(0) {
        return Err(Error::Input {
            file: "command line".into(),
            message: "argument `--batch-runs`: expected at least 1 run per batch, got 0".into(),
        });
    }
    let format = output_format(output, format, dataset.is_some())?;
    let plan = Plan::new(Study::load(study_path)?)?;
    // Where the results and the log go, checked before anything runs: never over an input,
    // a special file (but /dev/null) or through a symlink.
    let mut outputs = Outputs::of_plan(&plan);
    let (target, log) = match &dataset {
        None => {
            let target = outputs.file(output, "argument `-o`")?;
            let log = match &target {
                Target::Null => None,
                Target::File(p) => Some(outputs.file(&run_log_path(p), "the run log")?),
            };
            (target, log)
        }
        Some(d) => {
            let dir = outputs.dir(output, "argument `-o`")?;
            let log = dir.join(format!("_run-{:04}-of-{:04}.json", d.shard, d.shards));
            (Target::File(dir), Some(Target::File(log)))
        }
    };
    let interrupt = Interrupt::install()?;
    let engine = choose_engine(backend, precision, quiet)?;
    let pool = thread_pool(threads)?;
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
    let batch = match (batch_runs, &engine) {
        (Some(runs), _) => Batch {
            runs: capped_batch_runs(runs),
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
        &plan,
        &provenance.precision,
        &provenance.backend,
        dataset.as_ref().map(|d| d.part_runs),
        format,
    )?;
    let start = Instant::now();
    let todo = match &dataset {
        None => plan.runs(),
        Some(d) => shard_parts(plan.runs(), d.part_runs, d.shard, d.shards)
            .into_iter()
            .map(|i| part_range(plan.runs(), d.part_runs, i).count() as u64)
            .sum(),
    };
    let progress = Progress::new(todo, progress_every_s, quiet);
    let out = Output {
        plan: &plan,
        target: &target,
        identity: &identity,
        provenance: &provenance,
        batch,
        engine: &engine,
        quiet,
        dataset: dataset.as_ref(),
        progress: &progress,
        interrupt: &interrupt,
        format,
    };
    let mut summary = Summary::new();
    let written = pool.install(|| match precision {
        Precision::F32 => write_all::<f32>(&out, &mut summary),
        Precision::F64 => write_all::<f64>(&out, &mut summary),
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
    let stopped = match written {
        Ok(()) => None,
        Err(Error::Interrupted { name, signal }) => Some((name, signal)),
        Err(e) => return Err(e),
    };
    let log = match (&dataset, stopped) {
        // An interrupted single file is discarded; there is nothing for a log to describe.
        (None, Some(_)) => None,
        // A resume that found every part whole keeps the log of the run that wrote them.
        (Some(_), None) if summary.files == 0 => None,
        _ => log,
    };
    if let Some(log) = log {
        write_run_log(
            &log,
            &plan,
            &summary,
            wall_s,
            &provenance.adapter,
            &engine_label,
            stopped.map(|(name, _)| name),
        )?;
    }
    let shown = target.path().display();
    if let Some((name, signal)) = stopped {
        progress.end_line();
        eprintln!(
            "{}",
            match &dataset {
                None => format!(
                    "{name}: stopped; {shown} not written (a single file is all or nothing: `-o DIR/` keeps finished parts)"
                ),
                Some(_) => format!(
                    "{name}: stopped; this run finished {} parts ({} runs of the shard's {}), kept in {shown}; the part in flight was discarded; run again with `--resume` to finish",
                    summary.files,
                    summary.runs,
                    todo,
                ),
            }
        );
        return Err(Error::Interrupted { name, signal });
    }
    if !quiet {
        let counts: Vec<String> = summary
            .statuses
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(s, n)| format!("{n} {}", s.as_str()))
            .collect();
        eprintln!(
            "{}: {} runs ({}) in {:.2} s on {} ({}): {:.3e} run-steps/s, {:.1} runs/s -> {}",
            hydrogas::text::terminal_safe(&plan.study.info.name),
            plan.runs(),
            counts.join(", "),
            wall_s,
            provenance.adapter,
            engine_label,
            summary.run_steps as f64 / wall_s,
            plan.runs() as f64 / wall_s,
            shown
        );
    }
    Ok(())
}

/// The run's log next to its results (`OUT.run.json`; in a dataset, one per shard): wall time,
/// throughput, engine and the count of each status. Kept out of the result file so that its
/// bytes depend on the study alone; `hydrogas report` reads it.
fn write_run_log(
    target: &Target,
    plan: &Plan,
    summary: &Summary,
    wall_s: f64,
    adapter: &str,
    engine: &str,
    interrupted_by: Option<&str>,
) -> Result<()> {
    let statuses: serde_json::Map<String, serde_json::Value> = summary
        .statuses
        .iter()
        .map(|(s, n)| (s.as_str().to_string(), (*n).into()))
        .collect();
    let mut log = serde_json::json!({
        "study": plan.study.info.name,
        "runs": plan.runs(),
        "runs_done": summary.runs,
        "run_steps": summary.run_steps,
        "wall_s": wall_s,
        "run_steps_per_s": summary.run_steps as f64 / wall_s,
        "adapter": adapter,
        "engine": engine,
        "statuses": statuses,
    });
    if let Some(name) = interrupted_by {
        log["interrupted_by"] = name.into();
    }
    let text = serde_json::to_string_pretty(&log).map_err(|e| Error::Run(e.to_string()))?;
    write_atomic(target, text.as_bytes(), "the run log")
}

/// Where the run log of result file `output` lives.
pub fn run_log_path(output: &Path) -> std::path::PathBuf {
    let mut name = output.file_name().unwrap_or_default().to_os_string();
    name.push(".run.json");
    output.with_file_name(name)
}

/// `cpu`: the CPU engine. `gpu`: any adapter, software included; none is exit 1. `auto`: a
/// hardware adapter if there is one, else the CPU engine, saying which.
pub fn choose_engine(backend: Backend, precision: Precision, quiet: bool) -> Result<Engine> {
    match backend {
        Backend::Cpu => Ok(Engine::Cpu),
        Backend::Gpu => {
            if precision == Precision::F64 {
                return Err(Error::Input {
                    file: "command line".into(),
                    message: "argument `--precision`: the GPU engine computes in f32; expected `f32` with `--backend gpu` (f64 runs on `--backend cpu`)".into(),
                });
            }
            let g = super::quiet::without_driver_messages(quiet, || GpuEngine::new(true))
                .map_err(|e| Error::Run(format!("--backend gpu: {e}")))?;
            if !quiet {
                eprintln!("backend gpu: {}", g.adapter.label());
            }
            Ok(Engine::Gpu(Box::new(g), false))
        }
        Backend::Auto => {
            if precision == Precision::F64 {
                if !quiet {
                    eprintln!("backend auto: f64 runs on the CPU engine");
                }
                return Ok(Engine::Cpu);
            }
            match super::quiet::without_driver_messages(quiet, || GpuEngine::new(false)) {
                Ok(g) => {
                    if !quiet {
                        eprintln!("backend auto: {}", g.adapter.label());
                    }
                    Ok(Engine::Gpu(Box::new(g), true))
                }
                Err(e) => {
                    if !quiet {
                        eprintln!("backend auto: {e}; running on the CPU engine");
                    }
                    Ok(Engine::Cpu)
                }
            }
        }
    }
}

/// Counts of the runs written (a part discarded on a stop signal counts for nothing).
pub struct Summary {
    pub statuses: [(Status, u64); 4],
    pub run_steps: u64,
    pub runs: u64,
    /// Result files (parts) finished.
    pub files: u64,
}

impl Summary {
    fn new() -> Summary {
        Summary {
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

    fn add(&mut self, other: &Summary) {
        self.runs += other.runs;
        self.files += other.files;
        self.run_steps += other.run_steps;
        for ((_, n), (_, m)) in self.statuses.iter_mut().zip(&other.statuses) {
            *n += m;
        }
    }
}

/// Progress on stderr: on a terminal a bar redrawn after every batch (runs done, runs/s,
/// time left); otherwise (a batch log) a plain line at most every `every_s` seconds. Nothing
/// with `--quiet`.
pub struct Progress {
    total: u64,
    /// Runs done and when the last line was written.
    state: std::sync::Mutex<(u64, Instant)>,
    start: Instant,
    every_s: f64,
    terminal: bool,
    quiet: bool,
}

impl Progress {
    pub fn new(total: u64, every_s: f64, quiet: bool) -> Progress {
        use std::io::IsTerminal;
        let now = Instant::now();
        Progress {
            total,
            state: std::sync::Mutex::new((0, now)),
            start: now,
            every_s,
            terminal: std::io::stderr().is_terminal(),
            quiet,
        }
    }

    /// Ends a redrawn terminal line before other messages.
    fn end_line(&self) {
        if self.terminal && !self.quiet {
            eprintln!();
        }
    }

    /// `runs` more runs are done.
    fn tick(&self, runs: u64) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.0 += runs;
        if self.quiet {
            return;
        }
        let now = Instant::now();
        if !self.terminal && now.duration_since(state.1).as_secs_f64() < self.every_s {
            return;
        }
        state.1 = now;
        let (done, total) = (state.0, self.total.max(1));
        let elapsed = now.duration_since(self.start).as_secs_f64().max(1e-9);
        let rate = done as f64 / elapsed;
        let left = if rate > 0.0 {
            (total.saturating_sub(done)) as f64 / rate
        } else {
            f64::INFINITY
        };
        let fraction = done as f64 / total as f64;
        let line = format!(
            "progress: {done}/{total} runs ({:.1} %), {rate:.1} runs/s, {} left",
            100.0 * fraction,
            duration_label(left)
        );
        if self.terminal {
            const WIDTH: usize = 30;
            let filled = ((fraction.clamp(0.0, 1.0) * WIDTH as f64) as usize).min(WIDTH);
            let bar = format!("[{}{}]", "#".repeat(filled), ".".repeat(WIDTH - filled));
            eprint!("\r{bar} {line}   ");
            if done >= total {
                eprintln!();
            }
        } else {
            eprintln!("{line}");
        }
    }
}

/// A time span for people: `42 s`, `12 min 05 s`, `3 h 07 min`.
fn duration_label(s: f64) -> String {
    if !s.is_finite() {
        return "unknown time".into();
    }
    let s = s.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

/// Most runs one engine batch holds, whatever `--batch-runs` asks: a batch's results stay in
/// memory until written (2^20 runs are about 0.3 GiB), and the bytes do not depend on it.
const MAX_BATCH_RUNS: u64 = 1 << 20;

/// `--batch-runs`, capped at [`MAX_BATCH_RUNS`] with a warning.
fn capped_batch_runs(runs: u64) -> u64 {
    if runs > MAX_BATCH_RUNS {
        eprintln!(
            "warning: argument `--batch-runs {runs}`: more than {MAX_BATCH_RUNS} runs per batch would hold their results in memory at once; using {MAX_BATCH_RUNS}"
        );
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
    /// The end of the batch that starts at run `first`, at most `end`.
    fn end(&self, plan: &Plan, first: u64, end: u64) -> u64 {
        let last = (first + self.runs.max(1)).min(end);
        let Some(cap) = self.run_steps else {
            return last;
        };
        let (mut stop, mut steps) = (first, 0u64);
        while stop < last && (steps < cap || stop - first < self.min_runs) {
            steps += plan.run_steps(stop) as u64;
            stop += 1;
        }
        stop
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
    dataset: Option<&'a DatasetArgs>,
    progress: &'a Progress,
    interrupt: &'a Interrupt,
    format: Format,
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
    fn write_range(
        &self,
        output: &Target,
        runs: std::ops::Range<u64>,
        summary: &mut Summary,
    ) -> Result<()> {
        let plan = self.out.plan;
        let schema = with_identity(&*schema(plan, self.out.provenance)?, self.out.identity)?;
        let file = ResultFile::create_as(output, &schema, self.out.format)?;
        let mut counts = Summary::new();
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
        })?;
        counts.files = 1;
        summary.add(&counts);
        Ok(())
    }

    /// Computes `runs` batch by batch, counting them and handing each to the writer.
    fn compute(
        &self,
        runs: std::ops::Range<u64>,
        counts: &mut Summary,
        batches: &std::sync::mpsc::SyncSender<Written>,
    ) -> Result<()> {
        let plan = self.out.plan;
        let mut first = runs.start;
        while first < runs.end {
            self.out.interrupt.check()?;
            let last = self.out.batch.end(plan, first, runs.end);
            let results = run_batch(
                plan,
                self.out.engine,
                &self.prepared,
                self.prepared_f32.as_ref(),
                first..last,
                self.out.quiet,
                &|| self.out.interrupt.raised(),
            );
            // A stop signal wins over whatever the batch returned (a GPU batch abandoned for it).
            self.out.interrupt.check()?;
            let results = results?;
            self.out.progress.tick(results.len() as u64);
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
    Batch(Vec<hydrogas::engine::RunResult>),
    /// Every run is computed: finish the file.
    End,
}

/// The writer thread: rows from `first_run` on, in record batches of
/// [`ROWS_PER_RECORD_BATCH`], finished on [`Written::End`] and discarded if the channel closes
/// without it.
fn write_rows(
    plan: &Plan,
    schema: &std::sync::Arc<arrow::datatypes::Schema>,
    mut file: ResultFile,
    first_run: u64,
    received: std::sync::mpsc::Receiver<Written>,
) -> Result<()> {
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
            file.write(&record_batch(plan, schema, written, &pending[from..to])?)?;
            written += (to - from) as u64;
            from = to;
        }
        pending.drain(..from);
        if end {
            return file.finish();
        }
    }
    // The channel closed without `End`: the run stopped; dropping the file removes it.
    Ok(())
}

fn write_all<R: CpuPrecision>(out: &Output, summary: &mut Summary) -> Result<()> {
    let job = Job::<R> {
        out,
        prepared: Prepared::<R>::new(out.plan),
        prepared_f32: matches!(out.engine, Engine::Gpu(..)).then(|| Prepared::<f32>::new(out.plan)),
    };
    match out.dataset {
        None => job.write_range(out.target, 0..out.plan.runs(), summary),
        Some(d) => write_dataset(&job, out.target.path(), d, summary),
    }
}

/// The format of the results: `--format`, else what a single file's name asks for
/// ([`Format::named`]); a file named for the other format is refused.
fn output_format(output: &Path, flag: Option<Format>, dataset: bool) -> Result<Format> {
    match (flag, Format::named(output)) {
        (Some(f), Some(n)) if !dataset && f != n => Err(Error::Input {
            file: "command line".into(),
            message: format!(
                "argument `--format {}`: the output `{}` is named for {}; expected a name ending in `.{}`",
                f.extension(),
                output.display(),
                n.extension(),
                f.extension()
            ),
        }),
        (Some(f), _) => Ok(f),
        (None, _) if dataset => Ok(Format::Arrow),
        (None, n) => Ok(n.unwrap_or(Format::Arrow)),
    }
}

/// How a dataset directory is split and whether an earlier run is continued.
pub struct DatasetArgs {
    pub part_runs: u64,
    pub shard: u64,
    pub shards: u64,
    pub resume: bool,
}

/// Holds shard `shard`'s lock file in `dir` until the process ends (the kernel releases it on
/// any exit, SIGKILL included): a second process on the same shard is told it is in use.
fn lock_shard(dir: &Path, d: &DatasetArgs) -> Result<std::fs::File> {
    let path = dir.join(format!("_shard-{:04}.lock", d.shard));
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        // On a read-only location an existing lock file still locks.
        .or_else(|_| std::fs::File::open(&path))
        .map_err(|e| Error::input(&path, format!("cannot create the shard's lock file: {e}")))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::Run(format!(
            "{}: shard {}/{} is in use by another process (it holds {}); expected one process per shard: wait for it to end, or stop it",
            dir.display(),
            d.shard,
            d.shards,
            path.display()
        ))),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::Run(format!(
            "{}: cannot lock: {e}",
            path.display()
        ))),
    }
}

/// Claims this shard of the dataset in `dir`: under the directory's lock (so two processes
/// starting at once see each other), checks that the directory is new, empty or a dataset of
/// the same identity and split, takes the shard's lock (nothing is created in a directory that
/// is refused) and returns the shard's manifest — a fresh one, written now, or with `resume` the
/// one there — with the lock, held until it is dropped.
fn claim_shard(
    dir: &Path,
    d: &DatasetArgs,
    identity: &Identity,
) -> Result<(PathBuf, Manifest, std::fs::File)> {
    let dir_file = std::fs::File::open(dir)
        .map_err(|e| Error::input(dir, format!("cannot open the dataset directory: {e}")))?;
    dir_file
        .lock()
        .map_err(|e| Error::Run(format!("{}: cannot lock: {e}", dir.display())))?;
    let s = survey(dir)?;
    match s.identity(dir)? {
        Some((theirs, shards)) => {
            if theirs.format != identity.format
                && *theirs
                    == (Identity {
                        format: theirs.format,
                        ..identity.clone()
                    })
            {
                return Err(Error::input(
                    dir,
                    format!(
                        "holds {} parts of this study; expected {} (argument `--format`): resume with `--format {}`, or use another directory",
                        theirs.format.extension(),
                        identity.format.extension(),
                        theirs.format.extension()
                    ),
                ));
            }
            let diff = identity.differences(theirs, "for this run", "in the dataset");
            if !diff.is_empty() {
                return Err(Error::input(
                    dir,
                    format!(
                        "holds a dataset of another study or conditions ({}); expected the same study, parameters, profiles, precision, engine, part size and format: use another directory",
                        diff.join("; ")
                    ),
                ));
            }
            if shards != d.shards {
                return Err(Error::input(
                    dir,
                    format!(
                        "holds a dataset split into {shards} shards; expected `--shard K/{shards}` (this run asks for {}/{}): one split per directory",
                        d.shard, d.shards
                    ),
                ));
            }
            s.refuse_strays(dir)?;
            for o in &s.others {
                eprintln!(
                    "warning: {}: not a file of the dataset; left as it is",
                    o.display()
                );
            }
        }
        None => {
            if let Some(f) = s
                .parts
                .values()
                .chain(&s.stray_results)
                .chain(&s.others)
                .next()
            {
                return Err(Error::input(
                    dir,
                    format!(
                        "is not empty and holds no hydrogas dataset (it has {}); expected a new or empty directory, or a dataset of this study",
                        f.file_name().unwrap_or_default().to_string_lossy()
                    ),
                ));
            }
        }
    }
    let mpath = manifest_path(dir, d.shard, d.shards);
    let old = s.manifests.into_iter().find(|(p, _)| *p == mpath);
    if old.is_some() && !d.resume {
        return Err(Error::input(
            dir,
            "already holds this shard of the study; add `--resume` to complete it, or use another directory",
        ));
    }
    let lock = lock_shard(dir, d)?;
    match old {
        Some((_, old)) => Ok((mpath, old, lock)),
        None => {
            let fresh = Manifest {
                identity: identity.clone(),
                shard: d.shard,
                shards: d.shards,
                parts: Default::default(),
                sha256: Default::default(),
                complete: false,
            };
            write_manifest(&mpath, &fresh)?;
            Ok((mpath, fresh, lock))
        }
    }
}

/// Writes this shard's parts into `dir`, recording each finished part and its SHA-256 in the
/// shard's manifest; with `resume`, parts whose bytes still match the manifest are kept and the
/// others (missing, damaged, replaced) are written again. The manifest is rewritten only when
/// something changed.
fn write_dataset<R: CpuPrecision>(
    job: &Job<R>,
    dir: &Path,
    d: &DatasetArgs,
    summary: &mut Summary,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Error::input(
            dir,
            format!("cannot create the dataset directory (argument `-o`): {e}"),
        )
    })?;
    let (mpath, mut manifest, _lock) = claim_shard(dir, d, job.out.identity)?;
    for i in manifest.shard_parts() {
        let range = manifest.part_range(i);
        if d.resume && manifest.part_is_intact(dir, i) {
            job.out.progress.tick(range.end - range.start);
            continue;
        }
        let recorded = manifest.parts.remove(&i).is_some() | manifest.sha256.remove(&i).is_some();
        if recorded || manifest.complete {
            manifest.complete = false;
            write_manifest(&mpath, &manifest)?;
        }
        let path = part_path(dir, i, manifest.identity.format);
        job.write_range(&Target::File(path.clone()), range.clone(), summary)?;
        let hash = sha256_file(&path)
            .map_err(|e| Error::Run(format!("{}: reading the part back: {e}", path.display())))?;
        manifest.parts.insert(i, range.end - range.start);
        manifest.sha256.insert(i, hash);
        write_manifest(&mpath, &manifest)?;
    }
    if !manifest.complete {
        manifest.complete = true;
        write_manifest(&mpath, &manifest)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::duration_label;

    #[test]
    fn time_left_reads_in_seconds_minutes_or_hours() {
        assert_eq!(duration_label(42.4), "42 s");
        assert_eq!(duration_label(59.6), "1 min 00 s");
        assert_eq!(duration_label(725.0), "12 min 05 s");
        assert_eq!(duration_label(11_220.0), "3 h 07 min");
        assert_eq!(duration_label(f64::INFINITY), "unknown time");
    }
}
