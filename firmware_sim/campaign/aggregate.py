"""Campaign aggregates: per path kind and overall (capture, cross-track, statuses, limits)."""
from __future__ import annotations

import math
import os

import numpy as np

from ..closed_loop import STATUSES
from ..scenarios import AIRFRAMES as AIRFRAME_TABLE
from .records import DIVERGE_FACTOR, HEALTH
from .run import Settings
from .specs import (CUSTOM_AIRFRAME, DRAG_RANGE, KINDS, RATE_LAG_MAX, RATE_LAG_MIN,
                    THRUST_HEADROOM, THRUST_SCALE_MAX)

def _pct(values, qs=(5, 25, 50, 75, 90, 95, 99)) -> dict:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0}
    out = {"n": int(v.size), "mean": float(v.mean()), "min": float(v.min()),
           "max": float(v.max())}
    out.update({f"p{q}": float(np.percentile(v, q)) for q in qs})
    return out


#: Bands of the swept quantities for the sensitivity rows (by_band): thrust-to-weight is
#: thrust_scale * f_max / g of the flight's airframe (1.1 at the bottom of every range)
BANDS = {"thrust_to_weight": (1.1, 1.3, 1.6, 2.0, 3.0, math.inf),
         "rate_lag_tau_s": (0.0, 0.015, 0.030, 0.045, RATE_LAG_MAX),
         "drag_coeff": (DRAG_RANGE[0], 0.15, 0.3, DRAG_RANGE[1]),
         "noise_scale": (0.0, 0.5, 1.0, 1.5, 2.0)}


def _band_label(column: str, lo: float, hi: float) -> str:
    if column == "rate_lag_tau_s":
        return f"rate lag {1e3 * lo:g}–{1e3 * hi:g} ms"
    name = {"thrust_to_weight": "thrust/weight", "drag_coeff": "drag",
            "noise_scale": "noise ×"}[column]
    return f"{name} {lo:g}–{hi:g}" if math.isfinite(hi) else f"{name} ≥ {lo:g}"


def _bands(records) -> dict:
    out = {}
    for column, edges in BANDS.items():
        rows = {}
        for k, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
            last = k == len(edges) - 2
            sel = [r for r in records if r[column] is not None
                   and lo <= r[column] and (r[column] < hi or (last and r[column] <= hi))]
            if sel:
                rows[_band_label(column, lo, hi)] = _group(sel)
        out[column] = rows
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
        "flights_with_invalid_input": int(sum(bool(r["invalid_input"]) for r in records)),
        "invalid_input_indices": [r["index"] for r in records if r["invalid_input"]],
        "error_indices": [r["index"] for r in records if r["error"]],
        "health_counts": {h: int(sum(r[f"health_{h}"] or 0 for r in records)) for h in HEALTH},
        "flights_with_health": {h: int(sum((r[f"health_{h}"] or 0) > 0 for r in records))
                                for h in HEALTH},
        "actuator_saturations": {
            "thrust": int(sum(r["actuator_sat_thrust"] or 0 for r in records)),
            "rates": int(sum(r["actuator_sat_rates"] or 0 for r in records))},
        "steps": steps,
    }


def controller_source() -> dict:
    """Identify the controller that flew: the packaged drop's content hash (what the extension
    is built from) and, best effort, the git commit and whether the tree had local changes."""
    import subprocess

    import quadmpc

    root = os.path.dirname(os.path.dirname(os.path.abspath(quadmpc.__file__)))
    out = {"quadmpc_version": quadmpc.__version__,
           "drop_content_hash": quadmpc.packaged().drop.meta["content_hash"],
           "git_commit": None, "git_dirty": None}
    try:
        run = lambda *a: subprocess.run(["git", "-C", root, *a], capture_output=True,  # noqa
                                        text=True, timeout=10, check=True).stdout.strip()
        if run("rev-parse", "--show-toplevel") == root:
            out["git_commit"] = run("rev-parse", "HEAD")
            out["git_dirty"] = bool(run("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def airframes_of(settings: Settings) -> dict:
    """{name: vehicle limits and nominal plant mismatch} of the airframes the campaign flies."""
    if settings.vehicle is not None:
        return {CUSTOM_AIRFRAME: {"vehicle": dict(settings.vehicle)}}
    return {name: {"vehicle": dict(AIRFRAME_TABLE[name][0]),
                   "nominal_mismatch": dict(AIRFRAME_TABLE[name][1])}
            for name in settings.airframes}


def verdict(group: dict) -> list:
    """Why a group of flights fails the campaign (empty: it passes). See docs/campaign.md,
    "Pass criteria": each is a fault of the flight step at any mismatch, not a tracking
    shortfall."""
    why = []
    if group["nan_count"]:
        why.append(f"{group['nan_count']} NaN values")
    viol = group["thrust_limit_violations"] + group["rate_limit_violations"]
    if viol:
        why.append(f"{viol} commanded limit violations")
    if group["flights_with_invalid_input"]:
        why.append(f"{group['flights_with_invalid_input']} flights with INVALID_INPUT steps "
                   f"({group['status_counts']['INVALID_INPUT']} steps; flights "
                   f"{group['invalid_input_indices'][:10]})")
    if group["errors"]:
        why.append(f"{group['errors']} flights raised (flights {group['error_indices'][:10]})")
    return why


def aggregate(records, settings: Settings, wall: float, workers: int, command: str = "",
              backend: str = "", flown: int | None = None, source: dict | None = None) -> dict:
    """``flown``: how many of the records this run flew (the others were resumed); the
    throughput figures are over those and ``wall``."""
    flown = len(records) if flown is None else int(flown)
    sim_time = float(sum(r["sim_time_s"] or 0.0 for r in records))
    flight_wall = float(sum(r["wall_time_s"] or 0.0 for r in records))
    agg = {
        "command": command,
        "seed": settings.seed, "flights": len(records), "duration_s": settings.duration,
        "lookahead_m": settings.L, "precision": settings.precision, "cost": settings.cost,
        "capture_m": settings.capture_m,
        "airframes": airframes_of(settings),
        "ranges": {"rate_lag_tau_s": [0.0, RATE_LAG_MAX], "rate_lag_min_s": RATE_LAG_MIN,
                   "drag_coeff_per_s": list(DRAG_RANGE),
                   "thrust_scale": [f"{THRUST_HEADROOM:g} g / f_max", THRUST_SCALE_MAX]},
        "controller_source": source or controller_source(),
        "backend": backend, "workers": workers, "flown": flown,
        "resumed": len(records) - flown, "wall_time_s": wall, "sim_time_s": sim_time,
        "real_time_factor": sim_time / wall if wall > 0 and flown == len(records) else None,
        "real_time_factor_per_core": sim_time / flight_wall if flight_wall > 0 else None,
        # throughput of this run: flights per second of wall time, overall and per worker
        "flights_per_s": flown / wall if wall > 0 and flown else None,
        "flights_per_s_per_worker": flown / wall / workers if wall > 0 and flown else None,
        # one flight's own wall time (on a worker, under the machine's load)
        "flight_wall_s": _pct([r["wall_time_s"] for r in records]),
        "step_time_median_us": _pct([r["step_time_median_us"] for r in records]),
        "definitions": {
            "captured": f"cross-track < {settings.capture_m:g} m at some control step whose "
                        "status is not INVALID_INPUT",
            "capture_time_s": "time of the first such step",
            "cross_track_after_capture": "rms / p95 / max over the steps from capture on "
                                         "(INVALID_INPUT steps left out: they do not track)",
            "diverged": f"cross-track > {DIVERGE_FACTOR:g} * L = {DIVERGE_FACTOR * settings.L:g}"
                        " m at any step (starts are <= L off the path), or NaN, or an"
                        " exception",
            "commanded_limit_violation": "commanded thrust outside [f_min, f_max] or "
                                         "|(w1, w2)| > omega_max (before the plant saturates)",
            "thrust_to_weight": "thrust_scale * f_max / g of the flight's airframe",
            "fail": "any NaN, commanded limit violation, INVALID_INPUT step or exception",
        },
        "all": _group(records),
        "by_kind": {k: _group([r for r in records if r["kind"] == k]) for k in KINDS
                    if any(r["kind"] == k for r in records)},
        "by_airframe": {a: _group([r for r in records if r["airframe"] == a])
                        for a in dict.fromkeys(r["airframe"] for r in records)},
        "by_band": _bands(records),
    }
    agg["fail_reasons"] = verdict(agg["all"])
    agg["failed"] = bool(agg["fail_reasons"])
    return agg
