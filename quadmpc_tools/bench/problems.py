"""The seeded per-axis problem set every solver of the benchmark is timed on.

A *problem* is one call of the per-axis MPC: a state (p0, v0, a0), a target position and an
``AxisLimits`` box. Two sources, both deterministic for a given ``seed``:

(a) **Closed-loop flights** (``SOURCE_FLIGHT_*``, 60 %): the axis problems the C flight step
    actually solved while flying the simulated quadrotor on the report's three experiments
    and on seeded variants (``flights.py``). Each control step gives three problems (x, y, z),
    in that order: the *measured* state the controller saw, the virtual target point (VTP) of
    that step, and the per-axis limits that step solved with (``Command.limits``: the vehicle
    boxes with v_max scaled by the direction to the VTP). ``tests/test_bench.py`` checks that
    re-solving recorded problems with the flight's instance gives the flight's plans bit for
    bit.
(b) **Random states** (``SOURCE_RANDOM_*``, 40 %): states inside and slightly outside the
    limit boxes of ``RANDOM_VEHICLE`` (|v| up to 1.1 v_max, a up to 10 % beyond the box, positions
    beyond a geofence), with near targets (within ~1 m) and far ones (5-200 m), for the open
    vehicle limits and a geofenced variant (finite position boxes, so position rows become
    active). Unchanged from the first version of the benchmark.

The binary file the C harness reads is written by ``formats.write_problems``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadmpc.limits import AxisLimits
from quadmpc.vehicle import Vehicle

from . import flights

SOURCE_NAMES = ("flight_line", "flight_circle", "flight_sine", "random_near", "random_far")
SOURCE_FLIGHT_LINE, SOURCE_FLIGHT_CIRCLE, SOURCE_FLIGHT_SINE, SOURCE_RANDOM_NEAR, \
    SOURCE_RANDOM_FAR = range(len(SOURCE_NAMES))
N_FLIGHT_SOURCES = len(flights.FLIGHT_KINDS)
AXIS_NAMES = ("x", "y", "z")

#: fraction of the set drawn from closed-loop flights (the rest is random)
FLIGHT_FRACTION = 0.6
#: geofence of the "boxed" vehicle used in part of the random problems
GEOFENCE_MIN = (-60.0, -60.0, 0.5)
GEOFENCE_MAX = (60.0, 60.0, 30.0)


@dataclass(frozen=True)
class ProblemSet:
    """M per-axis problems. ``limits[i]`` = (p_min, p_max, v_max, a_min, a_max, j_max).

    ``limit_id[i]`` indexes ``limit_table`` for the random problems (few distinct boxes, so
    batches can share them) and is -1 for flight problems (their v_max changes every step).
    ``flight[i]`` indexes ``flights`` (metadata of the recorded flights), -1 for random
    problems; ``step[i]`` is the control step within that flight."""

    state: np.ndarray          # (M, 3) float64: p0, v0, a0
    target: np.ndarray         # (M,)   float64
    limits: np.ndarray         # (M, 6) float64
    limit_id: np.ndarray       # (M,)   int, -1 = per-problem box
    limit_table: tuple[AxisLimits, ...]
    source: np.ndarray         # (M,)   uint8 index into SOURCE_NAMES
    axis: np.ndarray           # (M,)   uint8 index into AXIS_NAMES
    seed: int
    flight: np.ndarray = None  # (M,)   int, index into flights, -1 = random
    step: np.ndarray = None    # (M,)   int
    flights: tuple = ()

    def __len__(self) -> int:
        return int(self.target.shape[0])

    def records(self) -> np.ndarray:
        """(M, 10) float64 in the binary file's field order (formats.PROBLEM_FIELDS)."""
        return np.ascontiguousarray(np.column_stack([self.state, self.target, self.limits]))

    def subset(self, idx) -> "ProblemSet":
        idx = np.asarray(idx)
        return ProblemSet(self.state[idx], self.target[idx], self.limits[idx], self.limit_id[idx],
                          self.limit_table, self.source[idx], self.axis[idx], self.seed,
                          self.flight[idx], self.step[idx], self.flights)

    def groups(self):
        """Yield (AxisLimits, indices) for each limit-table box present (random part only;
        flight problems have per-step boxes and are not in any group)."""
        for lid, lim in enumerate(self.limit_table):
            idx = np.flatnonzero(self.limit_id == lid)
            if idx.size:
                yield lim, idx

    def axis_limits(self) -> list[AxisLimits]:
        """One AxisLimits per problem (equal boxes share one object)."""
        cache: dict = {}
        out = []
        for row in map(tuple, self.limits.tolist()):
            lim = cache.get(row)
            if lim is None:
                lim = cache[row] = AxisLimits(*row)
            out.append(lim)
        return out

    def source_counts(self) -> dict[str, int]:
        counts = np.bincount(self.source, minlength=len(SOURCE_NAMES))
        return {name: int(c) for name, c in zip(SOURCE_NAMES, counts)}


#: the random part's vehicle: the library's first defaults (f_min 2, omega_max 6, j_max
#: 7.6 m/s^3), frozen here so the problem set stays the one every earlier run measured
RANDOM_VEHICLE = dict(f_min=2.0, f_max=20.0, omega_max=6.0, v_max_xy=5.0, v_max_z=3.0)


def limit_table() -> tuple[AxisLimits, ...]:
    """Boxes of the random part: ids 0-2 open RANDOM_VEHICLE x, y, z; 3-5 geofenced."""
    open_ = Vehicle(**RANDOM_VEHICLE).axis_limits()
    fenced = Vehicle(**RANDOM_VEHICLE, p_min=GEOFENCE_MIN, p_max=GEOFENCE_MAX).axis_limits()
    return tuple(open_) + tuple(fenced)


def _random_block(n: int, near: bool, rng: np.random.Generator, table: tuple[AxisLimits, ...]):
    lid = rng.integers(0, len(table), size=n)
    lim = np.array([table[i].as_tuple() for i in range(len(table))])[lid]
    p_min, p_max, v_max, a_min, a_max = lim[:, 0], lim[:, 1], lim[:, 2], lim[:, 3], lim[:, 4]
    fenced = np.isfinite(p_min) & np.isfinite(p_max)
    width = np.where(fenced, p_max - p_min, 1.0)
    lo = np.where(fenced, p_min - 0.05 * width, -100.0)
    hi = np.where(fenced, p_max + 0.05 * width, 100.0)
    p0 = rng.uniform(lo, hi)
    # velocity / acceleration: 85 % inside the box, 15 % up to 10 % outside it
    outside = rng.random(n) < 0.15
    v0 = np.where(outside, rng.choice([-1.0, 1.0], size=n) * rng.uniform(1.0, 1.1, size=n) * v_max,
                  rng.uniform(-v_max, v_max))
    outside = rng.random(n) < 0.15
    span = a_max - a_min
    a_out = np.where(rng.random(n) < 0.5, a_min - rng.uniform(0.0, 0.1, size=n) * span,
                     a_max + rng.uniform(0.0, 0.1, size=n) * span)
    a0 = np.where(outside, a_out, rng.uniform(a_min, a_max))
    if near:
        target = p0 + rng.normal(0.0, 0.5, size=n)
    else:
        target = p0 + rng.choice([-1.0, 1.0], size=n) * np.exp(rng.uniform(np.log(5.0), np.log(200.0), size=n))
    return np.column_stack([p0, v0, a0]), target, lim, lid


def flight_problems(kind: str, count: int, seed: int = 0):
    """Exactly `count` axis problems from flights of `kind`: variant 0, 1, 2, ... are flown
    in turn (the last one only as long as needed) and their steps taken in order.
    Returns (states, targets, limits, axis, flight_no, step, list of flight metadata)."""
    parts, metas = [], []
    got, variant = 0, 0
    dt = flights.flight_instance().dt
    while got < count:
        spec = flights.flight_spec(kind, variant, seed)
        need_steps = -(-(count - got) // 3)
        rec = flights.record_flight(spec, duration=min(spec.duration, need_steps * dt))
        st, tg, lim, ax, step = rec.axis_problems()
        take = min(len(tg), count - got)
        parts.append((st[:take], tg[:take], lim[:take], ax[:take],
                      np.full(take, len(metas)), step[:take]))
        metas.append(rec.meta())
        got += take
        variant += 1
    cat = [np.concatenate([p[i] for p in parts]) for i in range(6)]
    return (*cat, metas)


def generate(n_problems: int = 100_000, seed: int = 0) -> ProblemSet:
    """Draw exactly n_problems problems (deterministic in seed)."""
    if n_problems < 1:
        raise ValueError(f"n_problems must be >= 1, got {n_problems}")
    table = limit_table()
    lim_rows = np.array([l.as_tuple() for l in table])

    n_flight = int(round(FLIGHT_FRACTION * n_problems))
    states, targets, limits, lids, sources, axes, fl_idx, steps = [], [], [], [], [], [], [], []
    metas_all: list = []
    for k, kind in enumerate(flights.FLIGHT_KINDS):
        count = n_flight // N_FLIGHT_SOURCES + (1 if k < n_flight % N_FLIGHT_SOURCES else 0)
        if count == 0:
            continue
        st, tg, lim, ax, fno, step, metas = flight_problems(kind, count, seed)
        states.append(st)
        targets.append(tg)
        limits.append(lim)
        lids.append(np.full(count, -1))
        axes.append(ax)
        sources.append(np.full(count, SOURCE_FLIGHT_LINE + k))
        fl_idx.append(fno + len(metas_all))
        steps.append(step)
        metas_all.extend(metas)
    rng = np.random.default_rng(seed)
    n_rand = n_problems - n_flight
    n_near = n_rand // 2
    for near, count in ((True, n_near), (False, n_rand - n_near)):
        if count == 0:
            continue
        st, tg, lim, lid = _random_block(count, near, rng, table)
        states.append(st)
        targets.append(tg)
        limits.append(lim_rows[lid])
        lids.append(lid)
        axes.append(lid % 3)
        sources.append(np.full(count, SOURCE_RANDOM_NEAR if near else SOURCE_RANDOM_FAR))
        fl_idx.append(np.full(count, -1))
        steps.append(np.full(count, -1))
    return ProblemSet(
        state=np.ascontiguousarray(np.concatenate(states), dtype=np.float64),
        target=np.ascontiguousarray(np.concatenate(targets), dtype=np.float64),
        limits=np.ascontiguousarray(np.concatenate(limits), dtype=np.float64),
        limit_id=np.concatenate(lids).astype(np.int64),
        limit_table=table,
        source=np.concatenate(sources).astype(np.uint8),
        axis=np.concatenate(axes).astype(np.uint8),
        seed=seed,
        flight=np.concatenate(fl_idx).astype(np.int64),
        step=np.concatenate(steps).astype(np.int64),
        flights=tuple(metas_all),
    )


__all__ = ["AXIS_NAMES", "FLIGHT_FRACTION", "N_FLIGHT_SOURCES", "ProblemSet", "SOURCE_NAMES",
           "flight_problems", "generate", "limit_table"]
