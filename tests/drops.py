"""Generated drops the tests run over besides the packaged one (issue: codegen as a tool).

``sweep_instance(N, dt, cost)`` generates (once, under build/test-drops/) a drop of horizon N
and step dt with the packaged drop's two costs, binds it through ``quadmpc.load`` (the
binding is cached by content hash) and returns the instance. Needs CasADi (a test
dependency); the packaged (5, 0.08) comes from the wheel itself.
"""
from __future__ import annotations

import functools
import json
from pathlib import Path

import quadmpc

ROOT = Path(__file__).resolve().parent.parent
DROPS = ROOT / "build" / "test-drops"
#: (N, dt) the runtime is tested at: 12.5 Hz (the report) to 100 Hz
SWEEP = ((3, 0.1), (5, 0.08), (10, 0.04), (20, 0.02), (40, 0.01))
COSTS = ("report", "smooth")


def sweep_id(horizon: int, dt: float) -> str:
    return f"N{horizon}-dt{dt:g}"


@functools.lru_cache(maxsize=None)
def _drop_dir(horizon: int, dt: float) -> Path:
    from quadmpc_codegen import emit
    from quadmpc_codegen.spec import PACKAGED, DropSpec

    spec = DropSpec(name=f"sweep_n{horizon}", horizon=horizon, dt=dt, costs=PACKAGED.costs)
    out = DROPS / sweep_id(horizon, dt)
    meta = out / "model.json"
    if not meta.exists() or json.loads(meta.read_text()).get("options") != spec.options() \
            or emit.drift(out, spec):
        emit.generate(out, spec)
    return out


def sweep_instance(horizon: int, dt: float, cost: str) -> quadmpc.Instance:
    """The instance of that (N, dt) and packaged cost (the packaged drop itself at (5, 0.08))."""
    if (horizon, dt) == (5, 0.08):
        return quadmpc.packaged(cost)
    return quadmpc.load(_drop_dir(horizon, dt), cost)
