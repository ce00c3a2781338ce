//! The study file's parameter tree (serde + TOML) with the documented defaults and the
//! physical-range checks. Every field is addressable by its dotted path (`suspension.precharge_pa`).
//! The bottom of the study's layers: it needs no physics, and the model and the terrain read it.

use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Standard gravity, m/s² (DESIGN §2).
pub const G_MPS2: f64 = 9.80665;

/// Which vehicle model a study integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    QuarterCar,
    InPlane,
}

/// `[study]`: identity of the study.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyInfo {
    pub name: String,
    #[serde(default = "default_model")]
    pub model: ModelKind,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub description: String,
}

impl ModelKind {
    /// The name a study gives the model (`quarter-car`, `in-plane`): its serde name.
    pub fn name(self) -> String {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::String(name)) => name,
            _ => unreachable!("a unit variant serialises to its name"),
        }
    }
}

fn default_model() -> ModelKind {
    ModelKind::QuarterCar
}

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

/// `[simulation]`: integration and the run's speed.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    /// RK4 step, s.
    pub dt_s: f64,
    /// Vehicle speed when `speed_kmh` is not swept, km/h.
    pub speed_kmh: f64,
    /// Metrics are accumulated from this time on, s.
    pub metrics_from_s: f64,
    /// Simulated time, s; 0 means "the time to cross the whole course" (lead-in, obstacle, lead-out).
    pub duration_s: f64,
    /// Spacing of the stored terrain profile, m (read by linear interpolation).
    pub terrain_spacing_m: f64,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            dt_s: 0.0005,
            speed_kmh: 40.0,
            metrics_from_s: 0.0,
            duration_s: 0.0,
            terrain_spacing_m: 0.02,
        }
    }
}

/// `[vehicle]`: the quarter-car's masses and the wheel–track–ground contact.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Vehicle {
    /// Sprung mass per station, kg (paper: 4100 kg).
    pub sprung_mass_kg: f64,
    /// Unsprung mass (road wheel, arm share, track share), kg (paper: 380 kg).
    pub unsprung_mass_kg: f64,
    /// Contact stiffness of road wheel + track pad + ground, N/m.
    pub contact_stiffness_n_per_m: f64,
    /// Contact damping, N s/m.
    pub contact_damping_ns_per_m: f64,
}

impl Default for Vehicle {
    fn default() -> Self {
        Vehicle {
            sprung_mass_kg: 4100.0,
            unsprung_mass_kg: 380.0,
            // Rubber-tyred road wheel on a rubber-padded track over firm ground: 10^6–10^7 N/m.
            contact_stiffness_n_per_m: 3.0e6,
            contact_damping_ns_per_m: 3000.0,
        }
    }
}

/// Spring model of the unit: the hydro-gas unit, or a linear spring (a test configuration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringKind {
    Gas,
    Linear,
}

/// Damper model: the conductance network, or a linear dashpot (a test configuration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DamperKind {
    Hydraulic,
    Linear,
}

/// `[suspension]`: the hydro-gas unit's kinematics and gas spring (DESIGN §3.1).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Suspension {
    pub spring: SpringKind,
    /// Trailing-arm length, pivot to wheel centre, m.
    pub arm_length_m: f64,
    /// Arm angle at full rebound (positive up), rad.
    pub arm_angle_rebound_rad: f64,
    /// Arm angle at full bump, rad.
    pub arm_angle_bump_rad: f64,
    /// Crank radius, m.
    pub crank_radius_m: f64,
    /// Crank angle relative to the arm, φ = θ + β, rad.
    pub crank_phase_rad: f64,
    /// Connecting-rod length, m.
    pub rod_length_m: f64,
    /// Offset of the piston line from the pivot, m.
    pub piston_offset_m: f64,
    /// Piston area, m².
    pub piston_area_m2: f64,
    /// Gas precharge at full rebound, Pa (absolute).
    pub precharge_pa: f64,
    /// Gas volume at full rebound, m³.
    pub gas_volume_m3: f64,
    /// Polytropic index n of p V^n = const.
    pub polytropic_index: f64,
    /// Ambient pressure acting on the other side of the piston, Pa.
    pub ambient_pressure_pa: f64,
    /// Spring rate of the linear test spring (free at full rebound), N/m.
    pub linear_stiffness_n_per_m: f64,
    pub damper: Damper,
    pub stops: Stops,
    pub friction: Friction,
}

impl Default for Suspension {
    fn default() -> Self {
        Suspension {
            spring: SpringKind::Gas,
            // Geometry of a heavy-tank trailing-arm unit: 0.56 m arm swinging from −43° to +11.5°
            // gives 0.49 m of wheel travel (DESIGN §3.1 asks 0.45–0.55 m); a 0.18 m crank at
            // 0.9 rad ahead of the arm on a 0.45 m rod gives a progressive motion ratio of
            // 0.10 at rebound to 0.35 at bump and a 0.125 m piston stroke.
            arm_length_m: 0.56,
            arm_angle_rebound_rad: -0.75,
            arm_angle_bump_rad: 0.20,
            crank_radius_m: 0.18,
            crank_phase_rad: 0.9,
            rod_length_m: 0.45,
            piston_offset_m: 0.0,
            // 140 mm bore: the static pressure lands at 10.4 MPa, inside the 5–25 MPa of
            // production hydro-gas units.
            piston_area_m2: std::f64::consts::PI * 0.07 * 0.07,
            // Gas volume sized so full bump leaves 22 % of V_0; precharge so the static wheel
            // load of 4100 g sits at 43 % of the travel (0.214 m).
            precharge_pa: 7.0e6,
            gas_volume_m3: 2.47e-3,
            // Near-adiabatic compression of nitrogen at ride frequencies.
            polytropic_index: 1.4,
            ambient_pressure_pa: 101_325.0,
            linear_stiffness_n_per_m: 160_000.0,
            damper: Damper::default(),
            stops: Stops::default(),
            friction: Friction::default(),
        }
    }
}

/// `[suspension.damper]`: the conductance network between actuator cylinder and accumulator.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Damper {
    pub model: DamperKind,
    /// Coefficient of the linear test dashpot (wheel travel), N s/m.
    pub linear_ns_per_m: f64,
    /// Discharge coefficient C_d of every orifice.
    pub discharge_coefficient: f64,
    /// Oil density ρ, kg/m³.
    pub fluid_density_kg_per_m3: f64,
    /// Fixed bleed orifice (always open), m².
    pub bleed_area_m2: f64,
    /// Bump passage (check valve open for Q > 0), m².
    pub bump_area_m2: f64,
    /// Rebound passage (check valve open for Q < 0), m².
    pub rebound_area_m2: f64,
    /// Variable orifice area at u = 0, m².
    pub valve_area_min_m2: f64,
    /// Variable orifice area at u = 1, m².
    pub valve_area_max_m2: f64,
    /// Port in series with the parallel passages, m².
    pub port_area_m2: f64,
    /// Relief valve cracking pressure drop, Pa.
    pub relief_crack_pa: f64,
    /// Pressure drop at which the relief valve is fully open, Pa.
    pub relief_full_pa: f64,
    /// Relief valve area when fully open, m².
    pub relief_area_m2: f64,
}

impl Default for Damper {
    fn default() -> Self {
        Damper {
            model: DamperKind::Hydraulic,
            linear_ns_per_m: 15_000.0,
            // Sharp-edged orifices in mineral hydraulic oil.
            discharge_coefficient: 0.7,
            fluid_density_kg_per_m3: 870.0,
            bleed_area_m2: 2.0e-6,
            bump_area_m2: 18.0e-6,
            rebound_area_m2: 6.0e-6,
            valve_area_min_m2: 1.0e-6,
            valve_area_max_m2: 40.0e-6,
            port_area_m2: 200.0e-6,
            relief_crack_pa: 4.25e6,
            relief_full_pa: 7.0e6,
            relief_area_m2: 40.0e-6,
        }
    }
}

/// `[suspension.stops]`: progressive bump and rebound stops beyond [0, δ_max].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Stops {
    pub bump_stiffness_n_per_m: f64,
    pub bump_cubic_n_per_m3: f64,
    pub rebound_stiffness_n_per_m: f64,
    pub rebound_cubic_n_per_m3: f64,
    /// Contact damping while a stop is engaged, N s/m.
    pub damping_ns_per_m: f64,
}

impl Default for Stops {
    fn default() -> Self {
        Stops {
            // Elastomer bump stop: 2 MN/m growing to ~6 MN/m at 25 mm of penetration.
            bump_stiffness_n_per_m: 2.0e6,
            bump_cubic_n_per_m3: 2.0e9,
            rebound_stiffness_n_per_m: 2.0e6,
            rebound_cubic_n_per_m3: 2.0e9,
            damping_ns_per_m: 5000.0,
        }
    }
}

/// `[suspension.friction]`: seal friction F_c tanh(δ̇ / v_ε).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Friction {
    pub seal_force_n: f64,
    pub velocity_scale_mps: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Friction {
            seal_force_n: 0.0,
            velocity_scale_mps: 0.01,
        }
    }
}

/// Semi-active control law (DESIGN §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    Passive,
    SkyhookOnOff,
    SkyhookContinuous,
    Groundhook,
    Hybrid,
    Add,
    ShAdd,
}

/// How the valve delivers the desired force (DESIGN §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Actuator {
    Ideal,
    PidValve,
}

/// `[control]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    pub law: Law,
    pub actuator: Actuator,
    /// Valve opening of the passive unit (and minimum-damping fallback is u = 1).
    pub u_passive: f64,
    /// Sky-hook gain, N s/m (paper: 15000).
    pub csky_ns_per_m: f64,
    /// Ground-hook gain, N s/m.
    pub cground_ns_per_m: f64,
    /// Hybrid blend α: 1 is pure sky-hook, 0 pure ground-hook.
    pub hybrid_alpha: f64,
    /// Lower clip of the requested damping coefficient, N s/m.
    pub c_min_ns_per_m: f64,
    /// Upper clip, and the "on" value of ADD and SH-ADD, N s/m.
    pub c_max_ns_per_m: f64,
    /// SH-ADD crossover frequency α, rad/s.
    pub sh_add_crossover_rad_per_s: f64,
    pub pid: Pid,
}

impl Default for Control {
    fn default() -> Self {
        Control {
            law: Law::Passive,
            actuator: Actuator::Ideal,
            u_passive: 0.5,
            csky_ns_per_m: 15_000.0,
            cground_ns_per_m: 15_000.0,
            hybrid_alpha: 0.5,
            c_min_ns_per_m: 0.0,
            c_max_ns_per_m: 60_000.0,
            // Near the body mode of the default unit (about 1.1 Hz).
            sh_add_crossover_rad_per_s: 7.0,
            pid: Pid::default(),
        }
    }
}

/// `[control.pid]`: the PID valve actuator.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pid {
    /// Proportional gain on the normalised force error.
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki: f64,
    /// Derivative gain, s.
    pub kd: f64,
    /// Feed-forward opening u_ff.
    pub u_ff: f64,
    /// Controller sample rate, Hz (zero-order hold between samples).
    pub sample_rate_hz: f64,
    /// First-order valve time constant τ_v, s.
    pub valve_time_constant_s: f64,
    /// Force that normalises the error, N.
    pub force_ref_n: f64,
}

impl Default for Pid {
    fn default() -> Self {
        Pid {
            kp: 2.0,
            ki: 20.0,
            kd: 0.0,
            u_ff: 0.5,
            sample_rate_hz: 500.0,
            // Proportional damper valves respond in 5–20 ms.
            valve_time_constant_s: 0.01,
            force_ref_n: 10_000.0,
        }
    }
}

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

/// Most road-wheel stations per side the in-plane model carries (array size on CPU and GPU).
pub const MAX_STATIONS: usize = 8;

/// `[in_plane]`: the hull and its stations (DESIGN §3.4). Each station lumps the left and right
/// units (twice the force, wheel mass and contact stiffness of `[vehicle]` and `[suspension]`,
/// which describe one unit and one wheel). Wheel motion is taken as vertical (the arm's arc is
/// neglected) and track tension is neglected; the track bridges the terrain over
/// `track_contact_length_m` (a moving average of the profile).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InPlane {
    /// Sprung (hull) mass, kg: 14 units × 4100 kg, the paper's quarter-car share.
    pub hull_mass_kg: f64,
    /// Pitch moment of inertia about the CG, kg m².
    pub pitch_inertia_kgm2: f64,
    /// Station positions from the CG, positive forward, front station first, m.
    pub station_positions_m: Vec<f64>,
    /// Driver's seat position from the CG, positive forward, m.
    pub driver_position_m: f64,
    /// Length over which the track averages the terrain (one track pitch), m; 0 disables it.
    pub track_contact_length_m: f64,
}

impl Default for InPlane {
    fn default() -> Self {
        InPlane {
            hull_mass_kg: 14.0 * 4100.0,
            // A uniform hull 7 m long has a radius of gyration of 7/√12 = 2.0 m; mass is
            // concentrated nearer the CG (engine, turret ring), so 1.8 m: 57 400 × 1.8².
            pitch_inertia_kgm2: 14.0 * 4100.0 * 1.8 * 1.8,
            // Seven stations 0.8 m apart, centred on the CG (a 4.8 m track contact length).
            station_positions_m: vec![2.4, 1.6, 0.8, 0.0, -0.8, -1.6, -2.4],
            // The driver sits forward, near the front road wheel.
            driver_position_m: 2.6,
            // One track pitch of a heavy tank track.
            track_contact_length_m: 0.16,
        }
    }
}

/// The resolved parameters of one run: everything besides the speed. A design's `terrain` is
/// replaced by the run's terrain case when terrain parameters are swept.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Model {
    pub simulation: Simulation,
    pub vehicle: Vehicle,
    pub suspension: Suspension,
    pub control: Control,
    pub in_plane: InPlane,
    pub terrain: Terrain,
}

/// A parameter outside its physical range: which key, what was expected, what was given.
#[derive(Clone, Debug, PartialEq)]
pub struct RangeError {
    pub key: String,
    pub expected: String,
    pub got: String,
}

impl std::fmt::Display for RangeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "key `{}`: expected {}, got {}",
            self.key, self.expected, self.got
        )
    }
}

struct Checker {
    errors: Vec<RangeError>,
}

impl Checker {
    /// Checks a number: `ok` and finite.
    fn check(&mut self, key: &str, v: f64, ok: bool, expected: &str) {
        self.check_given(key, crate::text::number(v), ok && v.is_finite(), expected);
    }
    /// Checks any setting; `got` shows what was given (strings quoted with [`crate::text::quoted`]).
    fn check_given(&mut self, key: &str, got: impl std::fmt::Display, ok: bool, expected: &str) {
        if !ok {
            self.errors.push(RangeError {
                key: key.to_string(),
                expected: expected.to_string(),
                got: got.to_string(),
            });
        }
    }
    fn positive(&mut self, key: &str, v: f64, what: &str) {
        self.check(key, v, v > 0.0, &format!("a positive {what}"));
    }
    fn non_negative(&mut self, key: &str, v: f64, what: &str) {
        self.check(key, v, v >= 0.0, &format!("a non-negative {what}"));
    }
    fn unit_interval(&mut self, key: &str, v: f64) {
        self.check(key, v, (0.0..=1.0).contains(&v), "a value in [0, 1]");
    }
}

impl Model {
    /// Checks every parameter against its physical range; the first violation is returned. The
    /// linkage's geometry needs the unit's kinematics: [`crate::study::validate_model`] adds it.
    pub fn validate(&self) -> Result<(), RangeError> {
        if let Ok(tree) = toml::Value::try_from(self) {
            non_finite("", &tree)?;
        }
        let mut c = Checker { errors: Vec::new() };
        let s = &self.simulation;
        c.positive("simulation.dt_s", s.dt_s, "time step in s");
        c.positive("simulation.speed_kmh", s.speed_kmh, "speed in km/h");
        c.non_negative("simulation.metrics_from_s", s.metrics_from_s, "time in s");
        c.non_negative(
            "simulation.duration_s",
            s.duration_s,
            "time in s (0: cross the course)",
        );
        c.positive(
            "simulation.terrain_spacing_m",
            s.terrain_spacing_m,
            "length in m",
        );
        let v = &self.vehicle;
        c.positive("vehicle.sprung_mass_kg", v.sprung_mass_kg, "mass in kg");
        c.positive("vehicle.unsprung_mass_kg", v.unsprung_mass_kg, "mass in kg");
        c.positive(
            "vehicle.contact_stiffness_n_per_m",
            v.contact_stiffness_n_per_m,
            "stiffness in N/m",
        );
        c.non_negative(
            "vehicle.contact_damping_ns_per_m",
            v.contact_damping_ns_per_m,
            "damping in N s/m",
        );
        let u = &self.suspension;
        c.positive("suspension.arm_length_m", u.arm_length_m, "length in m");
        c.check(
            "suspension.arm_angle_rebound_rad",
            u.arm_angle_rebound_rad,
            u.arm_angle_rebound_rad > -1.5 && u.arm_angle_rebound_rad < u.arm_angle_bump_rad,
            "an angle in (−1.5, arm_angle_bump_rad) rad",
        );
        c.check(
            "suspension.arm_angle_bump_rad",
            u.arm_angle_bump_rad,
            u.arm_angle_bump_rad < 1.5,
            "an angle below 1.5 rad",
        );
        c.positive("suspension.crank_radius_m", u.crank_radius_m, "length in m");
        c.check(
            "suspension.rod_length_m",
            u.rod_length_m,
            u.rod_length_m > u.crank_radius_m + u.piston_offset_m.abs(),
            "a length above crank_radius_m + |piston_offset_m| (the rod must reach)",
        );
        c.check(
            "suspension.crank_phase_rad",
            u.crank_phase_rad,
            true,
            "an angle in rad",
        );
        c.check(
            "suspension.piston_offset_m",
            u.piston_offset_m,
            true,
            "a length in m",
        );
        c.positive("suspension.piston_area_m2", u.piston_area_m2, "area in m²");
        c.check(
            "suspension.precharge_pa",
            u.precharge_pa,
            u.precharge_pa > u.ambient_pressure_pa,
            "an absolute pressure above ambient_pressure_pa",
        );
        c.positive("suspension.gas_volume_m3", u.gas_volume_m3, "volume in m³");
        c.check(
            "suspension.polytropic_index",
            u.polytropic_index,
            (1.0..=1.67).contains(&u.polytropic_index),
            "an index in [1, 1.67] (isothermal to monatomic adiabatic)",
        );
        c.non_negative(
            "suspension.ambient_pressure_pa",
            u.ambient_pressure_pa,
            "pressure in Pa",
        );
        c.positive(
            "suspension.linear_stiffness_n_per_m",
            u.linear_stiffness_n_per_m,
            "stiffness in N/m",
        );
        let d = &u.damper;
        c.non_negative(
            "suspension.damper.linear_ns_per_m",
            d.linear_ns_per_m,
            "damping in N s/m",
        );
        c.check(
            "suspension.damper.discharge_coefficient",
            d.discharge_coefficient,
            d.discharge_coefficient > 0.0 && d.discharge_coefficient <= 1.0,
            "a coefficient in (0, 1]",
        );
        c.positive(
            "suspension.damper.fluid_density_kg_per_m3",
            d.fluid_density_kg_per_m3,
            "density in kg/m³",
        );
        c.non_negative(
            "suspension.damper.bleed_area_m2",
            d.bleed_area_m2,
            "area in m²",
        );
        c.non_negative(
            "suspension.damper.bump_area_m2",
            d.bump_area_m2,
            "area in m²",
        );
        c.non_negative(
            "suspension.damper.rebound_area_m2",
            d.rebound_area_m2,
            "area in m²",
        );
        c.non_negative(
            "suspension.damper.valve_area_min_m2",
            d.valve_area_min_m2,
            "area in m²",
        );
        c.check(
            "suspension.damper.valve_area_max_m2",
            d.valve_area_max_m2,
            d.valve_area_max_m2 > d.valve_area_min_m2,
            "an area above valve_area_min_m2",
        );
        c.check(
            "suspension.damper.bleed_area_m2",
            d.bleed_area_m2,
            d.bleed_area_m2 + d.valve_area_min_m2 > 0.0,
            "bleed_area_m2 + valve_area_min_m2 > 0 (the damper must pass some flow)",
        );
        c.positive(
            "suspension.damper.port_area_m2",
            d.port_area_m2,
            "area in m²",
        );
        c.positive(
            "suspension.damper.relief_crack_pa",
            d.relief_crack_pa,
            "pressure in Pa",
        );
        c.check(
            "suspension.damper.relief_full_pa",
            d.relief_full_pa,
            d.relief_full_pa > d.relief_crack_pa,
            "a pressure above relief_crack_pa",
        );
        c.non_negative(
            "suspension.damper.relief_area_m2",
            d.relief_area_m2,
            "area in m²",
        );
        let st = &u.stops;
        c.positive(
            "suspension.stops.bump_stiffness_n_per_m",
            st.bump_stiffness_n_per_m,
            "stiffness in N/m",
        );
        c.non_negative(
            "suspension.stops.bump_cubic_n_per_m3",
            st.bump_cubic_n_per_m3,
            "coefficient in N/m³",
        );
        c.positive(
            "suspension.stops.rebound_stiffness_n_per_m",
            st.rebound_stiffness_n_per_m,
            "stiffness in N/m",
        );
        c.non_negative(
            "suspension.stops.rebound_cubic_n_per_m3",
            st.rebound_cubic_n_per_m3,
            "coefficient in N/m³",
        );
        c.non_negative(
            "suspension.stops.damping_ns_per_m",
            st.damping_ns_per_m,
            "damping in N s/m",
        );
        c.non_negative(
            "suspension.friction.seal_force_n",
            u.friction.seal_force_n,
            "force in N",
        );
        c.positive(
            "suspension.friction.velocity_scale_mps",
            u.friction.velocity_scale_mps,
            "velocity in m/s",
        );
        let k = &self.control;
        c.unit_interval("control.u_passive", k.u_passive);
        c.non_negative("control.csky_ns_per_m", k.csky_ns_per_m, "damping in N s/m");
        c.non_negative(
            "control.cground_ns_per_m",
            k.cground_ns_per_m,
            "damping in N s/m",
        );
        c.unit_interval("control.hybrid_alpha", k.hybrid_alpha);
        c.non_negative(
            "control.c_min_ns_per_m",
            k.c_min_ns_per_m,
            "damping in N s/m",
        );
        c.check(
            "control.c_max_ns_per_m",
            k.c_max_ns_per_m,
            k.c_max_ns_per_m >= k.c_min_ns_per_m,
            "a damping at least c_min_ns_per_m",
        );
        c.non_negative(
            "control.sh_add_crossover_rad_per_s",
            k.sh_add_crossover_rad_per_s,
            "frequency in rad/s",
        );
        let p = &k.pid;
        c.non_negative("control.pid.kp", p.kp, "gain");
        c.non_negative("control.pid.ki", p.ki, "gain in 1/s");
        c.non_negative("control.pid.kd", p.kd, "gain in s");
        c.unit_interval("control.pid.u_ff", p.u_ff);
        c.positive("control.pid.sample_rate_hz", p.sample_rate_hz, "rate in Hz");
        c.positive(
            "control.pid.valve_time_constant_s",
            p.valve_time_constant_s,
            "time in s",
        );
        c.positive("control.pid.force_ref_n", p.force_ref_n, "force in N");
        let ip = &self.in_plane;
        c.positive("in_plane.hull_mass_kg", ip.hull_mass_kg, "mass in kg");
        c.positive(
            "in_plane.pitch_inertia_kgm2",
            ip.pitch_inertia_kgm2,
            "inertia in kg m²",
        );
        c.check(
            "in_plane.driver_position_m",
            ip.driver_position_m,
            true,
            "a position in m",
        );
        c.non_negative(
            "in_plane.track_contact_length_m",
            ip.track_contact_length_m,
            "length in m",
        );
        let n = ip.station_positions_m.len();
        c.check_given(
            "in_plane.station_positions_m",
            format!("{n} stations"),
            (1..=MAX_STATIONS).contains(&n),
            &format!("1 to {MAX_STATIONS} stations"),
        );
        for (i, w) in ip.station_positions_m.windows(2).enumerate() {
            c.check(
                "in_plane.station_positions_m",
                w[1],
                w[1] < w[0],
                &format!(
                    "positions falling from the front (station {} behind station {})",
                    i + 2,
                    i + 1
                ),
            );
        }
        match c.errors.into_iter().next() {
            Some(e) => Err(e),
            None => {
                self.terrain.validate()?;
                if let Terrain::Iso8608 {
                    n_max_cycles_per_m, ..
                }
                | Terrain::RmsElevation {
                    n_max_cycles_per_m, ..
                } = self.terrain
                {
                    let nyquist = 0.5 / self.simulation.terrain_spacing_m;
                    if n_max_cycles_per_m > nyquist {
                        return Err(RangeError {
                            key: "terrain.n_max_cycles_per_m".into(),
                            expected: format!("at most the profile's Nyquist frequency 1/(2 simulation.terrain_spacing_m) = {nyquist} cycles/m"),
                            got: crate::text::number(n_max_cycles_per_m),
                        });
                    }
                }
                Ok(())
            }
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

/// The first non-finite number in a parameter tree, named by its dotted key: checked before
/// the ranges, so that a NaN is reported where it was given, not at a key compared with it.
fn non_finite(key: &str, v: &toml::Value) -> Result<(), RangeError> {
    let bad = |got: f64| RangeError {
        key: key.to_string(),
        expected: "a finite number".into(),
        got: crate::text::number(got),
    };
    match v {
        toml::Value::Float(f) if !f.is_finite() => Err(bad(*f)),
        toml::Value::Array(a) => a.iter().try_for_each(|x| non_finite(key, x)),
        toml::Value::Table(t) => t.iter().try_for_each(|(k, x)| {
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            non_finite(&sub, x)
        }),
        _ => Ok(()),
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
