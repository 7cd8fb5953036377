/* quadmpc: checks of the per-axis types, shared by every cost of one precision. */
#include "qmpc_p_axis_types.h"
#include "qmpc_p_math.h"

int qmpc_p_axis_limits_valid(const qmpc_p_axis_limits_t *l)
{
    if (l == 0) {
        return 0;
    }
    if (QMPC_P_ISNAN(l->p_min) || QMPC_P_ISNAN(l->p_max) || !(l->p_min <= l->p_max)) {
        return 0;
    }
    if (l->p_min == QMPC_P_INF || l->p_max == -QMPC_P_INF) {
        return 0;
    }
    if (!QMPC_P_ISFINITE(l->v_max) || !QMPC_P_ISFINITE(l->a_min) || !QMPC_P_ISFINITE(l->a_max)
        || !QMPC_P_ISFINITE(l->j_max)) {
        return 0;
    }
    return l->v_max >= QMPC_P_LIT(0.0) && l->j_max >= QMPC_P_LIT(0.0) && l->a_min <= l->a_max;
}
