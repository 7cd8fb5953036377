"""Python face of the generated per-axis solver (float32 and float64 instances)."""
from __future__ import annotations

import enum
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping, NamedTuple

import numpy as np

from ._native import ffi, lib
from .limits import AxisLimits

PRECISIONS = {"float64": np.float64, "float32": np.float32}
# (precision, cost) -> generated instance tag. "report": the report's cost; "smooth": plus a
# small jerk weight (codegen/emit.py SMOOTH_JERK_WEIGHT), the flight default.
INSTANCE_TAGS = {("float64", "report"): "f64", ("float32", "report"): "f32",
                 ("float64", "smooth"): "s64", ("float32", "smooth"): "s32"}
COSTS = ("report", "smooth")


class Status(enum.IntEnum):
    """Mirrors qmpc_status_t in generated/qmpc_status.h."""

    SOLVED = lib.QMPC_SOLVED
    INFEASIBLE = lib.QMPC_INFEASIBLE
    MAX_ITER = lib.QMPC_MAX_ITER
    INVALID_INPUT = lib.QMPC_INVALID_INPUT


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


def native_instance(precision: str, cost: str = "report") -> tuple[str, type]:
    """Instance tag and numpy dtype for a (precision, cost) pair; ValueError if unknown."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {sorted(PRECISIONS)}, got {precision!r}")
    if cost not in COSTS:
        raise ValueError(f"cost must be one of {list(COSTS)}, got {cost!r}")
    return INSTANCE_TAGS[(precision, cost)], PRECISIONS[precision]


def limits_struct(tag: str, limits: AxisLimits):
    """Fill a qmpc_<tag>_axis_limits_t from validated AxisLimits."""
    if not isinstance(limits, AxisLimits):
        raise ValueError(f"limits must be an AxisLimits, got {type(limits).__name__}")
    c = ffi.new(f"qmpc_{tag}_axis_limits_t *")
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

    >>> mpc = AxisMPC()
    >>> sol = mpc.solve(0.0, 0.0, 0.0, 1.0, AxisLimits(-10, 10, 3, -5, 5, 60))
    """

    def __init__(self, precision: str = "float64", cost: str = "report") -> None:
        self._tag, self._dtype = native_instance(precision, cost)
        self._precision = precision
        self._cost = cost
        self._solve = getattr(lib, f"qmpc_{self._tag}_axis_solve")
        self._batch = getattr(lib, f"qmpc_{self._tag}_axis_solve_batch")
        self._horizon = int(getattr(lib, f"qmpc_{self._tag}_horizon"))
        self._dt = float(getattr(lib, f"qmpc_{self._tag}_dt"))
        w = getattr(lib, f"qmpc_{self._tag}_weights")
        self._weights = MappingProxyType({"position": float(w[0]), "velocity": float(w[1]),
                                          "acceleration": float(w[2]), "jerk": float(w[3])})
        self._ctype = f"qmpc_{self._tag}_real"

    @property
    def precision(self) -> str:
        return self._precision

    @property
    def cost(self) -> str:
        return self._cost

    @property
    def horizon(self) -> int:
        return self._horizon

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def weights(self) -> Mapping[str, float]:
        return self._weights

    @property
    def max_iter(self) -> int:
        return int(getattr(lib, f"qmpc_{self._tag}_max_iter"))

    def solve(self, p0: float, v0: float, a0: float, target: float,
              limits: AxisLimits) -> AxisSolution:
        """One solve. NaN/Inf state or target -> Status.INVALID_INPUT with zero jerk."""
        state = [_scalar("p0", p0), _scalar("v0", v0), _scalar("a0", a0)]
        tgt = _scalar("target", target)
        c_lim = limits_struct(self._tag, limits)
        out = ffi.new(f"qmpc_{self._tag}_axis_result_t *")
        c_state = ffi.new(f"{self._ctype}[3]", state)
        status = self._solve(c_state, tgt, c_lim, out)
        n = self._horizon
        as_array = lambda field: np.frombuffer(ffi.buffer(field), dtype=self._dtype, count=n).astype(float)  # noqa: E731
        return AxisSolution(Status(status), as_array(out.jerk), as_array(out.position),
                            as_array(out.velocity), as_array(out.acceleration), int(out.iterations))

    def solve_batch(self, states, targets, limits: AxisLimits) -> BatchSolution:
        """Solve M problems in one C loop. states: (M, 3) of (p0, v0, a0); targets: (M,)."""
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
                    limits_struct(self._tag, limits), ptr(jerk, self._ctype),
                    ptr(status, "int"), ptr(iters, "int"))
        return BatchSolution(jerk.astype(float), status.astype(int), iters.astype(int))


def status_name(status: int) -> str:
    return ffi.string(lib.qmpc_status_name(int(status))).decode()


__all__ = ["AxisMPC", "AxisSolution", "BatchSolution", "Status", "status_name"]
