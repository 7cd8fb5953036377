"""The reference solvers the benchmark runs, in order, each with the instance it is compared
with."""
from __future__ import annotations

from .osqp_codegen import osqp_codegen
from .problems import ProblemSet
from ..reference import (Reference, cvxopt_jerk, cvxopt_statespace, daqp_solve,
                         osqp_statespace)


def reference_solvers(cond: Reference, sub: ProblemSet, work, w_smooth: float,
                      w_report: float = 0.0) -> list:
    """(key, label, compared instance tag, thunk) of every reference run on the subsample
    `sub`; a thunk returns the solver's (jerk, ok, times_ns, statuses[, info]). The "f64"
    references solve the report instance's cost as generated (w_report: its jerk floor);
    DAQP's position form and OSQP's generated C solve the pure report cost."""
    return [
        ("cvxopt_jerk", "CVXOPT `qp`, report's jerk-coordinate QP (Python)", "f64",
         lambda: cvxopt_jerk(cond, sub, w_report)),
        ("cvxopt_statespace", "CVXOPT `qp`, state-space QP (u + states, Python)", "f64",
         lambda: cvxopt_statespace(cond, sub, w_report)),
        ("cvxopt_jerk_smooth", f"CVXOPT `qp`, jerk-coordinate QP, smooth cost (+{w_smooth:g} Σj², Python)",
         "s64", lambda: cvxopt_jerk(cond, sub, w_smooth)),
        ("osqp_tight", "OSQP Python, state-space, eps 1e-9 + polish", "f64",
         lambda: osqp_statespace(cond, sub, True, w_report)),
        ("osqp_default", "OSQP Python, state-space, default settings", "f64",
         lambda: osqp_statespace(cond, sub, False, w_report)),
        ("daqp_jerk", "DAQP `daqp.solve`, jerk-coordinate QP", "f64", lambda: daqp_solve(cond, sub, "jerk", w_report)),
        ("daqp_position", "DAQP `daqp.solve`, position coordinates (H = 2I, rows normalized)", "f64",
         lambda: daqp_solve(cond, sub, "position")),
        ("osqp_codegen_default", "OSQP generated C (embedded mode 2), default eps, timed in C", "f64",
         lambda: osqp_codegen(cond, sub, work, False)),
        ("osqp_codegen_tight", "OSQP generated C (embedded mode 2), eps 1e-9, timed in C", "f64",
         lambda: osqp_codegen(cond, sub, work, True)),
    ]
