//! Per-run metrics (DESIGN §3.7), accumulated once per step while the run integrates, with
//! compensated sums so f32 results over 10^5 steps keep f32 accuracy.

pub mod bands;
pub mod boundaries;
pub mod comfort;
pub mod exposure;

use crate::kahan::KahanSum;
use crate::real::{Count, Real};

/// What one step reports to the accumulator (at the state the step starts from).
#[derive(Clone, Copy, Debug)]
pub struct Sample<R: Real> {
    /// Vertical acceleration at the seat (quarter-car: sprung mass), m/s².
    pub accel_mps2: R,
    /// Travel from static, positive in bump, m.
    pub travel_from_static_m: R,
    pub stop_contact: R::Mask,
    /// Contact force, N (0 when airborne).
    pub contact_force_n: R,
    /// Power dissipated by the damper, F_d δ̇ ≥ 0, W.
    pub damper_power_w: R,
    pub damper_dp_pa: R,
    pub gas_pressure_pa: R,
    /// The valve command could not deliver the force the law asked for (clipped at 0 or 1).
    pub valve_clipped: R::Mask,
    /// The valve fully open on purpose: the law asked for no force (its minimum damping).
    pub valve_open: R::Mask,
}

crate::shared_struct! {
    /// Running sums, extrema and counters of one run (the shaders' `Accumulator`).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct Accumulator<R: Real> {
        samples: R::Count,
        accel_sq: KahanSum<R>,
        accel_peak: R,
        travel_max: R,
        travel_min: R,
        travel_sq: KahanSum<R>,
        stop_contacts: R::Count,
        stop_samples: R::Count,
        in_contact: R::Count,
        contact_dev_sq: KahanSum<R>,
        airborne_samples: R::Count,
        power: KahanSum<R>,
        dp_max: R,
        pressure_max: R,
        clipped_samples: R::Count,
        open_samples: R::Count,
    }
}

impl<R: Real> Accumulator<R> {
    /// Adds one step's sample in the lanes where `m` is set; `static_contact_force_n` is the
    /// contact force at rest.
    #[inline(always)]
    pub fn sample(&mut self, s: &Sample<R>, static_contact_force_n: R, m: R::Mask) {
        self.samples = self.samples.increment(m);
        self.accel_sq.add_where(s.accel_mps2 * s.accel_mps2, m);
        self.accel_peak = R::select(m, self.accel_peak.max(s.accel_mps2.abs()), self.accel_peak);
        self.travel_max = R::select(
            m,
            self.travel_max.max(s.travel_from_static_m),
            self.travel_max,
        );
        self.travel_min = R::select(
            m,
            self.travel_min.min(s.travel_from_static_m),
            self.travel_min,
        );
        self.travel_sq
            .add_where(s.travel_from_static_m * s.travel_from_static_m, m);
        let contact = m & s.stop_contact;
        self.stop_samples = self.stop_samples.increment(contact);
        self.stop_contacts = self
            .stop_contacts
            .increment(contact & !self.in_contact.nonzero());
        self.in_contact = R::Count::select(
            m,
            R::Count::select(s.stop_contact, R::Count::splat(1), R::Count::splat(0)),
            self.in_contact,
        );
        let dev = s.contact_force_n - static_contact_force_n;
        self.contact_dev_sq.add_where(dev * dev, m);
        self.airborne_samples = self
            .airborne_samples
            .increment(m & s.contact_force_n.le(R::ZERO));
        self.power.add_where(s.damper_power_w, m);
        self.dp_max = R::select(m, self.dp_max.max(s.damper_dp_pa), self.dp_max);
        self.pressure_max = R::select(
            m,
            self.pressure_max.max(s.gas_pressure_pa),
            self.pressure_max,
        );
        self.clipped_samples = self.clipped_samples.increment(m & s.valve_clipped);
        self.open_samples = self.open_samples.increment(m & s.valve_open);
    }

    /// Closes lane `lane` of the run: `static_travel_m` and `travel_max_m` give the room in bump
    /// and rebound.
    pub fn finish(
        &self,
        lane: usize,
        static_travel_m: f64,
        travel_max_m: f64,
        static_contact_force_n: f64,
    ) -> Metrics {
        let n = self.samples.lane(lane).max(1) as f64;
        let frac = |count: R::Count| count.lane(lane) as f64 / n;
        let bump = self.travel_max.lane(lane);
        let rebound = -self.travel_min.lane(lane);
        Metrics {
            accel_rms_mps2: (self.accel_sq.value().lane(lane) / n).sqrt(),
            accel_peak_mps2: self.accel_peak.lane(lane),
            sws_bump_max_m: bump,
            sws_rebound_max_m: rebound,
            sws_range_m: bump + rebound,
            sws_rms_m: (self.travel_sq.value().lane(lane) / n).sqrt(),
            sws_used_fraction: (bump / (travel_max_m - static_travel_m))
                .max(rebound / static_travel_m),
            stop_contacts: self.stop_contacts.lane(lane),
            stop_time_fraction: frac(self.stop_samples),
            contact_force_rms_ratio: (self.contact_dev_sq.value().lane(lane) / n).sqrt()
                / static_contact_force_n,
            airborne_fraction: frac(self.airborne_samples),
            damper_power_mean_w: self.power.value().lane(lane) / n,
            damper_dp_max_pa: self.dp_max.lane(lane),
            gas_pressure_max_pa: self.pressure_max.lane(lane),
            valve_clipped_fraction: frac(self.clipped_samples),
            valve_open_fraction: frac(self.open_samples),
            samples: self.samples.lane(lane),
            comfort: Default::default(),
            bands: None,
            boundary: None,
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
    /// Share of samples in which the valve command could not deliver the force the law asked
    /// for: the opening it needed lay at or beyond 0 or 1 (a limit of the unit's orifice range).
    pub valve_clipped_fraction: f64,
    /// Share of samples with the valve fully open on purpose: the law asked for no force (its
    /// minimum-damping state, and every law at rest), or a passive valve set at u_passive = 1.
    pub valve_open_fraction: f64,
    /// Number of steps sampled.
    pub samples: u32,
    /// Ride comfort at the seat (quarter-car: the sprung mass); zero for an in-plane station.
    pub comfort: comfort::ComfortMetrics,
    /// The seat's 1/3-octave rms, when the study asks for bands (`[exposure] bands`).
    pub bands: Option<bands::BandMetrics>,
    /// The exposure its worst band permits, when the study gives `[exposure] boundaries`.
    pub boundary: Option<boundaries::BoundaryExposure>,
}

/// Metric columns written as Float64, in output order, with their values.
pub const FLOAT_METRICS: [&str; 15] = [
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
    "valve_clipped_fraction",
    "valve_open_fraction",
];

impl Metrics {
    /// The Float64 metrics in the order of [`FLOAT_METRICS`].
    pub fn floats(&self) -> [f64; 15] {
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
            self.valve_clipped_fraction,
            self.valve_open_fraction,
        ]
    }
}
