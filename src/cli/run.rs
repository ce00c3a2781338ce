//! `hydrogas run`: study → Arrow file, with a closing summary; the run itself is
//! [`hydrogas::run::run_study`].

use super::interrupt::Interrupt;
use hydrogas::engine::Precision;
use hydrogas::error::{Error, Result};
use hydrogas::output::file::Format;
pub use hydrogas::run::run_log_path;
use hydrogas::run::{run_study, Backend, Observer, Progress, RunOptions, Sink, Split, Stop};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;

#[allow(clippy::too_many_arguments)]
pub fn run(
    study_path: &Path,
    output: &Path,
    backend: Backend,
    precision: Precision,
    threads: Option<usize>,
    batch_runs: Option<u64>,
    quiet: bool,
    dataset: Option<Split>,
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
    let sink = match dataset {
        None => Sink::File(output.to_path_buf()),
        Some(d) => Sink::Dataset(output.to_path_buf(), d),
    };
    let printer = Printer::new(quiet)?;
    let options = RunOptions {
        backend,
        precision,
        threads,
        batch_runs,
        format,
        // A terminal's bar is redrawn after every batch.
        progress_every_s: if printer.terminal {
            0.0
        } else {
            progress_every_s
        },
        quiet,
    };
    let summary = run_study(&plan, &options, &sink, &printer)?;
    let shown = summary.output.display();
    if let Some(Stop { name, signal }) = summary.stopped {
        printer.end_line();
        eprintln!(
            "{}",
            match &sink {
                Sink::File(_) => format!(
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
        let counts: Vec<String> = summary
            .counts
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
            summary.wall_s,
            summary.adapter,
            summary.engine,
            summary.counts.run_steps as f64 / summary.wall_s,
            plan.runs() as f64 / summary.wall_s,
            shown
        );
        if let Some(startup) = &summary.gpu_startup {
            eprintln!("{}", startup.summary());
        }
    }
    Ok(())
}

/// What `hydrogas run` shows on stderr: notes and progress unless `--quiet`, warnings always.
/// Progress is a bar redrawn after every batch on a terminal (runs done, runs/s, time left),
/// and otherwise (a batch log) a plain line at most every `--progress-every` seconds. A stop
/// signal ([`Interrupt`]) stops the run.
struct Printer {
    quiet: bool,
    terminal: bool,
    interrupt: Interrupt,
}

impl Printer {
    /// Installs the stop signals' handlers for the rest of the process.
    fn new(quiet: bool) -> Result<Printer> {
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
        let elapsed = p.elapsed_s.max(1e-9);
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
