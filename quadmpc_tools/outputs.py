"""A run's output files: written whole or not at all, one run per directory, JSON strictly
(docs/reliability.md, "Outputs, completion, campaign and bench options").

Every command that writes into ``--out`` (``sim``, ``experiments``, ``campaign``, ``bench``,
``peers``, ``codegen``) does it through ``RunOutput``:

1. ``open()``, before any work: an empty ``--out`` is refused (``out_dir`` does it for the
   option parsers); ``--out`` is created (a path under a file, under /proc, with a name over
   the file-system limit, read-only is a usage error); every destination the run may write
   (``expected``) is checked: a name taken by a directory or by anything that is not a
   regular file is a usage error naming it, and so is a file where a directory of the
   outputs goes; the lock ``--out/.quadmpc.lock`` is taken (below); a staging directory is
   made in ``--out``'s parent (the same file system: the moves are renames), or inside
   ``--out`` when the parent is not writable or is another file system.
2. The run writes every file into ``staging`` (``path(name)``).
3. ``commit()`` checks the destinations again, moves the old files of the run's set aside,
   moves the new ones in, removes an expected file this run did not produce (a figure
   without matplotlib); a failure on the way puts every old file back: all outputs or none.
4. A failure before ``commit()`` (or an interrupt) removes the staging directory, the lock
   and a ``--out`` this run created: ``--out`` is as it was.

The lock: ``.quadmpc.lock`` holds the pid and host of the run (JSON) and is held with
``flock`` while the run lasts. A second run into the same ``--out`` is refused as a usage
error naming the holder. A lock left by a run that died is stale when its host is this host
and its pid is not alive: it is taken over, with a note on stderr. A lock of another host
(or a live pid) is refused, with the file to remove if the holder is gone.

``write_json`` writes strict JSON: a non-finite float becomes ``null`` (a bare ``NaN`` is
rejected by strict parsers), numpy scalars and arrays become plain numbers and lists.
"""
from __future__ import annotations

import errno
import json
import math
import os
import shutil
import socket
import stat
import sys
import tempfile
from pathlib import Path

import click

STAGING_PREFIX = ".quadmpc-staging-"
LOCK_NAME = ".quadmpc.lock"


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


# ---- the --out option ----------------------------------------------------------------------

def check_out_text(text) -> Path:
    """``--out`` as typed: an empty name is refused (it would mean the working directory)."""
    if text is None or str(text) == "" or (isinstance(text, bytes) and not text):
        raise ValueError("must name a directory, got an empty string")
    return Path(os.fsdecode(text)) if isinstance(text, bytes) else Path(text)


class OutDir(click.ParamType):
    """click type of ``--out``: a directory path, never empty."""

    name = "directory"

    def convert(self, value, param, ctx):
        if isinstance(value, Path):
            if str(value) == "" :
                self.fail("must name a directory, got an empty string", param, ctx)
            return value
        try:
            return check_out_text(value)
        except ValueError as exc:
            self.fail(str(exc), param, ctx)

    def get_metavar(self, param, ctx=None):
        return "DIRECTORY"


def out_dir(text: str) -> Path:
    """argparse type of ``--out`` (``bench``, ``peers``)."""
    import argparse

    try:
        return check_out_text(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


# ---- messages ------------------------------------------------------------------------------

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


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a named pipe"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISLNK, "a symbolic link")):
        if test(mode):
            return name
    return "not a regular file"


def destination_problem(out: Path, name: str) -> str | None:
    """Why ``out/name`` cannot take a new regular file, or None: the name is free or a
    regular file (a symbolic link to one is replaced by the new file, as a file would be)."""
    rel = Path(name)
    where = out
    for part in rel.parts[:-1]:          # the directories of the outputs must be directories
        where = where / part
        try:
            st = os.stat(where)
        except FileNotFoundError:
            return None
        except OSError as exc:
            return f"{where}: {_reason(exc)}"
        if not stat.S_ISDIR(st.st_mode):
            return f"{where} is {_kind(st.st_mode)}, where a directory of the outputs goes"
    target = out / rel
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"{target}: {_reason(exc)}"
    if stat.S_ISREG(st.st_mode):
        return None
    if stat.S_ISLNK(st.st_mode):
        try:
            if stat.S_ISREG(os.stat(target).st_mode):
                return None
            return (f"{target} is a symbolic link to "
                    f"{_kind(os.stat(target).st_mode)}, not to a file")
        except OSError:
            return f"{target} is a dangling symbolic link"
    return f"{target} is {_kind(st.st_mode)}, not a file the run can replace"


# ---- the lock --------------------------------------------------------------------------------

def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:              # alive, another user's
        return True
    except OverflowError:
        return False
    return True


class OutLock:
    """``DIR/.quadmpc.lock``: one run per output directory (the module docstring)."""

    def __init__(self, directory: Path, option: str = "--out"):
        self.path = Path(directory) / LOCK_NAME
        self.option = option
        self.fd: int | None = None

    def _refuse(self, why: str):
        raise click.BadParameter(f"{self.path.parent} is in use: {why}",
                                 param_hint=f"'{self.option}'")

    def acquire(self) -> "OutLock":
        import fcntl

        host = socket.gethostname()
        for _ in range(3):
            st = None
            try:
                st = os.lstat(self.path)
            except FileNotFoundError:
                pass
            if st is not None and not stat.S_ISREG(st.st_mode):
                self._refuse(f"{self.path} is {_kind(st.st_mode)}, not a lock file")
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0),
                         0o644)
            try:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    flocked = True
                except BlockingIOError:
                    holder = _read_holder(fd)
                    self._refuse(f"another run holds {self.path} ({_describe(holder)}); "
                                 "wait for it or use another --out")
                except OSError:              # no flock on this file system: pid/host only
                    flocked = False
                if os.fstat(fd).st_ino != _ino(self.path):   # unlinked meanwhile: again
                    os.close(fd)
                    continue
                holder = _read_holder(fd)
                if holder is not None:
                    pid, their_host = holder.get("pid"), holder.get("host")
                    if their_host != host:
                        self._refuse(f"{self.path} was left by pid {pid} on host "
                                     f"{their_host!r}, which this host cannot check; remove "
                                     "it if that run is gone")
                    if isinstance(pid, int) and pid != os.getpid() and _pid_alive(pid) \
                            and not flocked:
                        self._refuse(f"another run holds {self.path} ({_describe(holder)})")
                    if isinstance(pid, int) and pid != os.getpid() and _pid_alive(pid):
                        self._refuse(f"{self.path} names pid {pid} on this host, which is "
                                     "running; remove the file if that process is not a "
                                     "quadmpc run")
                    click.echo(f"note: taking over the stale lock {self.path} (pid {pid} on "
                               f"this host is not running)", err=True)
                elif os.fstat(fd).st_size:
                    click.echo(f"note: taking over the unreadable lock {self.path}", err=True)
                os.ftruncate(fd, 0)
                os.pwrite(fd, (json.dumps({"pid": os.getpid(), "host": host}) + "\n")
                          .encode(), 0)
                self.fd = fd
                return self
            except BaseException:
                if self.fd is None:
                    os.close(fd)
                raise
        self._refuse(f"{self.path} keeps changing")

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            if os.fstat(self.fd).st_ino == _ino(self.path):
                os.unlink(self.path)
        except OSError:
            pass
        finally:
            os.close(self.fd)
            self.fd = None


def _ino(path: Path) -> int | None:
    try:
        return os.stat(path).st_ino
    except OSError:
        return None


def _read_holder(fd: int) -> dict | None:
    try:
        data = os.pread(fd, 4096, 0)
        holder = json.loads(data.decode())
    except (OSError, ValueError):
        return None
    return holder if isinstance(holder, dict) else None


def _describe(holder: dict | None) -> str:
    if not holder:
        return "a run that is starting"
    return f"pid {holder.get('pid')} on host {holder.get('host')!r}"


# ---- the transaction -----------------------------------------------------------------------

class RunOutput:
    """The files of one run, staged and committed together (see the module docstring).

    ``expected``: names the run may write (relative to ``out``), checked at ``open()``; at
    commit an expected file this run did not produce is removed, so no stale file of an
    earlier run sits next to the new ones. ``in_place``: names the run writes into ``out``
    itself while it runs (the campaign's ``records.jsonl``), checked like the others."""

    def __init__(self, out: Path, option: str = "--out", expected: tuple[str, ...] = (),
                 in_place: tuple[str, ...] = ()):
        self.raw = out
        self.out = Path(out) if out is not None else None
        self.option = option
        self.expected = tuple(expected)
        self.in_place = tuple(in_place)
        self.staging: Path | None = None
        self.lock: OutLock | None = None
        self._created: list[Path] = []

    def _bad(self, why: str):
        return click.BadParameter(why, param_hint=f"'{self.option}'")

    # ---- open: check --out and every destination before any work -----------------------------
    def open(self) -> "RunOutput":
        if self.raw is None or str(self.raw) == "":
            raise self._bad("must name a directory, got an empty string")
        out = self.out
        try:
            for part in (out, *out.parents):
                if part.name and len(os.fsencode(part.name)) > _name_max(part):
                    raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG))
            if out.exists() and not out.is_dir():
                raise OSError(errno.ENOTDIR, os.strerror(errno.ENOTDIR))
        except OSError as exc:
            raise self._bad(f"cannot write to {out}: {_reason(exc)}") from None
        problems = [p for p in (destination_problem(out, n)
                                for n in (*self.expected, *self.in_place)) if p]
        if problems:
            raise self._bad("cannot write the outputs: " + "; ".join(problems))
        try:
            missing = [p for p in (out, *out.parents) if not p.exists()]
            for p in reversed(missing):
                p.mkdir()
                self._created.append(p)
            if not out.is_dir():
                raise OSError(errno.ENOTDIR, os.strerror(errno.ENOTDIR))
            self.lock = OutLock(out, self.option)
            try:
                self.lock.acquire()
            except click.BadParameter:
                self.lock = None
                raise
            self.staging = self._make_staging(out)
            (self.staging / ".probe").write_bytes(b"")
            (self.staging / ".probe").unlink()
        except OSError as exc:
            self.abort()
            raise self._bad(f"cannot write to {out}: {_reason(exc)}") from None
        except BaseException:
            self.abort()
            raise
        return self

    @staticmethod
    def _make_staging(out: Path) -> Path:
        """A staging directory in ``out``'s parent (same file system), else in ``out``."""
        out = Path(os.path.abspath(out))     # absolute: tools run make in other directories
        parent = out.parent
        try:
            if os.stat(parent).st_dev == os.stat(out).st_dev and os.access(parent, os.W_OK):
                return Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=parent))
        except OSError:
            pass
        return Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))

    def __enter__(self) -> "RunOutput":
        return self.open() if self.staging is None else self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.abort()                         # not committed: leave --out as it was

    def path(self, name: str) -> Path:
        """Where to write ``name`` now (inside the staging directory)."""
        assert self.staging is not None, "RunOutput.open() first"
        p = self.staging / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    # ---- commit / abort ---------------------------------------------------------------------
    def commit(self) -> list[Path]:
        """Move every staged file into ``out``, or none (the old ones are put back on a
        failure); returns the final paths."""
        assert self.staging is not None, "RunOutput.open() first"
        staged = sorted(p for p in self.staging.rglob("*")
                        if p.is_file() and not p.is_relative_to(self.staging / ".old"))
        rels = [p.relative_to(self.staging) for p in staged]
        produced = {str(r) for r in rels}
        stale = [Path(n) for n in self.expected
                 if n not in produced and (self.out / n).is_file()]
        problems = [p for p in (destination_problem(self.out, str(r)) for r in rels) if p]
        if problems:
            self.abort()
            raise click.ClickException("could not move the outputs in (nothing was "
                                       "replaced): " + "; ".join(problems))
        backup = self.staging / ".old"
        moved_aside: list[Path] = []          # rel paths of old files now in backup
        moved_in: list[Path] = []             # rel paths of new files now in out
        try:
            for rel in [*rels, *stale]:
                if (self.out / rel).is_file() or (self.out / rel).is_symlink():
                    (backup / rel).parent.mkdir(parents=True, exist_ok=True)
                    os.replace(self.out / rel, backup / rel)
                    moved_aside.append(rel)
            for src, rel in zip(staged, rels):
                dst = self.out / rel
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
                moved_in.append(rel)
        except OSError as exc:
            for rel in moved_in:              # nothing of the new set stays ...
                try:
                    os.unlink(self.out / rel)
                except OSError:
                    pass
            for rel in moved_aside:           # ... and every old file is back
                try:
                    os.replace(backup / rel, self.out / rel)
                except OSError:
                    pass
            self.abort()
            raise click.ClickException(f"could not move the outputs into {self.out}: "
                                       f"{_reason(exc)} (the old outputs are kept)") from None
        self._created = []                    # committed: --out stays
        self.abort()
        return [self.out / r for r in rels]

    def abort(self) -> None:
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        if self.lock is not None:
            self.lock.release()
            self.lock = None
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
