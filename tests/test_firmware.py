"""Firmware checks: Cortex-M4F cross build, forbidden symbols, stack/size, SIL under QEMU.

Drives firmware/Makefile (the commands behind `make firmware` / `make sil`) into a
temporary build directory. Needs arm-none-eabi-gcc + newlib, qemu-system-arm, gcc, make and
cmake (CI installs them with apt-get). A missing tool FAILS these tests with the install
command; set QUADMPC_SKIP_FIRMWARE=1 to skip them deliberately. Docs: docs/firmware.md.
"""
from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from quadmpc.status import Error

ROOT = Path(__file__).resolve().parent.parent
FIRMWARE = ROOT / "firmware"
GENERATED = ROOT / "generated"
FWTOOL = [sys.executable, "-m", "quadmpc_tools.firmware.fwtool"]
AXIS_ENTRY = "qmpc_report_f32_axis_solve"       # what the axis replay calls
FLIGHT_ENTRY = "qmpc_smooth_f32_flight_step"    # what the flight replay calls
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


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("build",)   # the toolchain build and SIL run every test here reads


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
    return check(["make", "--no-print-directory", jobs, "-C", str(FIRMWARE), f"BUILD={build}",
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
    """Record (axis solves, flight steps), replay under QEMU and with the host build."""
    make(build, "sil-run", timeout=240)
    return build / "sil"


def test_qmpc_mk_lists_every_float32_source_and_keeps_default_goal(toolchain, tmp_path):
    (tmp_path / "Makefile").write_text(
        f"include {GENERATED}/qmpc.mk\n"
        "all:\n\t@echo GOAL-IS-ALL\n"
        "show:\n\t@echo $(QMPC_SOURCES)\n"
        "flags:\n\t@echo $(QMPC_INCLUDES)\n")
    assert "GOAL-IS-ALL" in check(["make", "-C", str(tmp_path)]).stdout
    listed = {Path(p).name for p in check(["make", "-s", "-C", str(tmp_path), "show"]).stdout.split()}
    src = GENERATED / "src"
    expected = {"qmpc_status.c", "qmpc_version.c"} | {
        p.name for pattern in ("qmpc_f32_*.c", "qmpc_*_f32_*.c") for p in src.glob(pattern)}
    assert listed == expected
    assert "-DQMPC_WITH_F64=0" in check(["make", "-s", "-C", str(tmp_path), "flags"]).stdout


def test_qmpc_mk_flags_keep_fp_contract_off_under_an_override(toolchain, tmp_path):
    """The library objects build at the shipped -O2; overriding QMPC_CFLAGS (e.g. -O3,
    docs/firmware.md section 2) keeps -ffp-contract=off, which a project's CFLAGS cannot
    undo."""
    (tmp_path / "Makefile").write_text(f"include {GENERATED}/qmpc.mk\nall: $(QMPC_LIB)\n")
    obj = "build/qmpc/qmpc_status.o"
    for extra, opt in (([], "-O2"), (["QMPC_CFLAGS=-O3"], "-O3")):
        cmd = next(line for line in check(["make", "-n", "-C", str(tmp_path), "CC=cc",
                                           "CFLAGS=-ffp-contract=fast", *extra, obj]
                                          ).stdout.splitlines() if obj in line)
        flags = cmd.split()
        assert opt in flags and flags.index("-ffp-contract=off") > flags.index(
            "-ffp-contract=fast"), cmd


def test_unbuilt_precision_is_a_compile_error(toolchain, tmp_path):
    """qmpc.h declares only what qmpc.mk builds: using the float64 instance of a float32
    build fails to compile (an undeclared type), not to link."""
    (tmp_path / "use.c").write_text('#include "qmpc.h"\n'
                                    "int f(void) { qmpc_f64_axis_limits_t l; (void)l; return 0; }\n")
    inc = ["-I", str(GENERATED / "include")]
    ok = run(["gcc", "-std=c99", "-Werror", *inc, "-c", str(tmp_path / "use.c"), "-o",
              str(tmp_path / "a.o")])
    assert ok.returncode == 0, ok.stderr
    hidden = run(["gcc", "-std=c99", "-Werror", *inc, "-DQMPC_WITH_F64=0", "-c",
                  str(tmp_path / "use.c"), "-o", str(tmp_path / "b.o")])
    assert hidden.returncode != 0 and "qmpc_f64_axis_limits_t" in hidden.stderr


def test_arm_library_has_only_float32_instances(arm_lib):
    members = check(["arm-none-eabi-ar", "t", str(arm_lib)]).stdout.split()
    assert {"qmpc_status.o", "qmpc_report_f32_axis.o", "qmpc_smooth_f32_axis.o",
            "qmpc_f32_guidance.o"} <= set(members)
    assert not [m for m in members if "f64" in m]


def test_no_forbidden_symbols(arm_lib, build):
    out = build / "symbols.json"
    check([*FWTOOL, "symbols", str(arm_lib), "--json", str(out)])
    report = json.loads(out.read_text())
    assert report["forbidden"] == []
    assert "sqrtf" in report["externals"]["qmpc_report_f32_axis.o"]


def test_symbol_check_catches_soft_double_heap_and_stdio(toolchain, build):
    make(build, f"ARM_DIR={build / 'arm-f64'}", "QMPC_PRECISIONS=f64", "TARGET=arm", "lib")
    proc = run([*FWTOOL, "symbols", str(build / "arm-f64" / "qmpc" / "libqmpc.a")])
    assert proc.returncode == 1
    assert "__aeabi_dadd: software double-precision helper" in proc.stderr
    assert "qmpc_report_f64_axis.o: sqrt: double-precision libm" in proc.stderr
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
    check([*FWTOOL, "stack", "--entry", AXIS_ENTRY, "--also", FLIGHT_ENTRY,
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
        "the Cortex-M4F build disagrees with the Python binding (if generated/ changed, rebuild "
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


# ------------------------------------------------------------------------------------------
# flight step (the smooth float32 instance): SIL records, stack, instructions, flash, host loop
# ------------------------------------------------------------------------------------------

def words(path: Path) -> list[list[str]]:
    return [line.split() for line in path.read_text().splitlines()]


def flight_scenarios(inputs: Path) -> list[str]:
    """Scenario of every flight record, from the recorder's '# <name>' comment lines."""
    names, current = [], None
    for line in inputs.read_text().splitlines():
        if line.startswith("# ") and not line.startswith(("# quadmpc", "# flight")):
            current = line[2:].strip()
        elif line.startswith("flight "):
            names.append(current)
    return names


def as_float(word: str) -> float:
    return struct.unpack("<f", struct.pack("<I", int(word, 16)))[0]


def as_int(word: str) -> int:
    u = int(word, 16)
    return u - (1 << 32) if u & 0x80000000 else u


def test_flight_sil_host_bit_exact_with_python_binding(sil):
    """Platform libm on both sides (glibc): the host replay, carrying the guidance state
    from record to record, reproduces the binding's commands and guidance evolution."""
    proc = run([*FWTOOL, "compare", str(sil / "flight_outputs_host.txt"),
                str(sil / "flight_expected_python.txt")])
    assert proc.returncode == 0, (
        "host flight replay disagrees with the Python binding (if generated/ changed, rebuild the "
        "extension: pip install -e .)\n" + proc.stderr)
    out = words(sil / "flight_outputs_host.txt")
    assert all(r[3] == "00000001" for r in out), "carried guidance state != recorded one"
    inputs = words(sil / "flight_inputs.txt")
    flights = [r for r in inputs if r and r[0] == "flight"]
    assert len(out) == len(flights) > 800
    assert sum(r[1] == "00000001" for r in flights) > 700          # chained records
    assert {as_int(r[1]) for r in out} == {0, 1, 3}                  # solved, infeasible, invalid
    # errors: position out of range, uninitialised guidance, NaN state, NaN yaw override, a
    # memory with a NaN, g = 0 in the config
    assert {Error(as_int(r[2])) for r in out} == {Error.OK, Error.POSITION, Error.GUIDANCE_STATE,
                                                  Error.STATE, Error.YAW, Error.MEMORY,
                                                  Error.CONFIG_GRAVITY}
    assert {as_int(r[26]) for r in out} >= {0, 2}                    # intersect, end (hover)
    # the memory after the step (its last words: initialized, 3 warm starts, the tracking
    # state) is carried: initialized after a success, and the warm starts hold this
    # instance's sets (tag != 0) after most steps
    from quadmpc_tools.firmware.sil_words import TRACK_WORDS, WARM_WORDS
    init = -1 - 3 * WARM_WORDS - TRACK_WORDS
    assert all(as_int(r[init]) == 1 for r in out if as_int(r[1]) != 3)
    tags = [r[init + 1 + WARM_WORDS * k] for r in out if as_int(r[1]) != 3 for k in range(3)]
    assert sum(t != "00000000" for t in tags) > 0.9 * len(tags)
    assert any(as_int(r[14]) > 0 for r in flights)                   # polyline points


def test_flight_sil_common_libm_qemu_host_python_bit_exact(sil):
    """With one libm (sil_libm.c) in all three, QEMU Cortex-M4F == host == Python binding."""
    qemu = sil / "flight_outputs_qemu_sil_libm.txt"
    for other, label in ((sil / "flight_outputs_host_sil_libm.txt", "host"),
                         (sil / "flight_expected_python_sil_libm.txt", "python")):
        proc = run([*FWTOOL, "compare", str(qemu), str(other)])
        assert proc.returncode == 0, f"qemu vs {label} (sil libm):\n{proc.stderr}"
    out = words(qemu)
    assert len(out) > 800 and all(r[3] == "00000001" for r in out)
    # the preload really replaced glibc's functions: a different flight was recorded
    assert (sil / "flight_inputs_sil_libm.txt").read_text() != \
        (sil / "flight_inputs.txt").read_text()


def test_flight_sil_platform_libms_differ_only_where_trigonometry_is_used(sil):
    """newlib (QEMU) vs glibc (host): identical wherever the guidance calls no sinf/cosf/
    atan2f (polyline, line); small differences on the circle, the sine and the edge cases
    that continue the circle's chain (the carried memory holds the difference)."""
    names = flight_scenarios(sil / "flight_inputs.txt")
    qemu, host = words(sil / "flight_outputs_qemu.txt"), words(sil / "flight_outputs_host.txt")
    assert len(names) == len(qemu) == len(host)
    for name, q, h in zip(names, qemu, host):
        if name.split(":")[0] in ("circle", "sine", "edge"):
            assert q[1:3] == h[1:3]                                  # status, error
            assert abs(as_float(q[4]) - as_float(h[4])) < 1e-4       # thrust, m/s^2
            for k in (5, 6, 8, 9, 10):                               # rates, jerk
                assert abs(as_float(q[k]) - as_float(h[k])) < 0.05, (name, k)
        else:
            assert q == h, name


@pytest.mark.parametrize("word", [57, 78], ids=["guidance-progress", "memory-d_hat-x"])
def test_flight_replay_checks_the_carried_state(sil, build, tmp_path, word):
    """A recorded guidance progress (input word 57) or flight-memory disturbance estimate
    (word 78) 1 ulp off the carried one is reported (chain_ok = 0) on that record only."""
    rows = (sil / "flight_inputs.txt").read_text().splitlines(keepends=True)
    idx = [i for i, line in enumerate(rows) if line.startswith("flight ")]
    target = idx[10]
    tok = rows[target].split()
    assert tok[1] == "00000001"
    tok[1 + word] = f"{int(tok[1 + word], 16) ^ 1:08x}"            # 1 ulp
    rows[target] = " ".join(tok) + "\n"
    (tmp_path / "in.txt").write_text("".join(rows[:idx[20]]))
    proc = check([str(build / "host" / "replay"), str(tmp_path / "in.txt"),
                  str(tmp_path / "out.txt")])
    assert "1 flight records: the carried guidance state or memory differs" in proc.stderr
    out = words(tmp_path / "out.txt")
    assert [i for i, r in enumerate(out) if r[3] != "00000001"] == [10]


def test_flight_evaluate_in_python_matches_recording(sil, tmp_path):
    out = tmp_path / "eval.txt"
    check([sys.executable, "-m", "quadmpc_tools.firmware.sil_record",
           "--evaluate", str(sil / "flight_inputs.txt"), "-o", str(out)])
    assert out.read_text() == (sil / "flight_expected_python.txt").read_text()


def test_flight_static_stack_bound_covers_measured_stack(sil, build):
    out = build / "stack_flight.json"
    ci = sorted(str(p) for p in (build / "arm" / "qmpc").glob("*.ci"))
    check([*FWTOOL, "stack", "--entry", FLIGHT_ENTRY, "--elf",
           str(build / "arm" / "whole_lib.elf"), *ci, "--json", str(out)])
    bound = json.loads(out.read_text())["entries"][0]["bytes"]
    measured = [int(line.split()[4]) for line in
                (sil / "flight_report_qemu.txt").read_text().splitlines()]
    assert 0 < max(measured) <= bound < 4096, (max(measured), bound)


def test_flight_instruction_count_trace(sil, build):
    out = build / "icount_flight.json"
    check([*FWTOOL, "icount", "--elf", str(build / "arm" / "replay.elf"), "--cwd", str(sil),
           "--inputs", "flight_inputs.txt", "--entry", FLIGHT_ENTRY,
           "--report", str(sil / "flight_report_qemu.txt"), "--limit", "12",
           "--json", str(out)], timeout=120)
    result = json.loads(out.read_text())
    assert result["calls"] == 12 and result["calibration"] == 1
    assert 5_000 < result["instructions"]["median"] <= result["instructions"]["max"] < 5_000_000
    assert "qmpc_f32_guidance_update" in result["functions"]


#: the worst guidance update of the default build on the Cortex-M4F (docs/guidance.md, "Bounded
#: polylines": about 104k instructions measured; the bound leaves room for compiler drift)
M4F_WORST_GUIDANCE_UPDATE = 115_000


def test_guidance_update_on_a_prepared_polyline_is_bounded_on_the_target(arm_lib, build):
    """`make icount-guidance` on 5,000 prepared points (docs and `make figures` trace 40,000:
    QEMU single-steps the path's construction and prepare too, so the length is its cost,
    and past the window's reach the update does not see it): an ordinary window (1 cm
    spacing) and the dense worst case (0.5 mm, the window bound reached in every search)."""
    make(build, "icount-guidance", "GUIDANCE_POINTS=5000", timeout=400)
    res = {c: json.loads((build / "sil" / f"icount_guidance_{c}.json").read_text())
           for c in ("ordinary", "dense")}
    for c, r in res.items():
        assert r["calls"] == 20 and r["entry"] == "qmpc_f32_guidance_update", c
    ordinary, dense = res["ordinary"]["instructions"], res["dense"]["instructions"]
    assert dense["max"] <= M4F_WORST_GUIDANCE_UPDATE
    assert ordinary["max"] < dense["max"]          # the bound, not the path length, decides
    assert "qmpc_f32_poly_start" in res["dense"]["functions"]   # the bisection, not a walk


def test_flight_step_linked_flash(arm_lib, build):
    out = build / "size_flight.json"
    arm = build / "arm"
    check([*FWTOOL, "size", str(arm_lib), "--linked", FLIGHT_ENTRY,
           str(arm / "footprint_flight.elf"), str(arm / "footprint_flight_baseline.elf"),
           "--json", str(out)])
    report = json.loads(out.read_text())
    assert report["instances"]["smooth_f32"]["data"] == report["instances"]["smooth_f32"]["bss"] == 0
    linked = report["linked"][FLIGHT_ENTRY]
    assert 10_000 < linked["text"] < 64_000 and linked["bss"] == 0, linked


@pytest.fixture(scope="session")
def firmware_loop(build) -> Path:
    make(build, "loop-build")
    exe = build / "host" / "firmware_loop"
    assert exe.is_file()
    return exe


@pytest.mark.parametrize("kind, duration, wind", [("circle", 24.0, 0.0), ("sine", 20.0, 1.0)])
def test_c_firmware_loop_flies_the_same_trajectory_as_python(firmware_loop, kind, duration,
                                                             wind):
    """The C-only loop over pipes and the Python Controller, each flown by
    firmware_sim.closed_loop.fly on the same plant and seeds: bit for bit the same
    trajectory (same C, same flags, same libm; states and commands cross the pipe exactly)."""
    from quadmpc import Controller

    from firmware_sim import scenarios
    from firmware_sim.closed_loop import fly
    from firmware_sim.quadrotor import Wind
    from quadmpc_tools.firmware import host_loop

    path, start = scenarios.report_path(kind)
    vehicle = scenarios.report_vehicle()

    def plant():
        gusts = Wind(gust_std=wind, seed=5) if wind else None
        return host_loop.plant(vehicle, start, gusts, scenarios.estimate_noise(5))

    loop = host_loop.FirmwareLoop(firmware_loop, path, vehicle, start)
    try:
        c_flight = fly(loop, plant(), duration)
    finally:
        assert loop.close() == 0, loop.stderr
    py_flight = fly(Controller(vehicle, path, initial_position=start), plant(), duration)
    res = host_loop.compare(c_flight, py_flight)
    assert res["bit_exact"], res
    assert res["steps_c"] == int(round(duration / loop.dt))
    assert "ticks" in loop.stderr


def test_c_firmware_loop_safe_command_and_bad_input(firmware_loop):
    from firmware_sim import scenarios
    from quadmpc_tools.firmware import host_loop

    path, start = scenarios.report_path("line")
    vehicle = scenarios.report_vehicle()
    setup = "".join(line + "\n" for line in host_loop.setup_lines(path, vehicle, start, 5.0))
    R = " ".join(["1", "0", "0", "0", "1", "0", "0", "0", "1"])
    states = (f"state {' '.join(map(str, start))} nan 0 0 0 0 0 {R}\n"
              f"state {' '.join(map(str, start))} 0 0 0 0 0 0 {R}\n")
    proc = run([str(firmware_loop)], input=setup + states + "quit\n", timeout=30)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "ready 0"
    first, second = host_loop.parse_cmd(lines[1]), host_loop.parse_cmd(lines[2])
    assert first["status"] == 3 and first["error"] == Error.STATE
    assert first["thrust"] == pytest.approx(vehicle.g, rel=1e-6)
    assert first["w1"] == first["w2"] == 0.0
    assert second["status"] == 0 and second["mode"] == 0     # guidance state kept intact
    bad = run([str(firmware_loop)], input=setup + "state 1 2 3\n", timeout=30)
    assert bad.returncode == 1 and "bad 'state' line" in bad.stderr
