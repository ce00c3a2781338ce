//! Structs shared with the shaders, declared once: [`shared_struct!`] writes the Rust struct
//! and, from the same field list, its member layout as WGSL sees it ([`Shared`]: names, byte
//! offsets, types; `tests/shaders.rs` reads every WGSL struct through naga and compares) and,
//! for parameter structs, the lane gather of the CPU engine ([`Gather`]).

use crate::real::Lanes;

/// A member's type as WGSL sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WgslType {
    F32,
    U32,
    /// A struct, by its name in both twins.
    Struct(&'static str),
    Array(Box<WgslType>, usize),
}

/// One member of a shared struct: its name in both twins, its byte offset and its type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Member {
    pub name: &'static str,
    pub offset: usize,
    pub ty: WgslType,
}

/// A type with a WGSL twin.
pub trait WgslTyped {
    fn wgsl_type() -> WgslType;
}

impl WgslTyped for f32 {
    fn wgsl_type() -> WgslType {
        WgslType::F32
    }
}

impl WgslTyped for u32 {
    fn wgsl_type() -> WgslType {
        WgslType::U32
    }
}

impl<T: WgslTyped, const K: usize> WgslTyped for [T; K] {
    fn wgsl_type() -> WgslType {
        WgslType::Array(Box::new(T::wgsl_type()), K)
    }
}

/// A struct whose f32 instance the shaders share, member for member.
pub trait Shared: WgslTyped {
    /// The struct's name in Rust and in WGSL.
    const NAME: &'static str;
    /// Its members in declaration order, with their offsets in the f32 instance.
    fn members() -> Vec<Member>;
}

/// The WGSL type of the place `_` points at (lets the declaration's field types, written
/// over a generic number type, be read at f32 without naming it).
pub fn wgsl_type_of<T: WgslTyped>(_: *const T) -> WgslType {
    T::wgsl_type()
}

/// N designs' parameters (f32 or f64) gathered into one lane group's: every number becomes a
/// [`Lanes`] lane by lane; every u32 is a discrete setting (law, spring kind, station count)
/// the lanes must share.
pub trait Gather<const N: usize>: Sized {
    type Lanes;
    /// The lanes' parameters, or None when a discrete setting differs between lanes.
    fn gather(p: [&Self; N]) -> Option<Self::Lanes>;
    /// Appends the discrete settings, in declaration order (lanes group by them).
    fn settings(&self, out: &mut Vec<u32>);
}

macro_rules! gather_number {
    ($t:ty) => {
        impl<const N: usize> Gather<N> for $t {
            type Lanes = Lanes<$t, N>;
            #[inline(always)]
            fn gather(p: [&$t; N]) -> Option<Lanes<$t, N>> {
                Some(Lanes(p.map(|v| *v)))
            }
            fn settings(&self, _: &mut Vec<u32>) {}
        }
    };
}

gather_number!(f32);
gather_number!(f64);

impl<const N: usize> Gather<N> for u32 {
    type Lanes = u32;
    fn gather(p: [&u32; N]) -> Option<u32> {
        p.iter().all(|v| **v == *p[0]).then_some(*p[0])
    }
    fn settings(&self, out: &mut Vec<u32>) {
        out.push(*self);
    }
}

impl<T: Gather<N>, const N: usize, const K: usize> Gather<N> for [T; K] {
    type Lanes = [T::Lanes; K];
    fn gather(p: [&[T; K]; N]) -> Option<[T::Lanes; K]> {
        let each: Option<Vec<T::Lanes>> = (0..K).map(|k| T::gather(p.map(|q| &q[k]))).collect();
        each?.try_into().ok()
    }
    fn settings(&self, out: &mut Vec<u32>) {
        for v in self {
            v.settings(out);
        }
    }
}

/// Declares a struct the shaders share (for one generic over the number type, its f32
/// instance): writes the struct as given and implements [`Shared`] (and [`WgslTyped`]) from the
/// same field list; `gather` after the struct also implements [`Gather`] for its f32 and f64
/// instances (for parameters, whose u32 members are settings every lane shares).
#[macro_export]
macro_rules! shared_struct {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident<$r:ident $(: $bound:path)?> {
            $( $(#[$fmeta:meta])* $fvis:vis $field:ident : $ty:ty ),* $(,)?
        }
        gather
    ) => {
        $crate::shared_struct! {
            $(#[$meta])*
            $vis struct $name<$r $(: $bound)?> { $( $(#[$fmeta])* $fvis $field: $ty ),* }
        }

        $crate::shared_struct!(@gather $name<f32> { $($field),* });
        $crate::shared_struct!(@gather $name<f64> { $($field),* });
    };
    (@gather $name:ident<$s:ty> { $($field:ident),* }) => {
        impl<const N: usize> $crate::layout::Gather<N> for $name<$s> {
            type Lanes = $name<$crate::real::Lanes<$s, N>>;
            #[inline(always)]
            fn gather(p: [&Self; N]) -> Option<Self::Lanes> {
                Some($name {
                    $($field: $crate::layout::Gather::<N>::gather(p.map(|q| &q.$field))?),*
                })
            }
            fn settings(&self, out: &mut Vec<u32>) {
                $($crate::layout::Gather::<N>::settings(&self.$field, out);)*
            }
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident<$r:ident $(: $bound:path)?> {
            $( $(#[$fmeta:meta])* $fvis:vis $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name<$r $(: $bound)?> {
            $( $(#[$fmeta])* $fvis $field: $ty ),*
        }
        $crate::shared_struct!(@shared $name<f32>, $name { $($field),* });
    };
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$fmeta:meta])* $fvis:vis $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $( $(#[$fmeta])* $fvis $field: $ty ),*
        }
        $crate::shared_struct!(@shared $name, $name { $($field),* });
    };
    (@shared $t:ty, $name:ident { $($field:ident),* }) => {
        impl $crate::layout::WgslTyped for $t {
            fn wgsl_type() -> $crate::layout::WgslType {
                $crate::layout::WgslType::Struct(stringify!($name))
            }
        }

        impl $crate::layout::Shared for $t {
            const NAME: &'static str = stringify!($name);
            fn members() -> Vec<$crate::layout::Member> {
                let v = std::mem::MaybeUninit::<$t>::uninit();
                let base = v.as_ptr();
                vec![$(
                    $crate::layout::Member {
                        name: stringify!($field),
                        offset: std::mem::offset_of!($t, $field),
                        // SAFETY: only the field's address is taken, never read.
                        ty: $crate::layout::wgsl_type_of(unsafe {
                            std::ptr::addr_of!((*base).$field)
                        }),
                    }
                ),*]
            }
        }
    };
}
