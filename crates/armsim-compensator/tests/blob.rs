#![allow(clippy::indexing_slicing, clippy::unwrap_used)] // a test indexes and unwraps its own data

//! The blob: a round trip bit for bit, and every kind of bad blob refused with its code.

use armsim_compensator::blob::{crc32, FORMAT_VERSION};
use armsim_compensator::{
    decode, encode, BlobError, CompensatorParams, DriveCompensator, FuzzyRule, FuzzyTable,
    NetScaling, NetworkInput, ParamFault, ReferencePhase, RestBound, Sense, StepFault,
    TorqueBounds, Weights, BLOB_LEN, MAX_HIDDEN,
};

fn params() -> CompensatorParams<f64> {
    let mut w = Weights {
        hidden: 4,
        hidden_weights: [[0.0; 2]; MAX_HIDDEN],
        hidden_bias: [0.0; MAX_HIDDEN],
        output_weights: [0.0; MAX_HIDDEN],
        output_bias: -0.012_345_678_901_234_5,
        scaling: NetScaling {
            torque: 0.731,
            velocity: 12.5,
            friction: 0.420_001,
            velocity_knee: Some(0.037),
            torque_gate: Some(0.21),
        },
    };
    for j in 0..4 {
        let x = j as f64 + 1.0;
        w.hidden_weights[j] = [0.1 * x + 1e-17, -0.3 / x];
        w.hidden_bias[j] = 0.05 * x - 0.1;
        w.output_weights[j] = (-1.0f64).powi(j as i32) * 0.7 / x;
    }
    CompensatorParams {
        weights: w,
        bounds: TorqueBounds {
            torque_limit: 3.5,
            friction_envelope: f64::INFINITY,
            rest: Some(RestBound {
                loop_gain: 0.9,
                speed: 0.02,
                floor: 0.5,
            }),
        },
        input: NetworkInput::Resulting,
        table: FuzzyTable::default(),
        rule: FuzzyRule::Evidence,
        hunting_step: None,
        initial_gain: [1.0, 1.1991],
    }
}

/// A blob with one byte changed and its checksum made right again: what a loader can only
/// catch by checking the content.
fn resealed(mut blob: [u8; BLOB_LEN], at: usize, bytes: &[u8]) -> [u8; BLOB_LEN] {
    blob[at..at + bytes.len()].copy_from_slice(bytes);
    let crc = crc32(&blob[..BLOB_LEN - 4]);
    blob[BLOB_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
    blob
}

#[test]
fn a_blob_reads_back_bit_for_bit() {
    let p = params();
    let blob = encode(&p);
    assert_eq!(&blob[..4], b"ARMC");
    let back: CompensatorParams<f64> = decode(&blob).unwrap();
    assert_eq!(back, p);
    // +∞ envelope and the optional fields survive; f32 reads the same blob, rounded.
    let p32: CompensatorParams<f32> = decode(&blob).unwrap();
    assert_eq!(p32.weights.scaling.torque, 0.731f32);
    assert!(p32.bounds.friction_envelope.is_infinite());
    // zlib's check value for CRC-32.
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
}

#[test]
fn a_bad_blob_is_refused_with_its_code() {
    let blob = encode(&params());
    // Truncated or padded, at every length around the real one.
    for n in [0, 1, 4, 16, BLOB_LEN - 1] {
        assert_eq!(
            decode::<f64>(&blob[..n]),
            Err(BlobError::Length { found: n })
        );
    }
    let mut long = blob.to_vec();
    long.push(0);
    assert!(matches!(
        decode::<f64>(&long),
        Err(BlobError::Length { .. })
    ));
    // Any one byte flipped anywhere: the checksum (or, in the magic, the magic) refuses it.
    for i in 0..BLOB_LEN {
        let mut b = blob;
        b[i] ^= 0x40;
        let e = decode::<f64>(&b).unwrap_err();
        assert!(
            matches!(
                e,
                BlobError::Checksum | BlobError::Magic | BlobError::Version { .. }
            ),
            "byte {i}: {e:?}"
        );
    }
    let v2 = (FORMAT_VERSION + 1).to_le_bytes();
    assert_eq!(
        decode::<f64>(&resealed(blob, 4, &v2)),
        Err(BlobError::Version {
            found: FORMAT_VERSION + 1
        })
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, 6, &[4])),
        Err(BlobError::Header)
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, 10, &[16])),
        Err(BlobError::Header)
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, 7, &[0])),
        Err(BlobError::Param(ParamFault::HiddenCount))
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, 7, &[17])),
        Err(BlobError::Param(ParamFault::HiddenCount))
    );
    // NaN in a weight, a zero scale, a gain out of bounds, a negative torque limit.
    let nan = f64::NAN.to_le_bytes();
    assert_eq!(
        decode::<f64>(&resealed(blob, 16, &nan)),
        Err(BlobError::Param(ParamFault::Weight))
    );
    let value = |k: usize| 16 + 8 * k;
    let h = 3 * MAX_HIDDEN + MAX_HIDDEN + 1; // first value after the network
    assert_eq!(
        decode::<f64>(&resealed(blob, value(h), &0.0f64.to_le_bytes())),
        Err(BlobError::Param(ParamFault::Scaling))
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, value(h + 5), &(-1.0f64).to_le_bytes())),
        Err(BlobError::Param(ParamFault::TorqueBound))
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, value(h + 7), &1.5f64.to_le_bytes())),
        Err(BlobError::Param(ParamFault::RestBound))
    );
    assert_eq!(
        decode::<f64>(&resealed(blob, value(h + 10), &0.4f64.to_le_bytes())),
        Err(BlobError::Param(ParamFault::Table))
    );
    let last = armsim_compensator::blob::VALUES - 1;
    assert_eq!(
        decode::<f64>(&resealed(blob, value(last), &3.0f64.to_le_bytes())),
        Err(BlobError::Param(ParamFault::Gain))
    );
}

#[test]
fn random_bytes_never_panic_and_are_refused() {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    for _ in 0..2000 {
        let mut b = [0u8; BLOB_LEN];
        for x in b.iter_mut() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            *x = s as u8;
        }
        b[..4].copy_from_slice(b"ARMC");
        assert!(decode::<f64>(&b).is_err());
    }
}

#[test]
fn a_non_finite_input_is_refused_and_leaves_the_state_as_it_was() {
    let mut c = DriveCompensator::new(params()).unwrap();
    let first = c
        .step(0.3, 0.0, 0.1, ReferencePhase::Moving, Sense::Positive)
        .unwrap();
    let before = c;
    for (tc, v, load) in [
        (f64::NAN, 0.0, 0.0),
        (0.0, f64::INFINITY, 0.0),
        (0.0, 0.0, f64::NEG_INFINITY),
    ] {
        assert_eq!(
            c.step(tc, v, load, ReferencePhase::Moving, Sense::Positive),
            Err(StepFault::NonFiniteInput)
        );
        assert_eq!(c, before);
    }
    assert_eq!(c.law.motor_torque, first);
    // The sense picks its gain; an update moves only that sense's.
    assert_eq!(c.gain(Sense::Negative), 1.1991);
    let w = armsim_compensator::WindowQuality {
        saturated: false,
        settled: true,
        hunting: false,
        swing_deg: 0.0,
    };
    let g = c.end_of_hold(0.6, Sense::Positive, w).unwrap();
    assert!(g > 1.0 && c.gain(Sense::Negative) == 1.1991);
}
