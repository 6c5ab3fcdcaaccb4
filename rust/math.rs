//! Numeric aliases and small helpers, kept in one place so that a later switch to `f32` touches
//! this file only. The spatial dimension is a type parameter ([`crate::dim::Dim`]); [`Vec2`] and
//! [`Mat2`] are its 2D instances, [`Vec3`] and [`Mat3`] its 3D ones.

/// Floating-point type of every physical quantity.
pub type Real = f64;
/// 2D vector of [`Real`].
pub type Vec2 = glam::DVec2;
/// 2×2 matrix of [`Real`] (column-major, glam convention).
pub type Mat2 = glam::DMat2;
/// 3D vector of [`Real`].
pub type Vec3 = glam::DVec3;
/// 3×3 matrix of [`Real`] (column-major, glam convention).
pub type Mat3 = glam::DMat3;

/// π in [`Real`].
pub const PI: Real = std::f64::consts::PI;

/// The arithmetic a kernel polynomial needs of a lane type: a scalar [`Real`] (the reference
/// path) or a SIMD vector of them. The kernels' `derivative_over_r_inside` is written once against it,
/// so every lane type evaluates the same IEEE operations in the same order as the scalar path.
pub trait LaneArith:
    Copy + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self>
{
    /// All lanes equal to `x`.
    fn splat(x: Real) -> Self;
    /// The fused multiply–add `self · b + c` with ONE rounding (IEEE 754 fusedMultiplyAdd),
    /// lane by lane: [`f64::mul_add`] on a scalar, `vfmadd` on a SIMD vector — the same
    /// correctly rounded result in every lane type. Only called through [`Fused`]; a vector
    /// lane type may use it only inside a function compiled with the `fma` target feature
    /// (the scalar one compiles to a C-library call without it, correct but slow).
    fn mul_add(self, b: Self, c: Self) -> Self;
}

impl LaneArith for Real {
    #[inline(always)]
    fn splat(x: Real) -> Self {
        x
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Real::mul_add(self, b, c)
    }
}

/// How the pair terms evaluate `a · b + c`: the compile-time choice of the
/// `multiply_add` parameter (`rust/params.rs`). Every place in the hot loops where a product
/// is an operand of an addition is written `M::mul_add(a, b, c)`, so one source gives two
/// arithmetics:
/// - [`Separate`]: `a · b + c`, two roundings — the arithmetic of the code before the choice
///   existed, bit for bit (the default);
/// - [`Fused`]: one rounding ([`LaneArith::mul_add`]); fewer instructions where the CPU has
///   FMA, results differ from [`Separate`] at round-off.
///
/// Either is the same IEEE operations in every lane type, so the scalar, AVX2 and AVX-512
/// loops stay bitwise equal within one choice.
pub trait MulAdd: Copy + Default + Send + Sync + 'static {
    /// Whether `a · b + c` is rounded once.
    const FUSED: bool;
    /// `a · b + c` in this arithmetic.
    fn mul_add<L: LaneArith>(a: L, b: L, c: L) -> L;
}

/// `a · b + c` rounded twice (product, then sum): see [`MulAdd`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Separate;

/// `a · b + c` rounded once (fused multiply–add): see [`MulAdd`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Fused;

impl MulAdd for Separate {
    const FUSED: bool = false;
    #[inline(always)]
    fn mul_add<L: LaneArith>(a: L, b: L, c: L) -> L {
        a * b + c
    }
}

impl MulAdd for Fused {
    const FUSED: bool = true;
    #[inline(always)]
    fn mul_add<L: LaneArith>(a: L, b: L, c: L) -> L {
        a.mul_add(b, c)
    }
}
