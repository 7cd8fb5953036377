"""Record SIL inputs for the firmware replay (firmware/sil/replay.c) from closed loops in Python.

Two record kinds, one file each (replay.c's header comment documents every word; the word
encoding is sil_words.py):

* axis: the float32 AxisMPC (report cost) drives the exact zero-order-hold triple integrator of
  one axis towards a moving target; every solve's input (state, target, limits) is a record.
* flight (--flight): quadmpc.Controller (float32, smooth cost: the flight default, C instance
  qmpc_smooth_f32) flies the simulated quadrotor on the report's circle and sine, a closed
  polyline and a line entered too fast; every flight step is one record with the path, the
  config, the guidance state and flight memory before the step, the vehicle state and the
  yaw override, exactly as the binding passed them to C (read back from the controller's C
  structs in fly()'s on_step hook), plus the invalid and extreme cases of
  flight_edge_cases().

With --expected, the binding's own outputs are written in the replay's output format, so the
target and host builds can be compared with it. --evaluate is the replay in Python: it feeds
an input file record by record to the binding, carrying the flight guidance state and memory
as replay.c does; under LD_PRELOAD of the SIL libm (firmware/sil/sil_libm.c) it gives the binding's
outputs with the same sinf/cosf/atan2f as the sil-libm builds (docs/firmware.md, section 4).

    python -m quadmpc_tools.firmware.sil_record -o inputs.txt [--expected expected.txt]
    python -m quadmpc_tools.firmware.sil_record --flight -o flight_inputs.txt [--expected ...]
    python -m quadmpc_tools.firmware.sil_record --evaluate flight_inputs.txt -o outputs.txt

The scenarios are deterministic (fixed seeds): the same files on every run and machine with
the same libm.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

from quadmpc import AxisLimits, AxisMPC, Controller, packaged
from quadmpc.status import Error, Status

from firmware_sim import scenarios
from firmware_sim.closed_loop import fly
from firmware_sim.quadrotor import Quadrotor, Wind

from .sil_words import (FORMAT_VERSION, WARM_WORDS, bits, flight_input_words, guidance_words,
                        memory_words, output_words, read_flight_inputs, word_float)
from quadmpc.arguments import read_text

#: the flight step replay.c replays: the flight default (float32, smooth cost)
FLIGHT_COST, FLIGHT_PRECISION = "smooth", "float32"


def f32(x: float) -> float:
    """Round to the nearest float32 (the value the C API receives)."""
    return float(np.float32(x))


@dataclass(frozen=True)
class AxisScenario:
    name: str
    limits: AxisLimits
    target: Callable[[float], float]        # t (s) -> target position
    x0: tuple[float, float, float]          # initial p, v, a (may violate the limits)
    steps: int
    kick_std: float = 0.0                   # random acceleration disturbance per step (m/s^2)


def axis_scenarios() -> list[AxisScenario]:
    box = AxisLimits(-5.0, 5.0, 3.0, -5.0, 5.0, 60.0)
    altitude = AxisLimits(0.0, 10.0, 2.0, -4.0, 3.0, 40.0)
    unboxed = AxisLimits(-math.inf, math.inf, 4.0, -6.0, 6.0, 80.0)
    return [
        # Horizontal axis following a sine that leaves the position box at its peaks.
        AxisScenario("sine", box, lambda t: 6.0 * math.sin(2 * math.pi * t / 5.0), (0.0, 0.0, 0.0), 160),
        # Far-off steps (outside the box): 4-5 constraints active at the optimum.
        AxisScenario("steps", box, lambda t: (8.0, -8.0, 2.5, -1.0)[int(t // 3.0) % 4],
                 (0.0, 0.0, 0.0), 150),
        # Altitude with asymmetric acceleration limits, starting too fast (infeasible phase).
        AxisScenario("altitude", altitude, lambda t: min(9.0, 1.5 * t) if t < 8 else 2.0,
                 (0.5, 3.5, 0.0), 150),
        # No position box, ramp-and-hold target, random acceleration kicks.
        AxisScenario("kicked", unboxed, lambda t: 0.8 * t if t < 6 else 4.8 + math.cos(t),
                 (-2.0, 0.0, 0.0), 140, kick_std=1.5),
    ]


def plant_step(x: np.ndarray, jerk: float, dt: float) -> np.ndarray:
    """Exact ZOH triple integrator (float64 plant)."""
    p, v, a = x
    return np.array([p + v * dt + a * dt**2 / 2 + jerk * dt**3 / 6,
                     v + a * dt + jerk * dt**2 / 2,
                     a + jerk * dt])


Record = tuple[tuple[float, float, float], float, AxisLimits]


def closed_loop(mpc: AxisMPC, sc: AxisScenario, rng: np.random.Generator) -> Iterator[Record]:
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
    for sc in axis_scenarios():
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
# flight records: the flight step as the Python Controller calls it
# ------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FlightScenario:
    name: str
    path: object                            # quadmpc.paths.Path
    start: tuple[float, float, float]
    steps: int
    v0: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wind_std: float = 0.0                   # firmware_sim.quadrotor.Wind gust std, m/s
    seed: int = 0                           # wind and sensor-noise seed
    yaw_mode: str = "hold"
    thrust_scale: float = 1.0               # plant thrust deficit (disturbance estimate)


def flight_scenarios() -> list[FlightScenario]:
    from quadmpc import paths

    circle, circle_start = scenarios.report_path("circle")
    sine, sine_start = scenarios.report_path("sine")
    square = paths.Polyline([(0, 0, 2), (20, 0, 2), (20, 15, 4), (5, 20, 3), (-5, 8, 2)],
                            closed=True)
    short = paths.Line((0.0, 0.0, 2.0), (1.0, 0.0, 0.0), 20.0)
    return [
        FlightScenario("circle", circle, circle_start, 300, seed=1),
        FlightScenario("sine", sine, sine_start, 300, wind_std=1.0, seed=2, yaw_mode="path"),
        FlightScenario("polyline", square, (0.0, -2.0, 2.0), 150, seed=3, thrust_scale=0.6),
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


def replay_step(inst, memory, guidance, path, cfg, st, yaw, cmd) -> int:
    """replay.c's flight record: check the config (as a binding does once), then step.
    yaw: None or the override (rad)."""
    p = FLIGHT_PRECISION
    err = getattr(inst.lib, f"{inst.types(p)}flight_config_check")(cfg)
    if err != Error.OK:
        cmd.status, cmd.error = Status.INVALID_INPUT, err
        return int(Status.INVALID_INPUT)
    yaw_ptr = inst.ffi.NULL if yaw is None else inst.ffi.new(f"{inst.types(p)}real *", yaw)
    return inst.fn(p, "flight_step")(memory, guidance, path, cfg, st, yaw_ptr, cmd)


class FlightRecorder:
    """Records the flight steps of one Controller, as the binding passed them to C."""

    def __init__(self, ctrl: Controller, note: str) -> None:
        self.ctrl, self.note = ctrl, note
        self.c = ctrl.c_structs()
        self.ffi, self.types = self.c["ffi"], self.c["types"]
        self.records: list[FlightRecord] = []
        self.chain = 0                       # 1 after the first record: continue the state
        self.before = self._copy_state()

    def _copy_state(self):
        """(guidance, memory) as they are now: what the next step starts from."""
        out = []
        for name, ctype in (("guidance", "guidance_t"), ("memory", "flight_memory_t")):
            copy = self.ffi.new(f"{self.types}{ctype} *")
            self.ffi.memmove(copy, self.c[name], self.ffi.sizeof(copy[0]))
            out.append(copy)
        return tuple(out)

    def on_step(self, info) -> None:
        """closed_loop.fly's hook: the step just run used self.before and the state struct
        (fly() passes no yaw override)."""
        guidance, memory = self.before
        words = flight_input_words(self.chain, self.c["path"], self.c["config"], guidance,
                                   memory, self.c["state"], None)
        self.records.append(FlightRecord(
            words, output_words(int(info.command.status), self.c["command"], self.c["guidance"],
                                self.c["memory"], 1), self.note))
        self.chain = 1
        self.before = self._copy_state()

    def raw(self, p, v, a, R, guidance=None, cfg=None, memory=None, yaw=None) -> None:
        """One step with data Controller.step() would refuse (NaN, a zeroed guidance state,
        a bad config or memory) or a yaw override, straight through the binding's C
        function."""
        ffi, t = self.ffi, self.types
        st = ffi.new(f"{t}flight_state_t *")
        st.p, st.v, st.a = list(map(float, p)), list(map(float, v)), list(map(float, a))
        st.R = [list(map(float, row)) for row in R]
        cmd = ffi.new(f"{t}flight_command_t *")
        g = guidance if guidance is not None else self.c["guidance"]
        m = memory if memory is not None else self.c["memory"]
        config = cfg if cfg is not None else self.c["config"]
        g_before = ffi.new(f"{t}guidance_t *", g[0])
        m_before = ffi.new(f"{t}flight_memory_t *", m[0])
        status = replay_step(self.ctrl.instance, m, g, self.c["path"], config, st, yaw, cmd)
        words = flight_input_words(self.chain, self.c["path"], config, g_before, m_before, st,
                                   yaw)
        self.records.append(FlightRecord(words, output_words(status, cmd, g, m, 1), self.note))
        self.chain = 1
        self.before = self._copy_state()


def fly_scenario(sc: FlightScenario, edge_cases: bool = False) -> list[FlightRecord]:
    """The closed loop of firmware_sim.closed_loop.fly, recorded through its on_step hook."""
    vehicle = scenarios.report_vehicle()
    wind = Wind(gust_std=sc.wind_std, seed=sc.seed) if sc.wind_std > 0 else None
    quad = Quadrotor(scenarios.plant_params(vehicle, thrust_scale=sc.thrust_scale),
                     p0=sc.start, v0=sc.v0, wind=wind, noise=scenarios.estimate_noise(sc.seed))
    ctrl = Controller(vehicle, sc.path, L=5.0, precision=FLIGHT_PRECISION, cost=FLIGHT_COST,
                      initial_position=sc.start, yaw_mode=sc.yaw_mode)
    rec = FlightRecorder(ctrl, sc.name)
    fly(ctrl, quad, sc.steps * ctrl.dt, on_step=rec.on_step)
    if edge_cases:
        flight_edge_cases(rec, quad)
    return rec.records


def flight_edge_cases(rec: FlightRecorder, quad) -> None:
    """Continuing the chain (the firmware's guidance state and memory must come through
    untouched): NaN velocity, a position outside the guidance range, a NaN yaw override, an
    acceleration far outside the boxes (infeasible axes), a vehicle upside down, a yaw
    override of 3 rad, then a normal step. Standalone (chain 0): an uninitialised guidance
    state, a memory with a NaN, and g = 0 (refused by the config check)."""
    p, v, a = quad.measured_state()
    R = quad.R
    for note, args, yaw in (
            ("edge: NaN velocity", (p, (math.nan, v[1], v[2]), a, R), None),
            ("edge: position out of the guidance range", ((2.0e6, p[1], p[2]), v, a, R), None),
            ("edge: NaN yaw override", (p, v, a, R), math.nan),
            ("edge: acceleration outside the boxes", (p, v, (25.0, -30.0, 18.0), R), None),
            ("edge: upside down", (p, v, a, np.diag([1.0, -1.0, -1.0])), None),
            ("edge: yaw override 3 rad", (p, v, a, R), 3.0),
            ("edge: back to normal", (p, v, a, R), None)):
        rec.note = note
        rec.raw(*args, yaw=yaw)
    rec.note = "edge: uninitialised guidance state"
    rec.chain = 0
    rec.raw(p, v, a, R, guidance=rec.ffi.new(f"{rec.types}guidance_t *"))
    rec.note = "edge: memory with a NaN"
    rec.chain = 0
    bad_memory = rec.ffi.new(f"{rec.types}flight_memory_t *", rec.c["memory"][0])
    bad_memory.d_hat[1] = math.nan
    rec.raw(p, v, a, R, memory=bad_memory)
    rec.note = "edge: config g = 0"
    rec.chain = 0
    bad = rec.ffi.new(f"{rec.types}flight_config_t *", rec.c["config"][0])
    bad.g = 0.0
    rec.raw(p, v, a, R, cfg=bad)


def flight_records() -> list[FlightRecord]:
    out: list[FlightRecord] = []
    for i, sc in enumerate(flight_scenarios()):
        out.extend(fly_scenario(sc, edge_cases=(i == 0)))
    return out


# ------------------------------------------------------------------------------------------
# --evaluate: the replay, in Python through the binding
# ------------------------------------------------------------------------------------------


class FlightEvaluator:
    """replay.c's replay_flight() through the binding (same carried-state rule)."""

    def __init__(self) -> None:
        self.inst = packaged(FLIGHT_COST)
        self.ffi, self.types = self.inst.ffi, self.inst.types(FLIGHT_PRECISION)
        self.carried = None                  # (guidance, memory) the last record left
        self.mismatches = 0

    def __call__(self, w: list[str]) -> list[str]:
        r = read_flight_inputs(self.ffi, self.types, w)
        if r["chain"] == 1:
            if self.carried is None:
                raise ValueError("chain 1 without a previous flight record")
            guidance, memory = self.carried
            chain_ok = int(guidance_words(guidance) == r["guidance_words"]
                           and memory_words(memory) == r["memory_words"])
            self.mismatches += 1 - chain_ok
        elif r["chain"] == 0:
            guidance, memory, chain_ok = r["guidance"], r["memory"], 1
        else:
            raise ValueError(f"bad chain word {w[0]}")
        cmd = self.ffi.new(f"{self.types}flight_command_t *")
        status = replay_step(self.inst, memory, guidance, r["path"], r["config"], r["state"],
                             r["yaw"], cmd)
        self.carried = (guidance, memory)
        return output_words(status, cmd, guidance, memory, chain_ok)


def evaluate(inputs: Path, output: Path) -> int:
    """Replay every record of an input file through the binding (both kinds)."""
    mpc, flight, lines = None, FlightEvaluator(), []
    for raw in read_text(inputs).splitlines():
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
        print(f"evaluate: {flight.mismatches} flight records: carried guidance state or memory "
              "differs from the recorded one (chain_ok = 0)", file=sys.stderr)
    print(f"evaluated {len(lines)} records from {inputs} -> {output}")
    return 0


def write(path: Path, lines: Iterable[str], header: str) -> None:
    path.write_text(header + "".join(line + "\n" for line in lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.firmware.sil_record",
                                 description=__doc__.split("\n\n")[0])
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
        inst = packaged(FLIGHT_COST)
        header = (f"# quadmpc replay inputs v{FORMAT_VERSION}: {inst.prefix(FLIGHT_PRECISION)}"
                  f"flight_step records from quadmpc.Controller closed loops, {len(recs)} "
                  "records\n# flight chain path[14] config[41] guidance[10] "
                  f"memory[21 + 3 x {WARM_WORDS} warm + 4 tracking] state[18] yaw[2] "
                  "corner_tolerance points[3 count] "
                  "(firmware/sil/replay.c)\n")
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
