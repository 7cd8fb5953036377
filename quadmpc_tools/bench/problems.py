"""The seeded per-axis problem set that `quadmpc.bench` times every solver on, and the
recorded closed-loop flights it is drawn from.

A *problem* is one call of the per-axis MPC: a state (p0, v0, a0), a target position and an
``AxisLimits`` box. Two sources, both deterministic for a given ``seed``:

(a) **Closed-loop flights** (``SOURCE_FLIGHT_*``, 60 %): the axis problems the C flight step
    actually solved while flying the simulated quadrotor (``firmware_sim.closed_loop.fly``,
    vehicle ``quadmpc.cli.DEFAULT_VEHICLE()``, the flight defaults: float32, smooth cost,
    L = 5 m) on the report's three experiments (``quadmpc.cli.build_path``: line, circle of
    radius 50, sine; variant 0 is exactly ``quadmpc sim --path KIND``, 60 s with the CLI's
    sensor noise) and on seeded variants (variant >= 1, 30 s each: other headings, climbs,
    lengths, radii 20-80 m, start points off the path, mean wind and gusts, sensor noise of
    other scales and seeds). Each control step gives three problems (x, y, z), in that order:
    the *measured* state the controller saw, the virtual target point (VTP) of that step, and
    the per-axis limits of that step (see ``step_limits``).
(b) **Random states** (``SOURCE_RANDOM_*``, 40 %): states inside and slightly outside the
    limit boxes of ``Vehicle()`` (|v| up to 1.1 v_max, a up to 10 % beyond the box, positions
    beyond a geofence), with near targets (within ~1 m) and far ones (5-200 m), for the open
    vehicle limits and a geofenced variant (finite position boxes, so position rows become
    active). Unchanged from the first version of the benchmark.

How a flight is recorded: ``fly()`` has no hook for its controller, so ``record_flight``
substitutes a subclass of ``quadmpc.controller.Controller`` for the name ``Controller`` in
``firmware_sim.closed_loop`` for the duration of the call (restored afterwards). The subclass
calls the real ``step`` and keeps its inputs (p, v, a, R) and the returned ``Command``. The
recording is checked against the flight's own log (step count, VTP). Like the CLI, the
benchmark is a composition root: this module imports ``firmware_sim`` lazily, inside the
functions that fly, so ``quadmpc`` itself never depends on the simulator.

Per-axis limits of a flight step: the C flight step does not fly the vehicle boxes as they
are. It scales each axis' v_max by the direction to the VTP (``step_limits`` in
generated/qmpc_<tag>_flight.c): with d = VTP - p, v_max_k = cruise_speed * |d_k| / |d|,
at least speed_floor * v_max_k and at most v_max_k (cruise_speed = vehicle.v_max_xy, floor
0.1; unchanged boxes if |d| < 1e-6). ``step_limits`` below reproduces that from the recorded
position and VTP, in the flight's precision (float32 arithmetic for the float32 flight, the
same operation order, no FMA), so the recorded limits are the values the flight's solver
used. ``tests/test_bench.py`` checks this: re-solving recorded problems with the flight's
instance gives the flight's plans bit for bit.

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

import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .limits import AxisLimits
from .vehicle import Vehicle

MAGIC = b"QMPCPRB1"
RECORD_FIELDS = ("p0", "v0", "a0", "target", "p_min", "p_max", "v_max", "a_min", "a_max", "j_max")
N_FIELDS = len(RECORD_FIELDS)
HEADER = struct.Struct("<8sII")

SOURCE_NAMES = ("flight_line", "flight_circle", "flight_sine", "random_near", "random_far")
SOURCE_FLIGHT_LINE, SOURCE_FLIGHT_CIRCLE, SOURCE_FLIGHT_SINE, SOURCE_RANDOM_NEAR, \
    SOURCE_RANDOM_FAR = range(len(SOURCE_NAMES))
N_FLIGHT_SOURCES = 3
AXIS_NAMES = ("x", "y", "z")

#: path kinds of the problem set's flights (the report's three experiments), and the kinds
#: the flight-step timing uses (the C guidance's four path types)
FLIGHT_KINDS = ("line", "circle", "sine")
FLIGHT_STEP_KINDS = ("line", "circle", "sine", "polyline")
_KIND_INDEX = {k: i for i, k in enumerate(FLIGHT_STEP_KINDS)}

#: fraction of the set drawn from closed-loop flights (the rest is random)
FLIGHT_FRACTION = 0.6
DT = 0.08
REPORT_RADIUS = 50.0
ALTITUDE = 2.0
LOOKAHEAD = 5.0
REPORT_DURATION = 60.0          # s, variant 0 (= quadmpc sim's default duration)
VARIANT_DURATION = 30.0         # s, variants >= 1
#: the sensor noise `quadmpc sim` flies with (pos m, vel m/s, acc m/s^2)
NOISE_NOMINAL = (0.01, 0.02, 0.05)
#: the polyline used for the flight-step timing (the CLI builds polylines from a CSV file)
POLYLINE_POINTS = ((0.0, 0.0, 2.0), (30.0, 0.0, 2.0), (30.0, 25.0, 6.0), (60.0, 25.0, 6.0),
                   (60.0, -10.0, 3.0), (20.0, -30.0, 3.0), (0.0, -10.0, 2.0))
#: geofence of the "boxed" vehicle used in part of the random problems
GEOFENCE_MIN = (-60.0, -60.0, 0.5)
GEOFENCE_MAX = (60.0, 60.0, 30.0)


def flight_vehicle() -> Vehicle:
    """The vehicle of the recorded flights (the simulation's default airframe)."""
    from .cli import DEFAULT_VEHICLE

    return DEFAULT_VEHICLE()


# ============================================================================ flights
@dataclass(frozen=True)
class FlightSpec:
    """One closed-loop experiment: path, start, disturbances, duration."""

    kind: str                  # line | circle | sine | polyline
    variant: int               # 0 = the report's experiment (quadmpc sim defaults)
    seed: int
    path: object               # quadmpc.paths.Path
    start: tuple
    duration: float
    wind: dict | None          # firmware_sim.quadrotor.Wind fields, or None
    noise: dict | None         # firmware_sim.quadrotor.SensorNoise fields, or None
    description: dict = field(default_factory=dict)


def flight_spec(kind: str, variant: int, seed: int = 0) -> FlightSpec:
    """The flight `variant` of path `kind` (deterministic in seed)."""
    from . import paths
    from .cli import build_path

    if kind not in _KIND_INDEX:
        raise ValueError(f"kind must be one of {FLIGHT_STEP_KINDS}, got {kind!r}")
    if variant == 0:
        if kind == "polyline":
            path = paths.Polyline(POLYLINE_POINTS)
            start = tuple(np.asarray(POLYLINE_POINTS[0]) + np.array([0.0, 2.0, 0.0]))
        else:
            path, start = build_path(kind, REPORT_RADIUS, None, ALTITUDE)
        noise = dict(zip(("pos_std", "vel_std", "acc_std"), NOISE_NOMINAL), seed=seed)
        return FlightSpec(kind, 0, seed, path, tuple(map(float, start)), REPORT_DURATION, None,
                          noise, {"report_experiment": True})
    rng = np.random.default_rng([seed, _KIND_INDEX[kind], variant])
    alt = float(rng.uniform(2.0, 20.0))
    hdg = float(rng.uniform(-math.pi, math.pi))
    horiz = np.array([math.cos(hdg), math.sin(hdg), 0.0])
    desc: dict = {"altitude_m": alt}
    if kind == "line":
        climb = 0.0 if rng.random() < 0.5 else float(rng.uniform(-0.25, 0.25))
        length = float(rng.uniform(60.0, 200.0))
        direction = horiz + np.array([0.0, 0.0, climb])
        path = paths.Line((0.0, 0.0, alt), direction, length)
        anchor = np.array([0.0, 0.0, alt])
        desc.update(heading_rad=hdg, climb=climb, length_m=length)
    elif kind == "circle":
        radius = float(rng.choice([20.0, 35.0, 50.0, 80.0]))
        clockwise = bool(rng.random() < 0.5)
        path = paths.Circle((0.0, 0.0, alt), radius, clockwise=clockwise)
        phi = float(rng.uniform(-math.pi, math.pi))
        anchor = np.array([radius * math.cos(phi), radius * math.sin(phi), alt])
        desc.update(radius_m=radius, clockwise=clockwise)
    elif kind == "sine":
        amp = float(rng.uniform(3.0, 15.0)) * float(rng.choice([-1.0, 1.0]))
        wavelength = float(rng.uniform(40.0, 120.0))
        length = float(rng.uniform(120.0, 300.0))
        path = paths.Sine((0.0, 0.0, alt), horiz, amp, wavelength, length)
        anchor = np.array([0.0, 0.0, alt])
        desc.update(heading_rad=hdg, amplitude_m=amp, wavelength_m=wavelength, length_m=length)
    else:
        pts = np.asarray(POLYLINE_POINTS) + rng.normal(0.0, 3.0, size=(len(POLYLINE_POINTS), 3))
        pts[:, 2] = np.maximum(pts[:, 2], 1.0) + alt
        path = paths.Polyline(pts)
        anchor = pts[0]
    offset = np.array([rng.uniform(-12.0, 12.0), rng.uniform(-12.0, 12.0), rng.uniform(-3.0, 3.0)])
    start = tuple(float(x) for x in anchor + offset)
    wind = None
    if rng.random() < 0.5:
        speed, wh = float(rng.uniform(0.0, 3.0)), float(rng.uniform(-math.pi, math.pi))
        wind = {"mean": (speed * math.cos(wh), speed * math.sin(wh), 0.0),
                "gust_std": float(rng.uniform(0.3, 1.5)), "gust_tau": 2.0,
                "seed": int(rng.integers(0, 2**31))}
    noise = None
    if rng.random() < 0.75:
        scale = float(rng.uniform(0.5, 2.0))
        noise = dict(zip(("pos_std", "vel_std", "acc_std"), (scale * x for x in NOISE_NOMINAL)),
                     seed=int(rng.integers(0, 2**31)))
        desc["noise_scale"] = scale
    return FlightSpec(kind, int(variant), seed, path, start, VARIANT_DURATION, wind, noise, desc)


@dataclass(frozen=True)
class FlightRecord:
    """What the flight step saw and returned at every control step of one flight.

    p, v, a: (S, 3) measured state (float64, as passed to Controller.step); R: (S, 3, 3);
    vtp: (S, 3); axis_jerk: (S, 3, N) the three axis plans; config: the flight-step config
    (qmpc_<tag>_flight_config_t fields, float64)."""

    spec: FlightSpec
    precision: str
    cost: str
    initial_position: tuple
    config: dict
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray
    vtp: np.ndarray
    thrust: np.ndarray
    body_rates: np.ndarray
    jerk: np.ndarray
    status: np.ndarray
    guidance_mode: np.ndarray
    axis_status: np.ndarray
    axis_iterations: np.ndarray
    axis_jerk: np.ndarray
    summary: dict

    @property
    def steps(self) -> int:
        return int(self.p.shape[0])

    def axis_limits(self) -> np.ndarray:
        """(S, 3, 6) per-axis limits of every step (see ``step_limits``)."""
        return step_limits(self.config, self.p, self.vtp, self.precision)

    def axis_problems(self):
        """(states (3S, 3), targets (3S,), limits (3S, 6), axis (3S,), step (3S,)): step-major,
        x, y, z per step."""
        s = self.steps
        states = np.stack([self.p, self.v, self.a], axis=2).reshape(3 * s, 3)
        return (states, self.vtp.reshape(3 * s), self.axis_limits().reshape(3 * s, 6),
                np.tile(np.arange(3), s), np.repeat(np.arange(s), 3))


def step_limits(config: dict, p: np.ndarray, vtp: np.ndarray, precision: str) -> np.ndarray:
    """The per-axis limits qmpc_<tag>_flight_step uses (step_limits() in the generated
    qmpc_<tag>_flight.c), reproduced in that instance's arithmetic. (S, 3, 6) float64."""
    dt = np.float32 if precision == "float32" else np.float64
    box = np.asarray(config["axis_limits"], dtype=dt)                 # (3, 6)
    cruise, floor = dt(config["cruise_speed"]), dt(config["speed_floor"])
    pos, tgt = np.asarray(p).astype(dt), np.asarray(vtp).astype(dt)
    d = tgt - pos
    n2 = d[:, 0] * d[:, 0]
    n2 = n2 + d[:, 1] * d[:, 1]
    n2 = n2 + d[:, 2] * d[:, 2]
    n = np.sqrt(n2)
    lim = np.broadcast_to(box, (p.shape[0], 3, 6)).copy()
    vmax = box[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = cruise * np.abs(d) / n[:, None]
    floor_v = floor * vmax
    v = np.where(v < floor_v, floor_v, v)
    v = np.where(v > vmax, vmax, v)
    scale = (cruise > 0) & ~(n < dt(1e-6))
    lim[:, :, 2] = np.where(scale[:, None], v, vmax)
    return lim.astype(np.float64)


def _recording_controller(log: dict):
    from .controller import Controller

    class RecordingController(Controller):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            log["controller"] = self
            log["init"] = (args, kwargs)
            log["initial_position"] = tuple(float(x) for x in kwargs.get("initial_position",
                                                                         (0.0, 0.0, 0.0)))

        def step(self, p, v, a, R, *args, **kwargs):
            cmd = super().step(p, v, a, R, *args, **kwargs)
            log["steps"].append((np.array(p, dtype=float), np.array(v, dtype=float),
                                 np.array(a, dtype=float), np.array(R, dtype=float), cmd))
            return cmd

    return RecordingController


def record_flight(spec: FlightSpec, duration: float | None = None, precision: str = "float32",
                  cost: str = "smooth") -> FlightRecord:
    """Fly `spec` with ``firmware_sim.closed_loop.fly`` (DEFAULT_VEHICLE, L = 5 m) and record
    every flight-step call. `duration` overrides spec.duration (a shorter flight is a prefix
    of the longer one: the plant, wind and noise are deterministic)."""
    from firmware_sim import closed_loop
    from firmware_sim.quadrotor import SensorNoise, Wind

    vehicle = flight_vehicle()
    log: dict = {"steps": []}
    original = closed_loop.Controller
    closed_loop.Controller = _recording_controller(log)
    try:
        flight = closed_loop.fly(spec.path, vehicle, spec.start, L=LOOKAHEAD,
                                 duration=spec.duration if duration is None else duration,
                                 precision=precision, cost=cost,
                                 wind=Wind(**spec.wind) if spec.wind else None,
                                 noise=SensorNoise(**spec.noise) if spec.noise else None)
    finally:
        closed_loop.Controller = original
    steps = log["steps"]
    rows = flight.rows
    vtp = np.array([[float(x) for x in s[4].target] for s in steps]).reshape(-1, 3)
    col = closed_loop.COLUMNS.index("vtp_x")
    if len(steps) != rows.shape[0] or not np.array_equal(vtp, rows[:, col:col + 3]):
        raise RuntimeError("recording the flight-step calls failed: the recorded steps do not "
                           "match the flight log (did closed_loop.fly stop using Controller?)")
    # every field of the C config struct, in float64: read from a float64 twin of the flight's
    # controller (same arguments), so the values are exact; cast to float they are what the
    # float32 flight step saw
    from .controller import Controller

    args, kwargs = log["init"]
    cfg = Controller(*args, **{**kwargs, "precision": "float64"})._cfg
    config = {name: float(getattr(cfg, name)) for name in dir(cfg) if name != "axis"}
    config["axis_limits"] = [[float(getattr(cfg.axis[k], f)) for f in
                              ("p_min", "p_max", "v_max", "a_min", "a_max", "j_max")]
                             for k in range(3)]
    cmds = [s[4] for s in steps]
    arr = lambda i: np.array([s[i] for s in steps], dtype=float)  # noqa: E731
    return FlightRecord(
        spec=spec, precision=precision, cost=cost, initial_position=log["initial_position"],
        config=config, p=arr(0), v=arr(1), a=arr(2), R=arr(3).reshape(-1, 3, 3), vtp=vtp,
        thrust=np.array([c.thrust for c in cmds]),
        body_rates=np.array([c.body_rates for c in cmds]).reshape(-1, 3),
        jerk=np.array([c.jerk for c in cmds]).reshape(-1, 3),
        status=np.array([int(c.status) for c in cmds], dtype=int),
        guidance_mode=np.array([c.guidance_mode for c in cmds], dtype=int),
        axis_status=np.array([[int(x.status) for x in c.axes] for c in cmds], dtype=int).reshape(-1, 3),
        axis_iterations=np.array([[x.iterations for x in c.axes] for c in cmds], dtype=int).reshape(-1, 3),
        axis_jerk=np.array([[x.jerk for x in c.axes] for c in cmds]).reshape(len(cmds), 3, -1),
        summary=dict(flight.summary))


def _flight_meta(rec: FlightRecord) -> dict:
    s = rec.spec
    return {"kind": s.kind, "variant": s.variant, "seed": s.seed, "start": list(s.start),
            "steps": rec.steps, "duration_s": rec.steps * DT, "wind": s.wind, "noise": s.noise,
            **s.description,
            "status_counts": rec.summary.get("solver_status_counts"),
            "cross_track_rms_m": rec.summary.get("cross_track_rms_m")}


# ============================================================================ problem set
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
        """(M, 10) float64 in the binary file's field order."""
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


def limit_table() -> tuple[AxisLimits, ...]:
    """Boxes of the random part: ids 0-2 open Vehicle() x, y, z; 3-5 geofenced x, y, z."""
    open_ = Vehicle().axis_limits()
    fenced = Vehicle(p_min=GEOFENCE_MIN, p_max=GEOFENCE_MAX).axis_limits()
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
    while got < count:
        spec = flight_spec(kind, variant, seed)
        need_steps = -(-(count - got) // 3)
        rec = record_flight(spec, duration=min(spec.duration, need_steps * DT))
        st, tg, lim, ax, step = rec.axis_problems()
        take = min(len(tg), count - got)
        parts.append((st[:take], tg[:take], lim[:take], ax[:take],
                      np.full(take, len(metas)), step[:take]))
        metas.append(_flight_meta(rec))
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
    flights: list = []
    for k, kind in enumerate(FLIGHT_KINDS):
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
        fl_idx.append(fno + len(flights))
        steps.append(step)
        flights.extend(metas)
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
        flights=tuple(flights),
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


__all__ = ["ProblemSet", "FlightSpec", "FlightRecord", "generate", "flight_spec", "record_flight",
           "flight_problems", "step_limits", "limit_table", "write_binary", "read_binary", "MAGIC",
           "RECORD_FIELDS", "SOURCE_NAMES", "AXIS_NAMES", "FLIGHT_KINDS", "FLIGHT_STEP_KINDS"]
