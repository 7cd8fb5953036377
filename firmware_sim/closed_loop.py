"""Closed loop: the simulated quadrotor (quadrotor.py) flown by the C flight step
(quadmpc.Controller) at 1/dt, with a log per control step and a summary."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from quadmpc.controller import Controller
from quadmpc.paths import Path
from quadmpc.vehicle import Vehicle

from .quadrotor import Quadrotor, QuadrotorParams, SensorNoise, Wind

COLUMNS = ("t,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz,thrust,wx,wy,wz,vtp_x,vtp_y,vtp_z,"
           "cross_track,solve_us").split(",")
CAPTURE_M = 0.5          # cross-track below this counts as captured (m)
HOVER_POS_M, HOVER_SPEED = 0.3, 0.2


@dataclass
class Flight:
    rows: np.ndarray                       # (steps, len(COLUMNS))
    statuses: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    progress: list = field(default_factory=list)    # m along the path (monotonic)
    summary: dict = field(default_factory=dict)


def fly(path: Path | None, vehicle: Vehicle, start, L: float = 5.0, duration: float = 60.0,
        precision: str = "float32", cost: str = "smooth", wind: Wind | None = None,
        noise: SensorNoise | None = None, params: QuadrotorParams | None = None,
        progress=None, target_fn=None, capture_m: float = CAPTURE_M,
        controller_options: dict | None = None) -> Flight:
    """Fly ``path`` (NLGL) or, with ``target_fn(t) -> (3,)`` and ``path=None``, chase a
    moving target. ``params`` overrides the plant (model mismatch: thrust_scale, rate lag).
    ``capture_m``: cross-track (or target distance) below which the path counts as captured.
    ``controller_options``: extra keyword arguments of ``Controller`` (e.g. rate_lead)."""
    if (path is None) == (target_fn is None):
        raise ValueError("give exactly one of path or target_fn")
    params = params or QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                                       omega_max=vehicle.omega_max, g=vehicle.g)
    quad = Quadrotor(params, p0=start, wind=wind, noise=noise)
    ctrl = Controller(vehicle, path, L=L, precision=precision, cost=cost, initial_position=start,
                      **(controller_options or {}))
    dt = 0.08
    steps = int(round(duration / dt))
    rows, statuses, modes, progress_m = [], [], [], []
    end = None
    if path is not None and not path.closed and np.isfinite(path.length):
        end = path.point_at(path.length)
    thrust_viol = rate_viol = thrust_clamps = rate_clamps = 0
    mismatch = []                         # |true - predicted| one step ahead: p, v, a
    wall0 = time.perf_counter()
    for k in range(steps):
        p, v, a = quad.measured_state()
        t0 = time.perf_counter()
        if target_fn is None:
            cmd = ctrl.step(p, v, a, quad.R)
        else:
            cmd = ctrl.step(p, v, a, quad.R, target=target_fn(k * dt))
        solve_us = (time.perf_counter() - t0) * 1e6
        if not (vehicle.f_min - 1e-6 <= cmd.thrust <= vehicle.f_max + 1e-6):
            thrust_viol += 1
        if np.hypot(cmd.body_rates[0], cmd.body_rates[1]) > vehicle.omega_max * (1 + 1e-6):
            rate_viol += 1
        thrust_clamps += cmd.thrust_clamped
        rate_clamps += cmd.rates_clamped
        rows.append([k * dt, *quad.p, *quad.v, *quad.acceleration(), *cmd.jerk, cmd.thrust,
                     *cmd.body_rates, *cmd.target, cmd.cross_track, solve_us])
        statuses.append(cmd.status.name)
        modes.append(cmd.guidance_mode)
        progress_m.append(cmd.progress)
        quad.step(cmd.thrust, cmd.body_rates, dt)
        predicted = np.array([[ax.position[0], ax.velocity[0], ax.acceleration[0]]
                              for ax in cmd.axes])          # (3 axes, p/v/a)
        actual = np.stack([quad.p, quad.v, quad.acceleration()], axis=1)
        mismatch.append(np.linalg.norm(actual - predicted, axis=0))
        if progress is not None:
            progress.update(1)
        if end is not None and cmd.guidance_mode == 2 \
                and np.linalg.norm(quad.p - end) < HOVER_POS_M \
                and np.linalg.norm(quad.v) < HOVER_SPEED:
            break
    wall = time.perf_counter() - wall0
    rows = np.asarray(rows)
    flight = Flight(rows, statuses, modes, progress_m)
    lap = path.length if path is not None and path.closed else None
    flight.summary = summarize(flight, thrust_viol, rate_viol, wall, end, quad, lap, capture_m)
    flight.summary["model_mismatch"] = mismatch_summary(np.asarray(mismatch))
    # how often the flight step had to clamp its own command into the actuator limits
    flight.summary["flight_step_clamps"] = {"thrust": int(thrust_clamps), "rates": int(rate_clamps)}
    return flight


# One-step-ahead prediction errors beyond these mean the vehicle left the state the MPC
# assumed (its triple integrator): e.g. thrust/rate saturation, a gust, attitude lag.
MISMATCH_LIMITS = {"position_m": 0.05, "velocity_mps": 0.25, "acceleration_mps2": 1.5}


def mismatch_summary(err: np.ndarray) -> dict:
    names = list(MISMATCH_LIMITS)
    out = {"limits": MISMATCH_LIMITS}
    if err.size == 0:
        return out
    beyond = np.any(err > np.array([MISMATCH_LIMITS[n] for n in names]), axis=1)
    for i, name in enumerate(names):
        out[f"{name}_max"] = float(err[:, i].max())
        out[f"{name}_rms"] = float(np.sqrt(np.mean(err[:, i] ** 2)))
    out["steps_outside_model"] = int(beyond.sum())
    out["first_outside_s"] = float(np.flatnonzero(beyond)[0] * 0.08) if beyond.any() else None
    return out


def summarize(flight: Flight, thrust_viol: int, rate_viol: int, wall: float, end, quad,
              lap_length: float | None = None, capture_m: float = CAPTURE_M) -> dict:
    """Open paths are completed when the vehicle hovers at the end; closed ones after a lap."""
    rows = flight.rows
    ct = rows[:, COLUMNS.index("cross_track")]
    t = rows[:, 0]
    captured = np.flatnonzero(ct < capture_m)
    cap = int(captured[0]) if captured.size else None
    after = ct[cap:] if cap is not None else np.array([np.nan])
    if lap_length is not None:
        completed = bool(flight.progress and flight.progress[-1] >= lap_length)
    else:
        completed = bool(end is not None and flight.modes and flight.modes[-1] == 2
                         and np.linalg.norm(quad.p - end) < HOVER_POS_M)
    counts = {name: flight.statuses.count(name) for name in
              ("SOLVED", "INFEASIBLE", "MAX_ITER", "INVALID_INPUT")}
    sim_time = float(t[-1] + 0.08) if len(t) else 0.0
    return {
        "capture_threshold_m": capture_m,
        "cross_track_rms_m": float(np.sqrt(np.mean(after**2))),
        "cross_track_max_m": float(np.max(after)),
        "capture_time_s": float(t[cap]) if cap is not None else None,
        "path_completed": completed,
        "thrust_limit_violations": int(thrust_viol),
        "rate_limit_violations": int(rate_viol),
        "solver_status_counts": counts,
        "solve_time_median_us": float(np.median(rows[:, -1])),
        "body_rate_rms": float(np.sqrt(np.mean(rows[:, COLUMNS.index("wx")] ** 2
                                               + rows[:, COLUMNS.index("wy")] ** 2))),
        "nan_count": int(np.count_nonzero(~np.isfinite(rows[:, :-1]))),
        "steps": int(len(rows)),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "actuator_saturations": dict(quad.saturation_counts),
    }
