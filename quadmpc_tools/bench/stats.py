"""Small statistics helpers shared by the benchmark's measurements."""
from __future__ import annotations

import numpy as np

from quadmpc.status import Status

STATUS_NAMES = {int(s): s.name.lower() for s in Status}


def dist_us(ns) -> dict:
    """Distribution of latencies given in ns, reported in µs."""
    us = np.asarray(ns, dtype=float) * 1e-3
    if us.size == 0:
        return {"n": 0}
    return {"n": int(us.size), "mean_us": float(us.mean()), "median_us": float(np.median(us)),
            "p99_us": float(np.percentile(us, 99)), "p999_us": float(np.percentile(us, 99.9)),
            "max_us": float(us.max())}


def status_counts(status: np.ndarray) -> dict:
    """{status name: count} of an array of qmpc_status_t codes."""
    return {STATUS_NAMES.get(int(k), str(int(k))): int(v)
            for k, v in zip(*np.unique(status, return_counts=True))}
