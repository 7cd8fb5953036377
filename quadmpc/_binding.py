"""cffi binding of a drop (API mode, out of line): the cdef derived from the drop's public
headers, and the builder for its extension module.

The cdef is the text of the same headers a firmware build includes (include/), with the
preprocessor lines, comments and C++ guards stripped and the integer macros kept (cffi reads
``#define NAME <integer>``), and array sizes substituted, so the binding cannot drift from
them. Used at install time for the packaged drop (``quadmpc._native``, see _build_native.py)
and at run time for drops written by ``quadmpc codegen`` (quadmpc.instance).
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from cffi import FFI

try:
    from ._argbase import DROP_FILE_LIMIT, read_text
except ImportError:         # at install time: loaded from its file without its package
    import importlib.util   # (_build_native), so _argbase is loaded from its file too

    _spec = importlib.util.spec_from_file_location(
        "_quadmpc_argbase", Path(__file__).resolve().with_name("_argbase.py"))
    _argbase = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(_argbase)
    DROP_FILE_LIMIT, read_text = _argbase.DROP_FILE_LIMIT, _argbase.read_text

#: -ffp-contract=off: no FMA fusion, so the binding is bit-identical to the firmware build
COMPILE_ARGS = ["-std=c99", "-O2", "-fno-fast-math", "-ffp-contract=off"]
#: public headers that declare something, in dependency order (umbrellas only include these)
HEADER_ORDER = ("status", "version", "config", "path", "guidance", "axis_types", "vehicle",
                "flight_types", "axis", "flight")
_INT_DEFINE = re.compile(r"^\s*#define\s+(\w+)\s+(-?(?:0[xX][0-9a-fA-F]+|\d+))[uUlL]*\s*(?:/\*.*)?$")


def c_string(text: str) -> str:
    """A C string literal of text (printable ASCII kept, every other byte as octal)."""
    out = []
    for b in text.encode():
        ch = chr(b)
        out.append(ch if 32 <= b < 127 and ch not in '"\\?' else f"\\{b:03o}")
    return '"' + "".join(out) + '"'


def drop_meta(drop_dir: Path) -> dict:
    return json.loads(read_text(Path(drop_dir) / "model.json", DROP_FILE_LIMIT,
                                "a drop's model.json"))


def public_headers(drop_dir: Path) -> list[Path]:
    """The drop's public headers that declare types and functions, in dependency order."""
    drop_dir = Path(drop_dir)
    name = drop_meta(drop_dir)["options"]["name"]
    headers = sorted((drop_dir / "include").glob("*.h"))

    def rank(path: Path) -> tuple[int, str]:
        stem = path.stem[len(name) + 1:] if path.stem.startswith(name + "_") else ""
        for i, part in enumerate(HEADER_ORDER):
            if stem == part or stem.endswith("_" + part):
                return i, path.name
        return len(HEADER_ORDER), path.name      # umbrellas: nothing of their own

    return [h for h in sorted(headers, key=rank) if rank(h)[0] < len(HEADER_ORDER)]


def public_cdef(drop_dir: Path) -> str:
    headers = public_headers(drop_dir)
    macros: dict[str, str] = {}
    for path in headers:
        for line in read_text(path, DROP_FILE_LIMIT, "a drop's header").splitlines():
            m = _INT_DEFINE.match(line)
            if m:
                macros[m.group(1)] = m.group(2)
    out: list[str] = [f"#define {k} {v}" for k, v in macros.items()]
    for path in headers:
        text = re.sub(r"/\*.*?\*/", "", read_text(path, DROP_FILE_LIMIT, "a drop's header"),
                      flags=re.S)
        for line in text.splitlines():
            stripped = line.strip()
            # preprocessor lines and the extern "C" { ... } guard's braces (only lone braces)
            if stripped.startswith("#") or stripped in ('extern "C" {', "}"):
                continue
            out.append(line)
    body = "\n".join(out[len(macros):])
    for name, value in sorted(macros.items(), key=lambda kv: -len(kv[0])):
        body = re.sub(rf"\[\s*{name}\s*\]", f"[{value}]", body)
    return "\n".join(out[:len(macros)]) + "\n" + body


def sources(drop_dir: Path, relative_to: Path | None = None) -> list[str]:
    files = sorted((Path(drop_dir) / "src").glob("*.c"))
    if relative_to is not None:
        return [str(p.relative_to(relative_to)) for p in files]
    return [str(p) for p in files]


def make_builder(drop_dir: Path, module: str, relative_to: Path | None = None) -> FFI:
    """An FFI builder compiling every source of the drop into extension ``module``.

    ``relative_to``: setuptools wants source paths relative to the project root."""
    drop_dir = Path(drop_dir)
    name = drop_meta(drop_dir)["options"]["name"]
    inc = [str(drop_dir / "include"), str(drop_dir / "src")]
    if relative_to is not None:
        inc = [str(Path(p).relative_to(relative_to)) for p in inc]
    meta = json.dumps(drop_meta(drop_dir), sort_keys=True)
    ffi = FFI()
    # the binding also carries the drop's model.json, so Python reads every fact from it
    ffi.cdef(public_cdef(drop_dir) + f"\nextern const char {name}_binding_model_json[];\n")
    source = (f'#include "{name}.h"\n'
              f"const char {name}_binding_model_json[] = {c_string(meta)};\n")
    ffi.set_source(module, source, sources=sources(drop_dir, relative_to),
                   include_dirs=inc, extra_compile_args=COMPILE_ARGS, libraries=["m"])
    return ffi
