"""Record axis-solve inputs for the firmware replay (SIL) from a closed loop in Python.

The float32 AxisMPC drives the exact zero-order-hold triple integrator of one axis towards a
moving target; every solve's input (state, target, limits) is written as raw float32 bits,
one record per line, in the replay format of firmware_sim/arm/replay.c:

    axis <p0> <v0> <a0> <target> <p_min> <p_max> <v_max> <a_min> <a_max> <j_max>

Each field is the IEEE-754 binary32 bit pattern in 8 lower-case hex digits, so the file
carries the exact values the solver saw (including +-inf position bounds and NaN targets).
With --expected, the Python binding's own outputs for the same records are written in the
replay's output format, so the target and host builds can also be compared to the binding.

    python firmware_sim/host/record_inputs.py -o inputs.txt [--expected expected.txt]

The scenarios are deterministic (fixed seed): the same file on every run and machine.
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

try:
    from quadmpc import AxisLimits, AxisMPC
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from quadmpc import AxisLimits, AxisMPC

FORMAT_VERSION = 1


def f32(x: float) -> float:
    """Round to the nearest float32 (the value the C API receives)."""
    return float(np.float32(x))


def bits(x: float) -> str:
    return f"{struct.unpack('<I', struct.pack('<f', x))[0]:08x}"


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


def write(path: Path, lines: Iterable[str], header: str) -> None:
    path.write_text(header + "".join(line + "\n" for line in lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", "--output", type=Path, required=True, help="replay input file")
    ap.add_argument("--expected", type=Path, help="also write the Python binding's outputs")
    args = ap.parse_args(argv)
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
