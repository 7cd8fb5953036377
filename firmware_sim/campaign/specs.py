"""What one campaign flight is: its airframe, path, start, wind, noise and model mismatch,
drawn from ``numpy.random.default_rng([seed, index])`` so that every flight is a pure function
of (campaign seed, flight index). Distributions: docs/campaign.md."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from quadmpc.vehicle import Vehicle

from ..scenarios import airframe

#: Path kinds, assigned round-robin by flight index (index % 6), so any prefix of the
#: campaign is balanced across kinds.
KINDS = ("line", "circle", "sine", "polyline_open", "polyline_closed", "parametric")
ALTITUDE = 10.0           # m, nominal path altitude (the sim has no ground)
ORIGIN_SPREAD = 100.0     # m, path origins uniform in [-spread, spread]^2
#: Rate lags shorter than this are flown as 0 (ideal rates). The plant integrates the lag
#: with RK4 on 2 ms substeps, unstable for tau < h / 2.785 = 0.72 ms, so QuadrotorParams
#: rejects 0 < tau < sim_dt; a lag that short is indistinguishable from none at the 80 ms
#: control period.
RATE_LAG_MIN = 2.0e-3
RATE_LAG_MAX = 0.060      # s, rate-loop lag drawn in [0, RATE_LAG_MAX] (docs/flight.md §6.7)
DRAG_RANGE = (0.02, 0.5)  # 1/s, plant drag; > 0 so the plant's 0 -> 0.1 wind default never applies
#: thrust scale in [THRUST_HEADROOM * g / f_max, THRUST_SCALE_MAX] of the flight's airframe:
#: from a vehicle that keeps only 10 % of thrust above hover to 30 % over-thrust
THRUST_HEADROOM, THRUST_SCALE_MAX = 1.1, 1.3
#: Airframes (firmware_sim.scenarios.AIRFRAMES) of a campaign, assigned round-robin by
#: (index // len(KINDS)): every 24 consecutive flights fly each path kind on each airframe.
#: Pinned here, not taken from AIRFRAMES' order, so that a new airframe there does not
#: change the flights of an existing seed.
AIRFRAMES = ("report", "agile", "crazyflie", "slow")
#: the airframe name of flights flown with a vehicle given to the campaign (--vehicle)
CUSTOM_AIRFRAME = "custom"

@dataclass(frozen=True)
class FlightSpec:
    """Everything random about one flight (plain data: picklable, JSON-able)."""

    index: int
    seed: int
    airframe: str                # a name of scenarios.AIRFRAMES, or CUSTOM_AIRFRAME
    kind: str
    variant: str
    path: dict                   # constructor data for quadmpc.paths (see build_path)
    start_progress_m: float
    start_offset_m: float
    start_direction: tuple       # unit vector normal to the path tangent at start_progress
    wind_mean_mps: float
    wind_heading_deg: float
    gust_std_mps: float
    gust_tau_s: float
    wind_seed: int
    noise_scale: float
    noise_seed: int
    thrust_scale: float
    rate_lag_tau_s: float
    drag_coeff: float
    derived: dict = field(default_factory=dict)   # descriptive (length, curvature, ...)


def _heading(rng) -> np.ndarray:
    h = rng.uniform(0.0, 2.0 * math.pi)
    return np.array([math.cos(h), math.sin(h), 0.0])


def _rot(heading: float, xy):
    c, s = math.cos(heading), math.sin(heading)
    return c * xy[0] - s * xy[1], s * xy[0] + c * xy[1]


def _path_data(kind: str, rng) -> tuple[str, dict]:
    ox, oy = rng.uniform(-ORIGIN_SPREAD, ORIGIN_SPREAD, 2)
    origin = [float(ox), float(oy), ALTITUDE]
    if kind == "line":
        d = _heading(rng)
        climb = math.radians(rng.uniform(-10.0, 10.0))
        d = [d[0] * math.cos(climb), d[1] * math.cos(climb), math.sin(climb)]
        return "line", {"start": origin, "direction": d, "length": float(rng.uniform(60, 150))}
    if kind == "circle":
        cw = bool(rng.integers(2))
        return ("cw" if cw else "ccw"), {"center": origin, "radius": float(rng.uniform(20, 60)),
                                         "clockwise": cw}
    if kind == "sine":
        return "sine", {"start": origin, "direction": _heading(rng).tolist(),
                        "amplitude": float(rng.uniform(1.0, 10.0)),
                        "wavelength": float(rng.uniform(20.0, 80.0)), "length": 150.0}
    if kind == "polyline_open":
        n = int(rng.integers(4, 9))
        h = rng.uniform(0.0, 2.0 * math.pi)
        pts = [origin]
        for _ in range(n - 1):
            seg = rng.uniform(15.0, 40.0)
            p = pts[-1]
            pts.append([p[0] + seg * math.cos(h), p[1] + seg * math.sin(h),
                        p[2] + float(rng.uniform(-2.0, 2.0))])
            h += math.radians(rng.uniform(-135.0, 135.0))
        return "open", {"points": [[float(c) for c in p] for p in pts], "closed": False}
    if kind == "polyline_closed":
        n = int(rng.integers(4, 9))
        # star-shaped polygon: sorted angles with a minimum gap, random radii -> simple polygon
        gaps = rng.uniform(0.5, 1.5, n)
        ang = np.cumsum(gaps / gaps.sum() * 2.0 * math.pi) + rng.uniform(0, 2 * math.pi)
        rad = rng.uniform(15.0, 45.0, n)
        dz = rng.uniform(-2.0, 2.0, n)
        pts = [[origin[0] + r * math.cos(a), origin[1] + r * math.sin(a), ALTITUDE + z]
               for a, r, z in zip(ang, rad, dz)]
        return "closed", {"points": [[float(c) for c in p] for p in pts], "closed": True}
    if kind == "parametric":
        if rng.integers(2) == 0:
            variant = "figure8"          # (a sin t, b sin t cos t): curvature <= a / b^2
            a, b, phase = rng.uniform(20.0, 50.0), rng.uniform(15.0, 40.0), 0.0
        else:
            # (a sin(3t + phase), b sin 2t): curvature up to ~9 a / b^2 at phase 0; the curve
            # degenerates (cusps) at phase pi/4 and 3pi/4, so stay within pi/16 of 0
            variant = "lissajous32"
            a = rng.uniform(30.0, 50.0)
            b = a * rng.uniform(0.7, 1.0)
            phase = rng.uniform(-math.pi / 16, math.pi / 16)
        return variant, {"curve": variant, "center": origin, "a": float(a), "b": float(b),
                         "heading": float(rng.uniform(0.0, 2.0 * math.pi)),
                         "phase": float(phase), "dz": float(rng.uniform(0.0, 2.0)),
                         "samples": 512}
    raise ValueError(f"unknown path kind {kind!r}")


def _curve(data: dict):
    a, b, dz, hd, ph = data["a"], data["b"], data["dz"], data["heading"], data["phase"]
    cx, cy, cz = data["center"]
    if data["curve"] == "figure8":
        def local(t):
            return a * math.sin(t), b * math.sin(t) * math.cos(t), dz * math.sin(t)
    else:  # 3:2 Lissajous
        def local(t):
            return a * math.sin(3.0 * t + ph), b * math.sin(2.0 * t), dz * math.sin(t)

    def func(t):
        x, y, z = local(t)
        x, y = _rot(hd, (x, y))
        return (cx + x, cy + y, cz + z)
    return func


def build_path(kind: str, data: dict):
    """quadmpc.paths object for one spec's path data."""
    from quadmpc import paths

    if kind == "line":
        return paths.Line(data["start"], data["direction"], data["length"])
    if kind == "circle":
        return paths.Circle(data["center"], data["radius"], data["clockwise"])
    if kind == "sine":
        return paths.Sine(data["start"], data["direction"], data["amplitude"],
                          data["wavelength"], data["length"])
    if kind in ("polyline_open", "polyline_closed"):
        return paths.Polyline(data["points"], closed=data["closed"])
    if kind == "parametric":
        return paths.Parametric(_curve(data), 0.0, 2.0 * math.pi, data["samples"])
    raise ValueError(f"unknown path kind {kind!r}")


def _describe(kind: str, data: dict, path) -> dict:
    out = {"path_length_m": float(path.length), "heading_deg": None, "radius_m": None,
           "amplitude_m": None, "wavelength_m": None, "n_waypoints": None,
           "closed": bool(path.closed), "curvature_max_per_m": None, "turn_max_deg": None}
    if "direction" in data:
        d = data["direction"]
        out["heading_deg"] = math.degrees(math.atan2(d[1], d[0])) % 360.0
    # steepest climb/descent of the path (circle and sine are horizontal)
    if kind == "line":
        d = data["direction"]
        out["grade_max_deg"] = math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1])))
    elif kind in ("circle", "sine"):
        out["grade_max_deg"] = 0.0
    else:
        pts = np.asarray(path.points)
        dp = np.diff(np.vstack([pts, pts[:1]]) if path.closed else pts, axis=0)
        dxy = np.hypot(dp[:, 0], dp[:, 1])
        keep = np.hypot(dxy, dp[:, 2]) > 0
        out["grade_max_deg"] = float(np.degrees(np.max(np.arctan2(np.abs(dp[keep, 2]),
                                                                  dxy[keep]))))
    if kind == "circle":
        out.update(radius_m=data["radius"], curvature_max_per_m=1.0 / data["radius"])
    elif kind == "line":
        out.update(curvature_max_per_m=0.0)
    elif kind == "sine":
        k = 2.0 * math.pi / data["wavelength"]
        out.update(amplitude_m=data["amplitude"], wavelength_m=data["wavelength"],
                   curvature_max_per_m=data["amplitude"] * k * k)
    else:
        pts = np.asarray(path.points)
        out["n_waypoints"] = int(len(pts))
        segs = np.diff(np.vstack([pts, pts[:1]]) if path.closed else pts, axis=0)
        segs = segs[np.linalg.norm(segs, axis=1) > 0]
        u = segs / np.linalg.norm(segs, axis=1)[:, None]
        pairs = zip(u, np.roll(u, -1, axis=0)) if path.closed else zip(u[:-1], u[1:])
        turns = [math.degrees(math.acos(float(np.clip(np.dot(p, q), -1.0, 1.0))))
                 for p, q in pairs]
        out["turn_max_deg"] = max(turns) if turns else 0.0
        if kind == "parametric":
            # curvature of the sampled curve: turn angle / mean adjacent segment length
            seg_len = np.linalg.norm(segs, axis=1)
            mean_len = 0.5 * (seg_len + np.roll(seg_len, -1))
            out["curvature_max_per_m"] = float(np.max(np.radians(turns) / mean_len))
    return out


def _tangent(path, s: float) -> np.ndarray:
    h = min(0.05, 0.25 * path.length)
    lo, hi = s - h, s + h
    if not path.closed:
        lo, hi = max(lo, 0.0), min(hi, path.length)
    t = np.asarray(path.point_at(hi)) - np.asarray(path.point_at(lo))
    n = np.linalg.norm(t)
    return t / n if n > 0 else np.array([1.0, 0.0, 0.0])


def airframe_of(index: int, airframes=AIRFRAMES) -> str:
    """The airframe of flight `index`: round-robin over blocks of len(KINDS) flights."""
    return airframes[(int(index) // len(KINDS)) % len(airframes)]


def thrust_scale_range(vehicle) -> tuple[float, float]:
    """[1.1 g / f_max, 1.3]: the thrust scales a flight of this vehicle is drawn from."""
    return THRUST_HEADROOM * vehicle.g / vehicle.f_max, THRUST_SCALE_MAX


def flight_spec(seed: int, index: int, L: float = 5.0, airframes=AIRFRAMES,
                vehicle=None) -> FlightSpec:
    """Draw flight `index` of campaign `seed` (a pure function of its arguments).

    ``airframes``: names of scenarios.AIRFRAMES, assigned round-robin (see airframe_of).
    ``vehicle``: a quadmpc.Vehicle (or its dict) that every flight flies instead (the
    airframe is then CUSTOM_AIRFRAME); its f_max and g set the thrust-scale range."""
    if vehicle is None:
        if not airframes:
            raise ValueError("airframes must name at least one airframe")
        name = airframe_of(index, tuple(airframes))
        veh = airframe(name)[0]
    else:
        name = CUSTOM_AIRFRAME
        veh = vehicle if isinstance(vehicle, Vehicle) else Vehicle.from_dict(vehicle)
    rng = np.random.default_rng([int(seed), int(index)])
    kind = KINDS[index % len(KINDS)]
    variant, data = _path_data(kind, rng)
    path = build_path(kind, data)
    # start: a point on the first 20 % of an open path (anywhere on a closed one), moved
    # off the path by U(0, L) m in a random direction normal to the tangent there
    frac = rng.uniform(0.0, 1.0 if path.closed else 0.2)
    s0 = float(frac * path.length)
    tan = _tangent(path, s0)
    d = rng.standard_normal(3)
    d -= np.dot(d, tan) * tan
    d /= np.linalg.norm(d)
    offset = float(rng.uniform(0.0, L))
    wind_mean = float(rng.uniform(0.0, 3.0))
    wind_heading = float(rng.uniform(0.0, 360.0))
    gust_std = float(rng.uniform(0.0, 2.0))
    gust_tau = float(rng.uniform(0.5, 5.0))
    noise_scale = float(rng.uniform(0.0, 2.0))
    thrust_scale = float(rng.uniform(*thrust_scale_range(veh)))
    rate_lag = float(rng.uniform(0.0, RATE_LAG_MAX))
    rate_lag = rate_lag if rate_lag >= RATE_LAG_MIN else 0.0
    drag = float(rng.uniform(*DRAG_RANGE))
    wind_seed, noise_seed = (int(x) for x in rng.integers(0, 2**31 - 1, 2))
    return FlightSpec(index=int(index), seed=int(seed), airframe=name, kind=kind,
                      variant=variant, path=data,
                      start_progress_m=s0, start_offset_m=offset,
                      start_direction=tuple(float(x) for x in d),
                      wind_mean_mps=wind_mean, wind_heading_deg=wind_heading,
                      gust_std_mps=gust_std, gust_tau_s=gust_tau, wind_seed=wind_seed,
                      noise_scale=noise_scale, noise_seed=noise_seed, thrust_scale=thrust_scale,
                      rate_lag_tau_s=rate_lag, drag_coeff=drag,
                      derived=_describe(kind, data, path))


def start_position(spec: FlightSpec, path) -> tuple:
    p = np.asarray(path.point_at(spec.start_progress_m), dtype=float)
    return tuple(float(x) for x in p + spec.start_offset_m * np.asarray(spec.start_direction))




def spec_dict(spec: FlightSpec) -> dict:
    return asdict(spec)
