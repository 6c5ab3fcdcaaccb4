"""Run-folder files: Parquet snapshots and time series, VTU/PVD for ParaView, JSON metadata.

Every writer is atomic: it writes a hidden temporary file in the target's folder, flushes it
to disk and renames it over the target, so a run killed at any moment leaves each file either
complete (old or new) or absent, never half-written.

Run folder layout (see :mod:`rsph.run`)::

    meta.json                 parameters, versions, timings, the "analysis" block
    snapshots/NNNNNN.parquet  fluid particles: t, id, x, y, u, v, p, rho, m (id int64, rest f64)
    snapshots/walls.parquet   wall particles: x, y (written once)
    snapshots/index.json      [{"index", "file", "t", "n_steps", "reason"}], one per snapshot
    particles.pvd, vtk/*.vtu  the same snapshots for ParaView (vtk/walls.vtu once)
    energies.parquet          t, n_steps, kinetic, potential, compressible
    probes.parquet            long format: t, probe, x, y, u, v, p (one row per probe and time)
    figures/*.png
"""

from __future__ import annotations

import base64
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np
import polars as pl
from numpy.typing import NDArray

__all__ = [
    "SNAPSHOT_SCHEMA",
    "atomic_write",
    "read_index",
    "read_meta",
    "read_snapshot",
    "read_walls",
    "snapshot_frame",
    "snapshot_path",
    "write_json",
    "write_parquet",
    "write_pvd",
    "write_vtu",
]

SNAPSHOT_SCHEMA: dict[str, type[pl.DataType]] = {
    "t": pl.Float64,
    "id": pl.Int64,
    "x": pl.Float64,
    "y": pl.Float64,
    "u": pl.Float64,
    "v": pl.Float64,
    "p": pl.Float64,
    "rho": pl.Float64,
    "m": pl.Float64,
}


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None]) -> Path:
    """Call ``write(tmp_path)``, fsync the result and rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _write_text(path: str | os.PathLike[str], text: str) -> Path:
    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return atomic_write(path, write)


def write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Atomically write ``data`` as indented JSON."""
    return _write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def write_parquet(path: str | os.PathLike[str], frame: pl.DataFrame) -> Path:
    """Atomically write a polars frame as Parquet."""
    return atomic_write(path, lambda tmp: frame.write_parquet(tmp))


def snapshot_path(run_dir: str | os.PathLike[str], index: int) -> Path:
    return Path(run_dir) / "snapshots" / f"{index:06d}.parquet"


def snapshot_frame(
    t: float,
    positions: NDArray[np.float64],
    velocities: NDArray[np.float64],
    pressure: NDArray[np.float64],
    density: NDArray[np.float64],
    mass: NDArray[np.float64],
) -> pl.DataFrame:
    """The snapshot table (schema :data:`SNAPSHOT_SCHEMA`), rows in particle-id order."""
    n = len(positions)
    return pl.DataFrame(
        {
            "t": np.full(n, t, dtype=np.float64),
            "id": np.arange(n, dtype=np.int64),
            "x": positions[:, 0],
            "y": positions[:, 1],
            "u": velocities[:, 0],
            "v": velocities[:, 1],
            "p": pressure,
            "rho": density,
            "m": mass,
        },
        schema=SNAPSHOT_SCHEMA,
    )


def read_snapshot(path: str | os.PathLike[str]) -> pl.DataFrame:
    """One snapshot table."""
    return pl.read_parquet(path)


def read_walls(run_dir: str | os.PathLike[str]) -> pl.DataFrame:
    return pl.read_parquet(Path(run_dir) / "snapshots" / "walls.parquet")


def read_meta(run_dir: str | os.PathLike[str]) -> dict[str, Any]:
    with open(Path(run_dir) / "meta.json", encoding="utf-8") as fh:
        return json.load(fh)


def read_index(run_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Snapshot index entries whose file exists, oldest first (empty if none)."""
    path = Path(run_dir) / "snapshots" / "index.json"
    if not path.exists():
        return []
    with open(path, encoding="utf-8") as fh:
        entries = json.load(fh)
    return [e for e in entries if (Path(run_dir) / "snapshots" / e["file"]).exists()]


# -- VTK XML ------------------------------------------------------------------------------------
_VTK_TYPES = {
    np.dtype(np.float64): "Float64",
    np.dtype(np.int64): "Int64",
    np.dtype(np.uint8): "UInt8",
}


def _data_array(name: str | None, values: NDArray[Any], components: int = 1) -> str:
    """An inline binary DataArray: base64 of a UInt64 byte count followed by the raw data."""
    arr = np.ascontiguousarray(values)
    raw = arr.astype(arr.dtype.newbyteorder("<"), copy=False).tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    name_attr = f" Name={quoteattr(name)}" if name else ""
    return (
        f'<DataArray type="{_VTK_TYPES[arr.dtype]}"{name_attr} '
        f'NumberOfComponents="{components}" format="binary">{payload}</DataArray>'
    )


def write_vtu(
    path: str | os.PathLike[str],
    points: NDArray[np.float64],
    point_data: dict[str, NDArray[Any]] | None = None,
) -> Path:
    """Atomically write particles as a VTK XML UnstructuredGrid of vertex cells.

    ``points`` is (N, 2) (z = 0 is added); each ``point_data`` array is (N,) or (N, 2) (a
    vector, padded to 3 components). Binary inline encoding, UInt64 headers, little endian.
    """
    pts = np.asarray(points, dtype=np.float64)
    n = len(pts)
    xyz = np.zeros((n, 3))
    xyz[:, :2] = pts
    arrays = []
    for name, values in (point_data or {}).items():
        values = np.asarray(values)
        if values.dtype.kind == "f":
            values = values.astype(np.float64)
        elif values.dtype.kind in "iu":
            values = values.astype(np.int64)
        if values.ndim == 2:
            vec = np.zeros((n, 3), dtype=values.dtype)
            vec[:, : values.shape[1]] = values
            arrays.append(_data_array(name, vec.ravel(), 3))
        else:
            arrays.append(_data_array(name, values))
    cells = [
        _data_array("connectivity", np.arange(n, dtype=np.int64)),
        _data_array("offsets", np.arange(1, n + 1, dtype=np.int64)),
        _data_array("types", np.ones(n, dtype=np.uint8)),  # VTK_VERTEX
    ]
    text = "\n".join(
        [
            '<?xml version="1.0"?>',
            '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">',
            "<UnstructuredGrid>",
            f'<Piece NumberOfPoints="{n}" NumberOfCells="{n}">',
            "<PointData>",
            *arrays,
            "</PointData>",
            "<Points>",
            _data_array(None, xyz.ravel(), 3),
            "</Points>",
            "<Cells>",
            *cells,
            "</Cells>",
            "</Piece>",
            "</UnstructuredGrid>",
            "</VTKFile>",
            "",
        ]
    )
    return _write_text(path, text)


def write_pvd(path: str | os.PathLike[str], entries: Iterable[tuple[float, str]]) -> Path:
    """Atomically write a ParaView collection: ``(time, relative .vtu path)`` entries."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">',
        "<Collection>",
        *(f'<DataSet timestep="{t!r}" group="" part="0" file={quoteattr(f)}/>' for t, f in entries),
        "</Collection>",
        "</VTKFile>",
        "",
    ]
    return _write_text(path, "\n".join(lines))
