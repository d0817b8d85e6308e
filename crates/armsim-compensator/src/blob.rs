//! The exported compensator as bytes: a versioned, checksummed blob that a drive's firmware keeps
//! in flash and loads at start-up ([`decode`]), refusing a wrong magic, version, length, checksum
//! or parameter with a [`BlobError`].
//!
//! Format 1, little-endian, [`BLOB_LEN`] bytes:
//!
//! | offset | size | what |
//! |---|---|---|
//! | 0 | 4 | magic `ARMC` |
//! | 4 | 2 | format version, 1 |
//! | 6 | 1 | bytes per value, 8 (every value is stored as an IEEE-754 binary64) |
//! | 7 | 1 | hidden neurons in use, 1 to 16 |
//! | 8 | 1 | the network's torque input: 0 the resulting torque, 1 the motor torque |
//! | 9 | 1 | the fuzzy rule: 0 the paper's, 1 evidence |
//! | 10 | 1 | flags: bit 0 velocity knee, bit 1 torque gate, bit 2 rest bound, bit 3 hunting step |
//! | 11 | 1 | 0 |
//! | 12 | 4 | payload length in bytes, 704 |
//! | 16 | 704 | 88 values: hidden weights (16 × 2, neuron-major), hidden biases (16), output weights (16), output bias; scaling torque, velocity, friction, knee, gate; torque limit, friction envelope (may be +∞); rest loop gain, speed, floor; breakpoints e1..e5; factors w1..w5; hunting step; initial gain +, − (unused slots 0) |
//! | 720 | 4 | CRC-32 (IEEE 802.3, reflected, as zlib's) of bytes 0..720 |

use crate::fuzzy::FuzzyTable;
use crate::guard::FuzzyRule;
use crate::law::{NetworkInput, RestBound, TorqueBounds};
use crate::network::{Weights, MAX_HIDDEN};
use crate::params::{CompensatorParams, ParamFault};
use crate::real::Real;
use crate::scaling::NetScaling;

/// The magic at the start of every blob.
pub const MAGIC: [u8; 4] = *b"ARMC";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u16 = 1;
/// Values in the payload.
pub const VALUES: usize = 3 * MAX_HIDDEN + MAX_HIDDEN + 1 + 5 + 2 + 3 + 10 + 1 + 2;
const HEADER: usize = 16;
/// A blob's length in bytes.
pub const BLOB_LEN: usize = HEADER + 8 * VALUES + 4;

/// Why a blob was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum BlobError {
    /// Not [`BLOB_LEN`] bytes.
    Length {
        /// The length found.
        found: usize,
    },
    /// It does not start with [`MAGIC`].
    Magic,
    /// Another format version.
    Version {
        /// The version found.
        found: u16,
    },
    /// The header's bytes per value, payload length, a flag or a code is not this format's.
    Header,
    /// The checksum does not match the bytes (a truncated, padded or corrupted blob).
    Checksum,
    /// A parameter is out of its range.
    Param(ParamFault),
}

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF): zlib's
/// `crc32`. Bitwise, without a table (a few hundred bytes are checked once, at start-up).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for b in bytes {
        crc ^= u32::from(*b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

/// Writes `params` as a blob. The values are f64, so a blob made from f64 parameters reads back
/// bit for bit.
pub fn encode(params: &CompensatorParams<f64>) -> [u8; BLOB_LEN] {
    let mut out = [0u8; BLOB_LEN];
    let w = &params.weights;
    let s = &w.scaling;
    let b = &params.bounds;
    let flags = u8::from(s.velocity_knee.is_some())
        | u8::from(s.torque_gate.is_some()) << 1
        | u8::from(b.rest.is_some()) << 2
        | u8::from(params.hunting_step.is_some()) << 3;
    let header = [
        MAGIC[0],
        MAGIC[1],
        MAGIC[2],
        MAGIC[3],
        FORMAT_VERSION.to_le_bytes()[0],
        FORMAT_VERSION.to_le_bytes()[1],
        8,
        u8::try_from(w.hidden).unwrap_or(u8::MAX),
        match params.input {
            NetworkInput::Resulting => 0,
            NetworkInput::Motor => 1,
        },
        match params.rule {
            FuzzyRule::Paper => 0,
            FuzzyRule::Evidence => 1,
        },
        flags,
        0,
    ];
    let payload = u32::try_from(8 * VALUES).unwrap_or(u32::MAX).to_le_bytes();
    let rest = b.rest.unwrap_or(RestBound {
        loop_gain: 0.0,
        speed: 0.0,
        floor: 0.0,
    });
    let values = w
        .hidden_weights
        .iter()
        .flatten()
        .chain(&w.hidden_bias)
        .chain(&w.output_weights)
        .copied()
        .chain([
            w.output_bias,
            s.torque,
            s.velocity,
            s.friction,
            s.velocity_knee.unwrap_or(0.0),
            s.torque_gate.unwrap_or(0.0),
            b.torque_limit,
            b.friction_envelope,
            rest.loop_gain,
            rest.speed,
            rest.floor,
        ])
        .chain(params.table.error_deg)
        .chain(params.table.factors)
        .chain([params.hunting_step.unwrap_or(0.0)])
        .chain(params.initial_gain);
    let bytes = header
        .into_iter()
        .chain(payload)
        .chain(values.flat_map(f64::to_le_bytes));
    for (slot, byte) in out.iter_mut().zip(bytes) {
        *slot = byte;
    }
    let body = BLOB_LEN - 4;
    let crc = crc32(out.get(..body).unwrap_or(&[])).to_le_bytes();
    if let Some(tail) = out.get_mut(body..) {
        tail.copy_from_slice(&crc);
    }
    out
}

/// Reads a blob into parameters in `R`, checking its length, magic, version, header, checksum
/// and every parameter's range ([`CompensatorParams::check`]).
pub fn decode<R: Real>(blob: &[u8]) -> Result<CompensatorParams<R>, BlobError> {
    if blob.len() != BLOB_LEN {
        return Err(BlobError::Length { found: blob.len() });
    }
    let byte = |i: usize| blob.get(i).copied().unwrap_or(0);
    if blob.get(..4) != Some(&MAGIC[..]) {
        return Err(BlobError::Magic);
    }
    let version = u16::from_le_bytes([byte(4), byte(5)]);
    if version != FORMAT_VERSION {
        return Err(BlobError::Version { found: version });
    }
    let body = BLOB_LEN - 4;
    let stored = u32::from_le_bytes([byte(body), byte(body + 1), byte(body + 2), byte(body + 3)]);
    if crc32(blob.get(..body).unwrap_or(&[])) != stored {
        return Err(BlobError::Checksum);
    }
    let payload = u32::from_le_bytes([byte(12), byte(13), byte(14), byte(15)]);
    let (hidden, input, rule, flags) = (byte(7), byte(8), byte(9), byte(10));
    if byte(6) != 8 || byte(11) != 0 || flags > 0b1111 || payload as usize != 8 * VALUES {
        return Err(BlobError::Header);
    }
    let input = match input {
        0 => NetworkInput::Resulting,
        1 => NetworkInput::Motor,
        _ => return Err(BlobError::Header),
    };
    let rule = match rule {
        0 => FuzzyRule::Paper,
        1 => FuzzyRule::Evidence,
        _ => return Err(BlobError::Header),
    };
    let mut values = blob
        .get(HEADER..body)
        .unwrap_or(&[])
        .chunks_exact(8)
        .map(|c| {
            let mut b = [0u8; 8];
            b.copy_from_slice(c);
            R::from_f64(f64::from_le_bytes(b))
        });
    let mut next = || values.next().unwrap_or(R::ZERO);
    let mut weights = Weights {
        hidden: usize::from(hidden),
        hidden_weights: [[R::ZERO; 2]; MAX_HIDDEN],
        hidden_bias: [R::ZERO; MAX_HIDDEN],
        output_weights: [R::ZERO; MAX_HIDDEN],
        output_bias: R::ZERO,
        scaling: NetScaling {
            torque: R::ONE,
            velocity: R::ONE,
            friction: R::ONE,
            velocity_knee: None,
            torque_gate: None,
        },
    };
    for w in weights.hidden_weights.iter_mut().flatten() {
        *w = next();
    }
    for b in weights.hidden_bias.iter_mut() {
        *b = next();
    }
    for o in weights.output_weights.iter_mut() {
        *o = next();
    }
    weights.output_bias = next();
    let flag = |bit: u8| flags & (1 << bit) != 0;
    let (torque, velocity, friction, knee, gate) = (next(), next(), next(), next(), next());
    weights.scaling = NetScaling {
        torque,
        velocity,
        friction,
        velocity_knee: flag(0).then_some(knee),
        torque_gate: flag(1).then_some(gate),
    };
    let (torque_limit, friction_envelope) = (next(), next());
    let (loop_gain, speed, floor) = (next(), next(), next());
    let bounds = TorqueBounds {
        torque_limit,
        friction_envelope,
        rest: flag(2).then_some(RestBound {
            loop_gain,
            speed,
            floor,
        }),
    };
    let mut table = FuzzyTable::default();
    for e in table.error_deg.iter_mut() {
        *e = next();
    }
    for f in table.factors.iter_mut() {
        *f = next();
    }
    let hunting = next();
    let initial_gain = [next(), next()];
    let params = CompensatorParams {
        weights,
        bounds,
        input,
        table,
        rule,
        hunting_step: flag(3).then_some(hunting),
        initial_gain,
    };
    params.check().map_err(BlobError::Param)?;
    Ok(params)
}
