"""`make bench` / `quadmpc bench`: one benchmark run, end to end (see the package docstring and
docs/benchmark.md). ``run(out_dir, ...)`` returns the bench.json content; ``main(argv)`` is
the command line."""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import click
import numpy as np

from .lineup import reference_solvers
from .. import reference
from . import callgrind, formats, harness, peer, timing
from . import instances as bi
from . import problems as pset
from .flights import flight_step_dataset, flight_vehicle
from .report import write_outputs
from .stats import STATUS_NAMES, dist_us, status_counts
from .targets import peer_targets, ratios_and_targets
from ..machine import cpu_mhz, cpu_model
from quadmpc import ArgumentError

from ..outputs import out_dir as out_dir_arg

OPT_LEVELS = harness.OPT_LEVELS
#: problem counts: full run, --quick; reference subsample (full, quick)
DEFAULT_PROBLEMS, QUICK_PROBLEMS = 100_000, 5_000
REFERENCE_SAMPLE, QUICK_REFERENCE_SAMPLE = 2_000, 100


def machine_info() -> dict:
    cpu, mhz = cpu_model(), cpu_mhz()
    gcc = "unknown"
    try:
        gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                             check=True).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError):
        pass
    return {"cpu_model": cpu, "cpu_mhz": mhz, "logical_cpus": os.cpu_count(),
            "platform": platform.platform(), "python": platform.python_version(), "gcc": gcc}


def _c_brief(entry: dict) -> dict:
    return {"median_us": entry["single"]["median_us"], "p99_us": entry["single"]["p99_us"],
            "max_us": entry["single"]["max_us"],
            "per_problem_min_median_us": entry["per_problem_min"]["median_us"],
            "slowest_problem_us": entry["per_problem_min"]["max_us"],
            "batch_mean_us": entry["batch"]["mean_us"]}


# ============================================================================ stages
def axis_results(runs_c: dict, probs: pset.ProblemSet) -> tuple[dict, dict]:
    """res["c"] and res["compiler_flags"] from the axis harness runs (one per opt level)."""
    h = runs_c[OPT_LEVELS[0]]
    hj = h["json"]
    c = {"harness_cmd": h["cmd"], "build": harness.build_command(OPT_LEVELS[0], harness.AXIS_SRC),
         "instances": {tag: bi.c_function(tag, "axis_solve") for tag in bi.INSTANCES},
         "timer": hj["timer"], "passes": hj["passes"], **{tag: hj[tag] for tag in bi.INSTANCES}}
    flags = {
        "flags": {opt: f"gcc {opt} {' '.join(harness.BASE_CFLAGS)}" for opt in OPT_LEVELS},
        "axis": {tag: {opt: _c_brief(runs_c[opt]["json"][tag]) for opt in OPT_LEVELS}
                 for tag in bi.INSTANCES},
        "answers_identical_to_default": {opt: {tag: bool(np.array_equal(runs_c[opt]["solutions"][tag][0],
                                                                        h["solutions"][tag][0]))
                                               for tag in bi.INSTANCES} for opt in OPT_LEVELS}}
    for tag in bi.INSTANCES:                          # annotate the worst cases with their problem
        for entry in hj[tag]["iterations"]["worst"] + hj[tag].get("slowest", []):
            i = entry["index"]
            entry.update({"source": pset.SOURCE_NAMES[probs.source[i]], "axis": pset.AXIS_NAMES[probs.axis[i]],
                          "state": probs.state[i].tolist(), "target": float(probs.target[i]),
                          "limits": probs.limits[i].tolist()})
    sols = h["solutions"]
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
        c[f"{tag}_by_status"] = by_status
    return c, flags


def problem_summary(probs: pset.ProblemSet, h: dict, seed: int, gen_s: float) -> dict:
    sols = h["solutions"]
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
    flight = probs.source < pset.N_FLIGHT_SOURCES
    state_out_v = np.abs(probs.state[:, 1]) > probs.limits[:, 2]
    vehicle = flight_vehicle()
    box_v = np.where(probs.axis == 2, vehicle.v_max_z, vehicle.v_max_xy)
    return {"count": len(probs), "seed": seed, "generation_s": gen_s,
            "by_source": by_source,
            "by_axis": {a: int((probs.axis == i).sum()) for i, a in enumerate(pset.AXIS_NAMES)},
            "flight_problems": int(flight.sum()),
            "flight_states_outside_velocity_box": int((state_out_v & flight).sum()),
            "flight_v_max_scaled": int((flight & (probs.limits[:, 2] < box_v)).sum()),
            "flights": list(probs.flights),
            "file_format": "see quadmpc_tools/bench/formats.py (magic QMPCPRB1, M x 10 float64)"}


def own_agreement(cond, probs, sols: dict, w_smooth: float, w_report: float) -> dict:
    """Our own instances: feasibility, and float32 vs float64 of the same cost."""
    jerk64, status64, _ = sols["f64"]
    jerk_s64, status_s64, _ = sols["s64"]
    agree = {"c_f64": reference.agreement(cond, probs, jerk64, status64 == 0, jerk64, status64,
                                           w_report),
             "c_s64": reference.agreement(cond, probs, jerk_s64, status_s64 == 0, jerk_s64,
                                           status_s64, w_smooth)}
    for tag, ref, w in (("f32", "f64", w_report), ("s32", "s64", w_smooth)):
        jr, sr, _ = sols[ref]
        jt, stt, _ = sols[tag]
        agree[f"c_{tag}"] = reference.agreement(cond, probs, jt, stt == 0, jr, sr, w)
        agree[f"c_{tag}"]["compared_with"] = ref
        agree[f"c_{tag}"]["status_differs"] = int((stt != sr).sum())
    agree["c_s64"]["status_differs_from_f64"] = int((status_s64 != status64).sum())
    return agree


def python_vs_c(py: dict, jerk64, status64) -> dict:
    cidx, bidx = py["solve_per_call_idx"], py["batch_idx"]
    return {
        "python_solve_vs_c_f64_max_abs_jerk_diff": float(np.max(np.abs(py["call_jerk"] - jerk64[cidx]))),
        "python_solve_vs_c_f64_status_differs": int((py["call_status"] != status64[cidx]).sum()),
        "python_batch_vs_c_f64_max_abs_jerk_diff": (float(np.max(np.abs(py["batch_jerk"] - jerk64[bidx])))
                                                    if bidx.size else 0.0),
        "python_batch_vs_c_f64_status_differs": int((py["batch_status"] != status64[bidx]).sum())}


def run_references(cond, sub, ours: dict, work: Path, w_smooth: float, log) -> tuple[dict, dict]:
    """Every reference solver on the subsample: entries for bench.json, latency series."""
    refs, series = {}, {}
    for key, label, ref, fn in reference_solvers(cond, sub, work, w_smooth, ours["f64"][2]):
        log(f"reference solver {key} on {len(sub)} problems")
        try:
            out = fn()
        except Exception as exc:  # noqa: BLE001 - report, don't abort the benchmark
            refs[key] = {"label": label, "compared_with": ref, "error": f"{type(exc).__name__}: {exc}"}
            continue
        jerk, ok, times, statuses = out[:4]
        oj, os_, w = ours[ref]
        entry = {"label": label, "compared_with": ref, "n": len(sub), "time": dist_us(times),
                 "status_counts": {k: int(v) for k, v in zip(*np.unique(statuses, return_counts=True))},
                 "agreement": reference.agreement(cond, sub, jerk, ok, oj, os_, w)}
        if len(out) > 4:
            entry["info"] = out[4]
        refs[key] = entry
        series[key] = times
    return refs, series


def run_callgrind(exe: Path, fexe: Path, work: Path, seed: int, records) -> dict:
    try:
        cg = callgrind.callgrind_counts(exe, work)
        if cg.get("available"):
            cg_records = ([r for r in records if r.spec.variant == 0] if seed == callgrind.CALLGRIND_SEED
                          else flight_step_dataset(callgrind.CALLGRIND_SEED, (0,)))
            cg["flight_step"] = callgrind.callgrind_flight(fexe, work, cg_records)
    except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
        cg = {"available": False, "reason": f"{type(exc).__name__}: {exc}", "flight_step": None}
    return cg


# ============================================================================ run
#: the files of a run (staged and moved into --out together, with the harness builds in
#: build/); docs/benchmark.md
OUTPUTS = ("bench.json", "bench.md", "latency.png", "scaling.png")
#: seeds, as the other commands take them (numpy takes any non-negative int)
MAX_SEED = 2**32 - 1


def run(out_dir: Path, n_problems: int = DEFAULT_PROBLEMS, seed: int = 0, quick: bool = False,
        peer_horizons=peer.HORIZONS, m4f: bool = True,
        peer_scaling_problems: int | None = None) -> dict:
    """Run the whole benchmark once; write bench.json, bench.md and latency.png (and the
    harness builds, build/) into out_dir, all together or nothing (quadmpc_tools/outputs.py:
    the destinations checked first, a lock on out_dir, staged beside it).
    peer_horizons / peer_scaling_problems: the DAQP scaling set's horizons and size (default:
    peer.py's); m4f=False skips the QEMU instruction counts. A bad argument raises
    quadmpc.ArgumentError before anything is written."""
    from quadmpc.arguments import integer

    from ..outputs import RunOutput

    seed = integer("seed", seed, low=0, high=MAX_SEED)
    n_problems = integer("problems", n_problems, low=1, high=10**8)
    missing = harness.missing_sources()
    if missing:
        raise SystemExit("quadmpc bench compiles the drop in generated/ and the C harnesses in "
                         "firmware/bench/ with gcc, so it runs from a source checkout; not "
                         f"found: {', '.join(map(str, missing))}")
    bi.check_reference_cost()
    with RunOutput(Path(out_dir), expected=OUTPUTS) as staged:
        clean = _measure(staged.staging, n_problems, seed, quick, peer_horizons, m4f,
                         peer_scaling_problems)
        staged.commit()
    return clean


def _measure(out_dir: Path, n_problems: int, seed: int, quick: bool, peer_horizons, m4f: bool,
             peer_scaling_problems: int | None) -> dict:
    """The benchmark, written into ``out_dir`` (the staging directory of ``run``)."""
    work = out_dir / "build"
    work.mkdir(exist_ok=True)
    t_start = time.perf_counter()
    log = lambda msg: print(f"[bench {time.perf_counter() - t_start:6.1f} s] {msg}", file=sys.stderr, flush=True)  # noqa: E731

    res: dict = {"quick": bool(quick), "machine": machine_info(), "drop": bi.drop_info(),
                 "flight_step": None, "load_average_at_start": list(os.getloadavg())}
    log(f"generating {n_problems:,} problems (seed {seed}): flying the closed loop")
    t0 = time.perf_counter()
    probs = pset.generate(n_problems, seed)
    gen_s = time.perf_counter() - t0
    m = len(probs)
    pbin = formats.write_problems(work / "problems.bin", probs)
    cond = reference.Reference(bi.horizon(), bi.dt())
    w_smooth = bi.jerk_weight("s64")
    w_report = bi.jerk_weight("f64")      # the jerk floor

    log(f"building the C harnesses ({', '.join(OPT_LEVELS)})")
    exes, fexes = {}, {}
    for opt in OPT_LEVELS:
        exes[opt], fexes[opt] = harness.build_harnesses(work / opt.strip("-"), opt)
    reps = 1 if quick else 3
    runs_c = {}
    for opt in OPT_LEVELS:
        log(f"C axis harness {opt}: {', '.join(map(bi.c_name, bi.INSTANCES))}")
        runs_c[opt] = harness.run_axis_harness(exes[opt], pbin, work, m, reps, f"_{opt.strip('-')}")
    h = runs_c[OPT_LEVELS[0]]
    res["c"], res["compiler_flags"] = axis_results(runs_c, probs)
    res["problems"] = problem_summary(probs, h, seed, gen_s)
    sols = h["solutions"]
    jerk64, status64, _ = sols["f64"]
    jerk_s64, status_s64, _ = sols["s64"]
    agree = own_agreement(cond, probs, sols, w_smooth, w_report)

    log("Python API")
    py = timing.python_api(probs, m if not quick else min(m, QUICK_PROBLEMS), 1 if quick else 3)
    agree.update(python_vs_c(py, jerk64, status64))
    res["python_api"] = {k: v for k, v in py.items()
                         if k not in ("batch_jerk", "batch_status", "solve_per_call_ns", "call_jerk",
                                      "call_status", "solve_per_call_idx", "batch_idx")}
    res["agreement"] = agree

    # reference solvers on a seeded subsample
    n_ref = min(m, QUICK_REFERENCE_SAMPLE if quick else REFERENCE_SAMPLE)
    rng = np.random.default_rng(seed + 1)
    ridx = np.sort(rng.choice(m, size=n_ref, replace=False))
    sub = probs.subset(ridx)
    ours = {"f64": (jerk64[ridx], status64[ridx], w_report), "s64": (jerk_s64[ridx], status_s64[ridx], w_smooth)}
    latency_series = {f"quadmpc C {tag}": h["single_ns"][tag] for tag in bi.INSTANCES}
    latency_series["Python AxisMPC.solve (f64)"] = py["solve_per_call_ns"]
    res["references"], ref_series = run_references(cond, sub, ours, work, w_smooth, log)
    latency_series.update(ref_series)
    res["reference_subsample"] = {"n": n_ref, "rng_seed": seed + 1,
                                  "ours_status_counts": status_counts(status64[ridx]),
                                  "ours_s64_status_counts": status_counts(status_s64[ridx]),
                                  "c_f64_median_us_on_subsample": float(np.median(h["single_ns"]["f64"][ridx]) * 1e-3),
                                  "c_s64_median_us_on_subsample": float(np.median(h["single_ns"]["s64"][ridx]) * 1e-3),
                                  "timing_scope": "CVXOPT: the solvers.qp call only (matrices prebuilt); "
                                                  "OSQP: update(l, u) + solve; DAQP: the daqp.solve call; "
                                                  "OSQP codegen: osqp_update_data_vec + osqp_solve timed in C"}

    log("throughput on 1 and 2 processes")
    res["throughput"] = timing.throughput(probs, 1 if quick else 3)

    log("flight step: recording flights, C harness, Controller.step")
    fl_records = flight_step_dataset(seed, (0,) if quick else (0, 1, 2))
    fs = timing.flight_step_bench(fl_records, fexes, work, 3 if quick else 10, 1 if quick else 3)
    fs["build"] = harness.build_command(OPT_LEVELS[0], harness.FLIGHT_SRC)
    latency_series.update(fs.pop("_single_ns"))
    res["flight_step"] = fs

    log("callgrind instruction counts")
    res["callgrind"] = run_callgrind(exes[OPT_LEVELS[0]], fexes[OPT_LEVELS[0]], work / "callgrind",
                                     seed, fl_records)
    fs["callgrind"] = res["callgrind"].get("flight_step")

    log("peer: DAQP built from its C source, cold and warm; scaling N = "
        + ", ".join(map(str, peer_horizons)))
    res["peer"] = peer.run(probs, pbin, work, seed, quick, log, peer_horizons, m4f,
                           peer_scaling_problems)
    res["m4f_flight_step"] = (peer.m4f_flight_step(work, quick, log) if m4f else
                              {"available": False, "reason": "not requested (--no-m4f)"})

    res["speedup_median_ratios"], res["targets"] = ratios_and_targets(
        res, h["single_ns"], h["min_ns"], ridx, probs.source < pset.N_FLIGHT_SOURCES)
    res["targets"] += peer_targets(res)
    res["wall_s"] = time.perf_counter() - t_start
    res["load_average_at_end"] = list(os.getloadavg())

    log("writing bench.json, bench.md, latency.png")
    clean, md = write_outputs(out_dir, res, latency_series)
    print(md)
    return clean


# ============================================================================ command line
def parser(prog: str | None = None) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=prog or "python -m quadmpc_tools.bench",
        description="Time the generated per-axis MPC and the C flight step against DAQP "
                    "built from its C source (same process, cold and warm, N = 5..40), the "
                    "report's solver (CVXOPT) and other QP solvers; write bench.json, bench.md "
                    "and latency.png into --out (docs/benchmark.md).")
    ap.add_argument("--out", type=out_dir_arg, required=True, metavar="DIR",
                    help="output directory (created; the harness builds go to DIR/build)")
    ap.add_argument("--problems", type=int, default=None, metavar="N",
                    help=f"problem count (default {DEFAULT_PROBLEMS:,}; with --quick "
                         f"{QUICK_PROBLEMS:,})")
    ap.add_argument("--seed", type=int, default=0,
                    help=f"seed of the problem set and the recorded flights, 0..{MAX_SEED} "
                         "(default 0)")
    ap.add_argument("--peer-horizons", type=int, nargs="+", default=list(peer.HORIZONS),
                    metavar="N", help="horizons of the DAQP scaling set (default "
                                      f"{' '.join(map(str, peer.HORIZONS))})")
    ap.add_argument("--no-m4f", action="store_true",
                    help="skip the Cortex-M4F instruction counts (QEMU)")
    ap.add_argument("--quick", action="store_true",
                    help=f"short run: {QUICK_PROBLEMS:,} problems, single timed passes, "
                         f"{QUICK_REFERENCE_SAMPLE} reference problems, report flights only")
    return ap


def main(argv=None, prog: str | None = None) -> int:
    args = parser(prog).parse_args(argv)
    if args.problems is not None and args.problems < 1:
        parser(prog).error(f"--problems must be >= 1, got {args.problems}")
    n = args.problems if args.problems is not None else (QUICK_PROBLEMS if args.quick else DEFAULT_PROBLEMS)
    if any(h < 1 for h in args.peer_horizons):
        parser(prog).error(f"--peer-horizons must be >= 1, got {args.peer_horizons}")
    if not 0 <= args.seed <= MAX_SEED:
        parser(prog).error(f"--seed must be in 0..{MAX_SEED}, got {args.seed}")
    try:
        run(args.out, n_problems=n, seed=args.seed, quick=args.quick,
            peer_horizons=tuple(args.peer_horizons), m4f=not args.no_m4f)
    except ArgumentError as exc:          # e.g. --problems beyond its bound
        parser(prog).error(" ".join(str(exc).split()))
    except click.UsageError as exc:       # --out refused (taken names, the lock, unwritable)
        parser(prog).error(exc.format_message() if not isinstance(exc, click.BadParameter)
                           else f"--out: {exc.message}")
    except click.ClickException as exc:   # the outputs could not be moved in
        print(f"{parser(prog).prog}: error: {exc.format_message()}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
