"""The closed loop the way it fails in the field (flight grade). Every bound asserted here is
in docs/flight.md with the command that measures it; the flights are set up in
firmware_sim/setups.py, and `python -m quadmpc_tools.flight_figures` writes their figures
(docs/measured/flight_figures.md).

* the real loop linearised at hover (tests/loop_oracle.py: the C step + a rigid body that gets
  the actuation the step commands) has spectral radius <= 0.98 for every instance, packaged
  and generated (N = 3..40, both costs and precisions), and its eigenvalues are the design
  model's (quadmpc_codegen.loop_model);
* long hovers, thrust deficits and a thrust loss, sensor noise, flat paths, yaw, a moving
  target with feed-forward, the health flags, rate-loop lag / drag / wind, and airframes from
  a Crazyflie-class micro quad to an agile one, each with its own vehicle limits.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import loop_oracle
from drops import COSTS, SWEEP, sweep_id, sweep_instance
from firmware_sim import scenarios as sc
from firmware_sim.closed_loop import COLUMNS, fly, fly_path
from firmware_sim.quadrotor import Quadrotor, Wind
from firmware_sim.setups import (G_OVER_FMAX, TARGET, after, chase, col, hover, loss_flight,
                                 rates_rms, yaw_error)
from quadmpc import Controller, packaged, paths
from quadmpc.status import GuidanceMode, Health

PRECISIONS = ("float32", "float64")


# ------------------------------------------------------------------ linearised loop
SWEEP_CASES = [(h, dt, cost, precision) for h, dt in SWEEP for cost in COSTS
               for precision in PRECISIONS]


@pytest.mark.parametrize("horizon,dt,cost,precision", SWEEP_CASES,
                         ids=[f"{sweep_id(h, dt)}-{c}-{p}" for h, dt, c, p in SWEEP_CASES])
def test_linearised_real_loop_is_stable_with_margin(horizon, dt, cost, precision):
    radius, fixed = loop_oracle.loop_radius(sweep_instance(horizon, dt, cost), precision)
    print(f"N={horizon} dt={dt} {cost} {precision}: spectral radius {radius:.4f}")
    assert fixed < (1e-5 if precision == "float32" else 1e-9)    # hover is a fixed point
    assert radius <= 0.98


@pytest.mark.parametrize("horizon,dt,cost", [(5, 0.08, "report"), (5, 0.08, "smooth"),
                                             (3, 0.1, "smooth"), (40, 0.01, "smooth")])
def test_linearised_real_loop_has_the_design_models_eigenvalues(horizon, dt, cost):
    """The numpy loop model the leads are designed on (quadmpc_codegen.loop_model) predicts
    the real C loop: each model eigenvalue's magnitude is one of the real loop's."""
    from quadmpc_codegen import loop_model
    from quadmpc_codegen.model import AxisModel
    from quadmpc_codegen.spec import Weights

    inst = sweep_instance(horizon, dt, cost)
    ctrl = Controller(sc.report_vehicle(), None, precision="float64", instance=inst)
    J, _ = loop_oracle.LinearisedLoop(ctrl).jacobian(1e-5)
    real = np.abs(np.linalg.eigvals(J))
    K = AxisModel(horizon=horizon, dt=dt,
                  weights=Weights(**inst.weights_of("float64"))).unconstrained_gain()
    cfg = ctrl.config
    design = loop_model.LoopDesign(**{f.name: cfg[f.name]
                                      for f in dataclasses.fields(loop_model.LoopDesign)})
    for axis in ("z", "x"):
        for lam in np.abs(np.linalg.eigvals(loop_model.loop_matrix(K, dt, design, axis))):
            if lam > 1e-3:
                assert np.min(np.abs(real - lam)) < 2e-3, (axis, lam, np.sort(real)[::-1][:8])
    yaw = 1.0 - cfg["yaw_gain"] * dt                   # the yaw loop: psi+ = psi - k dt e
    assert np.min(np.abs(real - yaw)) < 1e-6


def test_zero_jerk_weight_puts_a_pole_on_the_sampling_zero():
    """Why every instance gets the 1e-9 jerk floor: with w_j = 0 the unconstrained law
    inverts the ZOH triple integrator, whose sampling zero -(2 + sqrt 3) becomes a pole of
    the loop (x: 3.732; z with the held thrust: 4.52); no target shaping moves it."""
    from quadmpc_codegen import loop_model
    from quadmpc_codegen.model import AxisModel
    from quadmpc_codegen.spec import Weights

    design = loop_model.LoopDesign()
    radius = {w: loop_model.loop_radius(AxisModel(horizon=5, dt=0.08,
                                                  weights=Weights(jerk=w)).unconstrained_gain(),
                                        0.08, design)
              for w in (0.0, 1e-9)}
    assert radius[0.0]["x"] == pytest.approx(2 + math.sqrt(3), rel=1e-3)
    assert radius[0.0]["z"] > 4.0
    assert max(radius[1e-9].values()) < 0.9


def test_report_cost_tolerates_no_extra_damping_lead():
    """The report cost's near-deadbeat law: a damping lead of 0.18 s (what a carrot as long as
    its stopping distance would need) makes the real loop unstable, so its carrot stays short
    and it cruises slower than the smooth cost (docs/flight.md)."""
    ctrl = Controller(sc.report_vehicle(), None, precision="float64", cost="report",
                      damping_lead_v=0.18)
    J, _ = loop_oracle.LinearisedLoop(ctrl).jacobian(1e-5)
    assert loop_oracle.spectral_radius(J) > 1.2


# ------------------------------------------------------------------ hover
@pytest.mark.parametrize("cost", COSTS)
@pytest.mark.parametrize("precision", PRECISIONS)
def test_hover_at_a_fixed_target_holds_for_20_s(cost, precision):
    """30 s from 0.5 m below the target; over t >= 10 s within 1 cm of it and a steady thrust
    (std <= 0.05 m/s^2): no vertical limit cycle, no thrust swing, at either cost."""
    flight = hover(packaged(cost), precision)
    z, thrust = after(flight, 10.0, "z"), after(flight, 10.0, "thrust")
    print(f"{cost} {precision}: z p-p {np.ptp(z):.2e} m, thrust std {thrust.std():.2e}")
    assert np.ptp(z) <= 0.01 and np.max(np.abs(z - 2.0)) <= 0.01
    assert thrust.std() <= 0.05


@pytest.mark.parametrize("precision", PRECISIONS)
def test_hover_at_the_end_of_an_open_path_holds_for_20_s(precision):
    path = paths.Line((0.0, 0.0, 2.0), (1.0, 0.0, 0.0), 15.0)
    vehicle = sc.report_vehicle()
    ctrl = Controller(vehicle, path, precision=precision, initial_position=(0.0, 1.0, 2.0))
    plant = Quadrotor(sc.plant_params(vehicle), p0=(0.0, 1.0, 2.0))
    flight = fly(ctrl, plant, 35.0, stop_at_end=False)
    end = np.flatnonzero(np.array(flight.modes) == GuidanceMode.END)[0] * flight.dt
    assert end < 12.0
    t0 = end + 3.0
    z, x, thrust = after(flight, t0, "z"), after(flight, t0, "x"), after(flight, t0, "thrust")
    assert col(flight, "t")[-1] - t0 >= 20.0
    print(f"{precision}: hover at the end from {t0:.1f} s: z p-p {np.ptp(z):.2e}, "
          f"x err {np.max(np.abs(x - 15.0)):.2e}, thrust std {thrust.std():.2e}")
    assert np.ptp(z) <= 0.01 and np.max(np.abs(x - 15.0)) <= 0.01
    assert thrust.std() <= 0.05


# ------------------------------------------------------------------ thrust deficit and loss

@pytest.mark.parametrize("scale", [1.1 * G_OVER_FMAX, 0.7, 0.85, 1.0, 1.15, 1.3],
                         ids=lambda s: f"s{s:.3f}")
def test_constant_thrust_scale_leaves_no_steady_altitude_error(scale):
    """A thrust scale s (battery sag, payload, a wrong hover-thrust estimate) in
    [1.1 g/f_max, 1.3]: steady altitude error <= 0.1 m over the last 5 s of 25 s (the
    disturbance estimate is the loop's integral action; without it a deficit is a sag that
    grows until hover is lost)."""
    flight = hover(start=tuple(TARGET), duration=25.0, mismatch={"thrust_scale": scale})
    z = after(flight, 20.0, "z")
    print(f"s = {scale:.3f}: steady error {np.max(np.abs(z - 2.0)):.2e} m, worst "
          f"{np.max(np.abs(col(flight, 'z') - 2.0)):.3f} m")
    assert np.max(np.abs(z - 2.0)) <= 0.1
    d_z = after(flight, 20.0, "dz")                 # the estimate found the deficit
    assert abs(np.mean(d_z) - (scale - 1.0) * 9.81 / scale * 1.0) < 0.05 * 9.81


def test_cli_line_at_70_percent_thrust_holds_altitude(tmp_path):
    """`quadmpc sim --path line --thrust-scale 0.7 --duration 20` ends within 0.1 m of the
    path's altitude: a thrust deficit on a path, through the CLI a user runs."""
    import json

    from click.testing import CliRunner

    from quadmpc_tools.cli import main

    res = CliRunner().invoke(main, ["sim", "--path", "line", "--thrust-scale", "0.7",
                                    "--duration", "20", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    rows = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    assert abs(rows["z"][-1] - 2.0) < 0.1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["plant"]["thrust_scale"] == 0.7


@pytest.mark.parametrize("noisy", [False, True], ids=["clean", "noise"])
def test_two_seconds_at_60_percent_thrust_recovers_within_4_s(noisy):
    """Within 0.2 m inside 4 s after the loss ends, and more than hover thrust commanded
    during the loss (the loop pushes harder against a loss, never less)."""
    flight = loss_flight(sc.estimate_noise(3) if noisy else None)
    t, err = col(flight, "t"), np.abs(col(flight, "z") - 2.0)
    outside = t[(t >= 6.0) & (err > 0.2)]
    recovered = 0.0 if outside.size == 0 else outside[-1] - 6.0 + flight.dt
    print(f"loss ({'noise' if noisy else 'clean'}): max error {err.max():.3f} m, back within "
          f"0.2 m {recovered:.2f} s after the loss")
    assert recovered <= 4.0 and err[t >= 10.0].max() <= 0.2
    during = col(flight, "thrust")[(t >= 4.5) & (t < 6.0)]
    assert during.min() > 9.81                      # it pushes harder, not less


# ------------------------------------------------------------------ noise and smoothness
def test_noise_on_the_report_circle_is_not_amplified():
    """CLI noise (0.01 m, 0.02 m/s, 0.05 m/s^2) on the report's circle, after capture:
    body-rate rms <= 0.3 rad/s and cross-track rms <= 0.25 m (noise reaches the rates, not
    amplified)."""
    path, start = sc.report_path("circle")
    flight = fly_path(path, sc.report_vehicle(), start, duration=60.0,
                      noise=sc.estimate_noise(0))
    cap = flight.summary["capture_time_s"]
    w, ct = rates_rms(flight, cap), flight.summary["cross_track_rms_m"]
    print(f"circle + noise: rates rms {w:.3f} rad/s, cross-track rms {ct:.3f} m")
    assert w <= 0.3 and ct <= 0.25


def test_body_rates_grow_linearly_with_the_noise():
    """0.5x .. 4x the CLI noise on the circle: the body-rate rms is linear in the noise (no
    amplification threshold): 0.045 / 0.090 / 0.179 / 0.400 rad/s."""
    path, start = sc.report_path("circle")
    rms = []
    for scale in (0.5, 1.0, 2.0, 4.0):
        flight = fly_path(path, sc.report_vehicle(), start, duration=40.0,
                          noise=sc.estimate_noise(0, scale))
        rms.append(rates_rms(flight, flight.summary["capture_time_s"]))
        assert flight.summary["cross_track_rms_m"] <= 0.25
    print("rates rms at 0.5/1/2/4x noise:", " / ".join(f"{r:.3f}" for r in rms))
    assert 1.8 < rms[2] / rms[1] < 2.2 and 1.8 < rms[1] / rms[0] < 2.2 and rms[3] < 0.45


def test_the_default_blends_against_the_alternatives():
    """Why (pos, vel, acc) = (1, 0.5, 0): measuring the acceleration into the plan doubles the
    error of the 60 % loss (0.42 against 0.19 m); a measured velocity (vel_blend 1) doubles the
    body rates on the noisy circle (0.17 against 0.09 rad/s)."""
    path, start = sc.report_path("circle")

    def measure(**options):
        circle = fly_path(path, sc.report_vehicle(), start, duration=40.0,
                          noise=sc.estimate_noise(0), controller_options=options)
        loss = loss_flight(**options)
        return (rates_rms(circle, circle.summary["capture_time_s"]),
                float(np.max(np.abs(col(loss, "z") - 2.0))))

    default, vel1, acc1 = measure(), measure(vel_blend=1.0), measure(acc_blend=1.0)
    print(f"default: rates {default[0]:.3f}, loss {default[1]:.3f}; vel_blend 1: {vel1[0]:.3f}, "
          f"{vel1[1]:.3f}; acc_blend 1: {acc1[0]:.3f}, {acc1[1]:.3f}")
    assert vel1[0] > 1.5 * default[0] and acc1[1] > 1.8 * default[1]


@pytest.mark.parametrize("kind", sc.REPORT_PATHS)
def test_flat_paths_without_noise_fly_smooth(kind):
    """No noise, from capture + 2 s until the end-of-path hover: thrust std <= 0.05 m/s^2 and
    z peak-to-peak <= 1 cm on every path (a clean flight flies without a limit cycle)."""
    path, start = sc.report_path(kind)
    flight = fly_path(path, sc.report_vehicle(), start, duration=60.0)
    t = col(flight, "t")
    modes = np.array(flight.modes)
    stop = t[modes == GuidanceMode.END][0] - 2.0 if (modes == GuidanceMode.END).any() else t[-1]
    m = (t >= flight.summary["capture_time_s"] + 2.0) & (t <= stop)
    thrust, z = col(flight, "thrust")[m], col(flight, "z")[m]
    print(f"{kind}: thrust std {thrust.std():.4f}, z p-p {np.ptp(z):.4f} m over {m.sum()} steps")
    assert m.sum() > 100 and thrust.std() <= 0.05 and np.ptp(z) <= 0.01


# ------------------------------------------------------------------ yaw
def test_yaw_hold_keeps_the_first_heading_on_the_circle():
    """'hold': the yaw at the first step after reset. During the aggressive capture the
    kinematic part of w3 is slewed at yaw_accel_max, so the heading gives way a little (5
    degrees at most); once captured it is held within 1 degree."""
    path, start = sc.report_path("circle")
    flight = fly_path(path, sc.report_vehicle(), start, duration=40.0,
                      noise=sc.estimate_noise(1))
    err = yaw_error(flight, 0.0)
    late = col(flight, "t") >= flight.summary["capture_time_s"] + 2.0
    print(f"yaw hold: max error {err.max():.3f} deg, after capture {err[late].max():.3f} deg")
    assert err.max() < 5.0 and err[late].max() < 1.0 and np.all(col(flight, "yaw_ref") == 0.0)


def test_yaw_path_faces_along_the_path():
    path, start = sc.report_path("circle")
    flight = fly_path(path, sc.report_vehicle(), start, duration=40.0,
                      controller_options={"yaw_mode": "path"})
    t = col(flight, "t")
    heading = np.arctan2(col(flight, "vy"), col(flight, "vx"))
    err = yaw_error(flight, heading)[t >= flight.summary["capture_time_s"] + 2.0]
    print(f"yaw path: rms {np.sqrt(np.mean(err ** 2)):.2f} deg, max {err.max():.2f} deg")
    assert np.sqrt(np.mean(err ** 2)) < 3.0 and err.max() < 6.0


@pytest.mark.parametrize("yaw", [math.pi / 2, math.pi, -2.5])
def test_a_yaw_override_flies_the_same_path_at_any_yaw(yaw):
    """The thrust/rate map uses the full attitude: flying the circle at another constant yaw
    gives the same cross-track (to 1 cm rms) and holds that yaw once turned to it (a turn
    of pi takes pi / yaw_rate_max plus the ramps, 4.75 s)."""
    path, start = sc.report_path("circle")
    vehicle = sc.report_vehicle()

    def flight(yaw_cmd):
        ctrl = Controller(vehicle, path, initial_position=start)
        step = ctrl.step
        ctrl.step = lambda p, v, a, R, **kw: step(p, v, a, R, yaw=yaw_cmd, **kw)
        return fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=start), 30.0)

    base, turned = flight(0.0), flight(yaw)
    err = yaw_error(turned, yaw)[col(turned, "t") >= 8.0]
    d_ct = abs(base.summary["cross_track_rms_m"] - turned.summary["cross_track_rms_m"])
    print(f"yaw {yaw:.2f}: held to {err.max():.3f} deg, cross-track rms differs {d_ct:.4f} m")
    assert err.max() < 1.0 and d_ct < 0.01


def test_yaw_step_at_hover_within_the_yaw_limits():
    """A 180-degree override step at hover is turned, not stepped: within 5 degrees by the
    time a rate-limited turn takes (pi / yaw_rate_max plus the ramps at yaw_accel_max, + 1 s),
    |w3| <= yaw_rate_max, |dw3| <= yaw_accel_max dt per step, and the position does not move
    (1 cm)."""
    vehicle = sc.report_vehicle()
    ctrl = Controller(vehicle, None)
    plant = Quadrotor(sc.plant_params(vehicle), p0=tuple(TARGET))
    step = ctrl.step
    ctrl.step = lambda p, v, a, R, **kw: step(p, v, a, R, yaw=math.pi - 1e-6 if kw.get("target")
                                              is not None else None, **kw)
    flight = fly(ctrl, plant, 8.0, target_fn=lambda t: TARGET)
    t, err = col(flight, "t"), yaw_error(flight, math.pi - 1e-6)
    settle = t[np.flatnonzero(err > 5.0)[-1] + 1]
    w3 = col(flight, "wz")
    turn = math.pi / vehicle.yaw_rate_max + vehicle.yaw_rate_max / vehicle.yaw_accel_max
    print(f"yaw step: within 5 deg after {settle:.2f} s (turn {turn:.2f} s), |w3| max "
          f"{np.abs(w3).max():.3f}, |dw3| max {np.abs(np.diff(w3)).max():.4f}")
    assert settle <= turn + 1.0
    assert np.abs(w3).max() <= vehicle.yaw_rate_max * (1 + 1e-6)
    assert np.abs(np.diff(w3)).max() <= vehicle.yaw_accel_max * ctrl.dt * (1 + 1e-6)
    pos = flight.rows[:, [COLUMNS.index(c) for c in "xyz"]]
    assert np.max(np.linalg.norm(pos - TARGET, axis=1)) < 0.01


def test_yaw_path_faces_the_target_in_target_mode():
    flight = hover(start=(0.0, 0.0, 2.0), duration=6.0, yaw_mode="path")
    flight = None
    vehicle = sc.report_vehicle()
    ctrl = Controller(vehicle, None, yaw_mode="path")
    plant = Quadrotor(sc.plant_params(vehicle), p0=(0.0, 0.0, 2.0))
    flight = fly(ctrl, plant, 4.0, target_fn=lambda t: np.array([10.0, 10.0, 2.0]))
    err = yaw_error(flight, math.pi / 4)[col(flight, "t") >= 3.0]   # a 45 degree turn: 1.7 s
    assert err.max() < 2.0


# ------------------------------------------------------------------ moving target
def test_moving_target_feed_forward_removes_the_lag():
    """The target circling at 2 m/s: mean distance over t >= 10 s with position only, +
    velocity, + acceleration: with the target's v and a the lag is below 3 cm and a tenth of
    the position-only lag."""
    p_only, p_v, p_v_a = (after(chase(fn), 10.0, "cross_track") for fn in (
        sc.moving_target, lambda t: (*sc.moving_target_state(t)[:2], np.zeros(3)),
        sc.moving_target_state))
    print(f"moving target lag: position {p_only.mean():.3f} m, +v {p_v.mean():.3f}, "
          f"+v+a {p_v_a.mean():.3f}")
    assert p_v_a.mean() < 0.03 and p_v.mean() < 0.1 and p_v_a.mean() < p_only.mean() / 10


# ------------------------------------------------------------------ health flags
def flags(flight):
    return {f.name for f in Health if np.any(col(flight, "health").astype(int) & f)}


def test_a_clean_flight_raises_no_health_flag():
    path, start = sc.report_path("circle")
    flight = fly_path(path, sc.report_vehicle(), start, duration=20.0)
    assert not np.any(after(flight, 6.0, "health"))


def test_thrust_loss_below_hover_raises_thrust_and_disturbance_flags():
    """At 45 % thrust the vehicle cannot hover (f_max 0.45 * 20 < g): the command saturates
    and the estimate sits at its bound (g - f_max), and both are reported."""
    def on_step(info):
        if info.t >= 1.0:
            info.plant.params = dataclasses.replace(info.plant.params, thrust_scale=0.45)
    flight = hover(start=tuple(TARGET), duration=4.0, on_step=on_step)
    assert {"THRUST_SATURATED", "DISTURBANCE_SATURATED"} <= flags(flight)
    assert flight.summary["health_counts"]["disturbance_saturated"] > 0


def test_an_infeasible_start_raises_axis_infeasible():
    vehicle = sc.report_vehicle()
    ctrl = Controller(vehicle, None)
    plant = Quadrotor(sc.plant_params(vehicle), p0=(0.0, 0.0, 2.0), v0=(6.0, 0.0, 0.0))
    flight = fly(ctrl, plant, 2.0, target_fn=lambda t: TARGET)
    assert "AXIS_INFEASIBLE" in flags(flight)


def test_a_fast_yaw_step_raises_yaw_limited():
    vehicle = sc.report_vehicle()
    ctrl = Controller(vehicle, None, yaw_gain=30.0)
    cmd = ctrl.step(TARGET, np.zeros(3), np.zeros(3), np.eye(3), target=TARGET, yaw=3.0)
    assert cmd.health & Health.YAW_LIMITED and not cmd.health & Health.RATES_SATURATED
    assert abs(cmd.body_rates[2]) <= vehicle.yaw_accel_max * ctrl.dt * (1 + 1e-6)


def test_a_guidance_jump_to_another_branch_raises_progress_jump():
    """A hairpin: the two legs 1 m apart; the vehicle drifting 0.6 m toward the second leg is
    nearer to it, and the progress jumps ahead by the length of the turn."""
    hairpin = paths.Polyline([(0, 0, 2), (10, 0, 2), (10, 1, 2), (0, 1, 2)])
    ctrl = Controller(sc.report_vehicle(), hairpin, L=2.0, initial_position=(8.0, 0.0, 2.0))
    R = np.eye(3)
    first = ctrl.step((8.0, 0.0, 2.0), np.zeros(3), np.zeros(3), R)
    assert not first.health & Health.PROGRESS_JUMP
    # one sample there could be a glitch: the guidance's jump guard holds progress until a
    # second sample agrees (docs/guidance.md, rule 1), then the jump stands and is flagged
    held = ctrl.step((8.0, 0.6, 2.0), np.zeros(3), np.zeros(3), R)
    assert held.progress == first.progress
    jump = ctrl.step((8.0, 0.6, 2.0), np.zeros(3), np.zeros(3), R)
    assert jump.health & Health.PROGRESS_JUMP and jump.progress - first.progress > 2.5


# ------------------------------------------------------------------ lag, drag, wind
@pytest.mark.parametrize("mismatch, wind", [
    ({"rate_lag_tau": 0.02}, None), ({"rate_lag_tau": 0.04}, None),
    ({"rate_lag_tau": 0.06}, None), ({"drag_coeff": 0.3}, None),
    ({"drag_coeff": 0.3}, Wind(mean=(2.0, 1.0, 0.0), gust_std=1.0, seed=4)),
    ({"rate_lag_tau": 0.04, "thrust_scale": 0.9}, Wind(mean=(2.0, 1.0, 0.0), gust_std=1.0,
                                                        seed=5)),
], ids=["lag20ms", "lag40ms", "lag60ms", "drag0.3", "wind", "lag40ms-wind-sag"])
def test_rate_lag_drag_and_wind_on_the_noisy_circle(mismatch, wind):
    """Rate-loop lag up to 60 ms, drag, wind with gusts and a thrust sag on the noisy circle:
    cross-track rms <= 0.25 m, body-rate rms <= 0.3 rad/s, z peak-to-peak <= 0.1 m after
    capture, and at most 1 % of the steps relaxed (the plan absorbs the mismatch instead of
    chattering against it)."""
    path, start = sc.report_path("circle")
    vehicle = sc.report_vehicle()
    flight = fly_path(path, vehicle, start, duration=40.0, wind=wind,
                      noise=sc.estimate_noise(0), params=sc.plant_params(vehicle, **mismatch))
    s = flight.summary
    cap = s["capture_time_s"]
    w = rates_rms(flight, cap)
    z = after(flight, cap + 2.0, "z")
    print(f"{mismatch} wind={wind is not None}: ct rms {s['cross_track_rms_m']:.3f}, rates "
          f"{w:.3f}, z p-p {np.ptp(z):.3f}, infeasible {s['solver_status_counts']['INFEASIBLE']}")
    assert s["cross_track_rms_m"] <= 0.25 and w <= 0.3 and np.ptp(z) <= 0.1
    assert s["solver_status_counts"]["INFEASIBLE"] <= 0.01 * s["steps"]


# ------------------------------------------------------------------ airframes
@pytest.mark.parametrize("name", sorted(sc.AIRFRAMES))
def test_airframes_hover_and_follow_a_circle_with_their_own_limits(name):
    """Each airframe with its own vehicle limits and plant lag/drag: a 20 s hover after a
    +0.5 m step (no noise) and a 30 m circle with noise (L = 3 m: NLGL alone settles
    L^2 / 2R = 0.15 m inside a circle)."""
    vehicle, mismatch = sc.airframe(name)
    flight = hover(vehicle=vehicle, mismatch=mismatch, duration=30.0)
    z = after(flight, 10.0, "z")
    path = paths.Circle((0.0, 0.0, 2.0), 30.0)
    circle = fly_path(path, vehicle, (25.0, 0.0, 2.0), L=3.0, duration=60.0,
                      params=sc.plant_params(vehicle, **mismatch), noise=sc.estimate_noise(0))
    s = circle.summary
    w = rates_rms(circle, s["capture_time_s"] + 5.0)          # in cruise
    print(f"{name}: hover z p-p {np.ptp(z):.2e}; circle ct rms {s['cross_track_rms_m']:.3f}, "
          f"rates in cruise {w:.3f}, capture {s['capture_time_s']:.2f} s, relaxed steps "
          f"{s['solver_status_counts']['INFEASIBLE']}")
    assert np.ptp(z) <= 0.01
    assert s["capture_time_s"] is not None and s["cross_track_rms_m"] <= 0.3 and w <= 0.3
    assert s["thrust_limit_violations"] == s["rate_limit_violations"] == 0
    assert s["solver_status_counts"]["INFEASIBLE"] <= 0.05 * s["steps"]


# ------------------------------------------------------------------ faster control rates
@pytest.mark.parametrize("horizon,dt", [(20, 0.02), (40, 0.01)])
def test_generated_50_and_100_hz_instances_fly(horizon, dt):
    """The loop at 50 and 100 Hz (generated drops of the same 0.4 s horizon, smooth cost):
    hover and the noisy report circle."""
    inst = sweep_instance(horizon, dt, "smooth")
    flight = hover(inst, duration=20.0)
    assert flight.dt == dt and np.ptp(after(flight, 10.0, "z")) <= 0.01
    path, start = sc.report_path("circle")
    circle = fly_path(path, sc.report_vehicle(), start, duration=40.0, instance=inst,
                      noise=sc.estimate_noise(0))
    s = circle.summary
    w = rates_rms(circle, s["capture_time_s"])
    print(f"N={horizon} dt={dt}: circle ct rms {s['cross_track_rms_m']:.3f}, rates {w:.3f}")
    assert s["cross_track_rms_m"] <= 0.25 and w <= 0.3
    assert s["solver_status_counts"]["INFEASIBLE"] <= 0.01 * s["steps"]


# ------------------------------------------------------------------ the memory contract
def test_memory_is_seeded_from_the_measurement_after_a_reset():
    ctrl = Controller(sc.report_vehicle(), None)
    assert not ctrl.memory["initialized"]
    R = np.eye(3)
    cmd = ctrl.step((1.0, 2.0, 3.0), (0.5, 0.0, 0.0), (0.0, 0.0, 0.0), R, target=TARGET)
    np.testing.assert_allclose(cmd.initial[:, 0], (1.0, 2.0, 3.0), atol=1e-6)
    m = ctrl.memory
    assert m["initialized"] and m["thrust"] == pytest.approx(cmd.thrust)
    np.testing.assert_allclose(m["d_hat"], cmd.disturbance)
    ctrl.reset_memory()
    assert not ctrl.memory["initialized"]


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_a_held_yaw_loaded_beyond_pi_comes_out_wrapped(precision):
    """A loaded memory may hold a yaw reference up to 4 pi (e.g. an unwrapped log); the step
    holds it wrapped into (-pi, pi], never echoes it (CI fuzz finding, flight-held-yaw-beyond-pi)."""
    ctrl = Controller(sc.report_vehicle(), None, precision=precision)
    ctrl.step((0.0, 0.0, 2.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), np.eye(3), target=TARGET)
    m = ctrl.memory
    m["yaw_ref"] = 3.0 * np.pi + 0.25
    ctrl.load_memory(m)
    cmd = ctrl.step((0.0, 0.0, 2.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), np.eye(3), target=TARGET)
    assert -np.pi < cmd.yaw_ref <= np.pi
    assert cmd.yaw_ref == pytest.approx(-np.pi + 0.25, abs=1e-5)
    assert -np.pi < ctrl.memory["yaw_ref"] <= np.pi
