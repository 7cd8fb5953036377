"""Generated drops the tests run over besides the packaged one (codegen as a tool).

``sweep_instance(N, dt, cost)`` generates (once, under build/test-drops/) a drop of horizon N
and step dt with the packaged drop's two costs, binds it through ``quadmpc.load`` (the
binding is cached by content hash) and returns the instance. Needs CasADi (a test
dependency); the packaged (5, 0.08) comes from the wheel itself.

build/test-drops/ is shared by every pytest-xdist worker (and kept between runs): each drop is
written and first bound under a file lock, so a second worker waits for the first and then
finds the drop and its compiled binding ready instead of rewriting files the first one is
compiling.
"""
from __future__ import annotations

import functools
from pathlib import Path

from filelock import FileLock

import quadmpc

ROOT = Path(__file__).resolve().parent.parent
DROPS = ROOT / "build" / "test-drops"
#: (N, dt) the runtime is tested at: 12.5 Hz (the report) to 100 Hz
SWEEP = ((3, 0.1), (5, 0.08), (10, 0.04), (20, 0.02), (40, 0.01))
COSTS = ("report", "smooth")


def sweep_id(horizon: int, dt: float) -> str:
    return f"N{horizon}-dt{dt:g}"


def generated(spec, name: str) -> Path:
    """build/test-drops/<name>: the drop of ``spec``, (re)written when it is not exactly the
    generator's output, and bound once (its binding compiled into the cache)."""
    from quadmpc_codegen import emit

    out = DROPS / name
    DROPS.mkdir(parents=True, exist_ok=True)
    with FileLock(str(DROPS / f"{name}.lock")):
        files, _ = emit.render(spec)      # rendered once, for the check and the write
        if emit.drift(out, spec, files):
            emit.write(out, files)
        # bound under the lock too: the C compile of the binding happens in one worker
        quadmpc.load(out, next(iter(spec.costs)))
    return out


@functools.lru_cache(maxsize=None)
def _drop_dir(horizon: int, dt: float) -> Path:
    from quadmpc_codegen.spec import PACKAGED, DropSpec

    spec = DropSpec(name=f"sweep_n{horizon}", horizon=horizon, dt=dt, costs=PACKAGED.costs)
    return generated(spec, sweep_id(horizon, dt))


def sweep_instance(horizon: int, dt: float, cost: str) -> quadmpc.Instance:
    """The instance of that (N, dt) and packaged cost (the packaged drop itself at (5, 0.08))."""
    if (horizon, dt) == (5, 0.08):
        return quadmpc.packaged(cost)
    return quadmpc.load(_drop_dir(horizon, dt), cost)
