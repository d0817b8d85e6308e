/* Replays a recorded run's compensator inputs on the C ABI and checks the outputs bit for bit.
 *
 *   replay [--f32] BLOB TRACE_DIR [REPS]
 *
 * BLOB is `armsim export-compensator SPEC --joint J --format bin` (the gains at 1, where the run
 * started); TRACE_DIR is a run's csv/trace (`outputs.compensator_trace = "J"`). For each
 * repetition NN it feeds csv/trace/repNN.csv to armsim_comp_step, compares every motor torque
 * (and the gain applied) with the simulation's, then applies that repetition's rows of
 * updates.csv with armsim_comp_end_of_hold and compares the gains. Prints each repetition's first
 * and last motor torques with %.17g and a summary line; exits 0 only if every value is equal bit
 * for bit. Built with -DARMSIM_COMP_HEADER='"file.h"' -DARMSIM_COMP_ARRAY=name it takes the
 * blob from that header's static initialiser instead (BLOB is then "-").
 *
 * Each repetition starts from rest: before its first period the compensator is told the torque
 * the drive applies at rest (armsim_comp_set_applied, the trace's applied_torque_Nm at k = 0), as
 * a drive's start-up must.
 *
 * With --f32 it runs the armsim_comp32_* functions instead, each period from the simulation's
 * applied torque (so that each period's difference is that period's own, not carried over), and
 * prints the largest |T_m(f32) - T_m(f64)| and an FNV-1a hash of every f32 output's bits (which
 * crates/armsim-cli/tests/firmware.rs compares with DriveCompensator<f32> in Rust, and bounds). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "armsim_comp.h"
#ifdef ARMSIM_COMP_HEADER
#include ARMSIM_COMP_HEADER
#endif

static int same(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

static int load_blob(const char *path, uint8_t *buf, size_t cap, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    *len = fread(buf, 1, cap, f);
    fclose(f);
    return 0;
}

/* Splits a CSV line into at most n fields in place. */
static int fields(char *line, char **out, int n) {
    int k = 0;
    char *p = line;
    while (k < n) {
        out[k++] = p;
        char *c = strchr(p, ',');
        if (!c) break;
        *c = '\0';
        p = c + 1;
    }
    char *nl = strchr(out[k - 1], '\n');
    if (nl) *nl = '\0';
    return k;
}

int main(int argc, char **argv) {
    int f32 = argc > 1 && strcmp(argv[1], "--f32") == 0;
    if (f32) {
        argv++;
        argc--;
    }
    if (argc < 3) {
        fprintf(stderr, "usage: replay [--f32] BLOB TRACE_DIR [REPS]\n");
        return 2;
    }
    static uint8_t blob[4096];
    const uint8_t *data = blob;
    size_t len = 0;
#ifdef ARMSIM_COMP_ARRAY
    data = ARMSIM_COMP_ARRAY;
    len = sizeof ARMSIM_COMP_ARRAY;
#endif
    if (strcmp(argv[1], "-") != 0 && load_blob(argv[1], blob, sizeof blob, &len) != 0) {
        fprintf(stderr, "replay: cannot read %s\n", argv[1]);
        return 2;
    }
    armsim_comp_t state;
    armsim_comp32_t state32;
    memset(&state, 0, sizeof state);
    memset(&state32, 0, sizeof state32);
    double probe = 0.0;
    if (armsim_comp_step(&state, 0.0, 0.0, 0.0, 0, 1, &probe) != ARMSIM_COMP_E_STATE) {
        fprintf(stderr, "replay: an uninitialised state was not refused\n");
        return 1;
    }
    int code = f32 ? armsim_comp32_init(&state32, data, len) : armsim_comp_init(&state, data, len);
    if (code != ARMSIM_COMP_OK) {
        fprintf(stderr, "replay: armsim_comp_init refused the blob: %d\n", code);
        return 1;
    }
    int reps = argc > 3 ? atoi(argv[3]) : 1000;
    long steps = 0, updates = 0, mismatches = 0;
    double worst32 = 0.0;
    uint64_t hash = 14695981039346656037ULL; /* FNV-1a, 64-bit */
    char path[4096], line[1024];
    char *f[16];
    FILE *upd = NULL;
    snprintf(path, sizeof path, "%s/updates.csv", argv[2]);
    upd = fopen(path, "r");
    if (upd && !fgets(line, sizeof line, upd)) { fclose(upd); upd = NULL; }
    char pending[1024] = "";
    int rep;
    for (rep = 1; rep <= reps; rep++) {
        snprintf(path, sizeof path, "%s/rep%02d.csv", argv[2], rep);
        FILE *t = fopen(path, "r");
        if (!t) break;
        if (!fgets(line, sizeof line, t)) { fclose(t); break; }
        double first = 0.0, last = 0.0;
        long n = 0;
        while (fgets(line, sizeof line, t)) {
            if (fields(line, f, 16) != 10) {
                fprintf(stderr, "replay: %s: a row without 10 fields\n", path);
                return 2;
            }
            int holding = atoi(f[2]), sense = atoi(f[3]);
            double tc = strtod(f[4], NULL), v = strtod(f[5], NULL), load = strtod(f[6], NULL);
            double gain = strtod(f[7], NULL), applied = strtod(f[8], NULL);
            double expected = strtod(f[9], NULL);
            double g = 0.0, tm = 0.0;
            if (f32) {
                float g32 = 0.0f, tm32 = 0.0f;
                armsim_comp32_set_applied(&state32, (float)applied);
                armsim_comp32_gain(&state32, sense, &g32);
                code = armsim_comp32_step(&state32, (float)tc, (float)v, (float)load, holding, sense, &tm32);
                uint32_t bits;
                memcpy(&bits, &tm32, sizeof bits);
                for (int b = 0; b < 4; b++) {
                    hash ^= (bits >> (8 * b)) & 0xffu;
                    hash *= 1099511628211ULL;
                }
                double d = (double)tm32 - expected;
                if (d < 0) d = -d;
                if (d > worst32) worst32 = d;
                if (code != ARMSIM_COMP_OK && mismatches++ < 5)
                    fprintf(stderr, "replay: rep %d period %s: code %d\n", rep, f[0], code);
                if (n == 0) first = tm32;
                last = tm32;
                n++;
                continue;
            }
            if (n == 0) armsim_comp_set_applied(&state, applied); /* each repetition starts at rest */
            armsim_comp_gain(&state, sense, &g);
            code = armsim_comp_step(&state, tc, v, load, holding, sense, &tm);
            if (code != ARMSIM_COMP_OK || !same(tm, expected) || !same(g, gain)) {
                if (mismatches++ < 5)
                    fprintf(stderr, "replay: rep %d period %s: code %d, T_m %.17g (simulation %.17g), gain %.17g (%.17g)\n",
                            rep, f[0], code, tm, expected, g, gain);
            }
            if (n == 0) first = tm;
            last = tm;
            n++;
        }
        fclose(t);
        steps += n;
        printf("rep %02d: %ld periods, T_m first %.17g last %.17g\n", rep, n, first, last);
        /* This repetition's fuzzy updates. */
        while (upd) {
            if (!pending[0] && !fgets(pending, sizeof pending, upd)) { fclose(upd); upd = NULL; break; }
            strcpy(line, pending);
            if (fields(line, f, 16) != 10 || atoi(f[0]) != rep) {
                if (atoi(f[0]) < rep) { fprintf(stderr, "replay: updates.csv out of order\n"); return 2; }
                break;
            }
            pending[0] = '\0';
            armsim_comp_window_t w = {(uint8_t)atoi(f[4]), (uint8_t)atoi(f[5]), (uint8_t)atoi(f[6]), strtod(f[7], NULL)};
            double g = 0.0, expected = strtod(f[8], NULL);
            if (f32) {
                float g32 = 0.0f;
                code = armsim_comp32_end_of_hold(&state32, (float)strtod(f[2], NULL), atoi(f[1]), &w, &g32);
                g = g32;
            } else {
                code = armsim_comp_end_of_hold(&state, strtod(f[2], NULL), atoi(f[1]), &w, &g);
            }
            if (code != ARMSIM_COMP_OK || (!f32 && !same(g, expected))) {
                if (mismatches++ < 5)
                    fprintf(stderr, "replay: rep %d update (sense %s): code %d, gain %.17g (simulation %.17g)\n",
                            rep, f[1], code, g, expected);
            }
            printf("rep %02d: sense %s gain %.17g (%s)\n", rep, f[1], g, f[9]);
            updates++;
        }
    }
    if (f32) {
        printf("replayed %d repetitions in f32: %ld periods, %ld fuzzy updates, %ld refusals, largest |dT_m| %.9g N·m, hash %016llx\n",
               rep - 1, steps, updates, mismatches, worst32, (unsigned long long)hash);
        return mismatches == 0 && steps > 0 ? 0 : 1;
    }
    /* Bad input is refused with its code and changes nothing. */
    double before = 0.0, after = 0.0;
    armsim_comp_gain(&state, 1, &before);
    double nan = strtod("nan", NULL), tm = 123.0;
    int refused = armsim_comp_step(&state, nan, 0.0, 0.0, 0, 1, &tm) == ARMSIM_COMP_E_INPUT &&
                  armsim_comp_step(&state, 0.0, 0.0, 0.0, 2, 1, &tm) == ARMSIM_COMP_E_INPUT &&
                  armsim_comp_step(&state, 0.0, 0.0, 0.0, 0, 0, &tm) == ARMSIM_COMP_E_INPUT &&
                  armsim_comp_step(&state, 0.0, 0.0, 0.0, 0, 1, NULL) == ARMSIM_COMP_E_NULL &&
                  armsim_comp_init(&state, data, len - 1) == ARMSIM_COMP_E_LENGTH && tm == 123.0;
    armsim_comp_gain(&state, 1, &after);
    if (!refused || armsim_comp_gain(&state, 1, &after) != ARMSIM_COMP_E_STATE) {
        fprintf(stderr, "replay: a bad input was not refused with its code\n");
        return 1;
    }
    printf("replayed %d repetitions: %ld periods, %ld fuzzy updates, %ld mismatches%s\n", rep - 1, steps,
           updates, mismatches, mismatches == 0 ? " (bit-identical)" : "");
    return mismatches == 0 && steps > 0 ? 0 : 1;
}
