//! The network cache is keyed on `armsim_control::NETWORK_CODE_VERSION` besides the drive, the gains,
//! the settings and the seed. This test makes the version honest: it hashes every source file that
//! can move a trained weight (the friction laws, the rotor step and plants, the pattern generator,
//! the trainer, the random numbers) and fails when they changed while the version did not.
//!
//! After changing one of those files: bump `NETWORK_CODE_VERSION` in
//! crates/armsim-control/src/weights.rs, run this test, and put the printed digest in `PINNED`.
//! (A change that cannot move a weight, such as a comment, still asks for the bump: a stale cache is
//! worse than a retrain.)

/// (version, digest of the sources at that version).
const PINNED: (u32, &str) = (29, "aee9fb0ae286548a");

const SOURCES: &[&str] = &[
    "crates/armsim-actuator/src/friction.rs",
    "crates/armsim-actuator/src/rotor.rs",
    "crates/armsim-actuator/src/plant.rs",
    "crates/armsim-actuator/src/coupling.rs",
    "crates/armsim-actuator/src/drive.rs",
    "crates/armsim-actuator/src/plant_friction.rs",
    "crates/armsim-actuator/src/stribeck.rs",
    "crates/armsim-actuator/src/lugre.rs",
    "crates/armsim-control/src/network.rs",
    "crates/armsim-control/src/patterns.rs",
    "crates/armsim-control/src/training.rs",
    "crates/armsim-control/src/rng.rs",
    "crates/armsim-control/src/pd.rs",
    "crates/armsim-control/src/compensation.rs",
    "crates/armsim-control/src/trajectory.rs",
    "crates/armsim-compensator/src/law.rs",
    "crates/armsim-compensator/src/network.rs",
    "crates/armsim-compensator/src/real.rs",
    "crates/armsim-compensator/src/scaling.rs",
    "crates/armsim-compensator/src/tanh4.rs",
];

fn digest() -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for path in SOURCES {
        let text = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        // Line endings are normalised so that a checkout with CRLF gives the same digest.
        for b in text.iter().filter(|b| **b != b'\r').chain(path.as_bytes()) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

#[test]
fn network_code_version_is_bumped_with_the_code_that_trains_networks() {
    let now = digest();
    let version = armsim_control::NETWORK_CODE_VERSION;
    assert!(
        version == PINNED.0 && now == PINNED.1,
        "the sources that determine trained networks hash to {now} at NETWORK_CODE_VERSION {version}; \
         pinned: {:?}. If they changed, bump NETWORK_CODE_VERSION (cached networks then retrain) and \
         pin ({}, \"{now}\") in tests/cache_version.rs",
        PINNED,
        if version == PINNED.0 { version + 1 } else { version }
    );
}
