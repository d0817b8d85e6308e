//! A bare Cortex-M4F program holding the compensator's C ABI (`armsim_comp_*`,
//! `armsim_comp32_*`, examples/c's source) and the C math functions it calls. It is not meant to run on
//! its own: scripts/cortex_m4_cycles.py loads it into an emulated Cortex-M4, calls the entry points
//! with a blob and a sweep of inputs, and counts the instructions each call executes.

#![no_std]
#![no_main]

/// The C ABI's source as examples/c builds it (its entry points are `#[no_mangle]`, and build.rs
/// keeps them; it also holds the panic handler, an endless loop that nothing reaches). Its
/// `#![no_std]` is this crate's too.
#[path = "../../c/src/lib.rs"]
#[allow(unused_attributes)]
mod c_abi;

/// The C math library a firmware would link (newlib on most Cortex-M toolchains), here musl's
/// algorithms through the `libm` crate.
mod c_math {
    /// `name(args) -> ret` as a C function calling `libm::name`.
    macro_rules! from_libm {
        ($($name:ident($($arg:ident: $t:ty),*) -> $ret:ty;)*) => {
            $(
                #[no_mangle]
                extern "C" fn $name($($arg: $t),*) -> $ret {
                    libm::$name($($arg),*)
                }
            )*
        };
    }

    from_libm! {
        tanhf(x: f32) -> f32;
        hypotf(x: f32, y: f32) -> f32;
        log1pf(x: f32) -> f32;
        fmaxf(x: f32, y: f32) -> f32;
        fminf(x: f32, y: f32) -> f32;
        tanh(x: f64) -> f64;
        hypot(x: f64, y: f64) -> f64;
        log1p(x: f64) -> f64;
        fmax(x: f64, y: f64) -> f64;
        fmin(x: f64, y: f64) -> f64;
    }
}

/// The reset entry: the emulator calls the C ABI's functions directly, so there is nothing to do.
#[no_mangle]
extern "C" fn _start() -> ! {
    loop {}
}
