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
        m = re.match(r"^qmpc_((?:[a-z]+_)?f\d+)_", name)
        if m:
            acc = instances.setdefault(m.group(1), [0, 0, 0])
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
        (ft, fd, fb, _), = berkeley(args.size, footprint)
        (bt, bd, bb, _), = berkeley(args.size, baseline)
        dt, dd, db = ft - bt, fd - bd, fb - bb
        print(f"linked cost of {entry} (--gc-sections, with the libm/libc it pulls):"
              f" text {dt} B, data {dd} B, bss {db} B -> flash {dt + dd} B, static RAM {dd + db} B")
        cost = {"text": dt, "data": dd, "bss": db, "flash": dt + dd, "ram": dd + db}
        result["linked"][entry] = cost
        if entry == args.footprint_entry:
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
