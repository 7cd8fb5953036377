"""A `csrc/` edit regenerates the drop without CasADi: `python -m codegen` reuses the drop's own
model-derived files (CasADi maps, solver data, flight defaults) when their maps hash
(model.json `maps_hash`) is the spec's, and says in one line that new maps need CasADi when it
is not (docs/codegen.md §6).

Each case runs the generator of a temporary copy of the checkout (codegen/, csrc/, generated/)
in a fresh interpreter whose imports of casadi and mpmath fail.
"""
from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EDITED = "csrc/src/qmpc_p_path.c"
#: the files of the drop written from the edited source, one per precision
EDITED_OUT = ("generated/src/qmpc_f32_path.c", "generated/src/qmpc_f64_path.c")
COMMENT = "/* an edit of the hand-written library, tried without CasADi */\n"

# Blocks casadi and mpmath, optionally changes the packaged horizon (argv[1], 0: unchanged),
# runs the generator's main on argv[2:] and checks neither module was loaded.
WITHOUT_CASADI = r"""
import dataclasses, sys
BLOCKED = ("casadi", "mpmath")
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None
sys.meta_path.insert(0, Block())
import codegen.spec
if int(sys.argv[1]):
    codegen.spec.PACKAGED = dataclasses.replace(codegen.spec.PACKAGED, horizon=int(sys.argv[1]))
from codegen.__main__ import main
rc = main(sys.argv[2:])
assert not [m for m in sys.modules if m.split(".")[0] in BLOCKED], "casadi or mpmath loaded"
sys.exit(rc)
"""


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """A copy of the generator, the C library and the packaged drop."""
    for sub in ("codegen", "csrc", "generated"):
        shutil.copytree(ROOT / sub, tmp_path / sub, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def run_without_casadi(tree: Path, *args: str, horizon: int = 0):
    return subprocess.run([sys.executable, "-c", WITHOUT_CASADI, str(horizon), *args],
                          cwd=tree, capture_output=True, text=True, timeout=300)


def digest(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def model_derived(folder: Path) -> dict[str, str]:
    pattern = re.compile(r"_(maps\.c|axis_data\.h|flight_defaults\.h)$")
    return {k: v for k, v in digest(folder).items() if pattern.search(k)}


def test_the_pin_is_pyprojects():
    """The maps hash names the CasADi release pyproject.toml installs."""
    from quadmpc_codegen.maps import CASADI_PIN

    pins = re.findall(r'"casadi==([^"]+)"', (ROOT / "pyproject.toml").read_text())
    assert pins and set(pins) == {CASADI_PIN}, pins


def test_committed_drop_records_its_maps_hash():
    from quadmpc_codegen.maps import maps_hash
    from quadmpc_codegen.spec import PACKAGED

    meta = json.loads((ROOT / "generated" / "model.json").read_text())
    assert meta["maps_hash"] == maps_hash(PACKAGED)
    # and every maps file's first line, so the hash is part of the drop's content hash
    for inst in PACKAGED.instances():
        first = (ROOT / "generated" / "src" / f"{inst.prefix}maps.c").read_text().split("\n")[0]
        assert f"maps hash {meta['maps_hash']}" in first, first


def test_csrc_edit_regenerates_without_casadi(tree: Path):
    maps_before = model_derived(tree / "generated")
    meta_before = json.loads((tree / "generated" / "model.json").read_text())
    with open(tree / EDITED, "a") as f:
        f.write(COMMENT)
    proc = run_without_casadi(tree, "--out", "generated")
    assert proc.returncode == 0, proc.stderr
    assert "maps reused" in proc.stdout, proc.stdout
    for rel in EDITED_OUT:
        assert (tree / rel).read_text().endswith(COMMENT), rel
    assert model_derived(tree / "generated") == maps_before   # the maps, byte for byte
    meta = json.loads((tree / "generated" / "model.json").read_text())
    assert meta["content_hash"] != meta_before["content_hash"]
    assert meta["instances"] == meta_before["instances"]
    assert meta["maps_hash"] == meta_before["maps_hash"]
    version = (tree / "generated" / "include" / "qmpc_version.h").read_text()
    assert meta["content_hash"] in version
    # and the drop is exactly what the generator writes with CasADi (new maps, drift check)
    pytest.importorskip("casadi")
    check = subprocess.run([sys.executable, "-m", "codegen", "--out", "generated", "--check"],
                           cwd=tree, capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, check.stderr


def test_changed_horizon_needs_casadi(tree: Path):
    before = digest(tree / "generated")
    proc = run_without_casadi(tree, "--out", "generated", horizon=6)
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ") and "new maps need CasADi" in lines[0], lines[0]
    assert "other model inputs" in lines[0] and "pip install" in lines[0], lines[0]
    assert digest(tree / "generated") == before           # nothing written


def test_hand_edited_maps_are_not_reused(tree: Path):
    maps_file = tree / "generated" / "src" / "qmpc_smooth_f32_maps.c"
    maps_file.write_text(maps_file.read_text() + "/* edited */\n")
    proc = run_without_casadi(tree, "--out", "generated")
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    assert "content hash" in proc.stderr and "new maps need CasADi" in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_check_without_casadi_says_so(tree: Path):
    """The drift check always derives new maps, so without CasADi it fails in one line."""
    proc = run_without_casadi(tree, "--out", "generated", "--check")
    assert proc.returncode == 1, (proc.stdout, proc.stderr)
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "new maps need CasADi" in proc.stderr, proc.stderr
