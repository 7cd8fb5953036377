"""Solver instances: one cost of a drop, in float32 and float64, bound to Python.

``packaged(cost)`` is the drop committed in generated/ and compiled at install time
(``quadmpc._native``). ``load(DIR)`` binds a drop written by ``quadmpc codegen``: its cffi
extension is compiled once into a cache keyed by the drop's content hash and reused.
Everything an instance reports (horizon, dt, weights, cap) is read from its binding.
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import shutil
import tempfile
import threading
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from ._argbase import DROP_FILE_LIMIT, ArgumentError, read_text

PRECISION_TAGS = {"float64": "f64", "float32": "f32"}
_LOCK = threading.Lock()
_LOADED: dict[str, "Drop"] = {}


class Drop:
    """A bound drop: its extension module and model metadata."""

    def __init__(self, name: str, meta: dict, ffi, lib, path: Path | None) -> None:
        self.name, self.meta, self.ffi, self.lib, self.path = name, meta, ffi, lib, path
        self.costs = tuple(meta["options"]["costs"])
        self.single_cost = len(self.costs) == 1

    def instance(self, cost: str | None = None) -> "Instance":
        if cost is None:
            if not self.single_cost:
                raise ArgumentError("cost", f"one of {list(self.costs)}",
                                    f"drop {self.name!r} holds the costs {list(self.costs)}: "
                                    "choose one with cost=")
            cost = self.costs[0]
        if not isinstance(cost, str) or cost not in self.costs:
            raise ArgumentError("cost", f"one of {list(self.costs)}",
                                f"cost must be one of {list(self.costs)} for drop "
                                f"{self.name!r}, got {cost!r:.60}")
        return Instance(self, cost)


class Instance:
    """One cost of a drop, in both precisions.

    ``name``, ``horizon``, ``dt`` (s, the control period the closed loop must run at),
    ``weights`` (the cost as generated; float32 adds its regularisation, see
    ``weights_of``), ``max_iter``."""

    def __init__(self, drop: Drop, cost: str) -> None:
        self.drop, self.cost = drop, cost
        self.ffi, self.lib = drop.ffi, drop.lib
        label = "" if drop.single_cost else f"_{cost}"
        self.name = f"{drop.name}{label}"
        probe = self.prefix("float64")
        self.horizon = int(getattr(self.lib, f"{probe}horizon"))
        self.dt = float(getattr(self.lib, f"{probe}dt"))
        self.max_iter = int(getattr(self.lib, f"{probe}max_iter"))
        self.weights: Mapping[str, float] = MappingProxyType(
            dict(drop.meta["options"]["costs"][cost]))

    def prefix(self, precision: str) -> str:
        """C prefix of this instance's functions, e.g. ``qmpc_smooth_f32_``."""
        return f"{self.name}_{tag(precision)}_"

    def types(self, precision: str) -> str:
        """C prefix of the precision's types, e.g. ``qmpc_f32_``."""
        return f"{self.drop.name}_{tag(precision)}_"

    def fn(self, precision: str, name: str):
        return getattr(self.lib, self.prefix(precision) + name)

    def weights_of(self, precision: str) -> Mapping[str, float]:
        w = getattr(self.lib, self.prefix(precision) + "weights")
        return MappingProxyType({"position": float(w[0]), "velocity": float(w[1]),
                                 "acceleration": float(w[2]), "jerk": float(w[3])})

    def __repr__(self) -> str:
        return (f"Instance({self.name!r}, horizon={self.horizon}, dt={self.dt:g}, "
                f"weights={dict(self.weights)})")

    def __eq__(self, other) -> bool:
        return isinstance(other, Instance) and other.drop is self.drop and other.cost == self.cost

    def __hash__(self) -> int:
        return hash((id(self.drop), self.cost))


def tag(precision: str) -> str:
    try:
        return PRECISION_TAGS[precision]
    except (KeyError, TypeError):          # TypeError: an unhashable value
        raise ArgumentError("precision", f"one of {sorted(PRECISION_TAGS)}",
                            f"precision must be one of {sorted(PRECISION_TAGS)}, got "
                            f"{precision!r:.60}") from None


def _packaged_drop() -> Drop:
    with _LOCK:
        if "" not in _LOADED:
            from . import _native
            meta = json.loads(_native.ffi.string(_native.lib.qmpc_binding_model_json).decode())
            _LOADED[""] = Drop("qmpc", meta, _native.ffi, _native.lib, None)
        return _LOADED[""]


def packaged_drop_dir() -> Path:
    """The packaged drop's C (what the extension was built from): inside the wheel, or
    generated/ of a source checkout. Copy it into a firmware tree as it is."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "drop", here.parent / "generated"):
        if (candidate / "model.json").is_file():
            return candidate
    raise FileNotFoundError("the packaged drop's C files are missing from this installation")


def packaged(cost: str = "smooth") -> Instance:
    """The packaged drop's instance of ``cost`` ("report" or "smooth")."""
    return _packaged_drop().instance(cost)


def cache_dir() -> Path:
    base = os.environ.get("QUADMPC_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "quadmpc")
    return Path(base)


def _read_drop(path: Path) -> dict:
    meta_file = path / "model.json"
    if not meta_file.is_file():
        raise ValueError(f"{path}: not a quadmpc drop (no model.json); write one with "
                         "`quadmpc codegen --out DIR ...`")
    try:
        meta = json.loads(read_text(meta_file, DROP_FILE_LIMIT, "a drop's model.json"))
        meta["options"]["name"], meta["content_hash"], meta["options"]["costs"]
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{meta_file}: not a quadmpc model file ({exc})") from None
    return meta


def load(path, cost: str | None = None) -> Instance:
    """Bind the drop in directory ``path`` (written by ``quadmpc codegen``) and return its
    instance (``cost`` picks one when the drop holds several). The extension is compiled
    with the system C compiler the first time, then reused from the cache
    (``$QUADMPC_CACHE``, default ``~/.cache/quadmpc``)."""
    path = Path(path).resolve()
    meta = _read_drop(path)
    digest = meta["content_hash"]
    packaged_drop = _packaged_drop()
    if digest == packaged_drop.meta["content_hash"]:
        return packaged_drop.instance(cost)
    with _LOCK:
        drop = _LOADED.get(digest)
        if drop is None:
            drop = _bind(path, meta)
            _LOADED[digest] = drop
    return drop.instance(cost)


def _bind(path: Path, meta: dict) -> Drop:
    from ._binding import make_builder

    name = meta["options"]["name"]
    digest = meta["content_hash"]
    module = f"_quadmpc_{name}_{digest[:16]}"
    target = cache_dir() / module
    so = next(iter(target.glob(f"{module}*.so")), None) if target.is_dir() else None
    if so is None:
        _check_hash(path, meta)
        target.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=module + ".", dir=target.parent))
        try:
            built = Path(make_builder(path, module).compile(tmpdir=str(work)))
        except Exception as exc:   # cffi raises VerificationError, distutils CompileError
            shutil.rmtree(work, ignore_errors=True)
            raise RuntimeError(f"{path}: building the drop's Python binding failed (a C "
                               f"compiler and the Python headers are needed): {exc}") from exc
        final = work / built.name
        try:
            os.replace(work, target)          # atomic: concurrent loaders agree on one build
        except OSError:
            shutil.rmtree(work, ignore_errors=True)
        so = target / final.name if (target / final.name).exists() else \
            next(target.glob(f"{module}*.so"))
    loader = importlib.machinery.ExtensionFileLoader(module, str(so))
    spec = importlib.util.spec_from_file_location(module, str(so), loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    got = mod.ffi.string(getattr(mod.lib, f"{name}_content_hash")).decode()
    if got != digest:
        raise ValueError(f"{path}: the bound library's hash {got[:12]} differs from model.json's "
                         f"{digest[:12]}")
    return Drop(name, meta, mod.ffi, mod.lib, path)


def _check_hash(path: Path, meta: dict) -> None:
    """The drop's files hash to what model.json says (an edited drop is refused: rebuild it
    with ``quadmpc codegen``)."""
    name = meta["options"]["name"]
    skip = {f"include/{name}_version.h", "model.json"}
    files = {}
    for p in sorted(path.rglob("*")):
        rel = p.relative_to(path).as_posix()
        if p.is_file() and rel.split("/")[0] in ("include", "src", "cmake") or rel in (
                "qmpc.mk", "CMakeLists.txt"):
            if rel not in skip and p.is_file():
                files[rel] = read_text(p, DROP_FILE_LIMIT, "a drop's source file")
    h = hashlib.sha256()
    for rel in sorted(files):
        h.update(rel.encode() + b"\0" + files[rel].encode() + b"\0")
    if h.hexdigest() != meta["content_hash"]:
        raise ValueError(f"{path}: the drop's files do not match its model.json (edited by "
                         "hand, or copied incompletely); regenerate it with `quadmpc codegen`")
