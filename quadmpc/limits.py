"""Per-axis box limits of the jerk MPC (report eqs. 8-10 and 18-20)."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .arguments import ArgumentError, real


@dataclass(frozen=True)
class AxisLimits:
    """Bounds for one decoupled axis, enforced at every predicted step 1..N.

    p_min <= p_i <= p_max, |v_i| <= v_max, a_min <= a_i <= a_max, |j_i| <= j_max.
    Units: m, m/s, m/s^2, m/s^3. Infinite position bounds are allowed (no box);
    all other bounds must be finite so the C solver has a bounded problem.
    """

    p_min: float
    p_max: float
    v_max: float
    a_min: float
    a_max: float
    j_max: float

    def __post_init__(self) -> None:
        for f in fields(self):
            # the argument layer's rule for a real (no bool, text, complex, huge int); the
            # position bounds may be infinite (no box), the others must be finite
            value = real(f.name, getattr(self, f.name), inf_ok=f.name in ("p_min", "p_max"),
                         label=f"AxisLimits.{f.name}")
            object.__setattr__(self, f.name, value)
        if self.p_min == math.inf or self.p_max == -math.inf:
            raise ArgumentError("p_min" if self.p_min == math.inf else "p_max",
                                "a non-empty position box",
                                f"AxisLimits position box [{self.p_min}, {self.p_max}] is empty")
        if self.p_min > self.p_max:
            raise ArgumentError("p_min", "p_min <= p_max",
                                f"AxisLimits.p_min ({self.p_min}) > p_max ({self.p_max})")
        if self.v_max < 0:
            raise ArgumentError("v_max", ">= 0",
                                f"AxisLimits.v_max must be >= 0, got {self.v_max}")
        if self.j_max < 0:
            raise ArgumentError("j_max", ">= 0",
                                f"AxisLimits.j_max must be >= 0, got {self.j_max}")
        if self.a_min > self.a_max:
            raise ArgumentError("a_min", "a_min <= a_max",
                                f"AxisLimits.a_min ({self.a_min}) > a_max ({self.a_max})")

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        return (self.p_min, self.p_max, self.v_max, self.a_min, self.a_max, self.j_max)
