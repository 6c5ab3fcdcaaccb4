//! Wendland C2 kernel (Wendland 1995, Adv. Comput. Math. 4, 389, doi:10.1007/BF02123482;
//! normalisation of Dehnen & Aly 2012, MNRAS 425, 1068, doi:10.1111/j.1365-2966.2012.21439.x),
//! in `D = 2` or `3` dimensions.
//!
//! With `q = r / h` and compact support `q ≤ 2`:
//!
//! ```text
//! W(r)    = α_D (1 − q/2)⁴ (2q + 1),        α_2 = 7 / (4π h²),  α_3 = 21 / (16π h³)
//! W'(r)   = dW/dr = −5 α_D q (1 − q/2)³ / h
//! W'(r)/r = −5 α_D (1 − q/2)³ / h²
//! ∇_i W_ij = W'(|r_ij|) r_ij / |r_ij|,     r_ij = r_i − r_j
//! ```
//!
//! `W` and `W'` vanish at `q = 2`; `∫ W dV = 1` (tested by quadrature in [`crate::kernel`]).
//! [`WendlandC2`] without a parameter is the 2D kernel; its constants are computed with the
//! same operations in the same order as before the dimension became a parameter (tested bit
//! for bit below), so 2D results are unchanged.

use super::Kernel;
use crate::dim::{Dim, D2};
use crate::math::{LaneArith, MulAdd, Real, Separate, Vec2, PI};
use std::marker::PhantomData;

/// Wendland C2 kernel in dimension `D` (2D by default) with smoothing length `h` (support
/// radius `2h`).
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2<D: Dim = D2> {
    h: Real,
    inv_h: Real,
    alpha: Real,
    support: Real,
    support_sq: Real,
    /// `0.5 / h`, so that `1 − q/2 = 1 − r · half_inv_h`.
    half_inv_h: Real,
    /// `−5 α_D / h²`, so that `W'(r)/r = dw_coef (1 − q/2)³`.
    dw_coef: Real,
    dim: PhantomData<D>,
}

/// `α_D = NORM[D − 2].0 / (NORM[D − 2].1 π hᴰ)`.
const NORM: [(Real, Real); 2] = [(7.0, 4.0), (21.0, 16.0)];

impl WendlandC2<D2> {
    /// 2D kernel with smoothing length `h > 0` (for any dimension: [`Kernel::new`]).
    pub fn new(h: Real) -> Self {
        <Self as Kernel<D2>>::new(h)
    }
}

impl<D: Dim> WendlandC2<D> {
    /// Smoothing length `h`.
    #[inline]
    pub fn h(&self) -> Real {
        self.h
    }

    /// Support radius `2h`.
    #[inline]
    pub fn support(&self) -> Real {
        self.support
    }

    /// Squared support radius `4h²`.
    #[inline]
    pub fn support_sq(&self) -> Real {
        self.support_sq
    }

    /// `W(r)`; zero for `r ≥ 2h`.
    #[inline]
    pub fn value(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.alpha * t2 * t2 * (2.0 * q + 1.0)
    }

    /// `W'(r) = dW/dr`; zero for `r ≥ 2h` (and at `r = 0`).
    #[inline]
    pub fn derivative(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        -5.0 * self.alpha * q * t * t * t * self.inv_h
    }

    /// `W'(r)/r`, the scalar factor of the gradient (finite at `r → 0`).
    #[inline]
    pub fn derivative_over_r(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        -5.0 * self.alpha * t * t * t * self.inv_h * self.inv_h
    }

    /// `(0.5/h, −5 α_D/h²)`: the constants of [`WendlandC2::derivative_over_r_inside`], for
    /// vectorised copies of it.
    #[inline(always)]
    pub fn inside_coefficients(&self) -> (Real, Real) {
        (self.half_inv_h, self.dw_coef)
    }

    /// `W'(r) / r = −5 α_D (1 − q/2)³ / h²` for a pair already known to lie inside the
    /// support (`r² < 4h²`), on any lane type: `t = 1 − r · (0.5/h)`, then
    /// `dw_coef · ((t · t) · t)` — no branch, one precomputed coefficient, a dependency chain
    /// of five operations (the neighbour passes' hot path). Equal to
    /// [`WendlandC2::derivative_over_r`] to round-off (tested); for `r` rounded up to `2h` it
    /// returns `≈ 0` like the branching form.
    #[inline(always)]
    pub fn derivative_over_r_inside<L: LaneArith>(&self, r: L) -> L {
        self.derivative_over_r_inside_as::<Separate, L>(r)
    }

    /// [`WendlandC2::derivative_over_r_inside`] with `t = M::mul_add(r, −0.5/h, 1)`
    /// ([`MulAdd`]; with [`Separate`] bitwise `1 − r · (0.5/h)`: the negation is exact).
    #[inline(always)]
    pub fn derivative_over_r_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L {
        let t = M::mul_add(r, L::splat(-self.half_inv_h), L::splat(1.0));
        L::splat(self.dw_coef) * (t * t * t)
    }
}

impl WendlandC2<D2> {
    /// `∇_i W_ij` for `r_ij = r_i − r_j` with `|r_ij| = r > 0` (2D; any dimension:
    /// [`Kernel::gradient`]).
    #[inline]
    pub fn gradient(&self, r_ij: Vec2, r: Real) -> Vec2 {
        <Self as Kernel<D2>>::gradient(self, r_ij, r)
    }
}

impl<D: Dim> Kernel<D> for WendlandC2<D> {
    fn new(h: Real) -> Self {
        debug_assert!(h > 0.0);
        let (num, den) = NORM[D::D - 2];
        // 2D: 7 / (4π h h), multiplied left to right as the former `7.0 / (4.0 * PI * h * h)`.
        let alpha = num / D::times_h_pow(den * PI, h);
        Self {
            h,
            inv_h: 1.0 / h,
            alpha,
            support: 2.0 * h,
            support_sq: 4.0 * h * h,
            half_inv_h: 0.5 / h,
            dw_coef: -5.0 * alpha / (h * h),
            dim: PhantomData,
        }
    }
    #[inline(always)]
    fn h(&self) -> Real {
        WendlandC2::h(self)
    }
    #[inline(always)]
    fn support(&self) -> Real {
        WendlandC2::support(self)
    }
    #[inline(always)]
    fn support_sq(&self) -> Real {
        WendlandC2::support_sq(self)
    }
    #[inline(always)]
    fn value(&self, r: Real) -> Real {
        WendlandC2::value(self, r)
    }
    #[inline(always)]
    fn derivative(&self, r: Real) -> Real {
        WendlandC2::derivative(self, r)
    }
    #[inline(always)]
    fn derivative_over_r(&self, r: Real) -> Real {
        WendlandC2::derivative_over_r(self, r)
    }
    #[inline(always)]
    fn derivative_over_r_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L {
        WendlandC2::derivative_over_r_inside_as::<M, L>(self, r)
    }
    /// `t = 1 − r · (0.5/h)`, `q = r / h`, then `α t⁴ (2q + 1)` (both `a · b + c` as
    /// `M::mul_add`).
    #[inline(always)]
    fn value_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L {
        let t = M::mul_add(r, L::splat(-self.half_inv_h), L::splat(1.0));
        let t2 = t * t;
        let q = r * L::splat(self.inv_h);
        L::splat(self.alpha) * (t2 * t2) * M::mul_add(L::splat(2.0), q, L::splat(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_are_those_of_the_2d_only_code() {
        // The 2D constants, bit for bit, as the kernel computed them before it was generic
        // over the dimension (the state checksums depend on it).
        for &h in &[0.0065, 0.01, 0.013, 0.02, 0.3, 0.7, 1.0 / 3.0] {
            let k = WendlandC2::new(h);
            assert_eq!(k.alpha.to_bits(), (7.0 / (4.0 * PI * h * h)).to_bits());
            let dw = -5.0 * (7.0 / (4.0 * PI * h * h)) / (h * h);
            assert_eq!(k.dw_coef.to_bits(), dw.to_bits());
            assert_eq!(k.half_inv_h.to_bits(), (0.5 / h).to_bits());
            assert_eq!(k.support_sq.to_bits(), (4.0 * h * h).to_bits());
            let r = 0.77 * h;
            let t = 1.0 - r * (0.5 / h);
            assert_eq!(
                k.derivative_over_r_inside(r).to_bits(),
                (dw * (t * t * t)).to_bits()
            );
        }
    }

    #[test]
    fn gradient_is_parallel_to_the_separation() {
        let k = WendlandC2::new(0.05);
        let p = Vec2::new(0.03, -0.04);
        let g = k.gradient(p, p.length());
        assert!(g.perp_dot(p).abs() < 1e-12 * g.length() * p.length());
        assert!(g.dot(p) < 0.0); // W decreases outwards
        assert_eq!(k.gradient(Vec2::ZERO, 0.0), Vec2::ZERO);
    }
}
