"""Instruction counts with ``valgrind --tool=callgrind``: deterministic, on fixed inputs that do
not depend on ``--problems``.

* per axis solve: instructions inside ``qmpc_<instance>_axis_solve`` (``--toggle-collect``)
  on CALLGRIND_SUBSET problems spread evenly over ``generate(CALLGRIND_SOURCE_PROBLEMS,
  CALLGRIND_SEED)``, with the axis harness in ``--mode count``; a second run dumps after
  every solve for per-problem counts;
* per flight step: the report flights (variant 0, seed CALLGRIND_SEED) of every path kind
  replayed by the flight harness in ``--mode count``: exact totals per flight, and per-step
  counts for the CALLGRIND_FLIGHT_TOP steps with the most solver iterations and every
  CALLGRIND_FLIGHT_STRIDE-th step.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

from . import formats
from . import instances as bi
from . import problems as pset
from .stats import STATUS_NAMES, status_counts
from quadmpc.arguments import read_text

CALLGRIND_SUBSET = 256
CALLGRIND_SOURCE_PROBLEMS = 10_000
CALLGRIND_SEED = 0
CALLGRIND_FLIGHT_TOP = 20
CALLGRIND_FLIGHT_STRIDE = 10


def available() -> bool:
    return shutil.which("valgrind") is not None


def callgrind_problems() -> pset.ProblemSet:
    """The fixed instruction-count subset (deterministic, independent of --problems)."""
    full = pset.generate(CALLGRIND_SOURCE_PROBLEMS, CALLGRIND_SEED)
    idx = np.linspace(0, len(full) - 1, CALLGRIND_SUBSET).round().astype(int)
    return full.subset(idx)


def summary_count(path: Path) -> int:
    """The total instruction count of one callgrind output file."""
    for line in read_text(path, errors="replace").splitlines():
        if line.startswith("summary:") or line.startswith("totals:"):
            return int(line.split()[1])
    raise RuntimeError(f"{path}: no summary line")


def _self_cost(out: Path):
    """Self cost per function (where the instructions go), or None without callgrind_annotate."""
    try:
        ann = subprocess.run(["callgrind_annotate", "--inclusive=no", str(out)],
                             capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    funcs = []
    for line in ann.splitlines():
        mm = re.match(r"^\s*([\d,]+)\s+\(\s*([\d.]+)%\)\s+(\S+):(\w+)", line)
        if mm and mm.group(4) != "TOTALS":
            funcs.append({"function": mm.group(4), "file": Path(mm.group(3)).name,
                          "instructions": int(mm.group(1).replace(",", "")),
                          "percent": float(mm.group(2))})
    return funcs[:12]


def callgrind_counts(exe: Path, work: Path, problems: pset.ProblemSet | None = None,
                     per_call: bool = True, label: str | None = None, tags=bi.INSTANCES) -> dict:
    """Instructions per axis solve (each instance in `tags`) under valgrind --tool=callgrind.

    Only instructions executed inside qmpc_<instance>_axis_solve are collected. With per_call,
    a second run dumps after every solve (--dump-after) for per-problem counts.
    ``flight_step`` is filled in by the caller (callgrind_flight)."""
    if not available():
        return {"available": False, "reason": "valgrind not found", "flight_step": None}
    if problems is None:
        problems = callgrind_problems()
        label = (f"{CALLGRIND_SUBSET} problems evenly spaced over "
                 f"generate({CALLGRIND_SOURCE_PROBLEMS}, seed={CALLGRIND_SEED})")
    horizon = bi.horizon()
    work.mkdir(parents=True, exist_ok=True)
    pbin = formats.write_problems(work / "callgrind_problems.bin", problems)
    m = len(problems)
    result: dict = {"available": True, "problems": m, "problem_set": label or "custom",
                    "source_counts": problems.source_counts(), "flight_step": None}
    for tag in tags:
        solve_fn = bi.c_function(tag, "axis_solve")
        out = work / f"cg_{tag}.out"
        sol = work / f"cg_{tag}_solutions.bin"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
               f"--toggle-collect={solve_fn}", str(exe), str(pbin), "--mode", "count",
               "--instances", bi.c_name(tag), "--solutions", str(sol)]
        subprocess.run(cmd, capture_output=True, text=True, check=True)
        total = summary_count(out)
        _, status, iters = formats.read_solutions(sol, m, horizon, 1)[0]
        entry = {"function": solve_fn, "total_instructions": total, "per_solve_mean": total / m,
                 "iterations_mean": float(iters.mean()), "iterations_max": int(iters.max()),
                 "status_counts": status_counts(status), "self_cost_by_function": _self_cost(out)}
        if per_call:
            dump_dir = work / f"cg_{tag}_calls"
            shutil.rmtree(dump_dir, ignore_errors=True)
            dump_dir.mkdir()
            base = dump_dir / "call.out"
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={base}",
                   f"--toggle-collect={solve_fn}", f"--dump-after={solve_fn}",
                   str(exe), str(pbin), "--mode", "count", "--instances", bi.c_name(tag)]
            subprocess.run(cmd, capture_output=True, text=True, check=True)
            counts = np.array([summary_count(dump_dir / f"call.out.{i}")
                               for i in range(1, m + 1)], dtype=float)
            shutil.rmtree(dump_dir, ignore_errors=True)
            slope, icept = (np.polyfit(iters.astype(float), counts, 1) if np.ptp(iters) > 0
                            else (0.0, counts.mean()))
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


def callgrind_flight(exe: Path, work: Path, records, tags=bi.FLIGHT_INSTANCES) -> dict:
    """Instructions per flight step under callgrind (bench_flight.c --mode count): exact
    totals per flight, per-step counts for a selection of steps."""
    if not available():
        return {"available": False, "reason": "valgrind not found"}
    work.mkdir(parents=True, exist_ok=True)
    fbin = formats.write_flights(work / "callgrind_flights.bin", records)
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
                                 "bench_measured_step_<instance> (a tail call: +1 instruction "
                                 "per step)"}
    iters_col = formats.OUT["iterations"]
    for tag in tags:
        wrapper = f"bench_measured_step_{bi.c_name(tag)}"
        dump_dir = work / f"cgf_{tag}"
        shutil.rmtree(dump_dir, ignore_errors=True)
        dump_dir.mkdir()
        base = dump_dir / "cg.out"
        outputs = work / f"cgf_{tag}_outputs.bin"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={base}",
               f"--toggle-collect={wrapper}", "--dump-after=bench_dump_point",
               str(exe), str(fbin), "--mode", "count", "--instances", bi.c_name(tag),
               "--count-top", str(CALLGRIND_FLIGHT_TOP), "--count-stride", str(CALLGRIND_FLIGHT_STRIDE),
               "--outputs", str(outputs)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
        meta = json.loads(proc.stdout)
        sel = np.array(meta["selected_steps"], dtype=int)
        nf = len(records)
        counts = np.array([summary_count(dump_dir / f"cg.out.{i}")
                           for i in range(1, nf + len(sel) + 1)], dtype=float)
        shutil.rmtree(dump_dir, ignore_errors=True)
        per_flight, per_step = counts[:nf], counts[nf:]
        iters = formats.read_flight_outputs(outputs, 1)[0][:, iters_col]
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
        out[tag] = {"function": bi.c_function(tag, "flight_step"),
                    "total_instructions": int(per_flight.sum()), "steps": int(steps.sum()),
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
