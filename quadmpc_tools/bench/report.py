"""The benchmark's outputs: ``bench.md`` (the tables, also printed), ``bench.json`` (everything
measured, NaN/inf as null) and ``latency.png`` (latency distributions; matplotlib is imported
only here and only when plotting, and the plot is skipped with a note if it is missing)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .harness import BASE_CFLAGS, CFLAGS, OPT_LEVELS
from .instances import FLIGHT_INSTANCES, INSTANCES
from .instances import LABEL as INSTANCE_LABEL
from ..reference import BETTER_REL, COST_FLOOR, FEAS_TOL
from .scaling_plot import plot_scaling
from .targets import REPORT_MS_PER_ITERATION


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

    if res.get("peer"):
        from .peer import markdown as peer_markdown

        lines += peer_markdown(res["peer"]).splitlines() + [""]
    m4 = res.get("m4f_flight_step") or {}
    if m4.get("available"):
        lines += [f"Cortex-M4F flight step (`{m4['cmd']}`, {m4['calls']} SIL flight records): "
                  f"median {m4['median']:,.0f}, mean {m4['mean']:,.0f}, max {m4['max']:,.0f} "
                  "instructions.", ""]
    lines += targets_markdown(res["targets"])
    note = (res.get("plot") or {}).get("note")
    if note:
        lines += [f"Note: {note}.", ""]
    return "\n".join(lines)


def _met(met) -> str:
    return "not measured" if met is None else ("met" if met else "missed")


def targets_markdown(targets: list) -> list[str]:
    """The targets against DAQP and for the flight step (targets.PEER_TARGETS) first, then the
    project brief's."""
    peer = [t for t in targets if t.get("group") == "peer"]
    brief = [t for t in targets if t.get("group") != "peer"]
    lines = ["## Targets against DAQP and for the flight step (reported, never asserted)", "",
             "| target | measured (this run) | |", "|---|---|---|"]
    lines += [f"| {t['target']} | {t['measured']} | {_met(t['met'])} |" for t in peer]
    lines += ["", "## Targets of the project brief", "", "| target | measured | |",
              "|---|---|---|"]
    lines += [f"| {t['target']} | {t['measured']} | {_met(t['met'])} |" for t in brief]
    return lines + [""]


def plot_latency(path: Path, series: dict) -> str | None:
    """Two panels, log x: the empirical CDF of every solver, and histograms of the fast ones.
    Returns None, or the note why the plot was skipped (matplotlib not installed)."""
    try:
        import matplotlib
    except ImportError:
        return "latency.png not written: matplotlib is not installed (pip install matplotlib)"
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
    return None


def json_clean(obj):
    if isinstance(obj, dict):
        return {str(k): json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_clean(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_outputs(out_dir: Path, res: dict, latency_series: dict) -> tuple[dict, str]:
    """Write latency.png and scaling.png (if matplotlib is there), bench.md and bench.json into
    out_dir.
    Returns (the JSON-clean result, the markdown)."""
    out_dir = Path(out_dir)
    note = plot_latency(out_dir / "latency.png", latency_series)
    res["plot"] = {"file": None, "note": note} if note else {"file": "latency.png"}
    note = plot_scaling(out_dir / "scaling.png", (res.get("peer") or {}).get("scaling"))
    res["scaling_plot"] = {"file": None, "note": note} if note else {"file": "scaling.png"}
    md = markdown(res)
    clean = json_clean(res)
    (out_dir / "bench.md").write_text(md)
    (out_dir / "bench.json").write_text(json.dumps(clean, indent=2))
    return clean, md
