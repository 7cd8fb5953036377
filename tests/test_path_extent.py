"""The float32 range on the whole path (docs/guidance.md, "Accepted sizes").

Rule: every point within the lookahead L of the path lies inside the precision's coordinate
range (float32 1e4 m, float64 1e6 m), checked on a box that holds the path: a line's two ends
(a ray's start), a circle's centre +- radius, a sine's centre line +- |amplitude|, every
polyline point (a Parametric path is a polyline). The C path check refuses a path whose box
leaves the range (QMPC_ERR_PATH_EXTENT); with L (``qmpc_<p>_path_check_lookahead``, the
guidance update) the box padded by L. ``Controller`` refuses it up front naming the path and
the float32 range; ``quadmpc sim`` as a usage error naming the option and the waypoint file.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import quadmpc
from quadmpc import ArgumentError, Controller, Error, Vehicle
from quadmpc import paths as qp
from quadmpc_tools.cli import main

from c_guidance import CGuidance

M32 = qp.guidance_limits("float32")["max_coord"]
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
lib = quadmpc.packaged().lib


def check_lookahead(path: qp.Path, precision: str, L: float) -> int:
    c = CGuidance(path, precision)
    return c.fn("path_check_lookahead")(c.c_path, L)


def controller(path, precision="float32", L=5.0, start=None):
    if start is None:
        start = path.point_at(0.0)
    return Controller(Vehicle(), path, L=L, precision=precision, initial_position=start)


EDGE_PATHS = [
    ("line 9990 + 100", qp.Line((9990, 0, 2), (1, 0, 0), 100)),
    ("circle 9990 r 20", qp.Circle((9990, 0, 2), 20)),
    ("line toward -x", qp.Line((-9950, 0, 2), (-1, 0.2, 0), 80)),
    ("sine 9900 + 200", qp.Sine((9900, 0, 2), (1, 0, 0), 2.0, 40.0, 200)),
    ("sine lateral", qp.Sine((0, 9995, 2), (1, 0, 0), 8.0, 40.0, 100)),
    ("polyline", qp.Polyline([(9000, 0, 2), (9997, 0, 2), (9997, 30, 2)])),
    ("parametric", qp.Parametric(lambda t: (9970 + 28 * math.cos(t), 28 * math.sin(t), 2),
                                 0.0, math.pi, 64)),
]


def test_the_error_comes_from_the_binding():
    assert int(Error.PATH_EXTENT) == lib.QMPC_ERR_PATH_EXTENT
    assert quadmpc.error_name(Error.PATH_EXTENT) == "PATH_EXTENT"


@pytest.mark.parametrize("name, path", EDGE_PATHS, ids=[p[0] for p in EDGE_PATHS])
def test_paths_beyond_the_float32_edge_are_refused_up_front(name, path):
    """The measured cases (a line from 9,990 m of length 100, a circle at 9,990 m of radius
    20) and one of each kind: refused by the Controller, naming the path and the float32
    range; float64 flies them."""
    assert check_lookahead(path, "float32", 5.0) == Error.PATH_EXTENT
    with pytest.raises(ArgumentError) as exc:
        controller(path)
    assert exc.value.argument == "path"
    msg = str(exc.value)
    assert "PATH_EXTENT" in msg and "float32 range" in msg, msg
    assert qp.guidance_problem(path, "float32", 5.0)
    assert check_lookahead(path, "float64", 5.0) == Error.OK
    assert qp.guidance_problem(path, "float64", 5.0) is None
    controller(path, "float64")


@pytest.mark.parametrize("precision", ("float32", "float64"))
def test_the_lookahead_pads_the_extent(precision):
    """A circle whose far side is inside the range but less than L from its edge: the path
    alone passes the check, with L it is refused; L inside the edge flies."""
    m = qp.guidance_limits(precision)["max_coord"]
    L = 5.0
    inside = qp.Circle((m - 20 - L / 2, 0, 2), 20)
    assert CGuidance(inside, precision).check() == Error.OK
    assert check_lookahead(inside, precision, L) == Error.PATH_EXTENT
    assert check_lookahead(inside, precision, L / 4) == Error.OK
    with pytest.raises(ArgumentError, match="lookahead L = 5"):
        controller(inside, precision, L)
    ok = qp.Circle((m - 20 - L, 0, 2), 20)
    assert check_lookahead(ok, precision, L) == Error.OK
    c = CGuidance(ok, precision)
    start = np.array([m - 20 - L + 19.0, 0.0, 2.0])
    assert c.init(start) == Error.OK
    pos = start.copy()
    for _ in range(200):                         # a kinematic lap: never out of range
        rc, vtp, *_ = c.update(pos, L)
        assert rc == Error.OK, Error(rc).name
        pos = pos + 0.3 * (vtp - pos)


def test_path_check_lookahead_order():
    """The check's own code first, then LOOKAHEAD, then the extent."""
    bad = CGuidance(qp.Circle((0, 0, 2), 10), "float32")
    bad.c_path.radius = float("nan")
    assert bad.fn("path_check_lookahead")(bad.c_path, 5.0) == Error.PATH_NONFINITE
    edge = qp.Circle((M32 - 12, 0, 2), 10)
    assert check_lookahead(edge, "float32", float("nan")) == Error.LOOKAHEAD
    assert check_lookahead(edge, "float32", 0.01) == Error.LOOKAHEAD
    assert check_lookahead(edge, "float32", 5.0) == Error.PATH_EXTENT
    assert check_lookahead(edge, "float32", 1.0) == Error.OK


def test_a_prepared_polyline_checks_the_segments_it_reads():
    """Prepared, the O(1) per-step check cannot see every point: each segment a step reads is
    checked against the range less L (the Controller checks the whole path before it
    prepares)."""
    pts = [(10.0 * i, 0, 2) for i in range(400)] + [(M32 - 1, 0, 2)]
    plain = CGuidance((pts, False), "float32")
    prep = CGuidance((pts, False), "float32", prepared=True)
    assert plain.check() == Error.OK and prep.prepare_rc == Error.OK
    assert plain.fn("path_check_lookahead")(plain.c_path, 5.0) == Error.PATH_EXTENT
    assert prep.fn("path_check_lookahead")(prep.c_path, 5.0) == Error.PATH_EXTENT
    for c in (plain, prep):
        assert c.init((10, 0, 2)) == Error.OK
    assert plain.update((10, 0, 2), 5.0)[0] == Error.PATH_EXTENT
    assert prep.update((10, 0, 2), 5.0)[0] == Error.OK          # far from the edge: read later
    assert prep.init((M32 - 50, 0, 2)) == Error.OK
    assert prep.update((M32 - 50, 0, 2), 5.0)[0] == Error.PATH_EXTENT
    with pytest.raises(ArgumentError, match="points\\[400\\]"):
        controller(qp.Polyline(pts), start=(10, 0, 2))


@pytest.mark.parametrize("rows, match", [
    ("9990,0,2\n9998,10,2\n", r"points\[1\]"),
    ("0,0,2\n0,9999,2\n", r"points\[1\]"),
    ("-9997,0,2\n-9000,0,2\n", r"points\[0\]"),
])
def test_a_waypoint_file_near_the_float32_edge_names_the_file(tmp_path, rows, match):
    f = tmp_path / "edge waypoints.csv"
    f.write_text("x,y,z\n" + rows)
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["sim", "--path", "waypoints", "--waypoints", str(f),
                                  "--duration", "0.16", "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and "guidance init failed" not in r.output
    flat = " ".join(r.output.split())
    assert "--waypoints" in flat and str(f) in flat and "beyond the float32 range" in flat, flat
    assert __import__("re").search(match, flat), flat
    assert not out.exists()
    r = CliRunner().invoke(main, ["sim", "--path", "waypoints", "--waypoints", str(f),
                                  "--precision", "float64", "--duration", "0.16",
                                  "--out", str(out)])
    assert r.exit_code == 0, r.output


def test_sim_radius_near_the_edge_is_a_usage_error(tmp_path):
    r = CliRunner().invoke(main, ["sim", "--radius", "9996", "--duration", "0.16",
                                  "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "--radius" in r.output and "float32 range" in r.output, r.output


# ----------------------------------------------------------------------------- generated

def flies_or_is_refused(path: qp.Path, L: float):
    """The Controller's verdict against the rule computed here (the box + L against the
    float32 range; 1 mm either side of the edge is either), and the C check agrees."""
    lo, hi, _ = qp.path_extent(path)
    reach = float(np.max(np.maximum(np.abs(lo), np.abs(hi)))) + L
    if abs(reach - M32) < 1e-3:
        return
    code = check_lookahead(path, "float32", L)
    if reach > M32:
        assert code == Error.PATH_EXTENT, (path, reach)
        with pytest.raises(ArgumentError, match="float32 range"):
            controller(path, L=L)
        assert "float32 range" in qp.guidance_problem(path, "float32", L)
    else:
        assert code != Error.PATH_EXTENT, (path, reach)
        if code != Error.OK:
            return      # inside the range, refused by another rule (a path shorter than its L)
        assert qp.guidance_problem(path, "float32", L) is None
        controller(path, L=L)


near = st.floats(9800.0, 9999.0)
sign = st.sampled_from([-1.0, 1.0])
lookahead = st.sampled_from([0.25, 1.0, 5.0, 30.0])


@SETTINGS
@given(x=near, s=sign, length=st.floats(1.0, 300.0), ang=st.floats(-math.pi, math.pi),
       L=lookahead, axis=st.integers(0, 2))
def test_generated_lines(x, s, length, ang, L, axis):
    o = np.zeros(3)
    o[axis] = s * x
    d = np.array([math.cos(ang), math.sin(ang), 0.3 * math.sin(3 * ang)])
    flies_or_is_refused(qp.Line(o, d, length), L)


@SETTINGS
@given(x=near, s=sign, r=st.floats(0.5, 200.0), L=lookahead, axis=st.integers(0, 1),
       z=st.floats(-9999.0, 9999.0))
def test_generated_circles(x, s, r, L, axis, z):
    c = [0.0, 0.0, z]
    c[axis] = s * (x - r)
    flies_or_is_refused(qp.Circle(c, r), L)


@SETTINGS
@given(x=near, s=sign, amp=st.floats(0.0, 20.0), length=st.floats(10.0, 300.0),
       ang=st.floats(-math.pi, math.pi), L=lookahead, axis=st.integers(0, 1))
def test_generated_sines(x, s, amp, length, ang, L, axis):
    o = [0.0, 0.0, 2.0]
    o[axis] = s * x
    flies_or_is_refused(qp.Sine(o, (math.cos(ang), math.sin(ang), 0.0), amp, 200.0, length), L)


@SETTINGS
@given(pts=st.lists(st.tuples(st.floats(-10000.0, 10000.0), st.floats(-10000.0, 10000.0),
                              st.floats(-100.0, 100.0)), min_size=2, max_size=6),
       L=lookahead)
def test_generated_polylines(pts, L):
    try:
        path = qp.Polyline(pts)
    except ArgumentError:
        return                                     # too few distinct points, too long
    if path.length > qp.guidance_limits("float32")["max_length"]:
        return                                     # refused by its length (PATH_RANGE)
    flies_or_is_refused(path, L)


@SETTINGS
@given(cx=near, s=sign, r=st.floats(1.0, 100.0), L=lookahead)
def test_generated_parametric_paths(cx, s, r, L):
    path = qp.Parametric(lambda t: (s * (cx - r) + r * math.cos(t), r * math.sin(t), 2.0),
                         0.0, 1.5 * math.pi, 48)
    flies_or_is_refused(path, L)
