"""Python face of the generated per-axis solver (float32 and float64 instances)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, NamedTuple

import numpy as np

from .instance import Instance, packaged
from .limits import AxisLimits
from .status import Status, status_name

PRECISIONS = {"float64": np.float64, "float32": np.float32}
COSTS = ("report", "smooth")     # the packaged drop's costs


def resolve_instance(instance: Instance | None, cost: str | None, default_cost: str) -> Instance:
    """The instance a runtime object runs: the given one, or the packaged drop's cost."""
    if instance is None:
        cost = default_cost if cost is None else cost
        if cost not in COSTS:
            raise ValueError(f"cost must be one of {list(COSTS)}, got {cost!r}")
        return packaged(cost)
    if not isinstance(instance, Instance):
        raise ValueError(f"instance must be a quadmpc Instance (quadmpc.load(DIR)), got "
                         f"{type(instance).__name__}")
    if cost is not None and cost != instance.cost:
        raise ValueError(f"cost={cost!r} conflicts with instance {instance.name!r} "
                         f"(cost {instance.cost!r}); give one of them")
    return instance


def dtype_of(precision: str):
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {sorted(PRECISIONS)}, got {precision!r}")
    return PRECISIONS[precision]


class AxisSolution(NamedTuple):   # immutable; a tuple builds ~5x faster than a frozen dataclass
    status: Status
    jerk: np.ndarray           # (N,) planned jerk; jerk[0] is applied
    position: np.ndarray       # (N,) predicted p_1..p_N
    velocity: np.ndarray
    acceleration: np.ndarray
    iterations: int


@dataclass(frozen=True)
class BatchSolution:
    jerk: np.ndarray           # (M, N)
    status: np.ndarray         # (M,) int, values of Status
    iterations: np.ndarray     # (M,)


def limits_struct(ffi, types: str, limits: AxisLimits):
    """Fill a <types>axis_limits_t from validated AxisLimits."""
    if not isinstance(limits, AxisLimits):
        raise ValueError(f"limits must be an AxisLimits, got {type(limits).__name__}")
    c = ffi.new(f"{types}axis_limits_t *")
    c.p_min, c.p_max, c.v_max, c.a_min, c.a_max, c.j_max = limits.as_tuple()
    return c


def _scalar(name: str, value) -> float:
    if isinstance(value, (complex, np.complexfloating)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a real number (a float), got {value!r:.60}") from None


def real_array(name: str, value, shape: tuple) -> np.ndarray:
    """float64 array of a given shape (-1 = any length) from real numbers; else ValueError
    naming the argument (strings, complex, objects, ragged nesting are rejected, not cast)."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:
        return value                              # hot path of Controller.step
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:       # ragged nesting
        raise ValueError(f"{name} must be a real array of shape {shape}: {exc}") from None
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    if arr.shape != shape and (len(arr.shape) != len(shape)
                               or any(s not in (-1, n) for s, n in zip(shape, arr.shape))):
        raise ValueError(f"{name} must have shape {shape} (-1: any), got {arr.shape}")
    return arr.astype(float)


class AxisMPC:
    """The generated jerk MPC of one decoupled axis.

    ``instance=None`` is the packaged drop (``cost`` "report" or "smooth"); any drop written
    by ``quadmpc codegen`` is ``instance=quadmpc.load(DIR)``.

    >>> mpc = AxisMPC()
    >>> sol = mpc.solve(0.0, 0.0, 0.0, 1.0, AxisLimits(-10, 10, 3, -5, 5, 60))
    """

    def __init__(self, precision: str = "float64", cost: str | None = None,
                 instance: Instance | None = None) -> None:
        self._dtype = dtype_of(precision)
        self._instance = resolve_instance(instance, cost, "report")
        inst = self._instance
        self._precision = precision
        self._ffi = inst.ffi
        self._types = inst.types(precision)
        self._solve = inst.fn(precision, "axis_solve")
        self._batch = inst.fn(precision, "axis_solve_batch")
        self._horizon = inst.horizon
        self._dt = inst.dt
        self._weights = inst.weights_of(precision)
        self._ctype = f"{self._types}real"

    @property
    def instance(self) -> Instance:
        return self._instance

    @property
    def precision(self) -> str:
        return self._precision

    @property
    def cost(self) -> str:
        return self._instance.cost

    @property
    def horizon(self) -> int:
        return self._horizon

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def weights(self) -> Mapping[str, float]:
        """The weights this precision solves with (float32 adds its jerk regularisation)."""
        return self._weights

    @property
    def max_iter(self) -> int:
        return self._instance.max_iter

    def solve(self, p0: float, v0: float, a0: float, target: float,
              limits: AxisLimits) -> AxisSolution:
        """One solve. NaN/Inf state or target -> Status.INVALID_INPUT with zero jerk."""
        ffi = self._ffi
        state = [_scalar("p0", p0), _scalar("v0", v0), _scalar("a0", a0)]
        tgt = _scalar("target", target)
        c_lim = limits_struct(ffi, self._types, limits)
        out = ffi.new(f"{self._types}axis_result_t *")
        c_state = ffi.new(f"{self._ctype}[3]", state)
        status = self._solve(c_state, tgt, c_lim, out)
        n = self._horizon
        as_array = lambda field: np.frombuffer(ffi.buffer(field), dtype=self._dtype, count=n).astype(float)  # noqa: E731
        return AxisSolution(Status(status), as_array(out.jerk), as_array(out.position),
                            as_array(out.velocity), as_array(out.acceleration), int(out.iterations))

    def solve_batch(self, states, targets, limits: AxisLimits) -> BatchSolution:
        """Solve M problems in one C loop. states: (M, 3) of (p0, v0, a0); targets: (M,)."""
        ffi = self._ffi
        states = real_array("states", states, (-1, 3))
        targets = real_array("targets", targets, (states.shape[0],))
        m = states.shape[0]
        c_states = np.ascontiguousarray(states, dtype=self._dtype)
        c_targets = np.ascontiguousarray(targets, dtype=self._dtype)
        jerk = np.zeros((m, self._horizon), dtype=self._dtype)
        status = np.zeros(m, dtype=np.intc)
        iters = np.zeros(m, dtype=np.intc)
        ptr = lambda a, t: ffi.cast(f"{t} *", ffi.from_buffer(a))  # noqa: E731
        self._batch(m, ptr(c_states, self._ctype), ptr(c_targets, self._ctype),
                    limits_struct(ffi, self._types, limits), ptr(jerk, self._ctype),
                    ptr(status, "int"), ptr(iters, "int"))
        return BatchSolution(jerk.astype(float), status.astype(int), iters.astype(int))


__all__ = ["AxisMPC", "AxisSolution", "BatchSolution", "Status", "status_name"]
