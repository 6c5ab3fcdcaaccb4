//! Particle shifting of δ⁺-SPH (docs/method.md §12; Sun, Colagrossi, Marrone & Zhang 2017,
//! Comput. Methods Appl. Mech. Eng. 315, 25, doi:10.1016/j.cma.2016.10.028).
//!
//! At the end of each step (the integrator's `post_step` hook, [`crate::integrator`]) every
//! fluid particle is moved by
//!
//! ```text
//! δr_i = −CFL · Ma · (2h)² Σ_j [1 + R (W_ij / W(Δx))ⁿ] ∇_i W_ij m_j / (ρ_i + ρ_j)
//!      = −4 h Δt |u|_max Σ_j [ … ]                      (CFL · Ma = Δt |u|_max / h)
//! ```
//!
//! over its neighbours in the support (fluid, periodic images and wall dummies), `R = 0.2`,
//! `n = 4` (Sun et al. 2017, Eq. 7 and below; `R` is `shifting_r`), with the step's own `Δt`
//! and the largest fluid speed `|u|_max` at the new state (an exact reduction). The first term
//! pushes particles from crowded to sparse places (a Fickian diffusion of the particle
//! concentration); the second repels particles closer than `Δx` (Monaghan's anti-clustering
//! term). `m_j / (ρ_i + ρ_j)` is the published volume factor (about `V_j / 2`; see
//! docs/method.md §12 for why it is kept).
//!
//! Near the free surface the support is cut, `Σ_j ∇_i W_ij V_j` points into the fluid, and the
//! bare shift would pull surface particles inwards. So, with the free-surface detection of
//! [`crate::free_surface`] (Marrone et al. 2010) run on the same sums:
//!
//! ```text
//! λ_i < λ_iso = 0.4                            δr_i = 0              (splash, thin jet: the
//!                                                                     shift would extrapolate)
//! i at the surface, or within 2h of one        δr_i ← (I − n_i ⊗ n_i) δr_i   (tangential)
//! otherwise                                    δr_i
//! ```
//!
//! with `n_i` the particle's own outward direction `−A_i⁻¹ Σ_j ∇_i W_ij V_j` (normalised;
//! where it is zero the shift is zero). Then the cap `|δr_i| ≤ C_max |u|_max Δt`
//! (`shifting_max`, default ½: Sun et al. 2019's `|δu| ≤ |u|_max / 2`, Comput. Methods Appl.
//! Mech. Eng. 348, 912). Optionally (`shifting_correction`) density and velocity are moved
//! with the particle to first order, `ρ_i += ⟨∇ρ⟩ᴸ_i · δr_i`, `u_i += ⟨∇u⟩ᴸ_i δr_i`, with the
//! renormalised gradients of the same pass (`L_i = I` where `A_i` fails the conditioning test
//! of [`crate::physics::renormalisation`]); Sun et al. 2017 leave them uncorrected.
//!
//! **Where the sums are taken.** The sums (and the detection, and the surface rule) are those
//! of the integrator's last stage of the step (the predictor–corrector's midpoint state
//! `φ^{n+1/2}`, RK4's `φ^n + Δt k3` at `t^{n+1}`): they are summed in the gradient pass of that
//! evaluation ([`crate::forces::evaluate_last_stage`], [`stage_pass`]), which already walks
//! the same neighbour lists over the same pairs for `A_i` (the pass's own sums are bitwise
//! those of [`crate::forces::gradient_pass`]). What is left for the end of the step is a
//! per-particle scale, cap and add ([`post_step`]): no extra neighbour pass. The shift of a
//! step is therefore summed at a state half a step (PC) or `O(Δt²)` (RK4) from `φ^{n+1}`
//! where it is added: a small difference in a first-order correction, as in codes that add
//! the shift to the step's position update (e.g. DualSPHysics).
//!
//! Every sum is a per-particle gather over the neighbour list in its canonical (id) order,
//! and the only reduction (`|u|_max`) is exact: results are bitwise the same for any thread
//! count and neighbour loop (scalar, AVX2, AVX-512). The shift is summed and applied within
//! the step, so a restart after a shifted step is bitwise exact.

use crate::dim::{Dim, Dims, FixedArray, Matrix, Vector, VectorOf};
use crate::forces::{self, Model, Workspace};
use crate::free_surface::{self, outward_normal};
use crate::integrator::{timestep, Stepper};
use crate::kernel::Kernel;
use crate::lanes::{self, Neighbour, PairGeometry, PairTerms};
use crate::math::Real;
use crate::params::{DensityDiffusion, Shifting};
use crate::physics::renormalisation::{self, correction_matrix_given};
use crate::simd::{Lane, MulAdd, Separate};
use rayon::prelude::*;
use std::time::Instant;

/// Exponent `n` of the anti-clustering term (Sun et al. 2017).
pub const EXPONENT: i32 = 4;
/// `λ_i` below which a particle is not shifted (too few neighbours for the shift to mean a
/// concentration gradient).
pub const LAMBDA_ISOLATED: Real = 0.4;

/// What the shifting sums say about one particle before the surface rule.
#[derive(Debug, Clone, Copy, Default)]
struct Sums<const N: usize>
where
    Dims<N>: Dim,
{
    /// `Σ_j [1 + R (W_ij/W(Δx))ⁿ] ∇_i W_ij m_j / (ρ_i + ρ_j)` (the shift before its scale,
    /// the surface rule and the cap).
    shift: VectorOf<N>,
    /// Outward direction (zero where undefined).
    normal: VectorOf<N>,
    /// Smallest eigenvalue of `A_i`.
    lambda: Real,
    /// At the free surface (Marrone et al. 2010).
    surface: bool,
}

/// The renormalised gradients of the correction for one particle.
#[derive(Debug, Clone, Copy)]
struct Grads<const N: usize>
where
    Dims<N>: Dim,
{
    /// `⟨∇ρ⟩ᴸ_i`.
    grad_rho: VectorOf<N>,
    /// `⟨∇u_a⟩ᴸ_i` for each velocity component `a`.
    grad_u: [VectorOf<N>; N],
}

impl<const N: usize> Default for Grads<N>
where
    Dims<N>: Dim,
{
    fn default() -> Self {
        Self {
            grad_rho: VectorOf::<N>::ZERO,
            grad_u: [VectorOf::<N>::ZERO; N],
        }
    }
}

/// What the last stage evaluation of a step leaves for that step's shift, per fluid storage
/// slot, and the buffers of the pass (kept, so that a step allocates nothing). Held by the
/// [`Workspace`].
#[derive(Debug, Clone, Default)]
pub struct Pending<const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// The sums (the shift before its scale `−4 h Δt |u|_max`, the surface rule and the
    /// cap).
    sums: Vec<Sums<N>>,
    /// Near the free surface (the rule's tangential case).
    near: Vec<bool>,
    /// The correction's gradients (empty without `shifting_correction`).
    grads: Vec<Grads<N>>,
}

impl<const N: usize> Pending<N>
where
    Dims<N>: Dim,
{
    /// Applies a storage permutation (slot `k` now holds what slot `perm[k]` held).
    pub(crate) fn permute(&mut self, perm: &[u32]) {
        fn gather<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            if v.len() == perm.len() {
                *v = perm.iter().map(|&k| v[k as usize]).collect();
            }
        }
        gather(&mut self.sums, perm);
        gather(&mut self.near, perm);
        gather(&mut self.grads, perm);
    }

    /// Bytes held (capacity).
    pub(crate) fn heap_bytes(&self) -> usize {
        self.grads.capacity() * std::mem::size_of::<Grads<N>>()
            + self.sums.capacity() * std::mem::size_of::<Sums<N>>()
            + self.near.capacity()
    }
}

/// The last stage gradient pass's pair term for particle `i`: [`renormalisation::gradient_pair`]
/// (the `D(D+1)/2` entries of `−A_i` and `Σ (ρ_j − ρ_i) ∇_i W_ij V_j`), then
/// `g_i = Σ ∇_i W_ij V_j` and `S_i = Σ [1 + R (W_ij/W(Δx))⁴] ∇_i W_ij V_j ρ_j / (ρ_i + ρ_j)`
/// (2D: `[A_xx, A_xy, A_yy, ∇ρ_x, ∇ρ_y, g_x, g_y, S_x, S_y]`).
#[derive(Debug, Clone, Copy)]
struct ShiftTerms<K, const N: usize>
where
    Dims<N>: Dim,
{
    k: K,
    inv_w_dx: Real,
    r_coef: Real,
    rho: Real,
    vel: VectorOf<N>,
}

impl<K: Kernel<Dims<N>>, const N: usize> ShiftTerms<K, N>
where
    Dims<N>: Dim,
{
    /// Writes the terms (see the type) into `out[..D(D+1)/2 + 3D]`.
    #[inline(always)]
    fn write<L: Lane>(&self, g: &PairGeometry<L, N>, nb: &Neighbour<L, N>, out: &mut [L]) {
        renormalisation::gradient_pair(g.r_ij, g.fv, nb.rho - L::splat(self.rho), out);
        let w = (g.r_ij * g.fv).0; // ∇_i W_ij V_j
        let q = self.k.value_inside(g.r2.sqrt()) * L::splat(self.inv_w_dx);
        let q2 = q * q;
        let weight = (L::splat(1.0) + L::splat(self.r_coef) * (q2 * q2)) * nb.rho
            / (L::splat(self.rho) + nb.rho);
        let base = N * (N + 1) / 2 + N;
        for a in 0..N {
            out[base + a] = w[a];
            out[base + N + a] = w[a] * weight;
        }
    }
}

impl<K: Kernel<Dims<N>>, const N: usize> PairTerms<N> for ShiftTerms<K, N>
where
    Dims<N>: Dim,
{
    type Out<L: Lane> = <Dims<N> as Dim>::SymAndThreeVectors<L>;
    #[inline(always)]
    fn terms<M: MulAdd, L: Lane>(
        &self,
        g: &PairGeometry<L, N>,
        nb: &Neighbour<L, N>,
    ) -> Self::Out<L> {
        let mut out = Self::Out::<L>::filled(L::splat(0.0));
        self.write(g, nb, out.as_mut());
        out
    }
}

/// [`ShiftTerms`] and the velocity sums of the correction: for each velocity component
/// `c`, `Σ (u_j − u_i)_c ∇_i W_ij V_j`.
#[derive(Debug, Clone, Copy)]
struct Corrected<K, const N: usize>(ShiftTerms<K, N>)
where
    Dims<N>: Dim;

impl<K: Kernel<Dims<N>>, const N: usize> PairTerms<N> for Corrected<K, N>
where
    Dims<N>: Dim,
{
    type Out<L: Lane> = <Dims<N> as Dim>::SymThreeVectorsAndMatrix<L>;
    #[inline(always)]
    fn terms<M: MulAdd, L: Lane>(
        &self,
        g: &PairGeometry<L, N>,
        nb: &Neighbour<L, N>,
    ) -> Self::Out<L> {
        let mut out = Self::Out::<L>::filled(L::splat(0.0));
        let o = out.as_mut();
        self.0.write(g, nb, o);
        let w = (g.r_ij * g.fv).0;
        let base = o.len() - N * N;
        for c in 0..N {
            let du = nb.vel.0[c] - L::splat(self.0.vel[c]);
            for a in 0..N {
                o[base + c * N + a] = w[a] * du;
            }
        }
        out
    }
}

/// The gradient pass of a step's last stage evaluation when `shifting` is on: what
/// [`forces::gradient_pass`] computes (bitwise: the same sums in the same order, the records'
/// `½⟨∇ρ⟩ᴸ` and `L_i` flags written only where the δ-term reads them, as there), plus the
/// shifting sums, the free-surface detection and the surface rule, left in `ws`'s
/// [`Pending`] for the step's [`post_step`]. `grad_out` is scratch for the gradient (as in
/// [`forces::gradient_pass`]). Runs after the wall pass, so the wall dummies enter with the
/// `ρ_w` of this state. The same in 2D and 3D.
pub(crate) fn stage_pass<const N: usize, K: Kernel<Dims<N>>>(
    k: &K,
    model: &Model<N>,
    ws: &mut Workspace<N>,
    grad_out: &mut [VectorOf<N>],
) where
    Dims<N>: Dim,
{
    let p = &model.params;
    let store_gradient = p.density_diffusion == DensityDiffusion::Antuono;
    let correct = p.shifting_correction;
    let n = ws.n_fluid;
    // Moved out while the records are read (no allocation: the buffers are kept).
    let mut pend = std::mem::take(&mut ws.shift);
    let mut l_inverted = std::mem::take(&mut ws.l_inverted);
    pend.sums.resize(n, Sums::default());
    pend.near.clear();
    pend.near.resize(n, false);
    pend.grads
        .resize(if correct { n } else { 0 }, Grads::default());
    {
        let w_dx = k.value(p.dx);
        let r_coef = p.shifting_r;
        let n_like = ws.n_fluidlike();
        let records = &ws.packed;
        let lists = ws.fluid_neighbors();
        let (h, support_sq) = (k.h(), k.support_sq());
        let isa = model.isa;
        let n_sym = N * (N + 1) / 2;
        // Per particle: the gradient (and its L flag), the sums before the rule, and the
        // correction's gradients.
        let fill = |i: usize| -> (VectorOf<N>, bool, Sums<N>, Option<Grads<N>>) {
            let me = &records[i];
            let list = lists.of(i);
            let terms = ShiftTerms {
                k: *k,
                inv_w_dx: 1.0 / w_dx,
                r_coef,
                rho: me.rho,
                vel: me.vel,
            };
            // Fluid, images and walls in list order (either loop: bitwise the same).
            let corrected;
            let plain;
            let t: &[Real] = if correct {
                corrected = lanes::sums(isa, Separate, k, records, list, me.pos, &Corrected(terms));
                corrected.as_ref()
            } else {
                plain = lanes::sums(isa, Separate, k, records, list, me.pos, &terms);
                plain.as_ref()
            };
            let at = |from: usize| VectorOf::<N>::from_fn(|c| t[from + c]);
            let mut sym = <Dims<N> as Dim>::Sym::default();
            for c in 0..n_sym {
                sym[c] = t[c];
            }
            let a = -<Dims<N> as Dim>::sym_to_matrix(sym);
            let lambda = a.min_sym_eigenvalue();
            let (l, inverted) = correction_matrix_given(a, lambda);
            let grad = l.mul_vec(at(n_sym));
            let g = at(n_sym + N);
            // The particle's own outward direction (the rule needs it for interior particles
            // next to the surface too, where the detection reports none).
            let normal = outward_normal(a, g);
            let sp = free_surface::classify_given(
                lambda, normal, me.pos, list, records, n_like, h, support_sq,
            );
            let sums = Sums {
                shift: at(n_sym + 2 * N),
                normal,
                lambda,
                surface: sp.free_surface,
            };
            let grads = correct.then(|| Grads {
                grad_rho: grad,
                grad_u: std::array::from_fn(|c| l.mul_vec(at(n_sym + 3 * N + c * N))),
            });
            (grad, inverted, sums, grads)
        };
        let write = |i: usize, grad: &mut VectorOf<N>, used: &mut bool, out: &mut Sums<N>| {
            let (g, inv, s, go) = fill(i);
            *grad = g;
            if store_gradient {
                *used = inv;
            }
            *out = s;
            go
        };
        if correct {
            grad_out
                .par_iter_mut()
                .zip(l_inverted.par_iter_mut())
                .zip(pend.sums.par_iter_mut())
                .zip(pend.grads.par_iter_mut())
                .enumerate()
                .for_each(|(i, (((grad, used), out), go))| {
                    *go = write(i, grad, used, out).unwrap_or_default();
                });
        } else {
            grad_out
                .par_iter_mut()
                .zip(l_inverted.par_iter_mut())
                .zip(pend.sums.par_iter_mut())
                .enumerate()
                .for_each(|(i, ((grad, used), out))| {
                    write(i, grad, used, out);
                });
        }
        // The surface rule: a particle is near the surface when a surface particle (or the
        // image of one) lies within its support. Marked from the few surface particles' own
        // lists (neighbour lists are symmetric; an image neighbour is marked through its
        // source), in one serial pass: setting a flag is order-independent, so this is
        // deterministic.
        let ghosts = ws.ghosts();
        for (i, si) in pend.sums.iter().enumerate() {
            if !si.surface {
                continue;
            }
            pend.near[i] = true;
            let r_i = records[i].pos;
            for &j in lists.of(i) {
                let j = j as usize;
                if j >= n_like {
                    break; // walls sort last
                }
                if (records[j].pos - r_i).length_squared() < support_sq {
                    pend.near[if j < n { j } else { ghosts[j - n].src as usize }] = true;
                }
            }
        }
    }
    ws.shift = pend;
    ws.l_inverted = l_inverted;
    if store_gradient {
        forces::store_gradient(ws, grad_out);
    }
}

/// The `post_step` of every integrator: shifts the fluid of `s` (at `φ^{n+1}`, after a step
/// of `dt`) by the shift the step's last stage evaluation summed ([`stage_pass`]) when
/// `shifting` is on; nothing otherwise. A per-particle scale, cap and add: no neighbour pass.
pub fn post_step<const N: usize>(dt: Real, s: &mut Stepper<'_, N>)
where
    Dims<N>: Dim,
{
    match s.model.params.shifting {
        Shifting::None => {}
        Shifting::Sun2017 => {
            let t0 = Instant::now();
            apply(dt, s);
            s.times.integration += t0.elapsed().as_secs_f64();
        }
    }
}

/// [`post_step`] with shifting on.
fn apply<const N: usize>(dt: Real, s: &mut Stepper<'_, N>)
where
    Dims<N>: Dim,
{
    let p = &s.model.params;
    let u_max = timestep::max_norm(s.vel);
    if !(u_max > 0.0) {
        return; // nothing moves: no shift (and no NaN from a non-finite state)
    }
    let pend = &s.ws.shift;
    assert_eq!(
        pend.sums.len(),
        s.pos.len(),
        "the step's last stage evaluation did not sum the shift"
    );
    let scale = -4.0 * s.model.h * dt * u_max;
    let cap = p.shifting_max * u_max * dt;
    let correct = p.shifting_correction;
    s.pos
        .par_iter_mut()
        .zip(s.vel.par_iter_mut())
        .zip(s.rho.par_iter_mut())
        .enumerate()
        .for_each(|(i, ((r, u), rho))| {
            let si = &pend.sums[i];
            // The surface rule (module doc), then the scale and the cap.
            if si.lambda < LAMBDA_ISOLATED {
                return;
            }
            let d = if pend.near[i] {
                let nrm = si.normal;
                if nrm == VectorOf::<N>::ZERO {
                    return;
                }
                si.shift - nrm * nrm.dot(si.shift)
            } else {
                si.shift
            } * scale;
            let len = d.length();
            let d = if len > cap { d * (cap / len) } else { d };
            *r += d;
            if correct {
                let gi = &pend.grads[i];
                *rho += gi.grad_rho.dot(d);
                *u += VectorOf::<N>::from_fn(|c| gi.grad_u[c].dot(d));
            }
        });
}
