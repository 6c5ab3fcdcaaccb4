//! Lane types: the arithmetic every pair term is written in.
//!
//! A pair term of [`crate::physics`] is one generic function `fn term<L: Lane>(…) -> L`. It is
//! instantiated with `L = f64` for the scalar loop (one neighbour at a time) and with
//! [`F64x4`] for the AVX2 loop (four neighbours side by side); [`crate::lanes`] gathers the
//! operands and adds the results in list order. Because both instances run the very same
//! sequence of IEEE operations — `+ − × ÷ √` correctly rounded, no reassociation, and a fused
//! multiply–add exactly where the source asks for one — the vector loop equals the scalar loop
//! bit for bit by construction.
//!
//! Fused multiply–add is explicit and opt-in: [`LaneArith::mul_add`] rounds once (`f64::mul_add`,
//! `_mm256_fmadd_pd`, `_mm512_fmadd_pd`), and the pair terms write every `a · b + c` as
//! `M::mul_add(a, b, c)` with `M: `[`MulAdd`] chosen at compile time ([`Separate`]: two
//! roundings, the arithmetic of the default `multiply_add = "separate"`; [`Fused`]: one).
//! Rust never contracts `a * b + c` by itself, so [`Separate`] is exactly that.
//!
//! A new instruction set is one more type implementing [`Lane`] plus its gather/accumulate
//! loop in [`crate::lanes`] ([`F64x4`] AVX2, [`F64x8`] AVX-512).

use crate::dim::{Dim, Dims, Vector, VectorOf};
use crate::math::Real;
pub use crate::math::{Fused, LaneArith, MulAdd, Separate};
use std::ops::{Add, Div, Sub};

/// A number, or a vector of numbers computed side by side ("lanes"), with the operations the
/// pair terms use. Every operation is lane-wise and correctly rounded. `+ − ×` and `splat`
/// come from [`LaneArith`], the part the kernels' hot path needs.
pub trait Lane: LaneArith + Div<Output = Self> {
    /// Number of lanes.
    const WIDTH: usize;
    /// Lane-wise correctly rounded square root.
    fn sqrt(self) -> Self;
    /// `self` in the lanes where `a < b` (ordered: false for NaN), `+0.0` in the others.
    fn keep_where_lt(self, a: Self, b: Self) -> Self;
}

impl Lane for Real {
    const WIDTH: usize = 1;
    #[inline(always)]
    fn sqrt(self) -> Self {
        Real::sqrt(self)
    }
    #[inline(always)]
    fn keep_where_lt(self, a: Self, b: Self) -> Self {
        if a < b {
            self
        } else {
            0.0
        }
    }
}

/// A `D`-component vector of lanes (`D` = 2 or 3). Component-wise `+ −`, scaling by a lane,
/// and the dot product `Σ_k a_k b_k` summed in component order (for `D = 2` exactly
/// `a.x·b.x + a.y·b.y`, as `glam` computes it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LVec<L, const D: usize>(pub [L; D]);

impl<L: Lane, const D: usize> LVec<L, D> {
    /// `x` in every component and lane.
    #[inline(always)]
    pub fn splat(x: Real) -> Self {
        Self([L::splat(x); D])
    }

    /// `Σ_k a_k b_k`, in component order.
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.dot_as::<Separate>(o)
    }

    /// `Σ_k a_k b_k`, in component order, in the arithmetic `M`: `s = a_0 b_0`, then
    /// `s = M::mul_add(a_k, b_k, s)` (with [`Separate`] exactly [`LVec::dot`]).
    #[inline(always)]
    pub fn dot_as<M: MulAdd>(self, o: Self) -> L {
        let mut s = self.0[0] * o.0[0];
        for k in 1..D {
            s = M::mul_add(self.0[k], o.0[k], s);
        }
        s
    }
}

impl<L: Lane, const D: usize> LVec<L, D>
where
    Dims<D>: Dim,
{
    /// The vector `v` in every lane (component `k` of the result is `v_k` splatted).
    #[inline(always)]
    pub fn splat_vector(v: VectorOf<D>) -> Self {
        Self(std::array::from_fn(|k| L::splat(v[k])))
    }
}

impl<const D: usize> LVec<Real, D>
where
    Dims<D>: Dim,
{
    /// The one-lane vector of `v`.
    #[inline(always)]
    pub fn of(v: VectorOf<D>) -> Self {
        Self(std::array::from_fn(|k| v[k]))
    }

    /// Back to the vector type of the dimension.
    #[inline(always)]
    pub fn vector(self) -> VectorOf<D> {
        <VectorOf<D> as Vector>::from_fn(|k| self.0[k])
    }
}

impl<L: Lane> LVec<L, 2> {
    /// `v` in every lane.
    #[inline(always)]
    pub fn splat_vec2(v: crate::math::Vec2) -> Self {
        Self([L::splat(v.x), L::splat(v.y)])
    }
}

impl<L: Lane, const D: usize> Add for LVec<L, D> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self(std::array::from_fn(|k| self.0[k] + o.0[k]))
    }
}

impl<L: Lane, const D: usize> Sub for LVec<L, D> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self(std::array::from_fn(|k| self.0[k] - o.0[k]))
    }
}

impl<L: Lane, const D: usize> std::ops::Mul<L> for LVec<L, D> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: L) -> Self {
        Self(std::array::from_fn(|k| self.0[k] * s))
    }
}

impl From<crate::math::Vec2> for LVec<Real, 2> {
    #[inline(always)]
    fn from(v: crate::math::Vec2) -> Self {
        Self([v.x, v.y])
    }
}

impl From<LVec<Real, 2>> for crate::math::Vec2 {
    #[inline(always)]
    fn from(v: LVec<Real, 2>) -> Self {
        Self::new(v.0[0], v.0[1])
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::F64x4;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Lane;
    use crate::math::{LaneArith, Real};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    /// Four `f64` lanes in an AVX `__m256d`.
    ///
    /// Only for code that runs inside a `#[target_feature(enable = "avx2")]` function entered
    /// after [`crate::lanes::Isa::detect`] found AVX2: the operations are `#[inline(always)]`
    /// so that they, and the intrinsics they call, are compiled into that function.
    #[derive(Debug, Clone, Copy)]
    #[repr(transparent)]
    pub struct F64x4(pub __m256d);

    // SAFETY (every `unsafe` block below): AVX intrinsics on values only, no memory access;
    // a `F64x4` exists only on a CPU with AVX2 (see the type's documentation), and its
    // `mul_add` is reached only through `Fused`, whose AVX2 loop runs after FMA was detected.
    impl LaneArith for F64x4 {
        #[inline(always)]
        fn splat(x: Real) -> Self {
            Self(unsafe { _mm256_set1_pd(x) })
        }
        /// `vfmadd`: only inside functions compiled with `fma` (the AVX2 + FMA loop).
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            Self(unsafe { _mm256_fmadd_pd(self.0, b.0, c.0) })
        }
    }

    impl Lane for F64x4 {
        const WIDTH: usize = 4;
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn keep_where_lt(self, a: Self, b: Self) -> Self {
            Self(unsafe { _mm256_and_pd(self.0, _mm256_cmp_pd(a.0, b.0, _CMP_LT_OQ)) })
        }
    }

    impl Add for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            Self(unsafe { _mm256_add_pd(self.0, o.0) })
        }
    }

    impl Sub for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            Self(unsafe { _mm256_sub_pd(self.0, o.0) })
        }
    }

    impl Mul for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            Self(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
    }

    impl Div for F64x4 {
        type Output = Self;
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            Self(unsafe { _mm256_div_pd(self.0, o.0) })
        }
    }

    impl F64x4 {
        /// The four lanes.
        #[inline(always)]
        pub fn to_array(self) -> [Real; 4] {
            let mut out = [0.0; 4];
            // SAFETY: unaligned store into a 4-element array.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx512::F64x8;

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::Lane;
    use crate::math::{LaneArith, Real};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    /// Eight `f64` lanes in an AVX-512 `__m512d`.
    ///
    /// Only for code that runs inside a `#[target_feature(enable = "avx512f")]` function
    /// entered after [`crate::lanes::Isa::detect`] found AVX-512F (see [`super::F64x4`]). The
    /// operations are the same correctly rounded IEEE operations as on `f64` and `F64x4`, lane
    /// by lane, so a pair term on `F64x8` gives the bits of the scalar term in every lane.
    #[derive(Debug, Clone, Copy)]
    #[repr(transparent)]
    pub struct F64x8(pub __m512d);

    // SAFETY (every `unsafe` block below): AVX-512F intrinsics on values only, no memory
    // access; a `F64x8` exists only on a CPU with AVX-512F (see the type's documentation).
    impl LaneArith for F64x8 {
        #[inline(always)]
        fn splat(x: Real) -> Self {
            Self(unsafe { _mm512_set1_pd(x) })
        }
        /// `vfmadd` (every AVX-512F CPU has FMA; the loop is compiled with it).
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            Self(unsafe { _mm512_fmadd_pd(self.0, b.0, c.0) })
        }
    }

    impl Lane for F64x8 {
        const WIDTH: usize = 8;
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn keep_where_lt(self, a: Self, b: Self) -> Self {
            // Zero-masking move: `+0.0` where the (ordered) comparison is false.
            Self(unsafe { _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(a.0, b.0, _CMP_LT_OQ), self.0) })
        }
    }

    impl Add for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            Self(unsafe { _mm512_add_pd(self.0, o.0) })
        }
    }

    impl Sub for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            Self(unsafe { _mm512_sub_pd(self.0, o.0) })
        }
    }

    impl Mul for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            Self(unsafe { _mm512_mul_pd(self.0, o.0) })
        }
    }

    impl Div for F64x8 {
        type Output = Self;
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            Self(unsafe { _mm512_div_pd(self.0, o.0) })
        }
    }

    impl F64x8 {
        /// The eight lanes.
        #[inline(always)]
        pub fn to_array(self) -> [Real; 8] {
            let mut out = [0.0; 8];
            // SAFETY: unaligned store into an 8-element array.
            unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_is_component_order_like_glam() {
        let a = crate::math::Vec2::new(0.1, 0.7);
        let b = crate::math::Vec2::new(-3.3, 1e-3);
        let (la, lb): (LVec<Real, 2>, LVec<Real, 2>) = (a.into(), b.into());
        assert_eq!(la.dot(lb).to_bits(), a.dot(b).to_bits());
        assert_eq!(0.5.keep_where_lt(1.0, 2.0), 0.5);
        assert_eq!(0.5.keep_where_lt(2.0, 2.0), 0.0);
        assert_eq!(0.5.keep_where_lt(Real::NAN, 2.0), 0.0);
    }
}
