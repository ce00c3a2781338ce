//! Measured profiles (DESIGN §3.5): columns `x_m`, `z_m` from a CSV or Arrow IPC file, read
//! once by the plan and resampled by linear interpolation.

use crate::error::{Error, Result};
use crate::text::excerpt;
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
        let (x, z) = if bytes.starts_with(b"ARROW1") {
            read_arrow(path, bytes)?
        } else {
            let text = crate::text::utf8(bytes).map_err(|m| {
                Error::input(
                    path,
                    format!("{m} (a CSV profile is text; an Arrow IPC file starts with ARROW1)"),
                )
            })?;
            read_csv(path, &text)?
        };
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

/// Each row's (x, z), checked: finite, and x strictly increasing.
struct Rows {
    x: Vec<f64>,
    z: Vec<f64>,
}

impl Rows {
    fn push(&mut self, x: f64, z: f64, at: impl Fn() -> String) -> std::result::Result<(), String> {
        if !x.is_finite() || !z.is_finite() {
            return Err(format!("{}: expected finite x_m and z_m", at()));
        }
        if let Some(&last) = self.x.last() {
            if x <= last {
                return Err(format!(
                    "{}: expected x_m to increase, got {x} after {last}",
                    at()
                ));
            }
        }
        self.x.push(x);
        self.z.push(z);
        Ok(())
    }
}

fn read_csv(path: &Path, text: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let bad = |m: String| Error::input(path, m);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines
        .next()
        .ok_or_else(|| bad("expected a header line naming the columns x_m and z_m".into()))?;
    let names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let column = |name: &str| {
        names.iter().position(|&n| n == name).ok_or_else(|| {
            bad(format!(
                "line {header_line}: expected a header with columns `x_m` and `z_m`, got `{}`",
                excerpt(header.as_bytes())
            ))
        })
    };
    let (cx, cz) = (column("x_m")?, column("z_m")?);
    let mut rows = Rows {
        x: Vec::new(),
        z: Vec::new(),
    };
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(|s| s.trim()).collect();
        if fields.len() != names.len() {
            return Err(bad(format!(
                "line {line}: expected {} fields like the header, got {}",
                names.len(),
                fields.len()
            )));
        }
        let num = |c: usize, name: &str| {
            fields[c].parse::<f64>().map_err(|_| {
                bad(format!(
                    "line {line}: expected a number in column `{name}`, got `{}`",
                    excerpt(fields[c].as_bytes())
                ))
            })
        };
        let (x, z) = (num(cx, "x_m")?, num(cz, "z_m")?);
        rows.push(x, z, || format!("line {line}")).map_err(bad)?;
    }
    Ok((rows.x, rows.z))
}

fn read_arrow(path: &Path, bytes: Vec<u8>) -> Result<(Vec<f64>, Vec<f64>)> {
    use arrow::array::{Array, AsArray};
    use arrow::datatypes::{DataType, Float64Type};
    let bad = |m: String| Error::input(path, m);
    let reader = arrow::ipc::reader::FileReader::try_new(std::io::Cursor::new(bytes), None)
        .map_err(|e| bad(format!("cannot read the Arrow file: {e}")))?;
    let mut rows = Rows {
        x: Vec::new(),
        z: Vec::new(),
    };
    let mut row = 0usize;
    for batch in reader {
        let batch = batch.map_err(|e| bad(format!("cannot read the Arrow file: {e}")))?;
        let column = |name: &str| -> Result<arrow::array::ArrayRef> {
            let c = batch
                .column_by_name(name)
                .ok_or_else(|| bad(format!("expected a column `{name}`")))?;
            if !matches!(c.data_type(), DataType::Float64 | DataType::Float32) {
                return Err(bad(format!(
                    "column `{name}`: expected floating-point numbers, got {}",
                    c.data_type()
                )));
            }
            arrow::compute::cast(c, &DataType::Float64)
                .map_err(|e| bad(format!("column `{name}`: {e}")))
        };
        let (x, z) = (column("x_m")?, column("z_m")?);
        let (x, z) = (
            x.as_primitive::<Float64Type>(),
            z.as_primitive::<Float64Type>(),
        );
        for i in 0..batch.num_rows() {
            if x.is_null(i) || z.is_null(i) {
                return Err(bad(format!(
                    "row {}: expected x_m and z_m, got a null",
                    row + i
                )));
            }
            rows.push(x.value(i), z.value(i), || format!("row {}", row + i))
                .map_err(bad)?;
        }
        row += batch.num_rows();
    }
    Ok((rows.x, rows.z))
}
