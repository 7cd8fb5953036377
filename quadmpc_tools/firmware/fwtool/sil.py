"""fwtool compare / report: bit-exact comparison of two replay output files (per-field ulp
table), and the summary of a replay's per-record report."""
from __future__ import annotations

import statistics
import struct
import sys
from collections import Counter

from .common import CheckFailed, emit_json
from .. import sil_words
from quadmpc.arguments import read_text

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
    "flight": ([("status", False), ("error", False), ("chain_ok", False),
                ("thrust", True)]
               + [(f"{n}[{i}]", True) for n in ("body_rates", "jerk", "acc_cmd",
                                                 "disturbance") for i in range(3)]
               + [("yaw_ref", True)]
               + [(f"{n}[{i}]", True) for n in ("vtp", "nearest") for i in range(3)]
               + [("cross_track", True), ("progress", True), ("mode", False),
                  ("command.status", False), ("health", False)]
               + [(f"initial_{ax}.{f}", True) for ax in "xyz" for f in ("p0", "v0", "a0")]
               + [(f"axis_target_{ax}", True) for ax in "xyz"]
               + [(f"limits_{ax}.{f}", True) for ax in "xyz"
                  for f in ("p_min", "p_max", "v_max", "a_min", "a_max", "j_max")]
               + [f for ax in "xyz" for f in _axis_fields(f"axis_{ax}.")]
               + [(f"guidance.{n}", fl) for n, fl in _GUIDANCE_FIELDS]
               + [(f"memory.{n}[{i}]", True) for n in sil_words.MEMORY_VECTORS
                  for i in range(3)]
               + [("memory.thrust", True)]
               + [(f"memory.{n}", True) for n in sil_words.YAW_MEMORY]
               + [("memory.initialized", False)]
               + [(f"memory.warm_{ax}.{n}", False) for ax in "xyz"
                  for n in ("tag", "phase", "n_active",
                            *(f"active[{i}]" for i in range(sil_words.WARM_ACTIVE)))]
               + [(f"memory.z_pred[{i}]", True) for i in range(3)]
               + [("memory.backoff", True)]),
}


def _as_float(u: int) -> float:
    return struct.unpack("<f", struct.pack("<I", u))[0]


def field_differences(a: list[str], b: list[str]) -> dict:
    """Records that differ between two replay output files (lists of lines) and, per output
    field, [records, max ulp, max |difference|] (ulp and difference for float fields only)."""
    differ: list[int] = []
    worst = 0
    per_field: dict[str, list] = {}        # name -> [records, max ulp, max |difference|]
    for i, (x, y) in enumerate(zip(a, b)):
        if x == y:
            continue
        differ.append(i)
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
    return {"records": min(len(a), len(b)), "differ": differ, "max_ulp": worst,
            "fields": per_field}


def cmd_compare(args) -> int:
    a = read_text(args.a).splitlines()
    b = read_text(args.b).splitlines()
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
    d = field_differences(a, b)
    diffs, worst, per_field = len(d["differ"]), d["max_ulp"], d["fields"]
    for i in d["differ"][:args.show]:
        tx, ty = a[i].split(), b[i].split()
        cols = [k for k, (u, v) in enumerate(zip(tx, ty)) if u != v]
        print(f"  record {i}: words {cols}\n    {la}: {a[i]}\n    {lb}: {b[i]}", file=out)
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
    for line in read_text(path).splitlines():
        kind, index, status, iterations, stack = line.split()
        rows.append({"kind": kind, "index": int(index), "status": int(status),
                     "iterations": int(iterations), "stack": int(stack)})
    return rows


def cmd_report(args) -> int:
    rows = read_report(args.report)
    if not rows:
        raise CheckFailed(f"{args.report} is empty")
    stacks = [r["stack"] for r in rows if r["stack"] > 0]    # 0: refused before the call
    if not stacks:
        raise CheckFailed(f"{args.report}: no measured call")
    iters = [r["iterations"] for r in rows]
    status = Counter(r["status"] for r in rows)
    print(f"{len(rows)} records, {len(stacks)} measured calls: status counts "
          f"{dict(sorted(status.items()))} (0 solved, 1 infeasible, 2 max_iter, 3 invalid_input)")
    print(f"  iterations median {statistics.median(iters):g}, max {max(iters)}")
    print(f"  measured stack (painted high-water mark) median {statistics.median(stacks):g} B, "
          f"max {max(stacks)} B")
    emit_json(args.json, {"records": len(rows), "status": dict(status),
                          "stack_max": max(stacks), "iterations_max": max(iters)})
    return 0
