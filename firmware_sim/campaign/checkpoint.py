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
    if set(d) == {"float"}:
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


def load(path: Path, settings, controller: dict, warn=None) -> dict:
    """{index: record} of the flights already flown into ``path`` (empty if there is none).
    Raises ValueError if they were flown under other settings or by another controller;
    ``warn(message)`` is told if they were flown at another git commit."""
    if not path.exists():
        return {}
    lines = path.read_text().splitlines()
    if not lines:
        return {}
    try:
        head = json.loads(lines[0])
    except json.JSONDecodeError:
        raise ValueError(f"{path}: not a campaign record file (bad first line)") from None
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        raise ValueError(f"{path}: not a campaign record file ({FORMAT})")
    want = header(settings, controller)
    if head["settings"] != want["settings"]:
        diff = {k: (head["settings"].get(k), v) for k, v in want["settings"].items()
                if head["settings"].get(k) != v}
        raise ValueError(f"{path}: flown with other settings (recorded, now): {diff}; use "
                         "another --out, or the same options")
    if _comparable(head.get("controller", {})) != _comparable(controller):
        raise ValueError(f"{path}: flown by another controller (recorded "
                         f"{_comparable(head.get('controller', {}))}, now "
                         f"{_comparable(controller)}); use another --out")
    was, now = head.get("controller", {}).get("git_commit"), controller.get("git_commit")
    if warn is not None and was != now:
        warn(f"{path}: its flights were flown at git commit {was}, this is {now}; the "
             "controller (drop and version) is the same")
    done = {}
    for k, line in enumerate(lines[1:], start=2):
        try:
            rec = json.loads(line, object_hook=_decode)
        except json.JSONDecodeError:
            if k == len(lines):          # the last line, cut short when the run was killed
                break
            raise ValueError(f"{path}, line {k}: not a JSON record") from None
        done[int(rec["index"])] = rec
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
