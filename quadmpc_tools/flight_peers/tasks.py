"""The cases both controllers fly: RotorPy's own trajectories (flat outputs x, x_dot, x_ddot,
yaw), each flown from rest at its start or, for a moving reference, handed over at the
reference's own velocity.

quadmpc flies every case in target mode with the reference's velocity and acceleration as
feed-forward; SE3Control gets the same flat output."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CENTER = np.array([0.0, 0.0, 5.0])       # RotorPy has no ground: the altitude is arbitrary
#: a diagonal, descending step direction (every axis moves, z downward: the hardest case)
STEP_DIRECTION = np.array([1.0, 1.0, -1.0]) / math.sqrt(3.0)
HELD_YAW = 0.6                           # rad, held from a start at yaw 0


@dataclass(frozen=True)
class Task:
    name: str
    kind: str                  # "hover", "track" (moving reference) or "step"
    duration: float            # s
    reference: tuple           # (factory name, kwargs): built in the worker (MinSnap solves a QP)
    window: float = 2.0        # s: errors are taken from here on (after the hand-over)
    yaw: float | None = None   # held yaw, rad (None: the reference's yaw, 0 for all of these)
    wind: tuple = (0.0, 0.0, 0.0)    # m/s, constant, world frame
    mass_scale: float = 1.0    # true mass / the mass both controllers are given
    accel_noise: float = 0.0   # multiple of RotorPy's default accelerometer noise (0: exact)
    step: float = 0.0          # m, target steps: distance from the start to the target
    notes: str = ""

    def trajectory(self):
        """A new RotorPy trajectory object (``update(t)`` -> flat output)."""
        return build(*self.reference)

    def start(self, trajectory) -> tuple[np.ndarray, np.ndarray]:
        """Initial position and velocity of the vehicle (level, body rates 0)."""
        if self.kind == "step":
            return CENTER - self.step * STEP_DIRECTION, np.zeros(3)
        flat = trajectory.update(0.0)
        return np.array(flat["x"], float), np.array(flat["x_dot"], float)


def build(factory: str, kwargs: dict):
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.trajectories.hover_traj import HoverTraj
    from rotorpy.trajectories.lissajous_traj import TwoDLissajous
    from rotorpy.trajectories.minsnap import MinSnap

    if factory == "hover":
        return HoverTraj(x0=CENTER.copy())
    if factory == "circle":
        r, f = kwargs["radius"], kwargs["freq"]
        return ThreeDCircularTraj(center=CENTER.copy(), radius=np.array([r, r, 0.0]),
                                  freq=np.array([f, f, 0.0]))
    if factory == "lissajous":
        return TwoDLissajous(height=CENTER[2], **kwargs)
    if factory == "minsnap":
        points = CENTER + np.array(kwargs["points"], float)
        return MinSnap(points, v_avg=kwargs["v_avg"], verbose=False)
    raise ValueError(f"unknown reference {factory!r}")


HOVER = ("hover", {})
_CIRCLE_2 = ("circle", {"radius": 2.0, "freq": 0.2})       # 2.5 m/s, 3.2 m/s^2
_CIRCLE_5 = ("circle", {"radius": 5.0, "freq": 0.08})      # 2.5 m/s, 1.3 m/s^2
# figure-eight: x = 4 sin(0.5 t), y = 2 sin(t): peak 2 m/s per axis, 2 m/s^2 in y
_EIGHT = ("lissajous", {"A": 4.0, "B": 2.0, "a": 0.5, "b": 1.0})
# a closed 3-D loop of waypoints, RotorPy's minimum-snap time allocation at 1.5 m/s average
_WAYPOINTS = ("minsnap", {"points": [[0, 0, 0], [4, 0, 1], [4, 4, 0], [0, 4, -1], [-2, 2, 0],
                                     [0, 0, 0]], "v_avg": 1.5})

TASKS = (
    Task("hover-accel-noise-1x", "hover", 8.0, HOVER, accel_noise=1.0,
         notes="SE3 reads no accelerometer"),
    Task("hover-accel-noise-10x", "hover", 8.0, HOVER, accel_noise=10.0,
         notes="SE3 reads no accelerometer"),
    Task("hover-wind-3", "hover", 8.0, HOVER, window=4.0, wind=(3.0, 0.0, 0.0)),
    Task("hover-mass+30%", "hover", 8.0, HOVER, window=4.0, mass_scale=1.3),
    Task("circle-r2", "track", 12.0, _CIRCLE_2),
    Task("circle-r5", "track", 12.0, _CIRCLE_5),
    Task("figure-eight", "track", 13.0, _EIGHT),
    Task("minsnap-waypoints", "track", 14.0, _WAYPOINTS),
    Task("circle-r5-yaw-0.6", "track", 12.0, _CIRCLE_5, yaw=HELD_YAW),
    Task("step-2m", "step", 6.0, HOVER, step=2.0),
    Task("step-5m", "step", 8.0, HOVER, step=5.0),
    Task("step-10m", "step", 10.0, HOVER, step=10.0),
)
TASK_NAMES = tuple(t.name for t in TASKS)

#: --quick: two short cases on the Hummingbird (the test's)
QUICK = (
    Task("hover-wind-3", "hover", 4.0, HOVER, window=2.5, wind=(3.0, 0.0, 0.0)),
    Task("step-2m", "step", 5.0, HOVER, step=2.0),
)
QUICK_AIRFRAMES = ("hummingbird",)


def describe(reference: tuple) -> str:
    factory, kw = reference
    if factory == "hover":
        return f"HoverTraj at {CENTER.tolist()}"
    if factory == "circle":
        v = 2 * math.pi * kw["radius"] * kw["freq"]
        return f"ThreeDCircularTraj r {kw['radius']:g} m, {kw['freq']:g} Hz ({v:.2g} m/s)"
    if factory == "lissajous":
        return (f"TwoDLissajous x {kw['A']:g} sin({kw['a']:g} t), "
                f"y {kw['B']:g} sin({kw['b']:g} t)")
    return (f"MinSnap through {len(kw['points'])} waypoints (a closed 3-D loop), "
            f"v_avg {kw['v_avg']:g} m/s")


def by_name(name: str, quick: bool = False) -> Task:
    return next(t for t in (QUICK if quick else TASKS) if t.name == name)
