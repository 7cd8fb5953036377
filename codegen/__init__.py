"""quadmpc code generator (build time): the CasADi model of the per-axis jerk MPC and the
C drops written from it. Importing this package needs no CasADi; generating does."""
from .spec import PACKAGED, DropSpec, Instance, Weights
from .version import __version__

__all__ = ["PACKAGED", "DropSpec", "Instance", "Weights", "__version__"]
