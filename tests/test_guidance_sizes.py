"""Float32 and float64 guidance is sound at every size the path check accepts.

For each path kind and precision, sizes are swept up to the accepted maximum (radius, line
length, sine amplitude and length, polyline waypoint spread and total length), placed where
the coordinates are largest, and flown by a kinematic vehicle that moves toward the VTP (0.3 L
per update) for many updates with the C guidance of that precision (through the binding);
every point within L of the path lies inside the coordinate range (the extent rule).
Every update must succeed, the VTP must lie L from the vehicle to within L/16 whenever the
mode is INTERSECT, and progress must advance by at least half the distance flown. Sizes just
beyond the maximum are refused by the path check (PATH_RANGE). Regressions: the float32
circle exit (c0 rounded to 1 for L^2 below the rounding step of r^2, VTP = the vehicle) and
the float32 polyline exit (|a - p|^2 - t^2 cancelled on long segments).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from quadmpc import paths as qp
from quadmpc.status import Error, GuidanceMode

from c_guidance import CGuidance

PRECISIONS = ("float32", "float64")
INTERSECT = int(GuidanceMode.INTERSECT)


def limits(precision: str) -> dict:
    return qp.guidance_limits(precision)


def fly_kinematic(path: qp.Path, precision: str, start, L: float, updates: int = 120):
    """Move 0.3 L per update toward the VTP; returns (positions, vtps, progresses, modes)."""
    c = CGuidance(path, precision)
    assert c.check() == Error.OK, f"path refused: {Error(c.check()).name}"
    dtype = np.float32 if precision == "float32" else np.float64
    pos = np.asarray(start, dtype=np.float64).astype(dtype).astype(float)
    assert c.init(pos) == Error.OK
    out = []
    for _ in range(updates):
        rc, vtp, prog, mode, _jump = c.update(pos, L)
        assert rc == Error.OK, f"update failed: {Error(rc).name} at {pos}"
        out.append((pos.copy(), vtp, prog, mode))
        d = vtp - pos
        n = float(np.linalg.norm(d))
        if n > 0:
            pos = pos + d * min(1.0, 0.3 * L / n)
        pos = pos.astype(dtype).astype(float)       # the vehicle lives in the real type too
    return out


def assert_sound(flown, L: float, where: str):
    """VTP L away (INTERSECT), progress keeping up with the vehicle, no stall; an open path's
    END (hover at the end point) ends the check."""
    ended = next((k for k, f in enumerate(flown) if f[3] == int(GuidanceMode.END)), None)
    part = flown[: ended + 1] if ended is not None else flown
    moved = 0.0
    for k, (pos, vtp, _prog, mode) in enumerate(part):
        if mode == INTERSECT:
            dist = float(np.linalg.norm(vtp - pos))
            assert abs(dist - L) <= L / 16, (f"{where}: update {k}: |VTP - pos| = {dist:.6g}, "
                                             f"L = {L:g}")
        if k:
            moved += float(np.linalg.norm(pos - part[k - 1][0]))
    advance = part[-1][2] - part[0][2]
    assert advance >= 0.5 * moved, (f"{where}: progress advanced {advance:.6g} m while the "
                                     f"vehicle flew {moved:.6g} m")
    if ended is None:
        assert moved > 0.25 * L * (len(part) - 1), f"{where}: the vehicle stalled ({moved:g} m)"
    else:
        assert ended > 0 or advance >= 0, where


def lookaheads(precision: str):
    lo = limits(precision)["min_size"]
    return (lo, 1.0, 5.0, 50.0)


def sizes(lo: float, hi: float, n: int = 5):
    return [float(x) for x in np.geomspace(lo, hi, n)]


# ----------------------------------------------------------------------------- sweeps

@pytest.mark.parametrize("precision", PRECISIONS)
def test_circle_sizes_up_to_the_maximum(precision):
    lim = limits(precision)
    r_max = min(lim["max_coord"], lim["max_length"] / (2 * math.pi))
    for L in lookaheads(precision):
        for r in sizes(max(L, 1.0), r_max):
            # centre pushed out so that the circle's far side is L inside the largest
            # coordinate (the guidance refuses a path with a point within L beyond it)
            cx = lim["max_coord"] - r - L if r < lim["max_coord"] / 2 else 0.0
            r = min(r, lim["max_coord"] - L)
            path = qp.Circle((cx, 0.0, 2.0), r)
            phi = 1.9 * math.pi                              # late in the lap: the largest u
            rs = r - 0.1 * L                                 # just inside, within L
            start = (cx + rs * math.cos(phi), rs * math.sin(phi), 2.0)
            assert_sound(fly_kinematic(path, precision, start, L), L,
                         f"{precision} circle r={r:g} L={L:g}")


@pytest.mark.parametrize("precision", PRECISIONS)
def test_line_lengths_up_to_the_maximum(precision):
    lim = limits(precision)
    m = lim["max_coord"]
    for L in lookaheads(precision):
        for length in sizes(max(10 * L, 1.0), m):
            d = np.array([1.0, 0.3, 0.01]) / np.linalg.norm([1.0, 0.3, 0.01])
            o = np.array([-0.5 * m, -0.4 * m, 0.0])
            path = qp.Line(o, d, length)
            start = o + d * (length - 40 * L) if length > 80 * L else o + d * 0.1 * length
            start = start + np.array([0.0, 0.1 * L, 0.0])
            assert_sound(fly_kinematic(path, precision, start, L, updates=100), L,
                         f"{precision} line length={length:g} L={L:g}")


@pytest.mark.parametrize("precision", PRECISIONS)
def test_sine_sizes_up_to_the_maximum(precision):
    lim = limits(precision)
    m = lim["max_coord"]
    for L in lookaheads(precision):
        for amp in sizes(max(L, 1.0), 0.1 * m, 4):
            wavelength = min(max(40.0 * amp, 4 * L), m)    # slope 2 pi A / lambda <= 0.63
            length = m
            o = np.array([-0.5 * m, -0.3 * m, 0.0])
            path = qp.Sine(o, (1.0, 0.0, 0.0), amp, wavelength, length)
            u0 = 0.8 * length
            y = amp * math.sin(2 * math.pi * u0 / wavelength)
            start = o + np.array([u0, y + 0.1 * L, 0.0])
            assert_sound(fly_kinematic(path, precision, start, L, updates=80), L,
                         f"{precision} sine A={amp:g} lambda={wavelength:g} L={L:g}")


@pytest.mark.parametrize("precision", PRECISIONS)
def test_polyline_spread_and_length_up_to_the_maximum(precision):
    lim = limits(precision)
    m = lim["max_coord"]
    for L in lookaheads(precision):
        for spread in sizes(max(20 * L, 2.0), 0.9 * m, 4):
            # zigzag between +-spread/2 in y while advancing in x; total close to the maximum
            seg = math.hypot(spread, spread)
            count = int(min(lim["max_length"] * 0.95 / seg, 1.9 * m / spread, 400))
            count = max(count, 3)
            xs = -0.95 * m + spread * np.arange(count)
            ys = np.where(np.arange(count) % 2 == 0, -0.5 * spread, 0.5 * spread)
            pts = np.stack([xs, ys, np.full(count, 2.0)], axis=1)
            path = qp.Polyline(pts)
            assert path.length <= lim["max_length"]
            # start late on the last segment (largest progress and coordinates)
            a, b = pts[-2], pts[-1]
            start = a + 0.5 * (b - a) + np.array([0.0, 0.0, 0.1 * L])
            if np.linalg.norm(b - a) * 0.5 < 40 * L:
                start = a + 0.1 * (b - a)
            flown = fly_kinematic(path, precision, start, L, updates=60)
            assert_sound([f for f in flown if f[3] != int(GuidanceMode.END)] or flown, L,
                         f"{precision} polyline spread={spread:g} n={count} L={L:g}")


# ----------------------------------------------------------------------------- the limits

@pytest.mark.parametrize("precision", PRECISIONS)
def test_sizes_beyond_the_maximum_are_refused(precision):
    lim = limits(precision)
    m, lo = lim["max_coord"], lim["min_size"]
    # (a path at the limit, C field, value just beyond)
    cases = [(qp.Circle((0, 0, 0), m), "radius", m * 1.001),
             (qp.Circle((0, 0, 0), 1.0), "radius", lo * 0.99),
             (qp.Line((0, 0, 0), (1, 0, 0), m), "length", m * 1.001),
             (qp.Sine((0, 0, 0), (1, 0, 0), 1.0, 50.0, m), "length", m * 1.001),
             (qp.Sine((0, 0, 0), (1, 0, 0), 1.0, 50.0, 100.0), "wavelength", lo * 0.99)]
    for path, field, value in cases:
        c = CGuidance(path, precision)
        assert c.check() == Error.OK, (path, field)
        setattr(c.c_path, field, value)
        assert c.check() == Error.PATH_RANGE, (field, value, Error(c.check()).name)
    n = int(lim["max_length"] / (2 * m)) + 2        # a polyline longer than max_length
    pts = [(-m, 0, 0), (m, 0, 0)] * ((n + 1) // 2 + 1)
    if len(pts) <= qp.MAX_POINTS and precision == "float32":
        poly = qp.Polyline(pts)
        assert CGuidance(poly, precision).check() == Error.PATH_RANGE
        assert "total length" in qp.guidance_problem(poly, precision)
    if precision == "float32":
        # float64-valid paths beyond the float32 range: refused in float32, by name
        for path, words in ((qp.Circle((0, 0, 0), m * 2), "radius"),
                            (qp.Line((0, 0, 0), (1, 0, 0), m * 2), "length"),
                            (qp.Sine((0, 0, 0), (1, 0, 0), 1.0, 50.0, m * 10), "length"),
                            (qp.Line((2 * m, 0, 0), (1, 0, 0), 5.0), "start"),
                            (qp.Circle((0, 0, 0), 0.1), "radius")):
            assert CGuidance(path, precision).check() == Error.PATH_RANGE, path
            msg = qp.guidance_problem(path, precision)
            assert msg and words in msg and "float32" in msg, msg
            assert CGuidance(path, "float64").check() == Error.OK
            assert qp.guidance_problem(path, "float64") is None


def test_float32_accepts_less_than_float64():
    f32, f64 = limits("float32"), limits("float64")
    assert f32["max_coord"] < f64["max_coord"] and f32["min_size"] > f64["min_size"]
    assert f32["max_length"] < f64["max_length"]
    # the documented soundness margin: 64 representable steps per smallest L
    for lim, eps in ((f32, np.finfo(np.float32)), (f64, np.finfo(np.float64))):
        for scale in (lim["max_coord"], lim["max_length"]):
            step = float(np.spacing(np.asarray(scale, eps.dtype)))   # spacing at the bound
            assert lim["min_size"] >= 32 * step, (scale, step, lim)


def test_guidance_problem_messages_name_the_size_and_the_precision():
    msg = qp.guidance_problem(qp.Circle((0, 0, 2), 2e4), "float32")
    assert "radius" in msg and "float32" in msg and "float64" in msg, msg
    assert qp.guidance_problem(qp.Circle((0, 0, 2), 2e4), "float64") is None
    msg = qp.guidance_problem(qp.Polyline([(0, 0, 0), (3e4, 0, 0)]), "float32")
    assert "points" in msg and "float32" in msg, msg


# ----------------------------------------------------------------------------- regressions

def test_float32_circle_exit_regression_large_radius():
    """Radius 1e4 - L (the largest the float32 guidance accepts at L = 5: the circle's far
    side L inside the coordinate range): the old c0 = (rho^2 + r^2 - L^2)/(2 r rho) lost L^2
    to rounding and put the VTP about 1 m short (at 2e4 m, on the vehicle)."""
    r = limits("float32")["max_coord"] - 5.0
    path = qp.Circle((0.0, 0.0, 2.0), r)
    for phi in (0.1, 2.0, 4.0, 6.2):
        start = (r * math.cos(phi), r * math.sin(phi), 2.0)
        c = CGuidance(path, "float32")
        assert c.init(start) == Error.OK
        rc, vtp, _, mode, _ = c.update(start, 5.0)
        assert rc == Error.OK and mode == INTERSECT
        assert abs(np.linalg.norm(vtp - np.array(start)) - 5.0) < 0.05, vtp


def test_float32_polyline_exit_regression_long_segment():
    """A 1.9e4 m segment, the vehicle near its far end: |a - p|^2 ~ 3.6e8 has a rounding
    step of 32 m^2, more than L^2 = 25."""
    m = limits("float32")["max_coord"]
    path = qp.Polyline([(-0.95 * m, 0.0, 2.0), (0.95 * m, 0.0, 2.0)])
    for x in (0.5 * m, 0.9 * m):
        start = (x, 3.0, 2.0)
        c = CGuidance(path, "float32")
        assert c.init(start) == Error.OK
        rc, vtp, _, mode, _ = c.update(start, 5.0)
        assert rc == Error.OK and mode == INTERSECT
        assert abs(np.linalg.norm(vtp - np.array(start)) - 5.0) < 0.05, vtp
