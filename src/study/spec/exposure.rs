//! `[exposure]`: the seat's 1/3-octave spectrum and the band-by-band exposure view.

use serde::{Deserialize, Serialize};

/// `[exposure]`: the opt-in seat spectrum and the band-by-band exposure view.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Exposure {
    /// 1/3-octave rms of the seat acceleration, 1–80 Hz, unweighted and `Wk`-weighted, as two
    /// list columns (on whenever `boundaries` is given).
    #[serde(default)]
    pub bands: Option<bool>,
    /// A boundary table (CSV or Arrow: frequency_hz, exposure_h, a_rms_mps2) transcribed by the
    /// user from their copy of ISO 2631:1985, relative to the study file.
    #[serde(default)]
    pub boundaries: Option<String>,
}

impl Exposure {
    /// Whether the runs carry band filters.
    pub fn bands_on(&self) -> bool {
        self.bands.unwrap_or(false) || self.boundaries.is_some()
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.bands == Some(false) && self.boundaries.is_some() {
            return Err(
                "key `exposure.bands`: the band-by-band view of `exposure.boundaries` needs the 1/3-octave bands; expected true or no key".into(),
            );
        }
        if self
            .boundaries
            .as_deref()
            .is_some_and(|b| b.trim().is_empty())
        {
            return Err("key `exposure.boundaries`: expected the path of a boundary table, got an empty string".into());
        }
        Ok(())
    }
}
