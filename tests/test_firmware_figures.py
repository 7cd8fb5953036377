"""fwtool figures (make -C firmware figures): the markdown of every measured firmware figure.

The unit tests run on synthetic replay files and need no toolchain. The integration test
builds the Cortex-M4F library into a temporary directory (firmware-lib only: no SIL, no
instruction trace) and checks that the figures agree with `fwtool size` and `fwtool stack`,
and that what was not built is reported as not measured. Docs: docs/firmware.md.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from quadmpc_tools.firmware.fwtool import figures_ctx as figures
from quadmpc_tools.firmware.fwtool.figures_time import fit, sec_icount
from quadmpc_tools.firmware.fwtool.icount import measured_rows
from quadmpc_tools.firmware.fwtool.sil import field_differences, read_report

ROOT = Path(__file__).resolve().parent.parent
FIRMWARE = ROOT / "firmware"
FWTOOL = [sys.executable, "-m", "quadmpc_tools.firmware.fwtool"]
TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-ar", "arm-none-eabi-nm", "arm-none-eabi-size",
         "arm-none-eabi-objdump", "arm-none-eabi-readelf", "make")


def ctx_for(build: Path) -> figures.Ctx:
    return figures.Ctx(build=build, generated=ROOT / "generated", firmware=FIRMWARE,
                       cross="arm-none-eabi-", host_cc="gcc", qemu="qemu-system-arm",
                       mhz=168.0, cpi=1.25, libm_samples=100)


def write_flight_files(sil: Path) -> None:
    """Six flight records: 3 circle, one refused config (no trace window), 2 sine."""
    sil.mkdir(parents=True)
    (sil / "flight_inputs.txt").write_text(
        "# quadmpc replay inputs v3: test\n# flight chain path[14] ...\n"
        "# circle\n" + "flight 00000000 00000002\n" * 3
        + "# edge: config g = 0\nflight 00000000 00000002\n"
        + "# sine\n" + "flight 00000001 00000003\n" * 2)
    rows = [(0, 0, 9, 2000), (1, 0, 10, 2000), (2, 1, 20, 2000), (3, 3, 0, 0), (4, 0, 12, 2000),
            (5, 0, 14, 2000)]
    (sil / "flight_report_qemu.txt").write_text(
        "".join(f"flight {i} {s} {it} {st}\n" for i, s, it, st in rows))
    (sil / "icount_flight.json").write_text(json.dumps({
        "per_call": [40_000, 41_000, 60_000, 80_000, 90_000], "per_call_record": [0, 1, 2, 4, 5],
        "functions": {"gi_solve": 10}, "mix": {"integer ALU": 10},
        "cycles_model": {"median": 60_000, "max": 140_000, "cpi": 1.5}}))


def test_unmeasured_records_are_skipped_when_aligning_the_trace(tmp_path):
    write_flight_files(tmp_path / "sil")
    report = read_report(str(tmp_path / "sil" / "flight_report_qemu.txt"))
    assert [r["index"] for r in measured_rows(report)] == [0, 1, 2, 4, 5]
    assert [r["index"] for r in measured_rows(report, limit=4)] == [0, 1, 2]


def test_flight_instructions_per_scenario_and_status(tmp_path):
    write_flight_files(tmp_path / "sil")
    ctx = ctx_for(tmp_path)
    text = "\n".join(sec_icount(ctx, True))
    data = ctx.data["icount_flight"]
    assert data["calls"] == 5 and data["median"] == 60_000 and data["max"] == 90_000
    assert data["by_scenario"]["circle"] == {"path_kind": "circle", "calls": 3,
                                             "median": 41_000, "max": 60_000}
    assert data["by_scenario"]["sine"]["calls"] == 2
    assert data["by_scenario"]["sine"]["median"] == 85_000
    assert data["by_status"]["infeasible"] == {"calls": 1, "median": 60_000, "max": 60_000}
    assert data["us_max"] == pytest.approx(90_000 * 1.25 / 168.0)
    assert "icount --elf" in text and "| sine | sine | 2 |" in text


def test_field_differences_counts_records_and_ulps():
    a = ["axis 00000000 00000003 3f800000", "axis 00000000 00000003 40000000"]
    b = ["axis 00000000 00000003 3f800001", "axis 00000000 00000003 40000000"]
    d = field_differences(a, b)
    assert d["differ"] == [0] and d["max_ulp"] == 1
    assert d["fields"]["jerk[0]"][:2] == [1, 1]


def test_percentile_and_fit():
    assert figures.pct(list(range(1, 101)), 0.9) == 90
    assert figures.pct([5], 0.99) == 5
    a, b = fit([(0, 10), (1, 12), (2, 14)])
    assert a == pytest.approx(10) and b == pytest.approx(2)
    assert fit([(1, 3), (1, 4)]) is None


# ------------------------------------------------------------------------------------------
# integration: the ARM library only
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def arm_build(tmp_path_factory) -> Path:
    if os.environ.get("QUADMPC_SKIP_FIRMWARE") == "1":
        pytest.skip("QUADMPC_SKIP_FIRMWARE=1: firmware tests skipped on request")
    missing = [t for t in TOOLS if shutil.which(t) is None]
    if missing:
        pytest.fail(f"firmware tools missing: {', '.join(missing)} (see tests/test_firmware.py)")
    build = tmp_path_factory.mktemp("figures")
    jobs = f"-j{min(4, os.cpu_count() or 1)}"
    proc = subprocess.run(["make", "--no-print-directory", jobs, "-C", str(FIRMWARE),
                           f"BUILD={build}", f"PYTHON={sys.executable}", "firmware-lib"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return build


def test_figures_from_the_library_build_agree_with_size_and_stack(arm_build, tmp_path):
    out = tmp_path / "figures.md"
    proc = subprocess.run([*FWTOOL, "figures", "--build", str(arm_build), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    md = out.read_text()
    data = json.loads(out.with_suffix(".json").read_text())

    size_json = tmp_path / "size.json"
    arm = arm_build / "arm"
    subprocess.run([*FWTOOL, "size", str(arm / "qmpc" / "libqmpc.a"), "--footprint",
                    str(arm / "footprint.elf"), "--baseline", str(arm / "footprint_baseline.elf"),
                    "--linked", figures.FLIGHT_ENTRY, str(arm / "footprint_flight.elf"),
                    str(arm / "footprint_flight_baseline.elf"), "--json", str(size_json)],
                   check=True, capture_output=True, timeout=60)
    size = json.loads(size_json.read_text())
    assert data["linked"]["axis"]["flash"] == size["linked"][figures.AXIS_ENTRY]["flash"]
    assert data["linked"]["flight"]["text"] == size["linked"][figures.FLIGHT_ENTRY]["text"]
    assert data["archive"]["text"] == size["total"]["text"]
    assert data["archive"]["ram"] == 0
    assert data["groups"]["smooth_f32"]["text"] == size["instances"]["smooth_f32"]["text"]
    assert f"{size['linked'][figures.AXIS_ENTRY]['flash']:,}" in md

    assert data["symbols"]["forbidden"] == [] and "sqrtf" in data["symbols"]["references"]
    stack = data["stack"]
    assert 0 < stack[figures.AXIS_ENTRY]["bound"] < stack[figures.FLIGHT_ENTRY]["bound"] < 4096
    assert stack[figures.AXIS_ENTRY]["painted"] is None          # no SIL run in this build

    # each table is headed by its command; what was not built is named with its make target
    assert "fwtool size --size arm-none-eabi-size" in md and "fwtool stack" in md
    for target in ("make -C firmware icount", "make -C firmware sil",
                   "make -C firmware firmware-f64", "make -C firmware figures"):
        assert target in md, target
    assert "## Not measured" in md
