//! The one reader of result files for every analysis (`pareto`, `summarize`, `plot`, `report`):
//! files and dataset directories of one study under one set of conditions, each run once.
//! Files of different identities ([`Identity::rows`]), the same file given twice, duplicated run
//! ids, a manifest that does not parse and result files that are not parts of a dataset are
//! errors naming the files; parts not recorded as finished and files that belong to no dataset
//! are left out with a warning, never silently.

use crate::error::{Error, Result};
use crate::output::dataset::{missing_parts, survey, Identity, IDENTITY_KEY};
use crate::output::file::read_file;
use crate::output::target::FileId;
use arrow::array::{Array, AsArray};
use arrow::datatypes::{Schema, UInt64Type};
use arrow::record_batch::RecordBatch;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The rows read and what was left out or is missing, as sentences (one per warning).
pub struct Results {
    pub table: RecordBatch,
    pub warnings: Vec<String>,
    /// Every column of the files, also those `keep` left out (for messages about a column the
    /// results lack).
    pub columns: Vec<String>,
}

/// A file to read and where it came from: as given, or as a part of a dataset directory (with
/// the identity its manifests record).
struct Source {
    path: PathBuf,
    given: PathBuf,
    manifest_identity: Option<Identity>,
}

/// The files `paths` name: each file as given; for a directory its recorded parts (or, in a
/// directory without manifests, every result file in it).
fn sources(paths: &[PathBuf], warnings: &mut Vec<String>) -> Result<Vec<Source>> {
    let mut out = Vec::new();
    for p in paths {
        let meta =
            std::fs::metadata(p).map_err(|e| Error::input(p, format!("cannot read: {e}")))?;
        if !meta.is_dir() {
            if !meta.is_file() {
                return Err(Error::input(
                    p,
                    "expected a result file (Arrow IPC or Parquet) or a dataset directory, found a special file",
                ));
            }
            out.push(Source {
                path: p.clone(),
                given: p.clone(),
                manifest_identity: None,
            });
            continue;
        }
        let s = survey(p)?;
        for o in &s.others {
            warnings.push(format!(
                "{}: not a file of a dataset; left out",
                o.display()
            ));
        }
        match s.identity(p)? {
            // A plain directory of result files: every one of them (a run read twice is caught
            // below).
            None => {
                if s.parts.is_empty() && s.stray_results.is_empty() {
                    return Err(Error::input(
                        p,
                        "expected a dataset directory (`hydrogas run -o DIR/`) or result files; found none",
                    ));
                }
                out.extend(s.parts.values().chain(&s.stray_results).map(|f| Source {
                    path: f.clone(),
                    given: p.clone(),
                    manifest_identity: None,
                }));
            }
            Some((identity, _)) => {
                s.refuse_strays(p)?;
                let recorded: std::collections::BTreeSet<u64> = s
                    .manifests
                    .iter()
                    .flat_map(|(_, m)| m.parts.keys().copied())
                    .collect();
                for (i, f) in &s.parts {
                    if recorded.contains(i) {
                        out.push(Source {
                            path: f.clone(),
                            given: p.clone(),
                            manifest_identity: Some(identity.clone()),
                        });
                    } else {
                        warnings.push(format!(
                            "{}: not recorded as finished by any manifest (a run stopped or in flight); left out",
                            f.display()
                        ));
                    }
                }
                if let Some(w) = missing_parts(p, &s)? {
                    warnings.push(format!("{}: {w}", p.display()));
                }
            }
        }
    }
    Ok(out)
}

/// The identity a result file records in its metadata.
fn identity_of(path: &Path, schema: &Schema) -> Result<Identity> {
    let text = schema.metadata().get(IDENTITY_KEY).ok_or_else(|| {
        Error::input(
            path,
            format!(
                "not a hydrogas result file: its metadata has no `{IDENTITY_KEY}` (written by another program, or by a hydrogas before {}); expected the output of `hydrogas run`",
                env!("CARGO_PKG_VERSION")
            ),
        )
    })?;
    serde_json::from_str(text).map_err(|e| {
        Error::input(
            path,
            format!("metadata `{IDENTITY_KEY}`: expected a result identity: {e}"),
        )
    })
}

/// The rows of result files and dataset directories `paths`, keeping only the columns `keep`
/// selects (a 10^7-row dataset read for a few columns needs only those columns' memory).
pub fn read_results(paths: &[PathBuf], keep: impl Fn(&str) -> bool) -> Result<Results> {
    let mut warnings = Vec::new();
    let sources = sources(paths, &mut warnings)?;
    let mut seen: Vec<(FileId, PathBuf)> = Vec::new();
    for s in &sources {
        if let Some(id) = FileId::of(&s.path) {
            if let Some((_, first)) = seen.iter().find(|(i, _)| *i == id) {
                return Err(Error::input(
                    &s.path,
                    format!(
                        "is read twice ({} and {}); expected each result file once",
                        first.display(),
                        s.given.display()
                    ),
                ));
            }
            seen.push((id, s.given.clone()));
        }
    }
    let mut first: Option<(PathBuf, Identity, Arc<Schema>)> = None;
    let mut batches = Vec::new();
    // (run id, index of its source) of every row, to find a run read twice.
    let mut ids: Vec<(u64, usize)> = Vec::new();
    let columns = std::cell::RefCell::new(Vec::new());
    for (k, s) in sources.iter().enumerate() {
        // `read_file` asks about every column of the file: the first file's names them all.
        let (schema, b) = read_file(&s.path, |n| {
            if k == 0 {
                columns.borrow_mut().push(n.to_string());
            }
            n == "run_id" || keep(n)
        })?;
        let identity = identity_of(&s.path, &schema)?;
        if let Some(m) = &s.manifest_identity {
            let d = m.differences(&identity, "in the manifests", "in this part");
            if !d.is_empty() {
                return Err(Error::input(
                    &s.path,
                    format!(
                        "is not a part of the dataset its manifests describe ({}); expected the dataset's own parts: run `hydrogas run --resume` to rewrite it",
                        d.join("; ")
                    ),
                ));
            }
        }
        match &first {
            None => first = Some((s.path.clone(), identity, schema.clone())),
            Some((path, id0, schema0)) => {
                let d = id0
                    .rows()
                    .differences(&identity.rows(), "in the first", "in this one");
                if !d.is_empty() {
                    return Err(Error::input(
                        &s.path,
                        format!(
                            "holds results of another study or conditions than {} ({}); expected one study under one set of conditions",
                            path.display(),
                            d.join("; ")
                        ),
                    ));
                }
                if schema0.fields() != schema.fields() {
                    return Err(Error::input(
                        &s.path,
                        format!(
                            "expected the columns of {} (the first file)",
                            path.display()
                        ),
                    ));
                }
            }
        }
        for batch in &b {
            let run_id = batch
                .column_by_name("run_id")
                .and_then(|c| c.as_primitive_opt::<UInt64Type>())
                .ok_or_else(|| {
                    Error::input(&s.path, "expected a `run_id` column of unsigned integers")
                })?;
            if run_id.null_count() > 0 {
                return Err(Error::input(&s.path, "expected a run id in every row"));
            }
            ids.extend(run_id.values().iter().map(|&r| (r, k)));
        }
        batches.extend(b);
    }
    let Some((_, _, schema)) = first else {
        return Err(Error::Input {
            file: "command line".into(),
            message: "expected at least one result file".into(),
        });
    };
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, b) = (&sources[w[0].1], &sources[w[1].1]);
        return Err(Error::input(
            &b.path,
            format!(
                "run {} is also in {}; expected each run once (the same results given twice, or a file and its dataset)",
                w[0].0,
                if w[0].1 == w[1].1 {
                    "this file".to_string()
                } else {
                    a.path.display().to_string()
                }
            ),
        ));
    }
    let table = arrow::compute::concat_batches(&schema, &batches)
        .map_err(|e| Error::Run(format!("reading the results: {e}")))?;
    let table = if keep("run_id") {
        table
    } else {
        let i = table
            .schema()
            .index_of("run_id")
            .map_err(|e| Error::Run(e.to_string()))?;
        let mut t = table;
        t.remove_column(i);
        t
    };
    Ok(Results {
        table,
        warnings,
        columns: columns.into_inner(),
    })
}
