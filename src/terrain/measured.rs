//! Measured profiles (DESIGN §3.5): columns `x_m`, `z_m` from a CSV or Arrow IPC file, read
//! once by the plan into the study's [`Samples`] and resampled by linear interpolation.

use crate::error::{Error, Result};
use crate::files::read_regular_file;
use crate::study::spec::Samples;
use std::path::Path;

/// Most bytes of a profile file: 1 GiB holds some 30 million CSV samples, 600 km at 2 cm
/// spacing, while reading it stays within the memory of an ordinary machine.
pub const MAX_PROFILE_BYTES: u64 = 1 << 30;

impl Samples {
    /// Reads a profile (a regular file of at most [`MAX_PROFILE_BYTES`]): Arrow IPC when the
    /// file starts with Arrow's magic bytes, CSV otherwise. Errors name the file and the line
    /// (CSV) or the row and column (Arrow), and quote the file at most in a short excerpt.
    pub fn read(path: &Path) -> Result<Samples> {
        let bytes = read_regular_file(path, "the profile (key `terrain.file`)", MAX_PROFILE_BYTES)?;
        let sha256 = crate::files::sha256_hex(&bytes);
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
        Ok(Samples::new(x, z, sha256))
    }
}
