"""Shared geometry for the solver tests: a lattice tank with Adami wall layers and a drop.

Kept independent of ``rsph.scenarios`` so the solver tests check the core on their own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

RHO0 = 1000.0
G = 9.81


def lattice_tank(
    width: float, depth: float, dx: float, h_factor: float = 2.0, wall_top: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Fluid on the (i + 1/2) dx lattice and ceil(2h/dx) wall layers left, right and bottom."""
    layers = math.ceil(2 * h_factor)
    nx, ny = round(width / dx), round(depth / dx)
    top = wall_top if wall_top is not None else 1.5 * depth
    nyw = round(top / dx)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    fluid = np.c_[(i.ravel() + 0.5) * dx, (j.ravel() + 0.5) * dx]
    k = np.arange(layers)
    jj = np.arange(-layers, nyw)
    kk, jw = np.meshgrid(k, jj, indexing="ij")
    left = np.c_[-(kk.ravel() + 0.5) * dx, (jw.ravel() + 0.5) * dx]
    right = np.c_[width + (kk.ravel() + 0.5) * dx, (jw.ravel() + 0.5) * dx]
    kb, ib = np.meshgrid(k, np.arange(nx), indexing="ij")
    bottom = np.c_[(ib.ravel() + 0.5) * dx, -(kb.ravel() + 0.5) * dx]
    return fluid, np.vstack([left, right, bottom])


def lattice_drop(center: tuple[float, float], diameter: float, dx: float) -> NDArray[np.float64]:
    """Lattice points within the disc, mirror-symmetric about the centre lines."""
    n = math.ceil(diameter / dx) + 2
    i = np.arange(-n, n) + 0.5
    x, y = np.meshgrid(i * dx, i * dx, indexing="ij")
    inside = x**2 + y**2 <= (0.5 * diameter) ** 2
    return np.c_[x[inside] + center[0], y[inside] + center[1]]


def hydrostatic(fluid: NDArray[np.float64], depth: float) -> NDArray[np.float64]:
    return RHO0 * G * (depth - fluid[:, 1])


@pytest.fixture
def small_tank() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return lattice_tank(0.4, 0.2, 0.02)
