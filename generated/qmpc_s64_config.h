/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* Build configuration of the s64 instance: real type and horizon fixed at codegen. */
#ifndef QMPC_S64_CONFIG_H
#define QMPC_S64_CONFIG_H

#include <math.h>

typedef double qmpc_s64_real;

#define QMPC_S64_N 5
#define QMPC_S64_DT 0.080000000000000002   /* s; QMPC_S64_LIT(QMPC_S64_DT) in real math */
#define QMPC_S64_NPARAM 10
#define QMPC_S64_LIT(x) (x)
#define QMPC_S64_SQRT(x) sqrt(x)
#define QMPC_S64_FABS(x) fabs(x)
#define QMPC_S64_SIN(x) sin(x)
#define QMPC_S64_COS(x) cos(x)
#define QMPC_S64_ATAN2(y, x) atan2(y, x)
#define QMPC_S64_FLOOR(x) floor(x)
#define QMPC_S64_FMOD(x, y) fmod(x, y)
#define QMPC_S64_ISFINITE(x) isfinite(x)
#define QMPC_S64_ISNAN(x) isnan(x)
#define QMPC_S64_INF ((qmpc_s64_real)INFINITY)
#define QMPC_S64_PI QMPC_S64_LIT(3.14159265358979323846)

#endif
