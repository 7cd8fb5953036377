"""Closed-loop flights the benchmark records: their specifications (the report's experiments
and seeded variants) and the recording of every flight-step call.

A flight is flown by ``firmware_sim.closed_loop.fly`` with the flight defaults (the smooth
cost in float32, ``scenarios.report_vehicle()``, L = 5 m) at the instance's control period.
``fly``'s ``on_step`` hook sees every control step; ``record_flight`` keeps the inputs the
controller got (p, v, a, R) and the ``Command`` it returned, including ``Command.limits``:
the per-axis boxes the C flight step actually solved with (it scales each axis' v_max by the
direction to the VTP), so the recorded axis problems are exactly the flight's.

Variant 0 of a kind is the report's experiment, as ``quadmpc sim --path KIND`` flies it
(``scenarios.report_path``, 60 s, the simulator's estimate noise); variants >= 1 (30 s) have
other headings, climbs, lengths, radii 20-80 m, start points off the path, mean wind and
gusts, and estimate noise of other scales and seeds. The polyline (used by the flight-step
timing only) is a fixed 7-waypoint 3-D path.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from quadmpc import Controller, Instance, packaged, paths
from quadmpc.vehicle import Vehicle

from .instances import FLIGHT_COST, FLIGHT_PRECISION

#: path kinds of the problem set's flights (the report's three experiments), and the kinds
#: the flight-step timing uses (the C guidance's four path types)
FLIGHT_KINDS = ("line", "circle", "sine")
FLIGHT_STEP_KINDS = ("line", "circle", "sine", "polyline")
_KIND_INDEX = {k: i for i, k in enumerate(FLIGHT_STEP_KINDS)}

LOOKAHEAD = 5.0                 # m, the NLGL sphere radius the flights use
REPORT_DURATION = 60.0          # s, variant 0 (= quadmpc sim's default duration)
VARIANT_DURATION = 30.0         # s, variants >= 1
#: the polyline used for the flight-step timing (the CLI builds polylines from a CSV file)
POLYLINE_POINTS = ((0.0, 0.0, 2.0), (30.0, 0.0, 2.0), (30.0, 25.0, 6.0), (60.0, 25.0, 6.0),
                   (60.0, -10.0, 3.0), (20.0, -30.0, 3.0), (0.0, -10.0, 2.0))
LIMIT_FIELDS = ("p_min", "p_max", "v_max", "a_min", "a_max", "j_max")


def flight_vehicle() -> Vehicle:
    """The vehicle of the recorded flights (the simulation's default airframe)."""
    from firmware_sim import scenarios

    return scenarios.report_vehicle()


def flight_instance(cost: str = FLIGHT_COST) -> Instance:
    return packaged(cost)


# ============================================================================ specs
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


def _noise(seed: int, scale: float = 1.0) -> dict:
    from firmware_sim import scenarios

    return dataclasses.asdict(scenarios.estimate_noise(seed, scale))


def flight_spec(kind: str, variant: int, seed: int = 0) -> FlightSpec:
    """The flight `variant` of path `kind` (deterministic in seed)."""
    from firmware_sim import scenarios

    if kind not in _KIND_INDEX:
        raise ValueError(f"kind must be one of {FLIGHT_STEP_KINDS}, got {kind!r}")
    if variant == 0:
        if kind == "polyline":
            path = paths.Polyline(POLYLINE_POINTS)
            start = scenarios.waypoint_start(path)
        else:
            path, start = scenarios.report_path(kind)
        return FlightSpec(kind, 0, seed, path, tuple(map(float, start)), REPORT_DURATION, None,
                          _noise(seed), {"report_experiment": True})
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
        noise = _noise(int(rng.integers(0, 2**31)), scale)
        desc["noise_scale"] = scale
    return FlightSpec(kind, int(variant), seed, path, start, VARIANT_DURATION, wind, noise, desc)


# ============================================================================ records
@dataclass(frozen=True)
class FlightRecord:
    """What the flight step saw and returned at every control step of one flight.

    p, v, a: (S, 3) measured state (float64, as passed to Controller.step); R: (S, 3, 3);
    vtp: (S, 3); initial: (S, 3, 3) and axis_target: (S, 3) the problem each axis solved
    (the plan's (p0, v0, a0) and the shaped target, ``Command.initial`` / ``axis_target``);
    limits: (S, 3, 6) its box (``Command.limits``); axis_jerk: (S, 3, N) the three axis plans; config: the flight-step
    config (qmpc_<p>_flight_config_t fields, float64); controller: the Controller keywords
    the flight used (replays build the same controller)."""

    spec: FlightSpec
    precision: str
    cost: str
    dt: float
    controller: dict
    config: dict
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    R: np.ndarray
    vtp: np.ndarray
    initial: np.ndarray
    axis_target: np.ndarray
    limits: np.ndarray
    thrust: np.ndarray
    body_rates: np.ndarray
    jerk: np.ndarray
    status: np.ndarray
    error: np.ndarray
    health: np.ndarray
    guidance_mode: np.ndarray
    axis_status: np.ndarray
    axis_iterations: np.ndarray
    axis_jerk: np.ndarray
    summary: dict

    @property
    def steps(self) -> int:
        return int(self.p.shape[0])

    @property
    def initial_position(self) -> tuple:
        return self.controller["initial_position"]

    def axis_problems(self):
        """(states (3S, 3), targets (3S,), limits (3S, 6), axis (3S,), step (3S,)): step-major,
        x, y, z per step."""
        s = self.steps
        return (self.initial.reshape(3 * s, 3), self.axis_target.reshape(3 * s),
                self.limits.reshape(3 * s, 6),
                np.tile(np.arange(3), s), np.repeat(np.arange(s), 3))

    def meta(self) -> dict:
        """JSON metadata of the flight (bench.json)."""
        s = self.spec
        return {"kind": s.kind, "variant": s.variant, "seed": s.seed, "start": list(s.start),
                "steps": self.steps, "duration_s": self.steps * self.dt, "wind": s.wind,
                "noise": s.noise, **s.description,
                "status_counts": self.summary.get("solver_status_counts"),
                "cross_track_rms_m": self.summary.get("cross_track_rms_m")}


def config_values(controller: Controller) -> dict:
    """Every field of the controller's C flight config as float64 (axis boxes as a 3 x 6 list)."""
    cfg = controller.c_structs()["config"]
    config = {name: float(getattr(cfg, name)) for name in dir(cfg) if name != "axis"}
    config["axis_limits"] = [[float(getattr(cfg.axis[k], f)) for f in LIMIT_FIELDS]
                             for k in range(3)]
    return config


def record_flight(spec: FlightSpec, duration: float | None = None,
                  precision: str = FLIGHT_PRECISION, cost: str = FLIGHT_COST,
                  instance: Instance | None = None) -> FlightRecord:
    """Fly `spec` with ``firmware_sim.closed_loop.fly`` and record every flight-step call.
    `duration` overrides spec.duration (a shorter flight is a prefix of the longer one: the
    plant, wind and noise are deterministic)."""
    from firmware_sim import closed_loop, scenarios
    from firmware_sim.quadrotor import Quadrotor, SensorNoise, Wind

    instance = instance or flight_instance(cost)
    vehicle = flight_vehicle()
    options = {"L": LOOKAHEAD, "initial_position": tuple(map(float, spec.start))}
    ctrl = Controller(vehicle, spec.path, precision=precision, instance=instance, **options)
    plant = Quadrotor(scenarios.plant_params(vehicle), p0=spec.start,
                      wind=Wind(**spec.wind) if spec.wind else None,
                      noise=SensorNoise(**spec.noise) if spec.noise else None)
    steps: list = []
    record = lambda info: steps.append((*(np.array(x, dtype=float) for x in info.measured),  # noqa: E731
                                        info.command))
    flight = closed_loop.fly(ctrl, plant, spec.duration if duration is None else duration,
                             on_step=record)
    cmds = [s[4] for s in steps]
    vtp = np.array([c.target for c in cmds], dtype=float).reshape(-1, 3)
    col = closed_loop.COLUMNS.index("vtp_x")
    if len(steps) != flight.rows.shape[0] or not np.array_equal(vtp, flight.rows[:, col:col + 3]):
        raise RuntimeError("recording the flight-step calls failed: the recorded steps do not "
                           "match the flight log")
    # the C config the flight's step saw (its limits derived in its own precision), exact in
    # float64; the float64 timing runs use the same values
    config = config_values(ctrl)
    options.update({k: config[k] for k in ("attitude_gain", "cruise_speed", "speed_floor",
                                           "rate_lead")})
    arr = lambda i: np.array([s[i] for s in steps], dtype=float)  # noqa: E731
    return FlightRecord(
        spec=spec, precision=precision, cost=instance.cost, dt=float(ctrl.dt),
        controller=options, config=config,
        p=arr(0), v=arr(1), a=arr(2), R=arr(3).reshape(-1, 3, 3), vtp=vtp,
        initial=np.array([c.initial for c in cmds], dtype=float).reshape(-1, 3, 3),
        axis_target=np.array([c.axis_target for c in cmds], dtype=float).reshape(-1, 3),
        limits=np.array([c.limits for c in cmds], dtype=float).reshape(-1, 3, 6),
        thrust=np.array([c.thrust for c in cmds], dtype=float),
        body_rates=np.array([c.body_rates for c in cmds], dtype=float).reshape(-1, 3),
        jerk=np.array([c.jerk for c in cmds], dtype=float).reshape(-1, 3),
        status=np.array([int(c.status) for c in cmds], dtype=int),
        error=np.array([int(c.error) for c in cmds], dtype=int),
        health=np.array([int(c.health) for c in cmds], dtype=int),
        guidance_mode=np.array([int(c.guidance_mode) for c in cmds], dtype=int),
        axis_status=np.array([[int(x.status) for x in c.axes] for c in cmds], dtype=int).reshape(-1, 3),
        axis_iterations=np.array([[x.iterations for x in c.axes] for c in cmds], dtype=int).reshape(-1, 3),
        axis_jerk=np.array([[x.jerk for x in c.axes] for c in cmds],
                           dtype=float).reshape(len(cmds), 3, -1),
        summary=dict(flight.summary))


def flight_step_dataset(seed: int, variants=(0, 1, 2)) -> list[FlightRecord]:
    """Recorded flights of every path kind for the flight-step timing: the report experiment
    (variant 0) and further variants (wind, noise, starts)."""
    return [record_flight(flight_spec(kind, v, seed)) for kind in FLIGHT_STEP_KINDS
            for v in variants]


def replay_controller(rec: FlightRecord, precision: str, instance: Instance | None = None) -> Controller:
    """A fresh Controller configured as the recorded flight's, in `precision`."""
    return Controller(flight_vehicle(), rec.spec.path, precision=precision,
                      instance=instance or flight_instance(rec.cost), **rec.controller)
