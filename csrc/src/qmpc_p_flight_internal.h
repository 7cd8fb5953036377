/* quadmpc: the flight step's cost-independent parts, for the per-cost step files (private).
 *
 * One step, in order (docs/flight.md):
 *   qmpc_p_flight_begin    1. disturbance estimate, 2. the plan's initial state (memory.c)
 *   guidance               on p0 (per-cost step file)
 *   qmpc_p_flight_shape    3. yaw reference (moved toward the requested yaw within the yaw
 *                          limits), 4. carrot + shaped MPC target, 5. per-axis boxes:
 *                          direction-aware speed, feed-forward speed, d-shifted acceleration
 *                          (target.c)
 *   three axis solves      (per-cost step file)
 *   qmpc_p_flight_map      6. thrust and rates, 7. clamps, 8. yaw rate within its limits,
 *                          health (map.c)
 *   qmpc_p_flight_commit   9. next memory: plan state with back-calculation, prediction
 *                          from the actuation the vehicle gets (memory.c)
 */
#ifndef QMPC_P_FLIGHT_INTERNAL_H
#define QMPC_P_FLIGHT_INTERNAL_H

#include "qmpc_p_flight_types.h"
#include "qmpc_p_math.h"

/* What one step works with between its stages. */
typedef struct {
    qmpc_p_real p0[3], v0[3], a0[3];  /* the plan's initial state */
    qmpc_p_real d[3];                 /* disturbance estimate of this step */
    qmpc_p_real target[3];            /* shaped MPC target per axis */
    qmpc_p_real yaw_ref;              /* yaw reference of this step */
    qmpc_p_real speed;                /* m/s: the carrot's and the speed bounds' speed */
    qmpc_p_real zdot[3];              /* planned thrust-axis rate, world (before clamps) */
    qmpc_p_real f_planned;            /* thrust before the clamp */
    qmpc_p_real rate_scale;           /* factor the rate clamp applied to (w1, w2) */
    int d_at_bound;                   /* a disturbance component sits at its bound */
    qmpc_p_real backoff;              /* jerk-box share of this step (tracking back-off) */
    int tracking_lost;                /* the measured thrust axis left the predicted one */
    /* yaw (stage 3, target.c; used by the map and the commit) */
    qmpc_p_real yaw_goal;             /* the requested yaw, wrapped */
    qmpc_p_real yaw_next;             /* the reference of the next step */
    qmpc_p_real yaw_rate_ref;         /* the rate the reference moves at over this step */
    qmpc_p_real yaw_rate_prev;        /* the last command's w3 (0 after a reset) */
    qmpc_p_real yaw_step_lim;         /* the most w3 may change in one step */
    int yaw_shaped;                   /* a yaw limit kept the reference off the request */
} qmpc_p_flight_plan_t;

int qmpc_p_flight_all_finite(const qmpc_p_real *v, int n);

/* The state estimate is finite (position range is the guidance's business). */
int qmpc_p_flight_state_valid(const qmpc_p_flight_state_t *state);

/* A finite R is a rotation: max |R^T R - I| <= QMPC_P_ATTITUDE_TOLERANCE and det(R) > 0. */
int qmpc_p_flight_attitude_valid(const qmpc_p_real R[3][3]);

/* initialized is 0 or 1 and, when 1, every field is finite. */
int qmpc_p_flight_memory_valid(const qmpc_p_flight_memory_t *memory);

/* |v_k| within the guidance coordinate range, so target distances stay finite. */
int qmpc_p_flight_within_range(const qmpc_p_real v[3]);

/* A yaw input is finite and within +-4 pi (wrapping stays exact). */
int qmpc_p_flight_yaw_valid(qmpc_p_real yaw);

/* Path mode: the guidance's speed-plan limits from the configured boxes (a_lat, a_brake:
 * the shares of the smaller horizontal bound; j_max: the smaller horizontal one; lead:
 * ff_lead_v + damping_lead_v in [dt, 1e3] s; a_h, j_max clamped to finite positive). Only
 * with cruise_speed > 0. */
void qmpc_p_flight_speed_plan(const qmpc_p_flight_config_t *config, qmpc_p_speed_plan_t *plan);
/* The yaw-limit rules of the config check (QMPC_ERR_CONFIG_YAW_RATE_MAX / _ACCEL_MAX). */
qmpc_error_t qmpc_p_flight_yaw_limits_check(qmpc_p_real yaw_rate_max, qmpc_p_real yaw_accel_max,
                                            qmpc_p_real omega_max);

/* Hover thrust g, zero rates, jerk and acc_cmd; status INVALID_INPUT with the given error. */
void qmpc_p_flight_refuse(const qmpc_p_flight_config_t *config, qmpc_error_t error,
                          qmpc_p_flight_command_t *command);

/* Stages 1-2: plan->d, d_at_bound, p0, v0, a0 from the memory and the measured state. */
void qmpc_p_flight_begin(const qmpc_p_flight_config_t *config,
                         const qmpc_p_flight_memory_t *memory,
                         const qmpc_p_flight_state_t *state, qmpc_p_flight_plan_t *plan);

/* Stages 3-5: plan->yaw_ref and plan->target toward command->vtp.vtp (path_mode: through the
 * carrot), with target velocity v_t and acceleration a_t; the boxes to command->limits.
 * yaw: NULL = config->yaw_mode. */
void qmpc_p_flight_shape(const qmpc_p_flight_config_t *config,
                         const qmpc_p_flight_memory_t *memory,
                         const qmpc_p_flight_state_t *state, const qmpc_p_real v_t[3],
                         const qmpc_p_real a_t[3], const qmpc_p_real *yaw, int path_mode,
                         qmpc_p_flight_plan_t *plan, qmpc_p_flight_command_t *command);

/* Stages 6-8: thrust and rates from the three plans in command->axis (worst status given),
 * yaw rate, clamps and health flags; refuses with QMPC_ERR_OVERFLOW if not finite. */
qmpc_status_t qmpc_p_flight_map(const qmpc_p_flight_config_t *config,
                                const qmpc_p_flight_state_t *state, qmpc_status_t worst,
                                qmpc_p_flight_plan_t *plan, qmpc_p_flight_command_t *command);

/* Stage 9: *next = the memory after this step; 0 if it would not be finite. */
int qmpc_p_flight_commit(const qmpc_p_flight_config_t *config,
                         const qmpc_p_flight_state_t *state, const qmpc_p_flight_plan_t *plan,
                         const qmpc_p_flight_command_t *command, qmpc_p_flight_memory_t *next);

#endif /* QMPC_P_FLIGHT_INTERNAL_H */
