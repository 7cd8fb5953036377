"""quadmpc: code-generated jerk MPC path following for quadrotors (report: Vasan et al. 2014).

The runtime: the solver instances and their binding, ``AxisMPC``, ``AxisLimits``,
``Vehicle``, paths and ``Controller``. It imports no CLI, plotting, progress-bar or simulator
code (those live in firmware_sim and quadmpc_tools, above it)."""
from ._native import ffi as _ffi, lib as _lib
from .arguments import ArgumentError
from .axis import AxisMPC, AxisSolution, BatchSolution
from .controller import Command, Controller
from .instance import DropError, Instance, load, packaged
from .limits import AxisLimits
from .status import Error, GuidanceMode, Health, Status, error_name, status_name
from .vehicle import Vehicle

#: the version of the generator that wrote the packaged drop (its binding says so)
__version__ = _ffi.string(_lib.qmpc_version_string).decode()



def __getattr__(name: str):
    """quadmpc.codegen is imported on first use (it needs the code generator, not the runtime)."""
    if name == "codegen":
        import importlib
        return importlib.import_module(".codegen", __name__)
    raise AttributeError(f"module 'quadmpc' has no attribute {name!r}")


__all__ = ["ArgumentError", "AxisLimits", "AxisMPC", "AxisSolution", "BatchSolution", "Command", "Controller", "DropError",
           "Error", "GuidanceMode", "Health", "Instance", "Status", "Vehicle", "__version__",
           "error_name", "load", "packaged", "status_name"]
