"""Timings measured from Python: the Python API (``AxisMPC.solve`` per call, ``solve_batch``),
``solve_batch`` throughput in one and two processes, and the flight step (the C flight step
timed by the flight harness, and ``Controller.step``) on recorded flights."""
from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from quadmpc import AxisMPC
from quadmpc.limits import AxisLimits

from . import formats, harness
from . import instances as bi
from .flights import replay_controller
from .problems import ProblemSet
from .stats import dist_us


# ============================================================================ Python API
def _axis_mpc(tag: str = "f64") -> AxisMPC:
    return AxisMPC(bi.precision(tag), instance=bi.instance(tag))


def python_api(probs: ProblemSet, n_calls: int, batch_reps: int, tag: str = "f64") -> dict:
    """AxisMPC.solve per call on (a spread subset of) every problem; solve_batch on the
    problems that share a limit box (the random part: a batch takes one box, and every
    flight problem has its own v_max)."""
    mpc = _axis_mpc(tag)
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
    state, target, lim_rows, lid, reps, barrier, tag = args
    mpc = _axis_mpc(tag)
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


def throughput(probs: ProblemSet, reps: int, tag: str = "f64") -> dict:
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
                args = [(probs.state, probs.target, rows, probs.limit_id, reps, barrier, tag)] * workers
                times = pool.map(_throughput_worker, args)
        wall = max(t[0] for t in times)
        out[f"workers_{workers}"] = {"elapsed_s": [t[0] for t in times], "cpu_s": [t[1] for t in times],
                                     "solves_per_s": workers * m * reps / wall,
                                     "solves_per_cpu_s": m * reps / float(np.mean([t[1] for t in times]))}
    out["speedup_2_vs_1"] = out["workers_2"]["solves_per_s"] / out["workers_1"]["solves_per_s"]
    return out


# ============================================================================ flight step
def controller_step_times(records, tag: str, passes: int) -> dict:
    """Controller.step per call (perf_counter_ns around the call), replaying the recorded
    inputs through a fresh Controller per flight; per-step minimum over `passes`."""
    clock = time.perf_counter_ns
    first, best, same = [], [], 0
    for rec in records:
        inputs = [(rec.p[i].copy(), rec.v[i].copy(), rec.a[i].copy(), rec.R[i].copy())
                  for i in range(rec.steps)]
        ns = np.full((passes, rec.steps), np.inf)
        jerk = np.empty((rec.steps, 3))
        for rep in range(passes):
            ctrl = replay_controller(rec, bi.precision(tag), bi.instance(tag))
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


def flight_step_bench(records, fexes: dict, work: Path, reps: int, py_passes: int) -> dict:
    """Time the C flight step (every opt level in fexes) and Controller.step on the recorded
    flight-step inputs; check that the C replay reproduces the recorded commands."""
    fbin = formats.write_flights(work / "flights.bin", records)
    steps = int(sum(r.steps for r in records))
    kinds = np.concatenate([np.full(r.steps, r.spec.kind, dtype=object) for r in records])
    kind_names = list(dict.fromkeys(r.spec.kind for r in records))
    expected = formats.recorded_outputs(records)
    out: dict = {
        "dataset": [{"kind": r.spec.kind, "variant": r.spec.variant, "seed": r.spec.seed,
                     "steps": r.steps, "wind": r.spec.wind, "noise": r.spec.noise,
                     "start": list(r.spec.start), **r.spec.description} for r in records],
        "steps": steps,
        "inputs": "the (p, v, a, R) every Controller.step call of the recorded closed-loop "
                  f"flights received ({records[0].precision} {records[0].cost} flight, "
                  "scenarios.report_vehicle(), L = "
                  f"{records[0].controller['L']:g} m, control period {records[0].dt:g} s); "
                  "replayed in order from guidance_init at the start position, identical in "
                  "every pass",
        "output_fields": list(formats.FLIGHT_OUT_FIELDS),
        "c": {}, "harness_cmd": {}}

    def dists(single, best):
        d = {"all": dist_us(single), "per_step_min": dist_us(best), "by_kind": {}}
        for kind in kind_names:
            msk = kinds == kind
            d["by_kind"][kind] = {"single": dist_us(single[msk]), "per_step_min": dist_us(best[msk])}
        return d

    # Two rounds per opt level, in alternating order (O2 O3 O3 O2): the first process of the
    # stage was seen running up to 1.8x slow (a cold machine, not the code). Per level the
    # round with the smaller wall time gives the single-pass times, and the per-step minimum
    # is taken over both rounds.
    rounds: dict = {opt: [] for opt in fexes}
    order = list(fexes) + list(fexes)[::-1]
    for k, opt in enumerate(order):
        rounds[opt].append(harness.run_flight_harness(fexes[opt], fbin, work, steps, reps,
                                                      f"_{opt.strip('-')}_{k}"))
    runs = {}
    for opt, exe in fexes.items():
        rs = rounds[opt]
        walls = [sum(i["wall_s"] for i in x["json"]["instances"].values()) for x in rs]
        r = dict(rs[int(np.argmin(walls))])
        r["min_ns"] = {tag: np.minimum.reduce([x["min_ns"][tag] for x in rs]) for tag in r["min_ns"]}
        r["rounds_wall_s"] = walls
        runs[opt] = r
        if any(not np.array_equal(x["outputs"][tag], rs[0]["outputs"][tag])
               for x in rs for tag in rs[0]["outputs"]):
            raise RuntimeError(f"bench_flight {opt}: two rounds gave different commands")
        out["harness_cmd"][opt] = r["cmd"]
        out.setdefault("rounds_wall_s", {})[opt] = r["rounds_wall_s"]
        out["timer"] = r["json"].get("timer")
        out["passes"] = r["json"].get("passes")
        out["c"][opt] = {}
        for tag in bi.FLIGHT_INSTANCES:
            e = dists(r["single_ns"][tag], r["min_ns"][tag])
            meta = r["json"]["instances"][tag]
            e["status_counts"] = {k: v for k, v in meta["status_counts"].items() if v}
            for key in ("path_errors", "config_errors", "error_steps", "health_counts"):
                e[key] = meta[key]
            out["c"][opt][tag] = e
    o2 = runs[harness.OPT_LEVELS[0]]["outputs"]
    col = formats.OUT
    it = o2["s32"][:, col["iterations"]]
    status, jerk = col["status"], slice(col["jx"], col["jz"] + 1)
    same = np.all(o2["s32"] == expected, axis=1)
    out["replay"] = {
        "compared_fields": list(formats.FLIGHT_OUT_FIELDS),
        "s32_steps_identical_to_python_flight": int(same.sum()),
        "s32_max_abs_diff_to_python_flight": float(np.max(np.abs(o2["s32"] - expected))),
        "s64_status_differs_from_s32": int((o2["s64"][:, status] != o2["s32"][:, status]).sum()),
        "s64_vs_s32_max_abs_jerk_diff": float(np.max(np.abs(o2["s64"][:, jerk] - o2["s32"][:, jerk]))),
        "s64_vs_s32_median_abs_jerk_diff": float(np.median(np.abs(o2["s64"][:, jerk] - o2["s32"][:, jerk]))),
        "opt_levels_identical_outputs": {opt: {tag: bool(np.array_equal(runs[opt]["outputs"][tag], o2[tag]))
                                               for tag in bi.FLIGHT_INSTANCES} for opt in runs},
        "solver_iterations_per_step_s32": {"mean": float(it.mean()), "max": int(it.max())},
        "guidance_modes": {str(k): int(v) for k, v in zip(*np.unique(
            np.concatenate([r.guidance_mode for r in records]), return_counts=True))},
    }
    py = {}
    py_raw = None
    for tag in bi.FLIGHT_INSTANCES:
        t = controller_step_times(records, tag, py_passes)
        if tag == "s32":
            py_raw = t["single_ns"]
        d = dists(t["single_ns"], t["min_ns"])
        d["passes"] = py_passes
        d["jerk_identical_to_recording"] = (t["jerk_identical_to_recording"]
                                            if bi.precision(tag) == records[0].precision else None)
        py[tag] = d
    out["python_controller_step"] = py
    out["_single_ns"] = {**{f"C flight step {tag} (3 axes + guidance)":
                            runs[harness.OPT_LEVELS[0]]["single_ns"][tag] for tag in bi.FLIGHT_INSTANCES},
                         "Python Controller.step (s32)": py_raw}
    out["python_timing_scope"] = ("perf_counter_ns around Controller.step(p, v, a, R) with numpy "
                                  "inputs (argument checks, cffi marshalling, the C step, the "
                                  "Command with the three axis plans)")
    return out
