//! A shard's manifest (`_manifest-K-of-N.json`): the dataset's identity, the split and the
//! parts the shard has finished with the SHA-256 of each; and where parts and manifests live.

use super::identity::Identity;
use crate::error::{Error, Result};
use crate::files::sha256_file;
use crate::output::file::{read_file, Format};
use crate::output::target::{write_atomic, Target};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One shard's record of a dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub identity: Identity,
    pub shard: u64,
    pub shards: u64,
    /// Finished parts of this shard and their row counts.
    pub parts: BTreeMap<u64, u64>,
    /// The SHA-256 of each finished part's file, checked before a resume keeps it.
    pub sha256: BTreeMap<u64, String>,
    /// Every part of the shard is written.
    pub complete: bool,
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
    /// Runs per part.
    pub fn part_runs(&self) -> u64 {
        self.identity.part_runs.unwrap_or(self.identity.runs).max(1)
    }

    /// The parts of this shard, in order.
    pub fn shard_parts(&self) -> Vec<u64> {
        shard_parts(
            self.identity.runs,
            self.part_runs(),
            self.shard,
            self.shards,
        )
    }

    /// Runs of part i.
    pub fn part_range(&self, i: u64) -> std::ops::Range<u64> {
        part_range(self.identity.runs, self.part_runs(), i)
    }

    /// Whether part `i` is recorded as finished and its file still has the recorded bytes.
    pub fn part_is_intact(&self, dir: &Path, i: u64) -> bool {
        let path = part_path(dir, i, self.identity.format);
        match (self.parts.get(&i), self.sha256.get(&i)) {
            (Some(_), Some(hash)) => sha256_file(&path).is_ok_and(|h| h == *hash),
            _ => false,
        }
    }
}

pub fn part_path(dir: &Path, i: u64, format: Format) -> PathBuf {
    dir.join(format!("part-{i:06}.{}", format.extension()))
}

pub fn manifest_path(dir: &Path, shard: u64, shards: u64) -> PathBuf {
    dir.join(format!("_manifest-{shard:04}-of-{shards:04}.json"))
}

/// Largest manifest read, bytes (a manifest of 10^6 parts is about 100 MB).
const MAX_MANIFEST_BYTES: u64 = 256 << 20;

/// Reads a shard's manifest, if there is one, and checks that it describes a possible split.
pub fn read_manifest(path: &Path) -> Result<Option<Manifest>> {
    let bad = |m: String| Error::input(path, m);
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(bad(format!("cannot read the manifest: {e}"))),
        Ok(m) if !m.is_file() => {
            return Err(bad(
                "expected a dataset manifest (a regular JSON file written by `hydrogas run`)"
                    .into(),
            ))
        }
        Ok(m) if m.len() > MAX_MANIFEST_BYTES => {
            return Err(bad(format!(
                "expected a dataset manifest of at most {MAX_MANIFEST_BYTES} bytes, found {}",
                m.len()
            )))
        }
        Ok(_) => {}
    }
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read the manifest: {e}")))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "not a dataset manifest of this hydrogas ({}): {e}; expected the `_manifest-K-of-N.json` that `hydrogas run -o DIR/` writes",
            env!("CARGO_PKG_VERSION")
        ))
    })?;
    let part_runs = m.identity.part_runs.unwrap_or(0);
    let problem = if part_runs == 0 {
        Some(format!(
            "`identity.part_runs`: expected at least 1, got {part_runs}"
        ))
    } else if m.shards == 0 || m.shard >= m.shards {
        Some(format!(
            "`shard`: expected a shard from 0 to N − 1 of N ≥ 1, got shard {} of {}",
            m.shard, m.shards
        ))
    } else if m
        .parts
        .keys()
        .chain(m.sha256.keys())
        .any(|&i| i % m.shards != m.shard || i >= m.identity.runs.div_ceil(part_runs))
    {
        Some("`parts`: expected only parts of this shard".into())
    } else {
        None
    };
    match problem {
        Some(p) => Err(bad(format!("not a valid dataset manifest: {p}"))),
        None => Ok(Some(m)),
    }
}

/// Writes a manifest whole or not at all (a hidden temporary renamed over the old one).
pub fn write_manifest(path: &Path, m: &Manifest) -> Result<()> {
    let text = serde_json::to_string_pretty(m).map_err(|e| Error::Run(e.to_string()))?;
    write_atomic(
        &Target::File(path.to_path_buf()),
        text.as_bytes(),
        "the manifest",
    )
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
