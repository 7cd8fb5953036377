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
