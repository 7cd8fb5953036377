"""fwtool figures: flash per member, linked cost per entry point, external symbols, stack."""
from __future__ import annotations

import json
import statistics
from argparse import Namespace
from pathlib import Path

from .common import run
from .disasm import cmd_stack
from .sil import read_report
from .size import berkeley, linked_cost, member_group
from .symbols import classify, cmd_symbols
from .figures_ctx import (
    AXIS_ENTRY, Ctx, FLIGHT_ENTRY, FLIGHT_SOLVE, FWTOOL, GROUP_TITLES, GUIDANCE_ENTRY, Missing,
    group_totals, n, quiet, rel, table
)
from quadmpc.arguments import read_text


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
    forbidden = sorted({sym for _, sym, _ in json.loads(read_text(json_path))["forbidden"]})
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
    rep = json.loads(read_text(json_path))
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
    found = {e["entry"]: e for e in json.loads(read_text(json_path))["entries"]}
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

