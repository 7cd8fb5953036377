"""The closed loop against a rate loop that saturates as real rotors do (firmware_sim's
plant with ``rate_accel_max`` / ``yaw_accel_max``: the angular acceleration the rotors can give
shrinks as the collective nears either thrust limit), at the edge of the envelope: target steps
of 2 to 10 m, a held yaw of pi on weak yaw authority, the figure-eight in path mode.

The plant is a 4 g airframe (rotors' collective 1..40 m/s^2) with a 30 ms rate loop and
30 rad/s^2 of roll/pitch acceleration at mid-range collective (14 at hover, 12 at the
controller's f_max): a weak rate loop. The controller gets spec-like limits (f_max 0.8 of the
rotors', omega_max 20 rad/s, which the rate loop cannot follow step to step). docs/flight.md,
"6.10 A rate loop that saturates" gives the boundary below which the loop no longer degrades gracefully.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.closed_loop import COLUMNS, fly
from firmware_sim.quadrotor import Quadrotor, QuadrotorParams
from quadmpc import Controller, Vehicle
from quadmpc.paths import Polyline

ROTORS = dict(f_min=1.0, f_max=40.0, omega_max=30.0, g=9.81)
RATE_TAU, RATE_ACCEL, YAW_ACCEL = 0.030, 30.0, 6.0
START = np.array([0.0, 0.0, 12.0])
_DIAGONAL_DOWN = np.array([1.0, 1.0, -0.8]) / np.linalg.norm([1.0, 1.0, -0.8])


def col(flight, name):
    return flight.rows[:, COLUMNS.index(name)]


def positions(flight):
    return np.c_[col(flight, "x"), col(flight, "y"), col(flight, "z")]


def vehicle(v_max_xy: float = 3.0) -> Vehicle:
    return Vehicle(f_min=5.0, f_max=32.0, omega_max=20.0, g=ROTORS["g"], v_max_xy=v_max_xy,
                   v_max_z=2.0)


def plant(p0, yaw_accel: float = YAW_ACCEL, v0=(0.0, 0.0, 0.0)) -> Quadrotor:
    q = Quadrotor(QuadrotorParams(**ROTORS, rate_lag_tau=RATE_TAU, rate_accel_max=RATE_ACCEL,
                                  yaw_accel_max=yaw_accel), p0=p0)
    q.v = np.array(v0, float)
    return q


def held_yaw(ctrl: Controller, yaw: float) -> Controller:
    step = ctrl.step
    ctrl.step = lambda p, v, a, R, **kw: step(p, v, a, R, yaw=yaw, **kw)
    return ctrl


def test_the_plant_bounds_the_angular_acceleration_by_the_collectives_headroom():
    """The model itself: a 10 rad/s roll-rate step reaches at most alpha h(f) t, with
    h(f) = min(f - f_min, f_max - f) / ((f_max - f_min) / 2): at mid-range collective the
    full 30 rad/s^2, at f = 36 m/s^2 (4 m/s^2 from the top) 30 * 4 / 19.5."""
    for f, head in ((20.5, 1.0), (36.0, 4.0 / 19.5)):
        q = Quadrotor(QuadrotorParams(**ROTORS, rate_lag_tau=RATE_TAU,
                                      rate_accel_max=RATE_ACCEL), p0=(0.0, 0.0, 100.0))
        q.step(f, (10.0, 0.0, 0.0), 0.04)
        assert q.omega[0] == pytest.approx(RATE_ACCEL * head * 0.04, rel=1e-9)
    with pytest.raises(ValueError, match="rate_lag_tau"):
        QuadrotorParams(**ROTORS, rate_accel_max=RATE_ACCEL)


STEPS = [(2.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)), (5.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)),
         (10.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)), ((0.0, 0.0, 10.0), (0.0, 0.0, 0.0)),
         ((0.0, 0.0, -10.0), (0.0, 0.0, 0.0)), (5.0 * _DIAGONAL_DOWN, (3.0, 0.0, 0.0)),
         ((-10.0, 0.0, 0.0), (3.0, 0.0, 0.0))]


@pytest.mark.parametrize("step, v0", STEPS,
                         ids=[f"{np.linalg.norm(s):g}m-{'x'.join(f'{c:.3g}' for c in s)}"
                              f"-from-{np.linalg.norm(v):g}mps" for s, v in STEPS])
def test_target_steps_settle_on_a_saturating_rate_loop(step, v0):
    """Within 0.1 m of the target by 4 / 6 / 9 s (2 / 5 / 10 m), overshoot <= 10 % of the
    step, and still there at the end (no limit cycle): the rate loop lags the commands and
    tracking-failure detection backs the jerk box off where it falls behind."""
    step = np.asarray(step, float)
    size = float(np.linalg.norm(step))
    target = START + step
    ctrl = Controller(vehicle(), None)
    flight = fly(ctrl, plant(START, v0=v0), 10.0, target_fn=lambda t: target)
    p = positions(flight)
    err = np.linalg.norm(p - target, axis=1)
    out = np.flatnonzero(err > 0.1)
    settle = float(col(flight, "t")[out[-1]] + ctrl.dt) if out.size else 0.0
    along = (p - START) @ (step / size)
    print(f"\n  {size:g} m step from {np.linalg.norm(v0):g} m/s: settle {settle:.2f} s, "
          f"overshoot {max(0.0, along.max() - size) / size:.4f}, final error {err[-1]:.2e} m")
    assert settle <= {2: 4.0, 5: 6.0, 10: 9.0}[round(size)]
    assert max(0.0, float(along.max()) - size) <= 0.10 * size
    assert err[-1] <= 0.1


@pytest.mark.parametrize("yaw_accel", [6.0, 2.0])
def test_held_yaw_pi_at_hover_on_weak_yaw_authority(yaw_accel):
    """A held yaw of pi from yaw 0 at hover, the plant's yaw acceleration 6 or 2 rad/s^2 at
    mid collective (a weak-yaw airframe: 2.7 / 0.9 at hover): the yaw is within 5 degrees of
    pi by 6 s, w3 stays within yaw_rate_max, and the position holds to 1 mm (the yaw limits
    keep the heading change from disturbing roll and pitch)."""
    ctrl = held_yaw(Controller(vehicle(), None), math.pi)
    hover = np.array([0.0, 0.0, 5.0])
    flight = fly(ctrl, plant(hover, yaw_accel=yaw_accel), 8.0, target_fn=lambda t: hover)
    err = np.degrees(np.abs((col(flight, "yaw") - math.pi + math.pi) % (2 * math.pi) - math.pi))
    late = np.flatnonzero(err > 5.0)
    settle = float(col(flight, "t")[late[-1]] + ctrl.dt) if late.size else 0.0
    print(f"\n  yaw pi, yaw accel {yaw_accel:g} rad/s^2: within 5 deg by {settle:.2f} s")
    assert settle <= 6.0
    assert np.abs(col(flight, "wz")).max() <= ctrl.vehicle.yaw_rate_max * (1 + 1e-6)
    assert np.linalg.norm(positions(flight) - hover, axis=1).max() <= 1e-3


def test_figure_eight_in_path_mode_on_a_saturating_rate_loop():
    """The RotorPy figure-eight (tightest radius 0.7 m, cruise 4 m/s, L 2.5 m, corner
    tolerance 0.5 m) on the saturating rate loop: cross-track rms <= 0.3 m and max <= 0.8 m
    over 12 s, never RECOVERING, more than a lap."""
    from quadmpc.status import Health
    t = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    path = Polyline(np.c_[3.0 * np.sin(t), 0.725 * np.sin(2 * t), np.full(400, 2.0)],
                    closed=True, corner_tolerance=0.5)
    ctrl = Controller(vehicle(v_max_xy=4.7), path, L=2.5, cruise_speed=4.0,
                      initial_position=path.points[0])
    flight = fly(ctrl, plant(path.points[0]), 12.0, stop_at_end=False)
    ct = col(flight, "cross_track")
    print(f"\n  figure-eight: cross-track rms {np.sqrt(np.mean(ct ** 2)):.4f} m, "
          f"max {ct.max():.4f} m")
    assert float(np.sqrt(np.mean(ct ** 2))) <= 0.3 and float(ct.max()) <= 0.8
    assert not np.any(col(flight, "health").astype(int) & int(Health.RECOVERING))
    assert flight.progress[-1] >= path.length
