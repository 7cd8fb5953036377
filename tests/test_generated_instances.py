"""The property and bad-input tests, over generated drops of other horizons and steps
(tests/drops.py: N = 3..40, dt = 0.1..0.01, both packaged costs, both precisions), not only
the committed one. The reference agreement over the same drops is in test_axis_reference.py.

* feasible by construction (a jerk certificate within the box, the boxes widened to hold its
  trajectory): SOLVED, no worse than the certificate, violation within the precision's
  tolerance;
* any finite input: finite outputs, jerk within the box, iterations within the cap; NaN/Inf ->
  INVALID_INPUT with zero jerk; moderate data INVALID_INPUT exactly beyond the resolvable
  range;
* bad arguments raise ValueError naming them; the Controller of a generated instance refuses
  bad options the same way and takes its control period from the instance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadmpc_tools.reference as ref
from drops import SWEEP, sweep_id, sweep_instance
from test_properties import range_use
from quadmpc import AxisLimits, AxisMPC, Controller, Status, paths
from firmware_sim import scenarios as sc

GENERATED = [s for s in SWEEP if s != (5, 0.08)]
CASES = [(h, dt, cost, p) for h, dt in GENERATED for cost in ("report", "smooth")
         for p in ("float64", "float32")]
IDS = [f"{sweep_id(h, dt)}-{c}-{p}" for h, dt, c, p in CASES]
TOL = {"float64": dict(viol=1e-7, relative=False, cost=1e-6),
       "float32": dict(viol=1e-4, relative=True, cost=1e-3)}
COMMON = dict(derandomize=True, database=None, deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                     HealthCheck.function_scoped_fixture])


def bounded(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def mpc_of(horizon, dt, cost, precision) -> AxisMPC:
    return AxisMPC(precision, instance=sweep_instance(horizon, dt, cost))


@pytest.mark.parametrize("horizon,dt,cost,precision", CASES, ids=IDS)
@settings(max_examples=40, **COMMON)
@given(data=st.data())
def test_feasible_by_construction_is_solved_and_no_worse_than_the_certificate(
        horizon, dt, cost, precision, data):
    mpc = mpc_of(horizon, dt, cost, precision)
    reference = ref.Reference.of(mpc)
    j_max = data.draw(bounded(5.0, 80.0))
    p0, v0, a0 = data.draw(bounded(-20, 20)), data.draw(bounded(-5, 5)), data.draw(bounded(-8, 8))
    u = np.array([data.draw(bounded(-1.0, 1.0)) for _ in range(horizon)]) * j_max
    xs = reference.simulate(ref.Problem(p0, v0, a0, 0.0, (0,) * 6), u)
    margin = data.draw(st.sampled_from([1e-2, 0.3]))
    limits = (min(p0 - 5, xs[:, 0].min() - margin), max(p0 + 5, xs[:, 0].max() + margin),
              max(1.0, np.abs(xs[:, 1]).max() + margin), min(-1.0, xs[:, 2].min() - margin),
              max(1.0, xs[:, 2].max() + margin), j_max)
    target = data.draw(st.one_of(st.just(float(xs[-1, 0])), bounded(limits[0], limits[1])))
    problem = ref.Problem(p0, v0, a0, target, limits)
    sol = mpc.solve(p0, v0, a0, target, AxisLimits(*limits))
    assert sol.status == Status.SOLVED, (problem, sol)
    tol = TOL[precision]
    assert reference.violation(problem, sol.jerk, relative=tol["relative"]) <= tol["viol"]
    j_ours, j_cert = reference.cost(problem, sol.jerk), reference.cost(problem, u)
    assert (j_ours - j_cert) / max(j_cert, 1e-2) <= tol["cost"], (problem, j_ours, j_cert)


def any_real():
    return st.one_of(bounded(-100.0, 100.0), bounded(-1e6, 1e6),
                     st.floats(allow_nan=False, allow_infinity=False),
                     st.sampled_from([0.0, 1e-300, 1e300, -3.5e38]))


@pytest.mark.parametrize("horizon,dt,cost,precision", CASES, ids=IDS)
@settings(max_examples=60, **COMMON)
@given(data=st.data())
def test_any_finite_input_is_safe(horizon, dt, cost, precision, data):
    mpc = mpc_of(horizon, dt, cost, precision)
    r = any_real()
    p = sorted([data.draw(r), data.draw(r)])
    a = sorted([data.draw(r), data.draw(r)])
    limits = AxisLimits(p[0], p[1], abs(data.draw(r)), a[0], a[1], abs(data.draw(r)))
    with np.errstate(over="ignore"):
        sol = mpc.solve(data.draw(r), data.draw(r), data.draw(r), data.draw(r), limits)
    for arr in (sol.jerk, sol.position, sol.velocity, sol.acceleration):
        assert np.all(np.isfinite(arr)), sol
    with np.errstate(over="ignore"):
        bound = float(np.float32(limits.j_max)) if precision == "float32" else limits.j_max
    assert np.all(np.abs(sol.jerk) <= bound) and 0 <= sol.iterations <= mpc.max_iter


@pytest.mark.parametrize("horizon,dt,cost,precision", CASES, ids=IDS)
def test_non_finite_and_moderate_inputs(horizon, dt, cost, precision):
    mpc = mpc_of(horizon, dt, cost, precision)
    lim = AxisLimits(-10, 10, 3, -5, 5, 40)
    for bad in ((math.nan, 0, 0, 1), (0, math.inf, 0, 1), (0, 0, -math.inf, 1), (0, 0, 0, math.nan)):
        sol = mpc.solve(*bad, lim)
        assert sol.status == Status.INVALID_INPUT and np.all(sol.jerk == 0)
    rng = np.random.default_rng(horizon)
    for _ in range(200):
        x = rng.uniform(-1e3, 1e3, 4)
        # moderate data is refused only beyond the precision's resolvable range (x j_max)
        use = range_use(mpc, *x, lim)
        if use < 0.999:
            assert mpc.solve(*x, lim).status != Status.INVALID_INPUT, (x, use)
        elif use > 1.001:
            assert mpc.solve(*x, lim).status == Status.INVALID_INPUT, (x, use)


@pytest.mark.parametrize("horizon,dt", GENERATED, ids=[sweep_id(*s) for s in GENERATED])
def test_bad_arguments_name_themselves(horizon, dt):
    mpc = mpc_of(horizon, dt, "smooth", "float32")
    with pytest.raises(ValueError, match="limits"):
        mpc.solve(0, 0, 0, 1, (-1, 1, 1, -1, 1, 1))
    with pytest.raises(ValueError, match="target"):
        mpc.solve(0, 0, 0, "x", AxisLimits(-1, 1, 1, -1, 1, 1))
    with pytest.raises(ValueError, match="states"):
        mpc.solve_batch(np.zeros((3, 2)), np.zeros(3), AxisLimits(-1, 1, 1, -1, 1, 1))
    inst = sweep_instance(horizon, dt, "smooth")
    circle = paths.Circle((0, 0, 2), 20.0)
    ctrl = Controller(sc.report_vehicle(), circle, instance=inst, initial_position=(15, 0, 2))
    assert ctrl.dt == dt and ctrl.config["disturbance_gain"] == pytest.approx(min(10, 1 / dt))
    with pytest.raises(ValueError, match=r"disturbance_gain.*1/dt"):
        Controller(sc.report_vehicle(), circle, instance=inst, disturbance_gain=1.01 / dt)
    with pytest.raises(ValueError, match="vel_blend"):
        Controller(sc.report_vehicle(), circle, instance=inst, vel_blend=-0.5)
    with pytest.raises(ValueError, match="a contains NaN"):
        ctrl.step((15, 0, 2), (0, 0, 0), (math.nan, 0, 0), np.eye(3))


@pytest.mark.parametrize("horizon, dt", SWEEP, ids=[sweep_id(*s) for s in SWEEP])
def test_drop_compiles_with_werror(horizon, dt, tmp_path):
    """Every drop is warning-free C99 under the firmware's warning set, not only the packaged
    one (`make firmware` gates that one with -Werror at -O2): at N >= 10 the structured
    constraint scan once left an unused copy of the iterate ("set but not used").
    The CasADi maps (``*_maps.c``) are compiled at -O0: they are straight-line arithmetic on
    constant-indexed arrays, where the front end's warnings (unused, set-but-unused, sign,
    conversions) are the ones that can fire, and at N = 40 -O2 costs 5x as long on them for
    flow warnings with nothing to find; the packaged drop's maps get -O2 in `make firmware`.
    Every other file is compiled at -O2, as the firmware builds it."""
    import os
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    from drops import _drop_dir

    drop = _drop_dir(horizon, dt)

    def compile_one(src):
        opt = "-O0" if src.name.endswith("_maps.c") else "-O2"
        cmd = ["gcc", "-std=c99", opt, "-ffp-contract=off", "-Wall", "-Wextra", "-Werror",
               f"-I{drop / 'include'}", f"-I{drop / 'src'}", "-c", str(src),
               "-o", str(tmp_path / (src.stem + ".o"))]
        return src, subprocess.run(cmd, capture_output=True, text=True)

    # one compiler per CPU (the files are independent): the same commands, side by side
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        results = list(pool.map(compile_one, sorted((drop / "src").glob("*.c"))))
    for src, r in results:
        assert r.returncode == 0, f"{src.name}: {r.stderr[-800:]}"
