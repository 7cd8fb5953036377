"""The files of each instance that the CasADi model determines, and their hash.

Per instance ``i`` of a drop: ``src/i_maps.c`` (the parameter -> QP maps CasADi writes),
``src/i_axis_data.h`` (the solver's constant tables, from the model's reformulation),
``src/i_flight_defaults.h`` (the leads designed on the model's unconstrained gain) and the
instance's entry of model.json. Together they are a function of the *maps hash*
(``maps_hash``): the drop spec (name, horizon, dt, every cost's weights, the cap, the jerk
floor, the precisions), the text of the generator modules that compute them (MAP_SOURCES) and
the CasADi pin. model.json records it as ``maps_hash``, and so does the first line of every
``_maps.c`` (so it is part of the drop's content hash, and a binding cached by that hash
always carries the model.json of its maps), so a drop that already holds the maps
of a spec can lend them to the next generation of that spec (``emit.committed_maps``): a
``csrc/`` edit regenerates the drop with neither CasADi nor mpmath installed.

CasADi and the model (codegen/model.py, which needs CasADi and mpmath) are imported only here,
in ``engine()``, when new maps are written.
"""
from __future__ import annotations

import hashlib
import json
import tempfile
from pathlib import Path

from . import ctext
from .loop_model import designed_leads
from .spec import N_PARAM, DropSpec, FlightDefaults, InstanceSpec, stack_estimate

#: the CasADi release whose output is committed byte-for-byte (pyproject.toml pins the same;
#: tests/test_codegen_reuse.py checks that)
CASADI_PIN = "3.8.2"
#: the generator modules whose text decides the model-derived files (codegen/): the model,
#: its exact linear algebra, the loop design, the C text and the spec, the version in the
#: banners, and this module
MAP_SOURCES = ("maps.py", "model.py", "exact.py", "loop_model.py", "ctext.py", "spec.py",
               "version.py")
#: the model-derived files of an instance (prefix p)
MAP_FILES = ("src/{p}maps.c", "src/{p}axis_data.h", "src/{p}flight_defaults.h")
INSTALL_HINT = f"pip install 'quadmpc[codegen]' (casadi=={CASADI_PIN}, mpmath)"

# CasADi's generic signature leaves work arguments unused, and its helper functions have no
# header (our own maps header declares the four the solver calls)
UNUSED_PRAGMA = ("#if defined(__GNUC__)\n#pragma GCC diagnostic ignored \"-Wunused-parameter\"\n"
                 "#pragma GCC diagnostic ignored \"-Wmissing-prototypes\"\n#endif\n")

#: Conditioning of the d -> jerk map (cond R) above which a precision's rounding errors no
#: longer leave a usable plan: float32 resolves ~7 digits; the packaged float32 instances
#: have cond R of 200-600 at N = 3..40 (docs/codegen.md).
MAX_CONDITION = {"float": 1e4, "double": 1e10}


class NeedsCasadi(RuntimeError):
    """New maps are to be written and CasADi (or mpmath) cannot be imported."""


def maps_hash(spec: DropSpec) -> str:
    """sha256 of everything the model-derived files of ``spec``'s instances depend on."""
    here = Path(__file__).resolve().parent
    ident = {"options": spec.options(), "casadi": CASADI_PIN,
             "instances": [[i.name, i.real, i.weights.as_dict()] for i in spec.instances()]}
    h = hashlib.sha256(json.dumps(ident, sort_keys=True).encode() + b"\0")
    for name in MAP_SOURCES:
        h.update(name.encode() + b"\0" + (here / name).read_bytes() + b"\0")
    return h.hexdigest()


class Engine:
    """CasADi and the model, imported (NeedsCasadi when either cannot be)."""

    def __init__(self) -> None:
        try:
            import casadi

            from .model import AxisModel
        except ImportError as exc:
            raise NeedsCasadi(f"new maps need CasADi and mpmath ({exc.name or exc} cannot be "
                              f"imported): {INSTALL_HINT}") from None
        self.ca = casadi
        self.AxisModel = AxisModel
        self.casadi_version = casadi.__version__


def check_usable(inst: InstanceSpec, meta: dict) -> None:
    cond = meta["condition_d_map"]
    if not cond <= MAX_CONDITION[inst.real]:
        raise ValueError(f"instance {inst.name}: the cost's d -> jerk map has condition "
                         f"{cond:.3g}, beyond {MAX_CONDITION[inst.real]:g} for {inst.real}: "
                         "its solutions would be rounding noise; raise the jerk weight or "
                         "lower the velocity/acceleration weights")


def _casadi_maps(engine: Engine, model, inst: InstanceSpec, digest: str) -> tuple[str, int]:
    """The text CasADi writes for the parameter -> QP maps (``digest``: the maps hash, named
    in its first line); the largest work-array size."""
    ca = engine.ca
    name = f"{inst.prefix}maps"
    functions = model.casadi_functions(inst.prefix)
    cg = ca.CodeGenerator(name, {"casadi_real": inst.real, "casadi_int": "int",
                                 "with_header": False, "with_export": False, "verbose": False})
    for f in functions:
        cg.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + "/")
        text = (Path(tmp) / (name + ".c")).read_text()
    head = (f"/* Generated by CasADi {ca.__version__} from codegen/model.py "
            f"(AxisModel.casadi_functions) for instance {inst.name}, maps hash {digest}. "
            "Do not edit. */\n")
    return head + UNUSED_PRAGMA + text, max(int(f.sz_w()) for f in functions)


def instance_files(engine: Engine, spec: DropSpec, inst: InstanceSpec,
                   digest: str) -> tuple[dict, dict]:
    """The model-derived files of one instance (relative path -> text) and its model.json
    entry; ``digest``: maps_hash(spec)."""
    d = spec.name
    model = engine.AxisModel(horizon=spec.horizon, dt=spec.dt, weights=inst.weights)
    files = {}
    files[f"src/{inst.prefix}maps.c"], sz_w = _casadi_maps(engine, model, inst, digest)
    files[f"src/{inst.prefix}axis_data.h"] = (
        ctext.banner("codegen/model.py + codegen/ctext.py data_header") +
        ctext.rename(ctext.data_header(model, inst.real, spec.max_iter, sz_w, N_PARAM), d,
                     inst.precision, inst))
    flight = FlightDefaults().for_dt(spec.dt)
    leads = designed_leads(model.unconstrained_gain(), spec.dt, flight)
    files[f"src/{inst.prefix}flight_defaults.h"] = (
        ctext.banner("codegen/loop_model.py + codegen/ctext.py flight_defaults_header") +
        ctext.rename(ctext.flight_defaults_header(flight, leads), d, inst.precision, inst))
    meta = dict(
        model.metadata(), real=inst.real, precision=inst.precision, cost=inst.cost,
        prefix=inst.prefix, flight_defaults=dict(flight.__dict__, **leads),
        stack_bytes_estimate=stack_estimate(spec.horizon, 4 if inst.real == "float" else 8),
        solver=ctext.solver_choices(model, inst.real),
        resolvable_range_per_j_max=ctext.resolvable_range(model, inst.real))
    return files, meta


__all__ = ["CASADI_PIN", "MAP_FILES", "MAP_SOURCES", "Engine", "NeedsCasadi", "check_usable",
           "instance_files", "maps_hash"]
