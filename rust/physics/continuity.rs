//! Continuity equation, velocity-divergence part (Monaghan 1992; Antuono et al. 2010,
//! doi:10.1016/j.cpc.2009.11.002):
//!
//! ```text
//! Dρ_i/Dt |_div = ρ_i Σ_j u_ij · ∇_i W_ij V_j,     u_ij = u_i − u_j,  V_j = m_j / ρ_j
//! ```
//!
//! Wall dummy particles take part with their own velocity (zero for a fixed tank), so the
//! wall compresses fluid that moves into it. The δ-term is added in
//! [`super::density_diffusion`].

use crate::math::{Real, Vec2};

/// One neighbour's contribution `u_ij · ∇_i W_ij V_j` (multiply the sum by `ρ_i`).
#[inline]
pub fn divergence_pair(u_ij: Vec2, grad_w: Vec2, v_j: Real) -> Real {
    u_ij.dot(grad_w) * v_j
}
