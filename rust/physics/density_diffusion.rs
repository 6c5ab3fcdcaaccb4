//! Density diffusion ("δ-term") of the continuity equation. Each variant is a
//! [`DiffusionTerm`]; the force pass is monomorphised over it, so the choice is made once per
//! pass, never per pair.
//!
//! **Antuono et al. (2010)** with renormalised density gradients ([`Antuono`];
//! doi:10.1016/j.cpc.2009.11.002; Marrone et al. 2011, doi:10.1016/j.cma.2010.12.016):
//!
//! ```text
//! Dρ_i/Dt |_δ = δ h c0 D_i
//! D_i   = 2 Σ_j ψ_ij (r_j − r_i) · ∇_i W_ij V_j / |r_ij|²
//! ψ_ij  = (ρ_j − ρ_i) − ½ (⟨∇ρ⟩ᴸ_i + ⟨∇ρ⟩ᴸ_j) · (r_j − r_i)
//! ```
//!
//! `⟨∇ρ⟩ᴸ` is the renormalised gradient of [`super::renormalisation`]. The sum runs over fluid
//! neighbours only (docs/method.md §2): wall densities come from the extrapolated wall pressure, whose
//! hydrostatic part the δ-term must not diffuse. `ψ_ij = −ψ_ji` and the geometric factor is
//! symmetric, so `Σ_i V_i D_i = 0` and the term conserves mass exactly (tested).
//!
//! Why the gradient correction matters: without it, `ψ_ij = ρ_j − ρ_i` diffuses the
//! hydrostatic density stratification itself, so a still tank drifts; with it, ψ vanishes for
//! any linear density field and only the noise is diffused.
//!
//! **Molteni & Colagrossi (2009)** ([`MolteniColagrossi`]; Comput. Phys. Commun. 180, 861,
//! doi:10.1016/j.cpc.2008.12.004): the same sum with `ψ_ij = ρ_j − ρ_i`. Cheaper (no gradient
//! pass), but it diffuses the hydrostatic stratification too: next to a free surface the
//! pair sum of a linear density profile does not vanish, so a still tank's density drifts
//! slowly (the Antuono correction exists for that reason).
//!
//! **None** ([`NoDiffusion`]): no term; plain weakly compressible SPH, with the pressure
//! noise that the δ-term exists to damp.
//!
//! Executed form: with `F_ij = W'(r)/r` (so `∇_i W_ij = F_ij r_ij`), `(r_j − r_i)·∇_i W_ij =
//! −F_ij |r_ij|²`, hence the pair term is `−2 ψ_ij F_ij V_j` — no division by `|r_ij|²` and no
//! dot product in the hot loop. The pair functions return `ψ_ij F_ij V_j`; [`rate`] applies
//! `−2 δ h c0` to the sum (scaling by −2 is exact). The records hold `½⟨∇ρ⟩ᴸ` (halving is
//! exact), so `ψ_ij = (ρ_j − ρ_i) + (½⟨∇ρ⟩ᴸ_i + ½⟨∇ρ⟩ᴸ_j) · r_ij`.

use crate::math::Real;
use crate::simd::{LVec, Lane, MulAdd, Separate};

/// A density-diffusion pair term `ψ_ij F_ij V_j` (see the module doc).
pub trait DiffusionTerm: Copy + Send + Sync {
    /// Whether there is a term at all ([`NoDiffusion`]: no).
    const ACTIVE: bool = true;
    /// Whether the term needs the renormalised density gradient (the gradient pass).
    const NEEDS_GRADIENT: bool;
    /// `ψ_ij F_ij V_j` for `fv = F_ij V_j`, `r_ij = r_i − r_j`, half gradients `½⟨∇ρ⟩ᴸ`
    /// ([`DiffusionTerm::pair_as`] with [`Separate`] multiply–adds).
    #[inline(always)]
    fn pair<L: Lane, const D: usize>(
        rho_i: L,
        rho_j: L,
        half_grad_i: LVec<L, D>,
        half_grad_j: LVec<L, D>,
        r_ij: LVec<L, D>,
        fv: L,
    ) -> L {
        Self::pair_as::<Separate, L, D>(rho_i, rho_j, half_grad_i, half_grad_j, r_ij, fv)
    }
    /// [`DiffusionTerm::pair`] with the multiply–adds of its dot product in the arithmetic
    /// `M` ([`MulAdd`]).
    fn pair_as<M: MulAdd, L: Lane, const D: usize>(
        rho_i: L,
        rho_j: L,
        half_grad_i: LVec<L, D>,
        half_grad_j: LVec<L, D>,
        r_ij: LVec<L, D>,
        fv: L,
    ) -> L;
}

/// Antuono et al. (2010): `ψ_ij` with the renormalised gradient correction.
#[derive(Debug, Clone, Copy)]
pub struct Antuono;

impl DiffusionTerm for Antuono {
    const NEEDS_GRADIENT: bool = true;
    #[inline(always)]
    fn pair_as<M: MulAdd, L: Lane, const D: usize>(
        rho_i: L,
        rho_j: L,
        half_grad_i: LVec<L, D>,
        half_grad_j: LVec<L, D>,
        r_ij: LVec<L, D>,
        fv: L,
    ) -> L {
        let psi = (rho_j - rho_i) + (half_grad_i + half_grad_j).dot_as::<M>(r_ij);
        psi * fv
    }
}

/// Molteni & Colagrossi (2009): `ψ_ij = ρ_j − ρ_i`, no gradient correction.
#[derive(Debug, Clone, Copy)]
pub struct MolteniColagrossi;

impl DiffusionTerm for MolteniColagrossi {
    const NEEDS_GRADIENT: bool = false;
    #[inline(always)]
    fn pair_as<M: MulAdd, L: Lane, const D: usize>(
        rho_i: L,
        rho_j: L,
        _: LVec<L, D>,
        _: LVec<L, D>,
        _: LVec<L, D>,
        fv: L,
    ) -> L {
        (rho_j - rho_i) * fv
    }
}

/// No density diffusion: `Dρ_i/Dt |_δ = 0` (the pair sum is never formed into a rate).
#[derive(Debug, Clone, Copy)]
pub struct NoDiffusion;

impl DiffusionTerm for NoDiffusion {
    const ACTIVE: bool = false;
    const NEEDS_GRADIENT: bool = false;
    #[inline(always)]
    fn pair_as<M: MulAdd, L: Lane, const D: usize>(
        _: L,
        _: L,
        _: LVec<L, D>,
        _: LVec<L, D>,
        _: LVec<L, D>,
        _: L,
    ) -> L {
        L::splat(0.0)
    }
}

/// `Dρ_i/Dt |_δ = δ h c0 · (−2 Σ_j ψ_ij F_ij V_j)` from the pair sum.
#[inline(always)]
pub fn rate(delta_h_c0: Real, pair_sum: Real) -> Real {
    delta_h_c0 * (-2.0 * pair_sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;

    /// Hand computation: ρ_i = 1000, ρ_j = 1002, ½∇ρ_i = (10, −4), ½∇ρ_j = (6, 2),
    /// r_ij = (0.01, 0.005), F V_j = −3e3.
    #[test]
    fn pair_terms_match_hand_computation() {
        let (rho_i, rho_j, fv) = (1000.0, 1002.0, -3e3);
        let hg_i: LVec<Real, 2> = Vec2::new(10.0, -4.0).into();
        let hg_j: LVec<Real, 2> = Vec2::new(6.0, 2.0).into();
        let r: LVec<Real, 2> = Vec2::new(0.01, 0.005).into();
        // Antuono: ψ = 2 + (16, −2)·(0.01, 0.005) = 2 + 0.16 − 0.01 = 2.15; ψ F V = −6450.
        let a = Antuono::pair(rho_i, rho_j, hg_i, hg_j, r, fv);
        assert!((a + 6450.0).abs() < 1e-9, "{a}");
        // Molteni–Colagrossi: ψ = 2; ψ F V = −6000.
        let m = MolteniColagrossi::pair(rho_i, rho_j, hg_i, hg_j, r, fv);
        assert_eq!(m, -6000.0);
        assert_eq!(NoDiffusion::pair(rho_i, rho_j, hg_i, hg_j, r, fv), 0.0);
        // Rate: δ h c0 = 0.1 · 0.02 · 30 = 0.06; −2 · 0.06 · (−6450) = 774.
        assert!((rate(0.06, a) - 774.0).abs() < 1e-9);
        // The factored form is the textbook 2 ψ (r_j − r_i)·∇_i W V_j / |r_ij|², ∇_i W = F r_ij:
        let (f, v_j) = (fv / 1e-4, 1e-4);
        let r_ij = Vec2::new(0.01, 0.005);
        let textbook = 2.0 * 2.15 * (-r_ij).dot(r_ij * f) * v_j / r_ij.length_squared();
        assert!((textbook - (-2.0 * a)).abs() < 1e-9 * textbook.abs());
        // Antuono's ψ vanishes for a linear density field (ρ_j − ρ_i = ∇ρ·(r_j − r_i) with
        // the exact gradient at both ends); Molteni–Colagrossi's does not.
        let g = Vec2::new(30.0, -50.0);
        let drho = g.dot(-r_ij);
        let hg: LVec<Real, 2> = (g * 0.5).into();
        assert!(Antuono::pair(rho_i, rho_i + drho, hg, hg, r, fv).abs() < 1e-9);
        assert!(MolteniColagrossi::pair(rho_i, rho_i + drho, hg, hg, r, fv).abs() > 1.0);
    }
}
