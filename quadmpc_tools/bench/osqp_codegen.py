"""OSQP's own generated C (``OSQP.codegen``, embedded mode 2) as a reference solver: the
generated code is compiled with gcc and timed in C by a small driver written next to it.

The driver reads a vector file (uint32 M, rows, N; then per problem float64 l[rows],
u[rows]) and writes M*N float64 x, M int32 status, M int32 iterations, M float64 ns.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from .harness import CFLAGS
from .problems import ProblemSet
from ..reference import Reference, osqp_bounds, osqp_problem, osqp_settings
from quadmpc.arguments import read_bounded

_OSQP_DRIVER = r"""
/* written by quadmpc_tools/bench/osqp_codegen.py: times the OSQP-generated embedded solver on a vector file */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include <time.h>
#include "osqp.h"
#include "PREFIXworkspace.h"
static int64_t now_ns(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec; }
int main(int argc, char **argv) {
    FILE *f = fopen(argv[1], "rb"), *g;
    uint32_t hdr[3]; double *l, *u, *out; int32_t *st, *it; double *ns; uint32_t i, k;
    if (!f || fread(hdr, 4, 3, f) != 3) return 2;
    l = malloc(8 * hdr[1]); u = malloc(8 * hdr[1]);
    out = malloc(8 * (size_t)hdr[0] * hdr[2]); st = malloc(4 * hdr[0]); it = malloc(4 * hdr[0]);
    ns = malloc(8 * hdr[0]);
    for (i = 0; i < hdr[0]; ++i) {
        int64_t t0, t1;
        if (fread(l, 8, hdr[1], f) != hdr[1] || fread(u, 8, hdr[1], f) != hdr[1]) return 3;
        t0 = now_ns();
        osqp_update_data_vec(&PREFIXsolver, NULL, l, u);
        osqp_solve(&PREFIXsolver);
        t1 = now_ns();
        ns[i] = (double)(t1 - t0);
        st[i] = (int32_t)PREFIXsolver.info->status_val; it[i] = (int32_t)PREFIXsolver.info->iter;
        for (k = 0; k < hdr[2]; ++k) out[(size_t)i * hdr[2] + k] = PREFIXsolver.solution->x[k];
    }
    g = fopen(argv[2], "wb");
    fwrite(out, 8, (size_t)hdr[0] * hdr[2], g); fwrite(st, 4, hdr[0], g); fwrite(it, 4, hdr[0], g);
    fwrite(ns, 8, hdr[0], g); fclose(g); fclose(f);
    return 0;
}
"""


def osqp_codegen(cond: Reference, probs: ProblemSet, work: Path, tight: bool):
    """OSQP 1.x `codegen` (embedded mode 2, 'matrices'), compiled with gcc -O2 and timed in C.

    Returns (jerk, ok, times, statuses, info) or raises RuntimeError with the reason."""
    import osqp
    n = cond.n
    name = "tight" if tight else "default"
    folder = work / f"osqp_codegen_{name}"
    shutil.rmtree(folder, ignore_errors=True)
    P, q, A = osqp_problem(cond)
    lo, hi = osqp_bounds(cond, probs.state[0], probs.target[0], probs.limits[0], clip=True)
    solver = osqp.OSQP()
    settings = osqp_settings(tight)
    solver.setup(P, q, A, lo, hi, **settings)
    prefix = "qb_"
    solver.codegen(str(folder), parameters="matrices", extension_name=None, prefix=prefix,
                   force_rewrite=True)
    (folder / "bench_driver.c").write_text(_OSQP_DRIVER.replace("PREFIX", prefix))
    srcs = [str(p) for p in sorted((folder / "src").glob("*.c"))]
    srcs += [str(folder / f"{prefix}workspace.c"), str(folder / "bench_driver.c")]
    exe = folder / "osqp_bench"
    cmd = ["gcc", *CFLAGS, f"-I{folder}", f"-I{folder / 'inc' / 'public'}",
           f"-I{folder / 'inc' / 'private'}", *srcs, "-lm", "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"gcc failed on the OSQP generated code: {proc.stderr[-2000:]}")
    m = len(probs)
    mrows = A.shape[0]
    vec = work / f"osqp_codegen_{name}_vectors.bin"
    with open(vec, "wb") as fh:
        fh.write(np.array([m, mrows, n], dtype="<u4").tobytes())
        for i in range(m):
            lo, hi = osqp_bounds(cond, probs.state[i], probs.target[i], probs.limits[i], clip=True)
            fh.write(lo.astype("<f8").tobytes())
            fh.write(hi.astype("<f8").tobytes())
    outp = work / f"osqp_codegen_{name}_out.bin"
    subprocess.run([str(exe), str(vec), str(outp)], check=True, capture_output=True)
    raw = read_bounded(outp)
    x = np.frombuffer(raw, "<f8", m * n, 0).reshape(m, n).copy()
    off = 8 * m * n
    st = np.frombuffer(raw, "<i4", m, off).astype(int)
    it = np.frombuffer(raw, "<i4", m, off + 4 * m).astype(int)
    ns = np.frombuffer(raw, "<f8", m, off + 8 * m).copy()
    jerk = np.where(np.isin(st, (1, 2, 7))[:, None], x, np.nan)
    names = {1: "solved", 2: "solved inaccurate", 3: "primal infeasible",
             4: "primal infeasible inaccurate", 7: "maximum iterations reached"}
    info = {"embedded_mode": 2, "settings": {k: v for k, v in settings.items() if k != "verbose"},
            "polishing_in_embedded": False, "iterations_mean": float(it.mean()),
            "iterations_max": int(it.max()), "build": " ".join(cmd[:4]) + " ...",
            "warm_starting": True}
    return jerk, st == 1, ns, [names.get(int(s), str(int(s))) for s in st], info
