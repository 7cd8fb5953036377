"""fwtool size: flash/RAM per library member, per precision and instance, and what an entry
point adds to a linked image."""
from __future__ import annotations

import re
import sys
from pathlib import Path

from .common import emit_json, run

def berkeley(size: str, path: str) -> list[tuple[int, int, int, str]]:
    rows = []
    for line in run([size, path]).splitlines()[1:]:
        parts = line.split()
        if len(parts) >= 6:
            rows.append((int(parts[0]), int(parts[1]), int(parts[2]), Path(parts[5]).name
                         .split("(")[-1].rstrip(")")))
    return rows


def member_group(member: str) -> str | None:
    """Precision ("f32") or instance ("smooth_f32") of an archive member, None if shared."""
    m = re.match(r"^qmpc_((?:[a-z]+_)?f\d+)_", member)
    return m.group(1) if m else None


def linked_cost(size: str, nm: str, footprint: str, baseline: str) -> dict:
    """What an image gains over its baseline: text/data/bss/flash/ram in bytes, and the
    `nm -S` lines of the RAM symbols the baseline does not have."""
    (ft, fd, fb, _), = berkeley(size, footprint)
    (bt, bd, bb, _), = berkeley(size, baseline)
    dt, dd, db = ft - bt, fd - bd, fb - bb
    extra: list[str] = []
    if dd + db:
        def ram_symbols(elf: str) -> dict[str, str]:
            return {line.split()[-1]: line for line in
                    run([nm, "-S", "--size-sort", elf]).splitlines()
                    if re.search(r"\s[dDbB]\s", line)}
        base = ram_symbols(baseline)
        extra = [line for name, line in ram_symbols(footprint).items() if name not in base]
    return {"text": dt, "data": dd, "bss": db, "flash": dt + dd, "ram": dd + db,
            "ram_symbols": extra}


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
        group = member_group(name)
        if group:
            acc = instances.setdefault(group, [0, 0, 0])
            for i, v in enumerate((text, data, bss)):
                acc[i] += v
    for tag, (text, data, bss) in sorted(instances.items()):
        print(f"  {tag}: text {text} B, data {data} B, bss {bss} B "
              "(qmpc_status.o, qmpc_version.o are shared)")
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
        linked.insert(0, [args.footprint_entry, args.footprint, args.baseline])
    for entry, footprint, baseline in linked:
        cost = linked_cost(args.size, args.nm, footprint, baseline)
        dt, dd, db = cost["text"], cost["data"], cost["bss"]
        print(f"linked cost of {entry} (--gc-sections, with the libm/libc it pulls):"
              f" text {dt} B, data {dd} B, bss {db} B -> flash {dt + dd} B, static RAM {dd + db} B")
        result["linked"][entry] = {k: cost[k] for k in ("text", "data", "bss", "flash", "ram")}
        if entry == args.footprint_entry:
            result["linked_solve"] = result["linked"][entry]
        if cost["ram_symbols"]:
            print("  static RAM it adds to the image (libc/libm state, e.g. newlib's reentrancy "
                  "struct reached through sqrtf's errno path; see docs/firmware.md):")
            for line in cost["ram_symbols"]:
                print("   ", line)
    emit_json(args.json, result)
    return rc
