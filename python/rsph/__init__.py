"""rsph — δ-SPH for violent free-surface flows, with a Rust core.

The solver (:class:`Simulation`) advances a 2D weakly compressible δ-SPH model with Adami
walls; see ``SPEC.md`` for the equations.
"""

from ._core import ConfigError, SimulationDiverged, __version__, cluster_labels
from ._simulation import DampingZone, Simulation

__all__ = [
    "ConfigError",
    "DampingZone",
    "Simulation",
    "SimulationDiverged",
    "__version__",
    "cluster_labels",
]
