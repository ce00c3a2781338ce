//! `[terrain]`: the course (DESIGN §3.5) — its kinds, how the table is read with each kind's
//! fields and defaults, a measured profile's samples, and the course's range checks.

use super::range::{Checker, RangeError};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// How a spectral course's bin amplitudes are drawn (its phases are always uniform).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Amplitudes {
    /// A_k = sqrt(2 G_d(n_k) Δn): each realisation's periodogram is the target PSD.
    #[default]
    Deterministic,
    /// A_k = sqrt(2 G_d(n_k) Δn) · sqrt(−ln U_k), U_k uniform on (0, 1]: Rayleigh amplitudes with
    /// E(A_k²) = 2 G_d(n_k) Δn, so the profile is Gaussian and its power in each bin exponential.
    Random,
}

/// `[terrain]`: the course (DESIGN §3.5). Amplitude convention: `amplitude_m` of `sine` is the
/// semi-amplitude (z = A sin 2πx/λ, peak-to-peak 2A); the `height_m` of every other shape is the
/// crest height above the flat (peak-to-trough). Which fields each kind requires, and the
/// defaults of the others, are in `TERRAIN_KINDS`, which reads the `[terrain]` table.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Terrain {
    /// Flat road of the given length.
    Flat { length_m: f64 },
    /// `waves` continuous periods of z = A sin(2π x/λ).
    Sine {
        wavelength_m: f64,
        amplitude_m: f64,
        waves: u32,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// `waves` continuous periods of z = (h/2)(1 − cos 2π x/λ).
    Haversine {
        wavelength_m: f64,
        height_m: f64,
        waves: u32,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// One half-sine bump z = h sin(π x/L).
    HalfSineBump {
        length_m: f64,
        height_m: f64,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// Ramp up over `ramp_m`, flat top `top_m`, ramp down over `ramp_m`.
    Trapezoid {
        ramp_m: f64,
        top_m: f64,
        height_m: f64,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// A step of `height_m` (negative: a step down) that stays for the rest of the course.
    Step {
        height_m: f64,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// An ISO 8608 random profile `length_m` long: G_d(n) = G_d(n0) (n/n0)^−w with n0 = 0.1
    /// cycles/m over [n_min, n_max], synthesised by inverse real FFT with uniform random phases
    /// seeded from (study seed, terrain case). `class` "A"–"H" takes the class-mean G_d(n0) of
    /// ISO 8608:2016 (A 16e-6 m³, ×4 per class to H 262 144e-6 m³); `gd_n0_m3` gives a custom one.
    /// The profile fades in and out over `fade_m` (raised cosine) to meet the flat lead-in/out.
    /// Sweep `realisation` (an index, unused otherwise) for several realisations of one spectrum:
    /// each terrain case draws its own phases. `amplitudes`: `deterministic` (default; every
    /// bin carries exactly its PSD, ISO 8608's sum of sinusoids) or `random` (Rayleigh
    /// amplitudes, a Gaussian process whose realisations scatter as real roads of the class do).
    Iso8608 {
        realisation: u32,
        amplitudes: Amplitudes,
        class: Option<String>,
        gd_n0_m3: Option<f64>,
        waviness: f64,
        n_min_cycles_per_m: f64,
        n_max_cycles_per_m: f64,
        length_m: f64,
        fade_m: f64,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// An off-road course given by its RMS elevation in the NRMM convention: `rms_m` is the rms
    /// of the profile after a 60 ft (18.288 m) high-pass (the "detrended" rms). The spectrum has
    /// the ISO 8608 shape (n/n0)^−w over [n_min, n_max], scaled so that every realisation's
    /// random section has exactly that detrended rms; phases, fade and lead-in/out as `iso8608`.
    /// With `amplitudes = "random"` the bins' amplitudes are Rayleigh-distributed as for
    /// `iso8608`, then scaled together so that each realisation keeps that detrended rms.
    RmsElevation {
        realisation: u32,
        amplitudes: Amplitudes,
        rms_m: f64,
        waviness: f64,
        n_min_cycles_per_m: f64,
        n_max_cycles_per_m: f64,
        length_m: f64,
        fade_m: f64,
        lead_in_m: f64,
        lead_out_m: f64,
    },
    /// A measured profile: columns `x_m` and `z_m` of a CSV file (a header line naming them;
    /// `#` comments) or an Arrow IPC file, its path relative to the study file. The course uses
    /// `length_m` (default: all of it) from `start_m` past the first sample, resampled at
    /// `simulation.terrain_spacing_m` by linear interpolation and shifted so that it starts at
    /// z = 0 after the flat lead-in; it holds its last elevation over the lead-out.
    Measured {
        file: String,
        start_m: f64,
        length_m: Option<f64>,
        lead_in_m: f64,
        lead_out_m: f64,
        /// The samples, read by the plan (not part of the study text).
        #[serde(skip)]
        samples: Samples,
    },
    /// A rectangular pothole `depth_m` deep and `length_m` long.
    Pothole {
        length_m: f64,
        depth_m: f64,
        lead_in_m: f64,
        lead_out_m: f64,
    },
}

/// Cut-off of the NRMM detrending, cycles/m: a 60 ft (18.288 m) high-pass.
pub const NRMM_HIGH_PASS_CYCLES_PER_M: f64 = 1.0 / 18.288;

/// The samples of a measured profile: strictly increasing x (m) and z (m), with the SHA-256 of
/// the file's bytes they were read from (the dataset identity records it). Empty until the
/// plan reads them ([`Samples::read`], beside the terrain code).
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
    /// Samples read from a file whose bytes hash to `sha256`; `x_m` strictly increasing, at
    /// least two of them, as long as `z_m`.
    pub(crate) fn new(x_m: Vec<f64>, z_m: Vec<f64>, sha256: String) -> Samples {
        Samples(Some(Arc::new(Profile { x_m, z_m, sha256 })))
    }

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
}

fn lead_in() -> f64 {
    10.0
}
fn waviness() -> f64 {
    2.0
}
/// The band's ends, cycles/m: wavelengths from 20 m down to 0.1 m.
fn n_min() -> f64 {
    0.05
}
fn n_max() -> f64 {
    10.0
}
fn fade() -> f64 {
    5.0
}

/// ISO 8608 class-mean displacement PSD at n0 = 0.1 cycles/m, m³ (classes A–H).
pub fn iso8608_class_gd_n0_m3(class: &str) -> Option<f64> {
    let i = ["A", "B", "C", "D", "E", "F", "G", "H"]
        .iter()
        .position(|c| c.eq_ignore_ascii_case(class))?;
    Some(16e-6 * 4f64.powi(i as i32))
}
fn lead_out() -> f64 {
    20.0
}

impl Default for Terrain {
    fn default() -> Self {
        // The paper's course: seven continuous 4 m waves of 150 mm.
        Terrain::Sine {
            wavelength_m: 4.0,
            amplitude_m: 0.15,
            waves: 7,
            lead_in_m: lead_in(),
            lead_out_m: lead_out(),
        }
    }
}

/// Reads one `[terrain]` kind's fields from its table.
type ReadKind = fn(&mut TerrainFields) -> Result<Terrain, String>;

/// Every `[terrain]` kind: its `kind` name and how its fields are read, with their defaults.
const TERRAIN_KINDS: [(&str, ReadKind); 10] = [
    ("flat", |f| {
        Ok(Terrain::Flat {
            length_m: f.required("length_m")?,
        })
    }),
    ("sine", |f| {
        Ok(Terrain::Sine {
            wavelength_m: f.required("wavelength_m")?,
            amplitude_m: f.required("amplitude_m")?,
            waves: f.required("waves")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("haversine", |f| {
        Ok(Terrain::Haversine {
            wavelength_m: f.required("wavelength_m")?,
            height_m: f.required("height_m")?,
            waves: f.required("waves")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("half-sine-bump", |f| {
        Ok(Terrain::HalfSineBump {
            length_m: f.required("length_m")?,
            height_m: f.required("height_m")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("trapezoid", |f| {
        Ok(Terrain::Trapezoid {
            ramp_m: f.required("ramp_m")?,
            top_m: f.required("top_m")?,
            height_m: f.required("height_m")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("step", |f| {
        Ok(Terrain::Step {
            height_m: f.required("height_m")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("iso8608", |f| {
        Ok(Terrain::Iso8608 {
            realisation: f.or("realisation", 0)?,
            amplitudes: f.or("amplitudes", Amplitudes::default())?,
            class: f.optional("class")?,
            gd_n0_m3: f.optional("gd_n0_m3")?,
            waviness: f.or("waviness", waviness())?,
            n_min_cycles_per_m: f.or("n_min_cycles_per_m", n_min())?,
            n_max_cycles_per_m: f.or("n_max_cycles_per_m", n_max())?,
            length_m: f.required("length_m")?,
            fade_m: f.or("fade_m", fade())?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("rms-elevation", |f| {
        Ok(Terrain::RmsElevation {
            realisation: f.or("realisation", 0)?,
            amplitudes: f.or("amplitudes", Amplitudes::default())?,
            rms_m: f.required("rms_m")?,
            waviness: f.or("waviness", waviness())?,
            n_min_cycles_per_m: f.or("n_min_cycles_per_m", n_min())?,
            n_max_cycles_per_m: f.or("n_max_cycles_per_m", n_max())?,
            length_m: f.required("length_m")?,
            fade_m: f.or("fade_m", fade())?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
    ("measured", |f| {
        Ok(Terrain::Measured {
            file: f.required("file")?,
            start_m: f.or("start_m", 0.0)?,
            length_m: f.optional("length_m")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
            samples: Default::default(),
        })
    }),
    ("pothole", |f| {
        Ok(Terrain::Pothole {
            length_m: f.required("length_m")?,
            depth_m: f.required("depth_m")?,
            lead_in_m: f.or("lead_in_m", lead_in())?,
            lead_out_m: f.or("lead_out_m", lead_out())?,
        })
    }),
];

/// What a `[terrain]` field of this type holds, for the error that it is missing.
trait FieldType: serde::de::DeserializeOwned {
    const EXPECTED: &'static str;
}
impl FieldType for f64 {
    const EXPECTED: &'static str = "a number";
}
impl FieldType for u32 {
    const EXPECTED: &'static str = "a non-negative integer";
}
impl FieldType for String {
    const EXPECTED: &'static str = "a string";
}

/// The fields of one `[terrain]` table, taken one key at a time so that each error names its
/// key (`terrain.length_m`), what was expected and what was given.
struct TerrainFields {
    kind: &'static str,
    table: toml::Table,
    known: Vec<&'static str>,
}

impl TerrainFields {
    fn optional<T: serde::de::DeserializeOwned>(
        &mut self,
        key: &'static str,
    ) -> Result<Option<T>, String> {
        self.known.push(key);
        self.table
            .remove(key)
            .map(|v| {
                v.try_into()
                    .map_err(|e| format!("key `terrain.{key}`: {}", e.message().trim()))
            })
            .transpose()
    }
    fn or<T: serde::de::DeserializeOwned>(
        &mut self,
        key: &'static str,
        default: T,
    ) -> Result<T, String> {
        Ok(self.optional(key)?.unwrap_or(default))
    }
    fn required<T: FieldType>(&mut self, key: &'static str) -> Result<T, String> {
        self.optional(key)?.ok_or_else(|| {
            format!(
                "key `terrain.{key}`: expected {} (a `{}` course needs it), got none",
                T::EXPECTED,
                self.kind
            )
        })
    }
}

/// `names` as a list for an error: `a`, `b`, `c`.
fn listed(names: impl IntoIterator<Item = &'static str>) -> String {
    names
        .into_iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl<'de> Deserialize<'de> for Terrain {
    /// In two steps, `kind` and then that kind's fields, so that each error names its key
    /// (serde's internally tagged enums name none).
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut table = toml::Table::deserialize(deserializer)?;
        let kinds = || listed(TERRAIN_KINDS.iter().map(|k| k.0));
        let kind = table.remove("kind");
        let Some(&(kind, read)) = TERRAIN_KINDS
            .iter()
            .find(|k| kind.as_ref().and_then(|v| v.as_str()) == Some(k.0))
        else {
            let got = match &kind {
                None => "none".to_string(),
                Some(toml::Value::String(s)) => crate::text::quoted(s),
                Some(v) => crate::text::excerpt(v.to_string().as_bytes()),
            };
            return Err(serde::de::Error::custom(format!(
                "key `terrain.kind`: expected one of {}, got {got}",
                kinds()
            )));
        };
        let mut fields = TerrainFields {
            kind,
            table,
            known: Vec::new(),
        };
        let terrain = read(&mut fields).map_err(serde::de::Error::custom)?;
        match fields.table.keys().next() {
            Some(k) => Err(serde::de::Error::custom(format!(
                "key `terrain.{}`: unknown for a `{kind}` course; expected `kind` or one of {}{}",
                crate::text::excerpt(k.as_bytes()),
                listed(fields.known.iter().copied()),
                crate::text::hint(k, fields.known.iter().copied())
            ))),
            None => Ok(terrain),
        }
    }
}

impl Terrain {
    /// Checks the course's dimensions; `key` prefixes are `terrain.`.
    pub fn validate(&self) -> Result<(), RangeError> {
        let mut c = Checker { errors: Vec::new() };
        let (lead_in_m, lead_out_m) = match self {
            Terrain::Flat { length_m } => {
                c.positive("terrain.length_m", *length_m, "length in m");
                (0.0, 0.0)
            }
            Terrain::Sine {
                wavelength_m,
                amplitude_m,
                waves,
                lead_in_m,
                lead_out_m,
            } => {
                c.positive("terrain.wavelength_m", *wavelength_m, "length in m");
                c.non_negative("terrain.amplitude_m", *amplitude_m, "amplitude in m");
                c.check_given("terrain.waves", waves, *waves >= 1, "at least 1 wave");
                (*lead_in_m, *lead_out_m)
            }
            Terrain::Haversine {
                wavelength_m,
                height_m,
                waves,
                lead_in_m,
                lead_out_m,
            } => {
                c.positive("terrain.wavelength_m", *wavelength_m, "length in m");
                c.check_given("terrain.waves", waves, *waves >= 1, "at least 1 wave");
                c.check("terrain.height_m", *height_m, true, "a height in m");
                (*lead_in_m, *lead_out_m)
            }
            Terrain::HalfSineBump {
                length_m,
                height_m,
                lead_in_m,
                lead_out_m,
            } => {
                c.positive("terrain.length_m", *length_m, "length in m");
                c.check("terrain.height_m", *height_m, true, "a height in m");
                (*lead_in_m, *lead_out_m)
            }
            Terrain::Trapezoid {
                ramp_m,
                top_m,
                height_m,
                lead_in_m,
                lead_out_m,
            } => {
                c.positive("terrain.ramp_m", *ramp_m, "length in m");
                c.non_negative("terrain.top_m", *top_m, "length in m");
                c.check("terrain.height_m", *height_m, true, "a height in m");
                (*lead_in_m, *lead_out_m)
            }
            Terrain::Step {
                height_m,
                lead_in_m,
                lead_out_m,
            } => {
                c.check("terrain.height_m", *height_m, true, "a height in m");
                (*lead_in_m, *lead_out_m)
            }
            Terrain::Iso8608 {
                realisation: _,
                amplitudes: _,
                class,
                gd_n0_m3,
                waviness,
                n_min_cycles_per_m,
                n_max_cycles_per_m,
                length_m,
                fade_m,
                lead_in_m,
                lead_out_m,
            } => {
                match (class, gd_n0_m3) {
                    (Some(name), None) => c.check_given(
                        "terrain.class",
                        crate::text::quoted(name),
                        iso8608_class_gd_n0_m3(name).is_some(),
                        "an ISO 8608 class, \"A\" to \"H\"",
                    ),
                    (None, Some(g)) => c.positive("terrain.gd_n0_m3", *g, "PSD in m³"),
                    (Some(name), Some(g)) => c.check_given(
                        "terrain.class",
                        format!("class {} and gd_n0_m3 {g}", crate::text::quoted(name)),
                        false,
                        "exactly one of `class` and `gd_n0_m3`",
                    ),
                    (None, None) => c.check_given(
                        "terrain.class",
                        "neither",
                        false,
                        "exactly one of `class` and `gd_n0_m3`",
                    ),
                }
                spectrum_checks(
                    &mut c,
                    *waviness,
                    *n_min_cycles_per_m,
                    *n_max_cycles_per_m,
                    *length_m,
                    *fade_m,
                );
                (*lead_in_m, *lead_out_m)
            }
            Terrain::RmsElevation {
                realisation: _,
                amplitudes: _,
                rms_m,
                waviness,
                n_min_cycles_per_m,
                n_max_cycles_per_m,
                length_m,
                fade_m,
                lead_in_m,
                lead_out_m,
            } => {
                c.positive("terrain.rms_m", *rms_m, "rms elevation in m");
                spectrum_checks(
                    &mut c,
                    *waviness,
                    *n_min_cycles_per_m,
                    *n_max_cycles_per_m,
                    *length_m,
                    *fade_m,
                );
                c.check(
                    "terrain.n_max_cycles_per_m",
                    *n_max_cycles_per_m,
                    *n_max_cycles_per_m > NRMM_HIGH_PASS_CYCLES_PER_M,
                    "a band reaching above the 60 ft high-pass (1/18.288 m = 0.0547 cycles/m)",
                );
                (*lead_in_m, *lead_out_m)
            }
            Terrain::Measured {
                file,
                start_m,
                length_m,
                lead_in_m,
                lead_out_m,
                ..
            } => {
                c.check_given(
                    "terrain.file",
                    crate::text::quoted(file),
                    !file.trim().is_empty(),
                    "the path of a CSV or Arrow profile with columns x_m and z_m",
                );
                c.non_negative("terrain.start_m", *start_m, "length in m");
                if let Some(l) = length_m {
                    c.positive("terrain.length_m", *l, "length in m");
                }
                (*lead_in_m, *lead_out_m)
            }
            Terrain::Pothole {
                length_m,
                depth_m,
                lead_in_m,
                lead_out_m,
            } => {
                c.positive("terrain.length_m", *length_m, "length in m");
                c.non_negative("terrain.depth_m", *depth_m, "depth in m");
                (*lead_in_m, *lead_out_m)
            }
        };
        c.non_negative("terrain.lead_in_m", lead_in_m, "length in m");
        c.non_negative("terrain.lead_out_m", lead_out_m, "length in m");
        match c.errors.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// The checks shared by the spectral courses (`iso8608`, `rms-elevation`).
fn spectrum_checks(
    c: &mut Checker,
    waviness: f64,
    n_min_cycles_per_m: f64,
    n_max_cycles_per_m: f64,
    length_m: f64,
    fade_m: f64,
) {
    c.positive("terrain.waviness", waviness, "exponent");
    c.positive(
        "terrain.n_min_cycles_per_m",
        n_min_cycles_per_m,
        "spatial frequency in cycles/m",
    );
    c.check(
        "terrain.n_max_cycles_per_m",
        n_max_cycles_per_m,
        n_max_cycles_per_m > n_min_cycles_per_m,
        "a spatial frequency above n_min_cycles_per_m",
    );
    c.check(
        "terrain.length_m",
        length_m,
        length_m >= 2.0 / n_min_cycles_per_m,
        "at least two of the longest wavelengths (2 / n_min_cycles_per_m)",
    );
    c.check(
        "terrain.fade_m",
        fade_m,
        fade_m >= 0.0 && 2.0 * fade_m <= length_m,
        "a fade of at most half the length",
    );
}
