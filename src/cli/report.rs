//! `hydrogas report`: the page of [`hydrogas::report`] for a result file, written whole.

use hydrogas::analysis::summary::Robust;
use hydrogas::error::{Error, Result};
use hydrogas::output::target::{write_atomic, Outputs};
use hydrogas::report::{report as build, Input};
use hydrogas::run::run_log_path;
use std::path::Path;

pub fn report(
    dataset: &Path,
    output: &Path,
    by: Option<String>,
    robust: Option<Robust>,
) -> Result<()> {
    let log_path = run_log_path(dataset);
    let target =
        Outputs::new(&[dataset.to_path_buf(), log_path.clone()]).file(output, "argument `-o`")?;
    let asked: Vec<(&str, String)> = by.iter().map(|b| ("by", b.clone())).collect();
    let (table, warnings) = super::read_results(&[dataset.to_path_buf()], &asked, |_| true)?;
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
        by,
        robust,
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
