//! Monaghan's predictor–corrector (Monaghan 1989, J. Comput. Phys. 82, 1,
//! doi:10.1016/0021-9991(89)90032-6), in its midpoint form:
//!
//! ```text
//! predictor:  φ^{n+½} = φ^n + (Δt/2) F(φ^n)                  φ = (r, u, ρ)
//! corrector:  φ^{n+1} = φ^n + Δt F(φ^{n+½})                  (= 2 φ^{n+½,c} − φ^n)
//! ```
//!
//! with `F = (u, Du/Dt, Dρ/Dt)`: the whole right-hand side is evaluated at the predicted
//! state. Second order in `Δt`. The step evaluates the right-hand side twice; the second
//! evaluation, at the new state, is kept and opens the next step (it also fixes the next
//! `Δt`), so state and derivatives are always consistent — which is what makes a restart from
//! `(r, u, ρ)` alone bitwise identical to an uninterrupted run.

use crate::math::{Real, Vec2};
use rayon::prelude::*;

/// `out = base + dt · rate` for each component, fluid particles only.
#[allow(clippy::too_many_arguments)]
pub fn advance(
    dt: Real,
    pos: &[Vec2],
    vel: &[Vec2],
    rho: &[Real],
    pos_rate: &[Vec2],
    acc: &[Vec2],
    drho: &[Real],
    out_pos: &mut [Vec2],
    out_vel: &mut [Vec2],
    out_rho: &mut [Real],
) {
    out_pos
        .par_iter_mut()
        .zip(out_vel.par_iter_mut())
        .zip(out_rho.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((p, v), r))| {
            *p = pos[i] + pos_rate[i] * dt;
            *v = vel[i] + acc[i] * dt;
            *r = rho[i] + drho[i] * dt;
        });
}

/// In-place corrector `φ ← φ + dt · rate`.
pub fn advance_in_place(
    dt: Real,
    pos: &mut [Vec2],
    vel: &mut [Vec2],
    rho: &mut [Real],
    pos_rate: &[Vec2],
    acc: &[Vec2],
    drho: &[Real],
) {
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(rho.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((p, v), r))| {
            *p += pos_rate[i] * dt;
            *v += acc[i] * dt;
            *r += drho[i] * dt;
        });
}
