"""Text of the C files the generator writes itself (the rest is copied from csrc/).

Every function returns C written with the template placeholders (``qmpc_p_``: the precision,
``qmpc_x_``: the instance, ``qmpc_``: the drop); ``emit.rename`` turns them into the drop's
names. Floating constants are printed round-trip exact: %.17g (double), %.9g + f (float).
"""
from __future__ import annotations

import zlib

import numpy as np

from . import exact

#: feasibility / linear-dependence tolerances in the unit-norm d-space, per real type
TOLERANCES = {"double": (1e-9, 1e-12), "float": (2e-5, 1e-6)}


def c_literal(value: float, real: str) -> str:
    """Full-precision literal: %.17g for double, %.9g + f for float (round-trip exact)."""
    if not np.isfinite(value):
        raise ValueError(f"a constant of the generated data is not finite ({value})")
    if real == "float":
        with np.errstate(over="ignore"):
            single = np.float32(value)
        if not np.isfinite(single):
            raise ValueError(f"a constant of the generated data ({float(value):g}) is beyond "
                             "the float range")
        text = f"{single:.9g}"
        if "e" not in text and "." not in text:
            text += ".0"
        return text + "f"
    text = f"{float(value):.17g}"
    if "e" not in text and "." not in text:
        text += ".0"
    return text


def config_header(real: str, horizon: int, dt: float) -> str:
    return f"""/* Build configuration of this precision: real type, horizon and step, fixed at codegen. */
#ifndef QMPC_P_CONFIG_H
#define QMPC_P_CONFIG_H

typedef {real} qmpc_p_real;

#define QMPC_P_N {horizon}                 /* prediction steps */
#define QMPC_P_DT {c_literal(dt, "double")}   /* control period and prediction step, s */

#endif
"""


def math_header(real: str) -> str:
    f = "f" if real == "float" else ""
    lit = "((float)(x))" if real == "float" else "(x)"
    eps = "FLT_EPSILON" if real == "float" else "DBL_EPSILON"
    return f"""/* Math of this precision for the library's own sources (private header). */
#ifndef QMPC_P_MATH_H
#define QMPC_P_MATH_H

#include <float.h>
#include <math.h>

#include "qmpc_p_config.h"

#define QMPC_P_LIT(x) {lit}
#define QMPC_P_SQRT(x) sqrt{f}(x)
#define QMPC_P_FABS(x) fabs{f}(x)
#define QMPC_P_SIN(x) sin{f}(x)
#define QMPC_P_COS(x) cos{f}(x)
#define QMPC_P_ATAN2(y, x) atan2{f}(y, x)
#define QMPC_P_FLOOR(x) floor{f}(x)
#define QMPC_P_FMOD(x, y) fmod{f}(x, y)
#define QMPC_P_ISFINITE(x) isfinite(x)
#define QMPC_P_ISNAN(x) isnan(x)
#define QMPC_P_INF ((qmpc_p_real)INFINITY)
#define QMPC_P_PI QMPC_P_LIT(3.14159265358979323846)
#define QMPC_P_EPS ((qmpc_p_real){eps})

#endif
"""


def _table(values, real: str, indent: str = "    ") -> str:
    """Nested C initializer of a 1-, 2- or 3-D array of reals."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1:
        return "{" + ", ".join(c_literal(v, real) for v in arr) + "}"
    inner = (",\n" + indent).join(_table(a, real, indent + "    ") for a in arr)
    return "{\n" + indent + inner + "}"


def _ints(values) -> str:
    return "{" + ", ".join(str(int(v)) for v in values) + "}"


def warm_tag(model, real: str) -> int:
    """32-bit tag of an instance's solver tables: a warm-start state written by an instance
    with other tables (another cost, precision, horizon or generation) carries another tag
    and is ignored. Never 0: a zeroed state is the empty one."""
    key = f"{real}:{model.horizon}:{model.dt!r}:{model.weights}:" + \
        ",".join(f"{v:.17g}" for v in model.G_hat.ravel())
    return zlib.crc32(key.encode()) | 1


#: The resolvable range of a precision: largest offsets, in units of what the jerk box moves
#: over one horizon T = N dt (j_max T^3/6 of position, j_max T^2/2 of velocity, j_max T of
#: acceleration), for which float32 still gets the applied jerk to a fraction of j_max: the
#: target distance |target - p0|, and how far p0, v0 and a0 lie outside their boxes. Beyond
#: them the d-space data are so much larger than the jerk box that its rounding decides the
#: answer (a float32 relaxed answer can brake away from the box). Calibrated for
#: float32 on the packaged costs (tests/test_resolvable_range.py: at the range, float32's
#: jerk[0] within 0.16 j_max of float64's and the same status; 4x inside the first seen
#: direction failure); the same relative resolution scales the float64 range by
#: eps32 / eps64 = 2^29.
RESOLVABLE_RANGE_F32 = {"target": 1.5e4, "position": 2e3, "velocity": 5e3, "acceleration": 1e4}


def resolvable_range(model, real: str) -> dict:
    """Per kind, the largest offset the instance accepts per unit of j_max (the data header's
    QMPC_X_RANGE_*): RESOLVABLE_RANGE_F32 times the reach per unit jerk of one horizon."""
    T = model.horizon * model.dt
    scale = 1.0 if real == "float" else float(np.finfo(np.float32).eps / np.finfo(np.float64).eps)
    reach = {"target": T ** 3 / 6, "position": T ** 3 / 6, "velocity": T ** 2 / 2,
             "acceleration": T}
    return {k: v * scale * reach[k] for k, v in RESOLVABLE_RANGE_F32.items()}


#: Horizons up to this use the warm fast path (Cholesky of the previous set's Gram matrix,
#: O(q^3)); longer ones re-form the previous set's QR factor instead, which costs about what
#: the changes it saves cost (measured at N = 20 and 40, docs/benchmark.md).
WARM_FAST_MAX_N = 10
#: Constraint rows up to which the Gram matrix of the rows is a table (N <= 12).
GRAM_MAX_ROWS = 48


def solver_choices(model, real: str) -> dict:
    """The algorithm choices the generator makes for one instance (data header and
    model.json), each with the quantity it is decided on."""
    n = model.horizon
    eps = float(np.finfo(np.float32 if real == "float" else np.float64).eps)
    tol_feas = TOLERANCES[real][0]
    ratio_max = float(model.ratio.max())
    # Rounding in d -> jerk cannot break a jerk-space row by the tolerance when
    # eps * cond(R) * max ||g_r|| / ||c_r|| (with a 1e3 margin) stays below it: then the
    # phase-B test is needed only when the last scan saw a row near its bound.
    rounding_safe = eps * model.condition_R * ratio_max * 1e3 < tol_feas
    # The scan by simulation (w = R^-1 x, then the triple integrator from rest: O(N^2/2 + N)
    # instead of the dense table's O(4 N^2)) adds the rounding of sum |C| |R^-1| relative to
    # |C R^-1| per row; it is used from N = 10 where that amplification stays within a few
    # times the dense scan's own (~N).
    amp = model.scan_amplification
    structured = n >= 10 and amp <= 4.0 * n
    return {"rounding_safe": bool(rounding_safe), "ratio_max": ratio_max,
            "structured_scan": bool(structured), "scan_amplification": amp,
            "warm_fast_path": n <= WARM_FAST_MAX_N, "gram_table": 4 * n <= GRAM_MAX_ROWS,
            "unroll": n + 3 if n + 3 <= 16 else 4}


def data_header(model, real: str, max_iter: int, sz_w: int, n_param: int) -> str:
    """Constant data of one instance's solver (model.solver_tables), its tolerances and the
    algorithm choices of solver_choices()."""
    n, m = model.horizon, 4 * model.horizon
    t = model.solver_tables()
    T = lambda v: _table(v, real)  # noqa: E731
    L = lambda v: c_literal(v, real)  # noqa: E731
    tol_feas, tol_dep = TOLERANCES[real]
    ch = solver_choices(model, real)
    rng = resolvable_range(model, real)
    nb = m // 4
    blk = t["g"].reshape(nb, 4, n).transpose(0, 2, 1)          # [block][column][lane]
    # Inputs below this bound cannot overflow any bound the tables compute (each bound is a
    # sum of four products of a coefficient and an input of at most this size).
    coef = t["s"] + np.abs(t["alpha"]) + np.abs(t["beta"]) + np.abs(t["gamma"])
    real_max = float(np.finfo(np.float32 if real == "float" else np.float64).max)
    safe = real_max / (16.0 * float(coef.max()))
    c_norm = t["c_norm"]
    cb = t["c_hat"]                     # jerk-space rows, model order: p_i, v_i, a_i use u_0..u_{i-1}
    cb_k0 = [int(np.flatnonzero(row)[0]) for row in cb]
    cb_k1 = [int(np.flatnonzero(row)[-1]) for row in cb]
    w = model.weights
    dt = model.dt
    gram = ("static const qmpc_p_real QMPC_X_GRAM[QMPC_X_M][QMPC_X_M] = "
            + T(exact.gram(t["g"])) + ";") if ch["gram_table"] else ""
    return f"""/* Constant data of this instance's solver (private): model.solver_tables() of
 * codegen/model.py, the tolerances and the algorithm choices of codegen/ctext.py. */
#ifndef QMPC_X_AXIS_DATA_H
#define QMPC_X_AXIS_DATA_H

#include "qmpc_p_math.h"

#define QMPC_X_REAL_IS_FLOAT {1 if real == "float" else 0}
#define QMPC_X_M {m}                 /* constraint rows (scan order: v, a, j, p by step) */
#define QMPC_X_NS 3                  /* phase-2 slacks: position, velocity, acceleration */
#define QMPC_X_NB {nb}                /* blocks of 4 scan rows */
#define QMPC_X_NB_FREE_POS {-(-3 * n // 4)}       /* blocks holding every v, a and j row */
#define QMPC_X_NPARAM {n_param}             /* parameter vector of the CasADi maps */
#define QMPC_X_MAPS_SZ_W {max(sz_w, 1)}
#define QMPC_X_MAX_ITER {max_iter}
#define QMPC_X_W_POSITION {c_literal(w.position, "double")}
#define QMPC_X_W_VELOCITY {c_literal(w.velocity, "double")}
#define QMPC_X_W_ACCELERATION {c_literal(w.acceleration, "double")}
#define QMPC_X_W_JERK {c_literal(w.jerk, "double")}
#define QMPC_X_TOL_FEAS {L(tol_feas)}
#define QMPC_X_TOL_DEP {L(tol_dep)}
#define QMPC_X_WARM_TAG {warm_tag(model, real)}u
/* 1 if rounding in d -> jerk cannot break a jerk-space row by the tolerance; then phase B
 * can only be needed when the last scan saw a row within TOL_FEAS / RATIO_MAX of its bound. */
#define QMPC_X_ROUNDING_SAFE {1 if ch["rounding_safe"] else 0}
#define QMPC_X_RATIO_MAX {L(ch["ratio_max"])}
/* Scan by simulation (1) or by the dense table (0); rounding amplification
 * {ch["scan_amplification"]:.3g} at horizon {n}. */
#define QMPC_X_STRUCTURED_SCAN {1 if ch["structured_scan"] else 0}
#define QMPC_X_DT1 {L(dt)}
#define QMPC_X_DT2H {L(dt * dt / 2)}
#define QMPC_X_DT3S {L(dt ** 3 / 6)}
#define QMPC_X_SAFE_INPUT {L(safe)}
/* Resolvable range (codegen/ctext.py resolvable_range): offsets beyond RANGE_* x j_max are
 * refused (target distance, and p0, v0, a0 outside their boxes). */
#define QMPC_X_RANGE_TARGET {L(rng["target"])}
#define QMPC_X_RANGE_POSITION {L(rng["position"])}
#define QMPC_X_RANGE_VELOCITY {L(rng["velocity"])}
#define QMPC_X_RANGE_ACCELERATION {L(rng["acceleration"])}
#define QMPC_X_RANGE_TARGET_PER_J {c_literal(rng["target"], "double")}
#define QMPC_X_RANGE_POSITION_PER_J {c_literal(rng["position"], "double")}
#define QMPC_X_RANGE_VELOCITY_PER_J {c_literal(rng["velocity"], "double")}
#define QMPC_X_RANGE_ACCELERATION_PER_J {c_literal(rng["acceleration"], "double")}
/* Warm start by the Cholesky factor of the previous set's Gram matrix (short horizons). */
#define QMPC_X_WARM_FAST {1 if ch["warm_fast_path"] else 0}
#define QMPC_X_HAVE_GRAM {1 if ch["gram_table"] else 0}
/* Cholesky pivot below which the fast path hands over to the QR factor (ill-conditioned). */
#define QMPC_X_PIVOT_MIN {L(1e-6 if real == "double" else 1e-3)}
/* Gram-Schmidt repeats its pass when |z|^2 * REORTH <= |n|^2 (double keeps orthogonality to
 * ~100 eps with one pass down to |z| = |n| / 100; float needs the classic 1/sqrt(2)). */
#define QMPC_X_REORTH {L(1e4 if real == "double" else 2.0)}

/* Loops over the generation-time sizes (N, N + 3) are unrolled
 * {"completely" if ch["unroll"] == n + 3 else "by 4"}. */
#if defined(__GNUC__)
#define QMPC_X_UNROLL _Pragma("GCC unroll {ch["unroll"]}")
#else
#define QMPC_X_UNROLL
#endif

/* Constraint-table layout, per target. Where the target has SIMD registers (x86-64, NEON)
 * the scan reads the rows in blocks of 4, column-interleaved, a few vector multiply-adds per
 * block; elsewhere (Cortex-M4F) one row per dot product with the iterate in registers. Both
 * start every row at its block's first nonzero column and add the columns in the same order,
 * so the two layouts compute bit-identical row values. */
#ifndef QMPC_X_ROW_LAYOUT
#if defined(__SSE2__) || defined(_M_X64) || defined(__ARM_NEON) || defined(__aarch64__)
#define QMPC_X_ROW_LAYOUT 0
#else
#define QMPC_X_ROW_LAYOUT 1
#endif
#endif

/* Unit-norm constraint normals in d-coordinates, scan order: one row per constraint (the
 * per-constraint work everywhere, the scan without SIMD) and, with SIMD, the same values in
 * blocks of 4 rows, column-interleaved (the scan). */
static const qmpc_p_real QMPC_X_G_ROW[QMPC_X_M][QMPC_P_N] = {T(t["g"])};
#if !QMPC_X_ROW_LAYOUT
static const qmpc_p_real QMPC_X_G_BLK[QMPC_X_NB][QMPC_P_N][4] = {T(blk)};
#endif
/* First column with a nonzero entry in each block (the structural zeros of R^-1 in the jerk
 * rows before it are skipped). */
static const unsigned char QMPC_X_G_K0[QMPC_X_NB] = {_ints(t["k0"])};
#define QMPC_X_G_K0_MAX {int(max(t["k0"]))}     /* 0: every block starts at column 0 */

/* Gram matrix of the rows, GRAM[r][c] = g_r . g_c (scan order): the warm fast path. */
{gram}

/* Row kind (0 position, 1 velocity, 2 acceleration, 3 jerk), scan order. */
static const unsigned char QMPC_X_KIND[QMPC_X_M] = {_ints(t["kind"])};
/* Model row (p_1..p_N, v_1..v_N, a_1..a_N, j_0..j_N-1) of each scan row. */
static const unsigned char QMPC_X_ORDER[QMPC_X_M] = {_ints(t["order"])};

/* d-space bounds, affine in the inputs: lo = S * limit_lo + (ALPHA v0 + BETA a0) +
 * GAMMA (target - p0), hi the same with limit_hi (limit by kind: p_min - p0 / p_max - p0,
 * -+v_max, a_min / a_max, -+j_max). */
static const qmpc_p_real QMPC_X_BND_S[QMPC_X_M] = {T(t["s"])};
static const qmpc_p_real QMPC_X_BND_ALPHA[QMPC_X_M] = {T(t["alpha"])};
static const qmpc_p_real QMPC_X_BND_BETA[QMPC_X_M] = {T(t["beta"])};
static const qmpc_p_real QMPC_X_BND_GAMMA[QMPC_X_M] = {T(t["gamma"])};

/* Phase-2 slack coefficient of each scan row: 1 / (rho_kind * ||C R^-1 row||); 0 for jerk. */
static const qmpc_p_real QMPC_X_SLACK_COEF[QMPC_X_M] = {T(t["slack"])};

/* Jerk from d: u = RINV d + (JV v0 + JA a0) + JT (target - p0); RINV is upper triangular. */
static const qmpc_p_real QMPC_X_RINV[QMPC_P_N][QMPC_P_N] = {T(t["rinv"])};
static const qmpc_p_real QMPC_X_JV[QMPC_P_N] = {T(t["jv"])};
static const qmpc_p_real QMPC_X_JA[QMPC_P_N] = {T(t["ja"])};
static const qmpc_p_real QMPC_X_JT[QMPC_P_N] = {T(t["jt"])};

/* The rows that involve j_0 alone (p_1, v_1, a_1, j_0): in jerk space each bounds u_0 by
 * SCALE * limit + (V v0 + A a0), so an empty intersection proves infeasibility at once. */
#define QMPC_X_N_U0 {len(t["u0_rows"])}
static const unsigned char QMPC_X_U0_KIND[QMPC_X_N_U0] = {_ints(t["u0_kind"])};
static const qmpc_p_real QMPC_X_U0_SCALE[QMPC_X_N_U0] = {T(t["u0_scale"])};
static const qmpc_p_real QMPC_X_U0_V[QMPC_X_N_U0] = {T(t["u0_v"])};
static const qmpc_p_real QMPC_X_U0_A[QMPC_X_N_U0] = {T(t["u0_a"])};

/* Phase-B test in physical units on the predicted trajectory: TOL_FEAS * ||jerk-space row||
 * for p_i, v_i, a_i (the jerk rows have norm 1). */
static const qmpc_p_real QMPC_X_TOLB_P[QMPC_P_N] = {T(tol_feas * c_norm[:n])};
static const qmpc_p_real QMPC_X_TOLB_V[QMPC_P_N] = {T(tol_feas * c_norm[n:2 * n])};
static const qmpc_p_real QMPC_X_TOLB_A[QMPC_P_N] = {T(tol_feas * c_norm[2 * n:3 * n])};

/* Unit-norm constraint rows in jerk space, model order (phase-B projection), and the range
 * of columns each row depends on (lower-triangular structure). */
static const qmpc_p_real QMPC_X_C_HAT[QMPC_X_M][QMPC_P_N] = {T(cb)};
static const unsigned char QMPC_X_CB_K0[QMPC_X_M] = {_ints(cb_k0)};
static const unsigned char QMPC_X_CB_K1[QMPC_X_M] = {_ints(cb_k1)};
/* 1 / ||jerk-space row|| (model order) and 1 / rho per slack kind: phase B after phase 2
 * widens row r by (sigma_kind / rho_kind) / ||c_r||, the physical violation its slack pays. */
static const qmpc_p_real QMPC_X_CB_INV_NORM[QMPC_X_M] = {T(1.0 / c_norm)};
static const qmpc_p_real QMPC_X_INV_RHO[QMPC_X_NS] = {T(1.0 / np.array([model.slack.position, model.slack.velocity, model.slack.acceleration]))};

#endif
"""


def flight_defaults_header(defaults, leads: dict[str, float]) -> str:
    """Defaults of this instance's flight_config_default() (private): the drop's settings and
    the leads designed for this cost (codegen/loop_model.py)."""
    rows = [(k, v) for k, v in defaults.__dict__.items()] + list(leads.items())
    lines = []
    for key, value in rows:
        text = str(int(value)) if key == "yaw_mode" else c_literal(value, "double")
        lines.append(f"#define QMPC_X_DEFAULT_{key.upper()} {text}")
    body = "\n".join(lines)
    return f"""/* Defaults of this instance's flight step (docs/flight.md): spec.FlightDefaults at this dt
 * and the damping / feed-forward leads designed for this cost by loop_model.py (private). */
#ifndef QMPC_X_FLIGHT_DEFAULTS_H
#define QMPC_X_FLIGHT_DEFAULTS_H

{body}

#endif
"""


MAP_FUNCTIONS = ("qp_bounds", "jerk_bounds", "jerk_from_d", "predict")


def maps_header() -> str:
    protos = "\n".join(f"int qmpc_x_{f}(const qmpc_p_real **arg, qmpc_p_real **res, int *iw, "
                       f"qmpc_p_real *w, int mem);" for f in MAP_FUNCTIONS)
    return f"""/* The CasADi-generated maps of this instance (qmpc_x_maps.c), for the solver (private). */
#ifndef QMPC_X_MAPS_H
#define QMPC_X_MAPS_H

#include "qmpc_p_config.h"

{protos}

#endif
"""


def instance_umbrella(inst) -> str:
    """Final names (not renamed): one header per instance."""
    d, n = inst.drop, inst.name
    w = ", ".join(f"{k} {v:g}" for k, v in inst.weights.as_dict().items())
    return f"""/* Instance {n}: {inst.real}, cost weights {w}. */
#ifndef {n.upper()}_H
#define {n.upper()}_H

#include "{d}_status.h"
#include "{d}_version.h"
#include "{d}_{inst.precision}_vehicle.h"
#include "{n}_axis.h"
#include "{n}_flight.h"

#endif
"""


def drop_umbrella(spec, instances) -> str:
    """{name}.h, final names (not renamed): every instance, each precision behind
    {NAME}_WITH_<P>. The build files set it to 0 for a precision they do not compile, so using
    one is a compile error, not a link error."""
    d, D = spec.name, spec.name.upper()
    blocks = []
    for tag in sorted({i.precision for i in instances}):
        incs = "\n".join(f'#include "{i.name}.h"' for i in instances if i.precision == tag)
        flag = f"{D}_WITH_{tag.upper()}"
        blocks.append(f"#ifndef {flag}\n#define {flag} 1\n#endif\n#if {flag}\n{incs}\n#endif")
    body = "\n\n".join(blocks)
    names = ", ".join(i.name for i in instances)
    return f"""/* quadmpc drop "{d}": include this one header. Instances: {names}. */
#ifndef {D}_H
#define {D}_H

#include "{d}_status.h"
#include "{d}_version.h"

{body}

#endif
"""


def version_header(version: str, content_hash: str) -> str:
    return f"""/* Version of the generator and hash of this drop's content (model.json has both). */
#ifndef QMPC_VERSION_H
#define QMPC_VERSION_H

#define QMPC_VERSION_STRING "{version}"
#define QMPC_CONTENT_HASH "{content_hash}"   /* sha256 of every other file of the drop */

extern const char qmpc_version_string[];   /* the macros as data, for bindings */
extern const char qmpc_content_hash[];

#endif
"""


def version_source() -> str:
    return """/* The version macros as data (bindings read these, never a copy). */
#include "qmpc_version.h"

const char qmpc_version_string[] = QMPC_VERSION_STRING;
const char qmpc_content_hash[] = QMPC_CONTENT_HASH;
"""
