//! Artificial viscosity of the δ-SPH scheme (Monaghan 1992; Antuono et al. 2010,
//! doi:10.1016/j.cpc.2009.11.002; Marrone et al. 2011, doi:10.1016/j.cma.2010.12.016):
//!
//! ```text
//! Du_i/Dt |_visc = α h c0 (ρ0/ρ_i) Σ_j π_ij ∇_i W_ij V_j
//! π_ij = (u_j − u_i)·(r_j − r_i) / (|r_ij|² + ε h²),   ε = 0.01
//! ```
//!
//! `ε h²` only guards coincident particles. `π_ij = π_ji`, so `m_i` times the pair term is
//! antisymmetric and momentum is conserved (tested). For approaching particles `π_ij < 0` and
//! the pair force pushes them apart: the term only dissipates. With free-slip walls (default)
//! wall particles take no part; with no-slip they enter with Adami's `ũ_w = 2 u_w − û_w`.

use crate::math::{Real, Vec2};

/// The guard `ε` in `|r_ij|² + ε h²`.
pub const EPSILON: Real = 0.01;

/// `π_ij` for `u_ji = u_j − u_i`, `r_ji = r_j − r_i`.
#[inline]
pub fn pi_ij(u_ji: Vec2, r_ji: Vec2, r2: Real, h2: Real) -> Real {
    u_ji.dot(r_ji) / (r2 + EPSILON * h2)
}
