//! Measured profiles (DESIGN §3.5): columns `x_m`, `z_m` from a CSV or Arrow IPC file, read
//! once by the plan and resampled by linear interpolation.

use crate::error::{Error, Result};
use std::path::Path;
use std::sync::Arc;

/// Most bytes of a profile file: 1 GiB holds some 30 million CSV samples, 600 km at 2 cm
/// spacing, while reading it stays within the memory of an ordinary machine.
pub const MAX_PROFILE_BYTES: u64 = 1 << 30;

/// The samples of a measured profile: strictly increasing x (m) and z (m), with the SHA-256 of
/// the file's bytes they were read from (the dataset identity records it). Empty until read.
#[derive(Clone, Debug, Default)]
pub struct Samples(Option<Arc<Profile>>);

/// What a profile file holds once read.
#[derive(Debug)]
struct Profile {
    x_m: Vec<f64>,
    z_m: Vec<f64>,
    sha256: String,
}

impl Samples {
    /// SHA-256 of the file the samples were read from (`None` until read).
    pub fn sha256(&self) -> Option<&str> {
        self.0.as_ref().map(|p| p.sha256.as_str())
    }

    /// Distance from the first sample to the last, m.
    pub fn span_m(&self) -> f64 {
        match &self.0 {
            Some(p) => p.x_m[p.x_m.len() - 1] - p.x_m[0],
            None => 0.0,
        }
    }

    /// Elevation `s_m` past the first sample by linear interpolation (held at the ends), m.
    pub fn elevation_m(&self, s_m: f64) -> f64 {
        let Some(p) = &self.0 else { return 0.0 };
        let (x, z) = (&p.x_m, &p.z_m);
        let xq = x[0] + s_m;
        let i = x.partition_point(|&v| v <= xq);
        if i == 0 {
            return z[0];
        }
        if i == x.len() {
            return z[x.len() - 1];
        }
        let f = (xq - x[i - 1]) / (x[i] - x[i - 1]);
        z[i - 1] + f * (z[i] - z[i - 1])
    }

    /// Reads a profile (a regular file of at most [`MAX_PROFILE_BYTES`]): Arrow IPC when the
    /// file starts with Arrow's magic bytes, CSV otherwise. Errors name the file and the line
    /// (CSV) or the row and column (Arrow), and quote the file at most in a short excerpt.
    pub fn read(path: &Path) -> Result<Samples> {
        let bytes = crate::study::read_regular_file(
            path,
            "the profile (key `terrain.file`)",
            MAX_PROFILE_BYTES,
        )?;
        let sha256 = crate::output::dataset::sha256_hex(&bytes);
        let table = crate::table::read_columns(path, bytes, &["x_m", "z_m"], "a profile")?;
        for i in 1..table.len() {
            let (last, x) = (table.values[0][i - 1], table.values[0][i]);
            if x <= last {
                return Err(Error::input(
                    path,
                    format!(
                        "{}: expected x_m to increase, got {x} after {last}",
                        table.at(i)
                    ),
                ));
            }
        }
        let mut values = table.values.into_iter();
        let (x, z) = (
            values.next().unwrap_or_default(),
            values.next().unwrap_or_default(),
        );
        if x.len() < 2 {
            return Err(Error::input(
                path,
                format!("expected at least two samples, found {}", x.len()),
            ));
        }
        Ok(Samples(Some(Arc::new(Profile {
            x_m: x,
            z_m: z,
            sha256,
        }))))
    }
}
