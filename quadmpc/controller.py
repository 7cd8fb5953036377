"""`Controller`: the Python face of the C flight step (csrc/src/qmpc_x_flight.c).

Guidance, the three axis solves and the thrust/body-rate map all run in C — the same code a
firmware build links. This module only marshals structs; it holds no control logic.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .axis import AxisSolution, dtype_of, real_array, resolve_instance
from .instance import Instance
from .limits import AxisLimits
from .paths import Path
from .status import Error, GuidanceMode, Health, Status, error_name
from .vehicle import Vehicle

# fast code -> enum lookups (an enum call costs more than the rest of a field's conversion)
_STATUS = tuple(Status(code) for code in range(len(Status)))
_MODES = tuple(GuidanceMode(code) for code in range(len(GuidanceMode)))
_ERRORS = tuple(Error(code) for code in range(len(Error)))
_HEALTH: dict[int, Health] = {}


def _health(bits: int) -> Health:
    h = _HEALTH.get(bits)
    if h is None:
        h = _HEALTH[bits] = Health(bits)
    return h

#: which argument a configuration error is about
_CONFIG_ARGUMENT = {
    Error.CONFIG_AXIS_LIMITS: "vehicle (its axis limits)",
    Error.CONFIG_GRAVITY: "vehicle.g",
    Error.LOOKAHEAD: "L (lookahead)",
    Error.CONFIG_ATTITUDE_GAIN: "attitude_gain",
    Error.CONFIG_CRUISE_SPEED: "cruise_speed",
    Error.CONFIG_SPEED_FLOOR: "speed_floor",
    Error.CONFIG_THRUST_LIMITS: "vehicle.f_min / vehicle.f_max",
    Error.CONFIG_RATE_LIMIT: "vehicle.omega_max",
    Error.CONFIG_RATE_LEAD: "rate_lead",
}
#: errors of a step that are the caller's input, raised as ValueError naming it
_STEP_INPUT = {Error.POSITION: "p (position)", Error.TARGET: "target",
               Error.STATE: "v, a or R", Error.GUIDANCE_STATE: "the guidance state"}


class Command(NamedTuple):         # immutable, cheap to build every control step
    thrust: float                 # mass-normalised collective thrust, m/s^2
    body_rates: np.ndarray        # (3,) rad/s, body frame; w3 = 0 (zero yaw rate)
    jerk: np.ndarray              # (3,) first planned jerk per axis
    acc_cmd: np.ndarray           # (3,) acceleration the thrust realises
    target: np.ndarray            # (3,) virtual target point
    cross_track: float            # m
    progress: float               # m along the path (monotonic)
    guidance_mode: GuidanceMode   # END = end of an open path: hover; TARGET = target mode
    axes: tuple[AxisSolution, AxisSolution, AxisSolution]
    status: Status                # worst of the three axes; INVALID_INPUT: see error
    error: Error                  # OK, or why the step refused its input (safe command)
    health: Health                # saturations and relaxed axes of this step
    limits: np.ndarray            # (3, 6) boxes the axes solved with: rows x, y, z of
                                  # (p_min, p_max, v_max, a_min, a_max, j_max)

    def axis_limits(self, k: int) -> AxisLimits:
        """The box axis k (0 x, 1 y, 2 z) solved with, as AxisLimits."""
        return AxisLimits(*self.limits[k])

    @property
    def thrust_clamped(self) -> bool:
        return bool(self.health & Health.THRUST_SATURATED)

    @property
    def rates_clamped(self) -> bool:
        return bool(self.health & Health.RATES_SATURATED)


def lookahead_range(instance: Instance, precision: str) -> tuple[float, float]:
    """Accepted L (m): the C guidance's min size .. max coordinate, read from the binding."""
    p = instance.types(precision)
    lib = instance.lib
    return (float(getattr(lib, f"{p}guidance_min_size")),
            float(getattr(lib, f"{p}guidance_max_coord")))


class Controller:
    """NLGL + per-axis jerk MPC for one vehicle on one path (default: float32, what flies).

    With ``path=None`` the controller only flies to targets given to ``step(..., target=)``
    (a moving target: the report's "desired end state evolves over time"). ``instance``
    picks the generated solver (default: the packaged drop's ``cost``); ``dt`` is its
    control period, the one ``step`` must be called at."""

    def __init__(self, vehicle: Vehicle, path: Path | None, L: float = 5.0,
                 precision: str = "float32", cost: str | None = None,
                 attitude_gain: float = 4.0, initial_position=(0.0, 0.0, 0.0),
                 cruise_speed: float | None = None, speed_floor: float = 0.1,
                 rate_lead: float = 0.02, instance: Instance | None = None) -> None:
        if not isinstance(vehicle, Vehicle):
            raise ValueError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
        if path is not None and not isinstance(path, Path):
            raise ValueError(f"path must be a quadmpc.paths Path or None, got {type(path).__name__}")
        if isinstance(L, (str, bytes)) or L is None:
            raise ValueError(f"L (lookahead) must be a number, got {L!r}")
        self._dtype = dtype_of(precision)
        self.instance = resolve_instance(instance, cost, "smooth")
        inst = self.instance
        cruise_speed = vehicle.v_max_xy if cruise_speed is None else cruise_speed
        numbers = {"L (lookahead)": L, "attitude_gain": attitude_gain,
                   "cruise_speed": cruise_speed, "speed_floor": speed_floor,
                   "rate_lead": rate_lead}
        for name, value in numbers.items():
            if isinstance(value, (bool, str, bytes)) or not isinstance(value, (int, float, np.number)):
                raise ValueError(f"{name} must be a real number, got {value!r}")
        self.precision, self.vehicle, self.path, self.L = precision, vehicle, path, float(L)
        self.cost = inst.cost
        self.dt = inst.dt
        t, ffi, lib = inst.types(precision), inst.ffi, inst.lib
        self._ffi, self._types = ffi, t
        self._step_fn = inst.fn(precision, "flight_step")
        self._step_target_fn = inst.fn(precision, "flight_step_to_target")
        self._real = f"{t}real"
        self._cfg = ffi.new(f"{t}flight_config_t *")
        # the boxes derived in the instance's real type: a vehicle valid in double but not in
        # float32 (omega_max 1e300) is refused here, naming the field
        for k, lim in enumerate(vehicle.axis_limits_for(precision)):
            ax = self._cfg.axis[k]
            ax.p_min, ax.p_max, ax.v_max, ax.a_min, ax.a_max, ax.j_max = lim.as_tuple()
        self._cfg.g = vehicle.g
        self._cfg.lookahead = float(L)
        self._cfg.attitude_gain = float(attitude_gain)
        self._cfg.cruise_speed = float(cruise_speed)
        self._cfg.f_min, self._cfg.f_max = vehicle.f_min, vehicle.f_max
        self._cfg.omega_max = vehicle.omega_max
        self._cfg.speed_floor = float(speed_floor)
        self._cfg.rate_lead = float(rate_lead)
        code = Error(getattr(lib, f"{t}flight_config_check")(self._cfg))
        if code != Error.OK:        # checked in the instance's real type (float32 overflow)
            arg = _CONFIG_ARGUMENT.get(code, code.name)
            lo, hi = lookahead_range(inst, precision)
            hint = f" (accepted: [{lo:g}, {hi:g}] m)" if code == Error.LOOKAHEAD else ""
            raise ValueError(f"{arg} is not valid for the {precision} flight step "
                             f"({code.name}){hint}: {self._config_values(code)}")
        self._path = self._c_path(path) if path is not None else None
        self._guidance = ffi.new(f"{t}guidance_t *")
        # reused C buffers: step() fills and reads them, allocating nothing in C
        self._c_state = ffi.new(f"{t}flight_state_t *")
        self._c_cmd = ffi.new(f"{t}flight_command_t *")
        self._c_target = ffi.new(f"{self._real}[3]")
        self._state_bytes = ffi.sizeof(f"{t}flight_state_t")
        self._target_bytes = ffi.sizeof(self._c_target)
        assert self._state_bytes == 18 * ffi.sizeof(self._real), "state struct layout"
        self._cmd_dtype = self._command_dtype()
        if path is not None:
            self.reset(initial_position)

    def _config_values(self, code: Error) -> str:
        c = self._cfg
        values = {Error.LOOKAHEAD: f"L = {c.lookahead!r}",
                  Error.CONFIG_ATTITUDE_GAIN: f"attitude_gain = {c.attitude_gain!r}",
                  Error.CONFIG_CRUISE_SPEED: f"cruise_speed = {c.cruise_speed!r}",
                  Error.CONFIG_SPEED_FLOOR: f"speed_floor = {c.speed_floor!r} (must be in [0, 1])",
                  Error.CONFIG_RATE_LEAD: f"rate_lead = {c.rate_lead!r} s (must be in [0, 1])",
                  Error.CONFIG_GRAVITY: f"g = {c.g!r}",
                  Error.CONFIG_THRUST_LIMITS: f"f_min = {c.f_min!r}, f_max = {c.f_max!r}",
                  Error.CONFIG_RATE_LIMIT: f"omega_max = {c.omega_max!r}"}
        return values.get(code, "after rounding to the instance's real type")

    def _c_path(self, path: Path):
        ffi, t = self._ffi, self._types
        c_path = ffi.new(f"{t}path_t *")
        fields = path.c_fields()
        # the C struct points into this array: keep it alive as long as the controller
        self._points = ffi.new(f"{self._real}[{max(len(fields['points']), 1)}][3]",
                               [list(map(float, p)) for p in fields["points"]] or [[0, 0, 0]])
        for name in ("kind", "length", "radius", "clockwise", "amplitude", "wavelength",
                     "count", "closed"):
            setattr(c_path, name, fields[name])
        c_path.origin = list(map(float, fields["origin"]))
        c_path.direction = list(map(float, fields["direction"]))
        c_path.points = self._points if fields["count"] else ffi.NULL
        code = getattr(self.instance.lib, f"{t}path_check")(c_path)
        if code != Error.OK:
            raise ValueError(f"invalid path for the {self.precision} guidance: {error_name(code)}")
        return c_path

    def reset(self, position) -> None:
        """Restart guidance progress from the path point nearest to ``position``."""
        if self._path is None:
            raise ValueError("reset() needs a path (this controller flies to given targets)")
        pos = real_array("position", position, (3,))
        if not np.all(np.isfinite(pos)):
            raise ValueError(f"position must be 3 finite numbers, got {position!r}")
        c_pos = self._ffi.new(f"{self._real}[3]", list(pos))
        code = getattr(self.instance.lib, f"{self._types}guidance_init")(
            self._guidance, self._path, c_pos)
        if code != Error.OK:
            raise ValueError(f"guidance init failed: {error_name(code)}")

    def step(self, p, v, a, R, target=None) -> Command:
        """One control period from the estimated state (p, v, a world frame; R body->world).

        ``target`` (3,) flies to that point instead of following the path (may change every
        call). Invalid state (NaN/Inf, wrong shape, out of range) -> ValueError naming it,
        guidance progress unchanged."""
        if target is None and self._path is None:
            raise ValueError("target is required: this controller has no path")
        checks = [("p", p, (3,)), ("v", v, (3,)), ("a", a, (3,)), ("R", R, (3, 3))]
        if target is not None:
            checks.append(("target", target, (3,)))
        arrays = [real_array(name, value, shape) for name, value, shape in checks]
        packed = np.concatenate([arr.reshape(-1) for arr in arrays])
        if not np.isfinite(packed).all():
            bad = next(name for (name, _, _), arr in zip(checks, arrays)
                       if not np.isfinite(arr).all())
            raise ValueError(f"{bad} contains NaN or Inf")
        # p, v, a, R are 18 contiguous reals in the flight state struct: one copy fills it
        packed = packed.astype(self._dtype)
        ffi = self._ffi
        ffi.memmove(self._c_state, ffi.from_buffer(packed[:18]), self._state_bytes)
        cmd = self._c_cmd
        if target is not None:
            ffi.memmove(self._c_target, ffi.from_buffer(packed[18:]), self._target_bytes)
            status = self._step_target_fn(self._cfg, self._c_state, self._c_target, cmd)
        else:
            status = self._step_fn(self._guidance, self._path, self._cfg, self._c_state, cmd)
        if cmd.error in _STEP_INPUT:
            what = _STEP_INPUT[Error(cmd.error)]
            raise ValueError(f"{what} refused by the flight step: {error_name(cmd.error)} "
                             f"(beyond the guidance range or not finite in {self.precision})")
        return self._command(cmd, _STATUS[status])

    # ---- access to the C structs (SIL recording, debugging) -------------------------------
    def c_structs(self) -> dict:
        """The cffi structs this controller passes to C: config, path (None in target mode),
        guidance state, and the state and command buffers of the last step."""
        return {"config": self._cfg, "path": self._path, "guidance": self._guidance,
                "state": self._c_state, "command": self._c_cmd, "ffi": self._ffi,
                "types": self._types}

    def _command_dtype(self) -> np.dtype:
        """numpy view of the flight command struct, offsets taken from cffi (no layout guess)."""
        ffi, t, real = self._ffi, self._types, self._dtype
        n = len(self._c_cmd.axis[0].jerk)

        def struct(ctype: str, fields: list[tuple[str, object]]) -> np.dtype:
            return np.dtype({"names": [f for f, _ in fields], "formats": [f for _, f in fields],
                             "offsets": [ffi.offsetof(ctype, f) for f, _ in fields],
                             "itemsize": ffi.sizeof(ctype)})

        axis = struct(f"{t}axis_result_t",
                      [("jerk", (real, n)), ("position", (real, n)), ("velocity", (real, n)),
                       ("acceleration", (real, n)), ("iterations", np.intc),
                       ("status", np.intc)])
        vtp = struct(f"{t}vtp_t", [("vtp", (real, 3)), ("cross_track", real),
                                   ("progress", real), ("mode", np.intc)])
        lim = struct(f"{t}axis_limits_t", [(f, real) for f in
                                           ("p_min", "p_max", "v_max", "a_min", "a_max", "j_max")])
        return struct(f"{t}flight_command_t",
                      [("thrust", real), ("body_rates", (real, 3)), ("jerk", (real, 3)),
                       ("acc_cmd", (real, 3)), ("vtp", vtp), ("limits", (lim, 3)),
                       ("axis", (axis, 3)), ("status", np.intc), ("error", np.intc),
                       ("health", np.uint32)])

    def _command(self, cmd, status: Status) -> Command:
        raw = np.frombuffer(self._ffi.buffer(cmd), dtype=self._cmd_dtype, count=1)[0]
        ax = raw["axis"]
        plans = {f: ax[f].astype(float) for f in ("jerk", "position", "velocity", "acceleration")}
        codes = ax["status"].tolist()
        axes = tuple(AxisSolution(_STATUS[codes[k]], plans["jerk"][k],
                                  plans["position"][k], plans["velocity"][k],
                                  plans["acceleration"][k], int(ax["iterations"][k]))
                     for k in range(3))
        limits = raw["limits"].view((self._dtype, 6)).astype(float)
        vtp = raw["vtp"]
        return Command(float(raw["thrust"]), raw["body_rates"].astype(float),
                       raw["jerk"].astype(float), raw["acc_cmd"].astype(float),
                       vtp["vtp"].astype(float), float(vtp["cross_track"]),
                       float(vtp["progress"]), _MODES[int(vtp["mode"])], axes, status,
                       _ERRORS[int(raw["error"])], _health(int(raw["health"])), limits)


__all__ = ["Command", "Controller", "lookahead_range"]
