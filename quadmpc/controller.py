"""`Controller`: the Python face of the C flight step (generated/qmpc_<tag>_flight.c).

Guidance, the three axis solves and the thrust/body-rate map all run in C — the same code a
firmware build links. This module only marshals structs; it holds no control logic.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._native import ffi, lib
from .axis import AxisSolution, Status, native_instance, real_array
from .paths import Path
from .vehicle import Vehicle


_STATUS = tuple(Status(code) for code in range(len(Status)))   # fast code -> enum lookup

# Accepted lookahead: the C guidance's QMPC_X_GUIDANCE_MIN_SIZE .. MAX_COORD (m).
LOOKAHEAD_RANGE = (1e-3, 1e6)

# vtp.mode values (qmpc_x_guidance.h, qmpc_x_flight.h)
GUIDANCE_MODES = {0: "intersect", 1: "no_intersection", 2: "end", 3: "enclosed", 4: "target"}


class Command(NamedTuple):         # immutable, cheap to build every control step
    thrust: float                 # mass-normalised collective thrust, m/s^2
    body_rates: np.ndarray        # (3,) rad/s, body frame; w3 = 0 (yaw held)
    jerk: np.ndarray              # (3,) first planned jerk per axis
    acc_cmd: np.ndarray           # (3,) acceleration the thrust realises
    target: np.ndarray            # (3,) virtual target point
    cross_track: float            # m
    progress: float               # m along the path (monotonic)
    guidance_mode: int            # key of GUIDANCE_MODES (2 = end of an open path: hover)
    axes: tuple[AxisSolution, AxisSolution, AxisSolution]
    status: Status                # worst of the three axes
    thrust_clamped: bool          # the flight step clamped f into [f_min, f_max]
    rates_clamped: bool           # ... or scaled (w1, w2) down to omega_max


class Controller:
    """NLGL + per-axis jerk MPC for one vehicle on one path (default: float32, what flies).

    With ``path=None`` the controller only flies to targets given to ``step(..., target=)``
    (a moving target: the report's "desired end state evolves over time")."""

    def __init__(self, vehicle: Vehicle, path: Path | None, L: float = 5.0,
                 precision: str = "float32",
                 cost: str = "smooth",
                 attitude_gain: float = 4.0, initial_position=(0.0, 0.0, 0.0),
                 cruise_speed: float | None = None, speed_floor: float = 0.1,
                 rate_lead: float = 0.02) -> None:
        if not isinstance(vehicle, Vehicle):
            raise ValueError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
        if path is not None and not isinstance(path, Path):
            raise ValueError(f"path must be a quadmpc.paths Path or None, got {type(path).__name__}")
        if isinstance(L, (str, bytes)) or L is None:
            raise ValueError(f"L (lookahead) must be a number, got {L!r}")
        L = float(L)
        if not (math.isfinite(L) and LOOKAHEAD_RANGE[0] <= L <= LOOKAHEAD_RANGE[1]):
            raise ValueError(f"L (lookahead) must be in [{LOOKAHEAD_RANGE[0]:g}, "
                             f"{LOOKAHEAD_RANGE[1]:g}] m, got {L}")
        if not (math.isfinite(attitude_gain) and attitude_gain >= 0):
            raise ValueError(f"attitude_gain must be finite and >= 0, got {attitude_gain}")
        cruise_speed = vehicle.v_max_xy if cruise_speed is None else float(cruise_speed)
        if not (math.isfinite(cruise_speed) and cruise_speed >= 0):
            raise ValueError(f"cruise_speed must be finite and >= 0 (0 disables), got {cruise_speed}")
        if not (0.0 <= speed_floor <= 1.0):
            raise ValueError(f"speed_floor must be in [0, 1], got {speed_floor}")
        if not (0.0 <= rate_lead <= 1.0):
            raise ValueError(f"rate_lead must be in [0, 1] s, got {rate_lead}")
        self._tag, self._dtype = native_instance(precision, cost)
        self.precision, self.cost, self.vehicle, self.path, self.L = precision, cost, vehicle, path, L
        t = self._tag
        self._step_fn = getattr(lib, f"qmpc_{t}_flight_step")
        self._step_target_fn = getattr(lib, f"qmpc_{t}_flight_step_to_target")
        self._real = f"qmpc_{t}_real"
        self._path = self._c_path(path) if path is not None else None
        self._cfg = ffi.new(f"qmpc_{t}_flight_config_t *")
        for k, lim in enumerate(vehicle.axis_limits()):
            ax = self._cfg.axis[k]
            ax.p_min, ax.p_max, ax.v_max, ax.a_min, ax.a_max, ax.j_max = lim.as_tuple()
        self._cfg.g = vehicle.g
        self._cfg.lookahead = L
        self._cfg.attitude_gain = attitude_gain
        self._cfg.cruise_speed = cruise_speed
        self._cfg.f_min, self._cfg.f_max = vehicle.f_min, vehicle.f_max
        self._cfg.omega_max = vehicle.omega_max
        self._cfg.speed_floor = speed_floor
        self._cfg.rate_lead = rate_lead
        self._guidance = ffi.new(f"qmpc_{t}_guidance_t *")
        # reused C buffers: step() fills and reads them, allocating nothing in C
        self._c_state = ffi.new(f"qmpc_{t}_flight_state_t *")
        self._c_cmd = ffi.new(f"qmpc_{t}_flight_command_t *")
        self._c_target = ffi.new(f"{self._real}[3]")
        self._state_bytes = ffi.sizeof(f"qmpc_{t}_flight_state_t")
        self._target_bytes = ffi.sizeof(self._c_target)
        assert self._state_bytes == 18 * ffi.sizeof(self._real), "state struct layout"
        self._cmd_dtype = self._command_dtype()
        if path is not None:
            self.reset(initial_position)

    def _c_path(self, path: Path):
        t = self._tag
        c_path = ffi.new(f"qmpc_{t}_path_t *")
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
        code = getattr(lib, f"qmpc_{t}_path_check")(c_path)
        if code != 0:
            raise ValueError(f"invalid path: {self._error_name(code)}")
        return c_path

    def _error_name(self, code: int) -> str:
        return ffi.string(getattr(lib, f"qmpc_{self._tag}_path_error_name")(code)).decode()

    def reset(self, position) -> None:
        """Restart guidance progress from the path point nearest to ``position``."""
        if self._path is None:
            raise ValueError("reset() needs a path (this controller flies to given targets)")
        pos = real_array("position", position, (3,))
        if not np.all(np.isfinite(pos)):
            raise ValueError(f"position must be 3 finite numbers, got {position!r}")
        c_pos = ffi.new(f"{self._real}[3]", list(pos))
        code = getattr(lib, f"qmpc_{self._tag}_guidance_init")(self._guidance, self._path, c_pos)
        if code != 0:
            raise ValueError(f"guidance init failed: {self._error_name(code)}")

    def step(self, p, v, a, R, target=None) -> Command:
        """One control period from the estimated state (p, v, a world frame; R body->world).

        ``target`` (3,) flies to that point instead of following the path (may change every
        call). Invalid state (NaN/Inf, wrong shape) -> ValueError, guidance progress unchanged."""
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
        # p, v, a, R are 18 contiguous reals in qmpc_x_flight_state_t: one copy fills it
        packed = packed.astype(self._dtype)
        ffi.memmove(self._c_state, ffi.from_buffer(packed[:18]), self._state_bytes)
        cmd = self._c_cmd
        if target is not None:
            ffi.memmove(self._c_target, ffi.from_buffer(packed[18:]), self._target_bytes)
            status = self._step_target_fn(self._cfg, self._c_state, self._c_target, cmd)
        else:
            status = self._step_fn(self._guidance, self._path, self._cfg, self._c_state, cmd)
        if cmd.guidance_code != 0:
            raise ValueError(f"guidance rejected the state: {self._error_name(cmd.guidance_code)}")
        return self._command(cmd, _STATUS[status])

    def _command_dtype(self) -> np.dtype:
        """numpy view of qmpc_x_flight_command_t, offsets taken from cffi (no layout guess)."""
        t, real = self._tag, self._dtype
        n = len(self._c_cmd.axis[0].jerk)

        def struct(ctype: str, fields: list[tuple[str, object]]) -> np.dtype:
            return np.dtype({"names": [f for f, _ in fields], "formats": [f for _, f in fields],
                             "offsets": [ffi.offsetof(ctype, f) for f, _ in fields],
                             "itemsize": ffi.sizeof(ctype)})

        axis = struct(f"qmpc_{t}_axis_result_t",
                      [("jerk", (real, n)), ("position", (real, n)), ("velocity", (real, n)),
                       ("acceleration", (real, n)), ("iterations", np.intc),
                       ("status", np.intc)])
        vtp = struct(f"qmpc_{t}_vtp_t", [("vtp", (real, 3)), ("cross_track", real),
                                         ("progress", real), ("mode", np.intc)])
        return struct(f"qmpc_{t}_flight_command_t",
                      [("thrust", real), ("body_rates", (real, 3)), ("jerk", (real, 3)),
                       ("acc_cmd", (real, 3)), ("vtp", vtp), ("axis", (axis, 3)),
                       ("status", np.intc), ("guidance_code", np.intc),
                       ("thrust_clamped", np.intc), ("rates_clamped", np.intc)])

    def _command(self, cmd, status: Status) -> Command:
        raw = np.frombuffer(ffi.buffer(cmd), dtype=self._cmd_dtype, count=1)[0]
        ax = raw["axis"]
        plans = {f: ax[f].astype(float) for f in ("jerk", "position", "velocity", "acceleration")}
        codes = ax["status"].tolist()
        axes = tuple(AxisSolution(_STATUS[codes[k]], plans["jerk"][k],
                                  plans["position"][k], plans["velocity"][k],
                                  plans["acceleration"][k], int(ax["iterations"][k]))
                     for k in range(3))
        vtp = raw["vtp"]
        return Command(float(raw["thrust"]), raw["body_rates"].astype(float),
                       raw["jerk"].astype(float), raw["acc_cmd"].astype(float),
                       vtp["vtp"].astype(float), float(vtp["cross_track"]),
                       float(vtp["progress"]), int(vtp["mode"]), axes, status,
                       bool(raw["thrust_clamped"]), bool(raw["rates_clamped"]))
