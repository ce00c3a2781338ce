//! What several commands share: their tables and JSON on standard output, their worker
//! threads and their reading of result files.

use hydrogas::error::{Error, Result};
use std::path::PathBuf;

/// Prints rows of cells right-aligned in columns, each line after `indent`.
pub fn print_table(lines: &[Vec<String>], indent: &str) {
    let widths: Vec<usize> = (0..lines.first().map_or(0, |l| l.len()))
        .map(|c| lines.iter().map(|l| l[c].len()).max().unwrap_or(0))
        .collect();
    for l in lines {
        let cells: Vec<String> = l
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect();
        say!("{indent}{}", cells.join("  "));
    }
}

/// [`hydrogas::run::thread_pool`], its warning on stderr.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    hydrogas::run::thread_pool(threads, &|w| eprintln!("warning: {w}"))
}

/// Prints `value` as pretty JSON on standard output (`--json`), whatever `-q` says.
pub fn print_json(value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Run(format!("writing JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

/// A number for JSON: a finite value as itself, ±infinity as the strings `"inf"` / `"-inf"`,
/// NaN and none as null.
pub fn json_number(v: Option<f64>) -> serde_json::Value {
    match v {
        Some(x) if x.is_finite() => x.into(),
        Some(x) if x.is_infinite() => (if x > 0.0 { "inf" } else { "-inf" }).into(),
        _ => serde_json::Value::Null,
    }
}

/// The rows of result files and dataset directories for an analysis
/// ([`hydrogas::output::reader::read_results`]), with its warnings (also printed on stderr).
/// `needed` names the columns arguments ask for, as (the argument's bare name, column): each
/// is read, and one the results lack is a bad argument naming the columns it may have meant.
pub fn read_results(
    paths: &[PathBuf],
    needed: &[(&'static str, String)],
    keep: impl Fn(&str) -> bool,
) -> Result<(arrow::record_batch::RecordBatch, Vec<String>)> {
    let r = hydrogas::output::reader::read_results(paths, |n| {
        keep(n) || needed.iter().any(|(_, c)| c == n)
    })?;
    for w in &r.warnings {
        eprintln!("warning: {}", hydrogas::text::terminal_safe(w));
    }
    for (arg, c) in needed {
        if !r.columns.iter().any(|n| n == c) {
            let of: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
            return Err(Error::Argument {
                name: arg,
                message: hydrogas::text::not_a_column(
                    c,
                    r.columns.iter().map(String::as_str),
                    &of.join(", "),
                ),
            });
        }
    }
    Ok((r.table, r.warnings))
}
