"""A flight's figures, and which controller did better on a case.

err rms/max    |p - reference(t)| over t >= the case's window (hover and tracking cases)
cross-track    distance to the reference's curve, whatever the timing (tracking cases)
settle         target steps: the time from which |p - target| stays <= SETTLE_M to the end
overshoot      target steps: the furthest past the target along the step, % of the step
yaw err max    |yaw - reference yaw| over t >= the window, degrees
clipped        % of the 2 ms physics steps with a rotor-speed command beyond RotorPy's limits
diverged       the flight was stopped: see flights.py
"""
from __future__ import annotations

import math

import numpy as np

SETTLE_M = 0.1
#: differences below this (m) are not told apart (integration and solver rounding)
TIE_FLOOR_M = 1e-4
TIE_SHARE = 0.1           # ... nor within 10 % of the larger


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else math.nan


def _cross_track(p: np.ndarray, curve: np.ndarray, every: int = 10) -> np.ndarray:
    """Distance of every ``every``-th flown point to the reference curve (the polyline of
    its samples: segments, not points, so the sample spacing adds no error)."""
    pts = p[::every]
    a, seg = curve[:-1], np.diff(curve, axis=0)
    seg2 = np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-300)
    out = np.empty(len(pts))
    for i in range(0, len(pts), 128):
        d = pts[i:i + 128, None, :] - a[None, :, :]
        s = np.clip(np.einsum("ijk,jk->ij", d, seg) / seg2, 0.0, 1.0)
        r = d - s[..., None] * seg[None, :, :]
        out[i:i + 128] = np.sqrt(np.min(np.einsum("ijk,ijk->ij", r, r), axis=1))
    return out


KEYS = ("err_rms_m", "err_max_m", "cross_track_rms_m", "cross_track_max_m", "settle_s",
        "overshoot_pct", "final_err_m", "yaw_err_max_deg", "clipped_pct", "period_s", "wall_s")


def failed(reason: str) -> dict:
    """The figures of a flight that raised: no numbers, diverged at 0 s."""
    return {**dict.fromkeys(KEYS), "diverged": True, "diverged_reason": reason,
            "t_diverged_s": 0.0, "flown_s": 0.0}


def figures(flight: dict, task) -> dict:
    t, p, ref = flight["t"], flight["p"], flight["ref"]
    err = np.linalg.norm(p - ref, axis=1) if len(t) else np.zeros(0)
    late = t >= task.window
    out = {**dict.fromkeys(KEYS),
           "final_err_m": float(err[-1]) if len(err) else None,
           "clipped_pct": 100.0 * flight["clipped_steps"] / max(1, flight["physics_steps"]),
           "diverged": flight["diverged"] is not None, "diverged_reason": flight["diverged"],
           "t_diverged_s": flight["t_diverged"], "flown_s": float(t[-1]) if len(t) else 0.0,
           "period_s": flight["period_s"], "wall_s": flight["wall_s"]}
    if task.kind != "step" and late.any():
        out["err_rms_m"], out["err_max_m"] = _rms(err[late]), float(err[late].max())
    if task.kind == "track" and late.any():
        ct = _cross_track(p[late], ref)
        out["cross_track_rms_m"], out["cross_track_max_m"] = _rms(ct), float(ct.max())
    if task.kind == "step" and len(t):
        outside = np.flatnonzero(err > SETTLE_M)
        if not flight["diverged"] and (not outside.size or outside[-1] < len(t) - 1):
            out["settle_s"] = float(t[outside[-1] + 1]) if outside.size else 0.0
        u = flight["target"] - flight["p0"]
        u /= np.linalg.norm(u)
        past = float(np.max((p - flight["target"]) @ u))
        out["overshoot_pct"] = 100.0 * max(0.0, past) / task.step
    if late.any():
        dyaw = (flight["yaw"][late] - flight["ref_yaw"][late] + math.pi) % (2 * math.pi) - math.pi
        out["yaw_err_max_deg"] = float(np.degrees(np.abs(dyaw).max()))
    return out


def primary(fig: dict, task) -> float:
    """The figure a case is judged by (smaller is better): settling time for a step (not
    settled: infinite), else the error rms (cross-track for tracking)."""
    if fig["diverged"]:
        return math.inf
    if task.kind == "step":
        return math.inf if fig["settle_s"] is None else fig["settle_s"]
    key = "cross_track_rms_m" if task.kind == "track" else "err_rms_m"
    return math.inf if fig[key] is None else fig[key]


def better(q: dict, s: dict, task) -> str:
    """"quadmpc", "SE3" or "tie", with the ratio of the two primary figures."""
    a, b = primary(q, task), primary(s, task)
    if math.isinf(a) and math.isinf(b):
        if task.kind == "step" and not (q["diverged"] or s["diverged"]):
            a, b = q["final_err_m"], s["final_err_m"]       # neither settled: the closer
        else:
            return "neither"
    if math.isinf(a) or math.isinf(b):
        return "quadmpc" if math.isinf(b) else "SE3"
    floor = 0.0 if task.kind == "step" else TIE_FLOOR_M
    if abs(a - b) <= max(TIE_SHARE * max(a, b), floor):
        return "tie"
    lo, hi = sorted((a, b))
    ratio = f" ({hi / lo:.3g}x)" if lo > 0 else ""
    return ("quadmpc" if a < b else "SE3") + ratio
