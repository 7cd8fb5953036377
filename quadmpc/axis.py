"""Python face of the generated per-axis solver (float32 and float64 instances)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, NamedTuple

import numpy as np

from .arguments import ArgumentError, buffer, choice, real, show, vector
from .instance import Instance, packaged
from .limits import AxisLimits
from .status import Status, status_name

PRECISIONS = {"float64": np.float64, "float32": np.float32}
COSTS = ("report", "smooth")     # the packaged drop's costs


def resolve_instance(instance: Instance | None, cost: str | None, default_cost: str) -> Instance:
    """The instance a runtime object runs: the given one, or the packaged drop's cost."""
    if instance is None:
        cost = default_cost if cost is None else cost
        return packaged(choice("cost", cost, COSTS))
    if not isinstance(instance, Instance):
        raise ArgumentError("instance", "a quadmpc Instance",
                            f"instance must be a quadmpc Instance (quadmpc.load(DIR)), got "
                            f"{type(instance).__name__}")
    if cost is not None and cost != instance.cost:
        raise ArgumentError("cost", "the instance's cost or None",
                            f"cost={show(cost)} conflicts with instance {instance.name!r} "
                            f"(cost {instance.cost!r}); give one of them")
    return instance


def dtype_of(precision: str):
    return PRECISIONS[choice("precision", precision, PRECISIONS)]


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
        raise ArgumentError("limits", "an AxisLimits",
                            f"limits must be an AxisLimits, got {type(limits).__name__}")
    c = ffi.new(f"{types}axis_limits_t *")
    c.p_min, c.p_max, c.v_max, c.a_min, c.a_max, c.j_max = limits.as_tuple()
    return c


def _scalar(name: str, value) -> float:
    # NaN and Inf are the C solve's to refuse (INVALID_INPUT, zero jerk)
    return real(name, value, inf_ok=True, nan_ok=True)


def real_array(name: str, value, shape: tuple) -> np.ndarray:
    """float64 array of a given shape (-1 = any length) from real numbers (the argument
    layer's rule for a vector; NaN and Inf pass, for the C code to refuse); else
    ArgumentError naming the argument."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:
        return value                              # hot path of Controller.step
    return vector(name, value, shape, inf_ok=True, nan_ok=True)


class AxisWarmStart:
    """Warm-start state of one axis (``qmpc_<p>_axis_warm_t``), caller-owned and carried from
    one solve to the next: the active set the last solve ended with. A new one is empty (the
    first solve starts cold). It never holds a factorization: the solver re-forms it from its
    constant tables and verifies the result like a cold solve, so any content (another
    instance's state, stale or corrupted bytes: ``from_bytes``) can make a solve slower, never
    wrong. One per axis and sequence; ``reset()`` when the sequence is interrupted.

    >>> mpc = AxisMPC(cost="smooth")
    >>> warm = mpc.warm_start()
    >>> sol = mpc.solve(0.0, 0.0, 0.0, 1.0, AxisLimits(-10, 10, 3, -5, 5, 60), warm=warm)
    """

    __slots__ = ("_ffi", "_types", "_c", "_reset")

    def __init__(self, mpc: "AxisMPC") -> None:
        if not isinstance(mpc, AxisMPC):
            raise ArgumentError("mpc", "an AxisMPC",
                                f"AxisWarmStart needs an AxisMPC, got {type(mpc).__name__}")
        self._ffi = mpc._ffi
        self._types = mpc._types
        self._c = self._ffi.new(f"{self._types}axis_warm_t *")     # zeroed: empty
        self._reset = mpc._warm_reset

    def reset(self) -> None:
        """Empty the state: the next solve starts cold."""
        self._reset(self._c)

    @property
    def phase(self) -> int:
        """1: the last solve was feasible, 2: relaxed (infeasible), 0: empty."""
        return int(self._c.phase) if self._c.tag else 0

    @property
    def active(self) -> tuple[int, ...]:
        """Constraint ids of the last solve's active set (2 * scan row + side)."""
        if not self._c.tag:
            return ()
        n = min(int(self._c.n_active), len(self._c.active))
        return tuple(int(self._c.active[i]) for i in range(n))

    def to_bytes(self) -> bytes:
        """The C struct's bytes (what a firmware would keep)."""
        return bytes(self._ffi.buffer(self._c))

    def from_bytes(self, data: bytes) -> None:
        """Overwrite the state with raw bytes of the C struct's size (any content is safe):
        any buffer (bytes, bytearray, memoryview, a numpy array) of that many bytes; its size
        is counted in bytes, not items. A refused call leaves the state as it was."""
        buf = self._ffi.buffer(self._c)
        raw = buffer("data", data, len(buf), label="a warm-start state",
                     what="a buffer")          # checked and copied out whole first
        buf[:] = raw

    def __repr__(self) -> str:
        return f"AxisWarmStart(phase={self.phase}, active={self.active})"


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
        self._solve_warm = inst.fn(precision, "axis_solve_warm")
        self._warm_reset = inst.fn(precision, "axis_warm_reset")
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

    def warm_start(self) -> AxisWarmStart:
        """A new, empty warm-start state for ``solve(..., warm=...)``."""
        return AxisWarmStart(self)

    def solve(self, p0: float, v0: float, a0: float, target: float,
              limits: AxisLimits, warm: AxisWarmStart | None = None) -> AxisSolution:
        """One solve. NaN/Inf state or target -> Status.INVALID_INPUT with zero jerk.

        ``warm``: an AxisWarmStart of this precision, warm-starting the solve from the
        previous solve's active set and updated to this one's (the answer is the cold one's,
        within the solver tolerances)."""
        ffi = self._ffi
        state = [_scalar("p0", p0), _scalar("v0", v0), _scalar("a0", a0)]
        tgt = _scalar("target", target)
        c_lim = limits_struct(ffi, self._types, limits)
        out = ffi.new(f"{self._types}axis_result_t *")
        c_state = ffi.new(f"{self._ctype}[3]", state)
        if warm is None:
            status = self._solve(c_state, tgt, c_lim, out)
        else:
            if not isinstance(warm, AxisWarmStart) or warm._types != self._types \
                    or warm._ffi is not ffi:
                raise ArgumentError("warm", "an AxisWarmStart of this instance",
                                    "warm must be an AxisWarmStart of this instance's drop and "
                                    f"precision ({self._precision}): mpc.warm_start(), got "
                                    f"{type(warm).__name__}")
            status = self._solve_warm(c_state, tgt, c_lim, warm._c, out)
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


__all__ = ["AxisMPC", "AxisSolution", "AxisWarmStart", "BatchSolution", "Status", "status_name"]
