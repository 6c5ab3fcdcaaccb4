"""Type stub of the compiled solver module ``rsph._core`` (Rust, PyO3)."""

import numpy as np
from numpy.typing import NDArray

__version__: str
H_FACTOR_RANGE: tuple[float, float]

class ConfigError(ValueError):
    """Bad input, raised before any work starts; the message names the parameter."""

class SimulationDiverged(RuntimeError):
    """A run that blew up."""

    step: int
    time: float
    particle: int | None
    reason: str

class Simulation:
    def __init__(
        self,
        fluid_positions: NDArray[np.float64],
        wall_positions: NDArray[np.float64],
        *,
        dx: float,
        c0: float,
        fluid_velocities: NDArray[np.float64] | None = None,
        fluid_pressure: NDArray[np.float64] | None = None,
        rho0: float,
        h_factor: float,
        gravity: tuple[float, float],
        delta: float,
        alpha: float,
        cfl: float,
        cfl_force: float,
        wall_slip: str,
        clamp_wall_pressure: bool,
        damping: list[tuple[float, float, float, float, float, float]],
        density_band: tuple[float, float],
        domain: tuple[float, float, float, float] | None = None,
        threads: int | None = None,
        fluid_masses: NDArray[np.float64] | None = None,
        fluid_densities: NDArray[np.float64] | None = None,
        neighbor_skin: float = 0.1,
        reorder_every: int = 100,
    ) -> None: ...
    def run(self, t_end: float) -> None: ...
    def step(self, n: int = 1) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def h(self) -> float: ...
    @property
    def threads(self) -> int: ...
    @property
    def domain(self) -> tuple[float, float, float, float]: ...
    @property
    def n_fluid(self) -> int: ...
    @property
    def n_wall(self) -> int: ...
    @property
    def positions(self) -> NDArray[np.float64]: ...
    @property
    def velocities(self) -> NDArray[np.float64]: ...
    @property
    def accelerations(self) -> NDArray[np.float64]: ...
    @property
    def density(self) -> NDArray[np.float64]: ...
    @property
    def density_rate(self) -> NDArray[np.float64]: ...
    @property
    def pressure(self) -> NDArray[np.float64]: ...
    @property
    def mass(self) -> NDArray[np.float64]: ...
    @property
    def wall_positions(self) -> NDArray[np.float64]: ...
    @property
    def wall_pressure(self) -> NDArray[np.float64]: ...
    @property
    def renormalised(self) -> NDArray[np.bool_]: ...
    def probe(
        self, points: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def energies(self) -> dict[str, float]: ...
    def stage_times(self) -> dict[str, float]: ...
    def heap_bytes(self) -> int: ...
    def neighbor_list_stats(self) -> tuple[int, int]: ...
    def set_clock(self, time: float, n_steps: int) -> None: ...

def cluster_labels(positions: NDArray[np.float64], radius: float) -> NDArray[np.uint32]: ...
