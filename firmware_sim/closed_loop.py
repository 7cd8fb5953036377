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
CAPTURE_M = 1.0          # cross-track below this counts as captured
HOVER_POS_M, HOVER_SPEED = 0.3, 0.2


@dataclass
class Flight:
    rows: np.ndarray                       # (steps, len(COLUMNS))
    statuses: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)


def fly(path: Path, vehicle: Vehicle, start, L: float = 5.0, duration: float = 60.0,
        precision: str = "float32", cost: str = "smooth", wind: Wind | None = None, noise: SensorNoise | None = None,
        params: QuadrotorParams | None = None, progress=None) -> Flight:
    params = params or QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                                       omega_max=vehicle.omega_max, g=vehicle.g)
    quad = Quadrotor(params, p0=start, wind=wind, noise=noise)
    ctrl = Controller(vehicle, path, L=L, precision=precision, cost=cost, initial_position=start)
    dt = 0.08
    steps = int(round(duration / dt))
    rows, statuses, modes = [], [], []
    end = None if path.closed or not np.isfinite(path.length) else path.point_at(path.length)
    thrust_viol = rate_viol = 0
    wall0 = time.perf_counter()
    for k in range(steps):
        p, v, a = quad.measured_state()
        t0 = time.perf_counter()
        cmd = ctrl.step(p, v, a, quad.R)
        solve_us = (time.perf_counter() - t0) * 1e6
        if not (vehicle.f_min - 1e-6 <= cmd.thrust <= vehicle.f_max + 1e-6):
            thrust_viol += 1
        if np.hypot(cmd.body_rates[0], cmd.body_rates[1]) > vehicle.omega_max * (1 + 1e-6):
            rate_viol += 1
        rows.append([k * dt, *quad.p, *quad.v, *quad.acceleration(), *cmd.jerk, cmd.thrust,
                     *cmd.body_rates, *cmd.target, cmd.cross_track, solve_us])
        statuses.append(cmd.status.name)
        modes.append(cmd.guidance_mode)
        quad.step(cmd.thrust, cmd.body_rates, dt)
        if progress is not None:
            progress.update(1)
        if end is not None and cmd.guidance_mode == 2 \
                and np.linalg.norm(quad.p - end) < HOVER_POS_M \
                and np.linalg.norm(quad.v) < HOVER_SPEED:
            break
    wall = time.perf_counter() - wall0
    rows = np.asarray(rows)
    flight = Flight(rows, statuses, modes)
    flight.summary = summarize(flight, thrust_viol, rate_viol, wall, end, quad)
    return flight


def summarize(flight: Flight, thrust_viol: int, rate_viol: int, wall: float, end, quad) -> dict:
    rows = flight.rows
    ct = rows[:, COLUMNS.index("cross_track")]
    t = rows[:, 0]
    captured = np.flatnonzero(ct < CAPTURE_M)
    cap = int(captured[0]) if captured.size else None
    after = ct[cap:] if cap is not None else np.array([np.nan])
    completed = bool(end is not None and flight.modes and flight.modes[-1] == 2
                     and np.linalg.norm(quad.p - end) < HOVER_POS_M)
    counts = {name: flight.statuses.count(name) for name in
              ("SOLVED", "INFEASIBLE", "MAX_ITER", "INVALID_INPUT")}
    sim_time = float(t[-1] + 0.08) if len(t) else 0.0
    return {
        "cross_track_rms_m": float(np.sqrt(np.mean(after**2))),
        "cross_track_max_m": float(np.max(after)),
        "capture_time_s": float(t[cap]) if cap is not None else None,
        "path_completed": completed,
        "thrust_limit_violations": int(thrust_viol),
        "rate_limit_violations": int(rate_viol),
        "solver_status_counts": counts,
        "solve_time_median_us": float(np.median(rows[:, -1])),
        "nan_count": int(np.count_nonzero(~np.isfinite(rows[:, :-1]))),
        "steps": int(len(rows)),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "actuator_saturations": dict(quad.saturation_counts),
    }
