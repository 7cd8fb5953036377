"""Disassembly of a linked ELF (functions, frames, calls) and the worst-case stack of an entry
point (fwtool stack): GCC's call graph with frame sizes (-fcallgraph-info=su) for our objects,
prologue analysis of the linked ELF for libc/libm."""
from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field

from .common import CheckFailed, emit_json, run
from quadmpc.arguments import read_text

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
        for line in read_text(path).splitlines():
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
