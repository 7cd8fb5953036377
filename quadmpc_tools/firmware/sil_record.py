"""Record SIL inputs for the firmware replay (firmware_sim/arm/replay.c) from closed loops in Python.

Two record kinds, one file each (replay.c's header comment documents every word):

* axis: the float32 AxisMPC drives the exact zero-order-hold triple integrator of one axis
  towards a moving target; every solve's input (state, target, limits) is one record:

      axis <p0> <v0> <a0> <target> <p_min> <p_max> <v_max> <a_min> <a_max> <j_max>

* flight (--flight): quadmpc.Controller (float32, cost "smooth": the flight default, C
  instance s32) flies the simulated quadrotor (firmware_sim.quadrotor) on the report's
  circle (r = 50 m) and sine, a closed polyline and a line entered too fast; every
  qmpc_s32_flight_step call is one record with the path struct, the config, the guidance
  state before the step and the vehicle state, exactly as the binding passed them to C
  (captured at the cffi call), plus the invalid and extreme cases listed in
  flight_edge_cases().

Each field is the IEEE-754 binary32 bit pattern (or a 32-bit integer) in 8 lower-case hex
digits, so the file carries the exact values C saw (including +-inf bounds and NaN). With
--expected, the Python binding's own outputs are written in the replay's output format (for
flight records: the command and the guidance state after the step, as the binding returned
them), so the target and host builds can be compared with the binding.

    python firmware_sim/host/record_inputs.py -o inputs.txt [--expected expected.txt]
    python firmware_sim/host/record_inputs.py --flight -o flight_inputs.txt [--expected ...]
    python firmware_sim/host/record_inputs.py --evaluate flight_inputs.txt -o outputs.txt

--evaluate is the replay in Python: it feeds an input file (either kind) record by record
to the binding, carrying the flight guidance state from record to record as replay.c does.
Run under LD_PRELOAD of the SIL libm (firmware_sim/arm/sil_libm.c) it gives the binding's
outputs with the same sinf/cosf/atan2f as the sil-libm builds (docs/firmware.md, section 4).

The scenarios are deterministic (fixed seeds): the same files on every run and machine with
the same libm.
"""
from __future__ import annotations

import argparse
import math
import struct
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # firmware_sim (the simulator) is not an installed package
    sys.path.insert(0, str(ROOT))

from quadmpc import AxisLimits, AxisMPC  # noqa: E402

FORMAT_VERSION = 2
FLIGHT_TAG = "s32"        # C instance replay.c calls: float32, smooth cost
FLIGHT_N_FIXED = 70       # flight input words before the polyline points (replay.c)


def f32(x: float) -> float:
    """Round to the nearest float32 (the value the C API receives)."""
    return float(np.float32(x))


def bits(x: float) -> str:
    return f"{struct.unpack('<I', struct.pack('<f', x))[0]:08x}"


def ibits(n: int) -> str:
    return f"{int(n) & 0xFFFFFFFF:08x}"


def word_float(w: str) -> float:
    return struct.unpack("<f", struct.pack("<I", int(w, 16)))[0]


def word_int(w: str) -> int:
    u = int(w, 16)
    return u - (1 << 32) if u & 0x80000000 else u


@dataclass(frozen=True)
class Scenario:
    name: str
    limits: AxisLimits
    target: Callable[[float], float]        # t (s) -> target position
    x0: tuple[float, float, float]          # initial p, v, a (may violate the limits)
    steps: int
    kick_std: float = 0.0                   # random acceleration disturbance per step (m/s^2)


def scenarios() -> list[Scenario]:
    box = AxisLimits(-5.0, 5.0, 3.0, -5.0, 5.0, 60.0)
    altitude = AxisLimits(0.0, 10.0, 2.0, -4.0, 3.0, 40.0)
    unboxed = AxisLimits(-math.inf, math.inf, 4.0, -6.0, 6.0, 80.0)
    return [
        # Horizontal axis following a sine that leaves the position box at its peaks.
        Scenario("sine", box, lambda t: 6.0 * math.sin(2 * math.pi * t / 5.0), (0.0, 0.0, 0.0), 160),
        # Far-off steps (outside the box): 4-5 constraints active at the optimum.
        Scenario("steps", box, lambda t: (8.0, -8.0, 2.5, -1.0)[int(t // 3.0) % 4],
                 (0.0, 0.0, 0.0), 150),
        # Altitude with asymmetric acceleration limits, starting too fast (infeasible phase).
        Scenario("altitude", altitude, lambda t: min(9.0, 1.5 * t) if t < 8 else 2.0,
                 (0.5, 3.5, 0.0), 150),
        # No position box, ramp-and-hold target, random acceleration kicks.
        Scenario("kicked", unboxed, lambda t: 0.8 * t if t < 6 else 4.8 + math.cos(t),
                 (-2.0, 0.0, 0.0), 140, kick_std=1.5),
    ]


def plant_step(x: np.ndarray, jerk: float, dt: float) -> np.ndarray:
    """Exact ZOH triple integrator (float64 plant)."""
    p, v, a = x
    return np.array([p + v * dt + a * dt**2 / 2 + jerk * dt**3 / 6,
                     v + a * dt + jerk * dt**2 / 2,
                     a + jerk * dt])


Record = tuple[tuple[float, float, float], float, AxisLimits]


def closed_loop(mpc: AxisMPC, sc: Scenario, rng: np.random.Generator) -> Iterator[Record]:
    x = np.array(sc.x0, dtype=float)
    for k in range(sc.steps):
        state = (f32(x[0]), f32(x[1]), f32(x[2]))
        target = f32(sc.target(k * mpc.dt))
        yield state, target, sc.limits
        sol = mpc.solve(*state, target, sc.limits)
        x = plant_step(x, sol.jerk[0], mpc.dt)
        if sc.kick_std:
            x[2] += rng.normal(0.0, sc.kick_std)


def edge_records() -> list[Record]:
    """A few inputs the closed loop never produces: invalid and extreme data."""
    box = AxisLimits(-5.0, 5.0, 3.0, -5.0, 5.0, 60.0)
    tight = AxisLimits(-1e-3, 1e-3, 1e-3, -1e-3, 1e-3, 1e-3)
    return [
        ((0.0, 0.0, 0.0), math.nan, box),                  # invalid target
        ((math.inf, 0.0, 0.0), 1.0, box),                  # invalid state
        ((0.0, 0.0, 0.0), 3e38, box),                      # finite but overflowing target
        ((4.9, 2.9, 4.9), -5.0, box),                      # at the corner, full reversal
        ((0.0, 0.0, 0.0), 1.0, tight),                     # tiny limits
        ((1e-30, -1e-30, 1e-38), 1e-30, box),              # subnormal-range data
    ]


def records() -> list[Record]:
    mpc = AxisMPC("float32")
    rng = np.random.default_rng(20261)
    out: list[Record] = []
    for sc in scenarios():
        out.extend(closed_loop(mpc, sc, rng))
    out.extend(edge_records())
    return out


def input_line(rec: Record) -> str:
    state, target, limits = rec
    values = (*state, target, *limits.as_tuple())
    return "axis " + " ".join(bits(f32(v)) for v in values)


def output_line(rec: Record, mpc: AxisMPC) -> str:
    """The binding's result in replay.c's output format (see its header comment)."""
    state, target, limits = rec
    sol = mpc.solve(*state, target, limits)
    fields = [f"{int(sol.status):08x}", f"{sol.iterations:08x}"]
    for arr in (sol.jerk, sol.position, sol.velocity, sol.acceleration):
        fields.extend(bits(f32(v)) for v in arr)   # exact: the values are float32 already
    return "axis " + " ".join(fields)


# ------------------------------------------------------------------------------------------
# flight records: qmpc_s32_flight_step as the Python Controller calls it
# ------------------------------------------------------------------------------------------

DT = 0.08
HOVER_POS_M, HOVER_SPEED = 0.3, 0.2   # firmware_sim.closed_loop: stop once hovering at the end


def _vehicle():
    from quadmpc.cli import DEFAULT_VEHICLE
    return DEFAULT_VEHICLE()


@dataclass(frozen=True)
class FlightScenario:
    name: str
    path: object                            # quadmpc.paths.Path
    start: tuple[float, float, float]
    steps: int
    v0: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wind_std: float = 0.0                   # firmware_sim.quadrotor.Wind gust std, m/s
    seed: int = 0                           # wind and sensor-noise seed


def flight_scenarios() -> list[FlightScenario]:
    from quadmpc import paths
    from quadmpc.cli import build_path

    circle, circle_start = build_path("circle", 50.0, None, 2.0)     # the report's circle
    sine, sine_start = build_path("sine", 50.0, None, 2.0)           # the report's sine
    square = paths.Polyline([(0, 0, 2), (20, 0, 2), (20, 15, 4), (5, 20, 3), (-5, 8, 2)],
                            closed=True)
    short = paths.Line((0.0, 0.0, 2.0), (1.0, 0.0, 0.0), 20.0)
    return [
        FlightScenario("circle", circle, circle_start, 300, seed=1),
        FlightScenario("sine", sine, sine_start, 300, wind_std=1.0, seed=2),
        FlightScenario("polyline", square, (0.0, -2.0, 2.0), 150, seed=3),
        # Entered far above the speed limits (|v_xy| <= 3, |v_z| <= 2): infeasible first
        # steps (phase 2, slack), then the end of the open line: hover (guidance mode END).
        FlightScenario("line-fast-entry", short, (0.0, 3.0, 2.0), 200, v0=(6.0, -4.0, 3.5),
                       seed=4),
    ]


@dataclass
class FlightRecord:
    words: list[str]        # input words (chain first)
    expected: list[str]     # the binding's outputs in replay.c's format
    note: str


def _path_words(path) -> tuple[list[str], list[str]]:
    count = int(path.count)
    w = [ibits(path.kind), *(bits(path.origin[k]) for k in range(3)),
         *(bits(path.direction[k]) for k in range(3)), bits(path.length), bits(path.radius),
         ibits(path.clockwise), bits(path.amplitude), bits(path.wavelength), ibits(count),
         ibits(path.closed)]
    points = [bits(path.points[i][k]) for i in range(count) for k in range(3)] if count else []
    return w, points


def _config_words(cfg) -> list[str]:
    w = []
    for k in range(3):
        ax = cfg.axis[k]
        w += [bits(ax.p_min), bits(ax.p_max), bits(ax.v_max), bits(ax.a_min), bits(ax.a_max),
              bits(ax.j_max)]
    return w + [bits(cfg.g), bits(cfg.lookahead), bits(cfg.attitude_gain),
                bits(cfg.cruise_speed), bits(cfg.speed_floor), bits(cfg.f_min), bits(cfg.f_max),
                bits(cfg.omega_max), bits(cfg.rate_lead)]


def _guidance_words(g) -> list[str]:
    return [bits(g.s), bits(g.progress), *(bits(g.last_pos[k]) for k in range(3)),
            ibits(g.lap), ibits(g.magic), ibits(g.kind), ibits(g.segment), ibits(g.done)]


def _state_words(st) -> list[str]:
    return [*(bits(st.p[k]) for k in range(3)), *(bits(st.v[k]) for k in range(3)),
            *(bits(st.a[k]) for k in range(3)),
            *(bits(st.R[i][k]) for i in range(3) for k in range(3))]


def _output_words(status: int, cmd, guidance, chain_ok: int) -> list[str]:
    w = [ibits(status), ibits(cmd.guidance_code), ibits(chain_ok), bits(cmd.thrust)]
    for arr in (cmd.body_rates, cmd.jerk, cmd.acc_cmd, cmd.vtp.vtp, cmd.vtp.nearest):
        w += [bits(arr[k]) for k in range(3)]
    w += [bits(cmd.vtp.cross_track), bits(cmd.vtp.progress), ibits(cmd.vtp.mode),
          ibits(cmd.status), ibits(cmd.thrust_clamped), ibits(cmd.rates_clamped)]
    for k in range(3):
        r = cmd.axis[k]
        w += [ibits(r.status), ibits(r.iterations)]
        for arr in (r.jerk, r.position, r.velocity, r.acceleration):
            w += [bits(arr[i]) for i in range(len(arr))]
    return w + _guidance_words(guidance)


class StepCapture:
    """Stands in for Controller._step_fn (the cffi function qmpc_s32_flight_step): records
    the structs exactly as the binding passes them to C, and what C returned in them."""

    def __init__(self, ctrl) -> None:
        self.fn = ctrl._step_fn
        ctrl._step_fn = self
        self.records: list[FlightRecord] = []
        self.chain = 0          # chain word of the next record; 1 after every record
        self.note = ""

    def __call__(self, guidance, path, cfg, st, cmd):
        path_w, points_w = _path_words(path)
        before = _guidance_words(guidance)
        words = [ibits(self.chain), *path_w, *_config_words(cfg), *before, *_state_words(st),
                 *points_w]
        status = self.fn(guidance, path, cfg, st, cmd)
        self.records.append(FlightRecord(words, _output_words(status, cmd, guidance, 1),
                                         self.note))
        self.chain = 1
        return status


def _new_state(ffi, p, v, a, R):
    st = ffi.new(f"qmpc_{FLIGHT_TAG}_flight_state_t *")
    st.p, st.v, st.a = list(map(float, p)), list(map(float, v)), list(map(float, a))
    st.R = [list(map(float, row)) for row in R]
    return st


def _raw_step(cap: StepCapture, ctrl, p, v, a, R, guidance=None, cfg=None) -> None:
    """One flight step through the capture with data Controller.step() would refuse (NaN,
    a zeroed guidance state, a bad config): the binding's C function, called directly."""
    from quadmpc._native import ffi
    cmd = ffi.new(f"qmpc_{FLIGHT_TAG}_flight_command_t *")
    cap(guidance if guidance is not None else ctrl._guidance, ctrl._path,
        cfg if cfg is not None else ctrl._cfg, _new_state(ffi, p, v, a, R), cmd)


def _controller(path, start):
    from quadmpc.axis import native_instance
    from quadmpc.controller import Controller
    ctrl = Controller(_vehicle(), path, L=5.0, precision="float32", cost="smooth",
                      initial_position=start)
    if native_instance("float32", "smooth")[0] != FLIGHT_TAG or ctrl._tag != FLIGHT_TAG:
        raise SystemExit(f"record_inputs.py: the flight default is no longer the {FLIGHT_TAG} "
                         "instance that replay.c replays; update both")
    return ctrl


def fly_scenario(sc: FlightScenario, edge_cases: bool = False) -> list[FlightRecord]:
    """The closed loop of firmware_sim.closed_loop.fly (measured state -> Controller.step ->
    Quadrotor.step, stop once hovering at the end of an open path), recorded."""
    from firmware_sim.quadrotor import Quadrotor, QuadrotorParams, SensorNoise, Wind

    vehicle = _vehicle()
    params = QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                             omega_max=vehicle.omega_max, g=vehicle.g)
    wind = Wind(gust_std=sc.wind_std, seed=sc.seed) if sc.wind_std > 0 else None
    noise = SensorNoise(pos_std=0.01, vel_std=0.02, acc_std=0.05, seed=sc.seed)
    quad = Quadrotor(params, p0=sc.start, v0=sc.v0, wind=wind, noise=noise)
    ctrl = _controller(sc.path, sc.start)
    cap = StepCapture(ctrl)
    cap.note = sc.name
    path = sc.path
    end = None if path.closed or not np.isfinite(path.length) else path.point_at(path.length)
    for _ in range(sc.steps):
        p, v, a = quad.measured_state()
        cmd = ctrl.step(p, v, a, quad.R)
        quad.step(cmd.thrust, cmd.body_rates, DT)
        if end is not None and cmd.guidance_mode == 2 \
                and np.linalg.norm(quad.p - end) < HOVER_POS_M \
                and np.linalg.norm(quad.v) < HOVER_SPEED:
            break
    if edge_cases:
        flight_edge_cases(cap, ctrl, quad)
    return cap.records


def flight_edge_cases(cap: StepCapture, ctrl, quad) -> None:
    """Continuing the chain (the firmware's guidance state must come through untouched):
    NaN velocity (INVALID_INPUT), a position outside the guidance range (guidance error),
    an acceleration far outside the boxes (infeasible axes), a vehicle upside down, then a
    normal step. Standalone (chain 0): an uninitialised guidance state and g = 0."""
    from quadmpc._native import ffi
    p, v, a = quad.measured_state()
    R = quad.R
    cap.note = "edge: NaN velocity"
    _raw_step(cap, ctrl, p, (math.nan, v[1], v[2]), a, R)
    cap.note = "edge: position out of the guidance range"
    try:
        ctrl.step((2.0e6, p[1], p[2]), v, a, R)
    except ValueError:
        pass                                   # guidance code -13; C was called and recorded
    cap.note = "edge: acceleration outside the boxes"
    ctrl.step(p, v, (25.0, -30.0, 18.0), R)
    cap.note = "edge: upside down"
    ctrl.step(p, v, a, np.diag([1.0, -1.0, -1.0]))
    cap.note = "edge: back to normal"
    ctrl.step(p, v, a, R)
    cap.note = "edge: uninitialised guidance state"
    cap.chain = 0
    _raw_step(cap, ctrl, p, v, a, R, guidance=ffi.new(f"qmpc_{FLIGHT_TAG}_guidance_t *"))
    cap.note = "edge: config g = 0"
    cap.chain = 0
    bad = ffi.new(f"qmpc_{FLIGHT_TAG}_flight_config_t *", ctrl._cfg[0])
    bad.g = 0.0
    _raw_step(cap, ctrl, p, v, a, R, cfg=bad)


def flight_records() -> list[FlightRecord]:
    out: list[FlightRecord] = []
    for i, sc in enumerate(flight_scenarios()):
        out.extend(fly_scenario(sc, edge_cases=(i == 0)))
    return out


# ------------------------------------------------------------------------------------------
# --evaluate: the replay, in Python through the binding
# ------------------------------------------------------------------------------------------


class FlightEvaluator:
    """replay.c's replay_flight() through quadmpc._native (same carried-state rule)."""

    def __init__(self) -> None:
        from quadmpc._native import ffi, lib
        self.ffi, self.fn = ffi, getattr(lib, f"qmpc_{FLIGHT_TAG}_flight_step")
        self.carried = None
        self.mismatches = 0

    def _guidance(self, w: list[str]):
        g = self.ffi.new(f"qmpc_{FLIGHT_TAG}_guidance_t *")
        g.s, g.progress = word_float(w[0]), word_float(w[1])
        g.last_pos = [word_float(x) for x in w[2:5]]
        g.lap, g.magic, g.kind, g.segment, g.done = (word_int(x) for x in w[5:10])
        return g

    def __call__(self, w: list[str]) -> list[str]:
        ffi, f, i = self.ffi, word_float, word_int
        count = i(w[13])
        if len(w) != FLIGHT_N_FIXED + 3 * count:
            raise ValueError(f"flight record with count {count} has {len(w)} words")
        path = ffi.new(f"qmpc_{FLIGHT_TAG}_path_t *")
        path.kind = i(w[1])
        path.origin = [f(x) for x in w[2:5]]
        path.direction = [f(x) for x in w[5:8]]
        path.length, path.radius = f(w[8]), f(w[9])
        path.clockwise = i(w[10])
        path.amplitude, path.wavelength = f(w[11]), f(w[12])
        path.count, path.closed = count, i(w[14])
        pts = w[FLIGHT_N_FIXED:]
        points = ffi.new(f"qmpc_{FLIGHT_TAG}_real[{max(count, 1)}][3]",
                         [[f(pts[3 * j + k]) for k in range(3)] for j in range(count)] or None)
        path.points = points if count else ffi.NULL
        cfg = ffi.new(f"qmpc_{FLIGHT_TAG}_flight_config_t *")
        for k in range(3):
            ax = cfg.axis[k]
            (ax.p_min, ax.p_max, ax.v_max, ax.a_min, ax.a_max,
             ax.j_max) = (f(x) for x in w[15 + 6 * k:21 + 6 * k])
        (cfg.g, cfg.lookahead, cfg.attitude_gain, cfg.cruise_speed, cfg.speed_floor,
         cfg.f_min, cfg.f_max, cfg.omega_max, cfg.rate_lead) = (f(x) for x in w[33:42])
        recorded = w[42:52]
        st = ffi.new(f"qmpc_{FLIGHT_TAG}_flight_state_t *")
        st.p = [f(x) for x in w[52:55]]
        st.v = [f(x) for x in w[55:58]]
        st.a = [f(x) for x in w[58:61]]
        st.R = [[f(x) for x in w[61 + 3 * r:64 + 3 * r]] for r in range(3)]
        chain = i(w[0])
        if chain == 1:
            if self.carried is None:
                raise ValueError("chain 1 without a previous flight record")
            guidance = self.carried
            chain_ok = int(_guidance_words(guidance) == recorded)
            self.mismatches += 1 - chain_ok
        elif chain == 0:
            guidance, chain_ok = self._guidance(recorded), 1
        else:
            raise ValueError(f"bad chain word {w[0]}")
        cmd = ffi.new(f"qmpc_{FLIGHT_TAG}_flight_command_t *")
        status = self.fn(guidance, path, cfg, st, cmd)
        self.carried = guidance
        return _output_words(status, cmd, guidance, chain_ok)


def evaluate(inputs: Path, output: Path) -> int:
    """Replay every record of an input file through the binding (both kinds)."""
    mpc, flight, lines = None, FlightEvaluator(), []
    for raw in inputs.read_text().splitlines():
        tok = raw.split()
        if not tok or tok[0].startswith("#"):
            continue
        kind, w = tok[0], tok[1:]
        if kind == "axis":
            mpc = mpc or AxisMPC("float32")
            v = [word_float(x) for x in w]
            limits = AxisLimits(*v[4:10])
            lines.append(output_line(((v[0], v[1], v[2]), v[3], limits), mpc))
        elif kind == "flight":
            lines.append("flight " + " ".join(flight(w)))
        else:
            raise ValueError(f"{inputs}: unknown record kind {kind!r}")
    output.write_text("".join(line + "\n" for line in lines))
    if flight.mismatches:
        print(f"evaluate: {flight.mismatches} flight records: carried guidance state differs "
              "from the recorded one (chain_ok = 0)", file=sys.stderr)
    print(f"evaluated {len(lines)} records from {inputs} -> {output}")
    return 0


def write(path: Path, lines: Iterable[str], header: str) -> None:
    path.write_text(header + "".join(line + "\n" for line in lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", "--output", type=Path, required=True,
                    help="replay input file (with --evaluate: the output file)")
    ap.add_argument("--expected", type=Path, help="also write the Python binding's outputs")
    ap.add_argument("--flight", action="store_true",
                    help="record flight-step records (default: axis records)")
    ap.add_argument("--evaluate", type=Path, metavar="INPUTS",
                    help="replay INPUTS through the binding and write its outputs to -o")
    args = ap.parse_args(argv)
    if args.evaluate:
        return evaluate(args.evaluate, args.output)
    if args.flight:
        recs = flight_records()
        header = (f"# quadmpc replay inputs v{FORMAT_VERSION}: qmpc_{FLIGHT_TAG}_flight_step "
                  f"records from quadmpc.Controller closed loops (float32, smooth), "
                  f"{len(recs)} records\n# flight chain path[14] config[26] guidance[10] "
                  "state[18] points[3 count] (firmware_sim/arm/replay.c)\n")
        lines, notes = [], None
        for r in recs:
            if r.note != notes:
                lines.append(f"# {r.note}")
                notes = r.note
            lines.append("flight " + " ".join(r.words))
        write(args.output, lines, header)
        if args.expected:
            args.expected.write_text("".join("flight " + " ".join(r.expected) + "\n"
                                             for r in recs))
        print(f"wrote {len(recs)} flight records to {args.output}")
        return 0
    recs = records()
    write(args.output, (input_line(r) for r in recs),
          f"# quadmpc replay inputs v{FORMAT_VERSION}: float32 AxisMPC closed loop, "
          f"{len(recs)} records\n# axis p0 v0 a0 target p_min p_max v_max a_min a_max j_max\n")
    if args.expected:
        mpc = AxisMPC("float32")
        args.expected.write_text("".join(output_line(r, mpc) + "\n" for r in recs))
    print(f"wrote {len(recs)} records to {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
