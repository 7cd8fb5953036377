"""Firmware checks: Cortex-M4F cross build, forbidden symbols, stack/size, SIL under QEMU.

Drives firmware_sim/arm/Makefile (the commands behind `make firmware` / `make sil`) into a
temporary build directory. Needs arm-none-eabi-gcc + newlib, qemu-system-arm, gcc, make and
cmake (CI installs them with apt-get). A missing tool FAILS these tests with the install
command; set QUADMPC_SKIP_FIRMWARE=1 to skip them deliberately. Docs: docs/firmware.md.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ARM = ROOT / "firmware_sim" / "arm"
GENERATED = ROOT / "generated"
FWTOOL = [sys.executable, str(ARM / "fwtool.py")]
ARM_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-ar", "arm-none-eabi-nm", "arm-none-eabi-size",
         "arm-none-eabi-objdump", "qemu-system-arm", "gcc", "make", "cmake")
INSTALL_HINT = ("apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm "
                "gcc make cmake, or set QUADMPC_SKIP_FIRMWARE=1 to skip the firmware tests")

if os.environ.get("QUADMPC_SKIP_FIRMWARE") == "1":
    pytest.skip("QUADMPC_SKIP_FIRMWARE=1: firmware tests skipped on request",
                allow_module_level=True)


def run(cmd: list[str], timeout: float = 300, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)


def check(cmd: list[str], timeout: float = 300, **kw) -> subprocess.CompletedProcess:
    proc = run(cmd, timeout=timeout, **kw)
    if proc.returncode != 0:
        pytest.fail(f"command failed ({proc.returncode}): {' '.join(cmd)}\n"
                    f"--- stdout ---\n{proc.stdout[-4000:]}\n--- stderr ---\n{proc.stderr[-4000:]}")
    return proc


@pytest.fixture(scope="session")
def toolchain() -> None:
    missing = [t for t in TOOLS if shutil.which(t) is None]
    if missing:
        pytest.fail(f"firmware tools missing: {', '.join(missing)}. Install: {INSTALL_HINT}")
    rdimon = run(["arm-none-eabi-gcc", *ARM_FLAGS, "-print-file-name=librdimon.a"]).stdout.strip()
    if not Path(rdimon).is_file():
        pytest.fail(f"newlib for the Cortex-M4F hard-float ABI (librdimon.a) not found. "
                    f"Install: {INSTALL_HINT}")
    machines = run(["qemu-system-arm", "-M", "help"]).stdout
    if "mps2-an386" not in machines:
        pytest.fail("qemu-system-arm has no mps2-an386 machine (QEMU >= 6.0 needed)")


@pytest.fixture(scope="session")
def build(toolchain, tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("firmware")


def make(build: Path, *targets: str, timeout: float = 300) -> subprocess.CompletedProcess:
    jobs = f"-j{min(4, os.cpu_count() or 1)}"
    return check(["make", "--no-print-directory", jobs, "-C", str(ARM), f"BUILD={build}",
                  f"PYTHON={sys.executable}", *targets], timeout=timeout)


@pytest.fixture(scope="session")
def arm_lib(build) -> Path:
    """libqmpc.a (float32 + status) for the Cortex-M4F, -Werror, plus the replay ELF."""
    make(build, "firmware-lib")
    lib = build / "arm" / "qmpc" / "libqmpc.a"
    assert lib.is_file()
    return lib


@pytest.fixture(scope="session")
def sil(arm_lib, build) -> Path:
    """Replay the recorded inputs under QEMU and with the host build."""
    make(build, "sil-run", timeout=240)
    return build / "sil"


def test_build_snippets_in_generated_match_templates():
    for name in ("qmpc.mk", "CMakeLists.txt"):
        template = (ROOT / "codegen" / "templates" / name).read_text()
        assert (GENERATED / name).read_text() == template, \
            f"generated/{name} differs from codegen/templates/{name}: run python -m codegen"


def test_qmpc_mk_lists_all_float32_sources_and_keeps_default_goal(toolchain, tmp_path):
    (tmp_path / "Makefile").write_text(
        f"include {GENERATED}/qmpc.mk\n"
        "all:\n\t@echo GOAL-IS-ALL\n"
        "show:\n\t@echo $(QMPC_SOURCES)\n")
    assert "GOAL-IS-ALL" in check(["make", "-C", str(tmp_path)]).stdout
    listed = {Path(p).name for p in check(["make", "-s", "-C", str(tmp_path), "show"]).stdout.split()}
    expected = {"qmpc_status.c"} | {p.name for tag in ("f32", "s32")
                                    for p in GENERATED.glob(f"qmpc_{tag}_*.c")}
    assert listed == expected


def test_arm_library_has_only_float32_instance(arm_lib):
    members = check(["arm-none-eabi-ar", "t", str(arm_lib)]).stdout.split()
    assert "qmpc_status.o" in members and "qmpc_f32_axis.o" in members
    assert not [m for m in members if m.startswith("qmpc_f64_")]


def test_no_forbidden_symbols(arm_lib, build):
    out = build / "symbols.json"
    check([*FWTOOL, "symbols", str(arm_lib), "--json", str(out)])
    report = json.loads(out.read_text())
    assert report["forbidden"] == []
    assert "sqrtf" in report["externals"]["qmpc_f32_axis.o"]


def test_symbol_check_catches_soft_double_heap_and_stdio(toolchain, build):
    make(build, f"ARM_DIR={build / 'arm-f64'}", "QMPC_PRECISIONS=f64", "TARGET=arm", "lib")
    proc = run([*FWTOOL, "symbols", str(build / "arm-f64" / "qmpc" / "libqmpc.a")])
    assert proc.returncode == 1
    assert "__aeabi_dadd: software double-precision helper" in proc.stderr
    assert "qmpc_f64_axis.o: sqrt: double-precision libm" in proc.stderr
    bad = build / "bad.c"
    bad.write_text("#include <stdio.h>\n#include <stdlib.h>\n"
                   "float f(float x) { float *p = malloc(4); printf(\"%p\", (void*)p);"
                   " free(p); volatile double d = x; return (float)(d * 1.1); }\n")
    obj, lib = build / "bad.o", build / "libbad.a"
    check(["arm-none-eabi-gcc", *ARM_FLAGS, "-O2", "-c", str(bad), "-o", str(obj)])
    check(["arm-none-eabi-ar", "rcs", str(lib), str(obj)])
    proc = run([*FWTOOL, "symbols", str(lib)])
    assert proc.returncode == 1
    for sym in ("malloc", "free", "printf", "__aeabi_dmul"):
        assert f": {sym}:" in proc.stderr


def test_size_report_and_no_static_ram(arm_lib, build):
    out = build / "size.json"
    arm = build / "arm"
    check([*FWTOOL, "size", str(arm_lib), "--max-ram", "0", "--footprint",
           str(arm / "footprint.elf"), "--baseline", str(arm / "footprint_baseline.elf"),
           "--json", str(out)])
    report = json.loads(out.read_text())
    assert report["total"]["data"] == 0 and report["total"]["bss"] == 0
    linked = report["linked_solve"]
    assert 2_000 < linked["text"] < 64_000, linked


def test_static_stack_bound_covers_measured_stack(sil, build):
    out = build / "stack.json"
    ci = sorted(str(p) for p in (build / "arm" / "qmpc").glob("*.ci"))
    assert ci, "no .ci files: the library must be compiled with -fcallgraph-info=su"
    check([*FWTOOL, "stack", "--entry", "qmpc_f32_axis_solve", "--also", "qmpc_f32_flight_step",
           "--elf", str(build / "arm" / "whole_lib.elf"), *ci, "--json", str(out)])
    bound = json.loads(out.read_text())["entries"][0]["bytes"]
    measured = max(int(line.split()[4]) for line in
                   (sil / "report_qemu.txt").read_text().splitlines())
    assert 0 < measured <= bound, (measured, bound)
    assert bound < 4096, f"axis solve needs {bound} B of stack"


def test_sil_qemu_bit_exact_with_host_build(sil):
    qemu = (sil / "outputs_qemu.txt").read_text().splitlines()
    host = (sil / "outputs_host.txt").read_text().splitlines()
    n_inputs = sum(1 for line in (sil / "inputs.txt").read_text().splitlines()
                   if line.strip() and not line.startswith("#"))
    assert len(qemu) == n_inputs > 500
    proc = run([*FWTOOL, "compare", str(sil / "outputs_qemu.txt"), str(sil / "outputs_host.txt")])
    assert proc.returncode == 0, proc.stderr
    assert qemu == host
    statuses = {line.split()[1] for line in qemu}
    assert {"00000000", "00000001", "00000003"} <= statuses   # solved, infeasible, invalid


def test_sil_qemu_bit_exact_with_python_binding(sil):
    proc = run([*FWTOOL, "compare", str(sil / "outputs_qemu.txt"),
                str(sil / "expected_python.txt")])
    assert proc.returncode == 0, (
        "the Cortex-M4F build disagrees with quadmpc._native (if generated/ changed, rebuild "
        "the extension: pip install -e .)\n" + proc.stderr)


def test_instruction_count_trace(sil, build):
    out = build / "icount.json"
    check([*FWTOOL, "icount", "--elf", str(build / "arm" / "replay.elf"), "--cwd", str(sil),
           "--inputs", "inputs.txt", "--report", str(sil / "report_qemu.txt"), "--limit", "25",
           "--json", str(out)], timeout=120)
    result = json.loads(out.read_text())
    assert result["calls"] == 25
    assert result["calibration"] == 1            # just the `bl replay_mark_end`
    assert 1_000 < result["instructions"]["median"] <= result["instructions"]["max"] < 2_000_000


def test_cmake_add_subdirectory_cross_build_runs_under_qemu(toolchain, build):
    proc = make(build, "cmake-demo", timeout=240)
    assert "ctrl_update: status 0 (solved)" in proc.stdout
