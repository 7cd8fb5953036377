"""The campaign's Dask backend (firmware_sim/campaign/dask_backend.py, `quadmpc campaign
--scheduler`), on a LocalCluster of two worker processes: the records are those of the local
run (each flight is a pure function of seed and index), the progress bar sees every flight,
resume by index works through the cluster, and a cluster that would fly other code, or a
missing `distributed` extra, is refused with a message. Nothing of the runtime or the
simulator loads dask."""
import csv
import io
import json
import subprocess
import sys

import pytest
from click.testing import CliRunner

from firmware_sim import campaign as cp
from firmware_sim.campaign import dask_backend
from quadmpc_tools.campaign_cmd import campaign

distributed = pytest.importorskip("distributed")

FLIGHTS, DURATION, SEED = 12, 10.0, 11
BASE = ["--flights", str(FLIGHTS), "--duration", str(DURATION), "--seed", str(SEED), "--quiet"]


def _rows(path):
    return [{k: v for k, v in r.items() if k not in cp.TIMING_COLUMNS}
            for r in csv.DictReader(io.StringIO(path.read_text()))]


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("cluster", "local_run")   # the Dask LocalCluster and the local run


@pytest.fixture(scope="module")
def cluster():
    with dask_backend.connect("local", workers=2) as client:
        yield client


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign_local")
    res = CliRunner().invoke(campaign, [*BASE, "--workers", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out


def test_dask_run_is_the_local_run_and_the_progress_bar_sees_every_flight(cluster, local_run):
    class Bar:
        n = 0

        def update(self, k):
            self.n += k

    bar, arrived = Bar(), []
    settings = cp.Settings(seed=SEED, duration=DURATION)
    records, _ = cp.run_campaign(settings, FLIGHTS, client=cluster, progress=bar,
                                 on_record=lambda r: arrived.append(r["index"]))
    assert bar.n == FLIGHTS and sorted(arrived) == list(range(FLIGHTS))
    assert [r["index"] for r in records] == list(range(FLIGHTS))
    flown = [{k: v for k, v in r.items() if k not in cp.TIMING_COLUMNS}
             for r in csv.DictReader(io.StringIO(cp.csv_text(records)))]
    assert flown == _rows(local_run / "flights.csv")
    # a window smaller than the task list: the rest is submitted as flights finish
    few = list(dask_backend.dask_records(cluster, [(settings, i) for i in (9, 3, 7)],
                                         cp.run_flight, window=1))
    assert sorted(r["index"] for r in few) == [3, 7, 9]
    by_index = {r["index"]: r for r in records}
    for r in few:
        assert {k: v for k, v in r.items() if k not in cp.TIMING_COLUMNS} == \
            {k: v for k, v in by_index[r["index"]].items() if k not in cp.TIMING_COLUMNS}


def test_the_command_on_a_scheduler_resumes_into_the_local_run(cluster, local_run, tmp_path):
    """`--scheduler ADDRESS --resume`: 4 flights already flown locally, 8 on the cluster."""
    address = cluster.scheduler_info()["address"]
    lines = (local_run / "records.jsonl").read_text().splitlines(keepends=True)
    out = tmp_path / "resumed"
    out.mkdir()
    (out / "records.jsonl").write_text("".join(lines[:5]))            # 4 flights flown
    res = CliRunner().invoke(campaign, [*BASE, "--scheduler", address, "--resume",
                                        "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert f"4 of {FLIGHTS} flights already" in res.output
    assert _rows(out / "flights.csv") == _rows(local_run / "flights.csv")
    agg = json.loads((out / "campaign.json").read_text())
    assert agg["flown"] == FLIGHTS - 4 and agg["resumed"] == 4
    assert agg["backend"] == f"dask {address}" and agg["workers"] == 2
    assert agg["flights_per_s_per_worker"] > 0 and not agg["failed"]
    assert f"--scheduler {address}" in agg["command"] and "--workers" not in agg["command"]


def test_a_cluster_flying_other_code_is_refused(cluster, monkeypatch):
    here = dask_backend.worker_identity()
    assert cluster.run(dask_backend.worker_identity) == {
        w: here for w in cluster.scheduler_info()["workers"]}

    class OtherCode:                      # a client whose one worker has another drop
        def scheduler_info(self):
            return {"workers": {"tcp://w:1": {}}}

        def run(self, fn, *args):
            return {"tcp://w:1": dict(here, drop_content_hash="0" * 64)}

    with pytest.raises(RuntimeError, match="another controller.*drop_content_hash"):
        dask_backend.check_workers(OtherCode())


def test_scheduler_options_are_checked(monkeypatch, tmp_path):
    res = CliRunner().invoke(campaign, [*BASE, "--scheduler", "tcp://127.0.0.1:1",
                                        "--workers", "2", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "--workers" in res.output
    monkeypatch.setitem(sys.modules, "distributed", None)      # the extra is not installed
    res = CliRunner().invoke(campaign, [*BASE, "--scheduler", "local", "--out", str(tmp_path)])
    assert res.exit_code == 1 and "quadmpc[distributed]" in res.output, res.output
    assert "Traceback" not in res.output


def test_runtime_and_simulator_do_not_load_dask():
    code = ("import sys, quadmpc, firmware_sim.closed_loop, firmware_sim.campaign\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'dask', 'distributed'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
