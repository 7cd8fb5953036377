"""Linear model of the closed flight loop near hover, per axis (numpy only), and the design of
the flight step's target leads from it.

While no constraint is active the axis QP is linear in its initial state: its planned jerks
are j_i = K[i] . (p0 - target, v0, a0) (``AxisModel.unconstrained_gain``). ``loop_matrix``
writes one control period of the real loop as a matrix: the flight step's estimator,
initial-state blends, target leads and thrust/rate map (csrc/src/qmpc_p_flight_*.c), and the
actuation the vehicle really gets over a step:

* vertical axis: the thrust magnitude is held, so the acceleration is a step (mid-step value);
* horizontal axis: the held body rates turn the thrust axis, so the acceleration ramps; an
  optional first-order rate loop (time constant ``rate_tau``) lags the achieved rate.

``design_leads`` picks the smallest damping leads that bring both axis loops to the floor the
blends and the estimator leave; ``feedforward_leads`` makes a moving target an equilibrium.
The tests check this model against the real C step (tests/test_flight_loop.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .spec import FlightDefaults


@dataclass(frozen=True)
class LoopDesign:
    """The flight-step settings the linear loop depends on (names as in the C config)."""

    pos_blend: float = 1.0
    vel_blend: float = 0.5
    acc_blend: float = 0.0
    disturbance_gain: float = 10.0     # 1/s
    damping_lead_v: float = 0.0        # s
    damping_lead_a: float = 0.0        # s^2
    attitude_gain: float = 4.0         # 1/s
    rate_lead: float = 0.0             # s

    @classmethod
    def of(cls, defaults: FlightDefaults, **leads: float) -> "LoopDesign":
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in defaults.__dict__.items() if k in names}, **leads)


#: state order of loop_matrix() per axis (d_hat: the estimator's own, autonomous state)
Z_STATES = ("p", "v", "p_pred", "v_pred", "a_ref", "a_cmd", "d_hat")
X_STATES = ("p", "v", "g_tilt", "p_pred", "v_pred", "a_ref", "d_hat", "rate")


def loop_matrix(K: np.ndarray, dt: float, d: LoopDesign, axis: str,
                rate_tau: float = 0.0) -> np.ndarray:
    """One control period of the linearised loop at hover as x+ = M x.

    axis "z": Z_STATES; the thrust magnitude is held over a step.
    axis "x": X_STATES without "rate" when rate_tau == 0; g_tilt = g * tilt is the thrust's
              horizontal acceleration, ramping at the held rate; "rate" is g * the achieved
              tilt rate of a first-order rate loop (time constant rate_tau).
    A constant disturbance is left out: its mode is 1 by definition and d_hat removes it.
    """
    kd = d.disturbance_gain * dt
    k0 = K[0]
    k1 = K[1] if K.shape[0] > 1 else K[0]
    bp, bv, ba = d.pos_blend, d.vel_blend, d.acc_blend

    def plan(p_pred, v_pred, a0, p, v):
        p0 = p_pred + bp * (p - p_pred)
        v0 = v_pred + bv * (v - v_pred)
        e = p0 + d.damping_lead_v * v0 + d.damping_lead_a * a0      # p0 - target'
        # written out, not k @ x: a BLAS dot may fuse or reorder (CPU-dependent last bits)
        return (p0, v0, k0[0] * e + k0[1] * v0 + k0[2] * a0,
                k1[0] * e + k1[1] * v0 + k1[2] * a0)

    if axis == "z":
        n = len(Z_STATES)
        M = np.zeros((n, n))
        for i in range(n):
            p, v, p_pred, v_pred, a_ref, a_cmd, dh = np.eye(n)[i]
            a_meas = a_cmd - dh                  # held thrust a_cmd - d_hat (true d = 0)
            dh1 = dh + kd * (a_meas - (a_cmd - dh) - dh)
            a0 = a_ref + ba * ((a_meas + a_ref - a_cmd) - a_ref)
            p0, v0, j, _ = plan(p_pred, v_pred, a0, p, v)
            a_c = a0 + j * dt / 2
            t_new = a_c - dh1                    # net-of-g thrust acceleration held
            M[:, i] = (p + v * dt + t_new * dt * dt / 2, v + t_new * dt,
                       p0 + v0 * dt + a_c * dt * dt / 2, v0 + a_c * dt,
                       a0 + j * dt, a_c, dh1)
        return M
    lag = rate_tau > 0
    n = len(X_STATES) if lag else len(X_STATES) - 1
    M = np.zeros((n, n))
    for i in range(n):
        s = np.eye(n)[i]
        p, v, th, p_pred, v_pred, a_ref, dh = s[:7]
        w_prev = s[7] if lag else 0.0
        dh1 = dh + kd * (th - th - dh)           # accelerometer reads the thrust tilt th
        a0 = a_ref + ba * (th - a_ref)
        p0, v0, j, j1 = plan(p_pred, v_pred, a0, p, v)
        w_cmd = j + d.attitude_gain * ((a0 - dh1) - th)      # g * commanded tilt rate
        w_cmd = w_cmd + d.rate_lead / dt * (j1 - w_cmd)
        a_start = th + dh1                                   # predicted: f R e3 + d_hat
        pred = (p0 + v0 * dt + a_start * dt * dt / 2 + w_cmd * dt ** 3 / 6,
                v0 + a_start * dt + w_cmd * dt * dt / 2, a0 + j * dt, dh1)
        if not lag:
            M[:, i] = (p + v * dt + th * dt * dt / 2 + w_cmd * dt ** 3 / 6,
                       v + th * dt + w_cmd * dt * dt / 2, th + w_cmd * dt, *pred)
            continue
        # achieved rate w' = (w_cmd - w) / tau over the step, exact for the linear system
        lam, tau = math.exp(-dt / rate_tau), rate_tau
        dw = w_prev - w_cmd
        i1 = w_cmd * dt + dw * tau * (1 - lam)
        i2 = w_cmd * dt ** 2 / 2 + dw * tau * (dt - tau * (1 - lam))
        i3 = w_cmd * dt ** 3 / 6 + dw * tau * (dt ** 2 / 2 - tau * dt + tau ** 2 * (1 - lam))
        M[:, i] = (p + v * dt + th * dt * dt / 2 + i3, v + th * dt + i2, th + i1, *pred,
                   w_cmd + dw * lam)
    return M


def spectral_radius(M: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def loop_radius(K: np.ndarray, dt: float, d: LoopDesign, rate_tau: float = 0.0,
                estimator: bool = True) -> dict[str, float]:
    """Spectral radius per axis loop. estimator=False leaves out the d_hat state: its update
    is autonomous (d_hat+ = (1 - k dt) d_hat when d = 0), so that is its eigenvalue and the
    rest of the loop's eigenvalues are those of the remaining block."""
    out = {}
    for axis in ("z", "x"):
        M = loop_matrix(K, dt, d, axis, rate_tau)
        if not estimator:
            skip = (Z_STATES if axis == "z" else X_STATES).index("d_hat")
            keep = [i for i in range(M.shape[0]) if i != skip]
            M = M[np.ix_(keep, keep)]
        out[axis] = spectral_radius(M)
    return out


def feedforward_leads(K: np.ndarray) -> tuple[float, float]:
    """(ff_lead_v, ff_lead_a) = (k_v / k_p, k_a / k_p): the target shift that makes a target
    moving at (v_t, a_t) an equilibrium of the first planned jerk."""
    kp, kv, ka = K[0]
    return float(kv / kp), float(ka / kp)


def design_leads(K: np.ndarray, dt: float, d: LoopDesign,
                 margin: float = 0.02) -> tuple[float, float]:
    """Smallest (damping_lead_v, damping_lead_a) on a grid that bring both axis loops (the
    settings of ``d``, estimator state left out) to ``margin`` below the slowest pole they
    cannot move (blends 1 - blend, estimator 1 - k dt); (0, 0) if already there, else the
    grid point of smallest radius. Leads scale with the loop's own rate w = |k_p|^(1/3)."""

    def worst(tv: float, ta: float) -> float:
        # LAPACK's eigenvalues differ in their last bits between BLAS kernels: compared on
        # 10 significant digits, the choice of grid point is the same on every CPU
        r = max(loop_radius(K, dt, replace(d, damping_lead_v=tv, damping_lead_a=ta),
                            estimator=False).values())
        return float(f"{r:.10g}")

    floor = max(1.0 - d.disturbance_gain * dt, 1.0 - d.pos_blend, 1.0 - d.vel_blend, 0.0)
    goal = floor - margin
    if worst(0.0, 0.0) <= goal:
        return 0.0, 0.0
    w = abs(K[0, 0]) ** (1.0 / 3.0)
    grid = [(worst(tv, ta), tv * w + ta * w * w, tv, ta)
            for tv in np.linspace(0.0, 3.0 / w, 31).tolist()
            for ta in np.linspace(0.0, 1.0 / w ** 2, 26).tolist()]
    feasible = [g for g in grid if g[0] <= goal]
    if feasible:                          # the smallest leads that reach the goal
        _, _, tv, ta = min(feasible, key=lambda g: g[1])
    else:                                 # else the smallest radius on the grid
        _, _, tv, ta = min(grid)
    return tv, ta


def designed_leads(K: np.ndarray, dt: float, defaults: FlightDefaults) -> dict[str, float]:
    """The four leads ``flight_config_default`` fills in for a cost of gain K."""
    tv, ta = design_leads(K, dt, LoopDesign.of(defaults.for_dt(dt)))
    fv, fa = feedforward_leads(K)
    return {"damping_lead_v": tv, "damping_lead_a": ta, "ff_lead_v": fv, "ff_lead_a": fa}
