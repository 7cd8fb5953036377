"""The per-axis jerk MPC, defined once in CasADi: the single source of truth.

Everything numeric that the generated C, the Python runtime and the tests use is derived
from the symbolic definitions here:

* ``zoh(dt)``          exact zero-order-hold discretization of the triple integrator
                       (p, v, a; input jerk), built from the nilpotent matrix exponential.
* ``AxisModel``        the condensed QP of one axis over horizon N, in jerk coordinates,
                       and its well-conditioned reformulation ("d-coordinates") that the
                       generated solver actually solves.

Why a reformulation: in jerk coordinates the report's cost sum_i (target - p_i)^2 has a
Hessian 2 S_p^T S_p with cond ~ 1.6e9 (p depends on jerk through dt^3/6 and a triple sum).
We factor the stacked, weighted residual matrix W = Q R (thin QR, numerically stable, no
squaring) and solve in d = R u + Q^T c, where the cost is exactly ||d||^2 + const. The
Hessian in d is the identity for *any* positive weights, so the dual active-set method in the
C never forms or factors an ill-conditioned matrix. Constraint rows are normalized to unit
length in d so all tolerances share one scale.

Positions are shifted by p0 (translation invariance of the integrator) before anything else,
so the float32 solver never subtracts two large absolute coordinates inside the QP.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import exact
from .spec import MAX_HORIZON, N_PARAM, PARAM_NAMES, Weights
ROW_KINDS = ("position", "velocity", "acceleration", "jerk")


def zoh(dt: float | ca.SX) -> tuple[ca.SX, ca.SX]:
    """Exact ZOH of x' = Ac x + Bc j for x = (p, v, a): A = expm(Ac dt), B = int_0^dt expm(Ac s) Bc ds.

    Ac is nilpotent (Ac^3 = 0), so the exponential series terminates and is exact.
    """
    Ac = ca.SX(3, 3)
    Ac[0, 1] = 1
    Ac[1, 2] = 1
    Bc = ca.SX(3, 1)
    Bc[2] = 1
    eye = ca.SX.eye(3)
    A = eye + Ac * dt + ca.mtimes(Ac, Ac) * dt**2 / 2
    # int_0^dt (I + Ac s + Ac^2 s^2 / 2) ds Bc
    B = ca.mtimes(eye * dt + Ac * dt**2 / 2 + ca.mtimes(Ac, Ac) * dt**3 / 6, Bc)
    return A, B


@dataclass(frozen=True)
class SlackPenalty:
    """Phase-2 (relaxed) problem: state bounds of each kind may be violated by sigma >= 0,
    at cost (rho * sigma)^2 in the units of the tracking cost. The jerk bound is never relaxed."""

    position: float = 1.0e2
    velocity: float = 1.0e2
    acceleration: float = 1.0e3


@dataclass
class AxisModel:
    """Symbolic per-axis MPC and its numeric reformulation."""

    horizon: int = 5
    dt: float = 0.08
    weights: Weights = field(default_factory=Weights)
    slack: SlackPenalty = field(default_factory=SlackPenalty)

    def __post_init__(self) -> None:
        if self.horizon < 1 or self.horizon > MAX_HORIZON:
            raise ValueError(f"horizon must be in 1..{MAX_HORIZON}, got {self.horizon}")
        if not self.dt > 0:
            raise ValueError(f"dt must be > 0, got {self.dt}")
        w = self.weights
        if min(w.position, w.velocity, w.acceleration, w.jerk) < 0:
            raise ValueError(f"weights must be >= 0, got {w}")
        self._build()

    # ------------------------------------------------------------------ symbolic model
    def _build(self) -> None:
        n = self.horizon
        self.param = ca.SX.sym("param", N_PARAM)
        P = {name: self.param[i] for i, name in enumerate(PARAM_NAMES)}
        self.u = ca.SX.sym("jerk", n)

        A, B = zoh(self.dt)
        # Shifted coordinates: the state starts at position 0 (translation invariance).
        x = ca.vertcat(0, P["v0"], P["a0"])
        ps, vs, as_ = [], [], []
        for k in range(n):
            x = ca.mtimes(A, x) + B * self.u[k]
            ps.append(x[0])
            vs.append(x[1])
            as_.append(x[2])
        self.pred_p = ca.vertcat(*ps)   # relative to p0
        self.pred_v = ca.vertcat(*vs)
        self.pred_a = ca.vertcat(*as_)

        w = self.weights
        rel_target = P["target"] - P["p0"]
        residual = ca.vertcat(
            np.sqrt(w.position) * (self.pred_p - rel_target),
            np.sqrt(w.velocity) * self.pred_v,
            np.sqrt(w.acceleration) * self.pred_a,
            np.sqrt(w.jerk) * self.u,
        )
        self.cost = ca.sumsqr(residual)

        # Constraint rows C u + e in [lo, hi] (rows: p_1..p_N, v_1..v_N, a_1..a_N, j_0..j_{N-1}).
        rows = ca.vertcat(self.pred_p, self.pred_v, self.pred_a, self.u)
        ones = ca.SX.ones(n)
        self.row_lo = ca.vertcat((P["p_min"] - P["p0"]) * ones, -P["v_max"] * ones,
                                 P["a_min"] * ones, -P["j_max"] * ones)
        self.row_hi = ca.vertcat((P["p_max"] - P["p0"]) * ones, P["v_max"] * ones,
                                 P["a_max"] * ones, P["j_max"] * ones)

        # Affine pieces, extracted symbolically (no hand-copied matrices).
        zero_u = ca.DM.zeros(n)
        self._W = ca.Function("W", [self.param], [ca.jacobian(residual, self.u)])
        self._c = ca.Function("c", [self.param], [ca.substitute(residual, self.u, zero_u)])
        self._C = ca.Function("C", [self.param], [ca.jacobian(rows, self.u)])
        self._e = ca.Function("e", [self.param], [ca.substitute(rows, self.u, zero_u)])
        p0 = np.zeros(N_PARAM)
        W = np.array(self._W(p0))
        C = np.array(self._C(p0))

        # ------------------------------------------------------------ reformulation
        # In exact.py's machine-independent arithmetic, each result rounded once to a double
        # (numpy's BLAS/LAPACK would make the drop's last digits depend on the CPU).
        with exact.precision():
            try:
                Qm, Rm, R_inv_m = exact.thin_qr(W)         # W = Q R, R upper triangular N x N
                sv = exact.singular_values(Rm)             # those of W (Q is orthonormal)
                singular = sv[-1] <= sv[0] * max(W.shape) * np.finfo(float).eps
            except ValueError:                             # W^T W not positive definite
                singular, sv = True, None
            if singular:
                cond = "inf" if sv is None or sv[-1] == 0 else f"{exact.as_float(sv[0] / sv[-1]):.2g}"
                raise ValueError(
                    f"the cost {self.weights.as_dict()} is singular in jerk at N = {n}, dt = "
                    f"{self.dt:g} s (cond {cond}): the position terms alone cannot "
                    "resolve every jerk in double precision; add a jerk weight (e.g. --w-jerk 1e-6)")
            cond_R = sv[0] / sv[-1]
            self.condition_R = exact.as_float(cond_R)
            self.condition_H = exact.as_float(cond_R ** 2)    # H = 2 W^T W
            Cm = exact.to_mp(C)
            Gm = exact.matmul(Cm, R_inv_m)                 # constraint rows in d
            row_norm_m = exact.row_norms(Gm)
            c_norm_m = exact.row_norms(Cm)
            inv_row_norm_m = exact.apply(row_norm_m, lambda x: 1 / x)
            inv_c_norm_m = exact.apply(c_norm_m, lambda x: 1 / x)
            self.inv_row_norm = exact.to_float_array(inv_row_norm_m, (4 * n,))
            Q = exact.to_float_array(Qm)
            R_inv = np.triu(exact.to_float_array(R_inv_m))
            G = exact.to_float_array(Gm)
            row_norm = exact.to_float_array(row_norm_m, (4 * n,))
            self.Q, self.R, self.R_inv = Q, np.triu(exact.to_float_array(Rm)), R_inv
            self._Q_m, self._R_inv_m = Qm, R_inv_m
            self.G_hat = exact.to_float_array(exact.scale_rows(Gm, inv_row_norm_m))
            self.row_norm = row_norm
            self.c_norm = exact.to_float_array(c_norm_m, (4 * n,))
            self.inv_c_norm = exact.to_float_array(inv_c_norm_m, (4 * n,))
            self.ratio = exact.to_float_array(exact.scale_rows(row_norm_m, inv_c_norm_m), (4 * n,))
            self.C_mat = C
            self.hessian_jerk = exact.to_float_array(exact.apply(exact.matmul(exact.to_mp(W).T,
                                                                              exact.to_mp(W)),
                                                                 lambda x: 2 * x))
            # |C| |R^-1| row sums over ||g_r||: the rounding amplification of a scan by simulation
            abs_m = lambda m: exact.apply(m, abs)  # noqa: E731
            amp_m = exact.scale_rows(exact.matmul(abs_m(Cm), abs_m(R_inv_m)), inv_row_norm_m)
            self.scan_amplification = max(exact.as_float(sum(amp_m[i, j] for j in range(n)))
                                          for i in range(4 * n))

        # d = R u + Q^T c  =>  u = R^{-1} (d - Q^T c)
        c_sym = self._c(self.param)
        e_sym = self._e(self.param)
        qtc = ca.mtimes(ca.DM(Q.T), c_sym)
        offset = ca.mtimes(ca.DM(G), qtc)            # C u + e = G d - G Q^T c + e
        inv_norm = ca.DM(self.inv_row_norm)
        self.bounds_lo = (self.row_lo - e_sym + offset) * inv_norm
        self.bounds_hi = (self.row_hi - e_sym + offset) * inv_norm
        # Phase-B rows: the same constraints in jerk space, unit-normalized (well conditioned).
        self.C_hat = exact.to_float_array(exact.scale_rows(Cm, inv_c_norm_m))
        inv_c_norm = ca.DM(self.inv_c_norm)
        self.jerk_bounds_lo = (self.row_lo - e_sym) * inv_c_norm
        self.jerk_bounds_hi = (self.row_hi - e_sym) * inv_c_norm
        d_sym = ca.SX.sym("d", n)
        self.jerk_from_d = ca.mtimes(ca.DM(R_inv), d_sym - qtc)
        self.d_sym = d_sym

        # Slack coefficient of each row in the relaxed problem (jerk rows: 0, never relaxed).
        rho = [self.slack.position] * n + [self.slack.velocity] * n + \
            [self.slack.acceleration] * n
        with exact.precision():
            self.slack_coef = np.array(
                [exact.as_float(1 / (r * row_norm_m[i])) for i, r in enumerate(rho)]
                + [0.0] * n)

    # ------------------------------------------------------------------ solver tables
    def solver_tables(self) -> dict:
        """Numeric tables of the generated solver (csrc/src/qmpc_x_axis.c, written by
        ctext.data_header), all taken from the symbolic maps above: every map the solver needs
        is affine in the parameters, and the coefficients are the Jacobians of the CasADi
        expressions (checked affine), so the C evaluates a few multiply-adds per row instead
        of a generated map.

        Rows are in *scan order*: velocity, acceleration, jerk, position (each by step), so
        the position rows, which are unbounded in flight (no geofence), form the tail that
        the violation scan can stop before. ``order[k]`` is the model row (p, v, a, j) of
        scan row k.
        """
        n, m = self.horizon, 4 * self.horizon
        order = np.concatenate([np.arange(n, 2 * n), np.arange(2 * n, 3 * n),
                                np.arange(3 * n, 4 * n), np.arange(0, n)])
        kind_of = np.minimum(np.arange(m) // n, 3)          # model row -> 0 p, 1 v, 2 a, 3 j
        p = self.param
        idx = {name: i for i, name in enumerate(PARAM_NAMES)}

        def affine(expr, wrt):
            """Coefficients of expr (vector) in the parameters `wrt`, after checking that expr
            is affine in param (constant Jacobian) and vanishes at param = 0."""
            jac = ca.Function("coef", [p], [ca.jacobian(expr, p)])
            rng = np.random.default_rng(0)
            j0 = np.array(jac(np.zeros(N_PARAM)))
            for _ in range(3):
                if not np.allclose(np.array(jac(rng.normal(size=N_PARAM))), j0, rtol=1e-12,
                                   atol=1e-12 * max(1.0, np.abs(j0).max())):
                    raise ValueError("solver map is not affine in the parameters")
            at0 = np.array(ca.Function("value", [p], [expr])(np.zeros(N_PARAM))).ravel()
            if np.abs(at0).max() > 0:
                raise ValueError("solver map has a constant term")
            return {w: j0[:, idx[w]] for w in wrt}

        # d-space bounds: lo_r = s_r * L_lo + (alpha v0 + beta a0) + gamma (target - p0)
        lo = affine(self.bounds_lo, PARAM_NAMES)
        hi = affine(self.bounds_hi, PARAM_NAMES)
        s = self.inv_row_norm
        for name in ("v0", "a0", "target"):
            if not np.allclose(lo[name], hi[name], rtol=1e-13, atol=0):
                raise ValueError("lower and upper bounds differ in their state part")
        pos = kind_of == 0
        expect_p0 = -lo["target"] - np.where(pos, s, 0.0)
        if not np.allclose(lo["p0"], expect_p0, rtol=1e-10, atol=1e-12 * np.abs(expect_p0).max()):
            raise ValueError("bounds do not depend on p0 through (limit - p0, target - p0)")
        # jerk from d: u = R^-1 d + (jv v0 + ja a0 + jt (target - p0))
        jfd = affine(ca.substitute(self.jerk_from_d, self.d_sym, ca.DM.zeros(n)), PARAM_NAMES)
        if not np.allclose(jfd["p0"], -jfd["target"], rtol=1e-10,
                           atol=1e-12 * max(1e-300, np.abs(jfd["target"]).max())):
            raise ValueError("jerk_from_d does not depend on p0 through target - p0")
        # u0 rows (p_1, v_1, a_1, j_0): jerk-space bounds u_0 in [l_lo, l_hi], with
        # l = c * L + (cv v0 + ca a0) (c = 1 / ||C row||)
        jlo = affine(self.jerk_bounds_lo, PARAM_NAMES)
        c_norm = self.c_norm
        u0_rows = [r for r in range(m) if np.array_equal(self.C_hat[r], np.eye(n)[0])]
        # structural zeros: first column with a nonzero entry, per block of 4 scan rows
        g_scan = self.G_hat[order]
        blocks = g_scan.reshape(m // 4, 4, n)
        k0 = np.array([int(np.argmax(np.any(b != 0.0, axis=0))) for b in blocks])
        for b in range(m // 4):
            if np.any(blocks[b][:, :k0[b]] != 0.0):
                raise AssertionError("block start column")
        return {
            "order": order, "kind": kind_of[order], "g": g_scan, "k0": k0,
            "s": s[order], "alpha": lo["v0"][order], "beta": lo["a0"][order],
            "gamma": lo["target"][order], "slack": self.slack_coef[order],
            # R^-1 of an upper-triangular R is upper triangular: keep the structure exact
            "rinv": np.triu(self.R_inv), "jv": jfd["v0"], "ja": jfd["a0"], "jt": jfd["target"],
            "u0_rows": u0_rows, "u0_scale": self.inv_c_norm[u0_rows],
            "u0_v": jlo["v0"][u0_rows], "u0_a": jlo["a0"][u0_rows],
            "u0_kind": kind_of[u0_rows],
            "c_norm": c_norm, "c_hat": self.C_hat, "ratio": self.ratio,
        }

    # ------------------------------------------------------------------ generated maps
    def casadi_functions(self, prefix: str) -> list[ca.Function]:
        """The numeric maps CasADi generates C for (names carry the instance prefix)."""
        x0 = ca.SX.sym("x0", 3)
        u = ca.SX.sym("u", self.horizon)
        A, B = zoh(self.dt)
        x = x0
        traj = []
        for k in range(self.horizon):
            x = ca.mtimes(A, x) + B * u[k]
            traj.append(x)
        pred = ca.horzcat(*traj)                    # 3 x N: rows p, v, a
        return [
            ca.Function(f"{prefix}qp_bounds", [self.param], [self.bounds_lo, self.bounds_hi],
                        ["param"], ["lo", "hi"]),
            ca.Function(f"{prefix}jerk_bounds", [self.param],
                        [self.jerk_bounds_lo, self.jerk_bounds_hi], ["param"], ["lo", "hi"]),
            ca.Function(f"{prefix}jerk_from_d", [self.d_sym, self.param], [self.jerk_from_d],
                        ["d", "param"], ["jerk"]),
            ca.Function(f"{prefix}predict", [x0, u], [pred[0, :].T, pred[1, :].T, pred[2, :].T],
                        ["x0", "jerk"], ["p", "v", "a"]),
        ]

    # ------------------------------------------------------------------ numeric helpers
    def zoh_numeric(self) -> tuple[np.ndarray, np.ndarray]:
        A, B = zoh(self.dt)
        return np.array(ca.evalf(A)), np.array(ca.evalf(B)).ravel()

    def unconstrained_gain(self) -> np.ndarray:
        """(N, 3) K of the unconstrained optimum j = K (p0 - target, v0, a0), in double:
        u* = -R^-1 Q^T c(param), c affine in the parameters (the flight loop's linear model)."""
        dc = np.array(ca.evalf(ca.jacobian(self._c(self.param), self.param)))
        cols = [PARAM_NAMES.index(name) for name in ("p0", "v0", "a0")]
        dcm = exact.to_mp(dc[:, cols])
        K = exact.matmul(self._R_inv_m, exact.matmul(self._Q_m.T, dcm))
        return -exact.to_float_array(K)

    def cost_of(self, jerk: np.ndarray, param: np.ndarray) -> float:
        f = ca.Function("cost", [self.u, self.param], [self.cost])
        return float(f(jerk, param))

    def metadata(self) -> dict:
        return {
            "condition_d_map": self.condition_R,
            "row_norm_range": [float(self.row_norm.min()), float(self.row_norm.max())],
            "horizon": self.horizon,
            "dt": self.dt,
            "weights": self.weights.as_dict(),
            "slack_penalty": {"position": self.slack.position, "velocity": self.slack.velocity,
                              "acceleration": self.slack.acceleration},
            "hessian_cond_jerk_coordinates": self.condition_H,
            "hessian_cond_d_coordinates": 1.0,
        }
