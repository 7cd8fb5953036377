"""The comparison's outputs: a markdown table and its JSON, and a figure."""
from __future__ import annotations

import math

import numpy as np

from ..outputs import dumps
from ..plots import pyplot
from . import metrics
from .airframes import AIRFRAMES_SPEC

COLUMNS = (  # (heading, figure key, format)
    ("err rms m", "err_rms_m", "{:.3g}"), ("err max m", "err_max_m", "{:.3g}"),
    ("cross-track rms m", "cross_track_rms_m", "{:.3g}"), ("settle s", "settle_s", "{:.2f}"),
    ("overshoot %", "overshoot_pct", "{:.1f}"), ("yaw err max °", "yaw_err_max_deg", "{:.2g}"),
    ("clipped %", "clipped_pct", "{:.1f}"))


def _cell(fig: dict, key: str, fmt: str, kind: str) -> str:
    v = fig[key]
    if v is None:
        return "not settled" if key == "settle_s" and kind == "step" else "—"
    return fmt.format(v)


def _diverged(fig: dict) -> str:
    return f"yes, {fig['t_diverged_s']:.1f} s" if fig["diverged"] else "no"


def markdown(doc: dict) -> str:
    st = doc["stamp"]
    lines = ["# quadmpc and RotorPy's SE3Control, side by side", "",
             f"Written by `{st['command']}` on {st['date']}, commit `{st['commit']}`, "
             f"{st['cpu_model']} ({st['cores']} cores), Python {st['python']}, "
             f"RotorPy {st['rotorpy']}; {doc['run']['wall_s']:.0f} s wall, "
             f"{doc['run']['cpu_s']:.0f} s CPU over {doc['run']['jobs']} processes."
             + (f" Sources sha256 `{st['sources']['sha256']}` (of "
                f"{', '.join(st['sources']['patterns'])})." if "sources" in st else ""), "",
             "Each cell is quadmpc / SE3. Both fly the same RotorPy plant (rigid body, "
             "first-order motors, rotor-speed limits, aerodynamics) from the same start: "
             "quadmpc through RotorPy's collective-thrust + body-rate interface at its "
             f"control period ({doc['periods']['quadmpc']:g} s), SE3Control through rotor "
             f"speeds every physics step ({doc['periods']['SE3']:g} s), as RotorPy runs it. "
             "quadmpc flies every case in target mode with the reference's velocity and "
             "acceleration as feed-forward; SE3 gets the same flat output. "
             "\"better\" compares settling time for steps, cross-track rms for tracking, "
             "error rms for hover (within 10 % or 0.1 mm: tie; the ratio in brackets).", ""]
    for airframe, spec in doc["airframes"].items():
        v = spec["vehicle"]
        lines += [f"## {spec['label']}", "",
                  f"quadmpc's limits: f {v['f_min']:.3g}–{v['f_max']:.3g} m/s² (thrust at "
                  f"90 % rotor speed), ω_max {v['omega_max']:g} rad/s, v_max_xy "
                  f"{v['v_max_xy']:g}, v_max_z {v['v_max_z']:g} m/s.", "",
                  "| case | " + " | ".join(h for h, _, _ in COLUMNS) + " | diverged | better |",
                  "|---" * (len(COLUMNS) + 3) + "|"]
        for row in doc["results"]:
            if row["airframe"] != airframe:
                continue
            q, s, kind = row["quadmpc"], row["SE3"], row["kind"]
            cells = [f"{_cell(q, k, f, kind)} / {_cell(s, k, f, kind)}" for _, k, f in COLUMNS]
            lines.append(f"| {row['task']} | " + " | ".join(cells) +
                         f" | {_diverged(q)} / {_diverged(s)} | {row['better']} |")
        lines.append("")
    lines += ["## Cases", ""]
    for t in doc["tasks"]:
        extra = ", ".join(x for x in (
            f"wind {t['wind']} m/s" if any(t["wind"]) else "",
            f"true mass ×{t['mass_scale']:g}" if t["mass_scale"] != 1 else "",
            f"accelerometer noise ×{t['accel_noise']:g} RotorPy's" if t["accel_noise"] else "",
            f"held yaw {t['yaw']:g} rad" if t["yaw"] is not None else "",
            f"step {t['step']:g} m, diagonal and descending, from rest" if t["step"] else "",
            t["notes"]) if x)
        lines.append(f"- `{t['name']}`: {t['reference']}, {t['duration']:g} s, errors from "
                     f"{t['window']:g} s" + (f"; {extra}" if extra else ""))
    lines += ["", "## Figures", "", *(f"- {line.strip()}" for line in
                                    metrics.__doc__.strip().splitlines()[2:]), ""]
    return "\n".join(lines)


def figure(doc: dict, traces: dict, path) -> bool:
    """Per airframe: the judged figure of every case (log scale, diverged marked), and the
    step cases' distance to the target over time."""
    plt = pyplot()
    if plt is None:
        return False
    airframes = list(doc["airframes"])
    fig, axes = plt.subplots(len(airframes), 2, figsize=(14, 4.2 * len(airframes)),
                             squeeze=False, gridspec_kw={"width_ratios": [1.6, 1]})
    colors = {"quadmpc": "tab:blue", "SE3": "tab:orange"}
    for row, airframe in zip(axes, airframes):
        results = [r for r in doc["results"] if r["airframe"] == airframe]
        bars, steps = row
        x = np.arange(len(results))
        for j, pilot in enumerate(("quadmpc", "SE3")):
            vals = []
            for r in results:
                key = {"step": "final_err_m", "track": "cross_track_rms_m"}.get(r["kind"],
                                                                              "err_rms_m")
                v = r[pilot][key]
                vals.append(v if v is not None and v > 0 else math.nan)
            vals = np.array(vals, float)
            pos = x + (j - 0.5) * 0.4
            bars.bar(pos, np.nan_to_num(vals, nan=0.0), 0.4, color=colors[pilot], label=pilot)
            for px, r in zip(pos, results):
                if r[pilot]["diverged"]:
                    bars.annotate("diverged", (px, 1.0), xycoords=("data", "axes fraction"),
                                  rotation=90, ha="center", va="top", color="red", fontsize=8)
        bars.set_yscale("log")
        bars.set_xticks(x, [r["task"] for r in results], rotation=35, ha="right", fontsize=8)
        bars.set_ylabel("m")
        bars.set_title(f"{doc['airframes'][airframe]['label']}: hover error rms, "
                       "tracking cross-track rms, step final error", fontsize=10)
        bars.grid(alpha=0.3, axis="y")
        bars.legend(fontsize=8)
        for (pilot, task), (t, e) in sorted(traces.get(airframe, {}).items()):
            steps.semilogy(t, np.maximum(e, 1e-6), color=colors[pilot],
                           ls={"step-2m": "-", "step-5m": "--"}.get(task, ":"),
                           label=f"{pilot} {task}")
        steps.axhline(metrics.SETTLE_M, color="gray", lw=0.8)
        steps.set_xlabel("t [s]")
        steps.set_ylabel("|p - target| [m]")
        steps.set_title("target steps")
        steps.grid(alpha=0.3)
        steps.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def json_text(doc: dict) -> str:
    return dumps(doc)


def airframe_doc() -> dict:
    return {name: {"label": a.label, "rate_tau_s": a.rate_tau,
                   "vehicle": {k: getattr(a.vehicle, k) for k in
                               ("f_min", "f_max", "omega_max", "v_max_xy", "v_max_z")}}
            for name, a in AIRFRAMES_SPEC.items()}
