"""Fly the simulated quadrotor with the C-only host firmware loop (firmware_loop.c) over pipes.

The C program runs qmpc_s32_flight_step at 1/dt and keeps the guidance state; this driver
only plays the vehicle: each period it sends the state estimate the quadrotor's sensors give
(firmware_sim.quadrotor.Quadrotor.measured_state, attitude R) and applies the command that
comes back (thrust, body rates) for dt. No quadmpc controller code runs in Python: the
driver uses quadmpc only for the path and vehicle descriptions it sends to C once, at start.
(Importing quadmpc.paths loads the package, and with it the cffi extension, but the loop
never calls it.)

The loop is the one of firmware_sim.closed_loop.fly() (same plant parameters, wind and noise
seeds, stop rule at the end of an open path), so with --compare the trajectory flown through
C can be checked against fly() with the Python Controller: the two are bit-identical
(docs/firmware.md, section 6, says why), except the last column (solve_us: wall time).

    python firmware_sim/host/drive_loop.py --loop build/firmware/host/firmware_loop \\
        [--path circle|sine|line] [--duration 24] [--seed 0] [--wind 0] [--realtime] \\
        [--compare] [--csv trajectory.csv]
"""
from __future__ import annotations

import argparse
import inspect
import math
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # firmware_sim (the simulator) is not an installed package
    sys.path.insert(0, str(ROOT))

from firmware_sim.closed_loop import COLUMNS, HOVER_POS_M, HOVER_SPEED  # noqa: E402
from firmware_sim.quadrotor import Quadrotor, QuadrotorParams, SensorNoise, Wind  # noqa: E402

DT = 0.08
CMD_FIELDS = ("tick", "status", "guidance_code", "mode", "thrust", "w1", "w2", "w3", "jx", "jy",
              "jz", "acc_x", "acc_y", "acc_z", "vtp_x", "vtp_y", "vtp_z", "cross_track",
              "progress", "it_x", "it_y", "it_z", "thrust_clamped", "rates_clamped")
STATUS_NAMES = {0: "SOLVED", 1: "INFEASIBLE", 2: "MAX_ITER", 3: "INVALID_INPUT"}


@dataclass
class LoopFlight:
    rows: np.ndarray                        # (steps, len(COLUMNS)), as closed_loop.Flight
    statuses: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    commands: list = field(default_factory=list)   # parsed `cmd` lines (dicts)
    loop_stderr: str = ""


def controller_defaults() -> dict:
    """The Controller's keyword defaults fly() relies on (attitude gain, cruise speed, floor),
    read from its signature so this loop and fly() cannot drift apart."""
    from quadmpc.controller import Controller
    params = inspect.signature(Controller.__init__).parameters
    return {name: params[name].default for name in ("attitude_gain", "cruise_speed",
                                                    "speed_floor", "rate_lead")}


def h(x: float) -> str:
    """Exact text for a double (C99 hex float; strtod reads it, including inf)."""
    x = float(x)
    return x.hex() if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")


def setup_lines(path, vehicle, start, L: float) -> list[str]:
    """Path, limits, config and guidance-init lines, with the values Controller.__init__
    writes into the C structs (the C side rounds each to float, as cffi does)."""
    d = controller_defaults()
    cruise = vehicle.v_max_xy if d["cruise_speed"] is None else d["cruise_speed"]
    f = path.c_fields()
    lines = ["path " + " ".join([str(int(f["kind"])), *map(h, f["origin"]),
                                 *map(h, f["direction"]), h(f["length"]), h(f["radius"]),
                                 str(int(f["clockwise"])), h(f["amplitude"]),
                                 h(f["wavelength"]), str(int(f["closed"])),
                                 str(int(f["count"]))])]
    lines += ["point " + " ".join(map(h, p)) for p in f["points"]]
    for k, lim in enumerate(vehicle.axis_limits()):
        lines.append(f"limits {k} " + " ".join(map(h, lim.as_tuple())))
    lines.append("config " + " ".join(map(h, (vehicle.g, L, d["attitude_gain"], cruise,
                                                d["speed_floor"], vehicle.f_min,
                                                vehicle.f_max, vehicle.omega_max,
                                                d["rate_lead"]))))
    lines.append("init " + " ".join(map(h, start)))
    return lines


def parse_cmd(line: str) -> dict:
    tok = line.split()
    if not tok or tok[0] != "cmd" or len(tok) != len(CMD_FIELDS) + 1:
        raise RuntimeError(f"firmware_loop: unexpected reply {line!r}")
    out = {}
    for name, t in zip(CMD_FIELDS, tok[1:]):
        if name in ("tick", "status", "guidance_code", "mode", "thrust_clamped",
                    "rates_clamped") or name.startswith("it_"):
            out[name] = int(t)
        else:   # %a is exact; %.9g round-trips float32, so round to float32 once
            out[name] = float(np.float32(float.fromhex(t) if "x" in t.lower() else float(t)))
    return out


def fly_c(loop: str | Path, path, vehicle, start, L: float = 5.0, duration: float = 60.0,
          wind: Wind | None = None, noise: SensorNoise | None = None,
          params: QuadrotorParams | None = None, realtime: bool = False,
          decimal: bool = False) -> LoopFlight:
    """firmware_sim.closed_loop.fly(), with the controller replaced by the C process."""
    params = params or QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                                       omega_max=vehicle.omega_max, g=vehicle.g)
    quad = Quadrotor(params, p0=start, wind=wind, noise=noise)
    argv = [str(loop)] + (["-r"] if realtime else []) + (["-d"] if decimal else [])
    proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, bufsize=1)
    steps = int(round(duration / DT))
    end = None
    if not path.closed and np.isfinite(path.length):
        end = path.point_at(path.length)
    flight = LoopFlight(np.zeros((0, len(COLUMNS))))
    rows = []
    try:
        proc.stdin.write("".join(line + "\n" for line in setup_lines(path, vehicle, start, L)))
        proc.stdin.flush()
        ready = proc.stdout.readline()
        if ready.split() != ["ready", "0"]:
            raise RuntimeError(f"firmware_loop did not start: {ready!r} "
                               f"{proc.stderr.read() if proc.poll() is not None else ''}")
        for k in range(steps):
            p, v, a = quad.measured_state()
            values = [*p, *v, *a, *quad.R.ravel()]
            t0 = time.perf_counter()
            proc.stdin.write("state " + " ".join(map(h, values)) + "\n")
            proc.stdin.flush()
            reply = proc.stdout.readline()
            round_trip_us = (time.perf_counter() - t0) * 1e6
            if not reply:
                raise RuntimeError(f"firmware_loop exited: {proc.stderr.read()}")
            c = parse_cmd(reply)
            flight.commands.append(c)
            rates = (c["w1"], c["w2"], c["w3"])
            rows.append([k * DT, *quad.p, *quad.v, *quad.acceleration(), c["jx"], c["jy"],
                         c["jz"], c["thrust"], *rates, c["vtp_x"], c["vtp_y"], c["vtp_z"],
                         c["cross_track"], round_trip_us])
            flight.statuses.append(STATUS_NAMES.get(c["status"], str(c["status"])))
            flight.modes.append(c["mode"])
            quad.step(c["thrust"], rates, DT)
            if end is not None and c["mode"] == 2 \
                    and np.linalg.norm(quad.p - end) < HOVER_POS_M \
                    and np.linalg.norm(quad.v) < HOVER_SPEED:
                break
        proc.stdin.write("quit\n")
        proc.stdin.close()
        flight.loop_stderr = proc.stderr.read()
        if proc.wait(timeout=30) != 0:
            raise RuntimeError(f"firmware_loop failed ({proc.returncode}): {flight.loop_stderr}")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    flight.rows = np.asarray(rows)
    return flight


def compare(c_flight: LoopFlight, py_flight) -> dict:
    """Trajectory of the C loop vs fly(): bit-exactness of every column but solve_us."""
    a, b = c_flight.rows[:, :-1], py_flight.rows[:, :-1]
    out = {"steps_c": int(len(c_flight.rows)), "steps_python": int(len(py_flight.rows)),
           "statuses_equal": c_flight.statuses == list(py_flight.statuses),
           "modes_equal": c_flight.modes == list(py_flight.modes)}
    if a.shape != b.shape:
        out["bit_exact"] = False
        return out
    same = a.view(np.uint64) == b.view(np.uint64)
    out["bit_exact"] = bool(same.all() and out["statuses_equal"] and out["modes_equal"])
    out["max_abs_diff"] = float(np.max(np.abs(a - b))) if a.size else 0.0
    bad = np.flatnonzero(~same.all(axis=1))
    out["first_differing_step"] = int(bad[0]) if bad.size else None
    out["differing_columns"] = [COLUMNS[j] for j in np.flatnonzero(~same.all(axis=0))]
    return out


def build(kind: str, radius: float):
    from quadmpc.cli import DEFAULT_VEHICLE, build_path
    path, start = build_path(kind, radius, None, 2.0)
    return path, start, DEFAULT_VEHICLE()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--loop", required=True, help="the firmware_loop executable")
    ap.add_argument("--path", choices=("circle", "sine", "line"), default="circle")
    ap.add_argument("--radius", type=float, default=50.0, help="circle radius, m")
    ap.add_argument("--lookahead", type=float, default=5.0, help="NLGL L, m")
    ap.add_argument("--duration", type=float, default=24.0, help="s")
    ap.add_argument("--seed", type=int, default=0, help="sensor noise (and wind) seed")
    ap.add_argument("--wind", type=float, default=0.0, help="gust std, m/s")
    ap.add_argument("--no-noise", action="store_true", help="perfect state estimates")
    ap.add_argument("--realtime", action="store_true",
                    help="the C loop paces itself at 1/dt (the flight takes --duration s)")
    ap.add_argument("--decimal", action="store_true", help="C prints %%.9g instead of %%a")
    ap.add_argument("--compare", action="store_true",
                    help="also fly firmware_sim.closed_loop.fly (Python Controller), compare")
    ap.add_argument("--csv", type=Path, help="write the C loop's trajectory")
    args = ap.parse_args(argv)

    path, start, vehicle = build(args.path, args.radius)
    noise = None if args.no_noise else SensorNoise(pos_std=0.01, vel_std=0.02, acc_std=0.05,
                                                   seed=args.seed)
    wind = Wind(gust_std=args.wind, seed=args.seed) if args.wind > 0 else None
    wall = time.perf_counter()
    cf = fly_c(args.loop, path, vehicle, start, L=args.lookahead, duration=args.duration,
               wind=wind, noise=noise, realtime=args.realtime, decimal=args.decimal)
    wall = time.perf_counter() - wall
    ct = cf.rows[:, COLUMNS.index("cross_track")]
    captured = np.flatnonzero(ct < 1.0)
    after = ct[captured[0]:] if captured.size else ct
    counts = {s: cf.statuses.count(s) for s in STATUS_NAMES.values()}
    print(f"C firmware loop, {args.path}: {len(cf.rows)} steps in {wall:.2f} s wall "
          f"({'real time' if args.realtime else 'lock-step'}); cross-track rms "
          f"{np.sqrt(np.mean(after ** 2)):.3f} m after capture at "
          f"{captured[0] * DT if captured.size else None} s; statuses {counts}; "
          f"pipe round trip median {np.median(cf.rows[:, -1]):.0f} us")
    print("  " + cf.loop_stderr.strip())
    if args.csv:
        np.savetxt(args.csv, cf.rows, delimiter=",", header=",".join(COLUMNS), comments="",
                   fmt="%.17g")
    if not args.compare:
        return 0
    from firmware_sim.closed_loop import fly
    pf = fly(path, vehicle, start, L=args.lookahead, duration=args.duration, wind=wind,
             noise=noise)
    res = compare(cf, pf)
    if res["bit_exact"]:
        print(f"bit-exact: C firmware loop == firmware_sim.closed_loop.fly (Python Controller), "
              f"{res['steps_c']} steps x {len(COLUMNS) - 1} columns (all but solve_us), "
              "statuses and guidance modes")
        return 0
    print(f"DIFFERENT: C firmware loop vs Python Controller: {res}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
