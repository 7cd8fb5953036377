"""The Dask (distributed) backend of a campaign: one task per flight on a cluster.

Needs the ``distributed`` extra (``pip install 'quadmpc[distributed]'``); nothing imports
dask before a cluster is asked for. A flight is a pure function of (settings, index)
(``run.run_flight``, which this module is handed: it imports nothing of the campaign), so the
records are those of the local run, whatever the number of workers or the order in which they
finish (tests/test_campaign_dask.py).

- ``connect(scheduler, workers)``: a Client of the scheduler at ADDRESS, or of a
  ``LocalCluster`` of ``workers`` single-threaded processes for ``"local"``.
- ``dask_records(client, tasks, fly)``: the records as flights finish. At most a window of
  flights is on the cluster at a time, so the scheduler's memory does not grow with
  ``--flights``; each finished flight submits the next.
- Before the first flight, every worker's controller is checked against this process's
  (quadmpc version, drop content hash, numpy version): a worker that would fly other code
  is refused, since its records would not be the local run's.
"""
from __future__ import annotations

import contextlib
import itertools
import logging
import uuid

LOCAL = "local"


def _require_distributed():
    try:
        import distributed
    except ImportError as exc:       # the extra is not installed
        raise RuntimeError("a Dask scheduler needs dask.distributed: pip install "
                           "'quadmpc[distributed]'") from exc
    return distributed


@contextlib.contextmanager
def connect(scheduler: str, workers: int | None = None):
    """Yield a distributed.Client: of a new LocalCluster of ``workers`` processes (one thread
    each) for ``scheduler == "local"``, else of the scheduler at that address."""
    distributed = _require_distributed()
    if scheduler == LOCAL:
        import os

        n = max(1, int(workers or os.cpu_count() or 1))
        # processes with one thread each: a flight is Python-bound (the GIL), so threads of
        # one process would not fly in parallel; no dashboard (no port to bind, no bokeh)
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                      dashboard_address=None, silence_logs=logging.ERROR) \
                as cluster, distributed.Client(cluster) as client:
            yield client
    else:
        with distributed.Client(scheduler, timeout="30s") as client:
            yield client


def worker_identity(instance: str | None = None, cost: str | None = None) -> dict:
    """What decides the records a process flies: the controller (quadmpc version, drop
    content hash) and the numerics underneath (numpy)."""
    import numpy

    import quadmpc

    drop = quadmpc.load(instance, cost).drop if instance else quadmpc.packaged().drop
    return {"quadmpc_version": quadmpc.__version__,
            "drop_content_hash": drop.meta["content_hash"],
            "numpy_version": numpy.__version__}


def check_workers(client, instance: str | None = None, cost: str | None = None) -> dict:
    """Refuse a cluster whose workers would fly other code; returns {worker: identity}."""
    if not client.scheduler_info().get("workers"):
        client.wait_for_workers(1, timeout=60)
    here = worker_identity(instance, cost)
    there = client.run(worker_identity, instance, cost)
    bad = {w: ident for w, ident in there.items() if ident != here}
    if bad:
        w, ident = next(iter(bad.items()))
        diff = {k: (here[k], ident.get(k)) for k in here if ident.get(k) != here[k]}
        raise RuntimeError(f"{len(bad)} Dask worker(s) would fly another controller than this "
                           f"process (this, worker {w}): {diff}")
    return there


def threads(client) -> int:
    """Worker threads on the cluster (the campaign's `workers`)."""
    return int(sum(client.nthreads().values()))


def dask_records(client, tasks, fly, window: int | None = None):
    """Yield ``fly(task)`` (run.run_flight: a record) for each task as its flight finishes,
    in any order."""
    from distributed import as_completed

    tasks = list(tasks)
    if not tasks:
        return
    check_workers(client, tasks[0][0].instance, tasks[0][0].cost)
    window = window or max(16, 4 * threads(client))
    token = uuid.uuid4().hex[:12]
    it = iter(tasks)

    def submit(task):
        return client.submit(fly, task, pure=False,
                             key=f"quadmpc-flight-{task[1]}-{token}")

    running = as_completed([submit(t) for t in itertools.islice(it, window)])
    for fut in running:
        rec = fut.result()
        fut.release()
        nxt = next(it, None)
        if nxt is not None:
            running.add(submit(nxt))
        yield rec
