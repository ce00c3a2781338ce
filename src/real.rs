//! The number types the model is generic over: `f32` (the GPU's precision), `f64` (the
//! reference), and [`F32xN`], N f32 runs side by side (8 for AVX2, 16 for AVX-512) so that the
//! compiler vectorises the CPU engine across runs. One source serves all three, as rapier does for f32/f64: value
//! comparisons give a [`Real::Mask`] and branches are [`Real::select`]s, so a lane computes
//! exactly what the scalar f32 model computes.

use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Per-lane booleans: `bool` for scalars, one flag per lane for [`F32xN`].
pub trait Mask:
    Copy + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    fn splat(v: bool) -> Self;
    /// True if any lane is set (lets the model skip work no lane needs).
    fn any(self) -> bool;
    fn lane(self, i: usize) -> bool;
}

/// Per-lane counters: `u32` for scalars (the shaders' u32), one per lane for [`F32xN`].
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
    /// x^e for x > 0 as computed by the model: libm for f64 (the reference), and for f32 the
    /// arithmetic twin of the shaders' `model_pow`, exp2(e log2 x).
    fn model_pow(self, e: Self) -> Self;
    /// tanh as computed by the model: libm for f64; for f32 the shaders' `model_tanh`,
    /// 1 − 2/(2^(2x log2 e) + 1).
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
impl_real!(f64, "f64", f64::powf, f64::tanh);

/// One run per value: `f32` and `f64`.
pub trait Scalar: Real<Mask = bool, Count = u32> {}
impl Scalar for f32 {}
impl Scalar for f64 {}

/// Lanes of the eight-wide group (one AVX2 register of f32).
pub const LANES: usize = 8;

/// Lanes of the sixteen-wide group (one AVX-512 register of f32).
pub const WIDE_LANES: usize = 16;

/// N f32 lanes, each an independent run; every operation is lane by lane.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F32xN<const N: usize>(pub [f32; N]);

/// A flag per lane of [`F32xN`], as all-ones or zero words (what vector compares produce).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M32xN<const N: usize>(pub [u32; N]);

/// A counter per lane of [`F32xN`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct U32xN<const N: usize>(pub [u32; N]);

impl<const N: usize> Default for F32xN<N> {
    fn default() -> Self {
        F32xN([0.0; N])
    }
}

impl<const N: usize> Default for M32xN<N> {
    fn default() -> Self {
        M32xN([0; N])
    }
}

impl<const N: usize> Default for U32xN<N> {
    fn default() -> Self {
        U32xN([0; N])
    }
}

#[inline(always)]
fn lanes<U, const N: usize>(f: impl Fn(usize) -> U) -> [U; N] {
    std::array::from_fn(f)
}

macro_rules! lane_binop {
    ($tr:ident, $m:ident, $ty:ident, $op:tt) => {
        impl<const N: usize> std::ops::$tr for $ty<N> {
            type Output = $ty<N>;
            #[inline(always)]
            fn $m(self, o: $ty<N>) -> $ty<N> {
                Self(lanes(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}

lane_binop!(Add, add, F32xN, +);
lane_binop!(Sub, sub, F32xN, -);
lane_binop!(Mul, mul, F32xN, *);
lane_binop!(Div, div, F32xN, /);
lane_binop!(BitAnd, bitand, M32xN, &);
lane_binop!(BitOr, bitor, M32xN, |);

impl<const N: usize> Neg for F32xN<N> {
    type Output = F32xN<N>;
    #[inline(always)]
    fn neg(self) -> F32xN<N> {
        F32xN(lanes(|i| -self.0[i]))
    }
}

impl<const N: usize> Not for M32xN<N> {
    type Output = M32xN<N>;
    #[inline(always)]
    fn not(self) -> M32xN<N> {
        M32xN(lanes(|i| !self.0[i]))
    }
}

#[inline(always)]
fn flag(b: bool) -> u32 {
    (b as u32).wrapping_neg()
}

impl<const N: usize> Mask for M32xN<N> {
    #[inline(always)]
    fn splat(v: bool) -> Self {
        M32xN([flag(v); N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

impl<const N: usize> Count for U32xN<N> {
    type Mask = M32xN<N>;
    #[inline(always)]
    fn splat(v: u32) -> Self {
        U32xN([v; N])
    }
    #[inline(always)]
    fn increment(self, m: M32xN<N>) -> Self {
        U32xN(lanes(|i| self.0[i] + (m.0[i] & 1)))
    }
    #[inline(always)]
    fn select(m: M32xN<N>, a: Self, b: Self) -> Self {
        U32xN(lanes(|i| (a.0[i] & m.0[i]) | (b.0[i] & !m.0[i])))
    }
    #[inline(always)]
    fn nonzero(self) -> M32xN<N> {
        M32xN(lanes(|i| flag(self.0[i] != 0)))
    }
    #[inline(always)]
    fn above(self, step: u32) -> M32xN<N> {
        M32xN(lanes(|i| flag(step < self.0[i])))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> u32 {
        self.0[i]
    }
}

impl<const N: usize> Real for F32xN<N> {
    type Mask = M32xN<N>;
    type Count = U32xN<N>;
    const ZERO: Self = F32xN([0.0; N]);
    const ONE: Self = F32xN([1.0; N]);
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        F32xN([v as f32; N])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i] as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32xN(lanes(|i| self.0[i].sqrt()))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F32xN(lanes(|i| self.0[i].abs()))
    }
    // A plain loop rather than `lanes`: `std::array::from_fn` with a closure this large may stay
    // a call, compiled for the baseline instead of the group's vector width.
    #[inline(always)]
    fn model_pow(mut self, e: Self) -> Self {
        for (v, e) in self.0.iter_mut().zip(e.0) {
            *v = model_pow_f32(*v, e);
        }
        self
    }
    #[inline(always)]
    fn model_tanh(mut self) -> Self {
        for v in self.0.iter_mut() {
            *v = model_tanh_f32(*v);
        }
        self
    }
    #[inline(always)]
    fn floor(self) -> Self {
        F32xN(lanes(|i| self.0[i].floor()))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M32xN<N> {
        M32xN(lanes(|i| flag(self.0[i] < o.0[i])))
    }
    #[inline(always)]
    fn le(self, o: Self) -> M32xN<N> {
        M32xN(lanes(|i| flag(self.0[i] <= o.0[i])))
    }
    #[inline(always)]
    fn select(m: M32xN<N>, a: Self, b: Self) -> Self {
        F32xN(lanes(|i| {
            f32::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]))
        }))
    }
    #[inline(always)]
    fn is_finite(self) -> M32xN<N> {
        M32xN(lanes(|i| flag(self.0[i].abs() <= f32::MAX)))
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
