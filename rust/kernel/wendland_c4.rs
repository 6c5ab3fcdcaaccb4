//! Wendland C4 kernel (Wendland 1995, Adv. Comput. Math. 4, 389, doi:10.1007/BF02123482;
//! normalisation of Dehnen & Aly 2012, MNRAS 425, 1068, doi:10.1111/j.1365-2966.2012.21439.x,
//! their `ψ(x) = (1 − x)⁶ (1 + 6x + 35x²/3)` with `x = r/H = q/2`), in `D = 2` or `3`
//! dimensions. Smoother than C2 and, like every Wendland function, free of the pairing
//! instability at any neighbour number (Dehnen & Aly 2012, §3); its better accuracy needs a
//! larger support in particle spacings (`h/dx`) to show.
//!
//! With `q = r / h`, `t = 1 − q/2` and compact support `q ≤ 2`:
//!
//! ```text
//! W(r)    = α_D t⁶ (35q²/12 + 3q + 1),      α_2 = 9 / (4π h²),  α_3 = 495 / (256π h³)
//! W'(r)   = dW/dr = −(14/3) α_D q (1 + 5q/2) t⁵ / h
//! W'(r)/r = −(14/3) α_D (1 + 5q/2) t⁵ / h²  =  −(14/3) α_D (6 − 5t) t⁵ / h²
//! ```
//!
//! (`dψ/dx = −(56/3) x (1 + 5x) (1 − x)⁵`, and `dW/dr = α_D ψ'(q/2) / (2h)`.) `W` and `W'`
//! vanish at `q = 2`; `∫ W dV = 1` (tested by quadrature in [`crate::kernel`]).

use super::Kernel;
use crate::dim::{Dim, D2};
use crate::math::{LaneArith, MulAdd, Real, PI};
use std::marker::PhantomData;

/// Wendland C4 kernel in dimension `D` (2D by default) with smoothing length `h` (support
/// radius `2h`).
#[derive(Debug, Clone, Copy)]
pub struct WendlandC4<D: Dim = D2> {
    h: Real,
    inv_h: Real,
    alpha: Real,
    support: Real,
    support_sq: Real,
    /// `0.5 / h`, so that `t = 1 − q/2 = 1 − r · half_inv_h`.
    half_inv_h: Real,
    /// `−(14/3) α_D / h²`, so that `W'(r)/r = dw_coef (6 − 5t) t⁵`.
    dw_coef: Real,
    dim: PhantomData<D>,
}

/// `α_D = NORM[D − 2].0 / (NORM[D − 2].1 π hᴰ)`.
const NORM: [(Real, Real); 2] = [(9.0, 4.0), (495.0, 256.0)];

impl<D: Dim> Kernel<D> for WendlandC4<D> {
    fn new(h: Real) -> Self {
        debug_assert!(h > 0.0);
        let (num, den) = NORM[D::D - 2];
        let alpha = num / D::times_h_pow(den * PI, h);
        Self {
            h,
            inv_h: 1.0 / h,
            alpha,
            support: 2.0 * h,
            support_sq: 4.0 * h * h,
            half_inv_h: 0.5 / h,
            dw_coef: -(14.0 / 3.0) * alpha / (h * h),
            dim: PhantomData,
        }
    }
    #[inline(always)]
    fn h(&self) -> Real {
        self.h
    }
    #[inline(always)]
    fn support(&self) -> Real {
        self.support
    }
    #[inline(always)]
    fn support_sq(&self) -> Real {
        self.support_sq
    }
    #[inline]
    fn value(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.alpha * (t2 * t2 * t2) * (1.0 + q * (3.0 + q * (35.0 / 12.0)))
    }
    #[inline]
    fn derivative(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        -(14.0 / 3.0) * self.alpha * q * (1.0 + 2.5 * q) * (t2 * t2 * t) * self.inv_h
    }
    #[inline]
    fn derivative_over_r(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        -(14.0 / 3.0) * self.alpha * (1.0 + 2.5 * q) * (t2 * t2 * t) * self.inv_h * self.inv_h
    }
    /// `t = 1 − r · (0.5/h)`, `q = r / h`, then `α t⁶ (1 + q (3 + 35q/12))`.
    #[inline(always)]
    fn value_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L {
        let t = M::mul_add(r, L::splat(-self.half_inv_h), L::splat(1.0));
        let t2 = t * t;
        let q = r * L::splat(self.inv_h);
        let inner = M::mul_add(q, L::splat(35.0 / 12.0), L::splat(3.0));
        L::splat(self.alpha) * (t2 * t2 * t2) * M::mul_add(q, inner, L::splat(1.0))
    }
    /// `t = 1 − r · (0.5/h)`, then `dw_coef · (t⁴ · t) · (6 − 5t)` (`1 + 5q/2 = 6 − 5t`).
    #[inline(always)]
    fn derivative_over_r_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L {
        let t = M::mul_add(r, L::splat(-self.half_inv_h), L::splat(1.0));
        let t2 = t * t;
        L::splat(self.dw_coef) * (t2 * t2 * t) * M::mul_add(L::splat(-5.0), t, L::splat(6.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D3;

    #[test]
    fn is_smoother_than_c2_near_the_edge() {
        // W_C4 ∝ (1 − q/2)⁶ against W_C2 ∝ (1 − q/2)⁴: at q = 2 − 2ε (1 − q/2 = ε) the
        // ratio of the shape functions W(q)/W(0) is ε² · P4(2)/P2(2) to first order, with the
        // polynomial factors P4(2) = 1 + 6 + 35/3 = 56/3 and P2(2) = 5. 1 % covers the O(ε)
        // change of the polynomials over [2 − 2ε, 2].
        let (c4, c2) = (
            <WendlandC4<D3> as Kernel<D3>>::new(1.0),
            <super::super::WendlandC2<D3> as Kernel<D3>>::new(1.0),
        );
        let eps: Real = 1e-3;
        let q = 2.0 - 2.0 * eps;
        let ratio = (c4.value(q) / c4.value(0.0)) / (c2.value(q) / c2.value(0.0));
        let expected = eps * eps * (56.0 / 3.0) / 5.0;
        assert!(
            (ratio / expected - 1.0).abs() < 1e-2,
            "{ratio} vs {expected}"
        );
    }
}
