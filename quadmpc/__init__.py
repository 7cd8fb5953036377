"""quadmpc: code-generated jerk MPC path following for quadrotors (report: Vasan et al. 2014)."""
from .axis import AxisMPC, AxisSolution, BatchSolution, Status, status_name
from .controller import Command, Controller
from .limits import AxisLimits
from .vehicle import Vehicle

__all__ = ["AxisLimits", "AxisMPC", "AxisSolution", "BatchSolution", "Command", "Controller",
           "Status", "Vehicle", "status_name"]
