//! Ride comfort at the seat the way the standards measure it (DESIGN §3.7), as filter states
//! integrated inside the step loop: ISO 2631-1 `Wk` weighting → weighted rms, VDV, MTVV and
//! crest factor; Pradko–Lee absorbed power; the NRMM shock measure. Twin of
//! `shaders/comfort.wgsl`.
//!
//! Every second-order section is a trapezoidal (topology-preserving) state-variable filter:
//! the bilinear transform pre-warped at the section's own frequency, g = tan(ω T/2), in a form
//! that stays accurate in f32 for a 0.4 Hz high-pass sampled at 2 kHz (a direct-form biquad
//! there would move its corner by several per cent).

use crate::kahan::KahanSum;
use crate::real::{Count, Real};
use crate::study::spec::G_MPS2;
use std::f64::consts::PI;

/// ISO 2631-1:1997 Table 3, `Wk` (vertical, seated): band limits f1, f2 (Q 1/√2), a–v
/// transition f3, f4 (Q4), upward step f5 (Q5), f6 (Q6), Hz.
pub const WK_F1_HZ: f64 = 0.4;
pub const WK_F2_HZ: f64 = 100.0;
pub const WK_F3_HZ: f64 = 12.5;
pub const WK_F4_HZ: f64 = 12.5;
pub const WK_Q4: f64 = 0.63;
pub const WK_F5_HZ: f64 = 2.37;
pub const WK_Q5: f64 = 0.91;
pub const WK_F6_HZ: f64 = 3.35;
pub const WK_Q6: f64 = 0.91;
/// Integration time of the running rms whose maximum is the MTVV (ISO 2631-1 §6.3.1), s.
pub const MTVV_TAU_S: f64 = 1.0;
/// Corner of the NRMM shock measure's 4-pole (Butterworth) low-pass, Hz.
pub const SHOCK_LOWPASS_HZ: f64 = 30.0;
/// ft per m⁻¹: absorbed power's filter takes acceleration in ft/s².
const FT_PER_M: f64 = 1.0 / 0.3048;

crate::shared_struct! {
    /// A second-order section y = m_h·hp + m_b·bp + m_l·lp over D(s) = s² + (ω/Q) s + ω², where
    /// hp = s²/D, bp = ω s/D, lp = ω²/D (Simper's trapezoidal SVF).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct Svf<R> {
        pub k: R,
        pub a1: R,
        pub a2: R,
        pub a3: R,
        pub m_high: R,
        pub m_band: R,
        pub m_low: R,
    } gather
}

crate::shared_struct! {
    /// The two integrator states of an [`Svf`].
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct SvfState<R> {
        pub ic1: R,
        pub ic2: R,
    }
}

crate::shared_struct! {
    /// A first-order section y = m_h·s/(s + ω) + m_l·ω/(s + ω) (trapezoidal one-pole).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct OnePole<R> {
        /// G = g/(1 + g), g = tan(ω T/2).
        pub g: R,
        pub m_high: R,
        pub m_low: R,
    } gather
}

impl Svf<f64> {
    /// Section of corner `f_hz`, quality `q`, output weights (m_h, m_b, m_l), sampled every dt.
    pub fn new(f_hz: f64, q: f64, weights: (f64, f64, f64), dt_s: f64) -> Svf<f64> {
        Svf::with_g((PI * f_hz * dt_s).tan(), q, weights)
    }

    /// Section of integrator gain `g` (ω T/2 for the plain bilinear transform of an analog
    /// section designed at pre-warped frequencies, tan(ω T/2) to pre-warp at its own corner).
    pub fn with_g(g: f64, q: f64, weights: (f64, f64, f64)) -> Svf<f64> {
        let k = 1.0 / q;
        let a1 = 1.0 / (1.0 + g * (g + k));
        Svf {
            k,
            a1,
            a2: g * a1,
            a3: g * g * a1,
            m_high: weights.0,
            m_band: weights.1,
            m_low: weights.2,
        }
    }

    /// The section in the engine's precision.
    pub fn cast<R: Real>(&self) -> Svf<R> {
        Svf {
            k: R::from_f64(self.k),
            a1: R::from_f64(self.a1),
            a2: R::from_f64(self.a2),
            a3: R::from_f64(self.a3),
            m_high: R::from_f64(self.m_high),
            m_band: R::from_f64(self.m_band),
            m_low: R::from_f64(self.m_low),
        }
    }
}

/// One sample through an SVF: trapezoidal integration of hp → bp → lp. Twin of `svf_tick`.
#[inline(always)]
pub fn svf_tick<R: Real>(f: &Svf<R>, s: &mut SvfState<R>, x: R, active: R::Mask) -> R {
    let v3 = x - s.ic2;
    let v1 = f.a1 * s.ic1 + f.a2 * v3;
    let v2 = s.ic2 + f.a2 * s.ic1 + f.a3 * v3;
    s.ic1 = R::select(active, v1 + v1 - s.ic1, s.ic1);
    s.ic2 = R::select(active, v2 + v2 - s.ic2, s.ic2);
    let high = x - f.k * v1 - v2;
    f.m_high * high + f.m_band * v1 + f.m_low * v2
}

/// One sample through a one-pole section. Twin of `one_pole_tick`.
#[inline(always)]
pub fn one_pole_tick<R: Real>(f: &OnePole<R>, s: &mut R, x: R, active: R::Mask) -> R {
    let v = (x - *s) * f.g;
    let low = v + *s;
    *s = R::select(active, low + v, *s);
    f.m_high * (x - low) + f.m_low * low
}

crate::shared_struct! {
    /// The comfort filters of a design (they depend on its step).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct ComfortFilters<R> {
        /// `Wk` as high-pass, low-pass, a–v transition, upward step.
        pub wk: [Svf<R>; 4],
        /// Absorbed power: 14.5 (s + 44)/(s + 63) · s/(s² + 24 s + 750), acceleration in ft/s².
        pub absorbed: Svf<R>,
        pub absorbed_pole: OnePole<R>,
        /// 4-pole Butterworth low-pass at 30 Hz.
        pub shock: [Svf<R>; 2],
        /// Running mean square: ms ← decay ms + (1 − decay) a_w², decay = exp(−dt/τ).
        pub mtvv_decay: R,
        pub mtvv_gain: R,
        /// The step, s (VDV integrates a_w⁴ over time).
        pub dt_s: R,
    } gather
}

impl<R: Real> ComfortFilters<R> {
    /// The filters for a step of `dt_s` (coefficients computed in f64).
    pub fn new(dt_s: f64) -> ComfortFilters<R> {
        let w = |f: f64| 2.0 * PI * f;
        let q_band = std::f64::consts::FRAC_1_SQRT_2;
        let wk = [
            Svf::new(WK_F1_HZ, q_band, (1.0, 0.0, 0.0), dt_s),
            Svf::new(WK_F2_HZ, q_band, (0.0, 0.0, 1.0), dt_s),
            // (1 + s/ω3) ω4²/D4 = lp + (ω4/ω3) bp.
            Svf::new(WK_F4_HZ, WK_Q4, (0.0, w(WK_F4_HZ) / w(WK_F3_HZ), 1.0), dt_s),
            // (s² + (ω5/Q5) s + ω5²)/D6 = hp + ω5/(Q5 ω6) bp + (ω5/ω6)² lp.
            Svf::new(
                WK_F6_HZ,
                WK_Q6,
                (
                    1.0,
                    w(WK_F5_HZ) / (WK_Q5 * w(WK_F6_HZ)),
                    (WK_F5_HZ / WK_F6_HZ).powi(2),
                ),
                dt_s,
            ),
        ];
        // s² + 24 s + 750: ω = √750 rad/s, ω/Q = 24; s/D = bp/ω.
        let w_ap = 750f64.sqrt();
        let absorbed = Svf::new(
            w_ap / (2.0 * PI),
            w_ap / 24.0,
            (0.0, FT_PER_M / w_ap, 0.0),
            dt_s,
        );
        // 14.5 (s + 44)/(s + 63) = 14.5 (hp + 44/63 lp).
        let g = (0.5 * 63.0 * dt_s).tan();
        let absorbed_pole = OnePole {
            g: g / (1.0 + g),
            m_high: 14.5,
            m_low: 14.5 * 44.0 / 63.0,
        };
        // Butterworth: Q = 1/(2 cos(π/8)) and 1/(2 cos(3π/8)).
        let shock = [PI / 8.0, 3.0 * PI / 8.0]
            .map(|a| Svf::new(SHOCK_LOWPASS_HZ, 0.5 / a.cos(), (0.0, 0.0, 1.0), dt_s));
        let decay = (-dt_s / MTVV_TAU_S).exp();
        ComfortFilters {
            wk: wk.map(|s| s.cast()),
            absorbed: absorbed.cast(),
            absorbed_pole: OnePole {
                g: R::from_f64(absorbed_pole.g),
                m_high: R::from_f64(absorbed_pole.m_high),
                m_low: R::from_f64(absorbed_pole.m_low),
            },
            shock: shock.map(|s| s.cast()),
            mtvv_decay: R::from_f64(decay),
            mtvv_gain: R::from_f64(1.0 - decay),
            dt_s: R::from_f64(dt_s),
        }
    }
}

crate::shared_struct! {
    /// Filter states and sums of one run's seat acceleration.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct ComfortState<R: Real> {
        wk: [SvfState<R>; 4],
        absorbed: SvfState<R>,
        absorbed_pole: R,
        shock: [SvfState<R>; 2],
        samples: R::Count,
        aw_sq: KahanSum<R>,
        aw_4: KahanSum<R>,
        aw_peak: R,
        running_ms: R,
        running_ms_max: R,
        power: KahanSum<R>,
        shock_peak: R,
    }
}

/// Comfort metrics of a run (column names are the field names).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ComfortMetrics {
    /// rms of the `Wk`-weighted acceleration a_w, m/s².
    pub accel_wk_rms_mps2: f64,
    /// Vibration dose value (∫ a_w⁴ dt)^¼, m/s^1.75.
    pub vdv_mps1_75: f64,
    /// Maximum transient vibration value: largest 1 s running rms of a_w (exponential), m/s².
    pub mtvv_mps2: f64,
    /// Peak |a_w| / rms a_w.
    pub crest_factor: f64,
    /// Mean absorbed power (Pradko–Lee), W; the US Army ride limit is 6 W.
    pub absorbed_power_w: f64,
    /// Peak of the 30 Hz low-passed acceleration, g; the NRMM shock limit is 2.5 g.
    pub shock_peak_g: f64,
    /// Hours a day of this driving that reach the Directive 2002/44/EC action value A(8) =
    /// 0.5 m/s²: 8 h (0.5/a_w)².
    pub exposure_action_h: f64,
    /// Hours a day that reach the limit value A(8) = 1.15 m/s²: 8 h (1.15/a_w)².
    pub exposure_limit_h: f64,
    /// Hours a day that reach the action dose value 9.1 m/s^1.75: t (9.1/VDV)⁴.
    pub exposure_action_vdv_h: f64,
    /// Hours a day that reach the limit dose value 21 m/s^1.75: t (21/VDV)⁴.
    pub exposure_limit_vdv_h: f64,
}

/// Comfort columns, in output order.
pub const COMFORT_METRICS: [&str; 10] = [
    "accel_wk_rms_mps2",
    "vdv_mps1_75",
    "mtvv_mps2",
    "crest_factor",
    "absorbed_power_w",
    "shock_peak_g",
    "exposure_action_h",
    "exposure_limit_h",
    "exposure_action_vdv_h",
    "exposure_limit_vdv_h",
];

impl ComfortMetrics {
    pub fn floats(&self) -> [f64; 10] {
        [
            self.accel_wk_rms_mps2,
            self.vdv_mps1_75,
            self.mtvv_mps2,
            self.crest_factor,
            self.absorbed_power_w,
            self.shock_peak_g,
            self.exposure_action_h,
            self.exposure_limit_h,
            self.exposure_action_vdv_h,
            self.exposure_limit_vdv_h,
        ]
    }
}

impl<R: Real> ComfortState<R> {
    /// Feeds one step's seat acceleration: the filters advance where `active`, the sums and
    /// peaks take the sample where `sampled`; returns the weighted a_w. Twin of
    /// `comfort_sample`.
    #[inline(always)]
    pub fn comfort_sample(
        &mut self,
        f: &ComfortFilters<R>,
        accel_mps2: R,
        active: R::Mask,
        sampled: R::Mask,
    ) -> R {
        let mut aw = accel_mps2;
        for (section, state) in f.wk.iter().zip(self.wk.iter_mut()) {
            aw = svf_tick(section, state, aw, active);
        }
        let bp = svf_tick(&f.absorbed, &mut self.absorbed, accel_mps2, active);
        let ap = one_pole_tick(&f.absorbed_pole, &mut self.absorbed_pole, bp, active);
        let mut shock = accel_mps2;
        for (section, state) in f.shock.iter().zip(self.shock.iter_mut()) {
            shock = svf_tick(section, state, shock, active);
        }
        let aw2 = aw * aw;
        self.running_ms = R::select(
            active,
            f.mtvv_decay * self.running_ms + f.mtvv_gain * aw2,
            self.running_ms,
        );
        self.samples = self.samples.increment(sampled);
        self.aw_sq.add_where(aw2, sampled);
        self.aw_4.add_where(aw2 * aw2, sampled);
        self.aw_peak = R::select(sampled, self.aw_peak.max(aw.abs()), self.aw_peak);
        self.running_ms_max = R::select(
            sampled,
            self.running_ms_max.max(self.running_ms),
            self.running_ms_max,
        );
        self.power.add_where(ap * ap, sampled);
        self.shock_peak = R::select(sampled, self.shock_peak.max(shock.abs()), self.shock_peak);
        aw
    }

    /// Closes lane `lane` (VDV integrates over time with the filters' step: it is not a mean),
    /// with the daily exposure times of Directive 2002/44/EC from a_w, VDV and the sampled time.
    pub fn finish(&self, f: &ComfortFilters<R>, lane: usize) -> ComfortMetrics {
        use super::exposure::*;
        let dt_s = f.dt_s.lane(lane);
        let n = self.samples.lane(lane).max(1) as f64;
        let rms = (self.aw_sq.value().lane(lane) / n).sqrt();
        let vdv = (self.aw_4.value().lane(lane) * dt_s).powf(0.25);
        let sampled_s = n * dt_s;
        ComfortMetrics {
            accel_wk_rms_mps2: rms,
            vdv_mps1_75: vdv,
            exposure_action_h: exposure_h_by_a8(rms, A8_ACTION_MPS2),
            exposure_limit_h: exposure_h_by_a8(rms, A8_LIMIT_MPS2),
            exposure_action_vdv_h: exposure_h_by_vdv(vdv, sampled_s, VDV_ACTION_MPS1_75),
            exposure_limit_vdv_h: exposure_h_by_vdv(vdv, sampled_s, VDV_LIMIT_MPS1_75),
            mtvv_mps2: self.running_ms_max.lane(lane).sqrt(),
            crest_factor: if rms > 0.0 {
                self.aw_peak.lane(lane) / rms
            } else {
                0.0
            },
            absorbed_power_w: self.power.value().lane(lane) / n,
            shock_peak_g: self.shock_peak.lane(lane) / G_MPS2,
        }
    }
}

/// ISO 2631-1:1997 Annex C's likely reactions to a weighted rms a_w (m/s²), labelled by the
/// highest band whose lower end a_w reaches (the standard's bands overlap): < 0.315 not
/// uncomfortable; 0.315 a little; 0.5 fairly; 0.8 uncomfortable; 1.25 very; 2 extremely.
pub fn comfort_label(aw_mps2: f64) -> &'static str {
    const BANDS: [(f64, &str); 5] = [
        (2.0, "extremely uncomfortable"),
        (1.25, "very uncomfortable"),
        (0.8, "uncomfortable"),
        (0.5, "fairly uncomfortable"),
        (0.315, "a little uncomfortable"),
    ];
    BANDS
        .iter()
        .find(|(lo, _)| aw_mps2 >= *lo)
        .map_or("not uncomfortable", |(_, l)| l)
}

/// The analog `Wk` magnitude |H_h H_l H_t H_s|(j 2π f) of ISO 2631-1:1997 §A.2.
pub fn wk_analog_magnitude(f_hz: f64) -> f64 {
    use realfft::num_complex::Complex;
    let s = Complex::new(0.0, 2.0 * PI * f_hz);
    let w = |f: f64| 2.0 * PI * f;
    let q = std::f64::consts::FRAC_1_SQRT_2;
    let (w1, w2, w3, w4, w5, w6) = (
        w(WK_F1_HZ),
        w(WK_F2_HZ),
        w(WK_F3_HZ),
        w(WK_F4_HZ),
        w(WK_F5_HZ),
        w(WK_F6_HZ),
    );
    let hh = s * s / (s * s + s * w1 / q + w1 * w1);
    let hl = w2 * w2 / (s * s + s * w2 / q + w2 * w2);
    let ht = (1.0 + s / w3) / (1.0 + s / (WK_Q4 * w4) + s * s / (w4 * w4));
    let hs = (w5 / w6).powi(2) * (1.0 + s / (WK_Q5 * w5) + s * s / (w5 * w5))
        / (1.0 + s / (WK_Q6 * w6) + s * s / (w6 * w6));
    (hh * hl * ht * hs).norm()
}

// SAFETY: `#[repr(C)]` structs of f32 (and u32) fields only, nested and in arrays: no padding,
// every bit pattern valid.
unsafe impl bytemuck::Zeroable for ComfortFilters<f32> {}
unsafe impl bytemuck::Pod for ComfortFilters<f32> {}
unsafe impl bytemuck::Zeroable for ComfortState<f32> {}
unsafe impl bytemuck::Pod for ComfortState<f32> {}
