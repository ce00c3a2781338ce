//! The floating-point type the engines are generic over: `f32` (default, the GPU's precision)
//! and `f64` (the reference). One source compiles to both, as rapier does.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// Arithmetic the model needs, implemented for `f32` and `f64` with the same operation order.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + 'static
{
    const ZERO: Self;
    const ONE: Self;
    /// Short name written to output metadata (`"f32"` or `"f64"`).
    const NAME: &'static str;
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// x^e for x > 0 as computed by the model: libm for f64 (the reference), and for f32 the
    /// arithmetic twin of the shaders' `model_pow`, exp2(e log2 x).
    fn model_pow(self, e: Self) -> Self;
    /// tanh as computed by the model: libm for f64; for f32 the shaders' `model_tanh`,
    /// 1 − 2/(2^(2x log2 e) + 1).
    fn model_tanh(self) -> Self;
    fn is_finite(self) -> bool;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    /// `clamp(x, lo, hi)` as `min(max(x, lo), hi)` (WGSL's definition).
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    /// `sign(x)`: −1, 0 or +1 (WGSL's definition).
    fn sign(self) -> Self {
        if self > Self::ZERO {
            Self::ONE
        } else if self < Self::ZERO {
            -Self::ONE
        } else {
            Self::ZERO
        }
    }
}

macro_rules! impl_real {
    ($t:ty, $name:expr, $pow:expr, $tanh:expr) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const NAME: &'static str = $name;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn model_pow(self, e: Self) -> Self {
                $pow(self, e)
            }
            #[inline(always)]
            fn model_tanh(self) -> Self {
                $tanh(self)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                <$t>::min(self, o)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                <$t>::max(self, o)
            }
        }
    };
}

impl_real!(
    f32,
    "f32",
    |x: f32, e: f32| model_exp2_f32(e * model_log2_f32(x)),
    |x: f32| 1.0 - 2.0 / (model_exp2_f32(2.0 * x * LOG2_E as f32) + 1.0)
);
impl_real!(f64, "f64", f64::powf, f64::tanh);

/// Kahan compensated sum, so f32 sums over 10^5–10^6 steps keep f32 accuracy: `compensation`
/// carries the rounding error of the last addition into the next one (Kahan 1965). The terms
/// summed by the metrics are non-negative, where its error bound is 2ε independent of n.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct KahanSum<R> {
    sum: R,
    compensation: R,
}

impl<R: Real> KahanSum<R> {
    /// Adds `x`; `compensation` becomes the error of this addition, (t − sum) − y.
    #[inline(always)]
    pub fn add(&mut self, x: R) {
        let y = x - self.compensation;
        let t = self.sum + y;
        self.compensation = (t - self.sum) - y;
        self.sum = t;
    }
    /// The sum, corrected by the last addition's error.
    pub fn value(&self) -> R {
        self.sum - self.compensation
    }
}

/// log2(e), for the base conversions of [`model_log2_f32`] and [`model_tanh`](Real::model_tanh).
pub const LOG2_E: f64 = std::f64::consts::LOG2_E;

/// log2(x) for x > 0 from the exponent bits and the series ln m = 2 atanh((m − 1)/(m + 1)) on
/// m ∈ [√½, √2) (error below 1e-9 before rounding). Twin of `model_log2` in `shaders/real.wgsl`:
/// the same arithmetic gives the same bits on the GPU, where libm's log2 is not available.
#[inline(always)]
pub fn model_log2_f32(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    if m > std::f32::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series = 1.0 + t2 * (1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (1.0 / 7.0 + t2 * (1.0 / 9.0))));
    e as f32 + 2.0 * t * series * (LOG2_E as f32)
}

/// 2^y from the exponent bits and the Taylor series of e^(f ln 2), f ∈ [−½, ½] (error below
/// 1e-8 before rounding); y is clamped to [−126, 126]. Twin of `model_exp2` in `shaders/real.wgsl`.
#[inline(always)]
pub fn model_exp2_f32(y: f32) -> f32 {
    let yc = y.clamp(-126.0, 126.0);
    let k = (yc + 0.5).floor();
    let g = (yc - k) * std::f32::consts::LN_2;
    let poly = 1.0
        + g * (1.0
            + g * (1.0 / 2.0
                + g * (1.0 / 6.0
                    + g * (1.0 / 24.0
                        + g * (1.0 / 120.0 + g * (1.0 / 720.0 + g * (1.0 / 5040.0)))))));
    poly * f32::from_bits(((k as i32 + 127) as u32) << 23)
}
