"""Hypothesis property tests of the generated axis solver (AxisMPC), both precisions.

* Feasible problems are built so that feasibility is known, not hoped for: a jerk sequence
  u with |u| <= j_max is drawn, the exact triple integrator is simulated from the drawn
  state, and the drawn boxes are widened just enough (plus a small margin) to contain that
  trajectory. u is then a certificate of feasibility, so the solver must say SOLVED and be
  no worse than u, and -- where CVXOPT certifies an optimum (quadmpc_tools/reference.py) -- not
  worse than CVXOPT by more than 1e-6 relative (floor 1e-2 m^2), with violation < 1e-7
  (float64). float32 is held to the tolerances of docs/numerics.md, "Numerics" (1e-3 cost,
  1e-4 relative violation).
* Any finite input, including hopelessly infeasible and absurdly scaled ones: every output
  finite, |jerk| <= j_max, statuses valid; NaN/Inf in the state or target -> INVALID_INPUT;
  moderate data (|x| <= 1e6) never INVALID_INPUT inside the precision's resolvable range
  (model.json ``resolvable_range_per_j_max``) and always beyond it.
* solve_batch == solve row by row (bit-identical), NaN rows included.

Deterministic (derandomize=True, no example database) and bounded (< 60 s).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadmpc_tools.reference as ref
from quadmpc import AxisLimits, AxisMPC, Status

COST_FLOOR = 1e-2
TOL = {"float64": dict(viol=1e-7, relative=False, cost=1e-6),
       "float32": dict(viol=1e-4, relative=True, cost=1e-3)}
PRECISIONS = ("float64", "float32")
FLT_MAX = float(np.finfo(np.float32).max)

COMMON = dict(derandomize=True, database=None, deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

MPC = {p: AxisMPC(p) for p in PRECISIONS}
#: the problem both precisions solve (the report's cost with the jerk floor)
REF = ref.Reference.of(MPC["float64"])
# examples compared with CVXOPT ([precision][True]) or only with the certificate ([False])
COMPARED = {p: {True: 0, False: 0} for p in PRECISIONS}


def bounded(lo: float, hi: float):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


# ------------------------------------------------------------------ feasible by construction

@st.composite
def feasible_problems(draw):
    j_max = draw(bounded(0.5, 80.0))
    p0 = draw(bounded(-30.0, 30.0))
    v0 = draw(bounded(-6.0, 6.0))
    a0 = draw(bounded(-9.0, 9.0))
    u = np.array([draw(bounded(-1.0, 1.0)) for _ in range(ref.N)]) * j_max
    xs = ref.simulate(ref.Problem(p0, v0, a0, 0.0, (0, 0, 0, 0, 0, 0)), u)
    # drawn boxes, widened to hold the certificate trajectory (steps 1..N) with a margin
    margin = draw(st.sampled_from([1e-3, 1e-2, 0.3]))
    p_min = min(p0 - draw(bounded(0.5, 30.0)), xs[:, 0].min() - margin)
    p_max = max(p0 + draw(bounded(0.5, 30.0)), xs[:, 0].max() + margin)
    if draw(st.booleans()):
        p_min, p_max = (-math.inf, p_max) if draw(st.booleans()) else (p_min, math.inf)
    v_max = max(draw(bounded(0.1, 6.0)), np.abs(xs[:, 1]).max() + margin)
    a_min = min(-draw(bounded(0.1, 9.0)), xs[:, 2].min() - margin)
    a_max = max(draw(bounded(0.1, 9.0)), xs[:, 2].max() + margin)
    kind = draw(st.sampled_from(["free", "reachable", "start", "outside"]))
    lo = p_min if math.isfinite(p_min) else p0 - 40.0
    hi = p_max if math.isfinite(p_max) else p0 + 40.0
    target = {"free": draw(bounded(lo - 20.0, hi + 20.0)), "reachable": float(xs[-1, 0]),
              "start": p0, "outside": draw(st.sampled_from([lo - 15.0, hi + 15.0]))}[kind]
    limits = (p_min, p_max, v_max, a_min, a_max, j_max)
    return ref.Problem(p0, v0, a0, target, limits), u


def violation(problem: ref.Problem, jerk, relative: bool = False) -> float:
    """Largest bound excess of the exact trajectory (reference.violation, but infinite
    position bounds are simply absent instead of producing inf/inf)."""
    p_min, p_max, v_max, a_min, a_max, j_max = problem.limits
    xs = ref.simulate(problem, jerk)
    parts = [(xs[:, 0], p_max, 1), (xs[:, 0], p_min, -1), (np.abs(xs[:, 1]), v_max, 1),
             (xs[:, 2], a_max, 1), (xs[:, 2], a_min, -1), (np.abs(np.asarray(jerk)), j_max, 1)]
    worst = 0.0
    for value, bound, sign in parts:
        if not math.isfinite(bound):
            continue
        e = np.max(sign * (value - bound))
        worst = max(worst, e / max(1.0, abs(bound)) if relative else e)
    return float(worst)


def _check_against_reference(precision: str, problem: ref.Problem, u_cert: np.ndarray):
    tol = TOL[precision]
    sol = MPC[precision].solve(problem.p0, problem.v0, problem.a0, problem.target,
                               AxisLimits(*problem.limits))
    assert np.all(np.isfinite(sol.jerk)) and np.all(np.isfinite(sol.position))
    assert sol.status == Status.SOLVED, (problem, sol)
    viol = violation(problem, sol.jerk, relative=tol["relative"])
    assert viol < tol["viol"], (problem, viol)
    j_ours = REF.cost(problem, sol.jerk)
    # never worse than the feasibility certificate (a feasible point, independent of CVXOPT)
    j_cert = REF.cost(problem, u_cert)
    assert (j_ours - j_cert) / max(j_cert, COST_FLOOR) <= tol["cost"], (problem, j_ours, j_cert)
    try:
        status, u_ref = REF.solve_cvxopt(problem)
    except (ValueError, ArithmeticError):      # CVXOPT's "domain error" on some easy problems
        status, u_ref = "reference error", None
    COMPARED[precision][status == "optimal"] += 1
    if status == "optimal":
        j_ref = REF.cost(problem, u_ref)
        assert (j_ours - j_ref) / max(j_ref, COST_FLOOR) <= tol["cost"], (problem, j_ours, j_ref)


@settings(max_examples=250, **COMMON)
@given(feasible_problems())
def test_float64_matches_cvxopt_on_feasible_problems(case):
    _check_against_reference("float64", *case)


@settings(max_examples=150, **COMMON)
@given(feasible_problems())
def test_float32_within_documented_tolerance_on_feasible_problems(case):
    _check_against_reference("float32", *case)


def test_most_feasible_examples_were_compared_with_cvxopt(capsys):
    """CVXOPT occasionally cannot certify an optimum ("domain error", stalls); those
    examples are checked against the feasibility certificate only. Most must be compared."""
    for precision, counts in COMPARED.items():
        total = counts[True] + counts[False]
        if total == 0:
            pytest.skip("the reference tests did not run in this session")
        with capsys.disabled():
            print(f"\n[properties] {precision}: {counts[True]} of {total} feasible examples "
                  f"compared with CVXOPT, the rest with the certificate only")
        assert counts[True] >= 0.8 * total, counts


# ------------------------------------------------------------------ any finite input

def any_real(moderate: bool = False):
    """Finite doubles: realistic ones, and (unless moderate) the whole range."""
    mod = st.one_of(bounded(-100.0, 100.0), bounded(-1e6, 1e6),
                    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e6, -1e6]))
    if moderate:
        return mod
    return st.one_of(mod, st.floats(allow_nan=False, allow_infinity=False),
                     st.sampled_from([1e300, -1e300, FLT_MAX, -FLT_MAX, 3.5e38, 1e38, 1e20]))


@st.composite
def valid_limits(draw, moderate: bool = False):
    r = any_real(moderate)
    p = sorted([draw(r), draw(r)])
    if draw(st.booleans()):
        p[draw(st.integers(0, 1))] = -math.inf if draw(st.booleans()) else math.inf
        p = sorted(p)
        if p[0] == math.inf or p[1] == -math.inf:       # keep the box non-empty
            p = [-math.inf, math.inf]
    a = sorted([draw(r), draw(r)])
    return AxisLimits(p[0], p[1], abs(draw(r)), a[0], a[1], abs(draw(r)))


def _jerk_bound(precision: str, j_max: float) -> float:
    return float(np.float32(j_max)) if precision == "float32" else j_max


def _check_safe(precision, sol, limits):
    assert sol.status in set(Status)
    for arr in (sol.jerk, sol.position, sol.velocity, sol.acceleration):
        assert np.all(np.isfinite(arr)), sol
    if sol.status == Status.INVALID_INPUT:
        assert np.all(sol.jerk == 0)
    else:
        assert np.all(np.abs(sol.jerk) <= _jerk_bound(precision, limits.j_max)), sol
    assert 0 <= sol.iterations <= MPC[precision].max_iter


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=400, **COMMON)
@given(data=st.data())
def test_any_finite_input_gives_finite_output_within_jerk_box(precision, data):
    limits = data.draw(valid_limits())
    r = any_real()
    p0, v0, a0, target = (data.draw(r) for _ in range(4))
    with np.errstate(over="ignore"):
        sol = MPC[precision].solve(p0, v0, a0, target, limits)
    _check_safe(precision, sol, limits)


def range_use(mpc: AxisMPC, p0, v0, a0, target, limits: AxisLimits) -> float:
    """How much of the instance's resolvable range the offsets use (> 1: refused): the
    largest of |target - p0| and the distances of p0, v0, a0 outside their boxes, each over
    its range per unit j_max (model.json) times j_max. The C rule, in float64."""
    inst = mpc.instance
    name = inst.prefix(mpc.precision)[:-1]
    rng = inst.drop.meta["instances"][name]["resolvable_range_per_j_max"]
    # the values the instance sees (float32 rounds them, e.g. j_max = 1e-300 to 0)
    real = np.float32 if mpc.precision == "float32" else np.float64
    with np.errstate(over="ignore"):
        p0, v0, a0, target = (float(real(x)) for x in (p0, v0, a0, target))
        p_min, p_max, v_max, a_min, a_max, j_max = (float(real(x)) for x in limits.as_tuple())
    if j_max == 0:
        return 0.0
    offsets = {"target": abs(target - p0), "position": max(p_min - p0, p0 - p_max, 0.0),
               "velocity": max(abs(v0) - v_max, 0.0),
               "acceleration": max(a_min - a0, a0 - a_max, 0.0)}
    return max(offsets[k] / (rng[k] * j_max) for k in offsets)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=300, **COMMON)
@given(data=st.data())
def test_moderate_valid_input_is_invalid_only_beyond_the_resolvable_range(precision, data):
    """|every value| <= 1e6: nothing can overflow, so INVALID_INPUT means the offsets are
    beyond what the precision resolves (test_resolvable_range.py) -- and only then."""
    limits = data.draw(valid_limits(moderate=True))
    r = any_real(moderate=True)
    p0, v0, a0, target = (data.draw(r) for _ in range(4))
    mpc = MPC[precision]
    sol = mpc.solve(p0, v0, a0, target, limits)
    _check_safe(precision, sol, limits)
    use = range_use(mpc, p0, v0, a0, target, limits)
    if use < 0.999:
        assert sol.status != Status.INVALID_INPUT, (p0, v0, a0, target, limits, use)
    elif use > 1.001:
        assert sol.status == Status.INVALID_INPUT, (p0, v0, a0, target, limits, use)


@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=150, **COMMON)
@given(data=st.data())
def test_non_finite_state_or_target_is_invalid_input(precision, data):
    limits = data.draw(valid_limits(moderate=True))
    args = [data.draw(any_real(moderate=True)) for _ in range(4)]
    for k in data.draw(st.sets(st.integers(0, 3), min_size=1)):
        args[k] = data.draw(st.sampled_from([math.nan, math.inf, -math.inf]))
    sol = MPC[precision].solve(*args, limits)
    assert sol.status == Status.INVALID_INPUT
    assert np.all(sol.jerk == 0) and np.all(np.isfinite(sol.position)) and sol.iterations == 0


# ------------------------------------------------------------------ batch == single

@pytest.mark.parametrize("precision", PRECISIONS)
@settings(max_examples=120, **COMMON)
@given(data=st.data())
def test_solve_batch_equals_solve(precision, data):
    limits = data.draw(valid_limits(moderate=True))
    m = data.draw(st.integers(1, 8))
    row = st.one_of(any_real(moderate=True), st.sampled_from([math.nan, math.inf]))
    states = np.array([[data.draw(row) for _ in range(3)] for _ in range(m)])
    targets = np.array([data.draw(row) for _ in range(m)])
    mpc = MPC[precision]
    batch = mpc.solve_batch(states, targets, limits)
    assert batch.jerk.shape == (m, mpc.horizon)
    for i in range(m):
        one = mpc.solve(*states[i], targets[i], limits)
        np.testing.assert_array_equal(batch.jerk[i], one.jerk)
        assert batch.status[i] == one.status and batch.iterations[i] == one.iterations
        finite = np.all(np.isfinite(states[i])) and np.isfinite(targets[i])
        if not finite:
            assert batch.status[i] == Status.INVALID_INPUT
        elif range_use(mpc, *states[i], targets[i], limits) < 0.999:
            assert batch.status[i] != Status.INVALID_INPUT


def test_feasible_generator_really_is_feasible():
    """Guard on the construction itself: the certificate satisfies its own boxes."""
    @settings(max_examples=200, **COMMON)
    @given(feasible_problems())
    def check(case):
        problem, u = case
        assert violation(problem, u) <= 0.0
    check()
