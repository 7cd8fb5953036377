/* quadmpc: test stub of the generated config header (double instance). */
#ifndef QMPC_X_CONFIG_H
#define QMPC_X_CONFIG_H
#include <math.h>
typedef double qmpc_x_real;          /* float in the f32 instance */
#define QMPC_X_SQRT(x) sqrt(x)
#define QMPC_X_FABS(x) fabs(x)
#define QMPC_X_SIN(x) sin(x)
#define QMPC_X_COS(x) cos(x)
#define QMPC_X_ATAN2(y, x) atan2(y, x)
#define QMPC_X_FLOOR(x) floor(x)
#define QMPC_X_FMOD(x, y) fmod(x, y)
#define QMPC_X_ISFINITE(x) isfinite(x)
#define QMPC_X_LIT(x) (x)
#define QMPC_X_PI QMPC_X_LIT(3.14159265358979323846)
#endif
