"""One C guidance state over one path, in one precision, through the binding (plain cffi, no
Controller): the helper of tests/test_guidance_sizes.py and tests/test_bounded_polyline.py."""
from __future__ import annotations

import numpy as np

from quadmpc import paths as qp
from quadmpc._native import ffi, lib
from quadmpc.status import Error

TAG = {"float32": "f32", "float64": "f64"}
DTYPE = {"float32": np.float32, "float64": np.float64}


class CGuidance:
    """`path`: a quadmpc Path, or `(points, closed)` for a polyline the Python classes would
    refuse (the C check is then the one under test). `prepared`: run qmpc_<p>_path_prepare
    into an own table (its code in `prepare_rc`; OK when not prepared)."""

    def __init__(self, path, precision: str, prepared: bool = False):
        t = f"qmpc_{TAG[precision]}_"
        self.t, self.precision = t, precision
        if isinstance(path, qp.Path):
            f = dict(path.c_fields(), corner_tolerance=0.0)   # plain NLGL: the sizes' rules
        else:
            points, closed = path
            f = qp._fields(qp.KIND_POLYLINE, points=np.asarray(points, float),
                           count=len(points), closed=int(closed))
        self.c_path, self.pts = qp.c_path_struct(ffi, t, f)
        self.path = self.c_path
        self.arc = ffi.new(f"{t}real[{f['count'] + 1}]")
        self.prepare_rc = (self.fn("path_prepare")(self.c_path, self.arc, f["count"] + 1)
                           if prepared else Error.OK)
        self.g = ffi.new(f"{t}guidance_t *")
        self.out = ffi.new(f"{t}vtp_t *")
        self.pos = ffi.new(f"{t}real[3]")

    def fn(self, name: str):
        return getattr(lib, self.t + name)

    def check(self) -> int:
        return self.fn("path_check")(self.c_path)

    def init(self, pos) -> int:
        self.pos[0:3] = [float(x) for x in pos]
        return self.fn("guidance_init")(self.g, self.c_path, self.pos)

    def update_raw(self, pos, L: float):
        """(code, the vtp_t bytes, the guidance-state bytes) after one update."""
        self.pos[0:3] = [float(x) for x in pos]
        rc = self.fn("guidance_update")(self.g, self.c_path, self.pos, L, self.out)
        return rc, bytes(ffi.buffer(self.out)), bytes(ffi.buffer(self.g))

    def update(self, pos, L: float):
        """(code, VTP, progress, mode, jump) after one update."""
        rc, _, _ = self.update_raw(pos, L)
        o = self.out
        return rc, np.array(list(o.vtp)), float(o.progress), int(o.mode), int(o.jump)
