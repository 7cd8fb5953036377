"""DAQP built from its own C source (the PyPI sdist) and timed against our float64 instances in
one C process (firmware/bench/bench_daqp.c): cold and warm, side by side, interleaved.

* **Build** (``build_daqp``): the sdist of the installed ``daqp`` version (``pip download
  --no-binary daqp --no-deps daqp==V``; or the tarball named by ``QUADMPC_DAQP_SDIST``), its
  eleven C files (the ones its ``setup.py`` compiles) with the flags of its wheel: CPython's
  ``-DNDEBUG -g -fwrapv -O3 -Wall -fPIC`` and setup.py's ``-O3 -fassociative-math
  -fno-signed-zeros -fno-trapping-math``, without ``-DPROFILING`` (no timer calls inside
  ``daqp_solve``: DAQP's fastest build). Cached in build/bench-cache/. Without pip, network,
  gcc or the C sources the comparison is skipped with the reason.
* **Data** (``write_daqp_data``): the same problems in two forms, from the same CasADi model
  (quadmpc_codegen.model): *d form* -- our phase-1 QP itself (H = I, the unit rows G_hat, the
  bounds qp_bounds; DAQP's LDP needs no transformation), and *jerk form* -- H = 2 W^T W,
  f = 2 W^T c, the N jerk bounds as simple bounds, the p, v, a rows general. The faster form
  is the bar. DAQP runs with ``primal_tol = 1e-12`` (at its default 1e-6 its answers at
  N >= 10 violate the rows by up to 0.5).
* **Warm** (``write_sequences``): a closed-loop problem's axis is its warm slot; a slot starts
  empty at the first problem of each recorded flight. DAQP warm keeps its working set per
  slot; ours keeps a qmpc_f64_axis_warm_t per slot. Random problems are solved cold by all.
"""
from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import shutil
import struct
import subprocess
import sys
import tarfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from . import formats
from .harness import BASE_CFLAGS, COMMON_H, HARNESS_DIR, OBJECT_CACHE, rel
from quadmpc.arguments import read_bounded

DAQP_SRC = HARNESS_DIR / "bench_daqp.c"
#: the C files DAQP's setup.py compiles into its extension
DAQP_FILES = ("api", "avi", "auxiliary", "bnb", "daqp", "daqp_prox", "eq_elim", "factorization",
              "hierarchical", "presolve", "utils")
#: DAQP's wheel flags (CPython's extension CFLAGS + setup.py's extra_compile_args), minus
#: -DPROFILING
DAQP_CFLAGS = ("-DNDEBUG", "-g", "-fwrapv", "-O3", "-Wall", "-fPIC", "-O3",
               "-fassociative-math", "-fno-signed-zeros", "-fno-trapping-math")
DAQP_INF = 1e30
VARIANTS = ("ours_cold", "ours_warm", "daqp_d_cold", "daqp_d_warm", "daqp_jerk_cold",
            "daqp_jerk_warm")
SEQ_MAGIC = b"QMPCSEQ1"
DATA_MAGIC = b"QDAQPD1\0"
RESULT_MAGIC = b"QBDAQP1\0"


class Unavailable(RuntimeError):
    """DAQP cannot be built here (the reason is reported, the comparison skipped)."""


def _run(cmd, **kw):
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise Unavailable(f"{' '.join(map(str, cmd))} failed: {(proc.stderr or proc.stdout)[-800:]}")
    return proc


def _sdist(cache: Path, version: str) -> Path:
    env = os.environ.get("QUADMPC_DAQP_SDIST")
    if env:
        if not Path(env).is_file():
            raise Unavailable(f"QUADMPC_DAQP_SDIST={env} is not a file")
        return Path(env)
    have = sorted(cache.glob(f"daqp-{version}.tar.gz"))
    if have:
        return have[0]
    # --no-binary for daqp only: pip prepares the sdist's metadata in a build environment,
    # and ":all:" would compile those build requirements (Cython among them) from source too
    _run([sys.executable, "-m", "pip", "download", "--quiet", "--no-binary", "daqp",
          "--no-deps", f"daqp=={version}", "-d", str(cache)], timeout=600)
    have = sorted(cache.glob(f"daqp-{version}.tar.gz"))
    if not have:
        raise Unavailable(f"pip download left no daqp-{version}.tar.gz in {cache}")
    return have[0]


def build_daqp(cache_root: Path = OBJECT_CACHE) -> dict:
    """DAQP's static library built from the sdist of the installed version; a dict with
    "available": False and the reason when that is not possible here."""
    t0 = time.perf_counter()
    try:
        try:
            version = importlib.metadata.version("daqp")
        except importlib.metadata.PackageNotFoundError:
            raise Unavailable("the daqp package is not installed (pip install -e '.[test]'), "
                              "so no version to fetch the sdist of") from None
        if shutil.which("gcc") is None:
            raise Unavailable("gcc not found")
        cache = Path(cache_root) / f"daqp-{version}"
        cache.mkdir(parents=True, exist_ok=True)
        sdist = _sdist(cache, version)
        gcc = _run(["gcc", "--version"]).stdout.splitlines()[0]
        key = hashlib.sha256(read_bounded(sdist) + gcc.encode() + " ".join(DAQP_CFLAGS).encode())
        out = cache / f"build-{key.hexdigest()[:16]}"
        lib, inc = out / "libdaqp.a", out / "include"
        if not lib.is_file():
            src = out / "src"
            shutil.rmtree(out, ignore_errors=True)
            src.mkdir(parents=True)
            with tarfile.open(sdist) as tar:
                members = [m for m in tar.getmembers() if "/csrc/" in m.name
                           and (m.isdir() or m.name.endswith((".c", ".h")))]
                tar.extractall(src, members=members)
            csrc = next(src.glob("*/csrc"), None)
            if csrc is None or not (csrc / "src").is_dir() or not (csrc / "include").is_dir():
                raise Unavailable(f"{sdist.name} carries no C sources (csrc/src, csrc/include)")
            objs = []
            for f in DAQP_FILES:
                o = out / f"{f}.o"
                _run(["gcc", *DAQP_CFLAGS, f"-I{csrc / 'include'}", "-c",
                      str(csrc / "src" / f"{f}.c"), "-o", str(o)])
                objs.append(str(o))
            _run(["ar", "rcs", str(lib) + ".tmp", *objs])
            shutil.copytree(csrc / "include", inc)
            os.replace(str(lib) + ".tmp", lib)
        return {"available": True, "version": version, "sdist": sdist.name, "lib": str(lib),
                "include": str(inc), "gcc": gcc,
                "flags": f"gcc {' '.join(DAQP_CFLAGS)} (the wheel's flags without -DPROFILING)",
                "build_s": time.perf_counter() - t0}
    except (Unavailable, OSError, subprocess.TimeoutExpired, tarfile.TarError) as exc:
        return {"available": False, "reason": f"{type(exc).__name__}: {exc}"}


# ============================================================================ data files
def write_sequences(path: Path, probs) -> dict:
    """Warm slots and resets of a problem set (bench_daqp.c SEQ.bin)."""
    m = len(probs)
    flight = np.asarray(probs.flight)
    slot = np.where(flight >= 0, probs.axis.astype(np.int64), -1).astype("<i4")
    reset = np.zeros(m, "<i4")
    prev: dict = {}
    for i in np.flatnonzero(flight >= 0):
        key, cur = int(probs.axis[i]), (int(flight[i]), int(probs.step[i]))
        p = prev.get(key)
        reset[i] = p is None or p[0] != cur[0] or p[1] + 1 != cur[1]
        prev[key] = cur
    with open(path, "wb") as fh:
        fh.write(struct.pack("<8sI", SEQ_MAGIC, m))
        fh.write(slot.tobytes())
        fh.write(reset.tobytes())
    return {"closed_loop_problems": int((slot >= 0).sum()), "sequences": int(reset.sum())}


def model_of(horizon: int, dt: float, weights: dict):
    from quadmpc_codegen.model import AxisModel
    from quadmpc_codegen.spec import Weights

    return AxisModel(horizon=horizon, dt=dt, weights=Weights(**dict(weights)))


def _mapped(fn, params: np.ndarray) -> list[np.ndarray]:
    out = fn.map(params.shape[0])(params.T)
    return [np.array(o).T for o in (out if isinstance(out, (list, tuple)) else [out])]


def write_daqp_data(path: Path, model, probs, form: str) -> dict:
    """DAQP's data of every problem in the d or the jerk form (bench_daqp.c FILE)."""
    params = probs.records()
    n = model.horizon
    if form == "d":
        lo, hi = _mapped(model.casadi_functions("x_")[0], params)
        H, A, ms, f = np.eye(n), model.G_hat, 0, None
        bup, blo = hi, lo
    elif form == "jerk":
        W = np.array(model._W(np.zeros(params.shape[1])))
        c = _mapped(model._c, params)[0]
        e = _mapped(model._e, params)[0]
        H, f = 2.0 * W.T @ W, 2.0 * c @ W
        A, ms = model.C_mat[:3 * n], n           # simple (jerk) bounds first
        p0 = params[:, 0]
        p_min, p_max, v_max, a_min, a_max, j_max = (params[:, k] for k in range(4, 10))
        one = np.ones((params.shape[0], n))
        lo_rows = np.hstack([(p_min - p0)[:, None] * one, -v_max[:, None] * one,
                             a_min[:, None] * one]) - e[:, :3 * n]
        hi_rows = np.hstack([(p_max - p0)[:, None] * one, v_max[:, None] * one,
                             a_max[:, None] * one]) - e[:, :3 * n]
        blo = np.hstack([-j_max[:, None] * one, lo_rows])
        bup = np.hstack([j_max[:, None] * one, hi_rows])
    else:
        raise ValueError(f"form must be d or jerk, got {form!r}")
    with np.errstate(invalid="ignore"):
        bup = np.clip(np.nan_to_num(bup, nan=DAQP_INF, posinf=DAQP_INF, neginf=-DAQP_INF),
                      -DAQP_INF, DAQP_INF)
        blo = np.clip(np.nan_to_num(blo, nan=-DAQP_INF, posinf=DAQP_INF, neginf=-DAQP_INF),
                      -DAQP_INF, DAQP_INF)
    m = bup.shape[1]
    with open(path, "wb") as fh:
        fh.write(struct.pack("<8sIIIII", DATA_MAGIC, n, m, ms, params.shape[0],
                             0 if f is None else 1))
        fh.write(np.ascontiguousarray(H, "<f8").tobytes())
        fh.write(np.ascontiguousarray(A, "<f8").tobytes())
        per = [bup, blo] if f is None else [f, bup, blo]
        fh.write(np.ascontiguousarray(np.hstack(per), "<f8").tobytes())
    return {"form": form, "n": n, "m": m, "simple_bounds": ms,
            "H": "I" if form == "d" else "2 W^T W", "linear_term": f is not None}


def d_to_jerk(model, probs, d: np.ndarray) -> np.ndarray:
    """DAQP's d-form solutions as jerk: u = R^-1 (d - Q^T c(param)) (codegen/model.py)."""
    c = _mapped(model._c, probs.records())[0]
    return (d - c @ model.Q) @ model.R_inv.T


# ============================================================================ harness
def _drop_objects(drop: Path, flags: list, build_dir: Path) -> list[str]:
    """The drop's sources compiled once per drop and flags (both instances link the same
    objects), in parallel, cached by a hash of the flags, sources and headers."""
    srcs = sorted((drop / "src").glob("*.c"))
    headers = sorted((drop / "include").glob("*.h")) + sorted((drop / "src").glob("*.h"))
    h = hashlib.sha256(" ".join(flags).encode())
    for p in [*srcs, *headers]:
        h.update(p.name.encode() + read_bounded(p))
    out = build_dir / f"objs_{h.hexdigest()[:12]}"
    out.mkdir(parents=True, exist_ok=True)

    def one(src: Path) -> str:
        o = out / f"{src.stem}.o"
        if not o.is_file():
            cmd = ["gcc", *flags, f"-I{drop / 'include'}", f"-I{drop / 'src'}", "-c", str(src),
                   "-o", f"{o}.tmp"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                raise RuntimeError(f"compiling {src} failed:\n{' '.join(cmd)}\n{proc.stderr}")
            os.replace(f"{o}.tmp", o)
        return str(o)

    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        return list(pool.map(one, srcs))


def build_harness(drop: Path, inst: str, daqp: dict, build_dir: Path, opt: str = "-O2") -> Path:
    """bench_daqp against instance `inst` (e.g. smooth_f64) of `drop` (named qmpc); cached by
    a hash of everything it is built from."""
    build_dir.mkdir(parents=True, exist_ok=True)
    base = [opt, *BASE_CFLAGS]
    objs = _drop_objects(drop, base, build_dir)
    flags = [*base, f"-DINST={inst}"]
    h = hashlib.sha256(" ".join(flags).encode() + read_bounded(daqp["lib"]))
    for p in [*map(Path, objs), DAQP_SRC, COMMON_H]:
        h.update(str(p).encode() + read_bounded(p))     # objs_<hash>/: the drop's headers too
    exe = build_dir / f"bench_daqp_{inst}_{h.hexdigest()[:12]}"
    if not exe.is_file():
        cmd = ["gcc", *flags, f"-I{drop / 'include'}", f"-I{drop / 'src'}", f"-I{HARNESS_DIR}",
               f"-I{daqp['include']}", str(DAQP_SRC), *objs, daqp["lib"], "-lm",
               "-o", str(exe) + ".tmp"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"building bench_daqp failed:\n{' '.join(cmd)}\n{proc.stderr}")
        os.replace(str(exe) + ".tmp", exe)
    return exe


def build_command(opt: str = "-O2") -> str:
    return (f"gcc {opt} {' '.join(BASE_CFLAGS)} -DINST=smooth_f64 -Igenerated/include "
            f"-Igenerated/src -I{rel(HARNESS_DIR)} -IDAQP/include generated/src/*.c "
            f"{rel(DAQP_SRC)} DAQP/libdaqp.a -lm")


def read_results(path: Path) -> dict:
    raw = read_bounded(path)
    if raw[:8] != RESULT_MAGIC:
        raise RuntimeError(f"{path} is not a bench_daqp result file")
    m, n, p, nvar = struct.unpack_from("<4I", raw, 8)
    off, out = 24, {}
    for _ in range(nvar):
        (vid,) = struct.unpack_from("<i", raw, off)
        off += 4
        t = np.frombuffer(raw, "<f8", p * m, off).reshape(p, m)
        off += 8 * p * m
        loop = np.frombuffer(raw, "<f8", p, off)
        off += 8 * p
        x = np.frombuffer(raw, "<f8", m * n, off).reshape(m, n)
        off += 8 * m * n
        st = np.frombuffer(raw, "<i4", m, off)
        off += 4 * m
        it = np.frombuffer(raw, "<i4", m, off)
        off += 4 * m
        out[VARIANTS[vid]] = {"t_ns": t, "loop_ns": loop, "x": x, "status": st, "iters": it}
    return out


def run_harness(exe: Path, work: Path, probs_bin: Path, seq_bin: Path, data: dict,
                passes: int, label: str) -> tuple[dict, dict]:
    out = work / f"daqp_results_{label}.bin"
    cmd = [str(exe), str(probs_bin), str(seq_bin), str(out), "--passes", str(passes)]
    for form, path in data.items():
        cmd += [f"--daqp-{form}", str(path)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"bench_daqp failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    info = json.loads(proc.stdout)
    info["cmd"] = " ".join(rel(Path(c)) if c.startswith("/") else c for c in cmd)
    return info, read_results(out)


# ============================================================================ summaries
def _dist(ns: np.ndarray) -> dict:
    us = np.asarray(ns, float).ravel() * 1e-3
    return {"n": int(us.size), "mean_us": float(us.mean()), "median_us": float(np.median(us)),
            "p99_us": float(np.percentile(us, 99)), "p999_us": float(np.percentile(us, 99.9)),
            "max_us": float(us.max())}


def summarize(results: dict, subsets: dict) -> dict:
    """Per variant and subset: every timed call of every pass (single), the per-problem
    minimum over the passes, the untimed loop's mean, and the active-set changes."""
    out = {}
    for v, r in results.items():
        e = {"loop_mean_us": float(np.mean(r["loop_ns"]) * 1e-3)}
        for name, sel in subsets.items():
            if not sel.any():
                continue
            it = r["iters"][sel]
            e[name] = {"single": _dist(r["t_ns"][:, sel]),
                       "per_problem_min": _dist(r["t_ns"][:, sel].min(axis=0)),
                       "iterations": {"mean": float(it.mean()), "max": int(it.max()),
                                      "zero_fraction": float((it == 0).mean())}}
        out[v] = e
    return out


__all__ = ["VARIANTS", "Unavailable", "build_daqp", "build_harness", "d_to_jerk", "model_of",
           "read_results", "run_harness", "summarize", "write_daqp_data", "write_sequences",
           "formats"]
