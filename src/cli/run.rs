//! `hydrogas run`: study → Arrow file, with a closing summary; the run itself is
//! [`hydrogas::run::run_study`].

use super::interrupt::Interrupt;
use hydrogas::engine::Precision;
use hydrogas::error::{Error, Result};
use hydrogas::output::dataset::Split;
use hydrogas::output::file::Format;
use hydrogas::run::{run_study, Backend, Observer, Progress, RunOptions, RunSummary, Sink, Stop};
use hydrogas::study::plan::Plan;
use hydrogas::study::points::PointsSource;
use hydrogas::study::Study;
use std::path::{Path, PathBuf};

/// What `hydrogas run` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    /// Design points: a CSV, Parquet or Arrow table of one row per design and one column
    /// per dotted parameter path (for a study without `[points]` or `[sample]`).
    #[arg(long)]
    points: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The engine a study runs on and how it reports: the options `run`, `sensitivity` and
/// `optimize` share.
#[derive(clap::Args, Debug)]
pub struct EngineArgs {
    /// Where the runs are computed.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Number type of the CPU engine: f32 (as the GPU computes) or f64 (the GPU engine is f32).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub precision: Precision,
    /// Worker threads (default: all cores; at most four per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Runs per engine batch (default: on the CPU up to 4096 runs and 10^8 run-steps, on a GPU
    /// up to 262144 runs; at most 2^20).
    #[arg(long)]
    pub batch_runs: Option<u64>,
    /// `-q` (a global option): no notes, progress or summary on stderr.
    #[arg(skip)]
    pub quiet: bool,
    /// When stderr is not a terminal, a progress line at most every this many seconds.
    #[arg(long, default_value_t = 10.0)]
    pub progress_every: f64,
}

/// Seconds between two redraws of the progress bar on a terminal.
pub const TERMINAL_REDRAW_S: f64 = 0.2;

impl EngineArgs {
    /// The run options of these arguments for results stored as `format`, progress redrawn
    /// after every batch on a terminal.
    pub fn options(&self, format: Format, terminal: bool) -> Result<RunOptions> {
        if self.batch_runs == Some(0) {
            return Err(Error::Input {
                file: "command line".into(),
                message: "argument `--batch-runs`: expected at least 1 run per batch, got 0".into(),
            });
        }
        Ok(RunOptions {
            backend: self.backend,
            precision: self.precision,
            threads: self.threads,
            batch_runs: self.batch_runs,
            format,
            progress_every_s: if terminal {
                TERMINAL_REDRAW_S
            } else {
                self.progress_every
            },
            // The engines' own warnings (a GPU batch rerun on the CPU) show also under `-q`.
            quiet: false,
        })
    }
}

/// How `run` and `sensitivity` run a study: the engine, the output and a dataset directory's
/// parts and shards.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Output file (Arrow IPC, or Parquet for `.parquet`), or a dataset directory `DIR/`.
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Runs per part of a dataset directory (`-o DIR/`).
    #[arg(long)]
    pub part_runs: Option<u64>,
    /// This process's shard of the dataset, K/N (default: from SLURM_ARRAY_TASK_ID,
    /// JOB_COMPLETION_INDEX with --shards, AWS_BATCH_JOB_ARRAY_INDEX, else 0/1).
    #[arg(long)]
    pub shard: Option<String>,
    /// Number of shards of a Kubernetes Indexed Job (with JOB_COMPLETION_INDEX).
    #[arg(long)]
    pub shards: Option<u64>,
    /// Keep the dataset's whole parts and write the missing or damaged ones.
    #[arg(long)]
    pub resume: bool,
    /// How results are stored (default: Parquet for `-o NAME.parquet`, else Arrow IPC).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
}

impl RunArgs {
    /// The dataset split `-o DIR/` asks for (shard from the arguments or the environment),
    /// or None for a single file; the dataset arguments without a directory are refused.
    fn split(&self) -> Result<Option<Split>> {
        let cli = |message: &str| Error::Input {
            file: "command line".into(),
            message: message.into(),
        };
        let is_dataset = self.output.to_string_lossy().ends_with('/')
            || self.output.is_dir()
            || self.part_runs.is_some();
        if !is_dataset {
            if self.shard.is_some() || self.shards.is_some() || self.resume {
                return Err(cli("arguments `--shard`, `--shards` and `--resume` apply to a dataset directory; expected `-o DIR/`"));
            }
            return Ok(None);
        }
        let (shard, shards) =
            hydrogas::output::dataset::shard(self.shard.as_deref(), self.shards, |k| {
                std::env::var(k).ok()
            })?;
        let part_runs = self
            .part_runs
            .unwrap_or(hydrogas::output::dataset::DEFAULT_PART_RUNS);
        if part_runs == 0 {
            return Err(cli(
                "argument `--part-runs`: expected at least 1 run per part",
            ));
        }
        Ok(Some(Split {
            part_runs,
            shard,
            shards,
            resume: self.resume,
        }))
    }
}

/// `hydrogas run`: the study, with the design points of `--points` if given, run as its
/// [`RunArgs`] say ([`run_plan`]).
pub fn run(a: &Args) -> Result<()> {
    run_plan(&plan_with_points(&a.study, a.points.as_deref())?, &a.run).map(|_| ())
}

/// The plan of the study at `study_path`, with its design points from the file `points`
/// (`--points`) when given.
pub fn plan_with_points(study_path: &Path, points: Option<&Path>) -> Result<Plan> {
    let mut study = Study::load(study_path)?;
    if let Some(file) = points {
        let key = "argument `--points`";
        let source = PointsSource::File {
            named: file.display().to_string(),
            path: file.to_path_buf(),
            key: key.into(),
        };
        study = study.with_points(source, key)?;
    }
    Plan::new(study)
}

/// Runs `plan` as `args` say, printing a closing summary unless quiet, and returns what the
/// run did (a stopped run is the error [`Error::Interrupted`]).
pub fn run_plan(plan: &Plan, args: &RunArgs) -> Result<RunSummary> {
    let dataset = args.split()?;
    let (output, quiet) = (args.output.as_path(), args.engine.quiet);
    let format = output_format(output, args.format, dataset.is_some())?;
    let sink = match dataset {
        None => Sink::File(output.to_path_buf()),
        Some(d) => Sink::Dataset(output.to_path_buf(), d),
    };
    let printer = Printer::new(quiet)?;
    let options = args.engine.options(format, printer.terminal)?;
    let summary = run_study(plan, &options, &sink, &printer)?;
    let shown = summary.output.display();
    if let Some(Stop { name, signal }) = summary.stopped {
        printer.end_line();
        eprintln!(
            "{}",
            match &sink {
                Sink::File(_) | Sink::Memory => format!(
                    "{name}: stopped; {shown} not written (a single file is all or nothing: `-o DIR/` keeps finished parts)"
                ),
                Sink::Dataset(..) => format!(
                    "{name}: stopped; this run finished {} parts ({} runs of the shard's {}), kept in {shown}; the part in flight was discarded; run again with `--resume` to finish",
                    summary.counts.files,
                    summary.counts.runs,
                    summary.runs_to_do,
                ),
            }
        );
        return Err(Error::Interrupted { name, signal });
    }
    if !quiet {
        eprintln!(
            "{}: {} in {:.2} s on {} ({}): {:.3e} run-steps/s, {:.1} runs/s -> {}",
            hydrogas::text::terminal_safe(&plan.study.info.name),
            runs_written(plan.runs(), summary.runs_to_do, &summary.counts),
            summary.wall_s,
            summary.adapter,
            summary.engine,
            summary.counts.run_steps as f64 / summary.wall_s,
            summary.counts.runs as f64 / summary.wall_s,
            shown
        );
        if let Some(startup) = &summary.gpu_startup {
            eprintln!("{}", startup.summary());
        }
    }
    Ok(summary)
}

/// The runs a process wrote, for its summary line: "186 runs (all ok)", "1536 of 4608 runs in
/// this shard (1530 ok, 6 diverged)", and for a resumed run how many it wrote of its share.
fn runs_written(study_runs: u64, runs_to_do: u64, counts: &hydrogas::run::Counts) -> String {
    let nonzero: Vec<_> = counts.statuses.iter().filter(|(_, n)| *n > 0).collect();
    let statuses = match nonzero.as_slice() {
        [] => "none written".to_string(),
        [(s, _)] => format!("all {}", s.as_str()),
        many => many
            .iter()
            .map(|(s, n)| format!("{n} {}", s.as_str()))
            .collect::<Vec<_>>()
            .join(", "),
    };
    let share = if runs_to_do == study_runs {
        format!("{study_runs} runs")
    } else {
        format!("{runs_to_do} of {study_runs} runs in this shard")
    };
    if counts.runs == runs_to_do {
        format!("{share} ({statuses})")
    } else {
        format!(
            "{share}, {} written now ({statuses}; the rest were written before)",
            counts.runs
        )
    }
}

/// What `hydrogas run` shows on stderr: notes and progress unless `--quiet`, warnings always.
/// Progress is a bar as wide as the terminal, redrawn at most every [`TERMINAL_REDRAW_S`] as
/// the engines report run-steps inside a batch (share of the run-steps, runs done, run-steps/s,
/// time left), and otherwise (a batch log) a plain line at most every `--progress-every`
/// seconds. A stop signal ([`Interrupt`]) stops the run.
pub struct Printer {
    quiet: bool,
    pub terminal: bool,
    interrupt: Interrupt,
}

impl Printer {
    /// Installs the stop signals' handlers for the rest of the process.
    pub fn new(quiet: bool) -> Result<Printer> {
        use std::io::IsTerminal;
        Ok(Printer {
            quiet,
            terminal: std::io::stderr().is_terminal(),
            interrupt: Interrupt::install()?,
        })
    }

    /// Ends a redrawn terminal line before other messages.
    fn end_line(&self) {
        if self.terminal && !self.quiet {
            eprintln!();
        }
    }
}

impl Observer for Printer {
    fn note(&self, text: &str) {
        if !self.quiet {
            eprintln!("{text}");
        }
    }

    fn warning(&self, text: &str) {
        eprintln!("warning: {text}");
    }

    fn progress(&self, p: &Progress) {
        if self.quiet {
            return;
        }
        let (done, total) = (p.done, p.total.max(1));
        let rate = p.run_steps as f64 / p.elapsed_s.max(1e-9);
        let text = format!(
            "{:.1} % of the run-steps, {done}/{total} runs done, {rate:.2e} run-steps/s, {} left",
            100.0 * p.fraction(),
            duration_label(p.left_s())
        );
        draw(self.terminal, p.fraction(), &text);
        if self.terminal && done >= total {
            eprintln!();
        }
    }
    fn stop(&self) -> Option<Stop> {
        if !self.interrupt.raised() {
            return None;
        }
        match self.interrupt.check() {
            Err(Error::Interrupted { name, signal }) => Some(Stop { name, signal }),
            _ => None,
        }
    }

    fn gpu_start<T>(&self, start: impl FnOnce() -> T) -> T {
        super::quiet::without_driver_messages(self.quiet, start)
    }
}

/// A progress line for work that reports from many threads (the ride-limit search): a bar
/// redrawn on a terminal at most every [`TERMINAL_REDRAW_S`], else a plain line at most every
/// `every_s` seconds; nothing under `-q`. Work in phases (the ride-limit search's runs, then
/// its bisections) gives each its own bar, whose time left is measured from the phase's start.
pub struct Meter {
    terminal: bool,
    every_s: f64,
    state: std::sync::Mutex<MeterState>,
}

struct MeterState {
    /// When the line was last shown.
    shown: Option<std::time::Instant>,
    /// Whether it is left unfinished on the terminal.
    open: bool,
    phase: usize,
    phase_start: std::time::Instant,
    fraction: f64,
}

impl Meter {
    pub fn new(every_s: f64) -> Meter {
        use std::io::IsTerminal;
        Meter {
            terminal: std::io::stderr().is_terminal(),
            every_s,
            state: std::sync::Mutex::new(MeterState {
                shown: None,
                open: false,
                phase: 0,
                phase_start: std::time::Instant::now(),
                fraction: 0.0,
            }),
        }
    }

    /// Shows `what` at `fraction` done of `phase` with the time left at the rate so far (a
    /// report from a thread that lags behind another's never moves the bar back); `force`
    /// shows it whatever the time since the last.
    pub fn show(&self, phase: usize, fraction: f64, what: &str, force: bool) {
        if super::quiet::on() {
            return;
        }
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let now = std::time::Instant::now();
        if phase != st.phase {
            (st.phase, st.phase_start, st.fraction) = (phase, now, 0.0);
        }
        if fraction < st.fraction && !force {
            return;
        }
        st.fraction = st.fraction.max(fraction);
        let fraction = st.fraction;
        let every = if self.terminal {
            TERMINAL_REDRAW_S
        } else {
            self.every_s
        };
        if !force
            && st
                .shown
                .is_some_and(|t| now.duration_since(t).as_secs_f64() < every)
        {
            return;
        }
        let elapsed = now.duration_since(st.phase_start).as_secs_f64();
        let text = format!(
            "{what} ({:.1} %), {} left",
            100.0 * fraction,
            duration_label(hydrogas::run::time_left_s(elapsed, fraction))
        );
        draw(self.terminal, fraction, &text);
        st.shown = Some(now);
        st.open = self.terminal;
    }

    /// Ends an unfinished terminal line before other output.
    pub fn finish(&self) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.open {
            eprintln!();
            st.open = false;
        }
    }
}

/// A progress report on stderr: the bar redrawn in place on a terminal, else a plain line.
fn draw(terminal: bool, fraction: f64, text: &str) {
    if terminal {
        eprint!("\r{}", bar_line(fraction, text, terminal_columns()));
    } else {
        eprintln!("progress: {text}");
    }
}

/// The columns of the terminal standard error is on (`TIOCGWINSZ`), else `$COLUMNS`, else 80.
pub fn terminal_columns() -> usize {
    #[cfg(unix)]
    {
        // SAFETY: TIOCGWINSZ fills a winsize the call owns; fd 2 is only read.
        let mut size: libc::winsize = unsafe { std::mem::zeroed() };
        if unsafe { libc::ioctl(2, libc::TIOCGWINSZ, &mut size) } == 0 && size.ws_col > 0 {
            return size.ws_col as usize;
        }
    }
    std::env::var("COLUMNS")
        .ok()
        .and_then(|c| c.trim().parse().ok())
        .filter(|&c| c > 0)
        .unwrap_or(80)
}

/// A progress line of exactly `columns - 1` characters (so that redrawing it with a carriage
/// return never wraps): a bar `[####....]` as wide as the text leaves room for (10 to 40
/// cells), then the text, shortened with `…` on a narrow terminal.
pub fn bar_line(fraction: f64, text: &str, columns: usize) -> String {
    let room = columns.saturating_sub(1).max(12);
    let text_len = text.chars().count();
    let cells = room
        .saturating_sub(text_len + 3)
        .clamp(10, 40)
        .min(room - 2);
    let filled = ((fraction.clamp(0.0, 1.0) * cells as f64).floor() as usize).min(cells);
    let mut line = format!("[{}{}]", "#".repeat(filled), ".".repeat(cells - filled));
    let left = room - line.chars().count();
    if left > 1 {
        line.push(' ');
        if text_len < left {
            line.push_str(text);
        } else {
            line.extend(text.chars().take(left - 2));
            line.push('…');
        }
    }
    let pad = room.saturating_sub(line.chars().count());
    line.extend(std::iter::repeat_n(' ', pad));
    line
}

/// A time span for people: `42 s`, `12 min 05 s`, `3 h 07 min`.
pub fn duration_label(s: f64) -> String {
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

#[cfg(test)]
mod tests {
    use super::{duration_label, runs_written};

    #[test]
    fn the_summary_line_says_whose_runs_were_written() {
        use hydrogas::model::vehicle::Status;
        use hydrogas::run::Counts;
        let counts = |ok: u64, diverged: u64| Counts {
            statuses: [
                (Status::Ok, ok),
                (Status::Diverged, diverged),
                (Status::NoEquilibrium, 0),
                (Status::Invalid, 0),
            ],
            run_steps: 0,
            runs: ok + diverged,
            files: 0,
        };
        assert_eq!(runs_written(186, 186, &counts(186, 0)), "186 runs (all ok)");
        assert_eq!(
            runs_written(4608, 1536, &counts(1530, 6)),
            "1536 of 4608 runs in this shard (1530 ok, 6 diverged)"
        );
        assert_eq!(
            runs_written(4608, 1536, &counts(500, 0)),
            "1536 of 4608 runs in this shard, 500 written now (all ok; the rest were written before)"
        );
    }

    #[test]
    fn the_progress_line_fits_the_terminal() {
        use super::bar_line;
        let text =
            "33.3 % of the run-steps, 1536/4608 runs done, 2.05e7 run-steps/s, 1 min 15 s left";
        for columns in [12, 20, 40, 60, 80, 100, 200] {
            let line = bar_line(0.333, text, columns);
            assert_eq!(
                line.chars().count(),
                columns.max(13) - 1,
                "{columns}: {line}"
            );
            assert!(line.starts_with('['), "{line}");
        }
        let wide = bar_line(0.5, text, 200);
        assert!(
            wide.contains(text) && wide.contains("[####################....................]"),
            "{wide}"
        );
        let narrow = bar_line(0.5, text, 60);
        assert!(narrow.ends_with('…'), "{narrow}");
        assert!(bar_line(1.0, "done", 80).starts_with(&format!("[{}]", "#".repeat(40))));
        assert!(bar_line(0.0, "none", 80).starts_with(&format!("[{}]", ".".repeat(40))));
    }

    #[test]
    fn time_left_reads_in_seconds_minutes_or_hours() {
        assert_eq!(duration_label(42.4), "42 s");
        assert_eq!(duration_label(59.6), "1 min 00 s");
        assert_eq!(duration_label(725.0), "12 min 05 s");
        assert_eq!(duration_label(11_220.0), "3 h 07 min");
        assert_eq!(duration_label(f64::INFINITY), "unknown time");
    }
}
