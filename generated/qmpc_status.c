/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
#include "qmpc_status.h"

const char *qmpc_status_name(int status)
{
    switch (status) {
    case QMPC_SOLVED: return "solved";
    case QMPC_INFEASIBLE: return "infeasible";
    case QMPC_MAX_ITER: return "max_iter";
    case QMPC_INVALID_INPUT: return "invalid_input";
    default: return "unknown";
    }
}
