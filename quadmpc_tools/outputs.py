"""A run's output files: written whole or not at all, JSON strictly (docs/reliability.md).

``RunOutput(out)`` is opened before any work is done, so a ``--out`` that cannot be written
(under a file, under /proc, read-only, a name over the file-system limit) is a usage error
before the flight, not after it. Every file is written into a staging directory inside
``out``; ``commit()`` moves them into place only once all of them exist. A failure before
``commit()`` removes the staging directory and leaves ``out`` as it was (a directory the run
created is removed again), so a failed run never leaves new files next to old ones.

``write_json`` writes strict JSON: a non-finite float becomes ``null`` (a bare ``NaN`` is
rejected by strict parsers), numpy scalars and arrays become plain numbers and lists.
"""
from __future__ import annotations

import errno
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import click

STAGING_PREFIX = ".quadmpc-staging-"


def jsonable(obj):
    """``obj`` with every non-finite float replaced by None and numpy values made plain."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    try:                                  # numpy scalars and arrays, without importing numpy
        import numpy as np
    except ImportError:                   # pragma: no cover - numpy is a dependency
        np = None
    if np is not None:
        if isinstance(obj, np.ndarray):
            return jsonable(obj.tolist())
        if isinstance(obj, np.bool_):
            return bool(obj)
        if isinstance(obj, np.integer):
            return int(obj)
        if isinstance(obj, np.floating):
            return jsonable(float(obj))
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def dumps(obj, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj`` (``null`` for NaN/Inf; never a bare NaN token)."""
    return json.dumps(jsonable(obj), indent=indent, allow_nan=False) + "\n"


def write_json(path: Path, obj) -> Path:
    path.write_text(dumps(obj), encoding="utf-8")
    return path


def _reason(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "a path component is longer than the file system allows"
    if exc.errno in (errno.ENOTDIR, errno.EEXIST):
        return "a path component is a file, not a directory"
    if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return "permission denied (or a read-only file system)"
    if exc.errno == errno.ENOSPC:
        return "no space left on the device"
    return exc.strerror or str(exc)


class RunOutput:
    """The files of one run, staged and committed together (see the module docstring).

    ``expected``: names the run may write (relative to ``out``); at commit, an expected file
    this run did not produce (e.g. a figure skipped without matplotlib) is removed, so no
    stale file from an earlier run sits next to the new ones."""

    def __init__(self, out: Path, option: str = "--out", expected: tuple[str, ...] = ()):
        self.out = Path(out)
        self.option = option
        self.expected = tuple(expected)
        self.staging: Path | None = None
        self._created: list[Path] = []

    # ---- open: check --out before any work -------------------------------------------------
    def open(self) -> "RunOutput":
        out = self.out
        try:
            for part in (out, *out.parents):
                if part.name and len(os.fsencode(part.name)) > _name_max(part):
                    raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG))
            missing = [p for p in (out, *out.parents) if not p.exists()]
            for p in reversed(missing):
                p.mkdir()
                self._created.append(p)
            if not out.is_dir():
                raise OSError(errno.ENOTDIR, os.strerror(errno.ENOTDIR))
            self.staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))
            (self.staging / ".probe").write_bytes(b"")
            (self.staging / ".probe").unlink()
        except OSError as exc:
            self.abort()
            raise click.BadParameter(f"cannot write to {out}: {_reason(exc)}",
                                     param_hint=f"'{self.option}'") from None
        return self

    def __enter__(self) -> "RunOutput":
        return self.open() if self.staging is None else self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.staging is not None:        # not committed: leave --out as it was
            self.abort()

    def path(self, name: str) -> Path:
        """Where to write ``name`` now (inside the staging directory)."""
        assert self.staging is not None, "RunOutput.open() first"
        p = self.staging / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    # ---- commit / abort ---------------------------------------------------------------------
    def commit(self) -> list[Path]:
        """Move every staged file into ``out`` (each move atomic); returns the final paths."""
        assert self.staging is not None, "RunOutput.open() first"
        staged = sorted(p for p in self.staging.rglob("*") if p.is_file())
        rels = [p.relative_to(self.staging) for p in staged]
        done = []
        try:
            for src, rel in zip(staged, rels):
                dst = self.out / rel
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
                done.append(dst)
            produced = {str(r) for r in rels}
            for name in self.expected:
                stale = self.out / name
                if name not in produced and stale.is_file():
                    stale.unlink()
        except OSError as exc:
            raise click.ClickException(f"could not move the outputs into {self.out}: "
                                       f"{_reason(exc)}") from None
        finally:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        return done

    def abort(self) -> None:
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        for p in reversed(self._created):    # the deepest first
            try:
                p.rmdir()
            except OSError:
                break
        self._created = []


def _name_max(path: Path) -> int:
    """The file-system limit on one name, asked of the nearest existing ancestor."""
    for p in (path.parent, *path.parent.parents):
        if p.exists():
            try:
                return os.pathconf(p, "PC_NAME_MAX")
            except (OSError, ValueError):
                break
    return 255
