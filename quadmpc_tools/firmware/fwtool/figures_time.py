"""fwtool figures: instructions per axis solve and per flight step, and where they go."""
from __future__ import annotations

import json
import statistics
from collections import Counter
from pathlib import Path

from .common import CheckFailed
from .disasm import closure, disassemble
from .icount import measured_rows
from .sil import read_report
from .figures_ctx import (
    AXIS_ENTRY, Ctx, FLIGHT_ENTRY, FLIGHT_SOLVE, FWTOOL, GUIDANCE_ENTRY, PATH_KINDS, STATUS,
    control_period, lines, max_iter, n, pct, rel, table, us
)
from .figures_size import functions
from quadmpc.arguments import read_text


def flight_scenarios(inputs: Path) -> list[tuple[str, int]]:
    """(scenario, path kind) of every flight record, from the recorder's '# <name>' lines."""
    out, current = [], None
    for line in lines(inputs):
        if line.startswith("# ") and not line.startswith(("# quadmpc", "# flight")):
            current = line[2:].strip()
        elif line.startswith("flight "):
            out.append((current or "?", int(line.split()[2], 16)))
    return out


def fit(points: list[tuple[int, int]]) -> tuple[float, float] | None:
    """Least-squares instructions = a + b * iterations."""
    if len({x for x, _ in points}) < 2:
        return None
    mx = statistics.mean(x for x, _ in points)
    my = statistics.mean(y for _, y in points)
    b = (sum((x - mx) * (y - my) for x, y in points)
         / sum((x - mx) ** 2 for x, _ in points))
    return my - b * mx, b


def where_time_goes(ctx: Ctx, funcs_count: dict, flight: bool) -> list[list]:
    """Share of the traced instructions per part of the call, from the closures of the
    entry points in the replay image."""
    elf = ctx.arm / "replay.elf"
    funcs = disassemble(ctx.bin("objdump"), str(elf))
    lib_funcs = functions(ctx.bin("readelf"), ctx.arm / "qmpc" / "libqmpc.a")
    in_lib = {f for f in funcs if f.split("@")[0] in lib_funcs}
    solver = closure(funcs, [FLIGHT_SOLVE if flight else AXIS_ENTRY])[0]
    guidance = closure(funcs, [GUIDANCE_ENTRY])[0] if flight else set()
    total = sum(funcs_count.values())
    parts = Counter()
    for name, k in funcs_count.items():
        if name in solver:
            parts["axis solves" if name in in_lib else "axis solves: libc/libm (memset, …)"] += k
        elif name in guidance:
            parts["guidance" if name in in_lib else "guidance: newlib sinf/cosf/atan2f/fmodf/…"] \
                += k
        elif name in in_lib:
            parts["flight step and thrust/rate map"] += k
        else:
            parts["replay harness (call set-up)"] += k
    return [[k, f"{100 * v / total:.1f} %"] for k, v in parts.most_common()]


def sec_icount(ctx: Ctx, flight: bool) -> list[str]:
    name = "icount_flight.json" if flight else "icount.json"
    js = ctx.need(ctx.sil / name, "icount")
    r = json.loads(read_text(js))
    report_path = ctx.sil / ("flight_report_qemu.txt" if flight else "report_qemu.txt")
    inputs = "flight_inputs.txt" if flight else "inputs.txt"
    counts = r["per_call"]
    report = measured_rows(read_report(str(report_path)))[:len(counts)] \
        if report_path.exists() else []
    aligned = len(report) == len(counts)
    if r.get("per_call_record") is not None and aligned:
        aligned = [x["index"] for x in report] == r["per_call_record"]
    cmd = (f"`{FWTOOL} icount --elf {rel(ctx.arm / 'replay.elf')} --cwd {rel(ctx.sil)} "
           f"--inputs {inputs}" + (f" --entry {FLIGHT_ENTRY} --timeout 1200" if flight else "")
           + f" --report {rel(report_path)} --json {rel(js)}` (`make -C firmware icount-"
           + ("flight" if flight else "axis") + "`)")
    period = control_period(ctx)
    med, mx = statistics.median(counts), max(counts)
    head = ["", "instructions", f"@{ctx.mhz:g} MHz, CPI {ctx.cpi:g}", "cycle model"]
    cm = r.get("cycles_model", {})
    rows = [["**median**", f"**{n(med)}**", f"**{us(med, ctx)}**",
             f"{n(cm['median'])} cy = {cm['median'] / ctx.mhz:,.0f} µs" if cm else ""],
            ["p90 / p99", f"{n(pct(counts, .9))} / {n(pct(counts, .99))}",
             f"{us(pct(counts, .9), ctx)} / {us(pct(counts, .99), ctx)}", ""],
            ["**max**", f"**{n(mx)}**", f"**{us(mx, ctx)}**",
             f"{n(cm['max'])} cy = {cm['max'] / ctx.mhz:,.0f} µs" if cm else ""]]
    data = {"calls": len(counts), "median": med, "max": mx, "p90": pct(counts, .9),
            "p99": pct(counts, .99), "us_median": med * ctx.cpi / ctx.mhz,
            "us_max": mx * ctx.cpi / ctx.mhz, "cycles_model": cm,
            "period_s": period, "cpi_model": cm.get("cpi")}
    if aligned and report:
        by_status: dict[int, list[int]] = {}
        for row, k in zip(report, counts):
            by_status.setdefault(row["status"], []).append(k)
        for s, ks in sorted(by_status.items()):
            rows.append([f"{STATUS.get(s, s)} ({len(ks)} calls): median / max",
                         f"{n(statistics.median(ks))} / {n(max(ks))}",
                         f"{us(statistics.median(ks), ctx)} / {us(max(ks), ctx)}", ""])
        data["by_status"] = {STATUS.get(s, str(s)): {"calls": len(ks),
                                                      "median": statistics.median(ks),
                                                      "max": max(ks)}
                             for s, ks in by_status.items()}
        worst = max(range(len(counts)), key=counts.__getitem__)
        data["slowest"] = {"record": report[worst]["index"],
                           "iterations": report[worst]["iterations"],
                           "status": STATUS.get(report[worst]["status"])}
    out = [cmd, "", f"{len(counts)} measured calls"
           + (f" (the slowest: record {data['slowest']['record']}, "
              f"{data['slowest']['iterations']} active-set changes"
              + (" over the three axes" if flight else "") + f", {data['slowest']['status']})"
              if "slowest" in data else "")
           + f"; at the {period * 1e3:g} ms control period the median call is "
           f"{100 * data['us_median'] * 1e-6 / period:.2f} % and the max "
           f"{100 * data['us_max'] * 1e-6 / period:.2f} % of a {ctx.mhz:g} MHz core (CPI "
           f"{ctx.cpi:g})" + (f", {100 * cm['max'] / ctx.mhz * 1e-6 / period:.2f} % by the "
                              "cycle model" if cm else "") + ".", ""]
    out += table(head, rows)
    if flight and aligned and report and (ctx.sil / "flight_inputs.txt").exists():
        scen = flight_scenarios(ctx.sil / "flight_inputs.txt")
        groups: dict[tuple[str, str], list[int]] = {}
        for row, k in zip(report, counts):
            sc, kind = scen[row["index"]]
            key = ("edge cases (after the circle)" if sc.startswith("edge") else sc,
                   PATH_KINDS.get(kind, str(kind)))
            groups.setdefault(key, []).append(k)
        out += ["", "Per scenario of the flight records (`# <scenario>` lines of "
                f"`{rel(ctx.sil / 'flight_inputs.txt')}`):", ""]
        out += table(["scenario", "path kind", "calls", "median", "max",
                      f"median / max @CPI {ctx.cpi:g}"],
                     [[sc, kind, len(ks), n(statistics.median(ks)), n(max(ks)),
                       f"{us(statistics.median(ks), ctx)} / {us(max(ks), ctx)}"]
                      for (sc, kind), ks in groups.items()], "llrrrr")
        data["by_scenario"] = {sc: {"path_kind": kind, "calls": len(ks),
                                    "median": statistics.median(ks), "max": max(ks)}
                               for (sc, kind), ks in groups.items()}
    if aligned and report:
        fits = []
        cap = max_iter(ctx)
        at_cap = cap * (3 if flight else 1)
        for s in (0, 1):
            pts = [(row["iterations"], k) for row, k in zip(report, counts)
                   if row["status"] == s]
            f = fit(pts) if len(pts) > 2 else None
            if f:
                fits.append([STATUS[s], len(pts), f"{n(f[0])} + {n(f[1])} · iterations",
                             f"{n(f[0] + f[1] * at_cap)} = {us(f[0] + f[1] * at_cap, ctx)}"])
                data.setdefault("fit", {})[STATUS[s]] = {"intercept": f[0], "slope": f[1],
                                                         "at_cap": f[0] + f[1] * at_cap}
        if fits:
            out += ["", "Least-squares fit of instructions against active-set changes"
                    + (" (summed over the three axes)" if flight else "")
                    + f"; the last column extrapolates it to the iteration cap ({cap} per "
                    "solve" + (", all three axes" if flight else "") + "), which no record "
                    "reaches: an estimate, not a measurement.", ""]
            out += table(["status", "calls", "instructions ≈", f"at {at_cap} iterations"], fits,
                         "lrlr")
    try:
        parts = where_time_goes(ctx, r["functions"], flight)
    except (CheckFailed, OSError) as exc:
        parts = [[f"not available: {exc}", ""]]
    total = sum(r["functions"].values())
    top = sorted(r["functions"].items(), key=lambda kv: -kv[1])[:8]
    mix = sorted(r["mix"].items(), key=lambda kv: -kv[1])
    out += ["", "Where the instructions go:", ""]
    out += table(["part", "share"], parts)
    out += ["", "Top functions: " + ", ".join(f"{k} {100 * v / total:.1f} %" for k, v in top)
            + ". Mix: " + ", ".join(f"{k} {100 * v / total:.1f} %" for k, v in mix)
            + (f". Cycle-model CPI {cm['cpi']:.2f}." if cm.get("cpi") else ".")]
    data["parts"] = {row[0]: row[1] for row in parts}
    ctx.data["icount_flight" if flight else "icount_axis"] = data
    return out


# ------------------------------------------------------------------------------------------
# SIL
# ------------------------------------------------------------------------------------------

