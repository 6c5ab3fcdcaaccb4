//! Neighbour sums of the two fluid passes ([`crate::forces`]), four list entries at a time.
//!
//! Two implementations of the same sums, chosen once per pass by [`Isa::detect`]:
//! - scalar ([`gradient_sums_scalar`], [`force_sums_scalar`]): one entry at a time, skipping
//!   entries outside the support, with the pair terms [`gradient_pair`] and [`force_pair`];
//! - AVX2 (x86-64 CPUs that have it, detected at run time): the same formulas written with
//!   4-wide intrinsics, operation for operation. A particle's Verlet list is walked in chunks
//!   of [`LANES`] entries; the four records are loaded and transposed into per-field vectors,
//!   the terms are computed side by side with `(W'/r) V_j` set to zero for entries outside
//!   the support, then added to the particle's sums **one after the other, in list order**,
//!   exactly as the scalar loop adds them. The 0–3 entries after the last full chunk go
//!   through the scalar loop.
//!
//! That keeps the results bitwise equal to the scalar loop that skips out-of-support entries:
//! every term of an in-support pair is the same IEEE operations on the same operands (no FMA
//! contraction, correctly rounded `sqrt` and division), and a masked entry contributes `±0.0`,
//! which leaves a sum that started at `+0.0` unchanged (in round-to-nearest, `x + ±0 = x` for
//! every `x ≠ −0`, and such a sum is never `−0`). So the summed set and order are those of the
//! canonical list, independent of the skin, the rebuild schedule, the thread count and the
//! instruction set; `tests` below and the determinism tests check it bit for bit.

use crate::forces::Packed;
use crate::kernel::WendlandC2;
use crate::math::{Real, Vec2};
use crate::physics::equation_of_state::LinearEos;
use crate::physics::{renormalisation, viscosity};

/// List entries processed side by side.
pub const LANES: usize = 4;

/// Sums of the gradient pass for one particle: the three entries of `−A_i` (`xx, xy, yy`)
/// and the raw gradient `Σ (ρ_j − ρ_i) ∇_i W_ij V_j`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GradientSums {
    /// `Σ gwv_x r_x`.
    pub xx: Real,
    /// `Σ gwv_x r_y`.
    pub xy: Real,
    /// `Σ gwv_y r_y`.
    pub yy: Real,
    /// Raw (unrenormalised) density gradient.
    pub raw: Vec2,
}

/// One pair's terms of the gradient pass, given `r_ij`, `fv = (W'/r) V_j` and `ρ_j − ρ_i`
/// (see [`crate::physics::renormalisation::matrix_pair_symmetric`]).
#[inline(always)]
pub fn gradient_pair(r_ij: Vec2, fv: Real, drho: Real) -> (Real, Real, Real, Vec2) {
    let gwv = r_ij * fv;
    let (xx, xy, yy) = renormalisation::matrix_pair_symmetric(gwv, r_ij);
    (xx, xy, yy, gwv * drho)
}

impl GradientSums {
    #[inline(always)]
    fn add(&mut self, t: (Real, Real, Real, Vec2)) {
        self.xx += t.0;
        self.xy += t.1;
        self.yy += t.2;
        self.raw += t.3;
    }
}

/// What the force pass's fluid–fluid pair term needs of particle `i`.
#[derive(Debug, Clone, Copy)]
pub struct ForceOwn {
    /// Velocity `u_i`.
    pub u: Vec2,
    /// Density `ρ_i`.
    pub rho: Real,
    /// Pressure `p_i`.
    pub p: Real,
    /// `½⟨∇ρ⟩ᴸ_i`.
    pub half_grad: Vec2,
    /// `α h c0 ρ0`.
    pub visc_coef: Real,
    /// `h²`.
    pub h2: Real,
    /// Equation of state.
    pub eos: LinearEos,
}

/// Sums of the force pass's fluid–fluid loop for one particle: `Σ u_ij·∇W V_j`,
/// `Σ ψ_ij (W'/r) V_j` and `Σ ∇W V_j (α h c0 ρ0 π_ij − (p_i + p_j))` (see
/// [`crate::forces::force_pass`] for the regrouping).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceSums {
    /// Velocity divergence sum.
    pub div: Real,
    /// δ-term sum (before the factor `−2 δ h c0`).
    pub diff: Real,
    /// Pressure and viscous force sum (before the division by `ρ_i`).
    pub force: Vec2,
}

/// One fluid neighbour's terms of the force pass, given `r_ij`, `|r_ij|²` and
/// `fv = (W'/r) V_j`.
#[inline(always)]
pub fn force_pair(
    own: &ForceOwn,
    nb: &Packed,
    r_ij: Vec2,
    r2: Real,
    fv: Real,
) -> (Real, Real, Vec2) {
    let gwv = r_ij * fv;
    let u_ij = own.u - nb.vel;
    let div = u_ij.dot(gwv);
    let psi = (nb.rho - own.rho) + (own.half_grad + nb.half_grad).dot(r_ij);
    let pi = viscosity::pi_ij(u_ij, r_ij, r2, own.h2);
    let force = gwv * (own.visc_coef * pi - (own.p + own.eos.pressure(nb.rho)));
    (div, psi * fv, force)
}

impl ForceSums {
    #[inline(always)]
    fn add(&mut self, t: (Real, Real, Vec2)) {
        self.div += t.0;
        self.diff += t.1;
        self.force += t.2;
    }
}

/// The neighbours in `list` that lie inside the support of a particle at `r_i`, in list
/// order, with `r_ij = r_i − r_j` and `|r_ij|²`. The one place where the passes drop the
/// Verlet skin's out-of-support entries (so the summed set does not depend on when the lists
/// were built).
#[inline(always)]
pub fn within_support<'a>(
    records: &'a [Packed],
    list: &'a [u32],
    r_i: Vec2,
    support_sq: Real,
) -> impl Iterator<Item = (&'a Packed, Vec2, Real)> + 'a {
    list.iter().filter_map(move |&j| {
        let nb = &records[j as usize];
        let r_ij = r_i - nb.pos;
        let r2 = r_ij.length_squared();
        (r2 < support_sq).then_some((nb, r_ij, r2))
    })
}

/// Scalar gradient sums: skips out-of-support entries (the reference).
#[inline(always)]
pub fn gradient_sums_scalar(
    k: &WendlandC2,
    records: &[Packed],
    list: &[u32],
    me: &Packed,
) -> GradientSums {
    let mut s = GradientSums::default();
    gradient_tail(k, records, list, me, &mut s);
    s
}

/// Adds the gradient terms of `list`'s in-support entries to `s`, in order.
#[inline(always)]
fn gradient_tail(
    k: &WendlandC2,
    records: &[Packed],
    list: &[u32],
    me: &Packed,
    s: &mut GradientSums,
) {
    for (nb, r_ij, r2) in within_support(records, list, me.pos, k.support_sq()) {
        let fv = k.derivative_over_r_inside(r2.sqrt()) * nb.vol;
        s.add(gradient_pair(r_ij, fv, nb.rho - me.rho));
    }
}

/// Scalar force sums over fluid neighbours: skips out-of-support entries (the reference).
#[inline(always)]
pub fn force_sums_scalar(
    k: &WendlandC2,
    records: &[Packed],
    list: &[u32],
    me: &Packed,
    own: &ForceOwn,
) -> ForceSums {
    let mut s = ForceSums::default();
    force_tail(k, records, list, me, own, &mut s);
    s
}

/// Adds the force terms of `list`'s in-support entries to `s`, in order.
#[inline(always)]
fn force_tail(
    k: &WendlandC2,
    records: &[Packed],
    list: &[u32],
    me: &Packed,
    own: &ForceOwn,
    s: &mut ForceSums,
) {
    for (nb, r_ij, r2) in within_support(records, list, me.pos, k.support_sq()) {
        let fv = k.derivative_over_r_inside(r2.sqrt()) * nb.vol;
        s.add(force_pair(own, nb, r_ij, r2, fv));
    }
}

/// Which inner loop the passes use (decided once per pass).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Four entries at a time with AVX2 (x86-64 CPUs that have it, detected at run time).
    Avx2,
    /// One entry at a time, skipping out-of-support entries (every other CPU).
    Scalar,
}

impl Isa {
    /// The best the running CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Scalar
    }
}

/// Gradient-pass sums over `list` (fluid and wall records alike), lane-parallel.
#[inline(always)]
pub fn gradient_sums(
    isa: Isa,
    k: &WendlandC2,
    records: &[Packed],
    list: &[u32],
    me: &Packed,
) -> GradientSums {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx2` is only produced by `Isa::detect` after the run-time check.
        Isa::Avx2 => unsafe { avx2::gradient_sums(k, records, list, me) },
        _ => gradient_sums_scalar(k, records, list, me),
    }
}

/// Force-pass sums over the fluid part of `list`, lane-parallel.
#[inline(always)]
pub fn force_sums(
    isa: Isa,
    k: &WendlandC2,
    records: &[Packed],
    list: &[u32],
    me: &Packed,
    own: &ForceOwn,
) -> ForceSums {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `gradient_sums`.
        Isa::Avx2 => unsafe { avx2::force_sums(k, records, list, me, own) },
        _ => force_sums_scalar(k, records, list, me, own),
    }
}

/// The AVX2 loops: the scalar formulas written with 4-wide intrinsics, operation for
/// operation (same operands, same order, no FMA), followed by a lane-by-lane accumulation in
/// list order.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{ForceOwn, ForceSums, GradientSums, LANES};
    use crate::forces::Packed;
    use crate::kernel::WendlandC2;
    use crate::math::{Real, Vec2};
    use crate::physics::viscosity::EPSILON;
    use std::arch::x86_64::*;

    // The loads below read a record as two 4-wide rows: [pos.x, pos.y, vel.x, vel.y] and
    // [half_grad.x, half_grad.y, rho, vol].
    const _: () = {
        assert!(std::mem::offset_of!(Packed, pos) == 0);
        assert!(std::mem::offset_of!(Packed, vel) == 16);
        assert!(std::mem::offset_of!(Packed, half_grad) == 32);
        assert!(std::mem::offset_of!(Packed, rho) == 48);
        assert!(std::mem::offset_of!(Packed, vol) == 56);
    };

    /// Rows `a, b, c, d` (one per lane) to columns (one per field), and back.
    #[inline(always)]
    unsafe fn transpose(a: __m256d, b: __m256d, c: __m256d, d: __m256d) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(a, b);
        let t1 = _mm256_unpackhi_pd(a, b);
        let t2 = _mm256_unpacklo_pd(c, d);
        let t3 = _mm256_unpackhi_pd(c, d);
        [
            _mm256_permute2f128_pd(t0, t2, 0x20),
            _mm256_permute2f128_pd(t1, t3, 0x20),
            _mm256_permute2f128_pd(t0, t2, 0x31),
            _mm256_permute2f128_pd(t1, t3, 0x31),
        ]
    }

    /// The two rows of four records, transposed: `[x, y, vx, vy]` and `[gx, gy, rho, vol]`.
    #[inline(always)]
    unsafe fn gather(records: &[Packed], j: &[u32]) -> ([__m256d; 4], [__m256d; 4]) {
        let p: [*const f64; LANES] =
            std::array::from_fn(|l| &records[j[l] as usize] as *const Packed as *const f64);
        let lo = transpose(
            _mm256_loadu_pd(p[0]),
            _mm256_loadu_pd(p[1]),
            _mm256_loadu_pd(p[2]),
            _mm256_loadu_pd(p[3]),
        );
        let hi = transpose(
            _mm256_loadu_pd(p[0].add(4)),
            _mm256_loadu_pd(p[1].add(4)),
            _mm256_loadu_pd(p[2].add(4)),
            _mm256_loadu_pd(p[3].add(4)),
        );
        (lo, hi)
    }

    /// `r_ij`, `r²` and the masked `fv = (W'/r) V_j` (zero outside the support), per lane.
    #[inline(always)]
    unsafe fn geometry(
        k: &WendlandC2,
        ri: (__m256d, __m256d),
        x: __m256d,
        y: __m256d,
        vol: __m256d,
    ) -> (__m256d, __m256d, __m256d, __m256d) {
        let rx = _mm256_sub_pd(ri.0, x);
        let ry = _mm256_sub_pd(ri.1, y);
        let r2 = _mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry));
        // t = 1 − r · half_inv_h;  W'/r = dw_coef · ((t · t) · t)   (derivative_over_r_inside)
        let (half_inv_h, dw_coef) = k.inside_coefficients();
        let t = _mm256_sub_pd(
            _mm256_set1_pd(1.0),
            _mm256_mul_pd(_mm256_sqrt_pd(r2), _mm256_set1_pd(half_inv_h)),
        );
        let f = _mm256_mul_pd(
            _mm256_set1_pd(dw_coef),
            _mm256_mul_pd(_mm256_mul_pd(t, t), t),
        );
        let inside = _mm256_cmp_pd(r2, _mm256_set1_pd(k.support_sq()), _CMP_LT_OQ);
        let fv = _mm256_and_pd(_mm256_mul_pd(f, vol), inside);
        (rx, ry, r2, fv)
    }

    #[inline(always)]
    unsafe fn lanes_of(v: __m256d) -> [Real; LANES] {
        let mut out = [0.0; LANES];
        _mm256_storeu_pd(out.as_mut_ptr(), v);
        out
    }

    /// See [`super::gradient_sums_scalar`]; same terms, four entries at a time.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn gradient_sums(
        k: &WendlandC2,
        records: &[Packed],
        list: &[u32],
        me: &Packed,
    ) -> GradientSums {
        let ri = (_mm256_set1_pd(me.pos.x), _mm256_set1_pd(me.pos.y));
        let rho_i = _mm256_set1_pd(me.rho);
        // acc = [xx, xy, yy, raw.x]; raw.y on its own.
        let mut acc = _mm256_setzero_pd();
        let mut raw_y = 0.0;
        let chunks = list.chunks_exact(LANES);
        let rest = chunks.remainder();
        for j in chunks {
            let ([x, y, _, _], [_, _, rho, vol]) = gather(records, j);
            let (rx, ry, _, fv) = geometry(k, ri, x, y, vol);
            let gx = _mm256_mul_pd(rx, fv);
            let gy = _mm256_mul_pd(ry, fv);
            let drho = _mm256_sub_pd(rho, rho_i);
            let t = transpose(
                _mm256_mul_pd(gx, rx),
                _mm256_mul_pd(gx, ry),
                _mm256_mul_pd(gy, ry),
                _mm256_mul_pd(gx, drho),
            );
            let ty = lanes_of(_mm256_mul_pd(gy, drho));
            for l in 0..LANES {
                acc = _mm256_add_pd(acc, t[l]);
                raw_y += ty[l];
            }
        }
        let a = lanes_of(acc);
        let mut s = GradientSums {
            xx: a[0],
            xy: a[1],
            yy: a[2],
            raw: Vec2::new(a[3], raw_y),
        };
        super::gradient_tail(k, records, rest, me, &mut s);
        s
    }

    /// See [`super::force_sums_scalar`]; same terms, four entries at a time.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn force_sums(
        k: &WendlandC2,
        records: &[Packed],
        list: &[u32],
        me: &Packed,
        own: &ForceOwn,
    ) -> ForceSums {
        let ri = (_mm256_set1_pd(me.pos.x), _mm256_set1_pd(me.pos.y));
        let ui = (_mm256_set1_pd(own.u.x), _mm256_set1_pd(own.u.y));
        let hgi = (
            _mm256_set1_pd(own.half_grad.x),
            _mm256_set1_pd(own.half_grad.y),
        );
        let rho_i = _mm256_set1_pd(own.rho);
        let p_i = _mm256_set1_pd(own.p);
        let c0sq = _mm256_set1_pd(own.eos.c0 * own.eos.c0);
        let rho0 = _mm256_set1_pd(own.eos.rho0);
        let visc_coef = _mm256_set1_pd(own.visc_coef);
        let eps_h2 = _mm256_set1_pd(EPSILON * own.h2);
        // acc = [div, diff, force.x, force.y]
        let mut acc = _mm256_setzero_pd();
        let chunks = list.chunks_exact(LANES);
        let rest = chunks.remainder();
        for j in chunks {
            let ([x, y, vx, vy], [gx, gy, rho, vol]) = gather(records, j);
            let (rx, ry, r2, fv) = geometry(k, ri, x, y, vol);
            // gwv = r_ij fv; u_ij = u_i − u_j; div = u_ij · gwv
            let wx = _mm256_mul_pd(rx, fv);
            let wy = _mm256_mul_pd(ry, fv);
            let ux = _mm256_sub_pd(ui.0, vx);
            let uy = _mm256_sub_pd(ui.1, vy);
            let div = _mm256_add_pd(_mm256_mul_pd(ux, wx), _mm256_mul_pd(uy, wy));
            // ψ = (ρ_j − ρ_i) + (½∇ρ_i + ½∇ρ_j) · r_ij
            let dot = _mm256_add_pd(
                _mm256_mul_pd(_mm256_add_pd(hgi.0, gx), rx),
                _mm256_mul_pd(_mm256_add_pd(hgi.1, gy), ry),
            );
            let psi = _mm256_add_pd(_mm256_sub_pd(rho, rho_i), dot);
            let diff = _mm256_mul_pd(psi, fv);
            // π = (u_ij · r_ij) / (r² + ε h²)
            let pi = _mm256_div_pd(
                _mm256_add_pd(_mm256_mul_pd(ux, rx), _mm256_mul_pd(uy, ry)),
                _mm256_add_pd(r2, eps_h2),
            );
            // s = α h c0 ρ0 π − (p_i + c0² (ρ_j − ρ0))
            let p_j = _mm256_mul_pd(c0sq, _mm256_sub_pd(rho, rho0));
            let s = _mm256_sub_pd(_mm256_mul_pd(visc_coef, pi), _mm256_add_pd(p_i, p_j));
            let t = transpose(div, diff, _mm256_mul_pd(wx, s), _mm256_mul_pd(wy, s));
            for term in t {
                acc = _mm256_add_pd(acc, term);
            }
        }
        let a = lanes_of(acc);
        let mut s = ForceSums {
            div: a[0],
            diff: a[1],
            force: Vec2::new(a[2], a[3]),
        };
        super::force_tail(k, records, rest, me, own, &mut s);
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// Records on a jittered lattice with random fields, and for each particle a list of
    /// every record within 1.3 × the support (so a third of the entries lie outside it, as
    /// the Verlet skin leaves them), sorted, of every length mod 4.
    fn cloud(seed: u64) -> (WendlandC2, Vec<Packed>, Vec<Vec<u32>>) {
        let dx = 0.01;
        let k = WendlandC2::new(2.0 * dx);
        let mut rng = SmallRng::seed_from_u64(seed);
        let mut rec = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let mut u = || rng.random::<Real>() - 0.5;
                rec.push(Packed {
                    pos: Vec2::new(
                        i as Real * dx + 0.4 * dx * u(),
                        j as Real * dx + 0.4 * dx * u(),
                    ),
                    vel: Vec2::new(u(), u()),
                    half_grad: Vec2::new(100.0 * u(), 100.0 * u()),
                    rho: 1000.0 + 10.0 * u(),
                    vol: dx * dx * (1.0 + 0.1 * u()),
                });
            }
        }
        let r2max = 1.69 * k.support_sq();
        let lists = (0..rec.len())
            .map(|i| {
                (0..rec.len() as u32)
                    .filter(|&j| {
                        j as usize != i
                            && (rec[i].pos - rec[j as usize].pos).length_squared() < r2max
                    })
                    .collect()
            })
            .collect();
        (k, rec, lists)
    }

    fn bits(v: &[Real]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn simd_sums_equal_scalar_sums_bit_for_bit() {
        if Isa::detect() == Isa::Scalar {
            eprintln!("no AVX2 on this CPU: the scalar loop is the only one used");
            return;
        }
        let mut lengths_mod_4 = [0usize; 4];
        for seed in 0..3 {
            let (k, rec, lists) = cloud(seed);
            for (i, list) in lists.iter().enumerate() {
                lengths_mod_4[list.len() % 4] += 1;
                let me = &rec[i];
                let g0 = gradient_sums_scalar(&k, &rec, list, me);
                let g1 = gradient_sums(Isa::Avx2, &k, &rec, list, me);
                assert_eq!(
                    bits(&[g0.xx, g0.xy, g0.yy, g0.raw.x, g0.raw.y]),
                    bits(&[g1.xx, g1.xy, g1.yy, g1.raw.x, g1.raw.y]),
                    "gradient sums of {i}"
                );
                let own = ForceOwn {
                    u: me.vel,
                    rho: me.rho,
                    p: 30.0 * 30.0 * (me.rho - 1000.0),
                    half_grad: me.half_grad,
                    visc_coef: 0.02 * k.h() * 30.0 * 1000.0,
                    h2: k.h() * k.h(),
                    eos: LinearEos {
                        c0: 30.0,
                        rho0: 1000.0,
                    },
                };
                let f0 = force_sums_scalar(&k, &rec, list, me, &own);
                let f1 = force_sums(Isa::Avx2, &k, &rec, list, me, &own);
                assert_eq!(
                    bits(&[f0.div, f0.diff, f0.force.x, f0.force.y]),
                    bits(&[f1.div, f1.diff, f1.force.x, f1.force.y]),
                    "force sums of {i}"
                );
                assert!(
                    f0.div != 0.0 && f0.diff != 0.0,
                    "the test must sum something"
                );
            }
        }
        // Every tail length (0–3 entries after the last full chunk) was exercised.
        assert!(lengths_mod_4.iter().all(|&c| c > 0), "{lengths_mod_4:?}");
    }
}
