"""Path descriptions followed by the NLGL guidance (docs/guidance.md).

Each class validates its arguments (``ValueError`` naming the argument) with the
same limits the C guidance enforces, and ``c_fields()`` returns plain Python
values mirroring the C struct ``qmpc_x_path_t`` field for field, so a binding
can fill it directly::

    kind        int     KIND_LINE / KIND_CIRCLE / KIND_SINE / KIND_POLYLINE
    origin      [3 floats]  line start, circle centre, sine start (else zeros)
    direction   [3 floats]  unit direction of travel (line, sine; else zeros)
    length      float   line length (math.inf = ray) or sine along-track length
    radius      float   circle radius
    clockwise   int     circle: 1 = clockwise seen from +z
    amplitude   float   sine amplitude
    wavelength  float   sine wavelength
    points      (n, 3) float64 C-contiguous array (empty (0, 3) unless polyline)
    count       int     number of points
    closed      int     1 for closed paths (the C reads it for polylines only)

``progress`` is arc length from the path start (as reported by the C guidance);
``length`` is the total arc length (``math.inf`` for an infinite line) and
``point_at(progress)`` gives the path point for plotting. Closed paths wrap
progress modulo their length; open paths clamp it to ``[0, length]``.
"""
from __future__ import annotations

import csv
import io
import math
import os
import re
import warnings
from typing import Callable, Sequence

import numpy as np

from ._native import lib as _lib
from .arguments import (ArgumentError, boolean, choice, integer, read_bounded, real, show,
                        vector)
from .status import PATH_KINDS

KIND_LINE = PATH_KINDS["line"]
KIND_CIRCLE = PATH_KINDS["circle"]
KIND_SINE = PATH_KINDS["sine"]
KIND_POLYLINE = PATH_KINDS["polyline"]

#: Limits of the C guidance (csrc/include/qmpc_p_path.h), read from the binding. The classes
#: check the float64 guidance's (the widest); float32 accepts less (``guidance_limits``,
#: ``guidance_problem``; docs/guidance.md, "Accepted sizes").
MAX_COORD = float(_lib.qmpc_f64_guidance_max_coord)
MIN_SIZE = float(_lib.qmpc_f64_guidance_min_size)
MAX_LENGTH = float(_lib.qmpc_f64_guidance_max_length)
SINE_MAX_SLOPE = float(_lib.qmpc_f64_sine_max_slope)
#: most waypoints of a Polyline. A Controller prepares its polyline (qmpc_<p>_path_prepare),
#: so a step costs the same on 10 or 10^6 points; the bound keeps the one-time O(count) work
#: (prepare, guidance init) and the points' memory in check.
MAX_POINTS = 1_000_000
#: largest waypoint file read (bytes)
MAX_CSV_BYTES = 64 * 2**20

__all__ = [
    "KIND_LINE", "KIND_CIRCLE", "KIND_SINE", "KIND_POLYLINE",
    "MAX_COORD", "MIN_SIZE", "MAX_LENGTH", "SINE_MAX_SLOPE", "MAX_POINTS",
    "Path", "Line", "Circle", "Sine", "Polyline", "Parametric", "load_waypoints_csv",
    "guidance_limits", "guidance_problem", "parse_number", "path_extent",
]


# --------------------------------------------------------------------------- numbers

_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE | re.ASCII)


def _show(text: str, limit: int = 40) -> str:
    """repr of a cell or option value, shortened for a one-line message."""
    return repr(text if len(text) <= limit else text[: limit - 3] + "...")


def parse_number(text: str) -> float:
    """A real number in plain decimal syntax (``-1.5``, ``2e-3``, ``.5``); ``nan``/``inf``
    parse (the caller refuses them by name). Python's ``float()`` also takes ``1_000`` and
    non-ASCII digits; files and options do not. Surrounding whitespace is ignored.
    ArgumentError (a ValueError): ``not a number: '...'``."""
    if not isinstance(text, str):
        raise ArgumentError("text", "a str", f"not a number: {show(text)} (text is parsed here)")
    t = text.strip()
    if _NUMBER.fullmatch(t) or _NON_FINITE.fullmatch(t):
        return float(t)
    raise ArgumentError("text", "a number in plain decimal syntax", f"not a number: {_show(t)}")


# --------------------------------------------------------------------------- precisions

def c_path_struct(ffi, types: str, fields: dict):
    """The C path struct (``<types>path_t`` of the binding ``ffi``) holding ``fields`` (a
    Path's ``c_fields()``, or the same keys), and the points array it points into: keep that
    alive as long as the struct. Nothing is checked here (``<types>path_check`` does)."""
    real = f"{types}real"
    dtype = np.float32 if ffi.sizeof(real) == 4 else np.float64
    pts = np.ascontiguousarray(fields["points"], dtype=dtype).reshape(-1, 3)
    points = ffi.new(f"{real}[{max(len(pts), 1)}][3]")
    if len(pts):
        ffi.memmove(points, ffi.from_buffer(pts), pts.nbytes)
    c_path = ffi.new(f"{types}path_t *")
    for name in ("kind", "length", "radius", "clockwise", "amplitude", "wavelength", "count",
                 "closed"):
        setattr(c_path, name, fields[name])
    c_path.corner_tolerance = float(fields.get("corner_tolerance", 0.0))
    c_path.origin = list(map(float, fields["origin"]))
    c_path.direction = list(map(float, fields["direction"]))
    c_path.points = points if fields["count"] else ffi.NULL
    return c_path, points


def guidance_limits(precision: str) -> dict:
    """The sizes the C guidance of ``precision`` accepts (m), read from the binding:
    ``max_coord`` (|coordinate|, radius, amplitude, line and sine lengths, L), ``min_size``
    (radius, wavelength, lengths, L) and ``max_length`` (a circle's lap, a polyline's total
    length)."""
    tag = {"float64": "f64", "float32": "f32"}[choice("precision", precision,
                                                       ("float64", "float32"))]
    return {name: float(getattr(_lib, f"qmpc_{tag}_guidance_{name}"))
            for name in ("max_coord", "min_size", "max_length")}


def path_extent(path: "Path") -> tuple[np.ndarray, np.ndarray, str]:
    """(lo, hi, what): a box (m, per axis) that holds every point of ``path``, as the C path
    check forms it (a line's two ends, a ray's start; a circle's centre +- radius; a sine's
    centre line from start to end +- |amplitude| along its lateral; every polyline point), and
    what bounds it, in words."""
    if isinstance(path, Line):
        a = path.start
        if not math.isfinite(path.length):
            return a.copy(), a.copy(), "the start of the ray"
        b = path.start + path.length * path.direction
        return np.minimum(a, b), np.maximum(a, b), "the line from its start to its end"
    if isinstance(path, Circle):
        r = np.array([path.radius, path.radius, 0.0])
        return path.center - r, path.center + r, "the circle's centre +- its radius"
    if isinstance(path, Sine):
        a, b = path.start, path.start + path.along_length * path.direction
        w = abs(path.amplitude) * np.abs(path.lateral)
        return (np.minimum(a, b) - w, np.maximum(a, b) + w,
                "the sine from its start to its end +- its amplitude")
    pts = np.asarray(path.points, dtype=np.float64)
    return pts.min(axis=0), pts.max(axis=0), "the points"


def guidance_problem(path: "Path", precision: str, L: float | None = None) -> str | None:
    """Why the C guidance of ``precision`` would refuse ``path`` (its sizes; a message naming
    the field, the value and both precisions' ranges), or None. With the lookahead ``L``
    also the path's whole extent padded by L (every point within L of the path inside the
    coordinate range: what the flight step checks, QMPC_ERR_PATH_EXTENT); without it the
    extent alone."""
    lim = guidance_limits(precision)
    wide = guidance_limits("float64")
    lo, hi, top = lim["min_size"], lim["max_coord"], lim["max_length"]

    def outside(name: str, value: float, low: float | None = lo, high: float = hi,
                wide_low: float | None = wide["min_size"],
                wide_high: float = wide["max_coord"]) -> str | None:
        if (low is not None and value < low) or value > high:
            rng = f"[{low:g}, {high:g}]" if low is not None else f"<= {high:g}"
            wrng = f"[{wide_low:g}, {wide_high:g}]" if wide_low is not None \
                else f"<= {wide_high:g}"
            return (f"{name} {value:g} m is outside what the {precision} guidance accepts "
                    f"({rng} m; float64: {wrng} m; docs/guidance.md, 'Accepted sizes')")
        return None

    def point(name: str, xyz) -> str | None:
        m = float(np.max(np.abs(np.asarray(xyz, dtype=np.float64))))
        return outside(f"{name} (largest |coordinate|)", m, None, hi, None, wide["max_coord"])

    checks: list[str | None] = []
    if isinstance(path, Line):
        checks = [point("start", path.start)]
        if math.isfinite(path.length):
            checks.append(outside("length", path.length))
    elif isinstance(path, Circle):
        checks = [point("center", path.center), outside("radius", path.radius),
                  outside("lap length 2*pi*radius", path.length, None, top, None,
                          wide["max_length"])]
    elif isinstance(path, Sine):
        checks = [point("start", path.start),
                  outside("amplitude", abs(path.amplitude), None, hi, None, wide["max_coord"]),
                  outside("wavelength", path.wavelength), outside("length", path.along_length)]
    elif isinstance(path, Polyline):
        big = np.max(np.abs(path.points), axis=1)
        i = int(np.argmax(big))
        if big[i] > hi:
            checks.append(f"points[{i}] {path.points[i].tolist()} is beyond |x| <= {hi:g} m, "
                          f"what the {precision} guidance accepts (float64: "
                          f"{wide['max_coord']:g} m)")
        checks.append(outside("total length of the points", path.length, lo, top,
                              wide["min_size"], wide["max_length"]))
    checks.append(_extent_problem(path, precision, hi, wide["max_coord"], L or 0.0))
    return next((c for c in checks if c), None)


def _extent_problem(path: "Path", precision: str, hi: float, wide_hi: float,
                    pad: float) -> str | None:
    lo_box, hi_box, what = path_extent(path)
    reach = np.maximum(np.abs(lo_box), np.abs(hi_box)) + pad
    k = int(np.argmax(reach))
    if reach[k] <= hi:
        return None
    axis = "xyz"[k]
    if isinstance(path, Polyline):
        i = int(np.argmax(np.abs(path.points[:, k])))
        what = f"points[{i}] {path.points[i].tolist()}"
    plus = f" plus the lookahead L = {pad:g} m" if pad > 0 else ""
    return (f"the path reaches |{axis}| = {reach[k] - pad:g} m ({what}){plus}: "
            f"{reach[k]:g} m is beyond the {precision} range |coordinate| <= {hi:g} m "
            f"(float64: {wide_hi:g} m); every point within L of the path must lie inside it "
            f"(docs/guidance.md, 'Accepted sizes')")


# --------------------------------------------------------------------------- validation

def _finite(name: str, value) -> float:
    return real(name, value)


def _size(name: str, value, allow_inf: bool = False) -> float:
    x = real(name, value, inf_ok=allow_inf)
    if x <= 0:
        raise ArgumentError(name, "> 0", f"{name} must be > 0, got {x}")
    if math.isinf(x):
        return x
    if not MIN_SIZE <= x <= MAX_COORD:
        raise ArgumentError(name, f"in [{MIN_SIZE}, {MAX_COORD}] m",
                            f"{name} must lie in [{MIN_SIZE}, {MAX_COORD}] m, got {x}")
    return x


def _vec3(name: str, value) -> np.ndarray:
    arr = vector(name, value, (3,))
    if np.any(np.abs(arr) > MAX_COORD):
        raise ArgumentError(name, f"|x| <= {MAX_COORD}",
                            f"{name} components must satisfy |x| <= {MAX_COORD}, got "
                            f"{arr.tolist()}")
    return arr.copy()


def _unit(name: str, value, horizontal: bool = False) -> np.ndarray:
    d = _vec3(name, value)
    n = float(np.linalg.norm(d))
    if n == 0.0:
        raise ArgumentError(name, "non-zero", f"{name} must be non-zero")
    if horizontal:
        nh = math.hypot(d[0], d[1])
        if nh == 0.0 or abs(d[2]) > 1e-9 * n:
            raise ArgumentError(name, "horizontal (z component 0)",
                                f"{name} must be horizontal (z component 0), got {d.tolist()}")
        return np.array([d[0] / nh, d[1] / nh, 0.0])
    return d / n


def _fields(kind: int, **kw) -> dict:
    fields = {
        "kind": int(kind),
        "origin": [0.0, 0.0, 0.0],
        "direction": [0.0, 0.0, 0.0],
        "length": 0.0,
        "radius": 0.0,
        "clockwise": 0,
        "amplitude": 0.0,
        "wavelength": 0.0,
        "points": np.zeros((0, 3), dtype=np.float64),
        "count": 0,
        "closed": 0,
        "arc": None,   # the arc-length table: qmpc_<p>_path_prepare fills it (Controller)
        "corner_tolerance": 0.0,   # POLYLINE: m (0 = the C default, 0.1 m)
    }
    fields.update(kw)
    return fields


# --------------------------------------------------------------------------- classes

class Path:
    """Common interface: ``kind``, ``closed``, ``length``, ``point_at``, ``c_fields``."""

    kind: int = 0
    closed: bool = False

    @property
    def length(self) -> float:  # pragma: no cover - overridden
        raise NotImplementedError

    def point_at(self, progress):
        """Path point(s) at arc length ``progress`` (scalar -> (3,), array -> (n, 3))."""
        if isinstance(progress, (np.ndarray, list, tuple)):
            s = vector("progress", progress, None)
        else:
            s = np.asarray(real("progress", progress))
        s = self._wrap(s)
        pts = self._points(np.atleast_1d(s))
        return pts[0] if s.ndim == 0 else pts.reshape(s.shape + (3,))

    def sample(self, n: int = 200, span: float | None = None) -> np.ndarray:
        """``n`` points evenly spaced in progress over the path (or over ``[0, span]``)."""
        n = integer("n", n, low=0, high=MAX_POINTS)
        if span is None and not math.isfinite(self.length):
            raise ArgumentError("span", "given for an infinite path",
                                "span must be given for an infinite path")
        total = self.length if span is None else real("span", span)
        return self.point_at(np.linspace(0.0, total, n))

    def _wrap(self, s: np.ndarray) -> np.ndarray:
        if self.closed:
            return np.mod(s, self.length)
        return np.clip(s, 0.0, self.length)

    def _points(self, s: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    def c_fields(self) -> dict:  # pragma: no cover - overridden
        raise NotImplementedError


class Line(Path):
    """Segment ``start + u * direction``, ``u in [0, length]``; ``length=inf`` is a ray.

    Open: the guidance hovers at the end point of a finite line.
    """

    kind = KIND_LINE

    def __init__(self, start, direction, length: float = math.inf):
        self.start = _vec3("start", start)
        self.direction = _unit("direction", direction)
        self._length = _size("length", length, allow_inf=True)

    @property
    def length(self) -> float:
        return self._length

    def _points(self, s):
        return self.start[None, :] + s[:, None] * self.direction[None, :]

    def c_fields(self) -> dict:
        return _fields(KIND_LINE, origin=self.start.tolist(), direction=self.direction.tolist(),
                       length=float(self._length))


class Circle(Path):
    """Loiter circle in the horizontal plane through ``center``; closed.

    Progress 0 is at ``center + (radius, 0, 0)``; travel is counter-clockwise seen
    from +z unless ``clockwise``.
    """

    kind = KIND_CIRCLE
    closed = True

    def __init__(self, center, radius: float, clockwise: bool = False):
        self.center = _vec3("center", center)
        self.radius = _size("radius", radius)
        self.clockwise = boolean("clockwise", clockwise)

    @property
    def length(self) -> float:
        return 2.0 * math.pi * self.radius

    def _points(self, s):
        th = s / self.radius * (-1.0 if self.clockwise else 1.0)
        out = np.empty((s.size, 3))
        out[:, 0] = self.center[0] + self.radius * np.cos(th)
        out[:, 1] = self.center[1] + self.radius * np.sin(th)
        out[:, 2] = self.center[2]
        return out

    def c_fields(self) -> dict:
        return _fields(KIND_CIRCLE, origin=self.center.tolist(), radius=float(self.radius),
                       clockwise=int(self.clockwise), closed=1)


class Sine(Path):
    """``start + u*along + A sin(2 pi u / wavelength) * (z x along)``, ``u in [0, length]``.

    ``length`` passed to the constructor is the along-track length (stored as
    ``along_length`` and passed to C); the ``length`` property is the arc length.
    """

    kind = KIND_SINE

    def __init__(self, start, direction, amplitude: float, wavelength: float, length: float):
        self.start = _vec3("start", start)
        self.direction = _unit("direction", direction, horizontal=True)
        self.amplitude = _finite("amplitude", amplitude)
        if abs(self.amplitude) > MAX_COORD:
            raise ArgumentError("amplitude", f"|A| <= {MAX_COORD}",
                                f"amplitude must satisfy |A| <= {MAX_COORD}, got "
                                f"{self.amplitude}")
        self.wavelength = _size("wavelength", wavelength)
        self.along_length = _size("length", length)
        self.k = 2.0 * math.pi / self.wavelength
        self.slope = abs(self.amplitude) * self.k
        if self.slope > SINE_MAX_SLOPE:
            raise ArgumentError(
                "amplitude", f"slope |A|*2*pi/wavelength <= {SINE_MAX_SLOPE}",
                f"amplitude/wavelength: slope |A|*2*pi/wavelength = {self.slope:.6g} exceeds "
                f"{SINE_MAX_SLOPE}")
        self.lateral = np.array([-self.direction[1], self.direction[0], 0.0])
        self._fourier()
        self._length = float(self.arc_length(self.along_length))

    def _fourier(self, n: int = 2048) -> None:
        # integrand sqrt(1 + a^2 cos^2(k t)) has period wavelength/2; its Fourier
        # cosine series (trapezoid rule = spectrally accurate for periodic data)
        # integrates term by term.
        t = np.arange(n) * (0.5 * self.wavelength / n)
        g = np.sqrt(1.0 + (self.slope * np.cos(self.k * t)) ** 2)
        coef = np.fft.rfft(g).real / n
        self._c0 = float(coef[0])
        m = np.arange(1, n // 2)
        self._cn = 2.0 * coef[1:n // 2]
        self._wn = 2.0 * self.k * m  # angular frequency of term m

    def arc_length(self, u):
        """Arc length from the start to along-track distance ``u`` (vectorised)."""
        u = np.asarray(real("u", u)) if not isinstance(u, (np.ndarray, list, tuple)) \
            else vector("u", u, None)
        uu = np.atleast_1d(u)
        ph = np.mod(uu, self.wavelength)[:, None] * self._wn[None, :]
        s = self._c0 * uu + (np.sin(ph) * (self._cn / self._wn)[None, :]).sum(axis=1)
        return s[0] if u.ndim == 0 else s.reshape(u.shape)

    def along_at(self, progress):
        """Inverse of ``arc_length`` (safeguarded Newton, ds/du >= 1)."""
        s = np.atleast_1d(np.asarray(real("progress", progress))
                          if not isinstance(progress, (np.ndarray, list, tuple))
                          else vector("progress", progress, None))
        lo = np.zeros_like(s)
        hi = np.full_like(s, self.along_length)
        u = np.clip(s / self._c0, lo, hi)
        for _ in range(60):
            f = self.arc_length(u) - s
            lo = np.where(f < 0, u, lo)
            hi = np.where(f > 0, u, hi)
            g = np.sqrt(1.0 + (self.slope * np.cos(self.k * np.mod(u, self.wavelength))) ** 2)
            un = u - f / g
            bad = (un <= lo) | (un >= hi)
            u = np.where(bad, 0.5 * (lo + hi), un)
        return u

    @property
    def length(self) -> float:
        return self._length

    def _points(self, s):
        u = self.along_at(s)
        y = self.amplitude * np.sin(self.k * np.mod(u, self.wavelength))
        return (self.start[None, :] + u[:, None] * self.direction[None, :]
                + y[:, None] * self.lateral[None, :])

    def c_fields(self) -> dict:
        return _fields(KIND_SINE, origin=self.start.tolist(), direction=self.direction.tolist(),
                       length=float(self.along_length), amplitude=float(self.amplitude),
                       wavelength=float(self.wavelength))


class Polyline(Path):
    """Waypoints joined by straight (3-D) segments; ``closed`` joins the last to the first.

    Consecutive duplicate points are kept (the C guidance skips zero-length
    segments); at least two distinct points are required. ``corner_tolerance`` (m, >= 0):
    the guidance passes within it of every corner, shortening its sphere and slowing as
    needed (docs/guidance.md, "Speed planning"); 0 means the C default, 0.1 m.
    """

    kind = KIND_POLYLINE
    dropped_duplicates = 0

    def __init__(self, points, closed: bool = False, corner_tolerance: float = 0.1):
        tol = real("corner_tolerance", corner_tolerance, inf_ok=True, nan_ok=True)
        if not (math.isfinite(tol) and 0.0 <= tol <= MAX_COORD):
            raise ArgumentError("corner_tolerance", f"finite and in [0, {MAX_COORD:g}] m",
                                f"corner_tolerance must be finite and in [0, {MAX_COORD:g}] m, "
                                f"got {show(corner_tolerance)}")
        self.corner_tolerance = tol
        closed = boolean("closed", closed)
        if isinstance(points, np.ndarray) and points.ndim == 2 and points.shape[0] > MAX_POINTS:
            raise ArgumentError("points", f"at most {MAX_POINTS} points",
                                f"points must hold at most {MAX_POINTS} points, got "
                                f"{points.shape[0]}")
        pts = vector("points", points, (-1, 3), inf_ok=True, nan_ok=True)
        if pts.shape[0] < 2:
            raise ArgumentError("points", "at least 2 points",
                                f"points must hold at least 2 points, got {pts.shape[0]}")
        if pts.shape[0] > MAX_POINTS:
            raise ArgumentError("points", f"at most {MAX_POINTS} points",
                                f"points must hold at most {MAX_POINTS} points, got "
                                f"{pts.shape[0]}")
        bad = ~np.all(np.isfinite(pts), axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise ArgumentError("points", "finite", f"points[{i}] is not finite: "
                                                    f"{pts[i].tolist()}")
        big = np.any(np.abs(pts) > MAX_COORD, axis=1)
        if big.any():
            i = int(np.argmax(big))
            raise ArgumentError("points", f"|x| <= {MAX_COORD}",
                                f"points[{i}] exceeds |x| <= {MAX_COORD}: {pts[i].tolist()}")
        if np.all(pts == pts[0]):
            raise ArgumentError("points", "at least 2 distinct points",
                                "points must contain at least 2 distinct points")
        self.points = np.ascontiguousarray(pts)
        self.closed = bool(closed)
        ends = np.roll(self.points, -1, axis=0) if self.closed else self.points[1:]
        self._a = self.points[: len(ends)]
        self._b = ends
        seg = np.linalg.norm(self._b - self._a, axis=1)
        self._seg = seg
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])
        if self._cum[-1] < MIN_SIZE:
            raise ArgumentError("points", f"a total length >= {MIN_SIZE} m",
                                f"points: total length {self._cum[-1]} is below {MIN_SIZE} m")
        if self._cum[-1] > MAX_LENGTH:
            raise ArgumentError("points", f"a total length <= {MAX_LENGTH:g} m",
                                f"points: total length {self._cum[-1]:g} m exceeds "
                                f"{MAX_LENGTH:g} m")

    @property
    def length(self) -> float:
        return float(self._cum[-1])

    def _points(self, s):
        keep = np.nonzero(self._seg > 0)[0]
        cum0 = self._cum[keep]
        i = np.clip(np.searchsorted(cum0, s, side="right") - 1, 0, len(keep) - 1)
        j = keep[i]
        t = np.clip((s - self._cum[j]) / self._seg[j], 0.0, 1.0)
        return self._a[j] + t[:, None] * (self._b[j] - self._a[j])

    def c_fields(self) -> dict:
        return _fields(KIND_POLYLINE, points=self.points.copy(), count=int(len(self.points)),
                       closed=int(self.closed), corner_tolerance=self.corner_tolerance)


class Parametric(Polyline):
    """Samples ``func: R -> R^3`` at ``samples`` evenly spaced ``t in [t0, t1]`` into a polyline.

    Closed when ``func(t0)`` and ``func(t1)`` coincide (within 1e-9 of the path
    extent); the duplicate closing sample is then dropped.
    """

    def __init__(self, func: Callable[[float], Sequence[float]], t0: float, t1: float,
                 samples: int = 256):
        if not callable(func):
            raise ArgumentError("func", "callable", f"func must be callable, got {show(func)}")
        t0 = _finite("t0", t0)
        t1 = _finite("t1", t1)
        if not t1 > t0:
            raise ArgumentError("t1", "> t0", f"t1 must be > t0, got t0={t0}, t1={t1}")
        # the size is checked before anything of it is allocated
        samples = integer("samples", samples, low=2, high=MAX_POINTS)
        ts = np.linspace(t0, t1, samples)
        pts = np.empty((len(ts), 3))
        for i, t in enumerate(ts):
            try:
                p = vector("func", func(float(t)), (3,), inf_ok=True, nan_ok=True)
            except ArgumentError as exc:
                raise ArgumentError("func", "a finite real 3-vector",
                                    f"func({t!r}) did not return a real 3-vector: {exc}") \
                    from None
            if not np.all(np.isfinite(p)):
                raise ArgumentError("func", "a finite real 3-vector",
                                    f"func({t!r}) must return a finite 3-vector, got "
                                    f"{p.tolist()}")
            pts[i] = p
        with np.errstate(over="ignore", invalid="ignore"):     # samples beyond the range
            extent = float(np.max(np.ptp(pts, axis=0)))
            closed = bool(np.linalg.norm(pts[-1] - pts[0]) <= 1e-9 * max(extent, 1.0))
        if closed:
            pts = pts[:-1]
        self.func, self.t0, self.t1, self.samples = func, t0, t1, samples
        try:
            super().__init__(pts, closed=closed)
        except ArgumentError as exc:     # the points are func's samples: func is the argument
            raise ArgumentError("func", exc.rule, f"func's samples on [t0, t1]: {exc}") \
                from None


def _bad_file(message: str) -> ArgumentError:
    return ArgumentError("path", "a waypoint CSV (header x,y,z; finite, in range)", message)


def load_waypoints_csv(path, closed: bool = False) -> Polyline:
    """Read waypoints from a CSV with header columns ``x,y,z`` (any order and case, extra
    columns ignored, a UTF-8 byte-order mark allowed).

    Values are plain decimal numbers (``parse_number``: no ``1_000``), finite and within the
    guidance range; each of x, y, z must appear once in the header. At most ``MAX_POINTS``
    rows and ``MAX_CSV_BYTES`` bytes. Consecutive duplicate points are dropped; their number
    is stored in the returned polyline's ``dropped_duplicates`` and reported with a warning.
    Raises ``ValueError`` naming the file, the row (1-based line number) and the problem.
    """
    name = os.fspath(path)
    rows: list[tuple[int, list[str]]] = []
    line = 1
    # at most MAX_CSV_BYTES + 1 bytes are read, from any file (a device, a pipe)
    data = read_bounded(name, MAX_CSV_BYTES, "a waypoint file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _bad_file(f"{name}: not UTF-8 text: {exc}") from None
    del data
    try:
        reader = csv.reader(io.StringIO(text, newline=""), strict=True)
        for row in reader:
            line = reader.line_num
            rows.append((line, row))
            if len(rows) > MAX_POINTS + 1 and any(c.strip() for c in row):
                raise _bad_file(f"{name}: row {line}: more than {MAX_POINTS} waypoints")
            line += 1
    except csv.Error as exc:
        raise _bad_file(f"{name}: row {line}: not CSV: {exc}") from None
    if not rows or not any(c.strip() for c in rows[0][1]):
        raise _bad_file(f"{name}: row 1: missing header (expected columns x,y,z)")
    first = rows[0][1]
    header = [c.strip().lower() for c in first]
    missing = [c for c in ("x", "y", "z") if c not in header]
    if missing:
        raise _bad_file(f"{name}: row 1: header lacks column(s) {', '.join(missing)} "
                        f"(got {[_show(c, 20) for c in first[:8]]})")
    twice = [c for c in ("x", "y", "z") if header.count(c) > 1]
    if twice:
        raise _bad_file(f"{name}: row 1: column(s) {', '.join(twice)} appear more than once "
                        f"in the header")
    cols = [header.index(c) for c in ("x", "y", "z")]
    pts: list[list[float]] = []
    for lineno, row in rows[1:]:
        if not any(c.strip() for c in row):
            continue  # blank line
        p = []
        for axis, col in zip("xyz", cols):
            if col >= len(row) or not row[col].strip():
                raise _bad_file(f"{name}: row {lineno}: missing value for column '{axis}'")
            cell = row[col].strip()
            try:
                x = parse_number(cell)
            except ValueError:
                raise _bad_file(f"{name}: row {lineno}: column '{axis}' is not a number: "
                                f"{_show(cell)}") from None
            if not math.isfinite(x):
                raise _bad_file(f"{name}: row {lineno}: column '{axis}' is not finite: "
                                f"{_show(cell)}")
            if abs(x) > MAX_COORD:
                raise _bad_file(f"{name}: row {lineno}: column '{axis}' exceeds |x| <= "
                                f"{MAX_COORD}: {_show(cell)}")
            p.append(x)
        pts.append(p)
    kept: list[list[float]] = []
    dropped = 0
    for p in pts:
        if kept and p == kept[-1]:
            dropped += 1
        else:
            kept.append(p)
    if len(kept) < 2:
        raise _bad_file(f"{name}: fewer than 2 distinct points ({len(pts)} data rows, "
                        f"{len(kept)} distinct)")
    try:
        poly = Polyline(kept, closed=closed)
    except ValueError as exc:
        raise _bad_file(f"{name}: {exc}") from None
    poly.dropped_duplicates = dropped
    poly.source = name
    if dropped:
        warnings.warn(f"{name}: dropped {dropped} duplicate consecutive point(s)", stacklevel=2)
    return poly
