"""The command line: every case on every airframe by both controllers, over a process pool,
then the table, its JSON and the figure written together into --out."""
from __future__ import annotations

import argparse
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ..outputs import RunOutput
from ..outputs import out_dir as out_dir_arg
from . import metrics, report, tasks
from .airframes import AIRFRAMES_SPEC
from .flights import PILOTS, fly
from .stamp import stamp

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "docs" / "measured"
NAME = "flight_peers"
OUTPUTS = tuple(f"{NAME}.{ext}" for ext in ("md", "json", "png"))


def _case(job: tuple) -> dict:
    """One flight in a worker: its figures, a trace for the figure, or the error it raised
    (reported as a diverged run, so one bad case never ends the comparison)."""
    pilot, airframe, task_name, quick = job
    task = tasks.by_name(task_name, quick)
    cpu = time.process_time()
    try:
        flight = fly(pilot, airframe, task)
        figs = metrics.figures(flight, task)
        trace = None
        if task.kind == "step":
            e = np.linalg.norm(flight["p"] - flight["ref"], axis=1)
            trace = (flight["t"][::10].tolist(), e[::10].tolist())
    except Exception as exc:                  # noqa: BLE001 - reported, never fatal
        figs = {**metrics.failed(f"{type(exc).__name__}: {exc}"),
                "traceback": traceback.format_exc(limit=3)}
        trace = None
    figs["cpu_s"] = time.process_time() - cpu
    return {"pilot": pilot, "airframe": airframe, "task": task_name, "figures": figs,
            "trace": trace}


def jobs_for(quick: bool, only: list[str] | None) -> list[tuple]:
    names = [t.name for t in (tasks.QUICK if quick else tasks.TASKS)]
    if only:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise SystemExit(f"unknown case(s) {unknown}; cases: {names}")
        names = [n for n in names if n in only]
    airframes = tasks.QUICK_AIRFRAMES if quick else tuple(AIRFRAMES_SPEC)
    out = [(p, a, n, quick) for a in airframes for n in names for p in PILOTS]
    # longest first (the Hummingbird's integration costs ~3x the Crazyflie's), for the pool
    cost = {n: tasks.by_name(n, quick).duration for n in names}
    return sorted(out, key=lambda j: -cost[j[2]] * (3 if j[1] == "hummingbird" else 1))


def run(out: Path, quick: bool = False, jobs: int | None = None, only=None,
        command: str = "") -> dict:
    todo = jobs_for(quick, only)
    workers = max(1, min(jobs or os.cpu_count() or 1, len(todo)))
    with RunOutput(out, expected=OUTPUTS) as staged:
        stamped = stamp(command)        # before flying: the code the flights run is this one
        wall = time.perf_counter()
        if workers == 1:
            done = [_case(j) for j in todo]
        else:
            with ProcessPoolExecutor(workers) as pool:
                done = list(pool.map(_case, todo))
        wall = time.perf_counter() - wall
        found = {(d["pilot"], d["airframe"], d["task"]): d for d in done}
        task_list = [t for t in (tasks.QUICK if quick else tasks.TASKS)
                     if any(t.name == j[2] for j in todo)]
        airframes = [a for a in AIRFRAMES_SPEC if any(a == j[1] for j in todo)]
        results, traces = [], {}
        for a in airframes:
            for t in task_list:
                q, s = (found[(p, a, t.name)]["figures"] for p in PILOTS)
                results.append({"airframe": a, "task": t.name, "kind": t.kind,
                                "quadmpc": q, "SE3": s, "better": metrics.better(q, s, t)})
                for p in PILOTS:
                    if found[(p, a, t.name)]["trace"] is not None:
                        traces.setdefault(a, {})[(p, t.name)] = found[(p, a, t.name)]["trace"]
        doc = {"stamp": stamped,
               "run": {"wall_s": wall, "cpu_s": sum(d["figures"]["cpu_s"] for d in done),
                       "jobs": workers, "quick": quick},
               "periods": {p: next(d["figures"].get("period_s") for d in done
                                   if d["pilot"] == p and d["figures"].get("period_s"))
                           for p in PILOTS},
               "airframes": {a: report.airframe_doc()[a] for a in airframes},
               "tasks": [{"name": t.name, "kind": t.kind, "duration": t.duration,
                          "reference": tasks.describe(t.reference),
                          "window": t.window, "yaw": t.yaw, "wind": list(t.wind),
                          "mass_scale": t.mass_scale, "accel_noise": t.accel_noise,
                          "step": t.step, "notes": t.notes} for t in task_list],
               "results": results}
        staged.path(f"{NAME}.json").write_text(report.json_text(doc), encoding="utf-8")
        staged.path(f"{NAME}.md").write_text(report.markdown(doc), encoding="utf-8")
        report.figure(doc, traces, staged.path(f"{NAME}.png"))
        staged.commit()
    return doc


def main(argv: list[str] | None = None, prog: str = "python -m quadmpc_tools.flight_peers") -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = argparse.ArgumentParser(prog=prog, description=(
        "Fly quadmpc and RotorPy's SE3Control on the same RotorPy tasks and airframes; "
        f"write {', '.join(OUTPUTS)} into --out."))
    ap.add_argument("--out", type=out_dir_arg, default=DEFAULT_OUT,
                    help="output directory (default: docs/measured)")
    ap.add_argument("--quick", action="store_true",
                    help=f"{len(tasks.QUICK)} short cases on the Hummingbird (the test's)")
    ap.add_argument("--jobs", type=int, default=None, help="processes (default: the CPUs)")
    ap.add_argument("--only", nargs="+", metavar="CASE",
                    help="these cases only: " + " ".join(tasks.TASK_NAMES).replace("%", "%%"))
    args = ap.parse_args(argv)
    import click

    try:
        doc = run(args.out, args.quick, args.jobs, args.only, command=" ".join([prog, *argv]))
    except click.BadParameter as exc:     # --out refused (taken names, the lock, unwritable)
        ap.error(f"--out: {exc.message}")
    except click.ClickException as exc:   # the outputs could not be moved in
        print(f"{prog}: error: {exc.format_message()}", file=sys.stderr)
        return 1
    for r in doc["results"]:
        print(f"{r['airframe']:12s} {r['task']:24s} better: {r['better']}"
              + ("  [quadmpc diverged]" if r["quadmpc"]["diverged"] else "")
              + ("  [SE3 diverged]" if r["SE3"]["diverged"] else ""))
    print(f"wrote {', '.join(str(args.out / n) for n in OUTPUTS)} "
          f"({doc['run']['wall_s']:.0f} s wall)")
    return 0
