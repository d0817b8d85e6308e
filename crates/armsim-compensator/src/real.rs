//! The number type of the law: `f64` or `f32`, with the few operations it needs, each as the
//! simulation has always computed it.

use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// A floating-point number the compensator computes in.
pub trait Real:
    Copy
    + PartialOrd
    + Default
    + core::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// `x` rounded to this type (constants and parameters; exact for f64).
    fn from_f64(x: f64) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// The larger of the two (the other where one is NaN), as `f64::max`.
    fn max(self, other: Self) -> Self;
    /// The smaller of the two (the other where one is NaN), as `f64::min`.
    fn min(self, other: Self) -> Self;
    /// `min` if below it, `max` if above it, else `self` (NaN stays NaN), as `f64::clamp` without
    /// its check that `min ≤ max`: the caller's bounds are ordered by construction.
    fn clamp_to(self, min: Self, max: Self) -> Self {
        let mut x = self;
        if x < min {
            x = min;
        }
        if x > max {
            x = max;
        }
        x
    }
    /// tanh.
    fn tanh(self) -> Self;
    /// tanh of four numbers in place, each bit for bit [`Real::tanh`] (f64 on x86-64 with std:
    /// four lanes at once where [`crate::tanh4`] has been shown to equal the C library's tanh).
    fn tanh4(xs: &mut [Self; 4]);
    /// asinh.
    fn asinh(self) -> Self;
    /// Neither infinite nor NaN.
    fn is_finite(self) -> bool;
}

macro_rules! real {
    ($t:ty, $fast_tanh4:expr) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            fn max(self, other: Self) -> Self {
                <$t>::max(self, other)
            }
            fn min(self, other: Self) -> Self {
                <$t>::min(self, other)
            }
            #[cfg(feature = "std")]
            fn tanh(self) -> Self {
                <$t>::tanh(self)
            }
            fn tanh4(xs: &mut [Self; 4]) {
                let fast: fn(&mut [$t; 4]) -> bool = $fast_tanh4;
                if !fast(xs) {
                    for x in xs.iter_mut() {
                        *x = Real::tanh(*x);
                    }
                }
            }
            #[cfg(feature = "std")]
            fn asinh(self) -> Self {
                <$t>::asinh(self)
            }
            #[cfg(not(feature = "std"))]
            fn tanh(self) -> Self {
                crate::math::Math::tanh(self)
            }
            #[cfg(not(feature = "std"))]
            fn asinh(self) -> Self {
                crate::math::Math::asinh(self)
            }
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
        }
    };
}

/// The four-lane tanh where this build and CPU have it (false: compute them one by one).
fn fast_tanh4_f64(xs: &mut [f64; 4]) -> bool {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        crate::tanh4::tanh4(xs)
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        let _ = xs;
        false
    }
}

real!(f64, fast_tanh4_f64);
real!(f32, |_| false);
