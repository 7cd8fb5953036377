"""The peer comparison: our float64 instances against DAQP built from its C source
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
from .. import reference
from . import formats
from . import problems as pset
from .harness import DROP, OBJECT_CACHE, ROOT, rel
from quadmpc.arguments import read_text

#: the float64 instances compared (DAQP is double): the flight cost and the report's
TAGS = {"s64": "smooth", "f64": "report"}
HORIZONS = (5, 10, 20, 40)
#: scaling set: problems (full, quick), timed passes; M4F records per N (full, quick)
SCALING_PROBLEMS, QUICK_SCALING_PROBLEMS = 10_000, 1_000
SCALING_PASSES = 2
#: M4F solves traced per N (full, quick): QEMU's trace runs ~0.4 M instructions/s here, and a
#: solve is ~5 M instructions at N = 40, so the long horizons get few solves (0: not traced)
M4F_RECORDS = {5: 200, 10: 60, 20: 16, 40: 4}
QUICK_M4F_RECORDS = {5: 20, 10: 6, 20: 2, 40: 0}
M4F_WARN_FLAGS = "-std=c99 -Wall -Wextra"


def subsets(probs) -> dict:
    flight = probs.source < pset.N_FLIGHT_SOURCES
    return {"all": np.ones(len(probs), bool), "flight": flight, "random": ~flight}


def _min_mean(entry: dict, sub: str) -> float:
    return entry[sub]["per_problem_min"]["mean_us"]


def agreement(cond, probs, model, res: dict, w_jerk: float) -> dict:
    """DAQP's answers (d form mapped to jerk) and ours warm against ours cold, by exact
    forward simulation (reference.agreement)."""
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
        a = reference.agreement(cond, probs, jerk, ok, ours["x"], ours["status"], w_jerk)
        if v == "ours_warm":
            a["status_differs_from_cold"] = int((r["status"] != ours["status"]).sum())
            a["max_abs_jerk_diff"] = float(np.max(np.abs(r["x"] - ours["x"])))
        out[v] = a
    return out


def compare(probs, pbin: Path, work: Path, daqp: dict, drop: Path, horizon: int, dt: float,
            passes: int, log, label: str, opt: str = "-O2") -> dict:
    """Both float64 instances of `drop` against DAQP on `probs` (written to pbin); `opt`: the
    level ours and the harness are built at (DAQP's library keeps its own flags)."""
    seq = work / f"seq_{label}.bin"
    seq_info = dq.write_sequences(seq, probs)
    cond = reference.Reference(horizon, dt)
    sel = subsets(probs)
    out = {"problems": len(probs), "horizon": horizon, "dt": dt, "passes": passes,
           "sequences": seq_info, "instances": {}, "opt": opt}
    for tag, cost in TAGS.items():
        inst = packaged(cost)
        w = dict(inst.weights_of("float64"))
        model = dq.model_of(horizon, dt, w)
        data = {}
        for form in ("d", "jerk"):
            data[form] = work / f"daqp_{label}_{tag}_{form}.bin"
            out.setdefault("forms", {})[form] = dq.write_daqp_data(data[form], model, probs,
                                                                   form)
        # cached across runs (the name hashes everything it is built from)
        exe = dq.build_harness(drop, f"{cost}_f64", daqp, OBJECT_CACHE / "bench_daqp", opt)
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
    cmd = ["make", "-s", "-C", str(ROOT / "firmware"), "TARGET=arm", f"GENERATED={drop}",
           f"ARM_DIR={arm}", f"PYTHON={sys.executable}"]
    # The drops generated at N != 5 are not the firmware's -Werror gate (make firmware is);
    # a warning there must not cost the count, so it is built with the same warnings but
    # without -Werror, and the warnings are reported.
    if drop != DROP:
        cmd.append(f"WARN_FLAGS={M4F_WARN_FLAGS}")
    proc = subprocess.run([*cmd, "lib", f"{arm}/replay.elf"], capture_output=True, text=True,
                          env=env)
    if proc.returncode != 0:
        return {"available": False, "reason": f"firmware build failed: {proc.stderr[-600:]}"}
    warnings = sorted({ln.split("warning: ", 1)[1] for ln in proc.stderr.splitlines()
                       if "warning: " in ln})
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
    ic = json.loads(read_text(work / "icount.json"))
    per = np.array(ic["per_call"], float)
    nfl = half
    return {"available": True, "entry": ic["entry"], "calls": ic["calls"],
            "median": float(np.median(per)), "mean": float(per.mean()), "max": float(per.max()),
            "flight_median": float(np.median(per[:nfl])), "flight_max": float(per[:nfl].max()),
            "random_median": float(np.median(per[nfl:])), "random_max": float(per[nfl:].max()),
            "build_warnings": warnings,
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


def scaling(work: Path, seed: int, quick: bool, daqp: dict, log, horizons=HORIZONS,
            m4f: bool = True, n_probs: int | None = None) -> dict:
    if n_probs is None:
        n_probs = QUICK_SCALING_PROBLEMS if quick else SCALING_PROBLEMS
    log(f"scaling set: {n_probs:,} problems (seed {seed + 7})")
    probs = pset.generate(n_probs, seed + 7)
    pbin = formats.write_problems(work / "scaling_problems.bin", probs)
    out = {"problems": n_probs, "seed": seed + 7, "horizons": {},
           "note": "the same states, targets and boxes at every N; the closed-loop ones were "
                   "recorded by the packaged N = 5 flight at 0.08 s (consecutive problems of a "
                   "sequence are 0.08 s apart at every N)"}
    m4f_skip = m4f_tools() if m4f else "not requested (m4f=False)"
    for n in horizons:
        dt = 0.4 / n
        drop = drop_at(n, OBJECT_CACHE / "drops")   # regenerated when the generator drifts
        wn = work / f"N{n}"
        wn.mkdir(parents=True, exist_ok=True)
        entry = compare(probs, pbin, wn, daqp, drop, n, dt, 1 if quick else SCALING_PASSES, log,
                        f"N{n}")
        records = (QUICK_M4F_RECORDS if quick else M4F_RECORDS).get(n, 4)
        if m4f_skip is None and records == 0:
            entry["m4f"] = {"available": False, "reason": f"N = {n} not traced in --quick "
                                                          "(QEMU: ~10 s per solve at N = 40)"}
        else:
            entry["m4f"] = (m4f_icount(drop, probs, wn / "m4f", records, log)
                            if m4f_skip is None else {"available": False, "reason": m4f_skip})
        entry["drop"] = rel(drop)
        out["horizons"][str(n)] = entry
    # random problems, cold: the workload the growth orders are fitted on
    fits = {}
    for tag in TAGS:
        hs = [out["horizons"][str(n)]["instances"][tag]["summary"] for n in horizons]
        for v in ("ours_cold", "daqp_d_cold", "daqp_jerk_cold"):
            fits[f"{tag} {v} time"] = growth(horizons, [_min_mean(h[v], "random") for h in hs])
            fits[f"{tag} {v} changes"] = growth(
                horizons, [h[v]["random"]["iterations"]["mean"] for h in hs])
    m4 = [out["horizons"][str(n)]["m4f"].get("mean") for n in horizons]
    if all(m4):
        fits["f32 report M4F instructions"] = growth(horizons, m4)
    out["growth_order"] = fits
    return out


# ============================================================================ run
def run(probs, pbin: Path, work: Path, seed: int, quick: bool, log, horizons=HORIZONS,
        m4f: bool = True, scaling_problems: int | None = None) -> dict:
    """The peer stage: the bench set (N = 5) and the scaling set at `horizons`; `m4f=False`
    skips the QEMU counts, `scaling_problems` overrides the scaling set's size (tests)."""
    work = Path(work) / "peer"
    work.mkdir(parents=True, exist_ok=True)
    log("DAQP from its PyPI sdist (pip download --no-binary daqp --no-deps daqp)")
    daqp = dq.build_daqp()
    res: dict = {"daqp": daqp}
    if not daqp["available"]:
        res["skipped"] = daqp["reason"]
        return res
    inst = packaged("smooth")
    res["bench_set"] = compare(probs, pbin, work, daqp, DROP, inst.horizon, inst.dt,
                               1 if quick else 3, log, "bench")
    # the opt-in -O3 build (bit-identical answers, docs/firmware.md section 2) against the
    # same DAQP, which is built at -O3 by its own flags: the comparison at one level
    res["bench_set_O3"] = compare(probs, pbin, work, daqp, DROP, inst.horizon, inst.dt,
                                  1 if quick else 3, log, "bench_O3", "-O3")
    res["scaling"] = scaling(work, seed, quick, daqp, log, tuple(horizons), m4f,
                             scaling_problems)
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
    lines += ["", "Agreement with ours cold (exact forward simulation of each answer, on the "
              "problems ours solves; relative cost difference (J - J_ours) / max(J_ours, "
              f"{reference.COST_FLOOR:g}), negative = lower cost than ours; better: feasible "
              f"(≤ {reference.FEAS_TOL:g}) and lower by > {reference.BETTER_REL:g} relative):",
              "", "| instance | variant | compared | max violation | rel. cost diff min / max | "
              "better than ours | status differs / not ok |", "|---|---|---:|---:|---:|---:|---:|"]
    for tag, e in b["instances"].items():
        for v, a in e["agreement"].items():
            lines.append(f"| {tag} | {v} | {a['solver_ok_on_ours_solved']:,} | "
                         f"{_f(a.get('max_violation'))} | {_f(a.get('rel_cost_diff_min'))} / "
                         f"{_f(a.get('rel_cost_diff_max'))} | {a.get('n_solver_better', 0)} | "
                         f"{a.get('status_differs_from_cold', a['solver_not_ok_on_ours_solved'])} |")
    lines += o3_markdown(peer)
    lines += scaling_markdown(peer["scaling"])
    return "\n".join(lines) + "\n"


def o3_markdown(peer: dict) -> list[str]:
    """The same comparison with ours (and the harness) at -O3, the level DAQP's own flags
    build it at; -O2 is what the drop ships (docs/firmware.md section 2)."""
    b3 = peer.get("bench_set_O3")
    if not b3:
        return []
    lines = ["", "### The same at -O3 (ours opt-in, DAQP's own level)", "",
             f"Harness: `{dq.build_command('-O3')}`; the same {b3['problems']:,} problems, "
             f"{b3['passes']} timed passes, in a second process after the -O2 one. min-mean µs; "
             "× = DAQP's faster form over ours.", "",
             "| instance | subset | ours cold | ours warm | DAQP cold | DAQP warm | cold × | "
             "warm × |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for tag, e in b3["instances"].items():
        sm = e["summary"]
        for sub in ("flight", "random", "all"):
            oc = sm["ours_cold"][sub]["per_problem_min"]["mean_us"]
            ow = sm["ours_warm"][sub]["per_problem_min"]["mean_us"]
            vc, dc = best_daqp(sm, "cold", sub)
            vw, dw = best_daqp(sm, "warm", sub)
            lines.append(f"| {tag} | {sub} | {_f(oc)} | {_f(ow)} | {_f(dc)} ({vc}) | "
                         f"{_f(dw)} ({vw}) | {dc / oc:.2f} | {dw / ow:.2f} |")
    return lines


def _med(entry: dict, sub: str) -> float:
    return entry[sub]["single"]["median_us"]


def _daqp_agreement(agree: dict) -> tuple[float, float, int]:
    """Worst over DAQP's variants: max violation, max relative cost excess, answers better
    than ours."""
    a = [x for v, x in agree.items() if v.startswith("daqp") and "max_violation" in x]
    if not a:
        return math.nan, math.nan, 0
    return (max(x["max_violation"] for x in a), max(x["rel_cost_diff_max"] for x in a),
            sum(x.get("n_solver_better", 0) for x in a))


def scaling_markdown(sc: dict) -> list[str]:
    ns = list(sc["horizons"])
    lines = ["", f"## Scaling: N = {', '.join(ns)} (dt = 0.4 / N)", "",
             f"{sc['problems']:,} problems (seed {sc['seed']}; {sc['note']}). µs, x86; mean = "
             "min-mean (per-problem minimum over the passes), median of every call; DAQP: its "
             "faster form (d or jerk); × = DAQP / ours (> 1: ours faster). Random problems "
             "are solved cold by every variant; closed-loop ones warm on their sequences. "
             "Changes: active-set changes per solve (random, cold). Agreement: worst over "
             "DAQP's four variants against ours cold. M4F: instructions per "
             "`qmpc_report_f32_axis_solve` (QEMU trace of the replay ELF built against the "
             "drop at that N), median / max.", "",
             "| N | inst. | random cold: ours mean / median | DAQP mean / median | × | "
             "closed-loop: ours cold / warm mean | DAQP cold / warm mean | warm × | all cold × "
             "| changes ours / DAQP | DAQP max violation / rel. cost excess / better | M4F f32 "
             "instr. median / max (solves) |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, h in sc["horizons"].items():
        for tag, e in h["instances"].items():
            s = e["summary"]
            oc = s["ours_cold"]
            vc, dc = best_daqp(s, "cold", "random")
            vw, dw = best_daqp(s, "warm", "flight")
            _, dcf = best_daqp(s, "cold", "flight")
            ow = _min_mean(s["ours_warm"], "flight")
            _, dca = best_daqp(s, "cold", "all")
            viol, excess, better = _daqp_agreement(e["agreement"])
            m4 = h["m4f"]
            m4s = ((f"{m4['median']:,.0f} / {m4['max']:,.0f} ({m4['calls']})"
                    if m4.get("available") else "–") if tag == "f64" else "")
            lines.append(
                f"| {n} | {tag} | {_f(_min_mean(oc, 'random'))} / {_f(_med(oc, 'random'))} | "
                f"{_f(dc)} / {_f(_med(s[vc], 'random'))} ({vc[5:-5]}) | "
                f"{dc / _min_mean(oc, 'random'):.2f} | {_f(_min_mean(oc, 'flight'))} / {_f(ow)} | "
                f"{_f(dcf)} / {_f(dw)} ({vw[5:-5]}) | "
                f"{dw / ow:.2f} | {dca / _min_mean(oc, 'all'):.2f} | "
                f"{oc['random']['iterations']['mean']:.1f} / "
                f"{s[vc]['random']['iterations']['mean']:.1f} | {_f(viol)} / {_f(excess)} / "
                f"{better} | {m4s} |")
    skipped = {h["m4f"].get("reason") for h in sc["horizons"].values()
               if not h["m4f"].get("available")}
    if skipped:
        lines.append(f"\nM4F counts not measured: {'; '.join(sorted(map(str, skipped)))}")
    warned = {w for h in sc["horizons"].values() for w in h["m4f"].get("build_warnings", [])}
    if warned:
        lines.append(f"\nM4F builds of the generated drops (N != 5, without -Werror) warned: "
                     f"{'; '.join(sorted(warned))}")
    lines += ["", "Growth order (least-squares slope of log y on log N over N = "
              f"{', '.join(ns)}; random problems, cold): " +
              ", ".join(f"{k} N^{v:.2f}" for k, v in sc["growth_order"].items()
                        if v is not None), ""]
    return lines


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
    ic = json.loads(read_text(path))
    return {"available": True, "calls": ic["calls"], "median": ic["instructions"]["median"],
            "mean": ic["instructions"]["mean"], "max": ic["instructions"]["max"],
            "cmd": "make -C firmware icount-flight", "functions": ic.get("functions")}
