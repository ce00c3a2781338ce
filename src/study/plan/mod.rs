//! The plan of a study: designs × terrain cases × speeds, each run a fully resolved parameter
//! set. A run's index fixes its design, terrain and speed, so shards and batches agree.

mod axes;
mod paths;
mod resolve;
mod runs;
mod size;

pub(crate) use paths::get_path;
pub use runs::{
    design_bytes, Axis, AxisKind, Boundaries, Design, DesignState, Plan, RunIndex, TerrainCase,
};
