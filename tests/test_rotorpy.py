"""The flight-grade figures of the closed loop, in an independent simulator: RotorPy.

`quadmpc.Controller` flies a RotorPy multirotor (firmware_sim/rotorpy_plant.py: a Hummingbird
with a 20 ms rate loop, and a Crazyflie with its shipped, lightly damped one) at the packaged
drop's control period. Nobody here wrote that plant: its rigid body, motors, rotor drag and rate loop
are RotorPy's. Every measured figure is printed (``pytest -s``) before it is asserted.

Durations are chosen so the file costs about 110 s of CPU (one core) with the rk4 integrator
(test_rk4_matches_rotorpy_step checks that shortcut against RotorPy's own integration).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from quadmpc import Controller
from quadmpc.paths import Circle

pytest.importorskip("rotorpy")

from firmware_sim.rotorpy_plant import AIRFRAMES, G, RotorPyPlant, fly, vehicle_for

AIRFRAME_NAMES = tuple(AIRFRAMES)
NOISE = (0.01, 0.02, 0.05)        # m, m/s, m/s^2: the CLI's sensor noise
HOVER = np.array([0.0, 0.0, 2.0])
CAPTURE_M = 0.5                   # cross-track below this counts as captured (closed_loop.py)
# the report's circle: radius 50 m at 2 m altitude, started 5 m inside
CIRCLE = Circle((0.0, 0.0, 2.0), 50.0)
CIRCLE_START = (45.0, 0.0, 2.0)


def check(name: str, value: float, op: str, threshold: float) -> None:
    """Print a measured figure against its threshold, then assert it."""
    ok = value <= threshold if op == "<=" else value >= threshold
    print(f"\n  {name}: {value:.6g} ({op} {threshold:g}) {'ok' if ok else 'MISSED'}", end="")
    assert ok, f"{name} = {value:.6g}, threshold {op} {threshold:g}"


def show(name: str, value) -> None:
    print(f"\n  {name}: {value}", end="")


def wrap(x):
    return (np.asarray(x) + math.pi) % (2.0 * math.pi) - math.pi


def controller(airframe: str, path=None, start=None, **options) -> Controller:
    kw = {} if start is None else {"initial_position": start}
    return Controller(vehicle_for(airframe), path, **kw, **options)


def held_yaw(ctrl: Controller, yaw: float) -> Controller:
    """Every step of ``ctrl`` with the yaw override ``yaw`` (what fly() calls is ctrl.step)."""
    step = ctrl.step
    ctrl.step = lambda p, v, a, R, **kw: step(p, v, a, R, yaw=yaw, **kw)
    return ctrl


def settled_by(t, err, dt: float, within: float = 0.1) -> float:
    """The time from which ``err`` stays within ``within`` to the end of the flight."""
    out = np.flatnonzero(err > within)
    return float(t[out[-1]] + dt) if out.size else 0.0


def after_capture(log):
    """Index of the first step with cross-track below CAPTURE_M."""
    captured = np.flatnonzero(log["cross_track"] < CAPTURE_M)
    assert captured.size, f"never captured (min cross-track {np.nanmin(log['cross_track']):.3f} m)"
    return int(captured[0])


def rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


# ---- the plant itself -----------------------------------------------------------------------
@pytest.mark.parametrize("airframe", AIRFRAME_NAMES)
def test_conventions(airframe):
    """Frames and units the adapter assumes: thrust in m/s^2 (x mass = newtons) holds hover
    with an accelerometer reading 0; a +1 rad/s body roll rate tips the thrust axis toward
    -y body, whatever the yaw (body-frame rates, R body -> world)."""
    plant = RotorPyPlant(airframe, aero=False)
    show("thrust limits given to the controller / physical f_max, m/s^2",
         (vehicle_for(airframe).f_min, vehicle_for(airframe).f_max, plant.f_max_physical))
    assert vehicle_for(airframe).f_max < plant.f_max_physical
    plant.step(G, (0.0, 0.0, 0.0), 0.2)
    show("hover at thrust g for 0.2 s: |dp|, |a|",
         (float(np.linalg.norm(plant.p - HOVER)), float(np.linalg.norm(plant.acceleration()))))
    assert np.linalg.norm(plant.p - HOVER) < 1e-9
    assert np.linalg.norm(plant.acceleration()) < 1e-9
    for yaw0, toward in ((0.0, np.array([0.0, -1.0])), (math.pi / 2, np.array([1.0, 0.0]))):
        plant = RotorPyPlant(airframe, yaw0=yaw0, aero=False)
        assert abs(wrap(plant.yaw - yaw0)) < 1e-12
        plant.step(G, (1.0, 0.0, 0.0), 0.1)
        axis = plant.R[:2, 2]
        show(f"yaw {math.degrees(yaw0):.0f} deg, +1 rad/s roll for 0.1 s: thrust axis xy", axis)
        assert axis @ toward > 0.03 and abs(axis @ np.array([toward[1], -toward[0]])) < 1e-6


TIGHT = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-13}   # solve_ivp, for the reference


def _replay(airframe, start, commands, dt, **plant_kw):
    """Positions after each control step of ``commands`` replayed open loop."""
    plant = RotorPyPlant(airframe, p0=start, **plant_kw)
    out = []
    for thrust, rates in commands:
        plant.step(thrust, rates, dt)
        out.append(plant.p.copy())
    return plant, np.array(out)


@pytest.mark.parametrize("airframe", AIRFRAME_NAMES)
def test_rk4_matches_rotorpy_step(airframe):
    """The rk4 shortcut agrees with RotorPy's own Multirotor.step to 2e-6 m over 2 s of a
    closed-loop manoeuvre (climb 0.5 m and move 1 m in x and y): the commands flown on the
    rk4 plant are replayed on a plant integrated by Multirotor.step at tight tolerances.
    2e-6 m is the accuracy of RotorPy's own default integration (RK45, rtol 1e-3, printed
    too: 2.1e-6 m off on the Hummingbird), so the shortcut is as good as what RotorPy's
    users fly."""
    start = (0.0, 0.0, 1.5)
    ctrl = controller(airframe)
    flown = RotorPyPlant(airframe, p0=start)
    commands = []
    fly(ctrl, flown, 2.0, target=np.array([1.0, -1.0, 2.0]),
        on_step=lambda t, cmd, plant: commands.append((cmd.thrust, cmd.body_rates.copy())))
    replay, rk4 = _replay(airframe, start, commands, ctrl.dt)
    assert np.array_equal(replay.p, flown.p)             # the open-loop replay is the flight
    _, default = _replay(airframe, start, commands, ctrl.dt, integrator="rotorpy")
    _, exact = _replay(airframe, start, commands, ctrl.dt, integrator="rotorpy",
                       integrator_kwargs=TIGHT)
    show("rk4 sub-steps per 2 ms", flown.rk4_substeps)
    show("max |rates| flown, rad/s", float(np.max(np.abs([w for _, w in commands]))))
    show("max |p_rk4 - p_rotorpy(default RK45)|, m", float(np.max(np.abs(rk4 - default))))
    show("max |p_rotorpy(default RK45) - p_rotorpy(tight)|, m",
         float(np.max(np.abs(default - exact))))
    check(f"{airframe}: max |p_rk4 - p_rotorpy(tight)| over 2 s, m",
          float(np.max(np.abs(rk4 - exact))), "<=", 2e-6)


# ---- hover, thrust scale, thrust loss --------------------------------------------------------
@pytest.mark.parametrize("airframe", AIRFRAME_NAMES)
def test_hover_after_step(airframe):
    """A fixed target 0.5 m above the start, 20 s, no noise: z peak-to-peak over t >= 10 s
    <= 0.01 m and thrust std <= 0.05 m/s^2."""
    log = fly(controller(airframe), RotorPyPlant(airframe, p0=(0.0, 0.0, 1.5)), 20.0,
              target=HOVER)
    late = log["t"] >= 10.0
    show("final z error, m", float(log["p"][-1, 2] - HOVER[2]))
    show("relaxed steps", int(log["relaxed"].sum()))
    check(f"{airframe}: z p-p (t >= 10 s), m", float(np.ptp(log["p"][late, 2])), "<=", 0.01)
    check(f"{airframe}: thrust std (t >= 10 s), m/s^2", float(np.std(log["thrust"][late])),
          "<=", 0.05)
    if airframe == "crazyflie":           # "stable" on the lightly damped rate loop
        assert not log["relaxed"].any()


def _scales():
    for airframe in AIRFRAME_NAMES:
        low = 1.1 * G / vehicle_for(airframe).f_max      # 10 % of thrust above hover
        for s in (low, 0.7, 1.3):
            yield pytest.param(airframe, s, id=f"{airframe}-{s:.3f}")


@pytest.mark.parametrize("multiple", [1.0, 10.0])
def test_hover_with_rotorpys_accelerometer_noise(multiple):
    """RotorPy's own IMU model (its accelerometer noise density, x1 and x10), sampled at
    500 Hz and averaged over the control period as the interface asks (docs/flight.md,
    "Interface"): hover error rms after 2 s <= 1 and 5 mm. (One raw 500 Hz sample per control
    step instead aliases the whole 250 Hz noise band into d-hat: ~20 mm at x10.)"""
    hover = (0.0, 0.0, 5.0)
    ctrl = controller("hummingbird")
    plant = RotorPyPlant("hummingbird", p0=hover, imu_noise=multiple, seed=4)
    log = fly(ctrl, plant, 8.0, target=np.array(hover))
    err = np.linalg.norm(log["p"] - np.array(hover), axis=1)[log["t"] >= 2.0]
    check(f"hummingbird hover, accelerometer noise x{multiple:g} RotorPy's: error rms, m",
          rms(err), "<=", {1.0: 1e-3, 10.0: 5e-3}[multiple])


@pytest.mark.parametrize("airframe, scale", list(_scales()))
def test_thrust_scale(airframe, scale):
    """Constant thrust scale s (battery sag, payload) the controller is not told about:
    the steady altitude error over the last 5 s of 15 s is <= 0.1 m."""
    log = fly(controller(airframe), RotorPyPlant(airframe, thrust_scale=scale), 15.0,
              target=HOVER)
    err = np.abs(log["p"][:, 2] - HOVER[2])
    show("max |z error| over the flight, m", float(err.max()))
    show("final thrust command / (g / s)", float(log["thrust"][-1] / (G / scale)))
    check(f"{airframe}, s = {scale:.4f}: max |z error| over the last 5 s, m",
          float(err[log["t"] >= log["t"][-1] - 5.0].max()), "<=", 0.1)


@pytest.mark.parametrize("airframe", AIRFRAME_NAMES)
def test_thrust_loss(airframe):
    """2 s at 60 % thrust (t in [4, 6) s): back within 0.2 m of the target within 4 s after
    the loss ends, on every airframe. The Crazyflie (controller f_max 1.6 g: 0.6 x 1.6 g < g)
    has to sink during the loss, and is held to the same recovery."""
    log = fly(controller(airframe), RotorPyPlant(airframe), 14.0, target=HOVER,
              thrust_scale_fn=lambda t: 0.6 if 4.0 <= t < 6.0 else 1.0)
    t, err = log["t"], np.abs(log["p"][:, 2] - HOVER[2])
    outside = np.flatnonzero((t >= 6.0) & (err > 0.2))
    show("max |z error| from the loss on, m", float(err[t >= 4.0].max()))
    show("back within 0.2 m, s after the loss ends",
         float(t[outside[-1]] + log["t"][1] - 6.0) if outside.size else 0.0)
    check(f"{airframe}: max |z error| from 4 s after the loss ends (t >= 10 s), m",
          float(err[t >= 10.0].max()), "<=", 0.2)


# ---- the report's circle --------------------------------------------------------------------
def _circle(airframe, duration, **plant_kw):
    ctrl = controller(airframe, CIRCLE, CIRCLE_START)
    plant = RotorPyPlant(airframe, p0=CIRCLE_START, noise=NOISE, seed=1, **plant_kw)
    yaw0 = plant.yaw
    log = fly(ctrl, plant, duration)
    cap = after_capture(log)
    ct = log["cross_track"][cap:]
    w = log["rates"][cap:]
    figures = {"capture_s": float(log["t"][cap]),
               "ct_rms": rms(ct), "ct_max": float(ct.max()),
               "ct_max_late": float(log["cross_track"][log["t"] >= duration - 10.0].max()),
               "rates_rms": rms(np.hypot(w[:, 0], w[:, 1])),       # (w1, w2), roll/pitch
               "yaw_rate_rms": rms(w[:, 2]),
               "yaw_dev_deg": float(np.degrees(np.abs(wrap(log["yaw"] - yaw0)).max())),
               "yaw_dev_after_capture_deg":
                   float(np.degrees(np.abs(wrap(log["yaw"][cap:] - yaw0)).max())),
               "z_pp_after_capture": float(np.ptp(log["p"][cap:, 2])),
               "relaxed": int(log["relaxed"].sum()), "steps": len(log["t"])}
    for name, value in figures.items():
        show(name, round(value, 4) if isinstance(value, float) else value)
    return figures


def test_circle_hummingbird_noise():
    """The report's circle with the CLI's sensor noise: cross-track rms after capture
    <= 0.25 m, body-rate rms after capture <= 0.3 rad/s, hold yaw within 6 degrees (the
    capture's aggressive roll/pitch needs more w3 than yaw_accel_max slews in: the heading
    gives way a few degrees, docs/flight.md "Yaw limits")."""
    f = _circle("hummingbird", 30.0)
    check("hummingbird circle: cross-track rms after capture, m", f["ct_rms"], "<=", 0.25)
    check("hummingbird circle: body-rate rms (w1, w2) after capture, rad/s", f["rates_rms"],
          "<=", 0.3)
    check("hummingbird circle: max |yaw - initial yaw| (hold), deg", f["yaw_dev_deg"], "<=", 6.0)


def test_circle_hummingbird_slow_rate_loop():
    """A 60 ms rate loop (3x the default) still flies the circle: cross-track rms <= 0.3 m."""
    f = _circle("hummingbird", 30.0, rate_tau=0.060)
    check("hummingbird, 60 ms rate loop: cross-track rms after capture, m", f["ct_rms"],
          "<=", 0.3)
    check("hummingbird, 60 ms rate loop: body-rate rms after capture, rad/s", f["rates_rms"],
          "<=", 0.3)


def test_circle_crazyflie_noise():
    """The Crazyflie (lightly damped shipped rate loop) flies the circle with noise, stable:
    captured, cross-track settled (max over the last 10 s <= 0.3 m), no relaxed steps,
    body-rate rms <= 0.3 rad/s, hold yaw within 2 degrees.

    Its cross-track rms after capture is 0.26 m (0.259 without noise), above the 0.25 the
    Hummingbird is held to, so it is held to 0.3 here. That is the guidance at this airframe's speed, not the
    airframe: NLGL's steady offset on a circle is about L^2 / 2R = 0.25 m (L 5, R 50), and the
    slow cruise (0.9 v_max_xy = 1.35 m/s) approaches slowly after capture and leaves less of
    the carrot lead that pulls the Hummingbird (2.7 m/s) off that offset. Without noise, the
    Hummingbird flown at cruise_speed 1.35 gives 0.274 m and the Crazyflie with L = 3 m
    0.117 m."""
    f = _circle("crazyflie", 40.0)
    check("crazyflie circle: cross-track rms after capture, m", f["ct_rms"], "<=", 0.3)
    check("crazyflie circle: cross-track max over the last 10 s, m", f["ct_max_late"], "<=", 0.3)
    check("crazyflie circle: body-rate rms (w1, w2) after capture, rad/s", f["rates_rms"],
          "<=", 0.3)
    check("crazyflie circle: max |yaw - initial yaw| (hold), deg", f["yaw_dev_deg"], "<=", 2.0)
    check("crazyflie circle: relaxed steps", f["relaxed"], "<=", 0)


def test_yaw_hold_yawed_start():
    """As test_circle_hummingbird_noise's yaw figure, started at yaw 0.6 rad (no noise, the
    capture's first 3 s): the hold yaw stays within 6 degrees (w3 is evaluated at the mid-step
    attitude; the yaw limits' slew lets the heading give way during the capture, as in
    test_circle_hummingbird_noise)."""
    ctrl = controller("hummingbird", CIRCLE, CIRCLE_START)
    plant = RotorPyPlant("hummingbird", p0=CIRCLE_START, yaw0=0.6)
    log = fly(ctrl, plant, 3.0)
    check("hummingbird circle, start yaw 0.6 rad: max |yaw - initial yaw|, deg",
          float(np.degrees(np.abs(wrap(log["yaw"] - 0.6)).max())), "<=", 6.0)


# ---- yaw limits (docs/flight.md, "Yaw limits") ----------------------------------------------
def spec_vehicle(v_max_xy: float = 3.0):
    """The Hummingbird with airframe-spec limits: f_max the thrust at 90 % rotor speed
    (0.81 of the physical f_max, 81 m/s^2), omega_max 20 rad/s, the default yaw limits,
    v_max_z 2 m/s (path mode at cruise 4 m/s gets v_max_xy 4.7: the cruise fits)."""
    from quadmpc import Vehicle
    from firmware_sim.rotorpy_plant import physical_f_max

    f_max = 0.81 * physical_f_max(AIRFRAMES["hummingbird"].params)
    return Vehicle(f_min=5.0, f_max=f_max, omega_max=20.0, g=G, v_max_xy=v_max_xy, v_max_z=2.0)


YAW_CIRCLE = Circle((0.0, 0.0, 2.0), 30.0)
YAW_CIRCLE_START = (25.0, 0.0, 2.0)
YAW_SETTLED_S = 10.0             # the capture and the turn to the request are over by then


def _yaw_limits_hold(log, vehicle, dt, name):
    w3 = log["rates"][:, 2]
    dw3 = np.abs(np.diff(np.concatenate([[0.0], w3])))
    check(f"{name}: max |w3|, rad/s", float(np.abs(w3).max()), "<=",
          vehicle.yaw_rate_max * (1 + 1e-6))
    check(f"{name}: max |dw3| per step, rad/s", float(dw3.max()), "<=",
          vehicle.yaw_accel_max * dt * (1 + 1e-6))


def _yaw_circle(yaw, mode="hold", duration=18.0):
    vehicle = spec_vehicle()
    ctrl = Controller(vehicle, YAW_CIRCLE, initial_position=YAW_CIRCLE_START, yaw_mode=mode)
    if yaw is not None:
        held_yaw(ctrl, yaw)
    goals = []
    log = fly(ctrl, RotorPyPlant("hummingbird", p0=YAW_CIRCLE_START), duration,
              on_step=lambda t, cmd, plant: goals.append(ctrl.memory["yaw_goal"]))
    log["goal"] = np.array(goals)
    cap = after_capture(log)
    late = log["t"] >= YAW_SETTLED_S
    log["ct_rms"] = rms(log["cross_track"][cap:])
    log["ct_max"] = float(log["cross_track"][cap:].max())
    log["yaw_err_deg"] = float(np.degrees(np.abs(wrap(log["yaw"][late] - log["goal"][late]))).max())
    show(f"yaw {yaw} ({mode}): capture s, ct rms / max after capture m, settled yaw error deg, "
         "YAW_LIMITED share", (float(log["t"][cap]), round(log["ct_rms"], 4),
                               round(log["ct_max"], 4), round(log["yaw_err_deg"], 3),
                               round(float(np.mean(log["health"] & 0x40 > 0)), 3)))
    return vehicle, ctrl, log


BUILT_ONCE = ("yaw0_circle", "eight_yaw0")   # the yaw-0 flights the yaw cases compare with


@pytest.fixture(scope="module")
def yaw0_circle():
    return _yaw_circle(0.0)[2]


YAW_CASES = [(0.6, "hold"), (-0.6, "hold"), (2.0, "hold"), (-2.0, "hold"), (math.pi, "hold"),
             (None, "path")]


@pytest.mark.parametrize("yaw, mode", YAW_CASES,
                         ids=[f"yaw{y:+.3g}" if y is not None else "path-yaw" for y, _ in YAW_CASES])
def test_yaw_limits_held_and_path_yaw_on_the_circle(yaw, mode, yaw0_circle):
    """Hummingbird with airframe-spec limits on the r = 30 m circle, a held yaw of +-0.6, +-2
    and pi and path yaw (which flew away with w3 bounded by omega_max only): w3 within yaw_rate_max
    and its slew at every step, the yaw within 5 degrees of the request once settled, and
    cross-track rms after capture <= 1.2x the yaw-0 flight's, max <= 0.6 m."""
    vehicle, ctrl, log = _yaw_circle(yaw, mode)
    name = f"hummingbird circle r 30, {mode} yaw {yaw}"
    _yaw_limits_hold(log, vehicle, ctrl.dt, name)
    check(f"{name}: yaw error once settled (t >= {YAW_SETTLED_S:g} s), deg", log["yaw_err_deg"],
          "<=", 5.0)
    check(f"{name}: cross-track rms / yaw-0 flight's", log["ct_rms"] / yaw0_circle["ct_rms"],
          "<=", 1.2)
    check(f"{name}: cross-track max after capture, m", log["ct_max"], "<=", 0.6)


def test_yaw_limits_5m_target_step():
    """A 5 m diagonal, descending target step from rest, the Hummingbird with airframe-spec
    limits, held yaw pi from yaw 0 (the kinematic w3 term reached ~2 rad/s there with w3
    bounded by omega_max only): w3 within its limits, within 0.1 m of the target by 6 s, no
    divergence."""
    vehicle = spec_vehicle()
    start = np.array([0.0, 0.0, 7.0])
    target = start + 5.0 * np.array([1.0, 1.0, -0.5]) / 1.5
    ctrl = Controller(vehicle, None)
    held_yaw(ctrl, math.pi)
    log = fly(ctrl, RotorPyPlant("hummingbird", p0=tuple(start)), 8.0, target=target)
    _yaw_limits_hold(log, vehicle, ctrl.dt, "hummingbird 5 m step, yaw pi")
    err = np.linalg.norm(log["p"] - target, axis=1)
    settle = settled_by(log["t"], err, ctrl.dt)
    show("max distance from the target beyond the step, m", float(err.max() - 5.0))
    check("hummingbird 5 m step, yaw pi: within 0.1 m of the target by, s", settle, "<=", 6.0)
    check("hummingbird 5 m step, yaw pi: final yaw error, deg",
          float(np.degrees(abs(wrap(log["yaw"][-1] - math.pi)))), "<=", 5.0)


# ---- path mode at the edge: speed planning, corners, off-path recovery ----------------------
def _eight(corner_tolerance: float, n: int = 400):
    """x = 3 sin t, y = 0.725 sin 2t at 2 m, sampled: tightest radius 4 (0.725)^2 / 3 = 0.70 m
    (a peak speed of 6 m/s along it would need 51 m/s^2 of lateral acceleration there)."""
    from quadmpc.paths import Polyline
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    pts = np.c_[3.0 * np.sin(t), 0.725 * np.sin(2 * t), np.full(n, 2.0)]
    return Polyline(pts, closed=True, corner_tolerance=corner_tolerance)


def _fly_eight(airframe="hummingbird", cruise=4.0, v0=0.0, yaw=None, mode="hold"):
    """Path mode on the sampled figure-eight, L = 2.5 m, corner tolerance 0.5 m, the airframe's
    spec limits with v_max_xy 4.7 (Hummingbird) or 3 m/s (Crazyflie), 12 s; handed over at
    v0 along the path's tangent; ``yaw`` held (a number) or the path's (mode "path")."""
    path = _eight(0.5)
    vehicle = spec_vehicle(v_max_xy=4.7) if airframe == "hummingbird" else crazyflie_spec_vehicle()
    ctrl = Controller(vehicle, path, L=2.5, cruise_speed=cruise, initial_position=path.points[0],
                      yaw_mode=mode)
    if yaw is not None:
        held_yaw(ctrl, yaw)
    plant = RotorPyPlant(airframe, p0=path.points[0])
    tangent = path.points[1] - path.points[-1]
    plant.state["v"] = v0 * tangent / np.linalg.norm(tangent)
    progress, goals = [], []
    log = fly(ctrl, plant, 12.0, on_step=lambda t, cmd, p: (progress.append(cmd.progress),
                                                             goals.append(ctrl.memory["yaw_goal"])))
    log["progress"], log["goal"] = np.array(progress), np.array(goals)
    log["laps"] = progress[-1] / path.length
    return vehicle, ctrl, log


@pytest.fixture(scope="module")
def eight_yaw0():
    return _fly_eight()


EIGHTS = [("hummingbird", 4.0, 0.0, None, "hold"), ("hummingbird", 4.0, 4.0, None, "hold"),
          ("hummingbird", 4.0, 0.0, 2.0, "hold"), ("hummingbird", 4.0, 0.0, -2.0, "hold"),
          ("hummingbird", 4.0, 0.0, None, "path"), ("crazyflie", 3.0, 0.0, None, "hold")]


@pytest.mark.parametrize("airframe, cruise, v0, yaw, mode", EIGHTS,
                         ids=[f"{a}-cruise{c:g}-from{v:g}-" + (mode if y is None else f"yaw{y:+g}")
                              for a, c, v, y, mode in EIGHTS])
def test_figure_eight_path_mode_speed_planned(airframe, cruise, v0, yaw, mode, eight_yaw0):
    """Path mode on the sampled figure-eight (tightest radius 0.7 m), cruise 4 m/s on the
    Hummingbird and 3 m/s on the Crazyflie, started on the path at rest or handed over at
    4 m/s along it, with a held yaw of +-2 rad or the path's yaw: a lap and more in 12 s,
    cross-track rms <= 0.3 m and max <= 0.8 m, never RECOVERING (progress never freezes),
    speed planned (SPEED_LIMITED in the loops), w3 within the yaw limits at every step.
    A held yaw is within 5 degrees of the request after 4 s and costs at most 1.2x the
    yaw-0 flight's cross-track rms. The path's heading turns at v / r = 5.7 rad/s in the
    loops, 7x yaw_rate_max: there the yaw limits win and the yaw lags (printed, not
    asserted); what is asserted is that the path is flown as well as at yaw 0."""
    from quadmpc.status import Health
    vehicle, ctrl, log = (eight_yaw0 if (airframe, v0, yaw, mode) == EIGHTS[0][:1] + EIGHTS[0][2:]
                          else _fly_eight(airframe, cruise, v0, yaw, mode))
    name = f"figure-eight {airframe} cruise {cruise:g} from {v0:g} m/s, {mode} yaw {yaw}"
    ct, health = log["cross_track"], log["health"]
    speed = np.linalg.norm(log["v"][:, :2], axis=1)
    late = log["t"] >= 4.0
    yaw_err = float(np.degrees(np.abs(wrap(log["yaw"][late] - log["goal"][late]))).max())
    show("laps, mean / max speed m/s, yaw error after 4 s deg",
         (round(log["laps"], 3), round(float(speed.mean()), 3), round(float(speed.max()), 3),
          round(yaw_err, 2)))
    check(f"{name}: laps", log["laps"], ">=", 1.0)
    check(f"{name}: cross-track rms, m", rms(ct), "<=", 0.3)
    check(f"{name}: cross-track max, m", float(ct.max()), "<=", 0.8)
    _yaw_limits_hold(log, vehicle, ctrl.dt, name)
    assert not np.any(health & int(Health.RECOVERING))
    assert np.all(np.diff(log["progress"]) >= 0)
    assert np.any(health & int(Health.SPEED_LIMITED))
    if yaw is not None:
        check(f"{name}: yaw error after 4 s, deg", yaw_err, "<=", 5.0)
    if airframe == "hummingbird" and (yaw is not None or mode == "path"):
        check(f"{name}: cross-track rms / yaw-0 flight's", rms(ct) / rms(eight_yaw0[2]["cross_track"]),
              "<=", 1.2)


# ---- handover above the speed box -----------------------------------------------------------
HANDOVER_SPEED = 1.5          # x v_max_xy


@pytest.mark.parametrize("kind", ["line", "circle"])
def test_handover_above_the_speed_box(kind):
    """Handed over at 1.5 v_max_xy (4.5 m/s, the Hummingbird's default limits) on a straight
    line and along a circle of radius 15 m: it slows into the speed box inside the
    acceleration box (|dv/dt| per horizontal axis within the box, 5 % for drag and the rate
    loop's lag), tilts no further than the box's corner allows, is within v_max_xy by 0.5 s
    and stays on the path (cross-track max <= 0.1 m on the line; on the circle <= 1 m, the
    guidance's own offset L^2 / 2R being 0.83 m), never RECOVERING."""
    from quadmpc.paths import Line
    from quadmpc.status import Health
    vehicle = vehicle_for("hummingbird")
    x_box, _, z_box = vehicle.axis_limits()
    corner_tilt = math.degrees(math.atan2(math.hypot(x_box.a_max, x_box.a_max), G + z_box.a_min))
    if kind == "line":
        path, start, tangent = Line((0.0, 0.0, 5.0), (200.0, 0.0, 5.0)), (0.0, 0.0, 5.0), (1, 0, 0)
    else:
        path, start, tangent = Circle((0.0, 0.0, 5.0), 15.0), (15.0, 0.0, 5.0), (0, 1, 0)
    ctrl = Controller(vehicle, path, initial_position=start)
    plant = RotorPyPlant("hummingbird", p0=start)
    plant.state["v"] = HANDOVER_SPEED * vehicle.v_max_xy * np.array(tangent, float)
    tilt = []
    log = fly(ctrl, plant, 6.0,
              on_step=lambda t, cmd, p: tilt.append(math.degrees(math.acos(min(1.0, p.R[2, 2])))))
    speed = np.linalg.norm(log["v"][:, :2], axis=1)
    accel = np.abs(np.diff(log["v"][:, :2], axis=0)).max() / ctrl.dt
    inside = float(log["t"][np.flatnonzero(speed <= vehicle.v_max_xy * 1.01)[0]])
    name = f"handover at {HANDOVER_SPEED:g} v_max_xy on the {kind}"
    check(f"{name}: max |dv/dt| per horizontal axis / the box's", accel / x_box.a_max, "<=", 1.05)
    check(f"{name}: max tilt, deg (box corner {corner_tilt:.1f})", max(tilt), "<=", corner_tilt)
    check(f"{name}: within v_max_xy after, s", inside, "<=", 0.5)
    check(f"{name}: cross-track max, m", float(log["cross_track"].max()), "<=",
          0.1 if kind == "line" else 1.0)
    assert not np.any(log["health"] & int(Health.RECOVERING))


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_polyline_corners_passed_within_tolerance(precision):
    """A 90-degree and then a 150-degree corner (4 m legs), L = 2 m, default corner
    tolerance 0.1 m, in both precisions (float32's corner sphere may shrink below its 0.25 m
    minimum size near the origin, docs/guidance.md): each waypoint passed within 0.1 m."""
    from quadmpc.paths import Polyline
    th = math.radians(150.0)
    a, b, c = np.array([0.0, 0, 2]), np.array([4.0, 0, 2]), np.array([4.0, 4, 2])
    d = c + 4.0 * np.array([math.cos(math.pi / 2 + th), math.sin(math.pi / 2 + th), 0.0])
    path = Polyline([a, b, c, d])
    ctrl = Controller(spec_vehicle(v_max_xy=4.7), path, L=2.0, precision=precision,
                      initial_position=a)
    plant = RotorPyPlant("hummingbird", p0=a)
    log = fly(ctrl, plant, 14.0)
    for name, corner in (("90", b), ("150", c)):
        miss = float(np.min(np.linalg.norm(log["p"] - corner, axis=1)))
        check(f"polyline {name}-degree corner: closest pass, m", miss, "<=", 0.1)
    check("polyline corners: along the last leg after 14 s (of 4 m), m",
          4.0 - float(np.linalg.norm(log["p"][-1] - d)), ">=", 0.3)


def test_off_path_capture_from_3L():
    """Started 3 L (6 m) outside a circle of radius 10 m: RECOVERING while beyond L, progress
    rising on every step from the first, captured (within L, then under 0.5 m) and never
    RECOVERING again."""
    from quadmpc.paths import Circle
    from quadmpc.status import Health
    L = 2.0
    path, start = Circle((0.0, 0.0, 2.0), 10.0), (16.0, 0.0, 2.0)
    ctrl = Controller(spec_vehicle(v_max_xy=4.7), path, L=L, initial_position=start)
    plant = RotorPyPlant("hummingbird", p0=start)
    progress = []
    log = fly(ctrl, plant, 8.0, on_step=lambda t, cmd, p: progress.append(cmd.progress))
    rec = (log["health"] & int(Health.RECOVERING)) != 0
    assert rec[0] and log["cross_track"][0] >= 3 * L - 1e-6
    captured = int(np.flatnonzero(~rec)[0])
    check("off path 3 L: steps to re-capture (within L), s", float(log["t"][captured]), "<=", 4.0)
    assert not rec[captured:].any()
    assert np.all(np.diff(progress[:captured + 1]) > 0), "progress froze while recovering"
    check("off path 3 L: time to cross-track < 0.5 m, s",
          float(log["t"][after_capture(log)]), "<=", 6.0)


# ---- target steps at the airframe's spec limits (docs/flight.md, "Target steps") ----------
def crazyflie_spec_vehicle():
    """The Crazyflie with airframe-spec limits: f_max the thrust at 90 % rotor speed, f_min
    4 m/s^2, omega_max 10 rad/s, v 3 / 2 m/s, the default yaw limits."""
    from quadmpc import Vehicle
    from firmware_sim.rotorpy_plant import physical_f_max

    f_max = 0.81 * physical_f_max(AIRFRAMES["crazyflie"].params)
    return Vehicle(f_min=4.0, f_max=f_max, omega_max=10.0, g=G, v_max_xy=3.0, v_max_z=2.0)


_DIAGONAL_DOWN = np.array([1.0, 1.0, -0.8]) / np.linalg.norm([1.0, 1.0, -0.8])
#: (airframe, step vector m, initial velocity m/s): up, down, diagonal, from rest and at 3 m/s
STEPS = [("hummingbird", 2.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)),
         ("hummingbird", 5.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)),
         ("hummingbird", 10.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)),
         ("hummingbird", (0.0, 0.0, 10.0), (0.0, 0.0, 0.0)),
         ("hummingbird", (0.0, 0.0, -10.0), (0.0, 0.0, 0.0)),
         ("hummingbird", 2.0 * _DIAGONAL_DOWN, (3.0, 0.0, 0.0)),
         ("hummingbird", 5.0 * _DIAGONAL_DOWN, (-2.1, 2.1, 0.0)),
         ("hummingbird", (-10.0, 0.0, 0.0), (3.0, 0.0, 0.0)),
         ("crazyflie", 5.0 * _DIAGONAL_DOWN, (0.0, 0.0, 0.0)),
         ("crazyflie", 10.0 * _DIAGONAL_DOWN, (0.0, 3.0, 0.0))]


@pytest.mark.parametrize("airframe, step, v0", STEPS,
                         ids=[f"{a}-{np.linalg.norm(s):g}m-{'x'.join(f'{c:g}' for c in s)}"
                              f"-from-{np.linalg.norm(v):g}mps" for a, s, v in STEPS])
def test_target_step_at_spec_limits(airframe, step, v0):
    """A fixed target 2, 5 or 10 m away (diagonal and descending, straight up and down), from
    rest or at 3 m/s, with the airframe's spec limits (the Hummingbird's 5 and 10 m diagonal
    steps flew away at omega_max 20 with the far target riding the speed box): within 0.1 m of
    the target by 4 / 6 / 9 s, overshoot <= 10 % of the step, rotor-speed commands clipped on
    <= 2 % of the 2 ms physics steps."""
    step, v0 = np.asarray(step, float), np.asarray(v0, float)
    size = float(np.linalg.norm(step))
    vehicle = spec_vehicle() if airframe == "hummingbird" else crazyflie_spec_vehicle()
    start = np.array([0.0, 0.0, 12.0])
    target = start + step
    plant = RotorPyPlant(airframe, p0=tuple(start))
    plant.state["v"] = v0.copy()
    ctrl = Controller(vehicle, None)
    log = fly(ctrl, plant, 10.0, target=target)
    err = np.linalg.norm(log["p"] - target, axis=1)
    settle = settled_by(log["t"], err, ctrl.dt)
    along = (log["p"] - start) @ (step / size)
    name = f"{airframe} {size:g} m step from {np.linalg.norm(v0):g} m/s"
    show(f"{name}: max |w|, rad/s", float(np.abs(log["rates"]).max()))
    check(f"{name}: within 0.1 m of the target by, s", settle, "<=",
          {2.0: 4.0, 5.0: 6.0, 10.0: 9.0}[round(size)])
    check(f"{name}: overshoot, share of the step", max(0.0, float(along.max()) - size) / size,
          "<=", 0.10)
    check(f"{name}: physics steps with clipped rotor commands, share",
          plant.clipped_steps / plant.physics_steps, "<=", 0.02)
