//! Per-run metrics (DESIGN §3.7), accumulated once per step while the run integrates, with
//! compensated sums so f32 results over 10^5 steps keep f32 accuracy.

use crate::real::{KahanSum, Real};

/// What one step reports to the accumulator (at the state the step starts from).
#[derive(Clone, Copy, Debug, Default)]
pub struct Sample<R> {
    /// Vertical acceleration at the seat (quarter-car: sprung mass), m/s².
    pub accel_mps2: R,
    /// Travel from static, positive in bump, m.
    pub travel_from_static_m: R,
    pub stop_contact: bool,
    /// Contact force, N (0 when airborne).
    pub contact_force_n: R,
    /// Power dissipated by the damper, F_d δ̇ ≥ 0, W.
    pub damper_power_w: R,
    pub damper_dp_pa: R,
    pub gas_pressure_pa: R,
    pub valve_saturated: bool,
}

/// Running sums, extrema and counters of one run (the shaders' `Accumulator`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct Accumulator<R> {
    samples: u32,
    accel_sq: KahanSum<R>,
    accel_peak: R,
    travel_max: R,
    travel_min: R,
    travel_sq: KahanSum<R>,
    stop_contacts: u32,
    stop_samples: u32,
    in_contact: u32,
    contact_dev_sq: KahanSum<R>,
    airborne_samples: u32,
    power: KahanSum<R>,
    dp_max: R,
    pressure_max: R,
    saturated_samples: u32,
}

impl<R: Real> Accumulator<R> {
    /// Adds one step's sample; `static_contact_force_n` is the contact force at rest.
    #[inline(always)]
    pub fn sample(&mut self, s: &Sample<R>, static_contact_force_n: R) {
        self.samples += 1;
        self.accel_sq.add(s.accel_mps2 * s.accel_mps2);
        self.accel_peak = self.accel_peak.max(s.accel_mps2.abs());
        self.travel_max = self.travel_max.max(s.travel_from_static_m);
        self.travel_min = self.travel_min.min(s.travel_from_static_m);
        self.travel_sq
            .add(s.travel_from_static_m * s.travel_from_static_m);
        if s.stop_contact {
            self.stop_samples += 1;
            if self.in_contact == 0 {
                self.stop_contacts += 1;
            }
        }
        self.in_contact = s.stop_contact as u32;
        let dev = s.contact_force_n - static_contact_force_n;
        self.contact_dev_sq.add(dev * dev);
        if s.contact_force_n <= R::ZERO {
            self.airborne_samples += 1;
        }
        self.power.add(s.damper_power_w);
        self.dp_max = self.dp_max.max(s.damper_dp_pa);
        self.pressure_max = self.pressure_max.max(s.gas_pressure_pa);
        if s.valve_saturated {
            self.saturated_samples += 1;
        }
    }

    /// Closes the run: `static_travel_m` and `travel_max_m` give the room in bump and rebound.
    pub fn finish(
        &self,
        static_travel_m: f64,
        travel_max_m: f64,
        static_contact_force_n: f64,
    ) -> Metrics {
        let n = self.samples.max(1) as f64;
        let frac = |count: u32| count as f64 / n;
        let bump = self.travel_max.to_f64();
        let rebound = -self.travel_min.to_f64();
        Metrics {
            accel_rms_mps2: (self.accel_sq.value().to_f64() / n).sqrt(),
            accel_peak_mps2: self.accel_peak.to_f64(),
            sws_bump_max_m: bump,
            sws_rebound_max_m: rebound,
            sws_range_m: bump + rebound,
            sws_rms_m: (self.travel_sq.value().to_f64() / n).sqrt(),
            sws_used_fraction: (bump / (travel_max_m - static_travel_m))
                .max(rebound / static_travel_m),
            stop_contacts: self.stop_contacts,
            stop_time_fraction: frac(self.stop_samples),
            contact_force_rms_ratio: (self.contact_dev_sq.value().to_f64() / n).sqrt()
                / static_contact_force_n,
            airborne_fraction: frac(self.airborne_samples),
            damper_power_mean_w: self.power.value().to_f64() / n,
            damper_dp_max_pa: self.dp_max.to_f64(),
            gas_pressure_max_pa: self.pressure_max.to_f64(),
            valve_saturated_fraction: frac(self.saturated_samples),
            samples: self.samples,
        }
    }
}

/// The metrics of one run. Column names are these field names (the documented contract).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Metrics {
    /// rms of the seat's vertical acceleration, m/s².
    pub accel_rms_mps2: f64,
    pub accel_peak_mps2: f64,
    /// Largest travel into bump from static, m.
    pub sws_bump_max_m: f64,
    /// Largest travel into rebound from static (a positive number), m.
    pub sws_rebound_max_m: f64,
    /// bump max + rebound max, m.
    pub sws_range_m: f64,
    /// rms of the travel from static, m.
    pub sws_rms_m: f64,
    /// Largest share of the room available in the direction used: 1 means a stop was reached.
    pub sws_used_fraction: f64,
    /// Number of entries into bump or rebound stop contact.
    pub stop_contacts: u32,
    pub stop_time_fraction: f64,
    /// rms of (contact force − static) / static contact force.
    pub contact_force_rms_ratio: f64,
    /// Share of samples with the wheel off the ground.
    pub airborne_fraction: f64,
    pub damper_power_mean_w: f64,
    pub damper_dp_max_pa: f64,
    pub gas_pressure_max_pa: f64,
    /// Share of samples with the valve command clipped at 0 or 1.
    pub valve_saturated_fraction: f64,
    /// Number of steps sampled.
    pub samples: u32,
}

/// Metric columns written as Float64, in output order, with their values.
pub const FLOAT_METRICS: [&str; 14] = [
    "accel_rms_mps2",
    "accel_peak_mps2",
    "sws_bump_max_m",
    "sws_rebound_max_m",
    "sws_range_m",
    "sws_rms_m",
    "sws_used_fraction",
    "stop_time_fraction",
    "contact_force_rms_ratio",
    "airborne_fraction",
    "damper_power_mean_w",
    "damper_dp_max_pa",
    "gas_pressure_max_pa",
    "valve_saturated_fraction",
];

impl Metrics {
    /// The Float64 metrics in the order of [`FLOAT_METRICS`].
    pub fn floats(&self) -> [f64; 14] {
        [
            self.accel_rms_mps2,
            self.accel_peak_mps2,
            self.sws_bump_max_m,
            self.sws_rebound_max_m,
            self.sws_range_m,
            self.sws_rms_m,
            self.sws_used_fraction,
            self.stop_time_fraction,
            self.contact_force_rms_ratio,
            self.airborne_fraction,
            self.damper_power_mean_w,
            self.damper_dp_max_pa,
            self.gas_pressure_max_pa,
            self.valve_saturated_fraction,
        ]
    }
}
