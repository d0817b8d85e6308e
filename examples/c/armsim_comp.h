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

/* The same in f32 (the armsim_comp32_* functions). */
typedef struct armsim_comp32 {
    uint64_t opaque[ARMSIM_COMP_STATE_WORDS];
} armsim_comp32_t;

/* The quality of the window a fuzzy update learns from. */
typedef struct armsim_comp_window {
    uint8_t saturated; /* the motor torque saturated in the window: 1, else 0 */
    uint8_t settled;   /* the joint was at rest over the window */
    uint8_t hunting;   /* the hold hunted (a limit cycle) */
    double swing_deg;  /* half the hunting swing [deg], 0 where it did not hunt */
} armsim_comp_window_t;

/* Loads an exported blob into state (marked uninitialised on any error). */
int32_t armsim_comp_init(armsim_comp_t *state, const uint8_t *blob, size_t len);
/* One control period: T_c (PD plus feed-forward) [N·m], the rotor velocity [rad/s], the rotor-side
 * gravity load [N·m], holding 1 while the reference holds still (else 0), the move's sense (1 or
 * -1); writes T_m(k+1), to apply over the next period. */
int32_t armsim_comp_step(armsim_comp_t *state, double control_torque, double rotor_velocity, double rotor_load, int32_t holding, int32_t sense_, double *motor_torque);
/* The fuzzy update at the end of a hold; writes the sense's new gain (gain_out may be NULL). */
int32_t armsim_comp_end_of_hold(armsim_comp_t *state, double error_deg, int32_t sense_, const armsim_comp_window_t *window, double *gain_out);
/* The gain that applies in a sense now. */
int32_t armsim_comp_gain(armsim_comp_t *state, int32_t sense_, double *gain_out);
/* The motor torque the drive applies now, where it is not the last one returned (the drive's own
 * current limit clamped it, or another controller hands over). */
int32_t armsim_comp_set_applied(armsim_comp_t *state, double motor_torque);

/* The same in f32: the blob's values rounded to float. */
int32_t armsim_comp32_init(armsim_comp32_t *state, const uint8_t *blob, size_t len);
int32_t armsim_comp32_step(armsim_comp32_t *state, float control_torque, float rotor_velocity, float rotor_load, int32_t holding, int32_t sense_, float *motor_torque);
int32_t armsim_comp32_end_of_hold(armsim_comp32_t *state, float error_deg, int32_t sense_, const armsim_comp_window_t *window, float *gain_out);
int32_t armsim_comp32_gain(armsim_comp32_t *state, int32_t sense_, float *gain_out);
int32_t armsim_comp32_set_applied(armsim_comp32_t *state, float motor_torque);

#ifdef __cplusplus
}
#endif

#endif /* ARMSIM_COMP_H */
