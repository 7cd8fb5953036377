"""Independent references for the axis solver: an exact condensed model of the per-axis
problem (built here from the ZOH triple integrator, not from codegen/) and the reference QP
solvers run from Python on the same problems: CVXOPT (the report's solver) on the report's
jerk-coordinate QP and on a well-conditioned state-space QP, OSQP (tight and default
settings), DAQP (jerk and predicted-position coordinates); OSQP's generated C is in
osqp_codegen.py; the line-up the benchmark runs is lineup.py.

Every answer is checked against ours by exact forward simulation of its jerk (``agreement``):
constraint violation and relative cost difference on the compared instance's cost
sum (target - p_i)^2 + w_jerk sum j_i^2 (w_jerk = 0: the report's cost).

Each solver function returns (jerk (M, N), ok (M,), times_ns (M,), statuses, info).
"""
from __future__ import annotations

import time

import numpy as np

from quadmpc.status import Status

from .problems import ProblemSet
from .stats import dist_us

#: floor of the cost in the relative cost difference (J_solver - J_ours) / max(J_ours, floor)
COST_FLOOR = 1.0e-6
#: a reference answer counts as feasible if its simulated violation is below this [m, m/s, ...]
FEAS_TOL = 1.0e-6
INF_CLIP = 1.0e30
#: "ours beaten": a feasible (<= FEAS_TOL) reference answer with a cost lower than ours by this
BETTER_REL = 1.0e-5


# ============================================================================ model
class Condensed:
    """Exact ZOH triple integrator over N steps, condensed: rows p_1..p_N, v_1..v_N, a_1..a_N.

    x_rows = Sx @ x0 + Su @ u. Built here independently of codegen/ (an independent check)."""

    def __init__(self, horizon: int, dt: float) -> None:
        n = horizon
        self.n, self.dt = n, dt
        self.A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        self.B = np.array([dt ** 3 / 6.0, dt * dt / 2.0, dt])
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

    def simulate(self, state: np.ndarray, jerk: np.ndarray):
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
        p, v, a = self.simulate(state, j)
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


def agreement(cond: Condensed, probs: ProblemSet, jerk, ok, ours_jerk, ours_status,
              w_jerk: float = 0.0) -> dict:
    """Compare a solver's jerk with ours by exact forward simulation (float64); the cost is
    sum (target - p)^2 + w_jerk sum j^2 (w_jerk = 0: the report's cost)."""
    cost, viol = cond.evaluate(probs.state, probs.target, probs.limits, jerk, w_jerk)
    ocost, oviol = cond.evaluate(probs.state, probs.target, probs.limits, ours_jerk, w_jerk)
    solved = ours_status == int(Status.SOLVED)
    both = solved & ok
    rel = (cost - ocost) / np.maximum(ocost, COST_FLOOR)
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
            "abs_cost_diff_max": float(np.max(np.abs(cost[both] - ocost[both]))),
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


# ============================================================================ solvers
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


def cvxopt_jerk(cond: Condensed, probs: ProblemSet, w_jerk: float = 0.0):
    """The report's QP: variables = jerk, cost sum (target - p_i)^2 (condensed, cond ~1.6e9);
    with w_jerk > 0, plus w_jerk sum j_i^2 (the smooth instances' cost)."""
    from cvxopt import matrix, solvers
    solvers.options.update({"show_progress": False})
    n = cond.n
    P = matrix(2.0 * (cond.Sp.T @ cond.Sp + w_jerk * np.eye(n)))
    Gfull = np.vstack([cond.Sp, -cond.Sp, cond.Sv, -cond.Sv, cond.Sa, -cond.Sa, np.eye(n), -np.eye(n)])
    Gs = {True: matrix(Gfull), False: matrix(Gfull[2 * n:])}
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    for i in range(m):
        tp = time.perf_counter_ns()
        x0, tg, lim = probs.state[i], probs.target[i], probs.limits[i]
        sx = cond.Sx @ x0
        sp, sv, sa = sx[:n], sx[n:2 * n], sx[2 * n:]
        q = matrix(2.0 * cond.Sp.T @ (sp - tg))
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


def _statespace(cond: Condensed, w_jerk: float = 0.0):
    """z = [u_0..u_{N-1}, (p, v, a)_1..N] in deviation coordinates (p - target); cost
    sum p_i^2 + w_jerk sum u_i^2."""
    n = cond.n
    nz = 4 * n
    Aeq = np.zeros((3 * n, nz))
    for k in range(n):
        r = 3 * k
        Aeq[r:r + 3, n + 3 * k:n + 3 * k + 3] = np.eye(3)
        Aeq[r:r + 3, k] = -cond.B
        if k > 0:
            Aeq[r:r + 3, n + 3 * (k - 1):n + 3 * k] = -cond.A
    pidx = n + 3 * np.arange(n)
    Pdiag = np.zeros(nz)
    Pdiag[pidx] = 2.0
    Pdiag[:n] = 2.0 * w_jerk
    return Aeq, Pdiag, pidx


def _ss_bounds(cond: Condensed, x0, tg, lim):
    """beq and variable bounds (lb, ub) of the state-space QP."""
    n = cond.n
    dev = np.array([x0[0] - tg, x0[1], x0[2]])
    beq = np.zeros(3 * n)
    beq[:3] = cond.A @ dev
    lb = np.empty(4 * n)
    ub = np.empty(4 * n)
    lb[:n], ub[:n] = -lim[5], lim[5]
    for k in range(n):
        b = n + 3 * k
        lb[b:b + 3] = (lim[0] - tg, -lim[2], lim[3])
        ub[b:b + 3] = (lim[1] - tg, lim[2], lim[4])
    return beq, lb, ub


def cvxopt_statespace(cond: Condensed, probs: ProblemSet, w_jerk: float = 0.0):
    from cvxopt import matrix, solvers
    solvers.options.update({"show_progress": False})
    n = cond.n
    Aeq, Pdiag, _ = _statespace(cond, w_jerk)
    P, q, A = matrix(np.diag(Pdiag)), matrix(np.zeros(4 * n)), matrix(Aeq)
    cache: dict = {}
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    for i in range(m):
        tp = time.perf_counter_ns()
        beq, lb, ub = _ss_bounds(cond, probs.state[i], probs.target[i], probs.limits[i])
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


def osqp_problem(cond: Condensed, w_jerk: float = 0.0):
    import scipy.sparse as sp
    n = cond.n
    Aeq, Pdiag, _ = _statespace(cond, w_jerk)
    P = sp.triu(sp.diags(Pdiag), format="csc")
    A = sp.vstack([sp.csc_matrix(Aeq), sp.eye(4 * n)], format="csc")
    return P, np.zeros(4 * n), A


def osqp_bounds(cond: Condensed, x0, tg, lim, clip=False):
    beq, lb, ub = _ss_bounds(cond, x0, tg, lim)
    lo, hi = np.concatenate([beq, lb]), np.concatenate([beq, ub])
    if clip:
        lo, hi = np.clip(lo, -INF_CLIP, INF_CLIP), np.clip(hi, -INF_CLIP, INF_CLIP)
    return lo, hi


def osqp_settings(tight: bool) -> dict:
    if tight:
        return {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "verbose": False}
    return {"verbose": False}


def osqp_statespace(cond: Condensed, probs: ProblemSet, tight: bool, w_jerk: float = 0.0):
    import osqp
    n = cond.n
    P, q, A = osqp_problem(cond, w_jerk)
    lo, hi = osqp_bounds(cond, probs.state[0], probs.target[0], probs.limits[0])
    solver = osqp.OSQP()
    solver.setup(P, q, A, lo, hi, **osqp_settings(tight))
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    iters, polish, internal = np.zeros(m, int), [], np.zeros(m)
    for i in range(m):
        tp = time.perf_counter_ns()
        lo, hi = osqp_bounds(cond, probs.state[i], probs.target[i], probs.limits[i])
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


def daqp_solve(cond: Condensed, probs: ProblemSet, form: str, w_jerk: float = 0.0):
    """DAQP via daqp.solve; form 'jerk' (report's condensed QP, plus w_jerk sum j_i^2) or
    'position' (variables y = p - target, H = 2 I, rows normalized; the pure report cost)."""
    import daqp
    n = cond.n
    Minv = np.linalg.inv(cond.Sp)
    if form == "jerk":
        H = np.ascontiguousarray(2.0 * (cond.Sp.T @ cond.Sp + w_jerk * np.eye(n)))
        Arows = np.ascontiguousarray(np.vstack([cond.Sp, cond.Sv, cond.Sa]))
        scale = np.ones(3 * n)
    else:
        H = np.ascontiguousarray(2.0 * np.eye(n))
        G = np.vstack([Minv, cond.Sv @ Minv, cond.Sa @ Minv])
        scale = np.linalg.norm(G, axis=1)
        Arows = np.ascontiguousarray(G / scale[:, None])
    sense = np.zeros(n + 3 * n, dtype=np.intc)
    m = len(probs)
    jerk, ok, times, statuses, prep = _result_arrays(m, n)
    internal, d_iters = np.zeros(m), np.zeros(m, int)
    for i in range(m):
        tp = time.perf_counter_ns()
        x0, tg, lim = probs.state[i], probs.target[i], probs.limits[i]
        sx = cond.Sx @ x0
        sp_, sv, sa = sx[:n], sx[n:2 * n], sx[2 * n:]
        c = sp_ - tg
        if form == "jerk":
            f = np.ascontiguousarray(2.0 * cond.Sp.T @ c)
            blo = np.concatenate([np.full(n, -lim[5]), lim[0] - sp_, -lim[2] - sv, lim[3] - sa])
            bup = np.concatenate([np.full(n, lim[5]), lim[1] - sp_, lim[2] - sv, lim[4] - sa])
        else:
            f = np.zeros(n)
            mc = Minv @ c
            ev, ea = sv - cond.Sv @ mc, sa - cond.Sa @ mc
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
