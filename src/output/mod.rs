//! Result files (DESIGN §5).

pub mod arrow;
pub mod dataset;
pub mod file;
pub mod reader;
pub mod target;
