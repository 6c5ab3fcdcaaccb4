"""rsph — δ-SPH for violent free-surface flows, with a Rust core.

The solver (:class:`Simulation`) advances a 2D weakly compressible δ-SPH model with Adami
walls; see ``SPEC.md`` for the equations.
"""

# `rsph.run` is the function; the module is reachable as `from rsph.run import ...`.
from . import scenarios
from ._core import ConfigError, SimulationDiverged, __version__, cluster_labels
from ._simulation import DampingZone, Simulation
from .run import RunResult, run

__all__ = [
    "ConfigError",
    "DampingZone",
    "RunResult",
    "Simulation",
    "SimulationDiverged",
    "__version__",
    "cluster_labels",
    "run",
    "scenarios",
]
