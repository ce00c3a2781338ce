//! The study file's parameter tree (serde + TOML) with the documented defaults and the
//! physical-range checks. Every field is addressable by its dotted path (`suspension.precharge_pa`).
//! The bottom of the study's layers: it needs no physics, and the model and the terrain read it.

mod control;
mod exposure;
mod model;
mod range;
mod suspension;
mod terrain;

pub use control::{Actuator, Control, Law, Pid};
pub use exposure::Exposure;
pub use model::{InPlane, Model, ModelKind, Simulation, StudyInfo, Vehicle, G_MPS2, MAX_STATIONS};
pub use range::RangeError;
pub use suspension::{Damper, DamperKind, Friction, SpringKind, Stops, Suspension};
pub use terrain::{
    iso8608_class_gd_n0_m3, Amplitudes, Samples, Terrain, NRMM_HIGH_PASS_CYCLES_PER_M,
};
