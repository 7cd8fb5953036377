import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
for p in (ROOT, ROOT / "tests"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))


def shared_tmp(tmp_path_factory, name: str) -> Path:
    """A folder of this test run that every pytest-xdist worker sees (the run's base temp
    folder, the parent of the workers' own), for things built once per run; serially, a
    folder of the base temp. Build into it under ``FileLock(str(folder) + ".lock")``."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):      # base is the worker's popen-gwN/
        base = base.parent
    folder = base / name
    folder.mkdir(exist_ok=True)
    return folder


@pytest.fixture(scope="session")
def wheel(tmp_path_factory) -> Path:
    """The project's wheel, built once per run as a user would (`pip wheel .`, build
    isolation: setuptools and cffi from the package index). Built from the checkout, so two
    builds at once would share its build/ folder: one build, under a lock, for all workers."""
    import subprocess

    from filelock import FileLock

    out = shared_tmp(tmp_path_factory, "wheel")
    with FileLock(str(out) + ".lock"):
        found = sorted(out.glob("quadmpc-*.whl"))
        if not found:
            proc = subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps",
                                   "-q", "-w", str(out)], capture_output=True, text=True,
                                  timeout=900)
            if proc.returncode != 0 and "No matching distribution" in proc.stderr:
                pytest.skip("the build requirements cannot be fetched (no package index)")
            assert proc.returncode == 0, proc.stderr[-3000:]
            found = sorted(out.glob("quadmpc-*.whl"))
    (whl,) = found
    return whl



def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``--dist loadgroup``, pyproject.toml) the tests of a module that use
    one of the expensive fixtures it names in ``BUILT_ONCE`` (a firmware build, a venv, 10,000
    reference solves: module- or session-scoped) run on one worker, so that fixture is built
    once per run instead of once per worker; the module's other tests, and every other test,
    are distributed one by one."""
    for item in items:
        shared = getattr(item.module, "BUILT_ONCE", ())
        if shared and set(shared) & set(item.fixturenames):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
