//! Engines (DESIGN §6): they turn a plan's runs into one result row each.

pub mod cpu;
pub mod gpu;
pub mod lanes;
pub mod shaders;

use crate::metrics::Metrics;

/// How a run ended (DESIGN §3.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    Diverged,
    NoEquilibrium,
    Invalid,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::NoEquilibrium => "no_equilibrium",
            Status::Invalid => "invalid",
        }
    }
}

/// One run's outcome: metrics exist for `ok` runs only. For the in-plane model `metrics` holds
/// the seat's accelerations and, for every station metric, the largest over the stations;
/// `in_plane` the pitch figures and each station's own metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    pub status: Status,
    pub metrics: Option<Metrics>,
    pub steps: u32,
    pub in_plane: Option<Box<crate::model::in_plane::InPlaneMetrics>>,
}

/// Floating-point precision of an engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    pub fn as_str(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}
