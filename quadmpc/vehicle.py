"""Vehicle parameters -> per-axis box limits (report Sec. II.B, eqs. 5-11).

The derivation, the thrust-split rule and the jerk bound are written up in
docs/vehicle-limits.md.  Summary, with t = a - g_vec = (a_x, a_y, a_z + g) the
mass-normalized thrust vector and f = |t|:

* z box       a_min_z = f_min - g  <=  a_z  <=  a_max_z
* x, y boxes  |a_x|, |a_y| <= a_h
* split       2 a_h^2 = s (F^2 - g^2),  (a_max_z + g)^2 = g^2 + (1 - s)(F^2 - g^2)
              where s = horizontal_share and F = f_max (minus a tiny margin), so
              2 a_h^2 + (a_max_z + g)^2 = F^2 <= f_max^2.
* jerk box    |j_i| <= j_max = omega_max * f_min * 2 / (sqrt(3) + sqrt(2)),
              the exact worst case of sqrt(w1^2 + w2^2) = |j x t| / |t|^2
              over the jerk cube and all thrust vectors with t_z >= f_min.

Every derived bound is shrunk by a relative margin of 1e-9 so that the
guarantees survive floating-point rounding, not only exact arithmetic.
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from quadmpc.limits import AxisLimits

from .arguments import ArgumentError, choice, mapping, read_text, real, show

__all__ = ["Vehicle", "JERK_RATE_GAIN", "SAFETY_MARGIN", "YAW_RATE_DEFAULT", "YAW_ACCEL_DEFAULT"]

from ._native import lib as _lib
from .status import Error

#: sup of |j x t| / |t|^2 * f_min / j_max over the unit jerk cube and all t with
#: t_z >= f_min; attained at t = f_min * (-(sqrt(1.5) - 1), -(sqrt(1.5) - 1), 1),
#: j = j_max * (1, 1, 1) = (sqrt(3) + sqrt(2)) / 2.  See docs/vehicle-limits.md.  (The
#: cruder bound |j_perp| <= |j| <= sqrt(3) j_max gives sqrt(3) = 1.732 instead.)
#: Read from the C derivation, which is the one implementation.
JERK_RATE_GAIN: float = float(_lib.qmpc_f64_vehicle_jerk_rate_gain)

#: relative shrink applied to the derived bounds (float64) to absorb rounding error.
SAFETY_MARGIN: float = float(_lib.qmpc_f64_vehicle_margin)

#: default yaw limits, rad/s and rad/s^2 (45 deg/s, 60 deg/s^2: PX4's auto-mode yaw limits,
#: MPC_YAWRAUTO_MAX / MPC_YAWRAUTO_ACC), read from the C library. Yaw authority (rotor drag
#: torque) is far weaker than roll/pitch authority, so yaw gets limits of its own; a vehicle
#: whose omega_max is lower takes omega_max as its yaw-rate limit.
YAW_RATE_DEFAULT: float = float(_lib.qmpc_f64_vehicle_yaw_rate_default)
YAW_ACCEL_DEFAULT: float = float(_lib.qmpc_f64_vehicle_yaw_accel_default)

#: what a refusal of the C derivation means, for the vehicle's fields ({v}) and precision ({p})
_NO_ROOM = {
    Error.VEHICLE_NO_DESCENT:
        "Vehicle.f_min ({v.f_min}) is too close to g ({v.g}): after the safety margin of {p} "
        "the z box allows no downward acceleration (a_min_z >= 0: cannot descend from hover)",
    Error.VEHICLE_NO_CLIMB:
        "Vehicle.f_max ({v.f_max}) is too close to g ({v.g}): after the safety margin of {p} "
        "no thrust is left over hover, so there is no room for horizontal or climb "
        "acceleration",
    Error.VEHICLE_GRAVITY: "Vehicle.g ({v.g}) is not a positive finite number in {p}",
    Error.VEHICLE_THRUST: "Vehicle.f_min / f_max ({v.f_min}, {v.f_max}) do not satisfy "
                          "0 < f_min < g < f_max in {p}",
    Error.VEHICLE_RATE: "Vehicle.omega_max ({v.omega_max}) is not a positive finite number in {p}",
    Error.VEHICLE_SPEED: "Vehicle.v_max_xy / v_max_z ({v.v_max_xy}, {v.v_max_z}) are not positive "
                         "finite numbers in {p}",
    Error.VEHICLE_SHARE: "Vehicle.horizontal_share ({v.horizontal_share}) is not inside (0, 1) "
                         "in {p}",
    Error.VEHICLE_POSITION_BOX: "Vehicle position box p_min {v.p_min} / p_max {v.p_max} is "
                                "empty in {p}",
    Error.VEHICLE_NO_ROOM:
        "Vehicle limits leave no room in {p}: a derived bound is empty or not finite "
        "(f_min {v.f_min}, f_max {v.f_max}, omega_max {v.omega_max}, horizontal_share "
        "{v.horizontal_share}); move them into {p}'s range",
    Error.CONFIG_YAW_RATE_MAX: "Vehicle.yaw_rate_max ({v.yaw_rate_max}) is not a positive finite "
                               "number <= omega_max ({v.omega_max}) in {p}",
    Error.CONFIG_YAW_ACCEL_MAX: "Vehicle.yaw_accel_max ({v.yaw_accel_max}) is not a positive "
                                "finite number in {p}",
}

#: the field a refusal of the C derivation is about (the argument of Vehicle to change)
_REFUSED_FIELD = {Error.VEHICLE_NO_DESCENT: "f_min", Error.VEHICLE_NO_CLIMB: "f_max",
                  Error.VEHICLE_GRAVITY: "g", Error.VEHICLE_THRUST: "f_min",
                  Error.VEHICLE_RATE: "omega_max", Error.VEHICLE_SPEED: "v_max_xy",
                  Error.VEHICLE_SHARE: "horizontal_share", Error.VEHICLE_POSITION_BOX: "p_min",
                  Error.VEHICLE_NO_ROOM: "f_max", Error.CONFIG_YAW_RATE_MAX: "yaw_rate_max",
                  Error.CONFIG_YAW_ACCEL_MAX: "yaw_accel_max"}

_INF = math.inf


_refuse = ArgumentError


def _finite(name: str, value: Any) -> float:
    return real(name, value, label=f"Vehicle.{name}")


def _triple(name: str, value: Any) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ArgumentError(name, "a sequence of 3 numbers (x, y, z)",
                            f"Vehicle.{name} must be a sequence of 3 numbers (x, y, z), got "
                            f"{show(value)}")
    # each entry a real (infinite: unbounded on that axis), named by its index
    return tuple(real(name, v, inf_ok=True, label=f"Vehicle.{name}[{i}]")  # type: ignore[return-value]
                 for i, v in enumerate(value))


@dataclass(frozen=True)
class Vehicle:
    """Physical limits of the quadrotor; `axis_limits()` turns them into MPC boxes.

    f_min, f_max     mass-normalized thrust limits [m/s^2]; f_min > 0 (fixed-pitch
                     props), f_min < g < f_max.
    omega_max        limit on the roll/pitch body rate sqrt(w1^2 + w2^2) [rad/s].
    g                gravity [m/s^2], g_vec = (0, 0, -g).
    v_max_xy         speed limit per horizontal axis, |v_x|, |v_y| <= v_max_xy [m/s].
    v_max_z          vertical speed limit |v_z| <= v_max_z [m/s].
    p_min, p_max     position box per axis (x, y, z) [m]; +-inf means unbounded.
    horizontal_share s in (0, 1): fraction of the thrust budget left over after
                     hover, F^2 - g^2 (F ~= f_max), that is given to the horizontal
                     axes: 2 a_h^2 = s (F^2 - g^2).  The rest, (1 - s)(F^2 - g^2),
                     raises the climb limit: (a_max_z + g)^2 = g^2 + (1 - s)(F^2 - g^2).
                     s -> 1 trades climb for lateral agility, s -> 0 the reverse.
    yaw_rate_max     limit on the yaw-rate command |w3| and on the rate the yaw reference
                     moves at [rad/s], 0 < yaw_rate_max <= omega_max; None (default): the
                     smaller of YAW_RATE_DEFAULT (45 deg/s) and omega_max.
    yaw_accel_max    limit on how fast w3 and the reference's rate change [rad/s^2], > 0;
                     default YAW_ACCEL_DEFAULT (60 deg/s^2).  Yaw authority is weak (rotor
                     drag torque), so yaw gets limits of its own and never takes roll/pitch
                     authority (docs/flight.md, "Yaw limits").
    """

    # The defaults are the report's simulated airframe (firmware_sim.scenarios "report"), so
    # Vehicle() flies the packaged N = 5 drop: omega_max 20 rad/s at f_min 5 m/s^2 gives
    # j_max 63.6 m/s^3, enough to brake inside the 0.4 s horizon (the earlier defaults, f_min 2
    # and omega_max 6, gave 7.6 and most steps INFEASIBLE).
    f_min: float = 5.0
    f_max: float = 20.0
    omega_max: float = 20.0
    g: float = 9.81
    v_max_xy: float = 3.0
    v_max_z: float = 2.0
    p_min: tuple[float, float, float] = (-_INF, -_INF, -_INF)
    p_max: tuple[float, float, float] = (_INF, _INF, _INF)
    horizontal_share: float = 0.5
    yaw_rate_max: float | None = None
    yaw_accel_max: float = YAW_ACCEL_DEFAULT

    # ------------------------------------------------------------------ checks
    def __post_init__(self) -> None:
        if self.yaw_rate_max is None:
            omega = _finite("omega_max", self.omega_max)
            object.__setattr__(self, "yaw_rate_max", min(YAW_RATE_DEFAULT, omega))
        for name in ("f_min", "f_max", "omega_max", "g", "v_max_xy", "v_max_z", "horizontal_share",
                     "yaw_rate_max", "yaw_accel_max"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        object.__setattr__(self, "p_min", _triple("p_min", self.p_min))
        object.__setattr__(self, "p_max", _triple("p_max", self.p_max))

        if self.g <= 0:
            raise _refuse("g", "> 0", f"Vehicle.g must be > 0 (gravity points along -z), got "
                                      f"{self.g}")
        if self.f_min <= 0:
            raise _refuse(
                "f_min", "> 0",
                f"Vehicle.f_min must be > 0, got {self.f_min}: fixed-pitch propellers "
                "cannot produce zero or reverse thrust, and f_min > 0 is what keeps the "
                "thrust direction (attitude) defined")
        if self.f_max <= self.f_min:
            raise _refuse(
                "f_max", "> f_min",
                f"Vehicle.f_max ({self.f_max}) must be > f_min ({self.f_min}): the thrust range "
                "is empty")
        if self.f_min >= self.g:
            raise _refuse(
                "f_min", "< g",
                f"Vehicle.f_min ({self.f_min}) must be < g ({self.g}): with f_min >= g the "
                "minimum thrust already cancels gravity, so the vehicle cannot hover or "
                "accelerate downward (a_min_z = f_min - g >= 0)")
        if self.f_max <= self.g:
            raise _refuse(
                "f_max", "> g",
                f"Vehicle.f_max ({self.f_max}) must be > g ({self.g}): the vehicle cannot "
                "hover, let alone climb or accelerate sideways")
        if self.omega_max <= 0:
            raise _refuse(
                "omega_max", "> 0",
                f"Vehicle.omega_max must be > 0, got {self.omega_max}: with no body rate the "
                "thrust direction cannot change, so the jerk limit would be 0")
        for name in ("v_max_xy", "v_max_z"):
            if getattr(self, name) <= 0:
                raise _refuse(
                    name, "> 0",
                    f"Vehicle.{name} must be > 0, got {getattr(self, name)}: a zero speed "
                    "limit pins the vehicle in place")
        if not 0.0 < self.horizontal_share < 1.0:
            raise _refuse(
                "horizontal_share", "strictly between 0 and 1",
                f"Vehicle.horizontal_share must be strictly between 0 and 1, got "
                f"{self.horizontal_share}: 0 leaves no horizontal acceleration, 1 leaves "
                "no climb acceleration")
        if not 0.0 < self.yaw_rate_max <= self.omega_max:
            raise _refuse(
                "yaw_rate_max", "> 0 and <= omega_max",
                f"Vehicle.yaw_rate_max must be > 0 and <= omega_max ({self.omega_max}), got "
                f"{self.yaw_rate_max}: yaw authority is the weaker one, so yaw never gets more "
                "rate than roll and pitch")
        if self.yaw_accel_max <= 0:
            raise _refuse(
                "yaw_accel_max", "> 0",
                f"Vehicle.yaw_accel_max must be > 0, got {self.yaw_accel_max}: with no yaw "
                "acceleration the yaw rate could never change")
        for i, axis in enumerate("xyz"):
            lo, hi = self.p_min[i], self.p_max[i]
            if lo == _INF or hi == -_INF:
                raise _refuse("p_min" if lo == _INF else "p_max", "a non-empty position box",
                              f"Vehicle position box on {axis} [{lo}, {hi}] is empty")
            if lo > hi:
                raise _refuse("p_min", "p_min <= p_max",
                              f"Vehicle.p_min[{i}] ({lo}) > p_max[{i}] ({hi}): position box on "
                              f"{axis} is empty")
        self._derive()  # rejects parameter sets that leave no room after the margin

    # --------------------------------------------------------------- derivation
    def _derive(self) -> tuple[float, float, float, float]:
        """(a_h, a_min_z, a_max_z, j_max) from the C derivation (float64; the same function
        firmware calls); ValueError if the limits leave no room after the margin."""
        lim = self._c_limits("float64")
        return -lim[0].a_min, lim[2].a_min, lim[2].a_max, lim[0].j_max

    def c_struct(self, ffi, types: str):
        """This vehicle as a <types>vehicle_t of a binding (types: e.g. "qmpc_f32_")."""
        v = ffi.new(f"{types}vehicle_t *")
        for name in ("f_min", "f_max", "omega_max", "g", "v_max_xy", "v_max_z",
                     "horizontal_share", "yaw_rate_max", "yaw_accel_max"):
            setattr(v, name, getattr(self, name))
        v.p_min, v.p_max = list(self.p_min), list(self.p_max)
        return v

    def refusal(self, code: int, precision: str) -> str:
        """What a QMPC_ERR_VEHICLE_* of the C derivation means for this vehicle."""
        return _NO_ROOM.get(Error(code), f"Vehicle limits refused in {precision}: "
                            f"{Error(code).name}").format(v=self, p=precision)

    def _c_limits(self, precision: str):
        from ._native import ffi, lib

        tag = {"float64": "f64", "float32": "f32"}[precision]
        out = ffi.new(f"qmpc_{tag}_axis_limits_t[3]")
        code = getattr(lib, f"qmpc_{tag}_vehicle_limits")(self.c_struct(ffi, f"qmpc_{tag}_"), out)
        if code != 0:
            raise ArgumentError(_REFUSED_FIELD.get(code, "vehicle"),
                                f"limits the {precision} derivation accepts",
                                self.refusal(code, precision))
        return [out[k] for k in range(3)]

    def axis_limits_for(self, precision: str) -> tuple[AxisLimits, AxisLimits, AxisLimits]:
        """The boxes derived in the instance's real type (float32 derives with a margin of
        its own rounding, so the guarantees hold for the values the float32 solver sees);
        ValueError if this vehicle does not fit that precision (e.g. omega_max 1e300)."""
        choice("precision", precision, ("float64", "float32"))
        lim = self._c_limits(precision)
        return tuple(AxisLimits(l.p_min, l.p_max, l.v_max, l.a_min, l.a_max, l.j_max)
                     for l in lim)  # noqa: E741

    def axis_limits(self) -> tuple[AxisLimits, AxisLimits, AxisLimits]:
        """Box limits (x, y, z).  Any a inside the three acceleration boxes has
        f_min <= |a - g_vec| <= f_max; any jerk inside the jerk boxes, at any such a,
        gives sqrt(w1^2 + w2^2) <= omega_max."""
        a_h, a_min_z, a_max_z, j_max = self._derive()
        x = AxisLimits(self.p_min[0], self.p_max[0], self.v_max_xy, -a_h, a_h, j_max)
        y = AxisLimits(self.p_min[1], self.p_max[1], self.v_max_xy, -a_h, a_h, j_max)
        z = AxisLimits(self.p_min[2], self.p_max[2], self.v_max_z, a_min_z, a_max_z, j_max)
        return x, y, z

    # ------------------------------------------------------------------- humans
    def describe(self) -> str:
        a_h, a_min_z, a_max_z, j_max = self._derive()
        tilt = math.degrees(math.atan2(math.hypot(a_h, a_h), a_max_z + self.g))
        lines = [
            f"Vehicle: thrust {self.f_min:g}..{self.f_max:g} m/s^2, g = {self.g:g} m/s^2, "
            f"omega_max = {self.omega_max:g} rad/s, horizontal_share = {self.horizontal_share:g}",
            f"  accel x, y : |a| <= {a_h:.4f} m/s^2",
            f"  accel z    : {a_min_z:.4f} <= a <= {a_max_z:.4f} m/s^2",
            f"  jerk x,y,z : |j| <= {j_max:.4f} m/s^3  (= omega_max * f_min / {JERK_RATE_GAIN:.4f})",
            f"  vel        : |v_xy| <= {self.v_max_xy:g}, |v_z| <= {self.v_max_z:g} m/s",
            f"  yaw        : |w3| <= {self.yaw_rate_max:g} rad/s, changing by at most "
            f"{self.yaw_accel_max:g} rad/s^2",
            f"  pos min    : {self.p_min}",
            f"  pos max    : {self.p_max}",
            f"  max tilt at the acceleration box corner: {tilt:.1f} deg",
        ]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.describe()

    # ------------------------------------------------------------------- config
    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict; infinite position bounds are written as null."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("p_min", "p_max"):
                v = [None if math.isinf(c) else c for c in v]
            out[f.name] = v
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Vehicle":
        """Build from a config mapping.  Missing keys take the defaults; unknown keys
        are rejected.  In p_min / p_max a null (None) entry means unbounded."""
        mapping("vehicle config", d, what="a mapping (JSON object)")
        known = {f.name for f in fields(cls)}
        # keys shown as typed when they are names, quoted (and cut) when not: one line
        unknown = sorted(str(k) if str(k).isidentifier() and len(str(k)) <= 40
                         else repr(str(k)[:40]) for k in d if k not in known)
        if unknown:
            raise ArgumentError(
                unknown[0], "a known vehicle config key",
                f"unknown vehicle config key(s): {', '.join(unknown)}; "
                f"allowed keys: {', '.join(sorted(known))}")
        kwargs = dict(d)
        for name, fill in (("p_min", -_INF), ("p_max", _INF)):
            if name in kwargs:
                v = kwargs[name]
                if isinstance(v, (list, tuple)):
                    kwargs[name] = tuple(fill if c is None else c for c in v)
        return cls(**kwargs)

    #: fields a vehicle *file* must give: together they decide whether the vehicle can fly
    #: the packaged horizon, and a file describes one airframe, so a partial file is refused
    #: instead of silently filled in from another airframe's numbers (the defaults). Optional in a file: g (9.81),
    #: horizontal_share (0.5), p_min / p_max (unbounded), yaw_rate_max / yaw_accel_max (the
    #: defaults above), and the metadata keys below.
    FILE_REQUIRED = ("f_min", "f_max", "omega_max", "v_max_xy", "v_max_z")
    #: metadata keys a vehicle file may carry (strings, not limits; ignored)
    FILE_METADATA = ("name", "description")
    #: largest vehicle file read (bytes)
    FILE_MAX_BYTES = 1 << 20

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> "Vehicle":
        """Load a vehicle file: a strict JSON object of the fields of `from_dict`, every one
        of ``FILE_REQUIRED`` included (schema: ``quadmpc sim --help``). Every problem is a
        ValueError naming the file and the field: invalid JSON, a duplicated key, nesting
        too deep, a number that is not finite (``NaN``, ``1e999``, 5,000 digits), a missing
        or unknown key, a limit the C derivation refuses."""
        name = os.fspath(path)
        # at most FILE_MAX_BYTES + 1 bytes are read, from any file (a device, a pipe)
        text = read_text(name, cls.FILE_MAX_BYTES, "a vehicle file", encoding="utf-8-sig")
        try:
            # integers as floats: every field is real, and int() refuses > 4300 digits
            data = json.loads(text, parse_int=float, object_pairs_hook=_unique_keys)
        except json.JSONDecodeError as exc:
            raise ArgumentError("path", "JSON", f"{name}: not valid JSON: {exc}") from None
        except RecursionError:
            raise ArgumentError("path", "JSON",
                                f"{name}: not valid JSON: nested too deeply") from None
        except _DuplicateKey as exc:
            raise ArgumentError("path", "each field once",
                                f"{name}: duplicate key {exc.args[0]!r} (each field once)") \
                from None
        try:
            if isinstance(data, Mapping):
                for key in cls.FILE_METADATA:
                    if key in data and not isinstance(data[key], str):
                        raise ArgumentError(key, "a string (metadata)",
                                            f"{key!r} must be a string (metadata), got "
                                            f"{type(data[key]).__name__}")
                data = {k: v for k, v in data.items() if k not in cls.FILE_METADATA}
                known = {f.name for f in fields(cls)}
                missing = [k for k in cls.FILE_REQUIRED if k not in data]
                # an unknown key first: it is often a misspelt required one
                if missing and all(k in known for k in data):
                    raise ArgumentError(
                        missing[0], "given in a vehicle file",
                        f"missing field(s) {', '.join(missing)}: a vehicle file gives every "
                        f"limit that decides whether it flies ({', '.join(cls.FILE_REQUIRED)}"
                        f"; optional: g, horizontal_share, p_min, p_max, yaw_rate_max, "
                        f"yaw_accel_max)")
            return cls.from_dict(data)
        except ValueError as exc:
            # the file is the argument of from_json; the rule is the field's
            raise ArgumentError("path", getattr(exc, "rule", "a valid vehicle"),
                                f"{name}: {exc}") from None


class _DuplicateKey(Exception):
    pass


def _unique_keys(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out
