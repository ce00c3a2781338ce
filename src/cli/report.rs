//! `hydrogas report`: the page of [`hydrogas::report`] for a result file, written whole.

use super::common::read_results;
use hydrogas::analysis::summary::Robust;
use hydrogas::error::{Error, Result};
use hydrogas::output::target::{write_atomic, Outputs};
use hydrogas::report::{report as build, Input};
use hydrogas::run::run_log_path;
use std::path::PathBuf;

/// What `hydrogas report` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A result file of `hydrogas run` (its run log, `FILE.run.json`, is read when there).
    dataset: PathBuf,
    /// The HTML file to write.
    #[arg(short, long)]
    output: PathBuf,
    /// The column the fronts and best designs are per (default: `speed_kmh` when the
    /// results have several speeds).
    #[arg(long)]
    by: Option<String>,
    /// The statistic designs are reduced by over their runs in a group (default: `p95`
    /// when a design has several runs in a group, else each run stands alone).
    #[arg(long, value_enum)]
    robust: Option<Robust>,
}

pub fn report(a: &Args) -> Result<()> {
    let dataset = a.dataset.as_path();
    let log_path = run_log_path(dataset);
    let target = Outputs::new(&[dataset.to_path_buf(), log_path.clone()])
        .file(&a.output, "argument `-o`")?;
    let asked: Vec<(&str, String)> = a.by.iter().map(|b| ("by", b.clone())).collect();
    let (table, warnings) = read_results(&[dataset.to_path_buf()], &asked, |_| true)?;
    // The run log, if there is one: a regular file of at most 1 MiB (never a FIFO to wait on).
    let run_log = hydrogas::files::read_regular_file(&log_path, "the run log", 1 << 20)
        .ok()
        .and_then(|t| serde_json::from_slice::<serde_json::Value>(&t).ok());
    let page = build(Input {
        table,
        warnings: &warnings,
        run_log,
        run_log_name: log_path.display().to_string(),
        fallback_name: dataset.display().to_string(),
        by: a.by.clone(),
        robust: a.robust,
    })
    .map_err(|e| match e {
        Error::Argument {
            name: "dataset",
            message,
        } => Error::input(dataset, message),
        e => e,
    })?;
    write_atomic(&target, page.html.as_bytes(), "the report")?;
    say!(
        "report     {} ({} bytes: {} fronts, {} sweep figures, {} rows to explore{})",
        target.path().display(),
        page.html.len(),
        page.fronts,
        page.sweeps,
        page.explored_rows,
        page.robust.map_or(String::new(), |r| format!(
            "; designs by their {} over their runs",
            r.stat()
        ))
    );
    Ok(())
}
