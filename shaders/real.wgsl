// Elementary functions and compensated sums shared with src/real.rs, written with IEEE
// arithmetic only so that the CPU twin computes the same bits.

const LOG2_E: f32 = 1.4426950408889634;
const LN_2: f32 = 0.6931471805599453;
const SQRT_2: f32 = 1.4142135623730951;

// log2(x), x > 0: exponent bits + 2 atanh((m − 1)/(m + 1)) series on m ∈ [√½, √2).
fn model_log2(x: f32) -> f32 {
    let bits = bitcast<u32>(x);
    var e = i32((bits >> 23u) & 0xffu) - 127;
    var m = bitcast<f32>((bits & 0x007fffffu) | 0x3f800000u);
    if (m > SQRT_2) {
        m = m * 0.5;
        e = e + 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = 1.0 + t2 * (1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (1.0 / 7.0 + t2 * (1.0 / 9.0))));
    return f32(e) + 2.0 * t * series * LOG2_E;
}

// 2^y, y clamped to [−126, 126]: exponent bits × Taylor series of e^(f ln 2), f ∈ [−½, ½].
fn model_exp2(y: f32) -> f32 {
    let yc = clamp(y, -126.0, 126.0);
    let k = floor(yc + 0.5);
    let g = (yc - k) * LN_2;
    let poly = 1.0 + g * (1.0 + g * (1.0 / 2.0 + g * (1.0 / 6.0 + g * (1.0 / 24.0 + g * (1.0 / 120.0 + g * (1.0 / 720.0 + g * (1.0 / 5040.0)))))));
    // 2^k from the low bits of 2^23 + 127 + k (k + 127 in [1, 254] is an integer).
    let biased = bitcast<u32>(k + (127.0 + 8388608.0)) & 0xffu;
    return poly * bitcast<f32>(biased << 23u);
}

fn model_pow(x: f32, e: f32) -> f32 {
    return model_exp2(e * model_log2(x));
}

fn model_tanh(x: f32) -> f32 {
    return 1.0 - 2.0 / (model_exp2(2.0 * x * LOG2_E) + 1.0);
}

// 1.0, set by the entry point from a uniform so that the compiler cannot know it: multiplying
// the new sum by it changes no bits, but stops the compiler from simplifying Kahan's
// (t − sum) − y to zero as if float arithmetic were exact.
var<private> opaque_one: f32;

struct KahanSum {
    sum: f32,
    compensation: f32,
}

// Returns the sum after adding x (the Rust twin updates in place).
fn kahan_add(s: KahanSum, x: f32) -> KahanSum {
    let y = x - s.compensation;
    let t = (s.sum + y) * opaque_one;
    return KahanSum(t, (t - s.sum) - y);
}
