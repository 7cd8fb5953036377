"""`Controller`: the Python face of the C flight step (csrc/src/qmpc_x_flight.c).

Guidance, the carried state, the three axis solves and the thrust/body-rate map all run in C,
the same code a firmware build links. The defaults come from the instance's C
``flight_config_default`` (designed per cost at codegen). This module only marshals
structs; it holds no control logic.
"""
from __future__ import annotations

import functools
import math
import threading
from collections.abc import Mapping, Sequence

import numpy as np

from .arguments import (ArgumentError, aliased, boolean, buffer, choice, integer, mapping, real,
                        show, vector)
from .axis import AxisSolution, dtype_of, real_array, resolve_instance
from .instance import Instance
from .limits import AxisLimits
from .paths import KIND_POLYLINE, Path, c_path_struct, guidance_problem
from .status import Error, GuidanceMode, Health, Status, error_name
from .vehicle import Vehicle

# fast code -> enum lookups (an enum call costs more than the rest of a field's conversion)
_STATUS = tuple(Status(code) for code in range(len(Status)))
_MODES = tuple(GuidanceMode(code) for code in range(len(GuidanceMode)))
_ERRORS = {int(e): e for e in Error}
_HEALTH: dict[int, Health] = {}


def _health(bits: int) -> Health:
    h = _HEALTH.get(bits)
    if h is None:
        h = _HEALTH[bits] = Health(bits)
    return h


#: config->yaw_mode values (qmpc_p_yaw_mode_t)
YAW_MODES = {"hold": 0, "path": 1}

#: the tunable fields of the C config, in the order the docs list them; None = the
#: instance's default (C flight_config_default, docs/flight.md)
OPTIONS = ("attitude_gain", "cruise_speed", "speed_floor", "speed_margin", "rate_lead",
           "pos_blend", "vel_blend", "acc_blend", "disturbance_gain", "damping_lead_v",
           "damping_lead_a", "ff_lead_v", "ff_lead_a", "yaw_gain", "yaw_min_distance",
           "yaw_rate_max", "yaw_accel_max")

#: which argument a configuration error is about, and the rule it broke
_CONFIG_ARGUMENT = {
    Error.CONFIG_AXIS_LIMITS: ("vehicle (its axis limits)", ()),
    Error.CONFIG_GRAVITY: ("vehicle.g", ("g",)),
    Error.LOOKAHEAD: ("lookahead", ("lookahead",)),
    Error.CONFIG_ATTITUDE_GAIN: ("attitude_gain", ("attitude_gain",), "finite and >= 0"),
    Error.CONFIG_CRUISE_SPEED: ("cruise_speed", ("cruise_speed",), "finite and >= 0"),
    Error.CONFIG_SPEED_FLOOR: ("speed_floor", ("speed_floor",), "in [0, 1]"),
    Error.CONFIG_SPEED_MARGIN: ("speed_margin", ("speed_margin",), "finite and >= 0"),
    Error.CONFIG_THRUST_LIMITS: ("vehicle.f_min / vehicle.f_max", ("f_min", "f_max")),
    Error.CONFIG_RATE_LIMIT: ("vehicle.omega_max", ("omega_max",)),
    Error.CONFIG_RATE_LEAD: ("rate_lead", ("rate_lead",), "in [0, 1] s"),
    Error.CONFIG_POS_BLEND: ("pos_blend", ("pos_blend",), "in [0, 1]"),
    Error.CONFIG_VEL_BLEND: ("vel_blend", ("vel_blend",), "in [0, 1]"),
    Error.CONFIG_ACC_BLEND: ("acc_blend", ("acc_blend",), "in [0, 1]"),
    Error.CONFIG_DISTURBANCE_GAIN: ("disturbance_gain", ("disturbance_gain",),
                                    "in [0, 1/dt] 1/s"),
    Error.CONFIG_DAMPING_LEAD: ("damping_lead_v / damping_lead_a",
                                ("damping_lead_v", "damping_lead_a"), "finite and >= 0"),
    Error.CONFIG_FEEDFORWARD_LEAD: ("ff_lead_v / ff_lead_a", ("ff_lead_v", "ff_lead_a"),
                                    "finite"),
    Error.CONFIG_YAW_GAIN: ("yaw_gain", ("yaw_gain",), "finite and >= 0"),
    Error.CONFIG_YAW_DISTANCE: ("yaw_min_distance", ("yaw_min_distance",), "finite and >= 0"),
    Error.CONFIG_YAW_RATE_MAX: ("yaw_rate_max", ("yaw_rate_max", "omega_max"),
                                "finite, > 0 and <= omega_max"),
    Error.CONFIG_YAW_ACCEL_MAX: ("yaw_accel_max", ("yaw_accel_max",), "finite and > 0"),
}
#: errors of a step that are the caller's input, raised as ArgumentError naming it
_STEP_INPUT = {Error.POSITION: "p (position)", Error.TARGET: "target", Error.ATTITUDE: "R",
               Error.STATE: "v, a or R", Error.GUIDANCE_STATE: "the guidance state",
               Error.MEMORY: "the flight memory", Error.YAW: "yaw",
               Error.TARGET_MOTION: "target_velocity / target_acceleration"}
#: the argument each of those errors is about (the first not finite in the real type)
_STEP_ARGUMENTS = {Error.POSITION: ("p",), Error.TARGET: ("target",),
                   Error.STATE: ("v", "a", "R"), Error.ATTITUDE: ("R",),
                   Error.GUIDANCE_STATE: ("guidance",),
                   Error.MEMORY: ("memory",), Error.YAW: ("yaw",),
                   Error.TARGET_MOTION: ("target_velocity", "target_acceleration")}
_ZERO3 = np.zeros(3)
#: the flight memory's yaw-limit fields (reference rate, requested yaw, last w3)
_YAW_MEMORY = ("yaw_rate_ref", "yaw_goal", "yaw_rate_cmd")
#: the keys of Controller.memory / load_memory: required, and all
_MEMORY_REQUIRED = ("p_pred", "v_pred", "a_ref", "a_cmd", "d_hat", "thrust", "yaw_ref",
                    "initialized")
_MEMORY_KEYS = frozenset(_MEMORY_REQUIRED + _YAW_MEMORY + ("z_pred", "backoff", "warm"))


class Command:
    """What one step commanded, read from the C command struct on access (a step copies the
    struct once; each field is a view of that copy, built only when asked for: building all
    seventeen every step cost more than the C step itself). Immutable.

    thrust: mass-normalised collective thrust, m/s^2; body_rates (3,) rad/s, body frame (w3
    from the yaw error); jerk (3,) first planned jerk per axis; acc_cmd (3,) net
    acceleration the command holds (mid-step); disturbance (3,) estimate the command
    compensates, m/s^2; yaw_ref rad; target (3,) virtual target point; cross_track m;
    progress m along the path (monotonic); guidance_mode (END = end of an open path: hover;
    TARGET = target mode); initial (3, 3) each axis' (p0, v0, a0) row, axis_target (3,) its
    shaped target, limits (3, 6) the boxes the axes solved with (rows x, y, z of p_min,
    p_max, v_max, a_min, a_max, j_max); axes: the three AxisSolution; status: worst of the
    three axes (INVALID_INPUT: see error); error: OK, or why the step refused its input (safe
    command); health: saturations, relaxed axes, estimator, guidance jumps, off-path
    recovery, speed limited; speed_limit m/s the speed the step flew toward (path mode: the
    guidance's speed plan, docs/guidance.md "Speed planning"; else cruise_speed); lookahead m
    the sphere radius the guidance used (L, shortened near a polyline corner)."""

    __slots__ = ("_raw", "_lay", "_dtype", "_status", "_xs", "_is")
    FIELDS = ("thrust", "body_rates", "jerk", "acc_cmd", "disturbance", "yaw_ref", "target",
              "cross_track", "progress", "guidance_mode", "initial", "axis_target", "axes",
              "status", "error", "health", "limits", "speed_limit", "lookahead")

    def __init__(self, raw: bytes, lay: dict, dtype, status: Status) -> None:
        self._raw, self._lay, self._dtype, self._status = raw, lay, dtype, status
        self._xs = self._is = None

    def _x(self) -> np.ndarray:
        """The struct's reals as float64 (built on first access, then shared by the fields)."""
        if self._xs is None:
            self._xs = np.frombuffer(self._raw, dtype=self._dtype,
                                     count=self._lay["words"]).astype(np.float64)
            self._xs.flags.writeable = False
        return self._xs

    def _ints(self) -> list:
        """mode, error, health, axis statuses x3, axis iterations x3."""
        if self._is is None:
            self._is = np.frombuffer(self._raw, dtype=np.int32)[self._lay["int_words"]].tolist()
        return self._is

    def __repr__(self) -> str:
        return "Command(" + ", ".join(f"{f}={getattr(self, f)!r}" for f in self.FIELDS) + ")"

    status = property(lambda s: s._status)
    thrust = property(lambda s: float(s._x()[s._lay["thrust"]]))
    body_rates = property(lambda s: s._x()[s._lay["body_rates"]])
    jerk = property(lambda s: s._x()[s._lay["jerk"]])
    acc_cmd = property(lambda s: s._x()[s._lay["acc_cmd"]])
    disturbance = property(lambda s: s._x()[s._lay["disturbance"]])
    yaw_ref = property(lambda s: float(s._x()[s._lay["yaw_ref"]]))
    target = property(lambda s: s._x()[s._lay["target"]])
    cross_track = property(lambda s: float(s._x()[s._lay["cross_track"]]))
    progress = property(lambda s: float(s._x()[s._lay["progress"]]))
    guidance_mode = property(lambda s: _MODES[s._ints()[0]])
    error = property(lambda s: _ERRORS[s._ints()[1]])
    health = property(lambda s: _health(s._ints()[2] & 0xFFFFFFFF))
    initial = property(lambda s: s._x()[s._lay["initial"]].reshape(3, 3))
    axis_target = property(lambda s: s._x()[s._lay["axis_target"]])
    limits = property(lambda s: s._x()[s._lay["limits"]].reshape(3, 6))
    speed_limit = property(lambda s: float(s._x()[s._lay["speed_limit"]]))
    lookahead = property(lambda s: float(s._x()[s._lay["lookahead"]]))

    @property
    def axes(self) -> tuple[AxisSolution, AxisSolution, AxisSolution]:
        x, w = self._x(), self._ints()
        return tuple(AxisSolution(_STATUS[w[3 + k]], x[a["jerk"]], x[a["position"]],
                                  x[a["velocity"]], x[a["acceleration"]], w[6 + k])
                     for k, a in enumerate(self._lay["axes"]))

    def axis_limits(self, k: int) -> AxisLimits:
        """The box axis k (0 x, 1 y, 2 z) solved with, as AxisLimits."""
        return AxisLimits(*self.limits[integer("k", k, low=0, high=2)])

    @property
    def thrust_clamped(self) -> bool:
        return bool(self.health & Health.THRUST_SATURATED)

    @property
    def rates_clamped(self) -> bool:
        return bool(self.health & Health.RATES_SATURATED)


def _locked(method):
    """One call at a time per Controller: step() fills and reads reused C buffers and carries
    state, so concurrent calls would mix them (thrust 0 with SOLVED). Threads with one
    Controller each never wait on each other; a shared one is serialised."""
    @functools.wraps(method)
    def call(self, *args, **kwargs):
        with self._lock:
            return method(self, *args, **kwargs)
    return call


def lookahead_range(instance: Instance, precision: str) -> tuple[float, float]:
    """Accepted lookahead (m): the C guidance's min size .. max coordinate, read from the
    binding."""
    p = instance.types(precision)
    lib = instance.lib
    return (float(getattr(lib, f"{p}guidance_min_size")),
            float(getattr(lib, f"{p}guidance_max_coord")))


def attitude_tolerance(instance: Instance, precision: str) -> float:
    """The flight step's attitude check: R is refused unless max |R^T R - I| is at most this
    and det(R) > 0 (QMPC_ERR_ATTITUDE), read from the binding."""
    return float(getattr(instance.lib, f"{instance.types(precision)}attitude_tolerance"))


def _option(name: str, value, label: str | None = None) -> float:
    """A real for the C config: NaN and Inf pass to the C config check, which refuses them
    with the option's own rule."""
    return real(name, value, inf_ok=True, nan_ok=True, label=label)


class Controller:
    """NLGL + per-axis jerk MPC for one vehicle on one path (default: float32, what flies).

    With ``path=None`` the controller only flies to targets given to ``step(..., target=)``
    (a moving target: the report's "desired end state evolves over time"). ``instance``
    picks the generated solver (default: the packaged drop's ``cost``); ``dt`` is its
    control period, the one ``step`` must be called at.

    Every option left at None takes the instance's default (its C
    ``flight_config_default``; ``config`` shows the values in use). The options, their units
    and ranges (docs/flight.md):

    lookahead          m, NLGL sphere radius (default 5); alias ``L`` (give one of the two)
    attitude_gain      1/s, thrust-axis error correction
    cruise_speed       m/s along paths (default 0.9 vehicle.v_max_xy); speed_floor,
                       speed_margin: the direction-aware speed bounds
    rate_lead          s in [0, 1]: rates lead toward the next planned step
    pos_blend, vel_blend, acc_blend   [0, 1]: share of the measurement in the plan's
                       initial p, v, a (the rest: the last step's prediction)
    disturbance_gain   1/s in [0, 1/dt]: disturbance-estimator bandwidth (0 = off)
    damping_lead_v/_a  s, s^2 (>= 0): target damping leads (designed per cost)
    ff_lead_v/_a       s, s^2: target feed-forward leads (k_v/k_p, k_a/k_p of the cost)
    yaw_mode           "hold" (the yaw at the first step after a reset) or "path" (face
                       along the path / toward the target); yaw_gain 1/s; yaw_min_distance m
    yaw_rate_max       rad/s in (0, omega_max], yaw_accel_max rad/s^2 > 0: the yaw limits
                       (default: the vehicle's); the yaw reference moves toward the requested
                       yaw within them and w3 stays within them
    warm_start         True (default): each axis solve starts from the active set the last
                       step's ended with (carried in the flight memory); False: every step
                       solves cold. The answer is the same QP's optimum either way.

    Threads: the methods of one controller run one at a time (a lock: a controller shared by
    threads is safe, its steps serialised); one controller per thread runs in parallel.
    ``copy.copy`` is refused (it would share the C state); ``copy.deepcopy`` gives an
    independent controller in the same state.
    """

    def __init__(self, vehicle: Vehicle, path: Path | None, lookahead: float | None = None,
                 precision: str = "float32", cost: str | None = None,
                 initial_position=(0.0, 0.0, 0.0), instance: Instance | None = None,
                 yaw_mode: str = "hold", warm_start: bool = True, **options) -> None:
        self._lock = threading.RLock()
        if not isinstance(vehicle, Vehicle):
            raise ArgumentError("vehicle", "a Vehicle",
                                f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
        if path is not None and not isinstance(path, Path):
            raise ArgumentError("path", "a quadmpc.paths Path or None",
                                f"path must be a quadmpc.paths Path or None, got "
                                f"{type(path).__name__}")
        # L: the alias of lookahead (the report's symbol); at most one of the two
        lookahead_name, lookahead = aliased("lookahead", lookahead, "L", options.pop("L", None))
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise ArgumentError(unknown[0], "a Controller option",
                                f"unknown Controller option(s) {unknown}; options: "
                                f"{list(OPTIONS)}")
        choice("yaw_mode", yaw_mode, YAW_MODES)
        given = {name: _option(name, value) for name, value in options.items()
                 if value is not None}
        if lookahead is not None:
            given["lookahead"] = _option(lookahead_name, lookahead, label=self._lookahead_label(
                lookahead_name))
        self._lookahead_name = lookahead_name
        warm_start = boolean("warm_start", warm_start)
        if path is not None:
            start = vector("initial_position", initial_position, (3,), label="initial_position")
        self._dtype = dtype_of(precision)
        self.instance = inst = resolve_instance(instance, cost, "smooth")
        self.precision, self.vehicle, self.path = precision, vehicle, path
        self.cost, self.dt = inst.cost, inst.dt
        t, ffi, lib = inst.types(precision), inst.ffi, inst.lib
        self._ffi, self._types = ffi, t
        self._step_fn = inst.fn(precision, "flight_step")
        self._step_target_fn = inst.fn(precision, "flight_step_to_target")
        self._real = f"{t}real"
        # a vehicle valid in double but not in this precision (omega_max 1e300) is refused
        # here, naming the field: the boxes are derived in the instance's real type
        try:
            vehicle.axis_limits_for(precision)
        except ArgumentError as exc:
            raise ArgumentError("vehicle", exc.rule, str(exc)) from None
        self._cfg = ffi.new(f"{t}flight_config_t *")
        code = inst.fn(precision, "flight_config_default")(vehicle.c_struct(ffi, t), self._cfg)
        if code != Error.OK:
            raise ArgumentError("vehicle", f"limits the {precision} flight step accepts",
                                vehicle.refusal(code, precision))
        for name, value in given.items():
            setattr(self._cfg, name, value)
        self._cfg.yaw_mode = YAW_MODES[yaw_mode]
        self.yaw_mode = yaw_mode
        self._given = frozenset(given)
        self._check_config(getattr(lib, f"{t}flight_config_check")(self._cfg))
        self.lookahead = float(self._cfg.lookahead)
        self._path = self._c_path(path) if path is not None else None
        self._guidance = ffi.new(f"{t}guidance_t *")
        self._memory = ffi.new(f"{t}flight_memory_t *")
        self._memory_reset = getattr(lib, f"{t}flight_memory_reset")
        # False: every step solves cold (the memory's warm starts are emptied before it)
        self._warm_start = warm_start
        self._warm_bytes = ffi.sizeof(f"{t}axis_warm_t")
        # reused C buffers: step() fills and reads them, allocating nothing in C
        self._c_state = ffi.new(f"{t}flight_state_t *")
        self._c_cmd = ffi.new(f"{t}flight_command_t *")
        self._c_target = ffi.new(f"{t}flight_target_t *")
        self._c_yaw = ffi.new(f"{self._real} *")
        # step() writes p, v, a, R (18 reals) and the target's p, v, a (9) through views
        real = ffi.sizeof(self._real)
        assert ffi.sizeof(f"{t}flight_state_t") == 18 * real, "state struct layout"
        assert ffi.offsetof(f"{t}flight_target_t", "yaw") == 9 * real, "target layout"
        self._layout = self._command_layout()
        self._bind_views()
        if path is not None:
            self._reset(start, "initial_position")

    def _bind_views(self) -> None:
        """numpy views of the reused input structs (step() writes the inputs through them)."""
        buf = self._ffi.buffer
        self._state_view = np.frombuffer(buf(self._c_state), dtype=self._dtype, count=18)
        self._target_view = np.frombuffer(buf(self._c_target), dtype=self._dtype, count=9)

    # ---- configuration ---------------------------------------------------------------------
    @property
    def warm_start(self) -> bool:
        """True: each axis solve starts from the active set the last step's ended with;
        False: every step solves cold. Set it with a bool (or 0/1): ``"false"`` is refused."""
        return self._warm_start

    @warm_start.setter
    def warm_start(self, value) -> None:
        self._warm_start = boolean("warm_start", value)

    @property
    def L(self) -> float:
        """The lookahead in use, m (``L`` is its alias)."""
        return self.lookahead

    @staticmethod
    def _lookahead_label(name: str) -> str:
        return "L (lookahead)" if name == "L" else name

    @property
    def config(self) -> dict:
        """The tunable C config in use (after rounding to the instance's real type);
        ``lookahead`` also as ``L``, its alias."""
        c = self._cfg
        out = {"lookahead": float(c.lookahead), "L": float(c.lookahead),
               "yaw_mode": self.yaw_mode}
        out.update({name: float(getattr(c, name)) for name in OPTIONS})
        return out

    def _check_config(self, code: int) -> None:
        if code == Error.OK:
            return
        code = Error(code)
        arg, fields, *rule = _CONFIG_ARGUMENT.get(code, (code.name, ()))
        if code == Error.LOOKAHEAD:
            arg = self._lookahead_label(self._lookahead_name)
        values = ", ".join(f"{f} = {getattr(self._cfg, f)!r}" for f in fields)
        if code == Error.LOOKAHEAD:
            lo, hi = lookahead_range(self.instance, self.precision)
            rule = [f"in [{lo:g}, {hi:g}] m"]
        if code == Error.CONFIG_DISTURBANCE_GAIN:
            rule = [f"in [0, {1.0 / self.dt:g}] 1/s (1/dt)"]
        must = f"; must be {rule[0]}" if rule else ""
        # the argument the caller gave: an option of this call, else the vehicle's field
        name = self._lookahead_name
        argument = next((name if f == "lookahead" else f for f in fields if f in self._given),
                        name if code == Error.LOOKAHEAD else "vehicle")
        raise ArgumentError(argument, rule[0] if rule else code.name,
                            f"{arg} is not valid for the {self.precision} flight step "
                            f"({code.name}): {values or 'after rounding to the real type'}"
                            f"{must}")

    def _c_path(self, path: Path):
        ffi, t = self._ffi, self._types
        fields = path.c_fields()
        # the C struct points into self._points: it lives as long as the controller
        c_path, self._points = c_path_struct(ffi, t, fields)
        # the whole check, with the lookahead: every point within L of the path in range
        # (QMPC_ERR_PATH_EXTENT), here once, before the polyline is prepared
        code = getattr(self.instance.lib, f"{t}path_check_lookahead")(c_path, self._cfg.lookahead)
        if code == Error.OK and fields["kind"] == KIND_POLYLINE:
            # bounded polylines: a step then costs the same on 10 or 10^6 points (the table
            # lives as long as the controller, like the points)
            n = fields["count"] + 1
            self._arc = ffi.new(f"{self._real}[{n}]")
            code = getattr(self.instance.lib, f"{t}path_prepare")(c_path, self._arc, n)
        if code != Error.OK:
            words = guidance_problem(path, self.precision, self.L)
            raise ArgumentError("path", f"a path the {self.precision} guidance accepts",
                                f"invalid path for the {self.precision} guidance "
                                f"({error_name(code)})" + (f": {words}" if words else ""))
        return c_path

    # ---- copies and threads ------------------------------------------------------------------
    def __copy__(self):
        raise TypeError("copy.copy(Controller) would share its C state (guidance progress, "
                        "flight memory, step buffers) between the two; use copy.deepcopy for "
                        "an independent controller in the same state")

    def __deepcopy__(self, memo):
        """An independent controller in the same state: every C struct copied, the path's
        points too (the copy's path struct points at its own)."""
        with self._lock:
            new = object.__new__(type(self))
            new.__dict__.update(self.__dict__)
            new._lock = threading.RLock()
            ffi = self._ffi
            for name in ("_cfg", "_guidance", "_memory", "_c_state", "_c_cmd", "_c_target",
                         "_c_yaw", "_path", "_points", "_arc"):
                old = self.__dict__.get(name)
                if old is None:
                    continue
                c = ffi.new(ffi.typeof(old))
                ffi.buffer(c)[:] = ffi.buffer(old)
                setattr(new, name, c)
            new._bind_views()
            if new._path is not None and self._path.points != ffi.NULL:
                new._path.points = new._points
            if new._path is not None and self._path.arc != ffi.NULL:
                new._path.arc = new._arc
            memo[id(self)] = new
            return new

    # ---- carried state -----------------------------------------------------------------------
    @_locked
    def reset(self, position) -> None:
        """Restart guidance progress from the path point nearest to ``position`` and forget
        the carried state (``reset_memory``). A refused call changes nothing."""
        if self._path is None:
            raise ArgumentError("position", "given to a controller with a path",
                                "reset() needs a path (this controller flies to given targets)")
        self._reset(vector("position", position, (3,)), "position")

    def _reset(self, pos: np.ndarray, argument: str) -> None:
        c_pos = self._ffi.new(f"{self._real}[3]", pos.tolist())
        code = getattr(self.instance.lib, f"{self._types}guidance_init")(
            self._guidance, self._path, c_pos)
        if code != Error.OK:         # the C init writes nothing then
            raise ArgumentError(argument, f"a position the {self.precision} guidance accepts",
                                f"guidance init failed for {argument} {pos.tolist()}: "
                                f"{error_name(code)}")
        self.reset_memory()

    @_locked
    def reset_memory(self) -> None:
        """Forget the carried state (prediction, planned acceleration, disturbance estimate,
        yaw hold): the next step seeds it from the measured state. Call it after any pause in
        stepping."""
        self._memory_reset(self._memory)

    @property
    @_locked
    def memory(self) -> dict:
        """Copy of the carried state (C flight_memory_t) as plain numbers."""
        m = self._memory
        out = {name: np.array(list(getattr(m, name)), float)
               for name in ("p_pred", "v_pred", "a_ref", "a_cmd", "d_hat", "z_pred")}
        out.update(thrust=float(m.thrust), yaw_ref=float(m.yaw_ref),
                   **{name: float(getattr(m, name)) for name in _YAW_MEMORY},
                   backoff=float(m.backoff), initialized=bool(m.initialized),
                   warm=tuple(bytes(self._ffi.buffer(self._ffi.addressof(m.warm, k))) for k in range(3)))
        return out

    @_locked
    def load_memory(self, memory: dict) -> None:
        """Set the carried state (replays, linearisation); keys as ``memory`` returns. The
        next step checks it (ValueError naming "the flight memory" if not finite).
        Required: ``"p_pred"``, ``"v_pred"``, ``"a_ref"``, ``"a_cmd"``, ``"d_hat"`` (3 reals
        each), ``"thrust"``, ``"yaw_ref"`` (reals), ``"initialized"`` (a bool, or 0/1:
        ``"false"`` is refused, not read as true).
        ``"yaw_rate_ref"``, ``"yaw_goal"``, ``"yaw_rate_cmd"`` (optional; missing: a settled
        yaw, the request yaw_ref and both rates 0). ``"z_pred"``, ``"backoff"`` (optional;
        missing: no thrust-axis prediction, so the next step does not check tracking, and the
        full jerk box).
        ``"warm"`` (optional; missing: emptied, the next step solves cold): the three axis
        warm starts as the C structs' bytes (``AxisWarmStart.to_bytes``; any buffer of that
        many bytes). Any content of the right size is accepted: the solver verifies it, never
        trusts it.

        All or nothing: every key is checked first (ArgumentError naming it: a missing or
        unknown key, a value that is not a real, a vector of the wrong shape, a warm start of
        the wrong size in bytes), then the whole struct is written at once; a refused call
        leaves the carried state byte for byte as it was."""
        memory = mapping("memory", memory, what="a mapping (dict) of the keys memory gives")
        unknown = sorted(str(k) for k in memory if k not in _MEMORY_KEYS)
        if unknown:
            raise ArgumentError(unknown[0], "a key of Controller.memory",
                                f"memory: unknown key(s) {unknown}; keys: "
                                f"{sorted(_MEMORY_KEYS)}")
        missing = [k for k in _MEMORY_REQUIRED if k not in memory]
        if missing:
            raise ArgumentError(missing[0], "given (a required key of the memory)",
                                f"memory: missing key(s) {missing} (required: "
                                f"{list(_MEMORY_REQUIRED)})")
        # ---- check and convert everything (NaN and Inf pass: the next step refuses them)
        vec = {name: real_array(name, memory[name], (3,))
               for name in ("p_pred", "v_pred", "a_ref", "a_cmd", "d_hat")}
        vec["z_pred"] = real_array("z_pred", memory.get("z_pred", _ZERO3), (3,))
        num = {name: _option(name, memory[name]) for name in ("thrust", "yaw_ref")}
        settled = {"yaw_rate_ref": 0.0, "yaw_goal": num["yaw_ref"], "yaw_rate_cmd": 0.0,
                   "backoff": 1.0}
        for name in (*_YAW_MEMORY, "backoff"):
            num[name] = _option(name, memory.get(name, settled[name]))
        initialized = boolean("initialized", memory["initialized"])
        warm = memory.get("warm")
        rule = (f"3 buffers of {self._warm_bytes} bytes (one axis warm start each, as "
                "memory['warm'] gives)")
        if warm is None:
            warm_bytes = (bytes(self._warm_bytes),) * 3
        else:
            if isinstance(warm, (str, bytes, bytearray, memoryview, Mapping)) \
                    or not isinstance(warm, Sequence) or len(warm) != 3:
                raise ArgumentError("warm", rule, f"warm must be {rule}, got "
                                                  f"{type(warm).__name__} {show(warm)}")
            warm_bytes = tuple(buffer("warm", w, self._warm_bytes, label=f"warm[{k}]",
                                      what="a buffer") for k, w in enumerate(warm))
        # ---- write: a scratch copy of the struct, then the whole of it at once
        ffi = self._ffi
        m = ffi.new(ffi.typeof(self._memory))
        ffi.buffer(m)[:] = ffi.buffer(self._memory)
        for name, arr in vec.items():
            setattr(m, name, arr.tolist())
        for name, value in num.items():
            setattr(m, name, value)
        m.initialized = int(initialized)
        for k in range(3):
            ffi.buffer(ffi.addressof(m.warm, k))[:] = warm_bytes[k]
        ffi.buffer(self._memory)[:] = ffi.buffer(m)

    # ---- the step ------------------------------------------------------------------------------
    @_locked
    def step(self, p, v, a, R, target=None, target_velocity=None, target_acceleration=None,
             yaw=None) -> Command:
        """One control period from the estimated state (world frame, z up; R body->world).

        ``a`` is the acceleration as an accelerometer gives it: R times the specific force
        plus g_vec = (0, 0, -g), so 0 at hover, averaged over the last control period (the
        IMU's samples since the previous step; docs/flight.md, "Interface"). Not a finite
        difference of v: that is noisy and a step late.
        ``target`` (3,) flies to that point instead of following the path (may change every
        call), with optional feed-forward ``target_velocity`` and ``target_acceleration``.
        ``yaw`` (rad, 0 = +x, counter-clockwise positive) overrides the yaw mode for this
        step. Invalid input (NaN/Inf, wrong shape, out of range) -> ArgumentError naming it;
        guidance progress and carried state unchanged."""
        if target is None and self._path is None:
            raise ArgumentError("target", "given (this controller has no path)",
                                "target is required: this controller has no path")
        if target is None and (target_velocity is not None or target_acceleration is not None):
            raise ArgumentError("target_velocity" if target_velocity is not None
                                else "target_acceleration", "given with a target",
                                "target_velocity / target_acceleration need a target")
        arrays = (real_array("p", p, (3,)), real_array("v", v, (3,)), real_array("a", a, (3,)),
                  real_array("R", R, (3, 3)))
        if target is not None:
            arrays += (real_array("target", target, (3,)),
                       real_array("target_velocity", _ZERO3 if target_velocity is None
                                  else target_velocity, (3,)),
                       real_array("target_acceleration", _ZERO3 if target_acceleration is None
                                  else target_acceleration, (3,)))
        yaw_value = None if yaw is None else _option("yaw", yaw)
        # p, v, a, R are the 18 reals of the state struct: written through a view of it (NaN and
        # Inf are the C step's to refuse: it checks every input and changes nothing then)
        sv = self._state_view
        sv[0:3], sv[3:6], sv[6:9], sv[9:18] = arrays[0], arrays[1], arrays[2], arrays[3].ravel()
        ffi = self._ffi
        cmd = self._c_cmd
        if not self._warm_start:
            for w in self._memory.warm:
                w.tag = 0                  # empty (qmpc_<x>_axis_warm_reset): a cold solve
        if target is not None:
            tv = self._target_view
            tv[0:3], tv[3:6], tv[6:9] = arrays[4], arrays[5], arrays[6]
            tgt = self._c_target
            tgt.use_yaw = yaw_value is not None
            tgt.yaw = 0.0 if yaw_value is None else yaw_value
            status = self._step_target_fn(self._memory, self._cfg, self._c_state, tgt, cmd)
        else:
            yaw_ptr = ffi.NULL
            if yaw_value is not None:
                self._c_yaw[0] = yaw_value
                yaw_ptr = self._c_yaw
            status = self._step_fn(self._memory, self._guidance, self._path, self._cfg,
                                   self._c_state, yaw_ptr, cmd)
        if cmd.error in _STEP_INPUT:
            names = ("p", "v", "a", "R", "target", "target_velocity", "target_acceleration")
            bad = next((name for name, arr in zip(names, arrays)
                        if not np.isfinite(arr).all()), None)
            if bad is not None:
                raise ArgumentError(bad, "finite", f"{bad} contains NaN or Inf")
            code = Error(cmd.error)
            if code == Error.ATTITUDE:
                raise self._attitude_error(arrays[3])
            what = _STEP_INPUT[code]
            # the argument: the first candidate not finite in the instance's real type
            candidates = _STEP_ARGUMENTS[code]
            given = dict(zip(names, arrays))
            if yaw_value is not None:
                given["yaw"] = np.array([yaw_value])
            with np.errstate(over="ignore"):
                argument = next((n for n in candidates if n in given and not np.isfinite(
                    given[n].astype(self._dtype)).all()), candidates[0])
            raise ArgumentError(argument, f"within the {self.precision} guidance range",
                                f"{what} refused by the flight step: {error_name(cmd.error)} "
                                f"(beyond the guidance range or not finite in "
                                f"{self.precision})")
        return self._command(cmd, _STATUS[status])

    def _attitude_error(self, R: np.ndarray) -> ArgumentError:
        """The refusal of an R that is not a rotation (QMPC_ERR_ATTITUDE), with its figures
        (in the instance's real type, as the C check sees R)."""
        tol = attitude_tolerance(self.instance, self.precision)
        Rr = R.astype(self._dtype).astype(np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            err = float(np.max(np.abs(Rr.T @ Rr - np.eye(3))))
            det = float(np.linalg.det(Rr)) if np.isfinite(Rr).all() else math.nan
        must = f"max |R^T R - I| <= {tol:g} and det(R) > 0"
        return ArgumentError("R", f"a rotation matrix: {must}",
                             f"R is not a rotation matrix (max |R^T R - I| = {err:.3g}, "
                             f"det(R) = {det:.3g}) in {self.precision}; it must have {must} "
                             f"(docs/flight.md, 'Interface')")

    # ---- access to the C structs (SIL recording, debugging) -------------------------------
    def c_structs(self) -> dict:
        """The cffi structs this controller passes to C: config, path (None in target mode),
        guidance state, flight memory, and the state, target and command buffers of the
        last step."""
        return {"config": self._cfg, "path": self._path, "guidance": self._guidance,
                "memory": self._memory, "state": self._c_state, "target": self._c_target,
                "yaw": self._c_yaw, "command": self._c_cmd, "ffi": self._ffi,
                "types": self._types}

    def _command_layout(self) -> dict:
        """Where each field of the command struct sits, in units of the real type (offsets from
        cffi: no layout guess). Every field but the integers is a real, so one widening copy
        of the whole struct (_command) gives all of them as float64 views."""
        ffi, t = self._ffi, self._types
        size = ffi.sizeof(self._real)
        ctype = f"{t}flight_command_t"
        n = len(self._c_cmd.axis[0].jerk)

        def at(field: str, count: int = 1, within: str | None = None, base: int = 0) -> slice:
            off = (base + ffi.offsetof(within or ctype, field)) // size
            return slice(off, off + count)

        vtp = ffi.offsetof(ctype, "vtp")
        axis0, axis_size = ffi.offsetof(ctype, "axis"), ffi.sizeof(f"{t}axis_result_t")
        lay = {"thrust": at("thrust").start, "body_rates": at("body_rates", 3),
               "jerk": at("jerk", 3), "acc_cmd": at("acc_cmd", 3),
               "disturbance": at("disturbance", 3), "yaw_ref": at("yaw_ref").start,
               "target": at("vtp", 3, f"{t}vtp_t", vtp),
               "cross_track": at("cross_track", 1, f"{t}vtp_t", vtp).start,
               "progress": at("progress", 1, f"{t}vtp_t", vtp).start,
               "initial": at("initial", 9), "axis_target": at("axis_target", 3),
               "limits": at("limits", 18), "words": ffi.sizeof(ctype) // size,
               "speed_limit": at("speed_limit").start,
               "lookahead": at("lookahead", 1, f"{t}vtp_t", vtp).start}
        lay["axes"] = [{f: at(f, n, f"{t}axis_result_t", axis0 + k * axis_size)
                        for f in ("jerk", "position", "velocity", "acceleration")}
                       for k in range(3)]
        # the integers, as int32 words of the same buffer
        ints = {"mode": vtp + ffi.offsetof(f"{t}vtp_t", "mode"),
                "error": ffi.offsetof(ctype, "error"),
                "health": ffi.offsetof(ctype, "health")}
        for k in range(3):
            base = axis0 + k * axis_size
            ints[f"status{k}"] = base + ffi.offsetof(f"{t}axis_result_t", "status")
            ints[f"iterations{k}"] = base + ffi.offsetof(f"{t}axis_result_t", "iterations")
        order = ["mode", "error", "health"] + [f"status{k}" for k in range(3)] \
            + [f"iterations{k}" for k in range(3)]
        lay["int_words"] = np.array([ints[name] // 4 for name in order], dtype=np.intp)
        return lay

    def _command(self, cmd, status: Status) -> Command:
        return Command(self._ffi.buffer(cmd)[:], self._layout, self._dtype, status)


def yaw_of(R) -> float:
    """ZYX yaw of an attitude (rad, world z up, 0 = +x, counter-clockwise positive)."""
    R = vector("R", R, (3, 3), inf_ok=True, nan_ok=True)
    return math.atan2(R[1, 0], R[0, 0])


__all__ = ["Command", "Controller", "OPTIONS", "YAW_MODES", "lookahead_range", "yaw_of"]
