"""The independent reference for the per-axis QP, for the tests and the tools alike.

Written from the problem statement, not from codegen/: the exact ZOH triple integrator over N
steps (closed form; tests/test_axis_reference.py checks it against scipy's matrix exponential
and against the generator's model), the problem's cost and boxes, and the QP solved by the
report's solver (CVXOPT) and by OSQP / DAQP from Python.

Two ways in, over the same model and the same state-space QP:

* one problem at a time (the tests, ``drop_costs``): ``Problem``, ``random_problems`` and
  ``Reference(horizon, dt, weights)`` (``Reference.of(mpc)`` reads them from an AxisMPC):
  ``simulate``, ``cost``, ``violation``, ``solve_cvxopt``, ``solve_osqp``. The module-level
  functions are the report's problem (N = 5, dt = 0.08 s, cost sum (target - p_i)^2);
* a problem set at a time, timed (the benchmark, ``quadmpc_tools.bench``): ``evaluate``,
  ``agreement`` and the solver functions ``cvxopt_jerk``, ``cvxopt_statespace``,
  ``osqp_statespace``, ``daqp_solve``. Every answer is checked against ours by exact forward
  simulation of its jerk (``agreement``): constraint violation and relative cost difference
  on the compared instance's cost sum (target - p_i)^2 + w_jerk sum j_i^2 (w_jerk = 0: the
  report's cost). Each solver function returns (jerk (M, N), ok (M,), times_ns (M,),
  statuses, info). OSQP's generated C is bench/osqp_codegen.py; the line-up the benchmark
  runs is bench/lineup.py.

The state-space QP: variables z = (u_0..u_{N-1}, x_1..x_N), dynamics as equalities, boxes as
variable bounds; it is well conditioned, unlike the report's jerk-coordinate QP (cond ~1.6e9).
The benchmark's solvers measure positions from the target (deviation coordinates: no linear
cost term, bounds updated per problem); the per-problem reference from 0, as given.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from quadmpc.status import Status

from .bench.stats import dist_us

if TYPE_CHECKING:                      # the benchmark's problem set: state, target, limits
    from .bench.problems import ProblemSet

DT = 0.08
N = 5
WEIGHT_NAMES = ("position", "velocity", "acceleration", "jerk")

#: floor of the cost in the relative cost difference (J_solver - J_ours) / max(J_ours, floor)
COST_FLOOR = 1.0e-6
#: a reference answer counts as feasible if its simulated violation is below this [m, m/s, ...]
FEAS_TOL = 1.0e-6
INF_CLIP = 1.0e30
#: "ours beaten": a feasible (<= FEAS_TOL) reference answer with a cost lower than ours by this
BETTER_REL = 1.0e-5


# ============================================================================ model
def zoh(dt: float = DT) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH of the triple integrator: A = expm(M dt), B = int_0^dt expm(M s) ds e_3 (M is
    nilpotent, so both are the first terms of the series)."""
    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt ** 3 / 6.0, dt * dt / 2.0, dt])
    return A, B


A_ZOH, B_ZOH = zoh()


@dataclass(frozen=True)
class Problem:
    p0: float
    v0: float
    a0: float
    target: float
    limits: tuple  # (p_min, p_max, v_max, a_min, a_max, j_max)


class Reference:
    """min sum_{i=1..N} w_p (target - p_i)^2 + w_v v_i^2 + w_a a_i^2 + w_j j_{i-1}^2 under the
    exact ZOH triple integrator and the box limits.

    Also the condensed model: rows p_1..p_N, v_1..v_N, a_1..a_N of x_rows = Sx @ x0 + Su @ u
    (``Sp``, ``Sv``, ``Sa`` the three blocks of ``Su``), which the benchmark's solvers use."""

    def __init__(self, horizon: int = N, dt: float = DT, weights=None) -> None:
        w = dict(weights or {})
        self.N = self.n = int(horizon)
        self.dt = float(dt)
        self.w = {k: float(w.get(k, d)) for k, d in zip(WEIGHT_NAMES, (1.0, 0.0, 0.0, 0.0))}
        self.A, self.B = zoh(self.dt)
        n = self.n
        Sx = np.zeros((3 * n, 3))
        Su = np.zeros((3 * n, n))
        powers = [np.eye(3)]
        for _ in range(n):
            powers.append(self.A @ powers[-1])
        for k in range(1, n + 1):
            for r in range(3):
                Sx[r * n + k - 1] = powers[k][r]
                for i in range(k):
                    Su[r * n + k - 1, i] = (powers[k - 1 - i] @ self.B)[r]
        self.Sx, self.Su = Sx, Su
        self.Sp, self.Sv, self.Sa = Su[:n], Su[n:2 * n], Su[2 * n:]

    @classmethod
    def of(cls, mpc) -> "Reference":
        """The problem an AxisMPC solves (its horizon, dt and weights as generated)."""
        return cls(mpc.horizon, mpc.dt, mpc.weights)

    # ---- one problem ---------------------------------------------------------------------
    def simulate(self, p: Problem, jerk: np.ndarray) -> np.ndarray:
        """States x_1..x_N (N x 3) under the jerk sequence."""
        x = np.array([p.p0, p.v0, p.a0])
        out = []
        for u in jerk:
            x = self.A @ x + self.B * u
            out.append(x)
        return np.array(out)

    def cost(self, p: Problem, jerk: np.ndarray) -> float:
        xs, w = self.simulate(p, jerk), self.w
        return float(w["position"] * np.sum((p.target - xs[:, 0]) ** 2)
                     + w["velocity"] * np.sum(xs[:, 1] ** 2)
                     + w["acceleration"] * np.sum(xs[:, 2] ** 2)
                     + w["jerk"] * np.sum(np.asarray(jerk) ** 2))

    def violation(self, p: Problem, jerk: np.ndarray, relative: bool = False) -> float:
        """Largest constraint violation (0 if feasible); relative: divided by max(1, |bound|)."""
        p_min, p_max, v_max, a_min, a_max, j_max = p.limits
        xs = self.simulate(p, jerk)
        jerk = np.asarray(jerk)

        def excess(value, bound, sign):
            e = sign * (value - bound)
            if relative:
                e = e / max(1.0, abs(bound))
            return np.max(e, initial=0.0)

        parts = [excess(xs[:, 0], p_max, 1), excess(xs[:, 0], p_min, -1),
                 excess(np.abs(xs[:, 1]), v_max, 1), excess(xs[:, 2], a_max, 1),
                 excess(xs[:, 2], a_min, -1), excess(np.abs(jerk), j_max, 1)]
        return float(max(parts))

    def solve_cvxopt(self, p: Problem) -> tuple[str, np.ndarray | None]:
        """The state-space QP by CVXOPT. Tight tolerances first; interior-point methods can
        stall there ('unknown'), so retry looser before giving up (the answer is then still
        checked by cost and feasibility)."""
        for tol in (1e-12, 1e-10, 1e-9):
            status, u = self._solve_cvxopt(p, tol)
            if status == "optimal" or "infeasible" in status:
                return status, u
        return status, u

    def _solve_cvxopt(self, p: Problem, tol: float) -> tuple[str, np.ndarray | None]:
        from cvxopt import matrix, solvers

        solvers.options.update(show_progress=False, abstol=tol, reltol=tol, feastol=tol,
                               maxiters=200)
        Aeq, Pdiag = state_space(self, self.w)
        q = state_space_linear(self, self.w, p.target, origin=0.0)
        beq, lo, hi = state_space_bounds(self, (p.p0, p.v0, p.a0), p.target, p.limits,
                                         origin=0.0)
        eye = np.eye(Pdiag.size)
        finite_hi, finite_lo = np.isfinite(hi), np.isfinite(lo)
        G = np.vstack([eye[finite_hi], -eye[finite_lo]])
        h = np.concatenate([hi[finite_hi], -lo[finite_lo]])
        sol = solvers.qp(matrix(np.diag(Pdiag)), matrix(q), matrix(G), matrix(h), matrix(Aeq),
                         matrix(beq))
        if sol["status"] != "optimal":
            return sol["status"], None
        return "optimal", np.array(sol["x"]).ravel()[:self.N]

    def solve_osqp(self, p: Problem) -> tuple[str, np.ndarray | None]:
        """The state-space QP by OSQP at tight tolerance, polished."""
        import osqp

        P, _, A = osqp_problem(self, weights=self.w)
        q = state_space_linear(self, self.w, p.target, origin=0.0)
        lo, hi = osqp_bounds(self, (p.p0, p.v0, p.a0), p.target, p.limits, origin=0.0)
        solver = osqp.OSQP()
        solver.setup(P, q, A, lo, hi, eps_abs=1e-9, eps_rel=1e-9, max_iter=100000,
                     polishing=True, verbose=False)
        res = solver.solve()
        status = str(res.info.status).lower()
        if "solved" not in status or "inaccurate" in status:
            return status, None
        return "optimal", np.asarray(res.x)[:self.N]

    # ---- many problems (vectorized over M) -----------------------------------------------
    def simulate_batch(self, state: np.ndarray, jerk: np.ndarray):
        """Forward simulation x <- A x + B u (vectorized over M): p, v, a of shape (M, N)."""
        x = np.array(state, dtype=float, copy=True)
        out = np.empty((3, x.shape[0], self.n))
        for k in range(self.n):
            x = x @ self.A.T + np.outer(jerk[:, k], self.B)
            out[:, :, k] = x.T
        return out[0], out[1], out[2]

    def evaluate(self, state, target, limits, jerk, w_jerk: float = 0.0):
        """(cost, max violation) per problem; NaN jerk rows give (inf, inf).

        cost = sum (target - p_i)^2 + w_jerk sum j_i^2 (w_jerk = 0: the report's cost)."""
        jerk = np.asarray(jerk, dtype=float)
        bad = ~np.all(np.isfinite(jerk), axis=1)
        j = np.where(bad[:, None], 0.0, jerk)
        p, v, a = self.simulate_batch(state, j)
        cost = np.sum((target[:, None] - p) ** 2, axis=1) + w_jerk * np.sum(j * j, axis=1)
        lim = limits
        with np.errstate(invalid="ignore"):
            viol = np.max(np.stack([
                np.max(lim[:, 0:1] - p, axis=1), np.max(p - lim[:, 1:2], axis=1),
                np.max(np.abs(v) - lim[:, 2:3], axis=1),
                np.max(lim[:, 3:4] - a, axis=1), np.max(a - lim[:, 4:5], axis=1),
                np.max(np.abs(j) - lim[:, 5:6], axis=1)]), axis=0)
        viol = np.maximum(viol, 0.0)
        cost[bad] = np.inf
        viol[bad] = np.inf
        return cost, viol


#: the report's problem (pure position cost); the functions below are its methods
REPORT = Reference()
simulate, violation = REPORT.simulate, REPORT.violation
solve_cvxopt, solve_osqp = REPORT.solve_cvxopt, REPORT.solve_osqp


def cost(p: Problem, jerk: np.ndarray, w_jerk: float = 0.0) -> float:
    """The report's cost, plus w_jerk sum j^2."""
    return REPORT.cost(p, jerk) + w_jerk * float(np.sum(np.asarray(jerk) ** 2))


def random_problems(rng: np.random.Generator, count: int) -> list[Problem]:
    """Seeded mix: no active constraints, several active, state on/near bounds, odd boxes."""
    out = []
    for i in range(count):
        family = i % 5
        v_max = rng.uniform(1.0, 6.0)
        a_max = rng.uniform(2.0, 9.0)
        a_min = -rng.uniform(2.0, 9.0)
        j_max = rng.uniform(10.0, 80.0)
        p_min, p_max = -rng.uniform(2.0, 20.0), rng.uniform(2.0, 20.0)
        p0 = rng.uniform(0.8 * p_min, 0.8 * p_max)
        v0 = rng.uniform(-0.8, 0.8) * v_max
        a0 = rng.uniform(0.8 * a_min, 0.8 * a_max)
        if family == 0:      # near target, slow: typically nothing active
            v0, a0 = 0.05 * v0, 0.05 * a0
            target = p0 + rng.uniform(-0.01, 0.01)
        elif family == 1:    # far target: several bounds active
            target = p0 + rng.choice([-1, 1]) * rng.uniform(5.0, 60.0)
        elif family == 2:    # state exactly on a bound
            which = rng.integers(3)
            if which == 0:
                v0 = rng.choice([-1, 1]) * v_max
                a0 = 0.0
            elif which == 1:
                a0 = rng.choice([a_min, a_max])
                v0 = 0.0
            else:
                p0 = rng.choice([p_min, p_max])
                v0, a0 = 0.0, 0.0
            target = rng.uniform(p_min, p_max)
        elif family == 3:    # target outside the position box
            target = rng.choice([p_min - rng.uniform(0, 10), p_max + rng.uniform(0, 10)])
        else:                # generic
            target = rng.uniform(p_min - 5, p_max + 5)
        out.append(Problem(p0, v0, a0, target, (p_min, p_max, v_max, a_min, a_max, j_max)))
    return out


# ============================================================================ the state-space QP
def state_space(ref: Reference, weights: dict):
    """(Aeq, Pdiag) of the state-space QP: dynamics Aeq z = beq, quadratic cost
    1/2 z' diag(Pdiag) z = sum w_p p_i^2 + w_v v_i^2 + w_a a_i^2 + w_j u_i^2 (the linear term
    of a position origin other than the target: state_space_linear)."""
    n = ref.n
    nz = 4 * n
    w = {k: float(weights.get(k, 0.0)) for k in WEIGHT_NAMES}
    Aeq = np.zeros((3 * n, nz))
    for k in range(n):
        r = 3 * k
        Aeq[r:r + 3, n + 3 * k:n + 3 * k + 3] = np.eye(3)
        Aeq[r:r + 3, k] = -ref.B
        if k > 0:
            Aeq[r:r + 3, n + 3 * (k - 1):n + 3 * k] = -ref.A
    Pdiag = np.zeros(nz)
    Pdiag[:n] = 2.0 * w["jerk"]
    idx = n + 3 * np.arange(n)
    Pdiag[idx] = 2.0 * w["position"]
    Pdiag[idx + 1] = 2.0 * w["velocity"]
    Pdiag[idx + 2] = 2.0 * w["acceleration"]
    return Aeq, Pdiag


def state_space_linear(ref: Reference, weights: dict, tg, origin=None) -> np.ndarray:
    """q of the state-space QP's cost 1/2 z' P z + q' z with positions measured from origin
    (None: from the target, the deviation coordinates, where q = 0)."""
    q = np.zeros(4 * ref.n)
    if origin is not None:
        q[ref.n + 3 * np.arange(ref.n)] = -2.0 * float(weights.get("position", 0.0)) * (tg - origin)
    return q


def state_space_bounds(ref: Reference, x0, tg, lim, origin=None):
    """beq and variable bounds (lb, ub) of the state-space QP for one problem, positions
    measured from origin (None: from the target, the deviation coordinates)."""
    n = ref.n
    o = tg if origin is None else origin
    dev = np.array([x0[0] - o, x0[1], x0[2]])
    beq = np.zeros(3 * n)
    beq[:3] = ref.A @ dev
    lb = np.empty(4 * n)
    ub = np.empty(4 * n)
    lb[:n], ub[:n] = -lim[5], lim[5]
    for k in range(n):
        b = n + 3 * k
        lb[b:b + 3] = (lim[0] - o, -lim[2], lim[3])
        ub[b:b + 3] = (lim[1] - o, lim[2], lim[4])
    return beq, lb, ub


def _pure(w_jerk: float) -> dict:
    """The benchmark's compared cost: sum (target - p)^2 + w_jerk sum j^2."""
    return {"position": 1.0, "jerk": w_jerk}


def osqp_problem(ref: Reference, w_jerk: float = 0.0, weights: dict | None = None):
    """(P upper triangle, q, A) of the state-space QP in OSQP's form l <= A z <= u."""
    import scipy.sparse as sp
    n = ref.n
    Aeq, Pdiag = state_space(ref, weights if weights is not None else _pure(w_jerk))
    P = sp.triu(sp.diags(Pdiag), format="csc")
    A = sp.vstack([sp.csc_matrix(Aeq), sp.eye(4 * n)], format="csc")
    return P, np.zeros(4 * n), A


def osqp_bounds(ref: Reference, x0, tg, lim, clip=False, origin=None):
    beq, lb, ub = state_space_bounds(ref, x0, tg, lim, origin)
    lo, hi = np.concatenate([beq, lb]), np.concatenate([beq, ub])
    if clip:
        lo, hi = np.clip(lo, -INF_CLIP, INF_CLIP), np.clip(hi, -INF_CLIP, INF_CLIP)
    return lo, hi


def osqp_settings(tight: bool) -> dict:
    if tight:
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "verbose": False}
    return {"verbose": False}


# ============================================================================ problem sets
def agreement(ref: Reference, probs: ProblemSet, jerk, ok, ours_jerk, ours_status,
              w_jerk: float = 0.0) -> dict:
    """Compare a solver's jerk with ours by exact forward simulation (float64); the cost is
    sum (target - p)^2 + w_jerk sum j^2 (w_jerk = 0: the report's cost)."""
    cost_, viol = ref.evaluate(probs.state, probs.target, probs.limits, jerk, w_jerk)
    ocost, oviol = ref.evaluate(probs.state, probs.target, probs.limits, ours_jerk, w_jerk)
    solved = ours_status == int(Status.SOLVED)
    both = solved & ok
    rel = (cost_ - ocost) / np.maximum(ocost, COST_FLOOR)
    out = {
        "ours_solved": int(solved.sum()),
        "solver_ok_on_ours_solved": int(both.sum()),
        "solver_not_ok_on_ours_solved": int((solved & ~ok).sum()),
    }
    if both.any():
        v, r = viol[both], rel[both]
        out.update({
            "max_violation": float(v.max()), "p99_violation": float(np.percentile(v, 99)),
            "n_violation_gt_1e-6": int((v > FEAS_TOL).sum()),
            "rel_cost_diff_median": float(np.median(r)), "rel_cost_diff_max": float(r.max()),
            "rel_cost_diff_min": float(r.min()),
            "rel_cost_abs_p99": float(np.percentile(np.abs(r), 99)),
            "abs_cost_diff_max": float(np.max(np.abs(cost_[both] - ocost[both]))),
            # solver clearly better while feasible: evidence that ours is suboptimal
            "n_solver_better": int(((r < -BETTER_REL) & (v <= FEAS_TOL)).sum()),
            "n_solver_worse_1e-3": int((r > 1e-3).sum()),
        })
    returned = solved & ~ok & np.isfinite(viol)
    out["returned_not_ok_on_ours_solved"] = int(returned.sum())
    if returned.any():
        out["returned_not_ok_max_violation"] = float(viol[returned].max())
        out["returned_not_ok_rel_cost_diff_max"] = float(rel[returned].max())
    infeas = ours_status == int(Status.INFEASIBLE)
    out["ours_infeasible"] = int(infeas.sum())
    # ours says infeasible but the solver returned a point that is feasible after simulation
    out["feasible_point_where_ours_infeasible"] = int((infeas & np.isfinite(viol) & (viol <= FEAS_TOL)).sum())
    out["ours_max_violation_on_solved"] = float(oviol[solved].max()) if solved.any() else None
    return out


def _cvxopt_call(qp, *args):
    """solvers.qp, with its exceptions (e.g. ValueError "domain error" when the KKT system is
    numerically singular, as on the report's cond ~1.6e9 Hessian) turned into a status."""
    try:
        return qp(*args)
    except (ValueError, ArithmeticError) as exc:
        return {"status": f"exception: {exc}", "x": None}


def _result_arrays(m: int, n: int):
    """Per-problem outputs of a reference run: jerk (NaN until solved), ok, solve times,
    statuses, times including the data preparation."""
    return np.full((m, n), np.nan), np.zeros(m, bool), np.zeros(m), [], np.zeros(m)


def cvxopt_jerk(ref: Reference, probs: ProblemSet, w_jerk: float = 0.0):
    """The report's QP: variables = jerk, cost sum (target - p_i)^2 (condensed, cond ~1.6e9);
    with w_jerk > 0, plus w_jerk sum j_i^2 (the smooth instances' cost)."""
    from cvxopt import matrix, solvers
    solvers.options.update({"show_progress": False})
    n = ref.n
    P = matrix(2.0 * (ref.Sp.T @ ref.Sp + w_jerk * np.eye(n)))
    Gfull = np.vstack([ref.Sp, -ref.Sp, ref.Sv, -ref.Sv, ref.Sa, -ref.Sa, np.eye(n), -np.eye(n)])
    Gs = {True: matrix(Gfull), False: matrix(Gfull[2 * n:])}
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    for i in range(m):
        tp = time.perf_counter_ns()
        x0, tg, lim = probs.state[i], probs.target[i], probs.limits[i]
        sx = ref.Sx @ x0
        sp, sv, sa = sx[:n], sx[n:2 * n], sx[2 * n:]
        q = matrix(2.0 * ref.Sp.T @ (sp - tg))
        pbox = bool(np.isfinite(lim[0]) and np.isfinite(lim[1]))
        h = [lim[1] - sp, -(lim[0] - sp)] if pbox else []
        h += [lim[2] - sv, lim[2] + sv, lim[4] - sa, -(lim[3] - sa), np.full(n, lim[5]), np.full(n, lim[5])]
        h = matrix(np.concatenate(h))
        t0 = time.perf_counter_ns()
        sol = _cvxopt_call(solvers.qp, P, q, Gs[pbox], h)
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        statuses.append(sol["status"])
        if sol["x"] is not None:
            jerk[i] = np.array(sol["x"]).ravel()
        ok[i] = sol["status"] == "optimal"
    return jerk, ok, times, statuses, {"time_with_data_prep": dist_us(prep)}


def cvxopt_statespace(ref: Reference, probs: ProblemSet, w_jerk: float = 0.0):
    """The state-space QP by CVXOPT, default tolerances (timed)."""
    from cvxopt import matrix, solvers
    solvers.options.update({"show_progress": False})
    n = ref.n
    Aeq, Pdiag = state_space(ref, _pure(w_jerk))
    P, q, A = matrix(np.diag(Pdiag)), matrix(np.zeros(4 * n)), matrix(Aeq)
    cache: dict = {}
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    for i in range(m):
        tp = time.perf_counter_ns()
        beq, lb, ub = state_space_bounds(ref, probs.state[i], probs.target[i], probs.limits[i])
        up, lo = np.flatnonzero(np.isfinite(ub)), np.flatnonzero(np.isfinite(lb))
        key = (tuple(up), tuple(lo))
        if key not in cache:
            E = np.eye(4 * n)
            cache[key] = matrix(np.vstack([E[up], -E[lo]]))
        h = matrix(np.concatenate([ub[up], -lb[lo]]))
        b = matrix(beq)
        t0 = time.perf_counter_ns()
        sol = _cvxopt_call(solvers.qp, P, q, cache[key], h, A, b)
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        statuses.append(sol["status"])
        if sol["x"] is not None:
            jerk[i] = np.array(sol["x"]).ravel()[:n]
        ok[i] = sol["status"] == "optimal"
    return jerk, ok, times, statuses, {"time_with_data_prep": dist_us(prep)}


def osqp_statespace(ref: Reference, probs: ProblemSet, tight: bool, w_jerk: float = 0.0):
    """The state-space QP by OSQP from Python, warm-started, bounds updated per problem."""
    import osqp
    n = ref.n
    P, q, A = osqp_problem(ref, w_jerk)
    lo, hi = osqp_bounds(ref, probs.state[0], probs.target[0], probs.limits[0])
    solver = osqp.OSQP()
    solver.setup(P, q, A, lo, hi, **osqp_settings(tight))
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    iters, polish, internal = np.zeros(m, int), [], np.zeros(m)
    for i in range(m):
        tp = time.perf_counter_ns()
        lo, hi = osqp_bounds(ref, probs.state[i], probs.target[i], probs.limits[i])
        t0 = time.perf_counter_ns()
        solver.update(l=lo, u=hi)
        res = solver.solve()
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        internal[i] = (res.info.update_time + res.info.solve_time + res.info.polish_time) * 1e9
        sv = int(res.info.status_val)
        statuses.append(str(res.info.status))
        iters[i] = int(res.info.iter)
        polish.append(int(res.info.status_polish))
        if res.x is not None and sv in (1, 2, 7):
            jerk[i] = np.asarray(res.x)[:n]
        ok[i] = sv == 1
    return jerk, ok, times, statuses, {"iterations_mean": float(iters.mean()),
                                       "iterations_max": int(iters.max()),
                                       "polish_status_counts": {str(k): int(v) for k, v in
                                                                zip(*np.unique(polish, return_counts=True))},
                                       "warm_starting": True,
                                       "time_with_data_prep": dist_us(prep),
                                       "internal_time_update_solve_polish": dist_us(internal)}


def daqp_solve(ref: Reference, probs: ProblemSet, form: str, w_jerk: float = 0.0):
    """DAQP via daqp.solve; form 'jerk' (report's condensed QP, plus w_jerk sum j_i^2) or
    'position' (variables y = p - target, H = 2 I, rows normalized; the pure report cost)."""
    import daqp
    n = ref.n
    Minv = np.linalg.inv(ref.Sp)
    if form == "jerk":
        H = np.ascontiguousarray(2.0 * (ref.Sp.T @ ref.Sp + w_jerk * np.eye(n)))
        Arows = np.ascontiguousarray(np.vstack([ref.Sp, ref.Sv, ref.Sa]))
        scale = np.ones(3 * n)
    else:
        H = np.ascontiguousarray(2.0 * np.eye(n))
        G = np.vstack([Minv, ref.Sv @ Minv, ref.Sa @ Minv])
        scale = np.linalg.norm(G, axis=1)
        Arows = np.ascontiguousarray(G / scale[:, None])
    sense = np.zeros(n + 3 * n, dtype=np.intc)
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    internal, d_iters = np.zeros(m), np.zeros(m, int)
    for i in range(m):
        tp = time.perf_counter_ns()
        x0, tg, lim = probs.state[i], probs.target[i], probs.limits[i]
        sx = ref.Sx @ x0
        sp_, sv, sa = sx[:n], sx[n:2 * n], sx[2 * n:]
        c = sp_ - tg
        if form == "jerk":
            f = np.ascontiguousarray(2.0 * ref.Sp.T @ c)
            blo = np.concatenate([np.full(n, -lim[5]), lim[0] - sp_, -lim[2] - sv, lim[3] - sa])
            bup = np.concatenate([np.full(n, lim[5]), lim[1] - sp_, lim[2] - sv, lim[4] - sa])
        else:
            f = np.zeros(n)
            mc = Minv @ c
            ev, ea = sv - ref.Sv @ mc, sa - ref.Sa @ mc
            glo = np.concatenate([-lim[5] + mc, -lim[2] - ev, lim[3] - ea]) / scale
            ghi = np.concatenate([lim[5] + mc, lim[2] - ev, lim[4] - ea]) / scale
            blo = np.concatenate([np.full(n, lim[0] - tg), glo])
            bup = np.concatenate([np.full(n, lim[1] - tg), ghi])
        blo = np.ascontiguousarray(np.clip(blo, -INF_CLIP, INF_CLIP))
        bup = np.ascontiguousarray(np.clip(bup, -INF_CLIP, INF_CLIP))
        t0 = time.perf_counter_ns()
        x, _, flag, dinfo = daqp.solve(H, f, Arows, bup, blo, sense)
        t1 = time.perf_counter_ns()
        times[i], prep[i] = t1 - t0, t1 - tp
        internal[i] = (dinfo["setup_time"] + dinfo["solve_time"]) * 1e9
        d_iters[i] = dinfo["iterations"]
        statuses.append(int(flag))
        x = np.asarray(x, dtype=float)
        if x.shape == (n,) and np.all(np.isfinite(x)):
            jerk[i] = x if form == "jerk" else Minv @ (x - c)
        ok[i] = flag == 1
    return jerk, ok, times, [str(s) for s in statuses], {
        "time_with_data_prep": dist_us(prep),
        "internal_time_setup_plus_solve": dist_us(internal),   # DAQP's own C timer, no Python
        "iterations_mean": float(d_iters.mean()), "iterations_max": int(d_iters.max())}
