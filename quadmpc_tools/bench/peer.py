"""The peer comparison of issue 13: our float64 instances against DAQP built from its C source
(daqp.py, firmware/bench/bench_daqp.c), cold and warm, on the bench set (N = 5) and on a
scaling set at N = 5, 10, 20, 40 (dt = 0.4 / N, the packaged horizon length), with Cortex-M4F
instruction counts per N (QEMU trace of the replay program built against each drop; skipped
with the reason without arm-none-eabi-gcc / qemu-system-arm).

Every timing of ours and DAQP's comes from one process per instance, the variants interleaved
pass by pass; means are given twice: over every timed call of every pass ("mean", what a
loaded machine's preemption inflates) and over the per-problem minimum across passes
("min-mean", the robust one); medians of every call.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from quadmpc import packaged

from . import daqp as dq
from . import formats, references
from . import problems as pset
from .harness import DROP, ROOT, rel

#: the float64 instances compared (DAQP is double): the flight cost and the report's
TAGS = {"s64": "smooth", "f64": "report"}
HORIZONS = (5, 10, 20, 40)
#: scaling set: problems (full, quick), timed passes; M4F records per N (full, quick)
SCALING_PROBLEMS, QUICK_SCALING_PROBLEMS = 10_000, 1_000
SCALING_PASSES = 2
M4F_RECORDS, QUICK_M4F_RECORDS = 200, 40


def subsets(probs) -> dict:
    flight = probs.source < pset.N_FLIGHT_SOURCES
    return {"all": np.ones(len(probs), bool), "flight": flight, "random": ~flight}


def _min_mean(entry: dict, sub: str) -> float:
    return entry[sub]["per_problem_min"]["mean_us"]


def agreement(cond, probs, model, res: dict, w_jerk: float) -> dict:
    """DAQP's answers (d form mapped to jerk) and ours warm against ours cold, by exact
    forward simulation (references.agreement)."""
    ours = res["ours_cold"]
    out = {}
    for v, r in res.items():
        if v == "ours_cold":
            continue
        if v.startswith("daqp"):
            jerk = dq.d_to_jerk(model, probs, r["x"]) if "_d_" in v else r["x"]
            ok = r["status"] == 1
        else:
            jerk, ok = r["x"], r["status"] == ours["status"]
        a = references.agreement(cond, probs, jerk, ok, ours["x"], ours["status"], w_jerk)
        if v == "ours_warm":
            a["status_differs_from_cold"] = int((r["status"] != ours["status"]).sum())
            a["max_abs_jerk_diff"] = float(np.max(np.abs(r["x"] - ours["x"])))
        out[v] = a
    return out


def compare(probs, pbin: Path, work: Path, daqp: dict, drop: Path, horizon: int, dt: float,
            passes: int, log, label: str) -> dict:
    """Both float64 instances of `drop` against DAQP on `probs` (written to pbin)."""
    seq = work / f"seq_{label}.bin"
    seq_info = dq.write_sequences(seq, probs)
    cond = references.Condensed(horizon, dt)
    sel = subsets(probs)
    out = {"problems": len(probs), "horizon": horizon, "dt": dt, "passes": passes,
           "sequences": seq_info, "instances": {}}
    for tag, cost in TAGS.items():
        inst = packaged(cost)
        w = dict(inst.weights_of("float64"))
        model = dq.model_of(horizon, dt, w)
        data = {}
        for form in ("d", "jerk"):
            data[form] = work / f"daqp_{label}_{tag}_{form}.bin"
            out.setdefault("forms", {})[form] = dq.write_daqp_data(data[form], model, probs,
                                                                   form)
        exe = dq.build_harness(drop, f"{cost}_f64", daqp, work / "bin")
        log(f"bench_daqp {label} {tag}: {len(probs):,} problems x {passes} passes")
        t0 = time.perf_counter()
        info, res = dq.run_harness(exe, work, pbin, seq, data, passes, f"{label}_{tag}")
        if info["horizon"] != horizon:
            raise RuntimeError(f"{exe}: horizon {info['horizon']} != {horizon}")
        out["instances"][tag] = {
            "instance": f"qmpc_{cost}_f64", "harness": info, "wall_s": time.perf_counter() - t0,
            "summary": dq.summarize(res, sel),
            "agreement": agreement(cond, probs, model, res, w["jerk"])}
    return out


# ============================================================================ M4F per N
def m4f_tools() -> str | None:
    """None when the Cortex-M4F count can run here, else why not."""
    for t in ("arm-none-eabi-gcc", "arm-none-eabi-nm", "arm-none-eabi-objdump",
              "qemu-system-arm", "make"):
        if shutil.which(t) is None:
            return f"{t} not found (the firmware toolchain: docs/firmware.md)"
    return None


def m4f_icount(drop: Path, probs, work: Path, records: int, log) -> dict:
    """Instructions per qmpc_report_f32_axis_solve on the Cortex-M4F (QEMU mps2-an386 trace,
    fwtool icount) for `records` problems (half closed-loop, half random) of `probs`: the
    replay program of firmware/sil/ built against `drop` through the firmware Makefile (the
    library through the drop's qmpc.mk, the firmware's flags)."""
    why = m4f_tools()
    if why:
        return {"available": False, "reason": why}
    import sys

    from quadmpc_tools.firmware.sil_words import bits

    arm = work / "arm"
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    proc = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware"), "TARGET=arm",
                           f"GENERATED={drop}", f"ARM_DIR={arm}", f"PYTHON={sys.executable}",
                           "lib", f"{arm}/replay.elf"], capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        return {"available": False, "reason": f"firmware build failed: {proc.stderr[-600:]}"}
    flight = np.flatnonzero(probs.source < pset.N_FLIGHT_SOURCES)
    rand = np.flatnonzero(probs.source >= pset.N_FLIGHT_SOURCES)
    half = records // 2
    idx = np.concatenate([flight[np.linspace(0, len(flight) - 1, half).astype(int)],
                          rand[np.linspace(0, len(rand) - 1, records - half).astype(int)]])
    lines = ["# quadmpc replay inputs: axis records for fwtool icount (quadmpc_tools/bench/peer.py)"]
    rec = probs.records()
    for i in idx:
        lines.append("axis " + " ".join(bits(float(np.float32(x))) for x in rec[i]))
    (work / "inputs.txt").write_text("\n".join(lines) + "\n")
    log(f"M4F icount ({drop.name}): {len(idx)} axis solves under QEMU")
    cmd = [sys.executable, "-m", "quadmpc_tools.firmware.fwtool", "icount", "--elf",
           str(arm / "replay.elf"), "--cwd", str(work), "--inputs", "inputs.txt", "--json",
           str(work / "icount.json"), "--timeout", "3000"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        return {"available": False, "reason": f"fwtool icount failed: {proc.stdout[-400:]}"
                                               f"{proc.stderr[-400:]}"}
    ic = json.loads((work / "icount.json").read_text())
    per = np.array(ic["per_call"], float)
    nfl = half
    return {"available": True, "entry": ic["entry"], "calls": ic["calls"],
            "median": float(np.median(per)), "mean": float(per.mean()), "max": float(per.max()),
            "flight_median": float(np.median(per[:nfl])), "flight_max": float(per[:nfl].max()),
            "random_median": float(np.median(per[nfl:])), "random_max": float(per[nfl:].max()),
            "cmd": "fwtool icount on the replay ELF built by make -C firmware TARGET=arm "
                   "GENERATED=<drop> lib <ARM_DIR>/replay.elf"}


def drop_at(horizon: int, root: Path) -> Path:
    if horizon == 5:
        return DROP
    from quadmpc_tools.bench.worst_case import drop_for

    return drop_for(horizon, root)


def growth(ns, ys) -> float | None:
    """Least-squares slope of log y against log N: the growth order y ~ N^k."""
    ns, ys = np.asarray(ns, float), np.asarray(ys, float)
    ok = ys > 0
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(ns[ok]), np.log(ys[ok]), 1)[0])


def scaling(work: Path, seed: int, quick: bool, daqp: dict, log) -> dict:
    n_probs = QUICK_SCALING_PROBLEMS if quick else SCALING_PROBLEMS
    log(f"scaling set: {n_probs:,} problems (seed {seed + 7})")
    probs = pset.generate(n_probs, seed + 7)
    pbin = formats.write_problems(work / "scaling_problems.bin", probs)
    out = {"problems": n_probs, "seed": seed + 7, "horizons": {},
           "note": "the same states, targets and boxes at every N; the closed-loop ones were "
                   "recorded by the packaged N = 5 flight at 0.08 s (consecutive problems of a "
                   "sequence are 0.08 s apart at every N)"}
    m4f_skip = m4f_tools()
    for n in HORIZONS:
        dt = 0.4 / n
        drop = drop_at(n, work / "drops")
        wn = work / f"N{n}"
        wn.mkdir(parents=True, exist_ok=True)
        entry = compare(probs, pbin, wn, daqp, drop, n, dt, 1 if quick else SCALING_PASSES, log,
                        f"N{n}")
        entry["m4f"] = (m4f_icount(drop, probs, wn / "m4f", QUICK_M4F_RECORDS if quick
                                   else M4F_RECORDS, log)
                        if m4f_skip is None else {"available": False, "reason": m4f_skip})
        entry["drop"] = rel(drop)
        out["horizons"][str(n)] = entry
    fits = {}
    for tag in TAGS:
        for v in ("ours_cold", "ours_warm", "daqp_d_cold", "daqp_jerk_cold"):
            ys = [out["horizons"][str(n)]["instances"][tag]["summary"][v]["all"]
                  ["per_problem_min"]["mean_us"] for n in HORIZONS]
            fits[f"{tag} {v} time"] = growth(HORIZONS, ys)
            its = [out["horizons"][str(n)]["instances"][tag]["summary"][v]["all"]["iterations"]
                   ["mean"] for n in HORIZONS]
            fits[f"{tag} {v} changes"] = growth(HORIZONS, its)
    m4 = [out["horizons"][str(n)]["m4f"].get("mean") for n in HORIZONS]
    if all(m4):
        fits["f32 report M4F instructions"] = growth(HORIZONS, m4)
    out["growth_order"] = fits
    return out


# ============================================================================ run
def run(probs, pbin: Path, work: Path, seed: int, quick: bool, log) -> dict:
    work = Path(work) / "peer"
    work.mkdir(parents=True, exist_ok=True)
    log("DAQP from its PyPI sdist (pip download --no-binary :all: --no-deps daqp)")
    daqp = dq.build_daqp()
    res: dict = {"daqp": daqp}
    if not daqp["available"]:
        res["skipped"] = daqp["reason"]
        return res
    inst = packaged("smooth")
    res["bench_set"] = compare(probs, pbin, work, daqp, DROP, inst.horizon, inst.dt,
                               1 if quick else 3, log, "bench")
    res["scaling"] = scaling(work, seed, quick, daqp, log)
    res["build"] = dq.build_command()
    return res


# ============================================================================ report
def _f(x, d=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if abs(x) >= 100:
        return f"{x:,.0f}"
    return f"{x:.{d}g}"


def best_daqp(summary: dict, mode: str, sub: str, key: str = "min") -> tuple[str, float]:
    """DAQP's faster form (the bar) for cold or warm on a subset: (variant, mean µs)."""
    cand = []
    for form in ("d", "jerk"):
        v = f"daqp_{form}_{mode}"
        if v in summary and sub in summary[v]:
            e = summary[v][sub]
            cand.append((e["per_problem_min"]["mean_us"] if key == "min"
                         else e["single"]["mean_us"], v))
    m, v = min(cand)
    return v, m


def markdown(peer: dict) -> str:
    if "skipped" in peer:
        return ("## Against DAQP (built from its C source)\n\nSkipped: "
                f"{peer['skipped']}\n")
    d = peer["daqp"]
    b = peer["bench_set"]
    lines = ["## Against DAQP built from its C source (same process, interleaved passes)", "",
             f"DAQP {d['version']} from `{d['sdist']}` (PyPI sdist), `{d['flags']}`; set up once "
             f"per workspace, `primal_tol = 1e-12`; timed call: (cold) "
             "`daqp_deactivate_constraints`, `daqp_update_ldp`, `daqp_solve`, its data prepared "
             "untimed. Ours: `qmpc_<cost>_f64_axis_solve` / `_axis_solve_warm` from the raw "
             f"inputs. Harness: `{peer['build']}`. {b['problems']:,} problems, {b['passes']} "
             f"timed passes; warm slots: the 3 axes of {b['sequences']['sequences']} recorded "
             f"flights ({b['sequences']['closed_loop_problems']:,} closed-loop problems); "
             "random problems are solved cold by every variant.", "",
             "mean = every timed call of every pass; min-mean = mean over problems of the "
             "per-problem minimum across passes (preemption removed); µs.", "",
             "| instance | subset | variant | mean | min-mean | median | p99.9 (min) | slowest "
             "(min) | changes mean / max | no change |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for tag, e in b["instances"].items():
        for sub in ("flight", "random", "all"):
            for v in dq.VARIANTS:
                s = e["summary"].get(v, {}).get(sub)
                if s is None:
                    continue
                lines.append(f"| {tag} | {sub} | {v} | {_f(s['single']['mean_us'])} | "
                             f"{_f(s['per_problem_min']['mean_us'])} | "
                             f"{_f(s['single']['median_us'])} | "
                             f"{_f(s['per_problem_min']['p999_us'])} | "
                             f"{_f(s['per_problem_min']['max_us'])} | "
                             f"{s['iterations']['mean']:.2f} / {s['iterations']['max']} | "
                             f"{100 * s['iterations']['zero_fraction']:.0f} % |")
    lines += ["", "Agreement (exact forward simulation, on the problems ours solves; cost "
              "relative to max(J, 1e-2)):", "",
              "| instance | variant vs ours cold | compared | max violation | rel. cost diff "
              "max | status differs / not ok |", "|---|---|---:|---:|---:|---:|"]
    for tag, e in b["instances"].items():
        for v, a in e["agreement"].items():
            lines.append(f"| {tag} | {v} | {a['solver_ok_on_ours_solved']:,} | "
                         f"{_f(a.get('max_violation'))} | {_f(a.get('rel_cost_diff_max'))} | "
                         f"{a.get('status_differs_from_cold', a['solver_not_ok_on_ours_solved'])} |")
    sc = peer["scaling"]
    lines += ["", f"## Scaling: N = {', '.join(map(str, HORIZONS))} (dt = 0.4 / N)", "",
              f"{sc['problems']:,} problems (seed {sc['seed']}; {sc['note']}). x86: min-mean "
              "µs over all problems (DAQP: its faster form); M4F: instructions per "
              "`qmpc_report_f32_axis_solve` (QEMU trace), median / max.", "",
              "| N | instance | ours cold | ours warm | DAQP cold | DAQP warm | cold × | warm × | "
              "changes ours / DAQP | M4F f32 instr. median / max |",
              "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, h in sc["horizons"].items():
        for tag, e in h["instances"].items():
            s = e["summary"]
            oc, ow = _min_mean(s["ours_cold"], "all"), _min_mean(s["ours_warm"], "all")
            vc, dc = best_daqp(s, "cold", "all")
            vw, dw = best_daqp(s, "warm", "all")
            m4 = h["m4f"]
            m4s = (f"{m4['median']:,.0f} / {m4['max']:,.0f}" if m4.get("available")
                   else "–") if tag == "f64" else ""
            lines.append(f"| {n} | {tag} | {_f(oc)} | {_f(ow)} | {_f(dc)} ({vc[5:-5]}) | "
                         f"{_f(dw)} ({vw[5:-5]}) | {dc / oc:.2f} | {dw / ow:.2f} | "
                         f"{s['ours_cold']['all']['iterations']['mean']:.1f} / "
                         f"{s[vc]['all']['iterations']['mean']:.1f} | {m4s} |")
    m4 = next(iter(sc["horizons"].values()))["m4f"]
    if not m4.get("available"):
        lines.append(f"\nM4F counts skipped: {m4.get('reason')}")
    lines += ["", "Growth order (least-squares slope of log y on log N, N = 5..40): " +
              ", ".join(f"{k} N^{v:.2f}" for k, v in sc["growth_order"].items()
                        if v is not None), ""]
    return "\n".join(lines) + "\n"


def m4f_flight_step(work: Path, quick: bool, log) -> dict:
    """Cortex-M4F instructions per qmpc_smooth_f32_flight_step over the SIL flight records
    (make -C firmware icount-flight into work/firmware: records, replays, QEMU trace)."""
    if quick:
        return {"available": False, "reason": "quick run (make -C firmware icount-flight)"}
    why = m4f_tools()
    if why:
        return {"available": False, "reason": why}
    import sys

    build = Path(work) / "firmware"
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    log("M4F flight step: make -C firmware icount-flight (records, QEMU replay, trace)")
    proc = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware"), "icount-flight",
                           f"BUILD={build}", f"PYTHON={sys.executable}"],
                          capture_output=True, text=True, env=env)
    path = build / "sil" / "icount_flight.json"
    if proc.returncode != 0 or not path.is_file():
        return {"available": False, "reason": f"make icount-flight failed: {proc.stderr[-500:]}"}
    ic = json.loads(path.read_text())
    return {"available": True, "calls": ic["calls"], "median": ic["instructions"]["median"],
            "mean": ic["instructions"]["mean"], "max": ic["instructions"]["max"],
            "cmd": "make -C firmware icount-flight", "functions": ic.get("functions")}
