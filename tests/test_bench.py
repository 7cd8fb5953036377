"""Benchmark smoke test and deterministic instruction-count bounds (no wall-clock asserts).

Instruction-count bounds (valgrind --tool=callgrind, instructions executed inside
qmpc_<tag>_axis_solve, on bench.callgrind_problems(): 256 problems spread evenly over
problem_set.generate(100_000, seed=0)), measured with gcc 12.2 -O2 -std=c99 -ffp-contract=off
on x86-64 with the generated solver of 2026-12:

    instance   mean / solve   max / solve
    f64           66,015        158,723
    f32           64,935        174,675

The asserted bounds are ~1.5x those: a regression guard, not a performance claim. If the
solver gets faster, tighten them; if a deliberate change makes it slower, re-measure
(python -c "from quadmpc import bench; ...callgrind_counts...") and update both tables.
"""
from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from quadmpc import bench, problem_set
from quadmpc._native import lib

#: upper bounds on instructions per axis solve (see the module docstring)
INSTR_BOUNDS = {
    "f64": {"mean": 99_000, "max": 238_000},
    "f32": {"mean": 97_000, "max": 262_000},
}

needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    res = bench.run(out, n_problems=1500, seed=0, quick=True)
    return out, res


# ------------------------------------------------------------------ problem set
def test_problem_set_deterministic_and_exact_count():
    a = problem_set.generate(3001, seed=7)
    b = problem_set.generate(3001, seed=7)
    assert len(a) == 3001
    assert np.array_equal(a.records(), b.records())
    assert set(a.source_counts()) == set(problem_set.SOURCE_NAMES)
    assert all(v > 0 for v in a.source_counts().values())
    assert np.all(np.isfinite(a.state)) and np.all(np.isfinite(a.target))
    # flights use the open vehicle limits, so limit id == axis there
    flight = a.source < 3
    assert np.array_equal(a.limit_id[flight], a.axis[flight])
    c = problem_set.generate(3001, seed=8)
    assert not np.array_equal(a.records(), c.records())


def test_problem_set_binary_roundtrip(tmp_path):
    ps = problem_set.generate(500, seed=1)
    path = problem_set.write_binary(tmp_path / "p.bin", ps)
    raw = path.read_bytes()
    assert raw[:8] == problem_set.MAGIC
    assert len(raw) == 16 + 8 * 10 * 500
    back = problem_set.read_binary(path)
    assert np.array_equal(back, ps.records())       # +-inf position limits survive


# ------------------------------------------------------------------ quick run
@needs_gcc
def test_quick_run_outputs(quick_run):
    out, res = quick_run
    for name in ("bench.json", "bench.md", "latency.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0
    on_disk = json.loads((out / "bench.json").read_text())
    assert on_disk["problems"]["count"] == 1500
    assert on_disk["machine"]["cpu_model"]
    assert on_disk["flight_step"] is None
    md = (out / "bench.md").read_text()
    assert "| solver |" in md and "quadmpc C float64" in md

    for tag in ("f64", "f32"):
        c = res["c"][tag]
        assert sum(c["status_counts"].values()) == 1500
        assert c["status_counts"]["invalid_input"] == 0
        s = c["single"]
        assert 0 < s["median_us"] <= s["p99_us"] <= s["max_us"]
        assert c["batch"]["mean_us"] > 0
        assert sum(c["iterations"]["histogram"]) == 1500
    assert res["python_api"]["solve_per_call"]["median_us"] > 0
    assert res["python_api"]["solve_batch"]["solves_per_s"] > 0
    assert res["throughput"]["workers_2"]["solves_per_s"] > 0


@needs_gcc
def test_quick_run_worst_iterations_within_cap(quick_run):
    _, res = quick_run
    assert res["c"]["f64"]["max_iter_cap"] == lib.qmpc_f64_max_iter
    assert res["c"]["f32"]["max_iter_cap"] == lib.qmpc_f32_max_iter
    assert res["c"]["f64"]["iterations"]["max"] <= lib.qmpc_f64_max_iter
    assert res["c"]["f32"]["iterations"]["max"] <= lib.qmpc_f32_max_iter
    for w in res["c"]["f64"]["iterations"]["worst"]:
        assert 0 <= w["index"] < 1500 and w["iterations"] <= lib.qmpc_f64_max_iter


@needs_gcc
def test_quick_run_agreement_sane(quick_run):
    _, res = quick_run
    ag = res["agreement"]
    # the Python binding and the C harness run the same code on the same problems
    assert ag["python_batch_vs_c_f64_status_differs"] == 0
    assert ag["python_batch_vs_c_f64_max_abs_jerk_diff"] <= 1e-9
    # our own float64 answers: feasible after exact forward simulation when solved
    assert ag["c_f64"]["ours_max_violation_on_solved"] <= 1e-6
    f32 = ag["c_f32"]
    assert f32["solver_ok_on_ours_solved"] >= 0.95 * f32["ours_solved"]
    assert math.isfinite(f32["max_violation"]) and f32["max_violation"] < 1e-2

    refs = res["references"]
    for key in ("cvxopt_jerk", "cvxopt_statespace", "osqp_tight", "osqp_default", "daqp_jerk",
                "daqp_position"):
        r = refs[key]
        assert "error" not in r, r.get("error")
        assert r["n"] == r["time"]["n"] > 0
        a = r["agreement"]
        assert a["ours_solved"] + a["ours_infeasible"] <= r["n"]
        if a["solver_ok_on_ours_solved"]:
            for f in ("max_violation", "rel_cost_diff_median", "rel_cost_diff_max"):
                assert a[f] is not None and math.isfinite(a[f]), (key, f)
    # robust references must never beat ours: lower cost while feasible, or a feasible point
    # where ours reports infeasible
    for key in ("cvxopt_statespace", "daqp_jerk"):
        a = refs[key]["agreement"]
        assert a["solver_ok_on_ours_solved"] >= 0.9 * a["ours_solved"], key
        assert a["n_solver_better"] == 0, key
        assert a["feasible_point_where_ours_infeasible"] == 0, key
        assert abs(a["rel_cost_diff_median"]) < 1e-5, key
    assert res["speedup_median_ratios"]["cvxopt_jerk_over_c_f64"] > 1.0   # sanity, not a target


# ------------------------------------------------------------------ instruction counts
@needs_gcc
@needs_valgrind
def test_callgrind_instruction_bounds(tmp_path):
    exe = bench.build_harness(tmp_path / "build")
    cg = bench.callgrind_counts(exe, tmp_path / "cg")
    assert cg["available"] and cg["problems"] == bench.CALLGRIND_SUBSET
    assert cg["flight_step"] is None            # hook for the flight step, not measured yet
    for tag, cap in (("f64", lib.qmpc_f64_max_iter), ("f32", lib.qmpc_f32_max_iter)):
        e = cg[tag]
        assert e["per_call_sum_matches_total"], tag
        assert e["iterations_max"] <= cap, tag
        assert 0 < e["per_solve_min"] <= e["per_solve_mean"] <= e["per_solve_max"]
        assert e["per_solve_mean"] <= INSTR_BOUNDS[tag]["mean"], (tag, e["per_solve_mean"])
        assert e["per_solve_max"] <= INSTR_BOUNDS[tag]["max"], (tag, e["per_solve_max"])
