"""Speed planning along the path and polyline corner tolerance (docs/guidance.md, "Speed
planning"): the C rules called directly, then flown in our simulator (firmware_sim). Every
measured figure is printed (``pytest -s``) before it is asserted."""
from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.closed_loop import COLUMNS, fly_path
from firmware_sim.scenarios import report_vehicle
from quadmpc import paths as qp
from quadmpc._native import ffi, lib
from quadmpc.status import Error, GuidanceMode, Health

LEAD = 0.33291023587934082 + 0.21873510188349282     # smooth: ff_lead_v + damping_lead_v


def plan(cruise=4.0, lead=LEAD, a_lat=5.0, a_brake=5.0, j_max=50.0):
    sp = ffi.new("qmpc_f64_speed_plan_t *")
    sp.cruise, sp.lead, sp.a_lat, sp.a_brake, sp.j_max = cruise, lead, a_lat, a_brake, j_max
    return sp


class Guided:
    """One float64 guidance state over a Path, through the binding."""

    def __init__(self, path: qp.Path, pos):
        self.c_path, self.pts = qp.c_path_struct(ffi, "qmpc_f64_", path.c_fields())
        self.g = ffi.new("qmpc_f64_guidance_t *")
        self.out = ffi.new("qmpc_f64_vtp_t *")
        self.pos = ffi.new("qmpc_f64_real[3]", [float(x) for x in pos])
        assert lib.qmpc_f64_guidance_init(self.g, self.c_path, self.pos) == Error.OK

    def update(self, pos, L):
        self.pos[0:3] = [float(x) for x in pos]
        rc = lib.qmpc_f64_guidance_update(self.g, self.c_path, self.pos, L, self.out)
        assert rc == Error.OK, Error(rc)
        return self.out

    def speed(self, L, sp):
        v = ffi.new("qmpc_f64_real *", -1.0)
        rc = lib.qmpc_f64_guidance_speed(self.g, self.c_path, L, sp, v)
        return rc, v[0]


def corner_path(theta_deg: float, leg: float = 10.0, tol: float = 0.1):
    th = math.radians(theta_deg)
    a, b = np.array([0.0, 0.0, 2.0]), np.array([leg, 0.0, 2.0])
    c = b + leg * np.array([math.cos(th), math.sin(th), 0.0])
    return qp.Polyline([a, b, c], corner_tolerance=tol), b


# ---- the rules, called directly --------------------------------------------------------------
@pytest.mark.parametrize("bad", [math.nan, math.inf, -0.1, 2e6])
def test_bad_corner_tolerance_is_named(bad):
    with pytest.raises(ValueError, match="corner_tolerance"):
        qp.Polyline([[0, 0, 0], [1, 0, 0]], corner_tolerance=bad)
    f = dict(qp.Polyline([[0, 0, 0], [1, 0, 0]]).c_fields(), corner_tolerance=bad)
    c_path, _pts = qp.c_path_struct(ffi, "qmpc_f64_", f)
    assert lib.qmpc_f64_path_check(c_path) == Error.PATH_CORNER_TOLERANCE


@pytest.mark.parametrize("field", ["cruise", "lead", "a_lat", "a_brake", "j_max"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_bad_speed_plan_is_named(field, bad):
    g = Guided(qp.Line((0, 0, 0), (1, 0, 0)), (0, 0, 0))
    g.update((0, 0, 0), 2.0)
    sp = plan()
    setattr(sp, field, bad)
    rc, v = g.speed(2.0, sp)
    assert rc == Error.SPEED_PLAN and v == -1.0      # refused, output untouched


def test_speed_rules_per_kind():
    """Line: L / lead. Circle: sqrt(a_lat r). Sine: sqrt(a_lat / (|A| k^2)). Each also at
    most cruise."""
    sp = plan(cruise=4.0, a_lat=5.0)
    line = Guided(qp.Line((0, 0, 0), (1, 0, 0)), (0, 0, 0))
    line.update((0, 0, 0), 1.0)
    assert line.speed(1.0, sp) == (Error.OK, pytest.approx(1.0 / LEAD))
    assert line.speed(5.0, sp) == (Error.OK, 4.0)
    circle = Guided(qp.Circle((0, 0, 0), 2.0), (2, 0, 0))
    circle.update((2, 0, 0), 1.0)
    assert circle.speed(3.0, sp)[1] == pytest.approx(math.sqrt(5.0 * 2.0))
    sine = Guided(qp.Sine((0, 0, 0), (1, 0, 0), 1.0, 10.0, 100.0), (0, 0, 0))
    sine.update((0, 0, 0), 1.0)
    k = 2 * math.pi / 10.0
    assert sine.speed(3.0, sp)[1] == pytest.approx(math.sqrt(5.0 / (1.0 * k * k)))


def test_polyline_corner_lookahead_and_braking():
    """Approaching a 90-degree corner (tolerance 0.1 m): the sphere stays short of the corner
    until 1.5 ell from it, is ell = tol / sin(45 deg) there, and grows back after it; the
    speed brakes toward v_c = min(ell / lead, sqrt(a_lat r_turn)) and is v_c at the corner."""
    path, corner = corner_path(90.0)
    sp = plan(cruise=4.0, a_lat=5.0, a_brake=5.0, j_max=50.0)
    ell = 0.1 / math.sin(math.radians(45))
    v_c = min(ell / LEAD, math.sqrt(5.0 * max(ell / math.tan(math.radians(45)), 0.1)))
    L = 3.0
    g = Guided(path, (0, 0, 2))
    prev_v = math.inf
    for x in np.arange(0.0, 10.0, 0.05):
        out = g.update((x, 0, 2), L)
        d = 10.0 - x
        want = min(L, max(ell, d - ell / 2))
        assert out.lookahead == pytest.approx(want, abs=1e-9), x
        if out.mode == GuidanceMode.INTERSECT and d > 1.5 * ell:
            assert out.vtp[0] <= 10.0 + 1e-9                  # never past the corner
        rc, v = g.speed(L, sp)
        assert rc == Error.OK and v <= prev_v + 1e-12          # slowing toward the corner
        prev_v = v
        ramp = 4.0 * 5.0 / 50.0
        assert v == pytest.approx(min(4.0, L / LEAD, want / LEAD,
                                      math.sqrt(v_c ** 2 + 2 * 5.0 * max(0.0, d - ramp))),
                                  rel=1e-9), x
    out = g.update(corner, L)
    assert g.speed(L, sp)[1] == pytest.approx(v_c)
    out = g.update(corner + np.array([0.0, 2.0, 0.0]), L)       # 2 m past: growing back
    assert out.lookahead == pytest.approx(min(L, 2.0 - ell / 2))


def test_tolerance_zero_is_plain_nlgl():
    path = qp.Polyline([[0, 0, 0], [10, 0, 0], [10, 10, 0]], corner_tolerance=0.0)
    g = Guided(path, (0, 0, 0))
    for x in np.arange(0.0, 9.01, 0.5):
        out = g.update((x, 0, 0), 3.0)
    assert out.lookahead == 3.0
    np.testing.assert_allclose(list(out.vtp), [10.0, math.sqrt(8.0), 0.0], atol=1e-12)


# ---- flown in firmware_sim -------------------------------------------------------------------
@pytest.mark.parametrize("theta", [90.0, 150.0])
def test_polyline_corner_passed_within_tolerance(theta):
    """A 90- and a 150-degree corner, L = 2 m, float64: the vehicle passes within the corner
    tolerance (0.1 m) of the waypoint, SPEED_LIMITED while it slows, reaches the end, flies
    no relaxed plan beyond a few steps."""
    path, corner = corner_path(theta)
    fl = fly_path(path, report_vehicle(), (0.0, 0.0, 2.0), L=2.0, duration=40.0,
                  precision="float64")
    p = fl.rows[:, 1:4]
    miss = float(np.min(np.linalg.norm(p - corner, axis=1)))
    health = fl.rows[:, COLUMNS.index("health")].astype(int)
    limited = float(np.mean((health & int(Health.SPEED_LIMITED)) != 0))
    print(f"\n  {theta:.0f} deg corner: waypoint passed within {miss:.4f} m (<= 0.1), "
          f"speed-limited steps {limited:.2f}, progress {fl.progress[-1]:.2f} of {path.length:.2f}")
    assert miss <= 0.1
    assert limited > 0.0
    assert fl.progress[-1] >= path.length - 0.1
    assert fl.summary["solver_status_counts"]["INFEASIBLE"] <= 3
    assert fl.summary["thrust_limit_violations"] == fl.summary["rate_limit_violations"] == 0


def test_lookahead_limits_the_speed_and_says_so():
    """A line flown with L below cruise x lead: speed ~ L / lead, SPEED_LIMITED on every step;
    L above it: cruise (0.9 of the axis v_max, the default share, which the carrot's cap
    leaves alone), no flag."""
    veh = report_vehicle()
    cruise = 0.9 * veh.v_max_xy
    for L, limited in ((1.0, True), (5.0, False)):
        fl = fly_path(qp.Line((0, 0, 2), (1, 0, 0), 300.0), veh, (0.0, 0.0, 2.0), L=L,
                      duration=25.0, precision="float64",
                      controller_options={"cruise_speed": cruise})
        health = fl.rows[:, COLUMNS.index("health")].astype(int)
        flag = (health & int(Health.SPEED_LIMITED)) != 0
        v = np.linalg.norm(fl.rows[-50:, 4:7], axis=1).mean()
        print(f"\n  line, cruise {cruise:g} m/s, L {L}: speed {v:.3f} m/s (L / lead {L / LEAD:.3f}), "
              f"limited on {flag.mean():.2f} of the steps")
        assert flag.all() == limited and flag.any() == limited
        assert v == pytest.approx(min(cruise, L / LEAD), rel=0.05)


def figure_eight(corner_tolerance: float = 0.3, n: int = 400):
    """x = 3 sin t, y = 0.725 sin 2t at 2 m: tightest radius 4 (0.725)^2 / 3 = 0.70 m."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    pts = np.c_[3.0 * np.sin(t), 0.725 * np.sin(2 * t), np.full(n, 2.0)]
    return qp.Polyline(pts, closed=True, corner_tolerance=corner_tolerance)


def test_figure_eight_in_firmware_sim():
    """The sampled figure-eight (tightest radius 0.70 m), cruise 4 m/s, L = 2.5 m: a lap and
    more, cross-track rms <= 0.3 m and max <= 0.8 m, never RECOVERING (no freeze)."""
    path = figure_eight()
    fl = fly_path(path, report_vehicle(), tuple(path.points[0]), L=2.5, duration=30.0,
                  precision="float64", controller_options={"cruise_speed": 4.0})
    ct = fl.rows[:, COLUMNS.index("cross_track")]
    health = fl.rows[:, COLUMNS.index("health")].astype(int)
    laps = fl.progress[-1] / path.length
    v = np.linalg.norm(fl.rows[:, 4:6], axis=1)
    print(f"\n  figure-eight (firmware_sim): {laps:.2f} laps in 30 s, cross-track rms "
          f"{np.sqrt(np.mean(ct ** 2)):.3f} max {ct.max():.3f} m, speed mean {v.mean():.2f} "
          f"max {v.max():.2f} m/s")
    assert laps >= 1.0
    assert np.sqrt(np.mean(ct ** 2)) <= 0.3 and ct.max() <= 0.8
    assert not np.any(health & int(Health.RECOVERING))
    assert np.all(np.diff(fl.progress) >= 0)
