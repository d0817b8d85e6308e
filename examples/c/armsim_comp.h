/* armsim's neuro-fuzzy friction compensator for one joint, as a drive's firmware links it:
 * libarmsim_comp_c.a (examples/c/src/lib.rs; no_std, no allocation, panic = "abort").
 *
 * Load the blob that `armsim export-compensator --format c|bin` writes, then once a control
 * period call armsim_comp_step with the control torque (PD plus any feed-forward), the measured
 * rotor velocity and the rotor-side gravity load; apply the motor torque it returns over the next
 * period. At the end of each hold call armsim_comp_end_of_hold. Every call returns
 * ARMSIM_COMP_OK or a negative code; on an error nothing changes. Units are SI: N·m on the rotor
 * side, rad/s, degrees for the fuzzy error.
 *
 * Kept in step with src/lib.rs by tests/firmware.rs (a declaration that drifts fails it). */
#ifndef ARMSIM_COMP_H
#define ARMSIM_COMP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ARMSIM_COMP_OK 0
#define ARMSIM_COMP_E_NULL (-1)      /* a null pointer */
#define ARMSIM_COMP_E_LENGTH (-2)    /* the blob is not ARMSIM_COMP_BLOB_LEN bytes */
#define ARMSIM_COMP_E_MAGIC (-3)     /* the blob does not start with "ARMC" */
#define ARMSIM_COMP_E_VERSION (-4)   /* another blob format version */
#define ARMSIM_COMP_E_HEADER (-5)    /* the blob's header is not this format's */
#define ARMSIM_COMP_E_CHECKSUM (-6)  /* the blob's CRC-32 does not match */
#define ARMSIM_COMP_E_PARAM (-7)     /* a parameter in the blob is out of its range */
#define ARMSIM_COMP_E_STATE (-8)     /* the state was not initialised by armsim_comp_init */
#define ARMSIM_COMP_E_INPUT (-9)     /* an input is NaN or infinite, or a flag is not 0/1, a sense not 1/-1 */
#define ARMSIM_COMP_E_OUTPUT (-10)   /* the law produced a non-finite torque (not applied) */

#define ARMSIM_COMP_BLOB_LEN 724
#define ARMSIM_COMP_STATE_WORDS 160

/* The state a drive keeps between calls; opaque. */
typedef struct armsim_comp {
    uint64_t opaque[ARMSIM_COMP_STATE_WORDS];
} armsim_comp_t;

/* The quality of the window a fuzzy update learns from. */
typedef struct armsim_comp_window {
    uint8_t saturated; /* the motor torque saturated in the window: 1, else 0 */
    uint8_t settled;   /* the joint was at rest over the window */
    uint8_t hunting;   /* the hold hunted (a limit cycle) */
    double swing_deg;  /* half the hunting swing [deg], 0 where it did not hunt */
} armsim_comp_window_t;

int32_t armsim_comp_init(armsim_comp_t *state, const uint8_t *blob, size_t len);
int32_t armsim_comp_step(armsim_comp_t *state, double control_torque, double rotor_velocity, double rotor_load, int32_t holding, int32_t sense_, double *motor_torque);
int32_t armsim_comp_end_of_hold(armsim_comp_t *state, double error_deg, int32_t sense_, const armsim_comp_window_t *window, double *gain);
int32_t armsim_comp_gain(armsim_comp_t *state, int32_t sense_, double *gain);

#ifdef __cplusplus
}
#endif

#endif /* ARMSIM_COMP_H */
