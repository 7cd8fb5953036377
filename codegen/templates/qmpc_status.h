/* Solve outcomes shared by every solver instance (float32, float64) in one image. */
#ifndef QMPC_STATUS_H
#define QMPC_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    QMPC_SOLVED = 0,        /* optimal for the hard-constrained problem */
    QMPC_INFEASIBLE = 1,    /* hard state bounds cannot all hold: the relaxed (phase-2) optimum
                               is returned; jerk still within +-j_max */
    QMPC_MAX_ITER = 2,      /* iteration cap hit: last iterate's jerk, clamped to +-j_max */
    QMPC_INVALID_INPUT = 3  /* NaN/Inf state or target, or inconsistent limits: all outputs 0 */
} qmpc_status_t;

#define QMPC_STATUS_COUNT 4

/* Static string for a status ("solved", "infeasible", "max_iter", "invalid_input", "unknown"). */
const char *qmpc_status_name(int status);

#ifdef __cplusplus
}
#endif

#endif /* QMPC_STATUS_H */
