//! Dataset directories (DESIGN §5, §8): a study's rows in parts of a fixed number of runs, each
//! written under a temporary name and renamed when complete, and one manifest per shard naming
//! the study (by a hash of its text), the split and the parts it has finished. Part i holds runs
//! [i·P, (i+1)·P) and belongs to shard i mod N, so shards of one study lay their parts side by
//! side and any split gives the same parts.
//!
//! This module is a dataset's one owner: a run claims its [`Shard`] and hands it each part it
//! writes; readers [`survey`] a directory; [`Identity`] is what every file and manifest records.

mod identity;
mod manifest;
mod shard;
mod survey;

pub use identity::{with_identity, Identity, IDENTITY_KEY};
pub use manifest::{part_is_complete, read_manifest, Manifest};
pub use shard::{shard, Part, Shard, Split, DEFAULT_PART_RUNS};
pub use survey::{missing_parts, survey, Survey};
