//! Momentum equation, pressure part, and the assembled pair force (Monaghan 1992; Marrone et
//! al. 2011, doi:10.1016/j.cma.2010.12.016):
//!
//! ```text
//! Du_i/Dt |_p = −(1/ρ_i) Σ_j (p_i + p_j) ∇_i W_ij V_j
//! ```
//!
//! Multiplied by `m_i = ρ_i V_i` the pair force is `−V_i V_j (p_i + p_j) ∇_i W_ij`, antisymmetric
//! in `i ↔ j` since `∇_i W_ij = −∇_j W_ji`: linear momentum is conserved to round-off (tested).
//! Gravity `g` is added per particle; viscosity in [`super::viscosity`], damping in
//! [`super::damping`]. Wall particles contribute with their Adami pressure
//! ([`crate::boundary::adami`]).
//!
//! [`pair_force`] sums pressure and viscosity of one pair in one vector: a viscous term along
//! `∇_i W_ij` (artificial viscosity) shares the product with the pressure,
//! `∇_i W_ij V_j (c_visc − (p_i + p_j))`; one along `u_ij` (laminar) is added to it.

use super::viscosity::ViscousTerm;
use crate::simd::{LVec, Lane, MulAdd};

/// One neighbour's pressure and viscous force, before the division by `ρ_i`:
/// `∇_i W_ij V_j (c_visc − (p_i + p_j)) [+ c_u u_ij]`, given `gwv = ∇_i W_ij V_j`,
/// `u_ij`, `r_ij`, `|r_ij|²` and `fv = (W'/r) V_j`; the part along `u_ij` is added as
/// `M::mul_add(u_ij, c_u, f)` per component ([`MulAdd`]), as are the viscous dot products.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn pair_force<M: MulAdd, L: Lane, const D: usize, V: ViscousTerm>(
    visc: &V,
    gwv: LVec<L, D>,
    p_i: L,
    p_j: L,
    u_ij: LVec<L, D>,
    r_ij: LVec<L, D>,
    r2: L,
    fv: L,
) -> LVec<L, D> {
    let f = gwv * (visc.along_gradient_as::<M, L, D>(u_ij, r_ij, r2) - (p_i + p_j));
    if V::ALONG_VELOCITY {
        let c_u = visc.velocity_coefficient(r2, fv);
        LVec(std::array::from_fn(|k| M::mul_add(u_ij.0[k], c_u, f.0[k])))
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D3;
    use crate::kernel::{Kernel, WendlandC2};
    use crate::math::Real;
    use crate::physics::density_diffusion::{Antuono, DiffusionTerm};
    use crate::physics::viscosity::{Artificial, Laminar};
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// A jittered 3D lattice with random fields: (r, u, p, ρ, V, ½∇ρ) per point.
    #[allow(clippy::type_complexity)]
    fn cloud3(seed: u64) -> Vec<([Real; 3], [Real; 3], Real, Real, Real, [Real; 3])> {
        let dx = 0.01;
        let mut rng = SmallRng::seed_from_u64(seed);
        let mut out = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..6 {
                    let mut u = || rng.random::<Real>() - 0.5;
                    let r = [
                        i as Real * dx + 0.5 * dx * u(),
                        j as Real * dx + 0.5 * dx * u(),
                        k as Real * dx + 0.5 * dx * u(),
                    ];
                    let vel = [u(), u(), u()];
                    let rho = 1000.0 + 10.0 * u();
                    let p = 900.0 * (rho - 1000.0);
                    let vol = dx * dx * dx * (1.0 + 0.2 * u());
                    let hg = [50.0 * u(), 50.0 * u(), 50.0 * u()];
                    out.push((r, vel, p, rho, vol, hg));
                }
            }
        }
        out
    }

    /// The pair terms instantiated in 3D (`D = 3`, dimkern's `WendlandC2<D3>`): the momentum
    /// contributions of every pair cancel (`V_i f_ij + V_j f_ji = 0`: pressure, artificial and
    /// laminar viscosity), so do the δ-term's mass contributions (`V_i d_ij + V_j d_ji = 0`),
    /// to round-off (1e-13 of the pair's scale), and the cloud's totals to 1e-12.
    #[test]
    fn pair_terms_in_3d_conserve_momentum_and_mass() {
        let k = <WendlandC2<D3> as Kernel<D3>>::new(0.02);
        let art = Artificial::new(0.02, 0.02, 30.0, 1000.0);
        let lam = Laminar::new(0.5, 0.02);
        let c = cloud3(3);
        let v = |a: [Real; 3]| LVec::<Real, 3>(a);
        let term = |i: usize, j: usize| {
            let (ri, ui, pi, rhoi, _, hgi) = c[i];
            let (rj, uj, pj, rhoj, vj, hgj) = c[j];
            let r_ij = v(ri) - v(rj);
            let r2 = r_ij.dot(r_ij);
            let fv = k.derivative_over_r_inside(r2.sqrt()) * vj;
            let gwv = r_ij * fv;
            let u_ij = v(ui) - v(uj);
            let fa =
                pair_force::<crate::simd::Separate, _, 3, _>(&art, gwv, pi, pj, u_ij, r_ij, r2, fv);
            let fl =
                pair_force::<crate::simd::Separate, _, 3, _>(&lam, gwv, pi, pj, u_ij, r_ij, r2, fv);
            let d = Antuono::pair(rhoi, rhoj, v(hgi), v(hgj), r_ij, fv);
            (r2, fa, fl, d)
        };
        let (mut total, mut scale, mut pairs) = ([0.0; 3], 0.0, 0);
        for i in 0..c.len() {
            for j in 0..c.len() {
                let (r2, fa, fl, d) = term(i, j);
                if i == j || r2 >= k.support_sq() {
                    continue;
                }
                pairs += 1;
                let (_, ba, bl, e) = term(j, i);
                let (vi, vj) = (c[i].4, c[j].4);
                for a in 0..3 {
                    for (x, y) in [(fa.0[a], ba.0[a]), (fl.0[a], bl.0[a])] {
                        let s = (vi * x).abs() + (vj * y).abs();
                        assert!((vi * x + vj * y).abs() <= 1e-13 * s, "{i},{j}: {x} {y}");
                    }
                    total[a] += vi * (fa.0[a] + fl.0[a]);
                    scale += (vi * fa.0[a]).abs() + (vi * fl.0[a]).abs();
                }
                let s = (vi * d).abs() + (vj * e).abs();
                assert!(
                    (vi * d + vj * e).abs() <= 1e-13 * s.max(1e-300),
                    "{i},{j}: {d} {e}"
                );
            }
        }
        assert!(pairs > 10_000, "{pairs} pairs");
        for t in total {
            assert!(t.abs() < 1e-12 * scale, "momentum residual {t} of {scale}");
        }
    }
}
