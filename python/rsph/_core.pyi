"""Type stub of the compiled solver module ``rsph._core`` (Rust, PyO3)."""

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

__version__: str
MAX_STEPS: int

class ConfigError(ValueError):
    """Bad input, raised before any work starts; the message names the parameter."""

class SimulationDiverged(RuntimeError):
    """A run that blew up."""

    step: int
    time: float
    particle: int | None
    reason: str

class SolverParams:
    """Validated solver parameters; every name of ``parameter_schema()`` is an attribute
    (tests/python/test_core_stub.py checks this list against the schema)."""

    dx: float
    c0: float
    rho0: float
    h_factor: float
    gravity: tuple[float, float] | tuple[float, float, float]
    delta: float
    alpha: float
    cfl: float | None
    cfl_force: float | None
    wall_slip: str
    clamp_wall_pressure: bool
    damping: tuple[
        tuple[float, float, float, float, float, float]
        | tuple[float, float, float, float, float, float, float, float],
        ...,
    ]
    density_band: tuple[float, float]
    domain: (
        tuple[float, float, float, float] | tuple[float, float, float, float, float, float] | None
    )
    open_faces: tuple[str, ...]
    periodic_x: bool
    periodic_y: bool
    periodic_z: bool
    symmetry_x: float | None
    symmetry_y: float | None
    symmetry_z: float | None
    kernel: str
    density_diffusion: str
    viscosity: str
    mu: float
    wall_model: str
    integrator: str
    shifting: str
    shifting_r: float
    shifting_max: float
    shifting_correction: bool
    multiply_add: str
    neighbor_skin: float
    reorder_every: int
    threads: int | None
    def __init__(self, **kwargs: Any) -> None: ...
    def replace(self, **kwargs: Any) -> SolverParams: ...
    def to_dict(self) -> dict[str, Any]: ...
    @property
    def acoustic_cfl(self) -> float: ...
    @property
    def force_cfl(self) -> float: ...
    @property
    def evaluations_per_step(self) -> int: ...

class InternalError(RuntimeError):
    """A Rust panic, caught and raised as an ordinary exception (a bug in rsph)."""

class Simulation:
    def __init__(
        self,
        fluid_positions: NDArray[np.float64],
        wall_positions: NDArray[np.float64],
        params: SolverParams,
        *,
        fluid_velocities: NDArray[np.float64] | None = None,
        fluid_pressure: NDArray[np.float64] | None = None,
        fluid_masses: NDArray[np.float64] | None = None,
        fluid_densities: NDArray[np.float64] | None = None,
        fluid_ids: NDArray[np.int64] | None = None,
        outflow: dict[str, Any] | None = None,
        max_speed: float | None = None,
    ) -> None: ...
    @property
    def dim(self) -> int: ...
    @property
    def particle_ids(self) -> NDArray[np.int64]: ...
    @property
    def outflow(self) -> dict[str, Any]: ...
    @property
    def max_speed(self) -> float: ...
    @property
    def max_mach(self) -> float: ...
    @property
    def params(self) -> SolverParams: ...
    def run(self, t_end: float) -> None: ...
    def check_horizon(self, t_end: float) -> None: ...
    def step(self, n: int | None = None) -> None: ...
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
    def domain(self) -> tuple[float, ...]: ...
    @property
    def n_fluid(self) -> int: ...
    @property
    def n_wall(self) -> int: ...
    # The per-particle fields (rust/state.rs registry), each a property and in FIELDS.
    FIELDS: ClassVar[tuple[str, ...]]
    def field(self, name: str) -> NDArray[Any]: ...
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
    def free_surface(
        self,
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]: ...
    def probe(
        self, points: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def energies(self) -> dict[str, float]: ...
    def stage_times(self) -> dict[str, float]: ...
    def heap_bytes(self) -> int: ...
    @property
    def simd(self) -> str: ...
    def set_simd(self, name: str) -> None: ...
    def neighbor_list_stats(self) -> tuple[int, int]: ...
    def set_clock(self, time: float, n_steps: int) -> None: ...

def cluster_labels(positions: object, radius: float) -> NDArray[np.uint32]: ...
def simd() -> str: ...
def parameter_schema() -> list[dict[str, Any]]: ...
def wall_face_distance(
    points: object, face_point: Sequence[float], normal: Sequence[float]
) -> NDArray[np.float64]: ...
def probe_particles(
    positions: NDArray[np.float64],
    velocities: NDArray[np.float64],
    density: NDArray[np.float64],
    mass: NDArray[np.float64],
    points: NDArray[np.float64],
    *,
    h: float,
    c0: float,
    rho0: float,
    kernel: str = "wendland_c2",
    domain: Sequence[float] | None = None,
    periodic: Sequence[bool] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def vorticity_particles(
    positions: NDArray[np.float64],
    velocities: NDArray[np.float64],
    density: NDArray[np.float64],
    mass: NDArray[np.float64],
    *,
    h: float,
    kernel: str = "wendland_c2",
) -> NDArray[np.float64]: ...
