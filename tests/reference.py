"""Independent reference for the per-axis QP: written from the problem statement, not from
codegen/. The discretization comes from scipy's matrix exponential, the QP is the sparse
state-space form (variables: jerks and states, dynamics as equalities), which is well
conditioned, and it is solved by CVXOPT (the report's solver) and OSQP at tight tolerance.

``Reference(horizon, dt, weights)`` is the problem of any generated instance
(``Reference.of(mpc)`` reads them from an AxisMPC); the module-level functions are the
report's problem (N = 5, dt = 0.08 s, cost sum (target - p_i)^2)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp

DT = 0.08
N = 5


def zoh_expm(dt: float = DT) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH via the augmented matrix exponential expm([[Ac, Bc], [0, 0]] dt)."""
    M = np.zeros((4, 4))
    M[0, 1] = M[1, 2] = M[2, 3] = 1.0
    E = scipy.linalg.expm(M * dt)
    return E[:3, :3], E[:3, 3]


A_ZOH, B_ZOH = zoh_expm()


@dataclass(frozen=True)
class Problem:
    p0: float
    v0: float
    a0: float
    target: float
    limits: tuple  # (p_min, p_max, v_max, a_min, a_max, j_max)


class Reference:
    """min sum_{i=1..N} w_p (target - p_i)^2 + w_v v_i^2 + w_a a_i^2 + w_j j_{i-1}^2 under the
    exact ZOH triple integrator and the box limits."""

    def __init__(self, horizon: int = N, dt: float = DT, weights=None) -> None:
        w = dict(weights or {})
        self.N, self.dt = int(horizon), float(dt)
        self.w = {k: float(w.get(k, d)) for k, d in
                  (("position", 1.0), ("velocity", 0.0), ("acceleration", 0.0), ("jerk", 0.0))}
        self.A, self.B = zoh_expm(self.dt)

    @classmethod
    def of(cls, mpc) -> "Reference":
        """The problem an AxisMPC solves (its horizon, dt and weights as generated)."""
        return cls(mpc.horizon, mpc.dt, mpc.weights)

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

    def _state_space(self, p: Problem):
        """The QP over z = (u_0..u_{N-1}, x_1..x_N): 1/2 z' P z + q' z, dynamics, boxes."""
        n, w = self.N, self.w
        nz = n + 3 * n
        P = np.zeros((nz, nz))
        q = np.zeros(nz)
        for k in range(n):
            P[k, k] = 2.0 * w["jerk"]
            i = n + 3 * k
            P[i, i] = 2.0 * w["position"]
            P[i + 1, i + 1] = 2.0 * w["velocity"]
            P[i + 2, i + 2] = 2.0 * w["acceleration"]
            q[i] = -2.0 * w["position"] * p.target
        Aeq = np.zeros((3 * n, nz))
        beq = np.zeros(3 * n)
        for k in range(n):
            Aeq[3 * k:3 * k + 3, n + 3 * k:n + 3 * k + 3] = np.eye(3)
            Aeq[3 * k:3 * k + 3, k] = -self.B
            if k == 0:
                beq[:3] = self.A @ np.array([p.p0, p.v0, p.a0])
            else:
                Aeq[3 * k:3 * k + 3, n + 3 * (k - 1):n + 3 * k] = -self.A
        p_min, p_max, v_max, a_min, a_max, j_max = p.limits
        lo = np.zeros(nz)
        hi = np.zeros(nz)
        lo[:n], hi[:n] = -j_max, j_max
        for k in range(n):
            i = n + 3 * k
            lo[i:i + 3] = (p_min, -v_max, a_min)
            hi[i:i + 3] = (p_max, v_max, a_max)
        return P, q, Aeq, beq, lo, hi

    def solve_cvxopt(self, p: Problem) -> tuple[str, np.ndarray | None]:
        """Tight tolerances first; interior-point methods can stall there ('unknown'), so
        retry looser before giving up (the answer is then still checked by cost and
        feasibility)."""
        for tol in (1e-12, 1e-10, 1e-9):
            status, u = self._solve_cvxopt(p, tol)
            if status == "optimal" or "infeasible" in status:
                return status, u
        return status, u

    def _solve_cvxopt(self, p: Problem, tol: float) -> tuple[str, np.ndarray | None]:
        from cvxopt import matrix, solvers

        solvers.options.update(show_progress=False, abstol=tol, reltol=tol, feastol=tol,
                               maxiters=200)
        P, q, Aeq, beq, lo, hi = self._state_space(p)
        nz = P.shape[0]
        eye = np.eye(nz)
        finite_hi, finite_lo = np.isfinite(hi), np.isfinite(lo)
        G = np.vstack([eye[finite_hi], -eye[finite_lo]])
        h = np.concatenate([hi[finite_hi], -lo[finite_lo]])
        sol = solvers.qp(matrix(P), matrix(q), matrix(G), matrix(h), matrix(Aeq), matrix(beq))
        if sol["status"] != "optimal":
            return sol["status"], None
        return "optimal", np.array(sol["x"]).ravel()[:self.N]

    def solve_osqp(self, p: Problem) -> tuple[str, np.ndarray | None]:
        import osqp

        P, q, Aeq, beq, lo, hi = self._state_space(p)
        nz = P.shape[0]
        A = sp.vstack([sp.csc_matrix(Aeq), sp.eye(nz)], format="csc")
        l = np.concatenate([beq, np.where(np.isfinite(lo), lo, -np.inf)])
        u = np.concatenate([beq, np.where(np.isfinite(hi), hi, np.inf)])
        solver = osqp.OSQP()
        solver.setup(sp.csc_matrix(P), q, A, l, u, eps_abs=1e-9, eps_rel=1e-9, max_iter=100000,
                     polishing=True, verbose=False)
        res = solver.solve()
        status = str(res.info.status).lower()
        if "solved" not in status or "inaccurate" in status:
            return status, None
        return "optimal", np.asarray(res.x)[:self.N]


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
