"""What a drop is: its name, horizon, step, costs and cap, validated (no CasADi needed).

A *drop* is one self-contained directory of C (sources, public headers, build files, a model
JSON). It holds one *instance* per (cost, precision): the solver and flight step of that cost
in float32 and float64. Every C symbol starts with the drop's name, so two drops with
different names link into one program.

Symbols: drop-level ``{name}_status_t``; per precision ``{name}_{p}_path_t`` (p = f32/f64);
per instance ``{name}_{cost}_{p}_axis_solve`` — or ``{name}_{p}_axis_solve`` when the drop has
a single cost (what ``quadmpc codegen`` writes).
"""
from __future__ import annotations

import keyword
import math
import numbers
import re
from dataclasses import dataclass, field, replace

#: real type of each precision tag, in the order instances are written
PRECISIONS = {"f64": "double", "f32": "float"}
C_KEYWORDS = frozenset("""auto break case char const continue default do double else enum extern
    float for goto if inline int long register restrict return short signed sizeof static struct
    switch typedef union unsigned void volatile while _Bool _Complex _Imaginary""".split())
NAME_RE = re.compile(r"[a-z][a-z0-9_]*")
MAX_NAME = 24
#: Largest horizon: the dense solver's work arrays grow as (N + 3)^2 (stack_estimate).
MAX_HORIZON = 60
#: Stack a float32 axis solve may need (bytes): what a flight-controller task can spare.
MAX_STACK_F32 = 32 * 1024
#: Parameter vector layout shared by every generated map (documented in the C header).
PARAM_NAMES = ("p0", "v0", "a0", "target", "p_min", "p_max", "v_max", "a_min", "a_max", "j_max")
N_PARAM = len(PARAM_NAMES)


def stack_estimate(horizon: int, real_bytes: int) -> int:
    """Worst-case stack of one axis solve, bytes: the solver's work arrays (J and R are
    (N+3)^2 reals, the bounds and scans 6 x 4N reals) and frames. Calibrated on the measured
    Cortex-M4F stack of the packaged drop (N = 5): `make -C firmware figures` writes it to
    build/firmware/figures.md, section "Stack" (method: docs/firmware.md §3 "Stack")."""
    nv, m = horizon + 3, 4 * horizon
    reals = 2 * nv * nv + 6 * nv + 6 * m + 12
    return int(1.4 * (real_bytes * reals + 4 * (nv + 8) + 2 * m + 64))
#: Active-set change cap per solve, per prediction step: the cap is max(100, 20 N). The
#: dense worst-case search of docs/worst-case.md found at most 76 changes at N = 5 (15 N);
#: 3,000 random problems per (N, cost) found at most 23, 47, 103, 195 and 419 at N = 3, 5, 10,
#: 20, 40 (about 10 N; docs/codegen.md), so 20 N leaves ~30 % above the worst seen.
MAX_ITER_PER_STEP = 20
MAX_ITER = 100


def default_max_iter(horizon: int) -> int:
    return max(MAX_ITER, MAX_ITER_PER_STEP * horizon)
#: The smallest jerk weight any instance solves with (both precisions). float32 cannot resolve
#: the report's pure position cost (cond 1.6e9 in jerk; docs/numerics.md, "Numerics", item
#: 5), and with w_j = 0 the unconstrained law inverts the ZOH triple integrator, whose sampling
#: zero -(2 + sqrt 3) becomes a closed-loop pole: the loop is unstable in any precision
#: (docs/flight.md, "Configuration and defaults", the jerk floor). 1e-9 costs <= 2.6e-5 of
#: optimality.
JERK_FLOOR = 1e-9
#: jerk weight of the packaged "smooth" cost, the flight default; the report cost is for
#: analysis (docs/flight.md, "What it costs and what is not done")
SMOOTH_JERK_WEIGHT = 1e-4


@dataclass(frozen=True)
class FlightDefaults:
    """The flight step's settings that ``{instance}_flight_config_default()`` fills in (C
    field names; docs/flight.md gives each one's reason and measurement). The damping and
    feed-forward leads are not here: they are designed per cost on the linear loop these
    settings make (loop_model.design_leads)."""

    lookahead: float = 5.0          # m, NLGL sphere radius
    attitude_gain: float = 4.0      # 1/s
    cruise_share: float = 0.9       # cruise_speed / v_max_xy: the speed box stays slack
    speed_floor: float = 0.1
    speed_margin: float = 0.2
    rate_lead: float = 0.0          # s; the loop flies a 100 ms rate lag without it
    pos_blend: float = 1.0          # plan from the measured position,
    vel_blend: float = 0.5          # the mean of measured and predicted velocity,
    acc_blend: float = 0.0          # and its own acceleration (no accelerometer noise)
    disturbance_gain: float = 10.0  # 1/s, capped at 1/dt
    yaw_mode: int = 0               # YAW_HOLD
    yaw_gain: float = 2.5           # 1/s
    yaw_min_distance: float = 1.0   # m

    def for_dt(self, dt: float) -> "FlightDefaults":
        """The settings at control period dt (the estimator gain is at most 1/dt)."""
        return replace(self, disturbance_gain=min(self.disturbance_gain, 1.0 / dt))


#: The range of a nonzero weight and of a nonzero jerk floor, in both precisions. The plan
#: depends only on the ratios of the weights (the cost times a constant has the same
#: minimiser), so the window loses nothing: scale every weight by one factor to enter it. Its
#: reason is float32: the solver's constant tables grow as the square root of the weights
#: times powers of 1/dt, and --w-velocity 1e80 puts them beyond FLT_MAX (3.4e38), where they
#: would be written as inf; inside the window, the data of every horizon and dt (1e-4..10 s)
#: stay finite in float32, or the drop is refused naming its instance (emit.render).
WEIGHT_RANGE = (1e-12, 1e12)


def finite_real(name: str, value, label: str | None = None) -> float:
    """``value`` as the float it is: an int, a float or a numpy real (not a bool, not text);
    ValueError naming ``label`` (default ``name``) when it is not a finite real. Never
    OverflowError: an int beyond the float range is refused. (The codegen layer's own check:
    it may not import the runtime's argument layer.)"""
    label = label or name
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{label} must be a finite real number, got {value!r:.60}")
    try:
        x = float(value)
    except (OverflowError, ValueError, TypeError):
        raise ValueError(f"{label} must be a finite real number, got an integer beyond the "
                         "float range") from None
    if not math.isfinite(x):
        raise ValueError(f"{label} must be a finite real number, got {value!r:.60}")
    return x


def in_weight_range(label: str, x: float) -> float:
    lo, hi = WEIGHT_RANGE
    if x < 0 or (x != 0 and not lo <= x <= hi):
        raise ValueError(f"{label} must be 0 or in [{lo:g}, {hi:g}] (both precisions' range; "
                         f"the plan depends only on the weights' ratios, so scale them all "
                         f"into it), got {x:g}")
    return x


def check_weight(name: str, value) -> float:
    """One weight of the cost as the float it is, or ValueError naming it ("weight NAME"):
    finite, 0 or in WEIGHT_RANGE, and the position weight > 0."""
    x = in_weight_range(f"weight {name}", finite_real(name, value, f"weight {name}"))
    if name == "position" and x == 0:
        raise ValueError("weight position must be > 0: with a zero position weight the cost "
                         "does not depend on the target, so the plan never moves toward it "
                         "(the closed loop has no position feedback)")
    return x


@dataclass(frozen=True)
class Weights:
    """Cost sum_{i=1..N} [w_p (target - p_i)^2 + w_v v_i^2 + w_a a_i^2 + w_j j_{i-1}^2]."""

    position: float = 1.0
    velocity: float = 0.0
    acceleration: float = 0.0
    jerk: float = 0.0

    def __post_init__(self) -> None:
        for name, value in self.as_dict().items():
            object.__setattr__(self, name, check_weight(name, value))

    def as_dict(self) -> dict[str, float]:
        return {"position": self.position, "velocity": self.velocity,
                "acceleration": self.acceleration, "jerk": self.jerk}

    def floored(self, jerk_floor: float) -> "Weights":
        """The weights an instance really solves with (jerk weight at least the floor)."""
        if self.jerk < jerk_floor:
            return Weights(self.position, self.velocity, self.acceleration, jerk_floor)
        return self


def check_name(name: str) -> str:
    if not isinstance(name, str) or not NAME_RE.fullmatch(name) or len(name) > MAX_NAME \
            or name.endswith("_") or "__" in name or name in C_KEYWORDS \
            or keyword.iskeyword(name):
        raise ValueError(f"name must be a lower-case C identifier of at most {MAX_NAME} "
                         f"characters ([a-z][a-z0-9_]*, no '__', not ending in '_', not a C "
                         f"keyword), got {name!r}")
    return name


@dataclass(frozen=True)
class InstanceSpec:
    """One (cost, precision) of a drop."""

    drop: str
    cost: str | None          # None: the drop's single cost (no label in the prefix)
    precision: str            # "f32" / "f64"
    weights: Weights          # as solved (jerk floor applied)

    @property
    def real(self) -> str:
        return PRECISIONS[self.precision]

    @property
    def name(self) -> str:
        """C prefix without the trailing underscore, e.g. qmpc_smooth_f32."""
        return "_".join(p for p in (self.drop, self.cost, self.precision) if p)

    @property
    def prefix(self) -> str:
        return self.name + "_"

    @property
    def precision_prefix(self) -> str:
        return f"{self.drop}_{self.precision}_"


@dataclass(frozen=True)
class DropSpec:
    """Everything a drop is generated from (model.json records all of it)."""

    name: str = "qmpc"
    horizon: int = 5
    dt: float = 0.08
    costs: dict = field(default_factory=lambda: {"report": Weights()})
    max_iter: int | None = None       # None: default_max_iter(horizon)
    jerk_floor: float = JERK_FLOOR

    def __post_init__(self) -> None:
        check_name(self.name)
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) \
                or not 1 <= self.horizon <= MAX_HORIZON:
            raise ValueError(f"horizon must be an integer in 1..{MAX_HORIZON}, got "
                             f"{self.horizon!r}")
        if stack_estimate(self.horizon, 4) > MAX_STACK_F32:
            raise ValueError(f"horizon {self.horizon} needs about "
                             f"{stack_estimate(self.horizon, 4)} B of stack per float32 axis "
                             f"solve, more than the {MAX_STACK_F32} B a flight-controller task "
                             "can spare (docs/codegen.md); use a shorter horizon")
        try:
            dt = finite_real("dt", self.dt)
        except ValueError:
            raise ValueError(f"dt must be a finite number of seconds > 0, got {self.dt!r:.60}") \
                from None
        if not dt > 0:
            raise ValueError(f"dt must be a finite number of seconds > 0, got {self.dt!r}")
        if not (1e-4 <= self.dt <= 10.0):
            raise ValueError(f"dt must lie in [1e-4, 10] s, got {self.dt!r}")
        if self.max_iter is None and isinstance(self.horizon, int):
            object.__setattr__(self, "max_iter", default_max_iter(self.horizon))
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) \
                or not 1 <= self.max_iter <= 100_000:
            raise ValueError(f"max_iter must be an integer in 1..100000, got {self.max_iter!r}")
        if not self.costs:
            raise ValueError("a drop needs at least one cost")
        for label, w in self.costs.items():
            if len(self.costs) > 1:
                check_name(label)
            if not isinstance(w, Weights):
                raise ValueError(f"cost {label!r}: weights must be a Weights, got {w!r}")
        object.__setattr__(self, "jerk_floor", in_weight_range(
            "jerk_floor", finite_real("jerk_floor", self.jerk_floor)))

    @property
    def single_cost(self) -> bool:
        return len(self.costs) == 1

    def instances(self) -> list[InstanceSpec]:
        out = []
        for label, w in self.costs.items():
            for tag in PRECISIONS:
                out.append(InstanceSpec(self.name, None if self.single_cost else label, tag,
                                    w.floored(self.jerk_floor)))
        return out

    def options(self) -> dict:
        return {"name": self.name, "horizon": self.horizon, "dt": self.dt,
                "max_iter": self.max_iter,
                "jerk_floor": self.jerk_floor,
                "costs": {k: w.as_dict() for k, w in self.costs.items()}}


#: the drop committed in generated/: the report's cost and the smooth flight cost
PACKAGED = DropSpec(name="qmpc", costs={"report": Weights(),
                                        "smooth": Weights(jerk=SMOOTH_JERK_WEIGHT)})
