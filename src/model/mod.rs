//! The reference model (DESIGN §3).

pub mod characteristics;
pub mod control;
pub mod hsu;
pub mod quarter_car;
