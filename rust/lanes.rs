//! Neighbour loops: gather the records of a particle's neighbours, hand them to a pair term,
//! add the term's results to the particle's sums in list order. The terms themselves are not
//! here: a pass ([`crate::forces`]) passes a [`PairTerms`] whose `terms` calls the generic
//! pair functions of [`crate::physics`].
//!
//! Generic over the dimension `N` ([`Packed<N>`], [`PairGeometry<L, N>`]): a 3D record has
//! three more reals to gather (one more transposed row), the loops are otherwise the same.
//!
//! Three loops, chosen once per run by [`Isa::detect_for`] (or by the caller):
//! - scalar ([`add_scalar`]): one list entry at a time, skipping entries outside the support,
//!   the pair term instantiated with `L = f64`;
//! - AVX2 (x86-64 CPUs that have it, detected at run time): a particle's Verlet list is walked
//!   in chunks of [`LANES`] entries; the four records are loaded and transposed into
//!   per-field vectors, the pair term runs once with `L = `[`F64x4`](crate::simd::F64x4) —
//!   the same function, so the same IEEE operations lane by lane — with `(W'/r) V_j` set to
//!   zero for entries outside the support, and its results are added to the sums **one lane
//!   after the other, in list order**, exactly as the scalar loop adds them. The 0–3 entries
//!   after the last full chunk go through the scalar loop;
//! - AVX-512 (eight entries at a time, [`F64x8`](crate::simd::F64x8); see its module below).
//!
//! Each loop is compiled twice, once per arithmetic of the `multiply_add` parameter
//! ([`MulAdd`]: `Separate` rounds `a · b + c` twice, `Fused` once): the pair terms, the kernel
//! and `|r_ij|²` are instantiated with it, and the loops of the fused arithmetic are compiled
//! with the `fma` target feature (AVX2 + FMA, AVX-512, and the scalar loop where the CPU has
//! FMA), so that `mul_add` is one `vfmadd` in every lane type.
//!
//! That keeps the results bitwise equal to the scalar loop that skips out-of-support entries:
//! every term of an in-support pair is the same IEEE operations on the same operands (one
//! generic function; fused multiply–adds exactly where the source writes `M::mul_add` and
//! `M` is `Fused`, no contraction otherwise; correctly rounded `sqrt` and division), and a masked
//! entry contributes `±0.0`, which leaves a sum that started at `+0.0` unchanged (in
//! round-to-nearest, `x + ±0 = x` for every `x ≠ −0`, and such a sum is never `−0`). So the
//! summed set and order are those of the canonical list, independent of the skin, the rebuild
//! schedule, the thread count and the instruction set; the tests in [`crate::forces`] and the
//! determinism tests check it bit for bit.

use crate::dim::{Dim, Dims, FixedArray, VectorOf};
use crate::kernel::Kernel;
use crate::math::Real;
use crate::simd::{LVec, Lane, MulAdd};

/// List entries processed side by side by the AVX2 loop.
pub const LANES: usize = 4;

/// What a particle contributes to its neighbours' sums, in dimension `N`: in 2D one 64-byte
/// cache line (8 reals); in 3D 11 reals (88 bytes) padded to two cache lines (128 bytes), so
/// that a record never straddles more lines than it must and the vector loops can load it as
/// whole rows (three 4-wide rows in the AVX2 loop, two 8-wide rows in the AVX-512 loop).
///
/// The layout is the same for every `N`: `pos`, `vel`, `half_grad` (`N` reals each), `rho`,
/// `vol`, contiguous from offset 0 (checked at compile time in the vector loops).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(64))]
pub struct Packed<const N: usize = 2>
where
    Dims<N>: Dim,
{
    /// Position.
    pub pos: VectorOf<N>,
    /// Velocity (walls: `ũ_w` for the no-slip viscous term).
    pub vel: VectorOf<N>,
    /// Half the renormalised density gradient, `½⟨∇ρ⟩ᴸ` (fluid only; the δ-term's `ψ_ij` needs
    /// only `½(∇ρ_i + ∇ρ_j)`, and halving is exact).
    pub half_grad: VectorOf<N>,
    /// Density (walls: `ρ_w` from the EOS of `p_w`).
    pub rho: Real,
    /// Volume `m/ρ` (walls: `dx^N`).
    pub vol: Real,
}

/// Reals of a [`Packed`] record that the neighbour loops read: `3N + 2`.
pub const fn record_fields(n: usize) -> usize {
    3 * n + 2
}

/// A neighbour's record, one lane per neighbour.
#[derive(Debug, Clone, Copy)]
pub struct Neighbour<L, const N: usize = 2> {
    /// Velocity `u_j`.
    pub vel: LVec<L, N>,
    /// `½⟨∇ρ⟩ᴸ_j`.
    pub half_grad: LVec<L, N>,
    /// Density `ρ_j`.
    pub rho: L,
    /// Volume `V_j`.
    pub vol: L,
}

/// The geometry of a pair, one lane per neighbour.
#[derive(Debug, Clone, Copy)]
pub struct PairGeometry<L, const N: usize = 2> {
    /// `r_ij = r_i − r_j`.
    pub r_ij: LVec<L, N>,
    /// `|r_ij|²`.
    pub r2: L,
    /// `fv = (W'(r)/r) V_j`, so that `∇_i W_ij V_j = r_ij fv` (zero outside the support).
    pub fv: L,
}

/// The sums over a particle's neighbours: the pair term of a pass, generic over the lane type,
/// in dimension `N`. `Out` is the array of its `K` terms (`[L; K]`, `K` possibly depending on
/// `N`, see [`Dim::SymAndVector`]).
pub trait PairTerms<const N: usize> {
    /// The terms of one pair (or of one pair per lane).
    type Out<L: Lane>: FixedArray<L>;
    /// The terms of one pair (or of one pair per lane), every `a · b + c` in the arithmetic
    /// `M` ([`MulAdd`]).
    fn terms<M: MulAdd, L: Lane>(
        &self,
        g: &PairGeometry<L, N>,
        nb: &Neighbour<L, N>,
    ) -> Self::Out<L>;
}

/// The neighbours in `list` that lie inside the support of a particle at `r_i`, in list
/// order, with `r_ij = r_i − r_j` and `|r_ij|²` (the separate arithmetic). With the scalar
/// pair loop (which does the same for its arithmetic), the one place where the passes drop the
/// Verlet skin's out-of-support entries (so the summed set does not depend on when the lists
/// were built).
#[inline(always)]
pub fn within_support<'a, const N: usize>(
    records: &'a [Packed<N>],
    list: &'a [u32],
    r_i: VectorOf<N>,
    support_sq: Real,
) -> impl Iterator<Item = (&'a Packed<N>, VectorOf<N>, Real)> + 'a
where
    Dims<N>: Dim,
{
    use crate::dim::Vector;
    list.iter().filter_map(move |&j| {
        let nb = &records[j as usize];
        let r_ij = r_i - nb.pos;
        let r2 = r_ij.length_squared();
        (r2 < support_sq).then_some((nb, r_ij, r2))
    })
}

/// Scalar loop (the reference): adds the terms of `list`'s in-support entries to `acc`, in
/// list order, in the arithmetic `M` (`_m` only names it). With [`Fused`] it runs compiled
/// with the `fma` target feature where the CPU has FMA (one `vfmadd` per `f64::mul_add`);
/// on a CPU without FMA `f64::mul_add` is the C library's `fma`, the same correctly rounded
/// result, slowly — so a fused run gives the same bits on any CPU.
#[inline(always)]
pub fn add_scalar<M: MulAdd, const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
    _m: M,
    k: &Kr,
    records: &[Packed<N>],
    list: &[u32],
    r_i: VectorOf<N>,
    t: &T,
    acc: &mut T::Out<Real>,
) where
    Dims<N>: Dim,
{
    #[cfg(target_arch = "x86_64")]
    if M::FUSED && has_fma() {
        // SAFETY: the CPU has FMA (checked at run time just above).
        return unsafe { scalar_fma::add(k, records, list, r_i, t, acc) };
    }
    scalar_loop::<M, N, Kr, T>(k, records, list, r_i, t, acc)
}

/// Whether the running CPU has FMA (cached by `std`, a load and a test).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_fma() -> bool {
    std::arch::is_x86_feature_detected!("fma")
}

/// The scalar loop compiled with FMA.
#[cfg(target_arch = "x86_64")]
mod scalar_fma {
    use super::{Packed, PairTerms};
    use crate::dim::{Dim, Dims, VectorOf};
    use crate::kernel::Kernel;
    use crate::math::Real;
    use crate::simd::Fused;

    /// [`super::add_scalar`] with [`Fused`], for CPUs with FMA.
    #[target_feature(enable = "fma")]
    pub(super) unsafe fn add<const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
        k: &Kr,
        records: &[Packed<N>],
        list: &[u32],
        r_i: VectorOf<N>,
        t: &T,
        acc: &mut T::Out<Real>,
    ) where
        Dims<N>: Dim,
    {
        super::scalar_loop::<Fused, N, Kr, T>(k, records, list, r_i, t, acc)
    }
}

/// The body of [`add_scalar`], compiled into its caller (and so with the caller's target
/// features: the vector loops run their tails through it).
#[inline(always)]
fn scalar_loop<M: MulAdd, const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
    k: &Kr,
    records: &[Packed<N>],
    list: &[u32],
    r_i: VectorOf<N>,
    t: &T,
    acc: &mut T::Out<Real>,
) where
    Dims<N>: Dim,
{
    use crate::dim::Vector;
    let support_sq = k.support_sq();
    for &j in list {
        let nb = &records[j as usize];
        let r_ij = r_i - nb.pos;
        // `|r_ij|²` as the vector loops compute it (with `Separate` glam's `x·x + y·y [+ z·z]`,
        // the same operations).
        let r2 = if M::FUSED {
            LVec::of(r_ij).dot_as::<M>(LVec::of(r_ij))
        } else {
            r_ij.length_squared()
        };
        if !(r2 < support_sq) {
            continue;
        }
        let g = PairGeometry {
            r_ij: LVec::of(r_ij),
            r2,
            fv: k.derivative_over_r_inside_as::<M, Real>(r2.sqrt()) * nb.vol,
        };
        let n = Neighbour {
            vel: LVec::of(nb.vel),
            half_grad: LVec::of(nb.half_grad),
            rho: nb.rho,
            vol: nb.vol,
        };
        let out = t.terms::<M, Real>(&g, &n);
        let (acc, out) = (acc.as_mut(), out.as_ref());
        for c in 0..out.len() {
            acc[c] += out[c];
        }
    }
}

/// Which inner loop the passes use (decided once per pass).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Eight entries at a time with AVX-512F (x86-64 CPUs that have it, detected at run time).
    Avx512,
    /// Four entries at a time with AVX2 (x86-64 CPUs that have it, detected at run time).
    Avx2,
    /// One entry at a time, skipping out-of-support entries (every other CPU).
    Scalar,
}

impl Isa {
    /// Every loop.
    pub const ALL: [Isa; 3] = [Isa::Avx512, Isa::Avx2, Isa::Scalar];

    /// The default loop of the separate arithmetic ([`Isa::detect_for`]`(false)`).
    pub fn detect() -> Self {
        Self::detect_for(false)
    }

    /// The default loop for the arithmetic of `multiply_add` (`fused`: [`Fused`]): AVX2
    /// where the CPU has it (and FMA, for the fused arithmetic), else scalar. AVX-512 is not
    /// the default although it is 8 lanes wide: on the one AVX-512 CPU measured it was slower
    /// than AVX2 (docs/performance.md, "AVX-512 and FMA"); pick it with
    /// [`crate::Simulation::set_isa`].
    pub fn detect_for(fused: bool) -> Self {
        if Isa::Avx2.available_for(fused) {
            Isa::Avx2
        } else {
            Isa::Scalar
        }
    }

    /// Whether the running CPU can run this loop in the separate arithmetic (checked at run
    /// time).
    pub fn available(self) -> bool {
        self.available_for(false)
    }

    /// Whether the running CPU can run this loop in the arithmetic of `multiply_add`
    /// (`fused`: the vector loops need FMA too; the scalar loop runs everywhere, see
    /// [`add_scalar`]).
    pub fn available_for(self, fused: bool) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2") && (!fused || has_fma()),
            Isa::Scalar => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// `"avx512"`, `"avx2"` or `"scalar"`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Scalar => "scalar",
        }
    }

    /// The loop named `name` (see [`Isa::name`]).
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|isa| isa.name() == name)
    }
}

/// The sums of `t` over `list`, with the loop `isa` names, in the arithmetic `m`
/// ([`Separate`] or [`Fused`]); bitwise the same for every `isa` within one arithmetic.
#[inline(always)]
pub fn sums<M: MulAdd, const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
    isa: Isa,
    m: M,
    k: &Kr,
    records: &[Packed<N>],
    list: &[u32],
    r_i: VectorOf<N>,
    t: &T,
) -> T::Out<Real>
where
    Dims<N>: Dim,
{
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx512` and `Isa::Avx2` reach the loops only after the run-time
        // check (`Isa::detect_for`, or `Isa::available_for` where a caller picks the loop,
        // which for the fused arithmetic includes FMA).
        Isa::Avx512 => unsafe { avx512::sums::<M, N, Kr, T>(k, records, list, r_i, t) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 if M::FUSED => unsafe { avx2::sums_fused(k, records, list, r_i, t) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { avx2::sums(k, records, list, r_i, t) },
        _ => {
            let mut acc = T::Out::<Real>::filled(0.0);
            add_scalar(m, k, records, list, r_i, t, &mut acc);
            acc
        }
    }
}

/// The AVX2 loop: gather and transpose four records, run the pair term on [`F64x4`] lanes,
/// add lane by lane in list order.
///
/// [`F64x4`]: crate::simd::F64x4
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{record_fields, Neighbour, Packed, PairGeometry, PairTerms, LANES};
    use crate::dim::{Dim, Dims, FixedArray, VectorOf};
    use crate::kernel::Kernel;
    use crate::math::{LaneArith, Real};
    use crate::simd::{F64x4, Fused, LVec, Lane, MulAdd, Separate};
    use std::arch::x86_64::*;

    // The loads below read a record as 4-wide rows of consecutive reals: in 2D
    // [pos.x, pos.y, vel.x, vel.y] [half_grad.x, half_grad.y, rho, vol]; in 3D
    // [x, y, z, vx] [vy, vz, gx, gy] [gz, rho, vol, padding].
    const _: () = {
        use std::mem::{offset_of, size_of};
        assert!(offset_of!(Packed<2>, pos) == 0);
        assert!(offset_of!(Packed<2>, vel) == 16);
        assert!(offset_of!(Packed<2>, half_grad) == 32);
        assert!(offset_of!(Packed<2>, rho) == 48);
        assert!(offset_of!(Packed<2>, vol) == 56);
        assert!(size_of::<Packed<2>>() == 64);
        assert!(offset_of!(Packed<3>, pos) == 0);
        assert!(offset_of!(Packed<3>, vel) == 24);
        assert!(offset_of!(Packed<3>, half_grad) == 48);
        assert!(offset_of!(Packed<3>, rho) == 72);
        assert!(offset_of!(Packed<3>, vol) == 80);
        assert!(size_of::<Packed<3>>() == 128);
        assert!(4 * rows(3) * 8 <= size_of::<Packed<3>>());
    };

    /// 4-wide rows a record of dimension `n` is read as (2 in 2D, 3 in 3D).
    const fn rows(n: usize) -> usize {
        record_fields(n).div_ceil(4)
    }

    /// Most rows of any dimension.
    const MAX_ROWS: usize = 3;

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

    /// The rows of four records, transposed: field `f` of the record (in the order of the
    /// layout above) in vector `f`.
    #[inline(always)]
    unsafe fn gather<const N: usize>(records: &[Packed<N>], j: &[u32]) -> [__m256d; 4 * MAX_ROWS]
    where
        Dims<N>: Dim,
    {
        let p: [*const f64; LANES] =
            std::array::from_fn(|l| &records[j[l] as usize] as *const Packed<N> as *const f64);
        let mut f = [_mm256_setzero_pd(); 4 * MAX_ROWS];
        for r in 0..rows(N) {
            let t = transpose(
                _mm256_loadu_pd(p[0].add(4 * r)),
                _mm256_loadu_pd(p[1].add(4 * r)),
                _mm256_loadu_pd(p[2].add(4 * r)),
                _mm256_loadu_pd(p[3].add(4 * r)),
            );
            f[4 * r..4 * r + 4].copy_from_slice(&t);
        }
        f
    }

    /// Sums in groups of four components (one vector each, transposed so that each of the
    /// four adds is one lane's terms); at most this many groups (24 sums: the 3D shifting
    /// with its correction).
    const GROUPS: usize = 6;

    /// See [`super::sums`]; the same terms, four entries at a time, separate arithmetic.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sums<const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
        k: &Kr,
        records: &[Packed<N>],
        list: &[u32],
        r_i: VectorOf<N>,
        t: &T,
    ) -> T::Out<Real>
    where
        Dims<N>: Dim,
    {
        body::<Separate, N, Kr, T>(k, records, list, r_i, t)
    }

    /// [`sums`] in the fused arithmetic (CPUs with AVX2 and FMA).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sums_fused<const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
        k: &Kr,
        records: &[Packed<N>],
        list: &[u32],
        r_i: VectorOf<N>,
        t: &T,
    ) -> T::Out<Real>
    where
        Dims<N>: Dim,
    {
        body::<Fused, N, Kr, T>(k, records, list, r_i, t)
    }

    /// The loop of [`sums`] and [`sums_fused`], compiled into each.
    #[inline(always)]
    unsafe fn body<M: MulAdd, const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
        k: &Kr,
        records: &[Packed<N>],
        list: &[u32],
        r_i: VectorOf<N>,
        t: &T,
    ) -> T::Out<Real>
    where
        Dims<N>: Dim,
    {
        let n_terms = <T::Out<Real> as FixedArray<Real>>::LEN;
        let groups = n_terms / 4;
        assert!(groups <= GROUPS);
        let ri = LVec::<F64x4, N>::splat_vector(r_i);
        let support_sq = F64x4::splat(k.support_sq());
        let mut acc = [_mm256_setzero_pd(); GROUPS];
        let mut single = T::Out::<Real>::filled(0.0);
        let chunks = list.chunks_exact(LANES);
        let rest = chunks.remainder();
        for j in chunks {
            let f = gather(records, j);
            let field = |c: usize| F64x4(f[c]);
            let r_ij = ri - LVec(std::array::from_fn(field));
            let r2 = r_ij.dot_as::<M>(r_ij);
            let vol = field(3 * N + 1);
            let fv = (k.derivative_over_r_inside_as::<M, F64x4>(r2.sqrt()) * vol)
                .keep_where_lt(r2, support_sq);
            let g = PairGeometry { r_ij, r2, fv };
            let nb = Neighbour {
                vel: LVec(std::array::from_fn(|c| field(N + c))),
                half_grad: LVec(std::array::from_fn(|c| field(2 * N + c))),
                rho: field(3 * N),
                vol,
            };
            let out = t.terms::<M, F64x4>(&g, &nb);
            let out = out.as_ref();
            for (q, a) in acc.iter_mut().enumerate().take(groups) {
                let c = 4 * q;
                let lane_rows = transpose(out[c].0, out[c + 1].0, out[c + 2].0, out[c + 3].0);
                for row in lane_rows {
                    *a = _mm256_add_pd(*a, row);
                }
            }
            let single = single.as_mut();
            for c in 4 * groups..n_terms {
                for v in out[c].to_array() {
                    single[c] += v;
                }
            }
        }
        let mut s = single;
        for (q, a) in acc.iter().enumerate().take(groups) {
            s.as_mut()[4 * q..4 * q + 4].copy_from_slice(&F64x4(*a).to_array());
        }
        super::scalar_loop::<M, N, Kr, T>(k, records, rest, r_i, t, &mut s);
        s
    }
}

/// The AVX-512 loop: the AVX2 loop's scheme eight entries at a time. Eight 64-byte records
/// are eight `__m512d` rows, transposed into one vector per field; the pair term runs once on
/// [`F64x8`] lanes; its results are transposed back into one 4-wide row per lane and added
/// lane after lane in list order. The 1–7 entries after the last full chunk run as one more
/// chunk whose unused lanes are masked like out-of-support entries (they read a real record,
/// and their `fv` is `+0.0`, so they add `±0.0`: no bit changes).
///
/// [`F64x8`]: crate::simd::F64x8
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{record_fields, Neighbour, Packed, PairGeometry, PairTerms};
    use crate::dim::{Dim, Dims, FixedArray, VectorOf};
    use crate::kernel::Kernel;
    use crate::math::{LaneArith, Real};
    use crate::simd::{F64x8, LVec, Lane, MulAdd};
    use std::arch::x86_64::*;

    const W: usize = 8;

    /// 8-wide rows a record of dimension `n` is read as (1 in 2D: the whole 64-byte record;
    /// 2 in 3D: the whole 128-byte record).
    const fn rows(n: usize) -> usize {
        record_fields(n).div_ceil(8)
    }

    /// Most rows of any dimension.
    const MAX_ROWS: usize = 2;

    const _: () = assert!(8 * rows(3) * 8 <= std::mem::size_of::<Packed<3>>());

    /// `_mm512_permutex2var_pd` index: lanes `a[i]` (0–7) and `b[i]` (8–15).
    #[inline(always)]
    unsafe fn idx(v: [i64; 8]) -> __m512i {
        _mm512_loadu_si512(v.as_ptr() as *const _)
    }

    /// Rows `r[0..8]` (one record per row) to columns (one field per vector).
    #[inline(always)]
    unsafe fn transpose8(r: [__m512d; 8]) -> [__m512d; 8] {
        // t_{2m} = [r_{2m}.0 r_{2m+1}.0 r_{2m}.2 r_{2m+1}.2 ...], t_{2m+1} the odd fields.
        let t = [
            _mm512_unpacklo_pd(r[0], r[1]),
            _mm512_unpackhi_pd(r[0], r[1]),
            _mm512_unpacklo_pd(r[2], r[3]),
            _mm512_unpackhi_pd(r[2], r[3]),
            _mm512_unpacklo_pd(r[4], r[5]),
            _mm512_unpackhi_pd(r[4], r[5]),
            _mm512_unpacklo_pd(r[6], r[7]),
            _mm512_unpackhi_pd(r[6], r[7]),
        ];
        // u: four rows per vector, fields f and f + 4: [r0.f r1.f r2.f r3.f r0.f+4 ...].
        let lo2 = idx([0, 1, 8, 9, 4, 5, 12, 13]);
        let hi2 = idx([2, 3, 10, 11, 6, 7, 14, 15]);
        let u = [
            _mm512_permutex2var_pd(t[0], lo2, t[2]), // fields 0, 4 of rows 0-3
            _mm512_permutex2var_pd(t[1], lo2, t[3]), // fields 1, 5
            _mm512_permutex2var_pd(t[0], hi2, t[2]), // fields 2, 6
            _mm512_permutex2var_pd(t[1], hi2, t[3]), // fields 3, 7
            _mm512_permutex2var_pd(t[4], lo2, t[6]), // rows 4-7
            _mm512_permutex2var_pd(t[5], lo2, t[7]),
            _mm512_permutex2var_pd(t[4], hi2, t[6]),
            _mm512_permutex2var_pd(t[5], hi2, t[7]),
        ];
        let lo4 = idx([0, 1, 2, 3, 8, 9, 10, 11]);
        let hi4 = idx([4, 5, 6, 7, 12, 13, 14, 15]);
        [
            _mm512_permutex2var_pd(u[0], lo4, u[4]),
            _mm512_permutex2var_pd(u[1], lo4, u[5]),
            _mm512_permutex2var_pd(u[2], lo4, u[6]),
            _mm512_permutex2var_pd(u[3], lo4, u[7]),
            _mm512_permutex2var_pd(u[0], hi4, u[4]),
            _mm512_permutex2var_pd(u[1], hi4, u[5]),
            _mm512_permutex2var_pd(u[2], hi4, u[6]),
            _mm512_permutex2var_pd(u[3], hi4, u[7]),
        ]
    }

    /// Components `o[0..4]` (eight lanes each) to one 4-wide row per lane:
    /// `row_l = [o0[l], o1[l], o2[l], o3[l]]`, in lane order.
    #[inline(always)]
    unsafe fn rows_of(o: [__m512d; 4]) -> [__m256d; 8] {
        let a = _mm512_unpacklo_pd(o[0], o[1]); // [o0.0 o1.0 | o0.2 o1.2 | o0.4 o1.4 | o0.6 o1.6]
        let b = _mm512_unpackhi_pd(o[0], o[1]); // lanes 1, 3, 5, 7
        let c = _mm512_unpacklo_pd(o[2], o[3]);
        let d = _mm512_unpackhi_pd(o[2], o[3]);
        let p01 = idx([0, 1, 8, 9, 2, 3, 10, 11]);
        let p23 = idx([4, 5, 12, 13, 6, 7, 14, 15]);
        let r02 = _mm512_permutex2var_pd(a, p01, c); // [row0 | row2]
        let r46 = _mm512_permutex2var_pd(a, p23, c); // [row4 | row6]
        let r13 = _mm512_permutex2var_pd(b, p01, d);
        let r57 = _mm512_permutex2var_pd(b, p23, d);
        [
            _mm512_castpd512_pd256(r02),
            _mm512_castpd512_pd256(r13),
            _mm512_extractf64x4_pd::<1>(r02),
            _mm512_extractf64x4_pd::<1>(r13),
            _mm512_castpd512_pd256(r46),
            _mm512_castpd512_pd256(r57),
            _mm512_extractf64x4_pd::<1>(r46),
            _mm512_extractf64x4_pd::<1>(r57),
        ]
    }

    /// Sums in groups of four components, at most this many groups (see the AVX2 loop).
    const GROUPS: usize = 6;

    /// One chunk of eight list entries `j`: gather, pair term, list-order accumulation into
    /// `acc` (groups of four components) and `single` (the rest). Lanes whose `limit` is not
    /// above their `r²` add `±0.0`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn chunk<M: MulAdd, const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
        k: &Kr,
        records: &[Packed<N>],
        j: &[u32; W],
        ri: LVec<F64x8, N>,
        limit: F64x8,
        t: &T,
        acc: &mut [__m256d; GROUPS],
        single: &mut T::Out<Real>,
    ) where
        Dims<N>: Dim,
    {
        let p = |l: usize| &records[j[l] as usize] as *const Packed<N> as *const f64;
        let mut f = [_mm512_setzero_pd(); 8 * MAX_ROWS];
        for r in 0..rows(N) {
            let rows = [
                _mm512_loadu_pd(p(0).add(8 * r)),
                _mm512_loadu_pd(p(1).add(8 * r)),
                _mm512_loadu_pd(p(2).add(8 * r)),
                _mm512_loadu_pd(p(3).add(8 * r)),
                _mm512_loadu_pd(p(4).add(8 * r)),
                _mm512_loadu_pd(p(5).add(8 * r)),
                _mm512_loadu_pd(p(6).add(8 * r)),
                _mm512_loadu_pd(p(7).add(8 * r)),
            ];
            f[8 * r..8 * r + 8].copy_from_slice(&transpose8(rows));
        }
        let field = |c: usize| F64x8(f[c]);
        let r_ij = ri - LVec(std::array::from_fn(field));
        let r2 = r_ij.dot_as::<M>(r_ij);
        let vol = field(3 * N + 1);
        let fv =
            (k.derivative_over_r_inside_as::<M, F64x8>(r2.sqrt()) * vol).keep_where_lt(r2, limit);
        let g = PairGeometry { r_ij, r2, fv };
        let nb = Neighbour {
            vel: LVec(std::array::from_fn(|c| field(N + c))),
            half_grad: LVec(std::array::from_fn(|c| field(2 * N + c))),
            rho: field(3 * N),
            vol,
        };
        let out = t.terms::<M, F64x8>(&g, &nb);
        let out = out.as_ref();
        let n_terms = out.len();
        let groups = n_terms / 4;
        for (q, a) in acc.iter_mut().enumerate().take(groups) {
            let c = 4 * q;
            for row in rows_of([out[c].0, out[c + 1].0, out[c + 2].0, out[c + 3].0]) {
                *a = _mm256_add_pd(*a, row);
            }
        }
        let single = single.as_mut();
        for c in 4 * groups..n_terms {
            for v in out[c].to_array() {
                single[c] += v;
            }
        }
    }

    /// See [`super::sums`]; the same terms, eight entries at a time, in the arithmetic `M`
    /// (compiled with FMA, which every AVX-512F CPU has and [`super::Isa::available_for`]
    /// checks; Rust contracts no `a * b + c` by itself, so [`crate::simd::Separate`] stays
    /// two roundings).
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(super) unsafe fn sums<M: MulAdd, const N: usize, Kr: Kernel<Dims<N>>, T: PairTerms<N>>(
        k: &Kr,
        records: &[Packed<N>],
        list: &[u32],
        r_i: VectorOf<N>,
        t: &T,
    ) -> T::Out<Real>
    where
        Dims<N>: Dim,
    {
        let n_terms = <T::Out<Real> as FixedArray<Real>>::LEN;
        assert!(n_terms / 4 <= GROUPS);
        let ri = LVec::<F64x8, N>::splat_vector(r_i);
        let support_sq = k.support_sq();
        let mut acc = [_mm256_setzero_pd(); GROUPS];
        let mut single = T::Out::<Real>::filled(0.0);
        let chunks = list.chunks_exact(W);
        let rest = chunks.remainder();
        let full = F64x8::splat(support_sq);
        for j in chunks {
            let j: &[u32; W] = j.try_into().unwrap();
            chunk::<M, N, Kr, T>(k, records, j, ri, full, t, &mut acc, &mut single);
        }
        if rest.len() > TAIL_SCALAR_UP_TO {
            // Unused lanes repeat the first entry and get a limit no r² is below.
            let mut j = [rest[0]; W];
            j[..rest.len()].copy_from_slice(rest);
            let limit: [Real; W] =
                std::array::from_fn(|l| if l < rest.len() { support_sq } else { -1.0 });
            let limit = F64x8(_mm512_loadu_pd(limit.as_ptr()));
            chunk::<M, N, Kr, T>(k, records, &j, ri, limit, t, &mut acc, &mut single);
        }
        let mut s = single;
        for (q, a) in acc.iter().enumerate().take(n_terms / 4) {
            let mut v = [0.0; 4];
            _mm256_storeu_pd(v.as_mut_ptr(), *a);
            s.as_mut()[4 * q..4 * q + 4].copy_from_slice(&v);
        }
        if rest.len() <= TAIL_SCALAR_UP_TO {
            super::scalar_loop::<M, N, Kr, T>(k, records, rest, r_i, t, &mut s);
        }
        s
    }

    /// Tails of at most this many entries run through the scalar loop, longer ones as one
    /// masked chunk.
    const TAIL_SCALAR_UP_TO: usize = 3;
}
