/* quadmpc integration example: one ctrl_update() on the target, printed over semihosting.
 * Built by cmake_example/ (add_subdirectory(generated)) and run under QEMU by
 * tests/test_firmware.py. */
#include <stdio.h>

#include "example_controller.h"

int main(void)
{
    ctrl_config_t config;
    ctrl_state_t state = {{0.0f, 0.0f, 1.0f}, {0.5f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}};
    ctrl_setpoint_t setpoint = {{2.0f, -1.0f, 1.5f}};
    ctrl_command_t command;
    int k;
    for (k = 0; k < 3; ++k) {
        config.axis[k].p_min = -5.0f;
        config.axis[k].p_max = 5.0f;
        config.axis[k].v_max = 3.0f;
        config.axis[k].a_min = -5.0f;
        config.axis[k].a_max = 5.0f;
        config.axis[k].j_max = 60.0f;
    }
    config.axis[2].p_min = 0.0f;           /* z: stay above the ground */
    ctrl_update(&config, &state, &setpoint, &command);
    printf("ctrl_update: status %d (%s), iterations %d, jerk %.4f %.4f %.4f\n", command.status,
           qmpc_status_name(command.status), command.iterations, (double)command.jerk[0],
           (double)command.jerk[1], (double)command.jerk[2]);
    return command.status == 0 ? 0 : 1;
}
