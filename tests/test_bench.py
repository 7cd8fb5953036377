"""Benchmark smoke test and deterministic instruction-count bounds (no wall-clock asserts).

Instruction-count bounds (valgrind --tool=callgrind), measured with gcc 12.2 -O2 -std=c99
-ffp-contract=off on x86-64 with the drop in generated/ of 2026-12-16 (csrc/ layout, content
hash aa2ac75d):

* per axis solve: instructions inside qmpc_<instance>_axis_solve on
  callgrind.callgrind_problems() (256 problems spread evenly over
  problems.generate(10_000, seed=0));
* per flight step: instructions inside qmpc_<instance>_flight_step (via the harness's
  tail-call wrapper, +1 per step) replaying the report flights (variant 0, seed 0) of the four
  path kinds: the exact mean per step overall and per kind, and the maximum over the measured
  steps (the 20 with the most solver iterations and every 10th).

    axis solve         mean / solve  max / solve   flight step        mean / step  sine mean   max
    f64 (report_f64)     25,379        94,824      s32 (smooth_f32)     36,371      57,341   66,896
    f32 (report_f32)     22,759        92,340      s64 (smooth_f64)     43,356      76,830   85,908
    s64 (smooth_f64)     14,425        59,093
    s32 (smooth_f32)     12,991        54,056

The asserted bounds are ~1.5-1.7x those: a regression guard, not a performance claim. If the
solver gets faster, tighten them; if a deliberate change makes it slower, re-measure
(``python -m quadmpc_tools.bench --out DIR --quick``, section "Instructions") and update both
tables.
"""
from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from quadmpc import AxisLimits, AxisMPC
from quadmpc_tools.bench import callgrind, flights, formats, harness, problems
from quadmpc_tools.bench import instances as bi
from quadmpc_tools.bench.run import run

#: upper bounds on instructions per axis solve (see the module docstring)
INSTR_BOUNDS = {
    "f64": {"mean": 40_000, "max": 148_000},
    "f32": {"mean": 38_000, "max": 153_000},
    "s64": {"mean": 23_000, "max": 88_000},
    "s32": {"mean": 22_000, "max": 86_000},
}
#: upper bounds on instructions per flight step (see the module docstring)
FLIGHT_INSTR_BOUNDS = {
    "s32": {"mean": 60_000, "sine_mean": 88_000, "max": 116_000},
    "s64": {"mean": 69_000, "sine_mean": 114_000, "max": 141_000},
}

needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("quick_run",)   # the quick benchmark run


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    # the peer stage's scaling set at N = 5 and 10 only and no QEMU counts: the path is the
    # same at every N, and N = 20, 40 and QEMU cost minutes
    res = run(out, n_problems=1500, seed=0, quick=True, peer_horizons=(5, 10), m4f=False,
              peer_scaling_problems=300)
    return out, res


# ------------------------------------------------------------------ problem set
def test_problem_set_deterministic_and_exact_count():
    a = problems.generate(3001, seed=7)
    b = problems.generate(3001, seed=7)
    assert len(a) == 3001
    assert np.array_equal(a.records(), b.records())
    assert set(a.source_counts()) == set(problems.SOURCE_NAMES)
    assert all(v > 0 for v in a.source_counts().values())
    assert np.all(np.isfinite(a.state)) and np.all(np.isfinite(a.target))
    flight = a.source < problems.N_FLIGHT_SOURCES
    assert flight.sum() == round(0.6 * 3001)
    # flight problems carry their own per-step box, random ones a limit-table box
    assert np.all(a.limit_id[flight] == -1) and np.all(a.flight[flight] >= 0)
    assert np.all(a.limit_id[~flight] >= 0) and np.all(a.flight[~flight] == -1)
    rows = np.array([l.as_tuple() for l in a.limit_table])
    assert np.array_equal(a.limits[~flight], rows[a.limit_id[~flight]])
    # step-major x, y, z; the flight vehicle's boxes with a direction-scaled v_max
    box = np.array([l.as_tuple() for l in flights.flight_vehicle().axis_limits_for("float32")])
    ax = a.axis[flight]
    lim = a.limits[flight]
    assert np.array_equal(ax[:6], [0, 1, 2, 0, 1, 2])
    assert np.all(lim[:, 2] <= box[ax, 2] * (1 + 1e-6))
    assert np.all(lim[:, 2] >= 0.1 * box[ax, 2] * (1 - 1e-6))
    # the jerk box is the vehicle's; the acceleration boxes are shifted by the disturbance
    # estimate (and the horizontal ones only shrink under a thrust deficit)
    assert np.allclose(lim[:, 5], box[ax, 5], rtol=1e-6)
    horizontal = ax < 2
    width = lim[:, 4] - lim[:, 3]
    assert np.all(width[horizontal] <= (box[ax, 4] - box[ax, 3])[horizontal] * (1 + 1e-5))
    assert a.flights[0]["variant"] == 0 and a.flights[0]["kind"] == "line"
    c = problems.generate(3001, seed=8)
    assert not np.array_equal(a.records(), c.records())


def test_problem_set_binary_roundtrip(tmp_path):
    ps = problems.generate(500, seed=1)
    path = formats.write_problems(tmp_path / "p.bin", ps)
    raw = path.read_bytes()
    assert raw[:8] == formats.PROBLEMS_MAGIC
    assert len(raw) == 16 + 8 * 10 * 500
    back = formats.read_problems(path)
    assert np.array_equal(back, ps.records())       # +-inf position limits survive
    assert np.isinf(back[:, 4:6]).any()


def test_recorded_flight_problems_reproduce_the_flight_bit_for_bit():
    """The recorded (state, VTP, step limits) are exactly the problems the float32 flight
    step solved: re-solving them with its instance gives its plans bit for bit."""
    spec = flights.flight_spec("sine", 1, seed=0)           # wind and sensor noise
    assert spec.wind is not None and spec.noise is not None
    rec = flights.record_flight(spec, duration=8.0)
    assert rec.dt == bi.instance("s32").dt
    assert rec.steps == round(8.0 / rec.dt)
    states, targets, limits, axis, step = rec.axis_problems()
    mpc = AxisMPC(rec.precision, rec.cost)
    scaled = 0
    for i in range(len(targets)):
        sol = mpc.solve(*states[i], targets[i], AxisLimits(*limits[i]))
        assert int(sol.status) == rec.axis_status[step[i], axis[i]], i
        assert np.array_equal(sol.jerk, rec.axis_jerk[step[i], axis[i]]), i
        scaled += limits[i, 2] < rec.config["axis_limits"][axis[i]][2]
    assert scaled > len(targets) // 2                          # the scaling is really in there


def test_command_line_help_lists_every_option(capsys):
    from quadmpc_tools.bench.run import main

    with pytest.raises(SystemExit) as exc:
        main(["--help"], prog="quadmpc bench")
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: quadmpc bench")
    for option in ("--out", "--problems", "--seed", "--quick", "--peer-horizons", "--no-m4f"):
        assert option in text, option


# ------------------------------------------------------------------ quick run
@needs_gcc
def test_quick_run_outputs(quick_run):
    out, res = quick_run
    for name in ("bench.json", "bench.md", "latency.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0
    on_disk = json.loads((out / "bench.json").read_text())
    assert on_disk["problems"]["count"] == 1500
    assert on_disk["machine"]["cpu_model"]
    assert on_disk["flight_step"] is not None
    md = (out / "bench.md").read_text()
    assert "| solver |" in md and "quadmpc C f64" in md and "C flight step s32" in md
    assert "Controller.step" in md and "-O3" in md

    for tag in bi.INSTANCES:
        c = res["c"][tag]
        assert sum(c["status_counts"].values()) == 1500
        assert c["status_counts"]["invalid_input"] == 0
        s = c["single"]
        assert 0 < s["median_us"] <= s["p99_us"] <= s["max_us"]
        assert c["batch"]["mean_us"] > 0
        assert sum(c["iterations"]["histogram"]) == 1500
        for opt in harness.OPT_LEVELS:
            assert res["compiler_flags"]["axis"][tag][opt]["median_us"] > 0
            # -O3 must not change a single bit of the answers (no fast-math, no contraction)
            assert res["compiler_flags"]["answers_identical_to_default"][opt][tag]
    assert res["python_api"]["solve_per_call"]["median_us"] > 0
    assert res["python_api"]["solve_batch"]["solves_per_s"] > 0
    assert res["throughput"]["workers_2"]["solves_per_s"] > 0


@needs_gcc
def test_quick_run_flight_step(quick_run):
    _, res = quick_run
    fs = res["flight_step"]
    kinds = {d["kind"] for d in fs["dataset"]}
    assert kinds == set(flights.FLIGHT_STEP_KINDS)
    assert fs["steps"] == sum(d["steps"] for d in fs["dataset"]) > 0
    rp = fs["replay"]
    # the C replay of the recorded inputs reproduces the Python flight exactly (every field of
    # the harness output: command, status, iterations, error and health)
    assert rp["compared_fields"] == list(formats.FLIGHT_OUT_FIELDS)
    assert rp["s32_steps_identical_to_python_flight"] == fs["steps"]
    for opt in harness.OPT_LEVELS:
        for tag in bi.FLIGHT_INSTANCES:
            e = fs["c"][opt][tag]
            assert e["path_errors"] == 0 and e["config_errors"] == 0
            assert e["error_steps"] == 0
            assert e["all"]["n"] == fs["steps"]
            assert 0 < e["all"]["median_us"] <= e["all"]["max_us"]
            assert set(e["by_kind"]) == kinds
            assert "invalid_input" not in e["status_counts"]
            assert rp["opt_levels_identical_outputs"][opt][tag]
    py = fs["python_controller_step"]["s32"]
    assert py["all"]["n"] == fs["steps"] and py["all"]["median_us"] > 0
    assert py["jerk_identical_to_recording"] == fs["steps"]


@needs_gcc
def test_quick_run_worst_iterations_within_cap(quick_run):
    _, res = quick_run
    for tag in bi.INSTANCES:
        cap = bi.max_iter(tag)
        assert res["c"][tag]["max_iter_cap"] == cap
        assert res["c"][tag]["iterations"]["max"] <= cap
        for w in res["c"][tag]["iterations"]["worst"]:
            assert 0 <= w["index"] < 1500 and w["iterations"] <= cap


@needs_gcc
def test_quick_run_agreement_sane(quick_run):
    _, res = quick_run
    ag = res["agreement"]
    # the Python binding and the C harness run the same code on the same problems
    assert ag["python_batch_vs_c_f64_status_differs"] == 0
    assert ag["python_batch_vs_c_f64_max_abs_jerk_diff"] <= 1e-9
    assert ag["python_solve_vs_c_f64_status_differs"] == 0
    assert ag["python_solve_vs_c_f64_max_abs_jerk_diff"] <= 1e-9
    # our own float64 answers: feasible after exact forward simulation when solved
    assert ag["c_f64"]["ours_max_violation_on_solved"] <= 1e-6
    assert ag["c_s64"]["ours_max_violation_on_solved"] <= 1e-6
    for tag in ("f32", "s32"):
        a = ag[f"c_{tag}"]
        assert a["solver_ok_on_ours_solved"] >= 0.95 * a["ours_solved"]
        assert math.isfinite(a["max_violation"]) and a["max_violation"] < 1e-2

    refs = res["references"]
    for key in ("cvxopt_jerk", "cvxopt_statespace", "cvxopt_jerk_smooth", "osqp_tight",
                "osqp_default", "daqp_jerk", "daqp_position"):
        r = refs[key]
        assert "error" not in r, r.get("error")
        assert r["n"] == r["time"]["n"] > 0
        a = r["agreement"]
        assert a["ours_solved"] + a["ours_infeasible"] <= r["n"]
        if a["solver_ok_on_ours_solved"]:
            for f in ("max_violation", "rel_cost_diff_median", "rel_cost_diff_max"):
                assert a[f] is not None and math.isfinite(a[f]), (key, f)
    assert refs["cvxopt_jerk_smooth"]["compared_with"] == "s64"
    # robust references must never beat ours: lower cost while feasible, or a feasible point
    # where ours reports infeasible
    for key in ("cvxopt_statespace", "cvxopt_jerk_smooth", "daqp_jerk"):
        a = refs[key]["agreement"]
        assert a["solver_ok_on_ours_solved"] >= 0.9 * a["ours_solved"], key
        assert a["n_solver_better"] == 0, key
        assert a["feasible_point_where_ours_infeasible"] == 0, key
        assert abs(a["rel_cost_diff_median"]) < 1e-5, key
    assert res["speedup_median_ratios"]["cvxopt_jerk_over_c_f64"] > 1.0   # sanity, not a target


# ------------------------------------------------------------------ instruction counts
@needs_gcc
@needs_valgrind
def test_callgrind_axis_instruction_bounds(quick_run):
    _, res = quick_run
    cg = res["callgrind"]
    assert cg["available"] and cg["problems"] == callgrind.CALLGRIND_SUBSET
    for tag in bi.INSTANCES:
        cap = bi.max_iter(tag)
        e = cg[tag]
        assert e["function"] == bi.c_function(tag, "axis_solve")
        assert e["per_call_sum_matches_total"], tag
        assert e["iterations_max"] <= cap, tag
        assert 0 < e["per_solve_min"] <= e["per_solve_mean"] <= e["per_solve_max"]
        assert e["per_solve_mean"] <= INSTR_BOUNDS[tag]["mean"], (tag, e["per_solve_mean"])
        assert e["per_solve_max"] <= INSTR_BOUNDS[tag]["max"], (tag, e["per_solve_max"])


@needs_gcc
@needs_valgrind
def test_callgrind_flight_step_instruction_bounds(quick_run):
    _, res = quick_run
    cgf = res["callgrind"]["flight_step"]
    assert cgf is not None and cgf["available"]
    assert res["flight_step"]["callgrind"] == cgf
    assert {f["kind"] for f in cgf["flights"]} == set(flights.FLIGHT_STEP_KINDS)
    assert all(f["variant"] == 0 and f["seed"] == callgrind.CALLGRIND_SEED for f in cgf["flights"])
    for tag in bi.FLIGHT_INSTANCES:
        e = cgf[tag]
        bound = FLIGHT_INSTR_BOUNDS[tag]
        assert e["steps"] == sum(f["steps"] for f in cgf["flights"])
        assert 0 < e["sampled_even_median"] <= e["sampled_max"]
        assert e["per_step_mean"] <= bound["mean"], (tag, e["per_step_mean"])
        assert e["by_kind"]["sine"]["per_step_mean"] <= bound["sine_mean"], (tag, e["by_kind"])
        assert e["sampled_max"] <= bound["max"], (tag, e["sampled_max"])
        # a flight step is more than three axis solves' fixed cost: guidance + map + 3 solves
        assert e["per_step_mean"] > 3 * res["callgrind"][tag]["per_solve_min"]


# ------------------------------------------------------------------ peer stage (DAQP)
#: the answers of every peer variant against ours cold (exact forward simulation): DAQP runs
#: with primal_tol = 1e-12, so 1e-7 m (or m/s, ...) and 1e-9 relative cost leave margin over
#: the measured ~1e-9 / ~1e-12 while catching a wrong formulation (violations ~0.1-1)
PEER_MAX_VIOLATION = 1e-7
PEER_MAX_REL_COST = 1e-9


def _peer(res):
    peer = res["peer"]
    if not peer["daqp"]["available"]:
        pytest.skip(f"DAQP could not be built here: {peer['daqp']['reason']}")
    return peer


@needs_gcc
def test_quick_run_peer_structure(quick_run):
    out, res = quick_run
    peer = _peer(res)
    assert peer["daqp"]["version"] and "-O3" in peer["daqp"]["flags"]
    blocks = [("bench", peer["bench_set"])] + [(f"N{n}", h) for n, h in
                                              peer["scaling"]["horizons"].items()]
    assert [b for b, _ in blocks] == ["bench", "N5", "N10"]
    for label, block in blocks:
        for tag, e in block["instances"].items():
            assert e["harness"]["horizon"] == block["horizon"], (label, tag)
            for v in ("ours_cold", "ours_warm", "daqp_d_cold", "daqp_d_warm", "daqp_jerk_cold",
                      "daqp_jerk_warm"):
                for sub in ("flight", "random", "all"):
                    d = e["summary"][v][sub]
                    assert 0 < d["single"]["median_us"] <= d["single"]["max_us"], (label, v)
                    assert d["per_problem_min"]["n"] == d["single"]["n"]
    assert peer["bench_set"]["sequences"]["sequences"] >= 3
    assert set(peer["scaling"]["growth_order"]) >= {"f64 ours_cold time", "s64 daqp_d_cold time"}
    md = (out / "bench.md").read_text()
    for head in ("## Against DAQP", "## Scaling: N = 5, 10",
                 "## Targets against DAQP and for the flight step"):
        assert head in md, head
    peer_rows = [t for t in res["targets"] if t.get("group") == "peer"]
    assert len(peer_rows) >= 10 and all(t["met"] in (True, False, None) for t in peer_rows)
    assert any("N = 20" in t["target"] and t["met"] is None for t in peer_rows)  # not run


@needs_gcc
def test_quick_run_peer_answers_agree(quick_run):
    _, res = quick_run
    peer = _peer(res)
    blocks = [peer["bench_set"], *peer["scaling"]["horizons"].values()]
    for block in blocks:
        for tag, e in block["instances"].items():
            for v, a in e["agreement"].items():
                where = (block["horizon"], tag, v)
                assert a["solver_not_ok_on_ours_solved"] == 0, where
                assert a["max_violation"] <= PEER_MAX_VIOLATION, where
                assert abs(a["rel_cost_diff_max"]) <= PEER_MAX_REL_COST, where
                assert a["n_solver_better"] == 0, where
                assert a["feasible_point_where_ours_infeasible"] == 0, where
                if v == "ours_warm":
                    assert a["status_differs_from_cold"] == 0, where
