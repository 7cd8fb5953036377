"""Write a drop: the C library of csrc/ renamed per precision and instance, the model-derived
files of each instance (codegen/maps.py: the CasADi maps, the solver data, the flight
defaults), public/private headers, build files and model.json.

Layout of a drop DIR (name d, precisions p, instances i):

    include/  d.h (umbrella), d_status.h, d_version.h, i.h (one per instance),
              d_p_config.h (type, N, dt), d_p_{path,guidance,axis_types,flight_types}.h,
              i_axis.h, i_flight.h                                        (public)
    src/      every .c, d_p_math.h, d_p_geometry.h, d_p_flight_internal.h,
              i_axis_data.h, i_maps.h, i_flight_defaults.h                (private)
    qmpc.mk  CMakeLists.txt  model.json

Output is deterministic (byte-for-byte for the same spec and CasADi version), so CI can
regenerate and compare (``python -m quadmpc_codegen --check``). Importing this module needs
neither CasADi nor mpmath: ``render`` imports them (maps.Engine) only when it writes new maps,
and reuses a drop's own model-derived files when their maps hash is the spec's
(``committed_maps``).
"""
from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import ctext, maps
from .ctext import banner, rename
from .sources import csrc_root
from .spec import PARAM_NAMES, PRECISIONS, DropSpec, InstanceSpec
from .version import __version__

VERSION_HEADER = "include/{d}_version.h"
#: the drop's files outside include/, src/ and cmake/
TOP_FILES = ("qmpc.mk", "CMakeLists.txt", "model.json")


def copied_banner(rel: str, names: dict[str, str]) -> str:
    pairs = ", ".join(f"{k} -> {v}" for k, v in names.items() if k != v)
    return banner(f"copied from csrc/{rel} ({pairs})")


class Writer:
    """Collects a drop's files in memory, then writes them (deterministic order)."""

    def __init__(self, spec: DropSpec) -> None:
        self.spec = spec
        self.files: dict[str, str] = {}

    def add(self, rel: str, text: str) -> None:
        if rel in self.files:
            raise ValueError(f"two generated files would both be {rel}")
        self.files[rel] = text

    def template(self, rel_src: str, precision: str | None = None,
                 inst: InstanceSpec | None = None) -> None:
        """Copy csrc/<rel_src>, renaming placeholders in its name and text."""
        d = self.spec.name
        src = csrc_root() / rel_src
        out_rel = rename(rel_src, d, precision, inst)
        names = {"qmpc_": f"{d}_"}
        if precision:
            names["qmpc_p_"] = f"{d}_{precision}_"
        if inst:
            names["qmpc_x_"] = inst.prefix
        text = rename(src.read_text(), d, precision, inst)
        self.add(out_rel, copied_banner(rel_src, names) + text)


def _sources(level: str) -> list[str]:
    """csrc files of one level: 'drop' (qmpc_*), 'precision' (qmpc_p_*), 'instance' (qmpc_x_*)."""
    out = []
    for sub in ("include", "src"):
        for path in sorted((csrc_root() / sub).iterdir()):
            stem = path.name
            kind = ("instance" if stem.startswith("qmpc_x_") else
                    "precision" if stem.startswith("qmpc_p_") else "drop")
            if kind == level and path.suffix in (".c", ".h"):
                out.append(f"{sub}/{stem}")
    return out


#: optimisation of the drop's build files (qmpc.mk's QMPC_CFLAGS default, CMake without a
#: build type). -O3 is bit-identical to -O2 with a few % fewer M4F instructions, but takes the
#: linked flight step over the 64 kB flash budget: opt-in only (the measured figures:
#: docs/firmware.md §2 "Flags").
BUILD_OPT = "-O2"


def build_files(w: Writer, instances: list[InstanceSpec]) -> None:
    """qmpc.mk and CMakeLists.txt with the exact source list of each precision."""
    d = w.spec.name
    src = sorted(r for r in w.files if r.startswith("src/") and r.endswith(".c"))
    common = [r for r in src if not any(r.startswith(f"src/{i.precision_prefix}")
                                        or r.startswith(f"src/{i.prefix}") for i in instances)]
    per = {}
    for tag in PRECISIONS:
        mine = [i for i in instances if i.precision == tag]
        per[tag] = [r for r in src if r.startswith(f"src/{d}_{tag}_")
                    or any(r.startswith(f"src/{i.prefix}") for i in mine)]
    make_lists = [f"QMPC_SOURCES_COMMON := {' '.join('$(QMPC_DIR)/' + r for r in common)}"]
    cmake_lists = [f'set(QMPC_SOURCES_COMMON {" ".join(r for r in common)})']
    for tag, files in per.items():
        make_lists.append(f"QMPC_SOURCES_{tag} := " + " \\\n    ".join(
            "$(QMPC_DIR)/" + r for r in files))
        cmake_lists.append(f"set(QMPC_SOURCES_{tag}\n    " + "\n    ".join(files) + ")")
    instances_text = " ".join(i.name for i in instances)
    for name, lists in (("qmpc.mk", make_lists), ("CMakeLists.txt", cmake_lists)):
        text = (csrc_root() / "build" / name).read_text()
        text = text.replace("@QMPC_SOURCE_LISTS@", "\n".join(lists))
        text = (text.replace("@QMPC_VERSION@", __version__).replace("@QMPC_OPT@", BUILD_OPT)
                .replace("@QMPC_INSTANCES@", instances_text).replace("@QMPC_NAME@", d))
        w.add(name, rename(text, d))
    cfg = (csrc_root() / "build" / "quadmpcConfig.cmake.in").read_text()
    w.add("cmake/quadmpcConfig.cmake", rename(cfg, d))


def content_hash(files: dict[str, str], skip: set[str]) -> str:
    h = hashlib.sha256()
    for rel in sorted(files):
        if rel not in skip:
            h.update(rel.encode() + b"\0" + files[rel].encode() + b"\0")
    return h.hexdigest()


@dataclass(frozen=True)
class CommittedMaps:
    """The model-derived files of a drop on disk that ``render`` may reuse."""

    files: dict[str, str]          # relative path -> text (maps.MAP_FILES of every instance)
    instances: dict[str, dict]     # model.json entry of every instance
    casadi_version: str            # of the CasADi that wrote them


def committed_maps(out_dir: Path, spec: DropSpec) -> tuple[CommittedMaps | None, str]:
    """The model-derived files of the drop in ``out_dir`` when they are ``spec``'s (model.json's
    ``maps_hash`` is maps.maps_hash(spec)) and intact (the drop's files match its content
    hash); else None and the reason, a phrase."""
    out_dir = Path(out_dir)
    try:
        meta = json.loads((out_dir / "model.json").read_text())
    except (OSError, ValueError):
        return None, f"{out_dir}/ holds no readable model.json"
    if not isinstance(meta, dict) or meta.get("maps_hash") != maps.maps_hash(spec):
        return None, (f"the maps of {out_dir}/ are of other model inputs (horizon, dt, "
                      "weights, cap, jerk floor, precisions or the generator's model code)")
    present = _present(out_dir)
    skip = {VERSION_HEADER.format(d=spec.name), "model.json"}
    try:
        on_disk = {r: (out_dir / r).read_text() for r in present if r not in skip}
    except (OSError, UnicodeDecodeError):
        return None, f"the files of {out_dir}/ cannot be read"
    if content_hash(on_disk, set()) != meta.get("content_hash"):
        return None, (f"the files of {out_dir}/ do not match its content hash (edited by "
                      "hand), so its maps cannot be trusted")
    instances = meta.get("instances")
    files = {}
    for inst in spec.instances():
        for pattern in maps.MAP_FILES:
            rel = pattern.format(p=inst.prefix)
            if rel not in on_disk:
                return None, f"{out_dir}/{rel} is missing"
            files[rel] = on_disk[rel]
        if not isinstance(instances, dict) or not isinstance(instances.get(inst.name), dict):
            return None, f"{out_dir}/model.json has no entry for instance {inst.name}"
    return CommittedMaps(files, {i.name: instances[i.name] for i in spec.instances()},
                         str(meta.get("casadi_version"))), ""


def render(spec: DropSpec, reuse: CommittedMaps | None = None,
           why_new: str = "") -> tuple[dict[str, str], dict]:
    """All files of the drop (relative path -> text) and its model metadata. ``reuse``: the
    model-derived files to take instead of writing new maps (``committed_maps``); without it
    CasADi writes them, and ``why_new`` (why nothing was reused) leads the NeedsCasadi
    message when CasADi cannot be imported."""
    w = Writer(spec)
    d = spec.name
    instances = spec.instances()
    for rel in _sources("drop"):
        w.template(rel)
    for tag, real in PRECISIONS.items():
        w.add(f"include/{d}_{tag}_config.h",
              banner("codegen/ctext.py config_header") +
              rename(ctext.config_header(real, spec.horizon, spec.dt), d, tag))
        w.add(f"src/{d}_{tag}_math.h",
              banner("codegen/ctext.py math_header") + rename(ctext.math_header(real), d, tag))
        for rel in _sources("precision"):
            w.template(rel, precision=tag)
    engine, digest = None, maps.maps_hash(spec)
    if reuse is None:
        try:
            engine = maps.Engine()
        except maps.NeedsCasadi as exc:
            raise maps.NeedsCasadi(f"{why_new}; {exc}" if why_new else str(exc)) from None
    meta_instances = {}
    for inst in instances:
        if reuse is not None:
            model_files = {r: reuse.files[r] for r in
                           (p.format(p=inst.prefix) for p in maps.MAP_FILES)}
            meta_instances[inst.name] = reuse.instances[inst.name]
        else:
            try:
                model_files, meta_instances[inst.name] = maps.instance_files(
                    engine, spec, inst, digest)
            except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
                raise ValueError(f"instance {inst.name} ({inst.real}, weights "
                                 f"{inst.weights.as_dict()}, dt {spec.dt:g} s): {exc}; its "
                                 "solver data are beyond the precision's range: bring the "
                                 "weights closer to 1 or change dt") from None
        maps.check_usable(inst, meta_instances[inst.name])
        for rel, text in model_files.items():
            w.add(rel, text)
        _instance_templates(w, spec, inst)
    casadi_version = reuse.casadi_version if reuse is not None else engine.casadi_version
    return _finish(w, spec, instances, meta_instances, casadi_version, digest)


def _instance_templates(w: Writer, spec: DropSpec, inst: InstanceSpec) -> None:
    """Add one instance's files that do not come from the model."""
    d = spec.name
    w.add(f"src/{inst.prefix}maps.h", banner("codegen/ctext.py maps_header") +
          rename(ctext.maps_header(), d, inst.precision, inst))
    for rel in _sources("instance"):
        w.template(rel, precision=inst.precision, inst=inst)
    w.add(f"include/{inst.name}.h", banner("codegen/ctext.py instance_umbrella") +
          ctext.instance_umbrella(inst))


def _finish(w: Writer, spec: DropSpec, instances: list[InstanceSpec], meta_instances: dict,
            casadi_version: str, digest_of_maps: str) -> tuple[dict[str, str], dict]:
    d = spec.name
    w.add(f"include/{d}.h", banner("codegen/ctext.py drop_umbrella") +
          ctext.drop_umbrella(spec, instances))
    w.add(f"src/{d}_version.c", banner("codegen/ctext.py version_source") +
          rename(ctext.version_source(), d))
    build_files(w, instances)
    version_rel = VERSION_HEADER.format(d=d)
    digest = content_hash(w.files, {version_rel})
    w.add(version_rel, banner("codegen/ctext.py version_header") +
          rename(ctext.version_header(__version__, digest), d))
    meta = {"quadmpc_version": __version__, "casadi_version": casadi_version,
            "content_hash": digest, "maps_hash": digest_of_maps, "options": spec.options(),
            "param_names": list(PARAM_NAMES), "instances": meta_instances}
    w.add("model.json", json.dumps(meta, indent=2, sort_keys=True) + "\n")
    return w.files, meta


def write(out_dir: Path, files: dict[str, str]) -> list[Path]:
    """Replace the drop in out_dir by files (other contents of out_dir are kept)."""
    out_dir = Path(out_dir)
    for sub in ("include", "src", "cmake"):
        if (out_dir / sub).is_dir():
            shutil.rmtree(out_dir / sub)
    written = []
    for rel, text in sorted(files.items()):
        path = out_dir / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        written.append(path)
    return written


def generate(out_dir: Path, spec: DropSpec, reuse: bool = False) -> dict:
    """Write spec's drop into out_dir; its model metadata. ``reuse``: take the model-derived
    files of the drop already in out_dir when they are spec's (``committed_maps``), so no
    CasADi is needed; else (or when they are not) CasADi writes new maps."""
    found, why = committed_maps(out_dir, spec) if reuse else (None, "")
    files, meta = render(spec, found, why)
    write(out_dir, files)
    return meta


def _present(out_dir: Path) -> set[str]:
    """Relative paths of the drop's files in out_dir."""
    present = {p.relative_to(out_dir).as_posix() for sub in ("include", "src", "cmake")
               if (out_dir / sub).is_dir() for p in (out_dir / sub).rglob("*") if p.is_file()}
    return present | {n for n in TOP_FILES if (out_dir / n).exists()}


def drift(out_dir: Path, spec: DropSpec, files: dict[str, str] | None = None) -> list[str]:
    """Files of out_dir's drop that differ from what the generator writes (missing, extra or
    changed); empty when the drop is exactly the generator's output. ``files``: spec's
    render, when the caller already has it (rendering is the expensive part); without it the
    drop is rendered with new maps (CasADi), so the check covers the maps too."""
    if files is None:
        files, _ = render(spec)
    out_dir = Path(out_dir)
    present = _present(out_dir)
    bad = sorted(present ^ set(files))
    bad += sorted(r for r in set(files) & present if (out_dir / r).read_text() != files[r])
    return bad
