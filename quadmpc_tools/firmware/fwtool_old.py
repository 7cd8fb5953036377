"""quadmpc firmware checks: symbols, size, stack, SIL comparison, instruction counts.

    fwtool.py symbols LIB.a                 forbidden external references (heap, stdio, exit,
                                            double precision) of every library member
    fwtool.py size LIB.a [--footprint ELF --baseline ELF]
                                            flash/RAM per member; what the solve adds to an image
    fwtool.py stack --entry FN --elf ELF OBJ.ci...
                                            worst-case stack depth of FN: GCC's call graph with
                                            frame sizes (-fcallgraph-info=su) for our objects,
                                            prologue analysis of the linked ELF for libc/libm
    fwtool.py compare A B                   bit-exact comparison of two replay output files
    fwtool.py report REPORT                 summary of the replay's per-record report
    fwtool.py icount --elf ELF ...          instructions per measured call, from a QEMU
                                            single-step execution trace (docs/firmware.md)

Only the standard library; the binutils are passed in (--nm, --objdump, --size) so the same
code serves arm-none-eabi-* and host tools. Every subcommand exits 1 on a failed check and
prints what failed. Docs: docs/firmware.md.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import threading
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------


class CheckFailed(Exception):
    pass


def tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise CheckFailed(f"required tool '{name}' not found on PATH (Debian: apt-get install "
                          "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)")
    return path


def run(cmd: list[str], **kw) -> str:
    cmd = [tool(cmd[0]), *cmd[1:]]
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise CheckFailed(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    return proc.stdout


def emit_json(path: str | None, data: dict) -> None:
    if path:
        Path(path).write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


# ------------------------------------------------------------------------------------------
# symbols: forbidden external references
# ------------------------------------------------------------------------------------------

# C99 <math.h> double functions; their float twins (name + "f") are allowed.
LIBM_DOUBLE = {
    "acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "cbrt", "ceil", "copysign",
    "cos", "cosh", "erf", "erfc", "exp", "exp2", "expm1", "fabs", "fdim", "floor", "fma",
    "fmax", "fmin", "fmod", "frexp", "hypot", "ilogb", "ldexp", "lgamma", "llrint", "llround",
    "log", "log10", "log1p", "log2", "logb", "lrint", "lround", "modf", "nan", "nearbyint",
    "nextafter", "nexttoward", "pow", "remainder", "remquo", "rint", "round", "scalbln",
    "scalbn", "sin", "sinh", "sqrt", "tan", "tanh", "tgamma", "trunc", "sincos",
}
LIBM_FLOAT = {name + "f" for name in LIBM_DOUBLE}
LIBM_LONG_DOUBLE = {name + "l" for name in LIBM_DOUBLE}
HEAP = {"malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign", "memalign",
        "_malloc_r", "_calloc_r", "_realloc_r", "_free_r", "_sbrk", "sbrk"}
STDIO = {"printf", "fprintf", "sprintf", "snprintf", "vprintf", "vfprintf", "vsprintf",
         "vsnprintf", "puts", "fputs", "putchar", "fputc", "putc", "fwrite", "fopen", "fclose",
         "fflush", "scanf", "sscanf", "fscanf", "iprintf", "siprintf", "_printf_r", "_puts_r",
         "perror", "_write", "_read", "_open", "_close"}
PROCESS = {"exit", "_exit", "_Exit", "abort", "atexit", "__assert_func", "__assert",
           "__stack_chk_fail", "longjmp", "setjmp", "signal", "raise"}
# AEABI / libgcc helpers that are fine on a Cortex-M4F (integer, 64-bit integer, memory, and
# single-precision helpers the FPU does not cover).
ALLOWED_HELPERS = re.compile(
    r"^(__aeabi_(memcpy|memcpy4|memcpy8|memmove|memmove4|memmove8|memset|memset4|memset8|"
    r"memclr|memclr4|memclr8|uidiv|uidivmod|idiv|idivmod|uldivmod|ldivmod|llsl|llsr|lasr|"
    r"lmul|lcmp|ulcmp|f2lz|f2ulz|l2f|ul2f)|__(popcount|clz|ctz|ffs)[sd]i2)$")
ALLOWED_LIBC = {"memcpy", "memmove", "memset", "memcmp", "strlen", "strcmp", "strncmp"}


def classify(sym: str) -> str | None:
    """Reason a referenced external symbol is forbidden in solver code, None if allowed,
    'unknown' if it is neither known-good nor known-bad."""
    if sym in HEAP:
        return "heap allocation"
    if sym in STDIO:
        return "stdio / I/O"
    if sym in PROCESS:
        return "process control / assert"
    if sym in LIBM_DOUBLE:
        return "double-precision libm (use the ...f function)"
    if sym in LIBM_LONG_DOUBLE:
        return "long-double libm"
    if re.match(r"^__aeabi_(d|[iul]*2d|f2d)", sym) or re.search(r"(df|tf)\d?$", sym) \
            and sym.startswith("__"):
        return "software double-precision helper"
    if sym in LIBM_FLOAT or sym in ALLOWED_LIBC or ALLOWED_HELPERS.match(sym):
        return None
    return "unknown"


def nm_members(nm: str, lib: str, *flags: str) -> dict[str, set[str]]:
    """member -> symbols, from `nm -A <flags> lib` lines 'lib:member: [addr] T name'."""
    out: dict[str, set[str]] = {}
    for line in run([nm, "-A", *flags, lib]).splitlines():
        m = re.match(r"^(?:.*?):([^:]+):\s*(?:[0-9a-fA-F]+\s+)?([A-Za-z])\s+(\S+)$", line)
        if m:
            out.setdefault(m.group(1), set()).add(m.group(3))
    return out


def cmd_symbols(args) -> int:
    undefined = nm_members(args.nm, args.lib, "-u")
    defined_by = nm_members(args.nm, args.lib, "--defined-only", "-g")
    members = sorted(set(undefined) | set(defined_by))
    defined = set().union(*defined_by.values()) if defined_by else set()
    bad: list[tuple[str, str, str]] = []
    report: dict[str, list[str]] = {}
    for member in members:
        ext = sorted(undefined.get(member, set()) - defined)
        report[member] = ext
        for sym in ext:
            reason = classify(sym)
            if reason is not None:
                bad.append((member, sym, reason))
    print(f"external references of {args.lib} (library-internal ones omitted):")
    for member in members:
        print(f"  {member:28s} {' '.join(report[member]) or '-'}")
    emit_json(args.json, {"externals": report, "forbidden": bad})
    if bad:
        print("FORBIDDEN references (solver code must not allocate, do I/O, exit, or use "
              "double precision on the single-precision FPU):", file=sys.stderr)
        for member, sym, reason in bad:
            if reason == "unknown":
                reason = "not on the allow-list in fwtool.py (review, then allow it there)"
            print(f"  {member}: {sym}: {reason}", file=sys.stderr)
        return 1
    print("OK: no heap, stdio, exit/abort/assert, double-precision libm or soft-double helpers")
    return 0


# ------------------------------------------------------------------------------------------
# size
# ------------------------------------------------------------------------------------------


def berkeley(size: str, path: str) -> list[tuple[int, int, int, str]]:
    rows = []
    for line in run([size, path]).splitlines()[1:]:
        parts = line.split()
        if len(parts) >= 6:
            rows.append((int(parts[0]), int(parts[1]), int(parts[2]), Path(parts[5]).name
                         .split("(")[-1].rstrip(")")))
    return rows


def cmd_size(args) -> int:
    rows = berkeley(args.size, args.lib)
    print(f"{args.lib}: per member (text = code + read-only data, data/bss = static RAM)")
    print(f"  {'member':28s} {'text':>7s} {'data':>6s} {'bss':>6s}")
    for text, data, bss, name in rows:
        print(f"  {name:28s} {text:7d} {data:6d} {bss:6d}")
    total = [sum(r[i] for r in rows) for i in range(3)]
    print(f"  {'total':28s} {total[0]:7d} {total[1]:6d} {total[2]:6d}")
    print(f"  flash {total[0] + total[1]} B, static RAM {total[1] + total[2]} B (whole archive)")
    instances: dict[str, list[int]] = {}
    for text, data, bss, name in rows:
        m = re.match(r"^qmpc_([a-z]\d+)_", name)
        if m:
            acc = instances.setdefault(m.group(1), [0, 0, 0])
            for i, v in enumerate((text, data, bss)):
                acc[i] += v
    for tag, (text, data, bss) in sorted(instances.items()):
        print(f"  instance {tag}: text {text} B, data {data} B, bss {bss} B "
              "(qmpc_status.o is shared)")
    result = {"members": {r[3]: {"text": r[0], "data": r[1], "bss": r[2]} for r in rows},
              "total": dict(zip(("text", "data", "bss"), total)),
              "instances": {t: dict(zip(("text", "data", "bss"), v))
                            for t, v in instances.items()},
              "linked": {}}
    rc = 0
    if args.max_ram is not None and total[1] + total[2] > args.max_ram:
        print(f"FAIL: the library has {total[1] + total[2]} B of static RAM "
              f"(allowed {args.max_ram}): solver code must keep its state in caller structs",
              file=sys.stderr)
        rc = 1
    linked = list(args.linked)
    if args.footprint and args.baseline:
        linked.insert(0, ["qmpc_f32_axis_solve", args.footprint, args.baseline])
    for entry, footprint, baseline in linked:
        (ft, fd, fb, _), = berkeley(args.size, footprint)
        (bt, bd, bb, _), = berkeley(args.size, baseline)
        dt, dd, db = ft - bt, fd - bd, fb - bb
        print(f"linked cost of {entry} (--gc-sections, with the libm/libc it pulls):"
              f" text {dt} B, data {dd} B, bss {db} B -> flash {dt + dd} B, static RAM {dd + db} B")
        cost = {"text": dt, "data": dd, "bss": db, "flash": dt + dd, "ram": dd + db}
        result["linked"][entry] = cost
        if entry == "qmpc_f32_axis_solve":
            result["linked_solve"] = cost
        if dd + db:
            def ram_symbols(elf: str) -> dict[str, str]:
                return {line.split()[-1]: line for line in
                        run([args.nm, "-S", "--size-sort", elf]).splitlines()
                        if re.search(r"\s[dDbB]\s", line)}
            base = ram_symbols(baseline)
            extra = [line for name, line in ram_symbols(footprint).items() if name not in base]
            print("  static RAM it adds to the image (libc/libm state, e.g. newlib's reentrancy "
                  "struct reached through sqrtf's errno path; see docs/firmware.md):")
            for line in extra:
                print("   ", line)
    emit_json(args.json, result)
    return rc


# ------------------------------------------------------------------------------------------
# disassembly of a linked ELF: functions, frames, calls
# ------------------------------------------------------------------------------------------


@dataclass
class Insn:
    addr: int
    size: int
    mnemonic: str
    operands: str


@dataclass
class Func:
    name: str
    start: int
    end: int = 0
    insns: list[Insn] = field(default_factory=list)

    def frame_bytes(self) -> tuple[int, bool]:
        """Sum of all SP decrements in the body (an upper bound when the function has
        alternative prologues), and whether SP is ever moved by a register amount."""
        total, dynamic = 0, False
        for ins in self.insns:
            m, ops = ins.mnemonic.split(".")[0], ins.operands
            if m in ("push", "stmdb", "stmfd") and (m == "push" or ops.startswith("sp!")):
                total += 4 * reg_count(ops[ops.index("{"):])
            elif m == "vpush" or (m == "vstmdb" and ops.startswith("sp!")):
                regs = ops[ops.index("{"):]
                total += reg_count(regs) * (8 if "d" in regs else 4)
            elif m in ("sub", "subw") and re.match(r"^sp,\s*(sp,\s*)?#", ops):
                total += int(re.search(r"#(\d+)", ops).group(1))
            elif m in ("sub", "subw") and re.match(r"^sp,\s*(sp,\s*)?r", ops):
                dynamic = True
            elif m == "str" and re.match(r"^\S+,\s*\[sp,\s*#-(\d+)\]!", ops):
                total += int(re.search(r"#-(\d+)", ops).group(1))
        return total, dynamic


def reg_count(reglist: str) -> int:
    n = 0
    for part in reglist.strip("{} ").split(","):
        part = part.strip()
        if "-" in part:
            lo, hi = part.split("-")
            n += int(re.sub(r"\D", "", hi)) - int(re.sub(r"\D", "", lo)) + 1
        elif part:
            n += 1
    return n


def disassemble(objdump: str, elf: str) -> dict[str, Func]:
    """Functions of a linked ELF from `objdump -d` (Thumb: the raw halfwords give sizes)."""
    funcs: dict[str, Func] = {}
    cur: Func | None = None
    for line in run([objdump, "-d", elf]).splitlines():
        m = re.match(r"^([0-9a-f]{8}) <([^>]+)>:$", line)
        if m:
            name, addr = m.group(2), int(m.group(1), 16)
            if name in funcs:   # file-local functions of the same name (two instances'
                name = f"{name}@{addr:x}"     # gi_init, ...): keep each under its own key
            cur = Func(name, addr)
            funcs[cur.name] = cur
            continue
        m = re.match(r"^\s+([0-9a-f]+):\t([0-9a-f ]+?)\s*\t(\S+)\s*(.*)$", line)
        if m and cur is not None:
            raw, mnemonic = m.group(2).split(), m.group(3)
            if mnemonic.startswith(".") or any(len(h) != 4 for h in raw):   # literal pools
                continue
            ops = m.group(4).split("@")[0].split(";")[0].strip()
            cur.insns.append(Insn(int(m.group(1), 16), 2 * len(raw), mnemonic, ops))
    for f in funcs.values():
        f.end = (f.insns[-1].addr + f.insns[-1].size) if f.insns else f.start
    return funcs


def containing(funcs: dict[str, Func], addr: int) -> str:
    for f in funcs.values():
        if f.start <= addr < max(f.end, f.start + 1):
            return f.name
    return f"0x{addr:x}"


def branch_targets(funcs: dict[str, Func], f: Func) -> tuple[set[str], list[str]]:
    """Functions f calls or tail-calls directly, and its indirect branches."""
    starts = {g.start: g.name for g in funcs.values()}
    calls, indirect = set(), []
    for ins in f.insns:
        m = base_mnemonic(ins.mnemonic)
        if m in ("bl", "b", "cbz", "cbnz"):
            t = re.search(r"(?:^|,\s*)([0-9a-f]+)\s+<", ins.operands)
            if t:
                addr = int(t.group(1), 16)
                if m == "bl" or not (f.start <= addr < f.end):
                    calls.add(starts.get(addr) or containing(funcs, addr))
        elif m in ("blx", "bx") and ins.operands != "lr":
            indirect.append(f"{ins.mnemonic} {ins.operands} at 0x{ins.addr:x}")
        elif m == "ldr" and re.match(r"^pc,\s*\[sp\],\s*#4$", ins.operands):
            continue                                      # pop {pc}: a return
        elif m in ("mov", "ldr", "add") and ins.operands.startswith("pc,"):
            indirect.append(f"{ins.mnemonic} {ins.operands} at 0x{ins.addr:x}")
    return calls, indirect


def closure(funcs: dict[str, Func], roots: list[str]) -> tuple[set[str], list[str]]:
    seen, todo, indirect = set(), list(roots), []
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        if name not in funcs:
            raise CheckFailed(f"branch to {name}, which is not a function in the ELF")
        seen.add(name)
        calls, ind = branch_targets(funcs, funcs[name])
        indirect += [f"{name}: {i}" for i in ind]
        todo.extend(calls - seen)
    return seen, indirect


def elf_stack(funcs: dict[str, Func], name: str, memo: dict, stack: tuple = ()) -> tuple[int, list]:
    """Worst-case stack of a library function from the disassembly: frame + deepest callee."""
    if name in memo:
        return memo[name]
    if name in stack:
        raise CheckFailed(f"recursion in library code: {' -> '.join(stack + (name,))}")
    f = funcs[name]
    frame, dynamic = f.frame_bytes()
    calls, indirect = branch_targets(funcs, f)
    if dynamic or indirect:
        raise CheckFailed(f"{name}: cannot bound its stack statically "
                          f"({'dynamic SP adjustment' if dynamic else indirect})")
    best, path = 0, []
    for callee in sorted(calls):
        d, p = elf_stack(funcs, callee, memo, stack + (name,))
        if d > best:
            best, path = d, p
    memo[name] = (frame + best, [(name, frame, "disassembly")] + path)
    return memo[name]


# ------------------------------------------------------------------------------------------
# stack: GCC call graph (.ci) + disassembly of library leaves
# ------------------------------------------------------------------------------------------


def parse_ci(paths: list[str]) -> tuple[dict[str, tuple[int, str] | None], dict[str, set[str]],
                                        dict[str, str]]:
    """node title -> (bytes, qualifier) or None (external), edges, title -> display name."""
    nodes: dict[str, tuple[int, str] | None] = {}
    names: dict[str, str] = {}
    edges: dict[str, set[str]] = {}
    for path in paths:
        for line in Path(path).read_text().splitlines():
            m = re.match(r'^node: \{ title: "([^"]+)" label: "([^"]*)"', line)
            if m:
                title, label = m.groups()
                names[title] = label.split("\\n")[0]
                su = re.search(r"(\d+) bytes \(([^)]+)\)", label)
                if su:
                    nodes[title] = (int(su.group(1)), su.group(2))
                else:
                    nodes.setdefault(title, None)
                continue
            m = re.match(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', line)
            if m:
                edges.setdefault(m.group(1), set()).add(m.group(2))
    return nodes, edges, names


def cmd_stack(args) -> int:
    nodes, edges, names = parse_ci(args.ci)
    if not nodes:
        raise CheckFailed("no call-graph nodes: compile with -fcallgraph-info=su")
    funcs = disassemble(args.objdump, args.elf) if args.elf else {}
    lib_memo: dict = {}
    memo: dict[str, tuple[int, list]] = {}
    problems: list[str] = []

    def worst(title: str, chain: tuple) -> tuple[int, list]:
        if title in memo:
            return memo[title]
        if title in chain:
            raise CheckFailed(f"recursion: {' -> '.join(names.get(t, t) for t in chain + (title,))}")
        info = nodes.get(title)
        if info is None:              # external to this object: another .ci, or library code
            name = names.get(title, title).replace("__builtin_", "")
            if name not in funcs:
                raise CheckFailed(f"{name}: no stack information (not in the .ci files, not in "
                                  f"{args.elf or 'an ELF (--elf)'})")
            memo[title] = elf_stack(funcs, name, lib_memo)
            return memo[title]
        size, qualifier = info
        if qualifier != "static":
            problems.append(f"{names[title]}: {size} bytes ({qualifier})")
        best, path = 0, []
        for callee in sorted(edges.get(title, ())):
            d, p = worst(callee, chain + (title,))
            if d > best:
                best, path = d, p
        memo[title] = (size + best, [(names[title], size, qualifier)] + path)
        return memo[title]

    def find(name: str) -> str | None:
        if name in nodes and nodes[name] is not None:
            return name
        return next((t for t in nodes if names.get(t) == name and nodes[t] is not None), None)

    entries = [(e, True) for e in args.entry] + [(e, False) for e in args.also]
    results, rc = [], 0
    for name, required in entries:
        title = find(name)
        if title is None:
            if required:
                raise CheckFailed(f"{name} not found in the call graph")
            continue
        total, path = worst(title, ())
        print(f"worst-case stack of {name}: {total} bytes")
        print("  deepest call chain (frame bytes, source of the number):")
        for fn, size, how in path:
            print(f"    {fn:32s} {size:6d}  {how}")
        results.append({"entry": name, "bytes": total,
                        "path": [{"function": n, "bytes": s, "source": h} for n, s, h in path]})
        if args.max_bytes is not None and total > args.max_bytes and required:
            print(f"FAIL: {name}: {total} bytes > allowed {args.max_bytes}", file=sys.stderr)
            rc = 1
    emit_json(args.json, {"entries": results})
    if problems:
        print("FAIL: frames that are not static:", *problems, sep="\n  ", file=sys.stderr)
        return 1
    return rc


# ------------------------------------------------------------------------------------------
# compare / report
# ------------------------------------------------------------------------------------------


def ulp_distance(a: int, b: int) -> int:
    """Distance in float32 units in the last place between two bit patterns."""
    def ordered(u: int) -> int:
        return (0x80000000 - (u & 0x7FFFFFFF)) if u & 0x80000000 else (0x80000000 + u)
    return abs(ordered(a) - ordered(b))


def _axis_fields(prefix: str = "", n: int = 5) -> list[tuple[str, bool]]:
    """(name, is_float) of one axis result in replay.c's output order."""
    out = [(f"{prefix}status", False), (f"{prefix}iterations", False)]
    for part in ("jerk", "position", "velocity", "acceleration"):
        out += [(f"{prefix}{part}[{i}]", True) for i in range(n)]
    return out


_GUIDANCE_FIELDS = [("s", True), ("progress", True), ("last_pos[0]", True),
                    ("last_pos[1]", True), ("last_pos[2]", True), ("lap", False),
                    ("magic", False), ("kind", False), ("segment", False), ("done", False)]

# Output words per record kind (replay.c's header comment), for per-field mismatch reports.
OUTPUT_FIELDS: dict[str, list[tuple[str, bool]]] = {
    "axis": _axis_fields(),
    "flight": ([("status", False), ("guidance_code", False), ("chain_ok", False),
                ("thrust", True)]
               + [(f"{n}[{i}]", True) for n in ("body_rates", "jerk", "acc_cmd", "vtp",
                                                 "nearest") for i in range(3)]
               + [("cross_track", True), ("progress", True), ("mode", False),
                  ("command.status", False), ("thrust_clamped", False),
                  ("rates_clamped", False)]
               + [f for ax in "xyz" for f in _axis_fields(f"axis_{ax}.")]
               + [(f"guidance.{n}", fl) for n, fl in _GUIDANCE_FIELDS]),
}


def _as_float(u: int) -> float:
    return struct.unpack("<f", struct.pack("<I", u))[0]


def cmd_compare(args) -> int:
    a = Path(args.a).read_text().splitlines()
    b = Path(args.b).read_text().splitlines()
    la, lb = args.label_a or args.a, args.label_b or args.b
    if a == b:
        words = len(a[0].split()) - 1 if a else 0
        print(f"bit-exact: {la} == {lb} ({len(a)} records, {words} words each)")
        return 0
    out = sys.stdout if args.informational else sys.stderr
    print(f"{'DIFFERENT (informational)' if args.informational else 'MISMATCH'}: {la} vs {lb}",
          file=out)
    if len(a) != len(b):
        print(f"  record counts differ: {len(a)} vs {len(b)}", file=out)
    diffs, worst = 0, 0
    per_field: dict[str, list] = {}        # name -> [records, max ulp, max |difference|]
    for i, (x, y) in enumerate(zip(a, b)):
        if x == y:
            continue
        diffs += 1
        tx, ty = x.split(), y.split()
        fields = OUTPUT_FIELDS.get(tx[0], [])
        for k, (u, v) in enumerate(zip(tx, ty)):
            if u == v or k == 0:
                continue
            name, is_float = fields[k - 1] if k - 1 < len(fields) else (f"word {k - 1}",
                                                                        k >= 3)
            row = per_field.setdefault(name, [0, 0, 0.0])
            row[0] += 1
            if is_float:
                try:
                    ua, ub = int(u, 16), int(v, 16)
                except ValueError:
                    continue
                ulp = ulp_distance(ua, ub)
                worst = max(worst, ulp)
                row[1] = max(row[1], ulp)
                row[2] = max(row[2], abs(_as_float(ua) - _as_float(ub)))
        if diffs <= args.show:
            cols = [k for k, (u, v) in enumerate(zip(tx, ty)) if u != v]
            print(f"  record {i}: words {cols}\n    {la}: {x}\n    {lb}: {y}", file=out)
    print(f"  {diffs} of {min(len(a), len(b))} records differ; largest float difference "
          f"{worst} ulp", file=out)
    if per_field:
        print(f"  {'field':28s} {'records':>7s} {'max ulp':>9s} {'max |diff|':>11s}", file=out)
        order = {name: i for fields in OUTPUT_FIELDS.values()
                 for i, (name, _) in enumerate(fields)}
        ranked = sorted(per_field.items(), key=lambda kv: (order.get(kv[0], 1 << 30), kv[0]))
        for name, (n, ulp, dmax) in ranked[:args.fields]:
            print(f"  {name:28s} {n:7d} {ulp:9d} {dmax:11.3g}", file=out)
        if len(ranked) > args.fields:
            print(f"  ... {len(ranked) - args.fields} more fields differ", file=out)
    emit_json(args.json, {"a": la, "b": lb, "records": min(len(a), len(b)), "differ": diffs,
                          "max_ulp": worst,
                          "fields": {k: {"records": v[0], "max_ulp": v[1], "max_abs": v[2]}
                                     for k, v in per_field.items()}})
    return 0 if args.informational else 1


def read_report(path: str) -> list[dict]:
    rows = []
    for line in Path(path).read_text().splitlines():
        kind, index, status, iterations, stack = line.split()
        rows.append({"kind": kind, "index": int(index), "status": int(status),
                     "iterations": int(iterations), "stack": int(stack)})
    return rows


def cmd_report(args) -> int:
    rows = read_report(args.report)
    if not rows:
        raise CheckFailed(f"{args.report} is empty")
    stacks = [r["stack"] for r in rows]
    iters = [r["iterations"] for r in rows]
    status = Counter(r["status"] for r in rows)
    print(f"{len(rows)} measured calls: status counts {dict(sorted(status.items()))} "
          "(0 solved, 1 infeasible, 2 max_iter, 3 invalid_input)")
    print(f"  iterations median {statistics.median(iters):g}, max {max(iters)}")
    print(f"  measured stack (painted high-water mark) median {statistics.median(stacks):g} B, "
          f"max {max(stacks)} B")
    emit_json(args.json, {"records": len(rows), "status": dict(status),
                          "stack_max": max(stacks), "iterations_max": max(iters)})
    return 0


# ------------------------------------------------------------------------------------------
# icount: instruction counts from a QEMU single-step execution trace
# ------------------------------------------------------------------------------------------

# Cortex-M4 cycle model (ARM DDI 0439, Cortex-M4 TRM, "Processor instruction timings" and the
# FPU chapter), with 0-wait-state memory and P = 2 cycles of pipeline refill on a taken
# branch. Loads are counted at 2 cycles although back-to-back loads pipeline (1 each), so
# this errs on the slow side. It ignores flash wait states beyond what the STM32F4 ART
# accelerator hides.
TAKEN_BRANCH_PENALTY = 2


COND_SUFFIXES = ("eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge",
                 "lt", "gt", "le", "al")
KNOWN_BASES = {
    "b", "bl", "bx", "blx", "cbz", "cbnz", "tbb", "tbh", "push", "pop", "ldm", "ldmia", "ldmdb",
    "stm", "stmia", "stmdb", "ldr", "ldrb", "ldrh", "ldrsb", "ldrsh", "ldrd", "str", "strb",
    "strh", "strd", "mov", "movs", "add", "adds", "sub", "subs", "cmp", "cmn", "sdiv", "udiv",
    "vmov", "vadd", "vsub", "vmul", "vdiv", "vsqrt", "vneg", "vabs", "vcmp", "vcmpe", "vldr",
    "vstr", "vpush", "vpop", "vmrs", "vcvt", "vmla", "vmls", "vfma", "vfms", "vnmul", "vsel"}


def base_mnemonic(mnemonic: str) -> str:
    """Mnemonic without width/type qualifiers and without an IT-block condition suffix."""
    m = mnemonic.split(".")[0]
    for c in COND_SUFFIXES:
        if m.endswith(c) and m[:-2] in KNOWN_BASES:
            return m[:-2]
    return m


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
        for line in (cwd / args.inputs).read_text().splitlines(keepends=True):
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
    report = read_report(args.report)[:len(counts)] if args.report else []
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
        "cycles_model": {"median": cmed, "max": cmx},
        "mhz": mhz, "cpi": cpi,
        "time_us_flat_cpi": {"median": med * cpi / mhz, "max": mx * cpi / mhz},
        "time_us_model": {"median": cmed / mhz, "max": cmx / mhz},
        "by_status": {str(s): {"calls": len(ns), "median": statistics.median(ns), "max": max(ns)}
                      for s, ns in by_status.items()},
        "per_call": counts, "mix": dict(tr.mix), "functions": dict(tr.functions)})
    return 0


# ------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="fwtool.py", description=__doc__.split("\n\n")[0])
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
    p.add_argument("--entry", default="qmpc_f32_axis_solve")
    p.add_argument("--begin", default="replay_mark_begin")
    p.add_argument("--end", default="replay_mark_end")
    p.add_argument("--mhz", type=float, default=168.0)
    p.add_argument("--cpi", type=float, default=1.25)
    p.add_argument("--timeout", type=float, default=600.0)
    p.add_argument("--json")
    p.set_defaults(fn=cmd_icount)

    args = ap.parse_args(argv)
    try:
        return args.fn(args)
    except CheckFailed as exc:
        print(f"fwtool {args.cmd}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
