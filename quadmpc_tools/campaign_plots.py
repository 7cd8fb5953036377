"""Figures of a campaign: cross-track histograms, capture times, solver statuses."""
from __future__ import annotations

import math

import numpy as np

from firmware_sim.campaign import CAPTURE_M, HEALTH, KINDS
from firmware_sim.closed_loop import STATUSES

from .plots import pyplot


def plots(records, out, capture_m: float = CAPTURE_M) -> list:
    plt = pyplot()
    if plt is None:
        return []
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
                     c=[r["thrust_to_weight"] for r in ok], cmap="coolwarm", s=6, vmin=1.1,
                     vmax=max([r["thrust_to_weight"] for r in ok] + [1.2]))
    fig.colorbar(sc, ax=ax2, label="achieved thrust-to-weight (thrust_scale f_max / g)")
    ax2.set_xlabel("rate lag tau (ms)")
    ax2.set_ylabel("INFEASIBLE fraction of the flight's steps")
    ax2.set_ylim(0, 1)
    ax2.grid(alpha=0.3)
    ax2.set_title("Per flight, against the model mismatch", fontsize=10)
    fig.tight_layout()
    files.append(out / "status_counts.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    # per airframe: tracking against the thrust headroom, and the health flags raised
    frames = list(dict.fromkeys(r["airframe"] for r in records))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 4.8))
    for a in frames:
        sel = [r for r in records if r["airframe"] == a and r["captured"]]
        ax.scatter([r["thrust_to_weight"] for r in sel], [r["cross_track_rms_m"] for r in sel],
                   s=8, alpha=0.7, label=a)
    ax.set_xlabel("achieved thrust-to-weight (thrust_scale f_max / g)")
    ax.set_ylabel("cross-track rms after capture (m)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Tracking against thrust headroom, per airframe", fontsize=10)
    width = 0.8 / max(1, len(frames))
    x = np.arange(len(HEALTH))
    for j, a in enumerate(frames):
        sel = [r for r in records if r["airframe"] == a]
        ax2.bar(x + j * width, [sum((r[f"health_{h}"] or 0) > 0 for r in sel) / len(sel)
                                for h in HEALTH], width, label=a)
    ax2.set_xticks(x + 0.4 - width / 2, [h.replace("_", "\n") for h in HEALTH], fontsize=8)
    ax2.set_ylabel("fraction of flights with the flag")
    ax2.set_ylim(0, 1)
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3, axis="y")
    ax2.set_title("Health flags raised at least once", fontsize=10)
    fig.tight_layout()
    files.append(out / "airframes.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return files


