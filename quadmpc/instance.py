"""Solver instances: one cost of a drop, in float32 and float64, bound to Python.

``packaged(cost)`` is the drop committed in generated/ and compiled at install time
(``quadmpc._native``). ``load(DIR)`` binds a drop written by ``quadmpc codegen``: its cffi
extension is compiled once into a cache keyed by the drop's content hash and reused.

Every ``load`` checks the drop (cache hit or not, docs/reliability.md): model.json's fields
by their types; the sources against the content hash; model.json against the library built
from those sources (name, costs, weights as solved, horizon, dt, cap, resolvable range) and
against the copy of model.json the binding was built with. A drop that fails is refused with
``DropError`` naming the file and the field. A cache entry is the extension and a manifest
of its SHA-256, nothing else: anything else (a truncated extension, a leftover file) is
discarded and rebuilt.
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import math
import os
import re
import shutil
import sys
import tempfile
import threading
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from ._argbase import DROP_FILE_LIMIT, ArgumentError, read_bounded, read_text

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


class DropError(ArgumentError):
    """A drop directory whose content is refused: ``.argument`` is ``"path"``, the message
    (one line) names the file and the field."""

    def __init__(self, rule: str, message: str) -> None:
        super().__init__("path", rule, message)

    def __reduce__(self):
        return (type(self), (self.rule, str(self)))


_HASH_RE = re.compile(r"[0-9a-f]{64}")
_NAME_RE = re.compile(r"[a-z][a-z0-9_]{0,23}")
WEIGHT_KEYS = ("position", "velocity", "acceleration", "jerk")
#: the largest compiled binding read back to check its digest
SO_LIMIT = 256 * 2**20
MANIFEST = "entry.json"


def _field(meta_file: Path, where: str, value, ok: bool, rule: str):
    if not ok:
        raise DropError(rule, f"{meta_file}: field {where} must be {rule}, got "
                              f"{json.dumps(value)[:60] if _jsonable(value) else repr(value)[:60]}")
    return value


def _jsonable(value) -> bool:
    try:
        json.dumps(value, allow_nan=True)
    except (TypeError, ValueError):
        return False
    return True


def _is_real(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _read_drop(path: Path) -> dict:
    """model.json of the drop in ``path``, every field the runtime reads checked by its type
    (DropError naming model.json and the field)."""
    meta_file = path / "model.json"
    if not path.is_dir():
        raise DropError("a drop directory", f"{path}: not a directory (a drop is the "
                                            "directory `quadmpc codegen --out DIR` writes)")
    if not meta_file.is_file():
        raise DropError("a drop directory", f"{path}: not a quadmpc drop (no model.json); "
                        "write one with `quadmpc codegen --out DIR ...`")
    try:
        meta = json.loads(read_text(meta_file, DROP_FILE_LIMIT, "a drop's model.json"))
    except ArgumentError as exc:
        raise DropError(exc.rule, str(exc)) from None
    except (ValueError, RecursionError) as exc:
        raise DropError("JSON", f"{meta_file}: not a quadmpc model file (not JSON: "
                        f"{' '.join(str(exc).split())[:80]})") from None
    f = lambda where, value, ok, rule: _field(meta_file, where, value, ok, rule)  # noqa: E731
    f("(the top level)", meta, isinstance(meta, dict), "an object")
    f("content_hash", meta.get("content_hash"),
      isinstance(meta.get("content_hash"), str) and bool(_HASH_RE.fullmatch(meta["content_hash"])),
      "a SHA-256 in 64 lower-case hex digits")
    opts = f("options", meta.get("options"), isinstance(meta.get("options"), dict), "an object")
    f("options.name", opts.get("name"),
      isinstance(opts.get("name"), str) and bool(_NAME_RE.fullmatch(opts["name"])),
      "a drop name (a lower-case C identifier of at most 24 characters)")
    f("options.horizon", opts.get("horizon"), _is_int(opts.get("horizon")), "an integer")
    f("options.max_iter", opts.get("max_iter"), _is_int(opts.get("max_iter")), "an integer")
    f("options.dt", opts.get("dt"), _is_real(opts.get("dt")), "a finite number")
    f("options.jerk_floor", opts.get("jerk_floor"), _is_real(opts.get("jerk_floor")),
      "a finite number")
    costs = f("options.costs", opts.get("costs"),
              isinstance(opts.get("costs"), dict) and len(opts["costs"]) > 0,
              "an object of cost name -> weights")
    for label, w in costs.items():
        f(f"options.costs.{label}", w,
          isinstance(w, dict) and sorted(w) == sorted(WEIGHT_KEYS)
          and all(_is_real(v) for v in w.values()),
          f"an object of the finite weights {list(WEIGHT_KEYS)}")
    f("instances", meta.get("instances"), isinstance(meta.get("instances"), dict), "an object")
    return meta


def _content_hash(path: Path, meta: dict) -> str:
    """The drop's files hashed as the generator hashes them (every file of include/, src/,
    cmake/, qmpc.mk and CMakeLists.txt, but the version header and model.json)."""
    name = meta["options"]["name"]
    skip = {f"include/{name}_version.h", "model.json"}
    files = {}
    try:
        for p in sorted(path.rglob("*")):
            rel = p.relative_to(path).as_posix()
            if (rel.split("/")[0] in ("include", "src", "cmake") or rel in (
                    "qmpc.mk", "CMakeLists.txt")) and rel not in skip and p.is_file():
                files[rel] = read_text(p, DROP_FILE_LIMIT, "a drop's source file")
    except ArgumentError as exc:
        raise DropError(exc.rule, str(exc)) from None
    h = hashlib.sha256()
    for rel in sorted(files):
        h.update(rel.encode() + b"\0" + files[rel].encode() + b"\0")
    return h.hexdigest()


def _check_files(path: Path, meta: dict) -> None:
    """The drop's files hash to model.json's content_hash, and its version header says so
    (an edited drop is refused: regenerate it with ``quadmpc codegen``)."""
    digest = meta["content_hash"]
    if _content_hash(path, meta) != digest:
        raise DropError("files matching content_hash",
                        f"{path}: the drop's files do not match the content_hash of its "
                        "model.json (edited by hand, or copied incompletely); regenerate it "
                        "with `quadmpc codegen`")
    version = path / "include" / f"{meta['options']['name']}_version.h"
    try:
        text = read_text(version, DROP_FILE_LIMIT, "a drop's header", argument="path")
    except ArgumentError:
        text = ""
    if digest not in text:
        raise DropError("files matching content_hash",
                        f"{version}: does not carry the content_hash of model.json "
                        "(edited by hand, or copied incompletely); regenerate the drop with "
                        "`quadmpc codegen`")


def _instance_names(meta: dict) -> dict[str, str]:
    name, costs = meta["options"]["name"], meta["options"]["costs"]
    return {c: name if len(costs) == 1 else f"{name}_{c}" for c in costs}


def _check_meta(path: Path, meta: dict, drop: Drop) -> None:
    """model.json equals the copy the binding was built with, and every fact the runtime
    reads from it equals what the library compiled from the hashed sources holds (so a
    weight edited in model.json is refused, never reported)."""
    meta_file = path / "model.json"

    def refuse(where: str, detail: str):
        raise DropError("model.json matching the drop's sources",
                        f"{meta_file}: field {where} disagrees with the drop's sources "
                        f"({detail}; edited by hand?); regenerate the drop with "
                        "`quadmpc codegen`")

    opts, lib = meta["options"], drop.lib
    if opts["name"] != drop.name:
        refuse("options.name", f"the library is {drop.name!r}")
    floor = opts["jerk_floor"]
    for cost, inst in _instance_names(meta).items():
        w = opts["costs"][cost]
        solved = [w["position"], w["velocity"], w["acceleration"], max(w["jerk"], floor)]
        for tag in ("f64", "f32"):
            prefix = f"{inst}_{tag}_"
            try:
                got = (int(getattr(lib, prefix + "horizon")), float(getattr(lib, prefix + "dt")),
                       int(getattr(lib, prefix + "max_iter")),
                       [float(x) for x in getattr(lib, prefix + "weights")],
                       [float(x) for x in getattr(lib, prefix + "resolvable_range")])
            except AttributeError:
                refuse("options.costs", f"the library has no instance {prefix[:-1]}")
            if got[0] != opts["horizon"]:
                refuse("options.horizon", f"the library's is {got[0]}")
            if got[1] != opts["dt"]:
                refuse("options.dt", f"the library's is {got[1]!r}")
            if got[2] != opts["max_iter"]:
                refuse("options.max_iter", f"the library's is {got[2]}")
            if got[3] != [float(x) for x in solved]:
                refuse(f"options.costs.{cost} (or options.jerk_floor)",
                       f"the library solves with {dict(zip(WEIGHT_KEYS, got[3]))}")
            rng = meta["instances"].get(f"{inst}_{tag}", {})
            rng = rng.get("resolvable_range_per_j_max") if isinstance(rng, dict) else None
            want = [rng.get(k) for k in ("target", "position", "velocity", "acceleration")] \
                if isinstance(rng, dict) else None
            if want != got[4]:
                refuse(f"instances.{inst}_{tag}.resolvable_range_per_j_max",
                       f"the library's is {got[4]}")
    if meta != drop.meta:
        key = next(k for k in sorted(set(meta) | set(drop.meta), key=str)
                   if meta.get(k) != drop.meta.get(k))
        refuse(key, "it differs from the copy of model.json the binding was built with")


def load(path, cost: str | None = None) -> Instance:
    """Bind the drop in directory ``path`` (written by ``quadmpc codegen``) and return its
    instance (``cost`` picks one when the drop holds several). The extension is compiled
    with the system C compiler the first time, then reused from the cache
    (``$QUADMPC_CACHE``, default ``~/.cache/quadmpc``). The drop is checked on every call
    (the module docstring); ``DropError`` names the file and the field it refuses."""
    path = Path(path).resolve()
    meta = _read_drop(path)
    _check_files(path, meta)
    digest = meta["content_hash"]
    packaged_drop = _packaged_drop()
    if digest == packaged_drop.meta["content_hash"]:
        drop = packaged_drop
    else:
        with _LOCK:
            drop = _LOADED.get(digest)
            if drop is None:
                drop = _bind(path, meta)
                _LOADED[digest] = drop
    _check_meta(path, meta, drop)
    return drop.instance(cost)


def _one_line(exc: BaseException, limit: int = 400) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= limit else text[:limit] + " ..."


def _entry(target: Path) -> Path | None:
    """The extension of the cache entry ``target`` when the entry is whole: exactly the
    extension and its manifest, the extension's SHA-256 as the manifest says; else None."""
    try:
        names = set(os.listdir(target))
        manifest = json.loads(read_bounded(target / MANIFEST, 4096, "a cache manifest"))
        so = manifest["so"]
        if not (isinstance(so, str) and "/" not in so and names == {MANIFEST, so}):
            return None
        data = read_bounded(target / so, SO_LIMIT, "a compiled binding")
        if hashlib.sha256(data).hexdigest() != manifest["sha256"]:
            return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return target / so


def _discard(target: Path) -> None:
    """Move a broken cache entry out of the way (renamed first, so no loader sees it half
    removed), then remove it."""
    if not os.path.lexists(target):
        return
    trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.discard.", dir=target.parent))
    try:
        os.rename(target, trash / "entry")
    except FileNotFoundError:          # another loader discarded it first
        pass
    except OSError as exc:
        shutil.rmtree(trash, ignore_errors=True)
        raise RuntimeError(f"{target}: a broken binding cache entry cannot be removed "
                           f"({_one_line(exc)}); remove it or set QUADMPC_CACHE") from None
    shutil.rmtree(trash, ignore_errors=True)


def _build(path: Path, module: str, target: Path) -> Path:
    """Compile the drop's binding and move it into the cache entry ``target`` whole (the
    extension and its manifest, nothing else)."""
    from ._binding import make_builder

    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=f".{module}.build.", dir=target.parent))
    except OSError as exc:
        raise RuntimeError(f"{target.parent}: cannot write the binding cache "
                           f"({_one_line(exc)}); set QUADMPC_CACHE to a writable "
                           "directory") from None
    try:
        try:
            built = Path(make_builder(path, module).compile(tmpdir=str(work)))
        except Exception as exc:   # cffi raises VerificationError, distutils CompileError
            raise RuntimeError(f"{path}: building the drop's Python binding failed (a C "
                               f"compiler and the Python headers are needed): "
                               f"{_one_line(exc)}") from None
        entry = work / "entry"
        entry.mkdir()
        os.replace(built, entry / built.name)
        digest = hashlib.sha256(read_bounded(entry / built.name, SO_LIMIT)).hexdigest()
        (entry / MANIFEST).write_text(json.dumps({"so": built.name, "sha256": digest}))
        try:
            os.rename(entry, target)     # atomic: concurrent loaders agree on one build
        except OSError:
            pass                         # another loader's entry is there: used if whole
    finally:
        shutil.rmtree(work, ignore_errors=True)
    so = _entry(target)
    if so is None:
        raise RuntimeError(f"{target}: the binding cache entry is not whole after a build "
                           "(another process writing it?); remove it and load again")
    return so


def _import(module: str, so: Path):
    loader = importlib.machinery.ExtensionFileLoader(module, str(so))
    spec = importlib.util.spec_from_file_location(module, str(so), loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def _bind(path: Path, meta: dict) -> Drop:
    name = meta["options"]["name"]
    digest = meta["content_hash"]
    module = f"_quadmpc_{name}_{digest[:16]}"
    target = cache_dir() / f"{module}.{sys.implementation.cache_tag}"
    so = _entry(target)
    mod = None
    if so is not None:
        try:
            mod = _import(module, so)
        except (ImportError, OSError):
            mod = None                   # whole but not loadable here: rebuilt
    if mod is None:
        _discard(target)
        so = _build(path, module, target)
        try:
            mod = _import(module, so)
        except (ImportError, OSError) as exc:
            raise RuntimeError(f"{so}: the drop's compiled binding cannot be loaded "
                               f"({_one_line(exc)})") from None
    got = mod.ffi.string(getattr(mod.lib, f"{name}_content_hash")).decode()
    if got != digest:
        raise DropError("files matching content_hash",
                        f"{path}: the bound library's hash {got[:12]} differs from "
                        f"model.json's {digest[:12]}")
    built = json.loads(mod.ffi.string(getattr(mod.lib, f"{name}_binding_model_json")).decode())
    return Drop(name, built, mod.ffi, mod.lib, path)
