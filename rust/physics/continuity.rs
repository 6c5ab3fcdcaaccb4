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

use crate::simd::{LVec, Lane, MulAdd};

/// One neighbour's contribution `u_ij · ∇_i W_ij V_j` (the sum is multiplied by `ρ_i`), given
/// `gwv = ∇_i W_ij V_j`. Generic over the lane type: this is the code both neighbour loops run
/// (the dot product's multiply–adds in the arithmetic `M`, [`crate::simd::MulAdd`]).
#[inline(always)]
pub fn divergence_pair<M: MulAdd, L: Lane, const D: usize>(u_ij: LVec<L, D>, gwv: LVec<L, D>) -> L {
    u_ij.dot_as::<M>(gwv)
}
