"""`make bench` / `quadmpc bench`: time the generated per-axis MPC and the C flight step
against the report's solver.

One process run, one seeded problem set (``quadmpc.problem_set``: axis problems recorded from
closed-loop flights, plus random states), and for every solver the same problems:

1. the generated C, all four instances (f64, f32: the report's cost; s64, s32: plus the flight
   jerk weight), timed in C by ``firmware_sim/c/bench_axis.c``, built at -O2 and at -O3;
2. the Python API (``AxisMPC.solve`` per call, ``solve_batch`` throughput);
3. reference solvers from Python on a random subsample: CVXOPT (the report's solver) on the
   report's jerk-coordinate QP and on a well-conditioned state-space QP, OSQP (tight and
   default settings), DAQP (jerk coordinates and predicted-position coordinates), OSQP's
   own generated C (embedded mode 2) if it builds, and CVXOPT on the smooth cost (compared with
   s64); each answer is checked against ours by exact forward simulation of its jerk
   (constraint violation, relative cost difference);
4. ``solve_batch`` throughput in one vs two worker processes;
5. the C flight step (``qmpc_s32/s64_flight_step``: guidance + 3 axis solves + thrust/rate
   map) timed in C by ``firmware_sim/c/bench_flight.c`` over recorded flight-step inputs, per
   path kind, at -O2 and -O3, and ``Controller.step`` from Python;
6. speed-up ratios within this run;
7. instruction counts per axis solve and per flight step with ``valgrind --tool=callgrind``
   on fixed inputs.

The benchmark is a composition root like the CLI: it flies the simulator (``firmware_sim``,
imported lazily by ``quadmpc.problem_set``) to record the problems.

Outputs in ``out_dir``: ``bench.json``, ``bench.md`` (printed too), ``latency.png``.
See docs/benchmark.md.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import platform
import re
import shutil
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import problem_set as pset
from .axis import INSTANCE_TAGS, AxisMPC, Status

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
HARNESS_SRC = ROOT / "firmware_sim" / "c" / "bench_axis.c"
FLIGHT_HARNESS_SRC = ROOT / "firmware_sim" / "c" / "bench_flight.c"
BASE_CFLAGS = ["-std=c99", "-ffp-contract=off"]
#: optimization levels compared side by side; the first is the default (all other results)
OPT_LEVELS = ("-O2", "-O3")
CFLAGS = [OPT_LEVELS[0], *BASE_CFLAGS]
#: the four generated solver instances, in harness order, and their (precision, cost)
INSTANCES = ("f64", "f32", "s64", "s32")
INSTANCE_OF = {tag: key for key, tag in INSTANCE_TAGS.items()}
#: flight-step instances (the smooth cost is what flies)
FLIGHT_INSTANCES = ("s32", "s64")
INSTANCE_LABEL = {"f64": "float64, report's cost", "f32": "float32, report's cost",
                  "s64": "float64, smooth cost", "s32": "float32, smooth cost (flies)"}

#: the report's timing (seed report): CVXOPT from Python IDLE, Core i3-330M, per iteration
REPORT_MS_PER_ITERATION = 60.0
#: goals from the project brief (reported, never asserted)
TARGETS = {"c_f64_median_us": 1.0, "c_f64_worst_us": 5.0, "speedup_vs_cvxopt": 1.0e4,
           "python_flight_step_us": 20.0}
#: the fixed problem subset for instruction counts: CALLGRIND_SUBSET problems spread evenly over
#: generate(CALLGRIND_SOURCE_PROBLEMS, CALLGRIND_SEED)
CALLGRIND_SUBSET = 256
CALLGRIND_SOURCE_PROBLEMS = 10_000
CALLGRIND_SEED = 0
#: flight-step instruction counts: the report flights (variant 0, seed CALLGRIND_SEED) of every
#: path kind; per-step counts for the CALLGRIND_FLIGHT_TOP steps with the most solver
#: iterations and every CALLGRIND_FLIGHT_STRIDE-th step
CALLGRIND_FLIGHT_TOP = 20
CALLGRIND_FLIGHT_STRIDE = 10
#: floor of the cost in the relative cost difference (J_solver - J_ours) / max(J_ours, floor)
COST_FLOOR = 1.0e-6
#: a reference answer counts as feasible if its simulated violation is below this [m, m/s, ...]
FEAS_TOL = 1.0e-6
INF_CLIP = 1.0e30
#: "ours beaten": a feasible (<= FEAS_TOL) reference answer with a cost lower than ours by this
BETTER_REL = 1.0e-5
STATUS_NAMES = {int(s): s.name.lower() for s in Status}


# ============================================================================ machine
def machine_info() -> dict:
    cpu = "unknown"
    mhz = None
    try:
        text = Path("/proc/cpuinfo").read_text()
        m = re.search(r"^model name\s*:\s*(.+)$", text, flags=re.M)
        cpu = m.group(1).strip() if m else cpu
        m = re.search(r"^cpu MHz\s*:\s*([\d.]+)$", text, flags=re.M)
        mhz = float(m.group(1)) if m else None
    except OSError:
        pass
    gcc = "unknown"
    try:
        gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                             check=True).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError):
        pass
    return {"cpu_model": cpu, "cpu_mhz": mhz, "logical_cpus": os.cpu_count(),
            "platform": platform.platform(), "python": platform.python_version(), "gcc": gcc}


def jerk_weight(tag: str) -> float:
    """The jerk weight of an instance's cost (0 for f64; 1e-9 for f32; 1e-4 for s64/s32)."""
    return float(AxisMPC(*INSTANCE_OF[tag]).weights["jerk"])


# ============================================================================ reference model
class Condensed:
    """Exact ZOH triple integrator over N steps, condensed: rows p_1..p_N, v_1..v_N, a_1..a_N.

    x_rows = Sx @ x0 + Su @ u. Built here independently of codegen/ (an independent check)."""

    def __init__(self, horizon: int, dt: float) -> None:
        n = horizon
        self.n, self.dt = n, dt
        self.A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        self.B = np.array([dt ** 3 / 6.0, dt * dt / 2.0, dt])
        Sx = np.zeros((3 * n, 3))
        Su = np.zeros((3 * n, n))
        powers = [np.eye(3)]
        for _ in range(n):
            powers.append(self.A @ powers[-1])
        for k in range(1, n + 1):
            for r in range(3):
                Sx[r * n + k - 1] = powers[k][r]
                for i in range(k):
                    Su[r * n + k - 1, i] = (powers[k - 1 - i] @ self.B)[r]
        self.Sx, self.Su = Sx, Su
        self.Sp, self.Sv, self.Sa = Su[:n], Su[n:2 * n], Su[2 * n:]

    def simulate(self, state: np.ndarray, jerk: np.ndarray):
        """Forward simulation x <- A x + B u (vectorized over M): p, v, a of shape (M, N)."""
        x = np.array(state, dtype=float, copy=True)
        out = np.empty((3, x.shape[0], self.n))
        for k in range(self.n):
            x = x @ self.A.T + np.outer(jerk[:, k], self.B)
            out[:, :, k] = x.T
        return out[0], out[1], out[2]

    def evaluate(self, state, target, limits, jerk, w_jerk: float = 0.0):
        """(cost, max violation) per problem; NaN jerk rows give (inf, inf).

        cost = sum (target - p_i)^2 + w_jerk sum j_i^2 (w_jerk = 0: the report's cost)."""
        jerk = np.asarray(jerk, dtype=float)
        bad = ~np.all(np.isfinite(jerk), axis=1)
        j = np.where(bad[:, None], 0.0, jerk)
        p, v, a = self.simulate(state, j)
        cost = np.sum((target[:, None] - p) ** 2, axis=1) + w_jerk * np.sum(j * j, axis=1)
        lim = limits
        with np.errstate(invalid="ignore"):
            viol = np.max(np.stack([
                np.max(lim[:, 0:1] - p, axis=1), np.max(p - lim[:, 1:2], axis=1),
                np.max(np.abs(v) - lim[:, 2:3], axis=1),
                np.max(lim[:, 3:4] - a, axis=1), np.max(a - lim[:, 4:5], axis=1),
                np.max(np.abs(j) - lim[:, 5:6], axis=1)]), axis=0)
        viol = np.maximum(viol, 0.0)
        cost[bad] = np.inf
        viol[bad] = np.inf
        return cost, viol


# ============================================================================ C harness
#: compiled objects, keyed by a hash of compiler, flags, the source and every generated header
#: (so a cached object is always the current code); `make clean` removes it
OBJECT_CACHE = ROOT / "build" / "bench-cache"


def _gcc_version() -> str:
    try:
        return subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                              check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def build_harnesses(build_dir: Path, opt: str = OPT_LEVELS[0],
                    sources=(HARNESS_SRC, FLIGHT_HARNESS_SRC)) -> list[Path]:
    """Compile generated/*.c at `opt` (in parallel, one job per CPU) and link each harness
    source (bench_axis.c, bench_flight.c) against those objects. Returns the executables.

    Objects are reused from OBJECT_CACHE when compiler, flags, source, all generated headers and
    the harnesses' bench_common.h are byte-identical to an earlier build."""
    import hashlib
    from concurrent.futures import ThreadPoolExecutor

    build_dir.mkdir(parents=True, exist_ok=True)
    flags = [opt, *BASE_CFLAGS, "-g", f"-I{GENERATED}"]
    base = hashlib.sha256(_gcc_version().encode() + " ".join(flags[:-1]).encode())
    for h in [*sorted(GENERATED.glob("*.h")), HARNESS_SRC.parent / "bench_common.h"]:
        base.update(h.name.encode() + h.read_bytes())
    try:
        OBJECT_CACHE.mkdir(parents=True, exist_ok=True)
        cache = OBJECT_CACHE if os.access(OBJECT_CACHE, os.W_OK) else None
    except OSError:
        cache = None
    srcs = [*sorted(GENERATED.glob("*.c")), *map(Path, sources)]

    def compile_one(src: Path):
        key = base.copy()
        key.update(src.name.encode() + src.read_bytes())
        obj = (cache / f"{src.stem}-{key.hexdigest()[:20]}.o") if cache else build_dir / f"{src.stem}.o"
        if cache and obj.is_file():
            return src, obj, None
        tmp = obj.with_suffix(f".{os.getpid()}.tmp.o")
        cmd = ["gcc", *flags, "-c", str(src), "-o", str(tmp)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            return src, obj, f"{' '.join(cmd)}\n{proc.stderr}"
        os.replace(tmp, obj)
        return src, obj, None

    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        built = list(pool.map(compile_one, srcs))
    for _, _, err in built:
        if err:
            raise RuntimeError(f"building the C harness failed:\n{err}")
    objs = {src: obj for src, obj, _ in built}
    gen_objs = [str(objs[src]) for src in srcs if src.parent == GENERATED]
    exes = []
    for src in map(Path, sources):
        exe = build_dir / src.stem
        cmd = ["gcc", opt, *gen_objs, str(objs[src]), "-lm", "-o", str(exe)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"linking the C harness failed:\n{' '.join(cmd)}\n{proc.stderr}")
        exes.append(exe)
    return exes


def build_harness(build_dir: Path, opt: str = OPT_LEVELS[0], source: Path = HARNESS_SRC) -> Path:
    """Compile one harness (bench_axis.c or bench_flight.c) with generated/*.c at `opt`."""
    return build_harnesses(build_dir, opt, (source,))[0]


def read_solutions(path: Path, m: int, n: int, count: int):
    """Parse the harness --solutions file: per instance jerk (m, n), status (m,), iters (m,)."""
    raw = path.read_bytes()
    out, off = [], 0
    for _ in range(count):
        jerk = np.frombuffer(raw, dtype="<f8", count=m * n, offset=off).reshape(m, n).copy()
        off += 8 * m * n
        status = np.frombuffer(raw, dtype="<i4", count=m, offset=off).astype(int)
        off += 4 * m
        iters = np.frombuffer(raw, dtype="<i4", count=m, offset=off).astype(int)
        off += 4 * m
        out.append((jerk, status, iters))
    return out


def run_harness(exe: Path, problems_bin: Path, work: Path, m: int, n: int, reps: int,
                label: str = "") -> dict:
    """Run bench_axis on all four instances: JSON, per-problem timings and answers."""
    timings, solutions = work / f"timings{label}.bin", work / f"solutions{label}.bin"
    cmd = [str(exe), str(problems_bin), "--instances", ",".join(INSTANCES), "--reps", str(reps),
           "--batch-reps", str(reps), "--warmup", "1", "--worst", "10", "--timings", str(timings),
           "--solutions", str(solutions)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    data = json.loads(proc.stdout)
    t = np.frombuffer(timings.read_bytes(), dtype="<f8").reshape(len(INSTANCES), 2, m)
    sols = read_solutions(solutions, m, n, len(INSTANCES))
    return {"json": data, "cmd": " ".join(cmd),
            "single_ns": {tag: t[i, 0].copy() for i, tag in enumerate(INSTANCES)},
            "min_ns": {tag: t[i, 1].copy() for i, tag in enumerate(INSTANCES)},
            "solutions": {tag: sols[i] for i, tag in enumerate(INSTANCES)}}


# ============================================================================ flight step harness
FLIGHT_MAGIC = b"QMPCFLT3"
#: scalar fields of qmpc_<tag>_flight_config_t in the order bench_flight.c reads them
FLIGHT_CONFIG_FIELDS = ("g", "lookahead", "attitude_gain", "cruise_speed", "speed_floor",
                        "f_min", "f_max", "omega_max", "rate_lead")
FLIGHT_OUT_FIELDS = ("thrust", "w1", "w2", "w3", "jx", "jy", "jz", "vtp_x", "vtp_y", "vtp_z",
                     "status", "iterations")


def flight_step_dataset(seed: int, variants=(0, 1, 2)) -> list:
    """Recorded flights (problem_set.FlightRecord) of every path kind for the flight-step
    timing: the report experiment (variant 0) and further variants (wind, noise, starts)."""
    return [pset.record_flight(pset.flight_spec(kind, v, seed))
            for kind in pset.FLIGHT_STEP_KINDS for v in variants]


def write_flight_binary(path: Path, records) -> Path:
    """The flight-step inputs in the format firmware_sim/c/bench_flight.c reads (see there)."""
    path = Path(path)
    with open(path, "wb") as fh:
        fh.write(FLIGHT_MAGIC + struct.pack("<II", len(records), 0))
        for r in records:
            f = r.spec.path.c_fields()
            pts = np.ascontiguousarray(np.asarray(f["points"], dtype="<f8").reshape(-1, 3))
            fh.write(struct.pack("<6i", int(f["kind"]), int(f["clockwise"]), int(f["count"]),
                                 int(f["closed"]), r.steps, 0))
            fh.write(np.array([*f["origin"], *f["direction"], f["length"], f["radius"],
                               f["amplitude"], f["wavelength"]], dtype="<f8").tobytes())
            fh.write(pts.tobytes())
            c = r.config
            fh.write(np.array([*np.ravel(c["axis_limits"]), *(c[k] for k in FLIGHT_CONFIG_FIELDS)],
                              dtype="<f8").tobytes())
            fh.write(np.array(r.initial_position, dtype="<f8").tobytes())
            fh.write(np.ascontiguousarray(np.column_stack([r.p, r.v, r.a, r.R.reshape(-1, 9)]),
                                          dtype="<f8").tobytes())
    return path


def run_flight_harness(exe: Path, fbin: Path, work: Path, steps: int, reps: int,
                       label: str = "") -> dict:
    timings, outputs = work / f"flight_timings{label}.bin", work / f"flight_outputs{label}.bin"
    cmd = [str(exe), str(fbin), "--instances", ",".join(FLIGHT_INSTANCES), "--reps", str(reps),
           "--warmup", "1", "--timings", str(timings), "--outputs", str(outputs)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    data = json.loads(proc.stdout)
    k = len(FLIGHT_INSTANCES)
    t = np.frombuffer(timings.read_bytes(), dtype="<f8").reshape(k, 2, steps)
    o = np.frombuffer(outputs.read_bytes(), dtype="<f8").reshape(k, steps, len(FLIGHT_OUT_FIELDS))
    return {"json": data, "cmd": " ".join(cmd),
            "single_ns": {tag: t[i, 0].copy() for i, tag in enumerate(FLIGHT_INSTANCES)},
            "min_ns": {tag: t[i, 1].copy() for i, tag in enumerate(FLIGHT_INSTANCES)},
            "outputs": {tag: o[i].copy() for i, tag in enumerate(FLIGHT_INSTANCES)}}


def recorded_outputs(records) -> np.ndarray:
    """(S, 11) what Controller.step returned during the recorded flights, in the harness's
    output order (thrust, body rates, jerk, VTP, status)."""
    return np.concatenate([np.column_stack([r.thrust, r.body_rates, r.jerk, r.vtp, r.status])
                           for r in records])


def controller_step_times(records, precision: str, passes: int) -> dict:
    """Controller.step per call (perf_counter_ns around the call), replaying the recorded
    inputs through a fresh Controller per flight; per-step minimum over `passes`."""
    from .controller import Controller

    vehicle = pset.flight_vehicle()
    clock = time.perf_counter_ns
    first, best, same = [], [], 0
    for rec in records:
        c = rec.config
        inputs = [(rec.p[i].copy(), rec.v[i].copy(), rec.a[i].copy(), rec.R[i].copy())
                  for i in range(rec.steps)]
        ns = np.full((passes, rec.steps), np.inf)
        jerk = np.empty((rec.steps, 3))
        for rep in range(passes):
            ctrl = Controller(vehicle, rec.spec.path, L=pset.LOOKAHEAD, precision=precision,
                              cost="smooth", attitude_gain=c["attitude_gain"],
                              cruise_speed=c["cruise_speed"], speed_floor=c["speed_floor"],
                              rate_lead=c["rate_lead"],
                              initial_position=rec.initial_position)
            row = ns[rep]
            for i, (p, v, a, R) in enumerate(inputs):
                t0 = clock()
                cmd = ctrl.step(p, v, a, R)
                row[i] = clock() - t0
                if rep == 0:
                    jerk[i] = cmd.jerk
        same += int(np.sum(np.all(jerk == rec.jerk, axis=1)))
        first.append(ns[0])
        best.append(ns.min(axis=0))
    return {"single_ns": np.concatenate(first), "min_ns": np.concatenate(best),
            "jerk_identical_to_recording": same}


def callgrind_flight(exe: Path, work: Path, records, tags=FLIGHT_INSTANCES) -> dict:
    """Instructions per flight step under callgrind (see firmware_sim/c/bench_flight.c,
    --mode count): exact totals per flight, per-step counts for a selection of steps."""
    if shutil.which("valgrind") is None:
        return {"available": False, "reason": "valgrind not found"}
    work.mkdir(parents=True, exist_ok=True)
    fbin = write_flight_binary(work / "callgrind_flights.bin", records)
    kinds = [r.spec.kind for r in records]
    steps = np.array([r.steps for r in records])
    step_kind = np.repeat(np.arange(len(records)), steps)
    out: dict = {"available": True,
                 "flights": [{"kind": r.spec.kind, "variant": r.spec.variant, "seed": r.spec.seed,
                              "steps": r.steps} for r in records],
                 "selection": f"exact totals per flight; per-step counts for the "
                              f"{CALLGRIND_FLIGHT_TOP} steps with the most solver iterations "
                              f"and every {CALLGRIND_FLIGHT_STRIDE}th step",
                 "wrapper_note": "collected inside the harness's noinline wrapper "
                                 "bench_measured_step_<tag> (a tail call: +1 instruction per step)"}
    for tag in tags:
        dump_dir = work / f"cgf_{tag}"
        shutil.rmtree(dump_dir, ignore_errors=True)
        dump_dir.mkdir()
        base = dump_dir / "cg.out"
        outputs = work / f"cgf_{tag}_outputs.bin"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={base}",
               f"--toggle-collect=bench_measured_step_{tag}", "--dump-after=bench_dump_point",
               str(exe), str(fbin), "--mode", "count", "--instances", tag,
               "--count-top", str(CALLGRIND_FLIGHT_TOP), "--count-stride", str(CALLGRIND_FLIGHT_STRIDE),
               "--outputs", str(outputs)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
        meta = json.loads(proc.stdout)
        sel = np.array(meta["selected_steps"], dtype=int)
        nf = len(records)
        counts = np.array([_callgrind_summary(dump_dir / f"cg.out.{i}")
                           for i in range(1, nf + len(sel) + 1)], dtype=float)
        shutil.rmtree(dump_dir, ignore_errors=True)
        per_flight, per_step = counts[:nf], counts[nf:]
        y = np.frombuffer(outputs.read_bytes(), dtype="<f8").reshape(-1, len(FLIGHT_OUT_FIELDS))
        iters = y[:, 11]
        by_kind = {}
        for kind in dict.fromkeys(kinds):
            fk = [i for i, k in enumerate(kinds) if k == kind]
            msk = np.isin(step_kind[sel], fk)
            by_kind[kind] = {"steps": int(steps[fk].sum()),
                             "per_step_mean": float(per_flight[fk].sum() / steps[fk].sum()),
                             "sampled_steps": int(msk.sum()),
                             "sampled_max": int(per_step[msk].max()) if msk.any() else None}
        worst = int(np.argmax(per_step))
        wstep = int(sel[worst])
        wflight = int(step_kind[wstep])
        offsets = np.concatenate([[0], np.cumsum(steps)])
        even = sel % CALLGRIND_FLIGHT_STRIDE == 0          # the evenly spaced part of the sample
        out[tag] = {"total_instructions": int(per_flight.sum()), "steps": int(steps.sum()),
                    "per_step_mean": float(per_flight.sum() / steps.sum()),
                    "by_kind": by_kind, "sampled_steps": int(len(sel)),
                    "sampled_even_median": float(np.median(per_step[even])),
                    "sampled_max": int(per_step.max()),
                    "sampled_max_step": {"kind": kinds[wflight], "step": wstep - int(offsets[wflight]),
                                         "solver_iterations": int(iters[wstep])},
                    "fit_instructions_per_iteration": float(np.polyfit(iters[sel], per_step, 1)[0])
                    if np.ptp(iters[sel]) > 0 else None,
                    "iterations_mean": float(iters.mean())}
    return out


# ============================================================================ callgrind
def callgrind_problems() -> pset.ProblemSet:
    """The fixed instruction-count subset (deterministic, independent of --problems)."""
    full = pset.generate(CALLGRIND_SOURCE_PROBLEMS, CALLGRIND_SEED)
    idx = np.linspace(0, len(full) - 1, CALLGRIND_SUBSET).round().astype(int)
    return full.subset(idx)


def _callgrind_summary(path: Path) -> int:
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("summary:") or line.startswith("totals:"):
            return int(line.split()[1])
    raise RuntimeError(f"{path}: no summary line")


def callgrind_counts(exe: Path, work: Path, problems: pset.ProblemSet | None = None,
                     per_call: bool = True, label: str | None = None, tags=INSTANCES) -> dict:
    """Instructions per axis solve (each instance in `tags`) under valgrind --tool=callgrind.

    Only instructions executed inside qmpc_<tag>_axis_solve are collected (--toggle-collect).
    With per_call, a second run dumps after every solve (--dump-after) for per-problem counts.
    ``flight_step`` is filled in by the caller (callgrind_flight)."""
    if shutil.which("valgrind") is None:
        return {"available": False, "reason": "valgrind not found", "flight_step": None}
    if problems is None:
        problems = callgrind_problems()
        label = (f"{CALLGRIND_SUBSET} problems evenly spaced over "
                 f"generate({CALLGRIND_SOURCE_PROBLEMS}, seed={CALLGRIND_SEED})")
    horizon = AxisMPC("float64").horizon
    work.mkdir(parents=True, exist_ok=True)
    pbin = pset.write_binary(work / "callgrind_problems.bin", problems)
    m = len(problems)
    result: dict = {"available": True, "problems": m, "problem_set": label or "custom",
                    "source_counts": problems.source_counts(), "flight_step": None}
    for tag in tags:
        out = work / f"cg_{tag}.out"
        sol = work / f"cg_{tag}_solutions.bin"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
               f"--toggle-collect=qmpc_{tag}_axis_solve", str(exe), str(pbin), "--mode", "count",
               "--instances", tag, "--solutions", str(sol)]
        subprocess.run(cmd, capture_output=True, text=True, check=True)
        total = _callgrind_summary(out)
        _, status, iters = read_solutions(sol, m, horizon, 1)[0]
        entry = {"total_instructions": total, "per_solve_mean": total / m,
                 "iterations_mean": float(iters.mean()), "iterations_max": int(iters.max()),
                 "status_counts": _status_counts(status)}
        # self cost per function (where the instructions go)
        try:
            ann = subprocess.run(["callgrind_annotate", "--inclusive=no", str(out)],
                                 capture_output=True, text=True, check=True).stdout
            funcs = []
            for line in ann.splitlines():
                mm = re.match(r"^\s*([\d,]+)\s+\(\s*([\d.]+)%\)\s+(\S+):(\w+)", line)
                if mm and mm.group(4) != "TOTALS":
                    funcs.append({"function": mm.group(4), "file": Path(mm.group(3)).name,
                                  "instructions": int(mm.group(1).replace(",", "")),
                                  "percent": float(mm.group(2))})
            entry["self_cost_by_function"] = funcs[:12]
        except (OSError, subprocess.CalledProcessError):
            entry["self_cost_by_function"] = None
        if per_call:
            dump_dir = work / f"cg_{tag}_calls"
            shutil.rmtree(dump_dir, ignore_errors=True)
            dump_dir.mkdir()
            base = dump_dir / "call.out"
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={base}",
                   f"--toggle-collect=qmpc_{tag}_axis_solve", f"--dump-after=qmpc_{tag}_axis_solve",
                   str(exe), str(pbin), "--mode", "count", "--instances", tag]
            subprocess.run(cmd, capture_output=True, text=True, check=True)
            counts = np.array([_callgrind_summary(dump_dir / f"call.out.{i}")
                               for i in range(1, m + 1)], dtype=float)
            shutil.rmtree(dump_dir, ignore_errors=True)
            slope, icept = np.polyfit(iters.astype(float), counts, 1) if np.ptp(iters) > 0 else (0.0, counts.mean())
            worst = int(np.argmax(counts))
            entry.update({
                "per_solve_min": int(counts.min()), "per_solve_median": float(np.median(counts)),
                "per_solve_max": int(counts.max()),
                "per_solve_max_problem": {"subset_index": worst, "iterations": int(iters[worst]),
                                          "status": STATUS_NAMES.get(int(status[worst]), "?"),
                                          "source": pset.SOURCE_NAMES[problems.source[worst]]},
                "per_call_sum_matches_total": bool(abs(counts.sum() - total) <= 0.001 * total),
                "fit_instructions_per_iteration": float(slope),
                "fit_instructions_fixed": float(icept),
            })
        result[tag] = entry
    return result


def _status_counts(status: np.ndarray) -> dict:
    return {STATUS_NAMES.get(int(k), str(int(k))): int(v)
            for k, v in zip(*np.unique(status, return_counts=True))}


# ============================================================================ stats helpers
def dist_us(ns) -> dict:
    us = np.asarray(ns, dtype=float) * 1e-3
    if us.size == 0:
        return {"n": 0}
    return {"n": int(us.size), "mean_us": float(us.mean()), "median_us": float(np.median(us)),
            "p99_us": float(np.percentile(us, 99)), "p999_us": float(np.percentile(us, 99.9)),
            "max_us": float(us.max())}


def agreement(cond: Condensed, probs: pset.ProblemSet, jerk, ok, ours_jerk, ours_status,
              w_jerk: float = 0.0) -> dict:
    """Compare a solver's jerk with ours by exact forward simulation (float64); the cost is
    sum (target - p)^2 + w_jerk sum j^2 (w_jerk = 0: the report's cost)."""
    cost, viol = cond.evaluate(probs.state, probs.target, probs.limits, jerk, w_jerk)
    ocost, oviol = cond.evaluate(probs.state, probs.target, probs.limits, ours_jerk, w_jerk)
    solved = ours_status == int(Status.SOLVED)
    both = solved & ok
    rel = (cost - ocost) / np.maximum(ocost, COST_FLOOR)
    out = {
        "ours_solved": int(solved.sum()),
        "solver_ok_on_ours_solved": int(both.sum()),
        "solver_not_ok_on_ours_solved": int((solved & ~ok).sum()),
    }
    if both.any():
        v, r = viol[both], rel[both]
        out.update({
            "max_violation": float(v.max()), "p99_violation": float(np.percentile(v, 99)),
            "n_violation_gt_1e-6": int((v > FEAS_TOL).sum()),
            "rel_cost_diff_median": float(np.median(r)), "rel_cost_diff_max": float(r.max()),
            "rel_cost_diff_min": float(r.min()),
            "rel_cost_abs_p99": float(np.percentile(np.abs(r), 99)),
            "abs_cost_diff_max": float(np.max(np.abs(cost[both] - ocost[both]))),
            # solver clearly better while feasible: evidence that ours is suboptimal
            "n_solver_better": int(((r < -BETTER_REL) & (v <= FEAS_TOL)).sum()),
            "n_solver_worse_1e-3": int((r > 1e-3).sum()),
        })
    returned = solved & ~ok & np.isfinite(viol)
    out["returned_not_ok_on_ours_solved"] = int(returned.sum())
    if returned.any():
        out["returned_not_ok_max_violation"] = float(viol[returned].max())
        out["returned_not_ok_rel_cost_diff_max"] = float(rel[returned].max())
    infeas = ours_status == int(Status.INFEASIBLE)
    out["ours_infeasible"] = int(infeas.sum())
    # ours says infeasible but the solver returned a point that is feasible after simulation
    out["feasible_point_where_ours_infeasible"] = int((infeas & np.isfinite(viol) & (viol <= FEAS_TOL)).sum())
    out["ours_max_violation_on_solved"] = float(oviol[solved].max()) if solved.any() else None
    return out


# ============================================================================ reference solvers
def _cvxopt_call(qp, *args):
    """solvers.qp, with its exceptions (e.g. ValueError "domain error" when the KKT system is
    numerically singular, as on the report's cond ~1.6e9 Hessian) turned into a status."""
    try:
        return qp(*args)
    except (ValueError, ArithmeticError) as exc:
        return {"status": f"exception: {exc}", "x": None}


def _cvxopt_jerk(cond: Condensed, probs: pset.ProblemSet, w_jerk: float = 0.0):
    """The report's QP: variables = jerk, cost sum (target - p_i)^2 (condensed, cond ~1.6e9);
    with w_jerk > 0, plus w_jerk sum j_i^2 (the smooth instances' cost)."""
    from cvxopt import matrix, solvers
    solvers.options.update({"show_progress": False})
    n = cond.n
    P = matrix(2.0 * (cond.Sp.T @ cond.Sp + w_jerk * np.eye(n)))
    Gfull = np.vstack([cond.Sp, -cond.Sp, cond.Sv, -cond.Sv, cond.Sa, -cond.Sa, np.eye(n), -np.eye(n)])
    Gs = {True: matrix(Gfull), False: matrix(Gfull[2 * n:])}
    m = len(probs)
    jerk = np.full((m, n), np.nan)
    ok = np.zeros(m, bool)
    times = np.zeros(m)
    statuses = []
    prep = np.zeros(m)
    for i in range(m):
        tp = time.perf_counter_ns()
        x0, tg, lim = probs.state[i], probs.target[i], probs.limits[i]
        sx = cond.Sx @ x0
        sp, sv, sa = sx[:n], sx[n:2 * n], sx[2 * n:]
        q = matrix(2.0 * cond.Sp.T @ (sp - tg))
        pbox = bool(np.isfinite(lim[0]) and np.isfinite(lim[1]))
        h = [lim[1] - sp, -(lim[0] - sp)] if pbox else []
        h += [lim[2] - sv, lim[2] + sv, lim[4] - sa, -(lim[3] - sa), np.full(n, lim[5]), np.full(n, lim[5])]
        h = matrix(np.concatenate(h))
        t0 = time.perf_counter_ns()
        sol = _cvxopt_call(solvers.qp, P, q, Gs[pbox], h)
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        statuses.append(sol["status"])
        if sol["x"] is not None:
            jerk[i] = np.array(sol["x"]).ravel()
        ok[i] = sol["status"] == "optimal"
    return jerk, ok, times, statuses, {"time_with_data_prep": dist_us(prep)}


def _statespace(cond: Condensed):
    """z = [u_0..u_{N-1}, (p, v, a)_1..N] in deviation coordinates (p - target)."""
    n = cond.n
    nz = 4 * n
    Aeq = np.zeros((3 * n, nz))
    for k in range(n):
        r = 3 * k
        Aeq[r:r + 3, n + 3 * k:n + 3 * k + 3] = np.eye(3)
        Aeq[r:r + 3, k] = -cond.B
        if k > 0:
            Aeq[r:r + 3, n + 3 * (k - 1):n + 3 * k] = -cond.A
    pidx = n + 3 * np.arange(n)
    Pdiag = np.zeros(nz)
    Pdiag[pidx] = 2.0
    return Aeq, Pdiag, pidx


def _ss_bounds(cond: Condensed, x0, tg, lim):
    """beq and variable bounds (lb, ub) of the state-space QP."""
    n = cond.n
    dev = np.array([x0[0] - tg, x0[1], x0[2]])
    beq = np.zeros(3 * n)
    beq[:3] = cond.A @ dev
    lb = np.empty(4 * n)
    ub = np.empty(4 * n)
    lb[:n], ub[:n] = -lim[5], lim[5]
    for k in range(n):
        b = n + 3 * k
        lb[b:b + 3] = (lim[0] - tg, -lim[2], lim[3])
        ub[b:b + 3] = (lim[1] - tg, lim[2], lim[4])
    return beq, lb, ub


def _cvxopt_statespace(cond: Condensed, probs: pset.ProblemSet):
    from cvxopt import matrix, solvers
    solvers.options.update({"show_progress": False})
    n = cond.n
    Aeq, Pdiag, _ = _statespace(cond)
    P, q, A = matrix(np.diag(Pdiag)), matrix(np.zeros(4 * n)), matrix(Aeq)
    cache: dict = {}
    m = len(probs)
    jerk = np.full((m, n), np.nan)
    ok = np.zeros(m, bool)
    times = np.zeros(m)
    statuses = []
    prep = np.zeros(m)
    for i in range(m):
        tp = time.perf_counter_ns()
        beq, lb, ub = _ss_bounds(cond, probs.state[i], probs.target[i], probs.limits[i])
        up, lo = np.flatnonzero(np.isfinite(ub)), np.flatnonzero(np.isfinite(lb))
        key = (tuple(up), tuple(lo))
        if key not in cache:
            E = np.eye(4 * n)
            cache[key] = matrix(np.vstack([E[up], -E[lo]]))
        h = matrix(np.concatenate([ub[up], -lb[lo]]))
        b = matrix(beq)
        t0 = time.perf_counter_ns()
        sol = _cvxopt_call(solvers.qp, P, q, cache[key], h, A, b)
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        statuses.append(sol["status"])
        if sol["x"] is not None:
            jerk[i] = np.array(sol["x"]).ravel()[:n]
        ok[i] = sol["status"] == "optimal"
    return jerk, ok, times, statuses, {"time_with_data_prep": dist_us(prep)}


def _osqp_problem(cond: Condensed):
    import scipy.sparse as sp
    n = cond.n
    Aeq, Pdiag, _ = _statespace(cond)
    P = sp.triu(sp.diags(Pdiag), format="csc")
    A = sp.vstack([sp.csc_matrix(Aeq), sp.eye(4 * n)], format="csc")
    return P, np.zeros(4 * n), A


def _osqp_lu(cond: Condensed, x0, tg, lim, clip=False):
    beq, lb, ub = _ss_bounds(cond, x0, tg, lim)
    lo, hi = np.concatenate([beq, lb]), np.concatenate([beq, ub])
    if clip:
        lo, hi = np.clip(lo, -INF_CLIP, INF_CLIP), np.clip(hi, -INF_CLIP, INF_CLIP)
    return lo, hi


def _osqp_settings(tight: bool) -> dict:
    if tight:
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "verbose": False}
    return {"verbose": False}


def _osqp(cond: Condensed, probs: pset.ProblemSet, tight: bool):
    import osqp
    n = cond.n
    P, q, A = _osqp_problem(cond)
    lo, hi = _osqp_lu(cond, probs.state[0], probs.target[0], probs.limits[0])
    solver = osqp.OSQP()
    solver.setup(P, q, A, lo, hi, **_osqp_settings(tight))
    m = len(probs)
    jerk = np.full((m, n), np.nan)
    ok = np.zeros(m, bool)
    times = np.zeros(m)
    statuses, iters, polish = [], np.zeros(m, int), []
    internal = np.zeros(m)
    prep = np.zeros(m)
    for i in range(m):
        tp = time.perf_counter_ns()
        lo, hi = _osqp_lu(cond, probs.state[i], probs.target[i], probs.limits[i])
        t0 = time.perf_counter_ns()
        solver.update(l=lo, u=hi)
        res = solver.solve()
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        internal[i] = (res.info.update_time + res.info.solve_time + res.info.polish_time) * 1e9
        sv = int(res.info.status_val)
        statuses.append(str(res.info.status))
        iters[i] = int(res.info.iter)
        polish.append(int(res.info.status_polish))
        if res.x is not None and sv in (1, 2, 7):
            jerk[i] = np.asarray(res.x)[:n]
        ok[i] = sv == 1
    return jerk, ok, times, statuses, {"iterations_mean": float(iters.mean()),
                                       "iterations_max": int(iters.max()),
                                       "polish_status_counts": {str(k): int(v) for k, v in
                                                                zip(*np.unique(polish, return_counts=True))},
                                       "warm_starting": True,
                                       "time_with_data_prep": dist_us(prep),
                                       "internal_time_update_solve_polish": dist_us(internal)}


def _daqp(cond: Condensed, probs: pset.ProblemSet, form: str):
    """DAQP via daqp.solve; form 'jerk' (report's condensed QP) or 'position'
    (variables y = p - target, H = 2 I, rows normalized: the coordinates our C solver uses)."""
    import daqp
    n = cond.n
    Minv = np.linalg.inv(cond.Sp)
    if form == "jerk":
        H = np.ascontiguousarray(2.0 * cond.Sp.T @ cond.Sp)
        Arows = np.ascontiguousarray(np.vstack([cond.Sp, cond.Sv, cond.Sa]))
        scale = np.ones(3 * n)
    else:
        H = np.ascontiguousarray(2.0 * np.eye(n))
        G = np.vstack([Minv, cond.Sv @ Minv, cond.Sa @ Minv])
        scale = np.linalg.norm(G, axis=1)
        Arows = np.ascontiguousarray(G / scale[:, None])
    sense = np.zeros(n + 3 * n, dtype=np.intc)
    m = len(probs)
    jerk = np.full((m, n), np.nan)
    ok = np.zeros(m, bool)
    times = np.zeros(m)
    statuses = []
    prep, internal, d_iters = np.zeros(m), np.zeros(m), np.zeros(m, int)
    for i in range(m):
        tp = time.perf_counter_ns()
        x0, tg, lim = probs.state[i], probs.target[i], probs.limits[i]
        sx = cond.Sx @ x0
        sp_, sv, sa = sx[:n], sx[n:2 * n], sx[2 * n:]
        c = sp_ - tg
        if form == "jerk":
            f = np.ascontiguousarray(2.0 * cond.Sp.T @ c)
            blo = np.concatenate([np.full(n, -lim[5]), lim[0] - sp_, -lim[2] - sv, lim[3] - sa])
            bup = np.concatenate([np.full(n, lim[5]), lim[1] - sp_, lim[2] - sv, lim[4] - sa])
        else:
            f = np.zeros(n)
            mc = Minv @ c
            ev, ea = sv - cond.Sv @ mc, sa - cond.Sa @ mc
            glo = np.concatenate([-lim[5] + mc, -lim[2] - ev, lim[3] - ea]) / scale
            ghi = np.concatenate([lim[5] + mc, lim[2] - ev, lim[4] - ea]) / scale
            blo = np.concatenate([np.full(n, lim[0] - tg), glo])
            bup = np.concatenate([np.full(n, lim[1] - tg), ghi])
        blo = np.ascontiguousarray(np.clip(blo, -INF_CLIP, INF_CLIP))
        bup = np.ascontiguousarray(np.clip(bup, -INF_CLIP, INF_CLIP))
        t0 = time.perf_counter_ns()
        x, _, flag, dinfo = daqp.solve(H, f, Arows, bup, blo, sense)
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        internal[i] = (dinfo["setup_time"] + dinfo["solve_time"]) * 1e9
        d_iters[i] = dinfo["iterations"]
        statuses.append(int(flag))
        x = np.asarray(x, dtype=float)
        if x.shape == (n,) and np.all(np.isfinite(x)):
            jerk[i] = x if form == "jerk" else Minv @ (x - c)
        ok[i] = flag == 1
    return jerk, ok, times, [str(s) for s in statuses], {
        "time_with_data_prep": dist_us(prep),
        "internal_time_setup_plus_solve": dist_us(internal),   # DAQP's own C timer, no Python
        "iterations_mean": float(d_iters.mean()), "iterations_max": int(d_iters.max())}


# ---------------------------------------------------------------------------- OSQP codegen
_OSQP_DRIVER = r"""
/* written by quadmpc.bench: times the OSQP-generated embedded solver on a vector file */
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


def _osqp_codegen(cond: Condensed, probs: pset.ProblemSet, work: Path, tight: bool):
    """OSQP 1.x `codegen` (embedded mode 2, 'matrices'), compiled with gcc -O2 and timed in C.

    Returns (jerk, ok, times, statuses, info) or raises RuntimeError with the reason."""
    import osqp
    n = cond.n
    name = "tight" if tight else "default"
    folder = work / f"osqp_codegen_{name}"
    shutil.rmtree(folder, ignore_errors=True)
    P, q, A = _osqp_problem(cond)
    lo, hi = _osqp_lu(cond, probs.state[0], probs.target[0], probs.limits[0], clip=True)
    solver = osqp.OSQP()
    settings = _osqp_settings(tight)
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
            lo, hi = _osqp_lu(cond, probs.state[i], probs.target[i], probs.limits[i], clip=True)
            fh.write(lo.astype("<f8").tobytes())
            fh.write(hi.astype("<f8").tobytes())
    outp = work / f"osqp_codegen_{name}_out.bin"
    subprocess.run([str(exe), str(vec), str(outp)], check=True, capture_output=True)
    raw = outp.read_bytes()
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


# ============================================================================ Python API
def python_api(probs: pset.ProblemSet, n_calls: int, batch_reps: int) -> dict:
    """AxisMPC.solve per call on (a spread subset of) every problem; solve_batch on the
    problems that share a limit box (the random part: a batch takes one box, and every
    flight problem has its own v_max)."""
    mpc = AxisMPC("float64")
    m = len(probs)
    idx = np.arange(m) if n_calls >= m else np.linspace(0, m - 1, n_calls).round().astype(int)
    st = probs.state[idx].tolist()
    tg = probs.target[idx].tolist()
    lims = probs.subset(idx).axis_limits()
    for i in range(min(200, len(idx))):        # warm-up
        mpc.solve(*st[i], tg[i], lims[i])
    ns = np.empty(len(idx))
    call_jerk = np.empty((len(idx), mpc.horizon))
    call_status = np.empty(len(idx), int)
    clock = time.perf_counter_ns
    for i in range(len(idx)):
        s = st[i]
        t0 = clock()
        sol = mpc.solve(s[0], s[1], s[2], tg[i], lims[i])
        ns[i] = clock() - t0
        call_jerk[i], call_status[i] = sol.jerk, sol.status
    groups = list(probs.groups())
    bidx = np.concatenate([g for _, g in groups]) if groups else np.zeros(0, int)
    jerk = np.empty((m, mpc.horizon))
    status = np.empty(m, int)
    for lim, gidx in groups:                  # warm-up + the answers for the C comparison
        sol = mpc.solve_batch(probs.state[gidx], probs.target[gidx], lim)
        jerk[gidx], status[gidx] = sol.jerk, sol.status
    t0 = time.perf_counter()
    for _ in range(batch_reps):
        for lim, gidx in groups:
            mpc.solve_batch(probs.state[gidx], probs.target[gidx], lim)
    elapsed = time.perf_counter() - t0
    nb = int(bidx.size)
    batch = {"problems": nb, "passes": batch_reps, "total_s": elapsed,
             "scope": "problems sharing a limit-table box (random part)",
             "mean_us": elapsed / (nb * batch_reps) * 1e6 if nb else None,
             "solves_per_s": nb * batch_reps / elapsed if nb and elapsed > 0 else None}
    return {"solve_per_call": dist_us(ns), "solve_per_call_ns": ns, "solve_per_call_idx": idx,
            "solve_batch": batch, "call_jerk": call_jerk, "call_status": call_status,
            "batch_idx": bidx, "batch_jerk": jerk[bidx], "batch_status": status[bidx]}


def _throughput_worker(args):
    state, target, lim_rows, lid, reps, barrier = args
    from .limits import AxisLimits
    mpc = AxisMPC("float64")
    table = [AxisLimits(*row) for row in lim_rows]
    groups = [(table[k], np.flatnonzero(lid == k)) for k in range(len(table))]
    groups = [(l, g, np.ascontiguousarray(state[g]), np.ascontiguousarray(target[g]))
              for l, g in groups if g.size]
    barrier.wait()
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(reps):
        for lim, _, s, t in groups:
            mpc.solve_batch(s, t, lim)
    return time.perf_counter() - t0, time.process_time() - c0


def throughput(probs: pset.ProblemSet, reps: int) -> dict:
    """solve_batch throughput in 1 and 2 worker processes (each does the shared-box problems,
    i.e. the random part, `reps` times)."""
    ctx = mp.get_context("fork")
    rows = [l.as_tuple() for l in probs.limit_table]
    m = int(np.count_nonzero(probs.limit_id >= 0))
    out = {"problems_per_worker": m * reps, "start_method": "fork",
           "scope": "problems sharing a limit-table box (random part)"}
    if m == 0:
        return out
    for workers in (1, 2):
        with ctx.Manager() as manager:
            barrier = manager.Barrier(workers)
            with ctx.Pool(workers) as pool:
                args = [(probs.state, probs.target, rows, probs.limit_id, reps, barrier)] * workers
                times = pool.map(_throughput_worker, args)
        wall = max(t[0] for t in times)
        out[f"workers_{workers}"] = {"elapsed_s": [t[0] for t in times], "cpu_s": [t[1] for t in times],
                                     "solves_per_s": workers * m * reps / wall,
                                     "solves_per_cpu_s": m * reps / float(np.mean([t[1] for t in times]))}
    out["speedup_2_vs_1"] = out["workers_2"]["solves_per_s"] / out["workers_1"]["solves_per_s"]
    return out


# ============================================================================ report
def _fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, (int, np.integer)):
        return f"{x:,}"
    ax = abs(x)
    if ax == 0:
        return "0"
    if ax >= 1e5 or ax < 1e-3:
        return f"{x:.2e}"
    if ax >= 100:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def markdown(res: dict) -> str:
    mach = res["machine"]
    c64 = res["c"]["f64"]
    c64_med = c64["single"]["median_us"]
    c64_mean = c64["batch"]["mean_us"]
    sub_med = res["reference_subsample"]["c_f64_median_us_on_subsample"]
    fs = res.get("flight_step") or {}
    opt0 = OPT_LEVELS[0]
    lines = [
        f"# quadmpc benchmark ({res['problems']['count']:,} per-axis problems, seed {res['problems']['seed']}"
        f"{', quick' if res['quick'] else ''})",
        "",
        f"Machine: {mach['cpu_model']}, {mach['logical_cpus']} logical CPUs, {mach['gcc']}; "
        f"C built with `gcc {' '.join(CFLAGS)}` (and -O3 for the side-by-side table). Load average "
        f"at start / end: {res['load_average_at_start'][0]:.2f} / {res['load_average_at_end'][0]:.2f}. "
        f"Timer overhead (clock_gettime pair, included in every single-solve time, not subtracted): "
        f"{res['c']['timer']['overhead_median_ns']:.0f} ns. Whole run: {res['wall_s']:.0f} s.",
        "",
        "| solver | n | median µs | p99 µs | p99.9 µs | max µs | × C f64 | status | "
        "ok on ours-solved | max violation | rel. cost diff median / max | ours beaten |",
        "|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|",
    ]

    def agree_cells(a: dict) -> str:
        if not a:
            return "| | | |"
        beaten = a.get("n_solver_better", 0) + a.get("feasible_point_where_ours_infeasible", 0)
        return (f"{a['solver_ok_on_ours_solved']:,} / {a['ours_solved']:,} | {_fmt(a.get('max_violation'))} | "
                f"{_fmt(a.get('rel_cost_diff_median'))} / {_fmt(a.get('rel_cost_diff_max'))} | {beaten} |")

    for tag in INSTANCES:
        c = res["c"][tag]
        s = c["single"]
        sc = ", ".join(f"{k} {v:,}" for k, v in c["status_counts"].items() if v)
        agree = res["agreement"].get(f"c_{tag}", {})
        if "compared_with" in agree:
            cells = agree_cells(agree).replace("| ", f"| vs {agree['compared_with']}: ", 1)
        else:
            cells = (f"(reference) | {_fmt(agree.get('ours_max_violation_on_solved'))} | – | – |")
        lines.append(
            f"| quadmpc C {tag} ({INSTANCE_LABEL[tag]}), C timer per solve | {s['n']:,} | {_fmt(s['median_us'])} | "
            f"{_fmt(s['p99_us'])} | {_fmt(s['p999_us'])} | {_fmt(s['max_us'])} (slowest problem: "
            f"{_fmt(c['per_problem_min']['max_us'])}) | {_fmt(s['median_us'] / c64_med)} | {sc} | " + cells)
    for tag in INSTANCES:
        b = res["c"][tag]["batch"]
        lines.append(f"| quadmpc C {tag}, batch loop (mean, no timer) | {res['problems']['count']:,} × {b['passes']} | "
                     f"{_fmt(b['mean_us'])} (mean wall; CPU {_fmt(b.get('mean_cpu_us'))}) | | | | "
                     f"{_fmt(b['mean_us'] / c64_mean)} (of means) | | | | | |")
    py = res["python_api"]
    s = py["solve_per_call"]
    lines.append(f"| Python `AxisMPC.solve` (f64) | {s['n']:,} | {_fmt(s['median_us'])} | "
                 f"{_fmt(s['p99_us'])} | {_fmt(s['p999_us'])} | {_fmt(s['max_us'])} | "
                 f"{_fmt(s['median_us'] / c64_med)} | | | | | |")
    b = py["solve_batch"]
    if b.get("mean_us"):
        lines.append(f"| Python `solve_batch` (f64, mean; random part: shared limit boxes) | "
                     f"{b['problems']:,} × {b['passes']} | {_fmt(b['mean_us'])} (mean) | | | | "
                     f"{_fmt(b['mean_us'] / c64_mean)} (of means) | | | | | |")
    if fs:
        rp = fs["replay"]
        for tag in FLIGHT_INSTANCES:
            e = fs["c"][opt0][tag]
            d = e["all"]
            sc = ", ".join(f"{k} {v:,}" for k, v in e["status_counts"].items())
            same = (f"C replay = Python flight: {rp['s32_steps_identical_to_python_flight']:,} / {fs['steps']:,} steps bit-identical"
                    if tag == "s32" else f"status ≠ s32 on {rp['s64_status_differs_from_s32']:,} steps")
            lines.append(f"| **C flight step {tag}** (guidance + 3 axis solves + thrust/rate map), "
                         f"all path kinds | {d['n']:,} steps | {_fmt(d['median_us'])} | {_fmt(d['p99_us'])} | "
                         f"{_fmt(d['p999_us'])} | {_fmt(d['max_us'])} (slowest step: "
                         f"{_fmt(e['per_step_min']['max_us'])}) | {_fmt(d['median_us'] / c64_med)} | {sc} | "
                         f"{same} | | | |")
        for tag in FLIGHT_INSTANCES:
            d = fs["python_controller_step"][tag]["all"]
            lines.append(f"| **Python `Controller.step`** ({tag}) | {d['n']:,} steps | {_fmt(d['median_us'])} | "
                         f"{_fmt(d['p99_us'])} | {_fmt(d['p999_us'])} | {_fmt(d['max_us'])} | "
                         f"{_fmt(d['median_us'] / c64_med)} | | | | | |")
    for key, r in res["references"].items():
        if "error" in r:
            lines.append(f"| {r['label']} | – | – | – | – | – | – | not run: {r['error'][:160]} | | | | |")
            continue
        t = r["time"]
        sc = ", ".join(f"{k} {v:,}" for k, v in sorted(r["status_counts"].items(), key=lambda kv: -kv[1]))
        cells = agree_cells(r["agreement"])
        if r.get("compared_with", "f64") != "f64":
            cells = cells.replace("| ", f"| vs {r['compared_with']}: ", 1)
        lines.append(
            f"| {r['label']} | {t['n']:,} | {_fmt(t['median_us'])} | {_fmt(t['p99_us'])} | "
            f"{_fmt(t['p999_us'])} | {_fmt(t['max_us'])} | {_fmt(t['median_us'] / sub_med)} | {sc} | " + cells)
        for ikey, what in (("internal_time_setup_plus_solve", "setup + solve"),
                           ("internal_time_update_solve_polish", "update + solve + polish")):
            it_ = r.get("info", {}).get(ikey)
            if it_:
                lines.append(f"| ↳ same, solver's own C timer ({what}, no Python) | {it_['n']:,} | "
                             f"{_fmt(it_['median_us'])} | {_fmt(it_['p99_us'])} | {_fmt(it_['p999_us'])} | "
                             f"{_fmt(it_['max_us'])} | {_fmt(it_['median_us'] / sub_med)} | | | | | |")
    lines.append(f"| report (seed): CVXOPT from Python IDLE, i3-330M | – | "
                 f"{REPORT_MS_PER_ITERATION * 1e3:,.0f} (mean) | | | | "
                 f"{_fmt(REPORT_MS_PER_ITERATION * 1e3 / c64_med)} | other machine | | | | |")
    lines += [
        "",
        "× C f64: this row's median over the C f64 median on the same problems (reference "
        f"solvers: the {res['reference_subsample']['n']:,}-problem subsample, C f64 median there "
        f"{_fmt(sub_med)} µs; flight-step rows: one flight step over one f64 axis solve). Violation: largest "
        "exceedance of the p/v/a/j boxes after exact forward simulation of the solver's jerk "
        "(m, m/s, m/s², m/s³) over the problems the compared instance (f64 unless the cell says "
        "otherwise) reports `solved` and the solver reports ok. Relative cost difference: "
        f"(J_solver − J_ours) / max(J_ours, {COST_FLOOR:g}), on the compared instance's cost "
        "(report: Σ(target − p)²; smooth: plus the jerk term); negative = lower cost than ours. "
        f"Ours beaten: the solver's answer is feasible (≤ {FEAS_TOL:g}) with a cost lower than "
        f"ours by > {BETTER_REL:g} relative, or feasible where ours reports infeasible.",
        ""]

    cf = res.get("compiler_flags")
    if cf:
        o2, o3 = OPT_LEVELS[0], OPT_LEVELS[1]
        lines += [f"## Compiler flags: {o2} vs {o3} (same run, same problems)", "",
                  f"| code | {o2} median µs | {o3} median µs | {o2} p99 | {o3} p99 | {o2} slowest | "
                  f"{o3} slowest | {o2} batch mean | {o3} batch mean | same answers |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
        for tag in INSTANCES:
            a, b_ = cf["axis"][tag][o2], cf["axis"][tag][o3]
            lines.append(f"| axis solve {tag} | {_fmt(a['median_us'])} | {_fmt(b_['median_us'])} | "
                         f"{_fmt(a['p99_us'])} | {_fmt(b_['p99_us'])} | {_fmt(a['slowest_problem_us'])} | "
                         f"{_fmt(b_['slowest_problem_us'])} | {_fmt(a['batch_mean_us'])} | "
                         f"{_fmt(b_['batch_mean_us'])} | {'yes' if cf['answers_identical_to_default'][o3][tag] else 'no'} |")
        if fs:
            for tag in FLIGHT_INSTANCES:
                a, b_ = fs["c"][o2][tag], fs["c"][o3][tag]
                same = fs["replay"]["opt_levels_identical_outputs"][o3][tag]
                lines.append(f"| flight step {tag} | {_fmt(a['all']['median_us'])} | {_fmt(b_['all']['median_us'])} | "
                             f"{_fmt(a['all']['p99_us'])} | {_fmt(b_['all']['p99_us'])} | "
                             f"{_fmt(a['per_step_min']['max_us'])} | {_fmt(b_['per_step_min']['max_us'])} | | | "
                             f"{'yes' if same else 'no'} |")
        lines += ["", "slowest: the largest per-problem (per-step) minimum over the timed passes. "
                  "Both builds also use " + " ".join(BASE_CFLAGS) + ".", ""]

    if fs:
        cgf = (res.get("callgrind") or {}).get("flight_step") or {}
        o2, o3 = OPT_LEVELS[0], OPT_LEVELS[1]
        lines += ["## Flight step by path kind", "",
                  "| path kind | steps | s32 C median µs | s32 C p99 | s32 slowest step | s32 C median -O3 | "
                  "s64 C median µs | s64 slowest step | Python `Controller.step` s32 median | "
                  "instr. / step s32 (callgrind) | instr. / step s64 |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for kind, d in fs["c"][o2]["s32"]["by_kind"].items():
            d3 = fs["c"][o3]["s32"]["by_kind"][kind]
            d64 = fs["c"][o2]["s64"]["by_kind"][kind]
            pyk = fs["python_controller_step"]["s32"]["by_kind"][kind]["single"]
            cg32 = ((cgf.get("s32") or {}).get("by_kind") or {}).get(kind, {})
            cg64 = ((cgf.get("s64") or {}).get("by_kind") or {}).get(kind, {})
            lines.append(f"| {kind} | {d['single']['n']:,} | {_fmt(d['single']['median_us'])} | "
                         f"{_fmt(d['single']['p99_us'])} | {_fmt(d['per_step_min']['max_us'])} | "
                         f"{_fmt(d3['single']['median_us'])} | {_fmt(d64['single']['median_us'])} | "
                         f"{_fmt(d64['per_step_min']['max_us'])} | {_fmt(pyk['median_us'])} | "
                         f"{_fmt(cg32.get('per_step_mean'), 4)} | {_fmt(cg64.get('per_step_mean'), 4)} |")
        rp = fs["replay"]
        lines += ["", f"{len(fs['dataset'])} recorded flights, {fs['steps']:,} flight steps; "
                  f"{fs['passes']['timed']} timed passes in C. Solver iterations per flight step "
                  f"(three axes, s32): mean {rp['solver_iterations_per_step_s32']['mean']:.1f}, max "
                  f"{rp['solver_iterations_per_step_s32']['max']}. The C s32 replay reproduces the "
                  f"Python flight's commands bit for bit on {rp['s32_steps_identical_to_python_flight']:,} "
                  f"of {fs['steps']:,} steps.", ""]

    for tag in ("f64", "s64"):
        it = res["c"][tag]["iterations"]
        lines += [f"## Iterations ({tag} C, active-set changes, both phases)", "",
                  f"mean {it['mean']:.1f}, median {it['median']:.0f}, p99 {it['p99']:.0f}, p99.9 "
                  f"{it['p999']:.0f}, max {it['max']} (cap {res['c'][tag]['max_iter_cap']}).", ""]
    for tag in ("f64", "s64"):
        bs = res["c"].get(f"{tag}_by_status")
        if bs:
            lines += [f"| C {tag} by status | problems | median µs | p99 µs | max µs | iterations mean / max |",
                      "|---|---:|---:|---:|---:|---:|"]
            for name, d in bs.items():
                lines.append(f"| {name} | {d['count']:,} | {_fmt(d['median_us'])} | {_fmt(d['p99_us'])} | "
                             f"{_fmt(d['max_us'])} | {d['iterations_mean']:.1f} / {d['iterations_max']} |")
            lines += ["", "(per-problem minimum over the timed passes)", ""]
    by = res["problems"].get("by_source")
    if by:
        lines += ["| source | problems | f64 solved / infeasible / max_iter | f64 iterations mean / max | "
                  "f64 median / slowest µs | s64 solved / infeasible / max_iter | s64 iterations mean / max | "
                  "s64 median / slowest µs |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for name, d in by.items():
            a, b_ = d["f64"], d["s64"]
            lines.append(f"| {name} | {d['count']:,} | {a['solved']:,} / {a['infeasible']:,} / {a['max_iter']:,} | "
                         f"{a['iterations_mean']:.1f} / {a['iterations_max']} | {_fmt(a['median_us'])} / "
                         f"{_fmt(a['slowest_us'])} | "
                         f"{b_['solved']:,} / {b_['infeasible']:,} / {b_['max_iter']:,} | "
                         f"{b_['iterations_mean']:.1f} / {b_['iterations_max']} | {_fmt(b_['median_us'])} / "
                         f"{_fmt(b_['slowest_us'])} |")
        lines += ["", "(times: per-problem minimum over the timed passes)", ""]

    tp = res["throughput"]
    if "workers_1" in tp:
        lines += ["## Throughput (`solve_batch`, f64, random part)", "",
                  f"1 process: {tp['workers_1']['solves_per_s']:,.0f} solves/s; 2 processes: "
                  f"{tp['workers_2']['solves_per_s']:,.0f} solves/s total ({tp['speedup_2_vs_1']:.2f}×). "
                  f"Per CPU-second of each worker: {tp['workers_1']['solves_per_cpu_s']:,.0f} (1 process), "
                  f"{tp['workers_2']['solves_per_cpu_s']:,.0f} (2 processes).", ""]

    cg = res["callgrind"]
    if cg.get("available"):
        lines += ["## Instructions per axis solve (callgrind, fixed subset of "
                  f"{cg['problems']} problems)", "",
                  "| instance | mean | median | max | instr. / iteration (fit) | fixed (fit) |",
                  "|---|---:|---:|---:|---:|---:|"]
        for tag in INSTANCES:
            e = cg.get(tag)
            if not e:
                continue
            lines.append(f"| {tag} | {e['per_solve_mean']:,.0f} | {_fmt(e.get('per_solve_median'))} | "
                         f"{_fmt(e.get('per_solve_max'))} | {_fmt(e.get('fit_instructions_per_iteration'))} | "
                         f"{_fmt(e.get('fit_instructions_fixed'))} |")
        top = cg["f64"].get("self_cost_by_function") or []
        if top:
            lines += ["", "f64 self cost: " + ", ".join(f"`{f['function']}` {f['percent']:.0f} %"
                                                        for f in top[:6]) + "."]
        cgf = cg.get("flight_step")
        if cgf and cgf.get("available"):
            lines += ["", "Instructions per flight step (callgrind, the report flights of "
                      + ", ".join(f"{f['kind']} ({f['steps']} steps)" for f in cgf["flights"]) + "):", "",
                      "| instance | mean (exact) | median of the even sample | max over measured steps | at |",
                      "|---|---:|---:|---:|---|"]
            for tag in FLIGHT_INSTANCES:
                e = cgf[tag]
                w = e["sampled_max_step"]
                lines.append(f"| {tag} | {e['per_step_mean']:,.0f} | {e['sampled_even_median']:,.0f} | "
                             f"{e['sampled_max']:,} | {w['kind']} step {w['step']}, "
                             f"{w['solver_iterations']} solver iterations |")
            lines += ["", f"Per-step counts: {cgf['selection']} ({cgf['s32']['sampled_steps']} steps)."]
        lines.append("")
    else:
        lines += [f"callgrind: not run ({cg.get('reason')})", ""]

    lines += ["## Targets", "", "| target | measured | met |", "|---|---|---|"]
    for t in res["targets"]:
        lines.append(f"| {t['target']} | {t['measured']} | {'yes' if t['met'] else 'no'} |")
    lines.append("")
    return "\n".join(lines)


def plot_latency(path: Path, series: dict) -> None:
    """Two panels, log x: the empirical CDF of every solver, and histograms of the fast ones."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    data = {k: np.sort(np.asarray(v, float) * 1e-3) for k, v in series.items() if len(v)}
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 9))
    cmap = plt.get_cmap("tab10")
    styles = ["-", "--", "-.", ":"]
    for i, (label, us) in enumerate(data.items()):
        y = np.arange(1, us.size + 1) / us.size
        ax1.step(us, y, where="post", color=cmap(i % 10), linestyle=styles[(i // 10) % 4],
                 linewidth=1.5, label=f"{label} (n={us.size:,}, median {np.median(us):.3g} µs)")
    ax1.set_xscale("log")
    ax1.set_xlabel("latency per call: axis solve, or flight step (C flight step, Controller.step) [µs] (log)")
    ax1.set_ylabel("fraction of calls ≤ latency")
    ax1.set_title("Latency, empirical CDF (axis solves: same problem set, references on a subsample; "
                  "flight steps: recorded flights)", fontsize=9)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=7, loc="lower right")
    fast = [k for k, us in data.items() if np.median(us) < 30.0]
    allfast = np.concatenate([data[k] for k in fast]) if fast else np.array([1.0])
    bins = np.logspace(np.log10(max(allfast.min() * 0.8, 1e-2)), np.log10(max(allfast.max(), 1.0) * 1.2), 90)
    for i, (label, us) in enumerate(data.items()):
        if label in fast:
            ax2.hist(us, bins=bins, weights=np.full(us.size, 1.0 / us.size), histtype="step",
                     linewidth=1.5, color=cmap(i % 10), linestyle=styles[(i // 10) % 4], label=label)
    ax2.set_xscale("log")
    ax2.set_xlabel("latency per call [µs] (log)")
    ax2.set_ylabel("fraction of calls per bin")
    ax2.set_title("Histogram of the rows with median < 30 µs")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _json_clean(obj):
    if isinstance(obj, dict):
        return {str(k): _json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _json_clean(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


# ============================================================================ flight step
def flight_step_bench(records, fexes: dict, work: Path, reps: int, py_passes: int) -> dict:
    """Time the C flight step (every opt level in fexes) and Controller.step on the recorded
    flight-step inputs; check that the C replay reproduces the recorded commands."""
    fbin = write_flight_binary(work / "flights.bin", records)
    steps = int(sum(r.steps for r in records))
    kinds = np.concatenate([np.full(r.steps, r.spec.kind, dtype=object) for r in records])
    kind_names = list(dict.fromkeys(r.spec.kind for r in records))
    expected = recorded_outputs(records)
    out: dict = {
        "dataset": [{"kind": r.spec.kind, "variant": r.spec.variant, "seed": r.spec.seed,
                     "steps": r.steps, "wind": r.spec.wind, "noise": r.spec.noise,
                     "start": list(r.spec.start), **r.spec.description} for r in records],
        "steps": steps,
        "inputs": "the (p, v, a, R) every Controller.step call of the recorded closed-loop "
                  "flights received (float32 smooth flight, DEFAULT_VEHICLE, L = 5 m); replayed "
                  "in order from guidance_init at the start position, identical in every pass",
        "c": {}, "harness_cmd": {}}

    def dists(single, best):
        d = {"all": dist_us(single), "per_step_min": dist_us(best), "by_kind": {}}
        for kind in kind_names:
            msk = kinds == kind
            d["by_kind"][kind] = {"single": dist_us(single[msk]), "per_step_min": dist_us(best[msk])}
        return d

    runs = {}
    for opt, exe in fexes.items():
        r = run_flight_harness(exe, fbin, work, steps, reps, f"_{opt.strip('-')}")
        runs[opt] = r
        out["harness_cmd"][opt] = r["cmd"]
        out["timer"] = r["json"].get("timer")
        out["passes"] = r["json"].get("passes")
        out["c"][opt] = {}
        for tag in FLIGHT_INSTANCES:
            e = dists(r["single_ns"][tag], r["min_ns"][tag])
            meta = r["json"]["instances"][tag]
            e["status_counts"] = {k: v for k, v in meta["status_counts"].items() if v}
            e["path_errors"] = meta["path_errors"]
            out["c"][opt][tag] = e
    o2 = runs[OPT_LEVELS[0]]["outputs"]
    it = o2["s32"][:, 11]
    same = np.all(o2["s32"][:, :11] == expected, axis=1)
    out["replay"] = {
        "s32_steps_identical_to_python_flight": int(same.sum()),
        "s32_max_abs_diff_to_python_flight": float(np.max(np.abs(o2["s32"][:, :11] - expected))),
        "s64_status_differs_from_s32": int((o2["s64"][:, 10] != o2["s32"][:, 10]).sum()),
        "s64_vs_s32_max_abs_jerk_diff": float(np.max(np.abs(o2["s64"][:, 4:7] - o2["s32"][:, 4:7]))),
        "s64_vs_s32_median_abs_jerk_diff": float(np.median(np.abs(o2["s64"][:, 4:7] - o2["s32"][:, 4:7]))),
        "opt_levels_identical_outputs": {opt: {tag: bool(np.array_equal(runs[opt]["outputs"][tag], o2[tag]))
                                               for tag in FLIGHT_INSTANCES} for opt in runs},
        "solver_iterations_per_step_s32": {"mean": float(it.mean()), "max": int(it.max())},
        "guidance_modes": {str(k): int(v) for k, v in zip(*np.unique(
            np.concatenate([r.guidance_mode for r in records]), return_counts=True))},
    }
    py = {}
    for tag in FLIGHT_INSTANCES:
        precision = INSTANCE_OF[tag][0]
        t = controller_step_times(records, precision, py_passes)
        if tag == "s32":
            py_raw = t["single_ns"]
        d = dists(t["single_ns"], t["min_ns"])
        d["passes"] = py_passes
        d["jerk_identical_to_recording"] = (t["jerk_identical_to_recording"]
                                            if precision == records[0].precision else None)
        py[tag] = d
    out["python_controller_step"] = py
    out["_single_ns"] = {**{f"C flight step {tag} (3 axes + guidance)": runs[OPT_LEVELS[0]]["single_ns"][tag]
                            for tag in FLIGHT_INSTANCES},
                         "Python Controller.step (s32)": py_raw}
    out["python_timing_scope"] = ("perf_counter_ns around Controller.step(p, v, a, R) with numpy "
                                  "inputs (argument checks, cffi marshalling, the C step, the "
                                  "Command with the three axis plans)")
    return out


# ============================================================================ run
def _c_brief(entry: dict) -> dict:
    return {"median_us": entry["single"]["median_us"], "p99_us": entry["single"]["p99_us"],
            "max_us": entry["single"]["max_us"],
            "per_problem_min_median_us": entry["per_problem_min"]["median_us"],
            "slowest_problem_us": entry["per_problem_min"]["max_us"],
            "batch_mean_us": entry["batch"]["mean_us"]}


def run(out_dir: Path, n_problems: int = 100_000, seed: int = 0, quick: bool = False) -> dict:
    """Run the whole benchmark once; write bench.json, bench.md and latency.png into out_dir."""
    missing = [p for p in (GENERATED, HARNESS_SRC, FLIGHT_HARNESS_SRC) if not p.exists()]
    if missing:
        raise SystemExit("quadmpc bench compiles the generated C and the C harnesses with gcc, "
                         "so it runs from a source checkout (git clone; pip install -e "
                         f"'.[test]'); not found: {', '.join(map(str, missing))}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    work = out_dir / "build"
    work.mkdir(exist_ok=True)
    t_start = time.perf_counter()
    log = lambda msg: print(f"[bench {time.perf_counter() - t_start:6.1f} s] {msg}", file=sys.stderr, flush=True)  # noqa: E731

    res: dict = {"quick": bool(quick), "machine": machine_info(), "flight_step": None,
                 "load_average_at_start": list(os.getloadavg())}
    log(f"generating {n_problems:,} problems (seed {seed}): flying the closed loop")
    t0 = time.perf_counter()
    probs = pset.generate(n_problems, seed)
    gen_s = time.perf_counter() - t0
    m = len(probs)
    pbin = pset.write_binary(work / "problems.bin", probs)
    mpc = AxisMPC("float64")
    n = mpc.horizon
    cond = Condensed(n, mpc.dt)
    w_smooth = jerk_weight("s64")

    log(f"building the C harnesses ({', '.join(OPT_LEVELS)})")
    exes, fexes = {}, {}
    for opt in OPT_LEVELS:
        exes[opt], fexes[opt] = build_harnesses(work / opt.strip("-"), opt)
    reps = 1 if quick else 3
    runs_c = {}
    for opt in OPT_LEVELS:
        log(f"C axis harness {opt}: {', '.join(INSTANCES)}")
        runs_c[opt] = run_harness(exes[opt], pbin, work, m, n, reps, f"_{opt.strip('-')}")
    h = runs_c[OPT_LEVELS[0]]
    hj = h["json"]
    res["c"] = {"harness_cmd": h["cmd"], "build": f"gcc {' '.join(CFLAGS)} -g -Igenerated generated/*.c "
                f"firmware_sim/c/bench_axis.c -lm", "timer": hj["timer"], "passes": hj["passes"],
                **{tag: hj[tag] for tag in INSTANCES}}
    res["compiler_flags"] = {
        "flags": {opt: f"gcc {opt} {' '.join(BASE_CFLAGS)}" for opt in OPT_LEVELS},
        "axis": {tag: {opt: _c_brief(runs_c[opt]["json"][tag]) for opt in OPT_LEVELS} for tag in INSTANCES},
        "answers_identical_to_default": {opt: {tag: bool(np.array_equal(runs_c[opt]["solutions"][tag][0],
                                                                        h["solutions"][tag][0]))
                                               for tag in INSTANCES} for opt in OPT_LEVELS}}
    for tag in INSTANCES:                             # annotate the worst cases with their problem
        for entry in hj[tag]["iterations"]["worst"] + hj[tag].get("slowest", []):
            i = entry["index"]
            entry.update({"source": pset.SOURCE_NAMES[probs.source[i]], "axis": pset.AXIS_NAMES[probs.axis[i]],
                          "state": probs.state[i].tolist(), "target": float(probs.target[i]),
                          "limits": probs.limits[i].tolist()})
    sols = h["solutions"]
    jerk64, status64, iters64 = sols["f64"]
    jerk_s64, status_s64, iters_s64 = sols["s64"]

    by_source = {}
    for k, name in enumerate(pset.SOURCE_NAMES):
        sel = probs.source == k
        if not sel.any():
            continue
        d = {"count": int(sel.sum())}
        for tag in ("f64", "s64"):
            _, st_, it_ = sols[tag]
            d[tag] = {"solved": int((st_[sel] == 0).sum()), "infeasible": int((st_[sel] == 1).sum()),
                      "max_iter": int((st_[sel] == 2).sum()), "iterations_mean": float(it_[sel].mean()),
                      "iterations_max": int(it_[sel].max()),
                      "median_us": float(np.median(h["min_ns"][tag][sel]) * 1e-3),
                      "slowest_us": float(np.max(h["min_ns"][tag][sel]) * 1e-3)}
        by_source[name] = d
    for tag in ("f64", "s64"):
        _, st_, it_ = sols[tag]
        by_status = {}
        for code in sorted(set(st_.tolist())):
            sel = st_ == code
            us = h["min_ns"][tag][sel] * 1e-3
            by_status[STATUS_NAMES.get(code, str(code))] = {
                "count": int(sel.sum()), "median_us": float(np.median(us)),
                "p99_us": float(np.percentile(us, 99)), "max_us": float(us.max()),
                "iterations_mean": float(it_[sel].mean()), "iterations_max": int(it_[sel].max())}
        res["c"][f"{tag}_by_status"] = by_status
    flight = probs.source < pset.N_FLIGHT_SOURCES
    state_out_v = np.abs(probs.state[:, 1]) > probs.limits[:, 2]
    res["problems"] = {"count": m, "seed": seed, "generation_s": gen_s,
                       "by_source": by_source, "by_axis": {a: int((probs.axis == i).sum())
                                                           for i, a in enumerate(pset.AXIS_NAMES)},
                       "flight_problems": int(flight.sum()),
                       "flight_states_outside_velocity_box": int((state_out_v & flight).sum()),
                       "flight_v_max_scaled": int((flight & (probs.limits[:, 2] < np.where(
                           probs.axis == 2, pset.flight_vehicle().v_max_z,
                           pset.flight_vehicle().v_max_xy))).sum()),
                       "flights": list(probs.flights),
                       "file_format": "see quadmpc/problem_set.py (magic QMPCPRB1, M x 10 float64)"}

    # our own instances: feasibility, and float32 vs float64 of the same cost
    agree: dict = {}
    agree["c_f64"] = agreement(cond, probs, jerk64, status64 == 0, jerk64, status64)
    agree["c_s64"] = agreement(cond, probs, jerk_s64, status_s64 == 0, jerk_s64, status_s64, w_smooth)
    for tag, ref, w in (("f32", "f64", 0.0), ("s32", "s64", w_smooth)):
        jr, sr, _ = sols[ref]
        jt, stt, _ = sols[tag]
        agree[f"c_{tag}"] = agreement(cond, probs, jt, stt == 0, jr, sr, w)
        agree[f"c_{tag}"]["compared_with"] = ref
        agree[f"c_{tag}"]["status_differs"] = int((stt != sr).sum())
    agree["c_s64"]["status_differs_from_f64"] = int((status_s64 != status64).sum())

    log("Python API")
    py = python_api(probs, m if not quick else min(m, 5000), 1 if quick else 3)
    cidx = py["solve_per_call_idx"]
    agree["python_solve_vs_c_f64_max_abs_jerk_diff"] = float(np.max(np.abs(py["call_jerk"] - jerk64[cidx])))
    agree["python_solve_vs_c_f64_status_differs"] = int((py["call_status"] != status64[cidx]).sum())
    bidx = py["batch_idx"]
    agree["python_batch_vs_c_f64_max_abs_jerk_diff"] = (float(np.max(np.abs(py["batch_jerk"] - jerk64[bidx])))
                                                        if bidx.size else 0.0)
    agree["python_batch_vs_c_f64_status_differs"] = int((py["batch_status"] != status64[bidx]).sum())
    res["python_api"] = {k: v for k, v in py.items()
                         if k not in ("batch_jerk", "batch_status", "solve_per_call_ns", "call_jerk",
                                      "call_status", "solve_per_call_idx", "batch_idx")}
    res["agreement"] = agree

    # reference solvers on a seeded subsample
    n_ref = min(m, 100 if quick else 2000)
    rng = np.random.default_rng(seed + 1)
    ridx = np.sort(rng.choice(m, size=n_ref, replace=False))
    sub = probs.subset(ridx)
    ours = {"f64": (jerk64[ridx], status64[ridx], 0.0), "s64": (jerk_s64[ridx], status_s64[ridx], w_smooth)}
    refs: dict = {}
    latency_series = {f"quadmpc C {tag}": h["single_ns"][tag] for tag in INSTANCES}
    latency_series["Python AxisMPC.solve (f64)"] = py["solve_per_call_ns"]
    solvers = [
        ("cvxopt_jerk", "CVXOPT `qp`, report's jerk-coordinate QP (Python)", "f64", lambda: _cvxopt_jerk(cond, sub)),
        ("cvxopt_statespace", "CVXOPT `qp`, state-space QP (u + states, Python)", "f64",
         lambda: _cvxopt_statespace(cond, sub)),
        ("cvxopt_jerk_smooth", f"CVXOPT `qp`, jerk-coordinate QP, smooth cost (+{w_smooth:g} Σj², Python)",
         "s64", lambda: _cvxopt_jerk(cond, sub, w_smooth)),
        ("osqp_tight", "OSQP Python, state-space, eps 1e-9 + polish", "f64", lambda: _osqp(cond, sub, True)),
        ("osqp_default", "OSQP Python, state-space, default settings", "f64", lambda: _osqp(cond, sub, False)),
        ("daqp_jerk", "DAQP `daqp.solve`, jerk-coordinate QP", "f64", lambda: _daqp(cond, sub, "jerk")),
        ("daqp_position", "DAQP `daqp.solve`, position coordinates (H = 2I, rows normalized)", "f64",
         lambda: _daqp(cond, sub, "position")),
        ("osqp_codegen_default", "OSQP generated C (embedded mode 2), default eps, timed in C", "f64",
         lambda: _osqp_codegen(cond, sub, work, False)),
        ("osqp_codegen_tight", "OSQP generated C (embedded mode 2), eps 1e-9, timed in C", "f64",
         lambda: _osqp_codegen(cond, sub, work, True)),
    ]
    for key, label, ref, fn in solvers:
        log(f"reference solver {key} on {n_ref} problems")
        try:
            out = fn()
        except Exception as exc:  # noqa: BLE001 - report, don't abort the benchmark
            refs[key] = {"label": label, "compared_with": ref, "error": f"{type(exc).__name__}: {exc}"}
            continue
        jerk, ok, times, statuses = out[:4]
        oj, os_, w = ours[ref]
        entry = {"label": label, "compared_with": ref, "n": n_ref, "time": dist_us(times),
                 "status_counts": {k: int(v) for k, v in zip(*np.unique(statuses, return_counts=True))},
                 "agreement": agreement(cond, sub, jerk, ok, oj, os_, w)}
        if len(out) > 4:
            entry["info"] = out[4]
        refs[key] = entry
        latency_series[key] = times
    res["references"] = refs
    res["reference_subsample"] = {"n": n_ref, "rng_seed": seed + 1,
                                  "ours_status_counts": _status_counts(status64[ridx]),
                                  "ours_s64_status_counts": _status_counts(status_s64[ridx]),
                                  "c_f64_median_us_on_subsample": float(np.median(h["single_ns"]["f64"][ridx]) * 1e-3),
                                  "c_s64_median_us_on_subsample": float(np.median(h["single_ns"]["s64"][ridx]) * 1e-3),
                                  "timing_scope": "CVXOPT: the solvers.qp call only (matrices prebuilt); "
                                                  "OSQP: update(l, u) + solve; DAQP: the daqp.solve call; "
                                                  "OSQP codegen: osqp_update_data_vec + osqp_solve timed in C"}

    log("throughput on 1 and 2 processes")
    res["throughput"] = throughput(probs, 1 if quick else 3)

    log("flight step: recording flights, C harness, Controller.step")
    fl_records = flight_step_dataset(seed, (0,) if quick else (0, 1, 2))
    fs = flight_step_bench(fl_records, fexes, work, 3 if quick else 10, 1 if quick else 3)
    for key, ns in fs.pop("_single_ns").items():
        latency_series[key] = ns
    res["flight_step"] = fs

    log("callgrind instruction counts")
    try:
        cg = callgrind_counts(exes[OPT_LEVELS[0]], work / "callgrind")
        if cg.get("available"):
            cg_records = ([r for r in fl_records if r.spec.variant == 0] if seed == CALLGRIND_SEED
                          else flight_step_dataset(CALLGRIND_SEED, (0,)))
            cg["flight_step"] = callgrind_flight(fexes[OPT_LEVELS[0]], work / "callgrind", cg_records)
    except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
        cg = {"available": False, "reason": f"{type(exc).__name__}: {exc}", "flight_step": None}
    res["callgrind"] = cg
    fs["callgrind"] = cg.get("flight_step")

    # ratios and targets
    c_med = res["c"]["f64"]["single"]["median_us"]
    ratios = {"python_solve_over_c_f64": res["python_api"]["solve_per_call"]["median_us"] / c_med,
              "report_60ms_over_c_f64 (different machine)": REPORT_MS_PER_ITERATION * 1e3 / c_med}
    for tag in INSTANCES[1:]:
        ratios[f"c_{tag}_over_c_f64"] = res["c"][tag]["single"]["median_us"] / c_med
    c_sub_med = res["reference_subsample"]["c_f64_median_us_on_subsample"]
    c_sub_mean = float(np.mean(h["single_ns"]["f64"][ridx]) * 1e-3)
    res["reference_subsample"]["c_f64_mean_us_on_subsample"] = c_sub_mean
    for key, r in refs.items():
        if "time" in r:
            ratios[f"{key}_over_c_f64"] = r["time"]["median_us"] / c_sub_med
            ratios[f"{key}_over_c_f64_means"] = r["time"]["mean_us"] / c_sub_mean
    if "time" in refs.get("cvxopt_jerk_smooth", {}):
        s_sub = res["reference_subsample"]["c_s64_median_us_on_subsample"]
        ratios["cvxopt_jerk_smooth_over_c_s64"] = refs["cvxopt_jerk_smooth"]["time"]["median_us"] / s_sub
    res["speedup_median_ratios"] = ratios
    worst = res["c"]["f64"]["per_problem_min"]["max_us"]
    targets = [
        {"target": "C float64 (f64) median ≤ 1 µs", "measured": f"{c_med:.3f} µs",
         "met": c_med <= TARGETS["c_f64_median_us"]},
        {"target": "C float64 (f64) worst ≤ 5 µs", "measured": f"{worst:.2f} µs (slowest problem, min of passes); "
         f"raw single-shot max {res['c']['f64']['single']['max_us']:.1f} µs", "met": worst <= TARGETS["c_f64_worst_us"]},
    ]
    flight_sel = probs.source < pset.N_FLIGHT_SOURCES
    if flight_sel.any():
        fw = float(np.max(h["min_ns"]["f64"][flight_sel]) * 1e-3)
        fmed = float(np.median(h["single_ns"]["f64"][flight_sel]) * 1e-3)
        targets.append({"target": "the same two on the closed-loop problems only (f64)",
                        "measured": f"median {fmed:.3f} µs, slowest problem {fw:.2f} µs",
                        "met": fmed <= TARGETS["c_f64_median_us"] and fw <= TARGETS["c_f64_worst_us"]})
    pys = fs["python_controller_step"]["s32"]["all"]["median_us"]
    targets.append({"target": "flight step from Python (Controller.step, s32) ≤ 20 µs",
                    "measured": f"{pys:.1f} µs median (C alone: "
                                f"{fs['c'][OPT_LEVELS[0]]['s32']['all']['median_us']:.2f} µs)",
                    "met": pys <= TARGETS["python_flight_step_us"]})
    if "time" in refs.get("cvxopt_jerk", {}):
        sp = ratios["cvxopt_jerk_over_c_f64"]
        spm = ratios["cvxopt_jerk_over_c_f64_means"]
        targets.append({"target": "≥ 10,000× faster than CVXOPT, same machine",
                        "measured": f"{sp:,.0f}× (medians), {spm:,.0f}× (means)",
                        "met": sp >= TARGETS["speedup_vs_cvxopt"]})
    rep = REPORT_MS_PER_ITERATION * 1e3 / c_med
    targets.append({"target": "≥ 10,000× faster than the report's 60 ms (other machine)",
                    "measured": f"{rep:,.0f}×", "met": rep >= TARGETS["speedup_vs_cvxopt"]})
    for key in ("daqp_position", "daqp_jerk", "osqp_default", "osqp_codegen_default"):
        if "time" in refs.get(key, {}):
            sp = ratios[f"{key}_over_c_f64"]
            how = "timed in C" if "codegen" in key else "its Python call"
            targets.append({"target": f"faster than {key} (median, {how})",
                            "measured": f"{sp:.2f}×", "met": sp > 1.0})
            for ikey in ("internal_time_setup_plus_solve", "internal_time_update_solve_polish"):
                it_ = refs[key].get("info", {}).get(ikey)
                if it_:
                    spi = it_["median_us"] / c_sub_med
                    ratios[f"{key}_internal_over_c_f64"] = spi
                    targets.append({"target": f"faster than {key} (median, its own C timer)",
                                    "measured": f"{spi:.2f}×", "met": spi > 1.0})
    res["targets"] = targets
    res["wall_s"] = time.perf_counter() - t_start
    res["load_average_at_end"] = list(os.getloadavg())

    log("writing bench.json, bench.md, latency.png")
    plot_latency(out_dir / "latency.png", latency_series)
    md = markdown(res)
    (out_dir / "bench.md").write_text(md)
    (out_dir / "bench.json").write_text(json.dumps(_json_clean(res), indent=2))
    print(md)
    return _json_clean(res)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output directory")
    ap.add_argument("--problems", type=int, default=None,
                    help="problem count (default 100,000; quick: 5,000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="small subsamples, single passes (< 30 s)")
    args = ap.parse_args(argv)
    n = args.problems if args.problems is not None else (5_000 if args.quick else 100_000)
    run(args.out, n_problems=n, seed=args.seed, quick=args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
