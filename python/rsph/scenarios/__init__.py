"""Scenarios as data: a tank, drops, probes, damping zones and solver parameters.

>>> from rsph.scenarios import Scenario, Tank, Drop, get
>>> sc = Scenario(tank=Tank(width=2.0, depth=1.0), drops=[Drop(center=(1.0, 1.5))], dx=0.02)
>>> sim = sc.build()
>>> sc = get("vertical", dx=0.005)

Named cases: see :func:`list_cases` (``rsph list``).
"""

from ._model import DEFAULT_BETA, Drop, Scenario, Tank
from .cases import CASES, get, horizontal_pair, list_cases, vertical_pair

__all__ = [
    "CASES",
    "DEFAULT_BETA",
    "Drop",
    "Scenario",
    "Tank",
    "get",
    "horizontal_pair",
    "list_cases",
    "vertical_pair",
]
