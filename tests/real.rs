//! The f32 elementary functions the model and the shaders share, against libm in f64.

use hydrogas::kahan::KahanSum;
use hydrogas::real::{model_exp2_f32, model_log2_f32, Real};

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
