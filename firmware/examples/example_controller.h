/* quadmpc integration example: an out-of-tree position controller over explicit structs.
 *
 *     ctrl_update(&config, &state, &setpoint, &command);
 *
 * Three decoupled axis solves (x, y, z) of the generated float32 jerk MPC (smooth cost). No globals, no
 * heap: the caller owns every struct, and the solver's work arrays live on the stack
 * (about 1.8 KiB, docs/firmware.md). Not part of the generated library - copy and adapt.
 */
#ifndef EXAMPLE_CONTROLLER_H
#define EXAMPLE_CONTROLLER_H

#include "qmpc.h"

typedef struct {
    qmpc_f32_axis_limits_t axis[3];  /* x, y, z: position box, |v|, a range, |j| */
} ctrl_config_t;

typedef struct {
    float position[3];               /* estimator output, world frame, m */
    float velocity[3];               /* m/s */
    float acceleration[3];           /* m/s^2 */
} ctrl_state_t;

typedef struct {
    float position[3];               /* target point (e.g. the guidance VTP), m */
} ctrl_setpoint_t;

typedef struct {
    float jerk[3];                   /* apply for one control period (MPC step dt), m/s^3 */
    float acceleration[3];           /* acceleration at the end of that period, m/s^2 */
    int status;                      /* worst qmpc_status_t over the axes (0 = solved) */
    int iterations;                  /* active-set changes, summed over the axes */
} ctrl_command_t;

/* Returns command->status. On QMPC_INVALID_INPUT the axis's jerk is 0. */
int ctrl_update(const ctrl_config_t *config, const ctrl_state_t *state,
                const ctrl_setpoint_t *setpoint, ctrl_command_t *command);

#endif
