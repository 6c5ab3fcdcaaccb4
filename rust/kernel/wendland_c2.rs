//! 2D Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012, MNRAS 425, 1068,
//! doi:10.1111/j.1365-2966.2012.21439.x).
//!
//! With `q = r / h` and compact support `q ≤ 2`:
//!
//! ```text
//! W(r)  = α_D (1 − q/2)⁴ (2q + 1),          α_D = 7 / (4 π h²)
//! W'(r) = dW/dr = −5 α_D q (1 − q/2)³ / h
//! ∇_i W_ij = W'(|r_ij|) r_ij / |r_ij|,       r_ij = r_i − r_j
//! ```
//!
//! `W` and `W'` vanish at `q = 2`; `∫ W dA = 1` (tested by quadrature).

use crate::math::{Real, Vec2, PI};

/// Wendland C2 kernel in 2D with smoothing length `h` (support radius `2h`).
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2 {
    h: Real,
    inv_h: Real,
    alpha: Real,
    support: Real,
    support_sq: Real,
    /// `0.5 / h`, so that `1 − q/2 = 1 − r · half_inv_h`.
    half_inv_h: Real,
    /// `−5 α_D / h²`, so that `W'(r)/r = dw_coef (1 − q/2)³`.
    dw_coef: Real,
}

impl WendlandC2 {
    /// Kernel with smoothing length `h > 0`.
    pub fn new(h: Real) -> Self {
        debug_assert!(h > 0.0);
        Self {
            h,
            inv_h: 1.0 / h,
            alpha: 7.0 / (4.0 * PI * h * h),
            support: 2.0 * h,
            support_sq: 4.0 * h * h,
            half_inv_h: 0.5 / h,
            dw_coef: -5.0 * (7.0 / (4.0 * PI * h * h)) / (h * h),
        }
    }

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

    /// `∇_i W_ij` for `r_ij = r_i − r_j` with `|r_ij| = r > 0`.
    #[inline]
    pub fn gradient(&self, r_ij: Vec2, r: Real) -> Vec2 {
        if r <= 0.0 {
            return Vec2::ZERO;
        }
        r_ij * (self.derivative(r) / r)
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
    /// support (`r² < 4h²`): no branch, one precomputed coefficient, a dependency chain of
    /// five operations (the neighbour passes' hot path). Equal to
    /// [`WendlandC2::derivative_over_r`] to round-off (tested); for `r` rounded up to `2h` it
    /// returns `≈ 0` like the branching form.
    #[inline(always)]
    pub fn derivative_over_r_inside(&self, r: Real) -> Real {
        let t = 1.0 - r * self.half_inv_h;
        self.dw_coef * (t * t * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_is_one() {
        // Midpoint quadrature on a lattice 400 points per h: the integrand is C2 so the error
        // is O(spacing²) ≈ 1e-7, below the 1e-6 the spec asks for.
        let h = 0.3;
        let k = WendlandC2::new(h);
        let n = 1600; // points per 2h on each side
        let s = 2.0 * h / n as Real;
        let mut sum = 0.0;
        for i in -n..n {
            for j in -n..n {
                let x = (i as Real + 0.5) * s;
                let y = (j as Real + 0.5) * s;
                sum += k.value((x * x + y * y).sqrt());
            }
        }
        let integral = sum * s * s;
        assert!((integral - 1.0).abs() < 1e-6, "∫W = {integral}");
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let h = 0.02;
        let k = WendlandC2::new(h);
        let eps = 1e-7 * h;
        for i in 1..200 {
            let r = 2.0 * h * i as Real / 200.0;
            let fd = (k.value(r + eps) - k.value(r - eps)) / (2.0 * eps);
            let an = k.derivative(r);
            // Central difference error O(eps²·W''') plus cancellation ≈ 1e-9 of the peak slope.
            let scale = k.alpha / h;
            assert!((fd - an).abs() < 1e-6 * scale, "r={r}: fd={fd} an={an}");
        }
    }

    #[test]
    fn gradient_matches_finite_difference_in_2d() {
        let h = 0.05;
        let k = WendlandC2::new(h);
        let eps = 1e-7;
        for &(x, y) in &[(0.01, 0.02), (-0.03, 0.05), (0.07, -0.01), (0.0, -0.09)] {
            let p = Vec2::new(x, y);
            let g = k.gradient(p, p.length());
            let fx = (k.value(Vec2::new(x + eps, y).length())
                - k.value(Vec2::new(x - eps, y).length()))
                / (2.0 * eps);
            let fy = (k.value(Vec2::new(x, y + eps).length())
                - k.value(Vec2::new(x, y - eps).length()))
                / (2.0 * eps);
            let scale = k.alpha / h;
            assert!((g.x - fx).abs() < 1e-6 * scale && (g.y - fy).abs() < 1e-6 * scale);
        }
    }

    #[test]
    fn branch_free_derivative_equals_branching_form() {
        // Same formula with the constants folded: equal to a few ulp of the peak |W'/r|
        // (5 rounded operations instead of 8; 1e-14 relative is ~50 ulp of headroom).
        for &h in &[0.013, 0.02, 0.7] {
            let k = WendlandC2::new(h);
            let peak = k.derivative_over_r(0.0).abs();
            for i in 0..=1000 {
                let r = 2.0 * h * i as Real / 1000.0;
                let (a, b) = (k.derivative_over_r(r), k.derivative_over_r_inside(r));
                assert!((a - b).abs() <= 1e-14 * peak, "h={h} r={r}: {a} vs {b}");
            }
            // At the edge of the support both vanish (to round-off for the branch-free one).
            assert!(k.derivative_over_r_inside(2.0 * h).abs() <= 1e-14 * peak);
        }
    }

    #[test]
    fn vanishes_at_support() {
        let h = 0.7;
        let k = WendlandC2::new(h);
        assert_eq!(k.value(2.0 * h), 0.0);
        assert_eq!(k.derivative(2.0 * h), 0.0);
        assert_eq!(k.value(2.5 * h), 0.0);
        // Continuity as q → 2⁻: the values just inside are tiny (∝ (1 − q/2)⁴).
        assert!(k.value(2.0 * h * (1.0 - 1e-6)) < 1e-20);
        assert!(k.derivative(2.0 * h * (1.0 - 1e-6)).abs() < 1e-15);
        let expected_centre = 7.0 / (4.0 * PI * h * h);
        assert!((k.value(0.0) - expected_centre).abs() < 1e-14 * expected_centre);
    }
}
