/* quadmpc: test stub of the generated config header (float instance). */
#ifndef QMPC_X_CONFIG_H
#define QMPC_X_CONFIG_H
#include <math.h>
typedef float qmpc_x_real;
#define QMPC_X_SQRT(x) sqrtf(x)
#define QMPC_X_FABS(x) fabsf(x)
#define QMPC_X_SIN(x) sinf(x)
#define QMPC_X_COS(x) cosf(x)
#define QMPC_X_ATAN2(y, x) atan2f(y, x)
#define QMPC_X_FLOOR(x) floorf(x)
#define QMPC_X_FMOD(x, y) fmodf(x, y)
#define QMPC_X_ISFINITE(x) isfinite(x)
#define QMPC_X_LIT(x) ((float)(x))
#define QMPC_X_PI QMPC_X_LIT(3.14159265358979323846)
#endif
