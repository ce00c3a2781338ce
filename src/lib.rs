//! hydrogas: Monte Carlo design-space exploration of semi-active hydro-gas suspensions for
//! tracked vehicles (physics after Solomon & Padmanabhan, J. Terramechanics 48, 2011).

pub mod analysis;
pub mod bench;
pub mod engine;
pub mod error;
pub mod files;
pub mod kahan;
pub mod labels;
pub mod layout;
pub mod metrics;
pub mod model;
pub mod optimize;
pub mod output;
pub mod plot;
pub mod real;
pub mod report;
pub mod run;
pub mod study;
pub mod table;
pub mod terrain;
pub mod text;
pub mod trace;
