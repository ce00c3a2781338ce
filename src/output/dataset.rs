//! Dataset directories (DESIGN §5, §8): a study's rows in parts of a fixed number of runs, each
//! written under a temporary name and renamed when complete, and one manifest per shard naming
//! the study (by a hash of its text), the split and the parts it has finished. Part i holds runs
//! [i·P, (i+1)·P) and belongs to shard i mod N, so shards of one study lay their parts side by
//! side and any split gives the same parts.

use crate::error::{Error, Result};
use crate::output::file::{read_file, Format};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Runs per part unless `--part-runs` says otherwise.
pub const DEFAULT_PART_RUNS: u64 = 65_536;

/// FNV-1a (64-bit) of the study text: which study a dataset holds.
pub fn study_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// One shard's record of a dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub study: String,
    pub study_hash: String,
    pub runs: u64,
    pub part_runs: u64,
    pub shard: u64,
    pub shards: u64,
    /// Finished parts of this shard and their row counts.
    pub parts: BTreeMap<u64, u64>,
    /// Every part of the shard is written.
    pub complete: bool,
    /// How the parts are stored (manifests from before Parquet parts hold Arrow IPC).
    #[serde(default)]
    pub format: Format,
}

/// The parts of shard `shard` of `shards` when `runs` runs go in parts of `part_runs`.
pub fn shard_parts(runs: u64, part_runs: u64, shard: u64, shards: u64) -> Vec<u64> {
    (0..runs.div_ceil(part_runs))
        .filter(|i| i % shards == shard)
        .collect()
}

/// Runs of part i.
pub fn part_range(runs: u64, part_runs: u64, i: u64) -> std::ops::Range<u64> {
    i * part_runs..((i + 1) * part_runs).min(runs)
}

impl Manifest {
    /// The parts of this shard, in order.
    pub fn shard_parts(&self) -> Vec<u64> {
        shard_parts(self.runs, self.part_runs, self.shard, self.shards)
    }

    /// Runs of part i.
    pub fn part_range(&self, i: u64) -> std::ops::Range<u64> {
        part_range(self.runs, self.part_runs, i)
    }
}

pub fn part_path(dir: &Path, i: u64, format: Format) -> PathBuf {
    dir.join(format!("part-{i:06}.{}", format.extension()))
}

pub fn manifest_path(dir: &Path, shard: u64, shards: u64) -> PathBuf {
    dir.join(format!("_manifest-{shard:04}-of-{shards:04}.json"))
}

/// Reads a shard's manifest, if there is one.
pub fn read_manifest(path: &Path) -> Result<Option<Manifest>> {
    match std::fs::read_to_string(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::input(path, format!("cannot read the manifest: {e}"))),
        Ok(t) => serde_json::from_str(&t)
            .map(Some)
            .map_err(|e| Error::input(path, format!("not a dataset manifest: {e}"))),
    }
}

/// Writes a manifest under a temporary (hidden) name, then renames it over the old one.
pub fn write_manifest(path: &Path, m: &Manifest) -> Result<()> {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(".partial");
    let tmp = path.with_file_name(name);
    let text = serde_json::to_string_pretty(m).map_err(|e| Error::Run(e.to_string()))?;
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| Error::Run(format!("{}: writing the manifest: {e}", path.display())))
}

/// Whether part file `path` is whole: it opens in the format its name says and holds exactly
/// the runs of `range`, in order (a truncated or foreign file is not).
pub fn part_is_complete(path: &Path, range: &std::ops::Range<u64>) -> bool {
    use arrow::array::{Array, AsArray};
    use arrow::datatypes::UInt64Type;
    let Ok((_, batches)) = read_file(path, |n| n == "run_id") else {
        return false;
    };
    let mut next = range.start;
    for b in batches {
        let Some(ids) = b
            .column_by_name("run_id")
            .and_then(|c| c.as_primitive_opt::<UInt64Type>())
        else {
            return false;
        };
        for i in 0..ids.len() {
            if ids.is_null(i) || ids.value(i) != next {
                return false;
            }
            next += 1;
        }
    }
    next == range.end
}

/// The shard this process runs: `--shard K/N`, else a scheduler's array variables — Slurm
/// (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT`), Kubernetes
/// Indexed Jobs (`JOB_COMPLETION_INDEX` with `--shards N`), AWS Batch
/// (`AWS_BATCH_JOB_ARRAY_INDEX` of `AWS_BATCH_JOB_ARRAY_SIZE`) — else 0 of 1.
pub fn shard(
    flag: Option<&str>,
    shards: Option<u64>,
    env: impl Fn(&str) -> Option<String>,
) -> Result<(u64, u64)> {
    let bad = |key: &str, m: String| Error::Input {
        file: key.to_string(),
        message: m,
    };
    let num = |key: &str| -> Result<Option<u64>> {
        env(key)
            .map(|v| {
                v.trim().parse::<u64>().map_err(|_| {
                    bad(
                        "environment",
                        format!("`{key}`: expected a whole number, got `{v}`"),
                    )
                })
            })
            .transpose()
    };
    let (k, n, from) = if let Some(f) = flag {
        let parsed = f.split_once('/').and_then(|(k, n)| {
            Some((k.trim().parse::<u64>().ok()?, n.trim().parse::<u64>().ok()?))
        });
        let (k, n) = parsed.ok_or_else(|| {
            bad(
                "command line",
                format!("argument `--shard`: expected K/N (e.g. 0/4), got `{f}`"),
            )
        })?;
        (k, n, "argument `--shard`")
    } else if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
            bad(
                "environment",
                "`SLURM_ARRAY_TASK_COUNT`: expected the array's size alongside SLURM_ARRAY_TASK_ID"
                    .into(),
            )
        })?;
        (id.wrapping_sub(min), count, "SLURM_ARRAY_TASK_ID")
    } else if let Some(i) = num("JOB_COMPLETION_INDEX")? {
        let n = shards.ok_or_else(|| {
            bad(
                "command line",
                "argument `--shards`: a Kubernetes Indexed Job (JOB_COMPLETION_INDEX) needs the number of shards".into(),
            )
        })?;
        (i, n, "JOB_COMPLETION_INDEX")
    } else if let Some(i) = num("AWS_BATCH_JOB_ARRAY_INDEX")? {
        let n = num("AWS_BATCH_JOB_ARRAY_SIZE")?.ok_or_else(|| {
            bad(
                "environment",
                "`AWS_BATCH_JOB_ARRAY_SIZE`: expected the array's size alongside AWS_BATCH_JOB_ARRAY_INDEX".into(),
            )
        })?;
        (i, n, "AWS_BATCH_JOB_ARRAY_INDEX")
    } else if shards.is_some() {
        return Err(bad(
            "command line",
            "argument `--shards`: names the number of shards of a Kubernetes Indexed Job; expected JOB_COMPLETION_INDEX in the environment, or use --shard K/N".into(),
        ));
    } else {
        (0, 1, "")
    };
    if n == 0 || k >= n {
        return Err(bad(
            if from.starts_with("argument") {
                "command line"
            } else {
                "environment"
            },
            format!("{from}: expected a shard from 0 to N − 1 of N ≥ 1, got shard {k} of {n}"),
        ));
    }
    Ok((k, n))
}

/// What a dataset directory still lacks, as a sentence for a warning: the parts that no shard's
/// manifest records as finished, with the shards they belong to. `None` for a whole dataset, or
/// for a directory without manifests (not written by `run`).
pub fn missing_parts(dir: &Path) -> Result<Option<String>> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::input(dir, format!("cannot read the dataset directory: {e}")))?;
    let mut manifests = Vec::new();
    for e in entries.filter_map(|e| e.ok()) {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("_manifest-") && name.ends_with(".json") {
            if let Some(m) = read_manifest(&e.path())? {
                manifests.push(m);
            }
        }
    }
    let Some(first) = manifests.first() else {
        return Ok(None);
    };
    let parts = first.runs.div_ceil(first.part_runs);
    let done: std::collections::BTreeSet<u64> = manifests
        .iter()
        .flat_map(|m| m.parts.keys().copied())
        .filter(|&i| part_path(dir, i, first.format).exists())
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
    let mut shards: Vec<u64> = lacking.iter().map(|i| i % first.shards).collect();
    shards.sort_unstable();
    shards.dedup();
    let shards: Vec<String> = shards
        .iter()
        .map(|k| format!("{k}/{}", first.shards))
        .collect();
    Ok(Some(format!(
        "incomplete dataset: {} of {parts} parts written ({runs_done} of {} runs, {:.1} %); missing part{} {}{} of shard{} {}; finish it with `run --resume` (and the same --shard)",
        done.len(),
        first.runs,
        100.0 * runs_done as f64 / first.runs.max(1) as f64,
        if lacking.len() == 1 { "" } else { "s" },
        listed.join(", "),
        if lacking.len() > listed.len() { ", …" } else { "" },
        if shards.len() == 1 { "" } else { "s" },
        shards.join(", ")
    )))
}
