"""Write the C drop in generated/ from the CasADi model (codegen/model.py) and the templates.

Output is deterministic (byte-for-byte for the same options and CasADi version) so CI can
regenerate and `git diff --exit-code generated/`.
"""
from __future__ import annotations

import json
import shutil
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import casadi as ca
import numpy as np

from .model import N_PARAM, PARAM_NAMES, AxisModel, Weights

TEMPLATES = Path(__file__).resolve().parent / "templates"
BANNER = ("/* generated — do not edit. Written by `make codegen` (python -m codegen) from\n"
          " * codegen/model.py and codegen/templates/; edit those and regenerate. */\n")

UNUSED_PRAGMA = ("#if defined(__GNUC__)\n#pragma GCC diagnostic ignored \"-Wunused-parameter\"\n"
                 "#endif\n")


@dataclass(frozen=True)
class Instance:
    tag: str          # "f64" -> symbols qmpc_f64_*
    real: str         # C type
    cost: str         # "report": the report's cost; "smooth": plus the flight jerk weight

    @property
    def prefix(self) -> str:
        return f"qmpc_{self.tag}_"


# The report's cost in both precisions, and a "smooth" variant with a small jerk weight: at a
# velocity bound the report's cost is flat in jerk and its optimum alternates the acceleration
# sign every step (a_{i+1} = -a_i keeps v_i = v_max at every sample), which in closed loop is
# a period-2 chatter of the thrust axis. The smooth instances are what the flight step uses
# by default; see README "Closed loop".
INSTANCES = (Instance("f64", "double", "report"), Instance("f32", "float", "report"),
             Instance("s64", "double", "smooth"), Instance("s32", "float", "smooth"))

# Template files whose qmpc_x_ prefix is renamed per instance.
INSTANCE_TEMPLATES = ("qmpc_x_axis.h", "qmpc_x_axis.c", "qmpc_x_guidance.h", "qmpc_x_guidance.c",
                      "qmpc_x_flight.h", "qmpc_x_flight.c")
COMMON_TEMPLATES = ("qmpc_status.h", "qmpc_status.c")

# Feasibility / linear-dependence tolerances in the unit-norm d-space, per precision.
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


def rename(text: str, inst: Instance) -> str:
    return text.replace("qmpc_x_", inst.prefix).replace("QMPC_X_", inst.prefix.upper())


def config_header(model: AxisModel, inst: Instance) -> str:
    f = "f" if inst.real == "float" else ""
    lit = "((float)(x))" if inst.real == "float" else "(x)"
    guard = f"{inst.prefix.upper()}CONFIG_H"
    return f"""{BANNER}/* Build configuration of the {inst.tag} instance: real type and horizon fixed at codegen. */
#ifndef {guard}
#define {guard}

#include <math.h>

typedef {inst.real} qmpc_x_real;

#define QMPC_X_N {model.horizon}
#define QMPC_X_DT {c_literal(model.dt, "double")}   /* s; QMPC_X_LIT(QMPC_X_DT) in real math */
#define QMPC_X_NPARAM {N_PARAM}
#define QMPC_X_LIT(x) {lit}
#define QMPC_X_SQRT(x) sqrt{f}(x)
#define QMPC_X_FABS(x) fabs{f}(x)
#define QMPC_X_SIN(x) sin{f}(x)
#define QMPC_X_COS(x) cos{f}(x)
#define QMPC_X_ATAN2(y, x) atan2{f}(y, x)
#define QMPC_X_FLOOR(x) floor{f}(x)
#define QMPC_X_FMOD(x, y) fmod{f}(x, y)
#define QMPC_X_ISFINITE(x) isfinite(x)
#define QMPC_X_ISNAN(x) isnan(x)
#define QMPC_X_INF ((qmpc_x_real)INFINITY)
#define QMPC_X_PI QMPC_X_LIT(3.14159265358979323846)

#endif
"""


def data_header(model: AxisModel, inst: Instance, max_iter: int, sz_w: int) -> str:
    n, m = model.horizon, 4 * model.horizon
    L = lambda v: c_literal(v, inst.real)  # noqa: E731
    tol_feas, tol_dep = TOLERANCES[inst.real]
    g_rows = ",\n".join("    {" + ", ".join(L(v) for v in row) + "}" for row in model.G_hat)
    gt_rows = ",\n".join("    {" + ", ".join(L(v) for v in row) + "}" for row in model.G_hat.T)
    ct_rows = ",\n".join("    {" + ", ".join(L(v) for v in row) + "}" for row in model.C_hat.T)
    c_rows = ",\n".join("    {" + ", ".join(L(v) for v in row) + "}" for row in model.C_hat)
    u0_rows = [r for r in range(m) if np.allclose(model.C_hat[r], np.eye(n)[0], rtol=0, atol=0)]
    kinds = ", ".join(str(min(r // n, 3)) for r in range(m))
    w = model.weights
    return f"""{BANNER}/* Constant data of the {inst.tag} solver, derived from the CasADi model (private header). */
#ifndef QMPC_X_AXIS_DATA_H
#define QMPC_X_AXIS_DATA_H

#include "qmpc_x_config.h"

#define QMPC_X_M {m}                 /* constraint rows: p, v, a at steps 1..N; j at 0..N-1 */
#define QMPC_X_NS 3                  /* phase-2 slacks: position, velocity, acceleration */
#define QMPC_X_MAX_ITER {max_iter}
#define QMPC_X_W_POSITION {c_literal(w.position, "double")}
#define QMPC_X_W_VELOCITY {c_literal(w.velocity, "double")}
#define QMPC_X_W_ACCELERATION {c_literal(w.acceleration, "double")}
#define QMPC_X_W_JERK {c_literal(w.jerk, "double")}
#define QMPC_X_TOL_FEAS {L(tol_feas)}
#define QMPC_X_TOL_DEP {L(tol_dep)}
#define QMPC_X_MAPS_SZ_W {max(sz_w, 1)}

/* Unit-norm constraint normals in d-coordinates. */
static const qmpc_x_real QMPC_X_G_HAT[QMPC_X_M][QMPC_X_N] = {{
{g_rows}
}};

/* The same rows transposed (column k = coefficient of d_k in every row): the violation scan
 * runs over rows in its inner loop, which compilers vectorize. */
static const qmpc_x_real QMPC_X_G_HAT_T[QMPC_X_N][QMPC_X_M] = {{
{gt_rows}
}};

/* The jerk-space rows below, transposed (phase-B scan). */
static const qmpc_x_real QMPC_X_C_HAT_T[QMPC_X_N][QMPC_X_M] = {{
{ct_rows}
}};

/* Unit-norm constraint rows in jerk space (phase-B projection). */
static const qmpc_x_real QMPC_X_C_HAT[QMPC_X_M][QMPC_X_N] = {{
{c_rows}
}};

/* Rows that depend on the first jerk alone (step-1 p, v, a and j_0): their jerk-space rows
 * are +e_0, so their bounds intersect to an interval for j_0 and an empty one proves the
 * problem infeasible before any iteration. */
#define QMPC_X_N_U0_ROWS {len(u0_rows)}
static const unsigned char QMPC_X_U0_ROWS[QMPC_X_N_U0_ROWS] = {{{", ".join(map(str, u0_rows))}}};

/* Row kind: 0 position, 1 velocity, 2 acceleration, 3 jerk (never relaxed). */
static const unsigned char QMPC_X_ROW_KIND[QMPC_X_M] = {{{kinds}}};

/* Phase-2 slack coefficient of each row: 1 / (rho_kind * ||C R^-1 row||). */
static const qmpc_x_real QMPC_X_SLACK_COEF[QMPC_X_M] = {{{", ".join(L(v) for v in model.slack_coef)}}};

#endif
"""


def casadi_maps(model: AxisModel, inst: Instance, out_dir: Path) -> int:
    """Let CasADi write the parameter -> QP maps; returns the largest work-array size."""
    name = f"{inst.prefix}maps"
    functions = model.casadi_functions(inst.prefix)
    cg = ca.CodeGenerator(name, {"casadi_real": inst.real, "casadi_int": "int",
                                 "with_header": True, "with_export": False, "verbose": False})
    for f in functions:
        cg.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + "/")
        for ext in (".c", ".h"):
            text = (Path(tmp) / (name + ext)).read_text()
            if ext == ".c":  # CasADi's generic signature leaves work arguments unused
                text = UNUSED_PRAGMA + text
            (out_dir / (name + ext)).write_text(BANNER + text)
    return max(int(f.sz_w()) for f in functions)


def umbrella_header() -> str:
    includes = "\n".join(f'#include "{inst.prefix}{part}.h"' for inst in INSTANCES
                         for part in ("axis", "guidance", "flight")
                         if (TEMPLATES / f"qmpc_x_{part}.h").exists())
    return f"""{BANNER}/* quadmpc public API: include this one header. */
#ifndef QMPC_H
#define QMPC_H

#include "qmpc_status.h"
{includes}

#endif
"""


# float32 cannot resolve the report's pure position cost (cond 1.6e9 in jerk): it gets the
# smallest jerk weight that passed the float32 agreement test (see docs/numerics.md).
F32_JERK_REGULARIZATION = 1e-9


SMOOTH_JERK_WEIGHT = 1e-4
# Cap on active-set changes per solve. The dense search of docs/worst-case.md (1e6 samples of
# the supported box + local search, `make worst-case`) found at most 64 (f64), 76 (f32),
# 53 (s64), 60 (s32); the cap leaves ~30 % above the worst seen.
MAX_ITER = 100


def instance_weights(weights: Weights, inst: Instance, f32_jerk: float,
                     smooth_jerk: float = SMOOTH_JERK_WEIGHT) -> Weights:
    if inst.cost == "smooth":
        weights = replace(weights, jerk=max(weights.jerk, smooth_jerk))
    if inst.real == "float":
        weights = replace(weights, jerk=max(weights.jerk, f32_jerk))
    return weights


def generate(out_dir: Path, horizon: int = 5, dt: float = 0.08, max_iter: int = MAX_ITER,
             weights: Weights | None = None,
             f32_jerk_regularization: float = F32_JERK_REGULARIZATION,
             smooth_jerk_weight: float = SMOOTH_JERK_WEIGHT) -> list[Path]:
    weights = weights or Weights()
    models = {inst.tag: AxisModel(horizon=horizon, dt=dt,
                                  weights=instance_weights(weights, inst, f32_jerk_regularization,
                                                           smooth_jerk_weight))
              for inst in INSTANCES}
    out_dir.mkdir(parents=True, exist_ok=True)
    for old in out_dir.glob("*"):
        if old.is_file():
            old.unlink()
    for name in COMMON_TEMPLATES:
        (out_dir / name).write_text(BANNER + (TEMPLATES / name).read_text())
    for inst in INSTANCES:
        model = models[inst.tag]
        sz_w = casadi_maps(model, inst, out_dir)
        (out_dir / f"{inst.prefix}config.h").write_text(rename(config_header(model, inst), inst))
        (out_dir / f"{inst.prefix}axis_data.h").write_text(
            rename(data_header(model, inst, max_iter, sz_w), inst))
        for name in INSTANCE_TEMPLATES:
            src = TEMPLATES / name
            if src.exists():
                target = out_dir / rename(name, inst)
                target.write_text(rename(BANNER + src.read_text(), inst))
    (out_dir / "qmpc.h").write_text(umbrella_header())
    meta = {"max_iter": max_iter, "param_names": list(PARAM_NAMES),
            "instances": {i.tag: dict(models[i.tag].metadata(), real=i.real, cost=i.cost)
                          for i in INSTANCES},
            "casadi_version": ca.__version__}
    (out_dir / "qmpc_model.json").write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
    return sorted(out_dir.iterdir())


def copy_build_files(out_dir: Path) -> None:
    """Firmware build snippets (Makefile fragment, CMake) that travel with generated/."""
    for name in ("qmpc.mk", "CMakeLists.txt"):
        src = TEMPLATES / name
        if src.exists():
            shutil.copyfile(src, out_dir / name)
