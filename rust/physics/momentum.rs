//! Momentum equation, pressure part (Monaghan 1992; Marrone et al. 2011,
//! doi:10.1016/j.cma.2010.12.016):
//!
//! ```text
//! Du_i/Dt |_p = −(1/ρ_i) Σ_j (p_i + p_j) ∇_i W_ij V_j
//! ```
//!
//! Multiplied by `m_i = ρ_i V_i` the pair force is `−V_i V_j (p_i + p_j) ∇_i W_ij`, antisymmetric
//! in `i ↔ j` since `∇_i W_ij = −∇_j W_ji`: linear momentum is conserved to round-off (tested).
//! Gravity `g` is added per particle; artificial viscosity in [`super::viscosity`], damping in
//! [`super::damping`]. Wall particles contribute with their Adami pressure
//! ([`crate::boundary::adami`]).

use crate::math::{Real, Vec2};

/// One neighbour's contribution `(p_i + p_j) ∇_i W_ij V_j`; the sum is multiplied by `−1/ρ_i`.
#[inline]
pub fn pressure_pair(p_i: Real, p_j: Real, grad_w: Vec2, v_j: Real) -> Vec2 {
    grad_w * ((p_i + p_j) * v_j)
}
