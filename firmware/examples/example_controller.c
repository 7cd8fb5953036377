/* quadmpc integration example: see example_controller.h and docs/firmware.md. */
#include "example_controller.h"

static int severity(qmpc_status_t s)
{
    switch (s) {
    case QMPC_SOLVED: return 0;
    case QMPC_INFEASIBLE: return 1;   /* relaxed optimum; jerk still within +-j_max */
    case QMPC_MAX_ITER: return 2;     /* last iterate, clamped */
    default: return 3;                /* QMPC_INVALID_INPUT: zero jerk */
    }
}

int ctrl_update(const ctrl_config_t *config, const ctrl_state_t *state,
                const ctrl_setpoint_t *setpoint, ctrl_command_t *command)
{
    qmpc_f32_axis_result_t plan;      /* 88 bytes; reused for each axis */
    qmpc_status_t worst = QMPC_SOLVED;
    int k, iterations = 0;

    for (k = 0; k < 3; ++k) {
        float x0[3];
        qmpc_status_t s;
        x0[0] = state->position[k];
        x0[1] = state->velocity[k];
        x0[2] = state->acceleration[k];
        s = qmpc_smooth_f32_axis_solve(x0, setpoint->position[k], &config->axis[k], &plan);
        command->jerk[k] = plan.jerk[0];                 /* always written, 0 if invalid */
        command->acceleration[k] = plan.acceleration[0];
        iterations += plan.iterations;
        if (severity(s) > severity(worst)) {
            worst = s;
        }
    }
    command->iterations = iterations;
    command->status = (int)worst;
    return command->status;
}
