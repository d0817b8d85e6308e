//! tanh and asinh without std: the C math library's `tanh`, and asinh written as std writes it
//! (`ln_1p(|x| + |x|/(hypot(1, 1/|x|) + 1/|x|))` with x's sign), so that a firmware build linking
//! the same C library computes what the simulation does.

#![allow(unsafe_code)] // the C math library's declarations: pure functions of their arguments

unsafe extern "C" {
    safe fn tanh(x: f64) -> f64;
    safe fn hypot(x: f64, y: f64) -> f64;
    safe fn log1p(x: f64) -> f64;
    safe fn tanhf(x: f32) -> f32;
    safe fn hypotf(x: f32, y: f32) -> f32;
    safe fn log1pf(x: f32) -> f32;
}

/// The two functions, per type.
pub trait Math {
    fn tanh(self) -> Self;
    fn asinh(self) -> Self;
}

impl Math for f64 {
    fn tanh(self) -> Self {
        tanh(self)
    }
    fn asinh(self) -> Self {
        let ax = self.abs();
        let ix = 1.0 / ax;
        log1p(ax + ax / (hypot(1.0, ix) + ix)).copysign(self)
    }
}

impl Math for f32 {
    fn tanh(self) -> Self {
        tanhf(self)
    }
    fn asinh(self) -> Self {
        let ax = self.abs();
        let ix = 1.0 / ax;
        log1pf(ax + ax / (hypotf(1.0, ix) + ix)).copysign(self)
    }
}
