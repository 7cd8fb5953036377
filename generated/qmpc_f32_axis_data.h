/* generated — do not edit. Written by `make codegen` (python -m codegen) from
 * codegen/model.py and codegen/templates/; edit those and regenerate. */
/* Constant data of the f32 solver, derived from the CasADi model (private header). */
#ifndef QMPC_F32_AXIS_DATA_H
#define QMPC_F32_AXIS_DATA_H

#include "qmpc_f32_config.h"

#define QMPC_F32_M 20                 /* constraint rows: p, v, a at steps 1..N; j at 0..N-1 */
#define QMPC_F32_NS 3                  /* phase-2 slacks: position, velocity, acceleration */
#define QMPC_F32_MAX_ITER 100
#define QMPC_F32_W_POSITION 1.0
#define QMPC_F32_W_VELOCITY 0.0
#define QMPC_F32_W_ACCELERATION 0.0
#define QMPC_F32_W_JERK 1.0000000000000001e-09
#define QMPC_F32_TOL_FEAS 1.99999995e-05f
#define QMPC_F32_TOL_DEP 9.99999997e-07f
#define QMPC_F32_MAPS_SZ_W 55

/* Unit-norm constraint normals in d-coordinates. */
static const qmpc_f32_real QMPC_F32_G_HAT[QMPC_F32_M][QMPC_F32_N] = {
    {0.0586941503f, -0.425590843f, 0.824284256f, -0.366303802f, -0.0424786322f},
    {0.106959827f, -0.578952491f, 0.792195439f, -0.15571332f, -0.039412789f},
    {0.28599593f, -0.717963994f, -0.1795481f, 0.602449715f, 0.0868954286f},
    {0.521850049f, -0.335783154f, -0.534166098f, -0.569904566f, -0.0692646727f},
    {0.825434923f, 0.457107723f, 0.277079791f, 0.180360377f, 0.0201646127f},
    {0.0586941503f, -0.425590843f, 0.824284256f, -0.366303802f, -0.0424786322f},
    {0.166400447f, -0.492858887f, -0.24014622f, 0.81940496f, 0.0175019447f},
    {0.200070217f, 0.0939133838f, -0.908216357f, -0.263544858f, 0.238409922f},
    {0.193302587f, 0.374998033f, 0.149139866f, -0.514850676f, -0.731229544f},
    {0.0762276277f, 0.210153967f, 0.283727229f, 0.461329728f, 0.810369313f},
    {0.0586941503f, -0.425590843f, 0.824284256f, -0.366303802f, -0.0424786322f},
    {0.0233805124f, 0.131312713f, -0.757925808f, 0.637228131f, 0.041219756f},
    {0.0195804611f, 0.109970376f, 0.275087804f, -0.951881945f, 0.0759647712f},
    {0.0186170042f, 0.10455928f, 0.261552095f, 0.680564344f, -0.676123798f},
    {0.00612210715f, 0.034383785f, 0.0860100687f, 0.223800123f, 0.970204115f},
    {0.0586941503f, -0.425590843f, 0.824284256f, -0.366303802f, -0.0424786322f},
    {0.0f, 0.218994826f, -0.7907359f, 0.570076108f, 0.0423226953f},
    {0.0f, 0.0f, 0.522136629f, -0.852530181f, 0.023784386f},
    {0.0f, 0.0f, 0.0f, 0.904338717f, -0.426815569f},
    {0.0f, 0.0f, 0.0f, 0.0f, 1.0f}
};

/* Unit-norm constraint rows in jerk space (phase-B projection). */
static const qmpc_f32_real QMPC_F32_C_HAT[QMPC_F32_M][QMPC_F32_N] = {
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
#define QMPC_F32_N_U0_ROWS 4
static const unsigned char QMPC_F32_U0_ROWS[QMPC_F32_N_U0_ROWS] = {0, 5, 10, 15};

/* Row kind: 0 position, 1 velocity, 2 acceleration, 3 jerk (never relaxed). */
static const unsigned char QMPC_F32_ROW_KIND[QMPC_F32_M] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 3, 3, 3, 3, 3};

/* Phase-2 slack coefficient of each row: 1 / (rho_kind * ||C R^-1 row||). */
static const qmpc_f32_real QMPC_F32_SLACK_COEF[QMPC_F32_M] = {0.043533247f, 0.0113331042f, 0.0111643262f, 0.010460929f, 0.0100364303f, 0.0011608866f, 0.00109705457f, 0.000791420694f, 0.000546178489f, 0.000167519305f, 4.64354616e-06f, 1.84973283e-06f, 1.54909446e-06f, 1.47287119e-06f, 4.84346174e-07f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};

#endif
