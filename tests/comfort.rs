//! Ride comfort filters against the standards' analog definitions and closed forms for tones.

use hydrogas::metrics::comfort::{
    comfort_label, wk_analog_magnitude, ComfortFilters, ComfortMetrics, ComfortState,
};
use hydrogas::real::Real;
use std::f64::consts::PI;

const DT_S: f64 = 0.0005;

/// Drives A sin(2π f t) through the filters: `settle_s` unsampled (the 0.4 Hz high-pass's
/// transient), then whole periods covering at least `measure_s`.
fn tone<R: Real<Mask = bool>>(
    f_hz: f64,
    amplitude: f64,
    settle_s: f64,
    measure_s: f64,
) -> (ComfortMetrics, f64) {
    let filters = ComfortFilters::<R>::new(DT_S);
    let mut state = ComfortState::<R>::default();
    let settle = (settle_s / DT_S).round() as usize;
    let periods = (measure_s * f_hz).ceil();
    let measure = (periods / f_hz / DT_S).round() as usize;
    for k in 0..settle + measure {
        let a = amplitude * (2.0 * PI * f_hz * k as f64 * DT_S).sin();
        state.comfort_sample(&filters, R::from_f64(a), true, k >= settle);
    }
    (state.finish(&filters, 0), measure as f64 * DT_S)
}

const THIRD_OCTAVES_HZ: [f64; 23] = [
    0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0,
    25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
];

#[test]
fn analog_wk_has_the_check_values() {
    // DESIGN §3.7 (ISO 2631-1:1997 Table A.2 to three digits).
    for (f, expected) in [(1.0, 0.482), (4.0, 0.967), (6.3, 1.054), (31.5, 0.405)] {
        let got = wk_analog_magnitude(f);
        assert!(
            (got - expected).abs() < 6e-4,
            "|Wk({f} Hz)| = {got}, expected {expected}"
        );
    }
}

#[test]
fn discretised_wk_is_within_one_percent_of_the_analog_weighting() {
    // The weighted rms of a pure tone is |Wk(f)| A/√2; in f64 and in the engines' f32.
    let mut worst: f64 = 0.0;
    for f in THIRD_OCTAVES_HZ {
        let expected = wk_analog_magnitude(f) / 2f64.sqrt();
        for (label, got) in [
            ("f64", tone::<f64>(f, 1.0, 30.0, 20.0).0.accel_wk_rms_mps2),
            ("f32", tone::<f32>(f, 1.0, 30.0, 20.0).0.accel_wk_rms_mps2),
        ] {
            let err = got / expected - 1.0;
            worst = worst.max(err.abs());
            assert!(
                err.abs() < 0.01,
                "{label} {f} Hz: {got} vs {expected} ({err:+.4})"
            );
        }
    }
    eprintln!(
        "largest error of the discretised Wk, 0.5–80 Hz: {:.2e}",
        worst
    );
}

#[test]
fn vdv_mtvv_and_crest_factor_of_a_steady_tone_have_their_closed_forms() {
    for f in [1.0, 4.0, 8.0] {
        let a = 2.0;
        let (m, duration_s) = tone::<f64>(f, a, 30.0, 40.0);
        let b = wk_analog_magnitude(f) * a;
        // ∫ (B sin ωt)⁴ dt over whole periods = 3/8 B⁴ T.
        let vdv = b * (3.0 / 8.0 * duration_s).powf(0.25);
        assert!(
            (m.vdv_mps1_75 / vdv - 1.0).abs() < 0.01,
            "{f} Hz VDV {} vs {vdv}",
            m.vdv_mps1_75
        );
        // The exponential 1 s running mean square of B² sin² ωt peaks at
        // B²/2 (1 + 1/√(1 + (2ωτ)²)).
        let w = 2.0 * PI * f;
        let mtvv = b / 2f64.sqrt() * (1.0 + 1.0 / (1.0 + (2.0 * w).powi(2)).sqrt()).sqrt();
        assert!(
            (m.mtvv_mps2 / mtvv - 1.0).abs() < 0.01,
            "{f} Hz MTVV {} vs {mtvv}",
            m.mtvv_mps2
        );
        assert!(
            (m.crest_factor / 2f64.sqrt() - 1.0).abs() < 0.01,
            "{f} Hz crest {}",
            m.crest_factor
        );
    }
}

/// |H(j2πf)|² of the absorbed-power filter, W per (ft/s²)².
fn absorbed_power_gain(f_hz: f64) -> f64 {
    use realfft::num_complex::Complex;
    let s = Complex::new(0.0, 2.0 * PI * f_hz);
    let h = 14.5 * s * (s + 44.0) / ((s + 63.0) * (s * s + 24.0 * s + 750.0));
    h.norm_sqr()
}

#[test]
fn absorbed_power_of_a_tone_is_its_gain_times_the_mean_square() {
    // The public form's weighting peaks near 4.4 Hz at 0.208 W/(ft/s²)².
    assert!((absorbed_power_gain(4.4) - 0.208).abs() < 1e-3);
    for f in [1.0, 2.0, 4.4, 8.0, 16.0, 40.0] {
        let a = 1.5; // m/s²
        let (m, _) = tone::<f64>(f, a, 10.0, 20.0);
        let a_ft = a / 0.3048;
        let expected = absorbed_power_gain(f) * a_ft * a_ft / 2.0;
        let err = m.absorbed_power_w / expected - 1.0;
        assert!(
            err.abs() < 0.02,
            "{f} Hz: {} W vs {expected} W",
            m.absorbed_power_w
        );
        let (m32, _) = tone::<f32>(f, a, 10.0, 20.0);
        assert!(
            (m32.absorbed_power_w / expected - 1.0).abs() < 0.02,
            "f32 {f} Hz"
        );
    }
}

#[test]
fn the_shock_measure_is_a_30_hz_four_pole_low_pass() {
    for f in [5.0, 20.0, 30.0, 60.0] {
        let a = 30.0; // m/s²
        let (m, _) = tone::<f64>(f, a, 2.0, 2.0);
        // Butterworth: |H| = 1/√(1 + (f/fc)^8).
        let expected = a / (1.0 + (f / 30.0f64).powi(8)).sqrt() / 9.80665;
        assert!(
            (m.shock_peak_g / expected - 1.0).abs() < 0.01,
            "{f} Hz: {} g vs {expected} g",
            m.shock_peak_g
        );
    }
}

#[test]
fn comfort_labels_follow_iso_2631_annex_c() {
    for (aw, label) in [
        (0.2, "not uncomfortable"),
        (0.315, "a little uncomfortable"),
        (0.6, "fairly uncomfortable"),
        (1.0, "uncomfortable"),
        (1.6, "very uncomfortable"),
        (2.5, "extremely uncomfortable"),
    ] {
        assert_eq!(comfort_label(aw), label, "{aw}");
    }
}

#[test]
fn daily_exposure_times_of_a_tone_have_the_directive_closed_forms() {
    // Directive 2002/44/EC Art. 3: A(8) = a_w √(T/8 h) reaches 0.5 (action) and 1.15 m/s²
    // (limit); the dose VDV (T/t)^¼ reaches 9.1 and 21 m/s^1.75. For A sin ωt the weighted
    // tone has a_w = |Wk| A/√2 and ∫a_w⁴ dt = 3/8 (|Wk| A)⁴ t over whole periods. The 0.5 %
    // tolerance covers the discretised Wk (< 0.1 % at these frequencies, squared in the times
    // by a_w and to the fourth power by VDV).
    for (f, a) in [(1.0, 0.8), (4.0, 1.3), (6.3, 0.4), (16.0, 2.5)] {
        for (label, (m, t)) in [
            ("f64", tone::<f64>(f, a, 30.0, 40.0)),
            ("f32", tone::<f32>(f, a, 30.0, 40.0)),
        ] {
            let b = wk_analog_magnitude(f) * a;
            let aw = b / 2f64.sqrt();
            let vdv4 = 3.0 / 8.0 * b.powi(4) * t;
            for (name, got, expected) in [
                ("action", m.exposure_action_h, 8.0 * (0.5 / aw).powi(2)),
                ("limit", m.exposure_limit_h, 8.0 * (1.15 / aw).powi(2)),
                (
                    "action by VDV",
                    m.exposure_action_vdv_h,
                    t * 9.1f64.powi(4) / vdv4 / 3600.0,
                ),
                (
                    "limit by VDV",
                    m.exposure_limit_vdv_h,
                    t * 21f64.powi(4) / vdv4 / 3600.0,
                ),
            ] {
                assert!(
                    (got / expected - 1.0).abs() < 0.005,
                    "{label} {f} Hz {name}: {got} h vs {expected} h"
                );
            }
        }
    }
}

#[test]
fn a_weighted_rms_of_half_a_metre_per_second_squared_reaches_the_action_value_in_eight_hours() {
    // The amplitude that makes the analog a_w exactly 0.5 m/s² at 4 Hz: the action value is
    // reached after 8 h within the discretised filter's error (squared).
    let f = 4.0;
    let a = 0.5 * 2f64.sqrt() / wk_analog_magnitude(f);
    let (m, _) = tone::<f64>(f, a, 30.0, 40.0);
    assert!(
        (m.accel_wk_rms_mps2 - 0.5).abs() < 0.5 * 1e-3,
        "a_w {}",
        m.accel_wk_rms_mps2
    );
    assert!(
        (m.exposure_action_h - 8.0).abs() < 8.0 * 2e-3,
        "{} h",
        m.exposure_action_h
    );
    // No vibration, no limit: the times are infinite, not a division error.
    let (still, _) = tone::<f64>(f, 0.0, 1.0, 1.0);
    assert!(still.exposure_action_h.is_infinite() && still.exposure_limit_vdv_h.is_infinite());
}
