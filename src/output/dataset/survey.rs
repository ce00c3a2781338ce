//! What a dataset directory holds, sorted by name into manifests, parts, stray result files and
//! others, and what a dataset still lacks.

use super::identity::Identity;
use super::manifest::{read_manifest, Manifest};
use crate::error::{Error, Result};
use crate::output::file::Format;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What a dataset directory holds, by name.
#[derive(Default)]
pub struct Survey {
    /// Every manifest, parsed (one that does not parse is an error).
    pub manifests: Vec<(PathBuf, Manifest)>,
    /// Part files of the manifests' format, by index.
    pub parts: BTreeMap<u64, PathBuf>,
    /// Result files that are not parts of the dataset (the other format, other names).
    pub stray_results: Vec<PathBuf>,
    /// Files that belong to no dataset.
    pub others: Vec<PathBuf>,
}

impl Survey {
    /// An error naming the first result file in `dir` that is not one of the dataset's parts
    /// (analyses would refuse the dataset, and a run must not write beside it).
    pub fn refuse_strays(&self, dir: &Path) -> Result<()> {
        let Some(stray) = self.stray_results.first() else {
            return Ok(());
        };
        Err(Error::input(
            stray,
            format!(
                "is a result file inside the dataset directory {} but not one of its parts{}; expected only the dataset's own parts there: move it out",
                dir.display(),
                self.manifests.first().map_or(String::new(), |(_, m)| format!(
                    " (`part-NNNNNN.{}`)",
                    m.identity.format.extension()
                ))
            ),
        ))
    }

    /// The manifests' common identity and split; `None` without manifests. Manifests that
    /// disagree are an error naming both and the difference.
    pub fn identity(&self, dir: &Path) -> Result<Option<(&Identity, u64)>> {
        let Some((first_path, first)) = self.manifests.first() else {
            return Ok(None);
        };
        for (p, m) in &self.manifests[1..] {
            let mut d = first.identity.differences(
                &m.identity,
                &format!("in {}", file_label(first_path)),
                &format!("in {}", file_label(p)),
            );
            if m.shards != first.shards {
                d.push(format!(
                    "split: {} shards in {}, {} in {}",
                    first.shards,
                    file_label(first_path),
                    m.shards,
                    file_label(p)
                ));
            }
            if !d.is_empty() {
                return Err(Error::input(
                    dir,
                    format!(
                        "holds manifests of different datasets ({}); expected one study, one split, one set of conditions per directory",
                        d.join("; ")
                    ),
                ));
            }
        }
        Ok(Some((&first.identity, first.shards)))
    }
}

/// A file's name for messages.
fn file_label(p: &Path) -> String {
    p.file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned()
}

/// The index of a part file name `part-NNNNNN.EXT`, with its format.
fn part_index(name: &str) -> Option<(u64, Format)> {
    let (stem, ext) = name.strip_prefix("part-")?.split_once('.')?;
    let format = Format::named(Path::new(&format!("x.{ext}")))?;
    (stem.len() == 6 && stem.bytes().all(|b| b.is_ascii_digit()))
        .then(|| stem.parse().ok().map(|i| (i, format)))
        .flatten()
}

/// Sorts the entries of a dataset directory into manifests, parts, stray result files and
/// others. Hidden temporaries (`.NAME.partial`), run logs and shard locks are the dataset's own
/// and not listed.
pub fn survey(dir: &Path) -> Result<Survey> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::input(dir, format!("cannot read the dataset directory: {e}")))?;
    let mut names: Vec<(String, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.path()))
        .collect();
    names.sort();
    let mut s = Survey::default();
    let mut parts = Vec::new();
    for (name, path) in names {
        // A FIFO or a device among the files would hang a reader or be renamed over.
        if let Ok(m) = std::fs::metadata(&path) {
            if !m.is_file() && !m.is_dir() {
                return Err(Error::input(
                    &path,
                    "is a special file (a FIFO, socket or device) inside a dataset directory; expected only regular files there: move it out",
                ));
            }
        }
        let ours = |prefix: &str, suffix: &str| name.starts_with(prefix) && name.ends_with(suffix);
        if ours("_manifest-", ".json") {
            let m = read_manifest(&path)?
                .ok_or_else(|| Error::input(&path, "cannot read the manifest: it went away"))?;
            s.manifests.push((path, m));
        } else if ours("_run-", ".json") || ours("_shard-", ".lock") || ours(".", ".partial") {
        } else if let Some((i, f)) = part_index(&name) {
            parts.push((i, f, path));
        } else if Format::named(&path).is_some() {
            s.stray_results.push(path);
        } else {
            s.others.push(path);
        }
    }
    let format = s.manifests.first().map(|(_, m)| m.identity.format);
    for (i, f, path) in parts {
        match format {
            Some(format) if f != format => s.stray_results.push(path),
            _ => {
                if s.parts.insert(i, path.clone()).is_some() {
                    s.stray_results.push(path);
                }
            }
        }
    }
    Ok(s)
}

/// What a dataset directory still lacks, as a sentence for a warning: the parts that no shard's
/// manifest records as finished, with the shards they belong to. `None` for a whole dataset, or
/// for a directory without manifests (not written by `run`).
pub fn missing_parts(dir: &Path, survey: &Survey) -> Result<Option<String>> {
    let Some((identity, shards)) = survey.identity(dir)? else {
        return Ok(None);
    };
    let first = &survey.manifests[0].1;
    let parts = identity.runs.div_ceil(first.part_runs());
    let done: std::collections::BTreeSet<u64> = survey
        .manifests
        .iter()
        .flat_map(|(_, m)| m.parts.keys().copied())
        .filter(|i| survey.parts.contains_key(i))
        .collect();
    let lacking: Vec<u64> = (0..parts).filter(|i| !done.contains(i)).collect();
    if lacking.is_empty() {
        return Ok(None);
    }
    let runs_done: u64 = done
        .iter()
        .map(|&i| first.part_range(i).count() as u64)
        .sum();
    let listed: Vec<String> = lacking.iter().take(8).map(|i| i.to_string()).collect();
    let mut lacking_shards: Vec<u64> = lacking.iter().map(|i| i % shards).collect();
    lacking_shards.sort_unstable();
    lacking_shards.dedup();
    let shard_list: Vec<String> = lacking_shards
        .iter()
        .map(|k| format!("{k}/{shards}"))
        .collect();
    Ok(Some(format!(
        "incomplete dataset: {} of {parts} parts written ({runs_done} of {} runs, {:.1} %); missing part{} {}{} of shard{} {}; finish it with `run --resume` (and the same --shard)",
        done.len(),
        identity.runs,
        100.0 * runs_done as f64 / identity.runs.max(1) as f64,
        if lacking.len() == 1 { "" } else { "s" },
        listed.join(", "),
        if lacking.len() > listed.len() { ", …" } else { "" },
        if shard_list.len() == 1 { "" } else { "s" },
        shard_list.join(", ")
    )))
}
