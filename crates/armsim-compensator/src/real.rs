//! The number type of the law: `f64` or `f32`, with the few operations it needs, each as the
//! simulation has always computed it.

use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

use crate::network::NeuronQuad;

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
    /// Four hidden neurons added to `y`: `y + Σ_j o_j·tanh(w_j0·x_0 + w_j1·x_1 + b_j)`, the sum in
    /// neuron order, bit for bit [`NeuronQuad::add_one_by_one`] (on x86-64 with std: in one
    /// pass of four lanes where the `tanh4` module, or `tanhf4` for f32, has been shown to equal
    /// the C library's tanh).
    fn four_neurons(y: Self, x: [Self; 2], quad: NeuronQuad<'_, Self>) -> Self;
    /// asinh.
    fn asinh(self) -> Self;
    /// Neither infinite nor NaN.
    fn is_finite(self) -> bool;
}

macro_rules! real {
    ($t:ty, $fast_four_neurons:expr) => {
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
            #[inline]
            fn four_neurons(y: Self, x: [Self; 2], quad: NeuronQuad<'_, Self>) -> Self {
                let fast: FourNeurons<$t> = $fast_four_neurons;
                fast(y, x, quad).unwrap_or_else(|| quad.add_one_by_one(y, x))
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

/// A fast [`Real::four_neurons`], or `None`: compute them one by one.
type FourNeurons<T> = fn(T, [T; 2], NeuronQuad<'_, T>) -> Option<T>;

/// The four-lane pass where this build and CPU have it (`None`: compute them one by one).
#[inline]
fn fast_four_neurons_f64(y: f64, x: [f64; 2], quad: NeuronQuad<'_, f64>) -> Option<f64> {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        crate::tanh4::four_neurons(y, x, quad)
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        let _ = (y, x, quad);
        None
    }
}

/// The f32 four-lane pass where this build and CPU have it (`None`: compute them one by one).
#[inline]
fn fast_four_neurons_f32(y: f32, x: [f32; 2], quad: NeuronQuad<'_, f32>) -> Option<f32> {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        crate::tanhf4::four_neurons(y, x, quad)
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        let _ = (y, x, quad);
        None
    }
}

real!(f64, fast_four_neurons_f64);
real!(f32, fast_four_neurons_f32);
