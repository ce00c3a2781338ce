//! The elementary functions of the model against libm: the f32 ones the shaders share, and the
//! f64 ones the reference computes (in vector arithmetic, so that f64 lane groups give one
//! run's bits).

use hydrogas::kahan::KahanSum;
use hydrogas::real::{
    model_exp2_f32, model_exp2_f64, model_log2_f32, model_log2_f64, model_pow_f64, model_tanh_f64,
    F64xN, Lanes, Real,
};

/// Distance from `exact` in units of its last place (f64).
fn ulps(v: f64, exact: f64) -> f64 {
    if v == exact {
        return 0.0;
    }
    let ulp = f64::from_bits(exact.abs().to_bits() + 1) - exact.abs();
    (v - exact).abs() / ulp
}

#[test]
fn f64_log2_exp2_and_pow_are_within_a_few_ulp_of_libm() {
    // libm's log2, exp2 and pow are correctly rounded to within 1 ulp; the series' truncation
    // is below 1e-17, so what is left is the rounding of a dozen operations: 2 ulp for log2 and
    // exp2; for pow the rounding of y = e log2 x (up to 2 ulp of a number near 4, 9e-16)
    // becomes a relative error of y's error times ln 2 in 2^y: 6 ulp bounds it (the measured
    // worst is printed).
    let mut worst = [0.0f64; 3];
    for i in 0..200_000 {
        let x = 1e-3 * 1.0001_f64.powi(i);
        let l = model_log2_f64(x);
        // Near x = 1 the log is small: its error is bounded relative to 1 + |log2 x|.
        let err = (l - x.log2()).abs() / (f64::EPSILON * (1.0 + l.abs()));
        worst[0] = worst[0].max(err);
    }
    for i in -400_000..400_000 {
        let y = i as f64 * 2.5e-4;
        worst[1] = worst[1].max(ulps(model_exp2_f64(y), y.exp2()));
    }
    // The gas law's range: compression ratios 0.2–5, polytropic indices 1–1.67.
    for i in 0..20_000 {
        let x = 0.2 + 4.8 * i as f64 / 20_000.0;
        for n in [1.0, 1.3, 1.4, 1.67] {
            worst[2] = worst[2].max(ulps(model_pow_f64(x, n), x.powf(n)));
        }
    }
    println!(
        "worst: log2 {:.2} eps(1+|l|), exp2 {:.2} ulp, pow {:.2} ulp",
        worst[0], worst[1], worst[2]
    );
    assert!(
        worst[0] < 2.0 && worst[1] < 2.0 && worst[2] < 6.0,
        "{worst:?}"
    );
    // Powers of two are exact both ways.
    for k in -1000..1000 {
        let x = (k as f64).exp2();
        assert_eq!(model_exp2_f64(k as f64), x);
        assert_eq!(model_log2_f64(x), k as f64);
    }
}

#[test]
fn f64_tanh_is_within_a_few_ulp_of_libm_near_zero_too() {
    // tanh from e^(−2|x|) − 1 keeps its relative accuracy where tanh x ≈ x (the friction
    // law's small velocities), to 1e-300: e^u − 1 within 2 ulp, and the quotient
    // −(e^u − 1)/(2 + e^u − 1) carries the error of both its terms and its own rounding, so 6
    // ulp bounds it (the measured worst is printed).
    let mut worst = 0.0f64;
    for i in -300_000..=300_000 {
        let x = i as f64 * 1e-4;
        worst = worst.max(ulps(model_tanh_f64(x), x.tanh()));
    }
    for e in -300..1 {
        let x = 1.234 * 10f64.powi(e);
        worst = worst.max(ulps(model_tanh_f64(x), x.tanh()));
        worst = worst.max(ulps(model_tanh_f64(-x), (-x).tanh()));
    }
    println!("worst tanh: {worst:.2} ulp");
    assert!(worst < 6.0, "{worst}");
    assert_eq!(model_tanh_f64(0.0), 0.0);
    assert_eq!(model_tanh_f64(1000.0), 1.0);
    assert_eq!(model_tanh_f64(-1000.0), -1.0);
    assert_eq!(model_tanh_f64(f64::INFINITY), 1.0);
    assert!(model_tanh_f64(f64::NAN).is_nan());
}

#[test]
fn f64_lanes_compute_the_bits_of_one_value() {
    let xs = [0.3, 0.9, 1.0, 1.7, 2.2, 4.9, 1e-9, 0.5];
    let ys = [1.0, 1.4, 1.3, 1.67, -0.2, 0.0, -3.0, 7.5];
    let lanes: F64xN<8> = Lanes(xs).model_pow(Lanes(ys));
    let tanh: F64xN<8> = Lanes(ys).model_tanh();
    for i in 0..8 {
        assert_eq!(lanes.0[i].to_bits(), xs[i].model_pow(ys[i]).to_bits());
        assert_eq!(tanh.0[i].to_bits(), ys[i].model_tanh().to_bits());
    }
}

#[test]
fn model_log2_and_exp2_are_accurate_to_a_few_ulp() {
    // f32's half-ulp is 6e-8 relative; the series' truncation is below 1e-8, so a few ulp of
    // rounding bound the error.
    for i in 0..10_000 {
        let x = 0.01 * 1.001_f64.powi(i);
        let l = model_log2_f32(x as f32) as f64;
        assert!(
            (l - (x as f32 as f64).log2()).abs() < 4e-7 * (1.0 + l.abs()),
            "log2({x}) = {l}"
        );
    }
    for i in -2000..2000 {
        let y = i as f64 * 0.01;
        let e = model_exp2_f32(y as f32) as f64;
        let exact = (y as f32 as f64).exp2();
        assert!((e / exact - 1.0).abs() < 4e-7, "exp2({y}) = {e} vs {exact}");
    }
}

#[test]
fn model_pow_matches_the_gas_law_range() {
    // Compression ratios 1–5 and polytropic indices 1–1.67.
    for i in 0..400 {
        let x = 1.0 + 4.0 * i as f64 / 400.0;
        for n in [1.0, 1.3, 1.4, 1.67] {
            let p = (x as f32).model_pow(n as f32) as f64;
            let exact = (x as f32 as f64).powf(n as f32 as f64);
            assert!((p / exact - 1.0).abs() < 1e-6, "{x}^{n} = {p} vs {exact}");
        }
    }
}

#[test]
fn model_tanh_is_accurate_and_saturates() {
    for i in -600..=600 {
        let x = i as f64 * 0.01;
        let t = (x as f32).model_tanh() as f64;
        assert!((t - x.tanh()).abs() < 3e-7, "tanh({x}) = {t}");
    }
    assert_eq!(1000.0f32.model_tanh(), 1.0);
    assert_eq!((-1000.0f32).model_tanh(), -1.0);
}

#[test]
fn kahan_sum_keeps_f32_accuracy_over_1e6_terms() {
    let mut k = KahanSum::<f32>::default();
    let mut naive = 0.0f32;
    for _ in 0..1_000_000 {
        k.add(0.1);
        naive += 0.1;
    }
    let exact = 0.1f32 as f64 * 1e6;
    assert!(
        (k.value() as f64 / exact - 1.0).abs() < 1e-7,
        "{} vs {exact}",
        k.value()
    );
    assert!(
        (naive as f64 / exact - 1.0).abs() > 1e-4,
        "the naive sum should drift (it is the reason for Kahan)"
    );
}
