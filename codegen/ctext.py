"""Text of the C files the generator writes itself (the rest is copied from csrc/).

Every function returns C written with the template placeholders (``qmpc_p_``: the precision,
``qmpc_x_``: the instance, ``qmpc_``: the drop); ``emit.rename`` turns them into the drop's
names. Floating constants are printed round-trip exact: %.17g (double), %.9g + f (float).
"""
from __future__ import annotations

import numpy as np

#: feasibility / linear-dependence tolerances in the unit-norm d-space, per real type
TOLERANCES = {"double": (1e-9, 1e-12), "float": (2e-5, 1e-6)}


def c_literal(value: float, real: str) -> str:
    """Full-precision literal: %.17g for double, %.9g + f for float (round-trip exact)."""
    if not np.isfinite(value):
        raise ValueError(f"non-finite constant {value} in generated data")
    if real == "float":
        text = f"{np.float32(value):.9g}"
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


def _table(rows, L) -> str:
    return ",\n".join("    {" + ", ".join(L(v) for v in row) + "}" for row in rows)


def data_header(model, real: str, max_iter: int, sz_w: int, n_param: int) -> str:
    """Constant data of one instance's solver, derived from the CasADi model."""
    n, m = model.horizon, 4 * model.horizon
    L = lambda v: c_literal(v, real)  # noqa: E731
    tol_feas, tol_dep = TOLERANCES[real]
    u0_rows = [r for r in range(m) if np.allclose(model.C_hat[r], np.eye(n)[0], rtol=0, atol=0)]
    kinds = ", ".join(str(min(r // n, 3)) for r in range(m))
    w = model.weights
    return f"""/* Constant data of this instance's solver, derived from the CasADi model (private). */
#ifndef QMPC_X_AXIS_DATA_H
#define QMPC_X_AXIS_DATA_H

#include "qmpc_p_math.h"

#define QMPC_X_M {m}                 /* constraint rows: p, v, a at steps 1..N; j at 0..N-1 */
#define QMPC_X_NS 3                  /* phase-2 slacks: position, velocity, acceleration */
#define QMPC_X_NPARAM {n_param}             /* parameter vector of the CasADi maps */
#define QMPC_X_MAX_ITER {max_iter}
#define QMPC_X_W_POSITION {c_literal(w.position, "double")}
#define QMPC_X_W_VELOCITY {c_literal(w.velocity, "double")}
#define QMPC_X_W_ACCELERATION {c_literal(w.acceleration, "double")}
#define QMPC_X_W_JERK {c_literal(w.jerk, "double")}
#define QMPC_X_TOL_FEAS {L(tol_feas)}
#define QMPC_X_TOL_DEP {L(tol_dep)}
#define QMPC_X_MAPS_SZ_W {max(sz_w, 1)}

/* Unit-norm constraint normals in d-coordinates. */
static const qmpc_p_real QMPC_X_G_HAT[QMPC_X_M][QMPC_P_N] = {{
{_table(model.G_hat, L)}
}};

/* The same rows transposed (column k = coefficient of d_k in every row): the violation scan
 * runs over rows in its inner loop, which compilers vectorize. */
static const qmpc_p_real QMPC_X_G_HAT_T[QMPC_P_N][QMPC_X_M] = {{
{_table(model.G_hat.T, L)}
}};

/* The jerk-space rows below, transposed (phase-B scan). */
static const qmpc_p_real QMPC_X_C_HAT_T[QMPC_P_N][QMPC_X_M] = {{
{_table(model.C_hat.T, L)}
}};

/* Unit-norm constraint rows in jerk space (phase-B projection). */
static const qmpc_p_real QMPC_X_C_HAT[QMPC_X_M][QMPC_P_N] = {{
{_table(model.C_hat, L)}
}};

/* Rows that depend on the first jerk alone (step-1 p, v, a and j_0): their jerk-space rows
 * are +e_0, so their bounds intersect to an interval for j_0 and an empty one proves the
 * problem infeasible before any iteration. */
#define QMPC_X_N_U0_ROWS {len(u0_rows)}
static const unsigned char QMPC_X_U0_ROWS[QMPC_X_N_U0_ROWS] = {{{", ".join(map(str, u0_rows))}}};

/* Row kind: 0 position, 1 velocity, 2 acceleration, 3 jerk (never relaxed). */
static const unsigned char QMPC_X_ROW_KIND[QMPC_X_M] = {{{kinds}}};

/* Phase-2 slack coefficient of each row: 1 / (rho_kind * ||C R^-1 row||). */
static const qmpc_p_real QMPC_X_SLACK_COEF[QMPC_X_M] = {{{", ".join(L(v) for v in model.slack_coef)}}};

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
