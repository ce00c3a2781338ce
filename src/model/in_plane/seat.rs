//! The driver's seat and the pitch motion: their sums and peaks over a run, and the metrics
//! they close to.

use crate::kahan::KahanSum;
use crate::real::{Count, Real};

crate::shared_struct! {
    /// Sums and peaks at the driver's seat and of the pitch motion.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct SeatAccumulator<R: Real> {
        samples: R::Count,
        accel_sq: KahanSum<R>,
        accel_peak: R,
        pitch_rate_sq: KahanSum<R>,
        pitch_rate_peak: R,
        pitch_accel_sq: KahanSum<R>,
        pitch_accel_peak: R,
    }
}

impl<R: Real> SeatAccumulator<R> {
    #[inline(always)]
    pub fn sample(
        &mut self,
        seat_accel_mps2: R,
        pitch_rate_radps: R,
        pitch_accel_radps2: R,
        m: R::Mask,
    ) {
        self.samples = self.samples.increment(m);
        self.accel_sq
            .add_where(seat_accel_mps2 * seat_accel_mps2, m);
        self.accel_peak = R::select(
            m,
            self.accel_peak.max(seat_accel_mps2.abs()),
            self.accel_peak,
        );
        self.pitch_rate_sq
            .add_where(pitch_rate_radps * pitch_rate_radps, m);
        self.pitch_rate_peak = R::select(
            m,
            self.pitch_rate_peak.max(pitch_rate_radps.abs()),
            self.pitch_rate_peak,
        );
        self.pitch_accel_sq
            .add_where(pitch_accel_radps2 * pitch_accel_radps2, m);
        self.pitch_accel_peak = R::select(
            m,
            self.pitch_accel_peak.max(pitch_accel_radps2.abs()),
            self.pitch_accel_peak,
        );
    }

    pub fn finish(&self, lane: usize) -> SeatMetrics {
        let n = self.samples.lane(lane).max(1) as f64;
        SeatMetrics {
            accel_rms_mps2: (self.accel_sq.value().lane(lane) / n).sqrt(),
            accel_peak_mps2: self.accel_peak.lane(lane),
            pitch_rate_rms_radps: (self.pitch_rate_sq.value().lane(lane) / n).sqrt(),
            pitch_rate_peak_radps: self.pitch_rate_peak.lane(lane),
            pitch_accel_rms_radps2: (self.pitch_accel_sq.value().lane(lane) / n).sqrt(),
            pitch_accel_peak_radps2: self.pitch_accel_peak.lane(lane),
        }
    }
}

/// Seat and pitch metrics of an in-plane run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeatMetrics {
    pub accel_rms_mps2: f64,
    pub accel_peak_mps2: f64,
    pub pitch_rate_rms_radps: f64,
    pub pitch_rate_peak_radps: f64,
    pub pitch_accel_rms_radps2: f64,
    pub pitch_accel_peak_radps2: f64,
}

/// Pitch columns of in-plane runs, in output order ([`SeatMetrics::pitch`]).
pub const PITCH_METRICS: [&str; 4] = [
    "pitch_rate_rms_radps",
    "pitch_rate_peak_radps",
    "pitch_accel_rms_radps2",
    "pitch_accel_peak_radps2",
];

impl SeatMetrics {
    /// The pitch figures in the order of [`PITCH_METRICS`].
    pub fn pitch(&self) -> [f64; 4] {
        [
            self.pitch_rate_rms_radps,
            self.pitch_rate_peak_radps,
            self.pitch_accel_rms_radps2,
            self.pitch_accel_peak_radps2,
        ]
    }
}
