"""quadmpc firmware checks (python -m quadmpc_tools.firmware.fwtool ...): symbols, size, stack, SIL comparison, instruction counts.

    fwtool symbols LIB.a                 forbidden external references (heap, stdio, exit,
                                            double precision) of every library member
    fwtool size LIB.a [--footprint ELF --baseline ELF]
                                            flash/RAM per member; what the solve adds to an image
    fwtool stack --entry FN --elf ELF OBJ.ci...
                                            worst-case stack depth of FN: GCC's call graph with
                                            frame sizes (-fcallgraph-info=su) for our objects,
                                            prologue analysis of the linked ELF for libc/libm
    fwtool compare A B                   bit-exact comparison of two replay output files
    fwtool report REPORT                 summary of the replay's per-record report
    fwtool icount --elf ELF ...          instructions per measured call, from a QEMU
                                            single-step execution trace (docs/firmware.md)
    fwtool figures --build DIR --out MD  every measured figure the docs quote, one markdown
                                            file (make -C firmware figures)

Only the standard library; the binutils are passed in (--nm, --objdump, --size) so the same
code serves arm-none-eabi-* and host tools. Every subcommand exits 1 on a failed check and
prints what failed. Docs: docs/firmware.md.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import CheckFailed
from .disasm import cmd_stack
from .figures import cmd_figures
from .icount import cmd_icount
from .sil import cmd_compare, cmd_report
from .size import cmd_size
from .symbols import cmd_symbols


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.firmware.fwtool",
                                 description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)

    p = sub.add_parser("symbols")
    p.add_argument("lib")
    p.add_argument("--nm", default="arm-none-eabi-nm")
    p.add_argument("--json")
    p.set_defaults(fn=cmd_symbols)

    p = sub.add_parser("size")
    p.add_argument("lib")
    p.add_argument("--size", default="arm-none-eabi-size")
    p.add_argument("--nm", default="arm-none-eabi-nm")
    p.add_argument("--footprint")
    p.add_argument("--baseline")
    p.add_argument("--footprint-entry", default="qmpc_report_f32_axis_solve",
                   help="the entry point --footprint minus --baseline measures")
    p.add_argument("--linked", nargs=3, action="append", default=[],
                   metavar=("ENTRY", "ELF", "BASELINE_ELF"),
                   help="what ENTRY adds to an image: ELF minus BASELINE_ELF (repeatable)")
    p.add_argument("--max-ram", type=int, default=0,
                   help="fail if the archive has more static RAM (default 0)")
    p.add_argument("--json")
    p.set_defaults(fn=cmd_size)

    p = sub.add_parser("stack")
    p.add_argument("ci", nargs="+", help=".ci files from -fcallgraph-info=su")
    p.add_argument("--entry", action="append", required=True, help="function (repeatable)")
    p.add_argument("--also", action="append", default=[],
                   help="function reported only if it exists (e.g. a later module)")
    p.add_argument("--elf", help="linked ELF, for library functions (memset, sqrtf, ...)")
    p.add_argument("--objdump", default="arm-none-eabi-objdump")
    p.add_argument("--max-bytes", type=int)
    p.add_argument("--json")
    p.set_defaults(fn=cmd_stack)

    p = sub.add_parser("compare")
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--label-a")
    p.add_argument("--label-b")
    p.add_argument("--show", type=int, default=5)
    p.add_argument("--fields", type=int, default=16,
                   help="rows of the per-field table (in output-word order)")
    p.add_argument("--informational", action="store_true",
                   help="report the differences but exit 0 (an expected difference)")
    p.add_argument("--json")
    p.set_defaults(fn=cmd_compare)

    p = sub.add_parser("report")
    p.add_argument("report")
    p.add_argument("--json")
    p.set_defaults(fn=cmd_report)

    p = sub.add_parser("icount")
    p.add_argument("--elf", required=True)
    p.add_argument("--qemu", default="qemu-system-arm")
    p.add_argument("--nm", default="arm-none-eabi-nm")
    p.add_argument("--objdump", default="arm-none-eabi-objdump")
    p.add_argument("--cwd", default=".", help="directory with the input file (semihosting)")
    p.add_argument("--inputs", default="inputs.txt", help="replay input file, relative to --cwd")
    p.add_argument("--report", help="replay report (per-record status/iterations)")
    p.add_argument("--limit", type=int, default=0, help="only the first N records")
    p.add_argument("--entry", default="qmpc_report_f32_axis_solve")
    p.add_argument("--begin", default="replay_mark_begin")
    p.add_argument("--end", default="replay_mark_end")
    p.add_argument("--mhz", type=float, default=168.0)
    p.add_argument("--cpi", type=float, default=1.25)
    p.add_argument("--timeout", type=float, default=600.0)
    p.add_argument("--json")
    p.set_defaults(fn=cmd_icount)

    p = sub.add_parser("figures", help="every measured firmware figure, one markdown file")
    p.add_argument("--build", default="build/firmware", help="firmware/Makefile's BUILD")
    p.add_argument("--out", help="markdown file (default BUILD/figures.md)")
    p.add_argument("--json", help="the figures as JSON (default: --out with .json)")
    p.add_argument("--generated", help="the drop (default: the checkout's generated/)")
    p.add_argument("--firmware-dir", help="firmware/ (linker script for the probes)")
    p.add_argument("--cross", default="arm-none-eabi-", help="binutils/gcc prefix")
    p.add_argument("--host-cc", default="gcc")
    p.add_argument("--qemu", default="qemu-system-arm")
    p.add_argument("--mhz", type=float, default=168.0)
    p.add_argument("--cpi", type=float, default=1.25)
    p.add_argument("--probe", action="store_true",
                   help="also compile and run the probes: struct sizes, guidance footprint, libm")
    p.add_argument("--libm-samples", type=int, default=20000)
    p.set_defaults(fn=cmd_figures)

    args = ap.parse_args(argv)
    if args.cmd == "figures" and not args.out:
        args.out = str(Path(args.build) / "figures.md")
    try:
        return args.fn(args)
    except CheckFailed as exc:
        print(f"fwtool {args.cmd}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
