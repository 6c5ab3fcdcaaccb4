//! Smoothing kernels, generic over the dimension ([`crate::dim::Dim`]).
//!
//! Every kernel implements [`Kernel`]: `W(r)`, `W'(r) = dW/dr`, `W'(r)/r` (the factor of the
//! gradient `∇_i W_ij = (W'/r) r_ij`, in a branching form and in the branch-free form the
//! neighbour passes use for pairs already inside the support) and the support radius `2h`.
//! The variants:
//!
//! | kernel | `W(q)/α_D`, `q = r/h ≤ 2` | `α_D` 2D | `α_D` 3D |
//! |---|---|---|---|
//! | [`WendlandC2`] | `(1 − q/2)⁴ (2q + 1)` | `7 / (4π h²)` | `21 / (16π h³)` |
//! | [`WendlandC4`] | `(1 − q/2)⁶ (35q²/12 + 3q + 1)` | `9 / (4π h²)` | `495 / (256π h³)` |
//!
//! (Wendland 1995, Adv. Comput. Math. 4, 389, doi:10.1007/BF02123482; normalisations of
//! Dehnen & Aly 2012, MNRAS 425, 1068, doi:10.1111/j.1365-2966.2012.21439.x, Table 1, there
//! written for the support radius `H = 2h`.) Each module documents its derivatives; the tests
//! check `∫W = 1`, the derivatives against finite differences, `W = W' = 0` at `q = 2` and a
//! hand-computed value, in 2D and 3D.
//!
//! A run-time kernel choice is made once per pass (an enum dispatching to monomorphised
//! passes over `K: Kernel<D>`), never per pair.
pub mod wendland_c2;
pub mod wendland_c4;
pub use wendland_c2::WendlandC2;
pub use wendland_c4::WendlandC4;

use crate::dim::{Dim, Vector};
use crate::math::{LaneArith, MulAdd, Real, Separate};

/// A radial smoothing kernel with compact support `r < 2h` in dimension `D`.
pub trait Kernel<D: Dim>: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// Kernel with smoothing length `h > 0`.
    fn new(h: Real) -> Self;

    /// Smoothing length `h`.
    fn h(&self) -> Real;

    /// Support radius `2h`.
    fn support(&self) -> Real;

    /// Squared support radius `4h²`.
    fn support_sq(&self) -> Real;

    /// `W(r)`; zero for `r ≥ 2h`.
    fn value(&self, r: Real) -> Real;

    /// `W'(r) = dW/dr`; zero for `r ≥ 2h` (and at `r = 0`).
    fn derivative(&self, r: Real) -> Real;

    /// `W'(r)/r` (finite at `r → 0`); zero for `r ≥ 2h`.
    fn derivative_over_r(&self, r: Real) -> Real;

    /// `W'(r)/r` for pairs already known to lie inside the support (`r² < 4h²`), without a
    /// branch, on any lane type (`L = Real` for the scalar path, a SIMD vector for the
    /// lane-parallel one): the neighbour passes' hot path. Equal to
    /// [`Kernel::derivative_over_r`] to round-off; `≈ 0` for `r` rounded up to `2h`.
    /// [`Kernel::derivative_over_r_inside_as`] with [`Separate`] multiply–adds.
    #[inline(always)]
    fn derivative_over_r_inside<L: LaneArith>(&self, r: L) -> L {
        self.derivative_over_r_inside_as::<Separate, L>(r)
    }

    /// [`Kernel::derivative_over_r_inside`] with every `a · b + c` of the polynomial
    /// evaluated as `M::mul_add(a, b, c)` ([`MulAdd`]): with [`Separate`] bit for bit the
    /// form written out in the kernel's docs, with [`crate::math::Fused`] rounded once.
    fn derivative_over_r_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L;

    /// [`Kernel::value_inside_as`] with [`Separate`] multiply–adds.
    #[inline(always)]
    fn value_inside<L: LaneArith>(&self, r: L) -> L {
        self.value_inside_as::<Separate, L>(r)
    }

    /// `W(r)` for pairs inside the support, without a branch, on any lane type (as
    /// [`Kernel::derivative_over_r_inside`], multiply–adds in the arithmetic `M`); equal to
    /// [`Kernel::value`] to round-off.
    fn value_inside_as<M: MulAdd, L: LaneArith>(&self, r: L) -> L;

    /// `∇_i W_ij = W'(r) r_ij / r` for `r_ij = r_i − r_j`, `|r_ij| = r` (zero for `r ≤ 0`).
    #[inline]
    fn gradient(&self, r_ij: D::Vector, r: Real) -> D::Vector {
        if r <= 0.0 {
            return D::Vector::ZERO;
        }
        r_ij * (self.derivative(r) / r)
    }
}

#[cfg(test)]
mod tests {
    //! Properties every kernel must have, checked for each kernel in 2D and 3D.
    use super::*;
    use crate::dim::{D2, D3};
    use crate::math::Fused;
    use crate::math::PI;

    /// `∫ W dV` by the midpoint rule on a lattice of spacing `2h/n` over the positive orthant
    /// (the lattice and the kernel are symmetric under each reflection `x_a → −x_a`, so the
    /// full sum is `2^D` times the orthant's).
    fn lattice_integral<D: Dim, K: Kernel<D>>(k: &K, n: usize) -> Real {
        let s = k.support() / n as Real;
        let mut sum = 0.0;
        let mut idx = vec![0usize; D::D];
        'outer: loop {
            let p = D::Vector::from_fn(|a| (idx[a] as Real + 0.5) * s);
            sum += k.value(p.length());
            for a in 0..D::D {
                idx[a] += 1;
                if idx[a] < n {
                    continue 'outer;
                }
                idx[a] = 0;
            }
            break;
        }
        let mut cell = 1.0;
        for _ in 0..D::D {
            cell *= 2.0 * s;
        }
        sum * cell
    }

    fn check_normalisation<D: Dim, K: Kernel<D>>(n: usize, tol: Real) {
        let k = K::new(0.3);
        let integral = lattice_integral::<D, K>(&k, n);
        println!(
            "{} D={}: ∫W − 1 = {:.2e} (n = {n})",
            std::any::type_name::<K>(),
            D::D,
            integral - 1.0
        );
        assert!(
            (integral - 1.0).abs() < tol,
            "{} D={}: ∫W = {integral}",
            std::any::type_name::<K>(),
            D::D
        );
    }

    #[test]
    fn integral_is_one() {
        // Midpoint rule with n points per support radius. For a compactly supported radial
        // function that is C2 (C4) everywhere, the lattice sum converges faster than the
        // O((2h/n)²) of the midpoint rule's generic bound; measured errors at these n:
        // C2 2D −8e-14 (n = 400), 3D −9e-13 (n = 100); C4 2D −3e-14, 3D −5e-13. The bound
        // 1e-9 leaves a margin of 1000 over that quadrature error and pins α_D to nine digits;
        // a wrong normalisation (e.g. the other dimension's) fails by O(1).
        check_normalisation::<D2, WendlandC2<D2>>(400, 1e-9);
        check_normalisation::<D3, WendlandC2<D3>>(100, 1e-9);
        check_normalisation::<D2, WendlandC4<D2>>(400, 1e-9);
        check_normalisation::<D3, WendlandC4<D3>>(100, 1e-9);
    }

    fn check_derivatives<D: Dim, K: Kernel<D>>() {
        let h = 0.02;
        let k = K::new(h);
        let peak_slope = k.derivative_over_r(0.0).abs() * h; // |W'| is O(α/h)
        let eps = 1e-7 * h;
        for i in 1..200 {
            let r = 2.0 * h * i as Real / 200.0;
            let fd = (k.value(r + eps) - k.value(r - eps)) / (2.0 * eps);
            // Central difference: truncation O(eps² W''') ≈ 1e-14 and cancellation
            // ≈ ulp(W)/eps ≈ 1e-9 relative to the peak slope; 1e-6 leaves a margin of 1000.
            assert!(
                (fd - k.derivative(r)).abs() < 1e-6 * peak_slope,
                "{} D={} r={r}",
                std::any::type_name::<K>(),
                D::D
            );
            let over_r = k.derivative_over_r(r);
            assert!((over_r * r - k.derivative(r)).abs() <= 1e-14 * peak_slope);
        }
        // The gradient, component by component, against central differences of W(|x|).
        let h = 0.05;
        let k = K::new(h);
        let peak_slope = k.derivative_over_r(0.0).abs() * h;
        let eps = 1e-7;
        for &(a, b, c) in &[(0.01, 0.02, -0.01), (-0.03, 0.05, 0.02), (0.07, -0.01, 0.0)] {
            let p = D::Vector::from_fn(|i| [a, b, c][i]);
            let g = k.gradient(p, p.length());
            for axis in 0..D::D {
                let e = D::Vector::from_fn(|i| if i == axis { eps } else { 0.0 });
                let fd = (k.value((p + e).length()) - k.value((p - e).length())) / (2.0 * eps);
                assert!(
                    (g.component(axis) - fd).abs() < 1e-6 * peak_slope,
                    "{} D={} axis {axis}",
                    std::any::type_name::<K>(),
                    D::D
                );
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        check_derivatives::<D2, WendlandC2<D2>>();
        check_derivatives::<D3, WendlandC2<D3>>();
        check_derivatives::<D2, WendlandC4<D2>>();
        check_derivatives::<D3, WendlandC4<D3>>();
    }

    fn check_support_edge<D: Dim, K: Kernel<D>>() {
        for &h in &[0.013, 0.7] {
            let k = K::new(h);
            assert_eq!(k.support(), 2.0 * h);
            assert_eq!(k.support_sq(), 4.0 * h * h);
            let w0 = k.value(0.0);
            let peak = k.derivative_over_r(0.0).abs();
            // Exactly zero from q = r/h ≥ 2 on. For h = 0.7, (2h)·(1/h) rounds to 2 exactly;
            // for h = 0.013 it rounds to 2 − ulp, and W(2h) is then (ulp/2)⁴ α_D ≈ 1e-60 α_D.
            for r in [2.0 * h, 2.5 * h] {
                if r * (1.0 / h) >= 2.0 {
                    assert_eq!(k.value(r), 0.0);
                    assert_eq!(k.derivative(r), 0.0);
                    assert_eq!(k.derivative_over_r(r), 0.0);
                } else {
                    assert!(k.value(r) <= 1e-50 * w0);
                    assert!(k.derivative(r).abs() <= 1e-40 * peak * h);
                }
            }
            // Continuity as q → 2⁻: W ∝ (1 − q/2)⁴ or ⁶, W' ∝ (1 − q/2)³ or ⁵.
            let r = 2.0 * h * (1.0 - 1e-6);
            assert!(k.value(r) < 1e-20 * w0);
            assert!(k.derivative(r).abs() < 1e-15 * peak * h);
            // Branch-free form: equal to the branching one to a few ulp of the peak (1e-14
            // relative is ~50 ulp of headroom), ≈ 0 at the edge.
            for i in 0..=1000 {
                let r = 2.0 * h * i as Real / 1000.0;
                let (a, b) = (k.derivative_over_r(r), k.derivative_over_r_inside(r));
                assert!(
                    (a - b).abs() <= 1e-14 * peak,
                    "{} h={h} r={r}: {a} vs {b}",
                    std::any::type_name::<K>()
                );
            }
            assert!(k.derivative_over_r_inside(2.0 * h).abs() <= 1e-14 * peak);
        }
    }

    #[test]
    fn vanish_at_the_support_radius() {
        check_support_edge::<D2, WendlandC2<D2>>();
        check_support_edge::<D3, WendlandC2<D3>>();
        check_support_edge::<D2, WendlandC4<D2>>();
        check_support_edge::<D3, WendlandC4<D3>>();
    }

    /// A 4-wide lane type, element by element, to check that the lane-generic hot path gives
    /// each lane exactly the scalar result (what a SIMD instance must do).
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Four([Real; 4]);
    impl std::ops::Add for Four {
        type Output = Self;
        fn add(self, o: Self) -> Self {
            Four(std::array::from_fn(|l| self.0[l] + o.0[l]))
        }
    }
    impl std::ops::Sub for Four {
        type Output = Self;
        fn sub(self, o: Self) -> Self {
            Four(std::array::from_fn(|l| self.0[l] - o.0[l]))
        }
    }
    impl std::ops::Mul for Four {
        type Output = Self;
        fn mul(self, o: Self) -> Self {
            Four(std::array::from_fn(|l| self.0[l] * o.0[l]))
        }
    }
    impl LaneArith for Four {
        fn splat(x: Real) -> Self {
            Four([x; 4])
        }
        fn mul_add(self, b: Self, c: Self) -> Self {
            Four(std::array::from_fn(|l| self.0[l].mul_add(b.0[l], c.0[l])))
        }
    }

    fn check_lanes_equal_scalar<D: Dim, K: Kernel<D>>() {
        let k = K::new(0.013);
        for i in 0..250 {
            let r: [Real; 4] = std::array::from_fn(|l| k.support() * (4 * i + l) as Real / 1000.0);
            let v = k.derivative_over_r_inside(Four(r));
            let w = k.value_inside(Four(r));
            let vf = k.derivative_over_r_inside_as::<Fused, _>(Four(r));
            let wf = k.value_inside_as::<Fused, _>(Four(r));
            for l in 0..4 {
                assert_eq!(v.0[l].to_bits(), k.derivative_over_r_inside(r[l]).to_bits());
                assert_eq!(w.0[l].to_bits(), k.value_inside(r[l]).to_bits());
                let dwf = k.derivative_over_r_inside_as::<Fused, _>(r[l]);
                assert_eq!(vf.0[l].to_bits(), dwf.to_bits());
                let wfl = k.value_inside_as::<Fused, _>(r[l]);
                assert_eq!(wf.0[l].to_bits(), wfl.to_bits());
                // Fused and separate differ at round-off only (a few ulp of the peak).
                let peak = k.derivative_over_r_inside(0.0).abs();
                assert!((dwf - v.0[l]).abs() <= 1e-14 * peak, "{}", r[l]);
                assert!((wfl - w.0[l]).abs() <= 1e-14 * k.value(0.0), "{}", r[l]);
                // The branch-free value is the value (to round-off) inside the support.
                if r[l] < k.support() {
                    let want = k.value(r[l]);
                    assert!((w.0[l] - want).abs() <= 1e-13 * k.value(0.0), "{}", r[l]);
                }
            }
        }
    }

    #[test]
    fn lane_generic_hot_path_equals_scalar_bit_for_bit() {
        check_lanes_equal_scalar::<D2, WendlandC2<D2>>();
        check_lanes_equal_scalar::<D3, WendlandC2<D3>>();
        check_lanes_equal_scalar::<D2, WendlandC4<D2>>();
        check_lanes_equal_scalar::<D3, WendlandC4<D3>>();
    }

    #[test]
    fn hand_computed_values() {
        // h = 1, q = 1 (1 − q/2 = 1/2):
        //   C2: (1/2)⁴ (2 + 1) = 3/16;            W'/α = −5 · 1 · (1/2)³ = −5/8
        //   C4: (1/2)⁶ (35/12 + 3 + 1) = 83/768;  W'/α = −(14/3) · 1 · (1 + 5/2) (1/2)⁵ = −49/96
        // and at q = 0, W = α_D.
        let c2 = [(7.0 / (4.0 * PI), 2usize), (21.0 / (16.0 * PI), 3)];
        let c4 = [(9.0 / (4.0 * PI), 2usize), (495.0 / (256.0 * PI), 3)];
        let close = |a: Real, b: Real| (a - b).abs() <= 4.0 * Real::EPSILON * b.abs();
        let k = WendlandC2::<D2>::new(1.0);
        assert!(close(k.value(1.0), c2[0].0 * 3.0 / 16.0) && close(k.value(0.0), c2[0].0));
        assert!(close(k.derivative(1.0), -c2[0].0 * 5.0 / 8.0));
        let k = <WendlandC2<D3> as Kernel<D3>>::new(1.0);
        assert!(close(k.value(1.0), c2[1].0 * 3.0 / 16.0) && close(k.value(0.0), c2[1].0));
        assert!(close(k.derivative(1.0), -c2[1].0 * 5.0 / 8.0));
        let k = <WendlandC4<D2> as Kernel<D2>>::new(1.0);
        assert!(close(k.value(1.0), c4[0].0 * 83.0 / 768.0) && close(k.value(0.0), c4[0].0));
        assert!(close(k.derivative(1.0), -c4[0].0 * 49.0 / 96.0));
        let k = <WendlandC4<D3> as Kernel<D3>>::new(1.0);
        assert!(close(k.value(1.0), c4[1].0 * 83.0 / 768.0) && close(k.value(0.0), c4[1].0));
        assert!(close(k.derivative(1.0), -c4[1].0 * 49.0 / 96.0));
        // Scaling with h: W(r; h) = h^−D W(r/h; 1).
        let (a, b) = (WendlandC2::<D2>::new(0.5), WendlandC2::<D2>::new(1.0));
        assert!(close(a.value(0.5), 4.0 * b.value(1.0)));
        let (a, b) = (
            <WendlandC4<D3> as Kernel<D3>>::new(0.5),
            <WendlandC4<D3> as Kernel<D3>>::new(1.0),
        );
        assert!(close(a.value(0.5), 8.0 * b.value(1.0)));
    }
}
