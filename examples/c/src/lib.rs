//! The C ABI of armsim's compensator (`armsim_comp.h`): one joint's neuro-fuzzy friction
//! compensator, loaded from an exported blob, stepped once a control period, its fuzzy gain
//! updated at the end of each hold. `no_std`, no allocation, `panic = "abort"`; every entry point
//! checks its pointers and numbers and answers with a return code.
//!
//! The state is opaque to C: `armsim_comp_t` is [`STATE_WORDS`] 64-bit words that hold a tag and
//! armsim-compensator's `DriveCompensator<f64>`. A state that `armsim_comp_init` has not filled
//! (zeroed, or failed) is refused with `ARMSIM_COMP_E_STATE`.

#![no_std]

use armsim_compensator::WindowQuality;
use armsim_compensator::{decode, BlobError, DriveCompensator, ReferencePhase, Sense, StepFault};

/// Words of `armsim_comp_t`.
pub const STATE_WORDS: usize = 160;
const TAG: u64 = 0x4152_4D43_5354_4154; // "ARMCSTAT"

/// The state a drive keeps, as C sees it: aligned words.
#[repr(C, align(8))]
pub struct ArmsimComp {
    opaque: [u64; STATE_WORDS],
}

#[repr(C)]
struct Slot {
    tag: u64,
    comp: DriveCompensator<f64>,
}

const _: () = assert!(core::mem::size_of::<Slot>() <= core::mem::size_of::<ArmsimComp>());
const _: () = assert!(core::mem::align_of::<Slot>() <= core::mem::align_of::<ArmsimComp>());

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
/// The state was not initialised by `armsim_comp_init`.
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

/// The initialised compensator in `state`, if it is one.
///
/// # Safety
/// `state` is null or points to an `armsim_comp_t`.
unsafe fn slot<'a>(state: *mut ArmsimComp) -> Result<&'a mut DriveCompensator<f64>, i32> {
    if state.is_null() {
        return Err(ARMSIM_COMP_E_NULL);
    }
    let slot = state.cast::<Slot>();
    // The tag is read as a word first: a state never initialised holds no valid Slot.
    if unsafe { state.cast::<u64>().read() } != TAG {
        return Err(ARMSIM_COMP_E_STATE);
    }
    Ok(unsafe { &mut (*slot).comp })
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
    if state.is_null() || blob.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    unsafe { state.cast::<u64>().write(0) };
    let bytes = unsafe { core::slice::from_raw_parts(blob, len) };
    let comp = match decode::<f64>(bytes) {
        Ok(params) => match DriveCompensator::new(params) {
            Ok(c) => c,
            Err(_) => return ARMSIM_COMP_E_PARAM,
        },
        Err(e) => return blob_code(e),
    };
    unsafe { state.cast::<Slot>().write(Slot { tag: TAG, comp }) };
    ARMSIM_COMP_OK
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
    if motor_torque.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    let comp = match unsafe { slot(state) } {
        Ok(c) => c,
        Err(code) => return code,
    };
    let phase = match holding {
        0 => ReferencePhase::Moving,
        1 => ReferencePhase::Holding,
        _ => return ARMSIM_COMP_E_INPUT,
    };
    let Some(s) = sense(sense_) else {
        return ARMSIM_COMP_E_INPUT;
    };
    match comp.step(control_torque, rotor_velocity, rotor_load, phase, s) {
        Ok(t) => {
            unsafe { motor_torque.write(t) };
            ARMSIM_COMP_OK
        }
        Err(StepFault::NonFiniteInput) => ARMSIM_COMP_E_INPUT,
        Err(_) => ARMSIM_COMP_E_OUTPUT,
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
    gain: *mut f64,
) -> i32 {
    if window.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    let comp = match unsafe { slot(state) } {
        Ok(c) => c,
        Err(code) => return code,
    };
    let Some(s) = sense(sense_) else {
        return ARMSIM_COMP_E_INPUT;
    };
    let w = unsafe { &*window };
    if w.saturated > 1 || w.settled > 1 || w.hunting > 1 {
        return ARMSIM_COMP_E_INPUT;
    }
    let quality = WindowQuality {
        saturated: w.saturated == 1,
        settled: w.settled == 1,
        hunting: w.hunting == 1,
        swing_deg: w.swing_deg,
    };
    let move_sign = if s == Sense::Positive { 1.0 } else { -1.0 };
    match comp.end_of_hold(error_deg, move_sign, s, quality) {
        Ok(g) => {
            if !gain.is_null() {
                unsafe { gain.write(g) };
            }
            ARMSIM_COMP_OK
        }
        Err(_) => ARMSIM_COMP_E_INPUT,
    }
}

/// The gain that applies in `sense` (1 or −1) now.
///
/// # Safety
/// `state` points to an `armsim_comp_t`; `gain` to a writable double.
#[no_mangle]
pub unsafe extern "C" fn armsim_comp_gain(
    state: *mut ArmsimComp,
    sense_: i32,
    gain: *mut f64,
) -> i32 {
    if gain.is_null() {
        return ARMSIM_COMP_E_NULL;
    }
    let comp = match unsafe { slot(state) } {
        Ok(c) => c,
        Err(code) => return code,
    };
    let Some(s) = sense(sense_) else {
        return ARMSIM_COMP_E_INPUT;
    };
    unsafe { gain.write(comp.gain(s)) };
    ARMSIM_COMP_OK
}
