"""Tests for quadmpc.vehicle: thrust guarantee of the acceleration boxes, body-rate
guarantee of the jerk box (checked against an independent flatness-map oracle),
input validation and config round trip."""
from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadmpc.limits import AxisLimits
from quadmpc.vehicle import JERK_RATE_GAIN, Vehicle

SEED = 20240611


# ----------------------------------------------------------------- oracles
def thrust_norm(a: np.ndarray, g: float) -> np.ndarray:
    """f = |a - g_vec| with g_vec = (0, 0, -g); a has shape (..., 3)."""
    return np.linalg.norm(a - np.array([0.0, 0.0, -g]), axis=-1)


def body_rates(a: np.ndarray, j: np.ndarray, g: float) -> tuple[np.ndarray, np.ndarray]:
    """(w1, w2) from the differential-flatness map with yaw = 0.

    z_b = t / |t|, t = a - g_vec;  x_c = (cos 0, sin 0, 0);
    y_b = z_b x x_c / |z_b x x_c|;  x_b = y_b x z_b;
    w1 = -(j . y_b) / f,  w2 = (j . x_b) / f.
    """
    a = np.atleast_2d(a)
    j = np.atleast_2d(j)
    t = a + np.array([0.0, 0.0, g])
    f = np.linalg.norm(t, axis=-1)
    z_b = t / f[:, None]
    x_c = np.broadcast_to(np.array([1.0, 0.0, 0.0]), z_b.shape)
    y_b = np.cross(z_b, x_c)
    y_b /= np.linalg.norm(y_b, axis=-1)[:, None]
    x_b = np.cross(y_b, z_b)
    w1 = -np.einsum("ij,ij->i", j, y_b) / f
    w2 = np.einsum("ij,ij->i", j, x_b) / f
    return w1, w2


def rate(a, j, g):
    w1, w2 = body_rates(a, j, g)
    return np.hypot(w1, w2)


def accel_box(v: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    lims = v.axis_limits()
    return np.array([l.a_min for l in lims]), np.array([l.a_max for l in lims])


def worst_case_reachable(v: Vehicle) -> bool:
    """The bound is attained only if the horizontal box holds (sqrt(1.5)-1) f_min."""
    a, _ = worst_case_point(v)
    lo, hi = accel_box(v)
    return bool(np.all(a >= lo) and np.all(a <= hi))


def worst_case_point(v: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """The analytic maximizer of the body rate (docs/vehicle-limits.md)."""
    x, y, z = v.axis_limits()
    w = z.a_min + v.g
    u = (math.sqrt(1.5) - 1.0) * w
    return np.array([-u, -u, z.a_min]), np.full(3, x.j_max)


# ---------------------------------------------------------- basic structure
def test_default_limits_are_axis_limits_with_expected_values():
    v = Vehicle()
    x, y, z = v.axis_limits()
    for lim in (x, y, z):
        assert isinstance(lim, AxisLimits)
    assert x == y
    assert x.a_min == -x.a_max
    g, fmin, fmax = 9.81, 5.0, 20.0
    a_h = math.sqrt(0.5 * (fmax**2 - g**2) / 2)
    a_zmax = math.sqrt(g**2 + 0.5 * (fmax**2 - g**2)) - g
    assert x.a_max == pytest.approx(a_h, rel=1e-8)
    assert z.a_max == pytest.approx(a_zmax, rel=1e-8)
    assert z.a_min == pytest.approx(fmin - g, rel=1e-8)
    assert x.j_max == pytest.approx(20.0 * fmin * 2 / (math.sqrt(3) + math.sqrt(2)), rel=1e-8)
    assert (x.v_max, z.v_max) == (3.0, 2.0)
    assert (x.p_min, x.p_max) == (-math.inf, math.inf)
    # the budget is used (up to the 1e-9 margin), not thrown away
    assert math.sqrt(2 * x.a_max**2 + (z.a_max + g) ** 2) == pytest.approx(fmax, rel=1e-8)


def test_horizontal_share_trades_lateral_for_climb():
    lo = Vehicle(horizontal_share=0.2).axis_limits()
    hi = Vehicle(horizontal_share=0.8).axis_limits()
    assert hi[0].a_max > lo[0].a_max
    assert hi[2].a_max < lo[2].a_max
    assert hi[2].a_min == lo[2].a_min


def test_position_and_velocity_passed_per_axis():
    v = Vehicle(p_min=(-1, -2, 0), p_max=(1, 2, 30), v_max_xy=4, v_max_z=1.5)
    x, y, z = v.axis_limits()
    assert (x.p_min, x.p_max, y.p_min, y.p_max, z.p_min, z.p_max) == (-1, 1, -2, 2, 0, 30)
    assert (x.v_max, y.v_max, z.v_max) == (4, 4, 1.5)


def test_describe_mentions_derived_numbers():
    v = Vehicle()
    text = str(v)
    assert text == v.describe()
    x, _, z = v.axis_limits()
    assert f"{x.a_max:.4f}" in text and f"{z.a_min:.4f}" in text and f"{x.j_max:.4f}" in text


# ------------------------------------------------------------ thrust guarantee
VEHICLES = [
    Vehicle(),
    Vehicle(horizontal_share=0.05),
    Vehicle(horizontal_share=0.95),
    Vehicle(f_min=0.1, f_max=10.0, g=9.81),
    Vehicle(f_min=9.8, f_max=9.82, g=9.81),
    Vehicle(f_min=5.0, f_max=60.0, g=9.81, horizontal_share=0.7),
]


@pytest.mark.parametrize("v", VEHICLES, ids=lambda v: f"fmin{v.f_min}-fmax{v.f_max}-s{v.horizontal_share}")
def test_acceleration_box_corners_satisfy_thrust_limits(v):
    lo, hi = accel_box(v)
    corners = np.array(list(itertools.product(*zip(lo, hi))))
    assert corners.shape == (8, 3)
    f = thrust_norm(corners, v.g)
    assert np.all(f >= v.f_min), f
    assert np.all(f <= v.f_max), f
    # the top corners are where the budget is spent: close to f_max
    assert f.max() == pytest.approx(v.f_max, rel=1e-6)


@pytest.mark.parametrize("v", VEHICLES, ids=lambda v: f"fmin{v.f_min}-fmax{v.f_max}-s{v.horizontal_share}")
def test_random_points_in_acceleration_box_satisfy_thrust_limits(v):
    rng = np.random.default_rng(SEED)
    lo, hi = accel_box(v)
    a = rng.uniform(lo, hi, size=(100_000, 3))
    f = thrust_norm(a, v.g)
    assert f.min() >= v.f_min
    assert f.max() <= v.f_max


# ---------------------------------------------------------- body-rate guarantee
def test_oracle_matches_closed_form():
    """Self-check of the oracle: w1^2 + w2^2 = |j x t|^2 / |t|^4, yaw independent."""
    rng = np.random.default_rng(SEED)
    a = rng.uniform(-5, 5, size=(1000, 3))
    j = rng.normal(size=(1000, 3))
    t = a + np.array([0, 0, 9.81])
    expected = np.linalg.norm(np.cross(j, t), axis=1) / np.linalg.norm(t, axis=1) ** 2
    np.testing.assert_allclose(rate(a, j, 9.81), expected, rtol=1e-10)


@pytest.mark.parametrize("v", VEHICLES, ids=lambda v: f"fmin{v.f_min}-fmax{v.f_max}-s{v.horizontal_share}")
def test_random_jerk_and_thrust_satisfy_body_rate_limit(v):
    rng = np.random.default_rng(SEED + 1)
    lo, hi = accel_box(v)
    jm = v.axis_limits()[0].j_max
    n = 100_000
    a = rng.uniform(lo, hi, size=(n, 3))
    j = rng.uniform(-jm, jm, size=(n, 3))
    # a quarter of the samples on jerk-cube vertices and at minimum thrust, where it is worst
    j[: n // 4] = jm * rng.choice([-1.0, 1.0], size=(n // 4, 3))
    a[: n // 8, 2] = lo[2]
    assert rate(a, j, v.g).max() <= v.omega_max


@pytest.mark.parametrize("v", VEHICLES, ids=lambda v: f"fmin{v.f_min}-fmax{v.f_max}-s{v.horizontal_share}")
def test_dense_grid_search_for_body_rate_violation(v):
    """Grid over the horizontal thrust at three thrust levels, all 8 jerk-cube
    vertices: no violation, and the bound is (nearly) attained when reachable."""
    lo, hi = accel_box(v)
    jm = v.axis_limits()[0].j_max
    span = min(hi[0], 2.0 * v.f_min)
    ax = np.linspace(-span, span, 301)
    X, Y = np.meshgrid(ax, ax)
    worst = 0.0
    for az in (lo[2], lo[2] + 0.01 * (hi[2] - lo[2]), 0.0):
        a = np.stack([X.ravel(), Y.ravel(), np.full(X.size, az)], axis=1)
        for s in itertools.product((-1.0, 1.0), repeat=3):
            j = np.broadcast_to(jm * np.array(s), a.shape)
            worst = max(worst, rate(a, j, v.g).max())
    assert worst <= v.omega_max
    if worst_case_reachable(v):
        assert worst >= 0.999 * v.omega_max


@pytest.mark.parametrize("v", VEHICLES, ids=lambda v: f"fmin{v.f_min}-fmax{v.f_max}-s{v.horizontal_share}")
def test_jerk_bound_is_tight_at_analytic_worst_case(v):
    a, j = worst_case_point(v)
    if not worst_case_reachable(v):
        # tiny horizontal box (f_max barely above g): bound is valid but not attained
        assert v.axis_limits()[0].a_max < (math.sqrt(1.5) - 1.0) * v.f_min
        assert rate(a * np.array([0.0, 0.0, 1.0]), j, v.g)[0] <= v.omega_max
        return
    w = rate(a, j, v.g)[0]
    assert w <= v.omega_max
    assert w >= v.omega_max * (1 - 1e-6)


def test_local_optimizer_finds_no_body_rate_violation():
    """Multi-start maximization of the rate over the (a, j) boxes."""
    from scipy.optimize import minimize

    v = Vehicle()
    lo, hi = accel_box(v)
    jm = v.axis_limits()[0].j_max
    bounds = list(zip(lo, hi)) + [(-jm, jm)] * 3
    rng = np.random.default_rng(SEED + 2)

    def neg_rate(x):
        return -rate(x[:3], x[3:], v.g)[0]

    best = 0.0
    for _ in range(60):
        x0 = np.concatenate([rng.uniform(lo, hi), rng.uniform(-jm, jm, 3)])
        res = minimize(neg_rate, x0, bounds=bounds, method="L-BFGS-B")
        best = max(best, -res.fun)
    assert best <= v.omega_max
    assert best >= 0.999 * v.omega_max


def test_jerk_bound_alternatives_sqrt3_valid_but_slack_sqrt2_invalid():
    """The brief's omega*f_min/sqrt(3) is safe but ~9% conservative; the tempting
    'perpendicular part only' omega*f_min/sqrt(2) is unsafe."""
    v = Vehicle()
    a, _ = worst_case_point(v)
    j3 = np.full(3, v.omega_max * v.f_min / math.sqrt(3))
    j2 = np.full(3, v.omega_max * v.f_min / math.sqrt(2))
    assert rate(a, j3, v.g)[0] == pytest.approx(v.omega_max * JERK_RATE_GAIN / math.sqrt(3), rel=1e-6)
    assert rate(a, j3, v.g)[0] < 0.91 * v.omega_max
    assert rate(a, j2, v.g)[0] > 1.1 * v.omega_max


def test_jerk_rate_gain_closed_form():
    rho = np.linspace(0.0, 1.0 / math.sqrt(2.0), 200_001)
    phi = (2 + 2 * math.sqrt(2) * rho + rho**2) / (1 + rho**2) ** 2
    assert math.sqrt(phi.max()) <= JERK_RATE_GAIN
    assert math.sqrt(phi.max()) == pytest.approx(JERK_RATE_GAIN, rel=1e-9)
    assert rho[phi.argmax()] == pytest.approx(math.sqrt(3) - math.sqrt(2), abs=1e-5)


# ------------------------------------------------------------------ rejection
REJECT = [
    (dict(f_min=0.0), r"f_min must be > 0"),
    (dict(f_min=-1.0), r"f_min must be > 0"),
    (dict(f_min=9.81), r"f_min .* must be < g .*cannot hover or accelerate downward"),
    (dict(f_min=12.0), r"f_min .* must be < g"),
    (dict(f_max=9.81), r"f_max .* must be > g .*cannot\s+hover"),
    (dict(f_max=7.0), r"f_max .* must be > g"),
    (dict(f_min=3.0, f_max=3.0), r"f_max .* must be > f_min"),
    (dict(f_min=3.0, f_max=2.0), r"f_max .* must be > f_min"),
    (dict(omega_max=0.0), r"omega_max must be > 0"),
    (dict(omega_max=-2.0), r"omega_max must be > 0"),
    (dict(g=0.0), r"g must be > 0"),
    (dict(v_max_xy=0.0), r"v_max_xy must be > 0"),
    (dict(v_max_z=-1.0), r"v_max_z must be > 0"),
    (dict(f_max=math.nan), r"f_max is NaN"),
    (dict(f_min=math.inf), r"f_min must be finite"),
    (dict(omega_max=math.inf), r"omega_max must be finite"),
    (dict(g=-math.inf), r"g must be finite"),
    (dict(v_max_xy=math.inf), r"v_max_xy must be finite"),
    (dict(horizontal_share=math.nan), r"horizontal_share is NaN"),
    (dict(p_min=(0.0, math.nan, 0.0)), r"p_min\[1\] is NaN"),
    (dict(p_min=(0.0, 0.0, 5.0), p_max=(1.0, 1.0, 4.0)), r"p_min\[2\] .* > p_max\[2\]"),
    (dict(p_min=(math.inf, 0.0, 0.0)), r"position box on x .* is empty"),
    (dict(p_max=(1.0, 1.0)), r"p_max must be a sequence of 3"),
    (dict(p_min="abc"), r"p_min must be a sequence of 3"),
    (dict(f_min="2"), r"f_min must be a real number"),
    (dict(f_max=True), r"f_max must be a real number"),
    (dict(horizontal_share=0.0), r"horizontal_share must be strictly between 0 and 1.*no horizontal"),
    (dict(horizontal_share=1.0), r"horizontal_share must be strictly between 0 and 1.*no climb"),
    (dict(horizontal_share=1.5), r"horizontal_share must be strictly between 0 and 1"),
    # legal in exact arithmetic, but no room left once the rounding margin is applied
    (dict(f_max=9.81 * (1 + 1e-12)), r"f_max .* too close to g.*no room for horizontal"),
    (dict(f_min=9.81 * (1 - 1e-12)), r"f_min .* too close to g.*cannot descend"),
]


@pytest.mark.parametrize("kwargs,pattern", REJECT, ids=[str(k) for k, _ in REJECT])
def test_rejections(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        Vehicle(**kwargs)


def test_numpy_scalars_and_lists_are_accepted_and_normalized():
    v = Vehicle(f_min=np.float64(5.0), f_max=np.int64(20), p_min=[-1, -1, 0], p_max=np.array([1.0, 1.0, 5.0]))
    assert isinstance(v.f_max, float) and v.f_max == 20.0
    assert v.p_min == (-1.0, -1.0, 0.0) and isinstance(v.p_min, tuple)
    assert v.p_max == (1.0, 1.0, 5.0) and isinstance(v.p_max, tuple)
    hash(v)  # frozen and hashable after normalization
    assert v == Vehicle(p_min=(-1, -1, 0), p_max=(1, 1, 5))


# --------------------------------------------------------------------- config
def test_from_dict_round_trip():
    v = Vehicle(f_min=1.5, f_max=25.0, omega_max=4.0, p_min=(-10, -10, 0), p_max=(10, 10, math.inf),
                horizontal_share=0.3)
    d = v.to_dict()
    assert d["p_max"] == [10.0, 10.0, None]
    json.dumps(d, allow_nan=False)  # strictly valid JSON
    assert Vehicle.from_dict(d) == v
    assert Vehicle.from_dict(json.loads(json.dumps(d))) == v
    assert Vehicle.from_dict({}) == Vehicle()
    assert Vehicle.from_dict({"f_max": 30}) == Vehicle(f_max=30.0)


def test_from_dict_rejects_unknown_keys_naming_them():
    with pytest.raises(ValueError, match=r"unknown vehicle config key\(s\): fmax, mass") as exc:
        Vehicle.from_dict({"f_min": 2.0, "fmax": 20.0, "mass": 1.2})
    assert "allowed keys" in str(exc.value) and "f_max" in str(exc.value)


def test_from_dict_rejects_non_mapping_and_bad_values():
    with pytest.raises(ValueError, match="must be a mapping"):
        Vehicle.from_dict([("f_min", 2.0)])
    with pytest.raises(ValueError, match=r"f_max .* must be > g"):
        Vehicle.from_dict({"f_max": 7})


def test_from_json(tmp_path):
    v = Vehicle(f_min=1.0, p_min=(-5, -5, 0))
    path = tmp_path / "vehicle.json"
    path.write_text(json.dumps(v.to_dict()))
    assert Vehicle.from_json(path) == v
    assert Vehicle.from_json(str(path)) == v

    bad = tmp_path / "bad.json"
    bad.write_text('{"f_min": 2.0, "thrust_max": 20.0}')
    with pytest.raises(ValueError, match=r"bad\.json: unknown vehicle config key\(s\): thrust_max"):
        Vehicle.from_json(bad)

    broken = tmp_path / "broken.json"
    broken.write_text('{"f_min": 2.0,')
    with pytest.raises(ValueError, match=r"broken\.json: not valid JSON"):
        Vehicle.from_json(broken)


# ------------------------------------------------------------------ property
@st.composite
def vehicles(draw):
    g = draw(st.floats(1.0, 30.0))
    f_min = g * draw(st.floats(1e-3, 0.99))
    f_max = g * draw(st.floats(1.01, 10.0))
    return Vehicle(
        f_min=f_min,
        f_max=f_max,
        g=g,
        omega_max=draw(st.floats(0.05, 100.0)),
        v_max_xy=draw(st.floats(0.01, 50.0)),
        v_max_z=draw(st.floats(0.01, 50.0)),
        horizontal_share=draw(st.floats(0.01, 0.99)),
    )


@settings(max_examples=200, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(v=vehicles(), seed=st.integers(0, 2**32 - 1))
def test_property_valid_vehicles_give_guaranteed_limits(v, seed):
    lims = v.axis_limits()
    assert all(isinstance(l, AxisLimits) for l in lims)
    for l in lims:
        assert l.a_min < 0 < l.a_max and l.j_max > 0 and l.v_max > 0
    lo, hi = accel_box(v)
    rng = np.random.default_rng(seed)
    corners = np.array(list(itertools.product(*zip(lo, hi))))
    a = np.vstack([corners, rng.uniform(lo, hi, size=(2000, 3))])
    f = thrust_norm(a, v.g)
    assert f.min() >= v.f_min and f.max() <= v.f_max

    jm = lims[0].j_max
    j = rng.uniform(-jm, jm, size=a.shape)
    j[::2] = jm * np.sign(j[::2])
    assert rate(a, j, v.g).max() <= v.omega_max
    if worst_case_reachable(v):  # reachable unless a_h is tiny
        wa, wj = worst_case_point(v)
        w = rate(wa, wj, v.g)[0]
        assert w <= v.omega_max
        # attained up to the rounding margin (which lifts the floor thrust by 1e-9 f_max)
        assert w == pytest.approx(v.omega_max * v.f_min / (wa[2] + v.g), rel=1e-8)
