"""fwtool figures: every measured firmware figure that docs/firmware.md quotes,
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

import json
import subprocess
from pathlib import Path

from .common import CheckFailed, tool
from . import figures_ctx
from .figures_ctx import AXIS_ENTRY, Ctx, FLIGHT_ENTRY, FWTOOL, Missing, n, provenance, rel, table
from .figures_size import sec_f64, sec_linked, sec_members, sec_stack, sec_symbols
from .figures_time import sec_icount
from .figures_sil import sec_flags, sec_sil
from .figures_probes import probe_guidance, probe_libm, probe_structs, sec_probes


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
             if d["sil"]["axis_qemu_host"]["bit_exact"]
             and d["sil"]["axis_qemu_python"]["bit_exact"]
             else "NO"),
         get(lambda: f"{d['sil']['flight_records']} of {d['sil']['flight_records']} with one libm; "
                     f"{d['sil']['newlib_vs_glibc']['differ']} differ newlib vs glibc")],
    ]
    return (["Collected from the sections below (docs/firmware.md quotes them).", ""]
            + table(["", "axis solve (`qmpc_report_f32`)",
                     "flight step (`qmpc_smooth_f32`: guidance + 3 solves + map)"], rows, "lll"))


def cmd_figures(args) -> int:
    repo = Path(__file__).resolve().parents[3]
    ctx = Ctx(build=Path(args.build).resolve(),
              generated=Path(args.generated or repo / "generated").resolve(),
              firmware=Path(args.firmware_dir or repo / "firmware").resolve(),
              cross=args.cross, host_cc=args.host_cc, qemu=args.qemu, mhz=args.mhz,
              cpi=args.cpi, libm_samples=args.libm_samples)
    figures_ctx.DISPLAY_ROOT = ctx.firmware.parent   # rel() prints paths from the repo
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
