"""The generated solver against independent references (quadmpc_tools/reference.py).

10,000 seeded instances (5 families: nothing active, far targets, state on a bound, target
outside the box, generic) are solved by CVXOPT on the state-space form of the packaged report
instance's problem (its weights as generated: position 1 plus the 1e-9 jerk floor); OSQP at
tight tolerance cross-checks a subset; 300 more per instance for generated drops of other
horizons, steps and both costs (tests/drops.py). Tolerances (float64 / float32): constraint
violation 1e-7 absolute / 1e-4 relative; cost within 1e-6 / 1e-3 relative of the reference
optimum, relative to max(J_ref, 1e-2 m^2) so that a reachable target (J_ref ~ 0) is not a
division by zero.
"""
from __future__ import annotations

import numpy as np
import pytest

import quadmpc_tools.reference as ref
from drops import COSTS, SWEEP, sweep_id, sweep_instance
from quadmpc import AxisLimits, AxisMPC, Status

N_INSTANCES = 10_000
COST_FLOOR = 1e-2
TOL = {"float64": dict(viol=1e-7, relative=False, cost=1e-6),
       "float32": dict(viol=1e-4, relative=True, cost=1e-3)}


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("instances",)   # the 10,000 CVXOPT reference solves


@pytest.fixture(scope="module")
def report_ref():
    """The packaged report instance's problem; both precisions solve the same weights."""
    r = ref.Reference.of(AxisMPC("float64", cost="report"))
    assert r.w == ref.Reference.of(AxisMPC("float32", cost="report")).w
    return r


@pytest.fixture(scope="module")
def instances(report_ref):
    rng = np.random.default_rng(20261214)
    problems = ref.random_problems(rng, N_INSTANCES)
    return [(p, *report_ref.solve_cvxopt(p)) for p in problems]


def test_zoh_model_is_exact_discretization():
    """CasADi model (codegen) == the reference's closed form == scipy expm of the continuous
    triple integrator (the augmented matrix exponential expm([[Ac, Bc], [0, 0]] dt))."""
    import scipy.linalg
    from codegen.model import AxisModel

    M = np.zeros((4, 4))
    M[0, 1] = M[1, 2] = M[2, 3] = 1.0
    E = scipy.linalg.expm(M * ref.DT)
    np.testing.assert_allclose(ref.A_ZOH, E[:3, :3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ref.B_ZOH, E[:3, 3], rtol=0, atol=1e-15)
    A, B = AxisModel().zoh_numeric()
    np.testing.assert_allclose(A, ref.A_ZOH, rtol=0, atol=1e-15)
    np.testing.assert_allclose(B, ref.B_ZOH, rtol=0, atol=1e-15)
    # ...and the report's eq. 17 is not: its position rows weight every past jerk by dt^3/6.
    dt = ref.DT
    report_p2_from_u0 = dt**3 / 6
    exact_p2_from_u0 = (A @ B)[0]
    assert abs(exact_p2_from_u0 - report_p2_from_u0) > 5 * report_p2_from_u0


def test_metadata_matches_codegen_defaults():
    from quadmpc_codegen.spec import JERK_FLOOR, SMOOTH_JERK_WEIGHT

    mpc = AxisMPC()
    assert mpc.horizon == ref.N and mpc.dt == ref.DT
    # the report's cost, with the jerk floor every instance gets (docs/flight.md)
    assert dict(mpc.weights) == {"position": 1.0, "velocity": 0.0, "acceleration": 0.0,
                                 "jerk": JERK_FLOOR}
    assert AxisMPC(cost="smooth").weights["jerk"] == SMOOTH_JERK_WEIGHT
    with pytest.raises(AttributeError):
        mpc.horizon = 7


def check_against_reference(mpc, reference, solved, precision, require_families=True):
    """Our answer vs the reference optimum on (problem, status, u_ref) triples."""
    tol = TOL[precision]
    compared = worst_cost = worst_viol = 0.0
    families_active = set()
    ref_failures = 0
    for i, (p, status, u_ref) in enumerate(solved):
        sol = mpc.solve(p.p0, p.v0, p.a0, p.target, AxisLimits(*p.limits))
        assert np.all(np.isfinite(sol.jerk))
        assert np.all(np.abs(sol.jerk) <= p.limits[5] * (1 + 1e-6))
        if status != "optimal":
            # the reference could not certify optimality or feasibility; ours must still be safe
            ref_failures += 1
            continue
        assert sol.status == Status.SOLVED, (i, p, sol)
        viol = reference.violation(p, sol.jerk, relative=tol["relative"])
        assert viol <= tol["viol"], (i, p, viol)
        j_ref = reference.cost(p, u_ref)
        j_ours = reference.cost(p, sol.jerk)
        rel = (j_ours - j_ref) / max(j_ref, COST_FLOOR)
        # one-sided: a feasible answer below a true optimum is impossible, so "ours lower"
        # only measures the reference's own tolerance (CVXOPT stops at ~1e-8 absolute)
        assert rel <= tol["cost"], (i, p, j_ours, j_ref)
        compared += 1
        worst_cost = max(worst_cost, rel)
        worst_viol = max(worst_viol, viol)
        if len(np.flatnonzero(np.isclose(np.abs(sol.jerk), p.limits[5]))) >= 2:
            families_active.add(i % 5)
    assert compared >= 0.97 * len(solved), (compared, ref_failures)
    if require_families:
        assert families_active >= {1, 3}, "far targets must exercise several active jerk bounds"
    return compared, worst_cost, worst_viol


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_agrees_with_cvxopt_on_seeded_instances(instances, report_ref, precision):
    compared, worst_cost, worst_viol = check_against_reference(
        AxisMPC(precision, cost="report"), report_ref, instances, precision)
    print(f"{precision}: {compared:.0f} compared, worst rel cost {worst_cost:.2e}, "
          f"worst violation {worst_viol:.2e}")


SWEEP_PROBLEMS = 300


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("cost", COSTS)
@pytest.mark.parametrize("horizon,dt", [s for s in SWEEP if s != (5, 0.08)],
                         ids=[sweep_id(*s) for s in SWEEP if s != (5, 0.08)])
def test_generated_instances_agree_with_cvxopt(horizon, dt, cost, precision):
    """Drops of other horizons and steps (quadmpc.codegen), both costs and precisions, against
    the reference built from the instance's own (N, dt, weights)."""
    mpc = AxisMPC(precision, instance=sweep_instance(horizon, dt, cost))
    assert (mpc.horizon, mpc.dt) == (horizon, dt)
    reference = ref.Reference.of(mpc)
    rng = np.random.default_rng(1000 * horizon + int(1000 * dt))
    solved = [(p, *reference.solve_cvxopt(p)) for p in ref.random_problems(rng, SWEEP_PROBLEMS)]
    compared, worst_cost, worst_viol = check_against_reference(mpc, reference, solved, precision,
                                                               require_families=False)
    print(f"N={horizon} dt={dt} {cost} {precision}: {compared:.0f} compared, worst rel cost "
          f"{worst_cost:.2e}, worst violation {worst_viol:.2e}")


def test_osqp_cross_check(instances, report_ref):
    """OSQP (eps 1e-9, polished) on a subset: our answer is never worse than OSQP's.

    OSQP (first-order ADMM) often stops at max_iter at this tolerance on this problem, so only
    the instances it certifies are compared; at least a third must be."""
    mpc = AxisMPC("float64")
    checked = 0
    for p, status, u_ref in instances[:300]:
        st, u_osqp = report_ref.solve_osqp(p)
        if status != "optimal" or st != "optimal":
            continue
        sol = mpc.solve(p.p0, p.v0, p.a0, p.target, AxisLimits(*p.limits))
        j_osqp, j_ours = report_ref.cost(p, u_osqp), report_ref.cost(p, sol.jerk)
        # OSQP's own accuracy limits this comparison: ours may only be better, or equal.
        assert j_ours <= j_osqp + 1e-4 * max(j_osqp, COST_FLOOR)
        assert ref.violation(p, u_osqp) < 1e-5
        checked += 1
    assert checked >= 100


def test_infeasible_initial_state_gives_relaxed_safe_jerk():
    lim = AxisLimits(-10, 10, 2.0, -4, 4, 30)
    for precision in ("float64", "float32"):
        mpc = AxisMPC(precision)
        for v0 in (6.0, -6.0, 20.0):                      # |v0| far above v_max
            sol = mpc.solve(0.0, v0, 0.0, 5.0, lim)
            assert sol.status == Status.INFEASIBLE
            assert np.all(np.isfinite(sol.jerk)) and np.max(np.abs(sol.jerk)) <= 30 * (1 + 1e-6)
            # the relaxed plan brakes as hard as the jerk box allows
            assert np.sign(sol.jerk[0]) == -np.sign(v0)
            assert abs(sol.velocity[-1]) < abs(v0)
        sol = mpc.solve(0.0, 0.0, 9.0, 0.0, lim)          # a0 outside [a_min, a_max]
        assert sol.status == Status.INFEASIBLE and sol.jerk[0] == pytest.approx(-30, rel=1e-5)
        status, _ = ref.solve_cvxopt(ref.Problem(0.0, 6.0, 0.0, 5.0, lim.as_tuple()))
        assert status != "optimal"


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("bad", [(np.nan, 0, 0, 0), (0, np.inf, 0, 0), (0, 0, -np.inf, 0),
                                 (0, 0, 0, np.nan), (1e300, 0, 0, 0)])
def test_nan_or_inf_input_gives_invalid_input_and_zero_jerk(precision, bad):
    if precision == "float64" and bad[0] == 1e300:
        bad = (1e308, 1e308, 0, -1e308)
    sol = AxisMPC(precision).solve(*bad, AxisLimits(-5, 5, 3, -5, 5, 60))
    assert sol.status == Status.INVALID_INPUT
    assert np.all(sol.jerk == 0) and np.all(np.isfinite(sol.position))


@pytest.mark.parametrize("kwargs, match", [
    (dict(p_min=1, p_max=0), "p_min"), (dict(a_min=2, a_max=1), "a_min"),
    (dict(v_max=-1), "v_max"), (dict(j_max=-1), "j_max"), (dict(v_max=np.nan), "v_max"),
    (dict(a_max=np.inf), "a_max"), (dict(j_max="x"), "j_max"),
])
def test_bad_limits_raise_value_error_naming_argument(kwargs, match):
    base = dict(p_min=-5, p_max=5, v_max=3, a_min=-5, a_max=5, j_max=60)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        AxisLimits(**base)


def test_bad_arguments_raise_value_error():
    mpc = AxisMPC()
    lim = AxisLimits(-5, 5, 3, -5, 5, 60)
    with pytest.raises(ValueError, match="precision"):
        AxisMPC("float16")
    with pytest.raises(ValueError, match="limits"):
        mpc.solve(0, 0, 0, 1, (-5, 5, 3, -5, 5, 60))
    with pytest.raises(ValueError, match="target"):
        mpc.solve(0, 0, 0, "far", lim)
    with pytest.raises(ValueError, match="states"):
        mpc.solve_batch(np.zeros((4, 2)), np.zeros(4), lim)
    with pytest.raises(ValueError, match="targets"):
        mpc.solve_batch(np.zeros((4, 3)), np.zeros(3), lim)


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_batch_matches_single_solves(precision):
    rng = np.random.default_rng(7)
    mpc = AxisMPC(precision)
    lim = AxisLimits(-5, 5, 3, -5, 5, 60)
    states = rng.uniform([-4, -2, -3], [4, 2, 3], size=(200, 3))
    states[::3] = states[::3].copy()
    targets = rng.uniform(-8, 8, size=200)
    states_f = np.asfortranarray(states)       # non-contiguous input must be handled
    batch = mpc.solve_batch(states_f, targets, lim)
    for k in range(200):
        single = mpc.solve(*states[k], targets[k], lim)
        np.testing.assert_array_equal(batch.jerk[k], single.jerk)
        assert batch.status[k] == single.status and batch.iterations[k] == single.iterations


def test_iterations_bounded_and_reported(instances):
    mpc = AxisMPC()
    iters = [mpc.solve(p.p0, p.v0, p.a0, p.target, AxisLimits(*p.limits)).iterations
             for p, _, _ in instances[:2000]]
    assert max(iters) < mpc.max_iter
    assert np.mean(iters) > 0
