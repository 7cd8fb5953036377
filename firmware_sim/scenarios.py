"""Scenario data of the simulator: the report's airframe, its paths with their start points,
the moving target, and the state-estimate noise `quadmpc sim` flies with.

These are data, not code of the CLI: the tools, the benchmark's recorded flights, the SIL
recorder and the tests all fly the same scenarios from here."""
from __future__ import annotations

import numpy as np

from quadmpc import paths
from quadmpc.vehicle import Vehicle

from .quadrotor import QuadrotorParams, SensorNoise

#: kinds of the report's experiments (its Figs. 3-7)
REPORT_PATHS = ("line", "circle", "sine")
REPORT_RADIUS = 50.0        # m, the report's circle
REPORT_ALTITUDE = 2.0       # m
#: estimate noise of `quadmpc sim` and the experiments: position m, velocity m/s, acc m/s^2
NOISE_STD = (0.01, 0.02, 0.05)


def report_vehicle() -> Vehicle:
    """The simulation's default airframe: agile enough that the 0.4 s horizon can brake
    (j_max = 63.6 m/s^3 from omega_max = 20 rad/s at f_min = 5 m/s^2); see docs/numerics.md,
    "Finding: short horizon, slow jerk"."""
    return airframe("report")[0]


def report_path(kind: str, radius: float = REPORT_RADIUS, altitude: float = REPORT_ALTITUDE):
    """(path, start) of one of the report's experiments; each starts 3-5 m off the path."""
    if kind == "line":
        return paths.Line((0.0, 0.0, altitude), (1.0, 0.0, 0.0), 60.0), (0.0, 3.0, altitude)
    if kind == "circle":
        return paths.Circle((0.0, 0.0, altitude), radius), (radius - 5.0, 0.0, altitude)
    if kind == "sine":
        return (paths.Sine((0.0, 0.0, altitude), (1.0, 0.0, 0.0), 5.0, 40.0, 120.0),
                (0.0, -3.0, altitude))
    raise ValueError(f"report path kind must be one of {REPORT_PATHS}, got {kind!r}")


def waypoint_start(poly: paths.Polyline) -> tuple[float, float, float]:
    """Start of a waypoint flight: 2 m to the side of the first point."""
    return tuple(float(x) for x in np.asarray(poly.point_at(0.0)) + np.array([0.0, 2.0, 0.0]))


def moving_target(t: float) -> np.ndarray:
    """A target circling at 2 m/s (radius 10 m) while climbing 0.1 m/s."""
    return np.array([10.0 * np.cos(0.2 * t), 10.0 * np.sin(0.2 * t), 2.0 + 0.1 * t])


def moving_target_state(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """moving_target(t) with its velocity and acceleration (the feed-forward)."""
    w = 0.2
    v = np.array([-10.0 * w * np.sin(w * t), 10.0 * w * np.cos(w * t), 0.1])
    a = np.array([-10.0 * w * w * np.cos(w * t), -10.0 * w * w * np.sin(w * t), 0.0])
    return moving_target(t), v, a


def estimate_noise(seed: int = 0, scale: float = 1.0) -> SensorNoise:
    p, v, a = (scale * s for s in NOISE_STD)
    return SensorNoise(pos_std=p, vel_std=v, acc_std=a, seed=seed)


#: Airframes the closed loop is tested and campaigned on: the controller's Vehicle (its own
#: limits) and the plant's mismatch (rate-loop lag tau, s; drag, 1/s). "crazyflie": a 30 g
#: micro quad with slow motors (a ~70 ms rate response) and 1.6 g of thrust; "slow": a heavy
#: camera carrier (1.4 g, 4 rad/s, 50 ms); "agile": a racing-class frame (3 g, 30 rad/s).
AIRFRAMES = {
    "report": (dict(f_min=5.0, f_max=20.0, omega_max=20.0, v_max_xy=3.0, v_max_z=2.0),
               dict()),
    "agile": (dict(f_min=2.0, f_max=29.4, omega_max=30.0, v_max_xy=6.0, v_max_z=3.0),
              dict(rate_lag_tau=0.015, drag_coeff=0.1)),
    "crazyflie": (dict(f_min=4.0, f_max=15.7, omega_max=10.0, v_max_xy=1.5, v_max_z=1.0),
                  dict(rate_lag_tau=0.07, drag_coeff=0.3)),
    "slow": (dict(f_min=3.0, f_max=13.7, omega_max=4.0, v_max_xy=2.0, v_max_z=1.0),
             dict(rate_lag_tau=0.05, drag_coeff=0.2)),
}


def airframe(name: str) -> tuple[Vehicle, dict]:
    """(the controller's Vehicle, the plant's mismatch keywords) of an airframe."""
    if name not in AIRFRAMES:
        raise ValueError(f"airframe must be one of {sorted(AIRFRAMES)}, got {name!r}")
    limits, mismatch = AIRFRAMES[name]
    return Vehicle(**limits), dict(mismatch)


def plant_params(vehicle: Vehicle, **mismatch) -> QuadrotorParams:
    """Plant limits of the vehicle, plus model mismatch (thrust_scale, rate_lag_tau, ...)."""
    return QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                           omega_max=vehicle.omega_max, g=vehicle.g, **mismatch)
