"""The wheel holds the whole tree: every Python package and module, the C library and the
packaged drop as data; installed from it (not editable), the package, the CLI's codegen and
the firmware tool work from outside the checkout.

Built as a user would, `pip wheel .` with build isolation (setuptools and cffi from the
package index), then installed with `pip install --target` into a directory put first on
PYTHONPATH, so every import in the checks resolves to the wheel's copy (asserted). The wheel
is conftest.py's, which tests/test_codegen_tool.py installs too.
"""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: tree folder -> its name in the wheel
PACKAGE_DIRS = {"quadmpc": "quadmpc", "quadmpc_tools": "quadmpc_tools",
                "firmware_sim": "firmware_sim", "codegen": "quadmpc_codegen"}
#: data folders -> (name in the wheel, file suffixes or names that travel)
DATA_DIRS = {"generated": ("quadmpc/drop", (".c", ".h", ".json", ".mk", ".txt", ".cmake")),
             "csrc": ("quadmpc_codegen/csrc", (".c", ".h", ".mk", ".txt", ".in")),
             "quadmpc_tools/data": ("quadmpc_tools/data", (".json",))}


def _tracked() -> list[str]:
    """Files of the tree (git's list when there is a repository, else a walk)."""
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.split()
        return [rel for rel in out if (ROOT / rel).is_file()]
    except (OSError, subprocess.CalledProcessError):
        return [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()
                and ".git" not in p.parts and "__pycache__" not in p.parts]


def expected_members() -> set[str]:
    want = set()
    for rel in _tracked():
        for data_dir, (dest, suffixes) in DATA_DIRS.items():
            if rel.startswith(data_dir + "/") and rel.endswith(suffixes):
                want.add(dest + rel[len(data_dir):])
                break
        else:
            top = rel.split("/", 1)[0]
            if top in PACKAGE_DIRS and rel.endswith(".py"):
                want.add(PACKAGE_DIRS[top] + rel[len(top):])
    return want


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("installed",)   # the wheel installed into a folder


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(target), str(wheel)], check=True, capture_output=True, timeout=600)
    return target


def test_wheel_holds_every_package_module_and_data_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted(expected_members() - names)
    assert not missing, f"the wheel lacks {len(missing)} files of the tree: {missing[:20]}"
    # and the compiled binding of the packaged drop
    assert any(n.startswith("quadmpc/_native") and n.endswith((".so", ".pyd")) for n in names)


def _run(installed: Path, cwd: Path, *args: str, timeout: int = 600) -> str:
    env = dict(os.environ, PYTHONPATH=str(installed))
    proc = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)
    assert proc.returncode == 0, f"{args}: {proc.stdout[-1500:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


IMPORT_ALL = r"""
import importlib, pathlib, sys
root = pathlib.Path(sys.argv[1])
names = []
for top in ("quadmpc", "quadmpc_tools", "firmware_sim", "quadmpc_codegen"):
    for py in sorted((root / top).rglob("*.py")):
        parts = py.relative_to(root).with_suffix("").parts
        # __main__ runs a command; _build_native is the cffi build script (build time only)
        if parts[-1] in ("__main__", "_build_native"):
            continue
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
for name in names:
    mod = importlib.import_module(name)
    assert str(root) in str(mod.__file__), (name, mod.__file__)
from quadmpc import AxisLimits, AxisMPC
from quadmpc.instance import packaged_drop_dir
sol = AxisMPC(cost="smooth").solve(0.0, 0.0, 0.0, 1.0, AxisLimits(-10, 10, 3, -5, 5, 60))
assert sol.jerk[0] > 0, sol
assert str(root) in str(packaged_drop_dir()), packaged_drop_dir()
print(len(names), "modules from the wheel; a packaged solve", sol.status)
"""


def test_installed_wheel_imports_every_module(installed, tmp_path):
    out = _run(installed, tmp_path, "-c", IMPORT_ALL, str(installed))
    assert "modules from the wheel" in out


def test_installed_wheel_codegen_and_fwtool(installed, tmp_path):
    pytest.importorskip("casadi")
    _run(installed, tmp_path, "-m", "quadmpc_tools.cli", "codegen", "--out", "drop",
         "--name", "wheelprobe", "--horizon", "6", "--dt", "0.05", "--w-jerk", "1e-4")
    assert (tmp_path / "drop" / "model.json").is_file()
    assert (tmp_path / "drop" / "src" / "wheelprobe_f32_axis.c").is_file()
    _run(installed, tmp_path, "-m", "quadmpc_codegen", "--out", "packaged")
    _run(installed, tmp_path, "-m", "quadmpc_codegen", "--out", "packaged", "--check")
    out = _run(installed, tmp_path, "-m", "quadmpc_tools.firmware.fwtool", "--help")
    assert "usage" in out.lower()
