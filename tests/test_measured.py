"""The measured tables (docs/measured/) are as new as the code they measure, and the flight
figures' tool writes what it says.

* **Staleness**: every docs/measured/*.json with a stamp names, in its stamp's ``sources``,
  the files its figures depend on and their sha256 (quadmpc_tools/measured.py); the hash is
  recomputed here, and a table whose code moved on fails with the command that regenerates
  it. A stamp without ``sources`` is skipped, saying which table and which command writes
  one: its staleness cannot be told.
* ``python -m quadmpc_tools.flight_figures --quick``: both files written, the stamp's fields,
  the sources hash of the tree, and the tables of its sections."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from quadmpc_tools import measured
from quadmpc_tools.flight_figures import run as figures
from quadmpc_tools.flight_figures import sections

ROOT = Path(__file__).resolve().parent.parent
MEASURED = ROOT / "docs" / "measured"
STAMPED = sorted(p.name for p in MEASURED.glob("*.json")
                 if "stamp" in json.loads(p.read_text(encoding="utf-8")))


def test_there_are_stamped_tables():
    assert {"flight_figures.json", "flight_peers.json"} <= set(STAMPED)


@pytest.mark.parametrize("name", STAMPED)
def test_a_measured_table_is_as_new_as_its_sources(name):
    st = json.loads((MEASURED / name).read_text(encoding="utf-8"))["stamp"]
    regenerate = st["command"]
    if "sources" not in st:
        pytest.skip(f"docs/measured/{name}: its stamp has no sources hash, so its staleness "
                    f"cannot be told; `{regenerate}` writes a stamp with one")
    now = measured.sources_hash(st["sources"]["patterns"])
    assert now == st["sources"]["sha256"], (
        f"docs/measured/{name} is stale: the files it measures "
        f"({', '.join(st['sources']['patterns'])}) changed since it was written at "
        f"{st['commit']}; regenerate it with `{regenerate}` and commit the result")


def test_the_sources_hash_follows_each_pattern_kind(tmp_path):
    """A glob's file content and name, and a JSON file's field (not its other fields), move
    the hash; line endings do not."""
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.py").write_text("one\n")
    (tmp_path / "m.json").write_text(json.dumps({"content_hash": "abc", "other": 1}))
    pats = ["a/*.py", "m.json#content_hash"]
    h0 = measured.sources_hash(pats, tmp_path)
    (tmp_path / "a" / "x.py").write_bytes(b"one\r\n")
    assert measured.sources_hash(pats, tmp_path) == h0
    (tmp_path / "m.json").write_text(json.dumps({"content_hash": "abc", "other": 2}))
    assert measured.sources_hash(pats, tmp_path) == h0
    (tmp_path / "m.json").write_text(json.dumps({"content_hash": "abd", "other": 2}))
    h1 = measured.sources_hash(pats, tmp_path)
    assert h1 != h0
    (tmp_path / "a" / "y.py").write_text("")
    assert measured.sources_hash(pats, tmp_path) != h1
    assert measured.sources(pats, tmp_path)["files"] == 3
    assert measured.unmatched([*pats, "b/*.c"], tmp_path) == ["b/*.c"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    assert figures.main(["--quick", "--out", str(out)]) == 0
    return out, json.loads((out / "flight_figures.json").read_text(encoding="utf-8"))


def test_quick_run_writes_both_files_stamped(quick):
    out, doc = quick
    assert sorted(p.name for p in out.iterdir()) == sorted(figures.OUTPUTS)
    st = doc["stamp"]
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", st["commit"])
    assert st["cores"] >= 1 and st["cpu_model"] and st["python"]
    assert st["command"].startswith("python -m quadmpc_tools.flight_figures --quick")
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", st["date"])
    assert st["sources"]["patterns"] == list(figures.SOURCES)
    assert st["sources"]["sha256"] == measured.sources_hash(figures.SOURCES)
    # every pattern names something: a renamed source would otherwise leave the hash blind
    assert not measured.unmatched(figures.SOURCES)
    md = (out / "flight_figures.md").read_text(encoding="utf-8")
    for value in (st["commit"], st["command"], st["date"], st["cpu_model"],
                  st["sources"]["sha256"]):
        assert value in md
    assert doc["run"]["quick"] and list(doc["sections"]) == list(sections.QUICK)


def test_quick_run_tables(quick):
    out, doc = quick
    md = (out / "flight_figures.md").read_text(encoding="utf-8")
    for name in sections.QUICK:
        sec, spec = doc["sections"][name], sections.SECTIONS[name]
        assert f"## {spec.title} (docs/flight.md {spec.doc})" in md
        assert spec.asserted_by in md and sec["rows"]
        for row in sec["rows"]:
            assert f"| {row['case']} |" in md
            assert set(row) >= {k for k, _, _ in spec.columns}
    hover = doc["sections"]["hover"]["rows"]
    assert len(hover) == 6 and all(r["z_pp_m"] <= 0.01 for r in hover)   # the test's bound
    lag = {r["case"]: r["mean_m"] for r in doc["sections"]["moving"]["rows"]}
    assert lag["+ velocity + acceleration"] < 0.03


def test_the_committed_table_has_every_section():
    doc = json.loads((MEASURED / "flight_figures.json").read_text(encoding="utf-8"))
    assert not doc["run"]["quick"] and list(doc["sections"]) == list(sections.SECTIONS)


def test_the_suite_time_tool_reads_pytest_and_writes_its_table(monkeypatch, tmp_path):
    """quadmpc_tools.suite_time on a stand-in for `make test`: the summary line and the
    slowest items parsed from pytest's output, both files written, stamped."""
    import json
    import subprocess

    from quadmpc_tools import suite_time

    out = ("======== slowest 20 durations ========\n"
           "12.50s call     tests/test_a.py::test_x\n"
           " 3.25s setup    tests/test_b.py::test_y[1]\n"
           "7 passed, 1 skipped in 15.75s (0:00:15)\n")
    import types
    fake = types.SimpleNamespace(run=lambda *a, **k: subprocess.CompletedProcess(
        a[0], 0, stdout=out, stderr=""))
    monkeypatch.setattr(suite_time, "subprocess", fake)    # the stamp's git calls stay real
    assert suite_time.main(["--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "suite.json").read_text())
    assert res["pytest_summary"] == "7 passed, 1 skipped" and res["exit_status"] == 0
    assert [s["test"] for s in res["slowest"]] == ["tests/test_a.py::test_x",
                                                   "tests/test_b.py::test_y[1]"]
    assert {"commit", "cpu_model", "cores", "command", "date"} <= set(res["stamp"])
    assert "7 passed, 1 skipped" in (tmp_path / "suite.md").read_text()
