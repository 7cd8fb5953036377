/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* Constant data of the s32 solver, derived from the CasADi model (private header). */
#ifndef QMPC_S32_AXIS_DATA_H
#define QMPC_S32_AXIS_DATA_H

#include "qmpc_s32_config.h"

#define QMPC_S32_M 20                 /* constraint rows: p, v, a at steps 1..N; j at 0..N-1 */
#define QMPC_S32_NS 3                  /* phase-2 slacks: position, velocity, acceleration */
#define QMPC_S32_MAX_ITER 100
#define QMPC_S32_W_POSITION 1.0
#define QMPC_S32_W_VELOCITY 0.0
#define QMPC_S32_W_ACCELERATION 0.0
#define QMPC_S32_W_JERK 0.0001
#define QMPC_S32_TOL_FEAS 1.99999995e-05f
#define QMPC_S32_TOL_DEP 9.99999997e-07f
#define QMPC_S32_MAPS_SZ_W 55

/* Unit-norm constraint normals in d-coordinates. */
static const qmpc_s32_real QMPC_S32_G_HAT[QMPC_S32_M][QMPC_S32_N] = {
    {0.980434597f, -0.178858206f, -0.078282088f, -0.0248801205f, -0.00325694005f},
    {0.995670557f, -0.0206421558f, -0.0862851888f, -0.0274949148f, -0.00360481907f},
    {0.972516298f, 0.228129819f, -0.0347753465f, -0.0307109188f, -0.00403694157f},
    {0.923381746f, 0.368246943f, 0.108325258f, -0.00279370137f, -0.00426550163f},
    {0.867241621f, 0.437190324f, 0.222142205f, 0.0851661712f, 0.0124977613f},
    {0.980434597f, -0.178858206f, -0.078282088f, -0.0248801205f, -0.00325694005f},
    {0.976788223f, 0.190339059f, -0.0935260281f, -0.0298880283f, -0.00392529415f},
    {0.889497817f, 0.441808105f, 0.11194627f, -0.0323893055f, -0.00427008234f},
    {0.800833285f, 0.501361907f, 0.310884088f, 0.1031259f, -0.00429118704f},
    {0.723230362f, 0.504753292f, 0.386168361f, 0.254482746f, 0.0909642577f},
    {0.980434597f, -0.178858206f, -0.078282088f, -0.0248801205f, -0.00325694005f},
    {0.721796215f, 0.685303211f, -0.0920701846f, -0.0296236388f, -0.0039062514f},
    {0.577929854f, 0.548710525f, 0.6033988f, -0.028450774f, -0.00377689023f},
    {0.483673871f, 0.459220022f, 0.504989088f, 0.547860622f, -0.00337161403f},
    {0.420383781f, 0.399129748f, 0.438909799f, 0.476171464f, 0.494562268f},
    {0.980434597f, -0.178858206f, -0.078282088f, -0.0248801205f, -0.00325694005f},
    {0.0f, 0.99901551f, -0.0421124659f, -0.0138262566f, -0.00184460892f},
    {0.0f, 0.0f, 0.999975145f, -0.00698773051f, -0.000958778139f},
    {0.0f, 0.0f, 0.0f, 0.99999994f, -0.000368578476f},
    {0.0f, 0.0f, 0.0f, 0.0f, 1.0f}
};

/* Unit-norm constraint rows in jerk space (phase-B projection). */
static const qmpc_s32_real QMPC_S32_C_HAT[QMPC_S32_M][QMPC_S32_N] = {
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {0.989949465f, 0.141421363f, 0.0f, 0.0f, 0.0f},
    {0.937200904f, 0.345284551f, 0.049326364f, 0.0f, 0.0f},
    {0.876984119f, 0.450343192f, 0.165915906f, 0.0237022731f, 0.0f},
    {0.822449088f, 0.498862535f, 0.256172657f, 0.0943794027f, 0.0134827718f},
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {0.948683321f, 0.316227764f, 0.0f, 0.0f, 0.0f},
    {0.845154226f, 0.507092535f, 0.169030845f, 0.0f, 0.0f},
    {0.763762593f, 0.545544744f, 0.327326834f, 0.109108947f, 0.0f},
    {0.700649023f, 0.544949234f, 0.389249474f, 0.233549684f, 0.0778498948f},
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {0.707106769f, 0.707106769f, 0.0f, 0.0f, 0.0f},
    {0.577350259f, 0.577350259f, 0.577350259f, 0.0f, 0.0f},
    {0.5f, 0.5f, 0.5f, 0.5f, 0.0f},
    {0.44721359f, 0.44721359f, 0.44721359f, 0.44721359f, 0.44721359f},
    {1.0f, 0.0f, 0.0f, 0.0f, 0.0f},
    {0.0f, 1.0f, 0.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 1.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 0.0f, 1.0f, 0.0f},
    {0.0f, 0.0f, 0.0f, 0.0f, 1.0f}
};

/* Rows that depend on the first jerk alone (step-1 p, v, a and j_0): their jerk-space rows
 * are +e_0, so their bounds intersect to an interval for j_0 and an empty one proves the
 * problem infeasible before any iteration. */
#define QMPC_S32_N_U0_ROWS 4
static const unsigned char QMPC_S32_U0_ROWS[QMPC_S32_N_U0_ROWS] = {0, 5, 10, 15};

/* Row kind: 0 position, 1 velocity, 2 acceleration, 3 jerk (never relaxed). */
static const unsigned char QMPC_S32_ROW_KIND[QMPC_S32_M] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 3, 3, 3, 3, 3};

/* Phase-2 slack coefficient of each row: 1 / (rho_kind * ||C R^-1 row||). */
static const qmpc_s32_real QMPC_S32_SLACK_COEF[QMPC_S32_M] = {1.35972917f, 0.197265625f, 0.0709867179f, 0.0346109346f, 0.0197171457f, 0.0362594463f, 0.0120415306f, 0.00657926546f, 0.00423103478f, 0.00297191693f, 0.000145037775f, 0.000106776853f, 8.54943937e-05f, 7.15509086e-05f, 6.21882646e-05f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};

#endif
