"""The closed loop, written once: a controller flies the simulated quadrotor at its control
period, with a log per control step and a summary.

``fly(controller, plant, duration)`` takes any object with ``dt``, ``path`` and
``step(p, v, a, R, target=None, target_velocity=None, target_acceleration=None)`` returning
a command (``quadmpc.Controller``, or the host firmware loop's adapter); ``on_step`` sees
every step, so recording needs no patching.
``fly_path`` builds the usual Controller and plant first.

A flight that cannot go on ends early instead of raising: the controller refusing the
measured state (it left the guidance range, or is not finite), the plant refusing a command
or diverging (a non-finite state). Its summary then says ``partial: true`` with the
``end_reason``; the rows up to that point are kept. A step the flight step answers with
INVALID_INPUT (finite data the solver cannot represent: a safe command, progress held) is
never counted as tracking: ``invalid_steps`` counts them (``invalid_step_errors`` by error
name), capture and the cross-track statistics use the other steps only, and a flight made
only of such steps is never captured. ``Flight.valid`` marks the steps that count.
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
#: completed: at least this share of the path's arc (from where the vehicle joined it; a lap
#: of a closed path) covered by the track after capture, checked at up to COVER_SAMPLES points
COVERED_FRACTION = 0.9
COVER_SAMPLES = 2000
STATUSES = ("SOLVED", "INFEASIBLE", "MAX_ITER", "INVALID_INPUT")


@dataclass
class Flight:
    rows: np.ndarray                       # (steps, len(COLUMNS))
    dt: float                              # control period flown, s
    statuses: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    progress: list = field(default_factory=list)    # m along the path (monotonic)
    summary: dict = field(default_factory=dict)
    errors: list = field(default_factory=list)      # Error name of each step ("OK")
    end_reason: str | None = None                   # why the flight ended early, or None

    @property
    def valid(self) -> np.ndarray:
        """Steps that count as flown (not INVALID_INPUT): bool per row."""
        return np.array([s != "INVALID_INPUT" for s in self.statuses], dtype=bool)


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
    rows, statuses, modes, progress_m, mismatch, errors = [], [], [], [], [], []
    thrust_viol = rate_viol = 0
    end_reason = None
    health_counts = {flag.name.lower(): 0 for flag in Health}
    wall0 = time.perf_counter()
    for k in range(steps):
        p, v, a = plant.measured_state()
        R = plant.R
        t0 = time.perf_counter()
        try:
            if target_fn is None:
                cmd = controller.step(p, v, a, R)
            else:
                goal = target_fn(k * dt)             # p, or (p, v, a) with feed-forward
                if isinstance(goal, tuple):
                    cmd = controller.step(p, v, a, R, target=goal[0], target_velocity=goal[1],
                                          target_acceleration=goal[2])
                else:
                    cmd = controller.step(p, v, a, R, target=goal)
        except ValueError as exc:                # the state left what the controller takes
            end_reason = (f"the controller refused the state at t = {k * dt:.2f} s "
                          f"(p = {_fmt(p)}): {_one_line(exc)}")
            break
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
        errors.append(getattr(getattr(cmd, "error", None), "name", "OK"))
        modes.append(int(cmd.guidance_mode))
        progress_m.append(cmd.progress)
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                plant.step(cmd.thrust, cmd.body_rates, dt)
        except ValueError as exc:
            end_reason = f"the plant refused the command at t = {k * dt:.2f} s: {_one_line(exc)}"
            break
        if not (np.all(np.isfinite(plant.p)) and np.all(np.isfinite(plant.v))
                and np.all(np.isfinite(plant.R))):
            end_reason = (f"the plant diverged at t = {(k + 1) * dt:.2f} s (its state is no "
                          f"longer finite)")
            break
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
    flight = Flight(np.asarray(rows, dtype=float).reshape(-1, len(COLUMNS)), dt, statuses, modes,
                    progress_m, errors=errors, end_reason=end_reason)
    lap = path.length if path is not None and path.closed else None
    flight.summary = summarize(flight, thrust_viol, rate_viol, wall, end, plant, lap, capture_m,
                               path=path)
    flight.summary["model_mismatch"] = mismatch_summary(np.asarray(mismatch), dt)
    # how often each health flag was raised (clamps, relaxed axes, estimator at its bound,
    # guidance jumps): the faults a flight log should show
    flight.summary["health_counts"] = health_counts
    return flight


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def _fmt(x) -> str:
    return "(" + ", ".join(f"{float(c):.6g}" for c in np.asarray(x).reshape(-1)) + ")"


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


def completion(flight: Flight, cap: int | None, end, quad, path,
               capture_m: float) -> tuple[bool, float | None, float | None]:
    """(completed, arc flown after capture in m, covered share of the arc): the one rule of
    ``path_completed``.

    Completed needs all of: the flight ran to its end (not ``partial``); capture (cross-track
    below the capture threshold at some step); the path's end reached after capture (a closed
    path: guidance progress at least a lap at the last step; an open one: guidance in END mode
    and the vehicle within HOVER_POS_M of the end point); and the arc actually flown: the path,
    sampled every ``length / COVER_SAMPLES`` (at most 0.5 m), is covered where the vehicle's
    track after capture passed within ``cover_m`` (twice the capture threshold plus half the
    longest step of the track) of the sample; at least COVERED_FRACTION of the samples must be
    covered from the first covered one to the end (over the whole lap for a closed path).
    Guidance progress alone is not trusted: a lookahead that puts the VTP ahead of a vehicle
    that never tracks, or guidance that starts on the last leg of a hairpin beside the start,
    moves progress without the arc being flown."""
    if cap is None or not len(flight.rows) or path is None:
        return False, None, None
    track = flight.rows[cap:, 1:4]
    if not np.all(np.isfinite(track)):
        return False, None, None
    steps = np.linalg.norm(np.diff(track, axis=0), axis=1) if len(track) > 1 else np.zeros(1)
    flown = float(np.sum(steps))
    length = float(path.length)
    if flight.end_reason is not None or not np.isfinite(length) or length <= 0:
        return False, flown, None
    if path.closed:
        reached = bool(flight.progress and flight.progress[-1] >= length)
    else:
        reached = bool(end is not None and flight.modes and flight.modes[-1] == GuidanceMode.END
                       and np.linalg.norm(quad.p - end) < HOVER_POS_M)
    n = int(min(COVER_SAMPLES, max(2, np.ceil(length / 0.5) + 1)))
    samples = np.asarray(path.sample(n), dtype=float)
    cover_m = 2.0 * capture_m + 0.5 * float(np.max(steps))
    covered = np.zeros(n, dtype=bool)
    for i in range(0, n, 64):                    # chunks: memory 64 x track points
        d = np.linalg.norm(samples[i:i + 64, None, :] - track[None, :, :], axis=2)
        covered[i:i + 64] = d.min(axis=1) <= cover_m
    if path.closed:
        share = float(covered.mean())
    else:
        first = np.flatnonzero(covered)
        share = float(covered[first[0]:].mean()) if first.size else 0.0
    return bool(reached and share >= COVERED_FRACTION), flown, share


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


def _finite_or_none(x) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


def summarize(flight: Flight, thrust_viol: int, rate_viol: int, wall: float, end, quad,
              lap_length: float | None = None, capture_m: float = CAPTURE_M,
              path=None) -> dict:
    """The flight's figures (``path_completed`` by ``completion``).

    Capture and the cross-track statistics count only the steps that were flown (not
    INVALID_INPUT, whose cross-track 0 and VTP (0, 0, 0) are no measurement); every value
    that does not exist (never captured, no steps) is None, never NaN: the summary is strict
    JSON."""
    rows = flight.rows
    ct = rows[:, COLUMNS.index("cross_track")]
    t = rows[:, 0]
    valid = flight.valid if len(flight.statuses) == len(rows) else np.ones(len(rows), bool)
    captured = np.flatnonzero((ct < capture_m) & valid)
    cap = int(captured[0]) if captured.size else None
    after = ct[cap:][valid[cap:]] if cap is not None else np.zeros(0)
    completed, flown, share = completion(flight, cap, end, quad, path, capture_m)
    counts = {name: flight.statuses.count(name) for name in STATUSES}
    invalid_errors: dict[str, int] = {}
    for status, error in zip(flight.statuses, flight.errors or ["?"] * len(flight.statuses)):
        if status == "INVALID_INPUT":
            invalid_errors[error] = invalid_errors.get(error, 0) + 1
    sim_time = float(t[-1] + flight.dt) if len(t) else 0.0
    rates = rows[:, COLUMNS.index("wx")] ** 2 + rows[:, COLUMNS.index("wy")] ** 2
    return {
        "control_period_s": flight.dt,
        "capture_threshold_m": capture_m,
        "cross_track_rms_m": _finite_or_none(np.sqrt(np.mean(after**2))) if after.size else None,
        "cross_track_max_m": _finite_or_none(np.max(after)) if after.size else None,
        "capture_time_s": float(t[cap]) if cap is not None else None,
        "path_completed": completed,
        "arc_flown_after_capture_m": flown,
        "arc_covered_fraction": share,
        "partial": flight.end_reason is not None,
        "end_reason": flight.end_reason,
        "invalid_steps": int(counts["INVALID_INPUT"]),
        "invalid_step_errors": invalid_errors,
        "thrust_limit_violations": int(thrust_viol),
        "rate_limit_violations": int(rate_viol),
        "solver_status_counts": counts,
        "solve_time_median_us": float(np.median(rows[:, -1])) if len(rows) else None,
        "body_rate_rms": _finite_or_none(np.sqrt(np.mean(rates))) if len(rows) else None,
        "nan_count": int(np.count_nonzero(~np.isfinite(rows[:, :-1]))),
        "steps": int(len(rows)),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "actuator_saturations": dict(quad.saturation_counts),
    }
