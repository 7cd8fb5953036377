"""`python -m quadmpc_tools.flight_peers --quick`: the table, its JSON and the figure are
written, stamped, with both controllers on every case; and one figure with a meaning of its
own: under a 3 m/s wind quadmpc (disturbance estimate) holds its hover far closer than
SE3Control (no integrator: a steady offset of the drag over its position gain)."""
from __future__ import annotations

import json
import re

import pytest

pytest.importorskip("rotorpy")

from quadmpc_tools import measured
from quadmpc_tools.flight_peers import run as peers


BUILT_ONCE = ("quick",)   # the quick comparison run


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("peers")
    assert peers.main(["--quick", "--out", str(out)]) == 0
    return out, json.loads((out / "flight_peers.json").read_text())


def test_outputs_and_stamp(quick):
    out, doc = quick
    assert sorted(p.name for p in out.iterdir()) == sorted(peers.OUTPUTS)
    st = doc["stamp"]
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", st["commit"])
    assert st["cores"] >= 1 and st["cpu_model"]
    assert st["command"].startswith("python -m quadmpc_tools.flight_peers --quick")
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", st["date"])
    # the sources hash tests/test_measured.py recomputes to find a table older than its code
    assert st["sources"]["sha256"] == measured.sources_hash(st["sources"]["patterns"])
    md = (out / "flight_peers.md").read_text()
    for value in (st["commit"], st["command"], st["date"], st["cpu_model"],
                  st["sources"]["sha256"]):
        assert value in md
    assert (out / "flight_peers.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_table_structure(quick):
    out, doc = quick
    names = [t["name"] for t in doc["tasks"]]
    assert {(r["airframe"], r["task"]) for r in doc["results"]} == \
        {("hummingbird", n) for n in names}
    md = (out / "flight_peers.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| case |"))
    for column in ("err rms m", "settle s", "overshoot %", "clipped %", "diverged", "better"):
        assert column in header
    for r in doc["results"]:
        assert re.match(r"(quadmpc|SE3)( \(.*x\))?$|tie$|neither$", r["better"])
        for pilot in ("quadmpc", "SE3"):
            f = r[pilot]
            assert isinstance(f["diverged"], bool) and 0.0 <= f["clipped_pct"] <= 100.0
            assert f"| {r['task']} |" in md
        if r["kind"] == "step":
            assert r["quadmpc"]["overshoot_pct"] is not None
        else:
            assert r["quadmpc"]["err_rms_m"] is not None


def test_wind_hover_quadmpc_holds_closer_than_se3(quick):
    _, doc = quick
    r = next(r for r in doc["results"] if r["task"] == "hover-wind-3")
    q, s = r["quadmpc"]["err_rms_m"], r["SE3"]["err_rms_m"]
    print(f"\n  hover in 3 m/s wind, error rms: quadmpc {q:.3g} m, SE3 {s:.3g} m")
    assert not r["quadmpc"]["diverged"] and not r["SE3"]["diverged"]
    assert q < 5e-3 < 0.05 < s
    assert r["better"].startswith("quadmpc")
