"""The argument layer (quadmpc.arguments, docs/reliability.md "The argument layer"), with
generated variants at every public constructor and method.

For each argument the tests generate values of every class the rules name: huge ints,
Python and numpy complex (a zero imaginary part too), bools, text and bytes, NaN and +-inf,
subnormals and -0.0, numpy scalars and 0-d arrays, object arrays, None and other objects.
Each call either raises ``quadmpc.ArgumentError`` naming the argument (``.argument``, as the
caller spells it) or accepts the value honestly (it is the float or int given, rounded only
by the instance's real type). A refused ``load_memory`` or warm-start load leaves the state
byte for byte as it was. Files are read to a bound, devices and pipes included.
Derandomized, so a run is reproducible.
"""
from __future__ import annotations

import math
import os
import pickle
import threading
import time
import tracemalloc
from decimal import Decimal
from fractions import Fraction

import click
import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadmpc
from quadmpc import ArgumentError, AxisLimits, AxisMPC, Controller, Status, Vehicle
from quadmpc import arguments as qa
from quadmpc import paths as qp
from quadmpc.controller import OPTIONS

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
FEW = settings(SETTINGS, max_examples=40)

# ------------------------------------------------------------------ the value classes

FINITE = st.floats(allow_nan=False, allow_infinity=False)          # subnormals, -0.0 too
EDGE = st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308,
                        1.7976931348623157e308, -1.7976931348623157e308])
NUMPY_REAL = st.one_of(
    FINITE.map(np.float64),
    st.floats(width=32, allow_nan=False, allow_infinity=False).map(np.float32),
    st.floats(width=16, allow_nan=False, allow_infinity=False).map(np.float16),
    st.integers(-2**63, 2**63 - 1).map(np.int64),
    st.integers(0, 255).map(np.uint8),
    FINITE.map(np.array),                                           # 0-d arrays
    st.integers(-2**31, 2**31 - 1).map(lambda i: np.array(i, dtype=np.int32)))
GOOD_REAL = st.one_of(FINITE, EDGE, st.integers(-10**300, 10**300), NUMPY_REAL,
                      st.fractions(max_denominator=1000))
HUGE_INT = st.one_of(st.integers(2**1024, 2**1100), st.integers(-2**1100, -2**1024),
                     st.sampled_from([2**2000, -(10**400), 10**4000]))
COMPLEX = st.one_of(
    st.complex_numbers(allow_nan=False, allow_infinity=False),
    st.complex_numbers(allow_nan=False, allow_infinity=False).map(np.complex128),
    st.complex_numbers(allow_nan=False, allow_infinity=False, width=64).map(np.complex64),
    FINITE.map(np.complex128),                                      # imaginary part 0
    FINITE.map(lambda x: np.array(complex(x, 0.0))))
BOOL = st.one_of(st.booleans(), st.booleans().map(np.bool_),
                 st.booleans().map(lambda b: np.array(b)))
TEXT = st.one_of(st.text(max_size=6), st.binary(max_size=6),
                 st.sampled_from(["5", "1e3", "nan", "inf", "false", "0x10", b"5"]))
OBJECT = st.sampled_from([None, [1.0], (1.0,), {}, {"x": 1}, object(), Decimal("1.5"),
                          np.array([1.0], dtype=object), np.array(1.0, dtype=object),
                          np.zeros(2), np.zeros((1, 1))])
#: a value no real-number argument may take
NOT_REAL = st.one_of(HUGE_INT, COMPLEX, BOOL, TEXT, OBJECT)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf, np.float32("nan"),
                              np.float64("inf"), np.float16("-inf"), np.array(math.nan)])


def honest(value) -> float:
    """What an accepted real must become: the float the value is."""
    return float(value)


def same_float(a: float, b: float) -> bool:
    return (a == b and math.copysign(1.0, a) == math.copysign(1.0, b)) or (a != a and b != b)


def refuses(call, argument: str | set) -> ArgumentError:
    """call() raises ArgumentError naming ``argument`` (or one of a set) and no other error."""
    with pytest.raises(ArgumentError) as info:
        call()
    names = {argument} if isinstance(argument, str) else argument
    assert info.value.argument in names, (info.value.argument, str(info.value))
    assert info.value.rule and "\n" not in str(info.value)
    return info.value


# ------------------------------------------------------------------ the layer itself

@SETTINGS
@given(value=GOOD_REAL)
def test_real_accepts_every_real_honestly(value):
    x = qa.real("x", value, inf_ok=True)
    assert type(x) is float and same_float(x, honest(value))


@SETTINGS
@given(value=NOT_REAL)
def test_real_refuses_every_other_kind(value):
    refuses(lambda: qa.real("x", value, inf_ok=True, nan_ok=True), "x")


@SETTINGS
@given(value=NON_FINITE, inf_ok=st.booleans(), nan_ok=st.booleans())
def test_real_refuses_non_finite_where_finite_is_required(value, inf_ok, nan_ok):
    x = float(value)
    allowed = nan_ok if math.isnan(x) else inf_ok
    if allowed:
        assert same_float(qa.real("x", value, inf_ok=inf_ok, nan_ok=nan_ok), x)
    else:
        refuses(lambda: qa.real("x", value, inf_ok=inf_ok, nan_ok=nan_ok), "x")


@SETTINGS
@given(value=st.one_of(st.integers(-10**30, 10**30), st.integers(-2**63, 2**63 - 1).map(np.int64),
                       st.integers(0, 2**64 - 1).map(np.uint64), FINITE, BOOL, TEXT, HUGE_INT,
                       COMPLEX))
def test_integer_takes_ints_only_and_checks_bounds_on_the_int(value):
    is_int = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if is_int and -10**6 <= int(value) <= 10**6:
        assert qa.integer("n", value, low=-10**6, high=10**6) == int(value)
    else:
        refuses(lambda: qa.integer("n", value, low=-10**6, high=10**6), "n")


@SETTINGS
@given(value=st.one_of(BOOL, st.integers(-3, 3), st.integers(-3, 3).map(np.int64), FINITE,
                       TEXT, OBJECT))
def test_a_flag_is_a_bool_or_0_or_1(value):
    ok = isinstance(value, (bool, np.bool_)) or (
        isinstance(value, np.ndarray) and value.dtype == bool) or (
        isinstance(value, (int, np.integer)) and value in (0, 1))
    if ok:
        assert qa.boolean("flag", value) is bool(value)
    else:
        refuses(lambda: qa.boolean("flag", value), "flag")


def _with(row: list, i: int, value) -> list:
    row = list(row)
    row[i] = value
    return row


@SETTINGS
@given(good=st.lists(GOOD_REAL, min_size=3, max_size=3), bad=NOT_REAL, i=st.integers(0, 2),
       kind=st.sampled_from(["list", "tuple"]))
def test_vector_refuses_a_bad_element_and_reads_good_ones_honestly(good, bad, i, kind):
    wrap = list if kind == "list" else tuple
    got = qa.vector("v", wrap(good), (3,))
    assert got.dtype == np.float64 and all(same_float(a, honest(b)) for a, b in zip(got, good))
    refuses(lambda: qa.vector("v", wrap(_with(good, i, bad)), (3,)), "v")


@pytest.mark.parametrize("array", [
    np.zeros(3, dtype=complex), np.zeros(3, dtype=np.complex64), np.array([1.0, 2.0, 3.0],
                                                                          dtype=object),
    np.zeros(3, dtype=bool), np.array(["1", "2", "3"]), np.array([b"1", b"2", b"3"]),
    np.zeros(3, dtype="datetime64[s]"), np.zeros(2), np.zeros((3, 1)), np.float64(1.0),
    np.full(3, np.longdouble("1e400")) if np.isfinite(np.longdouble("1e400")) else None,
], ids=["complex128", "complex64", "object", "bool", "str", "bytes", "datetime", "short",
        "column", "scalar", "longdouble-beyond-double"])
def test_vector_refuses_arrays_of_other_kinds(array):
    if array is None:
        pytest.skip("long double is double on this platform")
    refuses(lambda: qa.vector("v", array, (3,)), "v")


def test_argument_errors_pickle_with_their_attributes():
    exc = ArgumentError("L", "finite", "L (lookahead) must be finite, got inf")
    back = pickle.loads(pickle.dumps(exc))
    assert isinstance(back, ValueError) and (back.argument, back.rule, str(back)) == (
        "L", "finite", str(exc))
    assert quadmpc.ArgumentError is ArgumentError


# ------------------------------------------------------------------ Vehicle and AxisLimits

VEHICLE_REALS = ("f_min", "f_max", "omega_max", "g", "v_max_xy", "v_max_z",
                 "horizontal_share", "yaw_rate_max", "yaw_accel_max")
VEHICLE_FIELDS = set(VEHICLE_REALS) | {"p_min", "p_max"}


@SETTINGS
@given(field=st.sampled_from(VEHICLE_REALS), value=st.one_of(NOT_REAL, NON_FINITE))
def test_vehicle_refuses_a_bad_field_naming_it(field, value):
    refuses(lambda: Vehicle(**{field: value}), field)


@SETTINGS
@given(field=st.sampled_from(VEHICLE_REALS), value=GOOD_REAL)
def test_vehicle_takes_a_real_honestly_or_names_the_rule_it_breaks(field, value):
    try:
        v = Vehicle(**{field: value})
    except ArgumentError as exc:
        assert exc.argument in VEHICLE_FIELDS
    else:
        assert same_float(getattr(v, field), honest(value))


@SETTINGS
@given(field=st.sampled_from(["p_min", "p_max"]), value=st.one_of(NOT_REAL, st.just(math.nan)),
       i=st.integers(0, 2))
def test_vehicle_position_box_entries(field, value, i):
    base = [-math.inf] * 3 if field == "p_min" else [math.inf] * 3
    refuses(lambda: Vehicle(**{field: _with(base, i, value)}), field)


LIMITS = dict(p_min=-5.0, p_max=5.0, v_max=3.0, a_min=-5.0, a_max=5.0, j_max=60.0)


@SETTINGS
@given(field=st.sampled_from(sorted(LIMITS)), value=st.one_of(NOT_REAL, NON_FINITE))
def test_axis_limits_refuse_a_bad_field_naming_it(field, value):
    x = float(value) if isinstance(value, (float, np.floating)) else 0.0
    if field in ("p_min", "p_max") and math.isinf(x):
        return                                    # no position box: valid
    refuses(lambda: AxisLimits(**dict(LIMITS, **{field: value})), field)


@SETTINGS
@given(field=st.sampled_from(sorted(LIMITS)), value=GOOD_REAL)
def test_axis_limits_take_a_real_honestly_or_name_the_rule(field, value):
    try:
        lim = AxisLimits(**dict(LIMITS, **{field: value}))
    except ArgumentError as exc:
        assert exc.argument in LIMITS            # p_min > p_max names p_min, and so on
    else:
        assert same_float(getattr(lim, field), honest(value))


# ------------------------------------------------------------------ AxisMPC.solve

MPC = {}


def _mpc(precision: str) -> AxisMPC:
    if precision not in MPC:
        MPC[precision] = AxisMPC(precision)
    return MPC[precision]


@SETTINGS
@given(arg=st.integers(0, 3), value=st.one_of(NOT_REAL, NON_FINITE, GOOD_REAL),
       precision=st.sampled_from(["float64", "float32"]))
def test_axis_solve(arg, value, precision):
    args = [0.5, -0.2, 0.1, 2.0]
    args[arg] = value
    lim = AxisLimits(**LIMITS)
    name = ("p0", "v0", "a0", "target")[arg]
    try:
        with np.errstate(over="ignore"):
            sol = _mpc(precision).solve(*args, lim)
    except ArgumentError as exc:
        assert exc.argument == name
        with pytest.raises(ArgumentError):
            qa.real(name, value, inf_ok=True, nan_ok=True)      # only what the rule refuses
    else:
        assert np.all(np.isfinite(sol.jerk))
        if not math.isfinite(honest(value)):
            assert sol.status == Status.INVALID_INPUT


# ------------------------------------------------------------------ paths

def _path_call(kind: str, argument: str, value):
    base = {
        "Line": (qp.Line, dict(start=(0.0, 0.0, 2.0), direction=(1.0, 0.0, 0.0), length=30.0)),
        "Circle": (qp.Circle, dict(center=(0.0, 0.0, 2.0), radius=20.0, clockwise=False)),
        "Sine": (qp.Sine, dict(start=(0.0, 0.0, 2.0), direction=(1.0, 0.0, 0.0), amplitude=2.0,
                               wavelength=40.0, length=80.0)),
        "Polyline": (qp.Polyline, dict(points=[(0.0, 0.0, 2.0), (10.0, 0.0, 2.0)],
                                       closed=False, corner_tolerance=0.1)),
        "Parametric": (qp.Parametric, dict(func=lambda t: (t, 0.0, 2.0), t0=0.0, t1=10.0,
                                           samples=16)),
    }[kind]
    cls, kw = base
    kw = dict(kw)
    if argument in ("start", "center", "direction"):
        kw[argument] = _with(list(kw[argument]), 1, value)
    elif argument == "points":
        kw["points"] = [kw["points"][0], _with(list(kw["points"][1]), 0, value)]
    else:
        kw[argument] = value
    return lambda: cls(**kw)


PATH_REALS = [("Line", "start"), ("Line", "direction"), ("Line", "length"),
              ("Circle", "center"), ("Circle", "radius"), ("Sine", "start"),
              ("Sine", "direction"), ("Sine", "amplitude"), ("Sine", "wavelength"),
              ("Sine", "length"), ("Polyline", "points"), ("Polyline", "corner_tolerance"),
              ("Parametric", "t0"), ("Parametric", "t1")]
PATH_FLAGS = [("Circle", "clockwise"), ("Polyline", "closed")]


@SETTINGS
@given(where=st.sampled_from(PATH_REALS), value=st.one_of(NOT_REAL, NON_FINITE))
def test_paths_refuse_a_bad_number_naming_it(where, value):
    kind, argument = where
    if argument == "length" and kind == "Line" and float(value if isinstance(
            value, (float, np.floating)) else 0.0) == math.inf:
        return                                  # an infinite line is a ray: valid
    refuses(_path_call(kind, argument, value), argument)


@SETTINGS
@given(where=st.sampled_from(PATH_REALS), value=GOOD_REAL)
def test_paths_take_a_real_honestly_or_name_the_rule(where, value):
    kind, argument = where
    try:
        path = _path_call(kind, argument, value)()
    except ArgumentError as exc:
        allowed = {argument} | ({"amplitude", "wavelength"} if kind == "Sine" else set()) \
            | ({"t1", "func"} if kind == "Parametric" else set())
        assert exc.argument in allowed
    else:
        stored = {"start": lambda p: p.start[1], "center": lambda p: p.center[1],
                  "radius": lambda p: p.radius, "amplitude": lambda p: p.amplitude,
                  "wavelength": lambda p: p.wavelength, "points": lambda p: p.points[1, 0],
                  "corner_tolerance": lambda p: p.corner_tolerance,
                  "t0": lambda p: p.t0, "t1": lambda p: p.t1}.get(argument)
        if stored is not None:
            assert same_float(float(stored(path)), honest(value))


@SETTINGS
@given(where=st.sampled_from(PATH_FLAGS),
       value=st.one_of(BOOL, st.integers(-2, 3), FINITE, TEXT, OBJECT))
def test_path_flags(where, value):
    kind, argument = where
    try:
        flag = qa.boolean(argument, value)
    except ArgumentError:
        refuses(_path_call(kind, argument, value), argument)
    else:
        assert getattr(_path_call(kind, argument, value)(), argument) is flag


@SETTINGS
@given(samples=st.one_of(st.integers(-5, 40), st.integers(10**6 + 1, 10**30),
                         st.integers(2, 40).map(np.int64), FINITE, BOOL, TEXT, HUGE_INT))
def test_parametric_samples_are_checked_before_anything_is_allocated(samples):
    call = _path_call("Parametric", "samples", samples)
    ok = isinstance(samples, (int, np.integer)) and not isinstance(samples, (bool, np.bool_)) \
        and 2 <= samples <= 40
    if ok:
        assert call().samples == int(samples)
    else:
        refuses(call, "samples")


@SETTINGS
@given(value=st.one_of(NOT_REAL, NON_FINITE, GOOD_REAL))
def test_point_at(value):
    circle = qp.Circle((0.0, 0.0, 2.0), 20.0)
    if isinstance(value, np.ndarray) and value.ndim == 1:
        value = value[:0]                 # an empty progress array is a valid query
    try:
        point = circle.point_at(value)
    except ArgumentError as exc:
        assert exc.argument == "progress"
        assert not (isinstance(value, (float, int)) and not isinstance(value, bool)
                    and abs(value) < 2**1023 and math.isfinite(value))
    else:
        assert np.all(np.isfinite(point))


# ------------------------------------------------------------------ Controller

def _vehicle() -> Vehicle:
    from firmware_sim.scenarios import report_vehicle
    return report_vehicle()


CIRCLE = qp.Circle((0.0, 0.0, 2.0), 20.0)
START = (15.0, 0.0, 2.0)
HOVER = (np.array(START), np.zeros(3), np.zeros(3), np.eye(3))


@SETTINGS
@given(name=st.sampled_from(["lookahead", "L", *OPTIONS]),
       value=st.one_of(NOT_REAL, NON_FINITE, GOOD_REAL),
       precision=st.sampled_from(["float32", "float64"]))
def test_controller_options(name, value, precision):
    kw = {name: value}
    if isinstance(value, type(None)):
        return                                # None: the instance's default, by definition
    try:
        with np.errstate(over="ignore"):
            ctrl = Controller(_vehicle(), CIRCLE, initial_position=START, precision=precision,
                              **kw)
    except ArgumentError as exc:
        assert exc.argument == name, str(exc)
    else:
        real_type = np.float32 if precision == "float32" else np.float64
        with np.errstate(over="ignore"):
            assert same_float(ctrl.config[name], float(real_type(honest(value))))


def test_lookahead_and_its_alias_L():
    """lookahead is the option's name (the C field's), L its alias: either sets the same
    field, by keyword or third in place; both at once is refused naming both; a refusal
    names the word the caller used."""
    by_name = Controller(_vehicle(), CIRCLE, lookahead=3.0, initial_position=START)
    by_alias = Controller(_vehicle(), CIRCLE, L=3.0, initial_position=START)
    in_place = Controller(_vehicle(), CIRCLE, 3.0, initial_position=START)
    for ctrl in (by_name, by_alias, in_place):
        assert ctrl.lookahead == ctrl.L == ctrl.config["lookahead"] == ctrl.config["L"] == 3.0
    assert Controller(_vehicle(), CIRCLE, initial_position=START).lookahead == 5.0
    exc = refuses(lambda: Controller(_vehicle(), CIRCLE, lookahead=3.0, L=3.0,
                                     initial_position=START), "lookahead")
    assert "lookahead" in str(exc) and "alias L" in str(exc) and "not both" in str(exc)
    refuses(lambda: Controller(_vehicle(), CIRCLE, 3.0, L=4.0, initial_position=START),
            "lookahead")
    assert "lookahead" in str(refuses(lambda: Controller(_vehicle(), CIRCLE, lookahead=0.1,
                                                         initial_position=START), "lookahead"))
    assert "L (lookahead)" in str(refuses(lambda: Controller(_vehicle(), CIRCLE, L=0.1,
                                                             initial_position=START), "L"))
    refuses(lambda: Controller(_vehicle(), CIRCLE, lookahead="5", initial_position=START),
            "lookahead")
    assert qa.aliased("lookahead", None, "L", None) == ("lookahead", None)


@FEW
@given(value=st.one_of(BOOL, st.integers(-2, 3), FINITE, TEXT, OBJECT))
def test_controller_warm_start_flag(value):
    try:
        flag = qa.boolean("warm_start", value)
    except ArgumentError:
        refuses(lambda: Controller(_vehicle(), CIRCLE, initial_position=START,
                                   warm_start=value), "warm_start")
        ctrl = Controller(_vehicle(), CIRCLE, initial_position=START)
        refuses(lambda: setattr(ctrl, "warm_start", value), "warm_start")
        assert ctrl.warm_start is True
    else:
        assert Controller(_vehicle(), CIRCLE, initial_position=START,
                          warm_start=value).warm_start is flag


@FEW
@given(value=st.one_of(TEXT, OBJECT, st.just(["hold"]), st.just(1)))
def test_controller_choices(value):
    if isinstance(value, str) and value in ("hold", "path"):
        return
    refuses(lambda: Controller(_vehicle(), CIRCLE, initial_position=START, yaw_mode=value),
            "yaw_mode")
    refuses(lambda: Controller(_vehicle(), CIRCLE, initial_position=START, precision=value),
            "precision")


def _state(ctrl: Controller) -> tuple[bytes, bytes]:
    s = ctrl.c_structs()
    return bytes(ctrl._ffi.buffer(s["memory"])), bytes(ctrl._ffi.buffer(s["guidance"]))


_STEPPED = {}


def _stepped() -> Controller:
    """A controller after a few steps (shared: every test leaves it as it found it or
    steps it once more)."""
    if "ctrl" not in _STEPPED:
        ctrl = Controller(_vehicle(), CIRCLE, initial_position=START)
        for _ in range(3):
            ctrl.step(*HOVER)
        _STEPPED["ctrl"] = ctrl
    return _STEPPED["ctrl"]


@SETTINGS
@given(value=st.one_of(NOT_REAL, NON_FINITE, GOOD_REAL))
def test_step_yaw(value):
    ctrl = _stepped()
    before = _state(ctrl)
    try:
        cmd = ctrl.step(*HOVER, yaw=value)
    except ArgumentError as exc:
        assert exc.argument == "yaw"
        assert _state(ctrl) == before                  # refused: nothing carried changed
    else:
        assert math.isfinite(cmd.thrust)


@SETTINGS
@given(arg=st.sampled_from(["p", "v", "a", "R"]), value=st.one_of(NOT_REAL, NON_FINITE),
       i=st.integers(0, 2))
def test_step_vectors(arg, value, i):
    ctrl = _stepped()
    args = dict(zip("pva", (list(HOVER[0]), [0.0] * 3, [0.0] * 3)), R=np.eye(3).tolist())
    if arg == "R":
        args["R"][i] = _with(args["R"][i], i, value)
    else:
        args[arg] = _with(args[arg], i, value)
    before = _state(ctrl)
    refuses(lambda: ctrl.step(args["p"], args["v"], args["a"], args["R"]), arg)
    assert _state(ctrl) == before


@SETTINGS
@given(arg=st.sampled_from(["target", "target_velocity", "target_acceleration"]),
       value=st.one_of(NOT_REAL, NON_FINITE), i=st.integers(0, 2))
def test_step_target_vectors(arg, value, i):
    if "t" not in _STEPPED:
        _STEPPED["t"] = Controller(_vehicle(), None)
    ctrl = _STEPPED["t"]
    kw = {"target": [0.0, 0.0, 2.0]}
    kw[arg] = _with(kw.get(arg, [0.0] * 3), i, value)
    before = _state(ctrl)
    refuses(lambda: ctrl.step(*HOVER, **kw), arg)
    assert _state(ctrl) == before


# ------------------------------------------------------------------ carried state

VECTOR_KEYS = ("p_pred", "v_pred", "a_ref", "a_cmd", "d_hat", "z_pred")
REAL_KEYS = ("thrust", "yaw_ref", "yaw_rate_ref", "yaw_goal", "yaw_rate_cmd", "backoff")


def _memory_bytes(ctrl: Controller) -> bytes:
    return bytes(ctrl._ffi.buffer(ctrl.c_structs()["memory"]))


def _loads_or_leaves(ctrl: Controller, memory, argument) -> bool:
    """load_memory(memory): True if accepted; else it named ``argument`` and changed
    nothing, neither the C struct nor what ``memory`` returns."""
    raw, seen = _memory_bytes(ctrl), ctrl.memory
    try:
        ctrl.load_memory(memory)
    except ArgumentError as exc:
        assert exc.argument in ({argument} if isinstance(argument, str) else argument), exc
        assert _memory_bytes(ctrl) == raw
        after = ctrl.memory
        assert all(np.array_equal(seen[k], after[k]) for k in seen if k != "warm")
        assert seen["warm"] == after["warm"]
        return False
    return True


@SETTINGS
@given(key=st.sampled_from(VECTOR_KEYS + REAL_KEYS), value=st.one_of(NOT_REAL, GOOD_REAL),
       i=st.integers(0, 2), position=st.sampled_from(["first", "last"]))
def test_a_refused_load_memory_leaves_the_state_untouched(key, value, i, position):
    ctrl = _stepped()
    memory = ctrl.memory
    good = dict(memory, p_pred=memory["p_pred"] + 0.25)    # differs from the state
    bad = dict(good)
    bad[key] = _with(list(memory[key]), i, value) if key in VECTOR_KEYS else value
    if position == "last":                  # the bad key after every good one in the dict
        bad = {k: bad[k] for k in [*(k for k in bad if k != key), key]}
    accepted = _loads_or_leaves(ctrl, bad, key)
    if accepted:
        got = ctrl.memory[key]
        want = honest(value)
        real_type = np.float32
        with np.errstate(over="ignore"):
            got_x = float(got[i]) if key in VECTOR_KEYS else got
            assert same_float(got_x, float(real_type(want)))
    ctrl.load_memory(memory)                # as it was, for the next example


@SETTINGS
@given(value=st.one_of(BOOL, st.integers(-2, 3), FINITE, TEXT, OBJECT,
                       st.sampled_from(["false", "true", "0", "1"])))
def test_load_memory_initialized_is_a_flag(value):
    ctrl = _stepped()
    memory = ctrl.memory
    accepted = _loads_or_leaves(ctrl, dict(memory, initialized=value), "initialized")
    try:
        flag = qa.boolean("initialized", value)
    except ArgumentError:
        assert not accepted
    else:
        assert accepted and ctrl.memory["initialized"] is flag
    ctrl.load_memory(memory)


@FEW
@given(memory=st.one_of(st.lists(FINITE, max_size=4), st.tuples(FINITE), TEXT, st.none(),
                        st.just(np.zeros(3))))
def test_load_memory_needs_a_mapping(memory):
    ctrl = _stepped()
    assert not _loads_or_leaves(ctrl, memory, "memory")


def test_load_memory_refuses_missing_and_unknown_keys_untouched():
    ctrl = _stepped()
    memory = ctrl.memory
    for key in ("p_pred", "thrust", "initialized"):
        assert not _loads_or_leaves(ctrl, {k: v for k, v in memory.items() if k != key}, key)
    assert not _loads_or_leaves(ctrl, dict(memory, p_pred_=memory["p_pred"]), "p_pred_")


def _buffers(size: int):
    """Buffers of the right size in bytes and of wrong ones, of several item sizes."""
    exact = st.sampled_from([
        lambda: bytes(size), lambda: bytearray(size), lambda: memoryview(bytes(size)),
        lambda: np.zeros(size, dtype=np.uint8), lambda: np.zeros(size // 8, dtype=np.float64),
        lambda: memoryview(np.zeros(size // 8, dtype=np.float64)),
        lambda: memoryview(np.zeros(size // 4, dtype=np.float32)),
        lambda: memoryview(np.zeros(2 * size, dtype=np.uint8))[::2]])
    wrong = st.sampled_from([
        lambda: bytes(size - 1), lambda: bytes(size + 1), lambda: b"",
        lambda: memoryview(np.zeros(size, dtype=np.float64)),        # size items, 8x bytes
        lambda: np.zeros(size, dtype=np.float32), lambda: memoryview(bytes(size))[1:],
        lambda: "x" * size, lambda: [0] * size, lambda: None, lambda: 3,
        lambda: np.zeros(size // 8, dtype=object)])
    return st.tuples(st.just(True), exact) | st.tuples(st.just(False), wrong)


WARM_SIZE = len(AxisMPC("float64").warm_start().to_bytes())


@SETTINGS
@given(case=_buffers(WARM_SIZE))
def test_warm_start_from_bytes_counts_bytes(case):
    right, make = case
    mpc = _mpc("float64")
    warm = mpc.warm_start()
    mpc.solve(0.0, 0.0, 0.0, 8.0, AxisLimits(**LIMITS), warm=warm)
    before = warm.to_bytes()
    data = make()
    if right:
        warm.from_bytes(data)
        assert warm.to_bytes() == memoryview(data).tobytes()
    else:
        refuses(lambda: warm.from_bytes(data), "data")
        assert warm.to_bytes() == before


@SETTINGS
@given(case=_buffers(len(_stepped().memory["warm"][0])), k=st.integers(0, 2))
def test_load_memory_warm_counts_bytes(case, k):
    right, make = case
    ctrl = _stepped()
    memory = ctrl.memory
    warm = list(memory["warm"])
    warm[k] = make()
    accepted = _loads_or_leaves(ctrl, dict(memory, warm=warm), "warm")
    assert accepted == right
    if accepted:
        assert ctrl.memory["warm"][k] == memoryview(warm[k]).tobytes()
    ctrl.load_memory(memory)


@FEW
@given(warm=st.one_of(TEXT, st.none().map(lambda _: {0: b"", 1: b"", 2: b""}),
                      st.lists(st.binary(max_size=2), min_size=0, max_size=5)))
def test_load_memory_warm_is_three_buffers(warm):
    ctrl = _stepped()
    memory = ctrl.memory
    assert not _loads_or_leaves(ctrl, dict(memory, warm=warm), "warm")


# ------------------------------------------------------------------ quadmpc.codegen.spec_of

@SETTINGS
@given(argument=st.sampled_from(["horizon", "max_iter"]),
       value=st.one_of(st.integers(-3, 70), st.integers(1, 60).map(np.int64),
                       st.integers(1, 60).map(np.int32), FINITE, BOOL, TEXT, HUGE_INT,
                       st.integers(10**6, 10**30)))
def test_spec_of_integers(argument, value):
    from quadmpc import codegen as cg

    kw = dict(name="mympc", horizon=5, dt=0.08)
    kw[argument] = value
    hi = 60 if argument == "horizon" else 100_000
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)) \
        and 1 <= value <= hi
    try:
        spec = cg.spec_of(**kw)
    except ArgumentError as exc:
        assert exc.argument == argument
        assert not ok or argument == "horizon"       # a horizon may exceed the stack budget
    else:
        assert ok and getattr(spec, argument) == int(value)
        assert type(getattr(spec, argument)) is int


@SETTINGS
@given(argument=st.sampled_from(["dt", "jerk_floor", "position", "velocity", "acceleration",
                                 "jerk"]),
       value=st.one_of(NOT_REAL, NON_FINITE, GOOD_REAL))
def test_spec_of_reals(argument, value):
    from quadmpc import codegen as cg

    kw = dict(name="mympc", horizon=5, dt=0.08)
    weights = argument not in ("dt", "jerk_floor")
    if weights:
        kw["weights"] = {argument: value}
    else:
        kw[argument] = value
    try:
        spec = cg.spec_of(**kw)
    except ArgumentError as exc:
        assert exc.argument == ("weights" if weights else argument)
    else:
        got = spec.costs["mympc"].as_dict()[argument] if weights else getattr(spec, argument)
        assert same_float(got, honest(value))


# ------------------------------------------------------------------ one of each measured kind

def test_the_measured_variants():
    """One of each measured kind, by name: huge ints, numpy complex, a bool limit, text."""
    refuses(lambda: Vehicle(omega_max=2**2000), "omega_max")
    refuses(lambda: AxisLimits(-5, 5, 3, -5, 5, True), "j_max")
    refuses(lambda: AxisLimits(-5, 5, np.complex128(3), -5, 5, 60), "v_max")
    refuses(lambda: Controller(_vehicle(), CIRCLE, L=2**2000, initial_position=START), "L")
    refuses(lambda: Controller(_vehicle(), CIRCLE, L=np.complex128(5),
                               initial_position=START), "L")
    refuses(lambda: Controller(_vehicle(), CIRCLE, attitude_gain=2**2000,
                               initial_position=START), "attitude_gain")
    refuses(lambda: _stepped().step(*HOVER, yaw=2**2000), "yaw")
    refuses(lambda: _stepped().step(*HOVER, yaw=np.complex128(0.5)), "yaw")
    refuses(lambda: qp.Circle((0, 0, 2), 2**2000), "radius")
    refuses(lambda: qp.Circle((0, 0, 2), "50"), "radius")
    refuses(lambda: qp.Circle((0, 0, 2), np.complex128(50)), "radius")
    refuses(lambda: qp.Line((np.complex128(1), 0, 0), (1, 0, 0)), "start")
    refuses(lambda: qp.Polyline(np.array([[0, 0, 0], [10, 0, 0]], dtype=complex)), "points")
    refuses(lambda: CIRCLE.point_at(2**2000), "progress")
    memory = _stepped().memory
    assert not _loads_or_leaves(_stepped(), dict(memory, thrust=2**2000), "thrust")
    assert not _loads_or_leaves(_stepped(), dict(memory, initialized="false"), "initialized")
    assert not _loads_or_leaves(_stepped(), list(memory.items()), "memory")
    from quadmpc import codegen as cg
    refuses(lambda: cg.spec_of("mympc", 5, 0.08, {"velocity": 10**400}), "weights")
    assert cg.spec_of("mympc", np.int64(5), np.float64(0.08)).horizon == 5


def test_parametric_size_is_refused_before_allocating():
    tracemalloc.start()
    try:
        t = time.perf_counter()
        refuses(lambda: qp.Parametric(lambda s: (s, 0, 0), 0, 1, 10**12), "samples")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - t < 1.0 and peak < 1 << 20


def test_a_memoryview_warm_start_is_checked_in_bytes_before_any_write():
    ctrl = _stepped()
    memory = ctrl.memory
    size = len(memory["warm"][0])
    items = memoryview(np.zeros(size, dtype=np.float64))       # size items, 8 * size bytes
    assert not _loads_or_leaves(ctrl, dict(memory, warm=[memory["warm"][0], items, items]),
                                "warm")
    warm = AxisMPC("float32").warm_start()
    exc = refuses(lambda: warm.from_bytes(memoryview(np.zeros(len(warm.to_bytes())))), "data")
    assert "bytes" in str(exc) and "cffi" not in str(exc).lower()


# ------------------------------------------------------------------ the CLI maps .argument

def test_the_cli_maps_the_argument_to_its_option():
    from quadmpc_tools import validate as val

    with pytest.raises(click.BadParameter) as info:
        val.controller(vehicle=_vehicle(), path=CIRCLE, L=np.complex128(5),
                       initial_position=START)
    assert "--lookahead" in info.value.format_message()
    with pytest.raises(click.BadParameter) as info:
        val.controller(vehicle=_vehicle(), path=CIRCLE, lookahead=0.1, initial_position=START)
    assert "--lookahead" in info.value.format_message()
    with pytest.raises(click.BadParameter) as info:
        val.controller({"initial_position": "--waypoints"}, vehicle=_vehicle(), path=CIRCLE,
                       initial_position=(1e9, 0, 0))
    assert "--waypoints" in info.value.format_message()
    with pytest.raises(click.BadParameter) as info:
        val.controller({"vehicle": "--airframe"}, vehicle=Vehicle(omega_max=1e300),
                       path=CIRCLE, initial_position=START)
    assert "--airframe" in info.value.format_message()


# ------------------------------------------------------------------ bounded file reads

def test_device_files_are_read_to_their_bound():
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    t = time.perf_counter()
    refuses(lambda: qa.read_bounded("/dev/zero", 1000), "path")
    exc = refuses(lambda: Vehicle.from_json("/dev/zero"), "path")
    assert "/dev/zero" in str(exc) and "bytes" in str(exc)
    exc = refuses(lambda: qp.load_waypoints_csv("/dev/zero"), "path")
    assert "/dev/zero" in str(exc) and "bytes" in str(exc)
    assert time.perf_counter() - t < 10.0
    assert qa.read_bounded("/dev/null", 10) == b""


def test_a_pipe_is_read_to_its_bound(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    wrote = []

    def writer():
        try:
            with open(fifo, "wb") as fh:
                while True:                     # endless: the reader must stop at its bound
                    fh.write(b"x" * 65536)
                    wrote.append(65536)
        except (BrokenPipeError, OSError):
            pass

    thread = threading.Thread(target=writer, daemon=True)
    thread.start()
    exc = refuses(lambda: qa.read_bounded(fifo, 100_000, "a pipe"), "path")
    assert "more than 100000 bytes" in str(exc)
    thread.join(10)
    assert not thread.is_alive()


@pytest.mark.parametrize("option, extra", [("--vehicle", []),
                                           ("--waypoints", ["--path", "waypoints"])])
def test_cli_device_files_are_usage_errors_naming_the_option(tmp_path, option, extra):
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    from quadmpc_tools.cli import main

    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["sim", *extra, option, "/dev/zero", "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert option in res.output and "bytes" in res.output and "Traceback" not in res.output
    assert not out.exists()
