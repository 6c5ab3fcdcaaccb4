//! Speed half of the f32/f64 decision (`docs/performance.md`, *Precision*): the force pass's
//! fluid sums of every particle of the single-drop case, once with the solver's f64 AVX2 loop
//! (`rsph::lanes::sums` over `rsph::forces::FluidForceTerms`) and once with an f32 AVX2 loop
//! written here for the measurement only — 8 list entries per vector, 32-byte records, terms
//! accumulated in f64 lane by lane. The f32 loop runs the solver's own generic pair terms with
//! an 8-wide f32 lane type ([`f32x8::F32x8`], defined here): only its gather and accumulation
//! are written here. It is an experiment, not a solver path: the f32 loop is not used by `rsph`.
//!
//! `RSPH_DX` (0.005), `RSPH_H` (2.0), `RSPH_REPS` (20). One thread. Prints ns per particle
//! for both, their ratio, and the largest relative difference of the sums (how far f32 moves
//! them).
mod common;
use common::single_drop;
use rsph::forces::{FluidForceTerms, Packed};
use rsph::kernel::WendlandC2;
use rsph::lanes::{self, Isa};
use rsph::neighbors::{CellList, NeighborLists};
use rsph::physics::density_diffusion::Antuono;
use rsph::physics::equation_of_state::LinearEos;
use rsph::physics::viscosity::Artificial;
use rsph::{Real, Vec2};
use std::hint::black_box;
use std::marker::PhantomData;
use std::time::Instant;

/// The f32 record: what a neighbour contributes, in one 32-byte row.
#[derive(Clone, Copy, Default)]
#[repr(C, align(32))]
struct Packed32 {
    f: [f32; 8], // x, y, vx, vy, ½gx, ½gy, rho, vol
}

type Terms = FluidForceTerms<Antuono, Artificial>;

#[cfg(target_arch = "x86_64")]
mod f32x8 {
    use super::{Packed32, Terms};
    use rsph::kernel::WendlandC2;
    use rsph::lanes::{Neighbour, PairGeometry, PairTerms};
    use rsph::math::LaneArith;
    use rsph::simd::{LVec, Lane};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    /// Eight `f32` lanes; constants are rounded to f32 by `splat`. Only used inside the
    /// `#[target_feature(enable = "avx2")]` loop below, after AVX2 was detected.
    #[derive(Clone, Copy)]
    pub struct F32x8(__m256);

    // SAFETY (every `unsafe` block of the impls): AVX intrinsics on values, on a CPU with AVX2.
    impl LaneArith for F32x8 {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Self(unsafe { _mm256_set1_ps(x as f32) })
        }
        /// Lane by lane `f32::mul_add` (never called: the terms run with `Separate`).
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            let (mut x, mut y, mut z) = ([0f32; 8], [0f32; 8], [0f32; 8]);
            unsafe {
                _mm256_storeu_ps(x.as_mut_ptr(), self.0);
                _mm256_storeu_ps(y.as_mut_ptr(), b.0);
                _mm256_storeu_ps(z.as_mut_ptr(), c.0);
            }
            let r: [f32; 8] = std::array::from_fn(|l| x[l].mul_add(y[l], z[l]));
            Self(unsafe { _mm256_loadu_ps(r.as_ptr()) })
        }
    }

    impl Lane for F32x8 {
        const WIDTH: usize = 8;
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm256_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn keep_where_lt(self, a: Self, b: Self) -> Self {
            Self(unsafe { _mm256_and_ps(self.0, _mm256_cmp_ps::<_CMP_LT_OQ>(a.0, b.0)) })
        }
    }
    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F32x8 {
                type Output = Self;
                #[inline(always)]
                fn $f(self, o: Self) -> Self {
                    Self(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    op!(Add, add, _mm256_add_ps);
    op!(Sub, sub, _mm256_sub_ps);
    op!(Mul, mul, _mm256_mul_ps);
    op!(Div, div, _mm256_div_ps);

    #[inline(always)]
    unsafe fn transpose8(r: [__m256; 8]) -> [__m256; 8] {
        let t0 = _mm256_unpacklo_ps(r[0], r[1]);
        let t1 = _mm256_unpackhi_ps(r[0], r[1]);
        let t2 = _mm256_unpacklo_ps(r[2], r[3]);
        let t3 = _mm256_unpackhi_ps(r[2], r[3]);
        let t4 = _mm256_unpacklo_ps(r[4], r[5]);
        let t5 = _mm256_unpackhi_ps(r[4], r[5]);
        let t6 = _mm256_unpacklo_ps(r[6], r[7]);
        let t7 = _mm256_unpackhi_ps(r[6], r[7]);
        let s0 = _mm256_shuffle_ps::<0x44>(t0, t2);
        let s1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
        let s2 = _mm256_shuffle_ps::<0x44>(t1, t3);
        let s3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
        let s4 = _mm256_shuffle_ps::<0x44>(t4, t6);
        let s5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
        let s6 = _mm256_shuffle_ps::<0x44>(t5, t7);
        let s7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
        [
            _mm256_permute2f128_ps::<0x20>(s0, s4),
            _mm256_permute2f128_ps::<0x20>(s1, s5),
            _mm256_permute2f128_ps::<0x20>(s2, s6),
            _mm256_permute2f128_ps::<0x20>(s3, s7),
            _mm256_permute2f128_ps::<0x31>(s0, s4),
            _mm256_permute2f128_ps::<0x31>(s1, s5),
            _mm256_permute2f128_ps::<0x31>(s2, s6),
            _mm256_permute2f128_ps::<0x31>(s3, s7),
        ]
    }

    /// `[div, diff, force.x, force.y]` of the solver's fluid pair term in f32 lanes, summed in
    /// f64 in list order.
    #[target_feature(enable = "avx2")]
    pub unsafe fn force_sums(
        k: &WendlandC2,
        recs: &[Packed32],
        list: &[u32],
        r_i: [f32; 2],
        t: &Terms,
    ) -> [f64; 4] {
        let s = |x: f32| F32x8(_mm256_set1_ps(x));
        let ri = LVec([s(r_i[0]), s(r_i[1])]);
        let support_sq = F32x8::splat(k.support_sq());
        let lane_index = F32x8(_mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0));
        let mut acc = _mm256_setzero_pd();
        for chunk in list.chunks(8) {
            let n = chunk.len();
            let rows: [__m256; 8] = std::array::from_fn(|l| {
                let j = chunk[if l < n { l } else { 0 }] as usize;
                _mm256_load_ps(recs[j].f.as_ptr())
            });
            let [x, y, vx, vy, gx, gy, rho, vol] = transpose8(rows).map(F32x8);
            let r_ij = ri - LVec([x, y]);
            let r2 = r_ij.dot(r_ij);
            let fv = (k.derivative_over_r_inside(r2.sqrt()) * vol)
                .keep_where_lt(r2, support_sq)
                .keep_where_lt(lane_index, s(n as f32));
            let g = PairGeometry { r_ij, r2, fv };
            let nb = Neighbour {
                vel: LVec([vx, vy]),
                half_grad: LVec([gx, gy]),
                rho,
                vol,
            };
            let [div, diff, fx, fy] = t.terms::<rsph::simd::Separate, F32x8>(&g, &nb).map(|v| v.0);
            // Lane quadruples [div, diff, fx, fy], then f64 sums in list order.
            let u0 = _mm256_unpacklo_ps(div, diff);
            let u1 = _mm256_unpackhi_ps(div, diff);
            let u2 = _mm256_unpacklo_ps(fx, fy);
            let u3 = _mm256_unpackhi_ps(fx, fy);
            let v = [
                _mm256_shuffle_ps::<0x44>(u0, u2),
                _mm256_shuffle_ps::<0xEE>(u0, u2),
                _mm256_shuffle_ps::<0x44>(u1, u3),
                _mm256_shuffle_ps::<0xEE>(u1, u3),
            ];
            for q in v {
                acc = _mm256_add_pd(acc, _mm256_cvtps_pd(_mm256_castps256_ps128(q)));
            }
            for q in v {
                acc = _mm256_add_pd(acc, _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(q)));
            }
        }
        let mut out = [0.0; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), acc);
        out
    }
}

fn main() {
    #[cfg(not(target_arch = "x86_64"))]
    {
        println!("precision bench: x86-64 only");
        return;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if Isa::detect() != Isa::Avx2 {
            println!("precision bench: needs AVX2");
            return;
        }
        let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
        let dx: Real = env("RSPH_DX", "0.005").parse().unwrap();
        let hf: Real = env("RSPH_H", "2.0").parse().unwrap();
        let reps: usize = env("RSPH_REPS", "20").parse().unwrap();
        let sim = single_drop(dx, hf, 1);
        let h = sim.params().h();
        let k = WendlandC2::new(h);
        let eos = LinearEos {
            c0: sim.params().c0,
            rho0: sim.params().rho0,
        };
        // Records: fluid from the solver's state, walls at rest at ρ0; a smooth, nonzero
        // density gradient so that every term is exercised.
        let (pos, vel, rho, mass) = (
            sim.positions(),
            sim.velocities(),
            sim.densities(),
            sim.masses(),
        );
        let mut recs: Vec<Packed> = (0..pos.len())
            .map(|i| Packed {
                pos: pos[i],
                vel: vel[i],
                half_grad: Vec2::new(0.3, -4.9),
                rho: rho[i],
                vol: mass[i] / rho[i],
            })
            .collect();
        recs.extend(sim.wall_positions().iter().map(|&p| Packed {
            pos: p,
            rho: eos.rho0,
            vol: dx * dx,
            ..Default::default()
        }));
        let all: Vec<Vec2> = recs.iter().map(|r| r.pos).collect();
        let n_fluid = pos.len();
        let radius = k.support() * 1.1; // the solver's Verlet radius (skin 0.1 · 2h)
        let lo = all.iter().fold(Vec2::splat(Real::MAX), |a, p| a.min(*p)) - Vec2::splat(radius);
        let hi = all.iter().fold(Vec2::splat(Real::MIN), |a, p| a.max(*p)) + Vec2::splat(radius);
        let mut cells = CellList::new(lo, hi, radius);
        cells.build(&all);
        let mut lists = NeighborLists::default();
        lists.rebuild_with(
            &cells,
            &all,
            n_fluid,
            |i| all[i],
            radius,
            |i, j| j as usize != i,
            |j| j,
        );
        let recs32: Vec<Packed32> = recs
            .iter()
            .map(|r| Packed32 {
                f: [
                    r.pos.x as f32,
                    r.pos.y as f32,
                    r.vel.x as f32,
                    r.vel.y as f32,
                    r.half_grad.x as f32,
                    r.half_grad.y as f32,
                    r.rho as f32,
                    r.vol as f32,
                ],
            })
            .collect();
        let visc = Artificial::new(0.02, h, eos.c0, eos.rho0);
        // The solver's fluid pair term for particle i (its f64 constants; the f32 lanes round
        // them on splat).
        let terms = |i: usize| {
            let me = &recs[i];
            Terms {
                u: me.vel,
                rho: me.rho,
                p: eos.pressure(me.rho),
                half_grad: me.half_grad,
                eos,
                visc,
                diffusion: PhantomData,
            }
        };
        let run64 = || {
            let mut sink = 0.0;
            for i in 0..n_fluid {
                let s = lanes::sums(
                    Isa::Avx2,
                    rsph::simd::Separate,
                    &k,
                    &recs,
                    lists.of(i),
                    recs[i].pos,
                    &terms(i),
                );
                sink += s[0] + s[1] + s[2] + s[3];
            }
            black_box(sink)
        };
        let r32 = |i: usize| [recs[i].pos.x as f32, recs[i].pos.y as f32];
        let run32 = || {
            let mut sink = 0.0;
            for i in 0..n_fluid {
                // SAFETY: AVX2 was detected above.
                let s = unsafe { f32x8::force_sums(&k, &recs32, lists.of(i), r32(i), &terms(i)) };
                sink += s[0] + s[1] + s[2] + s[3];
            }
            black_box(sink)
        };
        // How far f32 moves the sums: max over particles of |Δ| / Σ|terms| (scale of a sum).
        let mut worst: Real = 0.0;
        for i in 0..n_fluid {
            let a = lanes::sums(
                Isa::Avx2,
                rsph::simd::Separate,
                &k,
                &recs,
                lists.of(i),
                recs[i].pos,
                &terms(i),
            );
            // SAFETY: AVX2 was detected above.
            let b = unsafe { f32x8::force_sums(&k, &recs32, lists.of(i), r32(i), &terms(i)) };
            let force = Vec2::new(a[2], a[3]);
            let scale = force.length().max(1.0);
            worst = worst.max((Vec2::new(b[2], b[3]) - force).length() / scale);
        }
        run64();
        run32();
        let mut best = [f64::MAX; 2];
        for _ in 0..reps {
            let t = Instant::now();
            run64();
            best[0] = best[0].min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            run32();
            best[1] = best[1].min(t.elapsed().as_secs_f64());
        }
        let per = |s: f64| s / n_fluid as f64 * 1e9;
        println!(
            "dx={dx} h/dx={hf} fluid={n_fluid} list entries/particle={:.1}: force-pass fluid sums, best of {reps}: \
             f64 AVX2 {:.1} ns/particle, f32 AVX2 {:.1} ns/particle, f32 speed-up {:.2}x; \
             max |Δ force sum| / max(|force sum|, 1) = {worst:.2e}",
            lists.total_pairs() as f64 / n_fluid as f64,
            per(best[0]),
            per(best[1]),
            best[0] / best[1],
        );
    }
}
