//! Exposure boundaries judged band by band, the way ISO 2631:1985 did (the paper's Fig. 10):
//! curves of the permitted 1/3-octave rms acceleration against frequency, one per exposure
//! time. The standard's curves are not in the project's reference material, so the tool ships
//! none: `[exposure] boundaries = "FILE"` names a table the user transcribes from their own
//! copy (CSV or Arrow: `frequency_hz, exposure_h, a_rms_mps2`, one row per point of a curve).
//!
//! A run's permitted exposure is that of its worst band: for each band, the exposure time at
//! which the boundary meets the band's rms — the boundary at the band's centre frequency by
//! log-log interpolation along each curve, then log-log interpolation between the curves of
//! the two bracketing exposure times — and the least of these over the bands.

use super::bands::{band_centre_hz, BANDS};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Most bytes of a boundary table: a transcription is some hundreds of rows.
pub const MAX_BOUNDARY_BYTES: u64 = 16 << 20;

/// One boundary: the permitted rms (m/s²) at each frequency (Hz, increasing) for an exposure
/// time (h).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    pub exposure_h: f64,
    pub frequency_hz: Vec<f64>,
    pub a_rms_mps2: Vec<f64>,
}

/// Most curves of a table (ISO 2631:1985 draws nine exposure times) and most points of one
/// curve: bounds on what a transcription holds, and on the table recorded in every result file.
pub const MAX_CURVES: usize = 64;
pub const MAX_CURVE_POINTS: usize = 1024;

/// A validated boundary table: two to [`MAX_CURVES`] curves, sorted by exposure time, each
/// spanning the 20 bands' centre frequencies, each lower than the one before it at every band.
/// Read back from JSON (the results' metadata) it is checked again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Curves", into = "Curves")]
pub struct BoundaryTable {
    pub curves: Vec<Curve>,
    /// Each curve's permitted rms at the 20 band centres, m/s² (computed once).
    at_bands: Vec<[f64; BANDS]>,
}

/// The serialised form of a [`BoundaryTable`]: its curves.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Curves {
    curves: Vec<Curve>,
}

impl TryFrom<Curves> for BoundaryTable {
    type Error = String;
    fn try_from(c: Curves) -> std::result::Result<Self, String> {
        BoundaryTable::new(c.curves)
    }
}

impl From<BoundaryTable> for Curves {
    fn from(t: BoundaryTable) -> Curves {
        Curves { curves: t.curves }
    }
}

/// The exposure a run's bands permit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoundaryExposure {
    /// Hours permitted by the worst band, within what the table can say: 0 when a band
    /// exceeds the shortest time's curve (not even that time is permitted), the longest time
    /// when every band lies at or below its curve (at least that long). Both ends err on the
    /// side of the crew.
    pub permitted_h: f64,
    /// Centre frequency of that band, Hz.
    pub band_hz: f64,
}

impl Curve {
    /// The permitted rms at `f_hz` inside the curve's span, by log-log interpolation between
    /// the two points around it, m/s².
    pub fn a_rms_at(&self, f_hz: f64) -> f64 {
        let (fs, a) = (&self.frequency_hz, &self.a_rms_mps2);
        let i = fs.partition_point(|&v| v < f_hz).clamp(1, fs.len() - 1);
        let t = (f_hz / fs[i - 1]).ln() / (fs[i] / fs[i - 1]).ln();
        (a[i - 1].ln() + t * (a[i] / a[i - 1]).ln()).exp()
    }
}

impl BoundaryTable {
    /// Reads and checks a table (a regular file of at most [`MAX_BOUNDARY_BYTES`]), with the
    /// SHA-256 of its bytes; errors name the file (the caller adds the key or argument).
    pub fn read(path: &Path) -> Result<(BoundaryTable, String)> {
        let bytes = crate::files::read_regular_file(
            path,
            "the exposure boundary table",
            MAX_BOUNDARY_BYTES,
        )?;
        let sha256 = crate::files::sha256_hex(&bytes);
        let t = crate::table::read_columns(
            path,
            bytes,
            &["frequency_hz", "exposure_h", "a_rms_mps2"],
            "a boundary table",
        )?;
        let bad = |m: String| Error::input(path, m);
        let mut curves: Vec<Curve> = Vec::new();
        for i in 0..t.len() {
            let (f, h, a) = (t.values[0][i], t.values[1][i], t.values[2][i]);
            if f <= 0.0 || h <= 0.0 || a <= 0.0 {
                return Err(bad(format!(
                    "{}: expected positive frequency_hz, exposure_h and a_rms_mps2, got {f}, {h}, {a}",
                    t.at(i)
                )));
            }
            let index = match curves.iter().position(|c| c.exposure_h == h) {
                Some(j) => j,
                None if curves.len() == MAX_CURVES => {
                    return Err(bad(format!(
                        "{}: expected at most {MAX_CURVES} exposure times, got another (exposure_h = {h})",
                        t.at(i)
                    )));
                }
                None => {
                    curves.push(Curve {
                        exposure_h: h,
                        frequency_hz: Vec::new(),
                        a_rms_mps2: Vec::new(),
                    });
                    curves.len() - 1
                }
            };
            let curve = &mut curves[index];
            if let Some(&last) = curve.frequency_hz.last() {
                if f <= last {
                    return Err(bad(format!(
                        "{}: expected frequency_hz to increase along the curve of exposure_h = {h}, got {f} after {last}",
                        t.at(i)
                    )));
                }
            }
            if curve.frequency_hz.len() == MAX_CURVE_POINTS {
                return Err(bad(format!(
                    "{}: expected at most {MAX_CURVE_POINTS} points on the curve of exposure_h = {h}",
                    t.at(i)
                )));
            }
            curve.frequency_hz.push(f);
            curve.a_rms_mps2.push(a);
        }
        let table = BoundaryTable::new(curves).map_err(bad)?;
        Ok((table, sha256))
    }

    /// Sorts the curves by exposure time and checks them (see [`BoundaryTable`]).
    pub fn new(mut curves: Vec<Curve>) -> std::result::Result<BoundaryTable, String> {
        curves.sort_by(|a, b| a.exposure_h.total_cmp(&b.exposure_h));
        if curves.len() < 2 {
            return Err(format!(
                "expected curves for at least two exposure times (exposure_h), got {}",
                curves.len()
            ));
        }
        let (lo, hi) = (band_centre_hz(0), band_centre_hz(BANDS - 1));
        for c in &curves {
            let n = c.frequency_hz.len();
            if n != c.a_rms_mps2.len() || n < 2 {
                return Err(format!(
                    "the curve of exposure_h = {}: expected at least two points, got {n}",
                    c.exposure_h
                ));
            }
            let (first, last) = (c.frequency_hz[0], c.frequency_hz[n - 1]);
            if first > lo * (1.0 + 1e-9) || last < hi * (1.0 - 1e-9) {
                return Err(format!(
                    "the curve of exposure_h = {} spans {first}–{last} Hz; the 1/3-octave bands need {lo}–{hi:.2} Hz (nominal 1–80 Hz)",
                    c.exposure_h
                ));
            }
        }
        if curves.len() > MAX_CURVES
            || curves
                .iter()
                .any(|c| c.frequency_hz.len() > MAX_CURVE_POINTS)
        {
            return Err(format!(
                "expected at most {MAX_CURVES} curves of at most {MAX_CURVE_POINTS} points"
            ));
        }
        let at_bands: Vec<[f64; BANDS]> = curves
            .iter()
            .map(|c| std::array::from_fn(|k| c.a_rms_at(band_centre_hz(k))))
            .collect();
        for (k, f) in (0..BANDS).map(|k| (k, band_centre_hz(k))) {
            for j in 1..curves.len() {
                let (a0, a1) = (at_bands[j - 1][k], at_bands[j][k]);
                if a1 >= a0 {
                    return Err(format!(
                        "at {f:.2} Hz the curve of exposure_h = {} ({a1:.4} m/s²) is not below that of exposure_h = {} ({a0:.4} m/s²): a longer exposure must permit less",
                        curves[j].exposure_h, curves[j - 1].exposure_h
                    ));
                }
            }
        }
        Ok(BoundaryTable { curves, at_bands })
    }

    /// Hours permitted by a band of rms `a_mps2` at `f_hz`: log-log interpolation in time
    /// between the curves that bracket it; 0 above the shortest time's curve, the longest time
    /// at or below the longest's (see [`BoundaryExposure`]); NaN for a non-finite rms.
    pub fn permitted_h(&self, f_hz: f64, a_mps2: f64) -> f64 {
        let limits: Vec<f64> = self.curves.iter().map(|c| c.a_rms_at(f_hz)).collect();
        self.permitted_between(&limits, a_mps2)
    }

    /// [`permitted_h`](Self::permitted_h) with the curves' limits at the frequency given
    /// (decreasing with exposure time).
    fn permitted_between(&self, limits: &[f64], a_mps2: f64) -> f64 {
        let last = self.curves.len() - 1;
        if !a_mps2.is_finite() {
            return f64::NAN;
        }
        if a_mps2 > limits[0] {
            return 0.0;
        }
        if a_mps2 <= limits[last] {
            return self.curves[last].exposure_h;
        }
        // The pair j, j + 1 with limits[j] ≥ a > limits[j + 1].
        let j = (0..last)
            .find(|&j| a_mps2 > limits[j + 1])
            .unwrap_or(last - 1);
        let (t0, t1) = (
            self.curves[j].exposure_h.ln(),
            self.curves[j + 1].exposure_h.ln(),
        );
        let (l0, l1) = (limits[j].ln(), limits[j + 1].ln());
        (t0 + (a_mps2.ln() - l0) / (l1 - l0) * (t1 - t0)).exp()
    }

    /// The band-by-band rule over a run's unweighted 1/3-octave rms: the least permitted time
    /// and its band; where bands tie (several at the longest time, or at 0) the band furthest
    /// over the longest time's curve (the largest rms over that curve).
    pub fn exposure(&self, band_rms_mps2: &[f64; BANDS]) -> BoundaryExposure {
        let longest = self.at_bands.last().expect("at least two curves");
        let mut worst: Option<(f64, f64, f64)> = None;
        for (k, &a) in band_rms_mps2.iter().enumerate() {
            let limits: Vec<f64> = self.at_bands.iter().map(|c| c[k]).collect();
            let (t, over) = (self.permitted_between(&limits, a), a / longest[k]);
            if t.is_nan() {
                continue;
            }
            if worst.is_none_or(|(t0, over0, _)| t < t0 || (t == t0 && over > over0)) {
                worst = Some((t, over, band_centre_hz(k)));
            }
        }
        let (permitted_h, _, band_hz) = worst.unwrap_or((f64::NAN, f64::NAN, f64::NAN));
        BoundaryExposure {
            permitted_h,
            band_hz,
        }
    }
}
