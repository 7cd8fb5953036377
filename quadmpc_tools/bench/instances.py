"""The solver instances the benchmark compares, and everything it needs to know about them.

The benchmark labels the packaged drop's four (cost, precision) instances with short tags
(the keys of bench.json and the rows of bench.md):

    tag   instance            C functions          cost
    f64   qmpc_report_f64     qmpc_report_f64_*    the report's: sum (target - p)^2
    f32   qmpc_report_f32     qmpc_report_f32_*    the same (float32 adds its regularisation)
    s64   qmpc_smooth_f64     qmpc_smooth_f64_*    plus the flight jerk weight
    s32   qmpc_smooth_f32     qmpc_smooth_f32_*    the same, float32: what flies

Horizon, control period, weights and iteration cap are read from ``quadmpc.packaged``
(never copied). The C harnesses (firmware/bench/) name the instances as the drop does
(``report_f64`` ...); ``c_name`` gives that name.
"""
from __future__ import annotations

from quadmpc import Instance, packaged

#: the four instances, in harness order
INSTANCES = ("f64", "f32", "s64", "s32")
#: flight-step instances (the smooth cost is what flies)
FLIGHT_INSTANCES = ("s32", "s64")
#: (precision, cost) of each tag
PRECISION_COST = {"f64": ("float64", "report"), "f32": ("float32", "report"),
                  "s64": ("float64", "smooth"), "s32": ("float32", "smooth")}
LABEL = {"f64": "float64, report's cost", "f32": "float32, report's cost",
         "s64": "float64, smooth cost", "s32": "float32, smooth cost (flies)"}
#: the precision of the recorded flights (what flies)
FLIGHT_PRECISION = "float32"
FLIGHT_COST = "smooth"


def precision(tag: str) -> str:
    return PRECISION_COST[tag][0]


def cost(tag: str) -> str:
    return PRECISION_COST[tag][1]


def instance(tag: str) -> Instance:
    """The packaged drop's Instance of this tag's cost."""
    return packaged(cost(tag))


def c_name(tag: str) -> str:
    """The instance's name in the drop without the drop prefix, e.g. ``smooth_f32``: what the
    C harnesses' ``--instances`` take."""
    inst = instance(tag)
    return inst.prefix(precision(tag))[len(inst.drop.name) + 1:-1]


def c_function(tag: str, name: str) -> str:
    """Full C name of one of the instance's functions, e.g. ``qmpc_report_f64_axis_solve``."""
    return instance(tag).prefix(precision(tag)) + name


def max_iter(tag: str) -> int:
    return instance(tag).max_iter


def jerk_weight(tag: str) -> float:
    """The jerk weight this instance solves with (the 1e-9 floor for f64/f32, the flight jerk
    weight for s64/s32)."""
    return float(instance(tag).weights_of(precision(tag))["jerk"])


def horizon() -> int:
    """The prediction horizon N, shared by every instance the benchmark compares."""
    values = {instance(t).horizon for t in INSTANCES}
    if len(values) != 1:
        raise RuntimeError(f"the benchmark needs one horizon for every instance, got {values}")
    return values.pop()


def dt() -> float:
    """The control period and prediction step, s, shared by every instance."""
    values = {instance(t).dt for t in INSTANCES}
    if len(values) != 1:
        raise RuntimeError(f"the benchmark needs one dt for every instance, got {values}")
    return values.pop()


def check_reference_cost() -> None:
    """The reference solvers (quadmpc_tools/reference.py) solve sum w_p (target - p)^2 + w_j sum j^2 with
    w_p = 1: refuse instances whose cost has another shape instead of comparing wrongly."""
    for tag in INSTANCES:
        w = instance(tag).weights_of(precision(tag))
        if w["position"] != 1.0 or w["velocity"] != 0.0 or w["acceleration"] != 0.0:
            raise RuntimeError(f"instance {c_name(tag)}: the benchmark's references model the "
                               f"cost sum (target - p)^2 + w_j sum j^2, got weights {dict(w)}")


def drop_info() -> dict:
    """Name, generator version and content hash of the packaged drop (the Python side)."""
    inst = packaged(FLIGHT_COST)
    ffi, lib = inst.ffi, inst.lib
    name = inst.drop.name
    return {"name": name,
            "content_hash": ffi.string(getattr(lib, f"{name}_content_hash")).decode(),
            "version": ffi.string(getattr(lib, f"{name}_version_string")).decode(),
            "instances": {t: f"{name}_{c_name(t)}" for t in INSTANCES},
            "horizon": horizon(), "dt": dt()}
