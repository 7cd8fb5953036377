"""The seeded per-axis problem set that `quadmpc.bench` times every solver on.

A *problem* is one call of the per-axis MPC: a state (p0, v0, a0), a target position and an
``AxisLimits`` box. Two sources, both deterministic for a given ``seed``:

(a) **Closed-loop flights** (``SOURCE_FLIGHT_*``): the float64 ``AxisMPC`` flies the exact
    ZOH triple integrator (jerk[0] held for dt) on each axis, chasing a point that moves along
    one of the report's paths (straight line, sinusoid, circle of radius 50) at a few m/s;
    the target is that point a lookahead distance further along the path. Vehicles start off
    the path (the report's "starting points outside the path"), and some lines climb, so the
    z axis sees non-trivial problems. Limits come from ``Vehicle().axis_limits()``.
    Every visited (state, target, limits) is recorded.
(b) **Random states** (``SOURCE_RANDOM_*``): states inside and slightly outside the limit
    boxes (|v| up to 1.1 v_max, a up to 10 % beyond the box, positions beyond a geofence),
    with near targets (within ~1 m) and far ones (5-200 m), for the open vehicle limits and a
    geofenced variant (finite position boxes, so position rows become active).

Binary file format (``write_binary`` / ``read_binary``, read by firmware_sim/c/bench_axis.c),
little-endian throughout:

    offset  size  field
    0       8     magic  b"QMPCPRB1"
    8       4     uint32 count M
    12      4     uint32 fields per record F (= 10)
    16      8*F*M float64 records, row-major, one per problem:
                  p0, v0, a0, target, p_min, p_max, v_max, a_min, a_max, j_max

Unbounded position limits are stored as IEEE +-inf. The float32 harness casts each field.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .axis import AxisMPC
from .limits import AxisLimits
from .vehicle import Vehicle

MAGIC = b"QMPCPRB1"
RECORD_FIELDS = ("p0", "v0", "a0", "target", "p_min", "p_max", "v_max", "a_min", "a_max", "j_max")
N_FIELDS = len(RECORD_FIELDS)
HEADER = struct.Struct("<8sII")

SOURCE_NAMES = ("flight_line", "flight_sinusoid", "flight_circle", "random_near", "random_far")
SOURCE_FLIGHT_LINE, SOURCE_FLIGHT_SINUSOID, SOURCE_FLIGHT_CIRCLE, SOURCE_RANDOM_NEAR, \
    SOURCE_RANDOM_FAR = range(len(SOURCE_NAMES))
AXIS_NAMES = ("x", "y", "z")

#: fraction of the set drawn from closed-loop flights (the rest is random)
FLIGHT_FRACTION = 0.6
#: steps per flight (dt = 0.08 s -> 20 s of flight)
FLIGHT_STEPS = 250
CIRCLE_RADIUS = 50.0
#: geofence of the "boxed" vehicle used in part of the random problems
GEOFENCE_MIN = (-60.0, -60.0, 0.5)
GEOFENCE_MAX = (60.0, 60.0, 30.0)


@dataclass(frozen=True)
class ProblemSet:
    """M per-axis problems. ``limits[i]`` = (p_min, p_max, v_max, a_min, a_max, j_max);
    ``limit_id[i]`` indexes ``limit_table`` (few distinct boxes, so batches can share them)."""

    state: np.ndarray          # (M, 3) float64: p0, v0, a0
    target: np.ndarray         # (M,)   float64
    limits: np.ndarray         # (M, 6) float64
    limit_id: np.ndarray       # (M,)   int
    limit_table: tuple[AxisLimits, ...]
    source: np.ndarray         # (M,)   uint8 index into SOURCE_NAMES
    axis: np.ndarray           # (M,)   uint8 index into AXIS_NAMES
    seed: int

    def __len__(self) -> int:
        return int(self.target.shape[0])

    def records(self) -> np.ndarray:
        """(M, 10) float64 in the binary file's field order."""
        return np.ascontiguousarray(np.column_stack([self.state, self.target, self.limits]))

    def subset(self, idx) -> "ProblemSet":
        idx = np.asarray(idx)
        return ProblemSet(self.state[idx], self.target[idx], self.limits[idx], self.limit_id[idx],
                          self.limit_table, self.source[idx], self.axis[idx], self.seed)

    def groups(self):
        """Yield (AxisLimits, indices) for each distinct limit box present."""
        for lid, lim in enumerate(self.limit_table):
            idx = np.flatnonzero(self.limit_id == lid)
            if idx.size:
                yield lim, idx

    def source_counts(self) -> dict[str, int]:
        counts = np.bincount(self.source, minlength=len(SOURCE_NAMES))
        return {name: int(c) for name, c in zip(SOURCE_NAMES, counts)}


def limit_table() -> tuple[AxisLimits, ...]:
    """Distinct limit boxes: ids 0-2 open vehicle x, y, z; 3-5 geofenced vehicle x, y, z."""
    open_ = Vehicle().axis_limits()
    fenced = Vehicle(p_min=GEOFENCE_MIN, p_max=GEOFENCE_MAX).axis_limits()
    return tuple(open_) + tuple(fenced)


def _zoh(dt: float) -> tuple[np.ndarray, np.ndarray]:
    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt ** 3 / 6.0, dt * dt / 2.0, dt])
    return A, B


# ---------------------------------------------------------------------------- paths
def _path_points(kind: int, s: np.ndarray, prm: dict) -> np.ndarray:
    """Points (K, 3) of path `kind` at arc parameter s (K,), per-flight parameters prm."""
    c, hdg, h = prm["origin"], prm["heading"], prm["height"]
    ch, sh = np.cos(hdg), np.sin(hdg)
    if kind == SOURCE_FLIGHT_LINE:
        along, across = s, np.zeros_like(s)
        z = h + prm["climb"] * s
    elif kind == SOURCE_FLIGHT_SINUSOID:
        along = s
        across = prm["amp"] * np.sin(2.0 * np.pi * s / prm["wavelength"])
        z = np.broadcast_to(h, s.shape).astype(float)
    else:  # circle of radius 50, traversed in either direction
        ang = prm["phase"] + prm["direction"] * s / CIRCLE_RADIUS
        return np.column_stack([c[:, 0] + CIRCLE_RADIUS * np.cos(ang),
                                c[:, 1] + CIRCLE_RADIUS * np.sin(ang), h + 0.0 * s])
    x = c[:, 0] + ch * along - sh * across
    y = c[:, 1] + sh * along + ch * across
    return np.column_stack([x, y, z])


def _flights(kind: int, n_flights: int, steps: int, rng: np.random.Generator,
             mpc: AxisMPC, limits: tuple[AxisLimits, AxisLimits, AxisLimits], dt: float):
    """Fly n_flights vehicles (all three axes) in closed loop; return per-axis records."""
    k = n_flights
    prm = {
        "origin": rng.uniform(-100.0, 100.0, size=(k, 2)),
        "heading": rng.uniform(-np.pi, np.pi, size=k),
        "height": rng.uniform(2.0, 20.0, size=k),
        "climb": np.where(rng.random(k) < 0.5, 0.0, rng.uniform(-0.3, 0.3, size=k)),
        "amp": rng.uniform(5.0, 20.0, size=k),
        "wavelength": rng.uniform(40.0, 120.0, size=k),
        "phase": rng.uniform(-np.pi, np.pi, size=k),
        "direction": rng.choice([-1.0, 1.0], size=k),
    }
    speed = rng.uniform(1.0, 4.5, size=k)           # m/s along the path parameter
    lookahead = rng.uniform(1.0, 10.0, size=k)      # m
    A, B = _zoh(dt)
    start = _path_points(kind, np.zeros(k), prm)
    # start off the path; some at rest, some moving
    offset = np.column_stack([rng.uniform(-15.0, 15.0, size=(k, 2)), rng.uniform(-5.0, 5.0, size=k)])
    state = np.zeros((3, k, 3))                      # axis, flight, (p, v, a)
    state[:, :, 0] = (start + offset).T
    moving = rng.random(k) < 0.5
    state[:2, :, 1] = np.where(moving, rng.uniform(-3.0, 3.0, size=(2, k)), 0.0)
    state[2, :, 1] = np.where(moving, rng.uniform(-1.0, 1.0, size=k), 0.0)

    out_state = np.empty((3, k, steps, 3))
    out_target = np.empty((3, k, steps))
    for step in range(steps):
        s = speed * (step * dt) + lookahead
        tgt = _path_points(kind, s, prm).T           # (3, k)
        for ax in range(3):
            out_state[ax, :, step] = state[ax]
            out_target[ax, :, step] = tgt[ax]
            sol = mpc.solve_batch(state[ax], tgt[ax], limits[ax])
            j0 = sol.jerk[:, 0]
            state[ax] = state[ax] @ A.T + np.outer(j0, B)
    return out_state, out_target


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


def generate(n_problems: int = 100_000, seed: int = 0) -> ProblemSet:
    """Draw exactly n_problems problems (deterministic in seed)."""
    if n_problems < 1:
        raise ValueError(f"n_problems must be >= 1, got {n_problems}")
    rng = np.random.default_rng(seed)
    table = limit_table()
    mpc = AxisMPC("float64")
    dt = mpc.dt
    lim_open = table[:3]
    lim_rows = np.array([l.as_tuple() for l in table])

    n_flight = int(round(FLIGHT_FRACTION * n_problems))
    states, targets, lids, sources, axes = [], [], [], [], []
    if n_flight > 0:
        steps = min(FLIGHT_STEPS, max(1, n_flight // 9))
        per_kind = -(-n_flight // 3)                       # problems per path kind (ceil)
        n_fl = max(1, -(-per_kind // (3 * steps)))        # flights per kind
        got = 0
        for kind in (SOURCE_FLIGHT_LINE, SOURCE_FLIGHT_SINUSOID, SOURCE_FLIGHT_CIRCLE):
            st, tg = _flights(kind, n_fl, steps, rng, mpc, lim_open, dt)
            take = min(per_kind, n_flight - got)
            st = st.reshape(-1, 3)[:take]
            tg = tg.reshape(-1)[:take]
            ax = np.repeat(np.arange(3), n_fl * steps)[:take]
            states.append(st)
            targets.append(tg)
            lids.append(ax)                                # open limits: id == axis
            axes.append(ax)
            sources.append(np.full(take, kind))
            got += take
    n_rand = n_problems - n_flight
    n_near = n_rand // 2
    for near, count in ((True, n_near), (False, n_rand - n_near)):
        if count == 0:
            continue
        st, tg, _, lid = _random_block(count, near, rng, table)
        states.append(st)
        targets.append(tg)
        lids.append(lid)
        axes.append(lid % 3)
        sources.append(np.full(count, SOURCE_RANDOM_NEAR if near else SOURCE_RANDOM_FAR))
    lid = np.concatenate(lids).astype(np.int64)
    return ProblemSet(
        state=np.ascontiguousarray(np.concatenate(states), dtype=np.float64),
        target=np.ascontiguousarray(np.concatenate(targets), dtype=np.float64),
        limits=np.ascontiguousarray(lim_rows[lid]),
        limit_id=lid,
        limit_table=table,
        source=np.concatenate(sources).astype(np.uint8),
        axis=np.concatenate(axes).astype(np.uint8),
        seed=seed,
    )


def write_binary(path: str | Path, problems: ProblemSet) -> Path:
    """Write the set in the documented binary format (see the module docstring)."""
    path = Path(path)
    rec = problems.records().astype("<f8", copy=False)
    with open(path, "wb") as fh:
        fh.write(HEADER.pack(MAGIC, rec.shape[0], N_FIELDS))
        fh.write(rec.tobytes(order="C"))
    return path


def read_binary(path: str | Path) -> np.ndarray:
    """Read a problem file back as an (M, 10) float64 array."""
    data = Path(path).read_bytes()
    magic, m, f = HEADER.unpack_from(data, 0)
    if magic != MAGIC or f != N_FIELDS:
        raise ValueError(f"{path}: not a quadmpc problem file (magic {magic!r}, fields {f})")
    rec = np.frombuffer(data, dtype="<f8", offset=HEADER.size)
    if rec.size != m * f:
        raise ValueError(f"{path}: expected {m * f} values, found {rec.size}")
    return rec.reshape(m, f).astype(np.float64)


__all__ = ["ProblemSet", "generate", "limit_table", "write_binary", "read_binary", "MAGIC",
           "RECORD_FIELDS", "SOURCE_NAMES", "AXIS_NAMES"]
