"""fwtool icount: instructions per measured call, from a QEMU single-step execution trace
(docs/firmware.md)."""
from __future__ import annotations

import os
import statistics
import subprocess
import tempfile
import threading
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from .common import CheckFailed, emit_json, tool
from .disasm import Insn, base_mnemonic, closure, disassemble, reg_count
from .sil import read_report
from quadmpc.arguments import read_text

# Cortex-M4 cycle model (ARM DDI 0439, Cortex-M4 TRM, "Processor instruction timings" and the
# FPU chapter), with 0-wait-state memory and P = 2 cycles of pipeline refill on a taken
# branch. Loads are counted at 2 cycles although back-to-back loads pipeline (1 each), so
# this errs on the slow side. It ignores flash wait states beyond what the STM32F4 ART
# accelerator hides.
TAKEN_BRANCH_PENALTY = 2


def insn_cycles(ins: Insn) -> int:
    m = base_mnemonic(ins.mnemonic)
    if m in ("vdiv", "vsqrt"):
        return 14
    if m in ("vpush", "vpop") or m.startswith(("vldm", "vstm")):
        return 1 + reg_count(ins.operands[ins.operands.index("{"):])
    if m in ("vldr", "vstr"):
        return 2
    if m in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms"):
        return 3
    if m.startswith("v"):
        return 1
    if m in ("push", "pop") or m.startswith(("ldm", "stm")):
        return 1 + reg_count(ins.operands[ins.operands.index("{"):])
    if m.startswith("ldr"):
        return 2
    if m in ("sdiv", "udiv"):
        return 7
    return 1


def insn_class(ins: Insn) -> str:
    m = base_mnemonic(ins.mnemonic)
    if m in ("vdiv", "vsqrt"):
        return "fp divide/sqrt"
    if m in ("vldr", "vstr", "vpush", "vpop") or m.startswith(("vldm", "vstm")):
        return "fp load/store"
    if m.startswith("v"):
        return "fp arithmetic/compare/move"
    if m in ("b", "bl", "bx", "blx", "cbz", "cbnz", "tbb", "tbh"):
        return "branch"
    if m.startswith(("ldr", "str", "push", "pop", "ldm", "stm")):
        return "integer load/store"
    return "integer ALU"


@dataclass
class Trace:
    windows: list[int]
    cycles: list[int]
    mix: Counter
    functions: Counter


def trace_windows(lines, begin: str, end: str, seq_next: dict[str, str],
                  cost: dict[str, int], klass: dict[str, str], owner: dict[str, str]) -> Trace:
    """Count executed instructions (and modelled cycles) between the entry of the begin
    marker and the entry of the end marker, for every window in the trace."""
    windows, cycles, mix, functions = [], [], Counter(), Counter()
    inside, n, c, expect = False, 0, 0, None
    for line in lines:
        if not line.startswith("Trace"):
            continue
        i = line.index("[")
        pc = line[i + 10:i + 18]
        if inside and expect is not None and pc != expect:
            c += TAKEN_BRANCH_PENALTY
        if pc == begin:
            inside, n, c, expect = True, 0, 0, None
            continue
        if pc == end:
            if inside:
                windows.append(n)
                cycles.append(c)
            inside, expect = False, None
            continue
        if inside:
            n += 1
            c += cost.get(pc, 1)
            mix[klass.get(pc, "other")] += 1
            functions[owner.get(pc, "?")] += 1
            expect = seq_next.get(pc)
    return Trace(windows, cycles, mix, functions)


def measured_rows(report: list[dict], limit: int = 0) -> list[dict]:
    """The report rows of the records whose call the replay measured, in trace-window order.
    A record the replay refuses before the call (a flight config that fails its check) has
    no marker window and a painted stack of 0."""
    return [r for r in (report[:limit] if limit else report) if r["stack"] > 0]


def cmd_icount(args) -> int:
    funcs = disassemble(args.objdump, args.elf)
    for marker in (args.begin, args.end, args.entry):
        if marker not in funcs:
            raise CheckFailed(f"{marker} not found in {args.elf}")
    callers = sorted({f.name for f in funcs.values() for ins in f.insns
                      if ins.mnemonic == "bl" and ins.operands.endswith(f"<{args.begin}>")})
    traced, indirect = closure(funcs, [args.entry])
    traced |= set(callers) | {args.begin, args.end}
    if indirect:
        raise CheckFailed(f"indirect branches reachable from {args.entry}; the address filter "
                          f"would miss their targets: {indirect}")
    ranges = sorted((funcs[n].start, funcs[n].end) for n in traced)
    dfilter = ",".join(f"0x{a:x}..0x{b - 1:x}" for a, b in ranges)
    seq_next, cost, klass, owner = {}, {}, {}, {}
    for n in traced:
        for ins in funcs[n].insns:
            key = f"{ins.addr:08x}"
            seq_next[key] = f"{ins.addr + ins.size:08x}"
            cost[key] = insn_cycles(ins)
            klass[key] = insn_class(ins)
            owner[key] = n

    cwd = Path(args.cwd)
    inputs = args.inputs
    if args.limit:
        kept, out = 0, []
        for line in read_text(cwd / args.inputs).splitlines(keepends=True):
            if line.strip() and not line.startswith("#"):
                if kept == args.limit:
                    break
                kept += 1
            out.append(line)
        inputs = "icount_inputs.txt"
        (cwd / inputs).write_text("".join(out))
    with tempfile.TemporaryDirectory() as tmp:
        fifo = os.path.join(tmp, "trace")
        os.mkfifo(fifo)
        cmd = [tool(args.qemu), "-M", "mps2-an386", "-nographic", "-monitor", "none",
               "-serial", "none",
               "-semihosting-config",
               f"enable=on,target=native,arg=replay.elf,arg={inputs},arg=icount_outputs.txt",
               "-kernel", str(Path(args.elf).resolve()), "-singlestep",
               "-d", "exec,nochain", "-dfilter", dfilter, "-D", fifo]
        proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        timer = threading.Timer(args.timeout, proc.kill)
        timer.start()
        try:
            with open(fifo, "r", buffering=1 << 20) as lines:
                tr = trace_windows(lines, f"{funcs[args.begin].start:08x}",
                                   f"{funcs[args.end].start:08x}", seq_next, cost, klass, owner)
            out, err = proc.communicate()
        finally:
            timer.cancel()
    if proc.returncode != 0:
        raise CheckFailed(f"QEMU trace run failed ({proc.returncode}):\n{out}\n{err}")
    if len(tr.windows) < 2:
        raise CheckFailed(f"trace has {len(tr.windows)} marker windows; expected a calibration "
                          "window and one per record")
    calib, calib_c = tr.windows[0], tr.cycles[0]
    counts = [w - calib for w in tr.windows[1:]]
    cycles = [c - calib_c for c in tr.cycles[1:]]
    report = measured_rows(read_report(args.report), args.limit) if args.report else []
    mhz, cpi = args.mhz, args.cpi
    med, mx = statistics.median(counts), max(counts)
    print(f"instructions per measured call ({len(counts)} calls of {args.entry}, "
          f"calibration window {calib} subtracted):")
    print(f"  median {med:.0f}, mean {statistics.mean(counts):.0f}, max {mx}, min {min(counts)}")
    print(f"  at {mhz:g} MHz with CPI {cpi:g}: median {med * cpi / mhz:.1f} us, "
          f"max {mx * cpi / mhz:.1f} us")
    cmed, cmx = statistics.median(cycles), max(cycles)
    print(f"  Cortex-M4 cycle model (0 wait states, taken branch +{TAKEN_BRANCH_PENALTY}, "
          f"vdiv/vsqrt 14): median {cmed:.0f} cycles ({cmed / mhz:.1f} us), max {cmx} cycles "
          f"({cmx / mhz:.1f} us), CPI {sum(cycles) / max(1, sum(counts)):.2f}")
    total_mix = sum(tr.mix.values())
    print("  instruction mix: " + ", ".join(f"{k} {100 * v / total_mix:.1f}%"
                                            for k, v in tr.mix.most_common()))
    print("  by function: " + ", ".join(f"{k} {100 * v / total_mix:.1f}%"
                                        for k, v in tr.functions.most_common(8)))
    by_status: dict[int, list[int]] = {}
    if report and len(report) == len(counts):
        for r, n in zip(report, counts):
            by_status.setdefault(r["status"], []).append(n)
        for s, ns in sorted(by_status.items()):
            print(f"  status {s}: {len(ns)} calls, median {statistics.median(ns):.0f}, "
                  f"max {max(ns)} instructions")
        it = [r["iterations"] for r in report]
        worst = max(range(len(counts)), key=counts.__getitem__)
        print(f"  slowest call: record {worst}, {report[worst]['iterations']} iterations, "
              f"status {report[worst]['status']}; iterations max {max(it)}")
    emit_json(args.json, {
        "entry": args.entry, "calls": len(counts), "calibration": calib,
        "instructions": {"median": med, "max": mx, "min": min(counts),
                         "mean": statistics.mean(counts)},
        "cycles_model": {"median": cmed, "max": cmx,
                         "cpi": sum(cycles) / max(1, sum(counts))},
        "mhz": mhz, "cpi": cpi,
        "time_us_flat_cpi": {"median": med * cpi / mhz, "max": mx * cpi / mhz},
        "time_us_model": {"median": cmed / mhz, "max": cmx / mhz},
        "by_status": {str(s): {"calls": len(ns), "median": statistics.median(ns), "max": max(ns)}
                      for s, ns in by_status.items()},
        "per_call": counts,
        "per_call_record": ([r["index"] for r in report] if len(report) == len(counts)
                            else None),
        "mix": dict(tr.mix), "functions": dict(tr.functions)})
    return 0
