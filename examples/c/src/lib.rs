//! The C ABI of armsim's compensator (`armsim_comp.h`): one joint's neuro-fuzzy friction
//! compensator, loaded from an exported blob, stepped once a control period, its fuzzy gain
//! updated at the end of each hold. `no_std`, no allocation, `panic = "abort"`; every entry point
//! checks its pointers and numbers and answers with a return code.
//!
//! The state is opaque to C: `armsim_comp_t` is [`STATE_WORDS`] 64-bit words that hold a tag and
//! armsim-compensator's `DriveCompensator<f64>`. A state that `armsim_comp_init` has not filled
//! (zeroed, or failed) is refused with `ARMSIM_COMP_E_STATE`. The `armsim_comp32_*` functions are
//! the same in f32 (`DriveCompensator<f32>`, for a Cortex-M4F's FPU) on an `armsim_comp32_t`,
//! whose tag differs: a state of one precision passed to the other's functions is refused.

#![no_std]

use armsim_compensator::{
    decode, BlobError, DriveCompensator, Real, ReferencePhase, Sense, StepFault, WindowQuality,
};

/// Words of `armsim_comp_t` and `armsim_comp32_t`.
pub const STATE_WORDS: usize = 160;
const TAG_F64: u64 = 0x4152_4D43_5354_4154; // "ARMCSTAT"
const TAG_F32: u64 = 0x4152_4D43_5354_3332; // "ARMCST32"

/// The state a drive keeps, as C sees it: aligned words (`armsim_comp_t`).
#[repr(C, align(8))]
pub struct ArmsimComp {
    opaque: [u64; STATE_WORDS],
}

/// The same in f32 (`armsim_comp32_t`).
#[repr(C, align(8))]
pub struct ArmsimComp32 {
    opaque: [u64; STATE_WORDS],
}

#[repr(C)]
struct Slot<R> {
    tag: u64,
    comp: DriveCompensator<R>,
}

const _: () = assert!(core::mem::size_of::<Slot<f64>>() <= core::mem::size_of::<ArmsimComp>());
const _: () = assert!(core::mem::size_of::<Slot<f32>>() <= core::mem::size_of::<ArmsimComp32>());
const _: () = assert!(core::mem::align_of::<Slot<f64>>() <= core::mem::align_of::<ArmsimComp>());

/// The quality of the window a fuzzy update learns from (`armsim_comp_window_t`).
#[repr(C)]
pub struct ArmsimCompWindow {
    /// The motor torque saturated in the window (1) or not (0).
    pub saturated: u8,
    /// The joint was at rest over the window.
    pub settled: u8,
    /// The hold hunted (a limit cycle).
    pub hunting: u8,
    /// Half the hunting swing \[deg\] (0 where it did not hunt).
    pub swing_deg: f64,
}

/// Success.
pub const ARMSIM_COMP_OK: i32 = 0;
/// A null pointer.
pub const ARMSIM_COMP_E_NULL: i32 = -1;
/// The blob is not 724 bytes.
pub const ARMSIM_COMP_E_LENGTH: i32 = -2;
/// The blob does not start with `ARMC`.
pub const ARMSIM_COMP_E_MAGIC: i32 = -3;
/// Another blob format version.
pub const ARMSIM_COMP_E_VERSION: i32 = -4;
/// The blob's header is not this format's.
pub const ARMSIM_COMP_E_HEADER: i32 = -5;
/// The blob's checksum does not match.
pub const ARMSIM_COMP_E_CHECKSUM: i32 = -6;
/// A parameter in the blob is out of its range.
pub const ARMSIM_COMP_E_PARAM: i32 = -7;
/// The state was not initialised by the init function of its precision.
pub const ARMSIM_COMP_E_STATE: i32 = -8;
/// An input is NaN or infinite, or a sense or flag is not one of its values.
pub const ARMSIM_COMP_E_INPUT: i32 = -9;
/// The law produced a non-finite torque (not applied).
pub const ARMSIM_COMP_E_OUTPUT: i32 = -10;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    // Unreachable: armsim-compensator denies every panicking construct; this only satisfies
    // no_std.
    loop {}
}

fn blob_code(e: BlobError) -> i32 {
    match e {
        BlobError::Length { .. } => ARMSIM_COMP_E_LENGTH,
        BlobError::Magic => ARMSIM_COMP_E_MAGIC,
        BlobError::Version { .. } => ARMSIM_COMP_E_VERSION,
        BlobError::Header => ARMSIM_COMP_E_HEADER,
        BlobError::Checksum => ARMSIM_COMP_E_CHECKSUM,
        _ => ARMSIM_COMP_E_PARAM,
    }
}

fn sense(s: i32) -> Option<Sense> {
    match s {
        1 => Some(Sense::Positive),
        -1 => Some(Sense::Negative),
        _ => None,
    }
}

fn fault(e: StepFault) -> i32 {
    match e {
        StepFault::NonFiniteInput => ARMSIM_COMP_E_INPUT,
        _ => ARMSIM_COMP_E_OUTPUT,
    }
}

/// The initialised compensator at `state` (words tagged `tag`), and the sense `sense_` names.
///
/// # Safety
/// `state` is null or points to `STATE_WORDS` aligned words holding a `Slot<R>` where its tag
/// is `tag`.
unsafe fn with_sense<'a, R>(
    state: *mut u64,
    tag: u64,
    sense_: i32,
) -> Result<(&'a mut DriveCompensator<R>, Sense), i32> {
    if state.is_null() {
        return Err(ARMSIM_COMP_E_NULL);
    }
    // The tag is read as a word first: a state never initialised holds no valid Slot.
    if unsafe { state.read() } != tag {
        return Err(ARMSIM_COMP_E_STATE);
    }
    let s = sense(sense_).ok_or(ARMSIM_COMP_E_INPUT)?;
    Ok((unsafe { &mut (*state.cast::<Slot<R>>()).comp }, s))
}

/// # Safety
/// `state` points to `STATE_WORDS` aligned words; `blob` to `len` readable bytes.
unsafe fn init<R: Real>(state: *mut u64, tag: u64, blob: *const u8, len: usize) -> i32 {
    if state.is_null() || blob.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    unsafe { state.write(0) };
    let bytes = unsafe { core::slice::from_raw_parts(blob, len) };
    let comp = match decode::<R>(bytes) {
        Ok(params) => match DriveCompensator::new(params) {
            Ok(c) => c,
            Err(_) => return ARMSIM_COMP_E_PARAM,
        },
        Err(e) => return blob_code(e),
    };
    unsafe { state.cast::<Slot<R>>().write(Slot { tag, comp }) };
    ARMSIM_COMP_OK
}

/// # Safety
/// As [`with_sense`]; `out` points to a writable `R`.
#[allow(clippy::too_many_arguments)] // the C function's own arguments
unsafe fn step<R: Real>(
    state: *mut u64,
    tag: u64,
    control_torque: R,
    rotor_velocity: R,
    rotor_load: R,
    holding: i32,
    sense_: i32,
    out: *mut R,
) -> i32 {
    if out.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    let (comp, s) = match unsafe { with_sense::<R>(state, tag, sense_) } {
        Ok(c) => c,
        Err(code) => return code,
    };
    let phase = match holding {
        0 => ReferencePhase::Moving,
        1 => ReferencePhase::Holding,
        _ => return ARMSIM_COMP_E_INPUT,
    };
    match comp.step(control_torque, rotor_velocity, rotor_load, phase, s) {
        Ok(t) => {
            unsafe { out.write(t) };
            ARMSIM_COMP_OK
        }
        Err(e) => fault(e),
    }
}

/// # Safety
/// As [`with_sense`]; `window` points to an `ArmsimCompWindow`, `gain` to a writable `R` or null.
unsafe fn end_of_hold<R: Real>(
    state: *mut u64,
    tag: u64,
    error_deg: R,
    sense_: i32,
    window: *const ArmsimCompWindow,
    gain: *mut R,
) -> i32 {
    if window.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    let (comp, s) = match unsafe { with_sense::<R>(state, tag, sense_) } {
        Ok(c) => c,
        Err(code) => return code,
    };
    let w = unsafe { &*window };
    if w.saturated > 1 || w.settled > 1 || w.hunting > 1 {
        return ARMSIM_COMP_E_INPUT;
    }
    let quality = WindowQuality {
        saturated: w.saturated == 1,
        settled: w.settled == 1,
        hunting: w.hunting == 1,
        swing_deg: R::from_f64(w.swing_deg),
    };
    match comp.end_of_hold(error_deg, s, quality) {
        Ok(g) => {
            if !gain.is_null() {
                unsafe { gain.write(g) };
            }
            ARMSIM_COMP_OK
        }
        Err(e) => fault(e),
    }
}

/// # Safety
/// As [`with_sense`]; `gain` points to a writable `R`.
unsafe fn gain<R: Real>(state: *mut u64, tag: u64, sense_: i32, gain: *mut R) -> i32 {
    if gain.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    match unsafe { with_sense::<R>(state, tag, sense_) } {
        Ok((comp, s)) => {
            unsafe { gain.write(comp.gain(s)) };
            ARMSIM_COMP_OK
        }
        Err(code) => code,
    }
}

/// # Safety
/// As [`with_sense`].
unsafe fn set_applied<R: Real>(state: *mut u64, tag: u64, motor_torque: R) -> i32 {
    match unsafe { with_sense::<R>(state, tag, 1) } {
        Ok((comp, _)) => match comp.set_applied(motor_torque) {
            Ok(()) => ARMSIM_COMP_OK,
            Err(e) => fault(e),
        },
        Err(code) => code,
    }
}

/// Loads the exported blob (`len` bytes at `blob`) into `state`. On any error the state is
/// marked uninitialised.
///
/// # Safety
/// `state` points to an `armsim_comp_t`; `blob` to `len` readable bytes.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp_init(
    state: *mut ArmsimComp,
    blob: *const u8,
    len: usize,
) -> i32 {
    unsafe { init::<f64>(state.cast(), TAG_F64, blob, len) }
}

/// One control period: from the control torque `T_c` (PD plus any feed-forward) \[N·m\], the
/// rotor velocity \[rad/s\], the rotor-side gravity load `g_j/n` \[N·m\], whether the reference
/// holds still (`holding` 1, else 0) and the sense of the current move (1 or −1), writes
/// `T_m(k+1)` to `motor_torque`. On an error nothing changes.
///
/// # Safety
/// `state` points to an `armsim_comp_t`; `motor_torque` to a writable double.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp_step(
    state: *mut ArmsimComp,
    control_torque: f64,
    rotor_velocity: f64,
    rotor_load: f64,
    holding: i32,
    sense_: i32,
    motor_torque: *mut f64,
) -> i32 {
    unsafe {
        step::<f64>(
            state.cast(),
            TAG_F64,
            control_torque,
            rotor_velocity,
            rotor_load,
            holding,
            sense_,
            motor_torque,
        )
    }
}

/// The fuzzy update at the end of a hold: the error the gain learns from \[deg\], the sense of the
/// move the hold ended (1 or −1) and the window's quality. Writes the sense's new gain to `gain`
/// (may be null).
///
/// # Safety
/// `state` points to an `armsim_comp_t`, `window` to an `armsim_comp_window_t`, `gain` to a
/// writable double or is null.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp_end_of_hold(
    state: *mut ArmsimComp,
    error_deg: f64,
    sense_: i32,
    window: *const ArmsimCompWindow,
    gain_out: *mut f64,
) -> i32 {
    unsafe { end_of_hold::<f64>(state.cast(), TAG_F64, error_deg, sense_, window, gain_out) }
}

/// The gain that applies in `sense` (1 or −1) now.
///
/// # Safety
/// `state` points to an `armsim_comp_t`; `gain` to a writable double.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp_gain(
    state: *mut ArmsimComp,
    sense_: i32,
    gain_out: *mut f64,
) -> i32 {
    unsafe { gain::<f64>(state.cast(), TAG_F64, sense_, gain_out) }
}

/// Tells the compensator the motor torque the drive applies now \[N·m\] (its own current limit
/// clamped the last one, or another controller hands over).
///
/// # Safety
/// `state` points to an `armsim_comp_t`.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp_set_applied(state: *mut ArmsimComp, motor_torque: f64) -> i32 {
    unsafe { set_applied::<f64>(state.cast(), TAG_F64, motor_torque) }
}

/// [`armsim_comp_init`] in f32: the blob's values rounded to f32.
///
/// # Safety
/// `state` points to an `armsim_comp32_t`; `blob` to `len` readable bytes.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp32_init(
    state: *mut ArmsimComp32,
    blob: *const u8,
    len: usize,
) -> i32 {
    unsafe { init::<f32>(state.cast(), TAG_F32, blob, len) }
}

/// [`armsim_comp_step`] in f32.
///
/// # Safety
/// `state` points to an `armsim_comp32_t`; `motor_torque` to a writable float.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp32_step(
    state: *mut ArmsimComp32,
    control_torque: f32,
    rotor_velocity: f32,
    rotor_load: f32,
    holding: i32,
    sense_: i32,
    motor_torque: *mut f32,
) -> i32 {
    unsafe {
        step::<f32>(
            state.cast(),
            TAG_F32,
            control_torque,
            rotor_velocity,
            rotor_load,
            holding,
            sense_,
            motor_torque,
        )
    }
}

/// [`armsim_comp_end_of_hold`] in f32 (the window's swing rounded to f32).
///
/// # Safety
/// `state` points to an `armsim_comp32_t`, `window` to an `armsim_comp_window_t`, `gain` to a
/// writable float or is null.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp32_end_of_hold(
    state: *mut ArmsimComp32,
    error_deg: f32,
    sense_: i32,
    window: *const ArmsimCompWindow,
    gain_out: *mut f32,
) -> i32 {
    unsafe { end_of_hold::<f32>(state.cast(), TAG_F32, error_deg, sense_, window, gain_out) }
}

/// [`armsim_comp_gain`] in f32.
///
/// # Safety
/// `state` points to an `armsim_comp32_t`; `gain` to a writable float.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp32_gain(
    state: *mut ArmsimComp32,
    sense_: i32,
    gain_out: *mut f32,
) -> i32 {
    unsafe { gain::<f32>(state.cast(), TAG_F32, sense_, gain_out) }
}

/// [`armsim_comp_set_applied`] in f32.
///
/// # Safety
/// `state` points to an `armsim_comp32_t`.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp32_set_applied(
    state: *mut ArmsimComp32,
    motor_torque: f32,
) -> i32 {
    unsafe { set_applied::<f32>(state.cast(), TAG_F32, motor_torque) }
}
