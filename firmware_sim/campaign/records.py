"""One campaign flight's record: its spec fields and what the flight measured (a CSV row)."""
from __future__ import annotations

import math

import numpy as np

from quadmpc.status import Health

from ..closed_loop import COLUMNS as ROW_COLUMNS
from ..closed_loop import STATUSES
from .specs import FlightSpec

CAPTURE_M = 1.0           # captured: cross-track below this at some step (default)
DIVERGE_FACTOR = 3.0      # diverged: cross-track > DIVERGE_FACTOR * L at any step

#: CSV columns that measure the machine, not the flight (excluded from determinism checks).
TIMING_COLUMNS = ("step_time_median_us", "wall_time_s", "real_time_factor")

#: the command's health flags, counted per flight (closed_loop's summary["health_counts"])
HEALTH = tuple(flag.name.lower() for flag in Health)

SPEC_COLUMNS = (
    "index", "airframe", "kind", "variant", "path_length_m", "heading_deg", "radius_m",
    "amplitude_m", "wavelength_m", "n_waypoints", "closed", "curvature_max_per_m", "turn_max_deg",
    "grade_max_deg", "start_progress_m", "start_offset_m", "start_offset_z_m", "wind_mean_mps", "wind_heading_deg", "gust_std_mps",
    "gust_tau_s", "noise_scale", "thrust_scale", "thrust_to_weight", "rate_lag_tau_s",
    "drag_coeff", "wind_seed", "noise_seed",
)
RESULT_COLUMNS = (
    "steps", "sim_time_s", "initial_cross_track_m", "captured", "capture_time_s",
    "cross_track_rms_m", "cross_track_p95_m", "cross_track_max_m", "cross_track_max_any_m",
    "final_cross_track_m", "diverged", "path_completed", "nan_count",
    "thrust_limit_violations", "rate_limit_violations", "first_violation_t_s",
    "thrust_cmd_min", "thrust_cmd_max", "rate_cmd_max", "rate_cmd_rms",
    *(f"status_{s}" for s in STATUSES), "invalid_input",
    *(f"health_{h}" for h in HEALTH),
    "actuator_sat_thrust", "actuator_sat_rates", "error",
    *TIMING_COLUMNS,
)
COLUMNS = SPEC_COLUMNS + RESULT_COLUMNS


def spec_fields(spec: FlightSpec, vehicle) -> dict:
    rec = {"index": spec.index, "airframe": spec.airframe, "kind": spec.kind,
           "variant": spec.variant}
    rec.update(spec.derived)
    rec.update(start_progress_m=spec.start_progress_m, start_offset_m=spec.start_offset_m,
               start_offset_z_m=spec.start_offset_m * spec.start_direction[2],
               wind_mean_mps=spec.wind_mean_mps, wind_heading_deg=spec.wind_heading_deg,
               gust_std_mps=spec.gust_std_mps, gust_tau_s=spec.gust_tau_s,
               noise_scale=spec.noise_scale, thrust_scale=spec.thrust_scale,
               # achieved f_max over g: the vehicle's real thrust-to-weight in this flight
               thrust_to_weight=spec.thrust_scale * vehicle.f_max / vehicle.g,
               rate_lag_tau_s=spec.rate_lag_tau_s, drag_coeff=spec.drag_coeff,
               wind_seed=spec.wind_seed,
               noise_seed=spec.noise_seed)
    return rec


def _finite_or_none(x):
    return float(x) if x is not None and math.isfinite(x) else None


def record_from_flight(spec: FlightSpec, flight, vehicle, L: float, capture_m: float) -> dict:
    s = flight.summary
    rec = spec_fields(spec, vehicle)
    ct = flight.rows[:, ROW_COLUMNS.index("cross_track")]
    # A step the flight step refused (INVALID_INPUT) reports cross-track 0 and the safe
    # default command: it is never tracking. Such steps cannot capture and are left out of
    # the statistics; the flight fails the campaign (aggregate).
    tracked = np.array([st != "INVALID_INPUT" for st in flight.statuses], dtype=bool)
    # capture and the after-capture statistics are computed here, with the campaign's own
    # threshold, so that campaigns stay comparable when closed_loop's summary changes
    below = np.flatnonzero((ct < capture_m) & tracked)
    after = ct[int(below[0]):][tracked[int(below[0]):]] if below.size else None
    if below.size:
        cap_t = float(flight.rows[int(below[0]), 0])
        rms, p95, mx = (float(np.sqrt(np.mean(after ** 2))), float(np.percentile(after, 95)),
                        float(np.max(after)))
    else:
        cap_t = rms = p95 = mx = None
    max_any = float(np.max(ct)) if np.all(np.isfinite(ct)) else math.inf
    # commanded thrust / roll-pitch rate extremes, and the first step outside the limits
    # (the same test, tolerances included, as closed_loop.fly's violation counters)
    veh = vehicle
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
        diverged=bool(max_any > DIVERGE_FACTOR * L or s["nan_count"] > 0),
        path_completed=bool(s["path_completed"]), nan_count=s["nan_count"],
        thrust_limit_violations=s["thrust_limit_violations"],
        rate_limit_violations=s["rate_limit_violations"],
        first_violation_t_s=float(flight.rows[bad[0], 0]) if bad.size else None,
        thrust_cmd_min=float(np.min(thrust)), thrust_cmd_max=float(np.max(thrust)),
        rate_cmd_max=float(np.max(rate)), rate_cmd_rms=float(np.sqrt(np.mean(rate ** 2))),
        **{f"status_{k}": int(counts.get(k, 0)) for k in STATUSES},
        invalid_input=int(counts.get("INVALID_INPUT", 0)) > 0,
        **{f"health_{h}": int(s["health_counts"].get(h, 0)) for h in HEALTH},
        actuator_sat_thrust=int(s["actuator_saturations"]["thrust"]),
        actuator_sat_rates=int(s["actuator_saturations"]["rates"]),
        error="",
        step_time_median_us=s["solve_time_median_us"], wall_time_s=s["wall_time_s"],
        real_time_factor=s["real_time_factor"],
    )
    return rec


