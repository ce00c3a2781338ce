//! The seat's 1/3-octave spectrum (opt-in, `[exposure] bands = true`): the rms of the seat
//! acceleration in the 20 one-third-octave bands from 1 to 80 Hz, unweighted and `Wk`-weighted,
//! as filter states advanced every step. Twin of `shaders/bands.wgsl`.
//!
//! Bands follow IEC 61260-1's base-10 system: exact mid-band frequencies f_m = 10^(k/10) Hz,
//! k = 0…19 (nominal 1, 1.25, … 80 Hz), band edges f_m 10^(∓1/20). Each band filter is a
//! third-order Butterworth band-pass — the design that standard's class-1 filters are usually
//! built on; we do not claim the class-1 mask, whose tables are not in the project's reference
//! material, and state the shape we do have instead: −3.01 dB at the band edges, flat to
//! 0.0 dB at f_m, |H|² = 1/(1 + Ω⁶) with Ω = (f/f_m − f_m/f)/(10^(1/20) − 10^(−1/20)), so a tone
//! two bands away is attenuated by some 37 dB (the measured figures are in tests/bands.rs). The
//! analog band-pass is designed at pre-warped edges, (2/T) tan(π f T), and each of its three
//! second-order sections is discretised by the plain bilinear transform (g = ω T/2), so the
//! digital band edges fall exactly on the analog ones at any step.

use super::comfort::{svf_tick, Svf, SvfState};
use crate::kahan::KahanSum;
use crate::real::{Count, Real};
use realfft::num_complex::Complex;
use std::f64::consts::PI;

/// Number of 1/3-octave bands, 1 to 80 Hz.
pub const BANDS: usize = 20;

/// Sections per band: a third-order Butterworth band-pass is three second-order sections.
pub const SECTIONS: usize = 3;

/// Nominal mid-band frequencies (IEC 61260-1, ISO 266 preferred numbers), Hz: the labels.
pub const BAND_NOMINAL_HZ: [f64; BANDS] = [
    1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0,
    50.0, 63.0, 80.0,
];

/// Exact base-10 mid-band frequency of band `k`: 10^(k/10) Hz.
pub fn band_centre_hz(k: usize) -> f64 {
    10f64.powf(k as f64 / 10.0)
}

/// Lower and upper edge of band `k`, f_m 10^(∓1/20), Hz.
pub fn band_edges_hz(k: usize) -> (f64, f64) {
    let half = 10f64.powf(0.05);
    let f = band_centre_hz(k);
    (f / half, f * half)
}

/// The largest step at which the top band can be computed: its upper edge (89.1 Hz) below
/// 0.45 of the sampling rate, where the pre-warp is still gentle (tan(0.45 π) ≈ 6.3), s.
pub fn max_band_dt_s() -> f64 {
    0.45 / band_edges_hz(BANDS - 1).1
}

/// The three bilinear sections of band `k` sampled every `dt_s`: each b s/(s² + (ω/Q) s + ω²)
/// with b the pre-warped bandwidth, so their product is the Butterworth band-pass
/// (b s)³ / D(s), whose gain at the band's centre is 1.
pub fn band_sections(k: usize, dt_s: f64) -> [Svf<f64>; SECTIONS] {
    let warp = |f: f64| 2.0 / dt_s * (PI * f * dt_s).tan();
    let (f1, f2) = band_edges_hz(k);
    let (w1, w2) = (warp(f1), warp(f2));
    let w0_sq = w1 * w2;
    let b = w2 - w1;
    // Prototype poles −1 and e^(±j 2π/3); each pole p of the low-pass gives the band-pass
    // poles s² − p b s + ω0² = 0. The real pole gives one section (ω0, Q = ω0/b); the pair
    // gives two, one from each root of its upper pole (paired with its conjugate).
    let p = Complex::new(-0.5, 3f64.sqrt() / 2.0);
    let disc = (p * p * b * b - 4.0 * w0_sq).sqrt();
    let section = |root: Complex<f64>| {
        let w = root.norm();
        let q = w / (-2.0 * root.re);
        (w, q)
    };
    let poles = [
        (w0_sq.sqrt(), w0_sq.sqrt() / b),
        section((p * b + disc) / 2.0),
        section((p * b - disc) / 2.0),
    ];
    poles.map(|(w, q)| Svf::with_g(w * dt_s / 2.0, q, (0.0, b / w, 0.0)))
}

crate::shared_struct! {
    /// Every band's sections, for a step of `dt_s` (coefficients computed in f64).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct BandFilters<R> {
        pub sections: [[Svf<R>; SECTIONS]; BANDS],
    } gather
}

impl<R: Real> BandFilters<R> {
    pub fn new(dt_s: f64) -> BandFilters<R> {
        BandFilters {
            sections: std::array::from_fn(|k| band_sections(k, dt_s).map(|s| s.cast())),
        }
    }
}

crate::shared_struct! {
    /// Filter states and sums of one run's bands: the raw seat acceleration and its `Wk`-weighted
    /// a_w each through every band.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct BandState<R: Real> {
        raw: [[SvfState<R>; SECTIONS]; BANDS],
        weighted: [[SvfState<R>; SECTIONS]; BANDS],
        raw_sq: [KahanSum<R>; BANDS],
        weighted_sq: [KahanSum<R>; BANDS],
        samples: R::Count,
    }
}

/// A run's band filters and its states: what the models' step loops take when bands are on.
pub struct SeatBands<'a, R: Real> {
    pub filters: &'a BandFilters<R>,
    pub state: &'a mut BandState<R>,
}

/// Where a model's step loop hands the seat acceleration and its a_w: the bands, or nowhere.
/// A type apiece, so that the loop of a run without bands carries no band code at all.
pub trait SeatSpectrum<R: Real> {
    fn sample(&mut self, accel_mps2: R, aw_mps2: R, active: R::Mask, sampled: R::Mask);
}

/// No seat bands.
pub struct NoBands;

impl<R: Real> SeatSpectrum<R> for NoBands {
    #[inline(always)]
    fn sample(&mut self, _: R, _: R, _: R::Mask, _: R::Mask) {}
}

impl<R: Real> SeatSpectrum<R> for SeatBands<'_, R> {
    #[inline(always)]
    fn sample(&mut self, accel_mps2: R, aw_mps2: R, active: R::Mask, sampled: R::Mask) {
        self.state
            .bands_sample(self.filters, accel_mps2, aw_mps2, active, sampled);
    }
}

/// The seat's 1/3-octave rms, band k at [`band_centre_hz`]`(k)`, m/s².
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BandMetrics {
    pub rms_mps2: [f64; BANDS],
    pub wk_rms_mps2: [f64; BANDS],
}

/// One signal through one band's sections.
#[inline(always)]
fn band_tick<R: Real>(
    f: &[Svf<R>; SECTIONS],
    s: &mut [SvfState<R>; SECTIONS],
    x: R,
    active: R::Mask,
) -> R {
    let mut y = x;
    for (section, state) in f.iter().zip(s.iter_mut()) {
        y = svf_tick(section, state, y, active);
    }
    y
}

impl<R: Real> BandState<R> {
    /// Feeds one step's seat acceleration and its weighted a_w: the filters advance where
    /// `active`, the band sums take the sample where `sampled`. Twin of `bands_sample`.
    #[inline(always)]
    pub fn bands_sample(
        &mut self,
        f: &BandFilters<R>,
        accel_mps2: R,
        aw_mps2: R,
        active: R::Mask,
        sampled: R::Mask,
    ) {
        for k in 0..BANDS {
            let y = band_tick(&f.sections[k], &mut self.raw[k], accel_mps2, active);
            let yw = band_tick(&f.sections[k], &mut self.weighted[k], aw_mps2, active);
            self.raw_sq[k].add_where(y * y, sampled);
            self.weighted_sq[k].add_where(yw * yw, sampled);
        }
        self.samples = self.samples.increment(sampled);
    }

    /// Closes lane `lane`: each band's rms over the sampled steps.
    pub fn finish(&self, lane: usize) -> BandMetrics {
        let n = self.samples.lane(lane).max(1) as f64;
        BandMetrics {
            rms_mps2: std::array::from_fn(|k| (self.raw_sq[k].value().lane(lane) / n).sqrt()),
            wk_rms_mps2: std::array::from_fn(|k| {
                (self.weighted_sq[k].value().lane(lane) / n).sqrt()
            }),
        }
    }
}

// SAFETY: `#[repr(C)]` structs of f32 (and u32) fields only, nested and in arrays: no padding,
// every bit pattern valid.
unsafe impl bytemuck::Zeroable for BandFilters<f32> {}
unsafe impl bytemuck::Pod for BandFilters<f32> {}
unsafe impl bytemuck::Zeroable for BandState<f32> {}
unsafe impl bytemuck::Pod for BandState<f32> {}
