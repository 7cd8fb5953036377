"""The resolvable range of each precision (for huge violations a float32 relaxed answer can
brake away from the box; csrc/src/qmpc_x_axis.c resolvable(), codegen/ctext.py
resolvable_range).

A solve in d-coordinates carries the offsets (target distance, state outside its box) in
every bound; when they dwarf what the jerk box moves in one horizon, rounding decides the
answer. Each instance accepts offsets up to ``resolvable_range_per_j_max`` (model.json) times
j_max, per kind, and refuses larger ones with INVALID_INPUT (as it refuses inputs that
overflow). The test holds both sides of that boundary, for both packaged costs:

* the extreme cases: p0 1e6 m outside the box and v0 = 1e8 m/s. float64 brakes toward the
  box; float32 refuses (zero jerk), never a jerk that points away;
* just inside the boundary (0.95 x range) float32 agrees with float64 on the status and on
  the applied jerk to 0.25 j_max (the calibration sweep found <= 0.16), and brakes the same
  way; just outside (1.05 x) it refuses while float64 still solves;
* below the boundary, on a sweep of magnitudes, float32 never brakes the other way.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from quadmpc import AxisLimits, AxisMPC, Status

COSTS = ("report", "smooth")
KINDS = ("target", "position", "velocity", "acceleration")
J0_TOL = 0.25          # |jerk[0] f32 - f64| / j_max inside the range


def per_j_max(mpc: AxisMPC) -> dict:
    name = mpc.instance.prefix(mpc.precision)[:-1]
    return mpc.instance.drop.meta["instances"][name]["resolvable_range_per_j_max"]


def problem(kind: str, offset: float, rng: np.random.Generator):
    """A problem whose only large quantity is `offset` of `kind` (sign drawn), with a box
    drawn like the agreement tests' (quadmpc_tools/reference.py)."""
    v_max, a_max, a_min = rng.uniform(1, 6), rng.uniform(2, 9), -rng.uniform(2, 9)
    j_max = rng.uniform(5, 80)
    boxed = kind == "position" or rng.random() < 0.5
    p_min, p_max = (-rng.uniform(2, 20), rng.uniform(2, 20)) if boxed else (-math.inf, math.inf)
    sign = rng.choice([-1.0, 1.0])
    p0, v0, a0, target = 0.0, rng.uniform(-0.5, 0.5) * v_max, 0.0, rng.uniform(-1, 1)
    if kind == "target":
        target = sign * offset
    elif kind == "position":
        p0, target = (p_max + offset if sign > 0 else p_min - offset), 0.0
    elif kind == "velocity":
        v0 = sign * (v_max + offset)
    else:
        a0 = a_max + offset if sign > 0 else a_min - offset
    return (p0, v0, a0, target), AxisLimits(p_min, p_max, v_max, a_min, a_max, j_max), sign


def toward(kind: str, sign: float) -> float:
    """The sign of jerk[0] that reduces the offset (a far target: move toward it)."""
    return sign if kind == "target" else -sign


@pytest.mark.parametrize("cost", COSTS)
def test_extreme_cases_never_brake_away_from_the_box(cost):
    lim = AxisLimits(-10, 10, 3, -5, 5, 60)
    for state, away in (((1e6, 0, 0), +1), ((-1e6, 0, 0), -1), ((0, 1e8, 0), +1),
                        ((0, -1e8, 0), -1)):
        s64 = AxisMPC("float64", cost).solve(*state, 0.0, lim)
        s32 = AxisMPC("float32", cost).solve(*state, 0.0, lim)
        assert s64.status == Status.INFEASIBLE and s64.jerk[0] * away < -0.9 * 60, (state, s64)
        assert s32.status == Status.INVALID_INPUT and np.all(s32.jerk == 0), (state, s32)


@pytest.mark.parametrize("cost", COSTS)
@pytest.mark.parametrize("kind", KINDS)
def test_float32_at_the_boundary(cost, kind):
    m32, m64 = AxisMPC("float32", cost), AxisMPC("float64", cost)
    per_j = per_j_max(m32)[kind]
    assert per_j_max(m64)[kind] > 1e8 * per_j          # float64 resolves 2^29 times more
    rng = np.random.default_rng([20261216, KINDS.index(kind), COSTS.index(cost)])
    worst = 0.0
    for _ in range(60):
        seed = rng.integers(2**32)
        for frac, inside in ((0.95, True), (1.05, False)):
            # the same problem (same seed), its offset a fraction of the range at its j_max
            _, lim, _ = problem(kind, 0.0, np.random.default_rng(seed))
            state, lim, sign = problem(kind, frac * per_j * lim.j_max,
                                       np.random.default_rng(seed))
            s64 = m64.solve(*state[:3], state[3], lim)
            s32 = m32.solve(*state[:3], state[3], lim)
            assert s64.status != Status.INVALID_INPUT
            if not inside:
                assert s32.status == Status.INVALID_INPUT and np.all(s32.jerk == 0)
                continue
            assert s32.status == s64.status, (kind, state, lim, s64, s32)
            err = abs(s32.jerk[0] - s64.jerk[0]) / lim.j_max
            worst = max(worst, err)
            assert err <= J0_TOL, (kind, state, lim, s64.jerk, s32.jerk)
            if abs(s64.jerk[0]) >= J0_TOL * lim.j_max:
                assert np.sign(s32.jerk[0]) == np.sign(s64.jerk[0])
            if kind != "target" and abs(s64.jerk[0]) > 0.9 * lim.j_max:
                assert np.sign(s64.jerk[0]) == toward(kind, sign)
    print(f"{cost} {kind}: worst |jerk[0] f32 - f64| / j_max at 0.95 x range: {worst:.3f}")


@pytest.mark.parametrize("cost", COSTS)
@pytest.mark.parametrize("kind", KINDS)
def test_float32_never_brakes_the_other_way_below_the_boundary(cost, kind):
    m32, m64 = AxisMPC("float32", cost), AxisMPC("float64", cost)
    per_j = per_j_max(m32)[kind]
    rng = np.random.default_rng([7, KINDS.index(kind), COSTS.index(cost)])
    for _ in range(25):
        seed = rng.integers(2**32)
        _, lim, _ = problem(kind, 0.0, np.random.default_rng(seed))
        for frac in np.geomspace(1e-4, 0.99, 12):
            state, lim, _ = problem(kind, frac * per_j * lim.j_max, np.random.default_rng(seed))
            s64 = m64.solve(*state[:3], state[3], lim)
            s32 = m32.solve(*state[:3], state[3], lim)
            assert s32.status == s64.status != Status.INVALID_INPUT, (state, lim, s64, s32)
            if abs(s64.jerk[0]) >= J0_TOL * lim.j_max:
                assert np.sign(s32.jerk[0]) == np.sign(s64.jerk[0]), (state, lim, s64, s32)
