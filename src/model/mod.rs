//! The reference model (DESIGN §3).

pub mod characteristics;
pub mod control;
pub mod hsu;
pub mod in_plane;
pub mod quarter_car;
