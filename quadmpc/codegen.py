"""Generate a drop for your horizon, step and weights, and bind it: the runtime's face of the
code generator (which lives in quadmpc_codegen and needs CasADi: ``pip install
'quadmpc[codegen]'``).

    inst = quadmpc.codegen.generate("build/mympc", name="mympc", horizon=10, dt=0.04,
                                    weights={"position": 1, "jerk": 1e-4})
    quadmpc.AxisMPC("float32", instance=inst); quadmpc.Controller(..., instance=inst)
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

from .arguments import ArgumentError, integer, mapping, real
from .instance import Instance, load

INSTALL_HINT = "pip install 'quadmpc[codegen]'"


def _codegen():
    try:
        import casadi  # noqa: F401
    except ImportError:
        raise RuntimeError(f"generating a drop needs CasADi: {INSTALL_HINT}") from None
    from quadmpc_codegen import emit, spec
    return emit, spec


def spec_of(name: str, horizon: int, dt: float, weights: Mapping[str, float] | None = None,
            max_iter: int | None = None, jerk_floor: float | None = None):
    """The validated DropSpec (ValueError naming the bad option); needs no CasADi.
    max_iter None: 20 per prediction step (at least 100); jerk_floor None: 1e-9."""
    from quadmpc_codegen.spec import JERK_FLOOR, MAX_HORIZON, DropSpec, Weights

    # the argument layer's rules first (numpy scalars accepted; bool, text, complex and
    # huge ints refused), then the spec's own ranges
    horizon = integer("horizon", horizon, low=1, high=MAX_HORIZON)
    dt = real("dt", dt)
    if max_iter is not None:
        max_iter = integer("max_iter", max_iter, low=1, high=100_000)
    if jerk_floor is not None:
        jerk_floor = real("jerk_floor", jerk_floor)
    w = dict(mapping("weights", {} if weights is None else weights))
    allowed = set(Weights().as_dict())
    unknown = sorted(str(k) for k in w if k not in allowed)
    if unknown:
        raise ArgumentError("weights", f"keys among {sorted(allowed)}",
                            f"unknown weight(s) {unknown}; allowed: {sorted(allowed)}")
    w = {key: real("weights", value, label=f"weight {key}") for key, value in w.items()}
    try:
        return DropSpec(name=name, horizon=horizon, dt=dt, costs={name: Weights(**w)},
                        max_iter=max_iter,
                        jerk_floor=JERK_FLOOR if jerk_floor is None else jerk_floor)
    except ValueError as exc:
        text = str(exc)
        argument = next((a for a in ("name", "horizon", "dt", "max_iter", "jerk_floor")
                         if text.startswith(a + " ")), "weights")
        raise ArgumentError(argument, "what a drop spec accepts (docs/codegen.md)",
                            text) from None


def generate(out_dir, name: str, horizon: int, dt: float,
             weights: Mapping[str, float] | None = None, max_iter: int | None = None,
             jerk_floor: float | None = None, bind: bool = True) -> Instance | dict:
    """Write the drop ``name`` (float32 and float64 of one cost) into ``out_dir``, build its
    Python binding (cached by content hash) and return its Instance (``bind=False``: only
    write, return the model metadata)."""
    spec = spec_of(name, horizon, dt, weights, max_iter, jerk_floor)
    emit, _ = _codegen()
    meta = emit.generate(Path(out_dir), spec)
    return load(out_dir) if bind else meta


__all__ = ["INSTALL_HINT", "generate", "spec_of"]
