//! One process's shard of a dataset: the split (`--shard K/N`, a scheduler's array variables),
//! and the shard's life — claimed under the directory's lock, its manifest written before any
//! part, each part recorded with its SHA-256 when it is whole, kept on `--resume` while its bytes
//! still match.

use super::identity::Identity;
use super::manifest::{
    manifest_path, part_path, part_range, shard_parts, write_manifest, Manifest,
};
use super::survey::survey;
use crate::error::{Error, Result};
use crate::files::sha256_file;
use crate::output::target::Target;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Runs per part unless `--part-runs` says otherwise.
pub const DEFAULT_PART_RUNS: u64 = 65_536;

/// How a dataset directory is split and whether an earlier run is continued.
#[derive(Clone, Copy, Debug)]
pub struct Split {
    /// Runs per part (the last part may hold fewer).
    pub part_runs: u64,
    /// This process's shard, from 0, of `shards`.
    pub shard: u64,
    pub shards: u64,
    /// Keep the parts an earlier run finished whole and write the missing or damaged ones.
    pub resume: bool,
}

impl Split {
    /// The runs of this shard, in order, when the study has `runs` runs.
    pub fn runs(&self, runs: u64) -> impl Iterator<Item = u64> {
        let part_runs = self.part_runs;
        shard_parts(runs, part_runs, self.shard, self.shards)
            .into_iter()
            .flat_map(move |i| part_range(runs, part_runs, i))
    }

    /// Where this shard's run log goes in dataset `dir`.
    pub fn run_log_path(&self, dir: &Path) -> PathBuf {
        dir.join(format!("_run-{:04}-of-{:04}.json", self.shard, self.shards))
    }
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

/// A part of the shard as a run finds it: kept whole from an earlier run, or to be written.
pub enum Part {
    /// Whole (a resume found its bytes as the manifest records them): these runs are done.
    Kept(Range<u64>),
    /// To be written to `target` with these runs, then handed to [`Shard::written`].
    Write { runs: Range<u64>, target: Target },
}

/// This process's claim on one shard of a dataset directory: its manifest, and the shard's lock
/// held until it is dropped (the kernel releases it on any exit, SIGKILL included).
pub struct Shard {
    dir: PathBuf,
    resume: bool,
    manifest_path: PathBuf,
    manifest: Manifest,
    _lock: std::fs::File,
}

impl Shard {
    /// Claims shard `split` of the dataset in `dir` for rows of `identity`: creates the
    /// directory if need be, refuses one that holds anything but a dataset of the same identity
    /// and split (warning through `warn` of files that belong to no dataset), and writes the
    /// shard's fresh manifest — or, with `resume`, keeps the one there.
    pub fn claim(
        dir: &Path,
        split: &Split,
        identity: &Identity,
        warn: &dyn Fn(&str),
    ) -> Result<Shard> {
        std::fs::create_dir_all(dir).map_err(|e| {
            Error::input(
                dir,
                format!("cannot create the dataset directory (argument `-o`): {e}"),
            )
        })?;
        let (manifest_path, manifest, lock) = claim_shard(dir, split, identity, warn)?;
        Ok(Shard {
            dir: dir.to_path_buf(),
            resume: split.resume,
            manifest_path,
            manifest,
            _lock: lock,
        })
    }

    /// The shard's parts, by index, in order.
    pub fn parts(&self) -> Vec<u64> {
        self.manifest.shard_parts()
    }

    /// Part `i` as this run finds it. A part to be written is struck from the manifest first
    /// (rewritten only when that changes it), so that a run stopped while writing it never
    /// leaves it recorded.
    pub fn part(&mut self, i: u64) -> Result<Part> {
        let runs = self.manifest.part_range(i);
        if self.resume && self.manifest.part_is_intact(&self.dir, i) {
            return Ok(Part::Kept(runs));
        }
        let m = &mut self.manifest;
        let recorded = m.parts.remove(&i).is_some() | m.sha256.remove(&i).is_some();
        if recorded || m.complete {
            m.complete = false;
            write_manifest(&self.manifest_path, m)?;
        }
        Ok(Part::Write {
            runs,
            target: Target::File(part_path(&self.dir, i, m.identity.format)),
        })
    }

    /// Records part `i`, now whole on disk, with its row count and the SHA-256 of its bytes.
    pub fn written(&mut self, i: u64) -> Result<()> {
        let path = part_path(&self.dir, i, self.manifest.identity.format);
        let hash = sha256_file(&path)
            .map_err(|e| Error::Run(format!("{}: reading the part back: {e}", path.display())))?;
        let runs = self.manifest.part_range(i);
        self.manifest.parts.insert(i, runs.end - runs.start);
        self.manifest.sha256.insert(i, hash);
        write_manifest(&self.manifest_path, &self.manifest)
    }

    /// Marks the shard complete (every part written) and releases its lock.
    pub fn complete(mut self) -> Result<()> {
        if !self.manifest.complete {
            self.manifest.complete = true;
            write_manifest(&self.manifest_path, &self.manifest)?;
        }
        Ok(())
    }
}

/// Holds shard `shard`'s lock file in `dir` until the process ends (the kernel releases it on
/// any exit, SIGKILL included): a second process on the same shard is told it is in use.
fn lock_shard(dir: &Path, d: &Split) -> Result<std::fs::File> {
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
    d: &Split,
    identity: &Identity,
    warn: &dyn Fn(&str),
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
                warn(&format!(
                    "{}: not a file of the dataset; left as it is",
                    o.display()
                ));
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
