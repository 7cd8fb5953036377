"""A glitched position sample cannot skip part of the path (docs/guidance.md, rule 1: the
jump guard).

On a hairpin polyline (two 40 m legs 15 m apart), one position sample jumps 15 m onto the
other leg. Without a guard, progress would follow it for good and the turn never be flown:
the guidance holds progress for that sample (vtp.jump = REFUSED), and a displacement
that persists is accepted one sample later (ACCEPTED). Checked on the C guidance directly
(both precisions) and in the closed loop with the Controller and the simulated plant.
"""
from __future__ import annotations

import numpy as np
import pytest

from quadmpc import Controller, Health
from quadmpc import paths as qp

from firmware_sim.closed_loop import fly
from firmware_sim.quadrotor import Quadrotor
from firmware_sim.scenarios import plant_params, report_vehicle

from test_guidance_sizes import CGuidance

NONE, REFUSED, ACCEPTED = 0, 1, 2
HAIRPIN = qp.Polyline([(0.0, 0.0, 2.0), (40.0, 0.0, 2.0), (40.0, 15.0, 2.0), (0.0, 15.0, 2.0)])
L = 3.0


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_single_glitch_is_refused_and_progress_held(precision):
    c = CGuidance(HAIRPIN, precision)
    assert c.init((5.0, 0.5, 2.0)) == 0
    prog = []
    for x in np.arange(5.0, 37.0, 0.5):
        rc, _, p, _, jump = c.update((x, 0.5, 2.0), L)
        assert rc == 0 and jump == NONE
        prog.append(p)
    before = prog[-1]
    # the glitch: onto the other leg near the turn, inside the projection window (before
    # the guard, progress went to ~58 m and the turn was skipped)
    rc, vtp, p, mode, jump = c.update((37.0, 15.5, 2.0), L)
    assert rc == 0 and jump == REFUSED
    assert p == before                                          # progress held
    rc, _, p, _, jump = c.update((37.0, 0.5, 2.0), L)          # back on the first leg
    assert rc == 0 and jump == NONE
    assert before <= p <= before + 1.0
    assert p < 40.0                            # the rest of the first leg and the turn ahead


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_persistent_displacement_is_accepted_one_sample_later(precision):
    c = CGuidance(HAIRPIN, precision)
    assert c.init((5.0, 0.5, 2.0)) == 0
    for x in np.arange(5.0, 37.0, 0.5):
        c.update((x, 0.5, 2.0), L)
    _, _, held, _, j1 = c.update((37.0, 15.5, 2.0), L)
    _, _, p2, _, j2 = c.update((37.0, 15.5, 2.0), L)
    assert (j1, j2) == (REFUSED, ACCEPTED)
    assert p2 >= held + 2 * L                    # toward the second leg, a window (3 L) per call


def test_continuous_flight_around_the_hairpin_raises_no_jump():
    c = CGuidance(HAIRPIN, "float64")
    pts = HAIRPIN.sample(400)
    assert c.init(pts[0]) == 0
    jumps = [c.update(p + np.array([0.0, 0.3, 0.0]), L)[4] for p in pts]
    assert all(j == NONE for j in jumps)


class GlitchedPlant(Quadrotor):
    """The simulated quadrotor whose position estimate jumps by ``offset`` at step ``at``."""

    def __init__(self, *args, at: int, offset, **kwargs):
        super().__init__(*args, **kwargs)
        self.k, self.at, self.offset = 0, at, np.asarray(offset, float)

    def measured_state(self):
        p, v, a = super().measured_state()
        if self.k == self.at:
            p = p + self.offset
        self.k += 1
        return p, v, a


def _fly(at: int, precision="float32"):
    vehicle = report_vehicle()
    start = (2.0, 1.0, 2.0)
    ctrl = Controller(vehicle, HAIRPIN, L=L, precision=precision, initial_position=start)
    quad = GlitchedPlant(plant_params(vehicle), p0=start, at=at, offset=(0.0, 15.0, 0.0))
    return fly(ctrl, quad, 60.0)


@pytest.fixture(scope="module")
def flights():
    clean = _fly(-1)
    at = int(np.argmax(clean.rows[:, 1] > 36.0))      # near the turn, on the first leg
    return clean, _fly(at), at


def test_glitched_flight_still_flies_the_turn(flights):
    clean, glitched, k = flights
    prog = np.asarray(glitched.progress)
    assert prog[k] - prog[k - 1] < 1.0, "the glitch moved progress"
    assert prog[k] < 40.0
    for corner in ((40.0, 0.0), (40.0, 15.0)):
        d_clean = np.min(np.linalg.norm(clean.rows[:, 1:3] - corner, axis=1))
        d_glitch = np.min(np.linalg.norm(glitched.rows[:, 1:3] - corner, axis=1))
        assert d_glitch < d_clean + 0.5, (corner, d_glitch, d_clean)
    assert glitched.summary["path_completed"] and clean.summary["path_completed"]
    assert glitched.summary["partial"] is False


def _to_the_turn(ctrl):
    I = np.eye(3)
    for x in np.arange(5.0, 37.0, 0.25):
        ctrl.step((x, 0.5, 2.0), (3.0, 0.0, 0.0), (0, 0, 0), I)


def test_glitch_accepted_jumps_raise_the_health_flag():
    """An accepted jump (two samples agree) advances progress by more than the vehicle moved
    plus L: the flight step's PROGRESS_JUMP check flags it."""
    ctrl = Controller(report_vehicle(), HAIRPIN, L=L, initial_position=(5.0, 0.5, 2.0))
    _to_the_turn(ctrl)
    flags = [ctrl.step((37.0, 15.5, 2.0), (0, 0, 0), (0, 0, 0), np.eye(3)).health
             for _ in range(8)]
    assert any(f & Health.PROGRESS_JUMP for f in flags), flags


def test_refused_glitch_raises_the_health_flag():
    """A refused jump holds progress, and the flight step still reports it (vtp.jump)."""
    ctrl = Controller(report_vehicle(), HAIRPIN, L=L, initial_position=(5.0, 0.5, 2.0))
    _to_the_turn(ctrl)
    before = ctrl.step((37.0, 0.5, 2.0), (3.0, 0.0, 0.0), (0, 0, 0), np.eye(3)).progress
    cmd = ctrl.step((37.0, 15.5, 2.0), (3.0, 0.0, 0.0), (0, 0, 0), np.eye(3))
    assert cmd.progress == before             # refused: held
    assert cmd.health & Health.PROGRESS_JUMP
