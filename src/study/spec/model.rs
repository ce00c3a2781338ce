//! The study's parameter tree ([`Model`]: `[simulation]`, `[vehicle]`, `[suspension]`,
//! `[control]`, `[in_plane]`, `[terrain]`), the `[study]` table, and the range check of every
//! parameter ([`Model::validate`]).

use super::control::Control;
use super::range::{non_finite, Checker, RangeError};
use super::suspension::Suspension;
use super::terrain::Terrain;
use serde::{Deserialize, Serialize};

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
        self.suspension.check(&mut c);
        self.control.check(&mut c);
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
