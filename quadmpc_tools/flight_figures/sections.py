"""The flights behind each table of docs/flight.md §6, set up as tests/test_flight_loop.py
(and tests/test_yaw_limits.py for the yaw limits) sets them up: firmware_sim/setups.py holds
the shared setups and readers; the rest is the tests' own few lines, repeated here.

A section is a function returning its rows (dicts of plain numbers and strings); ``COLUMNS``
says how the table shows them: (key, header, format)."""
from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import quadmpc
from firmware_sim import scenarios as sc
from firmware_sim.closed_loop import COLUMNS as LOG, fly, fly_path
from firmware_sim.quadrotor import Quadrotor, Wind
from firmware_sim.setups import (G_OVER_FMAX, TARGET, after, chase, col, hover, loss_flight,
                                 rates_rms, with_yaw, yaw_error, yaw_rotation)
from quadmpc import Controller, packaged, paths
from quadmpc.status import GuidanceMode

PRECISIONS = ("float32", "float64")
COSTS = ("report", "smooth")


@dataclass(frozen=True)
class Section:
    name: str
    title: str
    doc: str               # the section of docs/flight.md that explains it
    asserted_by: str       # the command that asserts its bounds
    columns: tuple         # (key, header, format)
    fly: object            # () -> list of row dicts


def _f(x) -> float | None:
    return None if x is None else float(x)


def _relaxed(flight) -> int:
    return int(flight.summary["solver_status_counts"]["INFEASIBLE"])


# ------------------------------------------------------------------ 6.1 hover
def hover_rows() -> list[dict]:
    rows = []
    for cost in COSTS:
        for precision in PRECISIONS:
            flight = hover(packaged(cost), precision)
            z, thrust = after(flight, 10.0, "z"), after(flight, 10.0, "thrust")
            rows.append({"case": f"{cost} {precision}, fixed target (t >= 10 s)",
                         "z_pp_m": np.ptp(z), "pos_err_m": np.max(np.abs(z - 2.0)),
                         "thrust_std": thrust.std()})
    for precision in PRECISIONS:
        path = paths.Line((0.0, 0.0, 2.0), (1.0, 0.0, 0.0), 15.0)
        vehicle = sc.report_vehicle()
        ctrl = Controller(vehicle, path, precision=precision, initial_position=(0.0, 1.0, 2.0))
        plant = Quadrotor(sc.plant_params(vehicle), p0=(0.0, 1.0, 2.0))
        flight = fly(ctrl, plant, 35.0, stop_at_end=False)
        end = np.flatnonzero(np.array(flight.modes) == GuidanceMode.END)[0] * flight.dt
        t0 = end + 3.0
        z, x = after(flight, t0, "z"), after(flight, t0, "x")
        rows.append({"case": f"smooth {precision}, end of an open line (from {t0:.1f} s)",
                     "z_pp_m": np.ptp(z), "pos_err_m": np.max(np.abs(x - 15.0)),
                     "thrust_std": after(flight, t0, "thrust").std()})
    return rows


# ------------------------------------------------------------------ 6.2 thrust
def thrust_rows() -> list[dict]:
    rows = []
    for scale in (1.1 * G_OVER_FMAX, 0.7, 0.85, 1.0, 1.15, 1.3):
        flight = hover(start=tuple(TARGET), duration=25.0, mismatch={"thrust_scale": scale})
        z = after(flight, 20.0, "z")
        rows.append({"case": f"thrust scale {scale:.3f}, 25 s", "steady_err_m":
                     np.max(np.abs(z - 2.0)),
                     "worst_m": np.max(np.abs(col(flight, "z") - 2.0)),
                     "recovered_s": None, "thrust_min": None})
    for noisy in (False, True):
        flight = loss_flight(sc.estimate_noise(3) if noisy else None)
        t, err = col(flight, "t"), np.abs(col(flight, "z") - 2.0)
        outside = t[(t >= 6.0) & (err > 0.2)]
        recovered = 0.0 if outside.size == 0 else outside[-1] - 6.0 + flight.dt
        during = col(flight, "thrust")[(t >= 4.5) & (t < 6.0)]
        rows.append({"case": f"2 s at 60 % thrust from 4 s, {'noise' if noisy else 'clean'}",
                     "steady_err_m": err[t >= 10.0].max(), "worst_m": err.max(),
                     "recovered_s": recovered, "thrust_min": during.min()})
    # the flight `quadmpc sim --path line --thrust-scale 0.7 --duration 20` flies (its
    # defaults: L 5 m, estimate noise seed 0, packaged smooth float32, yaw hold)
    vehicle = sc.report_vehicle()
    path, start = sc.report_path("line")
    ctrl = Controller(vehicle, path, L=5.0, initial_position=start, yaw_mode="hold")
    quad = Quadrotor(sc.plant_params(vehicle, thrust_scale=0.7), p0=start,
                     noise=sc.estimate_noise(0))
    flight = fly(ctrl, quad, 20.0)
    rows.append({"case": "`quadmpc sim --path line --thrust-scale 0.7 --duration 20`: "
                 "final altitude error", "steady_err_m": abs(flight.rows[-1, 3] - 2.0),
                 "worst_m": None, "recovered_s": None, "thrust_min": None})
    return rows


# ------------------------------------------------------------------ 6.3 noise
def noise_rows() -> list[dict]:
    rows = []
    path, start = sc.report_path("circle")
    flight = fly_path(path, sc.report_vehicle(), start, duration=60.0,
                      noise=sc.estimate_noise(0))
    cap = flight.summary["capture_time_s"]
    rows.append({"case": "circle r 50, CLI noise, 60 s, after capture",
                 "rates_rms": rates_rms(flight, cap),
                 "ct_rms_m": flight.summary["cross_track_rms_m"], "thrust_std": None,
                 "z_pp_m": None, "loss_err_m": None})
    for kind in sc.REPORT_PATHS:
        kpath, kstart = sc.report_path(kind)
        flight = fly_path(kpath, sc.report_vehicle(), kstart, duration=60.0)
        t = col(flight, "t")
        modes = np.array(flight.modes)
        stop = t[modes == GuidanceMode.END][0] - 2.0 if (modes == GuidanceMode.END).any() \
            else t[-1]
        m = (t >= flight.summary["capture_time_s"] + 2.0) & (t <= stop)
        rows.append({"case": f"{kind}, no noise, capture + 2 s to the end-of-path hover",
                     "rates_rms": None, "ct_rms_m": None,
                     "thrust_std": col(flight, "thrust")[m].std(),
                     "z_pp_m": np.ptp(col(flight, "z")[m]), "loss_err_m": None})
    for label, options in (("default blends (pos 1, vel 0.5, acc 0)", {}),
                           ("vel_blend 1", {"vel_blend": 1.0}),
                           ("acc_blend 1", {"acc_blend": 1.0})):
        circle = fly_path(path, sc.report_vehicle(), start, duration=40.0,
                          noise=sc.estimate_noise(0), controller_options=options)
        loss = loss_flight(**options)
        rows.append({"case": f"{label}: noisy circle 40 s / 60 % loss",
                     "rates_rms": rates_rms(circle, circle.summary["capture_time_s"]),
                     "ct_rms_m": circle.summary["cross_track_rms_m"], "thrust_std": None,
                     "z_pp_m": None,
                     "loss_err_m": float(np.max(np.abs(col(loss, "z") - 2.0)))})
    for scale in (0.5, 1.0, 2.0, 4.0):
        flight = fly_path(path, sc.report_vehicle(), start, duration=40.0,
                          noise=sc.estimate_noise(0, scale))
        rows.append({"case": f"circle, {scale:g}x CLI noise, 40 s",
                     "rates_rms": rates_rms(flight, flight.summary["capture_time_s"]),
                     "ct_rms_m": flight.summary["cross_track_rms_m"], "thrust_std": None,
                     "z_pp_m": None, "loss_err_m": None})
    return rows


# ------------------------------------------------------------------ 6.4 yaw
def _yaw_row(case, err_max=None, err_late=None, err_rms=None, d_ct=None, settle=None,
             w3=None, dw3=None, moved=None) -> dict:
    return {"case": case, "err_max_deg": err_max, "err_late_deg": err_late,
            "err_rms_deg": err_rms, "d_ct_m": d_ct, "settle_s": settle, "w3_max": w3,
            "dw3_max": dw3, "moved_m": moved}


def yaw_rows() -> list[dict]:
    rows = []
    vehicle = sc.report_vehicle()
    path, start = sc.report_path("circle")
    flight = fly_path(path, vehicle, start, duration=40.0, noise=sc.estimate_noise(1))
    err = yaw_error(flight, 0.0)
    late = col(flight, "t") >= flight.summary["capture_time_s"] + 2.0
    rows.append(_yaw_row("hold, circle + noise, 40 s (late: from capture + 2 s)", err.max(),
                         err[late].max()))

    flight = fly_path(path, vehicle, start, duration=40.0,
                      controller_options={"yaw_mode": "path"})
    t = col(flight, "t")
    heading = np.arctan2(col(flight, "vy"), col(flight, "vx"))
    err = yaw_error(flight, heading)[t >= flight.summary["capture_time_s"] + 2.0]
    rows.append(_yaw_row("path, circle, against the velocity heading after capture + 2 s",
                         err.max(), err_rms=np.sqrt(np.mean(err ** 2))))

    def override(yaw_cmd):
        ctrl = with_yaw(Controller(vehicle, path, initial_position=start), yaw_cmd)
        return fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=start), 30.0)

    base = override(0.0)
    for yaw in (math.pi / 2, math.pi, -2.5):
        turned = override(yaw)
        err = yaw_error(turned, yaw)[col(turned, "t") >= 8.0]
        d_ct = abs(base.summary["cross_track_rms_m"] - turned.summary["cross_track_rms_m"])
        rows.append(_yaw_row(f"override {math.degrees(yaw):.0f} deg on the circle "
                             f"(late: from 8 s)", err_late=err.max(), d_ct=d_ct))

    ctrl = with_yaw(Controller(vehicle, None),
                    lambda kw: math.pi - 1e-6 if kw.get("target") is not None else None)
    flight = fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=tuple(TARGET)), 8.0,
                 target_fn=lambda t: TARGET)
    t, err = col(flight, "t"), yaw_error(flight, math.pi - 1e-6)
    w3 = col(flight, "wz")
    pos = flight.rows[:, [LOG.index(c) for c in "xyz"]]
    rows.append(_yaw_row("override step 0 -> 180 deg at hover", settle=t[np.flatnonzero(
        err > 5.0)[-1] + 1], w3=np.abs(w3).max(), dw3=np.abs(np.diff(w3)).max(),
        moved=np.max(np.linalg.norm(pos - TARGET, axis=1))))

    ctrl = Controller(vehicle, None, yaw_mode="path")
    flight = fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=(0.0, 0.0, 2.0)), 4.0,
                 target_fn=lambda t: np.array([10.0, 10.0, 2.0]))
    err = yaw_error(flight, math.pi / 4)[col(flight, "t") >= 3.0]
    rows.append(_yaw_row("path yaw in target mode toward (10, 10, 2), from 3 s",
                         err_late=err.max()))

    rows += yaw_limit_rows(vehicle, path, start)

    # a held yaw at a non-zero start yaw through an aggressive capture, ideal and slow rate loop
    for tau in (0.0, 0.06):
        params = sc.plant_params(vehicle, **({"rate_lag_tau": tau} if tau else {}))
        plant = Quadrotor(params, p0=(45.0, 0.0, 2.0))
        plant.R = yaw_rotation(0.6)
        flight = fly(Controller(vehicle, path, initial_position=(45.0, 0.0, 2.0)), plant, 40.0)
        err = yaw_error(flight, 0.6)
        late = col(flight, "t") >= flight.summary["capture_time_s"] + 2.0
        rows.append(_yaw_row(f"hold at start yaw 0.6, circle from (45, 0, 2), rate lag "
                             f"{tau * 1e3:.0f} ms", err.max(), err[late].max()))
    return rows


def yaw_limit_rows(vehicle, path, start) -> list[dict]:
    """The flights of tests/test_yaw_limits.py."""
    rows = []
    p0 = np.array([0.0, 0.0, 6.0])
    target = p0 + 5.0 * np.array([1.0, 1.0, -0.5]) / 1.5
    for precision in PRECISIONS:
        ctrl = Controller(vehicle, None, precision=precision)
        plant = Quadrotor(sc.plant_params(vehicle), p0=tuple(p0))
        plant.R = yaw_rotation(0.6)
        flight = fly(ctrl, plant, 8.0, target_fn=lambda t: target)
        t = col(flight, "t")
        err = np.linalg.norm(flight.rows[:, [LOG.index(c) for c in "xyz"]] - target, axis=1)
        far = np.flatnonzero(err > 0.1)
        settle = t[far[-1] + 1] if far.size else 0.0
        yerr = yaw_error(flight, 0.6)
        w3 = col(flight, "wz")
        rows.append(_yaw_row(f"5 m target step at yaw 0.6, {precision} (late: once settled "
                             f"within 0.1 m)", yerr.max(), yerr[t >= settle].max(),
                             settle=settle, w3=np.abs(w3).max(),
                             dw3=np.abs(np.diff(np.concatenate([[0.0], w3]))).max()))

    def held(yaw):
        ctrl = with_yaw(Controller(vehicle, path, initial_position=start), yaw)
        return fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=start), 30.0)

    base, turned = held(0.0), held(math.pi)
    t = col(turned, "t")
    turn = math.pi / vehicle.yaw_rate_max + vehicle.yaw_rate_max / vehicle.yaw_accel_max
    err = yaw_error(turned, math.pi)
    d_ct = abs(np.sqrt(np.mean(col(base, "cross_track")[t >= 10.0] ** 2))
               - np.sqrt(np.mean(col(turned, "cross_track")[t >= 10.0] ** 2)))
    w3 = col(turned, "wz")
    rows.append(_yaw_row(f"held yaw 180 deg on the circle (late: from {turn + 2.0:.2f} s)",
                         err_late=err[t >= turn + 2.0].max(), d_ct=d_ct, w3=np.abs(w3).max(),
                         dw3=np.abs(np.diff(np.concatenate([[0.0], w3]))).max()))

    small, sstart = paths.Circle((0.0, 0.0, 2.0), 5.0), (3.0, 0.0, 2.0)
    ctrl = Controller(vehicle, small, initial_position=sstart, L=3.0, yaw_mode="path")
    goals = []
    flight = fly(ctrl, Quadrotor(sc.plant_params(vehicle), p0=sstart), 30.0,
                 on_step=lambda *args: goals.append(ctrl.memory["yaw_goal"]))
    t = col(flight, "t")
    err = yaw_error(flight, np.array(goals))[t >= 15.0]
    w3 = col(flight, "wz")
    rows.append(_yaw_row("path yaw on an r = 5 m circle, against the request (late: from "
                         "15 s)", err_late=err.max(), w3=np.abs(w3).max(),
                         dw3=np.abs(np.diff(np.concatenate([[0.0], w3]))).max()))
    return rows


# ------------------------------------------------------------------ 6.5 moving target
def moving_rows() -> list[dict]:
    rows = []
    for label, fn in (("position only", sc.moving_target),
                      ("+ velocity", lambda t: (*sc.moving_target_state(t)[:2], np.zeros(3))),
                      ("+ velocity + acceleration", sc.moving_target_state)):
        lag = after(chase(fn), 10.0, "cross_track")
        rows.append({"case": label, "mean_m": lag.mean(), "max_m": lag.max()})
    return rows


# ------------------------------------------------------------------ 6.7 lag, drag, wind
GUSTS = Wind(mean=(2.0, 1.0, 0.0), gust_std=1.0, seed=4)
LAG_CASES = (
    ("20 ms rate lag", {"rate_lag_tau": 0.02}, None),
    ("40 ms rate lag", {"rate_lag_tau": 0.04}, None),
    ("60 ms rate lag", {"rate_lag_tau": 0.06}, None),
    ("drag 0.3 1/s", {"drag_coeff": 0.3}, None),
    ("wind (2, 1, 0) m/s + 1 m/s gusts, drag 0.3", {"drag_coeff": 0.3}, GUSTS),
    ("40 ms lag + that wind (seed 5) + 90 % thrust", {"rate_lag_tau": 0.04, "thrust_scale": 0.9},
     Wind(mean=(2.0, 1.0, 0.0), gust_std=1.0, seed=5)),
)


def lag_rows() -> list[dict]:
    rows = []
    path, start = sc.report_path("circle")
    vehicle = sc.report_vehicle()
    for label, mismatch, wind in LAG_CASES:
        flight = fly_path(path, vehicle, start, duration=40.0, wind=wind,
                          noise=sc.estimate_noise(0),
                          params=sc.plant_params(vehicle, **mismatch))
        s = flight.summary
        cap = s["capture_time_s"]
        rows.append({"case": label, "ct_rms_m": s["cross_track_rms_m"],
                     "rates_rms": rates_rms(flight, cap),
                     "z_pp_m": np.ptp(after(flight, cap + 2.0, "z")),
                     "relaxed": _relaxed(flight), "steps": s["steps"]})
    return rows


# ------------------------------------------------------------------ 6.8 airframes
def airframe_rows() -> list[dict]:
    rows = []
    for name in sorted(sc.AIRFRAMES):
        vehicle, mismatch = sc.airframe(name)
        flight = hover(vehicle=vehicle, mismatch=mismatch, duration=30.0)
        z = after(flight, 10.0, "z")
        circle = fly_path(paths.Circle((0.0, 0.0, 2.0), 30.0), vehicle, (25.0, 0.0, 2.0), L=3.0,
                          duration=60.0, params=sc.plant_params(vehicle, **mismatch),
                          noise=sc.estimate_noise(0))
        s = circle.summary
        limits = (f"f {vehicle.f_min:g}…{vehicle.f_max:g}, ω {vehicle.omega_max:g}, "
                  f"v {vehicle.v_max_xy:g}/{vehicle.v_max_z:g}")
        parts = []
        if "rate_lag_tau" in mismatch:
            parts.append(f"{mismatch['rate_lag_tau'] * 1e3:.0f} ms lag")
        if "drag_coeff" in mismatch:
            parts.append(f"drag {mismatch['drag_coeff']:g}")
        plant = ", ".join(parts) or "ideal"
        rows.append({"case": name, "limits": limits, "plant": plant, "hover_z_pp_m": np.ptp(z),
                     "ct_rms_m": s["cross_track_rms_m"],
                     "rates_cruise": rates_rms(circle, s["capture_time_s"] + 5.0),
                     "capture_s": _f(s["capture_time_s"]), "relaxed": _relaxed(circle)})
    return rows


# ------------------------------------------------------------------ 6.9 50 and 100 Hz
def generated_instance(out: Path, horizon: int, dt: float, cost: str):
    """A drop of (horizon, dt) with the packaged drop's costs, written into ``out`` and bound
    (needs the codegen extra: CasADi)."""
    from quadmpc_codegen import emit
    from quadmpc_codegen.spec import PACKAGED, DropSpec

    spec = DropSpec(name=f"sweep_n{horizon}", horizon=horizon, dt=dt, costs=PACKAGED.costs)
    emit.write(out, emit.render(spec)[0])
    return quadmpc.load(out, cost)


def rates_rows() -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="flight-figures-") as tmp:
        for horizon, dt in ((20, 0.02), (40, 0.01)):
            inst = generated_instance(Path(tmp) / f"N{horizon}", horizon, dt, "smooth")
            flight = hover(inst, duration=20.0)
            path, start = sc.report_path("circle")
            circle = fly_path(path, sc.report_vehicle(), start, duration=40.0, instance=inst,
                              noise=sc.estimate_noise(0))
            s = circle.summary
            rows.append({"case": f"{1 / dt:.0f} Hz (N {horizon}, dt {dt:g})",
                         "content_hash": inst.drop.meta.get("content_hash"),
                         "hover_z_pp_m": np.ptp(after(flight, 10.0, "z")),
                         "ct_rms_m": s["cross_track_rms_m"],
                         "rates_rms": rates_rms(circle, s["capture_time_s"]),
                         "relaxed": _relaxed(circle), "steps": s["steps"]})
    return rows


T = "pytest tests/test_flight_loop.py -s -k"
SECTIONS = {s.name: s for s in (
    Section("hover", "Hover", "§6.1", f"{T} hover",
            (("z_pp_m", "z peak-to-peak m", ".2g"), ("pos_err_m", "position error m", ".2g"),
             ("thrust_std", "thrust std m/s²", ".2g")), hover_rows),
    Section("thrust", "Thrust deficit and loss", "§6.2",
            f'{T} "thrust_scale or 60_percent or 70_percent"',
            (("steady_err_m", "steady error m (last 5 s; loss: from 10 s)", ".2g"),
             ("worst_m", "worst error m", ".3f"),
             ("recovered_s", "back within 0.2 m after the loss, s", ".2f"),
             ("thrust_min", "least thrust during the loss m/s²", ".2f")), thrust_rows),
    Section("noise", "Noise and smoothness", "§6.3",
            f'{T} "noise_on_the_report_circle or flat_paths or default_blends or '
            f'grow_linearly"',
            (("rates_rms", "body-rate rms rad/s", ".3f"), ("ct_rms_m", "cross-track rms m", ".3f"),
             ("thrust_std", "thrust std m/s²", ".4f"), ("z_pp_m", "z peak-to-peak m", ".4f"),
             ("loss_err_m", "60 % loss: max error m", ".3f")), noise_rows),
    Section("yaw", "Yaw", "§6.4", f"{T} yaw; pytest tests/test_yaw_limits.py -s",
            (("err_max_deg", "error max °", ".2f"), ("err_late_deg", "error max, late °", ".3f"),
             ("err_rms_deg", "error rms °", ".2f"), ("d_ct_m", "cross-track rms change m", ".4f"),
             ("settle_s", "settled s", ".2f"), ("w3_max", "\\|ω₃\\| max rad/s", ".3f"),
             ("dw3_max", "\\|Δω₃\\| max per step", ".4f"), ("moved_m", "position moved m", ".2g")),
            yaw_rows),
    Section("moving", "Moving target", "§6.5", f"{T} moving_target",
            (("mean_m", "mean distance m (t >= 10 s)", ".3f"), ("max_m", "max distance m", ".3f")),
            moving_rows),
    Section("lag", "Rate-loop lag, drag, wind", "§6.7", f"{T} rate_lag_drag_and_wind",
            (("ct_rms_m", "cross-track rms m", ".3f"), ("rates_rms", "body-rate rms rad/s", ".3f"),
             ("z_pp_m", "z peak-to-peak m", ".3f"), ("relaxed", "relaxed steps", "d"),
             ("steps", "steps", "d")), lag_rows),
    Section("airframes", "Airframes", "§6.8", f"{T} airframes",
            (("limits", "limits", "s"), ("plant", "plant", "s"),
             ("hover_z_pp_m", "hover z peak-to-peak m", ".2g"),
             ("ct_rms_m", "circle cross-track rms m", ".3f"),
             ("rates_cruise", "body-rate rms in cruise rad/s", ".3f"),
             ("capture_s", "capture s", ".1f"), ("relaxed", "relaxed steps", "d")),
            airframe_rows),
    Section("rates", "Faster control rates", "§6.9", f"{T} 50_and_100_hz",
            (("hover_z_pp_m", "hover z peak-to-peak m", ".2g"),
             ("ct_rms_m", "circle cross-track rms m", ".3f"),
             ("rates_rms", "body-rate rms rad/s", ".3f"), ("relaxed", "relaxed steps", "d"),
             ("steps", "steps", "d")), rates_rows),
)}
#: the sections of --quick (the test's): a few seconds of flight
QUICK = ("hover", "moving")
