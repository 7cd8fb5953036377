"""Fly the simulated quadrotor with the C-only host firmware loop (firmware/host/firmware_loop.c).

The C program runs the flight default (qmpc_smooth_f32_flight_step) at the instance's control
period and keeps the guidance state and flight memory; ``FirmwareLoop`` is a controller for
``firmware_sim.closed_loop.fly`` whose ``step`` sends the state estimate over a pipe and reads
the command back, so the closed loop is the one every other flight uses. No quadmpc
controller code runs in Python: the driver sends the path, the airframe and the lookahead
once at the start; the C loop fills the rest of its config from the instance's
flight_config_default, as firmware does.

With --compare the trajectory flown through C is checked against fly() with the Python
Controller on the same plant, wind and noise seeds: the two are bit-identical (docs/firmware.md,
section 6, says why), except the last column (solve_us: wall time).

    python -m quadmpc_tools.firmware.host_loop --loop build/firmware/host/firmware_loop \\
        [--path circle|sine|line] [--duration 24] [--seed 0] [--wind 0] [--realtime] \\
        [--compare] [--csv trajectory.csv]
"""
from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from quadmpc import Controller, packaged
from quadmpc.status import GuidanceMode, Health, Status

from firmware_sim import scenarios
from firmware_sim.closed_loop import COLUMNS, STATUSES, fly
from firmware_sim.quadrotor import Quadrotor, Wind

CMD_FIELDS = ("tick", "status", "error", "mode", "thrust", "w1", "w2", "w3", "jx", "jy", "jz",
              "acc_x", "acc_y", "acc_z", "d_x", "d_y", "d_z", "yaw_ref", "vtp_x", "vtp_y",
              "vtp_z", "cross_track", "progress", "it_x", "it_y", "it_z", "health")
INT_FIELDS = {"tick", "status", "error", "mode", "it_x", "it_y", "it_z", "health"}


class LoopCommand(NamedTuple):
    """The command line of firmware_loop, shaped like quadmpc.Command for fly()."""

    thrust: float
    body_rates: np.ndarray
    jerk: np.ndarray
    disturbance: np.ndarray
    yaw_ref: float
    target: np.ndarray
    cross_track: float
    progress: float
    guidance_mode: GuidanceMode
    status: Status
    health: Health
    axes: None = None                  # the plans do not cross the pipe


def h(x: float) -> str:
    """Exact text for a double (C99 hex float; strtod reads it, including inf)."""
    x = float(x)
    return x.hex() if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")


def setup_lines(path, vehicle, start, L: float) -> list[str]:
    """Path, vehicle, lookahead and guidance-init lines (the C side rounds each number to
    float, as cffi does)."""
    f = path.c_fields()
    lines = ["path " + " ".join([str(int(f["kind"])), *map(h, f["origin"]),
                                 *map(h, f["direction"]), h(f["length"]), h(f["radius"]),
                                 str(int(f["clockwise"])), h(f["amplitude"]),
                                 h(f["wavelength"]), str(int(f["closed"])),
                                 str(int(f["count"]))])]
    lines += ["point " + " ".join(map(h, p)) for p in f["points"]]
    # the airframe, not its boxes: the firmware derives them (qmpc_f32_vehicle_limits)
    lines.append("vehicle " + " ".join(map(h, (vehicle.f_min, vehicle.f_max, vehicle.omega_max,
                                                 vehicle.g, vehicle.v_max_xy, vehicle.v_max_z,
                                                 vehicle.horizontal_share, *vehicle.p_min,
                                                 *vehicle.p_max, vehicle.yaw_rate_max,
                                                 vehicle.yaw_accel_max))))
    lines.append(f"set lookahead {h(L)}")
    lines.append("init " + " ".join(map(h, start)))
    return lines


def parse_cmd(line: str) -> dict:
    tok = line.split()
    if not tok or tok[0] != "cmd" or len(tok) != len(CMD_FIELDS) + 1:
        raise RuntimeError(f"firmware_loop: unexpected reply {line!r}")
    out = {}
    for name, t in zip(CMD_FIELDS, tok[1:]):
        if name in INT_FIELDS:
            out[name] = int(t)
        else:   # %a is exact; %.9g round-trips float32, so round to float32 once
            out[name] = float(np.float32(float.fromhex(t) if "x" in t.lower() else float(t)))
    return out


class FirmwareLoop:
    """A controller for ``fly()``: the C firmware loop process behind a pipe."""

    def __init__(self, loop: str | Path, path, vehicle, start, L: float = 5.0,
                 realtime: bool = False, decimal: bool = False) -> None:
        self.path, self.vehicle = path, vehicle
        self.dt = packaged("smooth").dt
        argv = [str(loop)] + (["-r"] if realtime else []) + (["-d"] if decimal else [])
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, bufsize=1)
        self.commands: list[dict] = []
        self.stderr = ""
        self.proc.stdin.write("".join(line + "\n" for line in setup_lines(path, vehicle, start, L)))
        self.proc.stdin.flush()
        ready = self.proc.stdout.readline()
        if ready.split() != ["ready", "0"]:
            self.close()
            raise RuntimeError(f"firmware_loop did not start: {ready!r} {self.stderr}")

    def step(self, p, v, a, R, target=None, target_velocity=None,
             target_acceleration=None) -> LoopCommand:
        if target is not None:
            raise ValueError("the firmware loop follows its path; it takes no target")
        values = [*p, *v, *a, *np.asarray(R).ravel()]
        self.proc.stdin.write("state " + " ".join(map(h, values)) + "\n")
        self.proc.stdin.flush()
        reply = self.proc.stdout.readline()
        if not reply:
            self.close()
            raise RuntimeError(f"firmware_loop exited: {self.stderr}")
        c = parse_cmd(reply)
        self.commands.append(c)
        return LoopCommand(c["thrust"], np.array([c["w1"], c["w2"], c["w3"]]),
                           np.array([c["jx"], c["jy"], c["jz"]]),
                           np.array([c["d_x"], c["d_y"], c["d_z"]]), c["yaw_ref"],
                           np.array([c["vtp_x"], c["vtp_y"], c["vtp_z"]]), c["cross_track"],
                           c["progress"], GuidanceMode(c["mode"]), Status(c["status"]),
                           Health(c["health"]))

    def close(self) -> int:
        """Stop the process; returns its exit status (its stderr is kept in .stderr)."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write("quit\n")
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
        try:
            self.stderr = self.proc.stderr.read()
            return self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


def plant(vehicle, start, wind: Wind | None, noise) -> Quadrotor:
    return Quadrotor(scenarios.plant_params(vehicle), p0=start, wind=wind, noise=noise)


def compare(c_flight, py_flight) -> dict:
    """Trajectory of the C loop vs the Python Controller's: every column but solve_us."""
    a, b = c_flight.rows[:, :-1], py_flight.rows[:, :-1]
    out = {"steps_c": int(len(c_flight.rows)), "steps_python": int(len(py_flight.rows)),
           "statuses_equal": list(c_flight.statuses) == list(py_flight.statuses),
           "modes_equal": list(c_flight.modes) == list(py_flight.modes)}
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.firmware.host_loop",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--loop", required=True, help="the firmware_loop executable")
    ap.add_argument("--path", choices=scenarios.REPORT_PATHS, default="circle")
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
                    help="also fly the Python Controller on the same plant and compare")
    ap.add_argument("--csv", type=Path, help="write the C loop's trajectory")
    args = ap.parse_args(argv)

    path, start = scenarios.report_path(args.path, args.radius)
    vehicle = scenarios.report_vehicle()

    def disturbances():
        noise = None if args.no_noise else scenarios.estimate_noise(args.seed)
        wind = Wind(gust_std=args.wind, seed=args.seed) if args.wind > 0 else None
        return wind, noise

    wind, noise = disturbances()
    loop = FirmwareLoop(args.loop, path, vehicle, start, L=args.lookahead,
                        realtime=args.realtime, decimal=args.decimal)
    wall = time.perf_counter()
    try:
        cf = fly(loop, plant(vehicle, start, wind, noise), args.duration)
    finally:
        code = loop.close()
    wall = time.perf_counter() - wall
    if code != 0:
        print(f"firmware_loop failed ({code}): {loop.stderr}", file=sys.stderr)
        return 1
    s = cf.summary
    counts = {k: s["solver_status_counts"][k] for k in STATUSES}
    print(f"C firmware loop, {args.path}: {len(cf.rows)} steps in {wall:.2f} s wall "
          f"({'real time' if args.realtime else 'lock-step'}); cross-track rms "
          f"{s['cross_track_rms_m']:.3f} m after capture at {s['capture_time_s']} s; "
          f"statuses {counts}; pipe round trip median {s['solve_time_median_us']:.0f} us")
    print("  " + loop.stderr.strip())
    if args.csv:
        np.savetxt(args.csv, cf.rows, delimiter=",", header=",".join(COLUMNS), comments="",
                   fmt="%.17g")
    if not args.compare:
        return 0
    wind, noise = disturbances()
    ctrl = Controller(vehicle, path, L=args.lookahead, initial_position=start)
    pf = fly(ctrl, plant(vehicle, start, wind, noise), args.duration)
    res = compare(cf, pf)
    if res["bit_exact"]:
        print(f"bit-exact: C firmware loop == Python Controller, {res['steps_c']} steps x "
              f"{len(COLUMNS) - 1} columns (all but solve_us), statuses and guidance modes")
        return 0
    print(f"DIFFERENT: C firmware loop vs Python Controller: {res}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
