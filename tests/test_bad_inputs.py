"""Bad input at every boundary of the Python side: AxisMPC.solve / solve_batch, AxisLimits,
Vehicle configs, paths, CSV waypoints, Controller (construction and step) and `quadmpc sim`.

The rule everywhere: a bad argument raises ValueError naming the argument (or the file and
the row), a NaN/Inf state reaches the solver only as Status.INVALID_INPUT with zero jerk,
finite-but-absurd data gives a safe (finite, in-box) answer, the guidance progress never
moves on a rejected step, and the CLI exits non-zero with a message naming the problem
(never an uncaught exception). Each case is one parametrized test; the module prints how
many cases it ran.
"""
from __future__ import annotations

import math
import re
import sys
import warnings

import numpy as np
import pytest

from quadmpc import AxisLimits, AxisMPC, Status, Vehicle
from quadmpc import paths as qp
from quadmpc.controller import Controller

PRECISIONS = ("float64", "float32")
LIM = AxisLimits(-5, 5, 3, -5, 5, 60)
FLT_MAX = float(np.finfo(np.float32).max)
DBL_MAX = sys.float_info.max
NAN, INF = math.nan, math.inf
ARGS = ("p0", "v0", "a0", "target")

# ------------------------------------------------------------------ case counter

_RUN = {"cases": 0}


@pytest.fixture(autouse=True)
def _count_case():
    _RUN["cases"] += 1
    yield


class _CaseCountReport:
    """Adds the case count to pytest's terminal summary (registered by the fixture below)."""

    def __init__(self, defined: int):
        self.defined = defined

    def pytest_terminal_summary(self, terminalreporter):
        terminalreporter.write_line(f"test_bad_inputs: {_RUN['cases']} bad-input cases run "
                                    f"({self.defined} defined in tests/test_bad_inputs.py)")


@pytest.fixture(autouse=True, scope="module")
def _report_case_count(request):
    yield
    defined = sum(1 for item in request.session.items if item.path == request.path)
    pm = request.config.pluginmanager
    if not pm.has_plugin("quadmpc-bad-input-count"):
        pm.register(_CaseCountReport(defined), "quadmpc-bad-input-count")


def _args(arg: str, value) -> list:
    a = [0.5, -0.2, 0.1, 2.0]
    a[ARGS.index(arg)] = value
    return a


def _assert_safe(sol, j_max: float, precision: str):
    for arr in (sol.jerk, sol.position, sol.velocity, sol.acceleration):
        assert np.all(np.isfinite(arr)), sol
    bound = float(np.float32(j_max)) if precision == "float32" else j_max
    assert np.all(np.abs(sol.jerk) <= bound), sol


# ================================================================== AxisMPC.solve

@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("arg", ARGS)
@pytest.mark.parametrize("value", [NAN, INF, -INF, np.float64("nan"), np.float32("inf")],
                         ids=["nan", "inf", "-inf", "np.nan", "np.float32-inf"])
def test_solve_non_finite_is_invalid_input(precision, arg, value):
    sol = AxisMPC(precision).solve(*_args(arg, value), LIM)
    assert sol.status == Status.INVALID_INPUT
    assert np.all(sol.jerk == 0) and sol.iterations == 0
    _assert_safe(sol, LIM.j_max, precision)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("arg", ARGS)
@pytest.mark.parametrize("value", [1e300, -1e300, DBL_MAX, -DBL_MAX, 3.5e38, FLT_MAX, 1e20,
                                   5e-324],
                         ids=["1e300", "-1e300", "DBL_MAX", "-DBL_MAX", "3.5e38", "FLT_MAX",
                              "1e20", "denormal"])
def test_solve_huge_or_tiny_finite_is_safe(precision, arg, value):
    """Finite data the solver cannot use still gives a finite, in-box answer; for float32
    values beyond FLT_MAX become Inf at the C boundary and must be INVALID_INPUT."""
    with np.errstate(over="ignore"):
        sol = AxisMPC(precision).solve(*_args(arg, value), LIM)
    _assert_safe(sol, LIM.j_max, precision)
    if precision == "float32" and abs(value) > FLT_MAX:
        assert sol.status == Status.INVALID_INPUT


@pytest.mark.parametrize("arg", ARGS)
@pytest.mark.parametrize("value", ["abc", "", None, [1.0], (1.0, 2.0), np.array([1.0, 2.0]),
                                   np.zeros(3), {}, object(), 1 + 2j],
                         ids=["str", "empty-str", "None", "list", "tuple", "array2", "array3",
                              "dict", "object", "complex"])
def test_solve_non_number_raises_value_error_naming_argument(arg, value):
    with pytest.raises(ValueError, match=arg):
        AxisMPC().solve(*_args(arg, value), LIM)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_solve_huge_python_int_is_rejected_cleanly(precision):
    """2**2000 cannot become a float: ValueError naming p0 (or INVALID_INPUT), not a bare
    OverflowError escaping the API."""
    try:
        sol = AxisMPC(precision).solve(2 ** 2000, 0.0, 0.0, 0.0, LIM)
    except ValueError as exc:
        assert "p0" in str(exc)
    else:
        assert sol.status == Status.INVALID_INPUT


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("limits", [None, (-5, 5, 3, -5, 5, 60), [-5, 5, 3, -5, 5, 60],
                                    {"p_min": -5}, "limits", AxisLimits],
                         ids=["None", "tuple", "list", "dict", "str", "class"])
def test_solve_limits_of_wrong_type(precision, limits):
    with pytest.raises(ValueError, match="limits"):
        AxisMPC(precision).solve(0.0, 0.0, 0.0, 1.0, limits)


@pytest.mark.parametrize("precision", ["float16", "float128", "", None, 64])
def test_unknown_precision(precision):
    with pytest.raises(ValueError, match="precision"):
        AxisMPC(precision)


# ================================================================== AxisMPC.solve_batch

_S4 = np.zeros((4, 3))
_T4 = np.ones(4)


@pytest.mark.parametrize("states, targets, name", [
    (np.zeros(3), np.ones(1), "states"),
    (np.zeros((4, 2)), _T4, "states"),
    (np.zeros((4, 4)), _T4, "states"),
    (np.zeros((4, 3, 1)), _T4, "states"),
    (np.float64(0.0), _T4, "states"),
    (None, _T4, "states"),
    (_S4, np.ones(3), "targets"),
    (_S4, np.ones(5), "targets"),
    (_S4, np.ones((4, 1)), "targets"),
    (_S4, 1.0, "targets"),
    (_S4, None, "targets"),
], ids=["states-1d", "states-Mx2", "states-Mx4", "states-3d", "states-scalar", "states-None",
        "targets-short", "targets-long", "targets-2d", "targets-scalar", "targets-None"])
@pytest.mark.parametrize("precision", PRECISIONS)
def test_batch_wrong_shapes(precision, states, targets, name):
    with pytest.raises(ValueError, match=name):
        AxisMPC(precision).solve_batch(states, targets, LIM)


@pytest.mark.parametrize("states, targets, name", [
    (np.array([["a", "b", "c"]] * 4), _T4, "states"),
    (np.zeros((4, 3), dtype=complex) + 1j, _T4, "states"),
    (np.array([[None, 0, 0]] * 4, dtype=object), _T4, "states"),
    ([[0, 0, 0], [0, 0], [0, 0, 0], [0, 0, 0]], _T4, "states"),
    (_S4, np.array(["x"] * 4), "targets"),
], ids=["states-str", "states-complex", "states-object-None", "states-ragged", "targets-str"])
def test_batch_wrong_dtypes_raise_value_error_naming_argument(states, targets, name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")        # a silent ComplexWarning cast is not a rejection
        with pytest.raises(ValueError, match=name):
            AxisMPC().solve_batch(states, targets, LIM)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("poison", [
    ("state", 1, 0, NAN), ("state", 2, 1, INF), ("state", 0, 2, -INF), ("target", 3, None, NAN),
    ("state", 1, 0, 1e39), ("all", None, None, NAN),
], ids=["nan-p0", "inf-v0", "-inf-a0", "nan-target", "1e39-p0", "all-rows-nan"])
def test_batch_bad_row_is_invalid_for_that_row_only(precision, poison):
    mpc = AxisMPC(precision)
    rng = np.random.default_rng(3)
    states = rng.uniform([-4, -2, -3], [4, 2, 3], size=(5, 3))
    targets = rng.uniform(-8, 8, size=5)
    kind, row, col, value = poison
    if kind == "state":
        states[row, col] = value
    elif kind == "target":
        targets[row] = value
    else:
        states[:] = value
    with np.errstate(over="ignore"):
        batch = mpc.solve_batch(states, targets, LIM)
    overflow = precision == "float32" and abs(value) > FLT_MAX
    for i in range(5):
        single = mpc.solve(*states[i], targets[i], LIM)
        np.testing.assert_array_equal(batch.jerk[i], single.jerk)
        assert batch.status[i] == single.status and batch.iterations[i] == single.iterations
        bad = kind == "all" or i == row
        if bad and (math.isnan(value) or math.isinf(value) or overflow):
            assert batch.status[i] == Status.INVALID_INPUT and np.all(batch.jerk[i] == 0)
        elif not bad:
            assert batch.status[i] != Status.INVALID_INPUT
        assert np.all(np.isfinite(batch.jerk[i]))


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("layout", ["empty", "fortran", "reversed", "int-dtype", "list"])
def test_batch_layout_boundaries(precision, layout):
    """Valid but unusual arrays: M = 0, non-contiguous, negative strides, integer, lists."""
    mpc = AxisMPC(precision)
    base = np.array([[0.0, 1.0, 0.0], [1.0, -1.0, 2.0], [-2.0, 0.5, -1.0]])
    tg = np.array([3.0, -2.0, 0.0])
    states, targets = {"empty": (np.zeros((0, 3)), np.zeros(0)),
                       "fortran": (np.asfortranarray(base), tg),
                       "reversed": (base[::-1], tg[::-1]),
                       "int-dtype": (base.astype(int), tg.astype(int)),
                       "list": (base.tolist(), tg.tolist())}[layout]
    batch = mpc.solve_batch(states, targets, LIM)
    s = np.asarray(states, dtype=float)
    t = np.asarray(targets, dtype=float)
    assert batch.jerk.shape == (len(s), mpc.horizon)
    for i in range(len(s)):
        np.testing.assert_array_equal(batch.jerk[i], mpc.solve(*s[i], t[i], LIM).jerk)


# ================================================================== AxisLimits

_BASE = dict(p_min=-5.0, p_max=5.0, v_max=3.0, a_min=-5.0, a_max=5.0, j_max=60.0)
_FIELDS = tuple(_BASE)


def _limits_cases():
    cases = []
    for f in _FIELDS:
        cases.append((f"nan-{f}", {f: NAN}, f))
        cases.append((f"str-{f}", {f: "x"}, f))
    for f in ("v_max", "a_min", "a_max", "j_max"):
        cases.append((f"inf-{f}", {f: INF}, f))
        cases.append((f"-inf-{f}", {f: -INF}, f))
    cases += [("p_min=+inf", {"p_min": INF, "p_max": INF}, "empty"),
              ("p_max=-inf", {"p_min": -INF, "p_max": -INF}, "empty"),
              ("inverted-p", {"p_min": 1.0, "p_max": 0.0}, "p_min"),
              ("inverted-a", {"a_min": 2.0, "a_max": 1.0}, "a_min"),
              ("negative-v", {"v_max": -1.0}, "v_max"),
              ("negative-j", {"j_max": -1e-12}, "j_max"),
              ("None-v", {"v_max": None}, "v_max"),
              ("list-j", {"j_max": [60.0]}, "j_max"),
              ("complex-a", {"a_max": 1 + 1j}, "a_max")]
    return cases


_LCASES = _limits_cases()


@pytest.mark.parametrize("override, match", [c[1:] for c in _LCASES], ids=[c[0] for c in _LCASES])
def test_bad_axis_limits_raise_value_error_naming_field(override, match):
    with pytest.raises(ValueError, match=match):
        AxisLimits(**dict(_BASE, **override))


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("override", [
    {"p_min": -INF, "p_max": INF}, {"v_max": 0.0}, {"j_max": 0.0}, {"a_min": 1.0, "a_max": 1.0},
    {"p_min": 2.0, "p_max": 2.0}, {"v_max": 1e300, "a_min": -1e300, "a_max": 1e300},
], ids=["no-position-box", "zero-speed", "zero-jerk", "a_min==a_max", "p_min==p_max",
        "huge-box"])
def test_degenerate_but_valid_limits_are_safe(precision, override):
    lim = AxisLimits(**dict(_BASE, **override))
    with np.errstate(over="ignore"):
        sol = AxisMPC(precision).solve(0.5, 0.5, 0.0, 3.0, lim)
    _assert_safe(sol, lim.j_max, precision)
    if lim.j_max == 0 and sol.status != Status.INVALID_INPUT:
        assert np.all(sol.jerk == 0)


# ================================================================== Vehicle config

_VEHICLE_FILES = [
    ("truncated", "{", "not valid JSON"),
    ("empty", "", "not valid JSON"),
    ("trailing-comma", '{"f_min": 2,}', "not valid JSON"),
    ("array", "[1, 2]", "mapping"),
    ("number", "3", "mapping"),
    ("string", '"f_min"', "mapping"),
    ("null", "null", "mapping"),
    ("NaN", '{"f_min": NaN}', "f_min is NaN"),
    ("Infinity", '{"f_max": Infinity}', "f_max must be finite"),
    ("-Infinity", '{"omega_max": -Infinity}', "omega_max must be finite"),
    ("1e999", '{"g": 1e999}', "g must be finite"),
    ("unknown-key", '{"mass": 1.2}', "unknown vehicle config key.*mass"),
    ("wrong-case-key", '{"F_MIN": 2}', "unknown vehicle config key.*F_MIN"),
    ("string-value", '{"f_min": "2"}', "f_min must be a real number"),
    ("bool-value", '{"f_min": true}', "f_min must be a real number"),
    ("null-value", '{"f_min": null}', "f_min must be a real number"),
    ("object-value", '{"f_min": {"a": 1}}', "f_min must be a real number"),
    ("list-value", '{"f_min": [2]}', "f_min must be a real number"),
    ("inverted-thrust", '{"f_min": 15, "f_max": 12}', "f_max .* must be > f_min"),
    ("f_min-above-g", '{"f_min": 10}', "f_min .* must be < g"),
    ("f_max-below-g", '{"f_max": 9}', "f_max .* must be > g"),
    ("zero-rate", '{"omega_max": 0}', "omega_max must be > 0"),
    ("negative-rate", '{"omega_max": -1}', "omega_max must be > 0"),
    ("zero-speed", '{"v_max_xy": 0}', "v_max_xy must be > 0"),
    ("negative-vz", '{"v_max_z": -1}', "v_max_z must be > 0"),
    ("zero-g", '{"g": 0}', "g must be > 0"),
    ("negative-g", '{"g": -9.81}', "g must be > 0"),
    ("share-0", '{"horizontal_share": 0}', "horizontal_share"),
    ("share-1", '{"horizontal_share": 1}', "horizontal_share"),
    ("share-1.5", '{"horizontal_share": 1.5}', "horizontal_share"),
    ("inverted-box", '{"p_min": [5, 0, 0], "p_max": [0, 0, 0]}', r"p_min\[0\]"),
    ("empty-box", '{"p_max": [-1e999, 0, 0]}', "empty"),
    ("box-length-2", '{"p_min": [0, 0]}', "p_min must be a sequence of 3"),
    ("box-string", '{"p_min": "000"}', "p_min must be a sequence of 3"),
    ("box-text-entry", '{"p_min": ["a", 0, 0]}', r"p_min\[0\] must be a real number"),
    ("box-nan-entry", '{"p_max": [NaN, 0, 0]}', r"p_max\[0\] is NaN"),
    ("duplicate-key", '{"f_min": 2, "f_min": 30}', "f_min"),
]


#: a vehicle file gives every limit that decides whether it flies (Vehicle.FILE_REQUIRED):
#: each case above is completed with the report airframe's values for the required fields it
#: does not set itself, so that it tests its own rule
_REQUIRED_BASE = {"f_min": 5.0, "f_max": 20.0, "omega_max": 20.0, "v_max_xy": 3.0,
                  "v_max_z": 2.0}


def _complete(text: str) -> str:
    t = text.strip()
    if not (t.startswith("{") and t.endswith("}")):
        return text
    given = set(re.findall(r'"([^"]+)"\s*:', t))
    base = ", ".join(f'"{k}": {v}' for k, v in _REQUIRED_BASE.items() if k not in given)
    body = t[1:].lstrip()
    if not base:
        return t
    return "{" + base + ("" if body.startswith("}") else ", ") + body


_PARTIAL_VEHICLE_FILES = [
    ("partial-f_max-only", '{"f_max": 25}', "missing field.*f_min.*omega_max"),
    ("empty-object", "{}", "missing field"),
    ("metadata-only", '{"name": "quad"}', "missing field"),
    ("metadata-not-string", '{"name": 5, "f_min": 5, "f_max": 20, "omega_max": 20, '
                            '"v_max_xy": 3, "v_max_z": 2}', "'name' must be a string"),
    ("misspelt-required", '{"f_min": 5, "fmax": 20}', "unknown vehicle config key.*fmax"),
]


@pytest.mark.parametrize("text, match", [c[1:] for c in _PARTIAL_VEHICLE_FILES],
                         ids=[c[0] for c in _PARTIAL_VEHICLE_FILES])
def test_partial_vehicle_file_is_refused_naming_the_missing_fields(tmp_path, text, match):
    """A vehicle file describes one airframe: a partial file is refused naming the missing
    fields instead of being filled in from another airframe's numbers (the defaults')."""
    f = tmp_path / "vehicle.json"
    f.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        Vehicle.from_json(f)
    assert str(f) in str(err.value)


@pytest.mark.parametrize("text, match", [c[1:] for c in _VEHICLE_FILES],
                         ids=[c[0] for c in _VEHICLE_FILES])
def test_bad_vehicle_file(tmp_path, text, match):
    f = tmp_path / "vehicle.json"
    f.write_text(_complete(text))
    with pytest.raises(ValueError, match=match) as err:
        Vehicle.from_json(f)
    assert str(f) in str(err.value), "the message must name the file"


def test_vehicle_file_not_utf8_names_the_file(tmp_path):
    f = tmp_path / "vehicle.json"
    f.write_bytes(b"\xff\xfe{\x00")
    with pytest.raises(ValueError) as err:
        Vehicle.from_json(f)
    assert str(f) in str(err.value), f"the message must name the file, got: {err.value}"


@pytest.mark.parametrize("d", [[("f_min", 2.0)], "f_min=2", None, 3.0],
                         ids=["pairs", "str", "None", "float"])
def test_vehicle_from_dict_non_mapping(d):
    with pytest.raises(ValueError, match="mapping"):
        Vehicle.from_dict(d)


# ================================================================== paths

_PATHS = [
    ("line-length-0", lambda: qp.Line((0, 0, 0), (1, 0, 0), 0), "length"),
    ("line-length-neg", lambda: qp.Line((0, 0, 0), (1, 0, 0), -1), "length"),
    ("line-length-nan", lambda: qp.Line((0, 0, 0), (1, 0, 0), NAN), "length"),
    ("line-length--inf", lambda: qp.Line((0, 0, 0), (1, 0, 0), -INF), "length"),
    ("line-direction-zero", lambda: qp.Line((0, 0, 0), (0, 0, 0), 1), "direction"),
    ("line-direction-nan", lambda: qp.Line((0, 0, 0), (NAN, 1, 0), 1), "direction"),
    ("line-start-nan", lambda: qp.Line((0, NAN, 0), (1, 0, 0), 1), "start"),
    ("line-start-inf", lambda: qp.Line((INF, 0, 0), (1, 0, 0), 1), "start"),
    ("line-start-2d", lambda: qp.Line((0, 0), (1, 0, 0), 1), "start"),
    ("line-start-text", lambda: qp.Line("abc", (1, 0, 0), 1), "start"),
    ("line-start-far", lambda: qp.Line((2e6, 0, 0), (1, 0, 0), 1), "start"),
    ("circle-radius-0", lambda: qp.Circle((0, 0, 0), 0), "radius"),
    ("circle-radius-neg", lambda: qp.Circle((0, 0, 0), -1), "radius"),
    ("circle-radius-nan", lambda: qp.Circle((0, 0, 0), NAN), "radius"),
    ("circle-radius-inf", lambda: qp.Circle((0, 0, 0), INF), "radius"),
    ("circle-radius-huge", lambda: qp.Circle((0, 0, 0), 1e7), "radius"),
    ("circle-radius-tiny", lambda: qp.Circle((0, 0, 0), 1e-4), "radius"),
    ("circle-radius-bool", lambda: qp.Circle((0, 0, 0), True), "radius"),
    ("circle-center-inf", lambda: qp.Circle((0, INF, 0), 1), "center"),
    ("circle-clockwise-str", lambda: qp.Circle((0, 0, 0), 1, clockwise="yes"), "clockwise"),
    ("sine-wavelength-0", lambda: qp.Sine((0, 0, 0), (1, 0, 0), 1, 0, 10), "wavelength"),
    ("sine-wavelength-nan", lambda: qp.Sine((0, 0, 0), (1, 0, 0), 1, NAN, 10), "wavelength"),
    ("sine-slope", lambda: qp.Sine((0, 0, 0), (1, 0, 0), 100, 1, 10), "slope"),
    ("sine-vertical", lambda: qp.Sine((0, 0, 0), (0, 0, 1), 1, 10, 10), "horizontal"),
    ("sine-length-0", lambda: qp.Sine((0, 0, 0), (1, 0, 0), 1, 10, 0), "length"),
    ("sine-length-inf", lambda: qp.Sine((0, 0, 0), (1, 0, 0), 1, 10, INF), "length"),
    ("sine-amplitude-nan", lambda: qp.Sine((0, 0, 0), (1, 0, 0), NAN, 10, 10), "amplitude"),
    ("polyline-empty", lambda: qp.Polyline([]), "points"),
    ("polyline-one-point", lambda: qp.Polyline([(0, 0, 0)]), "at least 2"),
    ("polyline-all-duplicates", lambda: qp.Polyline([(1, 2, 3)] * 4), "distinct"),
    ("polyline-nan", lambda: qp.Polyline([(0, 0, 0), (1, NAN, 0)]), r"points\[1\]"),
    ("polyline-inf", lambda: qp.Polyline([(0, 0, 0), (1, 0, -INF)]), r"points\[1\]"),
    ("polyline-2d", lambda: qp.Polyline([(0, 0), (1, 1)]), "shape"),
    ("polyline-ragged", lambda: qp.Polyline([(0, 0, 0), (1, 0)]), "points"),
    ("polyline-text", lambda: qp.Polyline([("a", 0, 0), (1, 1, 1)]), "points"),
    ("polyline-far", lambda: qp.Polyline([(0, 0, 0), (2e6, 0, 0)]), r"points\[1\]"),
    ("polyline-too-short", lambda: qp.Polyline([(0, 0, 0), (1e-4, 0, 0)]), "length"),
    ("polyline-None", lambda: qp.Polyline(None), "points"),
    ("polyline-closed-str", lambda: qp.Polyline([(0, 0, 0), (1, 0, 0)], closed="yes"), "closed"),
    ("polyline-tolerance-nan",
     lambda: qp.Polyline([(0, 0, 0), (1, 0, 0)], corner_tolerance=NAN), "corner_tolerance"),
    ("polyline-tolerance-inf",
     lambda: qp.Polyline([(0, 0, 0), (1, 0, 0)], corner_tolerance=INF), "corner_tolerance"),
    ("polyline-tolerance-negative",
     lambda: qp.Polyline([(0, 0, 0), (1, 0, 0)], corner_tolerance=-0.1), "corner_tolerance"),
    ("polyline-tolerance-text",
     lambda: qp.Polyline([(0, 0, 0), (1, 0, 0)], corner_tolerance="x"), "corner_tolerance"),
    ("point_at-nan", lambda: qp.Circle((0, 0, 0), 5).point_at(NAN), "progress"),
]


@pytest.mark.parametrize("make, match", [c[1:] for c in _PATHS], ids=[c[0] for c in _PATHS])
def test_bad_path(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_polyline_consecutive_duplicates_are_kept_and_flown():
    """Duplicate waypoints are legal (the C guidance skips zero-length segments)."""
    poly = qp.Polyline([(0, 0, 2), (0, 0, 2), (10, 0, 2), (10, 0, 2), (10, 10, 2)])
    assert poly.length == pytest.approx(20.0)
    ctrl = Controller(_vehicle(), poly, L=3.0, initial_position=(0, 1, 2))
    for _ in range(5):
        cmd = ctrl.step((0, 1, 2), (0, 0, 0), (0, 0, 0), np.eye(3))
        assert np.isfinite(cmd.thrust) and np.all(np.isfinite(cmd.body_rates))


# ================================================================== CSV waypoints

_CSV = [
    ("no-header", "1,2,3\n4,5,6\n", "header lacks"),
    ("missing-z-column", "x,y\n1,2\n3,4\n", "header lacks column.*z"),
    ("empty-file", "", "missing header"),
    ("header-only", "x,y,z\n", "fewer than 2"),
    ("text-value", "x,y,z\n1,2,a\n3,4,5\n", "row 2.*not a number"),
    ("nan-value", "x,y,z\n1,2,3\nnan,4,5\n", "row 3.*not finite"),
    ("inf-value", "x,y,z\n1,2,inf\n3,4,5\n", "row 2.*not finite"),
    ("missing-value", "x,y,z\n1,2\n3,4,5\n", "row 2.*missing value"),
    ("empty-cell", "x,y,z\n1,,3\n3,4,5\n", "row 2.*missing value.*y"),
    ("single-row", "x,y,z\n1,2,3\n", "fewer than 2"),
    ("all-duplicates", "x,y,z\n1,2,3\n1,2,3\n1,2,3\n", "fewer than 2 distinct"),
    ("far", "x,y,z\n1e7,0,0\n0,0,0\n", "row 2.*exceeds"),
    ("semicolons", "x;y;z\n1;2;3\n4;5;6\n", "header lacks"),
    ("too-short", "x,y,z\n0,0,0\n0,0,1e-5\n", "total length"),
]


@pytest.mark.parametrize("text, match", [c[1:] for c in _CSV], ids=[c[0] for c in _CSV])
def test_bad_waypoints_csv(tmp_path, text, match):
    f = tmp_path / "wp.csv"
    f.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        qp.load_waypoints_csv(f)
    assert str(f) in str(err.value)


@pytest.mark.parametrize("kind", ["missing-file", "directory", "not-utf8"])
def test_unreadable_waypoints_csv_names_the_file(tmp_path, kind):
    f = {"missing-file": tmp_path / "nope.csv", "directory": tmp_path,
         "not-utf8": tmp_path / "bin.csv"}[kind]
    if kind == "not-utf8":
        f.write_bytes(b"x,y,z\n\xff\xfe,1,2\n3,4,5\n")
    with pytest.raises(ValueError) as err:
        qp.load_waypoints_csv(f)
    assert str(f) in str(err.value), f"the message must name the file, got: {err.value}"


@pytest.mark.parametrize("text, n_points, dropped", [
    ("x,y,z\n1,2,3\n1,2,3\n4,5,6\n", 2, 1),                  # consecutive duplicate dropped
    ("t,Z,y,X\n0,1,2,3\n1,4,5,6\n", 2, 0),                   # any order, case, extra columns
    (" x , y , z \n 1 , 2 , 3 \n 4 , 5 , 6 \n", 2, 0),       # spaces
    ("x,y,z\n\n1,2,3\n\n4,5,6\n\n", 2, 0),                   # blank lines
    ("x,y,z\n0,0,0\n1,0,0\n0,0,0\n", 3, 0),                  # non-consecutive repeat kept
], ids=["consecutive-duplicate", "column-order", "spaces", "blank-lines", "revisit"])
def test_unusual_but_valid_waypoints_csv(tmp_path, text, n_points, dropped):
    f = tmp_path / "wp.csv"
    f.write_text(text)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        poly = qp.load_waypoints_csv(f)
    assert len(poly.points) == n_points and poly.dropped_duplicates == dropped
    assert (len(w) > 0) == (dropped > 0)


# ================================================================== Controller

def _vehicle() -> Vehicle:
    from firmware_sim.scenarios import report_vehicle
    return report_vehicle()


CIRCLE = qp.Circle((0.0, 0.0, 2.0), 20.0)
START = (15.0, 0.0, 2.0)
GOOD = [((15.0 + 0.1 * k, 0.2 * k, 2.0), (0.5, 1.0, 0.0), (0.0, 0.2, 0.0), np.eye(3))
        for k in range(4)]


@pytest.mark.parametrize("L", [0.0, -1.0, NAN, INF, -INF, 1e-4, 1e7, "x", True],
                         ids=["0", "-1", "nan", "inf", "-inf", "below-MIN_SIZE",
                              "above-MAX_COORD", "str", "bool"])
def test_controller_bad_lookahead(L):
    """L must be rejected at construction (with the C guidance's own range), not at the
    first step of the flight. None means the instance's default (5 m)."""
    with pytest.raises(ValueError, match="L|lookahead"):
        Controller(_vehicle(), CIRCLE, L=L, initial_position=START)
    assert Controller(_vehicle(), CIRCLE, L=None, initial_position=START).L == 5.0


@pytest.mark.parametrize("option, value, rule", [
    ("pos_blend", 1.5, r"\[0, 1\]"), ("pos_blend", -0.1, r"\[0, 1\]"),
    ("vel_blend", NAN, r"\[0, 1\]"), ("acc_blend", 2.0, r"\[0, 1\]"),
    ("disturbance_gain", 13.0, r"\[0, 12.5\] 1/s"), ("disturbance_gain", -1.0, "1/dt"),
    ("damping_lead_v", -0.1, ">= 0"), ("damping_lead_a", INF, ">= 0"),
    ("ff_lead_v", NAN, "finite"), ("ff_lead_a", -INF, "finite"),
    ("yaw_gain", -1.0, ">= 0"), ("yaw_min_distance", NAN, ">= 0"),
    ("speed_margin", -0.2, ">= 0"), ("rate_lead", 1.5, r"\[0, 1\] s"),
    ("cruise_speed", INF, ">= 0"), ("speed_floor", 2.0, r"\[0, 1\]"),
])
def test_controller_bad_flight_option(option, value, rule):
    """Every option of the flight step is checked by the C config check in the instance's
    real type; the error names the option, its value and the rule."""
    with pytest.raises(ValueError, match=option) as exc:
        Controller(_vehicle(), CIRCLE, initial_position=START, **{option: value})
    assert exc.match(rule)


_YAW_RATE_RULE = r"finite, > 0 and <= omega_max"
_YAW_ACCEL_RULE = r"finite and > 0"
BAD_YAW_LIMITS = [("yaw_rate_max", NAN, _YAW_RATE_RULE), ("yaw_rate_max", INF, _YAW_RATE_RULE),
                  ("yaw_rate_max", -INF, _YAW_RATE_RULE), ("yaw_rate_max", 0.0, _YAW_RATE_RULE),
                  ("yaw_rate_max", -1.0, _YAW_RATE_RULE), ("yaw_rate_max", 25.0, _YAW_RATE_RULE),
                  ("yaw_accel_max", NAN, _YAW_ACCEL_RULE), ("yaw_accel_max", INF, _YAW_ACCEL_RULE),
                  ("yaw_accel_max", 0.0, _YAW_ACCEL_RULE), ("yaw_accel_max", -1.0, _YAW_ACCEL_RULE)]
YAW_IDS = [f"{o}-{v}" for o, v, _ in BAD_YAW_LIMITS]


@pytest.mark.parametrize("option, value, rule", BAD_YAW_LIMITS, ids=YAW_IDS)
@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_controller_bad_yaw_limit(option, value, rule, precision):
    """The yaw limits as Controller options (omega_max 20: 25 is above it): a named config
    error naming the option, its value and the rule."""
    assert _vehicle().omega_max == 20.0
    with pytest.raises(ValueError, match=option) as exc:
        Controller(_vehicle(), CIRCLE, initial_position=START, precision=precision,
                   **{option: value})
    assert exc.match(rule)


@pytest.mark.parametrize("option, value, rule", BAD_YAW_LIMITS, ids=YAW_IDS)
def test_vehicle_bad_yaw_limit(option, value, rule):
    with pytest.raises(ValueError, match=option):
        Vehicle(f_min=5.0, f_max=20.0, omega_max=20.0, v_max_xy=3.0, v_max_z=2.0,
                **{option: value})


@pytest.mark.parametrize("option, value, code", [
    (o, v, "CONFIG_YAW_RATE_MAX" if o == "yaw_rate_max" else "CONFIG_YAW_ACCEL_MAX")
    for o, v, _ in BAD_YAW_LIMITS], ids=YAW_IDS)
@pytest.mark.parametrize("prefix", ["qmpc_smooth_f32", "qmpc_report_f64"])
def test_c_bad_yaw_limit_is_a_named_error_and_leaves_the_config(option, value, code, prefix):
    """C: flight_config_default on a vehicle with a bad yaw limit returns the named error and
    leaves the config untouched; flight_config_check on a config with it, the same code."""
    from quadmpc._native import ffi, lib
    from quadmpc.status import Error

    types = prefix.replace("qmpc_smooth_", "qmpc_").replace("qmpc_report_", "qmpc_")
    veh = _vehicle().c_struct(ffi, types + "_")
    setattr(veh, option, value)
    cfg = ffi.new(f"{types}_flight_config_t *")
    ffi.memmove(cfg, b"\x5a" * ffi.sizeof(cfg[0]), ffi.sizeof(cfg[0]))
    before = bytes(ffi.buffer(cfg))
    err = getattr(lib, f"{prefix}_flight_config_default")(veh, cfg)
    assert Error(err).name == code and bytes(ffi.buffer(cfg)) == before
    setattr(veh, option, getattr(_vehicle(), option))
    assert getattr(lib, f"{prefix}_flight_config_default")(veh, cfg) == 0
    setattr(cfg, option, value)
    assert Error(getattr(lib, f"{types}_flight_config_check")(cfg)).name == code


@pytest.mark.parametrize("kwargs, match", [
    ({"yaw_mode": "north"}, "yaw_mode"), ({"yaw_mode": 1}, "yaw_mode"),
    ({"vel_blend": "half"}, "vel_blend"), ({"yaw_gain": True}, "yaw_gain"),
    ({"velocity_blend": 0.5}, "unknown Controller option"),
], ids=["yaw-mode-name", "yaw-mode-int", "blend-str", "gain-bool", "misspelt"])
def test_controller_bad_option_types(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Controller(_vehicle(), CIRCLE, initial_position=START, **kwargs)


def _hover_step_args():
    return (np.array([15.0, 0.0, 2.0]), np.zeros(3), np.zeros(3), np.eye(3))


@pytest.mark.parametrize("kwargs, match", [
    ({"yaw": NAN}, "yaw"), ({"yaw": 100.0}, "yaw"), ({"yaw": "north"}, "yaw"),
    ({"target": (0, 0, 2), "target_velocity": (NAN, 0, 0)}, "target_velocity"),
    ({"target": (0, 0, 2), "target_velocity": (0, 0)}, "target_velocity"),
    ({"target": (0, 0, 2), "target_acceleration": (0, 0, 1e7)}, "target_velocity / "
                                                                "target_acceleration"),
    ({"target_velocity": (1, 0, 0)}, "need a target"),
], ids=["yaw-nan", "yaw-100rad", "yaw-str", "tv-nan", "tv-2d", "ta-huge", "tv-no-target"])
def test_step_bad_yaw_and_target_motion_leave_the_state_untouched(kwargs, match):
    ctrl = Controller(_vehicle(), CIRCLE, initial_position=START)
    ctrl.step(*_hover_step_args())
    memory, guidance = ctrl.memory, bytes(ctrl._ffi.buffer(ctrl.c_structs()["guidance"]))
    with pytest.raises(ValueError, match=match):
        ctrl.step(*_hover_step_args(), **kwargs)
    after = ctrl.memory
    assert all(np.array_equal(memory[k], after[k]) for k in memory)
    assert bytes(ctrl._ffi.buffer(ctrl.c_structs()["guidance"])) == guidance


def test_step_refuses_a_corrupt_memory_and_names_it():
    ctrl = Controller(_vehicle(), CIRCLE, initial_position=START)
    ctrl.step(*_hover_step_args())
    bad = ctrl.memory
    bad["d_hat"] = np.array([0.0, NAN, 0.0])
    ctrl.load_memory(bad)
    with pytest.raises(ValueError, match="the flight memory"):
        ctrl.step(*_hover_step_args())
    with pytest.raises(ValueError, match="p_pred"):
        ctrl.load_memory(dict(bad, p_pred=(0.0, 1.0)))
    ctrl.reset_memory()                          # the documented way out
    assert ctrl.step(*_hover_step_args()).status.name == "SOLVED"


@pytest.mark.parametrize("kwargs, match", [
    ({"precision": "float16"}, "precision"),
    ({"vehicle": "quad"}, "vehicle"),
    ({"path": [(0, 0, 0), (1, 0, 0)]}, "path"),
    ({"attitude_gain": NAN}, "attitude_gain"),
    ({"attitude_gain": -1.0}, "attitude_gain"),
    ({"initial_position": (NAN, 0, 0)}, "position"),
    ({"initial_position": (0, 0)}, "position"),
], ids=["precision", "vehicle", "path-list", "gain-nan", "gain-negative", "start-nan",
        "start-2d"])
def test_controller_bad_construction(kwargs, match):
    args = dict(vehicle=_vehicle(), path=CIRCLE, L=5.0, initial_position=START)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Controller(**args)


_I = np.eye(3)
_BAD_STEPS = [
    ("p-nan", ((NAN, 0, 2), (0, 1, 0), (0, 0, 0), _I), "p"),
    ("v-inf", ((15, 0, 2), (0, INF, 0), (0, 0, 0), _I), "v"),
    ("a--inf", ((15, 0, 2), (0, 1, 0), (0, 0, -INF), _I), "a"),
    ("R-nan", ((15, 0, 2), (0, 1, 0), (0, 0, 0), np.full((3, 3), NAN)), "R"),
    ("R-inf", ((15, 0, 2), (0, 1, 0), (0, 0, 0), np.diag([1.0, INF, 1.0])), "R"),
    ("p-shape-2", ((15, 0), (0, 1, 0), (0, 0, 0), _I), "p"),
    ("p-shape-4", ((15, 0, 2, 0), (0, 1, 0), (0, 0, 0), _I), "p"),
    ("p-shape-3x1", (np.zeros((3, 1)), (0, 1, 0), (0, 0, 0), _I), "p"),
    ("v-shape-3x3", ((15, 0, 2), _I, (0, 0, 0), _I), "v"),
    ("R-shape-3", ((15, 0, 2), (0, 1, 0), (0, 0, 0), (1, 0, 0)), "R"),
    ("R-shape-9", ((15, 0, 2), (0, 1, 0), (0, 0, 0), np.eye(3).ravel()), "R"),
    ("R-shape-2x2", ((15, 0, 2), (0, 1, 0), (0, 0, 0), np.eye(2)), "R"),
    ("p-None", (None, (0, 1, 0), (0, 0, 0), _I), "p"),
    ("p-text", ("abc", (0, 1, 0), (0, 0, 0), _I), ""),
    ("p-complex", ((15 + 1j, 0, 2), (0, 1, 0), (0, 0, 0), _I), ""),
    ("p-beyond-guidance-range", ((2e6, 0, 2), (0, 1, 0), (0, 0, 0), _I), "guidance|position"),
]


def _same_command(c1, c2):
    assert c1.thrust == c2.thrust and c1.progress == c2.progress
    assert c1.cross_track == c2.cross_track and c1.guidance_mode == c2.guidance_mode
    for f in ("body_rates", "jerk", "acc_cmd", "target"):
        np.testing.assert_array_equal(getattr(c1, f), getattr(c2, f))


def _fly_with_interruption(precision, bad):
    """Controller A: good, good, BAD, good, good. Controller B (never saw the bad input):
    good, good, good, good. Returns (A's outcome of the bad step, A's and B's commands)."""
    a = Controller(_vehicle(), CIRCLE, L=5.0, precision=precision, initial_position=START)
    b = Controller(_vehicle(), CIRCLE, L=5.0, precision=precision, initial_position=START)
    out_a, out_b = [], []
    for k in range(2):
        out_a.append(a.step(*GOOD[k]))
        out_b.append(b.step(*GOOD[k]))
    try:
        outcome = a.step(*bad)
    except ValueError as exc:
        outcome = exc
    for k in range(2, 4):
        out_a.append(a.step(*GOOD[k]))
        out_b.append(b.step(*GOOD[k]))
    return outcome, out_a, out_b


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("bad, match", [c[1:] for c in _BAD_STEPS], ids=[c[0] for c in _BAD_STEPS])
def test_controller_bad_step_raises_and_leaves_progress_unchanged(precision, bad, match):
    outcome, out_a, out_b = _fly_with_interruption(precision, bad)
    assert isinstance(outcome, ValueError), f"expected ValueError, got {outcome!r}"
    if match:
        assert re.search(match, str(outcome)), str(outcome)
    for c1, c2 in zip(out_a, out_b):
        _same_command(c1, c2)


_ABSURD = [
    ("a-1e20", ((15, 0, 2), (0, 1, 0), (1e20, 0, 0), _I)),
    ("a-1e30", ((15, 0, 2), (0, 1, 0), (0, 0, 1e30), _I)),
    ("a-1e200", ((15, 0, 2), (0, 1, 0), (0, 0, 1e200), _I)),
    ("v-1e30", ((15, 0, 2), (0, 1e30, 0), (0, 0, 0), _I)),
    ("v-1e39", ((15, 0, 2), (0, 1e39, 0), (0, 0, 0), _I)),
    ("p-z-1e39", ((15, 0, 1e39), (0, 1, 0), (0, 0, 0), _I)),
    ("R-zero", ((15, 0, 2), (0, 1, 0), (0, 0, 0), np.zeros((3, 3)))),
    ("R-scaled-1e30", ((15, 0, 2), (0, 1, 0), (0, 0, 0), 1e30 * _I)),
    ("R-not-rotation", ((15, 0, 2), (0, 1, 0), (0, 0, 0), np.full((3, 3), 5.0))),
]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("bad", [c[1] for c in _ABSURD], ids=[c[0] for c in _ABSURD])
def test_controller_absurd_finite_estimate_gives_safe_command(precision, bad):
    """Finite garbage from an estimator: either rejected (ValueError / INVALID_INPUT, then
    progress unchanged) or a command the autopilot can apply -- never Inf/NaN thrust or
    rates."""
    with np.errstate(over="ignore"):
        outcome, out_a, out_b = _fly_with_interruption(precision, bad)
    if isinstance(outcome, ValueError):
        rejected = True
    else:
        assert np.isfinite(outcome.thrust) and outcome.thrust > 0, outcome.thrust
        assert np.all(np.isfinite(outcome.body_rates)), outcome.body_rates
        assert np.all(np.isfinite(outcome.jerk)) and np.all(np.isfinite(outcome.acc_cmd))
        rejected = outcome.status == Status.INVALID_INPUT
    if rejected:
        for c1, c2 in zip(out_a, out_b):
            _same_command(c1, c2)


# ================================================================== CLI

@pytest.fixture(scope="module")
def cli_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    files = {"bad_json": "{", "unknown_key": '{"mass": 1}', "nan_vehicle": '{"f_min": NaN}',
             "text_csv": "x,y,z\n1,2,a\n3,4,5\n", "one_row_csv": "x,y,z\n1,2,3\n",
             "no_z_csv": "x,y\n1,2\n3,4\n"}
    out = {}
    for name, text in files.items():
        p = d / (name + (".csv" if name.endswith("csv") else ".json"))
        p.write_text(text)
        out[name] = str(p)
    out["missing"] = str(d / "does-not-exist.json")
    out["a_file"] = out["bad_json"]
    return out


_CLI = [
    ("duration-negative", ["--duration", "-1"], "duration"),
    ("duration-zero", ["--duration", "0"], "duration"),
    ("duration-nan", ["--duration", "nan"], "duration"),
    ("duration-inf", ["--duration", "inf"], "duration"),
    ("duration-text", ["--duration", "long"], "duration"),
    ("duration-below-one-step", ["--duration", "1e-9"], "duration"),
    ("radius-zero", ["--radius", "0"], "radius"),
    ("radius-negative", ["--radius", "-5"], "radius"),
    ("radius-nan", ["--radius", "nan"], "radius"),
    ("radius-inf", ["--radius", "inf"], "radius"),
    ("radius-huge", ["--radius", "1e7", "--duration", "0.16"], "radius"),
    ("radius-tiny", ["--radius", "1e-4", "--duration", "0.16"], "radius"),
    ("lookahead-zero", ["--lookahead", "0"], "lookahead"),
    ("lookahead-negative", ["--lookahead", "-1"], "lookahead"),
    ("lookahead-nan", ["--lookahead", "nan"], "lookahead"),
    ("lookahead-tiny", ["--lookahead", "1e-5", "--duration", "0.16"], "lookahead"),
    ("lookahead-huge", ["--lookahead", "1e7", "--duration", "0.16"], "lookahead"),
    ("path-unknown", ["--path", "spiral"], "path"),
    ("waypoints-without-file", ["--path", "waypoints"], "waypoints"),
    ("waypoints-missing-file", ["--path", "waypoints", "--waypoints", "{missing}"],
     "does not exist"),
    ("waypoints-text", ["--path", "waypoints", "--waypoints", "{text_csv}"], "not a number"),
    ("waypoints-one-row", ["--path", "waypoints", "--waypoints", "{one_row_csv}"],
     "fewer than 2"),
    ("waypoints-no-z", ["--path", "waypoints", "--waypoints", "{no_z_csv}"], "column"),
    ("vehicle-bad-json", ["--vehicle", "{bad_json}"], "not valid JSON"),
    ("vehicle-unknown-key", ["--vehicle", "{unknown_key}"], "unknown vehicle config key"),
    ("vehicle-nan", ["--vehicle", "{nan_vehicle}"], "NaN"),
    ("vehicle-missing-file", ["--vehicle", "{missing}"], "does not exist"),
    ("precision-unknown", ["--precision", "float16"], "precision"),
    ("seed-text", ["--seed", "x"], "seed"),
    ("seed-negative", ["--seed", "-1", "--duration", "0.16"], "seed"),
    ("wind-negative", ["--wind", "-1", "--duration", "0.16"], "wind"),
    ("wind-nan", ["--wind", "nan", "--duration", "0.16"], "wind"),
    ("wind-inf", ["--wind", "inf", "--duration", "0.16"], "wind"),
    ("out-is-a-file", ["--out", "{a_file}"], "file"),
    ("unknown-option", ["--speed", "3"], "No such option"),
]


@pytest.mark.parametrize("argv, match", [c[1:] for c in _CLI], ids=[c[0] for c in _CLI])
def test_cli_sim_bad_option(tmp_path, cli_files, argv, match):
    from click.testing import CliRunner

    from quadmpc_tools.cli import main

    argv = [a.format(**cli_files) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    result = CliRunner().invoke(main, ["sim", *argv])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    assert not crashed, (f"uncaught {type(result.exception).__name__}: {result.exception} "
                         f"(expected a usage error naming {match!r})")
    assert result.exit_code != 0, f"accepted: {argv}\n{result.output[-500:]}"
    assert re.search(match, result.output, re.IGNORECASE), result.output

