"""`rsph.Simulation`: array checking in front of the compiled solver.

Array shapes and dtypes are checked here; every solver parameter is declared, defaulted and
validated once, in the Rust core (``rust/params.rs``, read here through
:class:`rsph.SolverParams` and :func:`rsph.parameter_schema`). Both raise
:class:`rsph.ConfigError` naming the parameter, before any work starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._core import ConfigError, SolverParams, parameter_schema

__all__ = ["DampingZone", "Simulation", "SolverParams", "parameter_docs", "parameter_schema"]

WallName = Literal["left", "right", "bottom", "top", "back", "front"]
#: Wall -> (axis of its normal, sign of the normal into the fluid); back/front (z) in 3D only:
#: back on the z = zmin side, front on z = zmax (x right, y up, z toward the viewer).
_WALL_AXES: dict[str, tuple[int, float]] = {
    "left": (0, 1.0),
    "right": (0, -1.0),
    "bottom": (1, 1.0),
    "top": (1, -1.0),
    "back": (2, 1.0),
    "front": (2, -1.0),
}


@dataclass(frozen=True)
class DampingZone:
    """A damping layer along one wall (docs/method.md §3).

    Fluid particles at distance ``s < thickness`` from the wall face feel
    ``a = -beta * ((thickness - s) / thickness)**2 * u``.

    Attributes:
        wall: which wall the zone lines: ``"left"``, ``"right"``, ``"bottom"`` or ``"top"``;
            in 3D also ``"back"`` (the z = zmin side, normal +z) and ``"front"`` (z = zmax,
            normal -z).
        face: coordinate of the wall face (x for left/right, y for bottom/top, z for
            back/front) [m].
        thickness: zone thickness ``D`` [m] (paper: 0.1 m).
        beta: relaxation rate [1/s].
        dim: 2 or 3, the dimension of the simulation the zone belongs to.
    """

    wall: WallName
    face: float
    thickness: float = 0.1
    beta: float = 50.0
    dim: int = 2

    def face_point_and_normal(self, index: int = 0) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """A point on the wall face and the unit normal into the fluid (``dim`` numbers)."""
        walls = [w for w, (axis, _) in _WALL_AXES.items() if axis < self.dim]
        if self.dim not in (2, 3):
            raise ConfigError(f"damping[{index}].dim: got {self.dim!r}; must be 2 or 3")
        if self.wall not in walls:
            raise ConfigError(f"damping[{index}].wall: got {self.wall!r}; allowed: {sorted(walls)}")
        axis, sign = _WALL_AXES[self.wall]
        point = [0.0] * self.dim
        point[axis] = float(self.face)
        normal = [0.0] * self.dim
        normal[axis] = sign
        return tuple(point), tuple(normal)

    def as_tuple(self, index: int) -> tuple[float, ...]:
        """The zone as the solver's ``damping`` entry ``(x, y, nx, ny, thickness, beta)``;
        in 3D ``(x, y, z, nx, ny, nz, thickness, beta)``."""
        point, normal = self.face_point_and_normal(index)
        return (*point, *normal, self.thickness, self.beta)

    def distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Distance of ``points`` (K, D) from the wall face, positive into the fluid (the
        solver's own ``(r - r_face)·n``, ``rsph._core.wall_face_distance``)."""
        face, normal = self.face_point_and_normal()
        pts = _array("points", points, 2, cols=self.dim)
        if self.dim == 2 or _core_3d():
            return _core.wall_face_distance(pts, face, normal)
        # Until the core takes 3 columns: the same (r - r_face)·n with the axis-aligned normal
        # (one non-zero component of ±1), which is exact and so equal to the solver's bits.
        axis, sign = _WALL_AXES[self.wall]
        return sign * (pts[:, axis] - face[axis])


def _core_3d() -> bool:
    from ._dim import core_3d

    return core_3d()


def _array(
    name: str,
    value: ArrayLike,
    ndim: int,
    cols: int | None = None,
    rows: int | None = None,
    finite: bool = True,
) -> NDArray[np.float64]:
    """``value`` as a contiguous float64 array of the expected shape (what the compiled
    module can take), or a :class:`ConfigError` naming ``name``. ``finite=False`` leaves the
    finiteness check to the core (which checks the arrays it validates itself)."""
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise ConfigError(f"{name}: cannot be read as an array ({exc})") from None
    if arr.dtype == object or arr.dtype.kind not in "fiu":
        raise ConfigError(
            f"{name}: dtype {arr.dtype} is not allowed; pass real numbers (float64 preferred)"
        )
    if ndim == 2 and arr.ndim == 2 and arr.shape[0] == 0 and arr.size == 0:
        arr = arr.reshape(0, cols or 0)
    want = (
        f"({'N' if rows is None else rows}, {cols})"
        if ndim == 2
        else f"({'N' if rows is None else rows},)"
    )
    if arr.ndim != ndim or (cols is not None and arr.shape[1] != cols):
        raise ConfigError(f"{name}: shape {arr.shape} is not allowed; expected {want}")
    if rows is not None and arr.shape[0] != rows:
        raise ConfigError(
            f"{name}: shape {arr.shape} does not match fluid_positions; expected {want}"
        )
    out = np.ascontiguousarray(arr, dtype=np.float64)
    if finite and not np.all(np.isfinite(out)):
        bad = int(np.argwhere(~np.isfinite(out))[0][0])
        raise ConfigError(f"{name}: row {bad} is not finite; all values must be finite")
    return out


def _ids(name: str, value: ArrayLike, rows: int) -> NDArray[np.int64]:
    """``value`` as (rows,) int64 particle ids, or a :class:`ConfigError` naming ``name``."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "iu" or arr.shape != (rows,):
        raise ConfigError(
            f"{name}: got dtype {arr.dtype}, shape {arr.shape}; expected ({rows},) integers"
        )
    return np.ascontiguousarray(arr, dtype=np.int64)


def _dimension(positions: ArrayLike) -> int:
    """2 or 3 from the column count of ``fluid_positions`` (2 when it cannot tell: the array
    check then names the shape)."""
    try:
        shape = np.shape(positions)  # type: ignore[arg-type]
    except (ValueError, TypeError):  # ragged: the array check reports it
        return 2
    return 3 if len(shape) == 2 and shape[1] == 3 else 2


def parameter_docs(indent: str = "    ", names: Sequence[str] | None = None) -> str:
    """The schema's parameters as docstring lines ``name: doc [unit]; allowed ...; default
    ...`` (for the docstrings of :class:`Simulation` and :class:`rsph.scenarios.Scenario`)."""
    lines = []
    for p in parameter_schema():
        if names is not None and p["name"] not in names:
            continue
        unit = f" [{p['unit']}]" if p["unit"] else ""
        allowed = f"; allowed: {p['allowed']}" if p["allowed"] else ""
        doc = p["doc"].rstrip(".")
        lines.append(f"{indent}{p['name']}: {doc}{unit}{allowed}; default {p['default']!r}.")
    return "\n".join(lines)


class Simulation:
    """A 2D or 3D δ-SPH simulation with Adami walls (see ``docs/method.md`` §1–3).

    The dimension D is the number of columns of ``fluid_positions``: (N, 2) is 2D, (N, 3) is
    3D (y up; every array below then has D columns, and ``gravity``, ``domain`` and the
    damping zones are 3D too).

    Args:
        fluid_positions: (N, D) fluid particle positions [m].
        wall_positions: (M, D) fixed wall dummy particles [m]; may be empty, shape (0, D).
        fluid_velocities: (N, D) initial velocities [m/s]; default zeros.
        fluid_pressure: (N,) initial pressure [Pa]; default zeros. Initial density from the
            EOS, ``rho = rho0 + p / c0**2``.
        fluid_masses, fluid_densities: exact restart state (see ``rsph.run(..., resume=True)``).
        fluid_ids, outflow, max_speed: what a restart of a run carries besides the particles
            (:attr:`particle_ids`, :attr:`outflow`, :attr:`max_speed` of the run it continues);
            default: ids ``0..N``, nothing removed, no speed recorded.
        params: a :class:`rsph.SolverParams` to start from (default: the schema's defaults).
        **solver: solver parameters by name, overriding ``params``; ``damping`` is a
            sequence of :class:`DampingZone`. Every parameter, its default, unit and allowed
            values (from ``rsph.parameter_schema()``, declared in ``rust/params.rs``):

    """

    def __init__(
        self,
        fluid_positions: ArrayLike,
        wall_positions: ArrayLike,
        *,
        fluid_velocities: ArrayLike | None = None,
        fluid_pressure: ArrayLike | None = None,
        fluid_masses: ArrayLike | None = None,
        fluid_densities: ArrayLike | None = None,
        fluid_ids: ArrayLike | None = None,
        outflow: dict[str, Any] | None = None,
        max_speed: float | None = None,
        params: SolverParams | None = None,
        **solver: Any,
    ) -> None:
        dim = _dimension(fluid_positions)
        # Finite positions, walls, velocities and pressures: checked once, by the core
        # (rust/simulation.rs), which names the row and its values.
        pos = _array("fluid_positions", fluid_positions, 2, cols=dim, finite=False)
        n = pos.shape[0]
        if n == 0:
            raise ConfigError("fluid_positions: got 0 particles; need at least one fluid particle")
        wall_shape = np.shape(wall_positions) if isinstance(wall_positions, np.ndarray) else None
        if wall_shape is not None and len(wall_shape) == 2 and wall_shape[0] > 0:
            if wall_shape[1] in (2, 3) and wall_shape[1] != dim:
                raise ConfigError(
                    f"wall_positions: shape {wall_shape} has {wall_shape[1]} columns, "
                    f"fluid_positions has {dim} (a {dim}D simulation); both must be (., {dim})"
                )
        walls = _array("wall_positions", wall_positions, 2, cols=dim, finite=False)
        vel = (
            None
            if fluid_velocities is None
            else _array("fluid_velocities", fluid_velocities, 2, dim, n, finite=False)
        )
        prs = (
            None
            if fluid_pressure is None
            else _array("fluid_pressure", fluid_pressure, 1, rows=n, finite=False)
        )
        mass = None if fluid_masses is None else _array("fluid_masses", fluid_masses, 1, rows=n)
        dens = (
            None
            if fluid_densities is None
            else _array("fluid_densities", fluid_densities, 1, rows=n)
        )
        if params is not None and not isinstance(params, SolverParams):
            raise ConfigError(f"params: got {params!r}; must be an rsph.SolverParams or None")
        base = SolverParams() if params is None else params
        self._damping: tuple[DampingZone, ...] = ()
        if "damping" in solver:
            zones = solver["damping"]
            if isinstance(zones, str | bytes | dict) or not hasattr(zones, "__iter__"):
                raise ConfigError(f"damping: got {zones!r}; must be a list of rsph.DampingZone")
            self._damping = tuple(zones)
            for k, z in enumerate(self._damping):
                if not isinstance(z, DampingZone):
                    raise ConfigError(f"damping[{k}]: got {z!r}; must be an rsph.DampingZone")
            for k, z in enumerate(self._damping):
                if z.dim != dim:
                    raise ConfigError(
                        f"damping[{k}]: a {z.dim}D zone (dim = {z.dim}) in a {dim}D simulation; "
                        f"give DampingZone(..., dim={dim})"
                    )
            solver["damping"] = [z.as_tuple(k) for k, z in enumerate(self._damping)]
        if dim == 3:
            from ._dim import core_3d_reason

            reason = core_3d_reason()
            if reason is not None:
                raise ConfigError(
                    f"fluid_positions: (N, 3) positions ask for a 3D simulation, which this "
                    f"build of rsph cannot run ({reason})"
                )
        self._dim = dim
        self._core = _core.Simulation(
            pos,
            walls,
            base.replace(**solver),
            fluid_velocities=vel,
            fluid_pressure=prs,
            fluid_masses=mass,
            fluid_densities=dens,
            fluid_ids=None if fluid_ids is None else _ids("fluid_ids", fluid_ids, n),
            outflow=None if outflow is None else dict(outflow),
            max_speed=max_speed,
        )

    # -- stepping -----------------------------------------------------------------------------
    def run(self, t_end: float) -> None:
        """Step while ``time < t_end`` (the last step may pass it by less than one ``dt``).

        Releases the GIL; Ctrl-C raises ``KeyboardInterrupt`` within about 0.2 s, leaving a
        consistent state at the end of a whole step. Raises :class:`rsph.SimulationDiverged`.
        """
        self._core.run(t_end)

    def check_horizon(self, t_end: float) -> None:
        """Raise :class:`rsph.ConfigError` if a run to ``t_end`` cannot be done: more than
        1e9 steps at the current step (the estimate is in the message), or a float64 clock too
        coarse to advance. :meth:`run` checks this itself."""
        self._core.check_horizon(t_end)

    def step(self, n: int = 1) -> None:
        """Take ``n`` steps."""
        self._core.step(n)

    # -- state (fresh numpy copies) ---------------------------------------------------------
    @property
    def dim(self) -> int:
        """2 or 3: the number of columns of every position and velocity array."""
        return self._dim

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._core.time

    @property
    def n_steps(self) -> int:
        """Completed steps."""
        return self._core.n_steps

    @property
    def dt(self) -> float:
        """Time step the next step will take [s]."""
        return self._core.dt

    @property
    def h(self) -> float:
        """Smoothing length [m]."""
        return self._core.h

    @property
    def threads(self) -> int:
        """Worker threads in use."""
        return self._core.threads

    @property
    def domain(self) -> tuple[float, ...]:
        """Domain ``(xmin, ymin, xmax, ymax)`` in use; ``(xmin, ymin, zmin, xmax, ymax,
        zmax)`` in 3D."""
        return self._core.domain

    @property
    def n_fluid(self) -> int:
        return self._core.n_fluid

    @property
    def n_wall(self) -> int:
        return self._core.n_wall

    @property
    def particle_ids(self) -> NDArray[np.int64]:
        """(N,) original id of every fluid particle, in the order of every other array
        (strictly increasing; ``0..N`` until particles leave through an open face, whose ids
        are then missing: ``docs/method.md`` §14)."""
        return self._core.particle_ids

    @property
    def outflow(self) -> dict[str, Any]:
        """What left through the open faces (parameter ``open_faces``) so far, cumulative:
        ``count``, ``mass``, ``momentum`` (D numbers), ``kinetic``, ``potential``,
        ``compressible`` (units of the masses and energies; ``docs/method.md`` §14)."""
        return self._core.outflow

    @property
    def max_speed(self) -> float:
        """Largest particle speed at the end of any step so far, the initial state included
        [m/s]."""
        return self._core.max_speed

    @property
    def max_mach(self) -> float:
        """``max_speed / c0``: the largest Mach number so far."""
        return self._core.max_mach

    @property
    def positions(self) -> NDArray[np.float64]:
        """(N, D) fluid positions [m] (a copy)."""
        return self._core.positions

    @property
    def velocities(self) -> NDArray[np.float64]:
        """(N, D) fluid velocities [m/s] (a copy)."""
        return self._core.velocities

    @property
    def accelerations(self) -> NDArray[np.float64]:
        """(N, D) fluid accelerations at the current state [m/s²] (a copy)."""
        return self._core.accelerations

    @property
    def pressure(self) -> NDArray[np.float64]:
        """(N,) fluid pressure [Pa] (a copy)."""
        return self._core.pressure

    @property
    def density(self) -> NDArray[np.float64]:
        """(N,) fluid density [kg/m³] (a copy)."""
        return self._core.density

    @property
    def mass(self) -> NDArray[np.float64]:
        """(N,) fluid particle masses [kg per m depth in 2D, kg in 3D] (a copy)."""
        return self._core.mass

    @property
    def wall_positions(self) -> NDArray[np.float64]:
        """(M, D) wall particle positions [m] (a copy)."""
        return self._core.wall_positions

    @property
    def wall_pressure(self) -> NDArray[np.float64]:
        """(M,) Adami wall pressure at the current state [Pa] (a copy)."""
        return self._core.wall_pressure

    @property
    def damping(self) -> tuple[DampingZone, ...]:
        """The :class:`DampingZone` objects passed as ``damping``."""
        return self._damping

    @property
    def solver_params(self) -> SolverParams:
        """The :class:`rsph.SolverParams` this simulation was built with."""
        return self._core.params

    @property
    def params(self) -> dict[str, object]:
        """Every solver parameter this simulation was built with (schema order), with the
        smoothing length ``h``, the ``domain`` and the ``threads`` in use."""
        return dict(self._core.params.to_dict(), h=self.h, domain=self.domain, threads=self.threads)

    def probe(self, points: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """SPH velocity (K, D) and pressure (K,) at ``points`` (K, D), Shepard-normalised
        over fluid neighbours within 2h; NaN where there is none. With symmetry planes the
        mirror images count, and a point beyond a plane reads its mirror point (velocity
        mirrored back; docs/method.md §15)."""
        return self._core.probe(_array("points", points, 2, cols=self._dim))

    def free_surface(self) -> dict[str, NDArray[np.float64] | NDArray[np.bool_]]:
        """Free-surface detection at the current state (Marrone et al. 2010,
        ``docs/method.md`` §11), per fluid particle in id order: ``free_surface`` (N,) bool,
        ``n_x``, ``n_y`` (and ``n_z`` in 3D) (N,) outward unit normal (zero inside the fluid)
        and ``lambda`` (N,), the smallest eigenvalue of the renormalisation matrix."""
        flag, normal, lam = self._core.free_surface()
        out: dict[str, NDArray[np.float64] | NDArray[np.bool_]] = {"free_surface": flag}
        for a, name in enumerate(("n_x", "n_y", "n_z")[: self._dim]):
            out[name] = normal[:, a]
        out["lambda"] = lam
        return out

    def energies(self) -> dict[str, float]:
        """Kinetic, potential (``-Σ m g·r``) and compressible energy [J per metre depth in
        2D, J in 3D]."""
        return self._core.energies()

    def stage_times(self) -> dict[str, float]:
        """Wall time spent per stage so far [s]."""
        return self._core.stage_times()

    def heap_bytes(self) -> int:
        """Approximate bytes held by the solver."""
        return self._core.heap_bytes()

    @property
    def simd(self) -> str:
        """The neighbour loop in use: ``"avx512"``, ``"avx2"`` or ``"scalar"`` (default: AVX2
        where the CPU has it, else scalar)."""
        return self._core.simd

    def set_simd(self, name: str) -> None:
        """Run the neighbour loop ``name`` from the next step on. Speed only: every loop gives
        bitwise the same results (within the ``multiply_add`` arithmetic, a solver parameter).
        Raises :class:`ConfigError` for one this CPU lacks (with ``multiply_add="fused"`` the
        vector loops need FMA too)."""
        self._core.set_simd(name)

    def neighbor_list_stats(self) -> tuple[int, int]:
        """``(rebuilds, reuses)`` of the Verlet neighbour lists so far."""
        return self._core.neighbor_list_stats()

    def set_clock(self, time: float, n_steps: int) -> None:
        """Restore time and step count (for restarts from a saved state)."""
        self._core.set_clock(time, n_steps)


Simulation.__doc__ = (Simulation.__doc__ or "").rstrip() + "\n\n" + parameter_docs(" " * 12) + "\n"
