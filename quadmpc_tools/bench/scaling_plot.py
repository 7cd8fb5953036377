"""``scaling.png``: the scaling set of the peer stage (N = 5, 10, 20, 40) as a plot, log-log.

Panels: float64 time per solve (report cost, then smooth cost), ours against DAQP's faster form,
cold on the random problems and warm on the closed-loop sequences (min-mean µs, as the table);
active-set changes per cold random solve; Cortex-M4F instructions per float32 axis solve.

    python -m quadmpc_tools.bench.scaling_plot bench-out/bench.json bench-out/scaling.png

redraws it from a finished run's ``bench.json``; ``make bench`` writes it with the tables.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from .peer import best_daqp
from quadmpc.arguments import read_text


def _series(scaling: dict, tag: str):
    """Per N: ours cold (random), DAQP cold (random), ours warm (closed loop), DAQP warm, changes."""
    rows = []
    for n_txt, entry in sorted(scaling["horizons"].items(), key=lambda kv: int(kv[0])):
        s = entry["instances"][tag]["summary"]
        rows.append({
            "N": int(n_txt),
            "ours_cold": s["ours_cold"]["random"]["per_problem_min"]["mean_us"],
            "daqp_cold": best_daqp(s, "cold", "random")[1],
            "ours_warm": s["ours_warm"]["flight"]["per_problem_min"]["mean_us"],
            "daqp_warm": best_daqp(s, "warm", "flight")[1],
            "ours_changes": s["ours_cold"]["random"]["iterations"]["mean"],
            "daqp_changes": s["daqp_d_cold"]["random"]["iterations"]["mean"],
            "m4f": entry.get("m4f") if tag == "f64" else None,
        })
    return rows


def plot_scaling(path: Path, scaling: dict | None) -> str | None:
    """Write the plot; None, or the note why it was not written."""
    if not scaling or not scaling.get("horizons"):
        return "scaling.png not written: no scaling set in this run"
    try:
        import matplotlib
    except ImportError:
        return "scaling.png not written: matplotlib is not installed (pip install matplotlib)"
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    series = {tag: _series(scaling, tag) for tag in ("f64", "s64")}
    for ax, tag, what in ((axes[0][0], "f64", "report cost, float64"),
                          (axes[0][1], "s64", "smooth cost, float64")):
        rows = series[tag]
        ns = [r["N"] for r in rows]
        for key, label, style in (("ours_cold", "quadmpc cold, random", "o-"),
                                  ("daqp_cold", "DAQP cold, random", "s--"),
                                  ("ours_warm", "quadmpc warm, closed-loop", "o-"),
                                  ("daqp_warm", "DAQP warm, closed-loop", "s--")):
            ax.plot(ns, [r[key] for r in rows], style, label=label,
                    color="C0" if key.startswith("ours") else "C3",
                    alpha=1.0 if key.endswith("cold") else 0.55)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.set_xlabel("horizon N")
        ax.set_ylabel("time per solve, min-mean [µs] (log)")
        ax.set_title(f"x86, {what}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    rows = series["f64"]
    ns = [r["N"] for r in rows]
    ax = axes[1][0]
    ax.plot(ns, [r["ours_changes"] for r in rows], "o-", color="C0", label="quadmpc")
    ax.plot(ns, [r["daqp_changes"] for r in rows], "s--", color="C3", label="DAQP")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(ns, [str(n) for n in ns])
    ax.set_xlabel("horizon N")
    ax.set_ylabel("active-set changes per solve (log)")
    ax.set_title("changes per cold random solve, report cost float64", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes[1][1]
    m4 = [(r["N"], r["m4f"]) for r in rows if r["m4f"] and r["m4f"].get("available")]
    if m4:
        ax.plot([n for n, _ in m4], [m["median"] for _, m in m4], "o-", color="C2", label="median")
        ax.plot([n for n, _ in m4], [m["max"] for _, m in m4], "^:", color="C2",
                label="max of the traced solves")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks([n for n, _ in m4], [str(n) for n, _ in m4])
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no Cortex-M4F counts in this run", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_xlabel("horizon N")
    ax.set_ylabel("instructions per axis solve (log)")
    ax.set_title("Cortex-M4F (QEMU trace), report cost float32", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    for ax in (a for row in axes for a in row):
        ax.xaxis.set_minor_formatter(NullFormatter())     # N = 5, 10, 20, 40 are labelled
    fig.suptitle("Scaling with the horizon: quadmpc against DAQP built from its C source "
                 "(same process, interleaved)", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return None


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m quadmpc_tools.bench.scaling_plot BENCH_JSON OUT_PNG",
              file=sys.stderr)
        return 2
    res = json.loads(read_text(args[0]))
    note = plot_scaling(Path(args[1]), (res.get("peer") or {}).get("scaling"))
    if note:
        print(note, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
