"""Yaw within its own limits, never at the cost of roll/pitch (docs/flight.md, "Yaw limits"),
in our simulator: the yaw-rate command w3, its ZYX kinematic term included, stays within
yaw_rate_max at every step and changes by at most yaw_accel_max dt per step during aggressive
manoeuvres; large yaw changes are turned, not stepped; YAW_LIMITED says when a limit acted;
bad yaw limits are named config errors (more in tests/test_bad_inputs.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim import scenarios as sc
from firmware_sim.closed_loop import COLUMNS, fly
from firmware_sim.quadrotor import Quadrotor
from quadmpc import Controller, Vehicle
from quadmpc.vehicle import YAW_ACCEL_DEFAULT, YAW_RATE_DEFAULT
from quadmpc.status import Health

PRECISIONS = ("float32", "float64")


def col(flight, name):
    return flight.rows[:, COLUMNS.index(name)]


def wrap(x):
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


def with_yaw(ctrl, yaw):
    """Every step of ``ctrl`` with the yaw override ``yaw``."""
    step = ctrl.step
    ctrl.step = lambda p, v, a, R, **kw: step(p, v, a, R, yaw=yaw, **kw)
    return ctrl


def check_yaw_limits(name, flight, vehicle, dt):
    w3 = col(flight, "wz")
    dw3 = np.abs(np.diff(np.concatenate([[0.0], w3])))       # from rest at the first step
    print(f"\n  {name}: |w3| max {np.abs(w3).max():.4f} (<= {vehicle.yaw_rate_max:.4f}), "
          f"|dw3| max {dw3.max():.4f} (<= {vehicle.yaw_accel_max * dt:.4f})", end="")
    assert np.abs(w3).max() <= vehicle.yaw_rate_max * (1 + 1e-6)
    assert dw3.max() <= vehicle.yaw_accel_max * dt * (1 + 1e-6)


def test_the_defaults_are_px4_auto_mode_limits():
    assert YAW_RATE_DEFAULT == pytest.approx(math.radians(45.0), rel=1e-15)
    assert YAW_ACCEL_DEFAULT == pytest.approx(math.radians(60.0), rel=1e-15)
    v = sc.report_vehicle()
    assert (v.yaw_rate_max, v.yaw_accel_max) == (YAW_RATE_DEFAULT, YAW_ACCEL_DEFAULT)
    slow = Vehicle(f_min=2.0, f_max=15.0, omega_max=0.5, v_max_xy=1.0, v_max_z=1.0)
    assert slow.yaw_rate_max == 0.5                          # never above omega_max
    ctrl = Controller(v, None)
    assert ctrl.config["yaw_rate_max"] == pytest.approx(YAW_RATE_DEFAULT, rel=1e-7)
    assert Controller(v, None, yaw_rate_max=0.3).config["yaw_rate_max"] == pytest.approx(0.3)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_a_5m_target_step_keeps_w3_within_its_limits(precision):
    """A 5 m diagonal, descending target step from rest at yaw 0.6: every w3 within the
    limits, the step settles (within 0.1 m by 6 s) as at yaw 0 (the heading gives way while
    the kinematic term of w3 is cut, and is back within 5 degrees once settled)."""
    vehicle = sc.report_vehicle()
    start = np.array([0.0, 0.0, 6.0])
    d = np.array([1.0, 1.0, -0.5]) / 1.5
    target = start + 5.0 * d
    ctrl = Controller(vehicle, None, precision=precision)
    plant = Quadrotor(sc.plant_params(vehicle), p0=tuple(start))
    plant.R = np.array([[math.cos(0.6), -math.sin(0.6), 0.0],
                        [math.sin(0.6), math.cos(0.6), 0.0], [0.0, 0.0, 1.0]])
    flight = fly(ctrl, plant, 8.0, target_fn=lambda t: target)
    check_yaw_limits("5 m step", flight, vehicle, ctrl.dt)
    t = col(flight, "t")
    err = np.linalg.norm(flight.rows[:, [COLUMNS.index(c) for c in "xyz"]] - target, axis=1)
    late = np.flatnonzero(err > 0.1)
    settle = t[late[-1] + 1] if late.size else 0.0
    yaw_err = np.degrees(np.abs(wrap(col(flight, "yaw") - 0.6)))
    print(f"\n  settled (0.1 m) at {settle:.2f} s; yaw error max {yaw_err.max():.2f} deg, "
          f"after settling {yaw_err[t >= settle].max():.2f} deg", end="")
    assert settle <= 6.0 and yaw_err[t >= settle].max() <= 5.0


def test_a_held_yaw_of_pi_on_the_circle_is_turned_within_the_limits():
    """The report's circle with a held yaw of pi from the first step (vehicle at yaw 0): the
    reference turns at the limits (YAW_LIMITED while it does), the yaw settles within 5
    degrees, and roll/pitch fly the same path as at yaw 0 (cross-track rms within 1 cm)."""
    vehicle = sc.report_vehicle()
    path, start = sc.report_path("circle")

    def flight(yaw):
        ctrl = with_yaw(Controller(vehicle, path, initial_position=start), yaw)
        return ctrl, fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=start), 30.0)

    _, base = flight(0.0)
    ctrl, turned = flight(math.pi)
    check_yaw_limits("held yaw pi", turned, vehicle, ctrl.dt)
    t = col(turned, "t")
    limited = (col(turned, "health").astype(int) & int(Health.YAW_LIMITED)) != 0
    turn = math.pi / vehicle.yaw_rate_max + vehicle.yaw_rate_max / vehicle.yaw_accel_max
    err = np.degrees(np.abs(wrap(col(turned, "yaw") - math.pi)))
    settled = t >= turn + 2.0
    d_ct = abs(np.sqrt(np.mean(col(base, "cross_track")[t >= 10.0] ** 2))
               - np.sqrt(np.mean(col(turned, "cross_track")[t >= 10.0] ** 2)))
    print(f"\n  YAW_LIMITED on {limited[t < turn].mean():.2f} of the turn, "
          f"{limited[settled].mean():.2f} after; yaw error after {turn + 2.0:.1f} s "
          f"{err[settled].max():.3f} deg; cross-track rms differs {d_ct:.4f} m", end="")
    assert limited[0] and limited[t < turn - 0.5].all() and not limited[settled].any()
    assert err[settled].max() <= 5.0 and d_ct <= 0.01


def test_path_yaw_on_a_tight_circle_stays_within_the_limits():
    """Path yaw on a 5 m circle at 2.7 m/s (the request turns at 0.54 rad/s, below 45 deg/s):
    w3 within the limits, and the yaw follows the request to 5 degrees once turned (the
    request's rate is fed forward)."""
    from quadmpc.paths import Circle

    vehicle = sc.report_vehicle()
    path, start = Circle((0.0, 0.0, 2.0), 5.0), (3.0, 0.0, 2.0)
    ctrl = Controller(vehicle, path, initial_position=start, L=3.0, yaw_mode="path")
    goals = []
    flight = fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=start), 30.0,
                 on_step=lambda *args: goals.append(ctrl.memory["yaw_goal"]))
    check_yaw_limits("path yaw, r = 5 circle", flight, vehicle, ctrl.dt)
    t = col(flight, "t")
    err = np.degrees(np.abs(wrap(col(flight, "yaw") - np.array(goals))))[t >= 15.0]
    print(f"\n  yaw against the request after 15 s: max {err.max():.2f} deg", end="")
    assert err.max() <= 5.0


def test_roll_pitch_are_never_scaled_for_yaw():
    """A yaw far off the request at an aggressive step: the same (thrust, w1, w2) as with the
    yaw already there (w3 alone pays), and w3 moves by at most yaw_accel_max dt."""
    vehicle = sc.report_vehicle()
    p, v, a = np.array([0.0, 0.0, 2.0]), np.zeros(3), np.zeros(3)
    target = np.array([5.0, 5.0, 0.0])
    calm, turning = Controller(vehicle, None), Controller(vehicle, None)
    c0 = calm.step(p, v, a, np.eye(3), target=target, yaw=0.0)
    c1 = turning.step(p, v, a, np.eye(3), target=target, yaw=math.pi - 0.1)
    assert c1.thrust == c0.thrust and np.array_equal(c1.body_rates[:2], c0.body_rates[:2])
    assert c1.health & Health.YAW_LIMITED
    assert abs(c1.body_rates[2]) <= vehicle.yaw_accel_max * calm.dt * (1 + 1e-6)


@pytest.mark.parametrize("option, value", [("yaw_rate_max", 1.0), ("yaw_accel_max", 10.0)])
def test_the_limits_are_options(option, value):
    """Controller(yaw_rate_max=..., yaw_accel_max=...) override the vehicle's: a 180 degree
    override step at hover never exceeds them."""
    vehicle = sc.report_vehicle()
    ctrl = with_yaw(Controller(vehicle, None, **{option: value}), math.pi - 1e-6)
    flight = fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=(0.0, 0.0, 2.0)), 6.0,
                 target_fn=lambda t: np.array([0.0, 0.0, 2.0]))
    rate = value if option == "yaw_rate_max" else vehicle.yaw_rate_max
    accel = value if option == "yaw_accel_max" else vehicle.yaw_accel_max
    w3 = col(flight, "wz")
    assert np.abs(w3).max() <= rate * (1 + 1e-6)
    assert np.abs(np.diff(w3)).max() <= accel * ctrl.dt * (1 + 1e-6)
    assert np.abs(w3).max() >= 0.9 * rate                     # and reaches them
