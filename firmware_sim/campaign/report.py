"""Campaign outputs without plots: flights.csv, campaign.json, campaign.md (the tools add the
figures)."""
from __future__ import annotations

import csv
import io
import json
import math
import os

import numpy as np

from .records import COLUMNS, DIVERGE_FACTOR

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


def _row(name, g) -> str:
    ct, rms, mx = g["capture_time_s"], g["cross_track_rms_m"], g["cross_track_max_m"]
    return (f"| {name} | {g['flights']} | {g['captured']} ({100 * g['capture_rate']:.1f} %) | "
            f"{_f(ct.get('p50'))} / {_f(ct.get('p95'))} | "
            f"{_f(rms.get('p50'))} / {_f(rms.get('p95'))} | "
            f"{_f(mx.get('p50'))} / {_f(mx.get('p95'))} / {_f(mx.get('max'))} | "
            f"{g['diverged']} | {g['nan_count']} | "
            f"{g['thrust_limit_violations'] + g['rate_limit_violations']} | "
            f"{100 * (g['infeasible_fraction'] or 0):.1f} % | {g['status_counts']['MAX_ITER']} | "
            f"{g['flights_with_invalid_input']} | {g['errors']} |")


HEALTH_SHORT = {"thrust_saturated": "thrust sat.", "rates_saturated": "rates sat.",
                "axis_infeasible": "axis infeasible", "axis_max_iter": "axis max-iter",
                "disturbance_saturated": "dist. sat.", "progress_jump": "progress jump"}


TABLE_HEAD = (
    "| group | flights | captured | capture time p50 / p95 (s) | cross-track rms p50 / p95 (m) "
    "| cross-track max p50 / p95 / max (m) | diverged | NaN | cmd limit viol. | infeasible "
    "steps | MAX_ITER steps | INVALID_INPUT flights | errors |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def markdown(agg) -> str:
    per_worker = agg.get("flights_per_s_per_worker")
    lines = [
        f"Campaign: {agg['flights']} flights × {agg['duration_s']:g} s, seed {agg['seed']}, "
        f"L = {agg['lookahead_m']:g} m, {agg['precision']}, {agg['workers']} workers "
        f"({agg.get('backend') or 'local'}), wall {agg['wall_time_s']:.1f} s"
        + (f" for {agg['flown']} flown ({agg['resumed']} resumed)" if agg.get("resumed") else "")
        + f", {_f(agg.get('flights_per_s'))} flights/s ({_f(per_worker)} per worker), "
        f"real-time factor {_f(agg['real_time_factor'], '.0f')}× "
        f"({_f(agg['real_time_factor_per_core'], '.0f')}× per core)",
        "",
        f"Captured: cross-track < {agg['capture_m']:g} m at some step; cross-track statistics "
        f"are over the steps from capture on (captured flights only); diverged: cross-track > "
        f"{DIVERGE_FACTOR:g} L = {DIVERGE_FACTOR * agg['lookahead_m']:g} m at any step, NaN or "
        f"exception. INVALID_INPUT steps never count as tracked.",
        "",
        *TABLE_HEAD,
    ]
    lines += [_row(name, g) for name, g in agg["by_kind"].items()]
    lines += [_row(f"*{name}*", g) for name, g in agg.get("by_airframe", {}).items()]
    lines.append(_row("**all**", agg["all"]))
    if agg.get("by_band"):
        lines += ["", "Sensitivity to the swept quantities (all airframes and paths):", "",
                  *TABLE_HEAD]
        for column, rows in agg["by_band"].items():
            lines += [_row(label, g) for label, g in rows.items()]
    a = agg["all"]
    lines += ["", "Health flags (flights with the flag / steps), per airframe:", "",
              "| airframe | " + " | ".join(HEALTH_SHORT.get(h, h) for h in a["health_counts"])
              + " |", "|---|" + "---|" * len(a["health_counts"])]
    for name, g in list(agg.get("by_airframe", {}).items()) + [("**all**", a)]:
        lines.append(f"| {name} | " + " | ".join(
            f"{g['flights_with_health'][h]} / {g['health_counts'][h]}"
            for h in a["health_counts"]) + " |")
    why = agg.get("fail_reasons", [])
    lines += ["", "Solver statuses (all steps): " + ", ".join(
        f"{k} {v}" for k, v in a["status_counts"].items()) + ".",
        f"Result: {'FAIL' if agg['failed'] else 'PASS'} ("
        + ("; ".join(why) if why else
           f"NaN {a['nan_count']}, commanded limit violations "
           f"{a['thrust_limit_violations'] + a['rate_limit_violations']}, INVALID_INPUT "
           f"flights {a['flights_with_invalid_input']}, errors {a['errors']}")
        + f"); diverged {a['diverged']} of {a['flights']}."]
    return "\n".join(lines) + "\n"


def _write_atomic(path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_outputs(records, agg, out) -> list:
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "flights.csv", out / "campaign.json", out / "campaign.md"]
    for path, text in zip(files, (csv_text(records), json.dumps(agg, indent=2) + "\n",
                                  markdown(agg))):
        _write_atomic(path, text)
    return files
