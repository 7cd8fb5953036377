"""The flight step's attitude rule: R must be a rotation (docs/flight.md, "Interface").

Rule: max |R^T R - I| <= the attitude tolerance (``qmpc_<p>_attitude_tolerance``, 1e-3 in both
precisions) and det(R) > 0; else the C step refuses with QMPC_ERR_ATTITUDE, writes the safe
command and nothing else, and ``Controller.step`` raises an ArgumentError naming ``R``. The
named examples (zeros, 2 I, reflections, a slightly non-orthonormal R inside the tolerance)
and generated variants (rotations from random quaternions in either precision, perturbed,
scaled and reflected), in both precisions, both steps (path and target mode).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadmpc
from quadmpc import ArgumentError, Controller, Error, Status, Vehicle
from quadmpc import paths as qp
from quadmpc.controller import attitude_tolerance

PRECISIONS = ("float32", "float64")
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])
P = np.array([45.0, 0.0, 2.0])
Z = np.zeros(3)


def controllers():
    return {prec: Controller(Vehicle(), qp.Circle((0, 0, 2), 50), precision=prec,
                             initial_position=P) for prec in PRECISIONS}


@pytest.fixture(scope="module")
def ctrl():
    return controllers()


def quat_rotation(q, dtype=np.float64) -> np.ndarray:
    """The rotation of quaternion q (w, x, y, z), normalised and formed in ``dtype``."""
    q = np.asarray(q, dtype=dtype)
    q = q / np.sqrt(np.sum(q * q, dtype=dtype))
    w, x, y, z = q
    one, two = dtype(1), dtype(2)
    return np.array([[one - two * (y * y + z * z), two * (x * y - w * z), two * (x * z + w * y)],
                     [two * (x * y + w * z), one - two * (x * x + z * z), two * (y * z - w * x)],
                     [two * (x * z - w * y), two * (y * z + w * x), one - two * (x * x + y * y)]],
                    dtype=dtype)


def orthonormality(R) -> float:
    R = np.asarray(R, dtype=np.float64)
    return float(np.max(np.abs(R.T @ R - np.eye(3))))


def snapshot(c: Controller):
    s = c.c_structs()
    ffi = s["ffi"]
    return bytes(ffi.buffer(s["memory"])), bytes(ffi.buffer(s["guidance"]))


def step(c: Controller, R, target: bool):
    kw = {"target": (40.0, 5.0, 2.0)} if target else {}
    return c.step(P, Z, Z, R, **kw)


def assert_refused(c: Controller, R, target: bool = False):
    c.step(P, Z, Z, np.eye(3), **({"target": (40.0, 5.0, 2.0)} if target else {}))
    before = snapshot(c)
    with pytest.raises(ArgumentError) as exc:
        step(c, R, target)
    assert exc.value.argument == "R", exc.value
    assert "rotation" in str(exc.value) and "R" in str(exc.value)
    assert snapshot(c) == before, "a refused step changed the memory or the guidance"
    cmd = c.c_structs()["command"]
    assert cmd.error == Error.ATTITUDE and cmd.status == Status.INVALID_INPUT
    assert list(cmd.body_rates) == [0.0, 0.0, 0.0]


def test_the_error_and_the_tolerance_come_from_the_binding():
    lib = quadmpc.packaged().lib
    assert int(Error.ATTITUDE) == lib.QMPC_ERR_ATTITUDE
    assert quadmpc.error_name(Error.ATTITUDE) == "ATTITUDE"
    assert lib.QMPC_ERR_ATTITUDE < lib.QMPC_ERROR_COUNT
    for prec in PRECISIONS:
        assert attitude_tolerance(quadmpc.packaged(), prec) == 1e-3


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("target", (False, True), ids=("path", "target"))
@pytest.mark.parametrize("name, R", [
    ("zeros", np.zeros((3, 3))),
    ("2I", 2.0 * np.eye(3)),
    ("reflection z", np.diag([1.0, 1.0, -1.0])),
    ("minus I", -np.eye(3)),
    ("rows swapped", np.eye(3)[[1, 0, 2]]),
    ("1.01 I", 1.01 * np.eye(3)),
    ("sheared", np.array([[1.0, 0.01, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),
    ("huge", 1e30 * np.eye(3)),
    ("tiny", 1e-30 * np.eye(3)),
])
def test_named_non_rotations_are_refused(ctrl, precision, target, name, R):
    assert_refused(ctrl[precision], R, target)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name, R", [
    ("identity", np.eye(3)),
    ("upside down", np.diag([1.0, -1.0, -1.0])),
    ("scaled within", (1 + 4e-4) * np.eye(3)),           # max |R^T R - I| = 8e-4
    ("sheared within", np.array([[1.0, 9e-4, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),
    ("quaternion to 4 decimals", quat_rotation(np.round(
        np.array([0.7, 0.1, -0.5, 0.5]) / np.linalg.norm([0.7, 0.1, -0.5, 0.5]), 4))),
])
def test_rotations_within_the_tolerance_fly(ctrl, precision, name, R):
    assert orthonormality(R) <= 1e-3
    cmd = ctrl[precision].step(P, Z, Z, R)
    assert cmd.status != Status.INVALID_INPUT


def test_rates_do_not_double_with_2I_any_more(ctrl):
    """The measured case: 2 I was SOLVED with twice the rates; now it is refused."""
    c = ctrl["float32"]
    with pytest.raises(ArgumentError, match="R is not a rotation"):
        c.step(P, Z, Z, 2 * np.eye(3))


quaternions = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(
    lambda q: sum(x * x for x in q) > 1e-3)


@SETTINGS
@given(q=quaternions, dtype=st.sampled_from([np.float32, np.float64]),
       precision=st.sampled_from(PRECISIONS))
def test_any_rotation_from_a_quaternion_flies(ctrl, q, dtype, precision):
    """Rotations as users build them (a quaternion normalised in float32 or float64) are
    accepted by both precisions."""
    R = quat_rotation(q, dtype)
    cmd = ctrl[precision].step(P, Z, Z, R)
    assert cmd.status != Status.INVALID_INPUT


@SETTINGS
@given(q=quaternions, e=st.lists(st.floats(-1, 1, allow_nan=False), min_size=9, max_size=9),
       size=st.floats(1e-5, 1e-1), precision=st.sampled_from(PRECISIONS),
       target=st.booleans())
def test_perturbed_rotations_are_judged_by_the_rule(ctrl, q, e, size, precision, target):
    """A rotation plus a perturbation: accepted below the tolerance, refused above it (a band
    of 10 % around it is either)."""
    R = quat_rotation(q) + size * np.reshape(e, (3, 3))
    err = orthonormality(R)
    if 0.9e-3 <= err <= 1.1e-3:
        return
    c = ctrl[precision]
    if err < 0.9e-3:
        assert step(c, R, target).status != Status.INVALID_INPUT
    else:
        assert_refused(c, R, target)


@SETTINGS
@given(q=quaternions, scale=st.one_of(st.floats(-1e6, 1e6, allow_nan=False),
                                      st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300])),
       reflect=st.booleans(), precision=st.sampled_from(PRECISIONS))
def test_scaled_and_reflected_rotations(ctrl, q, scale, reflect, precision):
    """s Q (and s Q with a reflected axis): a rotation only for |s| within the tolerance of 1
    and det(s Q) > 0 (-Q with a reflected axis is a rotation again)."""
    Q = quat_rotation(q)
    if reflect:
        Q = Q @ np.diag([1.0, 1.0, -1.0])
    R = scale * Q
    c = ctrl[precision]
    with np.errstate(over="ignore"):
        err = abs(scale * scale - 1.0) if math.isfinite(scale * scale) else math.inf
    det_positive = (scale > 0) != reflect        # det(s Q) = s^3 det(Q)
    if det_positive and err < 0.9e-3:
        assert step(c, R, False).status != Status.INVALID_INPUT
    elif not det_positive or err > 1.1e-3:
        assert_refused(c, R)
