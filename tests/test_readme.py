"""The README's first solves and docs/api.md's flight example are real code: the C compiles
against the packaged drop with -Wall -Wextra -Werror (C99) and runs (the flight example flies
a few steps), the Python runs as written; docs/codegen.md's firmware example compiles against
a drop generated as that page says."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "generated"

MAIN = r"""
#include <stdio.h>
int main(void)
{
    const float start[3] = {45.0f, 0.0f, 2.0f};
    qmpc_f32_flight_state_t est = {{45.0f, 0.0f, 2.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f},
                                   {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}};
    qmpc_f32_flight_command_t cmd;
    int k, bad = 0;
    if (setup(start) != 0) {
        return 2;
    }
    for (k = 0; k < 10; ++k) {
        bad |= fly_step(&est, &cmd) != QMPC_SOLVED;
    }
    printf("thrust %.3f status %s\n", (double)cmd.thrust, qmpc_status_name(cmd.status));
    return bad;
}
"""


def code_blocks(doc: str, lang: str) -> list[str]:
    text = (ROOT / doc).read_text()
    return re.findall(r"```" + lang + r"\n(.*?)```", text, flags=re.S)


def compile_strict(src: Path, exe: Path, private_headers: bool = True) -> None:
    includes = [f"-I{GEN / 'include'}"] + ([f"-I{GEN / 'src'}"] if private_headers else [])
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wmissing-field-initializers",
           *includes, str(src),
           *sorted(str(p) for p in (GEN / "src").glob("*.c")), "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_readme_first_c_solve_compiles_strict_and_runs(tmp_path):
    """The README's C first solve is a whole program: it builds with only the include
    directory it names and reports a solved axis."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    example = next(b for b in code_blocks("README.md", "c") if "int main" in b)
    assert len(example.strip().splitlines()) <= 14, "the first solve stays short"
    src = tmp_path / "first.c"
    src.write_text(example)
    exe = tmp_path / "first"
    compile_strict(src, exe, private_headers=False)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("solved"), out.stdout


def test_readme_first_python_solve_runs():
    """The README's Python first solve runs as written, in a fresh interpreter."""
    example = next(b for b in code_blocks("README.md", "python") if "AxisMPC" in b)
    assert len(example.strip().splitlines()) <= 3, "the first solve stays three lines"
    out = subprocess.run([sys.executable, "-c", example], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("SOLVED"), out.stdout


def test_api_doc_flight_example_compiles_strict_and_runs(tmp_path):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    example = next(b for b in code_blocks("docs/api.md", "c") if "fly_step" in b)
    src = tmp_path / "example.c"
    src.write_text(example + MAIN)
    exe = tmp_path / "example"
    compile_strict(src, exe)
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "status solved" in out.stdout


CODEGEN_MAIN = r"""
int main(void)
{
    const float start[3] = {0.0f, 0.0f, 2.0f};
    fcmpc_f32_flight_state_t est = {{0.0f, 0.0f, 2.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f},
                                    {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}}};
    float thrust = 0.0f, rates[3];
    int k;
    path.kind = FCMPC_PATH_LINE;
    path.origin[2] = 2.0f;
    path.direction[0] = 1.0f;
    path.length = 20.0f;
    if (mpc_init(start) != 0) {
        return 2;
    }
    for (k = 0; k < 10; ++k) {
        mpc_step(&est, &thrust, rates);
    }
    return thrust >= 3.0f && thrust <= 24.7f && rates[2] == rates[2] ? 0 : 1;   /* in the box */
}
"""


def test_codegen_doc_firmware_example_compiles_strict_and_runs(tmp_path):
    """docs/codegen.md's worked example, against a drop generated as it says."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    pytest.importorskip("casadi")
    from quadmpc import codegen

    text = (ROOT / "docs" / "codegen.md").read_text()
    example = next(b for b in re.findall(r"```c\n(.*?)```", text, flags=re.S) if "mpc_step" in b)
    drop = tmp_path / "mpc"
    codegen.generate(drop, name="fcmpc", horizon=10, dt=0.04, weights={"jerk": 1e-4}, bind=False)
    src = tmp_path / "fc.c"
    src.write_text(example + CODEGEN_MAIN)
    exe = tmp_path / "fc"
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wmissing-field-initializers",
           f"-I{drop / 'include'}", f"-I{drop / 'src'}", str(src),
           *sorted(str(p) for p in (drop / "src").glob("*.c")), "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stdout + out.stderr
