"""Speed-up ratios within one run and the project brief's goals (reported, never asserted)."""
from __future__ import annotations

import numpy as np

from .harness import OPT_LEVELS
from .instances import INSTANCES

#: the report's timing (seed report): CVXOPT from Python IDLE, Core i3-330M, per iteration
REPORT_MS_PER_ITERATION = 60.0
#: goals from the project brief
TARGETS = {"c_f64_median_us": 1.0, "c_f64_worst_us": 5.0, "speedup_vs_cvxopt": 1.0e4,
           "python_flight_step_us": 20.0}


def ratios_and_targets(res: dict, c_single_ns: dict, c_min_ns: dict, ridx: np.ndarray,
                       flight_sel: np.ndarray) -> tuple[dict, list]:
    """Median ratios and the targets table. c_single_ns / c_min_ns: per instance tag, the axis
    harness's first-pass and per-problem-minimum times (ns) on the whole set; ridx: the
    reference subsample; flight_sel: the closed-loop problems. Adds the subsample's C f64 mean
    to res["reference_subsample"]."""
    refs = res["references"]
    sub = res["reference_subsample"]
    c_med = res["c"]["f64"]["single"]["median_us"]
    ratios = {"python_solve_over_c_f64": res["python_api"]["solve_per_call"]["median_us"] / c_med,
              "report_60ms_over_c_f64 (different machine)": REPORT_MS_PER_ITERATION * 1e3 / c_med}
    for tag in INSTANCES[1:]:
        ratios[f"c_{tag}_over_c_f64"] = res["c"][tag]["single"]["median_us"] / c_med
    c_sub_med = sub["c_f64_median_us_on_subsample"]
    c_sub_mean = float(np.mean(c_single_ns["f64"][ridx]) * 1e-3)
    sub["c_f64_mean_us_on_subsample"] = c_sub_mean
    for key, r in refs.items():
        if "time" in r:
            ratios[f"{key}_over_c_f64"] = r["time"]["median_us"] / c_sub_med
            ratios[f"{key}_over_c_f64_means"] = r["time"]["mean_us"] / c_sub_mean
    if "time" in refs.get("cvxopt_jerk_smooth", {}):
        ratios["cvxopt_jerk_smooth_over_c_s64"] = (refs["cvxopt_jerk_smooth"]["time"]["median_us"]
                                                   / sub["c_s64_median_us_on_subsample"])
    worst = res["c"]["f64"]["per_problem_min"]["max_us"]
    targets = [
        {"target": "C float64 (f64) median ≤ 1 µs", "measured": f"{c_med:.3f} µs",
         "met": c_med <= TARGETS["c_f64_median_us"]},
        {"target": "C float64 (f64) worst ≤ 5 µs", "measured": f"{worst:.2f} µs (slowest problem, min of passes); "
         f"raw single-shot max {res['c']['f64']['single']['max_us']:.1f} µs", "met": worst <= TARGETS["c_f64_worst_us"]},
    ]
    if flight_sel.any():
        fw = float(np.max(c_min_ns["f64"][flight_sel]) * 1e-3)
        fmed = float(np.median(c_single_ns["f64"][flight_sel]) * 1e-3)
        targets.append({"target": "the same two on the closed-loop problems only (f64)",
                        "measured": f"median {fmed:.3f} µs, slowest problem {fw:.2f} µs",
                        "met": fmed <= TARGETS["c_f64_median_us"] and fw <= TARGETS["c_f64_worst_us"]})
    fs = res["flight_step"]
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
    return ratios, targets


#: the speed targets against DAQP built from its C source, of the C flight step, of
#: Controller.step and of the M4F flight step (reported, never asserted)
PEER_TARGETS = {"speedup": 2.0, "flight_median_us": 0.4, "p999_us": 2.0, "worst_us": 5.0,
                "flight_step_median_us": 1.2, "python_step_us": 8.0,
                "m4f_flight_median": 15_000, "m4f_flight_max": 40_000}


def _row(target: str, measured: str, met) -> dict:
    """met: True / False, or None when not measured in this run."""
    return {"target": target, "measured": measured, "met": met, "group": "peer"}


def peer_targets(res: dict) -> list:
    """The PEER_TARGETS rows from the peer stage (peer.py) and the flight-step stage. Ratios are
    DAQP (its faster form) over ours, both in one process; the min-mean ratio (per-problem
    minimum over passes, preemption removed) decides, the raw mean of every call is shown
    beside it."""
    from .peer import best_daqp

    T = PEER_TARGETS
    peer = res.get("peer") or {}
    out = []
    if "bench_set" not in peer:
        out.append(_row("DAQP comparison",
                        f"not measured: {peer.get('skipped', 'not run')}", None))
    else:
        b = peer["bench_set"]["instances"]
        for tag in ("f64", "s64"):
            s = b[tag]["summary"]
            for mode, what in (("cold", "cold, closed-loop problems"),
                               ("warm", "warm, closed-loop sequences")):
                ours = s[f"ours_{mode}"]["flight"]
                v, dmin = best_daqp(s, mode, "flight")
                _, dmean = best_daqp(s, mode, "flight", key="mean")
                r_min = dmin / ours["per_problem_min"]["mean_us"]
                r_mean = dmean / ours["single"]["mean_us"]
                out.append(_row(
                    f"{tag} ≥ {T['speedup']:g}× faster than DAQP {what} (mean)",
                    f"{r_min:.2f}× min-mean ({ours['per_problem_min']['mean_us']:.3f} vs "
                    f"{dmin:.3f} µs, {v}); {r_mean:.2f}× raw mean", r_min >= T["speedup"]))
            for mode in ("cold", "warm"):
                med = s[f"ours_{mode}"]["flight"]["single"]["median_us"]
                out.append(_row(f"{tag} {mode} median ≤ {T['flight_median_us']:g} µs on "
                                "closed-loop problems", f"{med:.3f} µs",
                                med <= T["flight_median_us"]))
            o3 = peer.get("bench_set_O3", {}).get("instances", {}).get(tag)
            for mode in ("cold", "warm") if o3 else ():
                s3 = o3["summary"]
                ours = s3[f"ours_{mode}"]["flight"]["per_problem_min"]["mean_us"]
                v, dmin = best_daqp(s3, mode, "flight")
                out.append(_row(
                    f"{tag} ≥ {T['speedup']:g}× faster than DAQP {mode}, closed-loop, with ours "
                    "at the opt-in -O3 (DAQP at its own -O3; not the shipped -O2)",
                    f"{dmin / ours:.2f}× min-mean ({ours:.3f} vs {dmin:.3f} µs, {v})",
                    dmin / ours >= T["speedup"]))
            a = s["ours_cold"]["all"]["per_problem_min"]
            out.append(_row(f"{tag} cold p99.9 ≤ {T['p999_us']:g} µs and worst ≤ "
                            f"{T['worst_us']:g} µs on the bench set (per-problem minimum)",
                            f"p99.9 {a['p999_us']:.2f} µs, worst {a['max_us']:.2f} µs",
                            a["p999_us"] <= T["p999_us"] and a["max_us"] <= T["worst_us"]))
        n20 = peer.get("scaling", {}).get("horizons", {}).get("20")
        if n20 is None:
            out.append(_row(f"≥ {T['speedup']:g}× faster than DAQP at N = 20",
                            "not measured (N = 20 not in this run's scaling set)", None))
        for tag in ("f64", "s64") if n20 else ():
            s = n20["instances"][tag]["summary"]
            for mode, sub, what in (("cold", "random", "cold, random problems"),
                                    ("warm", "flight", "warm, closed-loop sequences")):
                v, dmin = best_daqp(s, mode, sub)
                ours = s[f"ours_{mode}"][sub]["per_problem_min"]["mean_us"]
                out.append(_row(f"{tag} ≥ {T['speedup']:g}× faster than DAQP at N = 20, "
                                f"{what} (mean)",
                                f"{dmin / ours:.2f}× min-mean ({ours:.2f} vs {dmin:.2f} µs, "
                                f"{v})", dmin / ours >= T["speedup"]))
    fs = res.get("flight_step") or {}
    if fs.get("c"):
        # decided on the per-step minimum over the passes (preemption removed), as the DAQP
        # ratios are on the min-mean; the first pass's median is shown beside it
        c = fs["c"][OPT_LEVELS[0]]["s32"]
        med, first = c["per_step_min"]["median_us"], c["all"]["median_us"]
        out.append(_row(f"flight step ≤ {T['flight_step_median_us']:g} µs median in C (s32)",
                        f"{med:.2f} µs (median of the per-step minimum over "
                        f"{(fs.get('passes') or {}).get('timed', '?')} passes; first pass "
                        f"{first:.2f} µs)",
                        med <= T["flight_step_median_us"]))
        p = fs["python_controller_step"]["s32"]
        py, first = p["per_step_min"]["median_us"], p["all"]["median_us"]
        out.append(_row(f"Controller.step ≤ {T['python_step_us']:g} µs from Python (s32)",
                        f"{py:.1f} µs (median of the per-step minimum over {p['passes']} "
                        f"passes; first pass {first:.1f} µs)", py <= T["python_step_us"]))
    m4 = res.get("m4f_flight_step") or {}
    what = (f"M4F flight step median ≤ {T['m4f_flight_median']:,} and max ≤ "
            f"{T['m4f_flight_max']:,} instructions")
    if m4.get("available"):
        out.append(_row(what, f"median {m4['median']:,.0f}, max {m4['max']:,.0f} "
                              f"({m4['calls']} SIL flight records, QEMU trace)",
                        m4["median"] <= T["m4f_flight_median"]
                        and m4["max"] <= T["m4f_flight_max"]))
    else:
        out.append(_row(what, f"not measured: {m4.get('reason', 'not run')}", None))
    return out
