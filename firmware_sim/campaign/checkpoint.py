"""Resume by index: each finished flight's record is appended to ``DIR/records.jsonl`` as it
arrives, so an interrupted campaign (Ctrl-C, a lost cluster) keeps what it flew, and
``quadmpc campaign --resume`` flies only the indices that are missing.

The first line holds the settings and the controller that flew; resuming under other settings
or another controller is refused (the records would not be one campaign's). Records are
strict JSON (no NaN/Infinity: a non-finite float is written as {"float": "inf"}), one per
line, flushed after each; a last line cut short by a kill is ignored.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

NAME = "records.jsonl"
FORMAT = "quadmpc-campaign-records/1"


def _encode(v):
    if isinstance(v, float) and not math.isfinite(v):
        return {"float": repr(v)}
    return v


def _decode(d: dict):
    if set(d) == {"float"} and d["float"] in ("inf", "-inf", "nan"):
        return float(d["float"])
    return d


def header(settings, controller: dict) -> dict:
    s = dataclasses.asdict(settings)
    s["airframes"] = list(s["airframes"])
    return {"format": FORMAT, "settings": s, "controller": controller}


def _comparable(controller: dict) -> dict:
    # the controller that flew: the C drop and the package version. The git commit is not
    # compared (a commit may change nothing that flies, and a dirty tree hides what does);
    # load() reports it when it differs.
    return {k: controller.get(k) for k in ("quadmpc_version", "drop_content_hash")}


#: a record line is a few kB; beyond this a line is not one of ours (and is not read whole)
MAX_LINE_BYTES = 1 << 20


def _lines(path: Path, max_records: int):
    """(line number, text) of ``path``, each line read to MAX_LINE_BYTES at most, at most
    ``max_records`` + 1 lines (the header and the records); ValueError naming the file and
    line otherwise. The last line may lack its newline (a run killed while writing it)."""
    with open(path, "rb") as fh:
        for k in range(1, max_records + 3):
            raw = fh.readline(MAX_LINE_BYTES + 1)
            if not raw:
                return
            if len(raw) > MAX_LINE_BYTES:
                raise ValueError(f"{path}, line {k}: longer than {MAX_LINE_BYTES} bytes, not a "
                                 "campaign record")
            if k > max_records + 1:
                raise ValueError(f"{path}: more than {max_records} records")
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError:
                raise ValueError(f"{path}, line {k}: not UTF-8 text") from None
            yield k, text, raw.endswith(b"\n")


def check_record(rec, path: Path, line: int, max_index: int) -> int:
    """The flight index of one record line, after checking that it is one: a JSON object
    with every column of a record (records.COLUMNS) and an integer index in
    0..max_index - 1; ValueError naming the file and line otherwise."""
    from .records import COLUMNS

    where = f"{path}, line {line}"
    if not isinstance(rec, dict):
        raise ValueError(f"{where}: a record must be a JSON object, got "
                         f"{type(rec).__name__}")
    index = rec.get("index")
    if isinstance(index, bool) or not isinstance(index, int):
        raise ValueError(f"{where}: a record needs an integer 'index', got {index!r}")
    if not 0 <= index < max_index:
        raise ValueError(f"{where}: flight index {index} is outside 0..{max_index - 1}")
    missing = [c for c in COLUMNS if c not in rec]
    if missing:
        raise ValueError(f"{where}: not a flight record, it lacks "
                         f"{', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}")
    return index


def load(path: Path, settings, controller: dict, warn=None,
         max_records: int = 1_000_000) -> dict:
    """{index: record} of the flights already flown into ``path`` (empty if there is none).
    Raises ValueError naming the file and line if it is not a record file of this campaign:
    flown under other settings or by another controller, or a line that is not a record
    (``check_record``), or an index given twice. ``warn(message)`` is told if they were
    flown at another git commit."""
    if not path.exists():
        return {}
    lines = _lines(path, max_records)
    first = next(lines, None)
    if first is None:
        return {}
    try:
        head = json.loads(first[1])
    except json.JSONDecodeError:
        raise ValueError(f"{path}: not a campaign record file (bad first line)") from None
    if not isinstance(head, dict) or head.get("format") != FORMAT \
            or not isinstance(head.get("settings"), dict):
        raise ValueError(f"{path}: not a campaign record file ({FORMAT})")
    want = header(settings, controller)
    if head["settings"] != want["settings"]:
        diff = {k: (head["settings"].get(k), v) for k, v in want["settings"].items()
                if head["settings"].get(k) != v}
        raise ValueError(f"{path}: flown with other settings (recorded, now): {diff}; use "
                         "another --out, or the same options")
    recorded = head.get("controller") if isinstance(head.get("controller"), dict) else {}
    if _comparable(recorded) != _comparable(controller):
        raise ValueError(f"{path}: flown by another controller (recorded "
                         f"{_comparable(recorded)}, now "
                         f"{_comparable(controller)}); use another --out")
    was, now = recorded.get("git_commit"), controller.get("git_commit")
    if warn is not None and was != now:
        warn(f"{path}: its flights were flown at git commit {was}, this is {now}; the "
             "controller (drop and version) is the same")
    done, seen = {}, {}
    for k, line, whole in lines:
        try:
            rec = json.loads(line, object_hook=_decode)
        except (json.JSONDecodeError, RecursionError):
            if not whole:              # the last line, cut short when the run was killed
                break
            raise ValueError(f"{path}, line {k}: not a JSON record") from None
        index = check_record(rec, path, k, max_records)
        if index in seen:
            raise ValueError(f"{path}, line {k}: flight {index} was recorded already "
                             f"(line {seen[index]})")
        seen[index] = k
        done[index] = rec
    return done


class Checkpoint:
    """Appends records to ``DIR/records.jsonl``: ``Checkpoint(path, settings, controller,
    resume)``; with ``resume`` the file is kept (after ``load`` accepted it), else started
    anew."""

    def __init__(self, path: Path, settings, controller: dict, resume: bool = False):
        self.path = Path(path)
        keep = resume and self.path.exists() and self.path.stat().st_size > 0
        if keep:
            self._drop_partial_last_line()
        self._f = self.path.open("a" if keep else "w")
        if not keep:
            self._write(header(settings, controller))

    def _drop_partial_last_line(self):
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            self.path.write_bytes(data[:data.rfind(b"\n") + 1])

    def _write(self, obj):
        self._f.write(json.dumps(obj, allow_nan=False) + "\n")
        self._f.flush()

    def append(self, rec: dict) -> None:
        self._write({k: _encode(v) for k, v in rec.items()})

    def close(self) -> None:
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
