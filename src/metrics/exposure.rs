//! Daily exposure to whole-body vibration by Directive 2002/44/EC (the EU physical agents
//! (vibration) directive): Article 3(2) fixes a daily exposure action value of 0.5 m/s² and a
//! limit value of 1.15 m/s² as A(8), or at a member state's choice vibration dose values of
//! 9.1 and 21 m/s^1.75; its Annex, part B, computes A(8) from ISO 2631-1:1997 with k = 1.0 on
//! the vertical axis. A run's `Wk`-weighted rms a_w and VDV over its sampled time t give the
//! hours of such driving a day that reach each value.
//!
//! The ISO 2631:1985 band-by-band view (the paper's Fig. 10) is in [`super::boundaries`].

/// Directive 2002/44/EC Art. 3(2)(a): daily exposure limit value, A(8), m/s².
pub const A8_LIMIT_MPS2: f64 = 1.15;
/// Directive 2002/44/EC Art. 3(2)(b): daily exposure action value, A(8), m/s².
pub const A8_ACTION_MPS2: f64 = 0.5;
/// Directive 2002/44/EC Art. 3(2)(a): limit value as a vibration dose value, m/s^1.75.
pub const VDV_LIMIT_MPS1_75: f64 = 21.0;
/// Directive 2002/44/EC Art. 3(2)(b): action value as a vibration dose value, m/s^1.75.
pub const VDV_ACTION_MPS1_75: f64 = 9.1;
/// The reference day of A(8), h.
pub const REFERENCE_DAY_H: f64 = 8.0;

/// Hours a day at weighted rms `aw_mps2` that reach A(8) = `value_mps2`: A(8) = a_w √(T/8 h),
/// so T = 8 h (value/a_w)² (infinite for a_w = 0).
pub fn exposure_h_by_a8(aw_mps2: f64, value_mps2: f64) -> f64 {
    REFERENCE_DAY_H * (value_mps2 / aw_mps2).powi(2)
}

/// Hours a day that reach the dose value `value_mps1_75` for a run of dose `vdv_mps1_75` over
/// `sampled_s`: VDV grows as T^¼, so T = t (value/VDV)⁴ (infinite for VDV = 0).
pub fn exposure_h_by_vdv(vdv_mps1_75: f64, sampled_s: f64, value_mps1_75: f64) -> f64 {
    sampled_s * (value_mps1_75 / vdv_mps1_75).powi(4) / 3600.0
}

/// A(8) for a day of `day_h` hours at weighted rms `aw_mps2`: a_w √(T/8 h), m/s².
pub fn a8_mps2(aw_mps2: f64, day_h: f64) -> f64 {
    aw_mps2 * (day_h / REFERENCE_DAY_H).sqrt()
}

/// The dose of a day of `day_h` hours for a run of dose `vdv_mps1_75` over `sampled_s`:
/// VDV (T/t)^¼, m/s^1.75.
pub fn daily_vdv_mps1_75(vdv_mps1_75: f64, sampled_s: f64, day_h: f64) -> f64 {
    vdv_mps1_75 * (day_h * 3600.0 / sampled_s).powf(0.25)
}
