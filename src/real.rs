//! The number types the model is generic over: `f32` (the GPU's precision), `f64` (the
//! reference), and [`Lanes`] of either, N runs side by side (f32: 8 for AVX2, 16 for AVX-512;
//! f64: 8 and 8) so that the compiler vectorises the CPU engine across runs. One source serves
//! them all, as rapier does for f32/f64: value comparisons give a [`Real::Mask`] and branches are
//! [`Real::select`]s, and the elementary functions are the model's own arithmetic (no libm call),
//! so a lane computes exactly what the scalar model of its precision computes.

use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Per-lane booleans: `bool` for scalars, one flag per lane for [`Lanes`].
pub trait Mask:
    Copy + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    fn splat(v: bool) -> Self;
    /// True if any lane is set (lets the model skip work no lane needs).
    fn any(self) -> bool;
    fn lane(self, i: usize) -> bool;
}

/// Per-lane counters: `u32` for scalars (the shaders' u32), one per lane for [`Lanes`].
pub trait Count: Copy + Debug + Default + Send + Sync + 'static {
    type Mask: Mask;
    fn splat(v: u32) -> Self;
    /// Adds one in the lanes where `m` is set.
    fn increment(self, m: Self::Mask) -> Self;
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lanes whose value is not zero.
    fn nonzero(self) -> Self::Mask;
    /// Lanes where `step < self`.
    fn above(self, step: u32) -> Self::Mask;
    fn lane(self, i: usize) -> u32;
}

/// Arithmetic the model needs, with the same operation order for every implementation.
pub trait Real:
    Copy
    + Debug
    + Default
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + 'static
{
    type Mask: Mask;
    type Count: Count<Mask = Self::Mask>;
    const ZERO: Self;
    const ONE: Self;
    /// Short name written to output metadata (`"f32"` or `"f64"`).
    const NAME: &'static str;
    /// The value in every lane.
    fn from_f64(v: f64) -> Self;
    /// The value of lane `i` (the scalar itself for f32 and f64).
    fn lane(self, i: usize) -> f64;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// x^e for x > 0 as computed by the model, exp2(e log2 x): for f32 the arithmetic twin of
    /// the shaders' `model_pow`, for f64 [`model_pow_f64`] (within a few ulp of libm, in
    /// arithmetic that vectorises).
    fn model_pow(self, e: Self) -> Self;
    /// tanh as computed by the model: for f32 the shaders' `model_tanh`,
    /// 1 − 2/(2^(2x log2 e) + 1); for f64 [`model_tanh_f64`].
    fn model_tanh(self) -> Self;
    fn floor(self) -> Self;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask {
        o.lt(self)
    }
    fn ge(self, o: Self) -> Self::Mask {
        o.le(self)
    }
    /// `a` where `m` is set, else `b` (WGSL's `select(b, a, m)`).
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Finite (neither NaN nor ±inf): |x| ≤ the largest finite value, as the shaders test it.
    fn is_finite(self) -> Self::Mask;
    /// `o` where `o < self`, else `self`: WGSL's min for numbers (NaN aside).
    fn min(self, o: Self) -> Self {
        Self::select(o.lt(self), o, self)
    }
    fn max(self, o: Self) -> Self {
        Self::select(self.lt(o), o, self)
    }
    /// `clamp(x, lo, hi)` as `min(max(x, lo), hi)` (WGSL's definition).
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    /// `sign(x)`: −1, 0 or +1 (WGSL's definition).
    fn sign(self) -> Self {
        Self::select(
            self.gt(Self::ZERO),
            Self::ONE,
            Self::select(self.lt(Self::ZERO), -Self::ONE, Self::ZERO),
        )
    }
}

impl Mask for bool {
    #[inline(always)]
    fn splat(v: bool) -> Self {
        v
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
}

impl Count for u32 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: u32) -> Self {
        v
    }
    #[inline(always)]
    fn increment(self, m: bool) -> Self {
        self + m as u32
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn nonzero(self) -> bool {
        self != 0
    }
    #[inline(always)]
    fn above(self, step: u32) -> bool {
        step < self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> u32 {
        self
    }
}

macro_rules! impl_real {
    ($t:ty, $name:expr, $pow:expr, $tanh:expr) => {
        impl Real for $t {
            type Mask = bool;
            type Count = u32;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const NAME: &'static str = $name;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn lane(self, _: usize) -> f64 {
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
            fn floor(self) -> Self {
                <$t>::floor(self)
            }
            #[inline(always)]
            fn lt(self, o: Self) -> bool {
                self < o
            }
            #[inline(always)]
            fn le(self, o: Self) -> bool {
                self <= o
            }
            #[inline(always)]
            fn select(m: bool, a: Self, b: Self) -> Self {
                if m {
                    a
                } else {
                    b
                }
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                self.abs() <= <$t>::MAX
            }
        }
    };
}

impl_real!(f32, "f32", model_pow_f32, model_tanh_f32);
impl_real!(f64, "f64", model_pow_f64, model_tanh_f64);

/// One run per value: `f32` and `f64`.
pub trait Scalar: Real<Mask = bool, Count = u32> {}
impl Scalar for f32 {}
impl Scalar for f64 {}

/// Lanes of the eight-wide f32 group (one AVX2 register of f32).
pub const LANES: usize = 8;

/// Lanes of the sixteen-wide f32 group (one AVX-512 register of f32).
pub const WIDE_LANES: usize = 16;

/// A number a lane group holds, f32 or f64, with the machine word of its bits (the lanes'
/// flags and counters are words of the same width, so that a select or a compare is one
/// vector instruction).
pub trait Element: Scalar {
    type Bits: Word;
    fn to_bits(self) -> Self::Bits;
    fn from_bits(b: Self::Bits) -> Self;
    /// trunc(x) for 0 ≤ x < 2^31, as i32 (a vector conversion in the lanes).
    fn trunc_i32(self) -> i32;
    /// The value of an i32, exactly.
    fn from_i32(v: i32) -> Self;
}

macro_rules! impl_element {
    ($t:ty, $bits:ty) => {
        impl Element for $t {
            type Bits = $bits;
            #[inline(always)]
            fn to_bits(self) -> $bits {
                <$t>::to_bits(self)
            }
            #[inline(always)]
            fn from_bits(b: $bits) -> $t {
                <$t>::from_bits(b)
            }
            #[inline(always)]
            fn trunc_i32(self) -> i32 {
                self as i32
            }
            #[inline(always)]
            fn from_i32(v: i32) -> $t {
                v as $t
            }
        }
    };
}

impl_element!(f32, u32);
impl_element!(f64, u64);

/// An unsigned machine word: u32 beside f32 lanes, u64 beside f64 lanes.
pub trait Word:
    Copy
    + Debug
    + Default
    + PartialEq
    + PartialOrd
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    fn from_u32(v: u32) -> Self;
    /// The value, which counts steps of a run (below 2^32).
    fn to_u32(self) -> u32;
    /// All ones for true, zero for false (what vector compares produce).
    fn flag(b: bool) -> Self;
}

macro_rules! impl_word {
    ($t:ty) => {
        impl Word for $t {
            const ZERO: Self = 0;
            const ONE: Self = 1;
            #[inline(always)]
            fn from_u32(v: u32) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_u32(self) -> u32 {
                self as u32
            }
            #[inline(always)]
            fn flag(b: bool) -> Self {
                (b as $t).wrapping_neg()
            }
        }
    };
}

impl_word!(u32);
impl_word!(u64);

/// N runs side by side, each an independent run; every operation is lane by lane.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<S, const N: usize>(pub [S; N]);

/// A flag per lane, as all-ones or zero words of the lanes' width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flags<W, const N: usize>(pub [W; N]);

/// A counter per lane, a word of the lanes' width.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counts<W, const N: usize>(pub [W; N]);

/// N f32 runs (8 for AVX2, 16 for AVX-512).
pub type F32xN<const N: usize> = Lanes<f32, N>;
/// N f64 runs (4 for AVX2, 8 for AVX-512).
pub type F64xN<const N: usize> = Lanes<f64, N>;
/// The flags of [`F32xN`].
pub type M32xN<const N: usize> = Flags<u32, N>;
/// The counters of [`F32xN`].
pub type U32xN<const N: usize> = Counts<u32, N>;

impl<S: Default + Copy, const N: usize> Default for Lanes<S, N> {
    fn default() -> Self {
        Lanes([S::default(); N])
    }
}

impl<W: Word, const N: usize> Default for Flags<W, N> {
    fn default() -> Self {
        Flags([W::ZERO; N])
    }
}

impl<W: Word, const N: usize> Default for Counts<W, N> {
    fn default() -> Self {
        Counts([W::ZERO; N])
    }
}

#[inline(always)]
fn lanes<U, const N: usize>(f: impl Fn(usize) -> U) -> [U; N] {
    std::array::from_fn(f)
}

macro_rules! lane_binop {
    ($tr:ident, $m:ident, $ty:ident, $bound:ident, $op:tt) => {
        impl<T: Copy + $bound<Output = T>, const N: usize> std::ops::$tr for $ty<T, N> {
            type Output = $ty<T, N>;
            #[inline(always)]
            fn $m(self, o: $ty<T, N>) -> $ty<T, N> {
                Self(lanes(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}

lane_binop!(Add, add, Lanes, Add, +);
lane_binop!(Sub, sub, Lanes, Sub, -);
lane_binop!(Mul, mul, Lanes, Mul, *);
lane_binop!(Div, div, Lanes, Div, /);
lane_binop!(BitAnd, bitand, Flags, BitAnd, &);
lane_binop!(BitOr, bitor, Flags, BitOr, |);

impl<S: Copy + Neg<Output = S>, const N: usize> Neg for Lanes<S, N> {
    type Output = Lanes<S, N>;
    #[inline(always)]
    fn neg(self) -> Lanes<S, N> {
        Lanes(lanes(|i| -self.0[i]))
    }
}

impl<W: Word, const N: usize> Not for Flags<W, N> {
    type Output = Flags<W, N>;
    #[inline(always)]
    fn not(self) -> Flags<W, N> {
        Flags(lanes(|i| !self.0[i]))
    }
}

impl<W: Word, const N: usize> Mask for Flags<W, N> {
    #[inline(always)]
    fn splat(v: bool) -> Self {
        Flags([W::flag(v); N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(W::ZERO, |a, &b| a | b) != W::ZERO
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i] != W::ZERO
    }
}

impl<W: Word, const N: usize> Count for Counts<W, N> {
    type Mask = Flags<W, N>;
    #[inline(always)]
    fn splat(v: u32) -> Self {
        Counts([W::from_u32(v); N])
    }
    #[inline(always)]
    fn increment(self, m: Flags<W, N>) -> Self {
        Counts(lanes(|i| self.0[i] + (m.0[i] & W::ONE)))
    }
    #[inline(always)]
    fn select(m: Flags<W, N>, a: Self, b: Self) -> Self {
        Counts(lanes(|i| (a.0[i] & m.0[i]) | (b.0[i] & !m.0[i])))
    }
    #[inline(always)]
    fn nonzero(self) -> Flags<W, N> {
        Flags(lanes(|i| W::flag(self.0[i] != W::ZERO)))
    }
    #[inline(always)]
    fn above(self, step: u32) -> Flags<W, N> {
        let step = W::from_u32(step);
        Flags(lanes(|i| W::flag(step < self.0[i])))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> u32 {
        self.0[i].to_u32()
    }
}

impl<S: Element, const N: usize> Real for Lanes<S, N> {
    type Mask = Flags<S::Bits, N>;
    type Count = Counts<S::Bits, N>;
    const ZERO: Self = Lanes([S::ZERO; N]);
    const ONE: Self = Lanes([S::ONE; N]);
    const NAME: &'static str = S::NAME;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        Lanes([S::from_f64(v); N])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i].lane(0)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(lanes(|i| self.0[i].sqrt()))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes(lanes(|i| self.0[i].abs()))
    }
    // A plain loop rather than `lanes`: `std::array::from_fn` with a closure this large may stay
    // a call, compiled for the baseline instead of the group's vector width.
    #[inline(always)]
    fn model_pow(mut self, e: Self) -> Self {
        for (v, e) in self.0.iter_mut().zip(e.0) {
            *v = v.model_pow(e);
        }
        self
    }
    #[inline(always)]
    fn model_tanh(mut self) -> Self {
        for v in self.0.iter_mut() {
            *v = v.model_tanh();
        }
        self
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Lanes(lanes(|i| self.0[i].floor()))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Mask {
        Flags(lanes(|i| S::Bits::flag(Real::lt(self.0[i], o.0[i]))))
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self::Mask {
        Flags(lanes(|i| S::Bits::flag(Real::le(self.0[i], o.0[i]))))
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Lanes(lanes(|i| {
            S::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]))
        }))
    }
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        Flags(lanes(|i| S::Bits::flag(Real::is_finite(self.0[i]))))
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
    let e0 = ((bits >> 23) & 0xff) as i32 - 127;
    let m0 = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let high = m0 > std::f32::consts::SQRT_2;
    let m = if high { m0 * 0.5 } else { m0 };
    let e = if high { e0 + 1 } else { e0 };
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
    // 2^k: k + 127 ∈ [1, 254] is an integer, so the low bits of 2^23 + 127 + k hold it exactly
    // (the bits of ((k as i32 + 127) as u32) << 23, without a float-to-int conversion, which
    // stays scalar in the lanes).
    let biased = (k + (127.0 + 8_388_608.0)).to_bits() & 0xff;
    poly * f32::from_bits(biased << 23)
}

/// x^e = 2^(e log2 x) for x > 0: the shaders' `model_pow`.
#[inline(always)]
pub fn model_pow_f32(x: f32, e: f32) -> f32 {
    model_exp2_f32(e * model_log2_f32(x))
}

/// tanh x = 1 − 2/(2^(2x log2 e) + 1): the shaders' `model_tanh`.
#[inline(always)]
pub fn model_tanh_f32(x: f32) -> f32 {
    1.0 - 2.0 / (model_exp2_f32(2.0 * x * LOG2_E as f32) + 1.0)
}

/// 2^52, whose ulp is 1: adding a small non-negative integer to it leaves the integer in the
/// low mantissa bits, and subtracting it from such bits gives their value (integer ↔ float
/// without conversion instructions, which AVX2 lacks for 64-bit integers).
const F64_INTEGER_BIAS: f64 = 4_503_599_627_370_496.0;

/// 1/(2k + 1), k = 0…10, each rounded once (the odd integers are exact).
const INV_ODD: [f64; 11] = {
    let mut a = [0.0; 11];
    let mut k = 0;
    while k < 11 {
        a[k] = 1.0 / (2 * k + 1) as f64;
        k += 1;
    }
    a
};

/// 1/k!, k = 0…13, each rounded once (k! is exact in f64 to 18!).
const INV_FACTORIAL: [f64; 14] = {
    let mut a = [0.0; 14];
    let mut factorial = 1.0;
    let mut k = 0;
    while k < 14 {
        a[k] = 1.0 / factorial;
        k += 1;
        factorial *= k as f64;
    }
    a
};

/// log2(x) for x > 0 (normal), in f64: the exponent from the bits and ln m = 2 atanh t,
/// t = (m − 1)/(m + 1), m ∈ [√½, √2), |t| ≤ 0.1716, series to t^21 (truncation below
/// 1e-18 relative); a result within 2 ulp. The model's own so that a lane group of f64 computes it in
/// vector arithmetic with the bits of one run. Within 1 ulp of libm relative to 1 + |log2 x|.
#[inline(always)]
pub fn model_log2_f64(x: f64) -> f64 {
    let bits = x.to_bits();
    let e0 = f64::from_bits(F64_INTEGER_BIAS.to_bits() | ((bits >> 52) & 0x7ff))
        - (F64_INTEGER_BIAS + 1023.0);
    let m0 = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let high = m0 > std::f64::consts::SQRT_2;
    let m = if high { m0 * 0.5 } else { m0 };
    let e = if high { e0 + 1.0 } else { e0 };
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    // 1/3 + t²/5 + … + t^18/21 by Estrin's scheme: the terms paired with t², the pairs with
    // t⁴, t⁸, t¹⁶ — a chain four operations deep where Horner's is ten, so that the
    // lanes' pipelines stay full.
    let c = &INV_ODD;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let t16 = t8 * t8;
    let a0 = c[1] + c[2] * t2;
    let a1 = c[3] + c[4] * t2;
    let a2 = c[5] + c[6] * t2;
    let a3 = c[7] + c[8] * t2;
    let a4 = c[9] + c[10] * t2;
    let series = (a0 + a1 * t4) + (a2 + a3 * t4) * t8 + a4 * t16;
    // ln m = 2t (1 + t² series); the sum's 1 kept apart so that the leading term rounds once.
    let ln_m = 2.0 * t + 2.0 * t * (t2 * series);
    e + ln_m * LOG2_E
}

/// e^g − 1 for |g| ≤ ln 2 / 2, in f64: Taylor to g^13/13! (truncation below 5e-18 relative).
#[inline(always)]
fn expm1_reduced_f64(g: f64) -> f64 {
    // 1 + g/2! + … + g^12/13! by Estrin's scheme (as in `model_log2_f64`).
    let c = &INV_FACTORIAL;
    let g2 = g * g;
    let g4 = g2 * g2;
    let g8 = g4 * g4;
    let a0 = c[1] + c[2] * g;
    let a1 = c[3] + c[4] * g;
    let a2 = c[5] + c[6] * g;
    let a3 = c[7] + c[8] * g;
    let a4 = c[9] + c[10] * g;
    let a5 = c[11] + c[12] * g;
    let b0 = a0 + a1 * g2;
    let b1 = a2 + a3 * g2;
    let b2 = a4 + a5 * g2;
    let poly = (b0 + b1 * g4) + (b2 + c[13] * g4) * g8;
    g * poly
}

/// 2^k for an integer k ∈ [−1022, 1023] held as f64: its bits built from the biased exponent.
#[inline(always)]
fn exp2_integer_f64(k: f64) -> f64 {
    let biased = (k + (F64_INTEGER_BIAS + 1023.0)).to_bits() & 0x7ff;
    f64::from_bits(biased << 52)
}

/// 2^y in f64 (y clamped to [−1022, 1023]): 2^k e^((y − k) ln 2), k = round(y); within 1 ulp
/// of libm (`tests/real.rs`).
#[inline(always)]
pub fn model_exp2_f64(y: f64) -> f64 {
    let yc = y.clamp(-1022.0, 1023.0);
    let k = (yc + 0.5).floor();
    let g = (yc - k) * std::f64::consts::LN_2;
    (1.0 + expm1_reduced_f64(g)) * exp2_integer_f64(k)
}

/// x^e = 2^(e log2 x) for x > 0, in f64 (the gas law's (V₀/V)^n): within 4 ulp of libm's pow
/// over compression ratios 0.2–5 and indices 1–1.67 (`tests/real.rs`): the rounding of
/// e log2 x, up to 2 ulp of a number near 4, moves 2^y by up to 4 ulp (libm carries extra
/// precision through its log).
#[inline(always)]
pub fn model_pow_f64(x: f64, e: f64) -> f64 {
    model_exp2_f64(e * model_log2_f64(x))
}

/// tanh x in f64 from e^u − 1 at u = −2|x| (no cancellation near 0): tanh |x| = −(e^u − 1) /
/// (2 + e^u − 1), the sign of x restored; u reduced as u = k ln 2 + g with ln 2 in two parts
/// (Cody & Waite), |x| capped at 40 where tanh is 1 to the last bit. Within 4 ulp of libm
/// (`tests/real.rs`).
#[inline(always)]
pub fn model_tanh_f64(x: f64) -> f64 {
    /// ln 2's leading 32 bits (k ln2_hi is exact for |k| < 2^21) and the rest.
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // min(|x|, 40) that keeps a NaN (f64::min would not).
    let a = x.abs();
    let u = -2.0 * if 40.0 < a { 40.0 } else { a };
    let k = (u * LOG2_E + 0.5).floor();
    let g = (u - k * LN2_HI) - k * LN2_LO;
    let two_k = exp2_integer_f64(k);
    let em1 = two_k * expm1_reduced_f64(g) + (two_k - 1.0);
    let t = -em1 / (2.0 + em1);
    if x < 0.0 {
        -t
    } else {
        t
    }
}
