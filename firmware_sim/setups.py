"""The flights of docs/flight.md §6, set up once: tests/test_flight_loop.py asserts their bounds
and ``python -m quadmpc_tools.flight_figures`` writes their figures
(docs/measured/flight_figures.md), from the same setups.

A setup returns the ``Flight`` (firmware_sim.closed_loop); the readers below take a column
of it, after a time, and the figures the tables quote (body-rate rms, yaw error)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from quadmpc.controller import Controller

from . import scenarios as sc
from .closed_loop import COLUMNS, Flight, fly
from .quadrotor import Quadrotor

#: the fixed target of the hover flights, m
TARGET = np.array([0.0, 0.0, 2.0])
#: g / f_max of the report's airframe (the smallest thrust scale that can hover is 1 / this)
G_OVER_FMAX = 9.81 / 20.0


# ------------------------------------------------------------------ readers
def col(flight: Flight, name: str) -> np.ndarray:
    return flight.rows[:, COLUMNS.index(name)]


def after(flight: Flight, t0: float, name: str) -> np.ndarray:
    return col(flight, name)[col(flight, "t") >= t0]


def rates_rms(flight: Flight, t0: float) -> float:
    """rms of the roll/pitch body rates (wx, wy) over t >= t0, rad/s."""
    m = col(flight, "t") >= t0
    return float(np.sqrt(np.mean(col(flight, "wx")[m] ** 2 + col(flight, "wy")[m] ** 2)))


def wrap(x):
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


def yaw_error(flight: Flight, reference) -> np.ndarray:
    """|yaw - reference| of every step, degrees, wrapped."""
    return np.degrees(np.abs(wrap(col(flight, "yaw") - reference)))


def yaw_rotation(yaw: float) -> np.ndarray:
    """The attitude at ``yaw`` (level)."""
    return np.array([[math.cos(yaw), -math.sin(yaw), 0.0],
                     [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])


# ------------------------------------------------------------------ setups
def with_yaw(ctrl: Controller, yaw) -> Controller:
    """Every step of ``ctrl`` with the yaw override ``yaw`` (a number, or a function of the
    step's keywords returning one or None)."""
    step = ctrl.step
    pick = yaw if callable(yaw) else (lambda kw: yaw)
    ctrl.step = lambda p, v, a, R, **kw: step(p, v, a, R, yaw=pick(kw), **kw)
    return ctrl


def hover(instance=None, precision="float32", start=(0.0, 0.0, 1.5), duration=30.0,
          vehicle=None, mismatch=None, on_step=None, noise=None, **options) -> Flight:
    """Target mode at TARGET from ``start`` (default 0.5 m below it) on the report's
    airframe, the plant with its ``mismatch`` keywords (thrust_scale, rate_lag_tau, ...)."""
    vehicle = vehicle or sc.report_vehicle()
    ctrl = Controller(vehicle, None, precision=precision, instance=instance, **options)
    plant = Quadrotor(sc.plant_params(vehicle, **(mismatch or {})), p0=start, noise=noise)
    return fly(ctrl, plant, duration, target_fn=lambda t: TARGET, on_step=on_step)


def loss_flight(noise=None, **options) -> Flight:
    """2 s at 60 % thrust from t = 4 s, hovering at the target."""
    def on_step(info):
        scale = 0.6 if 4.0 <= info.t + info.plant.params.sim_dt < 6.0 else 1.0
        info.plant.params = dataclasses.replace(info.plant.params, thrust_scale=scale)
    return hover(start=tuple(TARGET), duration=14.0, on_step=on_step, noise=noise, **options)


def chase(target_fn, duration=20.0) -> Flight:
    """The report's airframe chasing ``target_fn`` from (0, 0, 2), with estimate noise
    (seed 2)."""
    vehicle = sc.report_vehicle()
    ctrl = Controller(vehicle, None)
    return fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=(0.0, 0.0, 2.0),
                               noise=sc.estimate_noise(2)), duration, target_fn=target_fn)
