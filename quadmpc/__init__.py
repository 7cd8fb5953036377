"""quadmpc: code-generated jerk MPC path following for quadrotors (report: Vasan et al. 2014)."""
from .axis import AxisMPC, AxisSolution, BatchSolution, Status, status_name
from .limits import AxisLimits
from .vehicle import Vehicle

__all__ = ["AxisLimits", "AxisMPC", "AxisSolution", "BatchSolution", "Status", "Vehicle",
           "status_name"]
