"""Seeded robustness campaign: many closed-loop flights (closed_loop.fly) over random paths,
starts, wind, sensor noise and model mismatch, with per-flight records and aggregates.

Every flight is a pure function of (campaign seed, flight index) and the fixed campaign
settings (duration, lookahead, vehicle, precision): `flight_spec` draws all its random
parameters from ``numpy.random.default_rng([seed, index])``, so a flight can be re-run alone
and the results do not depend on the number of workers or on the order in which they finish.
See docs/campaign.md for the distributions and definitions.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field

import numpy as np

#: Path kinds, assigned round-robin by flight index (index % 6), so any prefix of the
#: campaign is balanced across kinds.
KINDS = ("line", "circle", "sine", "polyline_open", "polyline_closed", "parametric")
STATUSES = ("SOLVED", "INFEASIBLE", "MAX_ITER", "INVALID_INPUT")
CAPTURE_M = 1.0           # captured: cross-track below this at some step (default)
DIVERGE_FACTOR = 3.0      # diverged: cross-track > DIVERGE_FACTOR * L at any step
ALTITUDE = 10.0           # m, nominal path altitude (the sim has no ground)
ORIGIN_SPREAD = 100.0     # m, path origins uniform in [-spread, spread]^2
NOISE_NOMINAL = (0.01, 0.02, 0.05)   # pos, vel, acc std at noise_scale = 1 (as `quadmpc sim`)
#: Rate lags shorter than this are flown as 0 (ideal rates). The plant integrates the lag
#: with RK4 on 2 ms substeps, unstable for tau < h / 2.785 = 0.72 ms, so QuadrotorParams
#: rejects 0 < tau < sim_dt; a lag that short is indistinguishable from none at the 80 ms
#: control period.
RATE_LAG_MIN = 2.0e-3

#: CSV columns that measure the machine, not the flight (excluded from determinism checks).
TIMING_COLUMNS = ("step_time_median_us", "wall_time_s", "real_time_factor")

SPEC_COLUMNS = (
    "index", "kind", "variant", "path_length_m", "heading_deg", "radius_m", "amplitude_m",
    "wavelength_m", "n_waypoints", "closed", "curvature_max_per_m", "turn_max_deg",
    "grade_max_deg", "start_progress_m", "start_offset_m", "start_offset_z_m", "wind_mean_mps", "wind_heading_deg", "gust_std_mps",
    "gust_tau_s", "noise_scale", "thrust_scale", "rate_lag_tau_s", "wind_seed", "noise_seed",
)
RESULT_COLUMNS = (
    "steps", "sim_time_s", "initial_cross_track_m", "captured", "capture_time_s",
    "cross_track_rms_m", "cross_track_p95_m", "cross_track_max_m", "cross_track_max_any_m",
    "final_cross_track_m", "diverged", "path_completed", "nan_count",
    "thrust_limit_violations", "rate_limit_violations", "first_violation_t_s",
    "thrust_cmd_min", "thrust_cmd_max", "rate_cmd_max", "rate_cmd_rms",
    *(f"status_{s}" for s in STATUSES),
    "actuator_sat_thrust", "actuator_sat_rates", "error",
    *TIMING_COLUMNS,
)
COLUMNS = SPEC_COLUMNS + RESULT_COLUMNS


# --------------------------------------------------------------------------- flight spec

@dataclass(frozen=True)
class FlightSpec:
    """Everything random about one flight (plain data: picklable, JSON-able)."""

    index: int
    seed: int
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


def flight_spec(seed: int, index: int, L: float = 5.0) -> FlightSpec:
    """Draw flight `index` of campaign `seed` (a pure function of its arguments)."""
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
    thrust_scale = float(rng.uniform(0.9, 1.1))
    rate_lag = float(rng.uniform(0.0, 0.05))
    rate_lag = rate_lag if rate_lag >= RATE_LAG_MIN else 0.0
    wind_seed, noise_seed = (int(x) for x in rng.integers(0, 2**31 - 1, 2))
    return FlightSpec(index=int(index), seed=int(seed), kind=kind, variant=variant, path=data,
                      start_progress_m=s0, start_offset_m=offset,
                      start_direction=tuple(float(x) for x in d),
                      wind_mean_mps=wind_mean, wind_heading_deg=wind_heading,
                      gust_std_mps=gust_std, gust_tau_s=gust_tau, wind_seed=wind_seed,
                      noise_scale=noise_scale, noise_seed=noise_seed, thrust_scale=thrust_scale,
                      rate_lag_tau_s=rate_lag, derived=_describe(kind, data, path))


def start_position(spec: FlightSpec, path) -> tuple:
    p = np.asarray(path.point_at(spec.start_progress_m), dtype=float)
    return tuple(float(x) for x in p + spec.start_offset_m * np.asarray(spec.start_direction))


# --------------------------------------------------------------------------- one flight

@dataclass(frozen=True)
class Settings:
    seed: int = 0
    duration: float = 30.0
    L: float = 5.0
    precision: str = "float32"
    vehicle: dict | None = None   # quadmpc.Vehicle.to_dict(); None = quadmpc.cli.DEFAULT_VEHICLE
    cost: str | None = None       # closed_loop.fly(cost=...) if given; None = fly's default
    capture_m: float = CAPTURE_M


def _vehicle(settings: Settings):
    from quadmpc.vehicle import Vehicle

    if settings.vehicle is None:
        from quadmpc.cli import DEFAULT_VEHICLE
        return DEFAULT_VEHICLE()
    return Vehicle.from_dict(settings.vehicle)


def simulate(spec: FlightSpec, settings: Settings):
    """Fly one spec; returns (closed_loop.Flight, path)."""
    from .closed_loop import fly
    from .quadrotor import QuadrotorParams, SensorNoise, Wind

    vehicle = _vehicle(settings)
    path = build_path(spec.kind, spec.path)
    start = start_position(spec, path)
    h = math.radians(spec.wind_heading_deg)
    wind = Wind(mean=(spec.wind_mean_mps * math.cos(h), spec.wind_mean_mps * math.sin(h), 0.0),
                gust_std=spec.gust_std_mps, gust_tau=spec.gust_tau_s, seed=spec.wind_seed)
    ps, vs, as_ = (spec.noise_scale * x for x in NOISE_NOMINAL)
    noise = SensorNoise(pos_std=ps, vel_std=vs, acc_std=as_, seed=spec.noise_seed)
    params = QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                             omega_max=vehicle.omega_max, g=vehicle.g,
                             rate_lag_tau=spec.rate_lag_tau_s, thrust_scale=spec.thrust_scale)
    extra = {} if settings.cost is None else {"cost": settings.cost}
    flight = fly(path, vehicle, start, L=settings.L, duration=settings.duration,
                 precision=settings.precision, wind=wind, noise=noise, params=params, **extra)
    return flight, path


def _spec_fields(spec: FlightSpec) -> dict:
    rec = {"index": spec.index, "kind": spec.kind, "variant": spec.variant}
    rec.update(spec.derived)
    rec.update(start_progress_m=spec.start_progress_m, start_offset_m=spec.start_offset_m,
               start_offset_z_m=spec.start_offset_m * spec.start_direction[2],
               wind_mean_mps=spec.wind_mean_mps, wind_heading_deg=spec.wind_heading_deg,
               gust_std_mps=spec.gust_std_mps, gust_tau_s=spec.gust_tau_s,
               noise_scale=spec.noise_scale, thrust_scale=spec.thrust_scale,
               rate_lag_tau_s=spec.rate_lag_tau_s, wind_seed=spec.wind_seed,
               noise_seed=spec.noise_seed)
    return rec


def _finite_or_none(x):
    return float(x) if x is not None and math.isfinite(x) else None


def record_from_flight(spec: FlightSpec, settings: Settings, flight) -> dict:
    from .closed_loop import COLUMNS as ROW_COLUMNS

    s = flight.summary
    rec = _spec_fields(spec)
    ct = flight.rows[:, ROW_COLUMNS.index("cross_track")]
    # capture and the after-capture statistics are computed here, with the campaign's own
    # threshold, so that campaigns stay comparable when closed_loop's summary changes
    below = np.flatnonzero(ct < settings.capture_m)
    if below.size:
        cap_k = int(below[0])
        after = ct[cap_k:]
        cap_t = float(flight.rows[cap_k, 0])
        rms, p95, mx = (float(np.sqrt(np.mean(after ** 2))), float(np.percentile(after, 95)),
                        float(np.max(after)))
    else:
        cap_t = rms = p95 = mx = None
    max_any = float(np.max(ct)) if np.all(np.isfinite(ct)) else math.inf
    # commanded thrust / roll-pitch rate extremes, and the first step outside the limits
    # (the same test, tolerances included, as closed_loop.fly's violation counters)
    veh = _vehicle(settings)
    thrust = flight.rows[:, ROW_COLUMNS.index("thrust")]
    rate = np.hypot(flight.rows[:, ROW_COLUMNS.index("wx")], flight.rows[:, ROW_COLUMNS.index("wy")])
    bad = np.flatnonzero((thrust < veh.f_min - 1e-6) | (thrust > veh.f_max + 1e-6)
                         | (rate > veh.omega_max * (1 + 1e-6)))
    counts = s["solver_status_counts"]
    rec.update(
        steps=s["steps"], sim_time_s=s["sim_time_s"], initial_cross_track_m=float(ct[0]),
        captured=cap_t is not None, capture_time_s=cap_t,
        cross_track_rms_m=rms, cross_track_p95_m=p95, cross_track_max_m=mx,
        cross_track_max_any_m=max_any, final_cross_track_m=float(ct[-1]),
        diverged=bool(max_any > DIVERGE_FACTOR * settings.L or s["nan_count"] > 0),
        path_completed=bool(s["path_completed"]), nan_count=s["nan_count"],
        thrust_limit_violations=s["thrust_limit_violations"],
        rate_limit_violations=s["rate_limit_violations"],
        first_violation_t_s=float(flight.rows[bad[0], 0]) if bad.size else None,
        thrust_cmd_min=float(np.min(thrust)), thrust_cmd_max=float(np.max(thrust)),
        rate_cmd_max=float(np.max(rate)), rate_cmd_rms=float(np.sqrt(np.mean(rate ** 2))),
        **{f"status_{k}": int(counts.get(k, 0)) for k in STATUSES},
        actuator_sat_thrust=int(s["actuator_saturations"]["thrust"]),
        actuator_sat_rates=int(s["actuator_saturations"]["rates"]),
        error="",
        step_time_median_us=s["solve_time_median_us"], wall_time_s=s["wall_time_s"],
        real_time_factor=s["real_time_factor"],
    )
    return rec


def fly_record(settings: Settings, index: int):
    """(record, Flight or None) for flight `index`. Never raises: an exception inside the
    flight becomes a record with `error` set (counted as diverged and as a failure)."""
    spec = flight_spec(settings.seed, index, settings.L)
    wall0 = time.perf_counter()
    try:
        flight, _ = simulate(spec, settings)
        return record_from_flight(spec, settings, flight), flight
    except Exception as exc:  # noqa: BLE001 - a campaign must survive any single flight
        rec = {c: None for c in RESULT_COLUMNS}
        rec.update(_spec_fields(spec))
        rec.update(captured=False, diverged=True, path_completed=False,
                   error=f"{type(exc).__name__}: {exc}",
                   wall_time_s=time.perf_counter() - wall0)
        return rec, None


def run_flight(task) -> dict:
    """Worker entry point: task = (Settings, index) -> record."""
    settings, index = task
    return fly_record(settings, index)[0]


# --------------------------------------------------------------------------- campaign

def run_campaign(settings: Settings, flights: int, workers: int | None = None,
                 progress: bool = True, indices=None):
    """Run flights 0..flights-1 (or `indices`); returns (records sorted by index, wall s)."""
    from tqdm import tqdm

    # import the simulation (and the compiled controller) once, before forking: every worker
    # then flies the same loaded code, even if the sources or the extension change meanwhile
    from . import closed_loop  # noqa: F401

    idx = list(range(int(flights))) if indices is None else [int(i) for i in indices]
    workers = max(1, int(workers or os.cpu_count() or 1))
    tasks = [(settings, i) for i in idx]
    records = []
    wall0 = time.perf_counter()
    with tqdm(total=len(tasks), desc="campaign", unit="flight", disable=not progress,
              smoothing=0.05) as bar:
        if workers == 1 or len(tasks) <= 1:
            for t in tasks:
                records.append(run_flight(t))
                bar.update(1)
        else:
            import multiprocessing as mp

            # small chunks: the bar moves and the two cores stay balanced at the tail
            chunk = max(1, min(8, len(tasks) // (workers * 16)))
            with mp.get_context().Pool(workers) as pool:
                for rec in pool.imap_unordered(run_flight, tasks, chunksize=chunk):
                    records.append(rec)
                    bar.update(1)
    wall = time.perf_counter() - wall0
    records.sort(key=lambda r: r["index"])
    return records, wall


def _pct(values, qs=(5, 25, 50, 75, 90, 95, 99)) -> dict:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0}
    out = {"n": int(v.size), "mean": float(v.mean()), "min": float(v.min()),
           "max": float(v.max())}
    out.update({f"p{q}": float(np.percentile(v, q)) for q in qs})
    return out


def _group(records) -> dict:
    n = len(records)
    ok = [r for r in records if not r["error"]]
    captured = [r for r in records if r["captured"]]
    status = {s: int(sum(r[f"status_{s}"] or 0 for r in records)) for s in STATUSES}
    steps = sum(status.values())
    return {
        "flights": n,
        "errors": n - len(ok),
        "captured": len(captured),
        "capture_rate": len(captured) / n if n else None,
        "capture_time_s": _pct([r["capture_time_s"] for r in captured]),
        "cross_track_rms_m": _pct([r["cross_track_rms_m"] for r in captured]),
        "cross_track_p95_m": _pct([r["cross_track_p95_m"] for r in captured]),
        "cross_track_max_m": _pct([r["cross_track_max_m"] for r in captured]),
        "rate_cmd_rms": _pct([r["rate_cmd_rms"] for r in records]),
        "thrust_cmd_min": min((r["thrust_cmd_min"] for r in records
                               if r["thrust_cmd_min"] is not None), default=None),
        "thrust_cmd_max": max((r["thrust_cmd_max"] for r in records
                               if r["thrust_cmd_max"] is not None), default=None),
        "rate_cmd_max": max((r["rate_cmd_max"] for r in records
                             if r["rate_cmd_max"] is not None), default=None),
        "diverged": int(sum(bool(r["diverged"]) for r in records)),
        "diverged_indices": [r["index"] for r in records if r["diverged"]],
        "path_completed": int(sum(bool(r["path_completed"]) for r in records)),
        "nan_count": int(sum(r["nan_count"] or 0 for r in records)),
        "thrust_limit_violations": int(sum(r["thrust_limit_violations"] or 0 for r in records)),
        "rate_limit_violations": int(sum(r["rate_limit_violations"] or 0 for r in records)),
        "status_counts": status,
        "infeasible_fraction": status["INFEASIBLE"] / steps if steps else None,
        "flights_with_max_iter": int(sum((r["status_MAX_ITER"] or 0) > 0 for r in records)),
        "actuator_saturations": {
            "thrust": int(sum(r["actuator_sat_thrust"] or 0 for r in records)),
            "rates": int(sum(r["actuator_sat_rates"] or 0 for r in records))},
        "steps": steps,
    }


def controller_source() -> dict:
    """Identify the controller that flew: sha256 of the generated C (what the extension is
    built from) and, best effort, the git commit and whether the tree had local changes."""
    import hashlib
    import subprocess

    import quadmpc

    root = os.path.dirname(os.path.dirname(os.path.abspath(quadmpc.__file__)))
    gen = os.path.join(root, "generated")
    h = hashlib.sha256()
    if os.path.isdir(gen):
        for name in sorted(os.listdir(gen)):
            if name.endswith((".c", ".h")):
                h.update(name.encode())
                with open(os.path.join(gen, name), "rb") as fh:
                    h.update(fh.read())
    out = {"root": root, "generated_sha256": h.hexdigest(), "git_commit": None,
           "git_dirty": None}
    try:
        run = lambda *a: subprocess.run(["git", "-C", root, *a], capture_output=True,  # noqa
                                        text=True, timeout=10, check=True).stdout.strip()
        if run("rev-parse", "--show-toplevel") == root:
            out["git_commit"] = run("rev-parse", "HEAD")
            out["git_dirty"] = bool(run("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def aggregate(records, settings: Settings, wall: float, workers: int, command: str = "") -> dict:
    sim_time = float(sum(r["sim_time_s"] or 0.0 for r in records))
    flight_wall = float(sum(r["wall_time_s"] or 0.0 for r in records))
    agg = {
        "command": command,
        "seed": settings.seed, "flights": len(records), "duration_s": settings.duration,
        "lookahead_m": settings.L, "precision": settings.precision, "cost": settings.cost,
        "capture_m": settings.capture_m,
        "vehicle": _vehicle(settings).to_dict(),
        "controller_source": controller_source(),
        "workers": workers, "wall_time_s": wall, "sim_time_s": sim_time,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "real_time_factor_per_core": sim_time / flight_wall if flight_wall > 0 else None,
        "step_time_median_us": _pct([r["step_time_median_us"] for r in records]),
        "definitions": {
            "captured": f"cross-track < {settings.capture_m:g} m at some control step",
            "capture_time_s": "time of the first such step",
            "cross_track_after_capture": "rms / p95 / max over the steps from capture on",
            "diverged": f"cross-track > {DIVERGE_FACTOR:g} * L = {DIVERGE_FACTOR * settings.L:g}"
                        " m at any step (starts are <= L off the path), or NaN, or an"
                        " exception",
            "commanded_limit_violation": "commanded thrust outside [f_min, f_max] or "
                                         "|(w1, w2)| > omega_max (before the plant saturates)",
        },
        "all": _group(records),
        "by_kind": {k: _group([r for r in records if r["kind"] == k]) for k in KINDS
                    if any(r["kind"] == k for r in records)},
    }
    a = agg["all"]
    agg["failed"] = bool(a["nan_count"] or a["thrust_limit_violations"]
                         or a["rate_limit_violations"] or a["errors"])
    return agg


# --------------------------------------------------------------------------- outputs

def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def csv_text(records) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in records:
        w.writerow([_fmt(r.get(c)) for c in COLUMNS])
    return buf.getvalue()


def _f(x, spec=".2f"):
    return "–" if x is None else format(x, spec)


def markdown(agg) -> str:
    lines = [
        f"Campaign: {agg['flights']} flights × {agg['duration_s']:g} s, seed {agg['seed']}, "
        f"L = {agg['lookahead_m']:g} m, {agg['precision']}, {agg['workers']} workers, "
        f"wall {agg['wall_time_s']:.1f} s, real-time factor {_f(agg['real_time_factor'], '.0f')}× "
        f"({_f(agg['real_time_factor_per_core'], '.0f')}× per core)",
        "",
        f"Captured: cross-track < {agg['capture_m']:g} m at some step; cross-track statistics "
        f"are over the steps from capture on (captured flights only); diverged: cross-track > "
        f"{DIVERGE_FACTOR:g} L = {DIVERGE_FACTOR * agg['lookahead_m']:g} m at any step, NaN or "
        f"exception.",
        "",
        "| path | flights | captured | capture time p50 / p95 (s) | cross-track rms p50 / p95 "
        "(m) | cross-track max p50 / p95 / max (m) | diverged | NaN | cmd limit viol. | "
        "infeasible steps | MAX_ITER steps | errors |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups = list(agg["by_kind"].items()) + [("**all**", agg["all"])]
    for name, g in groups:
        ct, rms, mx = g["capture_time_s"], g["cross_track_rms_m"], g["cross_track_max_m"]
        lines.append(
            f"| {name} | {g['flights']} | {g['captured']} ({100 * g['capture_rate']:.1f} %) | "
            f"{_f(ct.get('p50'))} / {_f(ct.get('p95'))} | "
            f"{_f(rms.get('p50'))} / {_f(rms.get('p95'))} | "
            f"{_f(mx.get('p50'))} / {_f(mx.get('p95'))} / {_f(mx.get('max'))} | "
            f"{g['diverged']} | {g['nan_count']} | "
            f"{g['thrust_limit_violations'] + g['rate_limit_violations']} | "
            f"{100 * (g['infeasible_fraction'] or 0):.1f} % | {g['status_counts']['MAX_ITER']} | "
            f"{g['errors']} |")
    a = agg["all"]
    lines += ["", f"Solver statuses (all steps): " + ", ".join(
        f"{k} {v}" for k, v in a["status_counts"].items()) + ".",
        f"Result: {'FAIL' if agg['failed'] else 'PASS'} (NaN {a['nan_count']}, commanded limit "
        f"violations {a['thrust_limit_violations'] + a['rate_limit_violations']}, errors "
        f"{a['errors']}); diverged {a['diverged']} of {a['flights']}."]
    return "\n".join(lines) + "\n"


def plots(records, out, capture_m: float = CAPTURE_M) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    kinds = [k for k in KINDS if any(r["kind"] == k for r in records)]

    def vals(kind, key):
        return np.array([r[key] for r in records if r["kind"] == kind and r[key] is not None
                         and math.isfinite(r[key])], dtype=float)

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, key, label in ((axes[0], "cross_track_rms_m", "cross-track rms after capture (m)"),
                           (axes[1], "cross_track_max_m", "cross-track max after capture (m)")):
        allv = np.concatenate([vals(k, key) for k in kinds] or [np.zeros(0)])
        hi = max(float(allv.max()) if allv.size else 1.0, 1e-3)
        bins = np.linspace(0.0, hi * 1.02, 40)
        for k in kinds:
            ax.hist(vals(k, key), bins=bins, histtype="step", lw=1.5, label=k)
        ax.set_xlabel(label)
        ax.set_ylabel("flights")
        if allv.size:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Cross-track error by path kind")
    fig.tight_layout()
    files.append(out / "crosstrack_hist.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    allv = np.concatenate([vals(k, "capture_time_s") for k in kinds] or [np.zeros(0)])
    bins = np.linspace(0.0, max(float(allv.max()) if allv.size else 1.0, 0.1) * 1.02, 40)
    for k in kinds:
        axes[0].hist(vals(k, "capture_time_s"), bins=bins, histtype="step", lw=1.5, label=k)
        sel = [r for r in records if r["kind"] == k and r["captured"]]
        axes[1].scatter([r["initial_cross_track_m"] for r in sel],
                        [r["capture_time_s"] for r in sel], s=6, alpha=0.6, label=k)
    axes[0].set_xlabel("capture time (s)")
    axes[0].set_ylabel("flights")
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("initial cross-track (m)")
    axes[1].set_ylabel("capture time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    n_nc = sum(not r["captured"] for r in records)
    fig.suptitle(f"Capture (cross-track < {capture_m:g} m); {n_nc} flight(s) never captured")
    fig.tight_layout()
    files.append(out / "capture_time.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [3, 2]})
    bottom = np.zeros(len(kinds))
    colors = {"SOLVED": "tab:green", "INFEASIBLE": "tab:orange", "MAX_ITER": "tab:red",
              "INVALID_INPUT": "black"}
    totals = np.array([sum(sum(r[f"status_{s}"] or 0 for s in STATUSES)
                           for r in records if r["kind"] == k) for k in kinds], dtype=float)
    for s in STATUSES:
        c = np.array([sum(r[f"status_{s}"] or 0 for r in records if r["kind"] == k)
                      for k in kinds], dtype=float)
        frac = np.divide(c, totals, out=np.zeros_like(c), where=totals > 0)
        ax.bar(kinds, frac, bottom=bottom, color=colors[s], label=f"{s} ({int(c.sum())})")
        bottom += frac
    ax.set_ylabel("fraction of control steps")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=4)
    ax.set_title("Solver status (worst of the three axes) per control step", fontsize=10)
    ax.tick_params(axis="x", labelsize=8)
    ok = [r for r in records if r["steps"]]
    sc = ax2.scatter([1e3 * r["rate_lag_tau_s"] for r in ok],
                     [(r["status_INFEASIBLE"] or 0) / r["steps"] for r in ok],
                     c=[r["thrust_scale"] for r in ok], cmap="coolwarm", s=6, vmin=0.9, vmax=1.1)
    fig.colorbar(sc, ax=ax2, label="thrust_scale")
    ax2.set_xlabel("rate lag tau (ms)")
    ax2.set_ylabel("INFEASIBLE fraction of the flight's steps")
    ax2.set_ylim(0, 1)
    ax2.grid(alpha=0.3)
    ax2.set_title("Per flight, against the model mismatch", fontsize=10)
    fig.tight_layout()
    files.append(out / "status_counts.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files


def write_outputs(records, agg, out) -> list:
    out.mkdir(parents=True, exist_ok=True)
    (out / "flights.csv").write_text(csv_text(records))
    (out / "campaign.json").write_text(json.dumps(agg, indent=2) + "\n")
    (out / "campaign.md").write_text(markdown(agg))
    return [out / "flights.csv", out / "campaign.json", out / "campaign.md",
            *plots(records, out, agg.get("capture_m", CAPTURE_M))]


def spec_dict(spec: FlightSpec) -> dict:
    return asdict(spec)
