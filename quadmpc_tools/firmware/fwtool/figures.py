"""fwtool figures: every measured firmware figure that docs/firmware.md and the README quote,
written to one markdown file. Each table is headed by the command that produced its numbers.

It reads what `make -C firmware firmware sil icount firmware-f64` leave in the build
directory: libqmpc.a, the footprint images, the .ci call graphs, the SIL inputs, outputs and
reports, and icount*.json. It runs the other subcommands (size, symbols, stack, compare) on
those files. `make -C firmware figures` also builds two flag variants of the replay (the
library with -ffp-contract=fast, and with -fno-math-errno) and replays the SIL inputs through
them. With --probe it compiles and runs three small probes of its own: the caller-owned
structs' sizes on the target, the linked cost of the guidance alone, and newlib's against
glibc's sinf/cosf/atan2f. When an input is missing, the tool says so and names the make
target that produces it.

    python -m quadmpc_tools.firmware.fwtool figures --build build/firmware \\
        --out build/firmware/figures.md [--probe] [--json FILE]
"""
from __future__ import annotations

import contextlib
import datetime
import io
import json
import math
import re
import statistics
import struct
import subprocess
from argparse import Namespace
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from .common import CheckFailed, run, tool
from .disasm import closure, cmd_stack, disassemble
from .icount import measured_rows
from .sil import field_differences, read_report
from .size import berkeley, linked_cost, member_group
from .symbols import classify, cmd_symbols

FWTOOL = "python -m quadmpc_tools.firmware.fwtool"
AXIS_ENTRY = "qmpc_report_f32_axis_solve"
FLIGHT_ENTRY = "qmpc_smooth_f32_flight_step"
FLIGHT_SOLVE = "qmpc_smooth_f32_axis_solve"     # what the flight step calls
GUIDANCE_ENTRY = "qmpc_f32_guidance_update"
STATUS = {0: "solved", 1: "infeasible", 2: "max_iter", 3: "invalid input"}
PATH_KINDS = {1: "line", 2: "circle", 3: "sine", 4: "polyline"}
GROUP_TITLES = {None: "shared (status, version)",
                "f32": "f32 precision level, shared by both costs (paths, guidance, flight map, …)",
                "report_f32": "report_f32 instance (axis solve, flight step, CasADi maps)",
                "smooth_f32": "smooth_f32 instance (axis solve, flight step, CasADi maps)",
                "f64": "f64 precision", "report_f64": "report_f64 instance",
                "smooth_f64": "smooth_f64 instance"}
# Token of chain_ok in a flight output line: kind, status, error, chain_ok (replay.c).
CHAIN_OK_TOKEN = 3


class Missing(Exception):
    """An input of a section is not in the build directory."""

    def __init__(self, path: Path, target: str) -> None:
        super().__init__(f"not measured: `{path}` is missing (`make -C firmware {target}`)")


@dataclass
class Ctx:
    build: Path
    generated: Path
    firmware: Path
    cross: str
    host_cc: str
    qemu: str
    mhz: float
    cpi: float
    libm_samples: int
    data: dict = field(default_factory=dict)
    work: Path = field(init=False)

    def __post_init__(self) -> None:
        self.work = self.build / "figures"

    def bin(self, name: str) -> str:
        return f"{self.cross}{name}"

    def need(self, path: Path, target: str) -> Path:
        if not path.exists():
            raise Missing(rel(path), target)
        return path

    @property
    def arm(self) -> Path:
        return self.build / "arm"

    @property
    def sil(self) -> Path:
        return self.build / "sil"


#: paths in the commands are shown relative to this directory (the checkout, set by main)
DISPLAY_ROOT = Path.cwd()


def rel(path: Path | str) -> str:
    p = Path(path).resolve()
    try:
        return str(p.relative_to(DISPLAY_ROOT.resolve()))
    except ValueError:
        return str(p)


def n(x: float) -> str:
    """Thousands separator, no decimals."""
    return f"{x:,.0f}"


def table(head: list[str], rows: list[list], align: str = "") -> list[str]:
    align = align or "l" + "r" * (len(head) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    return ["| " + " | ".join(head) + " |", "| " + " | ".join(sep) + " |",
            *("| " + " | ".join(str(c) for c in r) + " |" for r in rows)]


def quiet(fn, args: Namespace) -> int:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return fn(args)


def pct(values: list[float], q: float) -> float:
    """Nearest-rank percentile."""
    s = sorted(values)
    return s[max(0, math.ceil(q * len(s)) - 1)]


def us(instructions: float, ctx: Ctx) -> str:
    return f"{instructions * ctx.cpi / ctx.mhz:,.0f} µs"


def lines(path: Path) -> list[str]:
    return path.read_text().splitlines()


def error_names(ctx: Ctx) -> dict[int, str]:
    """qmpc_error_t values -> names, from the drop's qmpc_status.h."""
    text = (ctx.generated / "include" / "qmpc_status.h").read_text()
    return {int(v): name for name, v in re.findall(r"\b(QMPC_(?:OK|ERR_[A-Z0-9_]+))\s*=\s*(\d+)",
                                                   text)}


def max_iter(ctx: Ctx) -> int:
    """The solver's active-set change cap (the drop's model.json)."""
    return int(json.loads((ctx.generated / "model.json").read_text())["options"]["max_iter"])


def control_period(ctx: Ctx) -> float:
    text = (ctx.generated / "include" / "qmpc_f32_config.h").read_text()
    return float(re.search(r"#define QMPC_F32_DT\s+([0-9.eE+-]+)", text).group(1))


# ------------------------------------------------------------------------------------------
# provenance
# ------------------------------------------------------------------------------------------

def provenance(ctx: Ctx) -> list[str]:
    def first_line(cmd: list[str]) -> str:
        try:
            return subprocess.run(cmd, capture_output=True, text=True,
                                  timeout=30).stdout.splitlines()[0].strip()
        except (OSError, IndexError, subprocess.SubprocessError):
            return "unknown"
    model = json.loads((ctx.generated / "model.json").read_text())
    commit = first_line(["git", "-C", str(ctx.generated), "describe", "--always", "--dirty"])
    out = [f"- generated/: quadmpc {model.get('quadmpc_version', '?')}, content hash "
           f"`{model.get('content_hash', '?')[:16]}`, git `{commit}`",
           f"- {first_line([ctx.bin('gcc'), '--version'])}; {first_line([ctx.qemu, '--version'])}",
           f"- {first_line([ctx.host_cc, '--version'])} (host replay); written "
           f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC"]
    ctx.data["provenance"] = {"content_hash": model.get("content_hash"), "git": commit}
    return out


# ------------------------------------------------------------------------------------------
# flash and RAM
# ------------------------------------------------------------------------------------------

def group_totals(rows) -> dict:
    groups: dict = {}
    for text, data, bss, name in rows:
        g = groups.setdefault(member_group(name), [0, 0, 0, 0])
        g[0] += text
        g[1] += data
        g[2] += bss
        g[3] += 1
    return groups


def sec_members(ctx: Ctx) -> list[str]:
    lib = ctx.need(ctx.arm / "qmpc" / "libqmpc.a", "firmware")
    rows = berkeley(ctx.bin("size"), str(lib))
    order = [None, "f32", "report_f32", "smooth_f32"]
    rows.sort(key=lambda r: (order.index(member_group(r[3])) if member_group(r[3]) in order
                             else 9, r[3]))
    out = [f"`{FWTOOL} size --size {ctx.bin('size')} {rel(lib)}`", ""]
    out += table(["member", "group", "text B", "data B", "bss B"],
                 [[r[3], member_group(r[3]) or "shared", n(r[0]), r[1], r[2]] for r in rows],
                 "llrrr")
    groups = group_totals(rows)
    total = [sum(r[i] for r in rows) for i in range(3)]
    one_cost = sum(groups.get(g, [0])[0] for g in (None, "f32", "smooth_f32"))
    out += ["", *table(["group", "members", "text B", "static RAM B"],
                       [[GROUP_TITLES.get(g, g), v[3], n(v[0]), v[1] + v[2]]
                        for g, v in sorted(groups.items(), key=lambda kv: order.index(kv[0])
                                           if kv[0] in order else 9)]
                       + [["**one cost: shared + f32 + smooth_f32**", "", f"**{n(one_cost)}**",
                           ""],
                          ["**whole archive (both costs, float32)**", len(rows),
                           f"**{n(total[0])}**", f"**{total[1] + total[2]}**"]])]
    example = ctx.arm / "example_controller.o"
    if example.exists():
        (et, ed, eb, _), = berkeley(ctx.bin("size"), str(example))
        out += ["", f"The integration example `{rel(example)}` (`ctrl_update`, three axis "
                f"solves): {n(et)} B of text, {ed + eb} B of static RAM."]
        ctx.data["example_controller"] = {"text": et, "ram": ed + eb}
    ctx.data["members"] = {r[3]: {"text": r[0], "data": r[1], "bss": r[2]} for r in rows}
    ctx.data["groups"] = {str(g): {"text": v[0], "data": v[1], "bss": v[2]}
                          for g, v in groups.items()}
    ctx.data["archive"] = {"text": total[0], "ram": total[1] + total[2], "one_cost": one_cost}
    return out


def sec_f64(ctx: Ctx) -> list[str]:
    lib = ctx.need(ctx.build / "arm-f64" / "qmpc" / "libqmpc.a", "firmware-f64")
    rows = berkeley(ctx.bin("size"), str(lib))
    groups = group_totals(rows)
    json_path = ctx.work / "symbols_f64.json"
    quiet(cmd_symbols, Namespace(lib=str(lib), nm=ctx.bin("nm"), json=str(json_path)))
    forbidden = sorted({sym for _, sym, _ in json.loads(json_path.read_text())["forbidden"]})
    one_cost = sum(groups.get(g, [0])[0] for g in (None, "f64", "smooth_f64"))
    f32 = ctx.data.get("archive", {})
    out = [f"`make -C firmware firmware-f64` (`{FWTOOL} size {rel(lib)}`, `{FWTOOL} symbols "
           f"{rel(lib)}`)", ""]
    out += table(["", "float64 (QMPC_PRECISIONS=f64)", "float32 (default)"],
                 [["whole archive, text B", n(sum(r[0] for r in rows)),
                   n(f32.get("text", 0)) if f32 else "–"],
                  ["one cost (shared + precision + smooth instance), text B", n(one_cost),
                   n(f32.get("one_cost", 0)) if f32 else "–"],
                  ["forbidden references (`fwtool symbols`)", len(forbidden), 0]])
    helpers = [s for s in forbidden if s.startswith("__")]
    out += ["", f"f64 soft-double helpers referenced: {', '.join(f'`{s}`' for s in helpers)}; "
            f"double libm: {', '.join(f'`{s}`' for s in forbidden if s not in helpers)}"]
    ctx.data["f64"] = {"text": sum(r[0] for r in rows), "one_cost": one_cost,
                       "forbidden": forbidden}
    return out


def functions(readelf: str, path: Path) -> dict[str, int]:
    """Defined function symbols of an ELF or archive -> size in bytes (readelf -s)."""
    out: dict[str, int] = {}
    for line in run([readelf, "-sW", str(path)]).splitlines():
        parts = line.split()
        if len(parts) >= 8 and parts[3] == "FUNC" and parts[6] != "UND":
            out[parts[7]] = int(parts[2], 0) if parts[2].startswith("0x") else int(parts[2])
    return out


def sec_linked(ctx: Ctx, guidance: dict | None) -> list[str]:
    lib = ctx.need(ctx.arm / "qmpc" / "libqmpc.a", "firmware")
    lib_funcs = functions(ctx.bin("readelf"), lib)
    images = [(f"`{AXIS_ENTRY}`", "axis", ctx.arm / "footprint.elf",
               ctx.arm / "footprint_baseline.elf"),
              (f"`{FLIGHT_ENTRY}` + `qmpc_f32_guidance_init`", "flight",
               ctx.arm / "footprint_flight.elf", ctx.arm / "footprint_flight_baseline.elf")]
    if guidance:
        images.append((f"`qmpc_f32_guidance_init` + `{GUIDANCE_ENTRY}` (probe)", "guidance",
                       guidance["elf"], guidance["baseline"]))
    rows, data = [], {}
    for title, key, elf, base in images:
        ctx.need(elf, "firmware")
        c = linked_cost(ctx.bin("size"), ctx.bin("nm"), str(elf), str(base))
        have, had = functions(ctx.bin("readelf"), elf), functions(ctx.bin("readelf"), base)
        pulled = {f: size for f, size in have.items() if f not in had and f not in lib_funcs}
        ram = ", ".join(f"`{line.split()[-1]}` {n(int(line.split()[1], 16))}"
                        for line in c["ram_symbols"]) or "–"
        rows.append([title, n(c["text"]), n(c["data"]), n(c["bss"]), f"**{n(c['flash'])}**",
                     n(c["ram"]), ram, f"{n(sum(pulled.values()))}: "
                     + ", ".join(sorted(pulled)) if pulled else "–"])
        data[key] = {k: c[k] for k in ("text", "data", "bss", "flash", "ram")}
        data[key]["libc_libm"] = pulled
    cmd = (f"`{FWTOOL} size --size {ctx.bin('size')} {rel(lib)} --footprint "
           f"{rel(ctx.arm / 'footprint.elf')} --baseline {rel(ctx.arm / 'footprint_baseline.elf')}"
           f" --linked {FLIGHT_ENTRY} {rel(ctx.arm / 'footprint_flight.elf')} "
           f"{rel(ctx.arm / 'footprint_flight_baseline.elf')}`")
    out = [cmd + (" (guidance row: `fwtool figures --probe`)" if guidance else ""), ""]
    out += table(["entry point", "text B", "data B", "bss B", "flash B", "static RAM B",
                  "RAM symbols added (B)", "libm/libc functions linked (code B: names)"], rows,
                 "lrrrrrll")
    ctx.data["linked"] = data
    return out


def sec_symbols(ctx: Ctx) -> list[str]:
    lib = ctx.need(ctx.arm / "qmpc" / "libqmpc.a", "firmware")
    json_path = ctx.work / "symbols.json"
    rc = quiet(cmd_symbols, Namespace(lib=str(lib), nm=ctx.bin("nm"), json=str(json_path)))
    rep = json.loads(json_path.read_text())
    by_refs: dict[str, list[str]] = {}
    for member, ext in sorted(rep["externals"].items()):
        by_refs.setdefault(" ".join(ext) or "–", []).append(member)
    out = [f"`{FWTOOL} symbols --nm {ctx.bin('nm')} {rel(lib)}`", ""]
    out += table(["external references", "members"],
                 [[refs, ", ".join(m.removesuffix(".o") for m in members)]
                  for refs, members in sorted(by_refs.items())], "ll")
    allrefs = sorted({s for ext in rep["externals"].values() for s in ext})
    out += ["", f"All references: {', '.join(f'`{s}`' for s in allrefs)}. Result: "
            + ("**OK**, none forbidden." if rc == 0 and not rep["forbidden"] else
               f"**FAIL**: {rep['forbidden']}")]
    ctx.data["symbols"] = {"references": allrefs, "forbidden": rep["forbidden"],
                           "unknown": [s for s in allrefs if classify(s) == "unknown"]}
    return out


# ------------------------------------------------------------------------------------------
# stack
# ------------------------------------------------------------------------------------------

def painted(report: Path) -> dict:
    rows = [r for r in read_report(str(report)) if r["stack"] > 0]
    stacks = [r["stack"] for r in rows]
    return {"calls": len(stacks), "max": max(stacks), "median": statistics.median(stacks)}


def sec_stack(ctx: Ctx) -> list[str]:
    ci = sorted(str(p) for p in (ctx.arm / "qmpc").glob("*.ci"))
    if not ci:
        raise Missing(rel(ctx.arm / "qmpc" / "*.ci"), "firmware")
    elf = ctx.need(ctx.arm / "whole_lib.elf", "firmware")
    json_path = ctx.work / "stack.json"
    entries = [AXIS_ENTRY, GUIDANCE_ENTRY, FLIGHT_SOLVE, FLIGHT_ENTRY]
    quiet(cmd_stack, Namespace(ci=ci, entry=[AXIS_ENTRY], also=entries[1:], elf=str(elf),
                               objdump=ctx.bin("objdump"), max_bytes=None, json=str(json_path)))
    found = {e["entry"]: e for e in json.loads(json_path.read_text())["entries"]}
    measured = {}
    for entry, report in ((AXIS_ENTRY, ctx.sil / "report_qemu.txt"),
                          (FLIGHT_ENTRY, ctx.sil / "flight_report_qemu.txt")):
        if report.exists():
            measured[entry] = painted(report)
    rows = []
    for entry in entries:
        if entry not in found:
            continue
        e = found[entry]
        chain = " → ".join(f"{p['function']} {p['bytes']}" for p in e["path"])
        m = measured.get(entry)
        rows.append([f"`{entry}`", f"**{n(e['bytes'])}**", chain,
                     f"**{n(m['max'])}** / {n(m['median'])} ({m['calls']} calls)" if m else "–"])
    out = [f"`{FWTOOL} stack --objdump {ctx.bin('objdump')} --entry {AXIS_ENTRY} "
           + " ".join(f"--also {e}" for e in entries[1:])
           + f" --elf {rel(elf)} {rel(ctx.arm / 'qmpc')}/*.ci`; painted: `{FWTOOL} report "
           f"{rel(ctx.sil / 'report_qemu.txt')}` and `… {rel(ctx.sil / 'flight_report_qemu.txt')}`",
           ""]
    out += table(["entry", "static bound B", "deepest chain (frame B)",
                  "painted max / median B (SIL calls)"], rows, "lrll")
    ctx.data["stack"] = {k: {"bound": v["bytes"], "path": v["path"],
                             "painted": measured.get(k)} for k, v in found.items()}
    return out


# ------------------------------------------------------------------------------------------
# instruction counts
# ------------------------------------------------------------------------------------------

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
    r = json.loads(js.read_text())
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

def compare_row(ctx: Ctx, a: str, b: str, label: str, target: str) -> tuple[list, dict]:
    pa, pb = ctx.need(ctx.sil / a, target), ctx.need(ctx.sil / b, target)
    la, lb = lines(pa), lines(pb)
    words = len(la[0].split()) - 1 if la else 0
    d = field_differences(la, lb)
    same = la == lb
    res = {"records": len(la), "words": words, "bit_exact": same, "differ": len(d["differ"])}
    return ([label, f"`{FWTOOL} compare {rel(pa)} {rel(pb)}`", len(la), words,
             "**bit-exact**" if same else f"{len(d['differ'])} records differ"], res)


def sec_sil(ctx: Ctx) -> list[str]:
    rows, data = [], {}
    for key, a, b, label, target in (
            ("axis_qemu_host", "outputs_qemu.txt", "outputs_host.txt",
             "axis: QEMU Cortex-M4F = host x86-64", "sil"),
            ("axis_qemu_python", "outputs_qemu.txt", "expected_python.txt",
             "axis: QEMU = Python binding", "sil"),
            ("flight_sil_libm_qemu_host", "flight_outputs_qemu_sil_libm.txt",
             "flight_outputs_host_sil_libm.txt", "flight, SIL libm: QEMU = host", "sil"),
            ("flight_sil_libm_qemu_python", "flight_outputs_qemu_sil_libm.txt",
             "flight_expected_python_sil_libm.txt", "flight, SIL libm: QEMU = Python", "sil"),
            ("flight_glibc_host_python", "flight_outputs_host.txt",
             "flight_expected_python.txt", "flight, glibc: host = Python binding", "sil"),
            ("flight_newlib_vs_glibc", "flight_outputs_qemu.txt", "flight_outputs_host.txt",
             "flight, own libm: QEMU + newlib vs host + glibc", "sil")):
        row, res = compare_row(ctx, a, b, label, target)
        rows.append(row)
        data[key] = res
    for name in ("flight_outputs_qemu.txt", "flight_outputs_host.txt",
                 "flight_outputs_qemu_sil_libm.txt"):
        out_lines = lines(ctx.sil / name)
        data.setdefault("chain_ok_0", {})[name] = sum(
            line.split()[CHAIN_OK_TOKEN] != "00000001" for line in out_lines)
    out = ["`make -C firmware sil` (the comparisons it runs)", ""]
    out += table(["comparison", "command", "records", "words", "result"], rows, "llrrl")
    out += ["", "Records whose carried guidance state differs from the recorded one "
            "(`chain_ok` = 0): " + ", ".join(f"{k} {v}" for k, v in data["chain_ok_0"].items())
            + "."]
    out += [""] + sil_inputs(ctx, data)
    out += [""] + newlib_vs_glibc(ctx, data)
    ctx.data["sil"] = data
    return out


def sil_inputs(ctx: Ctx, data: dict) -> list[str]:
    axis = read_report(str(ctx.need(ctx.sil / "report_qemu.txt", "sil")))
    flight = read_report(str(ctx.need(ctx.sil / "flight_report_qemu.txt", "sil")))
    outs = lines(ctx.sil / "flight_outputs_host.txt")
    errors = Counter(int(line.split()[2], 16) for line in outs)
    names = error_names(ctx)
    scen = flight_scenarios(ctx.sil / "flight_inputs.txt")
    per = Counter("edge cases" if s.startswith("edge") else s for s, _ in scen)
    chained = sum(1 for line in lines(ctx.sil / "flight_inputs.txt")
                  if line.startswith("flight ") and line.split()[1] == "00000001")

    def statuses(rows):
        c = Counter(r["status"] for r in rows)
        return ", ".join(f"{c[s]} {STATUS[s]}" for s in sorted(c))
    out = [f"Records (`{rel(ctx.sil / 'report_qemu.txt')}`, "
           f"`{rel(ctx.sil / 'flight_report_qemu.txt')}`, `# <scenario>` lines of the inputs):",
           ""]
    out += table(["kind", "records", "statuses", "active-set changes median / max"],
                 [["axis", len(axis), statuses(axis),
                   f"{statistics.median(r['iterations'] for r in axis):g} / "
                   f"{max(r['iterations'] for r in axis)}"],
                  ["flight", len(flight), statuses(flight),
                   f"{statistics.median(r['iterations'] for r in flight):g} / "
                   f"{max(r['iterations'] for r in flight)} (sum of 3 axes)"]], "lrll")
    out += ["", "Flight records per scenario: " + ", ".join(f"{k} {v}" for k, v in per.items())
            + f"; {chained} continue the previous record's guidance state (`chain` = 1). "
            "Errors (host outputs): " + ", ".join(f"`{names.get(k, k)}` {v}"
                                                  for k, v in sorted(errors.items())) + "."]
    data["axis_records"] = len(axis)
    data["flight_records"] = len(flight)
    data["axis_status"] = dict(Counter(STATUS[r["status"]] for r in axis))
    data["flight_status"] = dict(Counter(STATUS[r["status"]] for r in flight))
    data["flight_scenarios"] = dict(per)
    data["flight_errors"] = {str(k): v for k, v in errors.items()}
    return out


FLIGHT_FIELD_GROUPS = (
    ("thrust", ("thrust",), "m/s²"),
    ("body rates", ("body_rates[0]", "body_rates[1]", "body_rates[2]"), "rad/s"),
    ("jerk (first planned)", ("jerk[0]", "jerk[1]", "jerk[2]"), "m/s³"),
    ("acc_cmd", ("acc_cmd[0]", "acc_cmd[1]", "acc_cmd[2]"), "m/s²"),
    ("VTP", ("vtp[0]", "vtp[1]", "vtp[2]"), "m"),
    ("nearest point", ("nearest[0]", "nearest[1]", "nearest[2]"), "m"),
    ("cross-track", ("cross_track",), "m"),
    ("progress", ("progress",), "m"),
    ("per-step limits", tuple(f"limits_{a}.{f}" for a in "xyz"
                              for f in ("p_min", "p_max", "v_max", "a_min", "a_max", "j_max")),
     ""),
    ("guidance state after (s, progress, last_pos)",
     ("guidance.s", "guidance.progress", "guidance.last_pos[0]", "guidance.last_pos[1]",
      "guidance.last_pos[2]"), ""))


def newlib_vs_glibc(ctx: Ctx, data: dict) -> list[str]:
    qemu = lines(ctx.sil / "flight_outputs_qemu.txt")
    host = lines(ctx.sil / "flight_outputs_host.txt")
    scen = flight_scenarios(ctx.sil / "flight_inputs.txt")
    d = field_differences(qemu, host)
    per_scen: dict[str, list[int]] = {}
    for i, (s, _) in enumerate(scen):
        key = "edge cases" if s.startswith("edge") else s
        per_scen.setdefault(key, [0, 0])[1] += 1
    for i in d["differ"]:
        s = scen[i][0]
        per_scen["edge cases" if s.startswith("edge") else s][0] += 1
    iters = sum(1 for i in d["differ"]
                if any(qemu[i].split()[1 + j] != host[i].split()[1 + j]
                       for j in iteration_words()))
    axis_iter_changes = sum(
        1 for i in d["differ"] for j in iteration_words()
        if qemu[i].split()[1 + j] != host[i].split()[1 + j])
    rows = []
    fields = d["fields"]
    for title, names, unit in FLIGHT_FIELD_GROUPS:
        hit = [fields[k] for k in names if k in fields]
        if not hit:
            rows.append([title, 0, "–", "–"])
            continue
        recs = max(h[0] for h in hit)
        rows.append([title, recs, max(h[1] for h in hit),
                     f"{max(h[2] for h in hit):.2g} {unit}".strip()])
    out = [f"newlib (QEMU) against glibc (host), `{FWTOOL} compare "
           f"{rel(ctx.sil / 'flight_outputs_qemu.txt')} {rel(ctx.sil / 'flight_outputs_host.txt')}"
           " --informational`: differing records per scenario: "
           + ", ".join(f"{k} {v[0]} of {v[1]}" for k, v in per_scen.items())
           + f". {iters} records have an axis solve with a different number of active-set "
           f"changes ({axis_iter_changes} axis solves in all).", ""]
    out += table(["output", "records differing", "max ulp", "max abs difference"], rows)
    data["newlib_vs_glibc"] = {"differ": len(d["differ"]), "per_scenario": per_scen,
                               "records_iterations_differ": iters,
                               "axis_solves_iterations_differ": axis_iter_changes,
                               "fields": {r[0]: r[1:] for r in rows}}
    return out


def iteration_words() -> list[int]:
    """Output-word indices (after the kind) of the three axis results' iteration counts."""
    from .sil import OUTPUT_FIELDS
    return [i for i, (name, _) in enumerate(OUTPUT_FIELDS["flight"])
            if name.endswith(".iterations")]


# ------------------------------------------------------------------------------------------
# flag variants (built by `make -C firmware figures`)
# ------------------------------------------------------------------------------------------

def fused_count(objdump: str, path: Path) -> int:
    return sum(1 for line in run([objdump, "-d", str(path)]).splitlines()
               if re.search(r"\tv(f|fn)m[as]\.f", line))


def errno_callers(objdump: str, elf: Path) -> list[str]:
    """Functions of a linked image that call newlib's __errno (what links its reentrancy
    state, impure_data)."""
    out, cur = set(), None
    for line in run([objdump, "-d", str(elf)]).splitlines():
        m = re.match(r"^[0-9a-f]{8} <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
        elif re.search(r"\tbl?(\.w)?\s+[0-9a-f]+ <__errno>", line) and cur != "__errno":
            out.add(cur)
    return sorted(out)


def sec_flags(ctx: Ctx) -> list[str]:
    out, data = [], {}
    fc = ctx.build / "arm-fp-contract"
    lib = ctx.need(fc / "qmpc" / "libqmpc.a", "figures")
    a = lines(ctx.need(ctx.sil / "outputs_qemu_fp_contract.txt", "figures"))
    b = lines(ctx.sil / "outputs_host.txt")
    d = field_differences(a, b)
    it = sum(1 for x, y in zip(a, b) if x.split()[2] != y.split()[2])
    jerk0 = d["fields"].get("jerk[0]", [0, 0, 0.0])
    fused = fused_count(ctx.bin("objdump"), lib)
    fused_prod = fused_count(ctx.bin("objdump"), ctx.arm / "qmpc" / "libqmpc.a")
    flight = ctx.sil / "flight_outputs_qemu_fp_contract.txt"
    fl = field_differences(lines(flight), lines(ctx.sil / "flight_outputs_qemu.txt")) \
        if flight.exists() else None
    out += ["`make -C firmware figures`: the library rebuilt with `QMPC_CFLAGS=\"-O2 "
            "-ffp-contract=fast\"` (what GCC does by default in GNU C modes) into "
            f"`{rel(fc)}`, its replay run under QEMU on the same inputs", ""]
    out += table(["", "-ffp-contract=fast", "-ffp-contract=off (shipped)"],
                 [["fused multiply-add instructions in libqmpc.a (vfma/vfms/vfnma/vfnms)",
                   fused, fused_prod],
                  ["axis records differing from the host build", f"{len(d['differ'])} of {len(a)}",
                   "0"],
                  ["… with a different number of active-set changes", it, "0"],
                  ["max abs difference of jerk[0]", f"{jerk0[2]:.2g} m/s³", "0"]]
                 + ([["flight records differing from the shipped QEMU replay",
                      f"{len(fl['differ'])} of {len(lines(flight))}", "0"]] if fl else []))
    data["fp_contract"] = {"fused": fused, "fused_shipped": fused_prod,
                           "axis_differ": len(d["differ"]), "axis_records": len(a),
                           "iterations_differ": it, "jerk0_max_abs": jerk0[2],
                           "flight_differ": len(fl["differ"]) if fl else None}
    nm_dir = ctx.build / "arm-no-math-errno"
    if (nm_dir / "footprint.elf").exists():
        rows = []
        for key, title, elf, base in (
                ("axis", AXIS_ENTRY, "footprint.elf", "footprint_baseline.elf"),
                ("flight", FLIGHT_ENTRY, "footprint_flight.elf", "footprint_flight_baseline.elf")):
            c = linked_cost(ctx.bin("size"), ctx.bin("nm"), str(nm_dir / elf), str(nm_dir / base))
            shipped = ctx.data.get("linked", {}).get(key, {})
            rows.append([f"`{title}` linked: flash / static RAM B",
                         f"{n(c['flash'])} / {n(c['ram'])}",
                         f"{n(shipped.get('flash', 0))} / {n(shipped.get('ram', 0))}"])
            callers = errno_callers(ctx.bin("objdump"), nm_dir / elf)
            shipped_callers = errno_callers(ctx.bin("objdump"), ctx.arm / elf)
            rows.append(["… functions calling `__errno` in that image",
                         ", ".join(callers) or "none", ", ".join(shipped_callers) or "none"])
            data.setdefault("no_math_errno", {})[key] = {"flash": c["flash"], "ram": c["ram"],
                                                         "ram_symbols": c["ram_symbols"],
                                                         "errno_callers": callers,
                                                         "errno_callers_shipped": shipped_callers}
        for key, mine, ref in (("axis", "outputs_qemu_no_math_errno.txt", "outputs_qemu.txt"),
                               ("flight", "flight_outputs_qemu_no_math_errno.txt",
                                "flight_outputs_qemu.txt")):
            p = ctx.sil / mine
            if p.exists():
                same = lines(p) == lines(ctx.sil / ref)
                rows.append([f"{key} SIL outputs (QEMU)",
                             "bit-identical" if same else "DIFFERENT", "reference"])
                data["no_math_errno"][key + "_identical"] = same
        out += ["", f"The same with `QMPC_CFLAGS=\"-O2 -ffp-contract=off -fno-math-errno\"` "
                f"(`{rel(nm_dir)}`):", ""]
        out += table(["", "-fno-math-errno", "shipped flags"], rows)
    ctx.data["flags"] = data
    return out


# ------------------------------------------------------------------------------------------
# probes (--probe): struct sizes, guidance alone, libm
# ------------------------------------------------------------------------------------------

STRUCTS = ("qmpc_f32_flight_command_t", "qmpc_f32_guidance_t", "qmpc_f32_flight_config_t",
           "qmpc_f32_flight_state_t", "qmpc_f32_path_t", "qmpc_f32_axis_limits_t",
           "qmpc_f32_axis_result_t", "qmpc_f32_vtp_t")
ARM_ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
APP_FLAGS = ["-O2", "-ffp-contract=off", "-std=c99", "-Wall", "-Wextra", "-Werror"]

GUIDANCE_FOOTPRINT_C = r"""/* fwtool figures probe: what qmpc_f32_guidance_init + _update add to an image. */
#include <stdint.h>
#include "qmpc.h"
extern uint32_t _estack;
void Reset_Handler(void);
volatile float fp_words[16];
volatile float fp_out;
qmpc_f32_guidance_t fp_guidance;
void Reset_Handler(void)
{
    qmpc_f32_path_t path;
    qmpc_f32_vtp_t vtp;
    qmpc_f32_real pos[3];
    int k;
    path.kind = (int)fp_words[0];
    for (k = 0; k < 3; ++k) {
        path.origin[k] = fp_words[1 + k];
        path.direction[k] = fp_words[4 + k];
        pos[k] = fp_words[7 + k];
    }
    path.length = fp_words[10];
    path.radius = fp_words[11];
    path.clockwise = (int)fp_words[12];
    path.amplitude = fp_words[13];
    path.wavelength = fp_words[14];
    path.points = 0;
    path.count = 0;
    path.closed = 0;
#ifdef BASELINE
    vtp.cross_track = path.origin[0] + path.direction[1] + path.length + path.radius
                      + path.amplitude + path.wavelength + pos[0] + pos[1] + pos[2]
                      + fp_words[15] + (float)(path.kind + path.clockwise) + fp_guidance.s;
#else
    (void)qmpc_f32_guidance_init(&fp_guidance, &path, pos);
    (void)qmpc_f32_guidance_update(&fp_guidance, &path, pos, fp_words[15], &vtp);
#endif
    fp_out = vtp.cross_track;
    for (;;) {
    }
}
__attribute__((section(".isr_vector"), used))
static void (*const vector_table[2])(void) = {(void (*)(void))(&_estack), Reset_Handler};
"""

LIBM_PROBE_C = r"""/* fwtool figures probe: sinf, cosf, atan2f of the platform libm on N pseudo-random
 * arguments (xorshift32: the same arguments on every IEEE platform). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
static uint32_t rng = 2463534242u;
static float unit(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return (float)(rng >> 8) * 0x1p-24f;
}
static unsigned long bits(float x)
{
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return (unsigned long)u;
}
int main(int argc, char **argv)
{
    long i, count = argc > 2 ? atol(argv[2]) : 20000;
    FILE *f;
    if (argc < 2 || (f = fopen(argv[1], "w")) == 0) {
        return 1;
    }
    for (i = 0; i < count; ++i) {
        volatile float x = -10.0f + 20.0f * unit();
        volatile float y = -50.0f + 100.0f * unit();
        volatile float z = -50.0f + 100.0f * unit();
        const float s = sinf(x), c = cosf(x), a = atan2f(y, z);
        fprintf(f, "%08lx %08lx %08lx %08lx %08lx %08lx\n", bits(x), bits(y), bits(z), bits(s),
                bits(c), bits(a));
    }
    return fclose(f) != 0;
}
"""


def probe_structs(ctx: Ctx) -> dict:
    src = ctx.work / "sizes.c"
    src.write_text('#include "qmpc.h"\n' + "".join(
        f"char size_{t}[sizeof({t})];\n" for t in STRUCTS))
    obj = ctx.work / "sizes.o"
    run([ctx.bin("gcc"), *ARM_ARCH, *APP_FLAGS, "-I", str(ctx.generated / "include"),
         "-fno-common", "-c", str(src), "-o", str(obj)])
    sizes = {}
    for line in run([ctx.bin("nm"), "-S", str(obj)]).splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[3].startswith("size_"):
            sizes[parts[3][5:]] = int(parts[1], 16)
    return sizes


def probe_guidance(ctx: Ctx) -> dict:
    src = ctx.work / "footprint_guidance.c"
    src.write_text(GUIDANCE_FOOTPRINT_C)
    lib = ctx.need(ctx.arm / "qmpc" / "libqmpc.a", "firmware")
    ld = ctx.firmware / "arm" / "mps2_an386.ld"
    out = {}
    for key, defs in (("elf", []), ("baseline", ["-DBASELINE"])):
        elf = ctx.work / f"footprint_guidance{'_baseline' if defs else ''}.elf"
        run([ctx.bin("gcc"), *ARM_ARCH, *APP_FLAGS, "-ffunction-sections", "-fdata-sections",
             *defs, "-I", str(ctx.generated / "include"), "-nostartfiles", "-nostdlib", "-T",
             str(ld), "-Wl,--gc-sections", "-o", str(elf), str(src), str(lib), "-lm", "-lc",
             "-lgcc"])
        out[key] = elf
    return out


def ulp(a: int, b: int) -> int:
    def ordered(u: int) -> int:
        return (0x80000000 - (u & 0x7FFFFFFF)) if u & 0x80000000 else (0x80000000 + u)
    return abs(ordered(a) - ordered(b))


def f32_bits(x: float) -> int:
    return struct.unpack("<I", struct.pack("<f", x))[0]


def probe_libm(ctx: Ctx) -> dict:
    """Run the libm probe on QEMU (newlib; SIL libm) and on the host (glibc; SIL libm)."""
    src = ctx.work / "libm_probe.c"
    src.write_text(LIBM_PROBE_C)
    startup = ctx.need(ctx.arm / "startup.o", "firmware")
    ld = ctx.firmware / "arm" / "mps2_an386.ld"
    arm_sil = ctx.need(ctx.arm / "sil_libm.o", "firmware")
    host_sil = ctx.need(ctx.build / "host" / "sil_libm.o", "sil")
    N = str(ctx.libm_samples)
    results = {}
    for key, extra in (("newlib", []), ("arm_sil_libm", [str(arm_sil)])):
        elf = ctx.work / f"libm_probe_{key}.elf"
        run([ctx.bin("gcc"), *ARM_ARCH, *APP_FLAGS, "-nostartfiles", "-T", str(ld), "-o",
             str(elf), str(startup), str(src), *extra, "-Wl,--start-group", "-lc", "-lm",
             "-lrdimon", "-lgcc", "-Wl,--end-group"])
        out = f"libm_{key}.txt"
        run([ctx.qemu, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
             "-semihosting-config", f"enable=on,target=native,arg=probe,arg={out},arg={N}",
             "-kernel", str(elf)], cwd=ctx.work, timeout=600)
        results[key] = lines(ctx.work / out)
    for key, extra in (("glibc", []), ("host_sil_libm", [str(host_sil)])):
        exe = ctx.work / f"libm_probe_{key}"
        run([ctx.host_cc, *APP_FLAGS, "-o", str(exe), str(src), *extra, "-lm"])
        out = f"libm_{key}.txt"
        run([str(exe), out, N], cwd=ctx.work)
        results[key] = lines(ctx.work / out)
    args = [r.split()[:3] for r in results["glibc"]]
    for key, rows in results.items():
        if [r.split()[:3] for r in rows] != args:
            raise CheckFailed(f"libm probe: {key} saw different arguments than glibc")
    ref = []
    for x, y, z in args:
        fx, fy, fz = (struct.unpack("<f", struct.pack("<I", int(w, 16)))[0] for w in (x, y, z))
        ref.append((f32_bits(math.sin(fx)), f32_bits(math.cos(fx)), f32_bits(math.atan2(fy, fz))))
    stats: dict = {}
    for key, rows in results.items():
        vals = [tuple(int(w, 16) for w in r.split()[3:]) for r in rows]
        for j, fn in enumerate(("sinf", "cosf", "atan2f")):
            wrong = [ulp(v[j], r[j]) for v, r in zip(vals, ref) if v[j] != r[j]]
            stats.setdefault(fn, {})[key] = {"not_correctly_rounded": len(wrong),
                                             "max_ulp": max(wrong, default=0)}
        stats.setdefault("_vals", {})[key] = vals
    vals = stats.pop("_vals")
    for j, fn in enumerate(("sinf", "cosf", "atan2f")):
        diff = [ulp(a[j], b[j]) for a, b in zip(vals["newlib"], vals["glibc"]) if a[j] != b[j]]
        stats[fn]["newlib_vs_glibc"] = {"differ": len(diff), "max_ulp": max(diff, default=0)}
        stats[fn]["sil_libm_arm_eq_host"] = all(a[j] == b[j] for a, b in
                                                zip(vals["arm_sil_libm"], vals["host_sil_libm"]))
    stats["samples"] = len(args)
    return stats


def sec_probes(ctx: Ctx, sizes: dict | None, libm: dict | None) -> list[str]:
    out = []
    if sizes:
        out += [f"`{FWTOOL} figures --probe`: `sizeof` on the Cortex-M4F (arm-none-eabi-gcc, "
                f"{rel(ctx.work / 'sizes.c')})", ""]
        out += table(["caller-owned struct", "bytes"], [[f"`{k}`", v] for k, v in sizes.items()])
        out.append("")
    if libm:
        N = libm["samples"]

        def p(k: int) -> str:
            return f"{k} ({100 * k / N:.2f} %)"
        out += [f"`{FWTOOL} figures --probe`: {N:,} pseudo-random arguments, x in [−10, 10] rad "
                "for sinf/cosf, (y, x) in [−50, 50]² for atan2f "
                f"({rel(ctx.work / 'libm_probe.c')}); reference `(float)sin((double)x)` etc. "
                "(Python's math, i.e. glibc's double functions)", ""]
        rows = []
        for fn in ("sinf", "cosf", "atan2f"):
            s = libm[fn]
            rows.append([f"`{fn}`", f"**{p(s['newlib_vs_glibc']['differ'])}**",
                         s["newlib_vs_glibc"]["max_ulp"],
                         f"{p(s['newlib']['not_correctly_rounded'])}, max "
                         f"{s['newlib']['max_ulp']} ulp",
                         f"{p(s['glibc']['not_correctly_rounded'])}, max "
                         f"{s['glibc']['max_ulp']} ulp",
                         f"{p(s['host_sil_libm']['not_correctly_rounded'])}; "
                         + ("same bits on both" if s["sil_libm_arm_eq_host"] else
                            "**differs** M4F/host")])
        out += table(["function", "newlib ≠ glibc", "max ulp apart", "newlib ≠ reference",
                      "glibc ≠ reference", "sil_libm.c ≠ reference (M4F = host?)"], rows,
                     "lrrlll")
    return out


# ------------------------------------------------------------------------------------------
# summary (the README table) and main
# ------------------------------------------------------------------------------------------

def summary(ctx: Ctx) -> list[str]:
    d = ctx.data
    lk, st = d.get("linked", {}), d.get("stack", {})
    ia, iflt = d.get("icount_axis"), d.get("icount_flight")

    def get(fn, default="–"):
        try:
            return fn()
        except (KeyError, TypeError):
            return default
    period = get(lambda: ia["period_s"], get(lambda: iflt["period_s"], None))
    rows = [
        ["flash added to an image (`--gc-sections`), text + data",
         get(lambda: f"{n(lk['axis']['flash'])} B ({n(lk['axis']['text'])} text + "
                     f"{n(lk['axis']['data'])} data)"),
         get(lambda: f"{n(lk['flight']['flash'])} B ({n(lk['flight']['text'])} text + "
                     f"{n(lk['flight']['data'])} data)")],
        ["static RAM of the library / added to an image (newlib state)",
         get(lambda: f"{d['archive']['ram']} B / {n(lk['axis']['ram'])} B"),
         get(lambda: f"{d['archive']['ram']} B / {n(lk['flight']['ram'])} B")],
        ["worst-case stack: static bound / painted max",
         get(lambda: f"{n(st[AXIS_ENTRY]['bound'])} B / {n(st[AXIS_ENTRY]['painted']['max'])} B"),
         get(lambda: f"{n(st[FLIGHT_ENTRY]['bound'])} B / "
                     f"{n(st[FLIGHT_ENTRY]['painted']['max'])} B")],
        ["instructions, QEMU trace (median / max)",
         get(lambda: f"{n(ia['median'])} / {n(ia['max'])}"),
         get(lambda: f"{n(iflt['median'])} / {n(iflt['max'])}")],
        [f"implied at {ctx.mhz:g} MHz, CPI {ctx.cpi:g} (median / max)",
         get(lambda: f"{ia['us_median']:,.0f} µs / {ia['us_max']:,.0f} µs"),
         get(lambda: f"{iflt['us_median']:,.0f} µs / {iflt['us_max']:,.0f} µs ("
                     f"{100 * iflt['us_median'] * 1e-6 / period:.2f}–"
                     f"{100 * iflt['us_max'] * 1e-6 / period:.2f} % of an "
                     f"{period * 1e3:g} ms period)")],
        ["SIL records bit-exact (QEMU = host = Python)",
         get(lambda: f"{d['sil']['axis_records']} of {d['sil']['axis_records']}"
             if d["sil"]["axis_qemu_host"]["bit_exact"] and d["sil"]["axis_qemu_python"]["bit_exact"]
             else "NO"),
         get(lambda: f"{d['sil']['flight_records']} of {d['sil']['flight_records']} with one libm; "
                     f"{d['sil']['newlib_vs_glibc']['differ']} differ newlib vs glibc")],
    ]
    return (["Collected from the sections below (the README's firmware table).", ""]
            + table(["", "axis solve (`qmpc_report_f32`)",
                     "flight step (`qmpc_smooth_f32`: guidance + 3 solves + map)"], rows, "lll"))


def cmd_figures(args) -> int:
    repo = Path(__file__).resolve().parents[3]
    ctx = Ctx(build=Path(args.build).resolve(),
              generated=Path(args.generated or repo / "generated").resolve(),
              firmware=Path(args.firmware_dir or repo / "firmware").resolve(),
              cross=args.cross, host_cc=args.host_cc, qemu=args.qemu, mhz=args.mhz,
              cpi=args.cpi, libm_samples=args.libm_samples)
    global DISPLAY_ROOT
    DISPLAY_ROOT = ctx.firmware.parent
    if not ctx.build.is_dir():
        raise CheckFailed(f"{ctx.build} is not a directory: run make -C firmware figures")
    ctx.work.mkdir(parents=True, exist_ok=True)
    tool(ctx.bin("size"))
    sections: list[tuple[str, list[str]]] = []
    problems: list[str] = []

    def section(title: str, fn, *a) -> None:
        try:
            body = fn(ctx, *a)
        except Missing as exc:
            body = [f"*{exc}*"]
            problems.append(f"{title}: {exc}")
        except CheckFailed as exc:
            body = [f"*failed: {exc}*"]
            problems.append(f"{title}: {exc}")
        sections.append((title, body))

    sizes = libm = guidance = None
    probe_problems = []
    if args.probe:
        for name, fn in (("struct sizes", probe_structs), ("guidance footprint", probe_guidance),
                         ("libm", probe_libm)):
            try:
                res = fn(ctx)
            except (Missing, CheckFailed, subprocess.SubprocessError) as exc:
                probe_problems.append(f"probe {name}: {exc}")
                continue
            if name == "struct sizes":
                sizes = res
            elif name == "guidance footprint":
                guidance = res
            else:
                libm = res
        problems += probe_problems
        ctx.data["structs"] = sizes
        ctx.data["libm"] = libm
    section("Flash per library member", sec_members)
    section("Float64 instead (for comparison)", sec_f64)
    section("What an entry point adds to a linked image", sec_linked, guidance)
    section("External references", sec_symbols)
    section("Stack", sec_stack)
    section("Instructions per axis solve", sec_icount, False)
    section("Instructions per flight step", sec_icount, True)
    section("Software in the loop", sec_sil)
    section("Flag experiments", sec_flags)
    if args.probe:
        section("Probes: caller structs and libm", sec_probes, sizes, libm)
    body = ["# quadmpc firmware figures", "",
            f"Written by `{FWTOOL} figures --build {rel(ctx.build)} --out {rel(args.out)}"
            + (" --probe" if args.probe else "") + "`; regenerate everything with "
            "`make -C firmware figures` (docs/firmware.md quotes this file).", ""]
    try:
        body += provenance(ctx)
    except (OSError, json.JSONDecodeError) as exc:
        body.append(f"- provenance unavailable: {exc}")
    body += ["", "## Summary", "", *summary(ctx)]
    for title, lines_ in sections:
        body += ["", f"## {title}", "", *lines_]
    if problems:
        body += ["", "## Not measured", "", *(f"- {p}" for p in problems)]
    Path(args.out).write_text("\n".join(body) + "\n")
    json_out = args.json or str(Path(args.out).with_suffix(".json"))
    Path(json_out).write_text(json.dumps(ctx.data, indent=2, sort_keys=True, default=str) + "\n")
    print(f"wrote {args.out} ({len(sections)} sections, {len(problems)} not measured) and "
          f"{json_out}")
    for p in problems:
        print(f"  not measured: {p}")
    return 0
