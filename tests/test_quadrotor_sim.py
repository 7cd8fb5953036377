"""Tests for the simulated quadrotor plant (firmware_sim/quadrotor.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from firmware_sim.quadrotor import (
    DEFAULT_WIND_DRAG_COEFF,
    Quadrotor,
    QuadrotorParams,
    SensorNoise,
    Wind,
)

G = 9.81


def skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def ortho_err(R):
    return np.linalg.norm(R.T @ R - np.eye(3))


# ---------------------------------------------------------------- translation
@pytest.mark.parametrize("thrust", [2.0, 9.81, 14.0, 20.0])
def test_constant_thrust_from_hover_matches_analytic(thrust):
    p0, v0 = np.array([1.0, -2.0, 3.0]), np.array([0.5, -0.2, 0.1])
    quad = Quadrotor(QuadrotorParams(), p0=p0, v0=v0)
    np.testing.assert_array_equal(quad.R, np.eye(3))
    for _ in range(25):  # 2 s
        quad.step(thrust, (0.0, 0.0, 0.0), 0.08)
    t = 2.0
    assert quad.t == pytest.approx(t, abs=1e-12)
    az = thrust - G
    np.testing.assert_allclose(quad.p, p0 + v0 * t + 0.5 * np.array([0, 0, az]) * t * t, rtol=0, atol=1e-11)
    np.testing.assert_allclose(quad.v, v0 + np.array([0, 0, az]) * t, rtol=0, atol=1e-11)
    np.testing.assert_allclose(quad.R, np.eye(3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(quad.acceleration(), [0, 0, az], rtol=0, atol=1e-12)


def test_constant_thrust_tilted_matches_analytic_and_odd_duration():
    a0 = np.array([1.5, -0.5, 0.3])
    quad = Quadrotor(QuadrotorParams(), a0=a0)
    R0 = quad.R.copy()
    # 0.005 s is not a multiple of sim_dt: 3 equal substeps of 1/600 s
    for _ in range(300):
        quad.step(12.0, (0.0, 0.0, 0.0), 0.005)
    t = 1.5
    acc = R0[:, 2] * 12.0 + np.array([0, 0, -G])
    assert quad.t == pytest.approx(t, abs=1e-12)
    np.testing.assert_allclose(quad.p, 0.5 * acc * t * t, rtol=0, atol=1e-11)
    np.testing.assert_allclose(quad.v, acc * t, rtol=0, atol=1e-11)


def test_thrust_scale_mismatch():
    quad = Quadrotor(QuadrotorParams(thrust_scale=0.9))
    quad.step(10.0, (0, 0, 0), 0.08)
    assert quad.thrust == pytest.approx(9.0)
    np.testing.assert_allclose(quad.acceleration(), [0, 0, 9.0 - G], atol=1e-12)
    np.testing.assert_allclose(quad.v, [0, 0, (9.0 - G) * 0.08], atol=1e-13)


# ------------------------------------------------------------------- rotation
@pytest.mark.parametrize("w", [(0.4, -0.7, 1.1), (2.0, -1.5, 2.5), (0.0, 0.0, -3.0)])
@pytest.mark.parametrize("a0", [(0.0, 0.0, 0.0), (2.0, -1.0, 1.0)])
def test_constant_body_rate_matches_expm(w, a0):
    quad = Quadrotor(QuadrotorParams(), a0=a0)
    R0 = quad.R.copy()
    for _ in range(10):  # 1 s
        quad.step(G, w, 0.1)
    expected = R0 @ expm(skew(np.array(w)) * 1.0)
    assert np.max(np.abs(quad.R - expected)) < 1e-9
    np.testing.assert_array_equal(quad.omega, np.array(w))


@pytest.mark.parametrize("tau", [0.0, 0.03])
def test_R_stays_orthonormal_under_long_random_commands(tau):
    rng = np.random.default_rng(42)
    quad = Quadrotor(
        QuadrotorParams(rate_lag_tau=tau),
        wind=Wind(mean=(1.0, 0.0, 0.0), gust_std=1.0, seed=1),
    )
    worst = 0.0
    for _ in range(750):  # 60 s
        quad.step(rng.uniform(0.0, 25.0), rng.uniform(-8.0, 8.0, 3), 0.08)
        worst = max(worst, ortho_err(quad.R))
    assert worst < 1e-12
    assert np.linalg.det(quad.R) == pytest.approx(1.0, abs=1e-12)
    assert quad.saturation_counts["thrust"] > 0 and quad.saturation_counts["rates"] > 0


# ----------------------------------------------------------------- saturation
def test_thrust_saturation_clips_and_counts():
    par = QuadrotorParams(thrust_scale=1.1)
    quad = Quadrotor(par)
    quad.step(50.0, (0, 0, 0), 0.08)
    assert quad.thrust == pytest.approx(par.f_max * 1.1)
    quad.step(0.5, (0, 0, 0), 0.08)
    assert quad.thrust == pytest.approx(par.f_min * 1.1)
    quad.step(par.f_max, (0, 0, 0), 0.08)  # at the limit: not clipped
    quad.step(10.0, (0, 0, 0), 0.08)
    assert quad.saturation_counts == {"thrust": 2, "rates": 0}


def test_rate_saturation_clips_and_counts():
    quad = Quadrotor(QuadrotorParams(omega_max=6.0))
    cases = [
        ((10.0, 0.0, 0.0), (6.0, 0.0, 0.0)),
        ((5.0, 5.0, 0.0), (6.0 / math.sqrt(2), 6.0 / math.sqrt(2), 0.0)),  # xy norm limit
        ((0.0, 0.0, -9.0), (0.0, 0.0, -6.0)),
        ((-8.0, 6.0, 7.0), (-4.8, 3.6, 6.0)),
        ((3.0, 4.0, 6.0), (3.0, 4.0, 6.0)),  # exactly at the limits: not clipped
    ]
    for cmd, sat in cases:
        quad.step(G, cmd, 0.02)
        np.testing.assert_allclose(quad.omega, sat, rtol=0, atol=1e-12)
    # counted once per step() call, not per substep
    assert quad.saturation_counts == {"thrust": 0, "rates": 4}


def test_step_rejects_bad_commands():
    quad = Quadrotor(QuadrotorParams())
    with pytest.raises(ValueError, match="thrust_cmd"):
        quad.step(math.nan, (0, 0, 0), 0.08)
    with pytest.raises(ValueError, match="rates_cmd"):
        quad.step(G, (0, math.inf, 0), 0.08)
    with pytest.raises(ValueError, match="rates_cmd"):
        quad.step(G, (0, 0), 0.08)
    with pytest.raises(ValueError, match="duration"):
        quad.step(G, (0, 0, 0), 0.0)
    assert quad.t == 0.0


# ------------------------------------------------------------------- rate lag
def test_rate_lag_first_order_response():
    tau = 0.05
    cmd = np.array([1.0, -2.0, 0.5])
    quad = Quadrotor(QuadrotorParams(rate_lag_tau=tau))
    # RK4 with h / tau = 0.04: relative error ~ (h / tau)^4 / 120 per unit time ~ 2e-8
    quad.step(G, cmd, tau)  # e^-1 point
    np.testing.assert_allclose(quad.omega, cmd * (1.0 - math.exp(-1.0)), rtol=1e-7)
    assert not np.allclose(quad.omega, cmd * (1.0 - math.exp(-0.9)), rtol=1e-2)
    for _ in range(20):
        quad.step(G, cmd, 0.01)
    np.testing.assert_allclose(quad.omega, cmd * (1.0 - math.exp(-(tau + 0.2) / tau)), rtol=1e-7)
    # back to a zero command: decays with the same time constant
    w_start = quad.omega.copy()
    quad.step(G, (0, 0, 0), 2 * tau)
    np.testing.assert_allclose(quad.omega, w_start * math.exp(-2.0), rtol=1e-7)


def test_ideal_rates_are_immediate():
    quad = Quadrotor(QuadrotorParams())
    quad.step(G, (0.3, 0.2, 0.1), 0.002)
    np.testing.assert_array_equal(quad.omega, [0.3, 0.2, 0.1])


# ----------------------------------------------------------------------- wind
def test_wind_reproducible_from_seed():
    w = Wind(mean=(1.0, 0.0, -0.5), gust_std=2.0, gust_tau=1.0, seed=5)
    a, b = w.sample(2000, 0.002), Wind(mean=(1.0, 0.0, -0.5), gust_std=2.0, gust_tau=1.0, seed=5).sample(2000, 0.002)
    np.testing.assert_array_equal(a, b)
    c = Wind(mean=(1.0, 0.0, -0.5), gust_std=2.0, gust_tau=1.0, seed=6).sample(2000, 0.002)
    assert not np.allclose(a, c)


def test_wind_in_flight_independent_of_step_chunking_and_matches_sample():
    wind = Wind(mean=(2.0, -1.0, 0.0), gust_std=1.0, gust_tau=0.5, seed=9)
    q1, q2 = Quadrotor(QuadrotorParams(), wind=wind), Quadrotor(QuadrotorParams(), wind=wind)
    for _ in range(50):
        q1.step(10.0, (0.1, -0.2, 0.3), 0.08)
        q2.step(10.0, (0.1, -0.2, 0.3), 0.04)
        q2.step(10.0, (0.1, -0.2, 0.3), 0.04)
    np.testing.assert_array_equal(q1.p, q2.p)
    np.testing.assert_array_equal(q1.v, q2.v)
    np.testing.assert_array_equal(q1.wind_velocity, q2.wind_velocity)
    # the plant sees exactly Wind.sample at its substep grid (50 * 40 substeps)
    np.testing.assert_allclose(q1.wind_velocity, wind.sample(2001, 0.002)[-1], rtol=0, atol=1e-12)


def test_wind_ou_statistics():
    mean, std, tau, dt = np.array([1.0, -2.0, 0.5]), 1.5, 2.0, 0.01
    w = Wind(mean=tuple(mean), gust_std=std, gust_tau=tau, seed=7).sample(200_000, dt)  # 2000 s
    # loose bounds: ~500 independent correlation times -> std estimate good to a few %
    np.testing.assert_allclose(w.mean(axis=0), mean, rtol=0, atol=0.3 * std)
    np.testing.assert_allclose(w.std(axis=0), std, rtol=0.15)
    lag = int(round(tau / dt))
    d = w - w.mean(axis=0)
    rho = (d[:-lag] * d[lag:]).mean(axis=0) / d.var(axis=0)
    np.testing.assert_allclose(rho, math.exp(-1.0), rtol=0, atol=0.1)


def test_wind_without_gust_is_constant_and_drives_velocity_via_drag():
    wind = Wind(mean=(3.0, 0.0, 0.0))
    quad = Quadrotor(QuadrotorParams(), wind=wind)
    assert quad.drag_coeff == DEFAULT_WIND_DRAG_COEFF
    k = DEFAULT_WIND_DRAG_COEFF
    np.testing.assert_allclose(quad.acceleration(), [3.0 * k, 0, 0], atol=1e-15)
    for _ in range(50):  # 4 s level hover
        quad.step(G, (0, 0, 0), 0.08)
    t = 4.0
    np.testing.assert_allclose(quad.wind_velocity, [3.0, 0, 0])
    np.testing.assert_allclose(quad.v, [3.0 * (1 - math.exp(-k * t)), 0, 0], rtol=0, atol=1e-11)
    np.testing.assert_allclose(quad.p[0], 3.0 * (t - (1 - math.exp(-k * t)) / k), rtol=0, atol=1e-11)
    # explicit drag coefficient wins; no wind -> drag against still air
    assert Quadrotor(QuadrotorParams(drag_coeff=0.5), wind=wind).drag_coeff == 0.5
    still = Quadrotor(QuadrotorParams(drag_coeff=0.5), v0=(2.0, 0, 0))
    np.testing.assert_allclose(still.acceleration(), [-1.0, 0, 0], atol=1e-15)
    assert Quadrotor(QuadrotorParams(), wind=None).drag_coeff == 0.0


# ---------------------------------------------------------------------- noise
def test_sensor_noise_reproducible_from_seed():
    noise = SensorNoise(pos_std=0.01, vel_std=0.05, acc_std=0.2, seed=3)

    def run(noise):
        quad = Quadrotor(QuadrotorParams(), noise=noise)
        out = []
        for _ in range(20):
            quad.step(10.0, (0.1, 0, 0), 0.08)
            out.append(np.concatenate(quad.measured_state()))
        return np.array(out)

    a, b = run(noise), run(SensorNoise(pos_std=0.01, vel_std=0.05, acc_std=0.2, seed=3))
    np.testing.assert_array_equal(a, b)
    c = run(SensorNoise(pos_std=0.01, vel_std=0.05, acc_std=0.2, seed=4))
    assert not np.allclose(a, c)
    exact = run(None)
    assert not np.allclose(a, exact)


def test_sensor_noise_statistics_and_zero_noise():
    stds = np.repeat([0.01, 0.05, 0.2], 3)
    quad = Quadrotor(QuadrotorParams(), p0=(1, 2, 3), noise=SensorNoise(0.01, 0.05, 0.2, seed=11))
    truth = np.concatenate([quad.p, quad.v, quad.acceleration()])
    errs = np.array([np.concatenate(quad.measured_state()) - truth for _ in range(4000)])
    np.testing.assert_allclose(errs.std(axis=0), stds, rtol=0.1)
    np.testing.assert_allclose(errs.mean(axis=0), 0.0, atol=0.1 * stds.max())
    # zero stds or no noise object -> exact truth, and returned arrays are copies
    for q in (Quadrotor(QuadrotorParams(), p0=(1, 2, 3), noise=SensorNoise()), Quadrotor(QuadrotorParams(), p0=(1, 2, 3))):
        p, v, a = q.measured_state()
        np.testing.assert_array_equal(p, [1, 2, 3])
        np.testing.assert_array_equal(a, [0, 0, 0])
        p[0] = 99.0
        assert q.p[0] == 1.0


def test_wind_and_noise_with_same_seed_use_different_streams():
    quad = Quadrotor(
        QuadrotorParams(),
        wind=Wind(gust_std=1.0, seed=0),
        noise=SensorNoise(pos_std=1.0, seed=0),
    )
    gust0 = quad.wind_velocity.copy()
    p_noise = quad.measured_state()[0] - quad.p
    assert not np.allclose(gust0, p_noise)


# ----------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "field, value",
    [
        ("f_min", 0.0),
        ("f_min", -1.0),
        ("f_min", math.nan),
        ("f_max", 2.0),  # == f_min
        ("f_max", math.inf),
        ("omega_max", 0.0),
        ("omega_max", "fast"),
        ("g", math.nan),
        ("g", 0.0),
        ("rate_lag_tau", -0.01),
        ("rate_lag_tau", math.inf),
        ("thrust_scale", 0.0),
        ("thrust_scale", math.nan),
        ("drag_coeff", -0.1),
        ("drag_coeff", math.inf),
        ("sim_dt", 0.0),
        ("sim_dt", -0.001),
        ("sim_dt", 0.0021),
        ("sim_dt", math.nan),
    ],
)
def test_invalid_params_raise_naming_field(field, value):
    with pytest.raises(ValueError, match=rf"QuadrotorParams\.{field}"):
        QuadrotorParams(**{field: value})


def test_valid_params_edge_values():
    par = QuadrotorParams(sim_dt=0.002, rate_lag_tau=0, drag_coeff=0, f_min=1, f_max=30)
    assert isinstance(par.f_min, float) and par.sim_dt == 0.002
    QuadrotorParams(sim_dt=0.0005)


@pytest.mark.parametrize(
    "cls, kwargs, name",
    [
        (Wind, {"gust_std": -1.0}, "Wind.gust_std"),
        (Wind, {"gust_tau": 0.0}, "Wind.gust_tau"),
        (Wind, {"gust_tau": math.nan}, "Wind.gust_tau"),
        (Wind, {"mean": (1.0, 2.0)}, "Wind.mean"),
        (Wind, {"mean": (1.0, math.nan, 0.0)}, "Wind.mean"),
        (Wind, {"seed": -1}, "Wind.seed"),
        (Wind, {"seed": 1.5}, "Wind.seed"),
        (SensorNoise, {"pos_std": -0.1}, "SensorNoise.pos_std"),
        (SensorNoise, {"vel_std": math.inf}, "SensorNoise.vel_std"),
        (SensorNoise, {"acc_std": math.nan}, "SensorNoise.acc_std"),
        (SensorNoise, {"seed": -3}, "SensorNoise.seed"),
    ],
)
def test_invalid_wind_and_noise_raise_naming_field(cls, kwargs, name):
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        cls(**kwargs)


# ----------------------------------------------------------- initial attitude
@pytest.mark.parametrize(
    "a0",
    [(0.0, 0.0, 0.0), (3.0, 0.0, 0.0), (0.0, -4.0, 1.0), (2.0, 2.0, -5.0), (-6.0, 1.0, 8.0), (0.0, 9.0, -9.81)],
)
def test_initial_attitude_produces_requested_acceleration(a0):
    quad = Quadrotor(QuadrotorParams(), a0=a0)
    np.testing.assert_allclose(quad.acceleration(), a0, rtol=0, atol=1e-12)
    assert ortho_err(quad.R) < 1e-14
    assert np.linalg.det(quad.R) == pytest.approx(1.0, abs=1e-14)
    assert abs(quad.R[1, 0]) < 1e-15  # yaw 0: body x stays in the world x-z plane
    assert quad.R[0, 0] > 0
    np.testing.assert_array_equal(quad.omega, [0, 0, 0])
    assert quad.thrust == pytest.approx(np.linalg.norm(np.array(a0) + [0, 0, G]))
    # holding that thrust with zero rates keeps the acceleration
    quad.step(quad.thrust, (0, 0, 0), 0.08)
    np.testing.assert_allclose(quad.acceleration(), a0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("a0", [(0.0, 0.0, -9.81), (0.0, 0.0, 15.0), (30.0, 0.0, 0.0)])
def test_infeasible_initial_acceleration_rejected(a0):
    with pytest.raises(ValueError, match="a0"):
        Quadrotor(QuadrotorParams(), a0=a0)
