"""fwtool figures: the SIL comparison (QEMU vs host vs Python) and the flag experiments."""
from __future__ import annotations

import re
import statistics
from collections import Counter
from pathlib import Path

from .common import run
from .sil import field_differences, read_report
from .size import linked_cost
from .figures_ctx import (
    AXIS_ENTRY, CHAIN_OK_TOKEN, Ctx, FLIGHT_ENTRY, FWTOOL, STATUS, error_names, lines, n, rel, table
)
from .figures_time import flight_scenarios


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

