/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* Build configuration of the s32 instance: real type and horizon fixed at codegen. */
#ifndef QMPC_S32_CONFIG_H
#define QMPC_S32_CONFIG_H

#include <math.h>

typedef float qmpc_s32_real;

#define QMPC_S32_N 5
#define QMPC_S32_DT 0.080000000000000002   /* s; QMPC_S32_LIT(QMPC_S32_DT) in real math */
#define QMPC_S32_NPARAM 10
#define QMPC_S32_LIT(x) ((float)(x))
#define QMPC_S32_SQRT(x) sqrtf(x)
#define QMPC_S32_FABS(x) fabsf(x)
#define QMPC_S32_SIN(x) sinf(x)
#define QMPC_S32_COS(x) cosf(x)
#define QMPC_S32_ATAN2(y, x) atan2f(y, x)
#define QMPC_S32_FLOOR(x) floorf(x)
#define QMPC_S32_FMOD(x, y) fmodf(x, y)
#define QMPC_S32_ISFINITE(x) isfinite(x)
#define QMPC_S32_ISNAN(x) isnan(x)
#define QMPC_S32_INF ((qmpc_s32_real)INFINITY)
#define QMPC_S32_PI QMPC_S32_LIT(3.14159265358979323846)

#endif
