"""The README's C example is real code: it compiles against the packaged drop with
-Wall -Wextra -Werror (C99) and flies a few steps."""
from __future__ import annotations

import re
import shutil
import subprocess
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


def readme_c_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```c\n(.*?)```", text, flags=re.S)


def test_readme_flight_example_compiles_strict_and_runs(tmp_path):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    example = next(b for b in readme_c_blocks() if "fly_step" in b)
    src = tmp_path / "example.c"
    src.write_text(example + MAIN)
    exe = tmp_path / "example"
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wmissing-field-initializers",
           f"-I{GEN / 'include'}", f"-I{GEN / 'src'}", str(src),
           *sorted(str(p) for p in (GEN / "src").glob("*.c")), "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "status solved" in out.stdout
