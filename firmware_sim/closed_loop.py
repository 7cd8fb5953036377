"""The closed loop, written once: a controller flies the simulated quadrotor at its control
period, with a log per control step and a summary.

``fly(controller, plant, duration)`` takes any object with ``dt``, ``path`` and
``step(p, v, a, R, target=None, target_velocity=None, target_acceleration=None)`` returning
a command (``quadmpc.Controller``, or the host firmware loop's adapter); ``on_step`` sees
every step, so recording needs no patching.
``fly_path`` builds the usual Controller and plant first.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from quadmpc.controller import Controller
from quadmpc.paths import Path
from quadmpc.status import GuidanceMode, Health
from quadmpc.vehicle import Vehicle

from .quadrotor import Quadrotor, QuadrotorParams, SensorNoise, Wind
from .scenarios import plant_params

COLUMNS = ("t,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz,thrust,wx,wy,wz,vtp_x,vtp_y,vtp_z,"
           "cross_track,yaw,yaw_ref,dx,dy,dz,health,solve_us").split(",")
CAPTURE_M = 0.5          # cross-track below this counts as captured (m)
HOVER_POS_M, HOVER_SPEED = 0.3, 0.2
STATUSES = ("SOLVED", "INFEASIBLE", "MAX_ITER", "INVALID_INPUT")


@dataclass
class Flight:
    rows: np.ndarray                       # (steps, len(COLUMNS))
    dt: float                              # control period flown, s
    statuses: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    progress: list = field(default_factory=list)    # m along the path (monotonic)
    summary: dict = field(default_factory=dict)


@dataclass
class StepInfo:
    """What ``on_step`` gets after each control step."""

    k: int
    t: float
    measured: tuple          # (p, v, a, R) given to the controller
    command: object
    plant: Quadrotor


def _end_point(path: Path | None):
    if path is not None and not path.closed and np.isfinite(path.length):
        return path.point_at(path.length)
    return None


def fly(controller, plant: Quadrotor, duration: float, *, target_fn=None, on_step=None,
        progress=None, capture_m: float = CAPTURE_M, stop_at_end: bool = True,
        limits: Vehicle | None = None) -> Flight:
    """Fly ``plant`` with ``controller`` for ``duration`` s at ``controller.dt``.

    ``target_fn(t)``: chase a moving target (the controller must have no path); it returns
    the position (3,), or a tuple (p, v, a) that also gives the target's velocity and
    acceleration as feed-forward.
    ``stop_at_end``: an open path ends once the vehicle hovers at its end point.
    ``limits``: the vehicle whose thrust/rate limits commanded values are checked against
    (default: the controller's)."""
    dt = float(controller.dt)
    path = getattr(controller, "path", None)
    limits = limits or controller.vehicle
    steps = int(round(duration / dt))
    if steps < 1:
        raise ValueError(f"duration ({duration!r} s) must be at least one control period "
                         f"({dt:g} s)")
    end = _end_point(path) if stop_at_end else None
    rows, statuses, modes, progress_m, mismatch = [], [], [], [], []
    thrust_viol = rate_viol = 0
    health_counts = {flag.name.lower(): 0 for flag in Health}
    wall0 = time.perf_counter()
    for k in range(steps):
        p, v, a = plant.measured_state()
        R = plant.R
        t0 = time.perf_counter()
        if target_fn is None:
            cmd = controller.step(p, v, a, R)
        else:
            goal = target_fn(k * dt)             # p, or (p, v, a) with feed-forward
            if isinstance(goal, tuple):
                cmd = controller.step(p, v, a, R, target=goal[0], target_velocity=goal[1],
                                      target_acceleration=goal[2])
            else:
                cmd = controller.step(p, v, a, R, target=goal)
        solve_us = (time.perf_counter() - t0) * 1e6
        if not (limits.f_min - 1e-6 <= cmd.thrust <= limits.f_max + 1e-6):
            thrust_viol += 1
        if np.hypot(cmd.body_rates[0], cmd.body_rates[1]) > limits.omega_max * (1 + 1e-6) \
                or abs(cmd.body_rates[2]) > limits.omega_max * (1 + 1e-6):
            rate_viol += 1
        for flag in Health:
            health_counts[flag.name.lower()] += bool(cmd.health & flag)
        rows.append([k * dt, *plant.p, *plant.v, *plant.acceleration(), *cmd.jerk, cmd.thrust,
                     *cmd.body_rates, *cmd.target, cmd.cross_track,
                     np.arctan2(plant.R[1, 0], plant.R[0, 0]), getattr(cmd, "yaw_ref", np.nan),
                     *getattr(cmd, "disturbance", (np.nan,) * 3), int(cmd.health), solve_us])
        statuses.append(cmd.status.name)
        modes.append(int(cmd.guidance_mode))
        progress_m.append(cmd.progress)
        plant.step(cmd.thrust, cmd.body_rates, dt)
        if cmd.axes is not None:
            predicted = np.array([[ax.position[0], ax.velocity[0], ax.acceleration[0]]
                                  for ax in cmd.axes])          # (3 axes, p/v/a)
            actual = np.stack([plant.p, plant.v, plant.acceleration()], axis=1)
            mismatch.append(np.linalg.norm(actual - predicted, axis=0))
        if on_step is not None:
            on_step(StepInfo(k, k * dt, (p, v, a, R), cmd, plant))
        if progress is not None:
            progress.update(1)
        if end is not None and cmd.guidance_mode == GuidanceMode.END \
                and np.linalg.norm(plant.p - end) < HOVER_POS_M \
                and np.linalg.norm(plant.v) < HOVER_SPEED:
            break
    wall = time.perf_counter() - wall0
    flight = Flight(np.asarray(rows).reshape(-1, len(COLUMNS)), dt, statuses, modes, progress_m)
    lap = path.length if path is not None and path.closed else None
    flight.summary = summarize(flight, thrust_viol, rate_viol, wall, end, plant, lap, capture_m)
    flight.summary["model_mismatch"] = mismatch_summary(np.asarray(mismatch), dt)
    # how often each health flag was raised (clamps, relaxed axes, estimator at its bound,
    # guidance jumps): the faults a flight log should show
    flight.summary["health_counts"] = health_counts
    return flight


def fly_path(path: Path | None, vehicle: Vehicle, start, L: float = 5.0,
             duration: float = 60.0, precision: str = "float32", cost: str | None = None,
             instance=None, wind: Wind | None = None, noise: SensorNoise | None = None,
             params: QuadrotorParams | None = None, progress=None, target_fn=None,
             capture_m: float = CAPTURE_M, controller_options: dict | None = None,
             on_step=None) -> Flight:
    """Build the Controller (``instance``/``cost``/``precision``) and the plant, then fly.

    ``path`` NLGL, or ``target_fn`` with ``path=None``; ``params`` overrides the plant
    (model mismatch); ``controller_options``: more Controller keywords (e.g. rate_lead)."""
    if (path is None) == (target_fn is None):
        raise ValueError("give exactly one of path or target_fn")
    quad = Quadrotor(params or plant_params(vehicle), p0=start, wind=wind, noise=noise)
    ctrl = Controller(vehicle, path, L=L, precision=precision, cost=cost, instance=instance,
                      initial_position=start, **(controller_options or {}))
    return fly(ctrl, quad, duration, target_fn=target_fn, on_step=on_step, progress=progress,
               capture_m=capture_m)


# One-step-ahead prediction errors beyond these mean the vehicle left the state the MPC
# assumed (its triple integrator): e.g. thrust/rate saturation, a gust, attitude lag.
MISMATCH_LIMITS = {"position_m": 0.05, "velocity_mps": 0.25, "acceleration_mps2": 1.5}


def mismatch_summary(err: np.ndarray, dt: float) -> dict:
    names = list(MISMATCH_LIMITS)
    out = {"limits": MISMATCH_LIMITS}
    if err.size == 0:
        return out
    beyond = np.any(err > np.array([MISMATCH_LIMITS[n] for n in names]), axis=1)
    for i, name in enumerate(names):
        out[f"{name}_max"] = float(err[:, i].max())
        out[f"{name}_rms"] = float(np.sqrt(np.mean(err[:, i] ** 2)))
    out["steps_outside_model"] = int(beyond.sum())
    out["first_outside_s"] = float(np.flatnonzero(beyond)[0] * dt) if beyond.any() else None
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
        completed = bool(end is not None and flight.modes and flight.modes[-1] == GuidanceMode.END
                         and np.linalg.norm(quad.p - end) < HOVER_POS_M)
    counts = {name: flight.statuses.count(name) for name in STATUSES}
    sim_time = float(t[-1] + flight.dt) if len(t) else 0.0
    return {
        "control_period_s": flight.dt,
        "capture_threshold_m": capture_m,
        "cross_track_rms_m": float(np.sqrt(np.mean(after**2))),
        "cross_track_max_m": float(np.max(after)),
        "capture_time_s": float(t[cap]) if cap is not None else None,
        "path_completed": completed,
        "thrust_limit_violations": int(thrust_viol),
        "rate_limit_violations": int(rate_viol),
        "solver_status_counts": counts,
        "solve_time_median_us": float(np.median(rows[:, -1])) if len(rows) else None,
        "body_rate_rms": float(np.sqrt(np.mean(rows[:, COLUMNS.index("wx")] ** 2
                                               + rows[:, COLUMNS.index("wy")] ** 2))),
        "nan_count": int(np.count_nonzero(~np.isfinite(rows[:, :-1]))),
        "steps": int(len(rows)),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "actuator_saturations": dict(quad.saturation_counts),
    }
