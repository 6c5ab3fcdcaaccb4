//! Viscous terms of the momentum equation. Each variant is a [`ViscousTerm`]; the force pass
//! is monomorphised over it, so the choice is made once per pass, never per pair.
//!
//! **Artificial viscosity** of the δ-SPH scheme ([`Artificial`]; Monaghan 1992; Antuono et al.
//! 2010, doi:10.1016/j.cpc.2009.11.002; Marrone et al. 2011, doi:10.1016/j.cma.2010.12.016):
//!
//! ```text
//! Du_i/Dt |_visc = α h c0 (ρ0/ρ_i) Σ_j π_ij ∇_i W_ij V_j
//! π_ij = (u_j − u_i)·(r_j − r_i) / (|r_ij|² + ε h²) = u_ij·r_ij / (|r_ij|² + ε h²),   ε = 0.01
//! ```
//!
//! `ε h²` only guards coincident particles. `π_ij = π_ji`, so `m_i` times the pair term is
//! antisymmetric and momentum is conserved (tested). For approaching particles `π_ij < 0` and
//! the pair force pushes them apart: the term only dissipates. With free-slip walls (default)
//! wall particles take no part ([`Inviscid`] for the wall pairs); with no-slip they enter with
//! Adami's `ũ_w = 2 u_w − û_w`.
//!
//! **Laminar viscosity** ([`Laminar`]; Morris, Fox & Zhu 1997, J. Comput. Phys. 136, 214,
//! doi:10.1006/jcph.1997.5776, eq. 8) with a constant dynamic viscosity `μ` [Pa·s]:
//!
//! ```text
//! Du_i/Dt |_visc = Σ_j m_j (μ_i + μ_j) r_ij·∇_i W_ij / (ρ_i ρ_j (|r_ij|² + ε h²)) u_ij
//!                = (2μ/ρ_i) Σ_j F_ij V_j |r_ij|² / (|r_ij|² + ε h²) u_ij        (μ_i = μ_j = μ)
//! ```
//!
//! with `F_ij = W'/r` (so `r_ij·∇_i W_ij = F_ij |r_ij|²`) and `V_j = m_j/ρ_j`. The pair force
//! `m_i ×` term is antisymmetric (`u_ij = −u_ji`), so momentum is conserved; `F_ij < 0`, so it
//! pulls `u_i` towards `u_j`. For `ε → 0` it is the SPH estimate of `ν ∇²u`. It needs the
//! viscous time-step limit `Δt ≤ 0.125 h² ρ0/μ` ([`crate::integrator::timestep`]). With
//! no-slip walls the wall particles enter with `ũ_w`, as for the artificial viscosity.

use crate::math::Real;
use crate::simd::{LVec, Lane, MulAdd, Separate};

/// The guard `ε` in `|r_ij|² + ε h²`.
pub const EPSILON: Real = 0.01;

/// `π_ij` for `u_ji = u_j − u_i`, `r_ji = r_j − r_i` (equally `u_ij`, `r_ij`).
#[inline(always)]
pub fn pi_ij<L: Lane, const D: usize>(u_ji: LVec<L, D>, r_ji: LVec<L, D>, r2: L, eps_h2: L) -> L {
    pi_ij_as::<Separate, L, D>(u_ji, r_ji, r2, eps_h2)
}

/// [`pi_ij`] with the dot product's multiply–adds in the arithmetic `M` ([`MulAdd`]).
#[inline(always)]
pub fn pi_ij_as<M: MulAdd, L: Lane, const D: usize>(
    u_ji: LVec<L, D>,
    r_ji: LVec<L, D>,
    r2: L,
    eps_h2: L,
) -> L {
    u_ji.dot_as::<M>(r_ji) / (r2 + eps_h2)
}

/// A viscous pair term, split by direction (see [`super::momentum::pair_force`]).
pub trait ViscousTerm: Copy + Send + Sync {
    /// Whether the term has a part along `u_ij` ([`ViscousTerm::along_velocity`]).
    const ALONG_VELOCITY: bool;
    /// The coefficient `c` of the viscous force `c ∇_i W_ij V_j` (before `÷ ρ_i`)
    /// ([`ViscousTerm::along_gradient_as`] with [`Separate`] multiply–adds).
    #[inline(always)]
    fn along_gradient<L: Lane, const D: usize>(
        &self,
        u_ij: LVec<L, D>,
        r_ij: LVec<L, D>,
        r2: L,
    ) -> L {
        self.along_gradient_as::<Separate, L, D>(u_ij, r_ij, r2)
    }
    /// [`ViscousTerm::along_gradient`] with its multiply–adds in the arithmetic `M`.
    fn along_gradient_as<M: MulAdd, L: Lane, const D: usize>(
        &self,
        u_ij: LVec<L, D>,
        r_ij: LVec<L, D>,
        r2: L,
    ) -> L;
    /// The coefficient `c_u` of the viscous force `c_u u_ij` (before `÷ ρ_i`), given
    /// `fv = (W'/r) V_j` (zero where [`ViscousTerm::ALONG_VELOCITY`] is false).
    fn velocity_coefficient<L: Lane>(&self, r2: L, fv: L) -> L;
    /// The viscous force along `u_ij`, `c_u u_ij` (before `÷ ρ_i`).
    #[inline(always)]
    fn along_velocity<L: Lane, const D: usize>(
        &self,
        u_ij: LVec<L, D>,
        r2: L,
        fv: L,
    ) -> LVec<L, D> {
        u_ij * self.velocity_coefficient(r2, fv)
    }
}

/// No viscous interaction (wall pairs with free slip).
#[derive(Debug, Clone, Copy)]
pub struct Inviscid;

impl ViscousTerm for Inviscid {
    const ALONG_VELOCITY: bool = false;
    #[inline(always)]
    fn along_gradient_as<M: MulAdd, L: Lane, const D: usize>(
        &self,
        _: LVec<L, D>,
        _: LVec<L, D>,
        _: L,
    ) -> L {
        L::splat(0.0)
    }
    #[inline(always)]
    fn velocity_coefficient<L: Lane>(&self, _: L, _: L) -> L {
        L::splat(0.0)
    }
}

/// Artificial viscosity: `c = α h c0 ρ0 π_ij`.
#[derive(Debug, Clone, Copy)]
pub struct Artificial {
    /// `α h c0 ρ0`.
    pub coef: Real,
    /// `ε h²`.
    pub eps_h2: Real,
}

impl Artificial {
    /// The term for `α`, `h`, `c0`, `ρ0`.
    pub fn new(alpha: Real, h: Real, c0: Real, rho0: Real) -> Self {
        Self {
            coef: alpha * h * c0 * rho0,
            eps_h2: EPSILON * (h * h),
        }
    }
}

impl ViscousTerm for Artificial {
    const ALONG_VELOCITY: bool = false;
    #[inline(always)]
    fn along_gradient_as<M: MulAdd, L: Lane, const D: usize>(
        &self,
        u_ij: LVec<L, D>,
        r_ij: LVec<L, D>,
        r2: L,
    ) -> L {
        L::splat(self.coef) * pi_ij_as::<M, L, D>(u_ij, r_ij, r2, L::splat(self.eps_h2))
    }
    #[inline(always)]
    fn velocity_coefficient<L: Lane>(&self, _: L, _: L) -> L {
        L::splat(0.0)
    }
}

/// Laminar viscosity (Morris et al. 1997): the force along `u_ij`,
/// `2μ F_ij V_j |r_ij|² / (|r_ij|² + ε h²) u_ij` (before `÷ ρ_i`).
#[derive(Debug, Clone, Copy)]
pub struct Laminar {
    /// `2μ` [Pa·s].
    pub two_mu: Real,
    /// `ε h²`.
    pub eps_h2: Real,
}

impl Laminar {
    /// The term for dynamic viscosity `μ` [Pa·s] and smoothing length `h`.
    pub fn new(mu: Real, h: Real) -> Self {
        Self {
            two_mu: 2.0 * mu,
            eps_h2: EPSILON * (h * h),
        }
    }
}

impl ViscousTerm for Laminar {
    const ALONG_VELOCITY: bool = true;
    #[inline(always)]
    fn along_gradient_as<M: MulAdd, L: Lane, const D: usize>(
        &self,
        _: LVec<L, D>,
        _: LVec<L, D>,
        _: L,
    ) -> L {
        L::splat(0.0)
    }
    #[inline(always)]
    fn velocity_coefficient<L: Lane>(&self, r2: L, fv: L) -> L {
        L::splat(self.two_mu) * fv * r2 / (r2 + L::splat(self.eps_h2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;

    /// A hand computation: h = 0.02, so ε h² = 4e-6; r_ij = (0.01, 0), r² = 1e-4;
    /// u_ij = (0.3, −0.1); F V_j = −2.5e3 (any value; W'/r · V_j).
    #[test]
    fn artificial_and_laminar_pair_terms_match_hand_computation() {
        let (h, fv, r2) = (0.02, -2.5e3, 1e-4);
        let u: LVec<Real, 2> = Vec2::new(0.3, -0.1).into();
        let r: LVec<Real, 2> = Vec2::new(0.01, 0.0).into();
        // Artificial, α = 0.02, c0 = 30, ρ0 = 1000: coef = 0.02·0.02·30·1000 = 12;
        // π = u·r / (r² + εh²) = 0.003 / 1.04e-4 = 28.846153…; c = 12 π = 346.153846…
        let a = Artificial::new(0.02, h, 30.0, 1000.0);
        let c = a.along_gradient(u, r, r2);
        assert!((c - 12.0 * 0.003 / 1.04e-4).abs() < 1e-12 * c.abs());
        assert!((c - 346.153_846_153_846).abs() < 1e-9);
        // Laminar, μ = 1e-3: 2μ F V r²/(r² + εh²) = 2e-3 · (−2.5e3) · 1e-4/1.04e-4
        // = −4.807692307…; times u_ij = (−1.4423076…, 0.4807692…).
        let l = Laminar::new(1e-3, h);
        assert_eq!(l.along_gradient(u, r, r2), 0.0);
        let f = l.along_velocity(u, r2, fv);
        let s = -5.0 / 1.04;
        assert!((f.0[0] - 0.3 * s).abs() < 1e-14 && (f.0[1] + 0.1 * s).abs() < 1e-14);
        assert!((f.0[0] + 1.442_307_692_307_69).abs() < 1e-12);
        // Morris et al.'s own form, m_j (μ_i + μ_j) r_ij·∇W / (ρ_i ρ_j (r² + εh²)) u_ij, with
        // ρ_i = ρ_j = 1000, m_j = ρ_j V_j, is this divided by ρ_i.
        let (rho, v_j) = (1000.0, 1e-4);
        let f_ij = fv / v_j;
        let morris = (rho * v_j) * (2.0e-3) * (f_ij * r2) / (rho * rho * (r2 + 4e-6)) * 0.3;
        assert!((morris - f.0[0] / rho).abs() < 1e-15);
    }

    /// The laminar term summed over a regular lattice (h = 2 dx, full support) is the SPH
    /// Laplacian: `(1/ρ) Σ_j 2μ F_ij V_j |r|²/(|r|² + εh²) u_ij = ν ∇²u`. For `u = (y², 0)`
    /// (`∇²u_x = 2`) it must give `2ν` times the lattice moment
    /// `−Σ_j V_j F_ij y_ij² |r|²/(|r|² + εh²)`, which is 0.9849 on this lattice (0.9992
    /// without the guard: the `εh²` of Morris et al. lowers the viscosity by 1.5 %; computed
    /// independently with numpy); for a linear shear `u = (y, 0)` it must give 0 (odd terms
    /// cancel on the symmetric lattice), and no `y` component for either.
    #[test]
    fn laminar_term_on_a_lattice_is_nu_times_the_laplacian() {
        use crate::kernel::WendlandC2;
        let (dx, rho, mu) = (0.01, 1000.0, 2.0);
        let nu = mu / rho;
        let k = WendlandC2::new(2.0 * dx);
        let l = Laminar::new(mu, 2.0 * dx);
        let vol = dx * dx;
        let laplacian = |u: &dyn Fn(Real) -> Real| {
            let (y_i, mut f) = (0.3, Vec2::ZERO);
            for a in -6i32..=6 {
                for b in -6i32..=6 {
                    let r_ij = Vec2::new(-(a as Real) * dx, -(b as Real) * dx);
                    let r2 = r_ij.length_squared();
                    if r2 == 0.0 || r2 >= 16.0 * dx * dx {
                        continue;
                    }
                    let fv = k.derivative_over_r_inside(r2.sqrt()) * vol;
                    let u_ij = Vec2::new(u(y_i) - u(y_i + b as Real * dx), 0.0);
                    let t = l.along_velocity(u_ij.into(), r2, fv);
                    f += Vec2::new(t.0[0], t.0[1]);
                }
            }
            f / rho
        };
        let quad = laplacian(&|y| y * y);
        let ratio = quad.x / (2.0 * nu);
        assert!((ratio - 0.9849).abs() < 2e-4, "ratio {ratio}");
        assert_eq!(quad.y, 0.0);
        let lin = laplacian(&|y| y);
        assert!(lin.x.abs() < 1e-12 * nu / dx && lin.y == 0.0, "{lin:?}");
    }
}
