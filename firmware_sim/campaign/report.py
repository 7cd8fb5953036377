"""Campaign outputs without plots: flights.csv, campaign.json, campaign.md (the tools add the
figures)."""
from __future__ import annotations

import csv
import io
import json
import math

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
    lines += ["", "Solver statuses (all steps): " + ", ".join(
        f"{k} {v}" for k, v in a["status_counts"].items()) + ".",
        f"Result: {'FAIL' if agg['failed'] else 'PASS'} (NaN {a['nan_count']}, commanded limit "
        f"violations {a['thrust_limit_violations'] + a['rate_limit_violations']}, errors "
        f"{a['errors']}); diverged {a['diverged']} of {a['flights']}."]
    return "\n".join(lines) + "\n"


def write_outputs(records, agg, out) -> list:
    out.mkdir(parents=True, exist_ok=True)
    (out / "flights.csv").write_text(csv_text(records))
    (out / "campaign.json").write_text(json.dumps(agg, indent=2) + "\n")
    (out / "campaign.md").write_text(markdown(agg))
    return [out / "flights.csv", out / "campaign.json", out / "campaign.md"]
