/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* Build configuration of the f64 instance: real type and horizon fixed at codegen. */
#ifndef QMPC_F64_CONFIG_H
#define QMPC_F64_CONFIG_H

#include <math.h>

typedef double qmpc_f64_real;

#define QMPC_F64_N 5
#define QMPC_F64_DT 0.080000000000000002   /* s; QMPC_F64_LIT(QMPC_F64_DT) in real math */
#define QMPC_F64_NPARAM 10
#define QMPC_F64_LIT(x) (x)
#define QMPC_F64_SQRT(x) sqrt(x)
#define QMPC_F64_FABS(x) fabs(x)
#define QMPC_F64_SIN(x) sin(x)
#define QMPC_F64_COS(x) cos(x)
#define QMPC_F64_ATAN2(y, x) atan2(y, x)
#define QMPC_F64_FLOOR(x) floor(x)
#define QMPC_F64_FMOD(x, y) fmod(x, y)
#define QMPC_F64_ISFINITE(x) isfinite(x)
#define QMPC_F64_ISNAN(x) isnan(x)
#define QMPC_F64_INF ((qmpc_f64_real)INFINITY)
#define QMPC_F64_PI QMPC_F64_LIT(3.14159265358979323846)

#endif
